"""The routines generated code offers, as expression DAGs of one chain: which method computes each, and the
order of the parameter vector p.

Per routine the cheaper of the available methods is kept (by `OpCount.cost`, counted on the DAG):

- mass_matrix: the closed-form M of the derivation (with its grouped constants, CSE by the DAG) or the
  customised composite-rigid-body algorithm (engine/newton_euler.py);
- gravity (G_x g_x + G_y g_y + G_z g_z), velocity_terms (B [qd_j qd_k] + C [qd^2]) and inverse_dynamics:
  the closed form or the customised recursive Newton-Euler (with zero rates / accelerations / gravity
  folded away);
- forward_dynamics: M and the bias tau(q, qd, 0, g) by the cheapest combination, then Cholesky M = L L^T
  unrolled, with a positive-pivot check before each square root;
- B and C: the closed form (only when the closed form is derived), or the recursion at unit rates;
- coriolis_matrix: C(q, qd) of the Christoffel symbols, from B and C (C(q, qd) qd = h, and dM/dt - 2 C(q, qd)
  skew-symmetric: what passivity-based and adaptive controllers need; Pinocchio's computeCoriolisMatrix);
- kinetic_energy (qd^T M qd / 2, on the cheaper M) and potential_energy (V with G = dV/dq, from the frame
  origins and g carried out from the base): for energy-based control and for checking a simulation;
- regressor (Y, tau = Y pi, pi the standard parameters of engine/regressor.py) from the joint states, the
  kinematic parameters k (what places the frames: lengths, offsets) and g: the customised Newton-Euler
  regressor (kinematics once, then the wrench of a unit of each parameter carried to the base; cheaper than
  any closed form measured, see _regressor_routines);
- standard_parameters: pi from p (the definitions); base_regressor (Y_b, tau = Y_b beta): Y's columns of the
  base parameters; base_parameters: beta from p (the definitions, with CSE);
- floor_base_regressor and floor_base_parameters: the same for a robot on the floor, gravity fixed along
  the spec's floor axis (ChainSpec.floor_axis): fewer columns, each of full rank stacked over such samples
  (Regressor.floor), where the general Y_b is rank-deficient for some arms.

Without a derivation (long chains, code only) every routine comes from the recursions (B and C too, at unit
rates), and the base parameters (which need the exact regressor, derived like the closed form) are not
offered.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import sympy as sp

from chaindyn_cli.engine.dag import Graph, OpCount, SympyConverter
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.engine.names import identifier
from chaindyn_cli.engine.newton_euler import ChainGraph
from chaindyn_cli.engine.regressor import BaseParameters, Regressor, kinematic_symbols, regressor, standard_parameters
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import Linkage, linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec

AXES = ("x", "y", "z")
#: Routines that can read parameters the equations of motion do not (a COG height on a vertical first joint
#: is a constant of V; Ixx_1 enters pi, not tau): p stays the equations' parameters, these read the rest as 0.
NOT_OF_MOTION = ("potential_energy", "standard_parameters")
#: The arguments that hold one joint state (what a _many routine takes one row per state of).
STATE_ARRAYS = ("q", "qd", "qdd", "tau")


@dataclass(frozen=True)
class Routine:
    """One generated function: its arguments (input arrays, in order), its result and how it is computed."""

    name: str
    arguments: tuple[str, ...]
    result: str
    shape: tuple[int, int]
    nodes: tuple[int, ...]  # the result, column-major
    method: str
    counts: OpCount
    guards: tuple[int, ...] = ()  # values that must be > 0 (Cholesky pivots), in order

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    @property
    def is_vector(self) -> bool:
        """G, h, tau, qdd, pi and beta are vectors; B, C, Y and Y_b are matrices even with one column."""
        vectors = ("gravity", "velocity_terms", "inverse_dynamics", "forward_dynamics")
        return self.name in (*vectors, "standard_parameters", "base_parameters", "floor_base_parameters")

    @property
    def is_scalar(self) -> bool:
        """The energies are numbers (a C function's return value, a Python float)."""
        return self.name in ("kinetic_energy", "potential_energy")

    @property
    def state_arrays(self) -> tuple[str, ...]:
        """Its arguments that hold a joint state, in order (none: it depends on the parameters alone)."""
        return tuple(a for a in self.arguments if a in STATE_ARRAYS)

    @property
    def parameter_array(self) -> str:
        """Which parameter vector the routine takes: p (the chain's parameters) or k (the kinematic ones)."""
        return "k" if "k" in self.arguments else "p"


@dataclass(frozen=True)
class ChainRoutines:
    """Every routine of one chain, sharing one graph."""

    spec: ChainSpec
    identifier: str  # the prefix of every generated name (the spec name made an identifier)
    graph: Graph
    parameters: tuple[sp.Symbol, ...]
    zeroed: tuple[sp.Symbol, ...]  # the linkage's parameters that p leaves out: no effect (read as 0)
    routines: tuple[Routine, ...]
    closed_form: bool
    kinematic: tuple[sp.Symbol, ...] = ()  # k: what the regressors take instead of p (and read)
    standard: tuple[sp.Symbol, ...] = ()  # pi: the columns of Y
    base: tuple[sp.Symbol, ...] = ()  # beta: the columns of Y_b (with the closed form only)
    floor: tuple[sp.Symbol, ...] = ()  # the columns of the floor's Y_b (with the closed form only)
    #: per routine outside the equations of motion (pi, V), the zeroed names it would have read: a value
    #: given for one there would count, so a mapping may not hold it (any other zeroed name it may)
    zeroed_counted: tuple[tuple[str, tuple[sp.Symbol, ...]], ...] = ()

    @property
    def numlinks(self) -> int:
        return self.spec.numlinks

    def routine(self, name: str) -> Routine:
        return next(r for r in self.routines if r.name == name)

    def harmless(self, routine: Routine) -> tuple[sp.Symbol, ...]:
        """The zeroed names a mapping p may hold for this routine (it would not have read them)."""
        counted = dict(self.zeroed_counted).get(routine.name, ())
        return tuple(p for p in self.zeroed if p not in counted)

    def parameters_of(self, routine: Routine) -> tuple[sp.Symbol, ...]:
        """The symbols of the parameter vector the routine takes, in order (k or p)."""
        return self.kinematic if routine.parameter_array == "k" else self.parameters


def chain_parameters(
    linkage: Linkage, derivation: Derivation | None = None, reached: set[sp.Symbol] | None = None
) -> tuple[sp.Symbol, ...]:
    """The order of the parameter vector p wherever a chain's parameters are listed (generated code, JSON).

    With the closed form: `Derivation.parameters` (the linkage's parameters the matrices use, in the
    linkage's order). Without it: the linkage's parameters that the generated code reaches, same order.
    """
    if derivation is not None:
        return derivation.parameters
    return tuple(p for p in linkage.parameters if reached is None or p in reached)


def build_routines(spec: ChainSpec, derivation: Derivation | None = None) -> ChainRoutines:
    """The routines of a chain; with a derivation its closed forms compete with the recursions."""
    linkage = linkage_from_spec(spec)
    reg = regressor(linkage) if derivation is not None else None
    floor = reg.floor(spec.floor_axis) if reg is not None else None
    graph, routines = _build(linkage, derivation, zeroed=frozenset(), reg=reg, floor=floor)
    reached = {
        routine.name: set(graph.inputs((*routine.nodes, *routine.guards), "p"))  # type: ignore[misc]
        for routine in routines
    }
    moving = set().union(*(s for name, s in reached.items() if name not in NOT_OF_MOTION))
    parameters = chain_parameters(linkage, derivation, moving)  # type: ignore[arg-type]
    read = set().union(*reached.values())
    # Every parameter of the linkage that p leaves out has no effect on the equations of motion: one the
    # graph reads only where it cancels (or only in V) is dropped from the code; one nothing reads (the
    # length to a massless tip, the COG of a massless link) is named with them, not lost without a word.
    zeroed = tuple(p for p in linkage.parameters if p not in parameters)
    if read & set(zeroed):
        graph, routines = _build(linkage, derivation, zeroed=frozenset(zeroed), reg=reg, floor=floor)
    counted = tuple(
        (name, tuple(p for p in zeroed if p in reached.get(name, ()))) for name in NOT_OF_MOTION if name in reached
    )
    k_read = set(graph.inputs((n for r in routines for n in (*r.nodes, *r.guards)), "k"))  # type: ignore[misc]
    return ChainRoutines(
        spec=spec,
        identifier=identifier(spec.name),
        graph=graph,
        parameters=parameters,
        zeroed=zeroed,
        routines=tuple(routines),
        closed_form=derivation is not None,
        kinematic=tuple(k for k in kinematic_symbols(linkage) if k in k_read),  # what the regressors read
        standard=standard_parameters(linkage)[0],
        base=reg.base.parameters if reg is not None else (),
        floor=floor.parameters if floor is not None else (),
        zeroed_counted=counted,
    )


def _build(
    linkage: Linkage,
    derivation: Derivation | None,
    zeroed: frozenset[sp.Symbol],
    reg: Regressor | None = None,
    floor: BaseParameters | None = None,
) -> tuple[Graph, list[Routine]]:
    g = Graph()
    n = linkage.numlinks
    params = {p: (g.zero if p in zeroed else g.input("p", p)) for p in linkage.parameters}
    chain = ChainGraph(g, linkage, params)
    qd = [g.input("qd", i) for i in range(n)]
    qdd = [g.input("qdd", i) for i in range(n)]
    tau_in = [g.input("tau", i) for i in range(n)]
    gravity = [g.input("g", w) for w in range(3)]
    none = [g.zero] * n

    # candidates: (method, result nodes in row-major nested form)
    mass: list[tuple[str, list[list[int]]]] = [("customised CRBA (composite rigid bodies)", chain.mass_matrix())]
    grav: list[tuple[str, list[int]]] = [
        ("customised recursive Newton-Euler", chain.inverse_dynamics(none, none, gravity))
    ]
    velocity: list[tuple[str, list[int]]] = [
        ("customised recursive Newton-Euler", chain.inverse_dynamics(qd, none, [g.zero] * 3))
    ]
    inverse: list[tuple[str, list[int]]] = [
        ("customised recursive Newton-Euler", chain.inverse_dynamics(qd, qdd, gravity))
    ]
    bias: list[tuple[str, list[int]]] = [
        ("customised recursive Newton-Euler", chain.inverse_dynamics(qd, none, gravity))
    ]
    closed: dict[str, list[list[int]]] = {}
    if derivation is not None:
        closed = _closed_forms(g, derivation, params)
        products = [g.mul(qd[j], qd[k]) for j, k in combinations(range(n), 2)]
        squares = [g.mul(qd[i], qd[i]) for i in range(n)]
        m = closed["M"]
        g_closed = [g.sum(g.mul(closed[f"G_{w}"][i][0], gravity[k]) for k, w in enumerate(AXES)) for i in range(n)]
        v_closed = [
            g.sum(
                [
                    *(g.mul(b, x) for b, x in zip(closed["B"][i], products)),
                    *(g.mul(c, x) for c, x in zip(closed["C"][i], squares)),
                ]
            )
            for i in range(n)
        ]
        mass.append(("closed form M (the derivation's, with CSE)", m))
        grav.append(("closed form G_x g_x + G_y g_y + G_z g_z", g_closed))
        velocity.append(("closed form B [qd_j qd_k] + C [qd^2]", v_closed))
        inverse.append(
            (
                "closed form M qdd + B [qd_j qd_k] + C [qd^2] + G g",
                [g.sum([*(g.mul(m[i][j], qdd[j]) for j in range(n)), v_closed[i], g_closed[i]]) for i in range(n)],
            )
        )
        bias.append(("closed form B [qd_j qd_k] + C [qd^2] + G g", [g.add(v, w) for v, w in zip(v_closed, g_closed)]))

    def column_major(rows: Sequence[Sequence[int]]) -> tuple[int, ...]:
        return tuple(rows[i][j] for j in range(len(rows[0])) for i in range(len(rows)))

    def best(candidates: Sequence[tuple[str, Sequence[int]]]) -> tuple[str, Sequence[int], OpCount]:
        scored = [(g.count(nodes), k, method, nodes) for k, (method, nodes) in enumerate(candidates)]
        counts, _, method, nodes = min(scored, key=lambda s: (s[0].cost(), s[1]))
        return method, nodes, counts

    routines: list[Routine] = []

    def add(name: str, arguments: tuple[str, ...], result: str, shape: tuple[int, int], pick: tuple) -> None:
        method, nodes, counts = pick
        routines.append(Routine(name, arguments, result, shape, tuple(nodes), method, counts))

    add("mass_matrix", ("q", "p"), "M", (n, n), best([(m, column_major(rows)) for m, rows in mass]))
    add("gravity", ("q", "p", "g"), "G", (n, 1), best(grav))
    add("velocity_terms", ("q", "qd", "p"), "h", (n, 1), best(velocity))
    add("inverse_dynamics", ("q", "qd", "qdd", "p", "g"), "tau", (n, 1), best(inverse))
    routines.append(_forward_dynamics(g, mass, bias, tau_in, n))
    b_rows, c_rows = _velocity_matrices(g, chain, n)
    b_candidates = [(UNIT_RATES, column_major(b_rows))] if n > 1 else []
    c_candidates = [(UNIT_RATES, column_major(c_rows))]
    if derivation is not None:
        if n > 1:
            b_candidates.append(("closed form", column_major(closed["B"])))
        c_candidates.append(("closed form", column_major(closed["C"])))
    b_pick = best(b_candidates) if n > 1 else None
    c_pick = best(c_candidates)
    if b_pick is not None:
        add("B", ("q", "p"), "B", (n, n * (n - 1) // 2), b_pick)
    add("C", ("q", "p"), "C", (n, n), c_pick)
    routines.append(_coriolis_matrix(g, b_pick, c_pick, qd, n))
    add("kinetic_energy", ("q", "qd", "p"), "T", (1, 1), best(_kinetic_energies(g, mass, qd, n)))
    potential = "sum of m_i g.o_i + h_i.g_i over the links (frame origins o_i and g carried out from the base)"
    add("potential_energy", ("q", "p", "g"), "V", (1, 1), best([(potential, (chain.potential_energy(gravity),))]))
    routines += _regressor_routines(g, linkage, reg, floor, params, qd, qdd, gravity)
    return g, routines


def _kinetic_energies(
    g: Graph, mass: Sequence[tuple[str, list[list[int]]]], qd: list[int], n: int
) -> list[tuple[str, tuple[int]]]:
    """T = qd^T M qd / 2 (rotors included, as M has them) on each candidate M, for the cheapest to be kept: the
    upper triangle once, (sum_i qd_i (M_ii qd_i + 2 sum_(j > i) M_ij qd_j)) / 2, one multiplication by a half."""
    half = g.const(Fraction(1, 2))
    candidates = []
    for mass_method, m in mass:
        inner = []
        for i in range(n):
            off = g.sum(g.mul(m[i][j], qd[j]) for j in range(i + 1, n))
            inner.append(g.add(g.mul(m[i][i], qd[i]), g.add(off, off)))
        energy = g.mul(half, g.sum(g.mul(qd[i], inner[i]) for i in range(n)))
        candidates.append((f"the quadratic form of M, its upper triangle once; M: {mass_method}", (energy,)))
    return candidates


def _coriolis_matrix(g: Graph, b_pick: tuple | None, c_pick: tuple, qd: list[int], n: int) -> Routine:
    """C(q, qd)_ij = sum_k c_ijk qd_k with the Christoffel symbols c_ijk = c_ikj of M: c_ijj is Craig's C_ij and
    c_ijk (j != k) half of B's entry for the product qd_j qd_k, so the matrix costs a multiply-add per entry
    and symbol on top of B and C (shared with them in the graph)."""
    c_method, c_nodes, _ = c_pick
    column = {pair: k for k, pair in enumerate(combinations(range(n), 2))}
    half = g.const(Fraction(1, 2))

    def b(i: int, j: int, k: int) -> int:
        assert b_pick is not None  # only reached with two links or more
        return b_pick[1][column[min(j, k), max(j, k)] * n + i]

    entries = []
    for j in range(n):  # column-major
        for i in range(n):
            products = g.sum(g.mul(b(i, j, k), qd[k]) for k in range(n) if k != j)
            entries.append(g.add(g.mul(c_nodes[j * n + i], qd[j]), g.mul(half, products)))
    methods = f"C: {c_method}" + (f"; B: {b_pick[0]}" if b_pick is not None else "")
    method = f"Christoffel symbols from B and C, C(q,qd)_ij = C_ij qd_j + sum_(k != j) B_i,jk qd_k / 2 ({methods})"
    return Routine("coriolis_matrix", ("q", "qd", "p"), "Cqd", (n, n), tuple(entries), method, g.count(entries))


#: How B and C come from the recursion: h(q, qd) = B [qd_j qd_k] + C [qd^2] is quadratic in the rates.
UNIT_RATES = "recursive Newton-Euler at unit rates: C(:,i) = h(e_i), B(:,jk) = h(e_j + e_k) - C(:,j) - C(:,k)"


def _velocity_matrices(g: Graph, chain: ChainGraph, n: int) -> tuple[list[list[int]], list[list[int]]]:
    """B and C (rows) from the velocity terms at unit rates, with neither acceleration nor gravity: the
    graph folds the zeros and ones, and shares the kinematics between the columns. For six and seven links
    a fraction of the closed form's cost (the xArm7's B: 9,150 operations against 158,560)."""
    none, still = [g.zero] * n, [g.zero] * 3

    def h(*joints: int) -> list[int]:
        return chain.inverse_dynamics([g.one if k in joints else g.zero for k in range(n)], none, still)

    c_columns = [h(i) for i in range(n)]
    b_columns = [
        [g.sub(g.sub(both, cj), ck) for both, cj, ck in zip(h(j, k), c_columns[j], c_columns[k])]
        for j, k in combinations(range(n), 2)
    ]
    b_rows = [[column[i] for column in b_columns] for i in range(n)]
    c_rows = [[column[i] for column in c_columns] for i in range(n)]
    return b_rows, c_rows


def _regressor_routines(
    g: Graph,
    linkage: Linkage,
    reg: Regressor | None,
    floor: BaseParameters | None,
    params: dict[sp.Symbol, int],
    qd: list[int],
    qdd: list[int],
    gravity: list[int],
) -> list[Routine]:
    """regressor from the kinematic parameters k; with the exact regressor also base_regressor (the
    columns the base parameters keep) and base_parameters, and their floor versions (`floor`: the base
    parameters for gravity along one axis; its regressor is Y's columns it keeps, at the g given).

    Only the recursion is generated: written as DAGs, the closed forms (the exact columns one term per
    frequency, or the documents' compact Y_b) never needed fewer operations on any chain measured (the
    family, 108 four-link chains, the export tests' trees: one two-link chain ties;
    tests/test_export_code.py keeps checking it), and the compact Y_b would cost code-only runs its
    compaction."""
    n = linkage.numlinks
    kinematic = kinematic_symbols(linkage)
    standard, _ = standard_parameters(linkage)
    k_nodes = {k: g.input("k", k) for k in kinematic}
    frames = ChainGraph(g, _frames_only(linkage, kinematic), k_nodes)
    places = [(int(p.name.rpartition("_")[2]) - 1, p.name.rpartition("_")[0]) for p in standard]
    columns = frames.regressor_columns(qd, qdd, gravity, places)
    method = "customised Newton-Euler regressor"
    arguments = ("q", "qd", "qdd", "k", "g")
    nodes = tuple(node for column in columns for node in column)  # column-major
    routines = [Routine("regressor", arguments, "Y", (n, len(standard)), nodes, method, g.count(nodes))]
    _, standard_definitions = standard_parameters(linkage)
    definitions = SympyConverter(g, params, ())
    pi = tuple(definitions(standard_definitions[s]) for s in standard)
    method_pi = "the definitions (m_i, m_i times the COG, the inertia about the frame origin), with CSE"
    routines.append(Routine("standard_parameters", ("p",), "pi", (len(standard), 1), pi, method_pi, g.count(pi)))
    if reg is None:
        return routines
    assert reg.parameters == standard and reg.kinematic == kinematic, "the regressor's pi and k differ"
    for prefix, base, suffix in (("", reg.base, ""), ("floor_", floor, "_floor")):
        if base is None:
            continue
        kept = tuple(node for k in base.columns for node in columns[k])
        routines.append(
            Routine(f"{prefix}base_regressor", arguments, f"Yb{suffix}", (n, len(base)), kept, method, g.count(kept))
        )
        beta = tuple(definitions(base.definitions[b]) for b in base.parameters)
        method_beta = "the definitions, with CSE"
        shape = (len(base), 1)
        routines.append(
            Routine(f"{prefix}base_parameters", ("p",), f"beta{suffix}", shape, beta, method_beta, g.count(beta))
        )
    return routines


def _frames_only(linkage: Linkage, kinematic: tuple[sp.Symbol, ...]) -> Linkage:
    """The linkage's frames with no inertia: what the regressor recursion reads (placed by k alone)."""
    return Linkage(linkage.name, tuple(body.without_inertia() for body in linkage.bodies), kinematic)


def _closed_forms(g: Graph, derivation: Derivation, params: dict[sp.Symbol, int]) -> dict[str, list[list[int]]]:
    """The derivation's compact matrices as nodes; grouped constants a_k become shared nodes."""
    n = derivation.spec.numlinks
    convert = SympyConverter(g, params, [symbols.theta(i) for i in range(1, n + 1)])
    for sym, definition in derivation.constants:
        convert.bind(sym, convert(definition))
    out = {}
    for name, matrix in derivation.matrices.items():
        out[name] = [[convert(matrix[i, j]) for j in range(matrix.cols)] for i in range(matrix.rows)]
    return out


def _forward_dynamics(
    g: Graph,
    mass: Sequence[tuple[str, list[list[int]]]],
    bias: Sequence[tuple[str, list[int]]],
    tau: list[int],
    n: int,
) -> Routine:
    """qdd = M^-1 (tau - bias) by Cholesky, for the cheapest pair of methods."""
    best: tuple[float, Routine] | None = None
    for mass_method, m in mass:
        for bias_method, b in bias:
            rhs = [g.sub(t, x) for t, x in zip(tau, b)]
            qdd, pivots = cholesky_solve(g, m, rhs)
            counts = g.count([*qdd, *pivots])
            method = f"Cholesky M = L L^T (unrolled, pivots checked); M: {mass_method}; bias: {bias_method}"
            if pivots[-1] == g.zero:
                method += (
                    f"; M is singular at every q (pivot {len(pivots)} is zero for every q and p: the joint moves"
                    " no mass or rotor of its own), so it always reports failure"
                )
            routine = Routine(
                "forward_dynamics",
                ("q", "qd", "tau", "p", "g"),
                "qdd",
                (n, 1),
                tuple(qdd),
                method,
                counts,
                tuple(pivots),
            )
            if best is None or counts.cost() < best[0]:
                best = (counts.cost(), routine)
    assert best is not None
    return best[1]


def cholesky_solve(g: Graph, m: list[list[int]], b: list[int]) -> tuple[list[int], list[int]]:
    """x with M x = b, M = L L^T: (x, the pivots d_j = L_jj^2 that must be positive, in order).

    A pivot that is zero as an expression means M is singular at every q (a joint that moves no mass and has
    no rotor): the solve stops there, with x all zero, and the routine always reports failure."""
    n = len(b)
    lower: dict[tuple[int, int], int] = {}
    inverse: list[int] = []
    pivots: list[int] = []
    for j in range(n):
        pivot = g.sub(m[j][j], g.sum(g.mul(lower[j, k], lower[j, k]) for k in range(j)))
        pivots.append(pivot)
        if pivot == g.zero:
            return [g.zero] * n, pivots
        inverse.append(g.div(g.one, g.sqrt(pivot)))
        for i in range(j + 1, n):
            dot = g.sum(g.mul(lower[i, k], lower[j, k]) for k in range(j))
            lower[i, j] = g.mul(g.sub(m[i][j], dot), inverse[j])
    y: list[int] = []
    for i in range(n):
        y.append(g.mul(g.sub(b[i], g.sum(g.mul(lower[i, k], y[k]) for k in range(i))), inverse[i]))
    x: list[int] = [g.zero] * n
    for i in reversed(range(n)):
        x[i] = g.mul(g.sub(y[i], g.sum(g.mul(lower[k, i], x[k]) for k in range(i + 1, n))), inverse[i])
    return x, pivots
