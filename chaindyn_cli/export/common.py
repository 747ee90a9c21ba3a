"""What the C, Python and Octave printers share: which DAG nodes become named temporaries, how an
expression prints (the three languages agree on + - and unary minus, and on * / but for Octave's
element-wise .* ./ over many states), and the header comment.

A node gets a temporary when the routine uses it more than once, when it is a sin/cos (named s1, c1,
c23, ... after the angles), when it is a pivot the routine checks, or when printing it in place would nest
deeper than MAX_INLINE_DEPTH operations; every other node is printed in place. Nodes are emitted in id
order, which is an evaluation order (see engine/dag.py).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

import chaindyn_cli
from chaindyn_cli.engine import dag
from chaindyn_cli.engine.dag import Graph
from chaindyn_cli.engine.routines import STATE_ARRAYS, ChainRoutines, Routine
from chaindyn_cli.model.budget import DEFAULT_MAX_LINKS
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, Quantity, signed_degrees, yaml_number
from chaindyn_cli.publish import notation


@dataclass(frozen=True)
class Reserved:
    """The names one language's generated code declares or uses besides the parameters' and temporaries':
    its keywords, the functions it calls, the macros its headers define, its locals and arguments (`names`),
    and whole families by how they begin (`prefixes`: C's math.h macros M_PI, FP_NAN, HUGE_VALF, ...)."""

    names: frozenset[str]
    prefixes: tuple[str, ...] = ()

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self.names or name.startswith(self.prefixes))

    def __or__(self, more: Iterable[str]) -> Reserved:
        return Reserved(self.names | frozenset(more), self.prefixes)


NOTHING_RESERVED = Reserved(frozenset())


@dataclass(frozen=True)
class Dialect:
    """How one language spells atoms and its product and quotient."""

    number: Callable[[Fraction], str]
    element: Callable[[str, int], str]  # an input array's element: q[0] / q1 / q(1,:)
    parameter: Callable[[int], str]  # p[0] / p(1): where a parameter local comes from (k[0] / k(1) likewise)
    function: Callable[[str], str] = lambda name: name  # sin / np.sin: how a math function is called
    times: str = "*"  # Octave over many states: .*
    over: str = "/"  # Octave over many states: ./


def chain_names(chain: ChainRoutines, dialect: Dialect) -> set[str]:
    """The names a chain's code uses in any language: its routines' arguments and results (q, p, M, Cqd,
    Yb_floor, ...), and each element of an input array that the language names as a variable of its own
    (Python's q1 .. qN, gx, gy, gz: dialect.element, as the printer writes them)."""
    names = {name for routine in chain.routines for name in (*routine.arguments, routine.result)}
    for array in (*STATE_ARRAYS, "g"):
        for i in range(3 if array == "g" else chain.numlinks):
            element = dialect.element(array, i)
            if element.isidentifier():
                names.add(element)
    return names


def c_number(value: Fraction) -> str:
    """A double literal that reads back as the nearest double to the exact value."""
    text = repr(float(value))
    return text if any(ch in text for ch in ".en") else f"{text}.0"


PRECEDENCE = {dag.ADD: 1, dag.SUB: 1, dag.MUL: 2, dag.DIV: 2, dag.NEG: 3}

#: The deepest an expression printed in place may nest; a deeper node gets a temporary. The closed form of a
#: 7-link arm inlines sums thousands of operations deep, past Python's recursion limit here and the 200
#: nested parentheses Python's parser reads; the committed chains nest at most 47.
MAX_INLINE_DEPTH = 64


class Schedule:
    """The statements of one routine: temporaries in evaluation order and how to print any node.

    `parameters` are the symbols of the parameter vector the routine takes (routine.parameter_array: p, or
    k for the regressors), in order. No parameter local or temporary takes a name of `reserved`: what the
    printer's code uses besides them (each printer's reserved(chain): the language's and the chain's own)."""

    def __init__(
        self,
        graph: Graph,
        routine: Routine,
        parameters: tuple[sp.Symbol, ...],
        dialect: Dialect,
        reserved: Reserved = NOTHING_RESERVED,
    ) -> None:
        self.graph = graph
        self.dialect = dialect
        self.roots = [*routine.nodes, *routine.guards]
        reached = graph.reach(self.roots)
        uses: Counter[int] = Counter()
        for node in reached:
            uses.update(graph.args[node])
        uses.update(self.roots)
        interior = [n for n in reached if graph.ops[n] not in (dag.CONST, dag.INPUT)]
        guards = set(routine.guards)
        named = {n for n in interior if uses[n] > 1 or graph.ops[n] in (dag.SIN, dag.COS) or n in guards}
        depth: dict[int, int] = {}
        for node in interior:  # id order: a node's arguments come first
            depth[node] = 1 + max((depth.get(a, 0) for a in graph.args[node] if a not in named), default=0)
            if depth[node] >= MAX_INLINE_DEPTH:
                named.add(node)
        self.temporaries = [n for n in interior if n in named]
        self.guards = routine.guards
        self.array = routine.parameter_array
        self.parameters = [
            graph.values[n][1]  # type: ignore[index]
            for n in reached
            if graph.ops[n] == dag.INPUT and graph.values[n][0] == self.array  # type: ignore[index]
        ]
        self.parameters.sort(key=parameters.index)
        self.parameter_names = parameter_names(parameters, reserved)
        self.elements = [graph.values[n] for n in reached if graph.ops[n] == dag.INPUT]  # (array, key)
        self.arrays = {e[0] for e in self.elements}  # type: ignore[index]
        self.names: dict[int, str] = {}
        taken = set(self.parameter_names.values())
        count = 0
        for node in self.temporaries:
            label = graph.labels.get(node)
            if label is None or label in taken or label in reserved:
                count += 1
                label = f"t{count}"
                while label in taken or label in reserved:
                    count += 1
                    label = f"t{count}"
            taken.add(label)
            self.names[node] = label
        self._position = {p: parameters.index(p) for p in parameters}

    def statements(self) -> list[tuple[int, int]]:
        """The temporaries in evaluation order as (node, 0), and the check of Cholesky pivot k as (node, k):
        as early as its value is known, never before a lower pivot's, so a mass matrix that is not positive
        definite is reported at its first failing pivot, as a Cholesky would (a pivot that is a constant or
        an input waits for the lower ones)."""
        pending = [(node, k + 1) for k, node in enumerate(self.guards)]
        known: set[int] = set()
        out: list[tuple[int, int]] = []

        def ready() -> None:
            while pending and (pending[0][0] not in self.names or pending[0][0] in known):
                out.append(pending.pop(0))

        ready()
        for node in self.temporaries:
            out.append((node, 0))
            known.add(node)
            ready()
        return out

    def pivot(self, node: int) -> str:
        """A pivot as its check reads it: its temporary's name, or the constant or input it is."""
        return self.names.get(node) or self.expression(node)

    def expression(self, node: int, top: bool = True) -> str:
        """The node as an expression (its temporary's name once it has one, unless top-level)."""
        if not top and node in self.names:
            return self.names[node]
        g = self.graph
        op = g.ops[node]
        if op == dag.CONST:
            value = g.values[node]
            text = self.dialect.number(value)  # type: ignore[arg-type]
            return f"({text})" if value < 0 and not top else text  # type: ignore[operator]
        if op == dag.INPUT:
            array, key = g.values[node]  # type: ignore[misc]
            if array in ("p", "k"):
                return self.parameter_names[key]
            return self.dialect.element(array, key)
        args = g.args[node]
        if op in (dag.SIN, dag.COS, dag.SQRT):
            return f"{self.dialect.function(op)}({self.expression(args[0], top=False)})"
        if op == dag.NEG:
            return f"-{self._operand(args[0], 3)}"
        symbol = {dag.ADD: "+", dag.SUB: "-"}.get(op, "")
        prec = PRECEDENCE[op]
        left = self._operand(args[0], prec)
        right = self._operand(args[1], prec + (1 if op in (dag.SUB, dag.DIV) else 0))
        if prec == 1:
            return f"{left} {symbol} {right}"
        return f"{left}{self.dialect.times if op == dag.MUL else self.dialect.over}{right}"

    def _operand(self, node: int, needed: int) -> str:
        text = self.expression(node, top=False)
        if node in self.names:
            return text
        g = self.graph
        op = g.ops[node]
        own = PRECEDENCE.get(op, 4)
        if op == dag.CONST and g.values[node] < 0:  # type: ignore[operator]
            own = 4  # already parenthesised
        return f"({text})" if own < needed else text

    def position(self, symbol: sp.Symbol) -> int:
        return self._position[symbol]


def parameter_names(parameters: tuple[sp.Symbol, ...], reserved: Reserved) -> dict[sp.Symbol, str]:
    """Local variable names for the parameters: their own names where those are safe identifiers (not
    reserved, not of a temporary's form, not taken by an earlier parameter); the others p_<k> after their
    place in p, or p_<k>_2, p_<k>_3, ... while that is reserved or some parameter's name (a spec may call a
    parameter p_4)."""
    names: dict[sp.Symbol, str] = {}
    kept: set[str] = set()
    for sym in parameters:
        name = sym.name
        safe = name.isidentifier() and name.isascii() and name not in reserved and not _looks_generated(name)
        if safe and name not in kept:
            kept.add(name)
            names[sym] = name
    taken = {sym.name for sym in parameters}
    for k, sym in enumerate(parameters):
        if sym in names:
            continue
        name, count = f"p_{k + 1}", 1
        while name in taken or name in reserved:
            count += 1
            name = f"p_{k + 1}_{count}"
        taken.add(name)
        names[sym] = name
    return {sym: names[sym] for sym in parameters}


def _looks_generated(name: str) -> bool:
    """Names of the temporaries' form (t12, s1, c23, ...) are left to the temporaries."""
    return name[:1] in "tsc" and name[1:].replace("_", "").replace("x", "").replace("m", "").isdigit()


# -- header comment --------------------------------------------------------------------------------------
ROUTINE_TITLES = {
    "mass_matrix": "M(q)",
    "gravity": "G_x g_x + G_y g_y + G_z g_z",
    "velocity_terms": "h = B [qd_j qd_k] + C [qd^2]",
    "inverse_dynamics": "tau(q, qd, qdd, g)",
    "forward_dynamics": "qdd(q, qd, tau, g)",
    "B": "B(q), n x n(n-1)/2",
    "C": "C(q), n x n",
    "coriolis_matrix": "C(q, qd), n x n: C(q, qd) qd = h, dM/dt - 2 C(q, qd) skew-symmetric (Christoffel symbols)",
    "kinetic_energy": "T(q, qd) = qd^T M qd / 2",
    "potential_energy": "V(q, g), G = dV/dq (zero with every COG at the base origin; the no-effect names as 0)",
    "regressor": "Y(q, qd, qdd, k, g), n x len(pi): tau = Y pi",
    "standard_parameters": "pi(p): the standard parameters (the columns of Y) of the chain's parameters",
    "base_regressor": "Y_b(q, qd, qdd, k, g), n x len(beta): tau = Y_b beta",
    "base_parameters": "beta(p): the base parameters of the chain's parameters",
    "floor_base_regressor": "Y_b,floor(q, qd, qdd, k, g), n x len(beta_floor): tau = Y_b,floor beta_floor for g"
    " along the floor axis",
    "floor_base_parameters": "beta_floor(p): the base parameters of the chain on the floor",
}


def header_lines(
    chain: ChainRoutines,
    index_style: Callable[[str, int], str],
    layout: str,
    routines: list[Routine] | None = None,
    failure: str = "",
) -> list[str]:
    """The opening comment of every generated file, one line per entry, without comment markers
    (index_style(array, k) writes element k of an input array, p[0] or p(1)); `layout` says how the language
    holds vectors and matrices; `failure` how its forward_dynamics reports a mass matrix that is not positive
    definite."""
    spec = chain.spec
    n = chain.numlinks
    pairs = ", ".join(f"qd_{j} qd_{k}" for j in range(1, n + 1) for k in range(j + 1, n + 1)) or "none"
    relations = "; ".join(_link_text(link, spec) for link in spec.links)
    cog = "vector (xcog_i, ycog_i, zcog_i)" if spec.cog == "vector" else yaml_number(spec.cog)
    options = [f"cog {cog}", f"inertia {spec.inertia}", f"gravity {spec.gravity}"]
    if spec.armature:
        options.insert(2, "armature 1 (rotor inertias Ia_i on M's diagonal)")
    if spec.values:
        options.append("values " + ", ".join(f"{name} = {yaml_number(v)}" for name, v in spec.values))
    type_text = notation.type_text(spec) or "(one link)"
    axis = spec.floor_axis
    floor_g = "[" + ", ".join("9.81" if a == axis else "0" for a in "xyz") + "]"
    lines = [
        f"{spec.name}: {type_text} ({spec.title}), {n} link{'s' if n != 1 else ''}.",
        f"Generated by chaindyn {chaindyn_cli.__version__}; do not edit (regenerate from the spec instead).",
        *_hanging(f"Spec: {relations}; {', '.join(options)}.", 100),
        "",
        "tau = M(q) qdd + B(q) [qd_j qd_k] + C(q) [qd^2] + G_x g_x + G_y g_y + G_z g_z",
        f"  q = [theta_1 .. theta_{n}] (rad), joint i turning about z of frame i (Craig's convention, as in the",
        "  chain's documents); qd, qdd the joint rates and accelerations;",
        f"  g = [g_x, g_y, g_z] the upward acceleration of the base (a robot on the floor, gravity along -{axis}:",
        f"  g = {floor_g});",
        f"  [qd_j qd_k]: the products j < k, lexicographic ({pairs}); [qd^2]: the squares;",
        *(["  one joint has no product of two rates, so B has no column and there is no B routine;"] if n == 1 else []),
        "  units: any consistent set, angles in rad (SI: m, kg, kg m^2, s, m/s^2; tau then in N m);",
        f"  {layout}",
        "",
        f"Parameters p ({len(chain.parameters)}), in this order:",
    ]
    names = ", ".join(f"{index_style('p', k)} {sym.name}" for k, sym in enumerate(chain.parameters)) or "none"
    lines.extend(wrap(names, 100, "  "))
    if spec.values:
        fixed = ", ".join(name for name, _ in spec.values)
        lines += wrap(f"Not in p (fixed by the spec's values:, change them there and derive again): {fixed}", 100, "  ")
    if chain.zeroed:
        names = ", ".join(s.name for s in chain.zeroed)
        lines += wrap(f"Not in p (no effect on the equations of motion; pi and V read them as 0): {names}", 100, "  ")
    lines += _identification_lines(chain, index_style)
    lines += ["", "Operation counts per call (each shared subexpression once), and the method:"]
    width = max(len(r.name) for r in chain.routines)
    for routine in routines or chain.routines:
        lines.append(f"  {routine.name:<{width}}  {routine.counts.text()}")
        lines.extend(wrap(f"{ROUTINE_TITLES[routine.name]}: {routine.method}", 100, " " * (width + 4)))
    if not chain.closed_form:
        lines += wrap(
            "(no closed form derived for this chain: B and C come from the recursion; the base regressors and"
            " parameters need the exact regressor the closed form is derived with and are not generated: derive"
            " with a document format too, e.g. --format py,json, to get them; past"
            f" {DEFAULT_MAX_LINKS} links with --max-links N as well)",
            100,
            "  ",
        )
    if failure and any(r.name == "forward_dynamics" for r in routines or chain.routines):
        lines += ["", *wrap(failure, 100, "")]
    return lines


def _identification_lines(chain: ChainRoutines, index_style: Callable[[str, int], str]) -> list[str]:
    """What the regressors take and give: k, the columns pi of Y and beta of Y_b, in order."""
    k_names = ", ".join(f"{index_style('k', j)} {sym.name}" for j, sym in enumerate(chain.kinematic))
    lines = [
        "",
        f"Kinematic parameters k ({len(chain.kinematic)}), what places the frames; the regressors take k, not p:",
        *wrap(k_names or "none", 100, "  "),
        f"Standard parameters pi ({len(chain.standard)}), the columns of Y, each link's in its frame about its origin",
        "  (m_i; first moments MX_i, MY_i, MZ_i = m_i times the COG; inertia about the origin XX_i .. ZZ_i):",
        *wrap(", ".join(sym.name for sym in chain.standard) or "none", 100, "  "),
    ]
    if chain.base:
        lines += [
            f"Base parameters beta ({len(chain.base)}), the columns of Y_b (their definitions: base_parameters, the",
            "  chain's documents and JSON); tau = base_regressor(...) base_parameters(p):",
            *wrap(", ".join(sym.name for sym in chain.base), 100, "  "),
        ]
    if chain.floor:
        axis = chain.spec.floor_axis
        g = ", ".join(f"g_{a}" if a == axis else "0" for a in "xyz")
        text = (
            f"Base parameters on the floor beta_floor ({len(chain.floor)}), the columns of Y_b,floor: those"
            f" identifiable when gravity is the same vector along {axis} in every sample, g = [{g}] (a robot on the"
            " floor, where the stacked Y_b can be rank-deficient); tau = floor_base_regressor(...)"
            " floor_base_parameters(p) for such g. A name may stand for another combination than in beta"
            ' (definitions: the JSON\'s "floor"):'
        )
        lines += [*wrap(text, 100, ""), *wrap(", ".join(sym.name for sym in chain.floor), 100, "  ")]
    return lines


def _link_text(link: LinkSpec, spec: ChainSpec) -> str:
    """How the spec places link i, in its own words: relation and parent, then whatever it sets beyond the
    family's defaults (a zero angle, a turned axis, an offset, a place, a COG of its own), so that code read
    alone says when q = 0 has turned frames."""
    on_base = link.parent == 0
    text = f"link {link.index} on the base" if on_base else f"link {link.index} {link.relation} on link {link.parent}"
    extras = [f"{link.relation} to the base's z axis"] if on_base and link.relation is not None else []
    if link.zero:
        extras.append(f"zero {yaml_number(signed_degrees(link.zero))} deg")
    if link.axis == -1:
        extras.append("axis -1")
    if link.offset is not None:
        extras.append(f"offset {_quantity(link.offset)}")
    if link.at is not None:
        extras.append("at [" + ", ".join(_quantity(q) for q in link.at) + "]")
    default_vector = (f"xcog{link.index}", f"ycog{link.index}", f"zcog{link.index}")
    if link.cog_vector is not None:
        if not (spec.cog == "vector" and link.cog_vector == default_vector):
            extras.append("cog [" + ", ".join(_quantity(q) for q in link.cog_vector) + "]")
    elif link.cog != spec.cog:
        extras.append(f"cog {yaml_number(link.cog)}")
    return text + (f" ({', '.join(extras)})" if extras else "")


def _quantity(value: Quantity) -> str:
    """A spec's number or parameter name as the spec would write it (numbers: yaml_number)."""
    return value if isinstance(value, str) else yaml_number(value)


def _hanging(text: str, width: int) -> list[str]:
    """text wrapped at its "; " where it can (a link or the options per line), else at spaces, continuation
    lines indented by two spaces."""
    lines: list[str] = []
    line = ""
    for part in text.split("; "):
        joined = f"{line}; {part}" if line else part
        if len(joined) <= width:
            line = joined
            continue
        if line:
            lines.append(line + ";")
        words = wrap(part, width, "  ")
        lines.extend(words[:-1])
        line = words[-1]
    lines.append(line)
    return [lines[0].lstrip(), *("  " + x.lstrip() for x in lines[1:])]


def wrap(text: str, width: int, indent: str) -> list[str]:
    out: list[str] = []
    line = indent
    for word in text.split(" "):
        if len(line) + len(word) + 1 > width and line.strip():
            out.append(line.rstrip())
            line = indent
        line += word + " "
    if line.strip():
        out.append(line.rstrip())
    return out
