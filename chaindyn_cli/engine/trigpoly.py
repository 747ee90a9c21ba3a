"""Exact trigonometric polynomials: the engine's canonical form.

A TrigPoly is a finite sum of  coefficient * monomial(parameters) * cos(k . theta)  or  ... * sin(k . theta)
with rational coefficients and integer frequency vectors k. Products are turned into sums
(cos a cos b = (cos(a-b) + cos(a+b))/2, ...) as they happen, so the form is canonical: two TrigPolys
are equal as functions exactly when their dictionaries are equal. This is what makes the derivation fast
(no generic simplify) and what leaves no sin^2 + cos^2 behind.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping
from fractions import Fraction

COS, SIN = 0, 1

# (kind, frequency vector, parameter exponent vector) -> rational coefficient
Key = tuple[int, tuple[int, ...], tuple[int, ...]]


def _normalise(kind: int, freq: tuple[int, ...]) -> tuple[int, tuple[int, ...], int]:
    """Make the first non-zero frequency positive; return (kind, freq, sign), sign 0 for sin(0)."""
    for k in freq:
        if k > 0:
            return kind, freq, 1
        if k < 0:
            neg = tuple(-x for x in freq)
            return kind, neg, (1 if kind == COS else -1)
    return kind, freq, (1 if kind == COS else 0)


class TrigPoly:
    """Immutable-by-convention sum of trig terms over parameter monomials."""

    __slots__ = ("_key", "nangles", "nparams", "terms")

    def __init__(self, terms: Mapping[Key, Fraction], nangles: int, nparams: int) -> None:
        self.terms = {k: v for k, v in terms.items() if v != 0}
        self.nangles = nangles
        self.nparams = nparams
        self._key: frozenset | None = None

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def zero(cls, nangles: int, nparams: int) -> TrigPoly:
        return cls({}, nangles, nparams)

    @classmethod
    def constant(cls, value: Fraction | int, nangles: int, nparams: int) -> TrigPoly:
        key = (COS, (0,) * nangles, (0,) * nparams)
        return cls({key: Fraction(value)}, nangles, nparams)

    @classmethod
    def parameter(cls, index: int, nangles: int, nparams: int, scale: Fraction = Fraction(1)) -> TrigPoly:
        mono = tuple(1 if p == index else 0 for p in range(nparams))
        return cls({(COS, (0,) * nangles, mono): Fraction(scale)}, nangles, nparams)

    @classmethod
    def trig(cls, kind: int, angle: int, nangles: int, nparams: int) -> TrigPoly:
        freq = tuple(1 if a == angle else 0 for a in range(nangles))
        return cls({(kind, freq, (0,) * nparams): Fraction(1)}, nangles, nparams)

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, other: TrigPoly) -> TrigPoly:
        out = dict(self.terms)
        for k, v in other.terms.items():
            out[k] = out.get(k, 0) + v
        return TrigPoly(out, self.nangles, self.nparams)

    def __neg__(self) -> TrigPoly:
        return TrigPoly({k: -v for k, v in self.terms.items()}, self.nangles, self.nparams)

    def __sub__(self, other: TrigPoly) -> TrigPoly:
        return self + (-other)

    def scale(self, factor: Fraction | int) -> TrigPoly:
        return TrigPoly({k: v * factor for k, v in self.terms.items()}, self.nangles, self.nparams)

    def __mul__(self, other: TrigPoly) -> TrigPoly:
        """The product, its products of cos/sin turned into sums. Computed on integers: every coefficient over
        its factor's common denominator, frequency and exponent vectors packed into one integer each (see
        _Packing), so that the inner loop adds and multiplies Python ints and normalises by a sign test."""
        if not self.terms or not other.terms:
            return TrigPoly({}, self.nangles, self.nparams)
        packing = _Packing.of(self, other)
        if packing is None:
            return self._mul_tuples(other)
        left, d1 = packing.integers(self)
        right, d2 = packing.integers(other)
        out: dict[tuple[int, int, int], int] = {}
        get = out.get
        for k1, f1, m1, a1 in left:
            for k2, f2, m2, a2 in right:
                m = m1 + m2
                c = a1 * a2
                if not f1 or not f2:  # a constant factor: no product-to-sum (weight 1 = 2 halves)
                    if (not f1 and k1 == SIN) or (not f2 and k2 == SIN):
                        continue
                    key = (k1, f1, m) if f1 else (k2, f2, m)
                    out[key] = get(key, 0) + 2 * c
                    continue
                fs, fd = f1 + f2, f1 - f2
                if k1 == k2:  # cos cos = (cos(a-b) + cos(a+b))/2, sin sin = (cos(a-b) - cos(a+b))/2
                    key = (COS, -fd if fd < 0 else fd, m)
                    out[key] = get(key, 0) + c
                    key = (COS, -fs if fs < 0 else fs, m)
                    out[key] = get(key, 0) + (c if k1 == COS else -c)
                    continue
                # sin a cos b = (sin(a+b) + sin(a-b))/2, cos a sin b = (sin(a+b) - sin(a-b))/2; sin(-x) = -sin x
                if fs:
                    key = (SIN, -fs, m) if fs < 0 else (SIN, fs, m)
                    out[key] = get(key, 0) + (-c if fs < 0 else c)
                if fd:
                    w = c if k1 == SIN else -c
                    key = (SIN, -fd, m) if fd < 0 else (SIN, fd, m)
                    out[key] = get(key, 0) + (-w if fd < 0 else w)
        return packing.poly(out, 2 * d1 * d2, self.nangles, self.nparams)

    def _mul_tuples(self, other: TrigPoly) -> TrigPoly:
        """The product on the tuples themselves (for frequencies or exponents too large to pack)."""
        out: dict[Key, Fraction] = defaultdict(Fraction)
        half = Fraction(1, 2)
        for (k1, f1, m1), c1 in self.terms.items():
            for (k2, f2, m2), c2 in other.terms.items():
                mono = tuple(a + b for a, b in zip(m1, m2))
                c = c1 * c2
                if not any(f1) or not any(f2):  # a constant factor: no product-to-sum needed
                    kind = k1 if any(f1) else k2
                    freq = f1 if any(f1) else f2
                    if (not any(f1) and k1 == SIN) or (not any(f2) and k2 == SIN):
                        continue
                    out[(kind, freq, mono)] += c
                    continue
                fsum = tuple(a + b for a, b in zip(f1, f2))
                fdif = tuple(a - b for a, b in zip(f1, f2))
                if k1 == COS and k2 == COS:
                    parts = ((COS, fdif, half), (COS, fsum, half))
                elif k1 == SIN and k2 == SIN:
                    parts = ((COS, fdif, half), (COS, fsum, -half))
                elif k1 == SIN:  # sin a cos b
                    parts = ((SIN, fsum, half), (SIN, fdif, half))
                else:  # cos a sin b
                    parts = ((SIN, fsum, half), (SIN, fdif, -half))
                for kind, freq, w in parts:
                    kind, freq, sign = _normalise(kind, freq)
                    if sign:
                        out[(kind, freq, mono)] += sign * w * c
        return TrigPoly(out, self.nangles, self.nparams)

    def diff(self, angle: int) -> TrigPoly:
        """Partial derivative with respect to theta_{angle+1} (0-based angle index)."""
        out: dict[Key, Fraction] = defaultdict(Fraction)
        for (kind, freq, mono), c in self.terms.items():
            k = freq[angle]
            if k == 0:
                continue
            if kind == COS:
                out[(SIN, freq, mono)] -= k * c
            else:
                out[(COS, freq, mono)] += k * c
        return TrigPoly(out, self.nangles, self.nparams)

    # -- inspection ---------------------------------------------------------------------------
    def is_zero(self) -> bool:
        return not self.terms

    def __eq__(self, other: object) -> bool:
        return isinstance(other, TrigPoly) and self.terms == other.terms

    def __hash__(self) -> int:
        return hash(self.key())

    def key(self) -> frozenset:
        """A hashable canonical form (computed once: a TrigPoly is not changed after it is made). Coefficients
        as (numerator, denominator): hashing a Fraction costs a modular inverse."""
        if self._key is None:
            self._key = frozenset((k, c.numerator, c.denominator) for k, c in self.terms.items())
        return self._key

    def constant_part(self) -> dict[tuple[int, ...], Fraction]:
        """The angle-independent part as {monomial: coefficient}."""
        zero = (0,) * self.nangles
        return {m: c for (kind, f, m), c in self.terms.items() if kind == COS and f == zero}

    def by_trig(self) -> dict[tuple[int, tuple[int, ...]], dict[tuple[int, ...], Fraction]]:
        """Group as {(kind, freq): {monomial: coefficient}}."""
        groups: dict[tuple[int, tuple[int, ...]], dict[tuple[int, ...], Fraction]] = defaultdict(dict)
        for (kind, freq, mono), c in self.terms.items():
            groups[(kind, freq)][mono] = c
        return groups


class _Packing:
    """Frequency and exponent vectors packed into single integers, sum f_i B^(n-1-i): sums and differences of
    vectors are sums and differences of the integers, and the sign of the integer is the sign of the first
    non-zero entry (what _normalise looks at), as long as every entry of every result stays below B/2."""

    BITS = 24

    def __init__(self, nangles: int, nparams: int) -> None:
        self.nangles, self.nparams = nangles, nparams
        self.base = 1 << self.BITS

    @classmethod
    def of(cls, a: TrigPoly, b: TrigPoly) -> _Packing | None:
        """A packing for the product of a and b, or None when their entries could reach B/2."""
        limit = 1 << (cls.BITS - 2)
        for tp in (a, b):
            for _, f, m in tp.terms:
                if any(abs(x) >= limit for x in f) or any(x >= limit for x in m):
                    return None
        return cls(a.nangles, a.nparams)

    def pack(self, vector: tuple[int, ...]) -> int:
        value = 0
        for x in vector:
            value = value * self.base + x
        return value

    def unpack(self, value: int, size: int) -> tuple[int, ...]:
        out = [0] * size
        base, half = self.base, self.base >> 1
        for i in range(size - 1, -1, -1):
            digit = value % base
            if digit >= half:
                digit -= base
            out[i] = digit
            value = (value - digit) // base
        return tuple(out)

    def integers(self, tp: TrigPoly) -> tuple[list[tuple[int, int, int, int]], int]:
        """(kind, packed freq, packed exponents, coefficient times d) per term, and the common denominator d."""
        d = math.lcm(*(c.denominator for c in tp.terms.values()))
        return [
            (kind, self.pack(f), self.pack(m), c.numerator * (d // c.denominator))
            for (kind, f, m), c in tp.terms.items()
        ], d

    def poly(self, out: dict[tuple[int, int, int], int], denominator: int, nangles: int, nparams: int) -> TrigPoly:
        freqs: dict[int, tuple[int, ...]] = {}
        monos: dict[int, tuple[int, ...]] = {}
        terms: dict[Key, Fraction] = {}
        for (kind, f, m), numerator in out.items():
            if numerator:
                freq = freqs.get(f)
                if freq is None:
                    freq = freqs[f] = self.unpack(f, nangles)
                mono = monos.get(m)
                if mono is None:
                    mono = monos[m] = self.unpack(m, nparams)
                terms[(kind, freq, mono)] = Fraction(numerator, denominator)
        return TrigPoly(terms, nangles, nparams)
