"""The linkage a spec describes, as the engine and the code generators read it: frames, bodies, parameters.

A spec says things the way the family's documents do (relations, ``cog: 0.5``, ``inertia: 1``); a Linkage
says them the way the physics needs them, once, for every consumer:

- Frame i sits on its parent's frame: rotation ``rotation @ Rz(axis * theta_i)``, origin at ``translation``
  (in the parent's frame). ``rotation`` has exact rational entries: a signed permutation (0 and +-1) for the
  family's relations and zero-angle offsets in quarter turns, and for any other zero-angle offset a rotation
  whose cosine and sine are rational (exactly orthogonal, within 1e-15 rad of the angle asked for), so every
  product the engine forms stays an exact trigonometric polynomial; ``axis`` is +1 or -1.
- Body i, in frame i about the frame's origin: ``mass``, the first moment ``moment`` (= m c) and the inertia
  ``inertia`` (xx, xy, xz, yy, yz, zz). These are linear in the standard inertial parameters, which is what
  the regressor needs; ``cog`` keeps the COG itself for drawings; ``rotor`` is joint i's rotor inertia
  (``armature: 1``: Ia_i, reflected to the joint; M_ii gains it, as in Pinocchio's armature), else 0.

Quantities are sympy polynomials in the parameter symbols with rational coefficients; a parameter the spec
gives a number for (``values:``) is already substituted.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache

import sympy as sp

from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, Quantity, parameter_names

Scalar = int | Fraction
Rotation = tuple[tuple[Scalar, Scalar, Scalar], tuple[Scalar, Scalar, Scalar], tuple[Scalar, Scalar, Scalar]]
Vector = tuple[sp.Expr, sp.Expr, sp.Expr]
#: Indices of the six independent entries of a symmetric 3x3 tensor, in symbols.INERTIA_AXES order.
TENSOR_ENTRIES: tuple[tuple[int, int], ...] = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))

IDENTITY: Rotation = ((1, 0, 0), (0, 1, 0), (0, 0, 1))
RX90: Rotation = ((1, 0, 0), (0, 0, -1), (0, 1, 0))
RY90: Rotation = ((0, 0, 1), (0, 1, 0), (-1, 0, 0))
RELATION_ROTATION: Mapping[str | None, Rotation] = {None: IDENTITY, "par": IDENTITY, "perp": RX90, "perpz": RY90}


def matmul(a: Rotation, b: Rotation) -> Rotation:
    rows = tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))
    return rows  # type: ignore[return-value]


def transpose(a: Rotation) -> Rotation:
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))  # type: ignore[return-value]


def rz_quarter(degrees: int) -> Rotation:
    """Rz by a multiple of 90 degrees, exactly."""
    cos, sin = {0: (1, 0), 90: (0, 1), 180: (-1, 0), 270: (0, -1)}[degrees % 360]
    return ((cos, -sin, 0), (sin, cos, 0), (0, 0, 1))


def rz(degrees: Fraction | int) -> Rotation:
    """Rz by any angle with rational entries: exact quarter turns, else the rotation whose half-angle tangent
    is the closest fraction with a denominator below 10^9 to tan(angle / 2) - exactly orthogonal, and within
    about 1e-16 rad of the angle asked for; but within some 1e-9 degrees of a quarter turn (where the fractions
    near tan(angle / 2) are 1e-9 apart) it is that quarter turn, 1.7e-11 rad off at 89.999999999 degrees.
    reduce locks the user's equations where this rotation turns (reduce.Reduced.angles)."""
    if Fraction(degrees) % 90 == 0:
        return rz_quarter(int(degrees) % 360)
    turns = Fraction(degrees) % 360
    flip = turns > 180  # keep |angle / 2| < 90 degrees, where tan is finite and small
    half = math.radians(float(turns - 360 if flip else turns)) / 2
    t = Fraction(math.tan(half)).limit_denominator(10**9)
    cos, sin = (1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)
    return ((cos, -sin, 0), (sin, cos, 0), (0, 0, 1))


def is_signed_permutation(rotation: Rotation) -> bool:
    return all(value in (0, 1, -1) for row in rotation for value in row)


def zero_turn(body: Body) -> tuple[Rotation, Fraction] | None:
    """(turn, zero) with body.rotation == turn @ rz(zero) exactly, turn a signed permutation and zero no
    quarter turn; None where the rotation is exact already or is no such product (a frame turned by a joint
    locked at an angle, in reduce). Since Rz(zero) Rz(axis theta) = Rz(axis (theta + axis zero)), such a
    body is exact in the shifted angle: the engine derives there and shifts back once, so that zero angles
    which add up to quarter turns (30 and 60 degrees) leave no 1e-17 remainders of their rational rotations."""
    if body.zero % 90 == 0:
        return None
    turn = matmul(body.rotation, transpose(rz(body.zero)))  # exact: rz is exactly orthogonal
    return (turn, body.zero) if is_signed_permutation(turn) else None


def apply(rotation: Rotation, vector: Iterable[sp.Expr]) -> Vector:
    v = tuple(vector)
    return tuple(sp.Add(*(_rational(r) * x for r, x in zip(row, v) if r)) for row in rotation)  # type: ignore[return-value]


def _rational(value: Scalar) -> sp.Rational:
    fraction = Fraction(value)
    return sp.Rational(fraction.numerator, fraction.denominator)


_ZERO = sp.Integer(0)


@dataclass(frozen=True)
class Body:
    """Link i: where its frame is, and its inertia in that frame (see the module docstring)."""

    index: int
    parent: int
    rotation: Rotation
    axis: int
    translation: Vector
    mass: sp.Expr
    moment: Vector  # first moment of mass about the frame origin, m * cog
    inertia: tuple[sp.Expr, ...]  # about the frame origin: xx, xy, xz, yy, yz, zz
    cog: Vector
    rotor: sp.Expr = _ZERO  # the rotor inertia of joint i's drive, reflected to the joint (M_ii gains it)
    # the chain models joint i's rotor (the spec's armature: 1): a rotor of 0 is then its value, fixed at 0,
    # not a rotor left out
    drive: bool = False
    zero: Fraction = Fraction(0)  # the spec's zero angle (degrees): rotation ends with rz(zero), see zero_turn

    def without_inertia(self) -> Body:
        """The same frame with no mass, inertia or rotor: a massless link, or a frame the regressor reads."""
        return replace(
            self, mass=_ZERO, moment=(_ZERO,) * 3, inertia=(_ZERO,) * 6, cog=(_ZERO,) * 3, rotor=_ZERO, drive=False
        )

    def inertia_matrix(self) -> sp.Matrix:
        full = sp.zeros(3, 3)
        for value, (r, c) in zip(self.inertia, TENSOR_ENTRIES):
            full[r, c] = full[c, r] = value
        return full

    def inertia_about_cog(self) -> sp.Matrix:
        """The inertia tensor about the COG, in frame i: origin_inertia undone (what a URDF's <inertia> holds)."""
        c = sp.Matrix(self.cog)
        return self.inertia_matrix() - self.mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)


@dataclass(frozen=True)
class Linkage:
    """Every body of a chain or tree, and the free parameters their quantities use, in a fixed order."""

    name: str
    bodies: tuple[Body, ...]
    parameters: tuple[sp.Symbol, ...]

    @property
    def numlinks(self) -> int:
        return len(self.bodies)


def origin_inertia(mass: sp.Expr, cog: Vector, about_cog: sp.Matrix) -> tuple[sp.Expr, ...]:
    """Inertia about the frame origin from the inertia about the COG (parallel-axis theorem)."""
    c = sp.Matrix(cog)
    shifted = about_cog + mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
    return tuple(sp.expand(shifted[r, col]) for r, col in TENSOR_ENTRIES)


def _quantity(value: Quantity) -> sp.Expr:
    if isinstance(value, Fraction):
        return sp.Rational(value.numerator, value.denominator)
    return symbols.by_name(value)


def _cog(link: LinkSpec) -> Vector:
    i = link.index
    if link.cog_vector is not None:
        return tuple(_quantity(q) for q in link.cog_vector)  # type: ignore[return-value]
    if link.cog == 0:
        return (symbols.cog_length(i), sp.Integer(0), sp.Integer(0))
    return (sp.Rational(link.cog.numerator, link.cog.denominator) * symbols.length(i), sp.Integer(0), sp.Integer(0))


def _inertia_about_cog(spec: ChainSpec, i: int) -> sp.Matrix:
    tensor = sp.zeros(3, 3)
    for axis in spec.inertia_axes:
        r, c = TENSOR_ENTRIES[symbols.INERTIA_AXES.index(axis)]
        tensor[r, c] = tensor[c, r] = symbols.inertia(axis, i)
    return tensor


def _body(spec: ChainSpec, link: LinkSpec) -> Body:
    i = link.index
    relation = RELATION_ROTATION[link.relation]
    rotation = matmul(relation, rz(link.zero))
    if link.parent == 0:
        origin: list[sp.Expr] = [sp.Integer(0)] * 3
    elif link.at is not None:
        origin = [_quantity(q) for q in link.at]
    else:
        origin = [symbols.length(link.parent), sp.Integer(0), sp.Integer(0)]
    if link.offset is not None:
        along = apply(relation, (0, 0, _quantity(link.offset)))
        origin = [a + b for a, b in zip(origin, along)]
    mass = symbols.mass(i)
    cog = _cog(link)
    return Body(
        index=i,
        parent=link.parent,
        rotation=rotation,
        axis=link.axis,
        translation=tuple(origin),  # type: ignore[arg-type]
        mass=mass,
        moment=tuple(sp.expand(mass * c) for c in cog),  # type: ignore[arg-type]
        inertia=origin_inertia(mass, cog, _inertia_about_cog(spec, i)),
        cog=cog,
        rotor=symbols.armature(i) if spec.armature else sp.Integer(0),
        drive=bool(spec.armature),
        zero=link.zero,
    )


def chain_parameter_order(spec: ChainSpec) -> tuple[sp.Symbol, ...]:
    """Every parameter a chain's quantities may use, before values are substituted (spec.parameter_names)."""
    return tuple(symbols.by_name(name) for name in parameter_names(spec))


@lru_cache(maxsize=64)
def linkage_from_spec(spec: ChainSpec) -> Linkage:
    """The spec's chain with its values substituted (remembered: the derivation, its regressor, the code
    export and the drawing each ask for it, and a linkage is frozen)."""
    bodies = tuple(_body(spec, link) for link in spec.links)
    values = {symbols.by_name(name): sp.Rational(v.numerator, v.denominator) for name, v in spec.values}
    if values:
        bodies = tuple(substituted(body, values) for body in bodies)
    used: set[sp.Symbol] = set()
    for body in bodies:
        for expr in (*body.translation, *body.cog, body.mass, *body.inertia, body.rotor):
            used |= sp.sympify(expr).free_symbols
    parameters = tuple(p for p in chain_parameter_order(spec) if p in used)
    return Linkage(spec.name, bodies, parameters)


def substituted(body: Body, values: Mapping[sp.Symbol, sp.Expr]) -> Body:
    """The body with numbers (or expressions) for its parameters."""
    sub = lambda e: sp.expand(sp.sympify(e).xreplace(values))
    return replace(
        body,
        translation=tuple(sub(e) for e in body.translation),
        mass=sub(body.mass),
        moment=tuple(sub(e) for e in body.moment),
        inertia=tuple(sub(e) for e in body.inertia),
        cog=tuple(sub(e) for e in body.cog),
        rotor=sub(body.rotor),
    )
