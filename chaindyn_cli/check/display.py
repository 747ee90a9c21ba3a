"""Read a display's LaTeX back into sympy, as a reader of the documents reads it.

A document states each quantity twice: a LaTeX display for people and `% ` text expressions for tools.
`diff` and `reduce` read the text; this module reads the display, so that a check can ask whether the two
say the same thing (a display is what a reader copies into a paper or a controller).

The grammar is the documents' notation, as their legends state it, and nothing more: sums, products
(`\\,`), `\\frac{..}{..}`, powers (`{L_{1}}^2`), brackets (`\\left( \\right)`, `\\bigl( \\bigr)`),
`\\sin` and `\\cos` of a bracketed argument, the shorthands s_i, c_{ij}, s_{1,10} (the sine and cosine of
theta_i + theta_j + ...), decimals (exact), and the names of the legends: theta_{i}, \\dot{\\theta}_{i},
\\ddot{\\theta}_{i}, L_{i}, L_{cog i}, m_{i}, d_{i}, I_{xx i}, I_{a i}, x_{cog i}, a_{k}, t_{k}, g_{x},
MX_{i}, ZZ_{1R}. The line breaks of an aligned display (`\\\\`, `&`, `\\quad`) are no operators. What it
does not know is an error naming the display and the place, never a guess.

Besides, the names a chain's spec brings itself (a COG `xc1`, an offset `h3`, the `xat4` of `import
--symbolic`), which the documents print as sympy prints a symbol's name (`xc_{1}`, `xat_{4}`, `\\delta`):
the caller gives them, and model.printed says how they print.

The printers that write the displays (publish.notation) are not used here: a reader that shared their
tables would agree with them whatever they printed.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from chaindyn_cli.check.published import MAX_NUMBER_DIGITS, PublishedDocument, entry_name, size_problem
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.printed import printed

__all__ = ["DisplayTooLargeError", "Mismatch", "display_mismatches", "read_definition", "read_display", "read_displays"]


class DisplayTooLargeError(ChaindynError):
    """A display whose numbers or powers sympy must not compute ({10}^{{10}^{12}}: hours, or all memory):
    bad input, where a display the reader cannot read is a difference to report."""


_NUMBER = re.compile(r"\d+(?:\.\d+)?")
_LETTERS = re.compile(r"[A-Za-z]+")
_BRACKETS = ((r"\left(", r"\right)"), (r"\bigl(", r"\bigr)"), (r"\Bigl(", r"\Bigr)"), ("(", ")"))
_PRODUCT_SIGNS = (r"\,", r"\cdot", r"\times")
_LINE_BREAKS = re.compile(r"\\begin\{aligned\}(?:\[t\])?|\\end\{aligned\}|\\\\|&|\\quad|\\qquad")
#: (letters, subscript) -> the name of the symbol (see symbols.by_name), by the legends' notation
_NAMES: tuple[tuple[str, re.Pattern[str], str], ...] = (
    ("L", re.compile(r"cog(\d+)"), "Lcog{0}"),
    ("L", re.compile(r"(\d+)"), "L_{0}"),
    ("I", re.compile(r"(xx|xy|xz|yy|yz|zz)(\d+)"), "I{0}{1}"),
    ("I", re.compile(r"a(\d+)"), "Ia_{0}"),
    *((axis, re.compile(r"cog(\d+)"), axis + "cog{0}") for axis in "xyz"),
    *((letter, re.compile(r"(\d+)"), letter + "_{0}") for letter in "mdat"),  # mass, offset, constant, temporary
    ("g", re.compile(r"([xyz])"), "g_{0}"),
    *((name, re.compile(r"(\d+R?)"), name + "_{0}") for name in ("MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")),
)


#: What the documents set before a bmatrix too wide for the page (layout.py): its columns drawn closer.
_CLOSER_COLUMNS = re.compile(r"\\setlength\{\\arraycolsep\}\{[0-9.]+pt\}")


def _without_spaces(latex: str) -> str:
    """LaTeX as the reader reads it: white space dropped, where it ends a macro before a letter a product
    (\\alpha b, as TeX reads it); after \\quad (a line broken after \\bigl( begins with a name: \\quad c_5) a
    space."""
    text = re.sub(r"(\\(?!q?quad(?![A-Za-z]))[A-Za-z]+)\s+(?=[A-Za-z])", r"\1\\,", latex)
    return re.sub(r"\s+", "", text)


_OwnNames = Mapping[str, tuple[tuple[str, sp.Symbol], ...]]


@lru_cache(maxsize=64)
def _own_names(parameters: tuple[str, ...]) -> _OwnNames:
    """The printed form of each name a spec brings (xc1 as xc_{1}) and its symbol, by the form's first
    character, longest first: xat_{3} is tried before an x of the spec's own. A form two names share
    (x_a_b and x_ab both print x_{a b}) is left out: which one a display means, it cannot tell."""
    meanings: dict[str, set[sp.Symbol]] = {}
    for name in parameters:
        if spelling := _without_spaces(printed(name)):
            meanings.setdefault(spelling, set()).add(symbols.by_name(name))
    found: dict[str, list[tuple[str, sp.Symbol]]] = {}
    for spelling, (symbol, *others) in sorted(meanings.items(), key=lambda item: (-len(item[0]), item[0])):
        if not others:
            found.setdefault(spelling[0], []).append((spelling, symbol))
    return {first: tuple(pairs) for first, pairs in found.items()}


def read_display(latex: str, where: str, parameters: Iterable[str] = ()) -> sp.ImmutableMatrix:
    """What a display after its `NAME=` says: a matrix (bmatrix rows `\\\\`, columns `&`) or a scalar
    (1 x 1), possibly broken into aligned lines. `parameters`: the names of the chain's spec besides the
    family's (xc1, xat4, h3), read as the documents print them (xc_{1})."""
    own = _own_names(tuple(parameters))
    text = _CLOSER_COLUMNS.sub("", _without_spaces(latex))  # a wide matrix's columns drawn closer: no meaning
    start, end = text.find(r"\begin{bmatrix}"), text.find(r"\end{bmatrix}")
    if start < 0:
        return sp.ImmutableMatrix([[_read_entry(_LINE_BREAKS.sub("", text), where, own)]])
    if end < start or text[:start] or text[end + len(r"\end{bmatrix}") :]:
        raise ChaindynError(f"{where}: cannot read the display: text outside its bmatrix")
    rows = [row.split("&") for row in text[start + len(r"\begin{bmatrix}") : end].split(r"\\")]
    if len({len(row) for row in rows}) != 1:
        raise ChaindynError(f"{where}: cannot read the display: rows of different lengths")
    return sp.ImmutableMatrix(
        [
            [_read_entry(entry, f"{where}({r + 1},{c + 1})", own) for c, entry in enumerate(row)]
            for r, row in enumerate(rows)
        ]
    )


_DEFINITION = re.compile(
    r"^\s*(?:\\begin\{aligned\}\s*)?([A-Za-z]+(?:_\{[A-Za-z0-9]+\}|_[A-Za-z0-9])?)\s*&?=(.*)$", re.S
)


def read_definition(math: str, where: str, parameters: Iterable[str] = ()) -> tuple[str, sp.ImmutableMatrix] | None:
    """(name, meaning) of a standalone display as Markdown and org files hold them, ``M=\\begin{bmatrix}..``
    or ``\\begin{aligned} t_{1} &= ...``; None for one that defines no name (the equation of motion).
    `parameters` as read_display."""
    match = _DEFINITION.match(math)
    if match is None:
        return None
    name = match.group(1).replace("{", "").replace("}", "")
    body = match.group(2)
    if math.lstrip().startswith("\\begin{aligned}"):
        body = "\\begin{aligned}&" + body
    return name, read_display(body, f"{where}: {name}", parameters)


def _read_entry(text: str, where: str, own: _OwnNames) -> sp.Expr:
    reader = _Reader(text, where, own)
    value = reader.sum()
    if reader.at < len(text):
        reader.fail("cannot read")
    return value


class _Reader:
    """Recursive descent over one entry's LaTeX, white space removed."""

    def __init__(self, text: str, where: str, own: _OwnNames) -> None:
        self.text, self.at, self.where, self.own = text, 0, where, own

    def fail(self, problem: str) -> None:
        shown = self.text[self.at : self.at + 30] or "the end"
        raise ChaindynError(f"{self.where}: cannot read the display: {problem} at {shown!r}")

    def checked(self, operation: type, *args: sp.Expr) -> sp.Expr:
        """operation(*args), once size_problem finds it safe to compute."""
        if (problem := size_problem(operation, args)) is not None:
            raise DisplayTooLargeError(f"{self.where}: the display {problem}")
        return operation(*args)

    def take(self, token: str) -> bool:
        if self.text.startswith(token, self.at):
            self.at += len(token)
            return True
        return False

    def expect(self, token: str) -> None:
        if not self.take(token):
            self.fail(f"expected {token!r}")

    def sum(self) -> sp.Expr:
        terms = [-self.product() if self.take("-") else (self.take("+"), self.product())[1]]
        while True:
            if self.take("+"):
                terms.append(self.product())
            elif self.take("-"):
                terms.append(-self.product())
            else:
                return self.checked(sp.Add, *terms)

    def product(self) -> sp.Expr:
        factors = [self.power()]
        while True:
            if any(self.take(sign) for sign in _PRODUCT_SIGNS) or self._factor_follows():
                factors.append(self.power())
            else:
                return self.checked(sp.Mul, *factors)

    def _factor_follows(self) -> bool:
        """Juxtaposition: a factor starts here (a name, a number, a group, a bracket, a function)."""
        rest = self.text[self.at :]
        if not rest or rest[0] in "+-})^_&":
            return False
        if rest[0] == "\\":
            return not rest.startswith((r"\right", r"\bigr", r"\Bigr"))
        return True

    def power(self) -> sp.Expr:
        base = self.primary()
        if self.take("^"):
            base = self.checked(sp.Pow, base, self.exponent())
        return base

    def exponent(self) -> sp.Expr:
        if self.take("{"):
            value = self.sum()
            self.expect("}")
            return value
        match = re.compile(r"\d").match(self.text, self.at)
        if match is None:
            self.fail("expected an exponent")
        self.at += 1
        return sp.Integer(int(match.group()))  # type: ignore[union-attr]

    def primary(self) -> sp.Expr:
        if (own := self.own_name()) is not None:  # first: a spec's theta_x prints \theta_{x}, no joint angle
            return own
        if self.take(r"\frac"):
            numerator = self.group()
            return self.checked(sp.Mul, numerator, self.checked(sp.Pow, self.group(), sp.S.NegativeOne))
        if self.text.startswith("{", self.at):
            return self.group()
        for opening, closing in _BRACKETS:
            if self.take(opening):
                value = self.sum()
                self.expect(closing)
                return value
        for macro, function in ((r"\sin", sp.sin), (r"\cos", sp.cos)):
            if self.take(macro):
                power = self.exponent() if self.take("^") else None
                self.expect(r"\left(")
                value = function(self.sum())
                self.expect(r"\right)")
                return value if power is None else self.checked(sp.Pow, value, power)
        if self.take(r"\sqrt"):
            return self.checked(sp.Pow, self.group(), sp.S.Half)
        number = _NUMBER.match(self.text, self.at)
        if number is not None:
            if len(number.group()) > MAX_NUMBER_DIGITS:  # nor can Python write one of 4300 digits back
                raise DisplayTooLargeError(
                    f"{self.where}: the display has a number of more than {MAX_NUMBER_DIGITS} digits"
                )
            self.at = number.end()
            return sp.Rational(number.group())  # a decimal as written: exact
        return self.name()

    def group(self) -> sp.Expr:
        self.expect("{")
        value = self.sum()
        self.expect("}")
        return value

    def own_name(self) -> sp.Expr | None:
        """A name of the spec's own, as printed, where one starts here and ends: xat_{3} is no x of the spec
        followed by more, nor is xc_{1} of xc_{12}, nor x of the x_{cog1} of the legends."""
        for spelling, symbol in self.own.get(self.text[self.at : self.at + 1], ()):
            end = self.at + len(spelling)
            after = self.text[end : end + 1]
            if (
                self.text.startswith(spelling, self.at)
                and after != "_"
                and not (after.isalpha() and spelling[-1].isalpha())
            ):
                self.at = end
                return symbol
        return None

    def name(self) -> sp.Expr:
        for macro, kind in ((r"\ddot{\theta}", "thetadd_"), (r"\dot{\theta}", "thetad_"), (r"\theta", "theta_")):
            if self.take(macro):
                index = self.subscript()
                if not index.isdigit():
                    self.fail(f"expected a joint number after {macro}")
                return symbols.by_name(f"{kind}{int(index)}")
        letters = _LETTERS.match(self.text, self.at)
        if letters is None:
            self.fail("expected a name, a number or a bracket")
        start = self.at
        self.at = letters.end()  # type: ignore[union-attr]
        subscript = self.subscript() if self.text.startswith("_", self.at) else ""
        value = _symbol(letters.group(), subscript)  # type: ignore[union-attr]
        if value is None:
            self.at = start
            self.fail("unknown name")
        return value  # type: ignore[return-value]

    def subscript(self) -> str:
        self.expect("_")
        if self.take("{"):
            end = self.text.find("}", self.at)
            if end < 0:
                self.fail("unclosed subscript")
            value, self.at = self.text[self.at : end], end + 1
            return value
        if self.at >= len(self.text):
            self.fail("expected a subscript")
        self.at += 1
        return self.text[self.at - 1]


def _symbol(letters: str, subscript: str) -> sp.Expr | None:
    """A name of the legends, or the shorthand s_23 = sin(theta_2 + theta_3); None for any other."""
    if letters in ("s", "c") and re.fullmatch(r"\d+(?:,\d+)*", subscript):
        indices = subscript.split(",") if "," in subscript else list(subscript)
        angle = sp.Add(*(symbols.theta(int(i)) for i in indices))
        return sp.sin(angle) if letters == "s" else sp.cos(angle)
    for head, pattern, template in _NAMES:
        match = pattern.fullmatch(subscript) if head == letters else None
        if match is not None:
            return symbols.by_name(template.format(*match.groups()))
    return None


@dataclass(frozen=True)
class Mismatch:
    """A display that does not say what its text says, at `line`: an entry that differs in meaning
    (kind "meaning", `entry` M(2,3)), a matrix of another shape ("shape") or one the reader cannot read
    ("unread"); `detail` says it, from the entry on."""

    line: int
    entry: str
    kind: str
    detail: str


def read_displays(document: PublishedDocument) -> dict[str, sp.ImmutableMatrix | ChaindynError]:
    """Each display of a document read back (or why it cannot be read: a difference display_mismatches
    reports). A display too large to compute is bad input, raised naming the file and its line: a caller
    reads the displays with the rest of the document, before any check starts."""
    shown: dict[str, sp.ImmutableMatrix | ChaindynError] = {}
    for name, (line, latex) in document.displays.items():
        try:
            shown[name] = read_display(latex, name, document.parameters)
        except DisplayTooLargeError as exc:  # nothing to compare, and no difference to report
            raise ChaindynError(f"{document.source}: line {line}: {exc}") from None
        except ChaindynError as exc:
            shown[name] = exc
    return shown


def display_mismatches(
    document: PublishedDocument,
    same: Callable[[sp.Expr, sp.Expr], bool],
    displays: Mapping[str, sp.ImmutableMatrix | ChaindynError] | None = None,
) -> list[Mismatch]:
    """Every display entry that does not mean what its text expression means by `same` (the temporaries a
    display uses read from their text, constants left as they are), and every display that cannot be read
    or is of another shape. Empty when every display says what its text says. `displays`: read_displays'
    reading of them, where the caller has it."""
    found = []
    for name, shown in (read_displays(document) if displays is None else displays).items():
        line = document.displays[name][0]
        if isinstance(shown, ChaindynError):
            found.append(Mismatch(line, name, "unread", str(shown)))
            continue
        written = document.written(name)
        if shown.shape != written.shape:
            shapes = f"{shown.rows} x {shown.cols}, its text {written.rows} x {written.cols}"
            found.append(Mismatch(line, name, "shape", f"{name}: the display is {shapes}"))
            continue
        for k, (a, b) in enumerate(zip(shown.T, written.T)):  # column-major, as the text is written
            if not same(document.expand_temporaries(a), document.expand_temporaries(b)):
                entry = entry_name(name, shown.shape, k)
                found.append(Mismatch(line, entry, "meaning", f"{entry}: the display differs in meaning from its text"))
    return found
