"""An independent numeric engine for checks: the chain of a ChainSpec as a Pinocchio model.

Recipe (docs/conventions.md): one JointModelRZ per joint; joint i placed on its parent joint at
SE3(T(relation), [L_parent, 0, 0]) (identity for link 1 on the base); body inertia
Inertia(m_i, [lcog_i, 0, 0], diag(Ixx_i, Iyy_i, Izz_i) or zeros). T(par) = I, T(perp) = Rx(+90 deg),
T(perpz) = Ry(+90 deg).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction

import numpy as np
import sympy as sp

from chaindyn_cli.check.independent import (  # noqa: F401 - re-exported for the tests
    AXES,
    PinChain,
    build_model,
    cog_value,
    depth_first,
    pair_index,
    pin_matrices,
    relation_rotation,
)
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import chain_parameter_order
from chaindyn_cli.model.spec import RELATIONS, ChainSpec, LinkSpec, parameter_names


def parameter_symbols(spec: ChainSpec) -> list[sp.Symbol]:
    """The parameter symbols the chain's equations may contain (what random_parameters fills in)."""
    return list(chain_parameter_order(spec))


def random_inertia(rng: np.random.Generator) -> np.ndarray:
    """A physically valid inertia tensor about a COG: R diag(principal) R^T, principal moments obeying the
    triangle inequality (so every body, and hence M, is positive definite)."""
    a, b = rng.uniform(0.02, 0.4, 2)
    c = float(rng.uniform(abs(a - b) + 0.01, a + b))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q @ np.diag([a, b, c]) @ q.T


def random_parameters(spec: ChainSpec, rng: np.random.Generator) -> dict[sp.Symbol, float]:
    """Every parameter of the chain: lengths 0.3..1.5, masses 0.5..3, Lcog inside its link, offsets and COG
    coordinates -0.5..0.5, valid inertia tensors (diagonal ones 0.01..0.5), rotor inertias 0.01..0.3. The
    spec's own values: are kept as they are (the models read them from the spec)."""
    values: dict[sp.Symbol, float] = {}
    place = {"xx": (0, 0), "xy": (0, 1), "xz": (0, 2), "yy": (1, 1), "yz": (1, 2), "zz": (2, 2)}
    for link in spec.links:
        i = link.index
        length = float(rng.uniform(0.3, 1.5))
        values[symbols.length(i)] = length
        if link.cog == 0 and link.cog_vector is None:
            values[symbols.cog_length(i)] = float(rng.uniform(0.05, 0.95)) * length
        values[symbols.mass(i)] = float(rng.uniform(0.5, 3.0))
        if spec.inertia == 1:
            for axis in ("xx", "yy", "zz"):
                values[symbols.inertia(axis, i)] = float(rng.uniform(0.01, 0.5))
        elif spec.inertia == "full":
            tensor = random_inertia(rng)
            for axis, (r, c) in place.items():
                values[symbols.inertia(axis, i)] = float(tensor[r, c])
        if spec.armature:
            values[symbols.armature(i)] = float(rng.uniform(0.01, 0.3))
    for name in parameter_names(spec):  # offsets, COG coordinates and names of the spec's own
        values.setdefault(symbols.by_name(name), float(rng.uniform(-0.5, 0.5)))
    return values


def random_configuration(spec: ChainSpec, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random joint angles in (-pi, pi) and joint rates in (-2, 2)."""
    return rng.uniform(-np.pi, np.pi, spec.numlinks), rng.uniform(-2.0, 2.0, spec.numlinks)


COG_CHOICES: tuple[Fraction, ...] = (Fraction(0), Fraction(1, 2), Fraction(1), Fraction(1, 3))


def random_tree(
    rng: np.random.Generator, max_links: int = 5, inertia: int | str = 1, extended: bool = False
) -> ChainSpec:
    """A random tree of 1..max_links links: random parents among earlier links, relations and COG options.

    extended: every option of the extended spec as well - offsets along joint axes (symbolic d_i or a
    number), zero-angle offsets, reversed axes, COGs anywhere (symbols, numbers, a mix), full inertia, and
    numbers for some parameters (values:).
    """
    n = int(rng.integers(1, max_links + 1))
    links = []
    for i in range(1, n + 1):
        parent = 0 if i == 1 else int(rng.integers(1, i))
        relation = None if i == 1 else str(rng.choice(RELATIONS))
        if extended and i == 1:
            relation = (None, "perp", "perpz")[int(rng.integers(3))]
        cog = COG_CHOICES[int(rng.integers(len(COG_CHOICES)))]
        link = LinkSpec(index=i, parent=parent, relation=relation, cog=cog)
        if extended:
            offset = (None, f"d_{i}", Fraction(int(rng.integers(-9, 10)), 20))[int(rng.integers(3))]
            cog_vector = (
                None,
                (f"xcog{i}", f"ycog{i}", f"zcog{i}"),
                (Fraction(int(rng.integers(-9, 10)), 10), f"ycog{i}", Fraction(1, 8)),
            )[int(rng.integers(3))]
            zero = Fraction((0, 90, 180, 270, 30, "12.5")[int(rng.integers(6))])
            axis = int(rng.choice([1, -1]))
            at = None
            if parent and rng.random() < 0.3:
                at = (f"ax{i}", Fraction(int(rng.integers(-9, 10)), 10), f"az{i}")
            link = LinkSpec(i, parent, relation, cog, cog_vector=cog_vector, offset=offset, zero=zero, axis=axis, at=at)
        links.append(link)
    parents = "".join(str(link.parent) for link in links)
    kind = "xtree" if extended else "tree"
    spec = ChainSpec(
        name=f"{kind}{n}_{parents}", title=f"random tree, parents {parents}", links=tuple(links), inertia=inertia
    )
    if extended:
        names = parameter_names(spec)
        chosen = [name for name in names if rng.random() < 0.25]
        numbers = {name: Fraction(int(rng.integers(3, 30)), 20) for name in chosen if not name.startswith("I")}
        spec = replace(spec, values=tuple(numbers.items()))
    return spec


def random_trees(
    seed: int, count: int, max_links: int = 5, inertia: int | str = 1, extended: bool = False
) -> list[ChainSpec]:
    """A reproducible list of random trees (always including one with max_links links)."""
    rng = np.random.default_rng(seed)
    trees = [random_tree(rng, max_links, inertia, extended) for _ in range(count)]
    while all(t.numlinks < max_links for t in trees):
        trees[-1] = random_tree(rng, max_links, inertia, extended)
    return trees


def lambdify_matrix(
    matrix: sp.MatrixBase, spec: ChainSpec
) -> Callable[[np.ndarray, dict[sp.Symbol, float]], np.ndarray]:
    """f(q, values) -> numpy array, for a matrix in theta_i and the chain's parameter symbols only (those
    the spec gives numbers for are numbers in the matrix already)."""
    angles = [symbols.theta(i) for i in range(1, spec.numlinks + 1)]
    fixed = {symbols.by_name(name) for name, _ in spec.values}
    params = [p for p in parameter_symbols(spec) if p not in fixed]
    stray = matrix.free_symbols - set(angles) - set(params)
    if stray:
        raise AssertionError(f"{spec.name}: unexpected symbols {sorted(map(str, stray))}")
    shape = matrix.shape
    if 0 in shape:  # B of a one-link chain
        return lambda q, values: np.zeros(shape)
    compiled = sp.lambdify([angles, params], sp.Matrix(matrix), modules="numpy", cse=True)

    def evaluate(q: np.ndarray, values: dict[sp.Symbol, float]) -> np.ndarray:
        result = np.asarray(compiled(list(q), [values[p] for p in params]), dtype=float)
        return np.broadcast_to(result, shape).copy() if result.shape != shape else result

    return evaluate


def assert_close(ours: np.ndarray, ref: np.ndarray, rel: float, what: str) -> None:
    """|ours - ref| <= rel * max(1, max |ref|), elementwise, with a message naming the worst entry."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, f"{what}: shape {ours.shape} != {ref.shape}"
    if ref.size == 0:
        return
    err = np.abs(ours - ref)
    tol = rel * max(1.0, float(np.max(np.abs(ref))))
    worst = np.unravel_index(int(np.argmax(err)), err.shape)
    assert err[worst] <= tol, (
        f"{what}: entry {tuple(int(i) + 1 for i in worst)} differs by {err[worst]:.3e} (> {tol:.1e}): "
        f"ours {ours[worst]!r}, reference {ref[worst]!r}"
    )


def inverse_dynamics(
    chain: PinChain, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, base_acceleration: np.ndarray
) -> np.ndarray:
    """tau (link order) from Pinocchio's RNEA; our g is the base's upward acceleration, Pinocchio's field is -g."""
    import pinocchio as pin

    saved = chain.model.gravity.linear.copy()
    chain.model.gravity.linear = -np.asarray(base_acceleration, dtype=float)
    try:
        order = chain.order
        as_pin = lambda values: chain._q(values)
        return np.array(pin.rnea(chain.model, chain.data, as_pin(q), as_pin(qd), as_pin(qdd)))[order]
    finally:
        chain.model.gravity.linear = saved
