"""What a document's symbols, equation, frames and options mean: built from the derivation, not per chain.

A legend is a list of groups (a title, displays, bullet items in prose with ``$math$``); the templates set
them in each format. `chain_legend` is the short one of a chain file: the equation with the order of the
products in B written out for that chain, the symbols that appear in it (found in its matrices, constants
and temporaries and described by the table of symbol kinds `KINDS`), what its options mean, its frames.
`full_legend` is the one a master document (or a group's README) holds once, for all of its chains.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import sympy as sp

from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, signed_degrees, yaml_number
from chaindyn_cli.publish import notation
from chaindyn_cli.publish.layout import TEXT_LINE_LIMIT
from chaindyn_cli.publish.texwidth import latex_width

__all__ = ["KINDS", "Group", "Kind", "Legend", "chain_legend", "full_legend", "products", "symbol_kind"]


@dataclass(frozen=True)
class Group:
    """A titled part of a legend: displays, then items (prose with $math$), as a list or run into one
    paragraph (`run_in`, the short legend of a chain file)."""

    title: str
    displays: tuple[str, ...] = ()  # LaTeX of display math, each set on its own
    items: tuple[str, ...] = ()
    run_in: bool = False

    @property
    def paragraph(self) -> str:
        """The items as one paragraph (prose)."""
        return "; ".join(self.items) + "."


@dataclass(frozen=True)
class Legend:
    groups: tuple[Group, ...]


@dataclass(frozen=True)
class Kind:
    """A family of symbols: how its names look, how the family is written, what it means (prose)."""

    key: str
    pattern: re.Pattern[str]
    generic: str  # LaTeX of the family, e.g. L_i
    meaning: str


#: Every kind of symbol a document may show, in the order a legend lists them.
KINDS: tuple[Kind, ...] = (
    Kind(
        "angle",
        re.compile(r"theta_(\d+)"),
        r"\theta_i",
        r"angle of joint $i$, about $z_i$; $\dot{\theta}_i$, $\ddot{\theta}_i$ its rate and acceleration, "
        r"$\tau_i$ the torque at the joint",
    ),
    Kind("rate", re.compile(r"thetad_(\d+)"), r"\dot{\theta}_i", "rate of joint $i$ (in $Y_b$)"),
    Kind("acceleration", re.compile(r"thetadd_(\d+)"), r"\ddot{\theta}_i", "acceleration of joint $i$ (in $Y_b$)"),
    Kind(
        "length",
        re.compile(r"L_(\d+)"),
        "L_i",
        r"length of link $i$, along $x_i$: a child joint sits at $[L_i, 0, 0]$ in frame $i$",
    ),
    Kind(
        "offset",
        re.compile(r"d_(\d+)"),
        "d_i",
        "offset of joint $i$ along its own axis, from where the joint is placed without it: its place at: where "
        "it has one, else the end of its parent link (the base origin for joint 1)",
    ),
    Kind(
        "cog length",
        re.compile(r"Lcog(\d+)"),
        r"L_{cog\,i}",
        "distance of the centre of gravity (COG) of link $i$ from joint $i$, along $x_i$",
    ),
    Kind(
        "cog vector",
        re.compile(r"([xyz])cog(\d+)"),
        r"x_{cog\,i}, y_{cog\,i}, z_{cog\,i}",
        "coordinates of the COG of link $i$ in frame $i$",
    ),
    Kind("mass", re.compile(r"m_(\d+)"), "m_i", "mass of link $i$"),
    Kind(
        "moment of inertia",
        re.compile(r"I(xx|yy|zz)(\d+)"),
        r"I_{xx\,i}, I_{yy\,i}, I_{zz\,i}",
        "moments of inertia of link $i$ about its COG, along the axes of frame $i$",
    ),
    Kind(
        "product of inertia",
        re.compile(r"I(xy|xz|yz)(\d+)"),
        r"I_{xy\,i}, I_{xz\,i}, I_{yz\,i}",
        "products of inertia of link $i$ about its COG, in frame $i$: the off-diagonal entries of its inertia "
        r"tensor (URDF's ixy, ixz, iyz), so $I_{xy\,i} = -\int x\,y\,dm$ (Craig's $I_{xy}$ is $\int x\,y\,dm$)",
    ),
    Kind(
        "rotor inertia",
        re.compile(r"Ia_(\d+)"),
        r"I_{a\,i}",
        "rotor inertia of joint $i$'s drive, reflected to the joint (armature: 1)",
    ),
    Kind(
        "standard parameter",
        re.compile(r"(MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_(\d+)"),
        r"MX_i, \dots, ZZ_i",
        "standard inertial parameters of link $i$ in frame $i$ about its origin: first moments $MX_i$, $MY_i$, "
        "$MZ_i$ ($m_i$ times the COG), inertia about the origin $XX_i$, $XY_i$, $XZ_i$, $YY_i$, $YZ_i$, $ZZ_i$; "
        r"with the masses they make $\pi$",
    ),
    Kind(
        "base parameter",
        re.compile(r"(m|MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_(\d+)R"),
        r"ZZ_{iR}",
        r"base parameters $\beta$: the combinations of standard parameters that the torques determine, named "
        "after the one whose column of $Y$ they keep, with $R$ when others are regrouped into it (a standard "
        "parameter nothing is regrouped into is a base parameter under its own name)",
    ),
    Kind(
        "constant",
        re.compile(r"a_(\d+)"),
        "a_k",
        "grouped constants: angle-free combinations of the parameters, defined after $M$",
    ),
    Kind(
        "temporary",
        re.compile(r"t_(\d+)"),
        "t_k",
        "temporaries: entries too wide for the page, shown by name in the matrix and defined after it",
    ),
    Kind(
        "gravity",
        re.compile(r"g_([xyz])"),
        "g_x, g_y, g_z",
        "the gravity acceleration, as an upward acceleration of the base, in base coordinates",
    ),
    Kind("parameter", re.compile(r".+"), "p", "named in the spec (its own parameters)"),
)

_RELATION_MEANING = {
    "par": r"$\parallel$: $T = I$, the axes are parallel",
    "perp": r"$\perp$: $T = R_x(90^\circ)$, the axes are perpendicular and offset by the link (skew)",
    "perpz": r"$\perp_z$: $T = R_y(90^\circ)$, the axes are perpendicular and intersect (the child axis "
    "lies along the link)",
}


def symbol_kind(symbol: sp.Symbol) -> Kind:
    return _kind_of(symbol.name)


@lru_cache(maxsize=1 << 12)
def _kind_of(name: str) -> Kind:
    """The first kind whose pattern the name matches (asked for every symbol a document lists, twice)."""
    return next(kind for kind in KINDS if kind.pattern.fullmatch(name))


def _dot(i: int, accent: str = "dot") -> str:
    return rf"\{accent}{{\theta}}_{{{i}}}"


def products(n: int) -> list[tuple[int, int]]:
    """The rate pairs (j, k), j < k, in the order of B's columns (lexicographic)."""
    return [(j, k) for j in range(1, n + 1) for k in range(j + 1, n + 1)]


def _vector_lines(name: str, items: Sequence[str], budget: float = 400.0) -> str:
    """``name = (a, b, ...)^T`` as one display, broken into aligned lines when it is too wide."""
    lines: list[list[str]] = [[]]
    width = latex_width(name + "=")
    for item in items:
        item_width = latex_width(item) + 5.0
        if lines[-1] and width + item_width > budget:
            lines.append([])
            width = 20.0
        lines[-1].append(item)
        width += item_width
    if len(lines) == 1:
        return rf"{name} = \bigl({', '.join(items)}\bigr)^{{T}}"
    body = [", ".join(line) for line in lines]
    rows = [
        rf"{name} &= \bigl({body[0]},",
        *(rf"&\quad {row}," for row in body[1:-1]),
        rf"&\quad {body[-1]}\bigr)^{{T}}",
    ]
    return "\\begin{aligned}\n" + "\\\\\n".join(rows) + "\n\\end{aligned}"


def _equation(spec: ChainSpec) -> str:
    n = spec.numlinks
    terms = [r"M\,\ddot{\theta}"]
    if n > 1:
        terms.append(r"B\,[\dot{\theta}\dot{\theta}]")
    terms.append(r"C\,[\dot{\theta}^{2}]")
    terms += [rf"G_{{{w}}}\,g_{{{w}}}" for w in spec.gravity_axes]
    return r"\tau = " + " + ".join(terms)


def _products_display(n: int) -> str:
    return _vector_lines(r"[\dot{\theta}\dot{\theta}]", [_dot(j) + _dot(k) for j, k in products(n)])


def _squares_display(n: int) -> str:
    return _vector_lines(r"[\dot{\theta}^{2}]", [f"{_dot(i)}^{{2}}" for i in range(1, n + 1)])


def _gravity_item(spec: ChainSpec) -> str:
    if spec.gravity == "all":
        return r"$G_x$, $G_y$, $G_z$: the coefficients of $g_x$, $g_y$, $g_z$ in $\tau$ (gravity: all)"
    shown = spec.gravity[-1]
    hidden = ", ".join(f"$G_{w}$" for w in "xyz" if w != shown)
    return (
        f"$G_{shown}$: the coefficient of $g_{shown}$ in $\\tau$; {hidden} are derived but not shown "
        f"(gravity: {spec.gravity})"
    )


# -- the symbols of a document -------------------------------------------------------------------


def _atoms(derivation: Derivation, shown: Sequence[sp.Expr] = ()) -> list[sp.Expr]:
    exprs = [e for name in derivation.published for e in derivation.matrices[name]]
    return [*exprs, *(definition for _, definition in derivation.constants), *shown]


def document_symbols(
    derivation: Derivation, temporaries: Iterable[sp.Symbol] = (), shown: Sequence[sp.Expr] = ()
) -> list[sp.Symbol]:
    """Every symbol a chain's document shows: angles, parameters, constants, temporaries, gravity, and those
    of the other expressions it shows (`shown`: the base parameters and Y_b)."""
    return _document_symbols(derivation, _symbols_and_trig(_atoms(derivation, shown))[0], temporaries)


def _document_symbols(
    derivation: Derivation, in_expressions: set[sp.Symbol], temporaries: Iterable[sp.Symbol]
) -> list[sp.Symbol]:
    """document_symbols, given the symbols found in the document's expressions."""
    found = in_expressions | set(derivation.angles)
    found |= {sym for sym, _ in derivation.constants}
    found |= set(temporaries)
    found |= {symbols.by_name(f"g_{w}") for w in derivation.spec.gravity_axes}
    return sorted(found, key=_symbol_order)


def _symbol_order(symbol: sp.Symbol) -> tuple[int, tuple[int, ...], str]:
    kind = symbol_kind(symbol)
    numbers = tuple(int(n) for n in re.findall(r"\d+", symbol.name))
    return KINDS.index(kind), numbers, symbol.name


def _shorthands(trig: Iterable[sp.Expr]) -> tuple[list[tuple[str, tuple[int, ...]]], sp.Expr | None]:
    """The sine/cosine shorthands a document uses (letter, angle indices), and one angle it writes out, from
    the sines and cosines it shows."""
    found: set[tuple[str, tuple[int, ...]]] = set()
    written_out: list[sp.Expr] = []
    for atom in trig:
        indices = notation.shorthand_indices(atom.args[0])
        if indices is None:
            written_out.append(atom)
        else:
            found.add(("s" if isinstance(atom, sp.sin) else "c", indices))
    ordered = sorted(found, key=lambda item: (len(item[1]), item[1], item[0]))
    example = min(written_out, key=lambda e: (len(notation.text(e)), notation.text(e))) if written_out else None
    return ordered, example


def _symbols_and_trig(exprs: Iterable[sp.Expr]) -> tuple[set[sp.Symbol], set[sp.Expr]]:
    """The symbols and the sines and cosines in the expressions: one walk, each shared subexpression once
    (the entries of a big chain share most of theirs; free_symbols and atoms walk every one afresh)."""
    seen: set[sp.Basic] = set()
    found: set[sp.Symbol] = set()
    trig: set[sp.Expr] = set()
    stack: list[sp.Basic] = list(exprs)
    while stack:
        expr = stack.pop()
        if expr in seen:
            continue
        seen.add(expr)
        if isinstance(expr, sp.Symbol):
            found.add(expr)
        elif isinstance(expr, (sp.sin, sp.cos)):
            trig.add(expr)
        stack.extend(expr.args)
    return found, trig


def _symbol_items(
    derivation: Derivation,
    temporaries: Sequence[sp.Symbol],
    shown: Sequence[sp.Expr] = (),
    base: Sequence[sp.Symbol] = (),
) -> list[str]:
    in_expressions, trig = _symbols_and_trig(_atoms(derivation, shown))  # one walk for both
    by_kind: dict[str, list[sp.Symbol]] = {}
    for symbol in _document_symbols(derivation, in_expressions, temporaries):
        by_kind.setdefault(symbol_kind(symbol).key, []).append(symbol)
    if base:  # every beta, MX_4 too (a standard parameter nothing regroups into), not only the R-names
        by_kind["base parameter"] = list(base)
    items = []
    for kind in KINDS:
        members = by_kind.get(kind.key)
        if not members:
            continue
        names = _member_list([notation.latex(symbol) for symbol in members])
        generic = "" if kind.key in ("parameter", "gravity") else f" (${kind.generic}$)"
        items.append(f"{names}{generic}: {kind.meaning}")
        if kind.key == "angle":
            items.append(_trig_item(trig))
    return [item for item in items if item]


def _member_list(latex: Sequence[str]) -> str:
    """Symbols as prose a line may break in: each its own math; a long run of one family shortened."""
    if len(latex) > 6:
        return f"${latex[0]}$, ${latex[1]}$, $\\dots$, ${latex[-1]}$ ({len(latex)} in all)"
    return ", ".join(f"${tex}$" for tex in latex)


def _trig_item(trig: Iterable[sp.Expr]) -> str:
    used, example = _shorthands(trig)
    if not used and example is None:
        return ""
    printer = notation.ChainLatexPrinter()
    names = ", ".join(f"${printer._shorthand(letter, indices)}$" for letter, indices in used)
    text = r"$s_i = \sin\theta_i$, $c_i = \cos\theta_i$"
    sums = [(letter, indices) for letter, indices in used if len(indices) > 1]
    if sums:
        letter, indices = sums[0]
        angles = " + ".join(rf"\theta_{{{i}}}" for i in indices)
        function = r"\sin" if letter == "s" else r"\cos"
        text += f", and for a sum of angles ${printer._shorthand(letter, indices)} = {function}({angles})$"
    if names:
        text = f"{names}: " + text
    if example is not None:
        text += f"; other angles are written out, e.g. ${notation.latex(example)}$"
    return text


# -- options and frames ----------------------------------------------------------------------------


def _links_text(indices: Sequence[int]) -> str:
    if len(indices) == 1:
        return f"link {indices[0]}"
    return "links " + ", ".join(str(i) for i in indices[:-1]) + f" and {indices[-1]}"


def _cog_items(spec: ChainSpec) -> list[str]:
    """Where each link's COG is, links with the same rule together ({i}: the link, or i for several)."""
    groups: dict[str, list[int]] = {}
    for link in spec.links:
        if link.cog_vector is not None:
            coordinates = ", ".join(_quantity_latex(q) for q in link.cog_vector)
            key = f"at $({coordinates})$ in frame ${{i}}$ (cog: vector)"
        elif link.cog == 0:
            key = r"at an explicit distance $L_{{cog\,{i}}}$ from joint ${i}$ along $x_{{{i}}}$ (cog: 0)"
        elif link.cog == 1:
            key = "at the end of the link, $L_{{{i}}}$ along $x_{{{i}}}$ (cog: 1)"
        else:
            key = (
                f"at ${_fraction_latex(link.cog)}\\,L_{{{{{{i}}}}}}$ along $x_{{{{{{i}}}}}}$"
                f" (cog: {notation.option_number(link.cog)})"
            )
        groups.setdefault(key, []).append(link.index)
    items = []
    for key, indices in groups.items():
        index = "i" if len(indices) > 1 else str(indices[0])
        items.append(
            f"COG of {_links_text(indices)} " + key.replace("{i}", index).replace("{{", "{").replace("}}", "}")
        )
    return items


def _quantity_latex(quantity: Fraction | str) -> str:
    if isinstance(quantity, Fraction):
        return _fraction_latex(quantity)
    return notation.latex(symbols.by_name(quantity))


def _fraction_latex(value: Fraction) -> str:
    return notation.latex(sp.Rational(value.numerator, value.denominator))


def _inertia_item(inertia: int | str) -> str:
    if inertia == 0:
        return "point masses (inertia: 0): the links have no inertia about their COGs"
    if inertia == 1:
        return (
            r"diagonal inertia (inertia: 1): $\mathrm{diag}(I_{xx\,i}, I_{yy\,i}, I_{zz\,i})$ about the COG of "
            "link $i$, along the axes of frame $i$"
        )
    return "the full inertia tensor (inertia: full) of link $i$ about its COG, in frame $i$"


ARMATURE_ITEM = (
    r"rotors (armature: 1): the drive of joint $i$ adds $I_{a\,i}\,\ddot{\theta}_i$ to $\tau_i$, so $I_{a\,i}$ "
    r"is on the diagonal of $M$: the rotor's inertia reflected through its gear, as Pinocchio's armature (the "
    r"rotors' gyroscopic terms left out)"
)


_BASE_ORIGIN = "the base origin"
_ROOT_TURN = {"perp": r"R_x(90^\circ)\,", "perpz": r"R_y(90^\circ)\,"}


def _first_frame(link: LinkSpec) -> tuple[str, str]:
    """(rotation, place) of frame 1 in the base frame, as the engine builds it: R_01 = T Rz(zero) Rz(axis theta_1)
    (T the relation of link 1 to the base), its origin the base origin moved by the offset along z_1."""
    angle = r"\theta_1" if link.axis > 0 else r"-\theta_1"
    if link.zero:
        turn = yaml_number(signed_degrees(link.zero))
        angle = f"{turn}^\\circ + {angle}" if link.axis > 0 else f"{turn}^\\circ {angle}"
    rotation = f"$R_{{01}} = {_ROOT_TURN.get(link.relation or '', '')}R_z({angle})$"
    place = _BASE_ORIGIN
    if link.offset is not None:
        place = f"${_quantity_latex(link.offset)}$ along $z_1$ from the base origin"
    return rotation, place


def _at_latex(link: LinkSpec) -> str:
    """LaTeX of the joint's place at: in its parent's frame, or "" (at the end of its parent link). An offset
    is measured from this place, as the engine adds it: at + d z_i."""
    return "" if link.at is None else "(" + ", ".join(_quantity_latex(q) for q in link.at) + ")"


def _joint_items(spec: ChainSpec) -> list[str]:
    items = []
    first = spec.links[0]
    if first.relation in _ROOT_TURN:
        symbol = notation.RELATION_LATEX[first.relation]
        items.append(f"link 1 is ${symbol}$ to the base: {_first_frame(first)[0]}")
    for link in spec.links:
        i = link.index
        place = _at_latex(link)
        if link.offset is not None:  # measured from where the joint is placed: at:, else the end of its parent
            if place:
                start = f"${place}$ in frame {link.parent} (not from the end of link {link.parent})"
            else:
                start = "the base origin" if link.parent == 0 else f"the end of link {link.parent}"
            items.append(f"joint {i} sits ${_quantity_latex(link.offset)}$ along its axis from {start}")
        elif place:
            items.append(f"joint {i} sits at ${place}$ in frame {link.parent} (not at the end of link {link.parent})")
        if link.zero:
            turn = yaml_number(signed_degrees(link.zero))
            items.append(f"frame {i} is turned by a further ${turn}^\\circ$ about $z_{{{i}}}$ at $\\theta_{{{i}}} = 0$")
        if link.axis < 0:
            items.append(
                f"joint {i} turns about $-z_{{{i}}}$: a positive $\\theta_{{{i}}}$ turns it clockwise about $z_{{{i}}}$"
            )
    if spec.values:
        given = ", ".join(
            f"${notation.latex(symbols.by_name(name))} = {_fraction_latex(v)}$" for name, v in spec.values
        )
        items.append(
            f"numbers given for parameters: {given}; numbers are written as exact decimals where they end, else as"
            f" fractions, and one longer than a double holds (more than {notation.EXACT_DIGITS} significant"
            f" digits, or a fraction with more than {notation.EXACT_DIGITS} digits above or below the line, as a"
            f" zero angle that is not a quarter turn gives) to {notation.EXACT_DIGITS} significant digits"
        )
    elif rounds_numbers(spec):
        items.append(
            f"numbers are exact fractions but for those longer than a double holds (more than"
            f" {notation.EXACT_DIGITS} digits above or below the line, as a zero angle that is not a quarter turn"
            f" gives), written to {notation.EXACT_DIGITS} significant digits"
        )
    return items


def rounds_numbers(spec: ChainSpec) -> bool:
    """Whether the chain's documents round numbers too long for a double: values given, or a zero angle that
    is not a quarter turn (its exactly orthogonal rotation has entries with 18-digit denominators)."""
    return bool(spec.values) or any(link.zero % 90 for link in spec.links)


#: An example of g for each gravity option: the one axis the documents show, or -y (the family's "down")
_GRAVITY_EXAMPLE = {"g_x": ("[9.81, 0, 0]", "x"), "g_z": ("[0, 0, 9.81]", "z")}


def _short_frame_items(relations: Iterable[str], tree: str | None, gravity: str = "all") -> list[str]:
    present = [_SHORT_RELATION[r] for r in ("par", "perp", "perpz") if r in set(relations)]
    frames = r"frames (Craig): joint $i$ turns about $z_i$, link $i$ lies along $x_i$"
    if present:  # one link has no parent-to-child transform to name
        frames += r"; from parent to child $T\,R_z(\theta_i)$ with " + ", ".join(present)
    items = [frames]
    if tree:
        items.append(f"tree: {tree}")
    example, axis = _GRAVITY_EXAMPLE.get(gravity, ("[0, 9.81, 0]", "y"))
    items.append(rf"$g$ is the upward acceleration of the base ($g = {example}$ for gravity along $-{axis}$)")
    return items


_SHORT_RELATION = {
    "par": r"$\parallel$: $T = I$",
    "perp": r"$\perp$: $T = R_x(90^\circ)$",
    "perpz": r"$\perp_z$: $T = R_y(90^\circ)$",
}


def _frame_items(specs: Sequence[ChainSpec]) -> list[str]:
    """The frames of a set of chains: frame 1 as each has it (the same for all, or chain by chain), the
    relations between a parent and a child frame, gravity, the joints placed off the end of their parent link."""
    relations = {r for spec in specs for link in spec.links[1:] for r in [link.relation] if r}
    firsts: dict[tuple[str, str], list[str]] = {}
    for spec in specs:
        firsts.setdefault(_first_frame(spec.links[0]), []).append(spec.name)
    if len(firsts) == 1:
        ((rotation, place),) = firsts
        where = "shares the base origin" if place == _BASE_ORIGIN else f"sits {place}"
        first = f"frame 1 {where}, {rotation}"
    else:
        first = "frame 1 sits " + "; ".join(
            f"at {place}, {rotation} ({', '.join(names)})" for (rotation, place), names in firsts.items()
        )
    items = [r"frames (Craig): joint $i$ turns about $z_i$ of frame $i$; link $i$ lies along $x_i$; " + first]
    if relations:
        items.append(
            r"from a parent frame to a child frame: $T\,R_z(\theta_i)$, with "
            + "; ".join(_RELATION_MEANING[r] for r in ("par", "perp", "perpz") if r in relations)
        )
    items.append(
        r"gravity: $g = [g_x, g_y, g_z]$ is the upward acceleration of the base (with gravity along $-y$, "
        r"$g = [0, 9.81, 0]$); $G_w$ is the coefficient of $g_w$ in $\tau$"
    )
    if any(spec.is_branched for spec in specs):
        placed = [link for spec in specs for link in spec.links if link.at is not None]
        items.append(
            "trees (branched chains): every child of a link sits at the end of that link, $[L_i, 0, 0]$"
            + (", but for the joints placed with at: below" if placed else "")
        )
    for spec in specs:
        for link in spec.links:
            if link.at is not None:
                where = f"${_at_latex(link)}$ in frame {link.parent} (at:)"
                if link.offset is None:
                    where = f"at {where}"
                else:  # the offset runs from the place at:, as the engine adds it
                    where = f"${_quantity_latex(link.offset)}$ along its axis (offset:) from {where}"
                chain = f" of {spec.name}" if len(specs) > 1 else ""
                items.append(f"joint {link.index}{chain} sits {where}, not at the end of link {link.parent}")
    return items


# -- the legends -------------------------------------------------------------------------------------


def chain_legend(
    derivation: Derivation,
    temporaries: Sequence[sp.Symbol] = (),
    full_in: str = "",
    shown: Sequence[sp.Expr] = (),
    base: Sequence[sp.Symbol] = (),
) -> Legend:
    """The short legend of one chain's document (full_in names where the full one is, if anywhere); `shown`
    are the other expressions the document shows (the base parameters and Y_b), `base` the base parameters
    beta themselves (named ZZ_1R where others are regrouped into them, else by their standard name)."""
    base_parameters = len(base)
    spec = derivation.spec
    n = spec.numlinks
    displays = [_equation(spec)]
    items = []
    if n > 1:
        displays.append(_products_display(n))
        pairs = len(products(n))
        items.append(
            f"$[\\dot{{\\theta}}\\dot{{\\theta}}]$: the products of the joint rates, $j < k$, in this order; "
            f"$B$ is ${n} \\times {pairs}$ and its column $k$ multiplies the $k$-th product"
        )
    else:
        items.append(r"one joint: no products $\dot{\theta}_j\dot{\theta}_k$ ($j < k$), so there is no $B$ term")
    displays.append(_squares_display(n))
    items.append(f"$[\\dot{{\\theta}}^{{2}}]$: the squares of the rates; $C$ is ${n} \\times {n}$")
    items.append(_gravity_item(spec))
    if base_parameters:
        items.append(
            rf"$\tau = Y_b\,\beta$: the same torques, linear in the {base_parameters} base parameters $\beta$ "
            r"(see Base parameters)"
        )
    tree = notation.tree_note(spec) if spec.is_branched else None
    options = [*_cog_items(spec), _inertia_item(spec.inertia), *([ARMATURE_ITEM] if spec.armature else [])]
    options += _joint_items(spec)
    frames = _short_frame_items([r for r in spec.relations if r], tree, spec.gravity)
    if full_in:
        frames.append(f"the full notation is {full_in}")
    return Legend(
        (
            Group("Equation of motion", tuple(displays), tuple(items), run_in=True),
            Group("Symbols", (), tuple(_symbol_items(derivation, temporaries, shown, base)), run_in=True),
            Group("Options and frames", (), tuple(options + frames), run_in=True),
        )
    )


def full_legend(
    derivations: Sequence[Derivation], temporaries: Iterable[sp.Symbol] = (), base_parameters: bool = True
) -> Legend:
    """The full legend, once for a set of chains (a master document); base_parameters: the chains'
    documents have the base-parameter section (tau = Y_b beta)."""
    specs = [d.spec for d in derivations]
    sizes = sorted({spec.numlinks for spec in specs})
    equation = (
        r"\tau = M(\theta)\,\ddot{\theta} + B(\theta)\,[\dot{\theta}\dot{\theta}] + C(\theta)\,[\dot{\theta}^{2}]"
        r" + G_{x}(\theta)\,g_{x} + G_{y}(\theta)\,g_{y} + G_{z}(\theta)\,g_{z}"
    )
    displays = [equation, *(_products_display(n) for n in sizes if n > 1)]
    shapes = "; ".join(
        f"${n} \\times {len(products(n))}$ for ${n}$ links" if n > 1 else "none for one link" for n in sizes
    )
    items = [
        r"$\tau$: the joint torques; $\theta$, $\dot{\theta}$, $\ddot{\theta}$: the joint angles, rates and "
        r"accelerations (columns); $M$ the mass matrix",
        r"$[\dot{\theta}\dot{\theta}]$: the $n(n-1)/2$ products $\dot{\theta}_j\dot{\theta}_k$, $j < k$, in "
        f"lexicographic order (written out above for the chains here); $B$ the Coriolis matrix: {shapes}",
        r"$[\dot{\theta}^{2}]$: the $n$ squares $\dot{\theta}_i^{2}$; $C$ the centrifugal matrix, $n \times n$",
        r"$G_x$, $G_y$, $G_z$: the coefficients of $g_x$, $g_y$, $g_z$ in $\tau$; a chain's gravity option "
        r"says which are shown (all, or one of $g_x$, $g_y$, $g_z$)",
    ]
    if base_parameters:
        items.append(
            r"$\tau = Y\,\pi = Y_b\,\beta$: the torques are linear in the standard inertial parameters $\pi$ "
            r"and in the base parameters $\beta$, the combinations of them that the torques determine; "
            r"$Y_b$, the base regressor, holds the rates, accelerations and all three components of $g$, and "
            r"its too-wide entries are temporaries $t_k$ like those of the other matrices"
        )
    kinds: dict[str, None] = {}
    for derivation in derivations:
        for symbol in document_symbols(derivation):
            kinds.setdefault(symbol_kind(symbol).key, None)
    if any(True for _ in temporaries):
        kinds.setdefault("temporary", None)
    if base_parameters:
        for key in ("rate", "acceleration", "standard parameter", "base parameter", "temporary", "gravity"):
            kinds.setdefault(key, None)
    symbol_items = []
    for kind in KINDS:
        if kind.key in kinds and kind.key != "parameter":
            symbol_items.append(f"${kind.generic}$: {kind.meaning}")
            if kind.key == "angle":
                symbol_items.append(
                    r"$s_i = \sin\theta_i$, $c_i = \cos\theta_i$; for a sum of angles $c_{23} = \cos(\theta_2 + "
                    r"\theta_3)$, $s_{123} = \sin(\theta_1 + \theta_2 + \theta_3)$, with commas from index 10 on "
                    r"($c_{1,10}$); other angles are written out, e.g. $\cos(2\,\theta_2 + \theta_3)$"
                )
    if "parameter" in kinds:
        symbol_items.append("other names: parameters named in a chain's spec")
    options: dict[str, None] = {}
    for spec in specs:
        for item in (*(_cog_general(link.cog, link.cog_vector) for link in spec.links), _inertia_item(spec.inertia)):
            options.setdefault(item, None)
        if spec.armature:
            options.setdefault(ARMATURE_ITEM, None)
    frames = _frame_items(specs)
    text = [
        "each matrix display is followed, in the .tex files, by one % line per entry in column-major order: "
        "the entry in MATLAB syntax (theta_2, Lcog3, a_4, powers as in MATLAB), exact; tools read these lines "
        f"(an entry longer than {TEXT_LINE_LIMIT:,} characters goes on in further % lines, each but the last "
        "ending in MATLAB's continuation ...)",
        "the .md and .org files carry the same entries as MATLAB code blocks that run in order in Octave or "
        "MATLAB once the angles and parameters are set",
    ]
    return Legend(
        (
            Group("Equation of motion", tuple(displays), tuple(items)),
            Group("Symbols", (), tuple(symbol_items)),
            Group("Frames and gravity", (), tuple(frames)),
            Group("Options", (), tuple(options)),
            Group("Text expressions", (), tuple(text)),
        )
    )


def _cog_general(cog: Fraction, vector: tuple | None) -> str:
    if vector is not None:
        return "cog: vector: the COG of link $i$ at $(x_{cog\\,i}, y_{cog\\,i}, z_{cog\\,i})$ in frame $i$"
    if cog == 0:
        return r"cog: 0: the COG of link $i$ at an explicit distance $L_{cog\,i}$ from joint $i$, along $x_i$"
    if cog == 1:
        return "cog: 1: the COG at the end of the link, $L_i$ along $x_i$"
    return f"cog: {notation.option_number(cog)}: the COG of link $i$ at ${_fraction_latex(cog)}\\,L_i$ along $x_i$"
