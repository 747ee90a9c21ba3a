"""Derivation -> the displays a document shows: which entries become temporaries, how long ones break.

Pure: a Derivation in, Sections of Blocks out, the same for every format (the templates only place them).

Wide matrices. The printed width of every entry is estimated from its LaTeX (texwidth.latex_width). When
a matrix row would run past the text width (`TEXT_WIDTH_PT`, the master document's A4 page with 2 cm
margins), the widest entries are replaced, one expression at a time, by temporaries ``t_k`` until the
matrix fits; equal expressions share one ``t_k`` (and an entry equal to ``-t_k``'s expression prints as
``-t_k``). Each ``t_k`` is then printed as its own display after the matrix, broken at top-level + and -
signs (and inside a bracketed factor when a single term is too long, after its ``\\bigl(`` where what comes
before the bracket leaves its first piece no room) into an ``aligned`` block. Long
grouped constants ``a_k`` are broken the same way. The text expressions of a matrix always hold every
element of the full matrix, exactly; each ``t_k`` display has its own text expression too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache

import sympy as sp

from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.engine.regressor import ConstantRelation, FloorRelation, Regressor
from chaindyn_cli.model import symbols
from chaindyn_cli.publish import notation, texwidth
from chaindyn_cli.publish.texwidth import joined_width, latex_width

__all__ = [
    "MAX_DISPLAY_HEIGHT_PT",
    "PAPER",
    "TEXT_WIDTH_PT",
    "WIDTH_BUDGET_PT",
    "BaseShown",
    "Block",
    "Section",
    "clear_memos",
    "sections",
]

#: Page geometry of the master document; chain files are laid out for its text width.
PAPER, MARGIN_CM = "a4paper", 2
TEXT_WIDTH_PT = (210 - 2 * 10 * MARGIN_CM) / 25.4 * 72.27  # 483.7 pt
#: What a display may use: the text width less a margin for the estimate's error.
WIDTH_BUDGET_PT = TEXT_WIDTH_PT - 24
#: Displays cannot break across pages: taller ones are split (A4 with 2 cm margins has 731 pt).
MAX_DISPLAY_HEIGHT_PT = 520.0
_QUAD_PT = 10.0  # indentation of continuation lines
_MATRIX_COLSEP_PT = 10.0  # 2 \arraycolsep between bmatrix columns
MAX_MATRIX_COLS = 10  # amsmath's default MaxMatrixCols
#: Y_b is printed while its exact columns have at most this many terms (engine/regressor.py: a six-link chain
#: with inertia has 4800, a six-joint arm imported from URDF 13382, which would print as some 1300
#: temporaries); past it the documents give the base parameters and say where Y_b is (JSON, code).
YB_DISPLAY_TERM_LIMIT = 6000
#: The longest `% ` text line of a .tex file. TeX reads every line whole, comments too, into a buffer of
#: 200,000 characters (TeX Live's buf_size): the closed form of a seven-joint arm has entries of 380,000,
#: and pdflatex stopped at them. A longer entry goes on further `% ` lines, each but the last ending in
#: MATLAB's continuation ` ...` (the committed documents' lines are under 3,000 characters).
TEXT_LINE_LIMIT = 10_000
CONTINUATION = " ..."


def text_lines(text: str, limit: int | None = None) -> tuple[str, ...]:
    """A text expression as `% ` lines of at most `limit` characters: broken before a ` + ` or ` - ` (so no
    name or number is cut), every line but the last ending in MATLAB's ` ...`."""
    limit = TEXT_LINE_LIMIT if limit is None else limit
    room = limit - len(CONTINUATION)
    lines: list[str] = []
    start = 0
    while len(text) - start > limit:
        reach = start + room + len(" + ")  # an operator starting at most `room` in
        cut = max(text.rfind(" + ", start + 1, reach), text.rfind(" - ", start + 1, reach))
        if cut < 0:  # no operator in reach: the next one, however far
            later = [k for k in (text.find(" + ", reach - 2), text.find(" - ", reach - 2)) if k >= 0]
            if not later:
                break
            cut = min(later)
        lines.append(text[start:cut] + CONTINUATION)
        start = cut + 1
    lines.append(text[start:])
    return tuple(lines)


# ---------------------------------------------------------------------------------------------------
# Layout: which entries become temporaries, how long expressions break
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Block:
    """One display (a matrix, a grouped constant or a temporary) and its text expressions.

    `tex` is what follows ``\\[HEAD=`` in a .tex file (`head` is the name as LaTeX, ``a_1`` as published,
    ``t_{10}`` braced); `math` is the whole display for .md and .org, a matrix with one row per line.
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
    size: str | None = None  # a smaller type for the display ("small" sets it in \small)
    colsep: str | None = None  # a narrower \arraycolsep for a wide matrix ("3.5pt"), as the .tex display sets

    @property
    def head(self) -> str:
        return display_head(self.name)

    @property
    def text_lines(self) -> tuple[str, ...]:
        """The text expressions as the .tex file's `% ` lines (a long one continued, see TEXT_LINE_LIMIT)."""
        return tuple(line for text in self.texts for line in text_lines(text))


#: What each published quantity is, for section titles.
TITLES: dict[str, str] = {
    "M": "mass matrix",
    "G_x": "gravity vector, the coefficient of g_x",
    "G_y": "gravity vector, the coefficient of g_y",
    "G_z": "gravity vector, the coefficient of g_z",
    "C": "centrifugal matrix, multiplies the squares of the rates",
    "B": "Coriolis matrix, multiplies the products of the rates",
}


@dataclass(frozen=True)
class Section:
    """A part of a document: a quantity's displays (its matrix, then the temporaries and, for M, the
    constants it uses), or any other named list of displays; `note` is prose (with $math$) shown first.

    `code` lists the MATLAB statements in an order that runs: constants before the matrix that uses them
    (temporaries are only a typesetting aid and stay out of it); base parameters are statements like the
    matrices'.
    """

    name: str
    title: str
    blocks: tuple[Block, ...]
    note: str | None = None
    prelude: tuple[str, ...] = ()  # MATLAB lines before the statements (preallocation)
    items: tuple[str, ...] = ()  # prose (with $math$) listed after the note
    heading: bool = False  # the .tex shows the title too (the published quantities go without one)

    @property
    def code(self) -> tuple[str, ...]:
        constants = [line for block in self.blocks if block.role == "constant" for line in block.code]
        others = [line for block in self.blocks if block.role not in ("constant", "temporary") for line in block.code]
        return (*constants, *self.prelude, *others)


def display_head(name: str) -> str:
    """The name at the start of a .tex display, ``\\[HEAD=``: as published (``a_1``, ``G_x``) where the
    subscript is one character, braced where it is longer (``t_{10}``, which would print as t₁0)."""
    head, _, tail = name.partition("_")
    return f"{head}_{{{tail}}}" if len(tail) > 1 else name


@dataclass
class _Temporaries:
    """Document-wide temporaries: one t_k per distinct expression, numbered in order of first use."""

    by_expr: dict[sp.Expr, sp.Symbol] = field(default_factory=dict)
    order: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    by_terms: dict[frozenset[sp.Expr], list[sp.Expr]] = field(default_factory=dict)  # _unsigned -> by_expr keys

    def lookup(self, expr: sp.Expr) -> sp.Expr | None:
        """t_k or -t_k standing for expr, if there is one.

        -expr is looked for among the temporaries whose terms are expr's up to their signs: negating a
        long sum rebuilds and re-sorts it, and every matrix entry is looked up.
        """
        if expr in self.by_expr:
            return self.by_expr[expr]
        for known in self.by_terms.get(_unsigned(expr), ()):
            if notation.negated(known) == expr:
                return -self.by_expr[known]
        return None

    def name(self, expr: sp.Expr, keep_sign: bool = False) -> sp.Expr:
        """t_k (or -t_k) for expr, making a new t_k for a new expression (kept without a leading minus).

        keep_sign: expr must print as +t_k (a diagonal entry of M, which is positive): a new t_k is made
        for expr itself rather than showing -t_k.
        """
        found = self.lookup(expr)
        if found is not None and not (keep_sign and _minus_outside(found)):
            return found
        negative = not keep_sign and _minus_outside(expr)
        key = notation.negated(expr) if negative else expr
        symbol = symbols.temporary(len(self.order) + 1)
        self.by_expr[key] = symbol
        self.by_terms.setdefault(_unsigned(key), []).append(key)
        self.order.append((symbol, key))
        return -symbol if negative else symbol


_latex = notation.latex  # memoised there: the layout loops ask for the same entries many times


def _unsigned(expr: sp.Expr) -> frozenset[sp.Expr]:
    """The terms of expr with their signs dropped: the same for expr and -expr."""
    terms = expr.args if isinstance(expr, sp.Add) else (expr,)
    return frozenset(notation.negated(term) if notation.is_negative_term(term) else term for term in terms)


@lru_cache(maxsize=1 << 16)
def _minus_outside(expr: sp.Expr) -> bool:
    """sympy's could_extract_minus_sign, once per expression and built from its terms' answers.

    For a sum sympy (core/add.py) counts the terms that could give up a minus, each by negating the term,
    and breaks a tie by comparing the sort keys of the sum and its negation; a product gives one up when
    its leading number is negative (sympy also compares it with its negation, equal only with a zoo
    factor, which is left to sympy).
    """
    if isinstance(expr, sp.Add):
        negative = sum(1 for term in expr.args if _minus_outside(term))
        positive = len(expr.args) - negative
        if positive != negative:
            return negative > positive
        return bool(notation.sort_key(expr) < notation.sort_key(notation.negated(expr)))
    if isinstance(expr, sp.Mul) and sp.S.ComplexInfinity not in expr.args:
        return notation.is_negative_term(expr)
    return bool(expr.could_extract_minus_sign())


def _width(expr: sp.Expr, display: bool = False) -> float:
    """latex_width of the expression's LaTeX, from its printed pieces (each distinct one measured once).

    Rounded to a millionth of a point: entries that TeX sets equally wide (s_2 and c_3 in the same place)
    then compare equal, whatever order the glyph widths were added in, and a tie goes to the first entry
    (_fit_matrix), not to the last bit of a float.
    """
    return _width_of(expr, display, notation.decimals_on())


@lru_cache(maxsize=1 << 16)
def _width_of(expr: sp.Expr, display: bool, decimals: bool) -> float:
    return round(joined_width(notation.latex_pieces(expr), display), 6)


def clear_memos() -> None:
    """Forget every printed string and measured width (for benchmarks that time the layout from cold)."""
    for cached in (_width_of, _minus_outside):
        cached.cache_clear()
    notation.clear_memos()
    texwidth.clear_memos()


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


#: Smaller type for a matrix too wide even with its columns 1 pt apart (a tree's Y_b of 24 columns, a
#: seven-link B of 21): LaTeX's size and how much narrower it sets such a display, measured with pdflatex
#: on a bmatrix of temporaries (-t_{57} ... -t_{84}): smaller sizes use relatively wider fonts, so \tiny
#: saves a quarter, not half. A matrix wider still runs into the margin.
SMALLER_TYPE: tuple[tuple[str, float], ...] = (
    ("small", 0.93),
    ("footnotesize", 0.88),
    ("scriptsize", 0.84),
    ("tiny", 0.78),
)


def _column_gap(name: str, shown: list[list[sp.Expr]]) -> tuple[float | None, str | None]:
    """A narrower \\arraycolsep (pt) for a matrix too wide even with temporaries (many columns), else None; and
    where the columns would have to be closer than 1 pt, the first smaller type (SMALLER_TYPE) they fit in."""
    widths = [[_width(e) for e in row] for row in shown]
    columns = len(shown[0])
    if columns < 2 or _matrix_width(name, widths) <= WIDTH_BUDGET_PT:
        return None, None
    natural = _matrix_width(name, widths, colsep=0.0)
    for size, scale in ((None, 1.0), *SMALLER_TYPE):
        gap = math.floor((WIDTH_BUDGET_PT - scale * natural) / (columns - 1)) / 2  # half a gap, to 0.5 pt
        if gap >= 0.5:
            return min(gap, _MATRIX_COLSEP_PT / 2), size
    return 0.5, SMALLER_TYPE[-1][0]


def _fit_matrix(name: str, matrix: sp.ImmutableMatrix, temps: _Temporaries) -> list[list[sp.Expr]]:
    """The entries to print: too-wide ones replaced by temporaries until the display fits the page."""
    original = [[matrix[i, j] for j in range(matrix.cols)] for i in range(matrix.rows)]
    shown = [row[:] for row in original]

    positive_diagonal = name == "M"  # a mass matrix's diagonal entries are positive: never show -t_k there
    places: dict[sp.Expr, list[tuple[int, int]]] = {}  # where each distinct entry stands
    for i, row in enumerate(original):
        for j, entry in enumerate(row):
            places.setdefault(entry, []).append((i, j))
    widths = [[_width(e) for e in row] for row in shown]  # kept up to date as entries are replaced

    def substitute(expr: sp.Expr, keep_sign: bool = False) -> None:
        """Show expr (and -expr) as its temporary wherever it appears in the matrix."""
        symbol = temps.name(expr, keep_sign)
        negated = notation.negated(expr)
        for i, j in sorted({*places.get(expr, ()), *places.get(negated, ())}):
            entry = original[i][j]
            if positive_diagonal and i == j and entry == negated and not keep_sign:
                continue  # it gets a temporary of its own, shown without a minus
            shown[i][j] = symbol if entry == expr else -symbol
            widths[i][j] = _width(shown[i][j])

    # Long entries that already have a temporary (from an earlier matrix) use it.
    for i, row in enumerate(original):
        for j, entry in enumerate(row):
            if temps.lookup(entry) is not None and _width(entry) > WIDTH_BUDGET_PT / 4:
                substitute(entry, keep_sign=positive_diagonal and i == j)
    while True:
        if _matrix_width(name, widths) <= WIDTH_BUDGET_PT:
            return shown
        # The widest entry not yet replaced; ties go to the first in column-major order.
        candidates = [
            (widths[i][j], (j, i))
            for j in range(matrix.cols)
            for i in range(matrix.rows)
            if shown[i][j] is original[i][j] and widths[i][j] > 20
        ]
        if not candidates:
            return shown  # nothing left to shorten: the matrix is as narrow as it gets
        widest = max(width for width, _ in candidates)
        j, i = min(place for width, place in candidates if width == widest)
        substitute(original[i][j], keep_sign=positive_diagonal and i == j)


#: A piece of a long display between which lines may break: the LaTeX strings it is made of (a sign, a
#: term), measured one by one (texwidth.joined_width) and written joined.
Chunk = tuple[str, ...]


def _chunks(expr: sp.Expr, avail: float) -> list[Chunk]:
    r"""LaTeX pieces of expr between which a line may break: its top-level terms, with their signs.

    A term too long for a line is itself cut inside its widest bracketed sum, written with \bigl( \bigr)
    so that the two brackets may sit on different lines.
    """
    chunks: list[Chunk] = []
    for k, (sign, term) in enumerate(notation.ordered_terms(expr)):
        lead = ("-",) if sign == "-" else (("+",) if k else ())
        # as set (_set_width), the term's width remembered: a term that fits only without its sign ran 7.8 pt over
        if _width(term, display=True) + (_SIGN_PT if lead else 0.0) <= avail:
            chunks.append((*lead, *notation.latex_pieces(term)))
            continue
        chunks.extend(_product_chunks(term, avail, lead))
    return chunks


def _set_width(chunk: Chunk) -> float:
    """Width of a chunk as the .tex display sets it: after the chunk before it on its line, or at the start
    of a line of the ``aligned`` block, where amsmath puts ``{}`` before each cell. Either way a leading + or
    - is a binary operator, a medium space either side of it (measured alone it would be a unary sign,
    4.4 pt narrower)."""
    return joined_width(("{}", *chunk), display=True)


#: A term's sign as set (_set_width): its glyph and a medium space either side, 12.2 pt (what follows it is
#: measured as at the start of a line, as TeX spaces nothing more after a binary operator).
_SIGN_PT = _set_width(("+",))


def _widest_sum(factors: Sequence[sp.Expr]) -> sp.Expr | None:
    sums = [f for f in factors if isinstance(f, sp.Add)]
    return max(sums, key=lambda f: _width(f, display=True)) if sums else None


def _split_product(term: sp.Expr) -> tuple[str, sp.Expr] | None:
    """(LaTeX of coefficient and the other factors, the widest bracketed sum) of a product, if it has one;
    its number where the printers put it (notation.coefficient_and_factors: with decimals, moved into or
    out of the sums where that writes fewer digits), so that a product broken across lines reads as the
    same product on one line does."""
    coeff, rest = notation.coefficient_and_factors(term) if isinstance(term, sp.Mul) else term.as_coeff_Mul()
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


def _product_chunks(term: sp.Expr, avail: float, lead: Chunk = ()) -> list[Chunk]:
    r"""A long product as pieces of at most `avail` points where it can be: its sign (`lead`), coefficient,
    short factors and \bigl( (the opening), then its widest sum broken up.

    The sum is broken for a narrower line, which leaves room for the closing \bigr) on its last piece but
    not for the opening on its first (120 pt with a robot's 18-digit decimals): where the two together are
    too wide, the opening is a piece of its own and the line may break after \bigl(.
    """
    split = _split_product(term)
    if split is None:
        return [(*lead, _latex(term))]
    head, widest = split
    opening = (*lead, rf"{head}\bigl(")
    chunks = _chunks(widest, avail - 2 * _QUAD_PT)
    if _set_width((*opening, *chunks[0])) <= avail:
        chunks[0] = (*opening, *chunks[0])
    else:
        chunks.insert(0, opening)
    chunks[-1] = (*chunks[-1], r"\bigr)")
    return chunks


def _pack(chunks: Sequence[Chunk], avail: float) -> list[str]:
    """Greedy lines of chunks; continuation lines are indented by a quad. Each chunk counts as set
    (_set_width): a line's leading sign with its spaces, as pdflatex sets it."""
    lines: list[str] = []
    width = 0.0
    for chunk in chunks:
        chunk_width = _set_width(chunk)
        limit = avail - (_QUAD_PT if lines else 0.0)
        if lines and width + chunk_width <= limit:
            lines[-1] += "".join(chunk)
            width += chunk_width
        else:
            lines.append("".join(chunk))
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
    by_line = r"\begin{bmatrix} " + "\\\\\n".join(rows) + r" \end{bmatrix}"  # Markdown and org: a row a line
    gap, size = _column_gap(name, shown)
    colsep = None if gap is None else f"{gap:g}pt"
    tex = body if colsep is None else rf"\setlength{{\arraycolsep}}{{{colsep}}}{body}"  # local to the display
    texts = tuple(notation.matlab(e) for e in full.T)  # column-major
    code = tuple(
        f"{name}({i + 1},{j + 1}) = {notation.matlab(full[i, j])};" for j in range(full.cols) for i in range(full.rows)
    )
    setup = (rf"\setcounter{{MaxMatrixCols}}{{{full.cols}}}",) if full.cols > MAX_MATRIX_COLS else ()
    return Block(
        name=name,
        role="matrix",
        shape=(full.rows, full.cols),
        tex=tex,
        math=f"{_name_latex(name)}={by_line}",
        texts=texts,
        code=code,
        setup=setup,
        size=size,
        colsep=colsep,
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
    if _width(expr, display=True) <= avail:
        tex, math = single, f"{_name_latex(name)}={single}"
    else:
        lines = _pack(_chunks(expr, avail - _QUAD_PT), avail)
        if _height(lines) > MAX_DISPLAY_HEIGHT_PT:
            known = len(temps.order)
            chunks: list[Chunk] = []
            for k, part in enumerate(_shorten(expr, temps)):
                pieces = _chunks(part, avail - _QUAD_PT)
                lead = ("+",) if k and not pieces[0][0].startswith("-") else ()
                chunks += [(*lead, *pieces[0]), *pieces[1:]]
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
    terms = notation.printing_terms(expr)
    if len(terms) == 1:
        split = _split_product(expr)
        if split is None:
            return [expr]
        widest = split[1]
        return [expr.xreplace({widest: temps.name(widest)})]
    avail = WIDTH_BUDGET_PT - _QUAD_PT
    budget = 0.6 * MAX_DISPLAY_HEIGHT_PT / 28.0 * avail  # text per run: well within one page
    widths = [_width(term, display=True) for term in terms]
    runs = _runs(terms, widths, budget)
    while len(runs) == 1:  # within the budget, yet too tall (tall fractions): halve the runs, not one per term
        budget /= 2
        runs = _runs(terms, widths, budget)
    return [temps.name(sp.Add(*run)) for run in runs]


def _runs(terms: Sequence[sp.Expr], widths: Sequence[float], budget: float) -> list[list[sp.Expr]]:
    """The terms in order, in runs of at most `budget` points of text each (a wider term alone)."""
    runs: list[list[sp.Expr]] = [[]]
    width = 0.0
    for term, term_width in zip(terms, widths):
        if runs[-1] and width + term_width > budget:
            runs.append([])
            width = 0.0
        runs[-1].append(term)
        width += term_width
    return runs


#: The words a note on the columns of C or B begins with, "The columns of $B$ multiply ", as pdflatex sets them.
NOTE_LEAD_PT = 122.4


def _comma_list(items: Sequence[str]) -> str:
    """Items of math, comma-separated: one formula where it fits on the line after the note's first words,
    else each its own, so that the line may break after any comma (TeX breaks a formula only after a relation
    or an operator: the 21 products of a seven-link chain, one formula, ran 107 pt off the page)."""
    joined = ", ".join(items)
    if latex_width(joined) + NOTE_LEAD_PT <= WIDTH_BUDGET_PT:
        return f"${joined}$"
    return ", ".join(f"${item}$" for item in items)


def _columns_note(name: str, n: int) -> str | None:
    """What the columns of C and B multiply, written out for the chain."""
    if name == "C":
        squares = _comma_list([rf"\dot{{\theta}}_{{{i}}}^{{2}}" for i in range(1, n + 1)])
        return f"The columns of $C$ multiply {squares}."
    if name == "B":
        pairs = [(j, k) for j in range(1, n + 1) for k in range(j + 1, n + 1)]
        products = _comma_list([rf"\dot{{\theta}}_{{{j}}}\dot{{\theta}}_{{{k}}}" for j, k in pairs])
        return f"The columns of $B$ multiply {products} (the products $j < k$ in this order)."
    return None


def sections(derivation: Derivation, base: BaseShown | None = None) -> list[Section]:
    """Every published quantity with the displays it needs, in the published order, then (given `base`)
    the base parameters and Y_b.

    B of a one-link chain (no products of two rates: no columns), which Derivation.published leaves out, has
    a section all the same, with no display, only a note that says so.
    """
    temps = _Temporaries()
    sections: list[Section] = []
    n = derivation.spec.numlinks
    for name in (*derivation.published, *(("B",) if "B" not in derivation.published else ())):
        full = derivation.matrices[name]
        title = f"{name}: {TITLES.get(name, name)}"
        if full.cols == 0:
            note = (
                r"No $B$: with one joint there are no products $\dot{\theta}_j\dot{\theta}_k$ ($j < k$) "
                r"of two rates, so the equation of motion has no $B$ term."
            )
            sections.append(Section(name, title, (), note=note))
            continue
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
        prelude = (f"{name} = zeros({full.rows}, {full.cols});",)
        sections.append(Section(name, title, tuple(blocks + followers), _columns_note(name, n), prelude))
    if base is not None:
        sections.append(_base_section(base, temps))
    return sections


def temporaries(layout: Sequence[Section]) -> list[sp.Symbol]:
    """The temporaries a laid-out document defines."""
    return [symbols.temporary(int(b.name[2:])) for s in layout for b in s.blocks if b.role == "temporary"]


# ---------------------------------------------------------------------------------------------------
# Base parameters: tau = Y_b beta
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BaseShown:
    """What a document shows of a chain's base parameters (engine/regressor.py), in the order of beta."""

    parameters: tuple[sp.Symbol, ...]  # beta
    definitions: tuple[sp.Expr, ...]  # each beta in the spec's parameters
    rows: int  # n: the joints
    regrouping: tuple[tuple[sp.Symbol, tuple[tuple[sp.Expr, tuple[sp.Symbol, ...]], ...]], ...]
    # (the standard parameter beta keeps, ((coefficient, standard parameters regrouped with it), ...))
    Y: sp.ImmutableMatrix | None  # Y_b, n x len(beta); None when too large to print (YB_DISPLAY_TERM_LIMIT)
    terms: int  # the terms of Y_b's exact columns
    standard: tuple[tuple[sp.Symbol, sp.Expr], ...]  # pi and each one's definition
    unused: tuple[sp.Symbol, ...]  # standard parameters that do not enter tau
    relations: tuple[ConstantRelation, ...]  # how the grouped constants a_k relate to beta
    floor: FloorRelation | None = None  # what changes for the robot on the floor

    @classmethod
    def of(
        cls, reg: Regressor, relations: tuple[ConstantRelation, ...], floor: FloorRelation | None = None
    ) -> BaseShown:
        base = reg.base
        regrouping = []
        for row in range(len(base)):
            kept = reg.parameters[base.columns[row]]
            groups: dict[sp.Expr, list[sp.Symbol]] = {}
            for p, standard in enumerate(reg.parameters):
                coefficient = base.K[row, p]
                if standard != kept and coefficient != 0:
                    groups.setdefault(sp.factor(coefficient), []).append(standard)
            regrouping.append((kept, tuple((c, tuple(members)) for c, members in groups.items())))
        return cls(
            parameters=base.parameters,
            definitions=tuple(base.definitions[b] for b in base.parameters),
            rows=reg.numlinks,
            regrouping=tuple(regrouping),
            Y=base.Y if base.terms <= YB_DISPLAY_TERM_LIMIT else None,
            terms=base.terms,
            standard=tuple((p, reg.definitions[p]) for p in reg.parameters),
            unused=reg.unused,
            relations=relations,
            floor=floor,
        )

    def expressions(self) -> list[sp.Expr]:
        """Every expression the section shows (for the legend's symbols)."""
        shown: list[sp.Expr] = [*self.parameters, *self.definitions, *(self.Y if self.Y is not None else ())]
        shown += [e for p, definition in self.standard for e in (p, definition)]
        shown += [c * m for _, groups in self.regrouping for c, members in groups for m in members]
        shown += [r.expression for r in self.relations if r.expression is not None]
        if self.floor is not None:
            shown += [c * beta for _, _, others in self.floor.regrouped for c, beta in others]
        return shown


def _math_list(items: Sequence[str]) -> str:
    """'$a$', '$a$ and $b$', '$a$, $b$ and $c$'."""
    math = [f"${item}$" for item in items]
    return math[0] if len(math) == 1 else ", ".join(math[:-1]) + " and " + math[-1]


def _base_items(base: BaseShown) -> list[str]:
    """The prose of the base-parameter section: pi and its definitions, each regrouping, the a_k."""
    standard = [
        _latex(p) if sp.expand(definition - p) == 0 else f"{_latex(p)} = {_latex(definition)}"
        for p, definition in base.standard
    ]
    items = [
        f"the standard parameters $\\pi$ of this chain ({len(standard)}): " + ", ".join(f"${s}$" for s in standard)
    ]
    if base.unused:
        verb, column = ("does", "its column") if len(base.unused) == 1 else ("do", "their columns")
        items.append(
            f"{_math_list([_latex(p) for p in base.unused])} {verb} not enter $\\tau$ ({column} of $Y$ "
            "zero): no measurement can tell them"
        )
    plain = []
    for beta, (kept, groups) in zip(base.parameters, base.regrouping):
        if not groups:
            plain.append(_latex(beta))
            continue
        terms = [kept, *(c * sp.Add(*members) for c, members in groups)]
        items.append(f"${_latex(beta)} = {notation.latex_sum(terms)}$")
    if plain:
        items.append(f"{_math_list(plain)}: standard parameters that are base parameters as they are")
    if base.relations:
        items.append(_constants_item(base.relations))
    if base.floor is not None:
        items.append(_floor_item(base.floor, len(base.parameters)))
    return items


def _floor_item(floor: FloorRelation, general: int) -> str:
    """What identification can estimate of a robot on the floor, where gravity keeps one direction: the
    base parameters above lose those only a turning gravity shows, and may take others in."""
    zeros = " = ".join(f"g_{a}" for a in "xyz" if a != floor.axis) + " = 0"
    head = f"on the floor (gravity along ${floor.axis}$ only, ${zeros}$), "
    if not floor.dropped and not floor.regrouped:
        return head + ("the same base parameter" if general == 1 else f"the same {general} base parameters")
    parts = []
    if floor.dropped:
        one = len(floor.dropped) == 1
        names = _math_list([_latex(b) for b in floor.dropped])
        column = "its column" if one else "their columns"
        parts.append(f"{names} {'does' if one else 'do'} not enter $\\tau$ there ({column} of $Y_b$ zero)")
    for beta, kept, others in floor.regrouped:
        taken = _math_list([_latex(b) for _, b in others])
        combination = notation.latex_sum([kept, *(c * b for c, b in others)])
        verb = "is" if len(others) == 1 else "are"
        parts.append(
            f"{taken} {verb} regrouped into ${_latex(beta)}$: there it stands for ${combination}$ of the base"
            " parameters above"
        )
    one = floor.count == 1
    remain, keep = ("base parameter remains", "it keeps") if one else ("base parameters remain", "they keep")
    return (
        head
        + f"{floor.count} {remain}: "
        + "; ".join(parts)
        + f"; the floor's $Y_b$ is the columns of $Y_b$ {keep}, with ${zeros}$ (in the JSON and the code:"
        " floor_base_regressor)"
    )


def _constants_item(relations: Sequence[ConstantRelation]) -> str:
    """Which grouped constants a_k of M are base parameters, and how the others are made of them."""
    equal, combined, other = [], [], []
    for relation in relations:
        name = _latex(relation.constant)
        if relation.equals:
            beta, ratio = relation.equals[0]
            equal.append(f"{name} = {_latex(ratio * beta)}")
        elif relation.expression is not None:
            combined.append(f"{name} = {_latex(relation.expression)}")
        else:
            other.append(name)
    parts = []
    if equal:
        verb = "is a base parameter" if len(equal) == 1 else "are base parameters"
        parts.append(f"{_math_list(equal)} {verb}")
    if combined:
        verb = "is a combination" if len(combined) == 1 else "are combinations"
        parts.append(f"{_math_list(combined)} {verb} of base parameters")
    if other:
        verb = "is not a combination" if len(other) == 1 else "are not combinations"
        parts.append(f"{_math_list(other)} {verb} of base parameters")
    return "of the grouped constants of $M$, " + "; ".join(parts)


def _has_rotors(base: BaseShown) -> bool:
    return any(symbols.rotor_joint(p) is not None for p, _ in base.standard)


def _base_section(base: BaseShown, temps: _Temporaries) -> Section:
    """Y_b with its temporaries, then each base parameter's definition in the spec's parameters."""
    n, k = base.rows, len(base.parameters)
    if k == 0:  # every link massless (values: m_i: 0): nothing to lay out, as a one-link chain has no B
        note = (
            r"$\tau$ is linear in the inertial parameters, $\tau = Y\,\pi = Y_b\,\beta$, but no torque of this "
            r"chain depends on them (it moves no mass): it has no base parameters $\beta$, and $Y_b$ no columns."
        )
        return Section("Y_b", "Base parameters", (), note=note, heading=True)
    names = ", ".join(f"${_latex(b)}$" for b in base.parameters)
    note = (
        r"$\tau$ is linear in the inertial parameters: $\tau = Y\,\pi = Y_b\,\beta$. The standard parameters "
        r"$\pi$ of link $i$ are taken in frame $i$ about its origin: the mass $m_i$, the first moments $MX_i$, "
        r"$MY_i$, $MZ_i$ ($m_i$ times the COG) and the inertia about the origin $XX_i$, $XY_i$, $XZ_i$, $YY_i$, "
        r"$YZ_i$, $ZZ_i$, those this chain's model makes non-zero"
        + (r", and the rotor inertia $I_{a\,i}$ of joint $i$" if _has_rotors(base) else "")
        + r". The base parameters $\beta$ are the "
        + ("one combination of them" if k == 1 else f"{k} combinations of them")
        + " that the torques determine (what identification can estimate): each keeps "
        r"one column of $Y$ and is named after its standard parameter, with $R$ when others are regrouped "
        f"into it. $Y_b$ (${n} \\times {k}$) holds those columns, which multiply {names} in this order; it "
        r"holds all three components of $g$, whichever the gravity option shows."
    )
    blocks: list[Block] = []
    followers: list[Block] = []
    prelude: tuple[str, ...] = ()
    if base.Y is None:
        note += (
            f" Here $Y_b$ is too large to print usefully ({base.terms} terms): it is in the chain's JSON "
            '("base", "Y") and its generated code (base_regressor).'
        )
    else:
        known = len(temps.order)
        shown = _fit_matrix("Y_b", base.Y, temps)
        blocks.append(_matrix_block("Y_b", shown, base.Y))
        for symbol, expr in temps.order[known:]:
            followers += _scalar_blocks(symbol, expr, "temporary", temps)
        if followers:
            followers[0] = replace(followers[0], before="where")
        prelude = (f"Y_b = zeros({n}, {k});",)
    definitions: list[Block] = []
    for beta, definition in zip(base.parameters, base.definitions):
        if definition != beta:  # a rotor inertia that is a base parameter as it is (I_a3 = I_a3) shows none
            definitions += _scalar_blocks(beta, definition, "parameter", temps)
    before = (
        "and the base parameters in the spec's parameters" if blocks else "the base parameters in the spec's parameters"
    )
    if definitions:  # none where every base parameter is a spec parameter as it is (m_2 alone)
        definitions[0] = replace(definitions[0], before=before)
    return Section(
        "Y_b",
        "Base parameters",
        tuple(blocks + followers + definitions),
        note=note,
        prelude=prelude,
        items=tuple(_base_items(base)),
        heading=True,
    )
