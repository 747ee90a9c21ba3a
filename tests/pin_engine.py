"""An independent numeric engine for checks: the chain of a ChainSpec as a Pinocchio model.

Recipe (docs/conventions.md): one JointModelRZ per joint; joint i placed on its parent joint at
SE3(T(relation), [L_parent, 0, 0]) (identity for link 1 on the base); body inertia
Inertia(m_i, [lcog_i, 0, 0], diag(Ixx_i, Iyy_i, Izz_i) or zeros). T(par) = I, T(perp) = Rx(+90 deg),
T(perpz) = Ry(+90 deg).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np
import pinocchio as pin
import sympy as sp

from chaindyn_cli import symbols
from chaindyn_cli.spec import RELATIONS, ChainSpec, LinkSpec

AXES: tuple[str, ...] = ("x", "y", "z")


def relation_rotation(relation: str | None) -> np.ndarray:
    """T(relation): the fixed rotation from a parent frame to the child joint frame before Rz(theta)."""
    if relation in (None, "par"):
        return np.eye(3)
    if relation == "perp":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # Rx(+90 deg)
    if relation == "perpz":
        return np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # Ry(+90 deg)
    raise ValueError(f"unknown relation {relation!r}")


def cog_value(link: LinkSpec, values: dict[sp.Symbol, float]) -> float:
    """Distance of link's COG along its x axis: Lcog<i> for cog 0, else cog * L_i."""
    if link.cog == 0:
        return values[symbols.cog_length(link.index)]
    return float(link.cog) * values[symbols.length(link.index)]


def parameter_symbols(spec: ChainSpec) -> list[sp.Symbol]:
    """The parameter symbols the chain's equations may contain (what random_parameters fills in)."""
    out: list[sp.Symbol] = []
    for link in spec.links:
        i = link.index
        out.append(symbols.length(i))
        if link.cog == 0:
            out.append(symbols.cog_length(i))
        out.append(symbols.mass(i))
        if spec.inertia:
            out.extend(symbols.inertia(a, i) for a in ("xx", "yy", "zz"))
    return out


@dataclass
class PinChain:
    """A Pinocchio model and data for one chain with numeric parameters.

    Pinocchio's CRBA needs every subtree's joints to be contiguous, so joints are added in depth-first
    order; `order[i]` is the Pinocchio position of link i + 1. Inputs and outputs use link order.
    """

    model: pin.Model
    data: pin.Data
    order: np.ndarray

    @property
    def nq(self) -> int:
        return self.model.nq

    def _q(self, values: np.ndarray) -> np.ndarray:
        out = np.empty(self.nq)
        out[self.order] = np.asarray(values, dtype=float)
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q): crba fills the upper triangle; symmetrise it."""
        upper = np.triu(pin.crba(self.model, self.data, self._q(q)))
        full = upper + np.triu(upper, 1).T
        return full[np.ix_(self.order, self.order)]

    def _rnea(self, q: np.ndarray, qd: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        saved = self.model.gravity.linear.copy()
        self.model.gravity.linear = gravity
        try:
            tau = pin.rnea(self.model, self.data, self._q(q), self._q(qd), np.zeros(self.nq))
            return np.array(tau)[self.order]
        finally:
            self.model.gravity.linear = saved

    def velocity_terms(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """B [qd_j qd_k] + C [qd^2]: rnea with zero gravity and zero acceleration."""
        return self._rnea(q, qd, np.zeros(3))

    def gravity_vector(self, q: np.ndarray, axis: str) -> np.ndarray:
        """G_w: rnea(q, 0, 0) with the gravity field -e_w (a unit upward base acceleration along w)."""
        gravity = np.zeros(3)
        gravity[AXES.index(axis)] = -1.0
        return self._rnea(q, np.zeros(self.nq), gravity)


def depth_first(spec: ChainSpec) -> list[LinkSpec]:
    """The links in depth-first (pre-)order from the base, children by index."""
    children: dict[int, list[LinkSpec]] = {}
    for link in spec.links:
        children.setdefault(link.parent, []).append(link)
    ordered: list[LinkSpec] = []
    stack = list(reversed(children.get(0, [])))
    while stack:
        link = stack.pop()
        ordered.append(link)
        stack.extend(reversed(children.get(link.index, [])))
    assert len(ordered) == spec.numlinks, f"{spec.name}: links do not form one tree on the base"
    return ordered


def build_model(spec: ChainSpec, values: dict[sp.Symbol, float]) -> PinChain:
    """Pinocchio model of `spec` with numeric parameter `values` (keyed by chaindyn_cli.symbols)."""
    model = pin.Model()
    joint_of = {0: 0}
    for link in depth_first(spec):
        i = link.index
        if link.parent == 0:
            placement = pin.SE3(relation_rotation(link.relation), np.zeros(3))
        else:
            offset = np.array([values[symbols.length(link.parent)], 0.0, 0.0])
            placement = pin.SE3(relation_rotation(link.relation), offset)
        joint_of[i] = model.addJoint(joint_of[link.parent], pin.JointModelRZ(), placement, f"joint{i}")
        if spec.inertia:
            rotational = np.diag([values[symbols.inertia(a, i)] for a in ("xx", "yy", "zz")])
        else:
            rotational = np.zeros((3, 3))
        inertia = pin.Inertia(values[symbols.mass(i)], np.array([cog_value(link, values), 0.0, 0.0]), rotational)
        model.appendBodyToJoint(joint_of[i], inertia, pin.SE3.Identity())
    order = np.array([model.joints[joint_of[link.index]].idx_q for link in spec.links])
    return PinChain(model, model.createData(), order)


def random_parameters(spec: ChainSpec, rng: np.random.Generator) -> dict[sp.Symbol, float]:
    """Positive parameters: lengths 0.3..1.5, masses 0.5..3, inertias 0.01..0.5, Lcog inside its link."""
    values: dict[sp.Symbol, float] = {}
    for link in spec.links:
        i = link.index
        length = float(rng.uniform(0.3, 1.5))
        values[symbols.length(i)] = length
        if link.cog == 0:
            values[symbols.cog_length(i)] = float(rng.uniform(0.05, 0.95)) * length
        values[symbols.mass(i)] = float(rng.uniform(0.5, 3.0))
        if spec.inertia:
            for axis in ("xx", "yy", "zz"):
                values[symbols.inertia(axis, i)] = float(rng.uniform(0.01, 0.5))
    return values


def random_configuration(spec: ChainSpec, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random joint angles in (-pi, pi) and joint rates in (-2, 2)."""
    return rng.uniform(-np.pi, np.pi, spec.numlinks), rng.uniform(-2.0, 2.0, spec.numlinks)


COG_CHOICES: tuple[Fraction, ...] = (Fraction(0), Fraction(1, 2), Fraction(1), Fraction(1, 3))


def random_tree(rng: np.random.Generator, max_links: int = 5, inertia: int = 1) -> ChainSpec:
    """A random tree of 1..max_links links: random parents among earlier links, relations and COG options."""
    n = int(rng.integers(1, max_links + 1))
    links = []
    for i in range(1, n + 1):
        parent = 0 if i == 1 else int(rng.integers(1, i))
        relation = None if i == 1 else str(rng.choice(RELATIONS))
        cog = COG_CHOICES[int(rng.integers(len(COG_CHOICES)))]
        links.append(LinkSpec(index=i, parent=parent, relation=relation, cog=cog))
    parents = "".join(str(link.parent) for link in links)
    return ChainSpec(
        name=f"tree{n}_{parents}", title=f"random tree, parents {parents}", links=tuple(links), inertia=inertia
    )


def random_trees(seed: int, count: int, max_links: int = 5) -> list[ChainSpec]:
    """A reproducible list of random trees (always including one with max_links links)."""
    rng = np.random.default_rng(seed)
    trees = [random_tree(rng, max_links) for _ in range(count)]
    while all(t.numlinks < max_links for t in trees):
        trees[-1] = random_tree(rng, max_links)
    return trees


def pair_index(n: int) -> list[tuple[int, int]]:
    """The (j, k), j < k, 0-based, in the lexicographic order of B's columns."""
    return list(combinations(range(n), 2))


def pin_matrices(chain: PinChain, q: np.ndarray) -> dict[str, np.ndarray]:
    """M, G_x, G_y, G_z, C and B at q from Pinocchio; C and B entry by entry from unit joint rates.

    The velocity terms are a quadratic form in qd, so with unit vectors e_j: C[:, j] = v(e_j) and
    B[:, (j, k)] = v(e_j + e_k) - v(e_j) - v(e_k).
    """
    n = chain.nq
    unit = np.eye(n)
    out = {"M": chain.mass_matrix(q)}
    for axis in AXES:
        out[f"G_{axis}"] = chain.gravity_vector(q, axis).reshape(n, 1)
    c = np.column_stack([chain.velocity_terms(q, unit[j]) for j in range(n)])
    columns = [chain.velocity_terms(q, unit[j] + unit[k]) - c[:, j] - c[:, k] for j, k in pair_index(n)]
    out["C"] = c
    out["B"] = np.column_stack(columns) if columns else np.zeros((n, 0))
    return out


def lambdify_matrix(
    matrix: sp.MatrixBase, spec: ChainSpec
) -> Callable[[np.ndarray, dict[sp.Symbol, float]], np.ndarray]:
    """f(q, values) -> numpy array, for a matrix in theta_i and the chain's parameter symbols only."""
    angles = [symbols.theta(i) for i in range(1, spec.numlinks + 1)]
    params = parameter_symbols(spec)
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
