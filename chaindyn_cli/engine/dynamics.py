"""Equations of motion of a joint tree in canonical trigonometric form (pure functions, linkage -> TrigPolys).

Algorithm: link velocities are propagated outwards in each link's own frame (Craig's convention), as
Jacobians linear in the joint rates: angular velocity Jw and velocity of the frame origin Jo. The mass matrix
is the sum of the links' kinetic-energy Hessians, written with the inertia about each frame's origin,

    M = sum_i m_i Jo_i^T Jo_i + Jo_i^T [Jw_i x h_i] + [Jw_i x h_i]^T Jo_i + Jw_i^T J_i Jw_i

(h_i = m_i c_i the first moment, J_i the inertia about the origin), which is linear in the standard inertial
parameters - the form the regressor needs - and equal, as a canonical TrigPoly, to the COG form. Working in
local frames keeps the frequencies low (theta_1 never enters M). C and B follow from M by Christoffel
symbols, G_w from the potential energy; every operation is exact arithmetic on TrigPoly, so no
simplification step is needed for correctness.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache
from itertools import combinations

import sympy as sp

from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly
from chaindyn_cli.model.linkage import Body, Linkage, Rotation, transpose, zero_turn

Vec = list[TrigPoly]


@dataclass(frozen=True)
class RawDynamics:
    """Exact matrices, entries as TrigPoly over `parameters` (sympy symbols, in order)."""

    parameters: tuple[sp.Symbol, ...]
    M: tuple[tuple[TrigPoly, ...], ...]
    G: dict[str, tuple[TrigPoly, ...]]
    C: tuple[tuple[TrigPoly, ...], ...]
    B: tuple[tuple[TrigPoly, ...], ...]


class _Ring:
    """Builds TrigPolys for one chain (fixed numbers of angles and parameters)."""

    def __init__(self, nangles: int, params: tuple[sp.Symbol, ...]) -> None:
        self.n = nangles
        self.params = params
        self.p = len(params)
        self._memo: dict[sp.Expr, TrigPoly] = {}

    def zero(self) -> TrigPoly:
        return TrigPoly.zero(self.n, self.p)

    def const(self, value: int | Fraction) -> TrigPoly:
        return TrigPoly.constant(value, self.n, self.p)

    def quantity(self, expr: sp.Expr) -> TrigPoly:
        """An angle-free polynomial in the parameters (rational coefficients) as a TrigPoly."""
        expr = sp.sympify(expr)
        if expr not in self._memo:
            zero = (0,) * self.n
            if expr.is_Number:
                rational = sp.Rational(expr)
                terms = {(COS, zero, (0,) * self.p): Fraction(rational.p, rational.q)} if rational else {}
            else:
                poly = sp.Poly(expr, *self.params, domain="QQ")
                terms = {(COS, zero, tuple(m)): Fraction(int(c.p), int(c.q)) for m, c in poly.terms()}
            self._memo[expr] = TrigPoly(terms, self.n, self.p)
        return self._memo[expr]

    def vector(self, exprs: tuple[sp.Expr, ...]) -> Vec:
        return [self.quantity(e) for e in exprs]

    def cos(self, angle: int) -> TrigPoly:
        return TrigPoly.trig(COS, angle, self.n, self.p)

    def sin(self, angle: int, sign: int = 1) -> TrigPoly:
        s = TrigPoly.trig(SIN, angle, self.n, self.p)
        return s if sign == 1 else -s


def _scaled(value: TrigPoly, factor: int | Fraction) -> TrigPoly:
    """factor * value; a signed permutation's entries cost only a negation."""
    return value if factor == 1 else -value if factor == -1 else value.scale(factor)


def _const_times(matrix: Rotation, vec: Vec, ring: _Ring) -> Vec:
    """A constant rotation times a vector (for a signed permutation: only additions and negations)."""
    out = []
    for row in matrix:
        acc = ring.zero()
        for a, v in zip(row, vec):
            if a:
                acc = acc + _scaled(v, a)
        out.append(acc)
    return out


def _rz_transpose_times(angle: int, axis: int, vec: Vec, ring: _Ring) -> Vec:
    """Rz(axis * theta)^T v: express a vector of the rotated-from frame in the rotated frame."""
    c, s = ring.cos(angle), ring.sin(angle, axis)
    x, y, z = vec
    return [c * x + s * y, c * y - s * x, z]


def _cross(a: Vec, b: Vec) -> Vec:
    """a x b, skipping products with a zero factor (most entries of the family's vectors are zero)."""

    def product(u: TrigPoly, v: TrigPoly) -> TrigPoly:
        return TrigPoly.zero(u.nangles, u.nparams) if u.is_zero() or v.is_zero() else u * v

    return [
        product(a[1], b[2]) - product(a[2], b[1]),
        product(a[2], b[0]) - product(a[0], b[2]),
        product(a[0], b[1]) - product(a[1], b[0]),
    ]


def _dot(a: Vec, b: Vec, ring: _Ring) -> TrigPoly:
    return sum((x * y for x, y in zip(a, b) if not (x.is_zero() or y.is_zero())), ring.zero())


def _into_frame(body: Body, vec: Vec, ring: _Ring) -> Vec:
    """A vector of the parent's frame in the frame of body (R^T v with R = rotation Rz(axis theta))."""
    return _rz_transpose_times(body.index - 1, body.axis, _const_times(transpose(body.rotation), vec, ring), ring)


def _jacobians(linkage: Linkage, ring: _Ring) -> tuple[list[list[Vec]], list[list[Vec]]]:
    """Per link, in its own frame: angular velocity and origin velocity, one column (3-vector) per joint."""
    n = linkage.numlinks
    jw: list[list[Vec]] = []
    jo: list[list[Vec]] = []
    for body in linkage.bodies:
        i = body.index - 1
        if body.parent == 0:
            w_cols = [[ring.zero(), ring.zero(), ring.zero()] for _ in range(n)]
            o_cols = [[ring.zero(), ring.zero(), ring.zero()] for _ in range(n)]
        else:
            p = body.parent - 1
            t = ring.vector(body.translation)
            w_cols, o_cols = [], []
            for j in range(n):
                w_parent = jw[p][j]
                o_parent = [a + b for a, b in zip(jo[p][j], _cross(w_parent, t))]
                w_cols.append(_into_frame(body, w_parent, ring))
                o_cols.append(_into_frame(body, o_parent, ring))
        w_cols[i] = [w_cols[i][0], w_cols[i][1], w_cols[i][2] + ring.const(body.axis)]
        jw.append(w_cols)
        jo.append(o_cols)
    return jw, jo


def _mass_matrix(linkage: Linkage, ring: _Ring) -> list[list[TrigPoly]]:
    n = linkage.numlinks
    jw, jo = _jacobians(linkage, ring)
    mass_matrix = [[ring.zero() for _ in range(n)] for _ in range(n)]
    for body in linkage.bodies:
        i = body.index - 1
        m = ring.quantity(body.mass)
        h = ring.vector(body.moment)
        inertia = [[ring.quantity(e) for e in row] for row in body.inertia_matrix().tolist()]
        has_moment = any(not x.is_zero() for x in h)
        has_inertia = any(not x.is_zero() for row in inertia for x in row)
        # the columns of joints that do not move link i are zero: skip them
        moving = [j for j in range(n) if any(not x.is_zero() for x in (*jw[i][j], *jo[i][j]))]
        w_cross_h = {j: _cross(jw[i][j], h) for j in moving} if has_moment else {}
        j_w = {j: [_dot(row, jw[i][j], ring) for row in inertia] for j in moving} if has_inertia else {}
        for a, j in enumerate(moving):
            for k in moving[a:]:
                entry = m * _dot(jo[i][j], jo[i][k], ring)
                if has_moment:
                    entry = entry + _dot(jo[i][j], w_cross_h[k], ring) + _dot(jo[i][k], w_cross_h[j], ring)
                if has_inertia:
                    entry = entry + _dot(jw[i][j], j_w[k], ring)
                mass_matrix[j][k] = mass_matrix[j][k] + entry
        if body.rotor != 0:  # the drive's rotor turns with joint i alone (its gyroscopic terms left out)
            mass_matrix[i][i] = mass_matrix[i][i] + ring.quantity(body.rotor)
    for j in range(n):
        for k in range(j):
            mass_matrix[j][k] = mass_matrix[k][j]
    return mass_matrix


def derive_raw(linkage: Linkage) -> RawDynamics:
    """M, G_x, G_y, G_z, C and B of a linkage, exactly. A zero angle that is no quarter turn is taken out of
    its frame's rotation into its joint's angle (psi_i = theta_i + axis_i zero_i, see linkage.zero_turn):
    the matrices are exact in psi, and are then written in theta by one linear map per frequency, which
    commutes with the derivatives in C and B and with the regressor's sums."""
    phases = [Fraction(0)] * linkage.numlinks
    bodies = []
    for body in linkage.bodies:
        split = zero_turn(body)
        if split is not None:
            phases[body.index - 1] = body.axis * split[1]
            body = replace(body, rotation=split[0], zero=Fraction(0))
        bodies.append(body)
    if not any(phases):
        return _derive_exact(linkage)
    raw = _derive_exact(Linkage(linkage.name, tuple(bodies), linkage.parameters))
    shift = lambda rows: tuple(tuple(_phase_shifted(entry, phases) for entry in row) for row in rows)
    gravity = {axis: tuple(_phase_shifted(entry, phases) for entry in column) for axis, column in raw.G.items()}
    return RawDynamics(raw.parameters, shift(raw.M), gravity, shift(raw.C), shift(raw.B))


def _phase_shifted(poly: TrigPoly, phases: list[Fraction]) -> TrigPoly:
    """poly at theta + phases (degrees): cos(k.theta + c) = cos c cos(k.theta) - sin c sin(k.theta), and
    sin(k.theta + c) = cos c sin(k.theta) + sin c cos(k.theta), with c = k.phases (see _cos_sin)."""
    out: dict[tuple[int, tuple[int, ...], tuple[int, ...]], Fraction] = defaultdict(Fraction)
    for (kind, freq, mono), coefficient in poly.terms.items():
        cos_c, sin_c = _cos_sin(sum((k * phase for k, phase in zip(freq, phases)), Fraction(0)))
        same, other = (COS, SIN) if kind == COS else (SIN, COS)
        if cos_c:
            out[(same, freq, mono)] += coefficient * cos_c
        if sin_c:
            out[(other, freq, mono)] += coefficient * sin_c * (-1 if kind == COS else 1)
    return TrigPoly(out, poly.nangles, poly.nparams)


#: Decimal places of an irrational cosine or sine of a phase: far below a double's resolution.
_DIGITS = 30


@lru_cache(maxsize=4096)
def _cos_sin(degrees: Fraction) -> tuple[Fraction, Fraction]:
    """cos and sin of a phase in degrees: exact where they are rational (0, +-1/2, +-1: Niven's theorem),
    else decimals of _DIGITS places (printed rounded, as numbers longer than a double holds are), all
    taken from one value per angle of the first octant by the exact symmetries (cos 135 = -sin 45 =
    -cos 45, sin 60 = cos 30). Each coefficient the shift makes is A cos c + B sin c with A, B exact, and
    such a sum is zero exactly only where tan c = -A/B is rational, at multiples of 45 degrees: there cos
    and sin are one number, so it is zero here too, and no remainder is left where exact arithmetic leaves
    nothing."""
    quarter, within = divmod(Fraction(degrees) % 360, 90)
    cos, sin = _first_octant(within) if within <= 45 else _first_octant(90 - within)[::-1]
    for _ in range(int(quarter)):  # a quarter turn: (cos, sin) -> (-sin, cos)
        cos, sin = -sin, cos
    return cos, sin


def _first_octant(degrees: Fraction) -> tuple[Fraction, Fraction]:
    if degrees == 0:
        return Fraction(1), Fraction(0)
    angle = sp.pi * sp.Rational(degrees.numerator, degrees.denominator) / 180
    near = lambda value: Fraction(int(sp.N(value * 10**_DIGITS, 45).round()), 10**_DIGITS)
    cos = near(sp.cos(angle))
    if degrees == 45:
        return cos, cos
    return cos, Fraction(1, 2) if degrees == 30 else near(sp.sin(angle))


def _derive_exact(linkage: Linkage) -> RawDynamics:
    n = linkage.numlinks
    ring = _Ring(n, linkage.parameters)
    mass_matrix = _mass_matrix(linkage, ring)
    gravity = _gravity_vectors(linkage, ring)
    centrifugal = [
        [mass_matrix[i][j].diff(j) - mass_matrix[j][j].diff(i).scale(Fraction(1, 2)) for j in range(n)]
        for i in range(n)
    ]
    pairs = list(combinations(range(n), 2))
    coriolis = [
        [mass_matrix[i][j].diff(k) + mass_matrix[i][k].diff(j) - mass_matrix[j][k].diff(i) for j, k in pairs]
        for i in range(n)
    ]
    as_tuple = lambda rows: tuple(tuple(r) for r in rows)
    return RawDynamics(linkage.parameters, as_tuple(mass_matrix), gravity, as_tuple(centrifugal), as_tuple(coriolis))


def _gravity_vectors(linkage: Linkage, ring: _Ring) -> dict[str, tuple[TrigPoly, ...]]:
    """G_w = d/dtheta of sum_j m_j (e_w . o_j) + e_w . (R_0j h_j), positions in the base frame."""
    n = linkage.numlinks
    rotations: list[list[Vec]] = []  # columns of R_0i
    origins: list[Vec] = []
    potential = [ring.zero(), ring.zero(), ring.zero()]
    for body in linkage.bodies:
        i = body.index - 1
        t = body.rotation
        if body.parent == 0:
            parent_cols = [[ring.const(1 if r == c else 0) for r in range(3)] for c in range(3)]
            parent_origin = [ring.zero(), ring.zero(), ring.zero()]
        else:
            parent_cols = rotations[body.parent - 1]
            parent_origin = origins[body.parent - 1]
        translation = ring.vector(body.translation)
        origin = list(parent_origin)
        for c in range(3):
            if not translation[c].is_zero():
                origin = [o + x * translation[c] for o, x in zip(origin, parent_cols[c])]
        # R_0i = R_0p T Rz: column c of R_0p T is sum_r T[r][c] * parent column r
        pt_cols = []
        for c in range(3):
            col = [ring.zero(), ring.zero(), ring.zero()]
            for r in range(3):
                if t[r][c]:
                    col = [a + _scaled(b, t[r][c]) for a, b in zip(col, parent_cols[r])]
            pt_cols.append(col)
        cs, sn = ring.cos(i), ring.sin(i, body.axis)
        x_col = [cs * a + sn * b for a, b in zip(pt_cols[0], pt_cols[1])]
        y_col = [cs * b - sn * a for a, b in zip(pt_cols[0], pt_cols[1])]
        cols = [x_col, y_col, pt_cols[2]]
        rotations.append(cols)
        origins.append(origin)
        m = ring.quantity(body.mass)
        h = ring.vector(body.moment)
        for w in range(3):
            potential[w] = potential[w] + m * origin[w]
            for c in range(3):
                if not h[c].is_zero():
                    potential[w] = potential[w] + cols[c][w] * h[c]
    return {axis: tuple(potential[w].diff(j) for j in range(n)) for w, axis in enumerate(("x", "y", "z"))}
