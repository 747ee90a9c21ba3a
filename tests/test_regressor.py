"""The regressor and the base parameters: exact proofs in the engine's arithmetic, and Pinocchio's
computeJointTorqueRegressor and RNEA as the independent engine, for every chain and random trees."""

from __future__ import annotations

import pickle
import zlib
from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from conftest import rational_chain
from pin_engine import PinChain, assert_close, build_model, random_parameters, random_trees

from chaindyn_cli import ChainSpec, Derivation, LinkSpec, load_spec
from chaindyn_cli.engine.regressor import (
    PREFERENCE,
    Regressor,
    base_for_gravity,
    base_residuals,
    constant_relations,
    dependencies,
    floor_gravity,
    floor_relation,
    gravity_columns,
    mass_matrix_in_base,
    regressor,
    regressor_residuals,
)
from chaindyn_cli.identify import numeric_regressor
from chaindyn_cli.model import symbols
from chaindyn_cli.publish.json_doc import regressor_document

REPO_ROOT = Path(__file__).resolve().parents[1]
FAMILY = sorted(REPO_ROOT.glob("specs/**/*.yaml"))
TREES = random_trees(seed=20250321, count=20, max_links=5) + random_trees(seed=11, count=10, max_links=5)
SAMPLES = 60
#: Pinocchio's dynamic parameters per body: [m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz].
PINOCCHIO_OFFSET = {"m": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8, "ZZ": 9}


def with_values(spec: ChainSpec) -> ChainSpec:
    """The spec with numbers fixed for a length and a mass (what a spec's `values:` does)."""
    n = spec.numlinks
    fixed = (("L_1", Fraction(3, 4)), (f"m_{n}", Fraction(2)))
    return replace(spec, name=spec.name + "_values", values=fixed)


def general_chain(parents: tuple[int, ...], name: str) -> ChainSpec:
    """Links with every standard parameter non-zero: COGs anywhere, full inertia, an offset along a joint
    axis, a reversed axis and a zero-angle offset."""
    links = [LinkSpec(1, 0, None, Fraction(0))]
    relations = ("perp", "perpz", "par", "perp")
    for i, parent in enumerate(parents[1:], start=2):
        links.append(
            LinkSpec(
                i,
                parent,
                relations[(i - 2) % len(relations)],
                Fraction(0),
                cog_vector=(f"xcog{i}", f"ycog{i}", f"zcog{i}") if i % 2 == 0 else None,
                offset=f"d_{i}" if i == 2 else None,
                zero=90 if i == 3 else 0,
                axis=-1 if i == 2 else 1,
            )
        )
    return ChainSpec(name=name, title=name, links=tuple(links), inertia="full")


GENERAL = [general_chain((0, 1, 2, 3), "general4"), general_chain((0, 1, 1, 2, 2), "general_tree5")]
#: main's random trees with every spec option (offsets, at, zero angles, reversed axes, COGs anywhere,
#: full inertia, values:)
EXTENDED = random_trees(seed=20261214, count=12, max_links=5, inertia="full", extended=True) + random_trees(
    seed=1214, count=4, max_links=4, inertia=1, extended=True
)

RATIONAL = rational_chain()

CHAINS: list[ChainSpec] = [
    *(load_spec(path) for path in FAMILY),
    *TREES,
    *(with_values(load_spec(path)) for path in FAMILY[:3]),
    with_values(TREES[0]),
    *GENERAL,
    *EXTENDED,
    RATIONAL,
]
IDS = [spec.name for spec in CHAINS]


def samples(spec: ChainSpec, rng: np.random.Generator, count: int = SAMPLES) -> tuple[np.ndarray, ...]:
    """Random q, qd, qdd and gravity (any direction: every gravity column of Y is excited)."""
    n = spec.numlinks
    return (
        rng.uniform(-np.pi, np.pi, (count, n)),
        rng.uniform(-2.0, 2.0, (count, n)),
        rng.uniform(-3.0, 3.0, (count, n)),
        rng.normal(0.0, 5.0, (count, 3)),
    )


def numeric_values(spec: ChainSpec, rng: np.random.Generator) -> dict[sp.Symbol, float]:
    """Random parameters, with the spec's fixed values where it has them (Pinocchio needs every one)."""
    values = random_parameters(spec, rng)
    values.update({symbols.by_name(name): float(v) for name, v in spec.values})
    return values


def pinocchio_regressor(
    spec: ChainSpec, values: dict, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray
) -> tuple[np.ndarray, np.ndarray, PinChain]:
    """Stacked computeJointTorqueRegressor (samples x n x 10n, rows in link order) and RNEA torques."""
    chain = build_model(spec, values)
    model, data = chain.model, chain.data
    rows, torques = [], []
    for k in range(q.shape[0]):
        model.gravity.linear = -g[k]  # g is the upward acceleration of the base
        position = np.empty(chain.nq)
        rate, accel = np.empty(chain.nq), np.empty(chain.nq)
        position[chain.order], rate[chain.order], accel[chain.order] = q[k], qd[k], qdd[k]
        regressor_rows = pin.computeJointTorqueRegressor(model, data, position, rate, accel).reshape(chain.nq, -1)
        rows.append(regressor_rows[chain.order])
        torques.append(np.array(pin.rnea(model, data, position, rate, accel))[chain.order])
    return np.array(rows), np.array(torques), chain


def pinocchio_column(reg: Regressor, p: int, chain: PinChain) -> int:
    """The column of Pinocchio's regressor that holds standard parameter p of our pi."""
    name, _, link = reg.parameters[p].name.partition("_")
    return 10 * int(chain.order[int(link) - 1]) + PINOCCHIO_OFFSET[name]


def numeric_rank(matrix: np.ndarray) -> int:
    """Rank by SVD, and the gap that makes it unambiguous: kept singular values above 1e-8 of the largest,
    dropped ones below 1e-11."""
    if matrix.size == 0:
        return 0
    s = np.linalg.svd(matrix, compute_uv=False)
    if s[0] == 0:
        return 0
    ratio = s / s[0]
    rank = int(np.sum(ratio > 1e-9))
    assert ratio[rank - 1] > 1e-8 and (rank == len(s) or ratio[rank] < 1e-11), f"no clear rank gap: {ratio}"
    return rank


# ---------------------------------------------------------------------------------------------------
# Exact
# ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_regressor_times_pi_is_tau_exactly(spec: ChainSpec) -> None:
    assert regressor_residuals(regressor(spec)) == []


@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_base_regressor_times_beta_is_regressor_times_pi_exactly(spec: ChainSpec) -> None:
    reg = regressor(spec)
    assert base_residuals(reg) == []
    assert reg.base.K.shape == (len(reg.base), len(reg.parameters))
    pi = sp.Matrix(reg.parameters)
    for row, k in enumerate(reg.base.columns):  # beta_k keeps column k of Y with coefficient 1
        assert reg.base.K[row, k] == 1
        beta = reg.base.parameters[row]
        assert sp.expand(reg.base.regrouping[beta] - (reg.base.K.row(row) * pi)[0]) == 0


def test_the_exact_checks_can_fail() -> None:
    """A wrong column, a wrong definition and a wrong regrouping are each caught."""
    reg = regressor(load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml"))
    column = dict(reg.columns[-1])
    key = next(iter(column))
    column[key] = {m: c * 2 for m, c in column[key].items()}
    bad_column = replace(reg, columns=(*reg.columns[:-1], column))
    assert regressor_residuals(bad_column)
    definitions = dict(reg.definitions)
    definitions[symbols.mass(3)] = 2 * symbols.mass(3)
    bad_definition = replace(reg, definitions=definitions)
    assert regressor_residuals(bad_definition)
    beta = reg.base.parameters[0]
    regrouping = dict(reg.base.regrouping)
    regrouping[beta] = regrouping[beta] + symbols.length(1) * symbols.mass(3)
    bad_base = replace(reg)
    bad_base.__dict__["base"] = replace(reg.base, regrouping=regrouping)  # what the cached property holds
    assert base_residuals(bad_base)


def test_standard_parameters_and_definitions_of_a_point_mass_chain() -> None:
    """COG on the x axis, point masses: m, MX, YY = ZZ = m Lcog^2 per link, about the frame origin."""
    reg = regressor(load_spec(REPO_ROOT / "specs/threelink/dneplanar3.yaml"))
    m, lcog = symbols.mass(2), symbols.cog_length(2)
    assert [p.name for p in reg.parameters[4:8]] == ["m_2", "MX_2", "YY_2", "ZZ_2"]
    assert reg.definitions[symbols.standard("MX", 2)] == lcog * m
    assert reg.definitions[symbols.standard("YY", 2)] == reg.definitions[symbols.standard("ZZ", 2)] == lcog**2 * m
    assert reg.kinematic == (symbols.length(1), symbols.length(2))
    assert reg.unused == tuple(map(symbols.by_name, ("m_1", "YY_1", "YY_2", "YY_3")))


def test_standard_parameters_with_inertia_about_the_origin() -> None:
    """inertia: 1: XX_i = Ixx_i, YY_i = Iyy_i + m Lcog^2 (parallel axes), no products of inertia."""
    links = (LinkSpec(1, 0, None, Fraction(0)), LinkSpec(2, 1, "perp", Fraction(1, 2)))
    reg = regressor(ChainSpec(name="two", title="two", links=links, inertia=1))
    m, length = symbols.mass(2), symbols.length(2)
    assert [p.name for p in reg.parameters[5:]] == ["m_2", "MX_2", "XX_2", "YY_2", "ZZ_2"]
    assert reg.definitions[symbols.standard("MX", 2)] == length * m / 2
    assert reg.definitions[symbols.standard("YY", 2)] == symbols.inertia("yy", 2) + length**2 * m / 4
    assert reg.definitions[symbols.standard("XX", 2)] == symbols.inertia("xx", 2)


def test_base_parameters_of_the_planar_chain_regroup_as_khalil() -> None:
    """Planar 3R with point masses and gravity in every direction: ZZ_1R = ZZ_1 + L_1^2 (m_2 + m_3),
    MX_1R = MX_1 + L_1 (m_2 + m_3), ZZ_2R, MX_2R likewise onto link 2, and ZZ_3, MX_3 as they are."""
    reg = regressor(load_spec(REPO_ROOT / "specs/threelink/dneplanar3.yaml"))
    L1, L2 = symbols.length(1), symbols.length(2)
    m2, m3 = symbols.mass(2), symbols.mass(3)
    std = symbols.standard
    expected = {
        "MX_1R": std("MX", 1) + L1 * (m2 + m3),
        "ZZ_1R": std("ZZ", 1) + L1**2 * (m2 + m3),
        "MX_2R": std("MX", 2) + L2 * m3,
        "ZZ_2R": std("ZZ", 2) + L2**2 * m3,
        "MX_3": std("MX", 3),
        "ZZ_3": std("ZZ", 3),
    }
    base = reg.base
    assert [b.name for b in base.parameters] == list(expected)
    for beta in base.parameters:
        assert sp.expand(base.regrouping[beta] - expected[beta.name]) == 0
    lcog1, m1 = symbols.cog_length(1), symbols.mass(1)
    assert base.definitions[symbols.by_name("ZZ_1R")] == sp.expand(lcog1**2 * m1 + L1**2 * (m2 + m3))


def test_regressor_with_fixed_values_has_numbers_in_place() -> None:
    """values: L_1 = 3/4 leaves Y with L_2 only; a fixed mass stays a parameter, its definition a number."""
    spec = with_values(load_spec(REPO_ROOT / "specs/threelink/dneplanar3.yaml"))
    reg = regressor(spec)
    assert reg.kinematic == (symbols.length(2),)
    assert reg.definitions[symbols.mass(3)] == 2
    assert reg.base.regrouping[symbols.by_name("ZZ_1R")] == sp.expand(
        symbols.standard("ZZ", 1) + sp.Rational(9, 16) * (symbols.mass(2) + symbols.mass(3))
    )


def test_regressor_pickles() -> None:
    """Worker processes and the cache pickle results."""
    reg = regressor(load_spec(REPO_ROOT / "specs/threelink/dneperzpar3.yaml"))
    again = pickle.loads(pickle.dumps(reg))
    assert again.parameters == reg.parameters and again.base.definitions == reg.base.definitions
    base = pickle.loads(pickle.dumps(reg.base))
    assert base.parameters == reg.base.parameters and base.K == reg.base.K


# ---------------------------------------------------------------------------------------------------
# Exact linear algebra
# ---------------------------------------------------------------------------------------------------


def poly(*terms: tuple[int, int]) -> dict[tuple[int], Fraction]:
    """A polynomial in one variable x from (coefficient, exponent) pairs."""
    return {(e,): Fraction(c) for c, e in terms}


def times(a: dict, b: dict) -> dict:
    out: dict = {}
    for (e1,), c1 in a.items():
        for (e2,), c2 in b.items():
            out[(e1 + e2,)] = out.get((e1 + e2,), 0) + c1 * c2
    return {m: c for m, c in out.items() if c}


def test_dependencies_over_rational_functions_without_constant_pivots() -> None:
    """v0 has no constant entry, so it is kept with a non-constant pivot (fraction-free elimination).
    v1 = x v0, v3 = (1 + x) v0 + v2 and v4 = v0 / x are found dependent, each relation s v_d = sum N_k v_k
    holds exactly, and v4's coefficient is the rational function 1/x."""
    vectors = {
        0: {"a": poly((1, 1)), "b": poly((1, 2))},
        1: {"a": poly((1, 2)), "b": poly((1, 3))},
        2: {"a": poly((1, 0), (1, 1)), "c": poly((1, 1))},
        3: {"a": poly((1, 0), (2, 1), (1, 2)), "b": poly((1, 2), (1, 3)), "c": poly((1, 1))},
        4: {"a": poly((1, 0)), "b": poly((1, 1))},
    }
    kept, relations = dependencies(vectors, [0, 1, 2, 3, 4], 1)
    assert kept == [0, 2] and sorted(relations) == [1, 3, 4]
    for d, (scale, numerators) in relations.items():
        keys = set(vectors[d]) | {k for j in numerators for k in vectors[j]}
        for key in keys:
            lhs = times(scale, vectors[d].get(key, {}))
            rhs: dict = {}
            for j, numerator in numerators.items():
                for m, c in times(numerator, vectors[j].get(key, {})).items():
                    rhs[m] = rhs.get(m, 0) + c
            assert lhs == {m: c for m, c in rhs.items() if c}, (d, key)
    x = sp.Symbol("x")
    as_expr = lambda p: sum(sp.Rational(c.numerator, c.denominator) * x**e for (e,), c in p.items())
    scale, numerators = relations[4]
    assert sp.cancel(as_expr(numerators[0]) / as_expr(scale)) == 1 / x
    assert not numerators.get(2)


def test_preference_order_is_khalils() -> None:
    """YY, MZ and m go last among a link's parameters: they are what Khalil's rules regroup into earlier
    links; the rotor inertia Ia (identification with armature) after them, so that it regroups into ZZ."""
    assert PREFERENCE[-4:] == ("YY", "MZ", "m", "Ia")
    assert set(PREFERENCE) == {*symbols.STANDARD_NAMES, "Ia"}


# ---------------------------------------------------------------------------------------------------
# Against Pinocchio
# ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_regressor_against_pinocchio(spec: ChainSpec) -> None:
    """Column by column, Y equals Pinocchio's joint torque regressor; Y pi, Pinocchio's regressor times its
    parameter vector and RNEA's tau agree; Y_b beta too; and the number of base parameters is the rank of
    Y and of Pinocchio's regressor (restricted to the chain's non-zero parameters) stacked over 60 samples."""
    reg = regressor(spec)
    rng = np.random.default_rng(zlib.crc32(spec.name.encode()))
    values = numeric_values(spec, rng)
    q, qd, qdd, g = samples(spec, rng)
    ours = numeric_regressor(reg, values)(q, qd, qdd, g)
    theirs, tau, chain = pinocchio_regressor(spec, values, q, qd, qdd, g)
    n, count = spec.numlinks, q.shape[0]
    columns = [pinocchio_column(reg, p, chain) for p in range(len(reg.parameters))]
    for p, column in enumerate(columns):
        assert_close(ours[:, :, p], theirs[:, :, column], 1e-10, f"{spec.name}: column {reg.parameters[p]} of Y")
    pi = np.array([float(reg.definitions[p].xreplace(values)) for p in reg.parameters])
    phi = np.concatenate([chain.model.inertias[j].toDynamicParameters() for j in range(1, n + 1)])
    assert_close(ours @ pi, tau, 1e-10, f"{spec.name}: Y pi against RNEA")
    assert_close(theirs @ phi, tau, 1e-10, f"{spec.name}: Pinocchio's regressor times its parameters")
    beta = np.array([float(reg.base.definitions[b].xreplace(values)) for b in reg.base.parameters])
    base = numeric_regressor(reg, values, reg.base.columns)(q, qd, qdd, g)
    assert_close(base @ beta, tau, 1e-10, f"{spec.name}: Y_b beta against RNEA")
    assert numeric_rank(ours.reshape(count * n, -1)) == len(reg.base)
    assert numeric_rank(theirs[:, :, columns].reshape(count * n, -1)) == len(reg.base)
    assert numeric_rank(base.reshape(count * n, -1)) == len(reg.base)  # Y_b has full column rank


#: A robot on the floor (gravity along joint 1's axis in the family's frames) and one on a wall.
ONE_GRAVITY = {"floor": (0.0, 0.0, 9.81), "wall": (0.0, 9.81, 0.0)}


@pytest.mark.parametrize("where", ONE_GRAVITY)
@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_base_parameters_for_one_gravity_against_pinocchio(spec: ChainSpec, where: str) -> None:
    """With the same gravity in every sample (no tilting base), fewer combinations reach the torques: the
    number of base parameters for that gravity is the rank of Pinocchio's regressor stacked with it, Y_b has
    full column rank, and Y_b beta is RNEA's tau."""
    g = ONE_GRAVITY[where]
    reg = regressor(spec)
    base = base_for_gravity(reg, [Fraction(repr(w)) for w in g])
    rng = np.random.default_rng(zlib.crc32(f"{spec.name} {where}".encode()))
    values = numeric_values(spec, rng)
    q, qd, qdd, _ = samples(spec, rng)
    fixed = np.tile(g, (q.shape[0], 1))
    theirs, tau, chain = pinocchio_regressor(spec, values, q, qd, qdd, fixed)
    n, count = spec.numlinks, q.shape[0]
    columns = [pinocchio_column(reg, p, chain) for p in range(len(reg.parameters))]
    assert numeric_rank(theirs[:, :, columns].reshape(count * n, -1)) == len(base)
    ours = numeric_regressor(reg, values, base.columns)(q, qd, qdd, fixed)
    assert numeric_rank(ours.reshape(count * n, -1)) == len(base)
    beta = np.array([float(base.definitions[b].xreplace(values)) for b in base.parameters])
    assert_close(ours @ beta, tau, 1e-10, f"{spec.name}: Y_b beta against RNEA, gravity {g}")
    assert set(base.columns) <= set(reg.base.columns) and len(base) <= len(reg.base)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("spec", CHAINS[:6], ids=IDS[:6])
def test_floor_base_parameters_hold_for_any_gravity_along_the_axis(spec: ChainSpec, axis: str) -> None:
    """Regressor.floor(axis), what the JSON's "floor" and the generated floor routines give: the base
    parameters for gravity along that axis of any magnitude and sign, and pickled as such (not as the general
    ones: workers and the cache pickle them)."""
    import pickle

    reg = regressor(spec)
    floor = reg.floor(axis)
    for magnitude in (Fraction(981, 100), Fraction(-3)):
        other = base_for_gravity(reg, [magnitude if a == axis else Fraction(0) for a in "xyz"])
        assert (other.parameters, other.columns) == (floor.parameters, floor.columns)
        assert dict(other.definitions) == dict(floor.definitions)
    again = pickle.loads(pickle.dumps(floor))
    assert (again.parameters, dict(again.definitions), again.gravity) == (
        floor.parameters,
        dict(floor.definitions),
        floor.gravity,
    )


@pytest.mark.parametrize("spec", CHAINS, ids=IDS)
def test_the_floor_base_is_the_general_one_less_some_columns_and_regrouped(spec: ChainSpec) -> None:
    """floor_relation, what the documents say of the robot on the floor: each floor base parameter is, as a
    combination of pi, exactly its general one plus the general ones said to be regrouped into it; the ones
    said to drop out have a zero column at that gravity; every general one is accounted for once."""
    reg = regressor(spec)
    relation = floor_relation(reg, spec.floor_axis)
    general, floor = reg.base, reg.floor(spec.floor_axis)
    row_of = {beta: k for k, beta in enumerate(general.parameters)}
    said = {beta: (kept, others) for beta, kept, others in relation.regrouped}
    accounted = list(relation.dropped)
    assert relation.count == len(floor)
    for row, beta in enumerate(floor.parameters):
        own = general.parameters[general.columns.index(floor.columns[row])]
        kept, others = said.get(beta, (own, ()))
        assert kept == own
        combination = general.K[row_of[kept], :] + sum(
            (c * general.K[row_of[b], :] for c, b in others), sp.zeros(1, len(reg.parameters))
        )
        assert all(sp.cancel(e) == 0 for e in combination - floor.K[row, :]), (spec.name, beta)
        accounted += [kept, *(b for _, b in others)]
    columns = gravity_columns(reg, floor_gravity(spec.floor_axis))
    assert all(not columns[general.columns[row_of[beta]]] for beta in relation.dropped)
    assert sorted(map(str, accounted)) == sorted(map(str, general.parameters))


def test_a_shoulder_offset_regroups_the_next_mass_into_zz1_on_the_floor() -> None:
    """A perpendicular joint d_2 along its axis from a vertical first joint: with gravity turning, m_2 is a
    base parameter of its own; on the floor it is seen only as inertia about joint 1."""
    spec = ChainSpec(
        name="shoulder2",
        title="shoulder",
        links=(
            LinkSpec(index=1, parent=0, relation=None, cog=Fraction(0)),
            LinkSpec(index=2, parent=1, relation="perp", cog=Fraction(0), offset="d_2"),
        ),
    )
    relation = floor_relation(regressor(spec), "z")
    L_1, d_2 = symbols.by_name("L_1"), symbols.by_name("d_2")
    m_2, zz_1, zz_1r = (symbols.by_name(n) for n in ("m_2", "ZZ_1", "ZZ_1R"))
    assert relation.dropped == (symbols.by_name("MX_1"),)
    assert relation.regrouped == ((zz_1r, zz_1, ((L_1**2 + d_2**2, m_2),)),)
    assert relation.count == len(regressor(spec).base) - 2


def test_a_base_parameter_rational_in_the_lengths_is_exact_and_relates_the_constants(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """K may hold 1/(L_1 + d_2): Y_b beta = Y pi is still proved exactly, and every grouped constant a_k that
    is a combination of base parameters equals it with their definitions put in (the relations clear the
    denominators)."""
    from chaindyn_cli.engine.regressor import constant_relations

    reg = regressor(RATIONAL)
    rational = {b for b in reg.base.parameters if sp.fraction(sp.together(reg.base.definitions[b]))[1] != 1}
    assert {b.name for b in rational} == {"m_2R"}
    assert sp.simplify(reg.base.definitions[symbols.by_name("m_2R")]) == sp.simplify(
        symbols.mass(2) + symbols.mass(3) * symbols.by_name("zcog3") / (symbols.length(1) + symbols.offset(2))
    )
    assert base_residuals(reg) == []
    relations = constant_relations(derived(RATIONAL))
    combined = [r for r in relations if r.expression is not None]
    assert any(symbols.by_name("m_2R") in r.expression.free_symbols for r in combined)
    put_in = dict(reg.base.definitions)
    for relation in combined:
        assert sp.cancel(relation.expression.xreplace(put_in) - relation.definition) == 0, relation.constant
    for relation in relations:
        for beta, ratio in relation.equals:
            assert sp.cancel(ratio * put_in[beta] - relation.definition) == 0, relation.constant


@pytest.mark.parametrize("spec", [load_spec(path) for path in FAMILY] + TREES[:4], ids=lambda s: s.name)
def test_compact_regressor_is_the_exact_one(spec: ChainSpec) -> None:
    """The sympy Y (what documents and JSON show) equals the exact one at random points."""
    reg = regressor(spec)
    rng = np.random.default_rng(7)
    values = numeric_values(spec, rng)
    q, qd, qdd, g = samples(spec, rng, count=3)
    exact = numeric_regressor(reg, values)(q, qd, qdd, g)
    matrix = reg.Y.xreplace({k: values[k] for k in reg.kinematic})
    arguments = [*reg.angles, *reg.rates, *reg.accelerations, *reg.gravity]
    assert matrix.free_symbols <= set(arguments)
    compiled = sp.lambdify(arguments, matrix, modules="numpy")
    for k in range(q.shape[0]):
        shown = np.array(compiled(*q[k], *qd[k], *qdd[k], *g[k]), dtype=float)
        assert_close(shown, exact[k], 1e-12, f"{spec.name}: compact Y")
    assert reg.base.Y == reg.Y.extract(list(range(spec.numlinks)), list(reg.base.columns))


# ---------------------------------------------------------------------------------------------------
# For documents, JSON and code
# ---------------------------------------------------------------------------------------------------


def parse(text: str) -> sp.Expr:
    """A JSON string read back in the chain's own symbols (names map to one symbol each)."""
    expr = sp.sympify(text)
    return expr.xreplace({s: symbols.by_name(s.name) for s in expr.free_symbols})


@pytest.mark.parametrize("name", ["dneplanar3", "dneperzpar3", "dnetypeA3"])
def test_regressor_document_reads_back(name: str) -> None:
    """The JSON entries: names, definitions, regroupings and Y, Y_b as strings sympify turns back into the
    very expressions (Y and Y_b with the gravity columns, so Y pi is all of tau)."""
    import json

    reg = regressor(load_spec(REPO_ROOT / f"specs/threelink/{name}.yaml"))
    document = json.loads(json.dumps(regressor_document(reg, "z")))
    floor = reg.floor("z")
    assert document["regressor"]["parameters"] == [p.name for p in reg.parameters]
    assert document["floor"]["axis"] == "z"
    for key, base in (("base", reg.base), ("floor", floor)):
        assert document[key]["parameters"] == [b.name for b in base.parameters]
        for b in base.parameters:
            assert parse(document[key]["definitions"][b.name]) == base.definitions[b]
            assert sp.expand(parse(document[key]["regrouping"][b.name]) - base.regrouping[b]) == 0
    for p in reg.parameters:
        assert parse(document["regressor"]["definitions"][p.name]) == reg.definitions[p]
    for key, matrix in (("regressor", reg.Y), ("base", reg.base.Y), ("floor", floor.Y)):
        rows = document[key]["Y"]
        assert (len(rows), len(rows[0])) == matrix.shape
        for i, row in enumerate(rows):
            for j, text in enumerate(row):
                assert sp.expand(parse(text) - matrix[i, j]) == 0
    assert symbols.by_name("g_y") in reg.Y.free_symbols


PUBLISHED_RELATIONS = {
    # a_k -> (the base parameters it equals, its expression in base parameters)
    "dneplanar3": {"a_1": ((), "ZZ_2R + ZZ_3"), "a_2": (("ZZ_1R",), "ZZ_1R"), "a_3": (("MX_3",), "MX_3")},
    "dneperppar3": {"a_1": ((), "ZZ_2R + ZZ_3"), "a_2": (("ZZ_1R",), "ZZ_1R"), "a_3": (("MX_3",), "MX_3")},
    "dneperzpar3": {"a_1": ((), "ZZ_2R + ZZ_3"), "a_2": (("ZZ_1R",), "ZZ_1R"), "a_3": (("MX_3",), "MX_3")},
    "dnetypeA3": {"a_1": ((), "ZZ_1R + ZZ_2 + ZZ_3"), "a_2": (("MX_3",), "MX_3"), "a_3": (("MX_2",), "MX_2")},
}


@pytest.mark.parametrize("name", sorted(PUBLISHED_RELATIONS))
def test_grouped_constants_of_the_published_chains_in_base_parameters(
    name: str, derived: Callable[[ChainSpec], Derivation]
) -> None:
    relations = constant_relations(derived(load_spec(REPO_ROOT / f"specs/threelink/{name}.yaml")))
    found = {
        r.constant.name: (tuple(b.name for b, ratio in r.equals if ratio == 1), sp.sstr(r.expression))
        for r in relations
    }
    assert found == PUBLISHED_RELATIONS[name]


@pytest.mark.parametrize("path", FAMILY, ids=[p.stem for p in FAMILY])
def test_constant_relations_hold_by_definition(path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """Every relation found is exact: a_k = r beta and a_k = its expression, with the definitions put in."""
    d = derived(load_spec(path))
    definitions = regressor(d).base.definitions
    for relation in constant_relations(d):
        for beta, ratio in relation.equals:
            assert sp.expand(relation.definition - ratio * definitions[beta]) == 0
        if relation.expression is not None:
            assert sp.expand(relation.expression.xreplace(dict(definitions)) - relation.definition) == 0
        assert relation.is_base_parameter == bool(relation.equals)


@pytest.mark.parametrize("spec", [load_spec(path) for path in FAMILY] + TREES[:3], ids=lambda s: s.name)
def test_mass_matrix_in_base_parameters_is_the_mass_matrix(
    spec: ChainSpec, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """M with base parameters and its own grouped constants equals the derivation's M at random points."""
    reg = regressor(spec)
    constants, matrix = mass_matrix_in_base(reg)
    expanded = matrix.xreplace(dict(constants)).xreplace(dict(reg.base.definitions))
    reference = derived(spec).expanded("M")
    rng = np.random.default_rng(3)
    for _ in range(3):
        values = numeric_values(spec, rng)
        point = {**values, **{a: float(x) for a, x in zip(reg.angles, rng.uniform(-3, 3, spec.numlinks))}}
        ours = np.array(expanded.xreplace(point).evalf(), dtype=float)
        theirs = np.array(reference.xreplace(point).evalf(), dtype=float)
        assert_close(ours, theirs, 1e-12, f"{spec.name}: M in base parameters")
    assert set().union(*(e.free_symbols for e in matrix)) <= {
        *reg.kinematic,
        *reg.base.parameters,
        *reg.angles,
        *(a for a, _ in constants),
    }


# ---------------------------------------------------------------------------------------------------
# General bodies: COG anywhere, full inertia tensors, offsets along the joint axis, reversed axes
# ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("spec", GENERAL, ids=lambda s: s.name)
def test_general_bodies_regroup_as_khalil_in_full(spec: ChainSpec) -> None:
    """With MY, MZ and products of inertia present every standard parameter is in pi, and the regrouping
    is Khalil's in full: MZ_2R = MZ_2 + d_2 (the mass of link 2 and its subtree) + ...,
    XX_jR = XX_j - YY_j + ..., m_j and YY_j go to the parent (the exact and Pinocchio checks above include
    these chains)."""
    reg = regressor(spec)
    assert {p.name.partition("_")[0] for p in reg.parameters} == set(symbols.STANDARD_NAMES)
    regrouping = {b.name: sp.expand(e) for b, e in reg.base.regrouping.items()}
    d2, std = symbols.offset(2), symbols.standard
    subtree = {2}
    for link in spec.links:  # links are numbered after their parents
        if link.parent in subtree:
            subtree.add(link.index)
    assert regrouping["MZ_2R"].coeff(std("MZ", 2)) == 1
    assert regrouping["MZ_2R"].coeff(d2) == sum(symbols.mass(i) for i in sorted(subtree))  # the mass beyond joint 2
    assert regrouping["XX_3R"].coeff(std("YY", 3)) == -1 and regrouping["XX_3R"].coeff(std("XX", 3)) == 1
    kept = {reg.parameters[k].name for k in reg.base.columns}
    # from link 3 on, m_j, YY_j and MZ_j always go to the parent: at most Khalil's seven per link remain.
    # Link 2 keeps MZ_2R: link 1 turns about a fixed axis and has no parameter to take it.
    assert not kept & {f"{name}_{i}" for name in ("m", "YY", "MZ") for i in range(3, spec.numlinks + 1)}
    assert "MZ_2" in kept and "m_2" not in kept


def test_past_the_separation_budget_y_and_y_b_are_the_linear_form(monkeypatch: pytest.MonkeyPatch) -> None:
    """A large Y_b (a six-joint arm) skips the separation search: the same matrix, more operations."""
    from chaindyn_cli.engine import regressor as regressor_module
    from chaindyn_cli.model.linkage import linkage_from_spec

    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    fresh = lambda: regressor_module._regressor.__wrapped__(linkage_from_spec(spec))
    separated = fresh().base.Y
    monkeypatch.setattr(regressor_module, "SEPARATION_BUDGET", 0)
    reg = fresh()
    linear = reg.base.Y
    count = lambda m: sum(sp.count_ops(e) for e in m)
    assert count(linear) > count(separated)
    assert reg.Y.extract(list(range(spec.numlinks)), list(reg.base.columns)) == linear
    rng = np.random.default_rng(4)
    values = numeric_values(spec, rng)
    q, qd, qdd, g = samples(spec, rng, count=2)
    arguments = [*reg.angles, *reg.rates, *reg.accelerations, *reg.gravity]
    for matrix in (separated, linear):
        compiled = sp.lambdify(arguments, matrix.xreplace({k: values[k] for k in reg.kinematic}), modules="numpy")
        exact = numeric_regressor(reg, values, reg.base.columns)(q, qd, qdd, g)
        for k in range(q.shape[0]):
            assert_close(np.array(compiled(*q[k], *qd[k], *qdd[k], *g[k]), dtype=float), exact[k], 1e-12, "Y_b")
