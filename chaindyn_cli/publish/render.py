"""Derivations -> document text (.tex, .org, .md, master .tex, index .md). Pure: strings in, strings out.

Layout decisions are made here, in Python; the Jinja templates (one per format) only place them.

Wide matrices. The printed width of every entry is estimated from its LaTeX (a walk over pylatexenc's
parse tree with the Computer Modern glyph widths TeX uses, see `latex_width`). When a matrix row would run
past the text width (`TEXT_WIDTH_PT`, the master document's A4 page with 2 cm margins), the widest entries
are replaced, one expression at a time, by temporaries ``t_k`` until the matrix fits; equal expressions
share one ``t_k`` (and an entry equal to ``-t_k``'s expression prints as ``-t_k``). Each ``t_k`` is then
printed as its own display after the matrix, broken at top-level + and - signs (and inside a bracketed
factor when a single term is too long) into an ``aligned`` block. Long grouped constants ``a_k`` are broken
the same way. The ``% `` text lines right after ``\\[NAME=`` always hold every element of the full matrix,
exactly; each ``t_k`` display has its own ``% `` line too.

Dates. Every render function takes ``datetime``; when it is None the spec's ``meta.datetime`` is used,
then the environment variable SOURCE_DATE_EPOCH (formatted like ``21-Mar-2025 17:33:00``, UTC). Without any
of these a RenderError is raised: output never depends on the clock.
"""

from __future__ import annotations

import importlib.resources
import math
import os
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import cache, lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import jinja2
import sympy as sp
from pylatexenc import latexwalker
from pylatexenc.latexwalker import LatexCharsNode, LatexGroupNode, LatexMacroNode, LatexNode

import chaindyn_cli
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import ChainSpec
from chaindyn_cli.publish import notation

if TYPE_CHECKING:  # importlib.resources.abc is Python 3.11+
    from importlib.resources.abc import Traversable

__all__ = [
    "CHAIN_FORMATS",
    "PUBLISHED_ORDER",
    "TEXT_WIDTH_PT",
    "RenderError",
    "latex_width",
    "render_chain",
    "render_index",
    "render_master",
    "resolve_datetime",
    "template_dir",
]

CHAIN_FORMATS: tuple[str, ...] = ("tex", "org", "md")

#: The published chains come first in a master document, in the published order.
PUBLISHED_ORDER: tuple[str, ...] = ("dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3")

#: Page geometry of the master document; chain files are laid out for its text width.
PAPER, MARGIN_CM = "a4paper", 2
TEXT_WIDTH_PT = (210 - 2 * 10 * MARGIN_CM) / 25.4 * 72.27  # 483.7 pt
#: What a display may use: the text width less a margin for the estimate's error.
WIDTH_BUDGET_PT = TEXT_WIDTH_PT - 24
#: Displays cannot break across pages: taller ones are split (A4 with 2 cm margins has 731 pt).
MAX_DISPLAY_HEIGHT_PT = 520.0
_QUAD_PT = 10.0  # indentation of continuation lines
_MATRIX_COLSEP_PT = 10.0  # 2 \arraycolsep between bmatrix columns
_MAX_MATRIX_COLS = 10  # amsmath's default MaxMatrixCols

_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
_DATETIME = re.compile(r"\d{1,2}-[A-Za-z]{3}-\d{4} \d{1,2}:\d{2}(:\d{2})?")


class RenderError(ChaindynError):
    """A document cannot be rendered as asked (no date to stamp it with, a header field that breaks it)."""


# ---------------------------------------------------------------------------------------------------
# Templates
# ---------------------------------------------------------------------------------------------------


def _templates() -> Traversable:
    """Where the *.j2 templates are: the checkout's templates/ folder, else the installed package data."""
    checkout = Path(chaindyn_cli.__file__).resolve().parent.parent
    if (checkout / "pyproject.toml").is_file() and (checkout / "templates" / "chain.tex.j2").is_file():
        return checkout / "templates"
    return importlib.resources.files("chaindyn_cli.templates")


def template_dir() -> Path:
    """The templates as a folder on disk (for digests of their contents)."""
    found = _templates().joinpath("chain.tex.j2")
    if isinstance(found, Path):
        return found.parent
    raise RenderError("the chaindyn templates are not in a folder on disk (zipped install?)")


class _PackageLoader(jinja2.BaseLoader):
    """Loads templates as UTF-8 text, from a checkout or from an installed package (wheel, zip)."""

    def get_source(self, environment: jinja2.Environment, template: str) -> tuple[str, str, Callable[[], bool]]:
        found = _templates().joinpath(template)
        try:
            source = found.read_text(encoding="utf-8")
        except (FileNotFoundError, NotADirectoryError):
            raise jinja2.TemplateNotFound(template) from None
        if isinstance(found, Path):
            mtime = found.stat().st_mtime
            return source, str(found), lambda: found.stat().st_mtime == mtime
        return source, template, lambda: True


@cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=_PackageLoader(),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        newline_sequence="\n",
        autoescape=False,
    )


def _render_template(name: str, **context: object) -> str:
    return _environment().get_template(name).render(**context)


# ---------------------------------------------------------------------------------------------------
# Dates and header fields
# ---------------------------------------------------------------------------------------------------


def _format_epoch(epoch: int) -> str:
    """21-Mar-2025 17:33:00 in UTC, with English month names whatever the locale."""
    t = time.gmtime(epoch)
    return f"{t.tm_mday:02d}-{_MONTHS[t.tm_mon - 1]}-{t.tm_year} {t.tm_hour:02d}:{t.tm_min:02d}:{t.tm_sec:02d}"


def resolve_datetime(spec: ChainSpec | None = None, datetime: str | None = None) -> str:
    """The date stamp: the explicit argument, else spec.meta.datetime, else SOURCE_DATE_EPOCH, else an error."""
    value = datetime
    if value is None and spec is not None:
        value = spec.meta.datetime
    if value is None:
        epoch = os.environ.get("SOURCE_DATE_EPOCH")
        if epoch is None or not epoch.strip():
            where = f"{spec.source or spec.name}: " if spec is not None else ""
            raise RenderError(
                f"{where}no datetime: set meta.datetime in the spec or the environment variable "
                "SOURCE_DATE_EPOCH (seconds since 1970, UTC); documents are never stamped with the clock"
            )
        try:
            value = _format_epoch(int(epoch.strip()))
        except (ValueError, OverflowError, OSError):
            raise RenderError(f"SOURCE_DATE_EPOCH={epoch!r} is not a whole number of seconds") from None
    if not _DATETIME.fullmatch(value):
        where = f"{spec.source or spec.name}: meta.datetime: " if spec is not None and datetime is None else ""
        raise RenderError(
            f"{where}datetime {value!r} must look like 21-Mar-2025 17:33:00 (readers of % stamps expect it)"
        )
    return value


def _single_line(value: str, what: str) -> str:
    if "\n" in value or "\r" in value or r"\end{verbatim}" in value:
        raise RenderError(f"{what} {value!r} must be a single line of text")
    return value


def _number(value: Fraction) -> str:
    """0, 1, 0.5: a cog fraction the way the MATLAB header shows it."""
    return str(value.numerator) if value.denominator == 1 else repr(float(value))


def _options(spec: ChainSpec) -> list[str]:
    """The right-aligned option lines of the verbatim block (MATLAB's struct display)."""
    rows: list[tuple[str, str]] = [
        ("cog", _number(spec.cog)),
        ("inertia", str(spec.inertia)),
        ("numlinks", str(spec.numlinks)),
        ("gravity", f"'{spec.gravity}'"),
    ]
    if spec.is_branched:
        rows.append(("parents", "[" + " ".join(str(p) for p in spec.parents) + "]"))
    if any(link.cog != spec.cog for link in spec.links):
        rows.append(("cogs", "[" + " ".join(_number(link.cog) for link in spec.links) + "]"))
    return [f"{key:>12}: {value}" for key, value in rows]


@dataclass(frozen=True)
class _Header:
    name: str
    title: str
    nlinks: int
    type_line: str
    type_math: str
    type_note: str
    type_text: str
    mfilename: str
    outfilename: str
    datetime: str
    options: list[str]
    fields: list[tuple[str, str]]  # for Markdown tables and org properties


def _header(spec: ChainSpec, datetime: str | None) -> _Header:
    stamp = resolve_datetime(spec, datetime)
    mfilename = _single_line(spec.meta.mfilename or spec.name, "meta.mfilename")
    outfilename = _single_line(spec.meta.outfilename or f"{spec.name}.org", "meta.outfilename")
    title = " ".join(spec.title.split())
    type_text = notation.type_text(spec)
    fields = [("name", spec.name), ("title", title), ("type", type_text), ("numlinks", str(spec.numlinks))]
    if spec.is_branched:
        fields.append(("parents", " ".join(str(p) for p in spec.parents)))
    fields += [("relations", " ".join(r or "base" for r in spec.relations)), ("cog", _number(spec.cog))]
    if any(link.cog != spec.cog for link in spec.links):
        fields.append(("cogs", " ".join(_number(link.cog) for link in spec.links)))
    fields += [
        ("inertia", str(spec.inertia)),
        ("gravity", spec.gravity),
        ("mfilename", mfilename),
        ("outfilename", outfilename),
        ("datetime", stamp),
    ]
    return _Header(
        name=spec.name,
        title=title,
        nlinks=spec.numlinks,
        type_line=notation.type_line(spec),
        type_math=notation.type_math(spec),
        type_note=notation.tree_note(spec) if spec.is_branched else "",
        type_text=type_text,
        mfilename=mfilename,
        outfilename=outfilename,
        datetime=stamp,
        options=_options(spec),
        fields=fields,
    )


# ---------------------------------------------------------------------------------------------------
# Width of printed LaTeX
# ---------------------------------------------------------------------------------------------------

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
_SCRIPT_SPACE = 0.5
_NULL_DELIMITER = 1.2
_UNKNOWN_MACRO = 8.0


class _Measure:
    """Walks pylatexenc nodes and adds up glyph widths and TeX's math spacing (a close estimate)."""

    def __init__(self) -> None:
        self.prev = "open"  # atom class of the previous item: open, ord, bin, rel, op
        self.script_next = False
        self.delimiter_next = False

    def glyph(self, char: str, level: int) -> float:
        table = _GLYPHS[min(level, 1)]
        width = table.get(char, 5.0 if level == 0 else 4.0)
        return width * (0.78 if level >= 2 else 1.0)

    def nodes(self, nodelist: Sequence[LatexNode], level: int, display: bool) -> float:
        total = 0.0
        for node in nodelist:
            total += self.node(node, level, display)
        return total

    def scripted(self, measure: float) -> float:
        self.prev = "ord"
        return measure + _SCRIPT_SPACE

    def node(self, node: LatexNode, level: int, display: bool) -> float:
        if isinstance(node, LatexCharsNode):
            return self.chars(node.chars, level, display)
        if isinstance(node, LatexGroupNode):
            if self.script_next:
                self.script_next = False
                inner = _Measure().nodes(node.nodelist, level + 1, False)
                return self.scripted(inner)
            inner = _Measure().nodes(node.nodelist, level, display)
            spacing = self.spacing("ord", level)
            self.prev = "ord"
            return spacing + inner
        if isinstance(node, LatexMacroNode):
            return self.macro(node, level, display)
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

    def chars(self, chars: str, level: int, display: bool) -> float:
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

    def macro(self, node: LatexMacroNode, level: int, display: bool) -> float:
        name = node.macroname
        index = 0 if level == 0 else 1
        if name in ("left", "right", "bigl", "bigr", "big", "Bigl", "Bigr"):
            self.delimiter_next = True
            spacing = _THIN if level == 0 and name in ("left", "right") else 0.0
            self.prev = "open" if name in ("left", "bigl", "Bigl") else "inner"
            return spacing
        if name == "frac":
            args = [a for a in (node.nodeargd.argnlist if node.nodeargd else []) if a is not None]
            inner_level = level if display else level + 1
            widths = [_Measure().nodes(getattr(a, "nodelist", [a]), inner_level, False) for a in args]
            spacing = self.spacing("inner", level)
            self.prev = "inner"
            return spacing + max(widths, default=0.0) + 2 * _NULL_DELIMITER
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
def latex_width(tex: str, display: bool = False) -> float:
    """Estimated width in pt of math LaTeX at 10 pt: text style (a matrix cell) or display style."""
    walker = latexwalker.LatexWalker(tex, tolerant_parsing=False)
    nodes = walker.get_latex_nodes(parsing_state=walker.make_parsing_state(in_math_mode=True))[0]
    return _Measure().nodes(nodes, 0, display)


# ---------------------------------------------------------------------------------------------------
# Layout: which entries become temporaries, how long expressions break
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Block:
    """One display (a matrix, a grouped constant or a temporary) and its text expressions.

    `tex` is what follows ``\\[NAME=`` in a .tex file; `math` is the whole display for .md and .org.
    `texts` are the MATLAB text expressions in column-major order; `code` the same as MATLAB statements.
    """

    name: str
    role: str  # "matrix", "constant" or "temporary"
    shape: tuple[int, int]
    tex: str
    math: str
    texts: tuple[str, ...]
    code: tuple[str, ...]
    before: str | None = None  # a word printed before the display ("where")
    setup: tuple[str, ...] = ()  # LaTeX lines the display needs first (\setcounter{MaxMatrixCols}{..})


@dataclass(frozen=True)
class Section:
    """One published quantity: its matrix, then the temporaries (and for M the constants) it uses."""

    name: str
    blocks: tuple[Block, ...]

    @property
    def code(self) -> tuple[str, ...]:
        """MATLAB statements of the matrix and its constants (temporaries are only a typesetting aid)."""
        return tuple(line for block in self.blocks if block.role != "temporary" for line in block.code)


@dataclass
class _Temporaries:
    """Document-wide temporaries: one t_k per distinct expression, numbered in order of first use."""

    by_expr: dict[sp.Expr, sp.Symbol] = field(default_factory=dict)
    order: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)

    def lookup(self, expr: sp.Expr) -> sp.Expr | None:
        """t_k or -t_k standing for expr, if there is one."""
        if expr in self.by_expr:
            return self.by_expr[expr]
        if -expr in self.by_expr:
            return -self.by_expr[-expr]
        return None

    def name(self, expr: sp.Expr) -> sp.Expr:
        """t_k (or -t_k) for expr, making a new t_k for a new expression (kept without a leading minus)."""
        found = self.lookup(expr)
        if found is not None:
            return found
        negative = bool(expr.could_extract_minus_sign())
        key = -expr if negative else expr
        symbol = symbols.temporary(len(self.order) + 1)
        self.by_expr[key] = symbol
        self.order.append((symbol, key))
        return -symbol if negative else symbol


@lru_cache(maxsize=1 << 16)
def _latex(expr: sp.Expr) -> str:
    """notation.latex, memoised: the layout loops ask for the same entries many times."""
    return notation.latex(expr)


def _name_latex(name: str) -> str:
    """The LaTeX of a quantity's name: a_1 -> a_{1}, G_x -> G_{x}, M -> M."""
    head, _, tail = name.partition("_")
    return f"{head}_{{{tail}}}" if tail else head


def _prefix_width(name: str) -> float:
    """Width of 'NAME=' at the start of a display."""
    return latex_width(_name_latex(name) + "{}={}")


def _matrix_width(name: str, widths: list[list[float]], colsep: float = _MATRIX_COLSEP_PT) -> float:
    """Width of 'NAME=' and the bmatrix: widest entry of each column, column gaps, brackets."""
    columns = len(widths[0])
    column_widths = [max(row[j] for row in widths) for j in range(columns)]
    brackets = 12.0 + 2.0 * len(widths)
    return _prefix_width(name) + brackets + sum(column_widths) + colsep * (columns - 1)


def _column_gap(name: str, shown: list[list[sp.Expr]]) -> float | None:
    """A narrower \\arraycolsep (pt) for a matrix too wide even with temporaries (many columns), else None."""
    widths = [[latex_width(_latex(e)) for e in row] for row in shown]
    columns = len(shown[0])
    if columns < 2 or _matrix_width(name, widths) <= WIDTH_BUDGET_PT:
        return None
    room = WIDTH_BUDGET_PT - _matrix_width(name, widths, colsep=0.0)
    gap = math.floor(room / (columns - 1)) / 2  # half of each gap, rounded down to 0.5 pt
    return max(0.5, gap)


def _fit_matrix(name: str, matrix: sp.ImmutableMatrix, temps: _Temporaries) -> list[list[sp.Expr]]:
    """The entries to print: too-wide ones replaced by temporaries until the display fits the page."""
    original = [[matrix[i, j] for j in range(matrix.cols)] for i in range(matrix.rows)]
    shown = [row[:] for row in original]

    def substitute(expr: sp.Expr) -> None:
        """Show expr (and -expr) as its temporary wherever it appears in the matrix."""
        symbol = temps.name(expr)
        for i, row in enumerate(original):
            for j, entry in enumerate(row):
                if entry == expr:
                    shown[i][j] = symbol
                elif entry == -expr:
                    shown[i][j] = -symbol

    # Long entries that already have a temporary (from an earlier matrix) use it.
    for row in original:
        for entry in row:
            if temps.lookup(entry) is not None and latex_width(_latex(entry)) > WIDTH_BUDGET_PT / 4:
                substitute(entry)
    while True:
        widths = [[latex_width(_latex(e)) for e in row] for row in shown]
        if _matrix_width(name, widths) <= WIDTH_BUDGET_PT:
            return shown
        # The widest entry not yet replaced; ties go to the first in column-major order.
        candidates = [
            (widths[i][j], (j, i))
            for j in range(matrix.cols)
            for i in range(matrix.rows)
            if shown[i][j] == original[i][j] and widths[i][j] > 20
        ]
        if not candidates:
            return shown  # nothing left to shorten: the matrix is as narrow as it gets
        widest = max(width for width, _ in candidates)
        j, i = min(place for width, place in candidates if width == widest)
        substitute(original[i][j])


def _chunks(expr: sp.Expr, avail: float) -> list[str]:
    r"""LaTeX pieces of expr between which a line may break: its top-level terms, with their signs.

    A term too long for a line is itself cut inside its widest bracketed sum, written with \bigl( \bigr)
    so that the two brackets may sit on different lines.
    """
    chunks: list[str] = []
    for k, (sign, term) in enumerate(notation.ordered_terms(expr)):
        lead = "-" if sign == "-" else ("+" if k else "")
        tex = _latex(term)
        if latex_width(tex, display=True) <= avail:
            chunks.append(lead + tex)
            continue
        inner = _product_chunks(term, avail)
        chunks.extend([lead + inner[0], *inner[1:]])
    return chunks


def _widest_sum(factors: Sequence[sp.Expr]) -> sp.Expr | None:
    sums = [f for f in factors if isinstance(f, sp.Add)]
    return max(sums, key=lambda f: latex_width(_latex(f), display=True)) if sums else None


def _split_product(term: sp.Expr) -> tuple[str, sp.Expr] | None:
    """(LaTeX of coefficient and the other factors, the widest bracketed sum) of a product, if it has one."""
    coeff, rest = term.as_coeff_Mul()
    factors = list(rest.args) if isinstance(rest, sp.Mul) else [rest]
    widest = _widest_sum(factors)
    if widest is None:
        return None
    others = list(factors)
    others.remove(widest)
    prefix = [_latex(coeff)] if coeff != 1 else []
    if others:
        prefix.append(_latex(sp.Mul(*others)))
    head = notation.THIN.join(prefix)
    return (head + notation.THIN if head else ""), widest


def _product_chunks(term: sp.Expr, avail: float) -> list[str]:
    """A long product as pieces: coefficient and short factors, then its widest sum broken up."""
    split = _split_product(term)
    if split is None:
        return [_latex(term)]
    head, widest = split
    inner = _chunks(widest, avail - 2 * _QUAD_PT)
    pieces = [rf"{head}\bigl({inner[0]}", *inner[1:]]
    pieces[-1] += r"\bigr)"
    return pieces


def _pack(chunks: Sequence[str], avail: float) -> list[str]:
    """Greedy lines of chunks; continuation lines are indented by a quad."""
    lines: list[str] = []
    width = 0.0
    for chunk in chunks:
        chunk_width = latex_width(chunk, display=True)
        limit = avail - (_QUAD_PT if lines else 0.0)
        if lines and width + 2 * _MEDIUM + chunk_width <= limit:
            lines[-1] += chunk
            width += 2 * _MEDIUM + chunk_width
        else:
            lines.append(chunk)
            width = chunk_width
    return lines


def _height(lines: Sequence[str]) -> float:
    """Rough height in pt of aligned lines in display style (fractions make a line taller)."""
    return sum(28.0 if r"\frac" in line else 15.0 for line in lines)


def _aligned(name: str, lines: Sequence[str]) -> tuple[str, str]:
    """(tex, math) of a scalar broken into lines: tex follows '\\[NAME=' (top-aligned), math stands alone."""
    rest = [rf"&\quad {line}" for line in lines[1:]]
    tex = "\\begin{aligned}[t]\n" + "\\\\\n".join([f"&{lines[0]}", *rest]) + "\n\\end{aligned}"
    math = "\\begin{aligned}\n" + "\\\\\n".join([f"{_name_latex(name)} &= {lines[0]}", *rest]) + "\n\\end{aligned}"
    return tex, math


def _matrix_block(name: str, shown: list[list[sp.Expr]], full: sp.ImmutableMatrix) -> Block:
    rows = [" & ".join(_latex(e) for e in row) for row in shown]
    body = r"\begin{bmatrix} " + r"\\ ".join(rows) + r" \end{bmatrix}"
    gap = _column_gap(name, shown)
    tex = body if gap is None else rf"\setlength{{\arraycolsep}}{{{gap:g}pt}}{body}"  # local to the display
    texts = tuple(notation.matlab(e) for e in full.T)  # column-major
    code = tuple(
        f"{name}({i + 1},{j + 1}) = {notation.matlab(full[i, j])};" for j in range(full.cols) for i in range(full.rows)
    )
    setup = (rf"\setcounter{{MaxMatrixCols}}{{{full.cols}}}",) if full.cols > _MAX_MATRIX_COLS else ()
    return Block(
        name=name,
        role="matrix",
        shape=(full.rows, full.cols),
        tex=tex,
        math=f"{_name_latex(name)}={body}",
        texts=texts,
        code=code,
        setup=setup,
    )


def _scalar_blocks(symbol: sp.Symbol, expr: sp.Expr, role: str, temps: _Temporaries) -> list[Block]:
    """The display of a constant or temporary, broken into lines when long.

    A display too tall for a page (displays cannot break across pages) shows a sum of new temporaries,
    each a run of its terms, displayed after it; a single huge product names its widest sum instead.
    """
    name = symbol.name
    avail = WIDTH_BUDGET_PT - _prefix_width(name)
    text = notation.matlab(expr)
    single = _latex(expr)
    later: list[tuple[sp.Symbol, sp.Expr]] = []
    if latex_width(single, display=True) <= avail:
        tex, math = single, f"{_name_latex(name)}={single}"
    else:
        lines = _pack(_chunks(expr, avail - _QUAD_PT), avail)
        if _height(lines) > MAX_DISPLAY_HEIGHT_PT:
            known = len(temps.order)
            chunks: list[str] = []
            for k, part in enumerate(_shorten(expr, temps)):
                pieces = _chunks(part, avail - _QUAD_PT)
                chunks += [("+" if k and not pieces[0].startswith("-") else "") + pieces[0], *pieces[1:]]
            later = temps.order[known:]
            lines = _pack(chunks, avail)
        tex, math = _aligned(name, lines) if len(lines) > 1 else (lines[0], f"{_name_latex(name)}={lines[0]}")
    block = Block(name=name, role=role, shape=(1, 1), tex=tex, math=math, texts=(text,), code=(f"{name} = {text};",))
    blocks = [block]
    for sub_symbol, sub_expr in later:
        blocks += _scalar_blocks(sub_symbol, sub_expr, "temporary", temps)
    return blocks


def _shorten(expr: sp.Expr, temps: _Temporaries) -> list[sp.Expr]:
    """Parts that add up to expr: runs of its terms (or its widest bracketed sum) replaced by temporaries."""
    terms = [term if sign == "+" else -term for sign, term in notation.ordered_terms(expr)]
    if len(terms) == 1:
        split = _split_product(expr)
        if split is None:
            return [expr]
        widest = split[1]
        return [expr.xreplace({widest: temps.name(widest)})]
    avail = WIDTH_BUDGET_PT - _QUAD_PT
    budget = 0.6 * MAX_DISPLAY_HEIGHT_PT / 28.0 * avail  # text per run: well within one page
    runs: list[list[sp.Expr]] = [[]]
    width = 0.0
    for term in terms:
        term_width = latex_width(_latex(term), display=True)
        if runs[-1] and width + term_width > budget:
            runs.append([])
            width = 0.0
        runs[-1].append(term)
        width += term_width
    if len(runs) == 1:  # a few huge terms: each gets its own temporary
        runs = [[term] for term in terms]
    return [temps.name(sp.Add(*run)) for run in runs]


def _sections(derivation: Derivation) -> list[Section]:
    """Every published quantity with the displays it needs, in the published order."""
    temps = _Temporaries()
    sections: list[Section] = []
    for name in derivation.published:
        full = derivation.matrices[name]
        known = len(temps.order)
        shown = _fit_matrix(name, full, temps)
        blocks = [_matrix_block(name, shown, full)]
        followers: list[Block] = []
        for symbol, expr in temps.order[known:]:
            followers += _scalar_blocks(symbol, expr, "temporary", temps)
        if name == "M":
            for symbol, expr in derivation.constants:
                followers += _scalar_blocks(symbol, expr, "constant", temps)
            if followers:
                followers[0] = replace(followers[0], before="where")
        sections.append(Section(name, tuple(blocks + followers)))
    return sections


# ---------------------------------------------------------------------------------------------------
# Text escaping for the surrounding prose
# ---------------------------------------------------------------------------------------------------

_TEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def tex_escape(text: str) -> str:
    """Plain text (a title, a file name) as LaTeX text-mode source."""
    return "".join(_TEX_SPECIAL.get(char, char) for char in " ".join(text.split()))


def md_escape(text: str) -> str:
    """Plain text as Markdown inline text (safe in headings and table cells)."""
    return re.sub(r"([\\`*_\[\]<>#|~$])", r"\\\1", " ".join(text.split()))


def org_escape(text: str) -> str:
    """Plain text on one org line (keyword values, property values)."""
    return " ".join(text.split())


# ---------------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------------


def render_chain(derivation: Derivation, fmt: str, datetime: str | None = None) -> str:
    """One chain's document in fmt ('tex', 'org' or 'md'); datetime overrides the spec's date."""
    if fmt not in CHAIN_FORMATS:
        raise ValueError(f"unknown chain format {fmt!r}; allowed: {', '.join(CHAIN_FORMATS)}")
    header = _header(derivation.spec, datetime)
    return _render_template(
        f"chain.{fmt}.j2",
        header=header,
        sections=_sections(derivation),
        md=md_escape,
        org=org_escape,
    )


def ordered(derivations: Iterable[Derivation]) -> tuple[list[Derivation], list[Derivation]]:
    """(unbranched, branched) chains, the published ones first in published order, then the rest as given."""
    items = list(derivations)

    def key(indexed: tuple[int, Derivation]) -> tuple[int, int]:
        index, d = indexed
        name = d.spec.name
        return (PUBLISHED_ORDER.index(name), index) if name in PUBLISHED_ORDER else (len(PUBLISHED_ORDER), index)

    chosen = [d for _, d in sorted(enumerate(items), key=key)]
    return [d for d in chosen if not d.spec.is_branched], [d for d in chosen if d.spec.is_branched]


def render_master(
    group_title: str, derivations: Iterable[Derivation], fmt: str = "tex", datetime: str | None = None
) -> str:
    """A compilable LaTeX document that \\input's every chain file (written next to it as <name>.tex).

    datetime (if given) becomes the document date; otherwise the date is left empty so that the PDF does
    not depend on the day it is compiled.
    """
    if fmt != "tex":
        raise ValueError(f"unknown master format {fmt!r}; allowed: tex")
    unbranched, branched = ordered(derivations)
    sections = [
        (title, [_master_entry(d) for d in chains])
        for title, chains in (("Unbranched chains", unbranched), ("Branched chains (trees)", branched))
        if chains
    ]
    return _render_template(
        "master.tex.j2",
        title=tex_escape(group_title),
        date=tex_escape(datetime) if datetime else "",
        paper=PAPER,
        margin=f"{MARGIN_CM}cm",
        max_matrix_cols=max([_MAX_MATRIX_COLS, *(d.matrices["B"].cols for d in (*unbranched, *branched))]),
        sections=sections,
    )


def _master_entry(derivation: Derivation) -> dict[str, str]:
    name = derivation.spec.name
    return {
        "title": tex_escape(derivation.spec.title),
        "file": tex_escape(f"{name}.tex"),
        "input": f"{name}.tex",
    }


def render_index(derivations: Iterable[Derivation], title: str = "Chains") -> str:
    """Markdown index: one table row per chain, linking its .tex, .org and .md files."""
    unbranched, branched = ordered(derivations)
    rows = []
    for d in (*unbranched, *branched):
        spec = d.spec
        rows.append(
            {
                "name": md_escape(spec.name),
                "title": md_escape(spec.title),
                "type": md_escape(notation.type_text(spec)),
                "links": str(spec.numlinks),
                "kind": "tree" if spec.is_branched else "open chain",
                "files": " · ".join(f"[{fmt}]({spec.name}.{fmt})" for fmt in CHAIN_FORMATS),
            }
        )
    return _render_template("index.md.j2", title=md_escape(title), rows=rows)
