"""derive() against an independent engine: Pinocchio's CRBA and RNEA on the same chain (tests/pin_engine.py)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from pin_engine import (
    AXES,
    PinChain,
    assert_close,
    build_model,
    lambdify_matrix,
    pair_index,
    parameter_symbols,
    pin_matrices,
    random_configuration,
    random_parameters,
    random_trees,
)

from chaindyn_cli import ChainSpec, Derivation, LinkSpec, load_spec
from chaindyn_cli.engine.derivation import MATRIX_NAMES
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import GRAVITY_CHOICES, parse_spec

REPO_ROOT = Path(__file__).resolve().parents[1]
REL = 1e-9
TREES = random_trees(seed=20250321, count=20, max_links=5)

Derive = Callable[[ChainSpec], Derivation]


def chain(relations: tuple[str, ...], cogs: tuple[Fraction, ...], gravity: str = "all", inertia: int = 0) -> ChainSpec:
    """An unbranched chain with the given relations (joint 2 on) and per-link COG options."""
    links = tuple(
        LinkSpec(index=i, parent=i - 1, relation=None if i == 1 else relations[i - 2], cog=cogs[i - 1])
        for i in range(1, len(cogs) + 1)
    )
    name = "chain_" + "_".join(relations) + "_cog" + "_".join(str(c).replace("/", "over") for c in cogs)
    return ChainSpec(name=name, title=name, links=links, gravity=gravity, inertia=inertia)


def check_against_pinocchio(d: Derivation, seed: int, parameter_sets: int = 3, points: int = 2) -> None:
    """M, G_x, G_y, G_z and B [qd qd] + C [qd^2] equal Pinocchio's at random parameters and states."""
    spec = d.spec
    n = spec.numlinks
    numeric = {name: lambdify_matrix(d.expanded(name), spec) for name in MATRIX_NAMES}
    pairs = pair_index(n)
    rng = np.random.default_rng(seed)
    for _ in range(parameter_sets):
        values = random_parameters(spec, rng)
        engine = build_model(spec, values)
        for _ in range(points):
            q, qd = random_configuration(spec, rng)
            where = f"{spec.name} at q={q.round(3).tolist()}"
            assert_close(numeric["M"](q, values), engine.mass_matrix(q), REL, f"M of {where}")
            for axis in AXES:
                ours = numeric[f"G_{axis}"](q, values).reshape(n)
                assert_close(ours, engine.gravity_vector(q, axis), REL, f"G_{axis} of {where}")
            products = np.array([qd[j] * qd[k] for j, k in pairs])
            velocity = numeric["C"](q, values) @ qd**2 + numeric["B"](q, values) @ products
            assert_close(velocity, engine.velocity_terms(q, qd), REL, f"B[qd qd] + C[qd^2] of {where}")


def check_structure(d: Derivation) -> None:
    """All six matrices with their shapes; parameters are the chain's and cover what the matrices use."""
    n = d.spec.numlinks
    shapes = {"M": (n, n), "G_x": (n, 1), "G_y": (n, 1), "G_z": (n, 1), "C": (n, n), "B": (n, n * (n - 1) // 2)}
    assert {name: d.matrices[name].shape for name in MATRIX_NAMES} == shapes
    angles = {symbols.theta(i) for i in range(1, n + 1)}
    used = set().union(*(d.expanded(name).free_symbols for name in MATRIX_NAMES)) - angles
    assert used <= set(d.parameters) <= set(parameter_symbols(d.spec))
    for symbol, definition in d.constants:
        assert symbol not in definition.free_symbols
        assert not any(symbol in d.expanded(name).free_symbols for name in MATRIX_NAMES)


def kind(parents: tuple[int, ...], relations: tuple[str | None, ...]) -> tuple[object, ...]:
    """What makes a chain of the family distinct: the branched pair of relations is unordered."""
    tail = tuple(sorted(relations[1:])) if parents == (0, 1, 1) else relations[1:]
    return parents, relations[0], tail


def test_spec_family_is_complete() -> None:
    """The 18 specs of the published family: 3 two-link chains, 9 unbranched and 6 branched (joints 2, 3 on
    link 1) three-link chains (specs/fourlink is the family of four, tests/test_family.py)."""
    from chaindyn_cli import load_spec

    files = sorted(REPO_ROOT.glob("specs/twolink/*.yaml")) + sorted(REPO_ROOT.glob("specs/threelink/*.yaml"))
    if not files:
        pytest.skip("no spec files under specs/ yet")
    specs = [load_spec(f) for f in files]
    rels = ("par", "perp", "perpz")
    expected = {kind((0, 1), (None, a)) for a in rels}
    expected |= {kind((0, 1, 2), (None, a, b)) for a in rels for b in rels}
    expected |= {kind((0, 1, 1), (None, a, b)) for a in rels for b in rels}
    assert len(expected) == 18
    assert len(specs) == 18
    assert {kind(s.parents, s.relations) for s in specs} == expected
    assert len({s.name for s in specs}) == 18


def test_spec_against_pinocchio(spec: ChainSpec, derived: Derive) -> None:
    d = derived(spec)
    assert d.spec == spec
    check_structure(d)
    check_against_pinocchio(d, seed=sum(map(ord, spec.name)))


@pytest.mark.parametrize("tree", TREES, ids=[t.name for t in TREES])
def test_random_tree_against_pinocchio(tree: ChainSpec, derived: Derive) -> None:
    d = derived(tree)
    check_structure(d)
    check_against_pinocchio(d, seed=sum(map(ord, tree.name)), parameter_sets=2)


EXTENDED_TREES = random_trees(seed=20261214, count=16, max_links=5, inertia="full", extended=True)
EXTENDED_DIAGONAL = random_trees(seed=1214, count=6, max_links=4, inertia=1, extended=True)


@pytest.mark.parametrize("tree", EXTENDED_TREES + EXTENDED_DIAGONAL, ids=lambda t: t.name)
def test_extended_tree_against_pinocchio(tree: ChainSpec, derived: Derive) -> None:
    """Offsets, zero-angle offsets, reversed axes, COGs anywhere, full inertia and values: against Pinocchio."""
    d = derived(tree)
    check_structure(d)
    check_against_pinocchio(d, seed=sum(map(ord, tree.name)), parameter_sets=2)


#: Rotor inertias (armature: 1) on the family, random trees and extended trees, some given as numbers or 0.
ROTOR_CHAINS = [
    replace(load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml"), armature=1),
    replace(load_spec(REPO_ROOT / "specs/threelink/dnetypeA3.yaml"), armature=1, inertia=1),
    *(replace(t, name=f"{t.name}_rotors", armature=1) for t in TREES[:4]),
    *(
        replace(t, name=f"{t.name}_rotors", armature=1, values=(*t.values, ("Ia_1", Fraction(0))))
        for t in EXTENDED_TREES[:4]
    ),
]


@pytest.mark.parametrize("spec", ROTOR_CHAINS, ids=lambda t: t.name)
def test_rotor_inertias_against_pinocchios_armature(spec: ChainSpec, derived: Derive) -> None:
    """armature: 1 puts I_a,i on M's diagonal and nothing anywhere else: against Pinocchio with
    model.armature set to the same numbers (a rotor given as 0 is none)."""
    d = derived(spec)
    check_structure(d)
    check_against_pinocchio(d, seed=sum(map(ord, spec.name)), parameter_sets=2)
    rotors = {symbols.armature(i) for i in range(1, spec.numlinks + 1)} - {symbols.by_name(n) for n, _ in spec.values}
    assert rotors <= set(d.parameters)
    for name in ("G_x", "G_y", "G_z", "C", "B"):
        assert not rotors & d.expanded(name).free_symbols, name
    plain = derived(replace(spec, armature=0, values=tuple(v for v in spec.values if not v[0].startswith("Ia_"))))
    difference = sp.expand(d.expanded("M") - plain.expanded("M"))
    assert difference == sp.diag(
        *(symbols.armature(i) if symbols.armature(i) in rotors else 0 for i in range(1, spec.numlinks + 1))
    )


def test_extended_trees_cover_every_new_option() -> None:
    trees = EXTENDED_TREES + EXTENDED_DIAGONAL
    links = [link for t in trees for link in t.links]
    assert max(t.numlinks for t in EXTENDED_TREES) == 5 and any(t.is_branched for t in trees)
    assert {type(link.offset) for link in links} == {type(None), str, Fraction}
    assert {link.zero for link in links} >= {0, 90, 180, 270} and {link.axis for link in links} == {1, -1}
    assert any(link.zero % 90 for link in links)  # a zero angle that is no quarter turn
    assert any(link.cog_vector and all(isinstance(q, str) for q in link.cog_vector) for link in links)
    assert any(link.cog_vector and any(isinstance(q, Fraction) for q in link.cog_vector) for link in links)
    assert {t.inertia for t in trees} == {1, "full"} and sum(bool(t.values) for t in trees) >= 10
    assert sum(link.at is not None for link in links) >= 3
    assert any(link.at is not None and link.offset is not None for link in links)  # at + d z_i


def test_a_joint_placed_at_and_offset_sits_its_offset_along_its_axis_from_at(derived: Derive) -> None:
    """What the legend says of at: with offset: (tests/test_render.py), as a Pinocchio model built by hand:
    joint 2 sits d = 1/2 along its axis z_2 = R_x(90) z_1 = -y_1 from at: = (3/10, 1/5, 1/10) in frame 1.
    The derived M, G and velocity terms agree with it, and not with joint 2 at the end of link 1 + d z_2."""
    import pinocchio as pin

    spec = parse_spec(
        "name: zb\nlinks: [{}, {relation: perp, at: [0.3, 0.2, 0.1], offset: 0.5, cog: [0.2, 0.1, 0.3]}]\n", "zb.yaml"
    )
    d = derived(spec)
    numeric = {name: lambdify_matrix(d.expanded(name), spec) for name in MATRIX_NAMES}
    rng = np.random.default_rng(7)
    values = random_parameters(spec, rng)
    rx90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

    def by_hand(joint_2: list[float]) -> PinChain:
        model = pin.Model()
        first = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "joint1")
        lever = np.array([values[symbols.cog_length(1)], 0.0, 0.0])
        model.appendBodyToJoint(
            first, pin.Inertia(values[symbols.mass(1)], lever, np.zeros((3, 3))), pin.SE3.Identity()
        )
        second = model.addJoint(first, pin.JointModelRZ(), pin.SE3(rx90, np.array(joint_2)), "joint2")
        lever = np.array([0.2, 0.1, 0.3])
        model.appendBodyToJoint(
            second, pin.Inertia(values[symbols.mass(2)], lever, np.zeros((3, 3))), pin.SE3.Identity()
        )
        return PinChain(model, model.createData(), np.array([0, 1]))

    legend = by_hand([0.3, 0.2 - 0.5, 0.1])  # at + d z_2
    link_end = by_hand([values[symbols.length(1)], -0.5, 0.0])  # the end of link 1 + d z_2
    for _ in range(3):
        q, _ = random_configuration(spec, rng)
        ours = {name: f(q, values) for name, f in numeric.items()}
        for name, reference in pin_matrices(legend, q).items():
            assert_close(ours[name], reference, REL, f"{name} at q={q.round(3).tolist()}")
        assert not np.allclose(ours["M"], pin_matrices(link_end, q)["M"], atol=1e-3)


def test_random_trees_cover_the_options() -> None:
    """The random trees include branching, every relation, every COG option and 5 links."""
    assert len(TREES) >= 20
    assert any(t.is_branched for t in TREES)
    assert max(t.numlinks for t in TREES) == 5
    assert {r for t in TREES for r in t.relations} == {None, "par", "perp", "perpz"}
    assert {link.cog for t in TREES for link in t.links} >= {Fraction(0), Fraction(1, 2), Fraction(1)}
    assert all(t.inertia == 1 for t in TREES)


COG_OPTIONS = {
    "cog0": (Fraction(0),) * 3,
    "cog_half": (Fraction(1, 2),) * 3,
    "cog1": (Fraction(1),) * 3,
    "cog_mix": (Fraction(1), Fraction(0), Fraction(1, 2)),
}


@pytest.mark.parametrize("relations", [("par", "par"), ("perp", "par"), ("perpz", "perp")], ids="_".join)
@pytest.mark.parametrize("cogs", COG_OPTIONS.values(), ids=COG_OPTIONS.keys())
@pytest.mark.parametrize("inertia", [0, 1])
def test_cog_options_against_pinocchio(
    relations: tuple[str, ...], cogs: tuple[Fraction, ...], inertia: int, derived: Derive
) -> None:
    d = derived(chain(relations, cogs, inertia=inertia))
    check_structure(d)
    used = set(d.parameters)
    for link in d.spec.links:  # an explicit COG length exactly where the link asks for one
        assert (symbols.cog_length(link.index) in used) == (link.cog == 0), link
    check_against_pinocchio(d, seed=7, parameter_sets=3, points=1)


EXPECTED_AXES = {"g_x": ("x",), "g_y": ("y",), "g_z": ("z",), "all": ("x", "y", "z")}


@pytest.mark.parametrize("gravity", GRAVITY_CHOICES)
def test_gravity_option_selects_only_what_is_published(gravity: str, derived: Derive) -> None:
    """Every G_w is computed whatever `gravity` says; gravity only selects the published axes."""
    assert set(EXPECTED_AXES) == set(GRAVITY_CHOICES)
    spec = chain(("perpz", "par"), (Fraction(0),) * 3, gravity=gravity)
    assert spec.gravity_axes == EXPECTED_AXES[gravity]
    d = derived(spec)
    assert {"G_x", "G_y", "G_z"} <= set(d.matrices)
    reference = derived(chain(("perpz", "par"), (Fraction(0),) * 3, gravity="all"))
    for axis in AXES:
        assert sp.expand(d.expanded(f"G_{axis}") - reference.expanded(f"G_{axis}")) == sp.zeros(3, 1)
    check_against_pinocchio(d, seed=11, parameter_sets=2, points=1)
