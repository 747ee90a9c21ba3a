"""An expression DAG for generated code: hash-consed (common subexpressions shared by construction), with
constant folding, and sin/cos of each joint angle computed once.

Every node is built through a `Graph` method that first folds what it can (0, 1, -1, constants, double
negations, a negation into the surrounding sum) and then looks the result up, so structurally equal
expressions are one node. Node ids grow with creation, so every node's arguments have smaller ids: id
order is a valid evaluation order. Negations float outwards (``(-a) * b`` is ``-(a * b)``, ``a + (-b)`` is
``a - b``) where a sum absorbs them; a difference is kept in one orientation (``sub(a, b)`` with ``a < b``,
else ``-sub(b, a)``) so that ``a - b`` and ``b - a`` share one node.

Angles: `Graph.trig(frequencies)` gives cos and sin of an integer combination of joint angles from the
sin and cos of the single angles by the addition formulas (memoised), never by another trig call.

Counting: `Graph.count(outputs)` counts the nodes the outputs reach, each once (what the printed code
computes): multiplications (by constants too), additions (subtractions and negations included), sin/cos
calls, divisions and square roots.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

CONST, INPUT, SIN, COS, ADD, SUB, MUL, NEG, DIV, SQRT = (
    "const",
    "input",
    "sin",
    "cos",
    "add",
    "sub",
    "mul",
    "neg",
    "div",
    "sqrt",
)

#: Dependency ranks, used to order the factors of products and the terms of sums: parameter-only
#: parts first (they are shared most; k: the kinematic parameters the regressors take instead of p), then
#: angle-dependent parts, then rates, accelerations, gravity.
RANK_OF_ARRAY = {"p": 1, "k": 1, "q": 2, "g": 3, "qd": 4, "qdd": 5, "tau": 6}


@dataclass(frozen=True)
class OpCount:
    """Operations one routine performs."""

    mul: int = 0
    add: int = 0
    trig: int = 0
    div: int = 0
    sqrt: int = 0

    def cost(self) -> float:
        """One number to choose between methods: a sin/cos call weighs like ten multiplications."""
        return self.mul + self.add + 10 * self.trig + 4 * self.div + 6 * self.sqrt

    def text(self) -> str:
        parts = [f"{self.mul} mul", f"{self.add} add", f"{self.trig} sin/cos"]
        if self.div:
            parts.append(f"{self.div} div")
        if self.sqrt:
            parts.append(f"{self.sqrt} sqrt")
        return ", ".join(parts)


class Graph:
    """Nodes of one chain's routines. A node is an int id; see the module docstring."""

    def __init__(self) -> None:
        self.ops: list[str] = []
        self.args: list[tuple[int, ...]] = []
        self.values: list[object] = []  # CONST: Fraction; INPUT: (array, key); else None
        self.ranks: list[int] = []
        self.labels: dict[int, str] = {}  # readable names (s1, c1, c23, ...) for trig nodes
        self._index: dict[tuple[object, ...], int] = {}
        self._products: dict[tuple[int, ...], int] = {}
        self._trig: dict[tuple[int, ...], tuple[int, int]] = {}
        self._angles: dict[int, int] = {}  # angle index -> input node q[i]
        self.zero = self.const(0)
        self.one = self.const(1)

    # -- node creation ------------------------------------------------------------------------------
    def _node(self, op: str, args: tuple[int, ...], value: object = None) -> int:
        key = (op, args, value)
        found = self._index.get(key)
        if found is not None:
            return found
        node = len(self.ops)
        self.ops.append(op)
        self.args.append(args)
        self.values.append(value)
        if op == INPUT:
            rank = RANK_OF_ARRAY[value[0]]  # type: ignore[index]
        else:
            rank = max((self.ranks[a] for a in args), default=0)
        self.ranks.append(rank)
        self._index[key] = node
        return node

    def const(self, value: int | Fraction) -> int:
        return self._node(CONST, (), Fraction(value))

    def input(self, array: str, key: object) -> int:
        """An input: q[i], qd[i], qdd[i], tau[i], g[w] (int keys) or a parameter p (its sympy symbol)."""
        return self._node(INPUT, (), (array, key))

    def value(self, node: int) -> Fraction | None:
        """The constant a node stands for, or None."""
        return self.values[node] if self.ops[node] == CONST else None  # type: ignore[return-value]

    def is_zero(self, node: int) -> bool:
        return node == self.zero

    def neg(self, a: int) -> int:
        op = self.ops[a]
        if op == CONST:
            return self.const(-self.values[a])  # type: ignore[operator]
        if op == NEG:
            return self.args[a][0]
        return self._node(NEG, (a,))

    def _split_sign(self, a: int) -> tuple[int, int]:
        """(sign, magnitude): -x gives (-1, x); a negative constant c gives (-1, |c|)."""
        op = self.ops[a]
        if op == NEG:
            return -1, self.args[a][0]
        if op == CONST and self.values[a] < 0:  # type: ignore[operator]
            return -1, self.const(-self.values[a])  # type: ignore[operator]
        return 1, a

    def add(self, a: int, b: int) -> int:
        va, vb = self.value(a), self.value(b)
        if va is not None and vb is not None:
            return self.const(va + vb)
        if va == 0:
            return b
        if vb == 0:
            return a
        sa, ma = self._split_sign(a)
        sb, mb = self._split_sign(b)
        if sa < 0 and sb < 0:
            return self.neg(self.add(ma, mb))
        if sa < 0:
            return self.sub(b, ma)
        if sb < 0:
            return self.sub(a, mb)
        return self._node(ADD, (a, b) if a <= b else (b, a))

    def sub(self, a: int, b: int) -> int:
        va, vb = self.value(a), self.value(b)
        if va is not None and vb is not None:
            return self.const(va - vb)
        if vb == 0:
            return a
        if va == 0:
            return self.neg(b)
        if a == b:
            return self.zero
        sa, ma = self._split_sign(a)
        sb, mb = self._split_sign(b)
        if sb < 0:
            return self.add(a, mb)
        if sa < 0:
            return self.neg(self.add(ma, b))
        if a > b:
            return self.neg(self._node(SUB, (b, a)))
        return self._node(SUB, (a, b))

    def mul(self, a: int, b: int) -> int:
        va, vb = self.value(a), self.value(b)
        if va is not None and vb is not None:
            return self.const(va * vb)
        if va is None and vb is not None:
            a, b, va, vb = b, a, vb, va
        if va is not None:  # a constant times a non-constant b
            if va == 0:
                return self.zero
            if va == 1:
                return b
            if va < 0:
                return self.neg(self.mul(self.const(-va), b))
        sa, ma = self._split_sign(a)
        sb, mb = self._split_sign(b)
        if sa * sb < 0:
            return self.neg(self.mul(ma, mb))
        if sa < 0:
            a, b = ma, mb
        if va is not None and self.ops[b] == MUL and self.value(self.args[b][0]) is not None:
            return self.mul(self.const(va * self.value(self.args[b][0])), self.args[b][1])  # type: ignore[operator]
        if va is None and a > b:
            a, b = b, a
        return self._node(MUL, (a, b))

    def div(self, a: int, b: int) -> int:
        vb = self.value(b)
        if vb is not None:
            if vb == 0:
                raise ZeroDivisionError("division by a structural zero")
            return self.mul(self.const(1 / vb), a)
        sa, ma = self._split_sign(a)
        sb, mb = self._split_sign(b)
        if sa * sb < 0:
            return self.neg(self._node(DIV, (ma, mb)))
        if self.is_zero(a):
            return self.zero
        return self._node(DIV, (ma, mb))

    def sqrt(self, a: int) -> int:
        if self.value(a) in (0, 1):
            return a
        return self._node(SQRT, (a,))

    # -- sums and products --------------------------------------------------------------------------
    def _order(self, nodes: Iterable[int]) -> list[int]:
        return sorted(nodes, key=lambda n: (self.ranks[n], n))

    def sum(self, terms: Iterable[int]) -> int:
        """A sum, parameter-only terms first (so that their partial sums can be shared)."""
        total = self.zero
        for term in self._order(t for t in terms if t != self.zero):
            total = self.add(total, term)
        return total

    def product(self, factors: Sequence[int]) -> int:
        """A product of factors (a multiset): reuses an existing product of all but one of them.

        Factors are grouped by rank (parameters, then angle terms, then rates) and the groups multiplied
        in that order, so that the parameter-only part of a term is one shared node.
        """
        coefficient = Fraction(1)
        sign = 1
        rest: list[int] = []
        for f in factors:
            s, m = self._split_sign(f)
            sign *= s
            value = self.value(m)
            if value is not None:
                coefficient *= value
            else:
                rest.append(m)
        if coefficient == 0:
            return self.zero
        groups: dict[int, list[int]] = {}
        for f in rest:
            groups.setdefault(self.ranks[f], []).append(f)
        result = self.one
        for rank in sorted(groups):
            part = self._monomial(tuple(sorted(groups[rank])))
            result = self.mul(result, part)
            if rank <= RANK_OF_ARRAY["p"] and coefficient != 1:
                result = self.mul(self.const(coefficient), result)
                coefficient = Fraction(1)
        if coefficient != 1:
            result = self.mul(self.const(coefficient), result)
        return result if sign > 0 else self.neg(result)

    def _monomial(self, factors: tuple[int, ...]) -> int:
        if len(factors) == 1:
            return factors[0]
        found = self._products.get(factors)
        if found is not None:
            return found
        node = None
        for drop in range(len(factors) - 1, -1, -1):
            rest = factors[:drop] + factors[drop + 1 :]
            if rest in self._products or len(rest) == 1:
                node = self.mul(self._monomial(rest), factors[drop])
                break
        if node is None:
            node = self.mul(self._monomial(factors[:-1]), factors[-1])
        self._products[factors] = node
        return node

    # -- angles -------------------------------------------------------------------------------------
    def angle(self, i: int) -> int:
        """The input q[i] (0-based)."""
        if i not in self._angles:
            self._angles[i] = self.input("q", i)
        return self._angles[i]

    def sincos(self, i: int) -> tuple[int, int]:
        """(sin, cos) of joint angle i (0-based): the only trig calls generated code makes."""
        unit = tuple(1 if k == i else 0 for k in range(i + 1))
        return self.trig(unit)[::-1]  # type: ignore[return-value]

    def trig(self, frequencies: Sequence[int]) -> tuple[int, int]:
        """(cos, sin) of sum_k frequencies[k] * q[k], from the single angles by the addition formulas."""
        freq = tuple(frequencies)
        while freq and freq[-1] == 0:
            freq = freq[:-1]
        found = self._trig.get(freq)
        if found is not None:
            return found
        nonzero = [k for k, f in enumerate(freq) if f]
        if not nonzero:
            return self.one, self.zero
        if freq[nonzero[0]] < 0:  # cos(-x) = cos x, sin(-x) = -sin x
            c, s = self.trig(tuple(-f for f in freq))
            result = (c, self.neg(s))
        elif len(nonzero) == 1 and freq[nonzero[0]] == 1:
            q = self.angle(nonzero[0])
            result = (self._node(COS, (q,)), self._node(SIN, (q,)))
        else:
            result = self._by_addition(freq, nonzero)
        self._trig[freq] = result
        self._label(freq, result)
        return result

    def _by_addition(self, freq: tuple[int, ...], nonzero: list[int]) -> tuple[int, int]:
        """cos(a + b) = ca cb - sa sb, sin(a + b) = sa cb + ca sb, with b a single angle (or a known part)."""
        candidates = []
        for k in reversed(nonzero):
            step = 1 if freq[k] > 0 else -1
            rest = tuple(f - step if j == k else f for j, f in enumerate(freq))
            candidates.append((k, step, rest))
        known = [c for c in candidates if self._normal(c[2]) in self._trig]
        k, step, rest = (known or candidates)[0]
        ca, sa = self.trig(rest)
        cb, sb = self.trig(tuple(step if j == k else 0 for j in range(k + 1)))
        cos = self.sub(self.mul(ca, cb), self.mul(sa, sb))
        sin = self.add(self.mul(sa, cb), self.mul(ca, sb))
        return cos, sin

    @staticmethod
    def _normal(freq: tuple[int, ...]) -> tuple[int, ...]:
        while freq and freq[-1] == 0:
            freq = freq[:-1]
        return freq

    def _label(self, freq: tuple[int, ...], nodes: tuple[int, int]) -> None:
        wide = len(freq) > 9
        parts = []
        for k, f in enumerate(freq):
            index = f"{k + 1}"
            if f:
                word = ("m" if f < 0 else "") + (index if abs(f) == 1 else f"{abs(f)}x{index}")
                parts.append(word)
        tag = ("_" if wide else "").join(parts)
        for prefix, node in zip(("c", "s"), nodes):
            if self.ops[node] != NEG and self.value(node) is None and node not in self.labels:
                self.labels[node] = f"{prefix}{'_' if wide else ''}{tag}"

    # -- inspection ---------------------------------------------------------------------------------
    def reach(self, outputs: Iterable[int]) -> list[int]:
        """Every node the outputs depend on, in evaluation (id) order."""
        seen: set[int] = set()
        stack = list(outputs)
        while stack:
            node = stack.pop()
            if node in seen:
                continue
            seen.add(node)
            stack.extend(self.args[node])
        return sorted(seen)

    def count(self, outputs: Iterable[int]) -> OpCount:
        counts = {"mul": 0, "add": 0, "trig": 0, "div": 0, "sqrt": 0}
        kind = {MUL: "mul", ADD: "add", SUB: "add", NEG: "add", SIN: "trig", COS: "trig", DIV: "div", SQRT: "sqrt"}
        for node in self.reach(outputs):
            name = kind.get(self.ops[node])
            if name:
                counts[name] += 1
        return OpCount(**counts)

    def inputs(self, outputs: Iterable[int], array: str) -> list[object]:
        """The keys of one input array that the outputs use."""
        return [
            self.values[n][1]  # type: ignore[index]
            for n in self.reach(outputs)
            if self.ops[n] == INPUT and self.values[n][0] == array  # type: ignore[index]
        ]


class SympyConverter:
    """sympy expressions -> nodes: polynomials in the parameters, and the compact closed-form entries
    (sums and products of parameters, grouped constants, cos/sin of integer angle combinations)."""

    def __init__(self, graph: Graph, symbols: dict[sp.Symbol, int], angles: Sequence[sp.Symbol]) -> None:
        self.graph = graph
        self.symbols = dict(symbols)
        self.angles = {a: k for k, a in enumerate(angles)}
        self._memo: dict[sp.Basic, int] = {}

    def bind(self, symbol: sp.Symbol, node: int) -> None:
        self.symbols[symbol] = node

    def __call__(self, expr: sp.Basic) -> int:
        expr = sp.sympify(expr)
        found = self._memo.get(expr)
        if found is None:
            found = self._convert(expr)
            self._memo[expr] = found
        return found

    def _convert(self, expr: sp.Basic) -> int:
        g = self.graph
        if expr.is_Rational:
            return g.const(Fraction(int(expr.p), int(expr.q)))  # type: ignore[attr-defined]
        if expr.is_Symbol:
            if expr not in self.symbols:
                raise KeyError(f"no node for symbol {expr}")
            return self.symbols[expr]
        if expr.is_Add:
            return g.sum(self(arg) for arg in expr.args)
        if expr.is_Mul or expr.is_Pow:
            factors: list[int] = []
            divisors: list[int] = []  # a base parameter's definition may be rational in the lengths
            for factor in sp.Mul.make_args(expr):
                base, exponent = factor.as_base_exp()
                if factor.is_Rational:
                    factors.append(self(factor))
                elif exponent.is_Integer and int(exponent) > 0:
                    factors.extend([self(base)] * int(exponent))
                elif exponent.is_Integer and int(exponent) < 0:
                    divisors.extend([self(base)] * -int(exponent))
                else:
                    raise ValueError(f"cannot generate code for {factor}")
            product = g.product(factors)
            return g.div(product, g.product(divisors)) if divisors else product
        if isinstance(expr, (sp.cos, sp.sin)):
            cos, sin = g.trig(self._frequencies(expr.args[0]))
            return cos if isinstance(expr, sp.cos) else sin
        raise ValueError(f"cannot generate code for {expr}")

    def _frequencies(self, arg: sp.Expr) -> tuple[int, ...]:
        coefficients = sp.Poly(arg, *self.angles).as_dict() if self.angles else {}
        freq = [0] * len(self.angles)
        for monomial, c in coefficients.items():
            if sum(monomial) != 1 or not c.is_Integer:
                raise ValueError(f"cannot generate code for the angle {arg}")
            freq[monomial.index(1)] = int(c)
        return tuple(freq)
