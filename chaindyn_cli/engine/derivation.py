"""spec -> Derivation: exact dynamics (dynamics.py), compacted (compact.py), with grouped constants a_k.

Grouped constants follow one rule for every chain:
1. Angle-independent parts of M: each multi-term constant part of an M entry is written with named
   constants; a constant part that contains a rational multiple of an already named one (its terms, with
   the same coefficients) reuses it, so  M_11 = a_1 + a_3 + ...  when M_22 = a_3 + ....
2. Common factors: a product of two parameters that is a factor in at least three terms of M becomes a
   constant (the published a_4 = Lcog3 m_3), while that lowers M's operation count.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from types import MappingProxyType

import sympy as sp

from chaindyn_cli.engine.compact import Compactor
from chaindyn_cli.engine.dynamics import RawDynamics, derive_raw
from chaindyn_cli.engine.trigpoly import TrigPoly
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec

#: The matrices of the equation of motion, in the documents' order.
MATRIX_NAMES: tuple[str, ...] = ("M", "G_x", "G_y", "G_z", "C", "B")
Poly = dict[tuple[int, ...], Fraction]


@dataclass(frozen=True)
class Derivation:
    """The equations of motion of one chain, compact and exact."""

    spec: ChainSpec
    constants: tuple[tuple[sp.Symbol, sp.Expr], ...]
    matrices: Mapping[str, sp.ImmutableMatrix]
    parameters: tuple[sp.Symbol, ...]

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        """Picklable (for the cache and worker processes) although `matrices` is a read-only proxy."""
        return _rebuild, (self.spec, self.constants, dict(self.matrices), self.parameters)

    @property
    def angles(self) -> tuple[sp.Symbol, ...]:
        return tuple(symbols.theta(i) for i in range(1, self.spec.numlinks + 1))

    def expanded(self, name: str) -> sp.ImmutableMatrix:
        """The matrix with every grouped constant substituted: only angles and parameters remain."""
        return self.matrices[name].xreplace(dict(self.constants))

    @property
    def zeroed(self) -> tuple[sp.Symbol, ...]:
        """The chain's parameters without effect on the motion, which `parameters` leaves out (Ixx1 of a first
        joint about z with full inertia, a COG component along its joint's axis), in the linkage's order: the
        standard parameters' definitions may still name them (XX_1 = Ixx1), so the JSON lists them and the
        generated code calls them ZEROED and reads them as 0."""
        return tuple(p for p in linkage_from_spec(self.spec).parameters if p not in self.parameters)

    @property
    def published(self) -> tuple[str, ...]:
        """The matrices of the equation of motion the documents display and the JSON's "published" lists, in
        their order: M, the selected G vectors, C and B, but B only with two links or more (with one there
        are no products of two rates: B has no columns, and a document's section only says so)."""
        products = ("B",) if self.matrices["B"].cols else ()
        return ("M", *(f"G_{w}" for w in self.spec.gravity_axes), "C", *products)

    def operation_count(self, names: tuple[str, ...] | None = None) -> int:
        """sympy.count_ops over the given matrices' entries, plus each grouped constant once."""
        names = names or self.published
        total = sum(sp.count_ops(e) for name in names for e in self.matrices[name])
        return total + sum(sp.count_ops(d) for _, d in self.constants)


def _rebuild(
    spec: ChainSpec,
    constants: tuple[tuple[sp.Symbol, sp.Expr], ...],
    matrices: dict[str, sp.ImmutableMatrix],
    parameters: tuple[sp.Symbol, ...],
) -> Derivation:
    return Derivation(spec, constants, MappingProxyType(matrices), parameters)


def derive(spec: ChainSpec, progress: Callable[[str], None] | None = None) -> Derivation:
    """The equations of motion of a chain: M, G_x, G_y, G_z, C and B, exact and compact, with grouped constants.

    progress, when given, is called with the name of each stage as it begins ("M": the exact matrices,
    "compaction": M with its constants and the G vectors, "C and B"), so that a caller can show how a long
    derivation advances; it has no effect on the result.
    """
    report = progress or (lambda stage: None)
    report("M")
    raw = derive_raw(linkage_from_spec(spec))
    report("compaction")
    compactor = Compactor(raw.parameters, [symbols.theta(i) for i in range(1, spec.numlinks + 1)])
    constants, mass_matrix = _mass_matrix_with_constants(raw, compactor)
    matrices: dict[str, sp.ImmutableMatrix] = {"M": mass_matrix}
    for axis in ("x", "y", "z"):
        matrices[f"G_{axis}"] = sp.ImmutableMatrix([[compactor.compact_real(e)] for e in raw.G[axis]])
    report("C and B")
    matrices["C"] = _compact_matrix(raw.C, compactor)
    matrices["B"] = _compact_matrix(raw.B, compactor)
    used = set().union(*(m.free_symbols for m in matrices.values()), *(d.free_symbols for _, d in constants))
    parameters = tuple(p for p in raw.parameters if p in used)
    return Derivation(spec, constants, MappingProxyType(matrices), parameters)


def _compact_matrix(rows: tuple[tuple[TrigPoly, ...], ...], compactor: Compactor) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix([[compactor.compact_real(e) for e in row] for row in rows])


def _contains_multiple(poly: Poly, named: Poly) -> Fraction | None:
    """r such that r * named is a sub-sum of poly (same monomials, same coefficients), else None."""
    first = next(iter(named))
    if first not in poly:
        return None
    ratio = poly[first] / named[first]
    if all(poly.get(m) == ratio * c for m, c in named.items()):
        return ratio
    return None


def _split_named(poly: Poly, named: list[Poly]) -> tuple[list[tuple[int, Fraction]], Poly]:
    """Greedily, longest first: the named constants (index, factor) contained in poly, and what is left."""
    rest: Poly = dict(poly)
    used: list[tuple[int, Fraction]] = []
    for k in sorted(range(len(named)), key=lambda k: len(named[k]), reverse=True):
        if len(named[k]) > len(rest):
            continue
        ratio = _contains_multiple(rest, named[k])
        if ratio is not None:
            used.append((k, ratio))
            rest = {m: c for m, c in rest.items() if m not in named[k]}
    return used, rest


def _mass_matrix_with_constants(
    raw: RawDynamics, compactor: Compactor
) -> tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], sp.ImmutableMatrix]:
    constants, lower = named_constant_parts(raw, compactor)
    constants, lower = common_products(lower, raw.parameters, constants)
    n = len(raw.M)
    full = [[lower[(i, j)] if i >= j else lower[(j, i)] for j in range(n)] for i in range(n)]
    return tuple(constants), sp.ImmutableMatrix(full)


Constants = list[tuple[sp.Symbol, sp.Expr]]
Lower = dict[tuple[int, int], sp.Expr]


def named_constant_parts(raw: RawDynamics, compactor: Compactor) -> tuple[Constants, Lower]:
    """Rule 1: the lower triangle of M (column-major) with its multi-term constant parts named."""
    n = len(raw.M)
    entries = [(i, j) for j in range(n) for i in range(j, n)]  # lower triangle, column-major
    constant_parts = {ij: raw.M[ij[0]][ij[1]].constant_part() for ij in entries}

    # Rule 1: name the multi-term constant parts, smallest first so that larger ones can reuse them.
    named: list[Poly] = []
    for ij in sorted(entries, key=lambda ij: (len(constant_parts[ij]), ij[0] != ij[1], ij)):
        _, rest = _split_named(constant_parts[ij], named)
        if len(rest) >= 2 and rest not in named:
            named.append(rest)

    # Number constants by first appearance in column-major order of M.
    decompositions = {ij: _split_named(constant_parts[ij], named)[0] for ij in entries}
    order: list[int] = []
    for ij in entries:
        for k, _ in sorted(decompositions[ij], key=lambda kr: -len(named[kr[0]])):
            if k not in order:
                order.append(k)
    number = {k: pos + 1 for pos, k in enumerate(order)}
    constants: list[tuple[sp.Symbol, sp.Expr]] = [
        (symbols.constant(number[k]), compactor.polynomial(named[k])) for k in order
    ]

    lower: dict[tuple[int, int], sp.Expr] = {}
    for ij in entries:
        tp = raw.M[ij[0]][ij[1]]
        named_part = sp.Integer(0)
        for k, ratio in decompositions[ij]:
            named_part += sp.Rational(ratio.numerator, ratio.denominator) * symbols.constant(number[k])
            tp = tp - TrigPoly(
                {(0, (0,) * tp.nangles, m): ratio * c for m, c in named[k].items()}, tp.nangles, tp.nparams
            )
        lower[ij] = named_part + compactor.compact_real(tp)
    return constants, lower


def common_products(lower: Lower, parameters: tuple[sp.Symbol, ...], constants: Constants) -> tuple[Constants, Lower]:
    """Rule 2: common two-parameter factors become constants, decided on operation counts (see ProductSites)
    and replaced once."""
    constants = list(constants)
    sites = ProductSites(list(lower.values()), parameters)
    replacements: list[tuple[sp.Symbol, sp.Symbol, sp.Symbol]] = []
    while (pair := sites.most_common_pair()) is not None:
        if sites.saving(*pair) <= 1:  # no better than the constant's own multiplication
            break
        sym = symbols.constant(len(constants) + 1)
        sites.replace(*pair)
        replacements.append((*pair, sym))
        constants.append((sym, pair[0] * pair[1]))
    if replacements:
        replace = ProductReplacer(replacements)
        lower = {ij: replace(e) for ij, e in lower.items()}
    return constants, lower


class ProductSites:
    """Every product in the entries of M (each occurrence of a Mul node) as the exponents of its parameter
    factors: enough to count, without building anything, what replacing a*b by a new symbol saves.

    In a product with a^i b^j (i, j >= 1) the replacement writes new^k a^(i-k) b^(j-k), k = min(i, j): one
    factor fewer unless i != j, and one operation less or more for each power (exponent above 1) that goes or
    comes; nothing else changes (the new symbol makes no two terms alike). Summed over the products this is
    exactly the change of sympy.count_ops (the tests compare it with building and counting)."""

    def __init__(self, exprs: list[sp.Expr], parameters: tuple[sp.Symbol, ...]) -> None:
        allowed = set(parameters)
        self.sites: list[dict[sp.Symbol, int]] = []
        for expr in exprs:
            for node in sp.preorder_traversal(expr):
                if isinstance(node, sp.Mul):
                    exponents: dict[sp.Symbol, int] = {}
                    for factor in node.args:
                        base, exp = factor.as_base_exp()
                        if base in allowed:
                            if not (exp.is_Integer and exp > 0):
                                raise ValueError(f"a parameter power that is not a positive integer: {factor}")
                            exponents[base] = int(exp)
                    if len(exponents) >= 2:
                        self.sites.append(exponents)
        self.names = {p: str(p) for p in parameters}
        self.containing: dict[sp.Symbol, set[int]] = {p: set() for p in parameters}
        self.pairs: Counter[tuple[sp.Symbol, sp.Symbol]] = Counter()
        for index, exponents in enumerate(self.sites):
            for p in exponents:
                self.containing[p].add(index)
            self.pairs.update(self._pairs(exponents))

    def _pairs(self, exponents: dict[sp.Symbol, int]) -> list[tuple[sp.Symbol, sp.Symbol]]:
        present = sorted(exponents, key=self.names.__getitem__)
        return [(a, b) for i, a in enumerate(present) for b in present[i + 1 :]]

    def most_common_pair(self) -> tuple[sp.Symbol, sp.Symbol] | None:
        """The pair of parameters that most often stand together as factors of a product (at least 3 times);
        among equally common pairs the last by name, as str((a, b)) sorts them."""
        counted = [(count, str(pair), pair) for pair, count in self.pairs.items() if count > 0]
        if not counted:
            return None
        count, _, pair = max(counted, key=lambda entry: entry[:2])
        return pair if count >= 3 else None

    def _both(self, a: sp.Symbol, b: sp.Symbol) -> set[int]:
        return self.containing[a] & self.containing[b]

    def saving(self, a: sp.Symbol, b: sp.Symbol) -> int:
        """How many operations replacing a*b saves in the products (the constant's own a*b not counted)."""
        total = 0
        for index in self._both(a, b):
            i, j = self.sites[index][a], self.sites[index][b]
            k = min(i, j)
            total += (i == j) + (i > 1) + (j > 1) - (k > 1) - (i - k > 1) - (j - k > 1)
        return total

    def replace(self, a: sp.Symbol, b: sp.Symbol) -> None:
        for index in self._both(a, b):
            exponents = self.sites[index]
            self.pairs.subtract(self._pairs(exponents))
            k = min(exponents[a], exponents[b])
            for p in (a, b):
                exponents[p] -= k
                if not exponents[p]:
                    del exponents[p]
                    self.containing[p].discard(index)
            self.pairs.update(self._pairs(exponents))


class ProductReplacer:
    """Each (a, b, new) in turn, expr.subs(a * b, new) for commutative symbols, without sympy's general subs
    machinery (its powsimp made this rule the slowest step for big chains): in every product, a^i b^j becomes
    new^k a^(i-k) b^(j-k) with k = min(i, j), exactly as subs does (the tests compare the two); what holds
    no such product is returned as it is."""

    def __init__(self, replacements: list[tuple[sp.Symbol, sp.Symbol, sp.Symbol]]) -> None:
        self.replacements = replacements
        self.bases = {x for a, b, _ in replacements for x in (a, b)}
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
            exponents: dict[sp.Basic, int] = {}
            rest = []
            changed = False
            for factor in expr.args:
                base, exp = factor.as_base_exp()
                if base in self.bases and exp.is_Integer and exp > 0:
                    exponents[base] = exponents.get(base, 0) + int(exp)
                else:
                    new_factor = self(factor)
                    changed = changed or new_factor is not factor
                    rest.append(new_factor)
            for a, b, new in self.replacements:
                k = min(exponents.get(a, 0), exponents.get(b, 0))
                if k:
                    exponents[a] -= k
                    exponents[b] -= k
                    exponents[new] = exponents.get(new, 0) + k
                    changed = True
            if not changed:
                return expr
            return sp.Mul(*(base**e for base, e in exponents.items() if e), *rest)
        args = tuple(self(arg) for arg in expr.args)
        if all(new is old for new, old in zip(args, expr.args)):
            return expr
        return expr.func(*args)
