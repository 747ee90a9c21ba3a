"""`chaindyn reduce`: does a bigger linkage, with some joints locked and some links massless, reduce to a
chain of the family - under which mapping, and how much of it does the family leave out?

1. **Reduce** (`reduce_linkage`): a locked joint is fixed at its angle and its body merged into its parent's
   (mass, first moment and inertia combined exactly; a locked joint's rotor stands still and is dropped); a
   massless link keeps its joint and geometry but no inertia (nor its joint's rotor), and a joint that then
   moves no mass drops out.
2. **Re-frame** (`reframe`), at the model's zero configuration: the family's frame of each joint has z along
   the joint's axis as the family's relation puts it (the joint may turn the other way: an axis flip), x along
   the common normal to its first child's axis (or along that axis where they meet, or toward a parallel
   one), its origin where its parent's link arrives on its axis. That names each joint's relation, the family
   chain the tree is (`model.family`), the map theta_family = sign * theta_model + offset, the family's base
   frame, and the family's parameters (L_2 = 0.425, m_3 = m_3 + m_4, ...). The family has no words for an
   offset along a joint's axis, a COG off the link line, products of inertia or a drive's rotor inertia
   (``armature: 1``); without ``ideal`` they break
   the reduction, with it they are left out, and either way their size is measured.
3. **Prove** (`prove`): the model, with what ``ideal`` leaves out removed but in its own frames and angles,
   has exactly the family chain's M, C, B and G with the mapping substituted (canonical trigonometric
   polynomials, term by term), and numerically at random states. Where the model itself has the M, C, B and
   G of its idealised self (term by term, or within `NUMERIC_TOLERANCE` where the proof is numerical), what
   was removed changes no torque (an offset along parallel axes, a COG along them, Ixz and Iyz of an
   all-parallel chain): it breaks nothing, ``ideal`` or not (`Verdict.no_effect`), and the proof runs
   against the model itself. Where the family's idealised quantities are fractions of a symbolic model's
   parameters (a merged COG off the line left out), the proof runs on numbers for them, in the symbolic model's
   frames, so that the mapping printed is the one proven (`_on_numbers`), and what is left out is sized over
   several draws of numbers.

The user's own equations are reduced and compared in `check/equations.py`; the command's words, the report
and its text and JSON in `check/reduce_command.py`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from itertools import combinations

import numpy as np
import sympy as sp

from chaindyn_cli.engine.dynamics import RawDynamics, derive_raw
from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly, _normalise
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import family
from chaindyn_cli.model.linkage import (
    RELATION_ROTATION,
    TENSOR_ENTRIES,
    Body,
    Linkage,
    is_signed_permutation,
    rz,
    substituted,
    zero_turn,
)

ZERO = sp.Integer(0)
E = sp.eye(3)


class ReduceError(ChaindynError):
    """A reduction that cannot be asked for: an unknown joint, nothing left to move."""


class NoChainLeftError(ReduceError):
    """What the locks and massless links leave is no chain of the family's: nothing that moves, or two joints
    on the base (the command names the file and the options that did it)."""


NOTHING_LEFT = "nothing is left to move: every joint is locked or carries no mass"


def _matrix(rotation: Sequence[Sequence[int | Fraction]]) -> sp.Matrix:
    return sp.Matrix(
        3, 3, [sp.Rational(Fraction(v).numerator, Fraction(v).denominator) for row in rotation for v in row]
    )


def _rotation(matrix: sp.Matrix) -> tuple[tuple[Fraction, ...], ...]:
    return tuple(tuple(Fraction(int(v.p), int(v.q)) for v in matrix.row(r)) for r in range(3))


#: Numbers (a robot's) closer to zero than this are zero: what a floating-point direction leaves behind.
NUMERIC_ZERO = 1e-12


def is_zero(expr: sp.Expr) -> bool:
    expr = sp.expand(expr)
    if expr == 0:
        return True
    if expr.is_number:
        return abs(float(expr)) < NUMERIC_ZERO
    # a quotient (a merged COG: the first moment over the mass) through a rotation that is no quarter turn:
    # expand leaves its terms over denominators that differ by a number, and they cancel only over one
    return any(p.exp.is_negative and p.base.free_symbols for p in expr.atoms(sp.Pow)) and sp.cancel(expr) == 0


def _all_zero(vector: sp.Matrix) -> bool:
    return all(is_zero(v) for v in vector)


def _tensor(matrix: sp.Matrix) -> tuple[sp.Expr, ...]:
    return tuple(sp.expand(matrix[r, c]) for r, c in TENSOR_ENTRIES)


def _shift_inertia(inertia: sp.Matrix, mass: sp.Expr, moment: sp.Matrix, t: sp.Matrix) -> sp.Matrix:
    """Inertia about a point -t from the origin it was taken about (same axes), given the first moment there."""
    return (
        inertia + mass * ((t.T * t)[0, 0] * E - t * t.T) + (2 * (t.T * moment)[0, 0] * E - t * moment.T - moment * t.T)
    )


# ---------------------------------------------------------------------------------------------------
# 1. Reducing a linkage
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reduced:
    """A reduced linkage, and which model joint each of its joints is (1-based model indices)."""

    linkage: Linkage
    joints: tuple[int, ...]
    merged: tuple[int, ...] = ()  # locked model joints whose bodies (with mass) joined a body that still moves
    # model joint -> the angle it is locked at here (radians, exact): the one asked for where that (with the
    # joint's zero angle) is a quarter turn, else the angle of rz's rational rotation used for it, within
    # about 1e-16 rad of the one asked for (1e-11 where its half-angle tangent is near a short fraction).
    # Equations locked at that angle are this linkage's exactly; at the angle asked for they are only that
    # close to it.
    angles: Mapping[int, sp.Expr] = field(default_factory=dict)


def _lock(bodies: dict[int, Body], index: int, degrees: Fraction) -> sp.Expr:
    """Fix joint `index`: its children hang from its parent, its inertia joins the parent's. Returns the
    angle (radians, exact) the joint is fixed at: that of the rotation used (see `Reduced.angles`)."""
    body = bodies.pop(index)
    split = zero_turn(body)  # Rz(zero) Rz(lock) as one turn: a zero of 30 locked at 60 is 90, exactly
    zero = split[1] if split is not None else Fraction(0)  # the zero angle folded into the turn
    about = _matrix(rz(zero + degrees * body.axis))
    turn = (_matrix(split[0]) if split is not None else _matrix(body.rotation)) * about
    # rz's rotation is exactly orthogonal: a turn by atan2(sin, cos) exactly, which is zero + axis * angle
    angle = body.axis * (
        sp.atan2(about[1, 0], about[0, 0]) - sp.pi * sp.Rational(zero.numerator, zero.denominator) / 180
    )
    t = sp.Matrix(body.translation)
    for k, child in list(bodies.items()):
        if child.parent == index:
            bodies[k] = replace(
                child,
                parent=body.parent,
                rotation=_rotation(turn * _matrix(child.rotation)),
                translation=tuple(sp.expand(v) for v in t + turn * sp.Matrix(child.translation)),
            )
    if body.parent == 0:
        return angle  # a body locked to the base carries nothing the dynamics see
    parent = bodies[body.parent]
    h = turn * sp.Matrix(body.moment)
    inertia = parent.inertia_matrix() + _shift_inertia(turn * body.inertia_matrix() * turn.T, body.mass, h, t)
    mass = sp.expand(parent.mass + body.mass)
    moment = sp.Matrix(parent.moment) + body.mass * t + h
    bodies[body.parent] = replace(
        parent,
        mass=mass,
        moment=tuple(sp.expand(v) for v in moment),
        inertia=_tensor(inertia),
        cog=tuple(sp.cancel(v / mass) if not is_zero(mass) else ZERO for v in moment),
    )
    return angle


def reduce_linkage(linkage: Linkage, locks: Mapping[int, Fraction], massless: Sequence[int]) -> Reduced:
    """Lock joints (model index -> degrees), make links massless, drop joints that move no mass."""
    n = linkage.numlinks
    bad = sorted({*locks, *massless} - set(range(1, n + 1)))
    if bad:
        raise ReduceError(f"no joint or link {', '.join(map(str, bad))} in the model (it has 1..{n})")
    bodies = {body.index: body for body in linkage.bodies}
    for index in massless:  # the link and its joint's rotor
        bodies[index] = bodies[index].without_inertia()

    parent_of = {index: body.parent for index, body in bodies.items()}

    def lands_on(index: int) -> int:
        """The body a locked one's mass ends up in: the first joint above it left moving (0: the base)."""
        while index in locks:
            index = parent_of[index]
        return index

    merged = tuple(
        k
        for k in sorted(locks)
        if lands_on(k) and not (is_zero(bodies[k].mass) and all(map(is_zero, bodies[k].inertia)))
    )
    angles = {}
    for index in sorted(locks, reverse=True):  # children first: every merge lands in a living parent
        angles[index] = _lock(bodies, index, locks[index])

    children: dict[int, list[int]] = {}
    for body in bodies.values():
        children.setdefault(body.parent, []).append(body.index)

    def subtree(index: int) -> list[int]:
        """The body and those below it still there; a stack of its own (a recursion stopped a 900-link model)."""
        found, stack = [], [index]
        while stack:
            k = stack.pop()
            found.append(k)
            stack += [c for c in children.get(k, ()) if c in bodies]
        return found

    for index in sorted(bodies, reverse=True):  # a joint whose whole subtree is massless moves nothing
        if index in bodies and all(
            is_zero(bodies[k].mass) and all(map(is_zero, bodies[k].inertia)) and is_zero(bodies[k].rotor)
            for k in subtree(index)
        ):
            for k in subtree(index):
                bodies.pop(k)
    if not bodies:
        raise NoChainLeftError(NOTHING_LEFT)
    on_base = [index for index in sorted(bodies) if bodies[index].parent == 0]
    if len(on_base) > 1:  # a lock of the joint below a branch: its branches now stand on the base
        raise NoChainLeftError(
            f"joints {', '.join(map(str, on_base))} are left on the base, each moving mass, and a chain of the"
            " family has one joint on its base (lock, or make massless, all but one of them)"
        )
    order = sorted(bodies)
    renumber = {old: new for new, old in enumerate(order, start=1)} | {0: 0}
    rebuilt = tuple(replace(bodies[old], index=renumber[old], parent=renumber[bodies[old].parent]) for old in order)
    linkage = Linkage(linkage.name, rebuilt, _parameters_of(rebuilt, linkage.parameters))
    merged = tuple(k for k in merged if lands_on(k) in bodies)
    return Reduced(linkage, tuple(order), merged, dict(sorted(angles.items())))


def _parameters_of(bodies: Sequence[Body], order: Sequence[sp.Symbol]) -> tuple[sp.Symbol, ...]:
    used: set[sp.Symbol] = set()
    for body in bodies:
        for expr in (*body.translation, body.mass, *body.moment, *body.inertia, body.rotor):
            used |= sp.sympify(expr).free_symbols
    return tuple(p for p in order if p in used) + tuple(sorted(used - set(order), key=lambda s: s.name))


# ---------------------------------------------------------------------------------------------------
# 2. Re-framing the family's way
# ---------------------------------------------------------------------------------------------------

RELATIONS_IN_PARENT = {"par": sp.Matrix([0, 0, 1]), "perp": sp.Matrix([0, -1, 0]), "perpz": sp.Matrix([1, 0, 0])}


@dataclass
class Frame:
    """The family's frame of one joint at the model's zero configuration, in the model's base frame."""

    relation: str | None  # None for joint 1
    axes: sp.Matrix  # columns x, y, z
    origin: sp.Matrix  # where the joint's link leaves its axis toward its first child
    sign: int  # +1: the joint turns about +z of this frame; -1: about -z (an axis flip)
    offset: Fraction | None  # zero-angle offset in degrees (None: symbolic, see turn)
    length: sp.Expr = ZERO  # L: to the first child, along x
    turn: sp.Expr | None = None  # a zero-angle offset that depends on the parameters, in radians: atan2(y, x)


@dataclass
class Reframed:
    """A reduced linkage, re-framed: which family chain it is and how its joints map."""

    reduced: Reduced
    chain: family.FamilyChain
    order: tuple[int, ...]  # order[k-1]: the family joint of reduced joint k
    base: sp.Matrix  # the family's base frame: columns in the model's base frame
    frames: list[Frame]
    breaks: list[str] = field(default_factory=list)  # what the family has no words for, even with ideal
    offsets: list[tuple[int, sp.Expr]] = field(default_factory=list)  # (reduced joint, d along its axis)


def _world(linkage: Linkage) -> list[tuple[sp.Matrix, sp.Matrix]]:
    """(axes, origin) of every model frame at zero, in the model's base frame."""
    out: list[tuple[sp.Matrix, sp.Matrix]] = []
    for body in linkage.bodies:
        rotation, origin = _matrix(body.rotation), sp.Matrix(body.translation)
        if body.parent:
            axes, at = out[body.parent - 1]
            rotation, origin = axes * rotation, at + axes * origin
        out.append((rotation, origin.applyfunc(sp.expand)))
    return out


def _cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    return a.cross(b).applyfunc(sp.expand)


def _dot(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    return sp.expand((a.T * b)[0, 0])


def _negative(expr: sp.Expr) -> bool:
    expr = sp.expand(expr)
    return bool(expr < 0) if expr.is_number else expr.could_extract_minus_sign()


def _positive_along(direction: sp.Matrix, length: sp.Expr) -> tuple[sp.Matrix, sp.Expr]:
    """Read a signed length the positive way (flipping the direction)."""
    return (-direction, sp.expand(-length)) if _negative(length) else (direction, sp.expand(length))


def _single_axis(vector: sp.Matrix, axes: sp.Matrix) -> tuple[sp.Matrix, sp.Expr] | None:
    """(unit direction, length) when vector lies along one of the frame's axes."""
    parts = [(axes[:, c], _dot(axes[:, c], vector)) for c in range(3)]
    nonzero = [(d, v) for d, v in parts if not is_zero(v)]
    return _positive_along(*nonzero[0]) if len(nonzero) == 1 else None


def _numeric_direction(vector: sp.Matrix, z: sp.Matrix, x0: sp.Matrix) -> tuple[sp.Matrix, sp.Expr]:
    """(unit direction, length) of a numeric vector across z that lies along no frame axis: the direction an
    exactly orthogonal rational rotation about z of x0 gives (within 1e-16 rad), the length along it."""
    y0 = _cross(z, x0)
    angle = math.degrees(math.atan2(float(_dot(vector, y0)), float(_dot(vector, x0))))
    turn = _matrix(rz(Fraction(format(angle % 360, ".12f"))))
    direction = (x0 * turn[0, 0] + y0 * turn[1, 0]).applyfunc(sp.expand)
    return direction, _dot(vector, direction)


def _symbolic_direction(vector: sp.Matrix, axes: sp.Matrix) -> tuple[sp.Matrix, sp.Expr, sp.Expr]:
    """(unit direction, length, turn) of a vector across axes' z whose parts are symbols along no one frame
    axis (a child joint `at: [x, y, 0]`, a last COG `[x, y, 0]`): the family's x turns toward it by an angle
    that depends on the parameters, atan2 of the vector's parts along axes' y and x (the direction is the
    vector over a positive root, which changes no angle), and its length is the root of the sum of squares."""
    length = sp.sqrt(_dot(vector, vector))
    turn = _turn(sp.cancel(_dot(axes[:, 0], vector)), sp.cancel(_dot(axes[:, 1], vector)))
    return vector.applyfunc(lambda v: v / length), length, turn


#: More digits than a spec's numbers have (30 at most, and a URDF's 12 decimals) but fewer than the fractions
#: of a rational rotation at no quarter turn, which sums of them under a root would carry into every term.
WRITTEN_DIGITS = 13


def _written(vector: sp.Matrix) -> bool:
    """Whether a symbolic vector's numbers are short ones, as written in a spec or made by quarter turns: its
    direction, a root of its parts' squares, stays readable and cheap; a rotation's 18-digit fractions under a
    root would not (they are left as a break)."""
    numbers = [r for v in vector for r in sp.sympify(v).atoms(sp.Rational)]
    return all(len(str(abs(r.p))) < WRITTEN_DIGITS and len(str(r.q)) < WRITTEN_DIGITS for r in numbers)


def _turn(cos: sp.Expr, sin: sp.Expr) -> sp.Expr:
    """atan2(sin, cos) of symbolic parts, over no positive denominator they share (a power of a sum of
    squares, what a turned parent's axes are over: a length's root; or whole numbers): atan2(3, 10*xa), not
    atan2(3/(10*sqrt(xa**2 + 9/100)), xa/sqrt(xa**2 + 9/100))."""
    cos, sin = sp.together(cos), sp.together(sin)
    below, beside = sp.denom(sin), sp.denom(cos)
    if below == beside and all(_positive(f) for f in sp.Mul.make_args(below)):
        return sp.atan2(sp.numer(sin), sp.numer(cos))
    if below.is_Integer and beside.is_Integer and below > 0 and beside > 0:
        common = sp.ilcm(below, beside)
        return sp.atan2(sp.expand(sin * common), sp.expand(cos * common))
    return sp.atan2(sin, cos)


def _positive(factor: sp.Expr) -> bool:
    """A positive number, or a power of a sum of positive multiples of even powers (x**2 + 9/100 y**2)."""
    if factor.is_number:
        return bool(factor > 0)
    base = factor.base if factor.is_Pow else factor
    return base.is_Add and all(
        coefficient > 0 and (rest == 1 or all(e.is_even for e in rest.as_powers_dict().values()))
        for coefficient, rest in (t.as_coeff_Mul() for t in sp.Add.make_args(base))
    )


def _angle(cos: sp.Expr, sin: sp.Expr) -> Fraction | None:
    """Degrees: exact quarter turns, any numeric angle to 1e-9 deg; None for a symbolic one."""
    for quarter, (c, s) in enumerate(((1, 0), (0, 1), (-1, 0), (0, -1))):
        if is_zero(cos - c) and is_zero(sin - s):
            return Fraction(90 * quarter)
    if cos.is_number and sin.is_number:
        return Fraction(format(math.degrees(math.atan2(float(sin), float(cos))) % 360, ".9f"))
    return None


def reframe(reduced: Reduced) -> Reframed:
    """See the module docstring, step 2."""
    linkage = reduced.linkage
    world = _world(linkage)
    axis = [world[k][0][:, 2] * linkage.bodies[k].axis for k in range(linkage.numlinks)]  # turning directions
    children: dict[int, list[int]] = {}
    for body in linkage.bodies:
        children.setdefault(body.parent, []).append(body.index)
    name = lambda k: f"joint {reduced.joints[k - 1]}"
    breaks: list[str] = []
    offsets: list[tuple[int, sp.Expr]] = []

    def exit_point(k: int) -> sp.Matrix | None:
        """Where joint k's link leaves its axis toward its first child; None when the child is parallel."""
        kids = children.get(k, [])
        if not kids:
            return None
        a, c = axis[k - 1], axis[kids[0] - 1]
        p, q = world[k - 1][1], world[kids[0] - 1][1]
        n = _cross(a, c)
        if _all_zero(n):
            return None
        # the foot on axis k of the common normal (or the meeting point): p + s a with (p + s a - q) in span(c, n)
        s = sp.expand(-_dot(p - q, a))  # a and c are perpendicular unit vectors
        return (p + a * s).applyfunc(sp.expand)

    # the family's base frame: z along joint 1's axis, x along the model's first base axis across it - or,
    # where joint 1's axis leans toward all three (a joint on the base turned by locks at no quarter turn, or
    # a robot's), along the x of the model's own frame of that joint at zero: across the axis exactly, and
    # rational as the model's frames are, so that the base frame is an exact rotation of the model's (its
    # gravity components combinations of the model's, as with any other) and the proof is what it would be
    # for a base axis
    a1 = axis[0]
    z0 = -a1 if _negative(a1[2]) or (is_zero(a1[2]) and _negative(a1[0] + a1[1])) else a1
    x0 = next((E[:, c] for c in range(3) if is_zero(_dot(E[:, c], z0))), world[0][0][:, 0])
    base = sp.Matrix.hstack(x0, _cross(z0, x0), z0)

    frames: list[Frame] = []
    for body in linkage.bodies:
        k = body.index
        here = exit_point(k)
        origin = here if here is not None else world[k - 1][1]  # the model's origin is on the axis
        if body.parent == 0:
            parent_axes, relation = base, None
        else:
            parent = frames[body.parent - 1]
            local = parent.axes.T * axis[k - 1]
            relation = next(
                (r for r, d in RELATIONS_IN_PARENT.items() if _all_zero(local - d) or _all_zero(local + d)), None
            )
            if relation is None:
                breaks.append(
                    f"{name(k)}'s axis is neither parallel nor perpendicular to its parent's as the family's are"
                )
                relation = "par"
            parent_axes = parent.axes * _matrix(RELATION_ROTATION[relation])
            arrival = (parent.origin + parent.axes[:, 0] * parent.length).applyfunc(sp.expand)
            miss = (origin - arrival).applyfunc(sp.expand)
            along = _dot(miss, axis[k - 1])
            across = (miss - axis[k - 1] * along).applyfunc(sp.expand)
            if not _all_zero(across):
                breaks.append(f"{name(k)} is off its parent's link line by {_vector_text(parent.axes.T * across)}")
            if not is_zero(along):  # the joint's link runs d along its axis from where its parent's link arrives
                offsets.append((k, sp.expand(along * parent_axes[:, 2].dot(axis[k - 1]))))
        z = parent_axes[:, 2]
        sign = 1 if _all_zero(z - axis[k - 1]) else -1
        # x toward the first child
        kids = children.get(k, [])
        x, length = parent_axes[:, 0], ZERO
        turn: sp.Expr | None = None  # where x turns by an angle of the parameters
        if kids:
            first = kids[0]
            c = axis[first - 1]
            if here is not None:
                r = (world[first - 1][1] - here).applyfunc(sp.expand)
                normal = _cross(z, c)
                across_normal = _dot(r, normal)
                if not is_zero(across_normal):
                    x, length = _positive_along(normal, across_normal)
                else:  # the axes meet: along the child's axis, to where the child's own link leaves it
                    target = exit_point(first)
                    reach = _dot((target if target is not None else world[first - 1][1]) - here, c)
                    x, length = _positive_along(c, reach)
            else:  # a parallel child: toward it
                r = (world[first - 1][1] - origin).applyfunc(sp.expand)
                perpendicular = (r - z * _dot(r, z)).applyfunc(sp.expand)
                if not _all_zero(perpendicular):
                    found = _single_axis(perpendicular, world[k - 1][0])
                    if found is None and all(v.is_number for v in perpendicular):
                        found = _numeric_direction(perpendicular, z, parent_axes[:, 0])
                    if found is None and _written(perpendicular):
                        *found, turn = _symbolic_direction(perpendicular, parent_axes)
                    if found is None:
                        breaks.append(
                            f"the offset from {name(k)}'s axis to {name(first)}'s is along no axis of its frame"
                        )
                    else:
                        x, length = found
        else:  # a last link: x toward its COG, which is then on its link line
            cog = world[k - 1][0] * sp.Matrix(body.cog)
            across = (cog - z * _dot(cog, z)).applyfunc(sp.expand)
            if not _all_zero(across):
                found = _single_axis(across, world[k - 1][0])
                if found is None and all(v.is_number for v in across):
                    found = _numeric_direction(across, z, parent_axes[:, 0])
                if found is None and _written(across):
                    *found, turn = _symbolic_direction(across, parent_axes)
                if found is not None:
                    x = found[0]
        cos, sin = _dot(parent_axes[:, 0], x), _dot(parent_axes[:, 1], x)
        offset = _angle(cos, sin)
        if offset is not None:
            turn = None
        elif turn is None:  # x stays, its parent's turned: the angle between them, over their common root
            turn = _turn(cos, sin)
        frame = Frame(relation, sp.Matrix.hstack(x, _cross(z, x), z), origin, sign, offset, length, turn)
        frames.append(frame)

    chain, order = family.identify(tuple(b.parent for b in linkage.bodies), tuple(f.relation for f in frames))
    return Reframed(reduced, chain, order, base, frames, breaks, offsets)


def _vector_text(vector: sp.Matrix) -> str:
    return "[" + ", ".join(_text(v) for v in vector) + "]"


def _text(value: sp.Expr) -> str:
    value = sp.sympify(value)
    return f"{float(value):.6g}" if value.is_number else plain_text(value)


#: Numerators and denominators past this are an angle's rational rotation, not a number anyone wrote.
LONG_NUMBER = 10**12


def _long(number: sp.Rational) -> bool:
    return abs(number.p) > LONG_NUMBER or number.q > LONG_NUMBER


#: A long fraction this small, over a denominator no decimal or spec fraction has, is the rounding of rational
#: rotations that cancel in exact arithmetic (two locks at 45 deg are one quarter turn, within 1e-16 rad; the
#: rotations' denominators have some 18 digits besides 2s and 5s): no term a reader wrote. A spec's own small
#: value (an inertia of 5e-16, a decimal over 2s and 5s, or a fraction over at most 9 digits) is kept.
ROUNDING = 1e-14
_SPEC_DENOMINATOR = 10**9


def _decimal(number: sp.Rational) -> sp.Expr:
    return sp.Integer(0) if abs(number) < ROUNDING and _rotation_denominator(int(number.q)) else sp.Float(number, 9)


def _rotation_denominator(q: int) -> bool:
    """Whether q, without its factors 2 and 5, is larger than any spec's fraction or decimal makes it."""
    for prime in (2, 5):
        while q % prime == 0:
            q //= prime
    return q > _SPEC_DENOMINATOR


def plain_text(value: sp.Expr, factored: bool = False) -> str:
    """A reduced parameter or a left-out term for a reader, in sympy's str form - except the long fractions
    a rotation by an angle that is no quarter turn leaves (rz's rational one, within 1e-16 rad), which are
    shown as the nine-digit decimals they stand for: 0.25*L_4, not 145744576428100647*L_4/582978305712402610,
    and those that are the rotations' rounding (below ROUNDING) as nothing.
    A quotient is first written over its denominator's own factors (the long common factor divided out), so
    that the decimals are the coefficients a reader can check, not the common denominator's digits."""
    if any(_long(number) for number in value.atoms(sp.Rational)):
        numerator, denominator = sp.fraction(sp.cancel(value))
        scale, rest = sp.factor_terms(denominator).as_coeff_Mul()
        value = sp.expand(numerator / scale)
        value = value.xreplace({n: _decimal(n) for n in value.atoms(sp.Rational) if _long(n)}) / rest
    return sp.sstr(sp.factor_terms(value) if factored else value, full_prec=False)


# ---------------------------------------------------------------------------------------------------
# The family form, and the model with what the family leaves out removed
# ---------------------------------------------------------------------------------------------------


@dataclass
class Inertial:
    """A body's mass, first moment and inertia about its family frame's origin, in that frame's axes."""

    mass: sp.Expr
    moment: sp.Matrix
    inertia: sp.Matrix


@dataclass
class FamilyForm:
    """A reframed linkage with everything the family leaves out removed, and what that was."""

    reframed: Reframed
    inertials: list[Inertial]  # per reduced joint, the family's (idealised) quantities
    left_out: list[str]  # offsets along axes, COGs off the link line, products of inertia
    exact: bool  # whether the idealised quantities are polynomials (an exact proof is possible)
    unseen: list[str] = field(default_factory=list)  # dropped too, but the dynamics never see them
    folded: list[str] = field(default_factory=list)  # what the family has a place for after all: a base rotor

    @property
    def parameters(self) -> dict[str, sp.Expr]:
        """The family chain's parameters as expressions in the model's (or numbers)."""
        out: dict[str, sp.Expr] = {}
        rf = self.reframed
        has_children = {b.parent for b in rf.reduced.linkage.bodies}
        for k, (frame, q) in enumerate(zip(rf.frames, self.inertials), start=1):
            j = rf.order[k - 1]
            if k in has_children:
                out[f"L_{j}"] = frame.length
            out[f"m_{j}"] = q.mass
            out[f"Lcog{j}"] = sp.cancel(q.moment[0] / q.mass) if not is_zero(q.mass) else ZERO
            if not is_zero(q.mass):
                about_cog = q.inertia - ((q.moment.T * q.moment)[0, 0] * E - q.moment * q.moment.T) / q.mass
            else:
                about_cog = q.inertia
            for name, c in (("xx", 0), ("yy", 1), ("zz", 2)):
                if not is_zero(about_cog[c, c]):
                    out[f"I{name}{j}"] = sp.cancel(about_cog[c, c])
        return dict(sorted(out.items(), key=lambda kv: (int("".join(ch for ch in kv[0] if ch.isdigit())), kv[0])))


def family_form(reframed: Reframed) -> FamilyForm:
    """Every body's quantities in its family frame, and the family's (idealised) version of them."""
    linkage = reframed.reduced.linkage
    world = _world(linkage)
    name = lambda k: reframed.reduced.joints[k - 1]
    left_out = [
        f"joint {name(k)} sits {_text(d)} along its own axis from where its parent's link arrives"
        for k, d in reframed.offsets
    ]
    inertials: list[Inertial] = []
    unseen: list[str] = []
    folded: list[str] = []
    exact = True
    for body, frame, (axes, origin) in zip(linkage.bodies, reframed.frames, world):
        turn = frame.axes.T * axes
        s = (frame.axes.T * (origin - frame.origin)).applyfunc(sp.expand)
        m = sp.expand(body.mass)
        h_model = turn * sp.Matrix(body.moment)
        h = (h_model + m * s).applyfunc(sp.expand)
        j = _shift_inertia(turn * body.inertia_matrix() * turn.T, m, h_model, s).applyfunc(sp.expand)
        # A body on the base turns about one fixed axis (its z): neither its COG along that axis nor its
        # products of inertia enter the dynamics, so the family leaves out nothing there (the idealised
        # model drops them all the same, and the proof runs against the model itself).
        on_base = body.parent == 0
        off_line = [(a, c) for a, c in (("y", 1), ("z", 2)) if not is_zero(h[c]) and not (on_base and a == "z")]
        if off_line:
            left_out.append(
                f"link {name(body.index)}'s COG is off its link line by "
                + ", ".join(f"{a} {_text(h[c] / m)}" for a, c in off_line)
            )
        if on_base and not is_zero(h[2]):
            unseen.append(f"link {name(body.index)}'s COG sits {_text(h[2] / m)} along the fixed axis it turns about")
        products = [
            (label, sp.cancel(j[r, c] + h[r] * h[c] / m) if not is_zero(m) else j[r, c])
            for label, (r, c) in (("xy", (0, 1)), ("xz", (0, 2)), ("yz", (1, 2)))
        ]
        products = [(label, v) for label, v in products if not is_zero(sp.numer(sp.together(v)))]
        if products:
            (unseen if on_base else left_out).append(
                f"link {name(body.index)}'s inertia about its COG has products "
                + ", ".join(f"I{label} {_text(v)}" for label, v in products)
                + (" (it turns about a fixed axis)" if on_base else "")
            )
        if not is_zero(body.rotor) and on_base and not is_zero(_zz_about_cog(m, h, j)):
            # The body on the base turns with its joint alone, about the joint's fixed axis (its z): the rotor's
            # Ia qdd on that joint is the torque an Izz about that axis adds, so Ia joins the link's Izz exactly
            # (the proof checks it: the model, rotor and all, against the family chain). A point mass has no
            # Izz in the family chain to take it.
            j = (j + sp.diag(0, 0, body.rotor)).applyfunc(sp.expand)
            family_link = reframed.order[body.index - 1]
            folded.append(
                f"joint {name(body.index)}'s rotor inertia {_text(body.rotor)} is in Izz{family_link}:"
                f" link {name(body.index)} turns with that joint alone, about its fixed axis"
            )
        elif not is_zero(body.rotor):
            left_out.append(f"joint {name(body.index)}'s drive has a rotor inertia {_text(body.rotor)}")
        if is_zero(h[1]) and is_zero(h[2]) and not products:
            inertials.append(Inertial(m, h, j))
            continue
        shift = sp.Matrix([h[1] ** 2 + h[2] ** 2, h[2] ** 2, h[1] ** 2])
        diagonal = [j[c, c] - (sp.cancel(shift[c] / m) if not is_zero(shift[c]) else ZERO) for c in range(3)]
        exact &= all(sp.denom(sp.together(v)).is_number for v in diagonal)
        inertials.append(Inertial(m, sp.Matrix([h[0], 0, 0]), sp.diag(*[sp.expand(v) for v in diagonal])))
    exact &= all(f.offset is not None for f in reframed.frames)
    return FamilyForm(reframed, inertials, left_out, exact, unseen, folded)


def _zz_about_cog(mass: sp.Expr, moment: sp.Matrix, inertia: sp.Matrix) -> sp.Expr:
    """A body's moment of inertia about the z axis through its COG, from its mass, first moment and inertia
    about its frame's origin."""
    return inertia[2, 2] - (sp.cancel((moment[0] ** 2 + moment[1] ** 2) / mass) if not is_zero(mass) else ZERO)


def family_linkage(form: FamilyForm, parameters: Sequence[sp.Symbol]) -> Linkage:
    """The family chain (family numbering, the family's frames) carrying the model's idealised quantities."""
    rf = form.reframed
    bodies = []
    for k, (body, frame, q) in enumerate(zip(rf.reduced.linkage.bodies, rf.frames, form.inertials), start=1):
        parent = body.parent
        bodies.append(
            Body(
                index=rf.order[k - 1],
                parent=rf.order[parent - 1] if parent else 0,
                rotation=RELATION_ROTATION[frame.relation],
                axis=1,
                translation=(rf.frames[parent - 1].length, ZERO, ZERO) if parent else (ZERO, ZERO, ZERO),
                mass=q.mass,
                moment=tuple(q.moment),
                inertia=_tensor(q.inertia),
                cog=(sp.cancel(q.moment[0] / q.mass) if not is_zero(q.mass) else ZERO, ZERO, ZERO),
            )
        )
    bodies.sort(key=lambda b: b.index)
    return Linkage(rf.chain.name, tuple(bodies), tuple(parameters))


def idealised_model(form: FamilyForm) -> Linkage:
    """The reduced model in its own frames and angles, with what the family leaves out removed."""
    rf = form.reframed
    linkage = rf.reduced.linkage
    world = _world(linkage)
    ideal_origin: list[sp.Matrix] = []
    model_origin: list[sp.Matrix] = []
    bodies = []
    for body, frame, q, (axes, origin) in zip(linkage.bodies, rf.frames, form.inertials, world):
        z = frame.axes[:, 2]
        delta = _dot(origin - frame.origin, z)  # where the model's origin sits on the axis
        if body.parent:  # the family's place for this joint: the end of its parent's link, no offset along it
            parent = rf.frames[body.parent - 1]
            entry = (ideal_origin[body.parent - 1] + parent.axes[:, 0] * parent.length).applyfunc(sp.expand)
        else:
            entry = frame.origin
        ideal_origin.append(entry)
        here = (entry + z * delta).applyfunc(sp.expand)
        model_origin.append(here)
        if body.parent:
            parent_axes = world[body.parent - 1][0]
            translation = (parent_axes.T * (here - model_origin[body.parent - 1])).applyfunc(sp.expand)
        else:
            translation = sp.Matrix(body.translation)
        turn = frame.axes.T * axes  # model axes -> family axes
        s = (frame.axes.T * z * delta).applyfunc(sp.expand)  # the model's origin from the family's
        h_family = q.moment
        inertia = _shift_inertia(q.inertia, q.mass, h_family, -s)
        moment = turn.T * (h_family - q.mass * s)
        bodies.append(
            replace(
                body,
                translation=tuple(sp.expand(v) for v in translation),
                mass=q.mass,
                moment=tuple(sp.expand(v) for v in moment),
                inertia=_tensor(turn.T * inertia * turn),
                rotor=ZERO,  # the family has no rotors
            )
        )
    return Linkage(linkage.name, tuple(bodies), linkage.parameters)


# ---------------------------------------------------------------------------------------------------
# 3. The proof
# ---------------------------------------------------------------------------------------------------


def _substitute_angles(tp: TrigPoly, angle_of: Sequence[tuple[int, int, int]]) -> TrigPoly:
    """tp in family angles -> model angles: angle j becomes sign * theta_k + quarter * 90 deg, angle_of[j] =
    (k, sign, quarter), all 0-based; exact for quarter turns."""
    out: dict = {}
    n = tp.nangles
    for (kind, freq, mono), c in tp.terms.items():
        new = [0] * n
        quarter = 0
        for j, f in enumerate(freq):
            if f:
                k, sign, q = angle_of[j]
                new[k] += sign * f
                quarter += f * q
        # cos(x + Q pi/2), sin(x + Q pi/2)
        quarter %= 4
        if kind == COS:
            kind2, factor = [(COS, 1), (SIN, -1), (COS, -1), (SIN, 1)][quarter]
        else:
            kind2, factor = [(SIN, 1), (COS, 1), (SIN, -1), (COS, -1)][quarter]
        kind3, freq3, sign3 = _normalise(kind2, tuple(new))
        if sign3:
            key = (kind3, freq3, mono)
            out[key] = out.get(key, 0) + c * factor * sign3
    return TrigPoly(out, n, tp.nparams)


def mapped_family(form: FamilyForm, raw_family: RawDynamics, n: int) -> RawDynamics:
    """The family chain's matrices in the model's joints, angles, axis directions and base frame."""
    rf = form.reframed
    inverse = {j: k for k, j in enumerate(rf.order, start=1)}
    angle_of = [
        (inverse[j] - 1, rf.frames[inverse[j] - 1].sign, int(rf.frames[inverse[j] - 1].offset // 90))
        for j in range(1, n + 1)
    ]
    sub = lambda tp: _substitute_angles(tp, angle_of)
    sign = [rf.frames[k].sign for k in range(n)]
    fam = [o - 1 for o in rf.order]  # family index of model joint k (0-based)
    pairs = list(combinations(range(n), 2))
    pair_index = {p: i for i, p in enumerate(pairs)}
    flip = lambda tp, s: tp if s == 1 else -tp
    M = tuple(tuple(flip(sub(raw_family.M[fam[a]][fam[b]]), sign[a] * sign[b]) for b in range(n)) for a in range(n))
    C = tuple(tuple(flip(sub(raw_family.C[fam[a]][fam[b]]), sign[a]) for b in range(n)) for a in range(n))
    B = tuple(
        tuple(
            flip(
                sub(raw_family.B[fam[a]][pair_index[tuple(sorted((fam[l1], fam[l2])))]]), sign[a] * sign[l1] * sign[l2]
            )
            for l1, l2 in pairs
        )
        for a in range(n)
    )
    G = {}
    for w, axis in enumerate("xyz"):
        column = []
        for a in range(n):
            total = TrigPoly.zero(n, raw_family.M[0][0].nparams)
            for v, family_axis in enumerate("xyz"):
                weight = rf.base[w, v]
                if weight != 0:
                    total = total + sub(raw_family.G[family_axis][fam[a]]).scale(Fraction(int(weight.p), int(weight.q)))
            column.append(flip(total, sign[a]))
        G[axis] = tuple(column)
    return RawDynamics(raw_family.parameters, M, G, C, B)


def _differences(a: RawDynamics, b: RawDynamics) -> list[str]:
    """Entries where two exact derivations differ (names with model numbering, 1-based)."""
    found = []
    for name in ("M", "C", "B"):
        for i, (row_a, row_b) in enumerate(zip(getattr(a, name), getattr(b, name)), start=1):
            for j, (x, y) in enumerate(zip(row_a, row_b), start=1):
                if x != y:
                    found.append(f"{name}({i},{j})")
    for axis in "xyz":
        for i, (x, y) in enumerate(zip(a.G[axis], b.G[axis]), start=1):
            if x != y:
                found.append(f"G_{axis}({i})")
    return found


def evaluate(tp: TrigPoly, angles: np.ndarray, parameters: np.ndarray) -> np.ndarray:
    """A TrigPoly at many states: angles (count x n), parameters (count x p)."""
    total = np.zeros(len(angles))
    for (kind, freq, mono), c in tp.terms.items():
        phase = angles @ np.array(freq, dtype=float)
        trig = np.cos(phase) if kind == COS else np.sin(phase)
        total += float(c) * np.prod(parameters ** np.array(mono, dtype=float), axis=1) * trig
    return total


def torques(
    raw: RawDynamics,
    angles: np.ndarray,
    rates: np.ndarray,
    accelerations: np.ndarray,
    gravity: np.ndarray,
    parameters: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(M, tau) at every state from a derivation; each argument has one row per state (parameters: count x p,
    as evaluate reads them)."""
    n = len(raw.M)
    M = np.array([[evaluate(raw.M[i][j], angles, parameters) for j in range(n)] for i in range(n)]).transpose(2, 0, 1)
    tau = np.einsum("kij,kj->ki", M, accelerations)
    for i in range(n):
        for j in range(n):
            tau[:, i] += evaluate(raw.C[i][j], angles, parameters) * rates[:, j] ** 2
        for col, (a, b) in enumerate(combinations(range(n), 2)):
            tau[:, i] += evaluate(raw.B[i][col], angles, parameters) * rates[:, a] * rates[:, b]
        for w, axis in enumerate("xyz"):
            tau[:, i] += evaluate(raw.G[axis][i], angles, parameters) * gravity[:, w]
    return M, tau


def relative_difference(
    a: tuple[np.ndarray, np.ndarray], reference: tuple[np.ndarray, np.ndarray]
) -> tuple[float, float]:
    """Largest |a - reference| over the largest |reference| (the model's, where a size is the model's), for M
    and for tau."""
    out = []
    for x, y in zip(a, reference):
        scale = float(np.max(np.abs(y))) or 1.0
        out.append(float(np.max(np.abs(x - y))) / scale)
    return out[0], out[1]


def random_values(parameters: Sequence[sp.Symbol], count: int, rng: np.random.Generator) -> np.ndarray:
    """Plausible numbers for symbolic parameters: lengths and masses positive, inertias small, others +-0.5."""
    columns = []
    for p in parameters:
        name = p.name
        if name.startswith(("L_", "Lcog", "m_")):
            columns.append(rng.uniform(0.3, 1.5, count))
        elif name.startswith("I") and name[1:3] in ("xx", "yy", "zz"):
            columns.append(rng.uniform(0.01, 0.2, count))
        else:
            columns.append(rng.uniform(-0.05, 0.05, count) if name.startswith("I") else rng.uniform(-0.5, 0.5, count))
    return np.array(columns).T if columns else np.zeros((count, 0))


def family_in_model(
    form: FamilyForm,
    family_raw: RawDynamics,
    angles: np.ndarray,
    rates: np.ndarray,
    accelerations: np.ndarray,
    gravity: np.ndarray,
    values: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(M, tau) of the family chain at model states: its joints, angles, directions and base frame mapped."""
    rf = form.reframed
    n = len(rf.frames)
    where = [rf.order[k] - 1 for k in range(n)]  # family index of model joint k
    signs = np.array([f.sign for f in rf.frames], dtype=float)
    offsets = np.array([math.radians(float(f.offset or 0)) for f in rf.frames])
    fam = lambda a: np.zeros_like(a)
    fam_angles, fam_rates, fam_acc = fam(angles), fam(rates), fam(accelerations)
    fam_angles[:, where] = signs * angles + offsets
    fam_rates[:, where] = signs * rates
    fam_acc[:, where] = signs * accelerations
    base = np.array(rf.base.tolist(), dtype=float)
    mass, tau = torques(family_raw, fam_angles, fam_rates, fam_acc, gravity @ base, values)  # base^T g
    return mass[:, where][:, :, where] * np.outer(signs, signs), tau[:, where] * signs


#: Where the proof is numerical, the largest relative difference (in M and tau, at random states) that is
#: still equality: what floating-point arithmetic leaves of an exact identity.
NUMERIC_TOLERANCE = 1e-9


@dataclass
class Verdict:
    form: FamilyForm
    reduces: bool  # the model (or, with ideal, the idealised model) is the family chain
    exact: bool  # proven with exact arithmetic (else numerically only)
    differing: list[str]  # entries that differ (exact comparison)
    numeric: float  # largest relative difference, model vs family, at random states (M and tau)
    neglected: tuple[float, float]  # what ideal leaves out, relative size in M and tau
    numeric_because: str = "a zero-angle offset is no quarter turn"
    # form.left_out, proven to change none of M, C, B and G (exactly, or within NUMERIC_TOLERANCE where the
    # proof is numerical): an offset along parallel axes, a COG along them, Ixz and Iyz in an all-parallel
    # chain. The family has no words for them, but they are not held against it (nor left out by ideal).
    no_effect: bool = False

    @property
    def left_out(self) -> list[str]:
        """What the family has no place for and the dynamics do see (what ideal leaves out, of size neglected)."""
        return [] if self.no_effect else self.form.left_out

    @property
    def without_effect(self) -> list[str]:
        """What the family has no place for, but the dynamics are the same without."""
        return self.form.left_out if self.no_effect else []


def numeric_instance(reduced: Reduced, seed: int) -> tuple[Reduced, dict[sp.Symbol, sp.Rational]]:
    """The reduced linkage with random rational numbers for its parameters, and those numbers: where the
    family's idealised quantities of a symbolic model are fractions (a COG off the line left out), the proof
    runs on numbers."""
    rng = np.random.default_rng(seed + 1)
    row = random_values(reduced.linkage.parameters, 1, rng)[0]
    numbers = {p: sp.Rational(Fraction(format(float(v), ".6f"))) for p, v in zip(reduced.linkage.parameters, row)}
    bodies = tuple(substituted(b, numbers) for b in reduced.linkage.bodies)
    return replace(reduced, linkage=Linkage(reduced.linkage.name, bodies, ())), numbers


def _on_numbers(reframed: Reframed, instance: Reduced, numbers: Mapping[sp.Symbol, sp.Expr]) -> Reframed:
    """The symbolic model's frames, with the numbers of `instance` put in: the frames (and so the mapping)
    printed are the ones the proof on numbers checks. Re-framing the numbers afresh would not do: with numbers,
    a last link's x turns toward its COG, which in symbols carrying a rotation's long fractions stays put
    (`_written`), and a length whose draw is negative flips the frame a symbol keeps; the proof would check a
    mapping other than the one printed. A frame turned by an angle of the parameters (and every frame below
    it) has roots of the numbers in its axes: it becomes the rational rotation of its parent's at that angle
    (within 1e-16 rad, as for a model with numbers), its length the nearest double's fraction."""
    put = lambda m: m.xreplace(numbers).applyfunc(sp.expand)
    rational = lambda m: all(sp.sympify(v).is_Rational for v in m)
    base = put(reframed.base)
    frames: list[Frame] = []
    for body, f in zip(reframed.reduced.linkage.bodies, reframed.frames):
        axes, length = put(f.axes), sp.expand(sp.sympify(f.length).xreplace(numbers))
        parent = base if body.parent == 0 else frames[body.parent - 1].axes * _matrix(RELATION_ROTATION[f.relation])
        if not rational(axes) or not sp.sympify(length).is_Rational:
            z = parent[:, 2]
            x, _ = _numeric_direction(axes[:, 0], z, parent[:, 0])
            axes = sp.Matrix.hstack(x, _cross(z, x), z)
            length = sp.Rational(Fraction(float(length)))
        # a turn by the parameters (of this frame, or of its parent: a symbolic angle between them) as numbers
        offset = (
            f.offset if f.offset is not None else _angle(_dot(parent[:, 0], axes[:, 0]), _dot(parent[:, 1], axes[:, 0]))
        )
        frames.append(replace(f, axes=axes, origin=put(f.origin), length=length, offset=offset, turn=None))
    offsets = [(k, sp.expand(sp.sympify(d).xreplace(numbers))) for k, d in reframed.offsets]
    offsets = [(k, d if d.is_Rational else sp.Rational(Fraction(float(d)))) for k, d in offsets]
    return replace(reframed, reduced=instance, base=base, frames=frames, offsets=offsets)


def prove(reduced: Reduced, ideal: bool, states: int = 20, seed: int = 0) -> Verdict:
    """Re-frame, idealise, derive both sides and compare (see the module docstring)."""
    form = family_form(reframe(reduced))
    if not form.exact:
        described = form  # the words come from the symbolic model, the proof from numbers for it, in its frames
        instance, numbers = numeric_instance(reduced, seed)
        verdict = _prove(instance, _form_on_numbers(described, instance, numbers), ideal, states, seed)
        verdict.form, verdict.exact = described, False
        if verdict.left_out:  # sized over several draws of numbers, as symbols are sized over random values
            verdict.neglected = _sizes_on_numbers(reduced, described, states, seed)
        verdict.numeric_because = (
            "a zero-angle offset depends on the parameters; on numbers for them"
            if _turned(described)
            else "the family's version of a COG off its line is a fraction of the parameters; on numbers for them"
        )
        return verdict
    return _prove(reduced, form, ideal, states, seed)


def _turned(form: FamilyForm) -> bool:
    """Whether a family frame turns by an angle that depends on the parameters."""
    return any(f.turn is not None for f in form.reframed.frames)


def _form_on_numbers(described: FamilyForm, instance: Reduced, numbers: Mapping[sp.Symbol, sp.Expr]) -> FamilyForm:
    """The family form the proof on numbers checks: the symbolic model's frames with the numbers put in."""
    return family_form(_on_numbers(described.reframed, instance, numbers))


#: Where the proof runs on numbers for a symbolic model's parameters, what the family leaves out is sized over
#: this many draws of them (the first the proof's), as it is over random values of the symbols otherwise.
SIZING_DRAWS = 4


def _random_states(rng: np.random.Generator, states: int, n: int) -> tuple[np.ndarray, ...]:
    """Angles in (-pi, pi), rates and accelerations in (-2, 2), and a gravity vector, for each state."""
    angles = rng.uniform(-math.pi, math.pi, (states, n))
    rates, accelerations = rng.uniform(-2, 2, (states, n)), rng.uniform(-2, 2, (states, n))
    return angles, rates, accelerations, rng.normal(size=(states, 3))


def _sizes_on_numbers(reduced: Reduced, described: FamilyForm, states: int, seed: int) -> tuple[float, float]:
    """What the family leaves out of a symbolic model, relative in M and tau: the model against its idealised
    self (what the printed mapping is proven to be) in the printed frames, at random states, each draw of
    numbers for the parameters at states of its own."""
    model_side, ideal_side = [], []
    for draw in range(SIZING_DRAWS):
        instance, numbers = numeric_instance(reduced, seed + draw)
        form = _form_on_numbers(described, instance, numbers)
        n = instance.linkage.numlinks
        state = _random_states(np.random.default_rng(seed + draw), states, n)
        for raw, side in ((derive_raw(instance.linkage), model_side), (derive_raw(idealised_model(form)), ideal_side)):
            side.append(torques(raw, *state, np.zeros((states, 0))))
    pooled = lambda side: (np.concatenate([m for m, _ in side]), np.concatenate([t for _, t in side]))
    return relative_difference(pooled(ideal_side), pooled(model_side))  # of the model's M and tau


def _prove(reduced: Reduced, form: FamilyForm, ideal: bool, states: int, seed: int) -> Verdict:
    model = reduced.linkage
    ideal_model = idealised_model(form)
    parameters = _parameters_of(ideal_model.bodies, model.parameters)
    ideal_model = Linkage(ideal_model.name, ideal_model.bodies, parameters)
    n = model.numlinks
    rng = np.random.default_rng(seed)
    angles, rates, accelerations, gravity = _random_states(rng, states, n)
    values = random_values(model.parameters, states, rng)
    original = derive_raw(model)
    ideal_raw = derive_raw(ideal_model)
    # idealising may drop parameters (an offset d_2 that is left out), never add one
    ideal_values = values[:, [model.parameters.index(p) for p in parameters]] if parameters else np.zeros((states, 0))
    # of the model's M and tau (over the idealised chain's, a model whose idealised self is small was 300 % off)
    neglected = relative_difference(
        torques(ideal_raw, angles, rates, accelerations, gravity, ideal_values),
        torques(original, angles, rates, accelerations, gravity, values),
    )
    # exact only where every turn is a signed permutation: the family's offsets, and each model frame's from
    # its family frame (a zero of 30 deg under a family frame at a quarter turn: a rational rotation within
    # 1e-16 rad, whose terms the family's match only to that rounding, 'entries differ' at a difference of 0)
    quarter = all(f.offset is not None and f.offset % 90 == 0 for f in form.reframed.frames) and all(
        is_signed_permutation((f.axes.T * axes).tolist()) for f, (axes, _) in zip(form.reframed.frames, _world(model))
    )
    exact = form.exact and quarter
    # Does what idealising drops change the dynamics? form.unseen never does (a body on the base), form.folded
    # must not (a base rotor moved into Izz), form.left_out may not (an offset along parallel axes): the model
    # against its idealised self, term by term where the proof is exact (the idealised model in the model's
    # monomial layout), else at the random states.
    dropped_differ: list[str] = []
    if exact and (form.unseen or form.left_out or form.folded):
        dropped_differ = _differences(
            original, derive_raw(Linkage(ideal_model.name, ideal_model.bodies, model.parameters))
        )
    no_effect = bool(form.left_out) and (not dropped_differ if exact else max(neglected) < NUMERIC_TOLERANCE)
    # what the family must equal: the model itself where what is left out changes nothing (idealising then
    # dropped only what the dynamics never see), else the idealised model
    seen = bool(form.left_out) and not no_effect
    target, target_values = (ideal_raw, ideal_values) if seen else (original, values)
    differing: list[str] = []
    if exact:
        differing = _differences(ideal_raw, mapped_family(form, derive_raw(family_linkage(form, parameters)), n))
        if not seen:  # the model is its idealised self: that is part of the proof
            differing += [d for d in dropped_differ if d not in differing]
    # numerically: the family chain in its own angles, as its equations would be used
    numeric = math.nan
    if form.exact or not parameters:
        family_raw = derive_raw(family_linkage(form, parameters))
        mapped = family_in_model(form, family_raw, angles, rates, accelerations, gravity, ideal_values)
        numeric = max(
            relative_difference(mapped, torques(target, angles, rates, accelerations, gravity, target_values))
        )
    clean = not form.reframed.breaks and (ideal or not seen)
    reduces = clean and (not differing if exact else (numeric == numeric and numeric < NUMERIC_TOLERANCE))
    return Verdict(form, reduces, exact, differing, numeric, neglected, no_effect=no_effect)
