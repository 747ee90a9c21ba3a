"""The engine's fast operation counter and product replacement give exactly what sympy's count_ops and subs
give, on every expression compaction builds (so outputs do not depend on the speed-ups)."""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
import sympy as sp

from chaindyn_cli import ChainSpec, LinkSpec
from chaindyn_cli.engine.compact import Compactor
from chaindyn_cli.engine.derivation import ProductReplacer
from chaindyn_cli.engine.dynamics import derive_raw
from chaindyn_cli.engine.opcount import OpCounter
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec


def chain(relations: tuple[str, ...], cog: Fraction, inertia: int) -> ChainSpec:
    links = tuple(LinkSpec(i, i - 1, None if i == 1 else relations[i - 2], cog) for i in range(1, len(relations) + 2))
    return ChainSpec(name="c", title="c", links=links, cog=cog, inertia=inertia)


CHAINS = [
    chain(("perp", "par"), Fraction(0), 0),
    chain(("perpz", "par", "perp"), Fraction(1, 2), 1),
    chain(("par", "par", "perpz"), Fraction(0), 1),
]


@pytest.mark.parametrize("spec", CHAINS, ids=["perp-par", "perpz-par-perp-inertia", "par-par-perpz-inertia"])
def test_counter_equals_count_ops_on_every_compacted_expression(spec: ChainSpec) -> None:
    raw = derive_raw(linkage_from_spec(spec))
    compactor = Compactor(raw.parameters, [symbols.theta(i) for i in range(1, spec.numlinks + 1)])
    for row in (*raw.M, *raw.C, *raw.B, *(tuple(g) for g in raw.G.values())):
        for entry in row:
            compactor.compact(entry)
    memo = list(compactor._memo.values())  # every sub-expression the search built
    assert len(memo) > 50
    for expr in memo:
        assert compactor._cost(expr) == sp.count_ops(compactor.real(expr)), expr


def test_counter_on_random_expressions() -> None:
    x, y, z, c = sp.symbols("x y z c")
    counter = OpCounter({c: 1})
    rng = random.Random(3)
    atoms = [x, y, z, c, sp.Rational(1, 2), sp.Rational(-3, 4), sp.Integer(-2), sp.Integer(5)]

    def random_expr(depth: int) -> sp.Expr:
        if depth == 0:
            return rng.choice(atoms)
        kind = rng.choice(["add", "mul", "pow", "neg"])
        if kind == "add":
            return sp.Add(*(random_expr(depth - 1) for _ in range(rng.randint(2, 4))))
        if kind == "mul":
            return sp.Mul(*(random_expr(depth - 1) for _ in range(rng.randint(2, 3))))
        return random_expr(depth - 1) ** 2 if kind == "pow" else -random_expr(depth - 1)

    for _ in range(2000):
        expr = random_expr(4)
        assert counter(expr) == sp.count_ops(expr.xreplace({c: sp.cos(x)})), expr


def test_product_replacer_equals_subs() -> None:
    x, y, z, a = (sp.Symbol(n, positive=True) for n in ("x", "y", "z", "a"))
    replace = ProductReplacer(x, y, a)
    cases = [x * y * z, x**2 * y, x**2 * y**3 * z, 3 * x * y, x * z, x * y * (x + y), x**3 * y**2 / 2, -x * y]
    cases += [2 * x * y + x * y * z, sp.cos(x * y) * x * y, x * y * (x * y * z + 1) + z]
    for expr in cases:
        assert replace(expr) == expr.subs(x * y, a), expr


def test_product_replacer_on_a_mass_matrix() -> None:
    from chaindyn_cli.engine.derivation import derive

    d = derive(chain(("perp", "par", "perpz"), Fraction(0), 1))
    m = [symbols.mass(3), symbols.cog_length(3)]
    replace = ProductReplacer(m[0], m[1], sp.Symbol("k"))
    for entry in d.expanded("M"):
        assert replace(entry) == entry.subs(m[0] * m[1], sp.Symbol("k"))
