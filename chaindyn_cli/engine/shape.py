"""What sympy's Add and Mul would build, as far as count_ops and further combination need it: shapes.

Compaction compares candidate forms by sympy.count_ops. Building each candidate as a sympy expression was
nearly all of its time (Add/Mul flattening, canonical ordering, assumptions), although only one candidate per
entry survives. A shape is enough to know the count of an expression and of every expression combined from
it, because the candidates are built in a narrow way (sums of products of a rational, parameter powers,
factored polynomials and cos/sin) in which sympy's automatic rules are few:

- Mul: coefficients multiply, the other factors are kept side by side (no two share a base here), and a
  rational times a sum is distributed over its terms (sympy's 2-argument rule, and its rule for exactly a
  number and an Add), so that 2 (x + y) is 2 x + 2 y;
- Add: nested sums are flattened, numbers collected (no two other terms are alike here).

count_ops of a product c * f_1 ... f_n (n >= 1 non-number factors) is [c < 0] + [c has a denominator] +
(n - 1 + [|numerator of c| != 1]) + sum count_ops(f_i); of a sum of terms t: sum count_ops(t) - (negative
terms) + (terms - 1) + [all terms negative]; of a rational p/q: [p < 0] + [q != 1] (engine/opcount.py has the
same rules node by node). The tests compare every candidate's shape cost with count_ops of the expression.

A shape is a Fraction (a rational), a Prod (c * n factors costing fc) or a Sum (its terms: Fractions, Prods).
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import NamedTuple, Union

import sympy as sp


class Prod(NamedTuple):
    """coeff * f_1 ... f_nf, none of them a number, their count_ops summing to fc (nf = 1, coeff 1: an atom).

    held: the sign of the product as written with placeholders differs from coeff's: it holds an odd number
    of sines that sympy writes with a minus (sin(x - y - z) = -sin(-x + y + z)), whose minus is in coeff.
    Compaction builds on placeholders and decides how to write a term by its signs there."""

    coeff: Fraction
    nf: int
    fc: int
    held: bool = False


class Sum:
    """An Add of at least two terms, each a Fraction (at most one) or a Prod."""

    __slots__ = ("cost", "held_negative", "negative", "terms")

    def __init__(self, terms: list[Fraction | Prod]) -> None:
        self.terms = terms
        negative = held_negative = 0
        total = 0
        for t in terms:
            if isinstance(t, Fraction):
                negative += t < 0
                held_negative += t < 0
                total += (t.numerator < 0) + (t.denominator != 1)
            else:
                negative += t.coeff < 0
                held_negative += (t.coeff < 0) != t.held
                total += _prod_cost(t)
        self.negative = negative
        self.held_negative = held_negative  # negative terms as written with placeholders
        self.cost = total - negative + len(terms) - 1 + (negative == len(terms))


Shape = Union[Fraction, Prod, Sum]  # noqa: UP007 (a runtime alias)
ZERO, ONE, MINUS_ONE = Fraction(0), Fraction(1), Fraction(-1)


def _prod_cost(p: Prod) -> int:
    c = p.coeff
    return (c.numerator < 0) + (c.denominator != 1) + max(0, p.nf - 1 + (abs(c.numerator) != 1)) + p.fc


def cost(x: Shape) -> int:
    """sympy.count_ops of the expression of this shape."""
    if isinstance(x, Fraction):
        return (x.numerator < 0) + (x.denominator != 1)
    if isinstance(x, Sum):
        return x.cost
    return _prod_cost(x)


def atom(fc: int) -> Prod:
    """A symbol, power or function (not a number, product or sum) of count_ops fc."""
    return Prod(ONE, 1, fc)


def monomial(coeff: Fraction, factors: int, powers: int) -> Shape:
    """coeff * a product of `factors` parameter powers, `powers` of them with exponents above 1."""
    return Fraction(coeff) if not factors else Prod(Fraction(coeff), factors, powers)


def _scaled(x: Fraction | Prod, r: Fraction) -> Fraction | Prod:
    return x * r if isinstance(x, Fraction) else Prod(x.coeff * r, x.nf, x.fc, x.held)


def mul(x: Shape, y: Shape) -> Shape:
    """The shape of x * y (sympy's Mul of two arguments)."""
    x_number, y_number = isinstance(x, Fraction), isinstance(y, Fraction)
    if x_number and y_number:
        return x * y  # type: ignore[operator]
    if x_number or y_number:
        r, other = (x, y) if x_number else (y, x)
        assert isinstance(r, Fraction)
        if r == 0:
            return ZERO
        if r == 1:
            return other
        if isinstance(other, Sum):  # distributed: 2 (x + y) = 2 x + 2 y
            return Sum([_scaled(t, r) for t in other.terms])
        assert isinstance(other, Prod)
        return Prod(other.coeff * r, other.nf, other.fc, other.held)
    cx, nx, fx, hx = (ONE, 1, x.cost, False) if isinstance(x, Sum) else x  # type: ignore[misc]
    cy, ny, fy, hy = (ONE, 1, y.cost, False) if isinstance(y, Sum) else y  # type: ignore[misc]
    return Prod(cx * cy, nx + ny, fx + fy, hx != hy)


def add(*xs: Shape) -> Shape:
    """The shape of x_1 + x_2 + ... (sympy's Add: flattened, numbers collected)."""
    terms: list[Fraction | Prod] = []
    number = ZERO
    for x in xs:
        if isinstance(x, Fraction):
            number += x
        elif isinstance(x, Sum):
            for t in x.terms:
                if isinstance(t, Fraction):
                    number += t
                else:
                    terms.append(t)
        else:
            terms.append(x)
    if number:
        terms.append(number)
    if not terms:
        return ZERO
    if len(terms) == 1:
        return terms[0]
    return Sum(terms)


def minus_sign_by_count(x: Sum) -> bool | None:
    """Add.could_extract_minus_sign() of the sum as written with placeholders, where the count of negative
    terms decides it; None on a tie (sympy then compares sort keys of the expression)."""
    positive = len(x.terms) - x.held_negative
    if positive == x.held_negative:
        return None
    return x.held_negative > positive


def held_minus(x: Prod) -> Prod:
    """A sine that sympy writes with a minus: the minus in the coefficient, the placeholder's sign kept."""
    return Prod(-x.coeff, x.nf, x.fc, not x.held)


def of(expr: sp.Expr, count: Callable[[sp.Expr], int]) -> Shape:
    """The shape of a built expression (count: count_ops of a factor)."""
    if expr.is_Rational:
        return Fraction(int(expr.p), int(expr.q))
    if expr.is_Add:
        return add(*(of(term, count) for term in expr.args))
    if expr.is_Mul:
        coeff, rest = expr.as_coeff_Mul()
        factors = sp.Mul.make_args(rest)
        if len(factors) == 1 and factors[0].is_Add:
            raise ValueError(f"a number times a sum that sympy did not distribute: {expr}")
        return Prod(Fraction(int(coeff.p), int(coeff.q)), len(factors), sum(count(f) for f in factors))
    return atom(count(expr))
