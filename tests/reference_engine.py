"""The engine's compaction and grouping rules as they were before they were decided on costs (issue 14): every
candidate built as a sympy expression and counted, rule 2 rebuilding M for every trial. Frozen here as the
oracle the tests compare the fast engine with: the same expressions, the same constants."""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from fractions import Fraction

import sympy as sp

from chaindyn_cli.engine.opcount import OpCounter
from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly

SEPARATION_TERM_LIMIT = 400
FULL_FACTOR_MIN_TERMS = 4
FULL_FACTOR_MAX_TERMS = 8


def _oriented(kind: int, freq: tuple[int, ...]) -> tuple[int, tuple[int, ...], int]:
    """cos/sin(freq . theta) with its first non-zero frequency made positive: (kind, freq, sign), sign 0 for
    sin(0). The oracle's own, so that a slip in the engine's orientation cannot pass unseen."""
    leading = next((k for k in freq if k), 0)
    if leading == 0:
        return kind, freq, 0 if kind == SIN else 1
    if leading > 0:
        return kind, freq, 1
    return kind, tuple(-k for k in freq), -1 if kind == SIN else 1


class ReferenceCompactor:
    """The search as it was: every candidate built as a sympy expression and counted."""

    def __init__(self, parameters: Sequence[sp.Symbol], angles: Sequence[sp.Symbol]) -> None:
        self.parameters = tuple(parameters)
        self.angles = tuple(angles)
        self._memo: dict[frozenset, sp.Expr] = {}
        self._trig_memo: dict[tuple[int, tuple[int, ...]], sp.Expr] = {}
        self._real: dict[sp.Symbol, sp.Expr] = {}
        self._factor_memo: dict[frozenset, sp.Expr] = {}
        self._angle_holders = {a: (sp.Dummy(f"c{a}"), sp.Dummy(f"s{a}")) for a in range(len(self.angles))}
        self._ops = OpCounter()
        for a, (c, s) in self._angle_holders.items():
            self._hold(c, sp.cos(self.angles[a]))
            self._hold(s, sp.sin(self.angles[a]))

    def _hold(self, holder: sp.Symbol, function: sp.Expr) -> None:
        """holder stands for function: real() puts it back, and it costs what the function costs."""
        self._real[holder] = function
        self._ops.placeholders[holder] = sp.count_ops(function)

    # -- building blocks -----------------------------------------------------------------------
    def monomial(self, mono: tuple[int, ...], coeff: Fraction) -> sp.Expr:
        factors = [sp.Rational(coeff.numerator, coeff.denominator)]
        factors += [p**e for p, e in zip(self.parameters, mono) if e]
        return sp.Mul(*factors)

    def polynomial(self, terms: dict[tuple[int, ...], Fraction]) -> sp.Expr:
        return sp.Add(*(self.monomial(m, c) for m, c in sorted(terms.items())))

    def trig(self, kind: int, freq: tuple[int, ...]) -> sp.Expr:
        """A placeholder symbol for cos/sin(freq . theta), so that factoring never reaches inside the angle."""
        key = (kind, freq)
        if key not in self._trig_memo:
            arg = sp.Add(*(k * a for k, a in zip(freq, self.angles) if k))
            if arg == 0:
                self._trig_memo[key] = sp.Integer(1) if kind == COS else sp.Integer(0)
            else:
                holder = sp.Dummy(f"{'cs'[kind]}{''.join(map(str, freq))}")
                self._trig_memo[key] = holder
                self._hold(holder, sp.cos(arg) if kind == COS else sp.sin(arg))
        return self._trig_memo[key]

    def real(self, expr: sp.Expr) -> sp.Expr:
        """Replace placeholders by the trig functions they stand for."""
        return expr.xreplace(self._real)

    def compact_real(self, tp: TrigPoly) -> sp.Expr:
        """The compact form with real trig functions: what the derivation returns."""
        return self.real(self.compact(tp))

    # -- compaction ----------------------------------------------------------------------------
    def compact(self, tp: TrigPoly) -> sp.Expr:
        key = tp.key()
        if key not in self._memo:
            self._memo[key] = self._compact(tp)
        return self._memo[key]

    def _factored_polynomial(self, terms: dict[tuple[int, ...], Fraction]) -> sp.Expr:
        """content * rest: common monomial and rational factors pulled out; small rests factored fully."""
        content = _content(terms.items())
        rest = _divide(terms, content)
        if FULL_FACTOR_MIN_TERMS <= len(rest) <= FULL_FACTOR_MAX_TERMS:
            key = frozenset(rest.items())
            if key not in self._factor_memo:
                self._factor_memo[key] = self._factor(rest)
            inner = self._factor_memo[key]
        else:
            inner = self.polynomial(rest)
        return self.monomial(*content) * inner

    def _factor(self, terms: dict[tuple[int, ...], Fraction]) -> sp.Expr:
        """Complete factorisation over the rationals, straight from the exponent dictionary."""
        poly = sp.Poly.from_dict(
            {m: sp.Rational(c.numerator, c.denominator) for m, c in terms.items()}, *self.parameters, domain="QQ"
        )
        coeff, factors = poly.factor_list()
        return sp.Mul(coeff, *(f.as_expr() ** e for f, e in factors))

    def _linear(self, tp: TrigPoly) -> sp.Expr:
        """One term per frequency, each coefficient factored; the whole sum's common factor pulled out."""
        groups = tp.by_trig()
        content = _content((m, c) for (_, _, m), c in tp.terms.items())
        terms = [
            self._factored_polynomial(_divide(coeffs, content)) * self.trig(kind, freq)
            for (kind, freq), coeffs in groups.items()
        ]
        return self.monomial(*content) * sp.Add(*terms)

    def _compact(self, tp: TrigPoly) -> sp.Expr:
        if tp.is_zero():
            return sp.Integer(0)
        candidates = [self._linear(tp)]
        if len(tp.terms) <= SEPARATION_TERM_LIMIT:
            for angle in self._separable_angles(tp):
                candidates.append(self._separated(tp, angle))
        return candidates[0] if len(candidates) == 1 else min(candidates, key=self._cost)

    def _separable_angles(self, tp: TrigPoly) -> list[int]:
        found = []
        for angle in range(tp.nangles):
            ks = {abs(f[angle]) for (_, f, _) in tp.terms}
            if ks <= {0, 1} and 1 in ks and len({f for (_, f, _) in tp.terms}) > 1:
                found.append(angle)
        return found

    def _separated(self, tp: TrigPoly, angle: int) -> sp.Expr:
        """E = E0 + cos(theta_j) A + sin(theta_j) B with A, B, E0 free of theta_j."""
        parts: dict[str, dict] = {"0": defaultdict(Fraction), "c": defaultdict(Fraction), "s": defaultdict(Fraction)}

        def put(part: str, kind: int, freq: tuple[int, ...], mono: tuple[int, ...], c: Fraction) -> None:
            kind, freq, sign = _oriented(kind, freq)
            if sign:
                parts[part][(kind, freq, mono)] += sign * c

        for (kind, freq, mono), c in tp.terms.items():
            k = freq[angle]
            if k == 0:
                parts["0"][(kind, freq, mono)] += c
                continue
            if k == -1:  # rewrite with +theta_j: cos(-x) = cos(x), sin(-x) = -sin(x)
                freq = tuple(-x for x in freq)
                if kind == SIN:
                    c = -c
            rest = tuple(0 if a == angle else x for a, x in enumerate(freq))
            if kind == COS:  # cos(t + phi) = cos t cos phi - sin t sin phi
                put("c", COS, rest, mono, c)
                put("s", SIN, rest, mono, -c)
            else:  # sin(t + phi) = sin t cos phi + cos t sin phi
                put("c", SIN, rest, mono, c)
                put("s", COS, rest, mono, c)
        n, p = tp.nangles, tp.nparams
        e0, a, b = (TrigPoly(parts[x], n, p) for x in ("0", "c", "s"))
        cos_holder, sin_holder = self._angle_holders[angle]
        return self.compact(e0) + _times(cos_holder, self.compact(a)) + _times(sin_holder, self.compact(b))

    def _cost(self, expr: sp.Expr) -> int:
        """sympy.count_ops of the real expression, with the real cos/sin in it: the ground truth (counting
        on the placeholders once overstated sin(x - y - z), which sympy writes -sin(-x + y + z))."""
        return sp.count_ops(self.real(expr))


def _times(factor: sp.Expr, expr: sp.Expr) -> sp.Expr:
    """factor * expr, written -factor * (a + b) rather than factor * (-a - b)."""
    if isinstance(expr, sp.Add) and expr.could_extract_minus_sign():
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


def _divide(
    terms: dict[tuple[int, ...], Fraction], content: tuple[tuple[int, ...], Fraction]
) -> dict[tuple[int, ...], Fraction]:
    mono, coeff = content
    return {tuple(a - b for a, b in zip(m, mono)): c / coeff for m, c in terms.items()}


def reference_rule2(
    lower: dict[tuple[int, int], sp.Expr], parameters: tuple[sp.Symbol, ...], first_number: int
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict[tuple[int, int], sp.Expr]]:
    """Rule 2 as it was: for the most common pair, replace it everywhere and count before and after."""
    from chaindyn_cli.model import symbols

    count = OpCounter()
    constants = []
    next_number = first_number
    while True:
        pair = _most_common_pair(list(lower.values()), parameters)
        if pair is None:
            break
        product = pair[0] * pair[1]
        sym = symbols.constant(next_number)
        replace = _OneProductReplacer(pair[0], pair[1], sym)
        trial = {ij: replace(e) for ij, e in lower.items()}
        before = sum(count(e) for e in lower.values())
        after = sum(count(e) for e in trial.values()) + count(product)
        if after >= before:
            break
        lower = trial
        constants.append((sym, product))
        next_number += 1
    return constants, lower


class _OneProductReplacer:
    def __init__(self, a: sp.Symbol, b: sp.Symbol, new: sp.Symbol) -> None:
        self.a, self.b, self.new = a, b, new
        self._memo: dict[sp.Basic, sp.Basic] = {}

    def __call__(self, expr: sp.Basic) -> sp.Basic:
        found = self._memo.get(expr)
        if found is None:
            found = self._memo[expr] = self._replace(expr)
        return found

    def _replace(self, expr: sp.Basic) -> sp.Basic:
        if expr.is_Atom:
            return expr
        if expr.is_Mul:
            exponents = {self.a: 0, self.b: 0}
            rest = []
            for factor in expr.args:
                base, exp = factor.as_base_exp()
                if base in exponents and exp.is_Integer and exp > 0:
                    exponents[base] += int(exp)
                else:
                    rest.append(self(factor))
            k = min(exponents.values())
            powers = [self.new**k] + [base ** (e - k) for base, e in exponents.items()]
            return sp.Mul(*powers, *rest)
        return expr.func(*(self(arg) for arg in expr.args))


def _most_common_pair(exprs: list[sp.Expr], parameters: tuple[sp.Symbol, ...]) -> tuple[sp.Symbol, sp.Symbol] | None:
    allowed = set(parameters)
    counts: Counter[tuple[sp.Symbol, sp.Symbol]] = Counter()
    for expr in exprs:
        for node in sp.preorder_traversal(expr):
            if isinstance(node, sp.Mul):
                present = sorted((b for b in (f.as_base_exp()[0] for f in node.args) if b in allowed), key=str)
                for a_index, a in enumerate(present):
                    for b in present[a_index + 1 :]:
                        counts[(a, b)] += 1
    if not counts:
        return None
    pair, count = max(counts.items(), key=lambda kv: (kv[1], str(kv[0])))
    return pair if count >= 3 else None
