"""Customised recursive Newton-Euler (inverse dynamics) and composite-rigid-body mass matrix, built as
expression DAGs specialised to one linkage (as SYMORO does): every zero and one of the geometry and of
the inertia folds away as the graph is built, so the generated code does only the operations this chain
needs. Both recursions run in each link's own frame (Craig's convention):

Forward, from the base (w = angular velocity, wd its derivative, a = linear acceleration of the frame
origin; the base moves with a = +g, an upward acceleration, which is how gravity enters):

    a_i  = R_i^T (a_p + U_p t_i),           U = [wd]x + [w]x[w]x   (so U t = wd x t + w x (w x t))
    w_i  = R_i^T w_p + qd_i z_i,            wd_i = R_i^T wd_p + qdd_i z_i + (R_i^T w_p) x qd_i z_i
    F_i  = m_i a_i + U_i h_i,               h_i = m_i c_i   (first moment)
    N_i  = I_i wd_i + w_i x (I_i w_i) + c_i x F_i          (I_i about the COG, in frame i)

Backward, from the leaves: f_i = F_i + sum_c R_c f_c, n_i = N_i + sum_c (R_c n_c + t_c x R_c f_c),
tau_i = axis_i n_i.z. Here R_i = rotation_i Rz(axis_i theta_i) and t_i are the linkage's (model/linkage.py),
z_i carries the joint's axis sign.

Regressor (tau = Y pi, pi the standard parameters about each frame origin): the same forward pass, then for
each parameter the wrench of a unit of it alone (F = m a + U h, N = J wd + w x (J w) + h x a), carried to
the base like the backward pass above.

Mass matrix (CRBA): composite inertias (m, h, J about the origin) from the leaves, moved to the parent
frame by  h' = R h + m t,  J' = R J R^T + ...  (parallel axes, with the cancelling terms left out); column
j is the spatial force (axis_j z x h_j, axis_j J_j z) of a unit rate of joint j, carried up the tree.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from chaindyn_cli.engine.dag import Graph, SympyConverter
from chaindyn_cli.model.linkage import TENSOR_ENTRIES, Linkage, Rotation

Vec = list[int]
#: Positions of xx, xy, xz, yy, yz, zz in a row-major 3x3 tensor.
_SLOT = {rc: k for k, rc in enumerate(TENSOR_ENTRIES)}
#: The standard parameters' places: first moments in h, inertia entries in the tensor (TENSOR_ENTRIES order).
_MOMENTS = {"MX": 0, "MY": 1, "MZ": 2}
_TENSOR_SLOT = {"XX": 0, "XY": 1, "XZ": 2, "YY": 3, "YZ": 4, "ZZ": 5}


def _slot(r: int, c: int) -> int:
    return _SLOT[(r, c) if r <= c else (c, r)]


@dataclass(frozen=True)
class BodyNodes:
    """One body's geometry and inertia as graph nodes (0-based indices; parent -1 is the base)."""

    index: int
    parent: int
    rotation: Rotation
    axis: int
    sin: int  # sin(theta_i); the rotation applies the axis sign
    cos: int
    translation: Vec
    mass: int
    moment: Vec  # m c
    cog: Vec
    inertia: tuple[int, ...]  # about the COG: xx, xy, xz, yy, yz, zz
    rotor: int  # the joint's rotor inertia (reflected to it): tau_i gains rotor qdd_i, M_ii gains rotor


def centroidal_inertia(body_inertia: tuple[sp.Expr, ...], mass: sp.Expr, cog: tuple[sp.Expr, ...]) -> list[sp.Expr]:
    """The inertia about the COG from the linkage's inertia about the frame origin (parallel axes)."""
    c = sp.Matrix(cog)
    shift = mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
    return [sp.expand(value - shift[r, col]) for value, (r, col) in zip(body_inertia, TENSOR_ENTRIES)]


class ChainGraph:
    """A linkage's bodies in a graph, with the recursions over them."""

    def __init__(self, graph: Graph, linkage: Linkage, parameters: dict[sp.Symbol, int]) -> None:
        self.graph = graph
        self.linkage = linkage
        self.n = linkage.numlinks
        convert = SympyConverter(graph, parameters, ())
        self.bodies: list[BodyNodes] = []
        for body in linkage.bodies:
            i = body.index - 1
            sin, cos = graph.sincos(i)
            self.bodies.append(
                BodyNodes(
                    index=i,
                    parent=body.parent - 1,
                    rotation=body.rotation,
                    axis=body.axis,
                    sin=sin,
                    cos=cos,
                    translation=[convert(e) for e in body.translation],
                    mass=convert(body.mass),
                    moment=[convert(e) for e in body.moment],
                    cog=[convert(e) for e in body.cog],
                    inertia=tuple(convert(e) for e in centroidal_inertia(body.inertia, body.mass, body.cog)),
                    rotor=convert(body.rotor),
                )
            )
        self.children: dict[int, list[int]] = {}
        for b in self.bodies:
            self.children.setdefault(b.parent, []).append(b.index)

    # -- small vector algebra (every product with a zero folds away) --------------------------------
    def _add(self, a: Vec, b: Vec) -> Vec:
        return [self.graph.add(x, y) for x, y in zip(a, b)]

    def _scale(self, k: int, a: Vec) -> Vec:
        return [self.graph.mul(k, x) for x in a]

    def _cross(self, a: Vec, b: Vec) -> Vec:
        g = self.graph
        return [
            g.sub(g.mul(a[1], b[2]), g.mul(a[2], b[1])),
            g.sub(g.mul(a[2], b[0]), g.mul(a[0], b[2])),
            g.sub(g.mul(a[0], b[1]), g.mul(a[1], b[0])),
        ]

    def _signed(self, sign: int, node: int) -> int:
        return node if sign > 0 else self.graph.neg(node)

    def _scaled(self, factor: int | Fraction, node: int) -> int:
        """factor * node: a sign for +-1, a multiplication by a constant otherwise."""
        return self._signed(int(factor), node) if factor in (1, -1) else self.graph.mul(self.graph.const(factor), node)

    def _permute(self, matrix: Rotation, v: Vec, transposed: bool) -> Vec:
        """matrix v (or matrix^T v): for a signed permutation no arithmetic but signs; a constant rotation by an
        odd zero-angle offset (rational entries) costs its products."""
        out = []
        for i in range(3):
            row = [matrix[k][i] for k in range(3)] if transposed else list(matrix[i])
            out.append(self.graph.sum(self._scaled(row[k], v[k]) for k in range(3) if row[k]))
        return out

    def to_child(self, body: BodyNodes, v: Vec) -> Vec:
        """R^T v: a vector of the parent's frame in the body's frame."""
        g = self.graph
        u = self._permute(body.rotation, v, transposed=True)
        s = self._signed(body.axis, body.sin)
        c = body.cos
        return [g.add(g.mul(c, u[0]), g.mul(s, u[1])), g.sub(g.mul(c, u[1]), g.mul(s, u[0])), u[2]]

    def to_parent(self, body: BodyNodes, v: Vec) -> Vec:
        """R v: a vector of the body's frame in the parent's frame."""
        g = self.graph
        s = self._signed(body.axis, body.sin)
        c = body.cos
        r = [g.sub(g.mul(c, v[0]), g.mul(s, v[1])), g.add(g.mul(s, v[0]), g.mul(c, v[1])), v[2]]
        return self._permute(body.rotation, r, transposed=False)

    def _u_times(self, w: Vec, wd: Vec, v: Vec) -> Vec:
        """U v with U = [wd]x + [w]x[w]x, column by column over the non-zero entries of v."""
        g = self.graph
        total = [g.zero] * 3
        for j in range(3):
            if g.is_zero(v[j]):
                continue
            column = []
            for i in range(3):
                if i == j:
                    a, b = (k for k in range(3) if k != j)
                    column.append(g.neg(g.add(g.mul(w[a], w[a]), g.mul(w[b], w[b]))))
                else:
                    k = 3 - i - j
                    sign = 1 if (i, j) in ((1, 0), (2, 1), (0, 2)) else -1
                    column.append(g.add(g.mul(w[i], w[j]), self._signed(sign, wd[k])))
            total = self._add(total, self._scale(v[j], column))
        return total

    def _inertia_times(self, tensor: tuple[int, ...], v: Vec) -> Vec:
        g = self.graph
        return [g.sum(g.mul(tensor[_slot(r, c)], v[c]) for c in range(3)) for r in range(3)]

    def _gyroscopic(self, tensor: tuple[int, ...], w: Vec) -> Vec:
        """w x (I w); Euler's form (I_zz - I_yy) w_y w_z, ... when I is diagonal."""
        g = self.graph
        if all(g.is_zero(tensor[_slot(r, c)]) for r, c in ((0, 1), (0, 2), (1, 2))):
            diagonal = [tensor[_slot(k, k)] for k in range(3)]
            out = []
            for i in range(3):
                j, k = (i + 1) % 3, (i + 2) % 3
                out.append(g.mul(g.sub(diagonal[k], diagonal[j]), g.mul(w[j], w[k])))
            return out
        return self._cross(w, self._inertia_times(tensor, w))

    # -- inverse dynamics ---------------------------------------------------------------------------
    def _forward(
        self, b: BodyNodes, qd: Vec, qdd: Vec, w: dict[int, Vec], wd: dict[int, Vec], acc: dict[int, Vec]
    ) -> None:
        """Body b's angular velocity, its derivative and the acceleration of its origin, from its parent's."""
        g = self.graph
        p = b.parent
        origin = self._add(acc[p], self._u_times(w[p], wd[p], b.translation))
        acc[b.index] = self.to_child(b, origin)
        rate = self._signed(b.axis, qd[b.index])
        w_rotated = self.to_child(b, w[p])
        w[b.index] = [w_rotated[0], w_rotated[1], g.add(w_rotated[2], rate)]
        wd_rotated = self.to_child(b, wd[p])
        wd[b.index] = [
            g.add(wd_rotated[0], g.mul(w_rotated[1], rate)),
            g.sub(wd_rotated[1], g.mul(w_rotated[0], rate)),
            g.add(wd_rotated[2], self._signed(b.axis, qdd[b.index])),
        ]

    def inverse_dynamics(self, qd: Vec, qdd: Vec, gravity: Vec) -> Vec:
        """tau for joint rates qd, accelerations qdd and the base's upward acceleration g (node lists)."""
        g = self.graph
        zero = [g.zero] * 3
        w: dict[int, Vec] = {-1: zero}
        wd: dict[int, Vec] = {-1: zero}
        acc: dict[int, Vec] = {-1: list(gravity)}
        force: dict[int, Vec] = {}
        moment: dict[int, Vec] = {}
        for b in self.bodies:
            self._forward(b, qd, qdd, w, wd, acc)
            wi, wdi = w[b.index], wd[b.index]
            f = self._add(self._scale(b.mass, acc[b.index]), self._u_times(wi, wdi, b.moment))
            n = self._add(self._inertia_times(b.inertia, wdi), self._gyroscopic(b.inertia, wi))
            force[b.index] = f
            moment[b.index] = self._add(n, self._cross(b.cog, f))
        tau = [g.zero] * self.n
        for b in reversed(self.bodies):
            f, n = force[b.index], moment[b.index]
            tau[b.index] = g.add(self._signed(b.axis, n[2]), g.mul(b.rotor, qdd[b.index]))
            if b.parent >= 0:
                f_parent = self.to_parent(b, f)
                n_parent = self._add(self.to_parent(b, n), self._cross(b.translation, f_parent))
                force[b.parent] = self._add(force[b.parent], f_parent)
                moment[b.parent] = self._add(moment[b.parent], n_parent)
        return tau

    # -- energy --------------------------------------------------------------------------------------
    def potential_energy(self, gravity: Vec) -> int:
        """V(q) with G = dV/dq, zero at the base origin: sum_i m_i g.o_i + h_i.g_i, o_i the origin of frame i and
        g_i the base's upward acceleration g in frame i (both carried out from the base: g.o_i = g.o_p + g_p.t_i)."""
        g = self.graph
        up: dict[int, Vec] = {-1: list(gravity)}
        height: dict[int, int] = {-1: g.zero}  # g.o_i
        terms = []
        for b in self.bodies:
            p = b.parent
            height[b.index] = g.add(height[p], g.sum(g.mul(x, t) for x, t in zip(up[p], b.translation)))
            up[b.index] = self.to_child(b, up[p])
            terms.append(g.mul(b.mass, height[b.index]))
            terms.extend(g.mul(h, x) for h, x in zip(b.moment, up[b.index]))
        return g.sum(terms)

    # -- regressor -----------------------------------------------------------------------------------
    def regressor_columns(self, qd: Vec, qdd: Vec, gravity: Vec, columns: Sequence[tuple[int, str]]) -> list[Vec]:
        """The columns of Y (tau = Y pi) for standard parameters given as (body index, name in
        symbols.STANDARD_NAMES): the velocities and accelerations once, then per parameter the wrench a unit
        of it gives its body, about the frame origin (the linkage's bodies are not used, only its frames),

            m:  F = a,  N = 0;     h = e_k (MX, MY, MZ):  F = U e_k,  N = e_k x a;
            J = E_rc (XX .. ZZ):  F = 0,  N = J wd + w x (J w);   Ia (a rotor): tau_i = qdd_i alone,

        carried to the base through the ancestors (f' = R f, n' = R n + t x f'); tau_j = axis_j n_j.z."""
        g = self.graph
        zero = [g.zero] * 3
        w: dict[int, Vec] = {-1: zero}
        wd: dict[int, Vec] = {-1: zero}
        acc: dict[int, Vec] = {-1: list(gravity)}
        for b in self.bodies:
            self._forward(b, qd, qdd, w, wd, acc)
        out = []
        for index, name in columns:
            if name == "Ia":  # a rotor's inertia acts on its own joint alone
                out.append([qdd[index] if k == index else g.zero for k in range(self.n)])
                continue
            f, n = self._unit_wrench(name, w[index], wd[index], acc[index])
            tau = [g.zero] * self.n
            b = self.bodies[index]
            while True:
                tau[b.index] = self._signed(b.axis, n[2])
                if b.parent < 0:
                    break
                f = self.to_parent(b, f)
                n = self._add(self.to_parent(b, n), self._cross(b.translation, f))
                b = self.bodies[b.parent]
            out.append(tau)
        return out

    def _unit_wrench(self, name: str, w: Vec, wd: Vec, acc: Vec) -> tuple[Vec, Vec]:
        """Force and moment about the frame origin of a body whose only inertial parameter is a unit of `name`."""
        g = self.graph
        zero = [g.zero] * 3
        if name == "m":
            return list(acc), zero
        if name in _MOMENTS:
            h = [g.one if k == _MOMENTS[name] else g.zero for k in range(3)]
            return self._u_times(w, wd, h), self._cross(h, acc)
        tensor = tuple(g.one if slot == _TENSOR_SLOT[name] else g.zero for slot in range(6))
        return zero, self._add(self._inertia_times(tensor, wd), self._gyroscopic(tensor, w))

    # -- mass matrix (composite rigid bodies) --------------------------------------------------------
    def _origin_inertia(self, b: BodyNodes) -> tuple[int, ...]:
        """J about the frame origin: I_c + (h . c) 1 - h c^T, the cancelling h_i c_i terms left out."""
        g = self.graph
        out = []
        for r, c in TENSOR_ENTRIES:
            if r == c:
                shift = g.sum(g.mul(b.moment[k], b.cog[k]) for k in range(3) if k != r)
                out.append(g.add(b.inertia[_slot(r, c)], shift))
            else:
                out.append(g.sub(b.inertia[_slot(r, c)], g.mul(b.moment[r], b.cog[c])))
        return tuple(out)

    def _rotate_tensor(self, b: BodyNodes, tensor: tuple[int, ...]) -> tuple[int, ...]:
        """R J R^T with R = rotation Rz(axis theta): Rz by double-angle terms, then the permutation."""
        g = self.graph
        a, bxy, d, e, f, k = tensor
        s = self._signed(b.axis, b.sin)
        c = b.cos
        ss = g.mul(b.sin, b.sin)
        cs = g.mul(c, s)
        sin2 = g.add(cs, cs)
        cos2 = g.sub(g.one, g.add(ss, ss))
        diff = g.sub(a, e)
        shift = g.add(g.mul(diff, ss), g.mul(bxy, sin2))
        rz = {
            (0, 0): g.sub(a, shift),
            (1, 1): g.add(e, shift),
            (0, 1): g.add(g.mul(cs, diff), g.mul(cos2, bxy)),
            (0, 2): g.sub(g.mul(c, d), g.mul(s, f)),
            (1, 2): g.add(g.mul(s, d), g.mul(c, f)),
            (2, 2): k,
        }
        m = b.rotation
        out = []
        for r, col in TENSOR_ENTRIES:  # (T X T^T)_rc = sum T[r][i] T[col][j] X_ij: one term for a permutation
            terms = [
                self._scaled(m[r][i] * m[col][j], rz[(i, j) if i <= j else (j, i)])
                for i in range(3)
                for j in range(3)
                if m[r][i] and m[col][j]
            ]
            out.append(self.graph.sum(terms))
        return tuple(out)

    def mass_matrix(self) -> list[list[int]]:
        g = self.graph
        mass = {b.index: b.mass for b in self.bodies}
        first = {b.index: list(b.moment) for b in self.bodies}
        tensor = {b.index: self._origin_inertia(b) for b in self.bodies}
        for b in reversed(self.bodies):  # composite inertias, leaves first
            if b.parent < 0:
                continue
            i, p, t = b.index, b.parent, b.translation
            h_rotated = self.to_parent(b, first[i])
            j_rotated = self._rotate_tensor(b, tensor[i])
            m = mass[i]
            moved = []
            for r, c in TENSOR_ENTRIES:
                if r == c:
                    terms = [g.mul(t[k], g.add(g.add(h_rotated[k], h_rotated[k]), g.mul(m, t[k]))) for k in range(3)]
                    moved.append(g.add(j_rotated[_slot(r, c)], g.sum(terms[k] for k in range(3) if k != r)))
                else:
                    cross = g.sum([g.mul(h_rotated[r], t[c]), g.mul(t[r], h_rotated[c]), g.mul(m, g.mul(t[r], t[c]))])
                    moved.append(g.sub(j_rotated[_slot(r, c)], cross))
            mass[p] = g.add(mass[p], m)
            first[p] = self._add(first[p], self._add(h_rotated, self._scale(m, t)))
            tensor[p] = tuple(g.add(x, y) for x, y in zip(tensor[p], moved))
        matrix = [[g.zero] * self.n for _ in range(self.n)]
        for b in self.bodies:
            j = b.index
            h, jj = first[j], tensor[j]
            f = [self._signed(b.axis, g.neg(h[1])), self._signed(b.axis, h[0]), g.zero]
            n = [self._signed(b.axis, jj[_slot(r, 2)]) for r in range(3)]
            matrix[j][j] = g.add(self._signed(b.axis, n[2]), b.rotor)
            child = b
            while child.parent >= 0:
                f = self.to_parent(child, f)
                n = self._add(self.to_parent(child, n), self._cross(child.translation, f))
                parent = self.bodies[child.parent]
                matrix[parent.index][j] = matrix[j][parent.index] = self._signed(parent.axis, n[2])
                child = parent
        return matrix
