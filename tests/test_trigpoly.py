"""Exact trigonometric polynomials: products on packed integers equal the products on tuples, and both are the
product of the functions (checked at random points)."""

from __future__ import annotations

import math
import random
from fractions import Fraction

import pytest

from chaindyn_cli.engine.trigpoly import COS, SIN, TrigPoly, _normalise


def random_poly(rng: random.Random, nangles: int, nparams: int, size: int, big: bool) -> TrigPoly:
    terms: dict = {}
    for _ in range(size):
        kind = rng.choice((COS, SIN))
        freq = tuple(rng.randint(-3, 3) for _ in range(nangles))
        kind, freq, sign = _normalise(kind, freq)
        if not sign:
            continue
        mono = tuple(rng.randint(0, 2) for _ in range(nparams))
        denominator = 10**12 if big else rng.choice((1, 2, 4))
        terms[(kind, freq, mono)] = Fraction(rng.randint(-(10**12), 10**12) if big else rng.randint(-9, 9), denominator)
    return TrigPoly(terms, nangles, nparams)


def value(tp: TrigPoly, angles: list[float], params: list[float]) -> float:
    total = 0.0
    for (kind, freq, mono), c in tp.terms.items():
        arg = sum(k * a for k, a in zip(freq, angles))
        trig = math.cos(arg) if kind == COS else math.sin(arg)
        total += float(c) * trig * math.prod(p**e for p, e in zip(params, mono))
    return total


@pytest.mark.parametrize("big", [False, True], ids=["small", "12-decimal"])
def test_products_on_packed_integers(big: bool) -> None:
    rng = random.Random(7)
    for _ in range(200):
        nangles, nparams = rng.randint(1, 6), rng.randint(0, 4)
        a = random_poly(rng, nangles, nparams, rng.randint(0, 12), big)
        b = random_poly(rng, nangles, nparams, rng.randint(0, 12), big)
        product = a * b
        assert product == a._mul_tuples(b)
        angles = [rng.uniform(-3, 3) for _ in range(nangles)]
        params = [rng.uniform(0.5, 2) for _ in range(nparams)]
        expected = value(a, angles, params) * value(b, angles, params)
        assert abs(value(product, angles, params) - expected) <= 1e-9 * max(1.0, abs(expected))


def test_frequencies_too_large_to_pack_take_the_tuple_product() -> None:
    a = TrigPoly({(COS, (1 << 23, 1), ()): Fraction(1)}, 2, 0)
    b = TrigPoly({(SIN, (1, -(1 << 22)), ()): Fraction(3, 2)}, 2, 0)
    assert a * b == a._mul_tuples(b)
    assert (a * b).terms == {
        (SIN, ((1 << 23) + 1, 1 - (1 << 22)), ()): Fraction(3, 4),
        (SIN, ((1 << 23) - 1, 1 + (1 << 22)), ()): Fraction(-3, 4),
    }


def test_key_is_the_canonical_form() -> None:
    a = TrigPoly({(COS, (1, 0), (1,)): Fraction(1, 3), (SIN, (0, 1), (0,)): Fraction(-2)}, 2, 1)
    b = TrigPoly({(SIN, (0, 1), (0,)): Fraction(-4, 2), (COS, (1, 0), (1,)): Fraction(2, 6)}, 2, 1)
    c = TrigPoly({(SIN, (0, 1), (0,)): Fraction(-2)}, 2, 1)
    assert a.key() == b.key() and hash(a) == hash(b) and a == b
    assert a.key() != c.key()
