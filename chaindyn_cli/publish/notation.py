"""How expressions and chain types are written: LaTeX for people, MATLAB text for tools.

Both are sympy printer subclasses, so every choice (shorthands, separators, signs) is made while walking
the expression tree, never by editing printed strings.

- LaTeX follows the published documents: ``L_{1}``, ``L_{cog2}``, ``m_{3}``, ``a_{4}``, ``\\theta_{2}``,
  products joined by ``\\,``, powers ``{L_{1}}^2``, and ``c_1``, ``s_{23}``, ``c_{123}`` for the cosine or
  sine of one angle or of a plain sum of angles; any other angle is written out:
  ``\\cos\\left(2\\,\\theta_{2}+\\theta_{3}\\right)``.
- MATLAB text is what the ``% `` lines of a published ``.tex`` hold (``theta_2``, ``Lcog3``, ``^``,
  ``(L_2^2*m_3)/2``). It round-trips exactly through ``sympy.parse_expr`` with ``convert_xor``.
- For a chain with numbers substituted (``values:``), numbers that terminate print as decimals, and a
  product's number sits inside or outside its bracketed sums wherever that writes fewer digits
  (``0.25 L_1 (a_7 + 2.902434423391 x_cog5)``, not ``(1000000000000 a_7 + 2902434423391 x_cog5) L_1 / 4e12``):
  the same number exactly; its text reads back (decimals as the rationals they are) to the same value. Only
  a number longer than a double (a fraction of more than 15 digits above or below the line, from a zero
  angle that is not a quarter turn, or a decimal of more than 15 significant digits) is rounded, to 15
  significant digits (see decimal_numbers).

Type lines: the relation of each link 2..n to its parent, in link order (``$\\perp \\parallel $``). In a
branched chain (a tree) the same relations are followed by a plain-text note outside the math naming which
links sit on which parent, e.g. ``$\\parallel \\parallel $ (tree: links 2, 3 on link 1)``; the math part
keeps exactly the published tokens, so readers of ``Type=`` lines still find one relation per link.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from decimal import Decimal
from fractions import Fraction
from functools import lru_cache
from math import gcd

import sympy as sp
from pylatexenc import latexwalker, macrospec
from pylatexenc.latex2text import LatexNodes2Text, SpecialsTextSpec, get_default_latex_context_db
from sympy.core.add import _addsort
from sympy.core.exprtools import decompose_power
from sympy.printing.latex import LatexPrinter
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.str import StrPrinter

from chaindyn_cli.model.spec import ChainSpec, yaml_number
from chaindyn_cli.publish.texwidth import FractionPiece

__all__ = [
    "RELATION_LATEX",
    "THIN",
    "ChainLatexPrinter",
    "MatlabPrinter",
    "clear_memos",
    "decimals_on",
    "is_negative_term",
    "latex",
    "latex_pieces",
    "latex_sum",
    "latex_text",
    "matlab",
    "negated",
    "ordered_terms",
    "printing_terms",
    "shorthand_indices",
    "sort_key",
    "text",
    "tree_note",
    "type_line",
    "type_math",
    "type_text",
]

#: The LaTeX symbol of each spec relation, as in the published ``Type=`` lines.
RELATION_LATEX: dict[str, str] = {"par": r"\parallel", "perp": r"\perp", "perpz": r"\perp_z"}

THIN = r"\,"  # the product separator of the published LaTeX
_THETA = re.compile(r"theta_(\d+)")
# Symbol name -> LaTeX, for the names of chaindyn_cli.model.symbols (tried in order).
_SYMBOL_LATEX: tuple[tuple[re.Pattern[str], str], ...] = (
    (_THETA, r"\theta_{{{0}}}"),
    (re.compile(r"thetad_(\d+)"), r"\dot{{\theta}}_{{{0}}}"),
    (re.compile(r"thetadd_(\d+)"), r"\ddot{{\theta}}_{{{0}}}"),
    (re.compile(r"Lcog(\d+)"), "L_{{cog{0}}}"),
    (re.compile(r"L_(\d+)"), "L_{{{0}}}"),
    (re.compile(r"m_(\d+)"), "m_{{{0}}}"),
    (re.compile(r"I(xx|xy|xz|yy|yz|zz)(\d+)"), "I_{{{0}{1}}}"),
    (re.compile(r"Ia_(\d+)"), "I_{{a{0}}}"),  # a joint's rotor inertia
    (re.compile(r"([xyz])cog(\d+)"), "{0}_{{cog{1}}}"),
    (re.compile(r"d_(\d+)"), "d_{{{0}}}"),
    (re.compile(r"a_(\d+)"), "a_{{{0}}}"),
    (re.compile(r"t_(\d+)"), "t_{{{0}}}"),
    (re.compile(r"g_([xyz])"), "g_{{{0}}}"),
    # standard inertial parameters (MX_2) and base parameters (ZZ_1R), as the display heads write them
    (re.compile(r"(MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_(\d+R?)"), "{0}_{{{1}}}"),
    (re.compile(r"Y_b"), "Y_b"),
)


def _angle_index(expr: sp.Basic) -> int | None:
    """i when expr is the joint angle theta_i."""
    if isinstance(expr, sp.Symbol):
        match = _THETA.fullmatch(expr.name)
        if match:
            return int(match.group(1))
    return None


def shorthand_indices(arg: sp.Basic) -> tuple[int, ...] | None:
    """Sorted angle indices when arg is one angle or a sum of distinct angles with coefficient 1."""
    terms = arg.args if isinstance(arg, sp.Add) else (arg,)
    indices = [_angle_index(term) for term in terms]
    if any(i is None for i in indices) or len(set(indices)) != len(indices):
        return None
    return tuple(sorted(i for i in indices if i is not None))


def _lone_sum(factors: Sequence[sp.Expr | str]) -> bool:
    """Whether a denominator is one sum (a base parameter's 1/(L_1 + d_2)), written without brackets."""
    return len(factors) == 1 and isinstance(factors[0], sp.Add)


def _ordered_factors(expr: sp.Expr) -> list[sp.Expr]:
    """sympy's factor order with bracketed sums last: -s_1 (...) and c_1 (...) as published."""
    factors = _sorted_factors(expr) if isinstance(expr, sp.Mul) else [expr]
    return sorted(factors, key=lambda f: isinstance(f.as_base_exp()[0], sp.Add))


def _constant_terms_first(terms: Sequence[sp.Expr]) -> list[sp.Expr]:
    """sympy's term order, but angle-free terms first: M_22 = a_3 + 2 L_2 a_4 c_3 as published."""
    return sorted(terms, key=_has_angle)


@lru_cache(maxsize=1 << 16)
def _has_angle(expr: sp.Basic) -> bool:
    """Whether a joint angle occurs in expr (free_symbols, walked afresh on every call, with the subterms'
    answers remembered)."""
    if isinstance(expr, sp.Symbol):
        return _angle_index(expr) is not None
    return any(_has_angle(arg) for arg in expr.args)


@lru_cache(maxsize=1 << 16)
def _printing_order(expr: sp.Add) -> tuple[sp.Expr, ...]:
    """The terms of a sum in printing order, shared by both printers.

    sympy's ordering (`as_ordered_terms`) is the costliest step of printing a long expression, and the
    same sums are printed as LaTeX, as MATLAB text and split into lines, so each is ordered once.
    """
    return tuple(_constant_terms_first(sympy_term_order(expr)))


_NUMBERS = (sp.Number, sp.NumberSymbol)


def _not_number(term: sp.Basic) -> bool:
    return not isinstance(term, _NUMBERS)


@lru_cache(maxsize=1 << 17)
def sort_key(expr: sp.Basic) -> tuple:
    """sympy's sort key (`Expr.sort_key`, core/expr.py), built from the remembered keys of the parts.

    Ordering the factors and terms of a big chain's expressions asks for the keys of the same subexpressions
    many thousand times; sympy keeps 1000 of them and orders every sum inside a key afresh. This is its
    construction (coefficient, base and exponent, the class, the keys of the ordered arguments) with
    sympy_term_order and the factor order below, and sympy's own method for atoms and anything unusual.
    Its rational numbers (the coefficient, exponents) are Python's: comparing two keys compares them, and
    sympy compares its numbers through sympify each time (most of the cost of ordering a sum's generators
    and a product's factors); the order is the same. tests/test_notation.py compares the two on every
    subexpression of the committed chains.
    """
    if not isinstance(expr, sp.Expr) or expr.is_Atom:
        return _plain(expr.sort_key())
    coeff, rest = expr.as_coeff_Mul()
    exp: sp.Expr = sp.S.One
    if rest.is_Pow:
        rest, exp = rest.as_base_exp()
        if rest is sp.S.Exp1:
            return _plain(expr.sort_key())
    if rest.is_Atom or not rest.is_commutative:
        return _plain(expr.sort_key())
    if isinstance(rest, sp.Add):
        args: Sequence[sp.Basic] = sympy_term_order(rest)
    elif isinstance(rest, sp.Mul):
        args = _sorted_factors(rest)
    else:
        args = rest.args
    keys = tuple(sort_key(arg) for arg in args)
    return rest.class_key(), (len(keys), keys), sort_key(exp), _plain(coeff)


def _plain(key: object) -> object:
    """A sort key (or a part of one) with sympy's rationals as int and Fraction."""
    if isinstance(key, tuple):
        return tuple(_plain(part) for part in key)
    if isinstance(key, sp.Integer):
        return int(key.p)
    if isinstance(key, sp.Rational):
        return Fraction(int(key.p), int(key.q))
    return key


def _sorted_factors(expr: sp.Mul) -> list[sp.Expr]:
    """`Mul.as_ordered_factors` with remembered keys (sympy's own where a negative number leads)."""
    if expr.is_commutative and not (expr.args[0].is_Number and expr.args[0].is_extended_negative):
        return sorted(expr.args, key=sort_key)
    return list(expr.as_ordered_factors())


def sympy_term_order(expr: sp.Add) -> list[sp.Expr]:
    """`expr.as_ordered_terms()`, the same order, at a fraction of its cost on long sums.

    sympy (core/expr.py, `as_ordered_terms` with `as_terms`) sorts the terms by their exponent vectors
    over the generators (powers' bases, in `default_sort_key` order), descending, then by the numeric
    coefficient; most of its time goes into sort keys of the same few generators, recomputed for every
    sum. This is that algorithm with the generators' keys remembered; sums outside it (non-commutative
    factors, the special two-term case sympy treats first) are left to sympy. Where every exponent is
    positive a term's key is the same in every sum (_term_key) and remembered: a big chain's sums have
    hundreds of generators, a term about five, and most terms recur in several sums. tests/test_notation.py
    compares both ways with sympy's on every sum of the committed chains.
    """
    args = expr.args
    if not expr.is_commutative:
        return list(expr.as_ordered_terms())
    if len(args) == 2:  # sympy's special case: 1 - x stays in that order
        first, second = sorted(args, key=_not_number)
        if isinstance(first, _NUMBERS) and isinstance(second, sp.Mul):
            factors = sorted(second.args, key=_not_number)
            if len(factors) == 2 and isinstance(factors[0], sp.Number) and first.is_positive and factors[0].is_negative:
                return [first, second]
    keys = [_term_key(term) for term in args]
    if None in keys:
        return dense_term_order(args)
    return [term for _, term in sorted(zip(keys, args), key=_first)]


def dense_term_order(terms: Sequence[sp.Expr]) -> list[sp.Expr]:
    """The terms in sympy's order by its own keys: the exponent vector over every generator of the sum (in
    sort-key order), descending, then the value (any exponents, negative ones included)."""
    rows = [(term, *_term_powers(term)) for term in terms]
    generators = {base for _, _, powers in rows for base in powers}
    index = {g: i for i, g in enumerate(sorted(generators, key=sort_key))}

    def key(row: tuple[sp.Expr, complex, dict[sp.Basic, int]]) -> tuple:
        _, value, powers = row
        dense = [0] * len(index)
        for base, exp in powers.items():
            dense[index[base]] = -exp
        return tuple(dense), (), ((bool(value.imag), value.imag), (value.real, value.imag))

    return [term for term, _, _ in sorted(rows, key=key)]


def _first(pair: tuple) -> object:
    return pair[0]


@lru_cache(maxsize=1 << 17)
def _term_key(term: sp.Expr) -> tuple | None:
    """A term's key in sympy's term order, the same in every sum; None where an exponent is not positive.

    sympy compares exponent vectors over the sum's generators. With positive exponents the vector written
    sparsely, ((0, generator's sort key, -exponent) of those present, ..., (1,)), compares the same way: at
    the first generator where two terms differ, the one that has it (its negative entry below the other's
    0), or has it to a higher power, comes first, and the end mark (1,) follows every generator. It names
    generators by their sort keys instead of their places in one sum, so it holds in every sum.
    """
    value, powers = _term_powers(term)
    if any(exp <= 0 for exp in powers.values()):
        return None
    monomial = (*sorted((0, sort_key(base), -exp) for base, exp in powers.items()), (1,))
    return monomial, (), ((bool(value.imag), value.imag), (value.real, value.imag))


def _quotient(p: int, q: int) -> float:
    """p/q correctly rounded, or an infinity where no float is that large (which int division refuses)."""
    try:
        return p / q
    except OverflowError:
        return math.inf if (p < 0) == (q < 0) else -math.inf


@lru_cache(maxsize=1 << 17)
def _term_powers(term: sp.Expr) -> tuple[complex, dict[sp.Basic, int]]:
    """A term as sympy's as_terms reads it: its numeric value and the exponent of each generator. Remembered
    (most terms recur across a chain's sums, four times on average), so the dict is shared: read it only."""
    if isinstance(term, sp.Mul):  # as_coeff_Mul's split, without building the product of the rest
        factors = term.args
        coeff = factors[0] if factors[0].is_Number else sp.S.One
        factors = factors[1:] if coeff is factors[0] else factors
    else:
        coeff, rest = term.as_coeff_Mul()
        factors = () if rest is sp.S.One else (rest,)
    # complex() of a sympy number evaluates it with mpmath; a rational's is the correctly rounded quotient
    value = complex(_quotient(int(coeff.p), int(coeff.q))) if isinstance(coeff, sp.Rational) else complex(coeff)
    powers: dict[sp.Basic, int] = {}
    for factor in factors:
        number, base, exp = _factor_power(factor)
        if base is None:
            value *= number
        else:
            powers[base] = exp
    return value, powers


@lru_cache(maxsize=1 << 16)
def _factor_power(factor: sp.Expr) -> tuple[complex, sp.Basic | None, int]:
    """(its value, None, 0) for a numeric factor of a term, else (1, generator, exponent), as as_terms reads
    it; remembered, since the same factors (L_1, s_2, m_3) recur in thousands of terms."""
    if isinstance(factor, sp.Symbol):
        return 1, factor, 1
    if factor.is_number:
        try:
            return complex(factor), None, 0
        except (TypeError, ValueError):
            pass
    if isinstance(factor, sp.Pow) and factor.exp.is_Integer and not factor.base.is_Rational:
        return 1, factor.base, int(factor.exp)  # decompose_power's answer for an integer power
    if isinstance(factor, sp.Pow):
        base, exp = decompose_power(factor)
        return 1, base, exp
    return 1, factor, 1


def is_negative_term(expr: sp.Basic) -> bool:
    """True when a term prints with a leading minus (negative numeric coefficient)."""
    if isinstance(expr, sp.Add):
        return False
    # as_coeff_Mul's coefficient (a product's leading number, a number itself), without building the rest
    coeff = expr.args[0] if isinstance(expr, sp.Mul) else expr
    if isinstance(coeff, sp.Rational):  # its sign without the assumption system (which deduces every fact)
        return coeff.p < 0
    return bool(coeff.is_Number and coeff.is_negative)


@lru_cache(maxsize=1 << 16)
def negated(expr: sp.Expr) -> sp.Expr:
    """-expr, built once: the printers write a negative term as a minus and its negation, the layout
    compares entries with the negations of its temporaries, and the same terms recur across sums (negating
    a long sum rebuilds and re-sorts every term)."""
    return -expr


#: How numbers print: exact fractions (0), fractions with those too long for a double rounded (1), decimals (2)
_DECIMALS: ContextVar[int] = ContextVar("chaindyn_decimals", default=0)


@contextmanager
def decimal_numbers(enabled: bool = True, rounded: bool = False) -> Iterator[None]:
    """Within this block, numbers that have a finite decimal expansion print as decimals (0.13585, not
    2717/20000): for chains with numbers substituted (values:), where fractions only hide the robot's data.
    Still exact: the published-document reader reads decimals back as the same rationals. The one exception:
    a number longer than a double holds - a fraction with more than 15 digits above or below the line (a
    zero angle that is not a quarter turn makes them: its exactly orthogonal rotation has entries near 10^18
    in their denominators), or a decimal of more than 15 significant digits (products of a robot's 12-digit
    numbers) - prints rounded to 15 significant digits: 0.03125 rather than
    145744576428100647/4663826445699220880, 0.00561640716513434 rather than
    0.0056164071651343439823923291061275; within 5e-15 of itself, beyond the precision of the robot's data.

    rounded (without enabled): fractions stay fractions, but one longer than a double holds is rounded all the
    same (a chain with symbols and a zero angle that is not a quarter turn: 70-digit fractions otherwise)."""
    token = _DECIMALS.set(2 if enabled else 1 if rounded else 0)
    try:
        yield
    finally:
        _DECIMALS.reset(token)


def option_number(value: Fraction | str) -> str:
    """A spec option's number as the headers, legends and JSON show it, as the spec writes it: 0, 1, 0.5,
    1/3 (exactly: not 0.3333333333333333); a name (vector, d_2, h3) as it is."""
    return value if isinstance(value, str) else yaml_number(value)


def decimal(value: sp.Rational) -> str | None:
    """The exact decimal text of a rational with a terminating expansion, when decimal numbers are on; a
    number too long to read or to hold in a double, rounded (see decimal_numbers)."""
    mode = _DECIMALS.get()
    if not mode or (value.q == 1 and abs(value.p) < 10**EXACT_DIGITS):  # a longer integer is rounded too
        return None
    if mode == 1 and not _too_long(abs(int(value.p)), int(value.q)):  # only what is too long
        return None
    return _decimal_text(value)


#: the digits a number may have and still print exactly (a double's): a fraction's above and below the
#: line, a decimal's significant ones
EXACT_DIGITS = 15


@lru_cache(maxsize=1 << 14)
def _decimal_text(value: sp.Rational) -> str | None:
    """A non-integer rational as a decimal: rounded where it is too long for a double (_too_long), else
    exact where its expansion terminates; None for a fraction that stays one."""
    p, q = abs(int(value.p)), int(value.q)
    if _too_long(p, q):
        text = _rounded_text(p, q)
    else:
        digits = _decimal_places(q)
        if digits is None:
            return None
        whole, fraction = divmod(p * 10**digits // q, 10**digits)
        text = f"{whole}.{str(fraction).rjust(digits, '0')}"
    return f"-{text}" if value < 0 else text


@lru_cache(maxsize=1 << 16)
def _too_long(p: int, q: int) -> bool:
    """Whether p/q (positive, q > 1, lowest terms) is longer than a double holds: a fraction with more than
    EXACT_DIGITS digits above or below the line, or a decimal with more than EXACT_DIGITS significant digits
    (a product of a robot's 12-digit numbers: 0.0056164071651343439823923291061275)."""
    places = _decimal_places(q)
    longest = 10**EXACT_DIGITS  # the first number of more digits: str() of one of 4300 digits raised
    if places is None:
        return p >= longest or q >= longest
    return p * 10**places // q >= longest


def _rounded_text(p: int, q: int) -> str:
    """p/q (positive) to EXACT_DIGITS significant digits, written out without an exponent, as the exact
    decimals are."""
    return format(Decimal(f"{p / q:.{EXACT_DIGITS}g}"), "f")


@lru_cache(maxsize=1 << 16)
def _decimal_places(q: int) -> int | None:
    """How many digits after the point p/q (in lowest terms) takes, if its expansion terminates: q = 2^a 5^b."""
    twos = fives = 0
    while q % 2 == 0:
        q, twos = q // 2, twos + 1
    while q % 5 == 0:
        q, fives = q // 5, fives + 1
    return max(twos, fives) if q == 1 else None


#: A rational as (numerator, denominator) in lowest terms, denominator positive: plain integers, because
#: readable_product weighs thousands of them per chain (Fraction and sympy arithmetic are slow here).
Ratio = tuple[int, int]


@lru_cache(maxsize=1 << 16)
def _written_length(p: int, q: int) -> int:
    """The characters |p/q| takes in decimal mode: none for 1 (not written), an integer's, a terminating
    decimal's digits, or for a fraction (whose expansion does not terminate) its digits plus _FRACTION, so
    that weighing numbers never trades decimals for a fraction (fewer fractions first, then fewer digits).
    The sign is written either way (the product's or the sum's)."""
    p = abs(p)
    if q == 1:
        return 0 if p == 1 else len(str(p))
    if _too_long(p, q):  # printed rounded (_rounded)
        return len(_rounded_text(p, q))
    places = _decimal_places(q)
    if places is None:
        return _FRACTION + len(str(p)) + len(str(q))
    return len(str(p // q)) + 1 + places  # whole part, point, the digits after it


_FRACTION = 10**6  # more than the digits of any sum: a fraction outweighs every decimal


def _ratio_length(p: int, q: int) -> int:
    g = gcd(p, q)
    return _written_length(p // g, q // g)


#: how many of a sum's coefficients readable_product tries as the number to take out of it (the shortest
#: written first): enough for the sums of a robot's data, few enough for a sum of hundreds of terms
_DIVISOR_CANDIDATES = 8


def _ratio(number: sp.Basic) -> Ratio:
    return (int(number.p), int(number.q)) if isinstance(number, sp.Rational) else (1, 1)


#: A term of a sum as the weighing sees it: its number, and for a term with a bracketed sum of its own
#: (which takes a number in, readable_product again) the plain numbers of that sum's terms, else None.
Term = tuple[int, int, "tuple[Ratio, ...] | None"]


@lru_cache(maxsize=1 << 16)
def _sum_numbers(total: sp.Add) -> tuple[Term, ...]:
    """Each term's rational coefficient (1 for a term without a number in front) and, for a term that has
    a bracketed sum of its own, that sum's numbers (one level: deeper sums count as plain numbers)."""
    return tuple(_term_numbers(term) for term in total.args)


def _term_numbers(term: sp.Expr) -> Term:
    p, q = _ratio(term.args[0] if isinstance(term, sp.Mul) else term)
    inner = _own_sum(term)
    return (p, q, tuple((ip, iq) for ip, iq, _ in _sum_numbers(inner)) if inner is not None else None)


def _own_sum(term: sp.Expr) -> sp.Add | None:
    """The first bracketed sum of a product that has a factor besides its sums (what readable_product
    rewrites), else None."""
    if not isinstance(term, sp.Mul):
        return None
    factors = [f for f in term.args if not f.is_Number]
    sums = [f for f in factors if isinstance(f, sp.Add)]
    return sums[0] if sums and len(sums) < len(factors) else None


def _term_cost(p: int, q: int, inner: tuple[Ratio, ...] | None) -> int:
    """The characters a term's number p/q costs: its own, or for a term with a sum of its own the least
    that the number and that sum's numbers cost together, moved where they are shortest."""
    if inner is None:
        return _ratio_length(p, q)
    g = gcd(p, q)
    return _best_cost((p // g, q // g), inner)


@lru_cache(maxsize=1 << 16)
def _best_cost(coeff: Ratio, numbers: tuple[Ratio, ...]) -> int:
    terms = tuple((p, q, None) for p, q in numbers)
    return min(_cost(coeff, terms, divisor) for divisor in ((1, 1), *_candidates(terms)))


def _cost(coeff: Ratio, terms: tuple[Term, ...], divisor: Ratio) -> int:
    """What c d (... k_j / d ...) writes, in characters (see _written_length)."""
    (cp, cq), (a, b) = coeff, divisor
    return _ratio_length(cp * a, cq * b) + sum(_term_cost(p * b, q * a, inner) for p, q, inner in terms)


def _candidates(terms: tuple[Term, ...]) -> list[Ratio]:
    """The numbers worth taking out of a sum: its terms' own, and those of a term's own sum times the term's
    (a number that sits in a term's sum comes out through the term)."""
    distinct = {(abs(p), q) for p, q, _ in terms}
    for p, q, inner in terms:
        for ip, iq in inner or ():
            a, b = abs(p * ip), q * iq
            g = gcd(a, b)
            distinct.add((a // g, b // g))
    return sorted(distinct, key=lambda k: (_written_length(*k), k))[:_DIVISOR_CANDIDATES]


@lru_cache(maxsize=1 << 16)
def _shortest_divisor(coeff: Ratio, terms: tuple[Term, ...]) -> Ratio | None:
    """The term coefficient d that c d (... k_j / d ...) writes in the fewest characters, if fewer than now."""
    divisor = min(_candidates(terms), key=lambda d: _cost(coeff, terms, d))
    better = divisor != (1, 1) and _cost(coeff, terms, divisor) < _cost(coeff, terms, (1, 1))
    return divisor if better else None


@lru_cache(maxsize=1 << 16)
def _divided(total: sp.Add, divisor: Ratio) -> sp.Expr:
    """total / divisor term by term, one object per sum and divisor (the printers' memos find it again)."""
    factor = sp.Rational(divisor[1], divisor[0])
    terms = [_scaled(term, factor) for term in total.args]
    # sympy's Add of terms that are all different: its number first, the rest in its canonical order
    # (tested equal to sp.Add(*terms)), without collecting like terms again (5x faster on these sums)
    numbers = [term for term in terms if term.is_Number]
    others = [term for term in terms if not term.is_Number]
    _addsort(others)
    return sp.Add._from_args(numbers + others)


def _scaled(term: sp.Expr, factor: sp.Rational) -> sp.Expr:
    """term * factor, for a term of a sum: its number replaced, the canonical order of its factors kept
    (a product's number comes first), without sympy's flattening of the whole product again."""
    if isinstance(term, sp.Rational):
        return term * factor
    args = term.args if isinstance(term, sp.Mul) else (term,)
    coeff, rest = (args[0], args[1:]) if isinstance(args[0], sp.Rational) else (sp.S.One, args)
    coeff = coeff * factor
    if coeff is sp.S.One:
        return rest[0] if len(rest) == 1 else sp.Mul._from_args(rest)
    return sp.Mul._from_args((coeff, *rest))


@lru_cache(maxsize=1 << 16)
def readable_product(expr: sp.Mul) -> tuple[sp.Rational, sp.Expr] | None:
    """A positive product c x (k_1 y_1 + k_2 y_2 + ...) with its number moved into or out of its sums where
    that writes fewer digits: for chains with values:, whose exact rationals compaction leaves as an integer
    sum under one small factor, 0.00000000000025 L_1 (1000000000000 a_7 + 2902434423391 x_cog5) reads
    0.25 L_1 (a_7 + 2.902434423391 x_cog5). The same number, exactly; None where nothing gets shorter.

    Only for products with a factor besides their sums, so that the MATLAB text, read back, stays this
    product (a number times one bracketed sum alone would be multiplied out by sympy). The product of the
    other factors it returns is for the printers, which order factors themselves: it is not re-sorted."""
    args = expr.args
    if not any(isinstance(f, sp.Add) for f in args):
        return None
    numbered = isinstance(args[0], sp.Rational)
    (cp, cq), factors = _ratio(args[0]), list(args[1:] if numbered else args)
    if all(isinstance(f, sp.Add) for f in factors):
        return None
    changed = False
    for index, factor in enumerate(factors):
        numbers = _sum_numbers(factor) if isinstance(factor, sp.Add) else None
        divisor = _shortest_divisor((cp, cq), numbers) if numbers else None
        if divisor is not None:
            factors[index] = _divided(factor, divisor)
            cp, cq = cp * divisor[0], cq * divisor[1]
            g = gcd(cp, cq)
            cp, cq, changed = cp // g, cq // g, True
    return (sp.Rational(cp, cq), sp.Mul._from_args(factors)) if changed else None


def coefficient_and_factors(expr: sp.Mul) -> tuple[sp.Rational, sp.Expr]:
    """A positive product's number and the product of its other factors, as the printers write it: in
    decimal mode (values:) with its number moved where it writes fewer digits (readable_product), and a
    number that rounds to 1 (1.00000000000000005, from a 45-degree zero angle's rotation) not written, as 1
    is not: it is 1 to the 15 significant digits such numbers print with. Where that leaves a number too big
    to round in the product's sums as they print, the product takes its number into them instead
    (_pushed_in)."""
    if not _DECIMALS.get():
        return expr.as_coeff_Mul()
    coeff, rest = readable_product(expr) or expr.as_coeff_Mul()
    if _holds_too_big(rest) and any(_prints_too_big(f, _DECIMALS.get()) for f in sp.Mul.make_args(rest)):
        coeff, rest = _pushed_in(expr)
    return (sp.S.One, rest) if coeff.q != 1 and decimal(coeff) == "1" else (coeff, rest)


#: numbers from this size up print all their digits however they are rounded (an integer has no digits
#: after the point to drop): 866025403784438646763723170753, a zero angle's 30-digit cosine times 10^30
_TOO_BIG = 10**EXACT_DIGITS


@lru_cache(maxsize=1 << 16)
def _holds_too_big(expr: sp.Basic) -> bool:
    """Whether a number of _TOO_BIG or more sits anywhere in expr."""
    if isinstance(expr, sp.Rational):
        return abs(int(expr.p)) >= _TOO_BIG * int(expr.q)
    return any(_holds_too_big(arg) for arg in expr.args)


@lru_cache(maxsize=1 << 16)
def _prints_too_big(expr: sp.Basic, mode: int) -> bool:
    """Whether expr, printed, shows a number of _TOO_BIG or more: each product with its number where the
    printers put it (coefficient_and_factors), each of its factors printed on its own. mode: the decimal
    mode the printers are in (part of the key)."""
    if not _holds_too_big(expr):
        return False
    if isinstance(expr, sp.Rational):
        return True
    if isinstance(expr, sp.Mul):
        positive = negated(expr) if is_negative_term(expr) else expr
        if not isinstance(positive, sp.Mul):
            return _prints_too_big(positive, mode)
        coeff, rest = coefficient_and_factors(positive)
        return _prints_too_big(coeff, mode) or any(_prints_too_big(f, mode) for f in sp.Mul.make_args(rest))
    return any(_prints_too_big(arg, mode) for arg in expr.args)


@lru_cache(maxsize=1 << 16)
def _pushed_in(expr: sp.Mul) -> tuple[sp.Rational, sp.Expr]:
    """c x (k_1 y_1 + ...) as 1 x (c k_1 y_1 + ...), for a product whose sums hold a number too big to round.

    Compaction takes the exact content out of sums of a zero angle's 30-digit cosines, which can leave
    1/2000000000000000000000000000000 L_4 (866025403784438646763723170753 s_4 + s_3 (...)) with the big
    numbers a level deeper than readable_product weighs. Taken into the sum (and by each of its terms,
    printed the same way, into theirs) the number meets them and every product prints rounded:
    L_4 (0.433012701892219 s_4 + ...). A product whose number is 1 is left as it is (its terms take their
    own numbers in), as is one whose big number is not in a sum of its own (a power of a sum). The same
    value, exactly, until printed."""
    coeff, rest = expr.as_coeff_Mul()
    factors = list(rest.args) if isinstance(rest, sp.Mul) else [rest]
    index = next((i for i, f in enumerate(factors) if isinstance(f, sp.Add) and _holds_too_big(f)), None)
    if index is None or coeff is sp.S.One:
        return coeff, rest
    factors[index] = _divided(factors[index], (int(coeff.q), int(coeff.p)))
    return sp.S.One, sp.Mul._from_args(factors)


class MemoPrinter:
    """A printer mixin that prints each subexpression once.

    The same products (L_1 m_2 s_2, ...) recur across the thousands of terms of a big chain's matrices and
    its regressor, and sympy's printers walk each afresh (precedence, ordering, parenthesizing). The text
    of a subexpression does not depend on where it sits, only on the printer's settings and on whether
    decimal numbers are on, which are part of the key; calls with printer keywords (LaTeX's ``exp=``, an
    explicit ``order=``) and Floats (whose text depends on the nesting depth) are not memoised.
    """

    MEMO_LIMIT = 1 << 18  # entries; past it the memo starts again (a regenerate prints many chains)

    def __init__(self, settings: dict | None = None) -> None:
        super().__init__(settings)  # type: ignore[call-arg]
        self._memos: tuple[dict[sp.Basic, str], ...] = ({}, {}, {})  # one per _DECIMALS mode

    def forget(self) -> None:
        for memo in self._memos:
            memo.clear()

    def _print(self, expr: object, **kwargs: object) -> str:
        if kwargs or not isinstance(expr, sp.Basic) or isinstance(expr, sp.Float):
            return super()._print(expr, **kwargs)  # type: ignore[misc]
        memo = self._memos[_DECIMALS.get()]
        text = memo.get(expr)
        if text is None:
            if len(memo) >= self.MEMO_LIMIT:
                memo.clear()
            text = memo[expr] = super()._print(expr)  # type: ignore[misc]
        return text


@lru_cache(maxsize=1 << 17)
def _precedence(expr: sp.Basic) -> int:
    """sympy's precedence (printing/precedence.py), remembered, and for a product without building its
    negation: precedence_Mul asks Mul.could_extract_minus_sign, which compares the product with its
    negation (equal only with a zoo factor, left to sympy) and then reads the sign of the leading number."""
    if not isinstance(expr, sp.Mul) or sp.S.ComplexInfinity in expr.args:
        return precedence(expr)
    mul = PRECEDENCE["Mul"]
    if any(isinstance(arg, sp.Function) and getattr(arg, "precedence", mul) < mul for arg in expr.args):
        return mul
    first = expr.args[0]
    negative = first.p < 0 if isinstance(first, sp.Rational) else first.is_Number and first.is_extended_negative
    return PRECEDENCE["Add"] if negative else mul


class StrMemoPrinter(MemoPrinter):
    """For printers built on sympy's StrPrinter: its parenthesize and _print_Add, the same text, with the
    precedence of each subexpression remembered."""

    def parenthesize(self, item: sp.Basic, level: int, strict: bool = False) -> str:
        prec = _precedence(item) if isinstance(item, sp.Basic) else precedence(item)
        if prec < level or (not strict and prec <= level):
            return f"({self._print(item)})"
        return self._print(item)

    def _print_Add(self, expr: sp.Add, order: str | None = None) -> str:
        prec = _precedence(expr)
        parts: list[str] = []
        for term in self._as_ordered_terms(expr, order=order):  # type: ignore[attr-defined]
            t = self._print(term)
            if t.startswith("-") and not term.is_Add:
                sign, t = "-", t[1:]
            else:
                sign = "+"
            parts += [sign, f"({t})" if _precedence(term) < prec or term.is_Add else t]
        sign = parts.pop(0)
        return ("" if sign == "+" else sign) + " ".join(parts)


class PublishedOrder:
    """A printer mixin for the published term order: sympy's, angle-free terms first, each sum ordered once
    for every printer (_printing_order)."""

    def _as_ordered_terms(self, expr: sp.Expr, order: str | None = None) -> list[sp.Expr]:
        if (order or self.order) is None and isinstance(expr, sp.Add):  # type: ignore[attr-defined]
            return list(_printing_order(expr))
        return _constant_terms_first(super()._as_ordered_terms(expr, order=order))  # type: ignore[misc]


class ChainLatexPrinter(MemoPrinter, PublishedOrder, LatexPrinter):
    """LaTeX in the published notation (see module docstring)."""

    printmethod = "_chaindyn_latex"
    #: A sum or product prints as its pieces joined (each is split into pieces to be measured anyway, and
    #: one split serves both); False prints it directly, as tests/test_notation.py does to compare the two.
    JOIN_PIECES = True

    def __init__(self, settings: dict | None = None) -> None:
        super().__init__({"mul_symbol": r"\,", **(settings or {})})
        self._pieces: tuple[dict[sp.Basic, tuple[str, ...]], ...] = ({}, {}, {})  # one per _DECIMALS mode

    def forget(self) -> None:
        super().forget()
        for pieces in self._pieces:
            pieces.clear()

    # -- atoms ---------------------------------------------------------------------------------
    def _print_Symbol(self, expr: sp.Symbol, style: str = "plain") -> str:
        for pattern, template in _SYMBOL_LATEX:
            match = pattern.fullmatch(expr.name)
            if match:
                return template.format(*match.groups())
        return super()._print_Symbol(expr, style=style)

    def _shorthand(self, letter: str, indices: tuple[int, ...]) -> str:
        """c_2, s_{23}, c_{123}; indices of 10 or more are separated by commas (c_{1,10})."""
        sep = "," if any(i >= 10 for i in indices) else ""
        sub = sep.join(str(i) for i in indices)
        return f"{letter}_{sub}" if len(sub) == 1 else f"{letter}_{{{sub}}}"

    def _print_trig(self, expr: sp.Expr, letter: str, macro: str, exp: str | None) -> str:
        arg = expr.args[0]
        indices = shorthand_indices(arg)
        if indices is not None:
            tex = self._shorthand(letter, indices)
            return tex if exp is None else f"{{{tex}}}^{_exponent(exp)}"
        power = "" if exp is None else f"^{{{exp}}}"
        return rf"{macro}{power}\left({self._print(arg)}\right)"

    def _print_cos(self, expr: sp.Expr, exp: str | None = None) -> str:
        return self._print_trig(expr, "c", r"\cos", exp)

    def _print_sin(self, expr: sp.Expr, exp: str | None = None) -> str:
        return self._print_trig(expr, "s", r"\sin", exp)

    # -- operators -----------------------------------------------------------------------------
    def _print_Add(self, expr: sp.Add, order: str | None = None) -> str:
        """Terms joined by + and - without spaces, as published."""
        if self.JOIN_PIECES and (order or self.order) is None:
            return "".join(self.pieces(expr))
        return self.sum_of(self._as_ordered_terms(expr, order=order))

    def sum_of(self, terms: Sequence[sp.Expr]) -> str:
        """The LaTeX of a sum of these terms in this order (a sum's own order is _as_ordered_terms')."""
        return "".join(self._signed(terms, lambda term: (self._print(term),)))

    @staticmethod
    def _signed(terms: Sequence[sp.Expr], written: Callable[[sp.Expr], Sequence[str]]) -> tuple[str, ...]:
        """The terms, each written as `written` writes it, joined by + and by - before a negative one's
        negation (a leading minus stays the term's own)."""
        out: list[str] = []
        for i, term in enumerate(terms):
            if i and is_negative_term(term):
                out.append("-")
                term = negated(term)
            elif i:
                out.append("+")
            out += written(term)
        return tuple(out)

    def _print_Mul(self, expr: sp.Mul) -> str:
        """Factors joined by \\, ; a rational coefficient p/q becomes \\frac{p ...}{q ...}."""
        if self.JOIN_PIECES:
            return "".join(self.pieces(expr))  # signs, factors and separators, as _split gives them
        if is_negative_term(expr):
            return "-" + self._print(negated(expr))
        numer, denom = self._mul_parts(expr)
        num_tex = THIN.join(self._factor(f) if isinstance(f, sp.Basic) else f for f in numer) or "1"
        if not denom:
            return num_tex
        if _lone_sum(denom):  # \frac{..}{L_1 + d_2}: the bar brackets it already
            den_tex = self._print(denom[0])
        else:
            den_tex = THIN.join(self._factor(f) if isinstance(f, sp.Basic) else f for f in denom)
        return rf"\frac{{{num_tex}}}{{{den_tex}}}"

    def _mul_parts(self, expr: sp.Mul) -> tuple[list[sp.Expr | str], list[sp.Expr | str]]:
        """The numerator's and the denominator's factors of a positive product, the coefficient's digits
        as text."""
        coeff, rest = coefficient_and_factors(expr)
        as_decimal = decimal(coeff)
        numer: list[sp.Expr | str] = [as_decimal] if as_decimal else ([] if coeff.p == 1 else [str(coeff.p)])
        denom: list[sp.Expr | str] = [] if coeff.q == 1 or as_decimal else [str(coeff.q)]
        for factor in _ordered_factors(rest):
            base, exp = factor.as_base_exp()
            if exp.is_Number and exp.is_negative:
                denom.append(base**-exp)
            elif factor is not sp.S.One:
                numer.append(factor)
        return numer, denom

    def pieces(self, expr: sp.Expr) -> tuple[str, ...]:
        """The LaTeX of expr as whole pieces that join to it: signs, products' factors and their
        separators, a bracketed sum's brackets and terms, a fraction as one piece that knows its numerator's
        and denominator's pieces. What texwidth.joined_width measures one by one, so that each recurring
        factor (s_2, L_{1}, ...) is read once, not once per term it is in."""
        memo = self._pieces[_DECIMALS.get()]
        found = memo.get(expr)
        if found is None:
            if len(memo) >= self.MEMO_LIMIT:
                memo.clear()
            found = memo[expr] = self._split(expr)
        return found

    def _split(self, expr: sp.Expr) -> tuple[str, ...]:
        if isinstance(expr, sp.Add):
            return self._signed(self._as_ordered_terms(expr), self.pieces)
        if isinstance(expr, sp.Mul):
            if is_negative_term(expr):
                return ("-", *self.pieces(negated(expr)))
            numer, denom = self._mul_parts(expr)
            above = self._product_pieces(numer) or ("1",)
            if not denom:
                return above
            # one piece, measured from both parts' pieces; a lone sum below the bar needs no brackets
            below = self.pieces(denom[0]) if _lone_sum(denom) else self._product_pieces(denom)
            return (FractionPiece(rf"\frac{{{''.join(above)}}}{{{''.join(below)}}}", above, below),)
        if isinstance(expr, (sp.sin, sp.cos)) and shorthand_indices(expr.args[0]) is None:
            macro = r"\sin" if isinstance(expr, sp.sin) else r"\cos"  # written out, as _print_trig does
            return (macro, r"\left(", *self.pieces(expr.args[0]), r"\right)")
        return (self._print(expr),)

    def _product_pieces(self, factors: Sequence[sp.Expr | str]) -> tuple[str, ...]:
        """The pieces of factors joined by \\, as _print_Mul joins them (a bracketed sum's terms apart)."""
        out: list[str] = []
        for k, factor in enumerate(factors):
            if k:
                out.append(THIN)
            if isinstance(factor, sp.Add):
                out += [r"\left(", *self.pieces(factor), r"\right)"]
            else:
                out.append(self._print(factor) if isinstance(factor, sp.Basic) else factor)
        return tuple(out)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return decimal(expr) or super()._print_Rational(expr)

    def _factor(self, factor: sp.Expr) -> str:
        tex = self._print(factor)
        return rf"\left({tex}\right)" if isinstance(factor, sp.Add) else tex

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp.is_Integer and exp > 1:
            if isinstance(base, sp.Symbol):
                return f"{{{self._print(base)}}}^{_exponent(str(exp))}"
            if isinstance(base, (sp.cos, sp.sin)):
                return self._print(base, exp=str(exp))
            if isinstance(base, (sp.Add, sp.Mul)):
                return rf"\left({self._print(base)}\right)^{_exponent(str(exp))}"
        return super()._print_Pow(expr, rational=rational)


def _exponent(exp: str) -> str:
    """^2 stays bare, as published; longer exponents are braced."""
    return exp if len(exp) == 1 else f"{{{exp}}}"


class MatlabPrinter(StrMemoPrinter, PublishedOrder, StrPrinter):
    """MATLAB text of the published ``% `` lines: ``^`` powers and ``(p*...)/q`` rational coefficients."""

    printmethod = "_chaindyn_matlab"

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.args
        if exp == sp.S.Half:
            return f"sqrt({self._print(base)})"
        prec = PRECEDENCE["Pow"]
        base_text = self.parenthesize(base, prec, strict=True)
        exp_text = self._print(exp) if exp.is_Integer and exp >= 0 else f"({self._print(exp)})"
        return f"{base_text}^{exp_text}"

    def _print_Mul(self, expr: sp.Mul) -> str:
        """MATLAB's (p*...)/q layout, written so that parse_expr rebuilds exactly this product.

        Python evaluates a*b*c from the left and sympy distributes a number over a sum (2*(x + y) becomes
        2*x + 2*y), so a number or a minus sign must never meet a bracketed sum first: sums go last, and
        a product of sums only is bracketed as a whole.
        """
        sign = ""
        if is_negative_term(expr):
            sign, expr = "-", negated(expr)
            if not isinstance(expr, sp.Mul):
                text = self._print(expr)
                return f"-({text})" if isinstance(expr, sp.Add) else f"-{text}"
        coeff, rest = coefficient_and_factors(expr)
        as_decimal = decimal(coeff)
        numer: list[sp.Expr] = []
        denom: list[sp.Expr] = []
        for factor in _ordered_factors(rest):
            base, exp = factor.as_base_exp()
            if exp.is_Number and exp.is_negative:
                denom.append(base**-exp)
            elif factor != 1:
                numer.append(factor)
        texts = [self.parenthesize(f, PRECEDENCE["Mul"]) for f in numer]
        sums_first = bool(numer) and isinstance(numer[0], sp.Add)
        body = "*".join(texts) or "1"
        if sums_first and (coeff.p != 1 or as_decimal or sign or len(texts) > 1):
            body = f"({body})" if len(texts) > 1 else body
        if as_decimal:
            body = f"{as_decimal}*{body}"
        elif coeff.p != 1:
            body = f"{coeff.p}*{body}"
        divisors = [str(coeff.q)] if coeff.q != 1 and not as_decimal else []
        divisors += [self.parenthesize(d, PRECEDENCE["Mul"]) for d in denom]
        if not divisors:
            return sign + body
        simple = len(texts) <= 1 and coeff.p == 1 and not as_decimal and not sums_first
        divisor = divisors[0] if len(divisors) == 1 else "(" + "*".join(divisors) + ")"
        return f"{sign}{body if simple else f'({body})'}/{divisor}"

    def _print_Rational(self, expr: sp.Rational) -> str:
        return decimal(expr) or (str(expr.p) if expr.q == 1 else f"{expr.p}/{expr.q}")


class TextPrinter(StrMemoPrinter, StrPrinter):
    """sympy's own text (`sympy.sstr`), memoised: what the JSON holds, read back by `sympy.sympify`."""

    def _as_ordered_terms(self, expr: sp.Expr, order: str | None = None) -> list[sp.Expr]:
        """StrPrinter's term order; sympy's default one (as_ordered_terms) without its recomputed keys."""
        if (order or self.order) is None and isinstance(expr, sp.Add):
            return sympy_term_order(expr)
        return super()._as_ordered_terms(expr, order=order)  # type: ignore[misc]

    def _print_Mul(self, expr: sp.Mul) -> str:
        """StrPrinter's product text for the products chains have (a rational coefficient, factors without
        negative powers), without its detour through a negated copy; anything else goes to StrPrinter."""
        args = expr.args
        unevaluated = args[0] is sp.S.One or any(
            isinstance(a, sp.Number) or (a.is_Pow and all(ai.is_Integer for ai in a.args)) for a in args[1:]
        )
        coeff = args[0] if args[0].is_Number else sp.S.One  # as_coeff_Mul's, without building the rest
        if unevaluated or not expr.is_commutative or not isinstance(coeff, sp.Rational):
            return super()._print_Mul(expr)
        # the factors of _keep_coeff(-coeff, rest) where the coefficient is negative, without building it
        factors: Sequence[sp.Expr] = args
        if coeff.p < 0:
            factors = args[1:] if coeff == -1 else (-coeff, *args[1:])
        if self.order not in ("old", "none") and len(factors) > 1:
            factors = sorted(factors, key=sort_key)  # _sorted_factors: the leading number is positive now
        numerator: list[sp.Expr] = []
        denominator: list[sp.Expr] = []
        for factor in factors:
            if factor.is_Pow and factor.exp.as_coeff_Mul()[0] < 0:
                return super()._print_Mul(expr)
            if isinstance(factor, sp.Rational):
                numerator += [sp.Integer(factor.p)] if factor.p != 1 else []
                denominator += [sp.Integer(factor.q)] if factor.q != 1 else []
            else:
                numerator.append(factor)
        prec = _precedence(expr)
        text = ("-" if coeff.p < 0 else "") + "*".join(self.parenthesize(f, prec) for f in numerator or [sp.S.One])
        if not denominator:
            return text
        below = [self.parenthesize(f, prec) for f in denominator]
        return text + "/" + (below[0] if len(below) == 1 else "(" + "*".join(below) + ")")


#: The most terms a sum the JSON holds is written with at one level; a longer one is written as sums of at most
#: this many in parentheses (and so on, a level per factor of SUM_GROUP). Python parses `a + b + c` as
#: ((a + b) + c), nested one level per term, and compiles it by recursion: `sympy.sympify` of a sum of more than
#: about 3000 terms stops with "RecursionError: maximum recursion depth exceeded during compilation" (a Panda's
#: M(1,1) has 6129); grouped, the nesting is the groups' size plus their number, whatever the length.
SUM_GROUP = 100


class GroupedTextPrinter(TextPrinter):
    """TextPrinter's text, with every sum of more than SUM_GROUP terms written as sums of at most SUM_GROUP in
    parentheses, in the same order: the same expression to `sympy.sympify` (which flattens the groups back
    into the one sum), readable by it however many terms the sum has."""

    def _print_Add(self, expr: sp.Add, order: str | None = None) -> str:
        terms = self._as_ordered_terms(expr, order=order)
        if len(terms) <= SUM_GROUP:
            return super()._print_Add(expr, order=order)
        prec = _precedence(expr)
        parts: list[tuple[str, str]] = []  # (sign, text) of each term, as StrMemoPrinter._print_Add joins them
        for term in terms:
            t = self._print(term)
            if t.startswith("-") and not term.is_Add:
                sign, t = "-", t[1:]
            else:
                sign = "+"
            parts.append((sign, f"({t})" if _precedence(term) < prec or term.is_Add else t))
        while len(parts) > SUM_GROUP:
            groups = [parts[k : k + SUM_GROUP] for k in range(0, len(parts), SUM_GROUP)]
            parts = [("+", f"({_joined(group)})") for group in groups]
        return _joined(parts)


def _joined(parts: Sequence[tuple[str, str]]) -> str:
    """Signed terms as one sum: `a - b + c`, a leading minus kept."""
    (sign, first), rest = parts[0], parts[1:]
    return ("-" if sign == "-" else "") + first + "".join(f" {s} {t}" for s, t in rest)


_LATEX = ChainLatexPrinter()
_MATLAB = MatlabPrinter({"order": None})
_TEXT = TextPrinter()
_TEXT_AS_STORED = GroupedTextPrinter({"order": "none"})


def text(expr: sp.Basic, order: str | None = None) -> str:
    """`sympy.sstr(expr)`, the same characters; with order="none" (the JSON's matrices) the terms of sums in
    sympy's canonical order rather than sorted for print (4x cheaper, the same under every hash seed), and a
    sum of more than SUM_GROUP terms in parenthesised groups, so that `sympy.sympify` reads it back."""
    return (_TEXT_AS_STORED if order == "none" else _TEXT).doprint(expr)


def latex(expr: sp.Basic) -> str:
    """LaTeX of an expression in the published notation."""
    return _LATEX.doprint(sp.sympify(expr))


def latex_sum(terms: Sequence[sp.Expr]) -> str:
    """LaTeX of a sum whose terms are printed in the order given (sympy would reorder them). A term that is a
    sum itself (sympy distributes -1 (YY_3 + YY_4) into one) gives its terms in the printer's order, so that
    a negative one is joined by - and not by +-."""
    flat = [t for term in terms for t in (_LATEX._as_ordered_terms(term) if isinstance(term, sp.Add) else (term,))]
    return _LATEX.sum_of(flat)


def latex_pieces(expr: sp.Basic) -> tuple[str, ...]:
    """latex(expr) as whole pieces that join to it (ChainLatexPrinter.pieces)."""
    return _LATEX.pieces(sp.sympify(expr))


def decimals_on() -> int:
    """How numbers print here (decimal_numbers: 0, 1 or 2): part of any memo of printed output."""
    return _DECIMALS.get()


def matlab(expr: sp.Basic) -> str:
    """MATLAB text of an expression; parses back to the same expression."""
    return _MATLAB.doprint(sp.sympify(expr))


def clear_memos() -> None:
    """Forget every printed string, term order and weighed number (for benchmarks that time printing from
    cold)."""
    for printer in (_LATEX, _MATLAB, _TEXT, _TEXT_AS_STORED):
        printer.forget()
    ordering = (_printing_order, sort_key, _has_angle, _precedence, _factor_power, _term_powers, _term_key, negated)
    numbers = (readable_product, _sum_numbers, _shortest_divisor, _best_cost, _divided, _decimal_text, _too_long)
    numbers += (_holds_too_big, _prints_too_big, _pushed_in)
    for cached in (*ordering, *numbers, _written_length, _decimal_places):
        cached.cache_clear()


def printing_terms(expr: sp.Expr) -> list[sp.Expr]:
    """The top-level terms of expr in printing order (expr itself when it is not a sum)."""
    return _LATEX._as_ordered_terms(expr) if isinstance(expr, sp.Add) else [expr]


def ordered_terms(expr: sp.Expr) -> list[tuple[str, sp.Expr]]:
    """The top-level terms of expr in printing order, as (sign, positive term), for line breaking."""
    return [("-", negated(term)) if is_negative_term(term) else ("+", term) for term in printing_terms(expr)]


# -- type lines ------------------------------------------------------------------------------------


def tree_note(spec: ChainSpec) -> str:
    """Which links sit on which parent, e.g. 'links 2, 3 on link 1; link 4 on link 3'."""
    children: dict[int, list[int]] = {}
    for link in spec.links[1:]:
        children.setdefault(link.parent, []).append(link.index)
    parts = []
    for parent, kids in sorted(children.items()):
        noun = "links" if len(kids) > 1 else "link"
        parts.append(f"{noun} {', '.join(map(str, kids))} on link {parent}")
    return "; ".join(parts)


def type_math(spec: ChainSpec) -> str:
    """The relation symbols of links 2..n (each to its parent), e.g. ``\\perp \\parallel``."""
    relations: Sequence[str | None] = spec.relations[1:]
    return " ".join(RELATION_LATEX[r] for r in relations if r is not None)


#: The type of a chain of one joint, which has no relation to show.
ONE_JOINT_TYPE = "none (one joint)"


def type_line(spec: ChainSpec) -> str:
    """The LaTeX type line as published, e.g. ``$\\perp \\parallel $``; trees get a note after the math."""
    if not type_math(spec):
        return ONE_JOINT_TYPE
    math = f"${type_math(spec)} $"
    return f"{math} (tree: {tree_note(spec)})" if spec.is_branched else math


def _text_converters() -> tuple[macrospec.LatexContextDb, LatexNodes2Text]:
    """pylatexenc parser and converter that know ``\\perp_z`` (rendered ``⊥z``)."""
    walker_db = latexwalker.get_default_latex_context_db()
    walker_db.add_context_category("chaindyn", prepend=True, specials=[macrospec.SpecialsSpec("_z")])
    text_db = get_default_latex_context_db()
    text_db.add_context_category("chaindyn", prepend=True, specials=[SpecialsTextSpec("_z", "z")])
    return walker_db, LatexNodes2Text(latex_context=text_db, strict_latex_spaces=False, math_mode="text")


_WALKER_DB, _TO_TEXT = _text_converters()


def latex_text(tex: str) -> str:
    """Plain Unicode rendering of a LaTeX snippet (pylatexenc), for headings and terminals."""
    nodes = latexwalker.LatexWalker(tex, latex_context=_WALKER_DB, tolerant_parsing=False).get_latex_nodes()[0]
    return _TO_TEXT.nodelist_to_text(nodes)


def type_text(spec: ChainSpec) -> str:
    """The type line in Unicode, e.g. ``⊥∥`` or ``⊥z∥``."""
    return latex_text(type_line(spec))
