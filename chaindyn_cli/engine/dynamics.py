"""Equations of motion of a joint tree in canonical trigonometric form (pure functions, spec -> TrigPolys).

Algorithm: link velocities are propagated outwards in each link's own frame (Craig's convention), as
Jacobians linear in the joint rates; the mass matrix is the sum of the links' kinetic-energy Hessians,
M = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i. Working in local frames keeps the frequencies low (theta_1
never enters M). C and B follow from M by Christoffel symbols, G_w from the potential energy; every
operation is exact arithmetic on TrigPoly, so no simplification step is needed for correctness.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import sympy as sp

from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import ChainSpec

Vec = list[TrigPoly]
Mat3 = list[list[int]]

# T(relation): constant rotation from the parent's frame to the child's frame before Rz(theta_child)
_IDENTITY: Mat3 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
_RX90: Mat3 = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
_RY90: Mat3 = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
RELATION_ROTATION: dict[str | None, Mat3] = {None: _IDENTITY, "par": _IDENTITY, "perp": _RX90, "perpz": _RY90}


@dataclass(frozen=True)
class RawDynamics:
    """Exact matrices, entries as TrigPoly over `parameters` (sympy symbols, in order)."""

    parameters: tuple[sp.Symbol, ...]
    M: tuple[tuple[TrigPoly, ...], ...]
    G: dict[str, tuple[TrigPoly, ...]]
    C: tuple[tuple[TrigPoly, ...], ...]
    B: tuple[tuple[TrigPoly, ...], ...]


def chain_parameters(spec: ChainSpec) -> tuple[sp.Symbol, ...]:
    """Every parameter symbol the chain's kinematics and inertia may use, in a fixed order."""
    params: list[sp.Symbol] = []
    for link in spec.links:
        i = link.index
        params.append(symbols.length(i))
        if link.cog == 0:
            params.append(symbols.cog_length(i))
        params.append(symbols.mass(i))
        if spec.inertia:
            params.extend(symbols.inertia(a, i) for a in ("xx", "yy", "zz"))
    return tuple(params)


class _Ring:
    """Builds TrigPolys for one chain (fixed numbers of angles and parameters)."""

    def __init__(self, nangles: int, params: tuple[sp.Symbol, ...]) -> None:
        self.n = nangles
        self.p = len(params)
        self.index = {s: k for k, s in enumerate(params)}

    def zero(self) -> TrigPoly:
        return TrigPoly.zero(self.n, self.p)

    def const(self, value: int | Fraction) -> TrigPoly:
        return TrigPoly.constant(value, self.n, self.p)

    def param(self, sym: sp.Symbol, scale: Fraction = Fraction(1)) -> TrigPoly:
        return TrigPoly.parameter(self.index[sym], self.n, self.p, scale)

    def cos(self, angle: int) -> TrigPoly:
        return TrigPoly.trig(COS, angle, self.n, self.p)

    def sin(self, angle: int) -> TrigPoly:
        return TrigPoly.trig(SIN, angle, self.n, self.p)


def _const_times(matrix: Mat3, vec: Vec, ring: _Ring) -> Vec:
    out = []
    for row in matrix:
        acc = ring.zero()
        for a, v in zip(row, vec):
            if a:
                acc = acc + (v if a == 1 else -v)
        out.append(acc)
    return out


def _rz_transpose_times(angle: int, vec: Vec, ring: _Ring) -> Vec:
    """Rz(theta)^T v: express a vector of the rotated-from frame in the rotated frame."""
    c, s = ring.cos(angle), ring.sin(angle)
    x, y, z = vec
    return [c * x + s * y, c * y - s * x, z]


def _transpose(matrix: Mat3) -> Mat3:
    return [list(col) for col in zip(*matrix)]


def _cross_x(w: Vec, length: TrigPoly) -> Vec:
    """w x [length, 0, 0]."""
    return [TrigPoly.zero(length.nangles, length.nparams), w[2] * length, -(w[1] * length)]


def cog_offset(spec: ChainSpec, index: int, ring: _Ring) -> TrigPoly:
    link = spec.links[index - 1]
    if link.cog == 0:
        return ring.param(symbols.cog_length(index))
    return ring.param(symbols.length(index), link.cog)


def derive_raw(spec: ChainSpec) -> RawDynamics:
    """M, G_x, G_y, G_z, C and B of a chain, exactly."""
    n = spec.numlinks
    params = chain_parameters(spec)
    ring = _Ring(n, params)

    # Jacobians in each link's own frame: omega_i = Jw[i] qd, velocity of the COG = Jv[i] qd
    jw: list[list[Vec]] = []  # jw[i][j] = column j (a 3-vector)
    jo: list[list[Vec]] = []  # velocity of the frame origin
    jv: list[list[Vec]] = []
    for link in spec.links:
        i = link.index - 1
        t_transpose = _transpose(RELATION_ROTATION[link.relation])
        if link.parent == 0:
            w_cols = [[ring.zero(), ring.zero(), ring.zero()] for _ in range(n)]
            o_cols = [[ring.zero(), ring.zero(), ring.zero()] for _ in range(n)]
        else:
            p = link.parent - 1
            lp = ring.param(symbols.length(link.parent))
            w_cols, o_cols = [], []
            for j in range(n):
                w_parent = jw[p][j]
                o_parent = [a + b for a, b in zip(jo[p][j], _cross_x(w_parent, lp))]
                w_cols.append(_rz_transpose_times(i, _const_times(t_transpose, w_parent, ring), ring))
                o_cols.append(_rz_transpose_times(i, _const_times(t_transpose, o_parent, ring), ring))
        w_cols[i] = [w_cols[i][0], w_cols[i][1], w_cols[i][2] + ring.const(1)]
        lc = cog_offset(spec, link.index, ring)
        v_cols = [[a + b for a, b in zip(o_cols[j], _cross_x(w_cols[j], lc))] for j in range(n)]
        jw.append(w_cols)
        jo.append(o_cols)
        jv.append(v_cols)

    mass_matrix = [[ring.zero() for _ in range(n)] for _ in range(n)]
    for link in spec.links:
        i = link.index - 1
        m = ring.param(symbols.mass(link.index))
        inertias = [ring.param(symbols.inertia(a, link.index)) for a in ("xx", "yy", "zz")] if spec.inertia else None
        for j in range(n):
            for k in range(j, n):
                vv = sum((a * b for a, b in zip(jv[i][j], jv[i][k])), ring.zero())
                entry = m * vv
                if inertias is not None:
                    entry = entry + sum(
                        (inertia * a * b for inertia, a, b in zip(inertias, jw[i][j], jw[i][k])), ring.zero()
                    )
                mass_matrix[j][k] = mass_matrix[j][k] + entry
    for j in range(n):
        for k in range(j):
            mass_matrix[j][k] = mass_matrix[k][j]

    gravity = _gravity_vectors(spec, ring)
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
    return RawDynamics(params, as_tuple(mass_matrix), gravity, as_tuple(centrifugal), as_tuple(coriolis))


def _gravity_vectors(spec: ChainSpec, ring: _Ring) -> dict[str, tuple[TrigPoly, ...]]:
    """G_w = d/dtheta of sum_j m_j (e_w . p_cog_j), positions in the base frame."""
    n = spec.numlinks
    rotations: list[list[Vec]] = []  # columns of R_0i
    origins: list[Vec] = []
    potential = [ring.zero(), ring.zero(), ring.zero()]
    for link in spec.links:
        i = link.index - 1
        t = RELATION_ROTATION[link.relation]
        if link.parent == 0:
            parent_cols = [[ring.const(1 if r == c else 0) for r in range(3)] for c in range(3)]
            origin = [ring.zero(), ring.zero(), ring.zero()]
        else:
            p = link.parent - 1
            parent_cols = rotations[p]
            lp = ring.param(symbols.length(link.parent))
            origin = [o + x * lp for o, x in zip(origins[p], parent_cols[0])]
        # R_0i = R_0p T Rz: column c of R_0p T is sum_r T[r][c] * parent column r
        pt_cols = []
        for c in range(3):
            col = [ring.zero(), ring.zero(), ring.zero()]
            for r in range(3):
                if t[r][c]:
                    col = [a + (b if t[r][c] == 1 else -b) for a, b in zip(col, parent_cols[r])]
            pt_cols.append(col)
        cs, sn = ring.cos(i), ring.sin(i)
        x_col = [cs * a + sn * b for a, b in zip(pt_cols[0], pt_cols[1])]
        y_col = [cs * b - sn * a for a, b in zip(pt_cols[0], pt_cols[1])]
        cols = [x_col, y_col, pt_cols[2]]
        rotations.append(cols)
        origins.append(origin)
        lc = cog_offset(spec, link.index, ring)
        m = ring.param(symbols.mass(link.index))
        for w in range(3):
            potential[w] = potential[w] + m * (origin[w] + cols[0][w] * lc)
    return {axis: tuple(potential[w].diff(j) for j in range(n)) for w, axis in enumerate(("x", "y", "z"))}
