"""Width of printed math LaTeX, estimated the way TeX sets it (Computer Modern glyph widths, math spacing).

The layout (layout.py) asks for the width of every matrix entry, term and line it considers: thousands of
strings for a big chain, so reading them must be cheap. Our printers write a small subset of LaTeX
(letters, digits, ``+-=()``, groups, ``_`` and ``^``, ``\\frac``, ``\\left``/``\\right``, ``\\theta``,
``\\dot``, ``\\cos``, ``\\,`` ...): `parse` reads that subset with one regular expression and falls back to
pylatexenc, a full LaTeX parser, for anything else. Both give the same tree (tests/test_texwidth.py);
`latex_width` walks it. `joined_width` adds up printed pieces measured one by one (a FractionPiece from its
numerator's and denominator's pieces), so that a factor recurring in thousands of terms is read once.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from functools import lru_cache

from pylatexenc import latexwalker
from pylatexenc.latexwalker import LatexCharsNode, LatexGroupNode, LatexMacroNode, LatexNode

__all__ = [
    "MEDIUM_SPACE_PT",
    "FractionPiece",
    "Node",
    "clear_memos",
    "joined_width",
    "latex_width",
    "parse",
    "parse_fast",
    "parse_pylatexenc",
]

# Glyph widths in pt of cmmi10 letters and cmr10 digits/punctuation (text size) and of their 7 pt
# versions (script size), as measured by TeX.
_LETTERS = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
_LETTER_TEXT = (
    5.29, 4.29, 4.33, 5.20, 4.66, 5.97, 5.13, 5.76, 3.45, 4.69, 5.52, 3.18, 8.78, 6.00, 4.85, 5.03, 4.82,
    4.79, 4.69, 3.61, 5.72, 5.21, 7.43, 5.72, 5.26, 5.09, 7.50, 8.09, 7.86, 8.56, 7.96, 7.82, 7.86, 9.12,
    5.18, 6.51, 9.21, 6.81, 10.79, 9.12, 7.91, 7.81, 7.91, 7.67, 6.71, 7.23, 7.92, 8.06, 10.83, 9.07, 8.03, 7.54,
)  # fmt: skip
_LETTER_SCRIPT = (
    4.34, 3.52, 3.57, 4.16, 3.79, 4.68, 4.15, 4.68, 2.83, 3.71, 4.42, 2.57, 7.10, 4.94, 3.95, 4.12, 3.92,
    3.93, 3.77, 3.02, 4.73, 4.25, 5.97, 4.53, 4.31, 4.11, 6.01, 6.38, 6.23, 6.75, 6.26, 6.15, 6.23, 7.08,
    4.09, 5.08, 7.21, 5.49, 8.38, 7.08, 6.30, 6.17, 6.30, 6.06, 5.29, 5.80, 6.20, 6.44, 8.60, 7.10, 6.42, 5.94,
)  # fmt: skip
_GLYPHS: tuple[dict[str, float], dict[str, float]] = (
    {**dict(zip(_LETTERS, _LETTER_TEXT)), **dict.fromkeys("0123456789", 5.0), "(": 3.89, ")": 3.89, "[": 2.78,
     "]": 2.78, ",": 2.78, "/": 5.0, "+": 7.78, "-": 7.78, "=": 7.78, ".": 2.78, "'": 2.75},
    {**dict(zip(_LETTERS, _LETTER_SCRIPT)), **dict.fromkeys("0123456789", 3.99), "(": 3.13, ")": 3.13,
     "[": 2.26, "]": 2.26, ",": 2.38, "/": 4.10, "+": 6.14, "-": 6.25, "=": 6.14, ".": 2.38, "'": 2.5},
)  # fmt: skip
_MACROS: dict[str, tuple[float, float]] = {
    "theta": (4.97, 4.02),
    "cos": (13.39, 10.71),
    "sin": (12.28, 9.85),
    "tan": (13.89, 11.1),
    ",": (1.67, 1.37),
    ":": (2.22, 1.8),
    ";": (2.78, 2.3),
    "quad": (10.0, 10.0),
    "qquad": (20.0, 20.0),
    "cdots": (13.33, 10.0),
    "dots": (13.33, 10.0),
    "perp": (7.78, 6.14),
    "parallel": (2.78, 2.26),
}
_THIN, _MEDIUM, _THICK = 1.67, 2.22, 2.78
MEDIUM_SPACE_PT = _MEDIUM  # the space TeX puts around a binary operator (+, -), each side
_SCRIPT_SPACE = 0.5
_NULL_DELIMITER = 1.2
_UNKNOWN_MACRO = 8.0


#: A parsed node: ("c", chars), ("g", children), ("m", macro name, argument node lists), or ("x",) for any
#: other construct (an alignment tab, a special character), which counts as an unknown symbol.
Node = tuple
#: The macros the fast reader knows, with the number of braced arguments pylatexenc gives them.
_FAST_MACROS: dict[str, int] = {
    **dict.fromkeys(_MACROS, 0),
    **dict.fromkeys(("left", "right", "bigl", "bigr", "big", "Bigl", "Bigr"), 0),
    "frac": 2,
    "dot": 1,
    "ddot": 1,
}
# A control word (and the spaces after it), a control symbol, a brace, a run of plain characters, other.
_TOKEN = re.compile(r"\\([A-Za-z]+)\s*|\\(.)|([{}])|([^\\{}&~%$#]+)|(.)", re.S)


class _NotFast(Exception):
    """The string uses LaTeX the fast reader does not know."""


class _FastReader:
    def __init__(self, tex: str) -> None:
        self.tokens = _TOKEN.findall(tex)
        self.index = 0

    def nodes(self, in_group: bool) -> list[Node]:
        out: list[Node] = []
        tokens = self.tokens
        while self.index < len(tokens):
            word, symbol, brace, chars, other = tokens[self.index]
            self.index += 1
            if chars:
                if out and out[-1][0] == "c":
                    out[-1] = ("c", out[-1][1] + chars)
                else:
                    out.append(("c", chars))
            elif word or symbol:
                name = word or symbol
                count = _FAST_MACROS.get(name)
                if count is None:
                    raise _NotFast(name)
                out.append(("m", name, tuple(self.argument() for _ in range(count))))
            elif brace == "{":
                out.append(("g", self.nodes(True)))
            elif brace == "}":
                if not in_group:
                    raise _NotFast("unbalanced }")
                return out
            else:
                raise _NotFast(other)
        if in_group:
            raise _NotFast("unbalanced {")
        return out

    def argument(self) -> list[Node]:
        tokens = self.tokens
        while self.index < len(tokens) and tokens[self.index][3].isspace() and tokens[self.index][3]:
            self.index += 1
        if self.index >= len(tokens) or tokens[self.index][2] != "{":
            raise _NotFast("an argument that is not a braced group")
        self.index += 1
        return self.nodes(True)


def parse_pylatexenc(tex: str) -> list[Node]:
    """The node tree as pylatexenc reads the string (math mode, strict)."""
    walker = latexwalker.LatexWalker(tex, tolerant_parsing=False)
    nodes = walker.get_latex_nodes(parsing_state=walker.make_parsing_state(in_math_mode=True))[0]
    return _converted(nodes)


def _converted(nodelist: Sequence[LatexNode]) -> list[Node]:
    out: list[Node] = []
    for node in nodelist:
        if isinstance(node, LatexCharsNode):
            if out and out[-1][0] == "c":
                out[-1] = ("c", out[-1][1] + node.chars)
            else:
                out.append(("c", node.chars))
        elif isinstance(node, LatexGroupNode):
            out.append(("g", _converted(node.nodelist)))
        elif isinstance(node, LatexMacroNode):
            arguments = [a for a in (node.nodeargd.argnlist if node.nodeargd else []) if a is not None]
            out.append(("m", node.macroname, tuple(_converted(getattr(a, "nodelist", [a])) for a in arguments)))
        else:
            out.append(("x",))
    return out


def parse_fast(tex: str) -> list[Node] | None:
    """The node tree as the fast reader reads the string, or None where it uses LaTeX outside the subset."""
    try:
        return _FastReader(tex).nodes(False)
    except _NotFast:
        return None


def parse(tex: str) -> list[Node]:
    """The node tree of math LaTeX: the fast reader's where it knows every construct, else pylatexenc's."""
    nodes = parse_fast(tex)
    return parse_pylatexenc(tex) if nodes is None else nodes


class _Measure:
    """Adds up glyph widths and TeX's math spacing over a node tree (a close estimate)."""

    __slots__ = ("delimiter_next", "prev", "script_next")

    def __init__(self) -> None:
        self.prev = "open"  # atom class of the previous item: open, ord, bin, rel, op
        self.script_next = False
        self.delimiter_next = False

    def glyph(self, char: str, level: int) -> float:
        table = _GLYPHS[min(level, 1)]
        width = table.get(char, 5.0 if level == 0 else 4.0)
        return width * (0.78 if level >= 2 else 1.0)

    def nodes(self, nodelist: Sequence[Node], level: int, display: bool) -> float:
        total = 0.0
        for node in nodelist:
            total += self.node(node, level, display)
        return total

    def scripted(self, measure: float) -> float:
        self.prev = "ord"
        return measure + _SCRIPT_SPACE

    def node(self, node: Node, level: int, display: bool) -> float:
        kind = node[0]
        if kind == "c":
            return self.chars(node[1], level, display)
        if kind == "g":
            if self.script_next:
                self.script_next = False
                inner = _Measure().nodes(node[1], level + 1, False)
                return self.scripted(inner)
            inner = _Measure().nodes(node[1], level, display)
            spacing = self.spacing("ord", level)
            self.prev = "ord"
            return spacing + inner
        if kind == "m":
            return self.macro(node[1], node[2], level, display)
        return _UNKNOWN_MACRO

    def spacing(self, kind: str, level: int) -> float:
        """Space TeX puts before an atom of this kind after self.prev (text and display style only)."""
        if level > 0:
            return 0.0
        if kind == "bin":
            return 2 * _MEDIUM if self.prev not in ("open", "bin", "rel", "op") else 0.0
        if kind == "rel":
            return 2 * _THICK
        if kind in ("op", "inner") and self.prev in ("ord", "inner"):
            return _THIN
        if kind == "ord" and self.prev in ("op", "inner"):
            return _THIN
        return 0.0

    def fraction(self, widths: Sequence[float], level: int) -> float:
        """\\frac whose numerator and denominator measure `widths` on their own: the space before an inner
        atom, the wider part, and the null delimiters."""
        spacing = self.spacing("inner", level)
        self.prev = "inner"
        return spacing + max(widths, default=0.0) + 2 * _NULL_DELIMITER

    def chars(self, chars: str, level: int, display: bool) -> float:
        """The width of a run of plain characters from this measure's state, which it leaves as the run
        does (_run: the same digits, subscripts and signs recur in thousands of terms)."""
        total, self.prev, self.script_next, self.delimiter_next = _run(
            chars, level, display, self.prev, self.script_next, self.delimiter_next
        )
        return total

    def measure_chars(self, chars: str, level: int, display: bool) -> float:
        total = 0.0
        for char in chars:
            if char.isspace():
                continue
            if char in "_^":
                self.script_next = True
                continue
            if self.script_next:
                self.script_next = False
                total += self.scripted(self.glyph(char, level + 1))
                continue
            if self.delimiter_next:
                self.delimiter_next = False
                total += 4.6 if level == 0 and not display else 6.0 if level == 0 else 3.4
                continue
            if char in "+-" and self.prev not in ("open", "bin", "rel", "op"):
                total += self.spacing("bin", level) + self.glyph(char, level)
                self.prev = "bin"
            elif char == "=":
                total += self.spacing("rel", level) + self.glyph(char, level)
                self.prev = "rel"
            elif char in "([":
                total += self.glyph(char, level)
                self.prev = "open"
            elif char == ",":
                total += self.glyph(char, level) + (_THIN if level == 0 else 0.0)
                self.prev = "open"
            else:
                total += self.spacing("ord", level) + self.glyph(char, level)
                self.prev = "ord"
        return total

    def macro(self, name: str, arguments: tuple[list[Node], ...], level: int, display: bool) -> float:
        index = 0 if level == 0 else 1
        if name in ("left", "right", "bigl", "bigr", "big", "Bigl", "Bigr"):
            self.delimiter_next = True
            spacing = _THIN if level == 0 and name in ("left", "right") else 0.0
            self.prev = "open" if name in ("left", "bigl", "Bigl") else "inner"
            return spacing
        if name == "frac":
            inner = _fraction_level(level, display)
            return self.fraction([_Measure().nodes(argument, inner, False) for argument in arguments], level)
        if name in ("dot", "ddot"):  # an accent: as wide as its argument
            spacing = self.spacing("ord", level)
            inner = _Measure().nodes(arguments[0], level, display) if arguments else _UNKNOWN_MACRO
            if self.script_next:
                self.script_next = False
                return self.scripted(_Measure().nodes(arguments[0], level + 1, False) if arguments else inner)
            self.prev = "ord"
            return spacing + inner
        if name in ("cos", "sin", "tan"):
            spacing = self.spacing("op", level)
            self.prev = "op"
            return spacing + _MACROS[name][index]
        if name in (",", ":", ";", "quad", "qquad"):
            return _MACROS[name][index]
        widths = _MACROS.get(name, (_UNKNOWN_MACRO, 0.8 * _UNKNOWN_MACRO))
        if self.script_next:  # a symbol as a subscript: x_\theta
            self.script_next = False
            return self.scripted(widths[1])
        spacing = self.spacing("ord", level)
        self.prev = "ord"
        return spacing + widths[index]


@lru_cache(maxsize=1 << 16)
def _run(
    chars: str, level: int, display: bool, prev: str, script_next: bool, delimiter_next: bool
) -> tuple[float, str, bool, bool]:
    """(width, the state after them) of plain characters measured from a state (_Measure.chars)."""
    measure = _Measure()
    measure.prev, measure.script_next, measure.delimiter_next = prev, script_next, delimiter_next
    width = measure.measure_chars(chars, level, display)
    return width, measure.prev, measure.script_next, measure.delimiter_next


@lru_cache(maxsize=1 << 16)
def _tree(tex: str) -> list[Node]:
    """parse, remembered: a term is measured in text and display style and after different items."""
    return parse(tex)


def latex_width(tex: str, display: bool = False) -> float:
    """Estimated width in pt of math LaTeX at 10 pt: text style (a matrix cell) or display style."""
    return _piece(tex, display, "open")[0]


#: After an opening item or a binary operator TeX spaces the next atom alike (spacing() and chars() treat
#: both the same), so a piece measured after either has one width.
_SAME_START = {"bin": "open"}


@lru_cache(maxsize=1 << 17)
def _piece(tex: str, display: bool, start: str, level: int = 0) -> tuple[float, str | None]:
    """(width, atom class at its end) of a piece measured after an item of class `start`; the class is None
    when the piece leaves a script or a delimiter pending (what follows cannot be measured on its own)."""
    measure = _Measure()
    measure.prev = start
    width = measure.nodes(_tree(tex), level, display)
    return width, None if measure.script_next or measure.delimiter_next else measure.prev


class FractionPiece(str):
    """A piece that is one \\frac{...}{...}, with the pieces of its numerator and denominator: measured from
    them (each recurring factor read once) instead of as one long string."""

    numerator: tuple[str, ...]
    denominator: tuple[str, ...]

    def __new__(cls, tex: str, numerator: Sequence[str], denominator: Sequence[str]) -> FractionPiece:
        piece = super().__new__(cls, tex)
        piece.numerator, piece.denominator = tuple(numerator), tuple(denominator)
        return piece


def _fraction_level(level: int, display: bool) -> int:
    """The level a fraction's parts are set at: one style smaller, the same in a display."""
    return level if display else level + 1


def _fraction(piece: FractionPiece, display: bool, start: str, level: int) -> tuple[float, str]:
    """(width, "inner") of a FractionPiece after an item of class `start`, from its parts' joined pieces."""
    inner = _fraction_level(level, display)
    measure = _Measure()
    measure.prev = start
    widths = [_joined(part, False, inner) for part in (piece.numerator, piece.denominator)]
    return measure.fraction(widths, level), "inner"


def clear_memos() -> None:
    """Forget every measured string (for benchmarks that time the layout from cold)."""
    for cached in (_tree, _piece, _run):
        cached.cache_clear()


def joined_width(pieces: Sequence[str], display: bool = False) -> float:
    """latex_width of the pieces' concatenation, from each piece's own width (each measured once).

    The layout asks for the widths of long sums, of their terms and of lines made of terms: summing
    the terms' widths (with the spacing each gets after the piece before it) reads every term once
    instead of once per string it appears in. Pieces must each be whole groups (as printed terms and
    signs are); the result equals latex_width of the joined string up to the order of the additions.
    """
    return _joined(pieces, display, 0)


def _joined(pieces: Sequence[str], display: bool, level: int) -> float:
    """joined_width at a level (0 text or display style, 1 script style: a fraction's parts)."""
    total, state = 0.0, "open"
    for k, tex in enumerate(pieces):
        start = _SAME_START.get(state, state)
        if isinstance(tex, FractionPiece):
            width, end = _fraction(tex, display, start, level)
        else:
            width, end = _piece(tex, display, start, level)
        if end is None and k < len(pieces) - 1:
            return _piece("".join(pieces), display, "open", level)[0]
        total += width
        state = end or state
    return total
