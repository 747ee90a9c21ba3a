"""sympy.count_ops, memoised per sub-expression, with placeholder symbols that stand for trig functions.

Compaction compares candidate forms by their operation count. The candidates share most of their parts (the
compacted sub-expressions are memoised), yet sympy's count_ops walks every candidate from the top, and the
placeholders must first be replaced by the real cos/sin. This counter gives the same number - it follows
count_ops' rules node by node (tests compare the two on every expression the engine builds) - but counts each
distinct node once and charges a placeholder what its real function would cost.
"""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp
from sympy.core.function import _coeff_isneg
from sympy.simplify.radsimp import fraction


class OpCounter:
    """count_ops(real(expr)) for expressions over placeholders with known costs."""

    def __init__(self, placeholder_costs: Mapping[sp.Symbol, int] | None = None) -> None:
        self.placeholders: dict[sp.Symbol, int] = dict(placeholder_costs or {})
        self._memo: dict[sp.Basic, int] = {}

    def __call__(self, expr: sp.Basic) -> int:
        found = self._memo.get(expr)
        if found is None:
            found = self._memo[expr] = self._count(expr)
        return found

    def _count(self, a: sp.Basic) -> int:
        if a.is_Rational:
            if a is sp.S.One:
                return 0
            return int(a.p < 0) + int(a.q != 1)
        if a.is_Symbol:
            return self.placeholders.get(a, 0)  # type: ignore[arg-type]
        ops = 0
        if a.is_Mul:
            if _coeff_isneg(a):
                ops += 1
                a = a.as_two_terms()[1] if a.args[0] is sp.S.NegativeOne else -a
            n, d = fraction(a)
            if n.is_Integer:
                return ops + 1 + int(n < 0) + self(d)
            if d is not sp.S.One:
                return ops + 1 + (0 if d.is_Integer else self(d)) + self(n)
            if a.is_Mul:
                return ops + len(a.args) - 1 + sum(self(arg) for arg in a.args)
            return ops + self(a)  # -(-x) style rewrites can leave a non-Mul
        if a.is_Add:
            terms = a.args
            negatives = 0
            for term in terms:
                if _coeff_isneg(term):
                    negatives += 1
                    ops += self(-term)
                else:
                    ops += self(term)
            return ops + len(terms) - 1 + int(negatives == len(terms))
        if a.is_Pow and a.exp is sp.S.NegativeOne:
            return 1 + self(a.base)
        if a.is_Pow or a.is_Function:
            return 1 + sum(self(arg) for arg in a.args)
        return sum(self(arg) for arg in a.args)
