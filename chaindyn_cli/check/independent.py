"""An independent numeric engine: the chain of a ChainSpec as a Pinocchio model (CRBA and RNEA).

Used by `chaindyn diff --reference` for evidence and by the tests as ground truth. Pinocchio (`pin`) is an
optional dependency: `reference_engine` returns None without it.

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
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, parameter_names

if TYPE_CHECKING:
    import pinocchio as pin


def _pinocchio() -> ModuleType:
    import pinocchio

    return pinocchio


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


def _value(quantity: Fraction | str, values: dict[sp.Symbol, float]) -> float:
    return float(quantity) if isinstance(quantity, Fraction) else values[symbols.by_name(quantity)]


def cog_value(link: LinkSpec, values: dict[sp.Symbol, float]) -> float:
    """Distance of link's COG along its x axis: Lcog<i> for cog 0, else cog * L_i."""
    if link.cog == 0:
        return values[symbols.cog_length(link.index)]
    return float(link.cog) * values[symbols.length(link.index)]


def cog_point(link: LinkSpec, values: dict[sp.Symbol, float]) -> np.ndarray:
    """The COG of a link in its frame: on the x axis, or anywhere (cog: [x, y, z])."""
    if link.cog_vector is not None:
        return np.array([_value(q, values) for q in link.cog_vector])
    return np.array([cog_value(link, values), 0.0, 0.0])


#: The entries of each link's inertia tensor the spec's `inertia` option names (conventions.md), written out
#: here rather than taken from the spec module: a slip there must not change our equations and this model alike.
INERTIA_ENTRIES: dict[int | str, tuple[str, ...]] = {
    0: (),
    1: ("xx", "yy", "zz"),
    "full": ("xx", "xy", "xz", "yy", "yz", "zz"),
}


def inertia_about_cog(spec: ChainSpec, index: int, values: dict[sp.Symbol, float]) -> np.ndarray:
    """The inertia tensor about the COG in frame i: none, diagonal or full, as the spec says."""
    tensor = np.zeros((3, 3))
    place = {"xx": (0, 0), "xy": (0, 1), "xz": (0, 2), "yy": (1, 1), "yz": (1, 2), "zz": (2, 2)}
    for axis in INERTIA_ENTRIES[spec.inertia]:
        r, c = place[axis]
        tensor[r, c] = tensor[c, r] = values[symbols.inertia(axis, index)]
    return tensor


def rz(degrees: float) -> np.ndarray:
    angle = np.radians(float(degrees))
    return np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0.0, 0.0, 1.0]])


def with_values(spec: ChainSpec, values: dict[sp.Symbol, float]) -> dict[sp.Symbol, float]:
    """The caller's numbers, overridden by the numbers the spec itself gives (values:)."""
    return {**values, **{symbols.by_name(name): float(number) for name, number in spec.values}}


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
        upper = np.triu(_pinocchio().crba(self.model, self.data, self._q(q)))
        full = upper + np.triu(upper, 1).T
        return full[np.ix_(self.order, self.order)]

    def _rnea(self, q: np.ndarray, qd: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        saved = self.model.gravity.linear.copy()
        self.model.gravity.linear = gravity
        try:
            tau = _pinocchio().rnea(self.model, self.data, self._q(q), self._q(qd), np.zeros(self.nq))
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
    """Pinocchio model of `spec` with numeric parameter `values` (keyed by chaindyn_cli.model.symbols).

    Built from the spec's own words, not from chaindyn's linkage: the joint placement is
    SE3(T(relation) Rz(zero), [L_parent, 0, 0] (or at) + T(relation) [0, 0, offset]); a joint with axis -1 is a
    revolute joint about -z (Pinocchio's JointModelRevoluteUnaligned); the body is Pinocchio's Inertia from
    the mass, the COG and the inertia about the COG; `armature: 1` sets Pinocchio's armature to the Ia_i.
    The spec's own values: win over `values`.
    """
    pin = _pinocchio()
    values = with_values(spec, values)
    model = pin.Model()
    joint_of = {0: 0}
    for link in depth_first(spec):
        i = link.index
        relation = relation_rotation(link.relation)
        if link.parent == 0:
            translation = np.zeros(3)
        elif link.at is not None:
            translation = np.array([_value(q, values) for q in link.at])
        else:
            translation = np.array([values[symbols.length(link.parent)], 0.0, 0.0])
        if link.offset is not None:
            translation = translation + relation @ np.array([0.0, 0.0, _value(link.offset, values)])
        placement = pin.SE3(relation @ rz(link.zero), translation)
        joint = pin.JointModelRZ() if link.axis == 1 else pin.JointModelRevoluteUnaligned(0.0, 0.0, -1.0)
        joint_of[i] = model.addJoint(joint_of[link.parent], joint, placement, f"joint{i}")
        inertia = pin.Inertia(values[symbols.mass(i)], cog_point(link, values), inertia_about_cog(spec, i, values))
        model.appendBodyToJoint(joint_of[i], inertia, pin.SE3.Identity())
        # frames for the joint and its body, as a URDF model has them (buildReducedModel needs them)
        joint_frame = model.addJointFrame(joint_of[i], -1)
        model.addBodyFrame(f"link{i}", joint_of[i], pin.SE3.Identity(), joint_frame)
    order = np.array([model.joints[joint_of[link.index]].idx_q for link in spec.links])
    if spec.armature:  # each joint's rotor inertia: Pinocchio's armature (added to M's diagonal)
        armature = np.zeros(model.nv)
        armature[order] = [values[symbols.armature(link.index)] for link in spec.links]
        model.armature = armature
    return PinChain(model, model.createData(), order)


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


def reference_engine(spec: ChainSpec) -> Callable[[str, dict[sp.Symbol, sp.Expr]], np.ndarray] | None:
    """f(matrix name, point) -> that matrix from Pinocchio at the point (angles and parameters), or None
    when Pinocchio is not installed. Columns B1, B2, ... are columns of B."""
    try:
        _pinocchio()
    except ImportError:
        return None

    def evaluate(name: str, point: dict[sp.Symbol, sp.Expr]) -> np.ndarray:
        values = {s: float(v) for s, v in point.items()}
        for parameter in parameter_names(spec):  # parameters the published matrix may not mention need a value
            values.setdefault(symbols.by_name(parameter), 0.1 if parameter.startswith("I") else 1.0)
        q = np.array([values.get(symbols.theta(i), 0.0) for i in range(1, spec.numlinks + 1)])
        matrices = pin_matrices(build_model(spec, values), q)
        if name.startswith("B") and name[1:].isdigit():
            if not 1 <= int(name[1:]) <= matrices["B"].shape[1]:
                raise ValueError(f"B has no column {name[1:]}")
            return matrices["B"][:, int(name[1:]) - 1 : int(name[1:])]
        return matrices[name]

    return evaluate
