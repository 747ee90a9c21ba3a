"""Identities every correct set of equations of motion satisfies, checked on the specs and random trees.

- M is symmetric (symbolically) and positive definite (numerically).
- With the Coriolis matrix N assembled from B and C (the Christoffel form), N qd = B [qd qd] + C [qd^2]
  and dM/dt - 2 N is skew-symmetric.
- G_w is the gradient of the potential V_w = sum_j m_j e_w . p_cog_j, with p_cog_j from an independent
  forward kinematics written here in sympy.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from pin_engine import (
    AXES,
    assert_close,
    lambdify_matrix,
    pair_index,
    random_configuration,
    random_parameters,
    random_trees,
)

from chaindyn_cli import ChainSpec, Derivation
from chaindyn_cli.model import symbols

Derive = Callable[[ChainSpec], Derivation]
TREES = random_trees(seed=20250321, count=20, max_links=5)[:8]  # the same trees as test_against_pinocchio
# trees with every option of the extended spec (offsets, zero angles, reversed axes, at, COGs anywhere, full
# inertia, values), as in test_against_pinocchio
EXTENDED = random_trees(seed=20261214, count=16, max_links=5, inertia="full", extended=True)[:6]
POINTS = 4


def rz(angle: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def relation_rotation(relation: str | None) -> sp.Matrix:
    """T(relation) of the conventions, written out again (independent of the engine and of pin_engine)."""
    if relation in (None, "par"):
        return sp.eye(3)
    if relation == "perp":  # Rx(+90 deg)
        return sp.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    if relation == "perpz":  # Ry(+90 deg)
        return sp.Matrix([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])
    raise ValueError(relation)


def _quantity(value: object) -> sp.Expr:
    return sp.Rational(value.numerator, value.denominator) if isinstance(value, Fraction) else symbols.by_name(value)


def cog_positions(spec: ChainSpec) -> dict[int, sp.Matrix]:
    """p_cog_i in the base frame, from the spec's own words: R_0i = R_0p T(relation) Rz(zero) Rz(axis theta_i),
    o_i = o_p + R_0p ([L_p, 0, 0] or at) + R_0p T(relation) [0, 0, offset]; the spec's values substituted."""
    rotation: dict[int, sp.Matrix] = {0: sp.eye(3)}
    origin: dict[int, sp.Matrix] = {0: sp.zeros(3, 1)}
    cogs: dict[int, sp.Matrix] = {}
    for link in spec.links:  # parents come first
        i, p = link.index, link.parent
        if p == 0:
            offset = sp.zeros(3, 1)
        elif link.at is not None:
            offset = sp.Matrix([_quantity(q) for q in link.at])
        else:
            offset = sp.Matrix([symbols.length(p), 0, 0])
        turn = relation_rotation(link.relation)
        if link.offset is not None:
            offset = offset + turn * sp.Matrix([0, 0, _quantity(link.offset)])
        origin[i] = origin[p] + rotation[p] * offset
        zero = sp.pi * sp.Rational(link.zero.numerator, link.zero.denominator) / 180
        rotation[i] = rotation[p] * turn * rz(zero) * rz(link.axis * symbols.theta(i))
        if link.cog_vector is not None:
            local = sp.Matrix([_quantity(q) for q in link.cog_vector])
        elif link.cog == 0:
            local = sp.Matrix([symbols.cog_length(i), 0, 0])
        else:
            local = sp.Matrix([sp.Rational(link.cog.numerator, link.cog.denominator) * symbols.length(i), 0, 0])
        cogs[i] = origin[i] + rotation[i] * local
    numbers = {symbols.by_name(name): sp.Rational(v.numerator, v.denominator) for name, v in spec.values}
    return {i: c.xreplace(numbers) for i, c in cogs.items()}


def potential_gradient(spec: ChainSpec, axis: str) -> sp.Matrix:
    """d/dtheta of V_w = sum_j m_j e_w . p_cog_j."""
    w = AXES.index(axis)
    numbers = {symbols.by_name(name): sp.Rational(v.numerator, v.denominator) for name, v in spec.values}
    potential = sum(symbols.mass(i) * p[w] for i, p in cog_positions(spec).items()).xreplace(numbers)
    angles = [symbols.theta(i) for i in range(1, spec.numlinks + 1)]
    return sp.Matrix([sp.diff(potential, a) for a in angles])


def coriolis_matrix(b: np.ndarray, c: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """N_ij = C_ij qd_j + 1/2 sum_{k != j} B_i,(jk) qd_k, the pair (jk) unordered.

    With tau_i = sum_jk Gamma_ijk qd_j qd_k and Gamma symmetric in j, k: C_ij = Gamma_ijj and
    B_i,(jk) = 2 Gamma_ijk (j < k), so this N is the Christoffel form N_ij = sum_k Gamma_ijk qd_k.
    """
    n = len(qd)
    coriolis = c * qd[np.newaxis, :]
    for column, (j, k) in enumerate(pair_index(n)):
        coriolis[:, j] += 0.5 * b[:, column] * qd[k]
        coriolis[:, k] += 0.5 * b[:, column] * qd[j]
    return coriolis


def check_identities(d: Derivation, seed: int) -> None:
    spec = d.spec
    n = spec.numlinks
    angles = [symbols.theta(i) for i in range(1, n + 1)]
    mass = d.expanded("M")
    assert (mass - mass.T).expand() == sp.zeros(n, n), "M is not symmetric"
    assert d.matrices["M"] == d.matrices["M"].T, "compact M is not symmetric"

    numeric_m = lambdify_matrix(mass, spec)
    numeric_dm = lambdify_matrix(sp.Matrix.vstack(*(mass.diff(a) for a in angles)), spec)
    numeric_b = lambdify_matrix(d.expanded("B"), spec)
    numeric_c = lambdify_matrix(d.expanded("C"), spec)
    gravity = {w: lambdify_matrix(d.expanded(f"G_{w}"), spec) for w in AXES}
    gradient = {w: lambdify_matrix(potential_gradient(spec, w), spec) for w in AXES}

    rng = np.random.default_rng(seed)
    for _ in range(POINTS):
        values = random_parameters(spec, rng)
        q, qd = random_configuration(spec, rng)
        where = f"{spec.name} at q={q.round(3).tolist()}"
        m = numeric_m(q, values)
        eigenvalues = np.linalg.eigvalsh(m)
        assert eigenvalues.min() > 1e-9 * eigenvalues.max(), f"M of {where} is not positive definite: {eigenvalues}"

        b, c = numeric_b(q, values), numeric_c(q, values)
        coriolis = coriolis_matrix(b, c, qd)
        products = np.array([qd[j] * qd[k] for j, k in pair_index(n)])
        dm = numeric_dm(q, values).reshape(n, n, n)  # dm[k] = dM/dtheta_k
        m_dot = np.tensordot(qd, dm, axes=1)
        # Lagrange, from M alone: the velocity terms are dM/dt qd - 1/2 d/dq (qd' M qd)
        lagrange = m_dot @ qd - 0.5 * np.array([qd @ dm[k] @ qd for k in range(n)])
        assert_close(c @ qd**2 + b @ products, lagrange, 1e-12, f"C qd^2 + B qd qd of {where}")
        skew = m_dot - 2.0 * coriolis
        scale = max(1.0, float(np.abs(m_dot).max()), float(np.abs(coriolis).max()))
        assert np.abs(skew + skew.T).max() <= 1e-12 * scale, f"dM/dt - 2N of {where} is not skew: {skew}"

        for w in AXES:
            expected = gradient[w](q, values)
            assert_close(gravity[w](q, values), expected, 1e-12, f"G_{w} vs grad V_{w} of {where}")


def test_spec_identities(spec: ChainSpec, derived: Derive) -> None:
    check_identities(derived(spec), seed=len(spec.name))


@pytest.mark.parametrize("tree", TREES + EXTENDED, ids=[t.name for t in TREES + EXTENDED])
def test_random_tree_identities(tree: ChainSpec, derived: Derive) -> None:
    check_identities(derived(tree), seed=tree.numlinks)


def test_coriolis_assembly_is_christoffel() -> None:
    """The assembly itself, on a made-up quadratic form: N qd reproduces it and N_ij = sum_k Gamma_ijk qd_k."""
    rng = np.random.default_rng(3)
    n = 4
    gamma = rng.normal(size=(n, n, n))
    gamma = gamma + gamma.transpose(0, 2, 1)  # symmetric in j, k
    c = np.einsum("ijj->ij", gamma)
    b = np.column_stack([2.0 * gamma[:, j, k] for j, k in pair_index(n)])
    qd = rng.normal(size=n)
    np.testing.assert_allclose(coriolis_matrix(b, c, qd), np.einsum("ijk,k->ij", gamma, qd), rtol=1e-13)
    np.testing.assert_allclose(coriolis_matrix(b, c, qd) @ qd, np.einsum("ijk,j,k->i", gamma, qd, qd), rtol=1e-13)


def test_potential_gradient_of_planar_chain() -> None:
    """The independent kinematics on a case worked by hand: planar 2-link chain, COG of link 2 at its end."""
    from fractions import Fraction

    from chaindyn_cli import LinkSpec

    spec = ChainSpec(
        name="p2",
        title="p2",
        links=(LinkSpec(1, 0, None, Fraction(0)), LinkSpec(2, 1, "par", Fraction(1))),
    )
    t1, t2 = symbols.theta(1), symbols.theta(2)
    l1, l2, lc1, m1, m2 = symbols.length(1), symbols.length(2), symbols.cog_length(1), symbols.mass(1), symbols.mass(2)
    expected = sp.Matrix(
        [m1 * lc1 * sp.cos(t1) + m2 * (l1 * sp.cos(t1) + l2 * sp.cos(t1 + t2)), m2 * l2 * sp.cos(t1 + t2)]
    )
    assert sp.simplify(potential_gradient(spec, "y") - expected) == sp.zeros(2, 1)
    assert potential_gradient(spec, "z") == sp.zeros(2, 1)
