"""From canonical TrigPolys to compact sympy expressions a person can read.

No generic `simplify`: the canonical form already has every angle combined (cos(2 theta_2 + theta_3))
and no sin^2 + cos^2. What remains is choosing a short way to write it. For each expression we compare,
by sympy.count_ops, the linear form (one term per frequency, coefficients factored, common factors pulled
out) with separated forms  E0 + cos(theta_j) A + sin(theta_j) B  for each angle theta_j that enters only
at frequency +-1 (where A, B and E0 are compacted recursively). That is what gives  -s_1 (...)  for
gravity vectors of spatial chains while keeping  c_123  for planar ones.

The search is decided on costs alone: a candidate's count_ops follows from its parts' shapes (engine/shape.py
mirrors how sympy's Add and Mul would combine them), so no sympy expression is built for a candidate that
loses. Only the chosen form of each entry is built, once, with the real cos/sin. The tests check that every
candidate's cost is the count_ops of the expression the old search built for it, and that the built forms
are those expressions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

from chaindyn_cli.engine import shape
from chaindyn_cli.engine.opcount import OpCounter
from chaindyn_cli.engine.shape import Shape
from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly

# Past this many terms the search over separations is skipped: the linear form is kept.
SEPARATION_TERM_LIMIT = 400
# Coefficient polynomials of this many terms are factored completely, others only have their content
# (common monomial and rational factor) pulled out. Below four terms, a polynomial without content has
# no factors here (parameters enter with positive monomials; a product of two binomials has four terms).
FULL_FACTOR_MIN_TERMS = 4
FULL_FACTOR_MAX_TERMS = 8

Poly = dict[tuple[int, ...], Fraction]
IntPoly = dict[tuple[int, ...], int]


@dataclass(frozen=True)
class Form:
    """The chosen way to write one TrigPoly: its count_ops, its shape, and how it is written (angle None: the
    linear form; else separated on that angle, with flip_a / flip_b when cos/sin multiply -(-A))."""

    cost: int
    shape: Shape
    angle: int | None = None
    flip_a: bool = False
    flip_b: bool = False


class Compactor:
    """Compacts TrigPolys of one chain; memoises on the canonical form."""

    def __init__(self, parameters: Sequence[sp.Symbol], angles: Sequence[sp.Symbol]) -> None:
        self.parameters = tuple(parameters)
        self.angles = tuple(angles)
        self._forms: dict[frozenset, Form] = {}
        self._built: dict[bool, dict[frozenset, sp.Expr]] = {False: {}, True: {}}
        self._trig_memo: dict[tuple[int, tuple[int, ...], bool], sp.Expr] = {}
        self._trig_shape: dict[tuple[int, tuple[int, ...]], Shape] = {}
        self._real: dict[sp.Symbol, sp.Expr] = {}
        self._factor_memo: dict[frozenset, sp.Expr] = {}
        self._factor_shape: dict[frozenset, Shape] = {}
        self._angle_holders = {a: (sp.Dummy(f"c{a}"), sp.Dummy(f"s{a}")) for a in range(len(self.angles))}
        self._ops = OpCounter()
        for a, (c, s) in self._angle_holders.items():
            self._hold(c, sp.cos(self.angles[a]))
            self._hold(s, sp.sin(self.angles[a]))
        self.audit: list[tuple[TrigPoly, int | None, int]] | None = None  # tests: (tp, angle, cost) per candidate

    def _hold(self, holder: sp.Symbol, function: sp.Expr) -> None:
        """holder stands for function: real() puts it back, and it costs what the function costs."""
        self._real[holder] = function
        self._ops.placeholders[holder] = sp.count_ops(function)

    # -- building blocks -----------------------------------------------------------------------
    def monomial(self, mono: tuple[int, ...], coeff: Fraction) -> sp.Expr:
        factors = [sp.Rational(coeff.numerator, coeff.denominator)]
        factors += [p**e for p, e in zip(self.parameters, mono) if e]
        return sp.Mul(*factors)

    def polynomial(self, terms: Poly) -> sp.Expr:
        return sp.Add(*(self.monomial(m, c) for m, c in sorted(terms.items())))

    def trig(self, kind: int, freq: tuple[int, ...], real: bool = False) -> sp.Expr:
        """cos/sin(freq . theta): the function itself (real), or a placeholder symbol standing for it, so that
        sympy's canonical ordering and sign choices are those of the placeholder forms the search compares."""
        key = (kind, freq, real)
        if key not in self._trig_memo:
            arg = sp.Add(*(k * a for k, a in zip(freq, self.angles) if k))
            if arg == 0:
                self._trig_memo[key] = sp.Integer(1) if kind == COS else sp.Integer(0)
            elif real:
                self._trig_memo[key] = sp.cos(arg) if kind == COS else sp.sin(arg)
            else:
                holder = sp.Dummy(f"{'cs'[kind]}{''.join(map(str, freq))}")
                self._trig_memo[key] = holder
                self._hold(holder, sp.cos(arg) if kind == COS else sp.sin(arg))
        return self._trig_memo[key]

    def real(self, expr: sp.Expr) -> sp.Expr:
        """Replace placeholders by the trig functions they stand for."""
        return expr.xreplace(self._real)

    def compact(self, tp: TrigPoly) -> sp.Expr:
        """The compact form over placeholders (see trig)."""
        return self._build(tp, False)

    def compact_real(self, tp: TrigPoly) -> sp.Expr:
        """The compact form with real trig functions: what the derivation returns (= real(compact(tp)))."""
        return self._build(tp, True)

    def cost(self, tp: TrigPoly) -> int:
        """sympy.count_ops of compact_real(tp), from the search alone."""
        return self._form(tp).cost

    # -- the search, on costs --------------------------------------------------------------------
    def _form(self, tp: TrigPoly) -> Form:
        key = tp.key()
        form = self._forms.get(key)
        if form is None:
            form = self._forms[key] = self._search(tp)
        return form

    def _search(self, tp: TrigPoly) -> Form:
        """The cheapest candidate; on equal costs the first (linear, then the angles in order)."""
        if tp.is_zero():
            return Form(0, shape.ZERO)
        linear = self._linear_shape(tp)
        candidates = [Form(shape.cost(linear), linear)]
        self._note(tp, None, candidates[0].cost)
        if len(tp.terms) <= SEPARATION_TERM_LIMIT:
            for angle in self._separable_angles(tp):
                candidates.append(self._separated_form(tp, angle))
                self._note(tp, angle, candidates[-1].cost)
        return min(candidates, key=lambda form: form.cost)  # the first of equal costs

    def _note(self, tp: TrigPoly, angle: int | None, cost: int) -> None:
        if self.audit is not None:
            self.audit.append((tp, angle, cost))

    def _separated_form(self, tp: TrigPoly, angle: int) -> Form:
        e0, a, b = self._split(tp, angle)
        cos_cost, sin_cost = (self._ops.placeholders[h] for h in self._angle_holders[angle])
        term_a, flip_a = self._times_shape(cos_cost, a)
        term_b, flip_b = self._times_shape(sin_cost, b)
        total = shape.add(shape.add(self._form(e0).shape, term_a), term_b)
        return Form(shape.cost(total), total, angle, flip_a, flip_b)

    def _times_shape(self, factor_cost: int, tp: TrigPoly) -> tuple[Shape, bool]:
        """The shape of _times(factor, compact(tp)), and whether it writes -(factor * (-expr))."""
        part = self._form(tp).shape
        factor = shape.atom(factor_cost)
        if isinstance(part, shape.Sum):
            flip = shape.minus_sign_by_count(part)
            if flip is None:  # as many negative terms as positive: sympy decides by sort keys
                flip = bool(self._build(tp, False).could_extract_minus_sign())
            if flip:
                return shape.mul(shape.MINUS_ONE, shape.mul(factor, shape.mul(shape.MINUS_ONE, part))), True
        return shape.mul(factor, part), False

    def _linear_shape(self, tp: TrigPoly) -> Shape:
        content = _content((m, c) for (_, _, m), c in tp.terms.items())
        terms = []
        for (kind, freq), coeffs in tp.by_trig().items():
            coefficient = self._factored_polynomial_shape(*_group_content(coeffs, content))
            if any(freq):
                terms.append(shape.mul(coefficient, self._trig_function_shape(kind, freq)))
            else:
                terms.append(coefficient)
        return shape.mul(self._monomial_shape(*content), shape.add(*terms))

    def _factored_polynomial_shape(self, mono: tuple[int, ...], coeff: Fraction, rest: IntPoly) -> Shape:
        if FULL_FACTOR_MIN_TERMS <= len(rest) <= FULL_FACTOR_MAX_TERMS:
            key = frozenset(rest.items())
            inner = self._factor_shape.get(key)
            if inner is None:
                inner = self._factor_shape[key] = shape.of(self._factored(key, rest), self._ops)
        else:
            inner = shape.add(*(self._monomial_shape(m, Fraction(c)) for m, c in rest.items()))
        return shape.mul(self._monomial_shape(mono, coeff), inner)

    def _monomial_shape(self, mono: tuple[int, ...], coeff: Fraction) -> Shape:
        return shape.monomial(coeff, sum(1 for e in mono if e), sum(1 for e in mono if e > 1))

    def _trig_function_shape(self, kind: int, freq: tuple[int, ...]) -> Shape:
        """cos/sin(freq . theta) as sympy builds it: sin(x - y - z) is -1 * sin(-x + y + z), whose minus merges
        with a coefficient and is free in a sum (an atom one operation dearer overstated such terms, and the
        search kept forms up to an operation dearer than the expressions' own counts). Its cost is count_ops
        of the function (the tests compare)."""
        key = (kind, freq)
        found = self._trig_shape.get(key)
        if found is None:
            arg = sp.Add(*(k * a for k, a in zip(freq, self.angles) if k))
            function = shape.atom(1 + sp.count_ops(arg))
            found = shape.held_minus(function) if kind == SIN and arg.could_extract_minus_sign() else function
            self._trig_shape[key] = found
        return found

    def _separable_angles(self, tp: TrigPoly) -> list[int]:
        found = []
        for angle in range(tp.nangles):
            ks = {abs(f[angle]) for (_, f, _) in tp.terms}
            if ks <= {0, 1} and 1 in ks and len({f for (_, f, _) in tp.terms}) > 1:
                found.append(angle)
        return found

    def _split(self, tp: TrigPoly, angle: int) -> tuple[TrigPoly, TrigPoly, TrigPoly]:
        """E = E0 + cos(theta_j) A + sin(theta_j) B with A, B, E0 free of theta_j."""
        e0: dict = {}
        a: dict = {}
        b: dict = {}
        for (kind, freq, mono), c in tp.terms.items():
            k = freq[angle]
            if k == 0:
                e0[(kind, freq, mono)] = c
                continue
            if k == -1:  # rewrite with +theta_j: cos(-x) = cos(x), sin(-x) = -sin(x)
                freq = tuple(-x for x in freq)
                if kind == SIN:
                    c = -c
            rest = (*freq[:angle], 0, *freq[angle + 1 :])
            flipped = False
            for x in rest:  # normalise phi: first non-zero frequency positive
                if x:
                    if x < 0:
                        rest = tuple(-y for y in rest)
                        flipped = True
                    break
            else:
                rest = None  # phi = 0: sin(phi) = 0, cos(phi) = 1
            if kind == COS:  # cos(t + phi) = cos t cos phi - sin t sin phi
                _put(a, (COS, rest or (0,) * len(freq), mono), c)
                if rest is not None:
                    _put(b, (SIN, rest, mono), c if flipped else -c)
            else:  # sin(t + phi) = sin t cos phi + cos t sin phi
                if rest is not None:
                    _put(a, (SIN, rest, mono), -c if flipped else c)
                _put(b, (COS, rest or (0,) * len(freq), mono), c)
        n, p = tp.nangles, tp.nparams
        return TrigPoly(e0, n, p), TrigPoly(a, n, p), TrigPoly(b, n, p)

    # -- building the chosen forms ---------------------------------------------------------------
    def _build(self, tp: TrigPoly, real: bool) -> sp.Expr:
        memo = self._built[real]
        key = tp.key()
        found = memo.get(key)
        if found is None:
            if tp.is_zero():
                found = sp.Integer(0)
            elif len(tp.terms) > SEPARATION_TERM_LIMIT:  # a single candidate: no cost to count
                found = self._linear(tp, real)
            else:
                form = self._form(tp)
                found = self._linear(tp, real) if form.angle is None else self._separated(tp, form, real)
            memo[key] = found
        return found

    def _factored_polynomial(self, mono: tuple[int, ...], coeff: Fraction, rest: IntPoly) -> sp.Expr:
        """content * rest: common monomial and rational factors pulled out; small rests factored fully."""
        if FULL_FACTOR_MIN_TERMS <= len(rest) <= FULL_FACTOR_MAX_TERMS:
            inner = self._factored(frozenset(rest.items()), rest)
        else:
            inner = self.polynomial(rest)  # type: ignore[arg-type]
        return self.monomial(mono, coeff) * inner

    def _factored(self, key: frozenset, terms: Poly) -> sp.Expr:
        found = self._factor_memo.get(key)
        if found is None:
            found = self._factor_memo[key] = self._factor(terms)
        return found

    def _factor(self, terms: Poly) -> sp.Expr:
        """Complete factorisation over the rationals, straight from the exponent dictionary."""
        poly = sp.Poly.from_dict(
            {m: sp.Rational(c.numerator, c.denominator) for m, c in terms.items()}, *self.parameters, domain="QQ"
        )
        coeff, factors = poly.factor_list()
        return sp.Mul(coeff, *(f.as_expr() ** e for f, e in factors))

    def _linear(self, tp: TrigPoly, real: bool) -> sp.Expr:
        """One term per frequency, each coefficient factored; the whole sum's common factor pulled out."""
        content = _content((m, c) for (_, _, m), c in tp.terms.items())
        terms = [
            self._factored_polynomial(*_group_content(coeffs, content)) * self.trig(kind, freq, real)
            for (kind, freq), coeffs in tp.by_trig().items()
        ]
        return self.monomial(*content) * sp.Add(*terms)

    def _separated(self, tp: TrigPoly, form: Form, real: bool) -> sp.Expr:
        assert form.angle is not None
        e0, a, b = self._split(tp, form.angle)
        if real:
            angle = self.angles[form.angle]
            cos, sin = sp.cos(angle), sp.sin(angle)
        else:
            cos, sin = self._angle_holders[form.angle]
        term_a = _times(cos, self._build(a, real), form.flip_a)
        term_b = _times(sin, self._build(b, real), form.flip_b)
        return self._build(e0, real) + term_a + term_b

    def _cost(self, expr: sp.Expr) -> int:
        """sympy.count_ops of the real expression, counted on the placeholders (see engine/opcount.py)."""
        return self._ops(expr)


class LinearCompactor(Compactor):
    """Compaction to the linear form only (one term per frequency, coefficients factored), without the
    separation search: for expressions too large for the search to pay (a large Y_b)."""

    def _separable_angles(self, tp: TrigPoly) -> list[int]:
        return []


def _put(terms: dict, key: tuple, c: Fraction) -> None:
    old = terms.get(key)
    terms[key] = c if old is None else old + c


def _times(factor: sp.Expr, expr: sp.Expr, flip: bool) -> sp.Expr:
    """factor * expr, written -factor * (a + b) rather than factor * (-a - b) (flip, as the search decided)."""
    if flip:
        return -(factor * (-expr))
    return factor * expr


def _content(terms: Iterable[tuple[tuple[int, ...], Fraction]]) -> tuple[tuple[int, ...], Fraction]:
    """The common monomial and rational factor of (monomial, coefficient) pairs, with the sign that makes
    most coefficients positive (so that -(a + b) is preferred to -a - b)."""
    pairs = list(terms)
    common = tuple(min(exps) for exps in zip(*(m for m, _ in pairs)))
    num = math.gcd(*(abs(c.numerator) for _, c in pairs))
    den = math.lcm(*(c.denominator for _, c in pairs))
    negative = sum(1 for _, c in pairs if c < 0)
    sign = -1 if 2 * negative > len(pairs) else 1
    return common, Fraction(num, den) * sign


def _group_content(
    coeffs: Poly, content: tuple[tuple[int, ...], Fraction]
) -> tuple[tuple[int, ...], Fraction, IntPoly]:
    """One frequency's coefficient polynomial divided by the whole sum's content, as content * rest
    (_content of the quotient, rest with integer coefficients): computed on the undivided coefficients, since
    the quotient's content is the coefficients' own content over the sum's, and rest does not depend on it."""
    common, coeff = content
    low = tuple(min(exps) for exps in zip(*coeffs))
    values = coeffs.values()
    num = math.gcd(*(abs(c.numerator) for c in values))
    den = math.lcm(*(c.denominator for c in values))
    negative = sum(1 for c in values if c.numerator < 0)
    if coeff < 0:
        negative = len(coeffs) - negative
    sign = -1 if 2 * negative > len(coeffs) else 1
    rest_sign = sign if coeff > 0 else -sign
    rest = {
        tuple(a - b for a, b in zip(m, low)): rest_sign * c.numerator * (den // c.denominator) // num
        for m, c in coeffs.items()
    }
    group = Fraction(sign * num * coeff.denominator, den * abs(coeff.numerator))
    return tuple(a - b for a, b in zip(low, common)), group, rest
