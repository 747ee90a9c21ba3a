"""The engine decides compaction and grouping on counted costs without building what it rejects; it must give
exactly what building and counting gave. Compared here with the frozen reference (tests/reference_engine.py:
the search as it was, every candidate built and counted) on chains over every spec option, and the fast
operation counter and product replacement with sympy's count_ops and subs."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from pin_engine import random_tree
from reference_engine import ReferenceCompactor, reference_rule2

from chaindyn_cli import ChainSpec, LinkSpec
from chaindyn_cli.engine import shape
from chaindyn_cli.engine.compact import Compactor
from chaindyn_cli.engine.derivation import ProductReplacer, ProductSites, common_products, named_constant_parts
from chaindyn_cli.engine.dynamics import RawDynamics, derive_raw
from chaindyn_cli.engine.opcount import OpCounter
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import parse_spec


def chain(relations: tuple[str, ...], cog: Fraction, inertia: int) -> ChainSpec:
    links = tuple(LinkSpec(i, i - 1, None if i == 1 else relations[i - 2], cog) for i in range(1, len(relations) + 2))
    return ChainSpec(name="c", title="c", links=links, cog=cog, inertia=inertia)


# Values as the URDF importer writes them: 12-decimal numbers (big exact fractions in every coefficient).
WITH_NUMBERS = parse_spec(
    "name: numbers\nlinks:\n"
    "  - {zero: 90, offset: d}\n"
    "  - {relation: perpz, zero: 180, cog: [0.028720000001, ycog2, 0.003495]}\n"
    "  - {relation: perp, zero: 30, axis: -1, at: [ax3, -0.054243963942, 0]}\n"
    "  - {relation: par, offset: -0.102349389178}\n"
    "cog: vector\ninertia: full\n"
    "values: {d_1: 0.333, L_2: 0.316000000017, m_1: 4.970684, m_3: 1.118276760247, xcog1: 0.002081}\n",
    "numbers",
)
CHAINS = [
    chain(("perp", "par"), Fraction(0), 0),
    chain(("perpz", "par", "perp"), Fraction(1, 2), 1),
    chain(("par", "par", "perpz"), Fraction(0), 1),
    chain(("perp", "par", "perpz", "perp"), Fraction(1, 2), 0),
    WITH_NUMBERS,
] + [random_tree(np.random.default_rng(seed), max_links=4, inertia="full", extended=True) for seed in (3, 7, 13)]
IDS = ["perp-par", "perpz-par-perp-inertia", "par-par-perpz-inertia", "4-perp-cog05", "numbers"]
IDS += ["xtree3", "xtree7", "xtree13"]


def raw_and_angles(spec: ChainSpec) -> tuple[RawDynamics, list[sp.Symbol]]:
    return derive_raw(linkage_from_spec(spec)), [symbols.theta(i) for i in range(1, spec.numlinks + 1)]


def entries(raw: RawDynamics) -> list:
    return [e for row in (*raw.M, *raw.C, *raw.B, *(tuple(g) for g in raw.G.values())) for e in row]


@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_compaction_equals_building_and_counting_every_candidate(spec: ChainSpec) -> None:
    raw, angles = raw_and_angles(spec)
    fast, reference = Compactor(raw.parameters, angles), ReferenceCompactor(raw.parameters, angles)
    fast.audit = []
    for entry in entries(raw):
        expr = fast.compact_real(entry)
        assert expr == reference.compact_real(entry)
        assert fast.cost(entry) == reference._cost(reference.compact(entry))
        assert fast.real(fast.compact(entry)) == expr
    # every candidate the search weighed costs what the expression the reference built for it counts
    assert len(fast.audit) > 50
    separated = 0
    for tp, angle, cost in fast.audit:
        built = reference._linear(tp) if angle is None else reference._separated(tp, angle)
        separated += angle is not None
        assert cost == reference._cost(built), (angle, built)
    assert separated > 10


@pytest.mark.parametrize("spec", CHAINS[:3], ids=IDS[:3])
def test_counter_equals_count_ops_on_every_built_expression(spec: ChainSpec) -> None:
    """OpCounter, on the placeholders, counts what sympy's count_ops counts on the real cos and sin."""
    raw, angles = raw_and_angles(spec)
    reference = ReferenceCompactor(raw.parameters, angles)
    for entry in entries(raw):
        reference.compact(entry)
    memo = list(reference._memo.values())  # every sub-expression the reference search built
    assert len(memo) > 50
    counter = reference._ops  # the engine's OpCounter, told what each cos/sin placeholder costs
    for expr in memo:
        assert counter(expr) == sp.count_ops(reference.real(expr)), expr


def test_shapes_count_like_count_ops() -> None:
    """Products, sums and their combinations as sympy builds them, against count_ops: within the engine's domain,
    where the two sides share no factor (so that no powers merge and no terms are alike)."""
    x, y, z, u, h, k = sp.symbols("x y z u h k")
    count = OpCounter({h: 2, k: 3})
    rng = random.Random(5)
    left, right = [x, h, x**2 * y, (x + y) ** 2], [z, k, u**3, (z + u + 1) ** 2]

    def random_expr(depth: int, atoms: list[sp.Expr]) -> sp.Expr:
        r = sp.Rational(rng.choice([-3, -1, 1, 2, 5]), rng.choice([1, 1, 2, 7]))
        if depth == 0:
            return r * rng.choice(atoms) if rng.random() < 0.7 else r
        if rng.random() < 0.5:
            return sp.Add(*(random_expr(depth - 1, atoms) for _ in range(rng.randint(2, 4))))
        return r * sp.Mul(*rng.sample(atoms, rng.randint(1, 3)))

    for _ in range(1000):
        a, b = random_expr(2, left), random_expr(2, right)
        sa, sb = shape.of(a, count), shape.of(b, count)
        pairs = ((a * b, shape.mul(sa, sb)), (a + b, shape.add(sa, sb)), (-a, shape.mul(shape.MINUS_ONE, sa)))
        for built, modelled in pairs:
            assert shape.cost(modelled) == count(built), (a, b, built)
            assert shape.cost(shape.of(built, count)) == count(built), built


def test_trig_function_costs_are_count_ops_of_the_functions() -> None:
    """sympy writes sin(x - y - z) as -sin(-x + y + z): the search's cost of cos/sin of every frequency vector
    of up to four angles with entries -2..2 is count_ops of the function sympy builds."""
    angles = [symbols.theta(i) for i in range(1, 5)]
    compactor = Compactor([], angles)
    vectors = [(a, b, c, d) for a in range(-2, 3) for b in range(-2, 3) for c in range(-2, 3) for d in range(-2, 3)]
    checked = 0
    for freq in vectors:
        first = next((x for x in freq if x), 0)
        if first <= 0:  # canonical frequencies: the first non-zero entry positive
            continue
        arg = sum(k * a for k, a in zip(freq, angles))
        for kind, function in ((0, sp.cos), (1, sp.sin)):
            assert shape.cost(compactor._trig_function_shape(kind, freq)) == sp.count_ops(function(arg)), (kind, freq)
            checked += 1
    assert checked == 624


@pytest.mark.parametrize("spec", [WITH_NUMBERS, *CHAINS[5:]], ids=["numbers", "xtree3", "xtree7", "xtree13"])
def test_grouped_products_equal_replacing_and_counting(spec: ChainSpec) -> None:
    raw, angles = raw_and_angles(spec)
    constants, lower = named_constant_parts(raw, Compactor(raw.parameters, angles))
    fast_constants, fast_lower = common_products(dict(lower), raw.parameters, constants)
    slow_constants, slow_lower = reference_rule2(dict(lower), raw.parameters, len(constants) + 1)
    assert fast_constants == constants + slow_constants
    assert fast_lower == slow_lower


def test_product_sites_saving_is_the_change_of_count_ops() -> None:
    spec = chain(("perp", "par", "perpz"), Fraction(0), 1)
    raw, angles = raw_and_angles(spec)
    _, lower = named_constant_parts(raw, Compactor(raw.parameters, angles))
    sites = ProductSites(list(lower.values()), raw.parameters)
    before = sum(sp.count_ops(e) for e in lower.values())
    checked = 0
    for pair, number in list(sites.pairs.items()):
        if number < 3:
            continue
        replace = ProductReplacer([(*pair, sp.Symbol("k"))])
        after = sum(sp.count_ops(replace(e)) for e in lower.values())
        assert sites.saving(*pair) == before - after, pair
        checked += 1
    assert checked > 5


def test_product_replacer_equals_subs() -> None:
    x, y, z, a = (sp.Symbol(n, positive=True) for n in ("x", "y", "z", "a"))
    replace = ProductReplacer([(x, y, a)])
    cases = [x * y * z, x**2 * y, x**2 * y**3 * z, 3 * x * y, x * z, x * y * (x + y), x**3 * y**2 / 2, -x * y]
    cases += [2 * x * y + x * y * z, sp.cos(x * y) * x * y, x * y * (x * y * z + 1) + z]
    for expr in cases:
        assert replace(expr) == expr.subs(x * y, a), expr
    b = sp.Symbol("b", positive=True)
    both = ProductReplacer([(x, y, a), (x, z, b)])
    for expr in cases:
        assert both(expr) == expr.subs(x * y, a).subs(x * z, b), expr


def test_product_replacer_on_a_mass_matrix() -> None:
    from chaindyn_cli.engine.derivation import derive

    d = derive(chain(("perp", "par", "perpz"), Fraction(0), 1))
    m = [symbols.mass(3), symbols.cog_length(3)]
    replace = ProductReplacer([(m[0], m[1], sp.Symbol("k"))])
    for entry in d.expanded("M"):
        assert replace(entry) == entry.subs(m[0] * m[1], sp.Symbol("k"))
