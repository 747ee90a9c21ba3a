"""Two expressions are the same in meaning when their difference vanishes at random points.

The points are evaluated with 60 significant digits: a non-zero trigonometric polynomial does not vanish at
several random points, so this tells "the physics changed" from "only the layout changed" without a symbolic
simplify. `diff` (check.compare) and `reduce --equations` (check.equations) both ask it.
"""

from __future__ import annotations

import random

import sympy as sp

from chaindyn_cli.check.published import undefined_reason

DIGITS = 60
POINTS = 3


def random_point(free: set[sp.Symbol], rng: random.Random) -> dict[sp.Symbol, sp.Float]:
    """Angles in (-pi, pi), positive parameters in (0.3, 2), as exact-enough high-precision numbers."""
    point = {}
    for sym in sorted(free, key=str):
        low, high = (-3.0, 3.0) if sym.name.startswith("theta") else (0.3, 2.0)
        point[sym] = sp.Float(rng.uniform(low, high), DIGITS)
    return point


def evaluate(expr: sp.Expr, point: dict[sp.Symbol, sp.Float]) -> sp.Float:
    return sp.N(expr.xreplace(point), DIGITS)


def same_meaning(a: sp.Expr, b: sp.Expr, rng: random.Random, tolerance: float | None = None) -> bool:
    """a and b agree at random points (to `tolerance` relative to their size; default: as exact expressions
    do, to 1e-45). A side without a finite value there (zoo, nan, oo: a division by zero) is never equal: an
    infinite difference is not more than an infinite scale, and nan compares false."""
    a, b = sp.sympify(a), sp.sympify(b)
    difference = a - b
    if difference == 0 and undefined_reason(a) is None and undefined_reason(b) is None:
        return True
    free = a.free_symbols | b.free_symbols
    for _ in range(POINTS):
        point = random_point(free, rng)
        values = [evaluate(e, point) for e in (a, b, difference)]
        if not all(v.is_finite for v in values):
            return False
        scale = 1 + abs(values[0]) + abs(values[1])
        if abs(values[2]) > (sp.Float(10) ** (-(DIGITS - 15)) if tolerance is None else tolerance) * scale:
            return False
    return True
