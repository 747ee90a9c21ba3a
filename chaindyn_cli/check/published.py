"""Read a published LaTeX document back: its header and the machine-readable text expressions.

A published `.tex` file holds, for each quantity, a `\\[NAME=` ... `\\]` block (LaTeX for people) followed
by one `% ` line per matrix element in column-major order (MATLAB syntax, for tools; a line ending in
MATLAB's continuation `...` goes on in the next). Grouped constants
`a_k` (or `a<k>` in older documents) follow the word `where` in the same layout. Only the text expressions
are parsed into sympy; the LaTeX block only supplies the matrix shape (rows `\\\\`, columns `&`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from tokenize import TokenError
from typing import TypeVar

import sympy as sp
from sympy.parsing.sympy_parser import convert_xor, parse_expr, rationalize, standard_transformations

from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.inputs import MIB, read_bytes

__all__ = [
    "COLUMN_BLOCK",
    "MAX_EXPANDED_TERMS",
    "MAX_NUMBER_DIGITS",
    "TYPE_RELATIONS",
    "PublishedDocument",
    "column_out_of_range",
    "document_lines",
    "entry_name",
    "expanded_terms",
    "load_published",
    "missing_matrices",
    "parse_published_tex",
    "size_problem",
    "undefined_reason",
]

#: LaTeX relation symbols of a `Type=` line and the spec relation names they stand for.
TYPE_RELATIONS: Mapping[str, str] = {r"\parallel": "par", r"\perp_z": "perpz", r"\perp": "perp"}

_Expr = TypeVar("_Expr", sp.Expr, sp.MatrixBase)

# \[NAME= with NAME as published (a_1, G_x, t_10) or with a braced subscript (t_{10}, as chaindyn writes it)
_BLOCK_START = re.compile(r"^\\\[\s*([A-Za-z][A-Za-z0-9]*(?:_\{[A-Za-z0-9]+\}|_[A-Za-z0-9_]*)?)\s*=\s*(.*)$")
_BLOCK_END = re.compile(r"^\\\]\s*$")
_STAMP = re.compile(r"^%\s*\d{1,2}-[A-Za-z]{3}-\d{4}\s+\d{1,2}:\d{2}(:\d{2})?\s*$")
_NLINKS = re.compile(r"^%\s*nlinks\s*=\s*(\d+)\s*$")
_CONSTANT = re.compile(r"^a_?(\d+)$")
_TEMPORARY = re.compile(r"^t_?(\d+)$")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
# a number as MATLAB writes it (1, 0.25, .5, 1e-3, 2.5E+2); not the digits of a name such as theta_2
_NUMBER = re.compile(r"(?<![A-Za-z0-9_.])(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INDEXED = re.compile(r"\b(?:theta_|L_|Lcog|m_|I[xyz]{2})(\d+)\b")
_ALLOWED_CHARS = re.compile(r"^[A-Za-z0-9_+\-*/^(). ]+$")
_FUNCTIONS: Mapping[str, object] = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sqrt": sp.sqrt, "pi": sp.pi}
_GLOBALS: dict[str, object] = {
    "Integer": sp.Integer,
    "Float": sp.Float,
    "Rational": sp.Rational,
    "Symbol": sp.Symbol,
    **_FUNCTIONS,
}
_TRANSFORMATIONS = (*standard_transformations, convert_xor, rationalize)  # decimals are exact


@dataclass(frozen=True)
class PublishedDocument:
    """One published document: header, matrices (and temporaries/columns) and grouped constants.

    `matrices` maps each published name (``M``, ``G_x``, ``C``, ``B``, ``B1``, ``t_1``, ...) to an
    ImmutableMatrix (a scalar is 1 x 1); `constants` maps symbols.constant(k) to its definition.
    """

    name: str
    source: str
    nlinks: int
    type_line: str | None  # e.g. r"\perp \parallel", None without a `Type=` line
    relations: tuple[str, ...] | None  # the type line as spec relations, e.g. ("perp", "par")
    metadata: dict[str, str]  # verbatim header: mfilename, outfilename, datetime, cog, inertia, numlinks, gravity
    matrices: dict[str, sp.ImmutableMatrix]
    constants: dict[sp.Symbol, sp.Expr]
    temporaries: dict[sp.Symbol, sp.Expr]  # t_k (also in `matrices` as 1 x 1) by symbols.temporary(k)
    displays: dict[str, tuple[int, str]] = field(default_factory=dict)  # name -> (line, LaTeX after NAME=)
    decimals: bool = False  # some text expression has a decimal number (0.425, 1e-3): a robot's, to 15 digits
    #: what of the header could not be read ("line 4: unknown relation ..."): the Type= line and the verbatim
    #: items, which no check uses (the checks read the displays and their % lines), so no reason to refuse
    header_notes: tuple[str, ...] = ()
    #: the names besides the family's its text expressions may use (a spec's own: xc1, xat4, h3), which its
    #: displays print as sympy prints them (xc_{1}): the display reader must know them to read those back
    parameters: tuple[str, ...] = ()

    def written(self, name: str) -> sp.ImmutableMatrix:
        """What the text expressions say of the display `name` (a matrix, or a constant as 1 x 1)."""
        if (m := _CONSTANT.match(name)) is not None and symbols.constant(int(m.group(1))) in self.constants:
            return sp.ImmutableMatrix([[self.constants[symbols.constant(int(m.group(1)))]]])
        return self.matrices[name]

    def expand_constants(self, value: _Expr) -> _Expr:
        """Substitute every grouped constant a_k and temporary t_k by its definition (repeatedly)."""
        return self._expand(value, {**self.constants, **self.temporaries})

    def expand_temporaries(self, value: _Expr) -> _Expr:
        """Substitute the temporaries t_k alone (which may use others, in older documents)."""
        return self._expand(value, self.temporaries)

    def _expand(self, value: _Expr, table: Mapping[sp.Symbol, sp.Expr]) -> _Expr:
        for _ in range(len(table) + 1):
            if not (value.free_symbols & table.keys()):
                return value
            value = value.xreplace(table)
        raise ChaindynError(f"{self.source}: grouped constants are defined in terms of each other in a cycle")

    def expanded(self, name: str) -> sp.ImmutableMatrix:
        """The published matrix `name` with all constants and temporaries substituted; an entry that only
        then divides by zero (1/a_1 with a_1 = L_1 - L_1) is an error, not a value to compare."""
        matrix = sp.ImmutableMatrix(self.expand_constants(self.matrices[name]))
        for k, value in enumerate(matrix.T):  # column-major, as the text expressions are written
            if (reason := undefined_reason(value)) is not None:
                entry = entry_name(name, matrix.shape, k)
                raise ChaindynError(f"{self.source}: {entry}: {reason} once the constants and temporaries are in")
        return matrix


def undefined_reason(value: sp.Expr) -> str | None:
    """Why an entry has no value (sympy folds 1/0 into zoo, 0/0 into nan), or None: such an entry must not
    reach the numeric comparison, where an infinite difference over an infinite scale passes as equal."""
    if value.has(sp.zoo):
        return "undefined (division by zero)"
    if value.has(sp.nan):
        return "undefined (not a number, as 0/0 gives)"
    if value.has(sp.oo, -sp.oo):
        return "undefined (infinite)"
    return None


#: The most terms an entry may expand to for the exact check (reduce expands every entry): our four-link
#: documents' largest reaches 78; (m_1 + ... + a_2)^64 would be 10^9 (sympy: 50,388 terms take 18 s).
MAX_EXPANDED_TERMS = 100_000


def expanded_terms(value: sp.Expr, limit: int = MAX_EXPANDED_TERMS) -> int:
    """At most how many terms sympy's expand makes of `value` (like terms not combined), counted from its
    tree without expanding it: a sum's terms add, a product's multiply, a power (a + b + ...)^k of n terms
    makes C(n + k - 1, k); anything else, a function of its own expanded arguments, is one term. Counted up
    to just past `limit`, so that a product of many long sums costs no big numbers."""
    cap = limit + 1
    seen: dict[sp.Basic, int] = {}

    def count(node: sp.Basic) -> int:
        if node in seen:
            return seen[node]
        if node.is_Add:
            found = min(sum(count(a) for a in node.args), cap)
        elif node.is_Mul:
            found = 1
            for factor in node.args:
                found = min(found * count(factor), cap)
        elif node.is_Pow and node.exp.is_Integer and abs(int(node.exp)) > 1 and count(node.base) > 1:
            k = min(abs(int(node.exp)), cap)
            n = count(node.base)
            found = cap if n + k > 10_000 else min(math.comb(n + k - 1, k), cap)
        else:
            found = max([1, *(count(a) for a in node.args)]) if node.args else 1
            found = 1 if found <= limit else cap  # a function's argument too large is too large
        seen[node] = found
        return found

    return count(value)


def missing_matrices(document: PublishedDocument, gravity_axes: Sequence[str] | None = None) -> str | None:
    """The one-line complaint about the equation matrices a document lacks, or None: a check compares the
    matrices present, so one left out would pass unchecked. M and C always, B from two links on, G along
    `gravity_axes` (the chain's) or, where the chain is not known, along at least one axis."""
    if gravity_axes is None:
        gravity = [name for name in ("G_x", "G_y", "G_z") if name in document.matrices] or ["G_x", "G_y", "G_z"]
    else:
        gravity = [f"G_{axis}" for axis in gravity_axes]
    expected = ["M", *gravity, "C", *(["B"] if document.nlinks > 1 else [])]
    missing = [name for name in expected if name not in document.matrices]
    if not missing:
        return None
    if gravity_axes is None and missing == ["G_x", "G_y", "G_z"]:
        missing = ["G"]
        expected = ["M", "C", *(["B"] if document.nlinks > 1 else []), "at least one of G_x, G_y, G_z"]
    what = f"no {missing[0]} matrix" if len(missing) == 1 else f"no {', '.join(missing)} matrices"
    columns = [name for name in document.matrices if COLUMN_BLOCK.fullmatch(name)]
    if "B" in missing and columns:  # a wide B given only as its column blocks: say that they are not B
        what += f", only its column blocks {', '.join(columns)} (checked against B, not in its place)"
    return f"{document.source}: {what} (expected {', '.join(expected)})"


#: A column block of B as the published documents have them beside B: \\[B2= is B's second column.
COLUMN_BLOCK = re.compile(r"B(\d+)")


def column_out_of_range(document: PublishedDocument, links: int) -> str | None:
    """The one-line complaint about a column Bk of B that the chain's B does not have (B0, or past its
    n(n-1)/2 columns), or None: it would be compared with another column, or with nothing."""
    columns = links * (links - 1) // 2
    for name in document.matrices:
        column = COLUMN_BLOCK.fullmatch(name)
        if column and not 1 <= int(column.group(1)) <= columns:
            has = f"columns B1 to B{columns}" if columns > 1 else "one column, B1" if columns else "no B"
            line = document.displays[name][0]
            return f"{document.source}: line {line}: {name}: no such column of B (a chain of {links} links has {has})"
    return None


def wrong_shapes(document: PublishedDocument) -> str | None:
    """The one-line complaint about the first equation matrix whose shape is not the one its number of
    links n gives (M and C n x n, G_x, G_y, G_z n x 1, B n x n(n-1)/2), or None: a matrix of another size
    would be compared entry by entry only where it overlaps, or not at all."""
    n = document.nlinks
    expected = {"M": (n, n), "G_x": (n, 1), "G_y": (n, 1), "G_z": (n, 1), "C": (n, n), "B": (n, n * (n - 1) // 2)}
    expected |= {name: (n, 1) for name in document.matrices if COLUMN_BLOCK.fullmatch(name)}  # a column of B
    for name, shape in expected.items():
        matrix = document.matrices.get(name)
        if matrix is not None and matrix.shape != shape:
            line = document.displays[name][0]
            return (
                f"{document.source}: line {line}: {name}: shape {matrix.shape}, expected {shape} "
                f"for {n} link{'s' if n != 1 else ''}"
            )
    return None


def entry_name(name: str, shape: tuple[int, int], k: int) -> str:
    """The k-th entry (column-major, 0-based) of a matrix as messages name it: M(2,3), G_x(2), a_1."""
    rows, cols = shape
    row, col = k % rows + 1, k // rows + 1
    if (rows, cols) == (1, 1):
        return name
    return f"{name}({row})" if cols == 1 else f"{name}({row},{col})"


@dataclass
class _Block:
    name: str
    line: int
    latex: str
    texts: list[tuple[int, str]]


#: A chain's .tex is far smaller (the committed four-link ones: under 0.2 MiB); a larger file is no such document.
MAX_DOCUMENT_BYTES = 256 * MIB


def document_lines(text: str) -> list[str]:
    """A document's lines as TeX and an editor count them: ended by LF, CR LF or CR only, a UTF-8 byte order
    mark before the first one left out. str.splitlines also ends a line at a form feed (and at \x1c, \x85,
    U+2028, ...), which in a % line TeX reads as part of the comment: it cut a text expression short without
    a word (m_1<FF> + m_2 read as m_1), and moved every line number after it."""
    return re.split(r"\r\n|\r|\n", text.removeprefix("\ufeff"))


def names_in_text_expressions(text: str) -> set[str]:
    """Every name the % lines of a document's text use (and a stamp's words: harmless as parameters)."""
    return {ident for line in document_lines(text) if line.startswith("%") for ident in _IDENT.findall(line)}


def load_published(path: str | Path, parameters: Iterable[str] = ()) -> PublishedDocument:
    """Read and parse one published `.tex` file (`parameters`: names its text expressions may use besides the
    family's, as parse_published_tex)."""
    path = path if isinstance(path, Path) else Path(path)  # a StdinPath (-) stays standard input
    try:
        text = read_bytes(path, MAX_DOCUMENT_BYTES, "a chain's document is a few MiB at most").decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = f"not UTF-8 text ({exc.reason})" if isinstance(exc, UnicodeDecodeError) else exc.strerror or exc
        raise ChaindynError(f"{path}: cannot read the document: {reason}") from None
    return parse_published_tex(text, str(path), parameters)


def parse_published_tex(text: str, source: str, parameters: Iterable[str] = ()) -> PublishedDocument:
    """Parse the text of a published document; `source` names it in messages and gives the name stem.
    `parameters`: the names its text expressions may use besides the family's (L_i, Lcog_i, m_i, ...), such as
    a spec's offsets d_i, COG vectors xcog_i, products of inertia Ixy_i or names of its own; any other name is
    an error (a published document's typo)."""
    lines = document_lines(text)
    nlinks, type_line, metadata, notes = _header(lines, source)
    blocks = _blocks(lines, source)
    if not blocks:
        raise ChaindynError(f"{source}: no \\[NAME= ... \\] blocks found")
    if nlinks is None:
        indices = [int(m) for b in blocks for _, t in b.texts for m in _INDEXED.findall(t)]
        if not indices:
            raise ChaindynError(f"{source}: cannot tell the number of links (no '% nlinks=' line)")
        nlinks = max(indices)
        claim = f"a name of link {nlinks} in its text expressions"
    else:
        line = max(i for i, text in enumerate(lines[: blocks[0].line], start=1) if _NLINKS.match(text.strip()))
        claim = f"line {line}: % nlinks={nlinks}"
    most = max(_shape(block, source)[0] for block in blocks)
    if nlinks > most:  # every equation matrix has a row per link; and the names of a million links fill GBs
        raise ChaindynError(f"{source}: {claim}, but no matrix has more than {most} rows (one per link)")

    names: dict[str, sp.Symbol] = dict(symbols.parse_names(nlinks))
    own = tuple(dict.fromkeys(name for name in parameters if name not in _FUNCTIONS))
    names.update({name: symbols.by_name(name) for name in own})
    for block in blocks:
        for _, expr_text in block.texts:
            for ident in _IDENT.findall(expr_text):
                if (m := _CONSTANT.match(ident)) is not None:
                    names[ident] = symbols.constant(int(m.group(1)))
                elif (m := _TEMPORARY.match(ident)) is not None:
                    names[ident] = symbols.temporary(int(m.group(1)))

    matrices: dict[str, sp.ImmutableMatrix] = {}
    constants: dict[sp.Symbol, sp.Expr] = {}
    temporaries: dict[sp.Symbol, sp.Expr] = {}
    used: list[tuple[str, sp.Symbol]] = []  # (where, a grouped constant or temporary used there), in file order
    first: dict[sp.Symbol, tuple[str, int]] = {}  # a constant or temporary: the name and line that define it
    for block in blocks:
        rows, cols = _shape(block, source)
        if len(block.texts) != rows * cols:
            raise ChaindynError(
                f"{source}: line {block.line}: {block.name} is {rows} x {cols} but has "
                f"{len(block.texts)} text expressions (expected {rows * cols})"
            )
        elements = []
        for k, (lineno, t) in enumerate(block.texts):
            where = f"line {lineno}: {entry_name(block.name, (rows, cols), k)}"
            element = _parse_element(t, names, f"{source}: {where}")
            elements.append(element)
            used += [(where, s) for s in sorted(element.free_symbols, key=str) if s.name[:2] in ("a_", "t_")]
        matrix = sp.ImmutableMatrix(cols, rows, elements).T  # column-major
        scalar = (rows, cols) == (1, 1)
        constant, temporary = (_CONSTANT.match(block.name), _TEMPORARY.match(block.name)) if scalar else (None, None)
        key = (
            symbols.constant(int(constant.group(1)))
            if constant
            else symbols.temporary(int(temporary.group(1)))
            if temporary
            else None
        )
        if key is not None and key in first:  # t_1 and t1 (or t_01) are one temporary in two spellings
            name, line = first[key]
            kind = "constant " if constant else ""
            again = f"{kind}{block.name} defined twice" + (f" (as {name} on line {line})" if name != block.name else "")
            raise ChaindynError(f"{source}: line {block.line}: {again}")
        if key is not None:
            first[key] = (block.name, block.line)
        if constant is not None:
            constants[key] = matrix[0, 0]
            continue
        if block.name in matrices:
            raise ChaindynError(f"{source}: line {block.line}: {block.name} defined twice")
        matrices[block.name] = matrix
        if temporary is not None:
            temporaries[key] = matrix[0, 0]

    defined = {*constants, *temporaries}
    undefined = [f"{source}: {where}: {s.name} is not defined" for where, s in used if s not in defined]
    if undefined:  # a value of our choosing in its place would be a number the document never states
        raise ChaindynError("\n".join(dict.fromkeys(undefined)))
    relations = None
    if type_line is not None:
        type_at, type_text = type_line
        relations, problem = _relations(type_text)
        if problem is not None:
            notes.append(f"line {type_at}: {problem}")
    stem = Path(source).name
    stem = stem.removesuffix(".tex")
    return PublishedDocument(
        name=stem,
        source=source,
        nlinks=nlinks,
        type_line=None if type_line is None else type_line[1],
        relations=relations,
        metadata=metadata,
        matrices=matrices,
        constants=constants,
        temporaries=temporaries,
        displays={block.name: (block.line, block.latex) for block in blocks},
        decimals=any(
            any(c in number for c in ".eE") for block in blocks for _, t in block.texts for number in _NUMBER.findall(t)
        ),
        header_notes=tuple(notes),
        parameters=own,
    )


def _relations(type_line: str) -> tuple[tuple[str, ...] | None, str | None]:
    """Spec relation names of a `Type=` line such as ``\\perp_z \\parallel``, or None and why not."""
    found: list[str] = []
    for token in re.findall(r"\\[A-Za-z]+(?:_z)?", type_line):
        if token not in TYPE_RELATIONS:
            return None, f"unknown relation {token!r} in the Type= line"
        found.append(TYPE_RELATIONS[token])
    return tuple(found), None


def _header(lines: list[str], source: str) -> tuple[int | None, tuple[int, str] | None, dict[str, str], list[str]]:
    """The `% nlinks=` count, the `Type=` line (with its line number), the key/value pairs of the verbatim
    block, and what of the Type= line and the verbatim block could not be read (no check uses them: notes,
    not errors). The count is what the checks use: two that disagree are an error, named by their lines."""
    nlinks: tuple[int, int] | None = None  # (line, count)
    type_line: tuple[int, str] | None = None
    metadata: dict[str, str] = {}
    notes: list[str] = []
    verbatim: int | None = None  # the line of an open \begin{verbatim}
    for lineno, line in enumerate(lines, start=1):
        stripped = line.strip()
        if stripped.startswith("\\["):
            if verbatim is not None:  # LaTeX would show the displays as verbatim text
                raise ChaindynError(
                    f"{source}: line {verbatim}: \\begin{{verbatim}} without \\end{{verbatim}} before the first"
                    f" display (line {lineno})"
                )
            break
        if (m := _NLINKS.match(stripped)) is not None:
            if nlinks is not None and nlinks[1] != int(m.group(1)):
                raise ChaindynError(
                    f"{source}: line {lineno}: % nlinks={m.group(1)}, but line {nlinks[0]} says % nlinks={nlinks[1]}"
                )
            nlinks = (lineno, int(m.group(1)))
        elif stripped.startswith("Type="):
            type_line = (lineno, stripped[len("Type=") :].strip().strip("$").strip())
        elif stripped == "\\begin{verbatim}":
            verbatim = lineno
        elif stripped == "\\end{verbatim}":
            verbatim = None
        elif verbatim is not None and stripped:
            if ":" in stripped and "=" not in stripped:
                key, value = stripped.split(":", 1)
                metadata[key.strip()] = value.strip().strip("'\"")
            else:
                for item in filter(str.strip, stripped.split(",")):  # a long one ends in a comma, broken
                    if "=" not in item:
                        notes.append(f"line {lineno}: cannot read header item {item.strip()!r}")
                        continue
                    key, value = item.split("=", 1)
                    metadata[key.strip()] = value.strip()
    if verbatim is not None:
        raise ChaindynError(f"{source}: line {verbatim}: \\begin{{verbatim}} without \\end{{verbatim}}")
    return None if nlinks is None else nlinks[1], type_line, metadata, notes


def _blocks(lines: list[str], source: str) -> list[_Block]:
    """Every `\\[NAME=` ... `\\]` block with the `% ` text expressions that follow it."""
    blocks: list[_Block] = []
    current: _Block | None = None
    in_latex = False
    for lineno, line in enumerate(lines, start=1):
        stripped = line.strip()
        if in_latex:
            assert current is not None
            if _BLOCK_END.match(stripped):
                in_latex = False
            elif _BLOCK_START.match(stripped):  # the display ran on into the next one: its \] is gone
                problem = f"{current.name} has no closing \\] before the next display (line {lineno})"
                raise ChaindynError(f"{source}: line {current.line}: {problem}")
            else:
                current.latex += " " + stripped
            continue
        if (m := _BLOCK_START.match(stripped)) is not None:
            name = m.group(1).replace("{", "").replace("}", "")
            current = _Block(name=name, line=lineno, latex=m.group(2), texts=[])
            blocks.append(current)
            in_latex = True
        elif stripped.startswith("\\["):
            raise ChaindynError(f"{source}: line {lineno}: cannot read block start {stripped[:40]!r}")
        elif stripped.startswith("%") and current is not None and not _STAMP.match(stripped):
            text = stripped[1:].strip()
            if current.texts and current.texts[-1][1].endswith("..."):  # MATLAB's continuation: the same entry
                first, before = current.texts[-1]
                current.texts[-1] = (first, f"{before[:-3].rstrip()} {text}")
            else:
                current.texts.append((lineno, text))
    if in_latex:
        assert current is not None
        raise ChaindynError(f"{source}: line {current.line}: {current.name} has no closing \\]")
    return blocks


def _shape(block: _Block, source: str) -> tuple[int, int]:
    """Rows and columns of a block's bmatrix (1 x 1 for a scalar)."""
    latex = block.latex
    start, end = latex.find(r"\begin{bmatrix}"), latex.find(r"\end{bmatrix}")
    if start < 0 and end < 0:
        return 1, 1
    if start < 0 or end < start:
        raise ChaindynError(f"{source}: line {block.line}: {block.name} has an unbalanced bmatrix")
    body = latex[start + len(r"\begin{bmatrix}") : end]
    row_texts = body.split(r"\\")
    widths = {row.count("&") + 1 for row in row_texts}
    if len(widths) != 1:
        raise ChaindynError(f"{source}: line {block.line}: {block.name} has rows of different lengths")
    return len(row_texts), widths.pop()


#: evaluate=False writes the operators as calls
_UNEVALUATED: dict[str, object] = {**_GLOBALS, "Add": sp.Add, "Mul": sp.Mul, "Pow": sp.Pow}
#: A power that may make large exact numbers or huge expansions: one of a number or a parenthesised base
#: (10^999, (a+b)^2), or an exponent that is no small integer literal (x^(1/2)). L_1^2 - a name, though it
#: ends in a digit, to a small literal - is safe as it is, and is what our documents write throughout.
#: A number's digits are tried once (d+(.d*)?): d+.?d* tried every split of a 300-digit number, and a line
#: of thousands of them took a minute.
_POWER_TO_CHECK = re.compile(
    r"(?<![\w.])(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?\s*\^|\)\s*\^|\^\s*(?![-+]?\d{1,3}(?![\d.eE(]))"
)
#: Decimal digits an exact number in a text expression may reach: 10^(9^9) would take sympy hours, and
#: Python prints no integer of more than 4300 digits.
MAX_NUMBER_DIGITS = 4000
#: The largest exponent of a sum or product: our documents write ^2; (a + b + ...)^1e5 expands without end.
MAX_EXPONENT = 64


def _chained_power(text: str) -> bool:
    """Whether a power is raised again, a^b^c (also 2^sin(t)^2, 2^((t))^2): MATLAB groups it (a^b)^c,
    Python and sympy a^(b^c). The operand after each ^ is skipped (a sign, then a number, a name with or
    without its call's parentheses, or a parenthesised group) and the next character looked at."""
    for start in (m.end() for m in re.finditer(r"\^", text)):
        k = start
        while k < len(text) and text[k] in " +-":
            k += 1
        if k < len(text) and (text[k].isalnum() or text[k] in "_."):
            while k < len(text) and (text[k].isalnum() or text[k] in "_."):
                k += 1
            while k < len(text) and text[k] == " ":
                k += 1
        if k < len(text) and text[k] == "(":
            depth = 0
            while k < len(text):
                depth += {"(": 1, ")": -1}.get(text[k], 0)
                k += 1
                if depth == 0:
                    break
        while k < len(text) and text[k] == " ":
            k += 1
        if k < len(text) and text[k] == "^":
            return True
    return False


def _digits(number: sp.Rational) -> float:
    """Decimal digits of an exact number's numerator and denominator (from their bit lengths: no float of
    a number too large for one)."""
    return (abs(int(number.p)).bit_length() + int(number.q).bit_length()) * math.log10(2)


def _made_digits(factor: sp.Basic) -> float:
    """Digits of the exact number a factor brings into a product: a number's, a power of a number's (2^(1/2)
    twice is 2), a product's the sum of its factors'."""
    if factor.is_Rational:
        return _digits(factor)
    if factor.is_Number:
        return 17.0  # a float: a double's digits
    if factor.is_Pow and factor.base.is_Rational and factor.exp.is_Rational:
        return _digits(factor.base) * abs(float(factor.exp))
    if factor.is_Mul:
        return sum(_made_digits(f) for f in factor.args)
    return 0.0


def size_problem(operation: type, args: Sequence[sp.Expr]) -> str | None:
    """Why sympy must not evaluate `operation` (Add, Mul or Pow) of the evaluated `args`, or None: it would
    make an exact number of more than MAX_NUMBER_DIGITS digits ({10}^{{10}^{12}}, 9^(9^9), a product of
    thousands of long numbers, 1/p + 1/q + ... over many primes) or raise a sum or product beyond
    MAX_EXPONENT ((a + b)^100000: expanding it never ends). Both readers, of the text expressions and of
    the displays, ask it before each operation, so no number grows past the limit unasked."""
    too_many = f"makes a number of more than {MAX_NUMBER_DIGITS} digits"
    if operation is sp.Pow:
        base, exponent = args
        if not exponent.is_Rational or base in (sp.S.Zero, sp.S.One, sp.S.NegativeOne):
            return None  # x^y, 2^sqrt(2): no number is made; 1^(10^9) is 1
        big = _digits(exponent) > 300
        size = math.inf if big else abs(float(exponent))
        if base.is_Symbol:  # L_1^1000 makes no number
            return None
        if not base.is_Number and size > MAX_EXPONENT:
            return f"has a power beyond ^{MAX_EXPONENT}"
        return too_many if size * _made_digits(base) > MAX_NUMBER_DIGITS else None
    if operation is sp.Mul:
        return too_many if sum(_made_digits(a) for a in args) > MAX_NUMBER_DIGITS else None
    if operation is sp.Add:  # like terms combine: their coefficients over the least common denominator
        terms = [t for a in args for t in (a.args if a.is_Add else (a,))]
        coefficients = [t.as_coeff_Mul()[0] for t in terms]
        rationals = [c for c in coefficients if c.is_Rational]
        denominator = 1
        for c in rationals:
            denominator = math.lcm(denominator, int(c.q))
            if denominator.bit_length() * math.log10(2) > MAX_NUMBER_DIGITS:
                return too_many
        numerators = max((abs(int(c.p)).bit_length() for c in rationals), default=0) * math.log10(2)
        made = numerators + math.log10(len(terms) + 1) + 2 * denominator.bit_length() * math.log10(2)
        return too_many if made > MAX_NUMBER_DIGITS else None
    return None


def _literal_digits(text: str) -> float:
    """At most how many digits the exact numbers of a text without powers reach: a product of its numbers'
    (a decimal 1.5e-300 is 15/10^301)."""
    total = 0.0
    for number in _NUMBER.findall(text):
        mantissa, _, exponent = number.lower().partition("e")
        total += len(mantissa) + abs(int(exponent or 0)) + 1
    return total


def _check_magnitude(text: str, names: Mapping[str, sp.Symbol], where: str) -> None:
    """Refuse a text expression whose evaluation would make exact numbers of more than MAX_NUMBER_DIGITS
    digits (9^(9^(9^9)), 1.0001^(10^7): exact, 1.0001 is 10001/10000; a product of thousands of long
    numbers) or raise a sum or product beyond MAX_EXPONENT ((a + b)^100000): it is read unevaluated and
    evaluated innermost first, each operation asked size_problem before sympy computes it."""
    try:
        tree = parse_expr(
            text,
            local_dict=dict(names),
            global_dict=dict(_UNEVALUATED),
            transformations=_TRANSFORMATIONS,
            evaluate=False,
        )
    except Exception:  # the evaluated reading below names what is wrong with it
        return

    def evaluated(node: sp.Basic) -> sp.Basic:
        if node.is_Atom or not node.args:
            return node
        args = [evaluated(arg) for arg in node.args]
        if node.func in (sp.Add, sp.Mul, sp.Pow) and (problem := size_problem(node.func, args)) is not None:
            raise ChaindynError(f"{where}: text expression {_quoted(text)} {problem}")
        return node.func(*args)

    try:
        evaluated(tree)
    except RecursionError:  # as deep as the evaluated reading below, which names it
        return


#: How much of a text expression a message quotes: a line may hold megabytes.
QUOTED_CHARS = 200


def _quoted(text: str) -> str:
    """A text expression as a message quotes it: whole, or its start and its length."""
    return repr(text) if len(text) <= QUOTED_CHARS else f"{text[:QUOTED_CHARS]!r}... ({len(text)} characters)"


#: The dot of an element-wise operator: on scalars .* ./ .^ are * / ^ (2.*x is 2 .* x; 1.5.^2 is 1.5 .^ 2).
_ELEMENTWISE = re.compile(r"\.(?=\s*[*/^])")


def _parse_element(text: str, names: Mapping[str, sp.Symbol], where: str) -> sp.Expr:
    """One text expression in MATLAB syntax, with only known names and functions, numbers a double holds
    (MATLAB reads 1e400 as Inf) and a value (no division by zero); `where` names the file, line and entry."""
    if not text:
        raise ChaindynError(f"{where}: empty text expression")
    text = _ELEMENTWISE.sub("", text)  # MATLAB's element-wise .* ./ .^ (matlabFunction writes them) on scalars
    if not _ALLOWED_CHARS.match(text):
        raise ChaindynError(f"{where}: unexpected character in text expression {_quoted(text)}")
    if re.search(r"\*\s*\*", text):  # Python's power (sympy reads * * so too), which the checks of ^ below
        # would not see: 10**(10**8) ran for hours
        raise ChaindynError(f"{where}: ** in text expression {_quoted(text)}: MATLAB writes a power as a^b")
    for number in _NUMBER.findall(text):
        value = float(number)
        if value == float("inf") or (value == 0 and any(c in "123456789" for c in number.lower().split("e")[0])):
            raise ChaindynError(f"{where}: number {number} out of range (beyond what a double holds)")
    for ident in _IDENT.findall(_NUMBER.sub(" ", text)):
        if ident not in names and ident not in _FUNCTIONS:
            raise ChaindynError(f"{where}: unknown name {ident!r} in text expression")
    depth = 0
    for char in text:
        depth += {"(": 1, ")": -1}.get(char, 0)
        if depth < 0:
            break
    if depth:
        raise ChaindynError(f"{where}: unbalanced parentheses in text expression {_quoted(text)}")
    if _chained_power(text):  # Python's ** (sympy's reading) groups the other way
        raise ChaindynError(
            f"{where}: a^b^c in text expression {_quoted(text)}: MATLAB reads it as (a^b)^c; write it so"
        )
    if _POWER_TO_CHECK.search(text) or _literal_digits(text) > MAX_NUMBER_DIGITS:  # how large may it get?
        _check_magnitude(text, names, where)
    try:
        expr = parse_expr(text, local_dict=dict(names), global_dict=dict(_GLOBALS), transformations=_TRANSFORMATIONS)
    except (SyntaxError, TokenError, TypeError, ValueError, AttributeError, sp.SympifyError) as exc:
        reason = exc.msg if isinstance(exc, SyntaxError) else exc.args[0] if exc.args else type(exc).__name__
        raise ChaindynError(f"{where}: cannot parse text expression {_quoted(text)}: {reason}") from None
    except (RecursionError, MemoryError):  # Python's compiler nests a sum's terms or a chain of unary minus
        raise ChaindynError(
            f"{where}: text expression too long or too deeply nested to read ({len(text)} characters)"
        ) from None
    if not isinstance(expr, sp.Expr):
        raise ChaindynError(f"{where}: text expression {_quoted(text)} is not a scalar expression")
    if (reason := undefined_reason(expr)) is not None:
        raise ChaindynError(f"{where}: {reason}")
    return expr
