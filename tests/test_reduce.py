"""`chaindyn reduce`: bigger linkages reduce to the family chains they were built from, with the mapping right
and the proof exact; the mapping survives disguises (zero-angle offsets, axis flips, a tilted base); locked
massive links merge as the physics says (checked against Pinocchio's reduced model); real robots reduce under
--ideal; the user's own equations are checked, and a doctored one is caught and named."""

from __future__ import annotations

import json
import math
import os
import re
import threading
from collections.abc import Sequence
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from ci import missing
from click.testing import CliRunner, Result
from pin_engine import build_model

from chaindyn_cli.check.reduce import (
    Reduced,
    Verdict,
    family_in_model,
    family_linkage,
    prove,
    random_values,
    reduce_linkage,
)
from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.engine.dynamics import derive_raw
from chaindyn_cli.model import family, symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec, LinkSpec, find_specs, load_spec, parse_spec
from chaindyn_cli.publish.render import render_chain

REPO = Path(__file__).resolve().parents[1]
RELATIONS = ("par", "perp", "perpz")


def family_specs() -> list[ChainSpec]:
    return [load_spec(p) for p in find_specs(REPO / "specs")]


def generic(spec: ChainSpec, inertia: int = 0) -> ChainSpec:
    """The chain by the family's rules (explicit COG lengths), whatever options the committed spec has."""
    links = tuple(replace(link, cog=Fraction(0)) for link in spec.links)
    return replace(spec, links=links, cog=Fraction(0), inertia=inertia, gravity="all")


def appended(spec: ChainSpec, extra: int, rng: np.random.Generator) -> ChainSpec:
    """spec with `extra` more links, each on a random earlier link, with random relations."""
    links = list(spec.links)
    for index in range(spec.numlinks + 1, spec.numlinks + extra + 1):
        parent = int(rng.integers(1, index))
        links.append(LinkSpec(index, parent, str(rng.choice(RELATIONS)), Fraction(0)))
    return replace(spec, name=f"{spec.name}_plus{extra}", links=tuple(links))


CASES = [(s, extra) for s in family_specs() for extra in (1, 2)]


@pytest.mark.parametrize(("spec", "extra"), CASES, ids=[f"{s.name}+{e}" for s, e in CASES])
def test_appended_links_locked_and_massless_reduce_to_the_chain(spec: ChainSpec, extra: int) -> None:
    base = generic(spec, inertia=1)
    big = appended(base, extra, np.random.default_rng(len(spec.name) + extra))
    extras = list(range(spec.numlinks + 1, big.numlinks + 1))
    chain, _ = family.identify(base.parents, base.relations)
    for locks, massless in (({k: Fraction(0) for k in extras}, extras), ({}, extras)):
        verdict = prove(reduce_linkage(linkage_from_spec(big), locks, massless), ideal=False)
        rf = verdict.form.reframed
        assert rf.chain == chain and verdict.reduces and verdict.exact and not verdict.differing
        assert [(m.sign, m.offset) for m in rf.frames] == [(1, 0)] * spec.numlinks
        assert rf.order == tuple(range(1, spec.numlinks + 1))
        assert {k: sp.sstr(v) for k, v in verdict.form.parameters.items() if k.startswith(("L_", "m_"))} == {
            k: k
            for k in (
                *(f"L_{i}" for i in range(1, spec.numlinks) if i in base.parents),
                *(f"m_{i}" for i in range(1, spec.numlinks + 1)),
            )
        }


def on_the_last_link(spec: ChainSpec, relations: tuple[str, ...]) -> ChainSpec:
    """spec with links appended in a row on its last link (par and perp keep a merged COG on the link line)."""
    links = list(spec.links)
    last = spec.numlinks
    for relation in relations:
        links.append(LinkSpec(len(links) + 1, last, relation, Fraction(0)))
        last = len(links)
    return replace(spec, name=f"{spec.name}_row", links=tuple(links))


def pinocchio_torques(
    spec: ChainSpec, values: dict, locked: list[int], q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's M and tau of spec with those joints locked at zero."""
    import pinocchio as pin

    chain = build_model(spec, values)
    ids = [chain.model.getJointId(f"joint{k}") for k in locked]
    model = pin.buildReducedModel(chain.model, ids, pin.neutral(chain.model)) if ids else chain.model
    data = model.createData()
    model.gravity.linear = -g
    mass = pin.crba(model, data, q)
    return np.triu(mass) + np.triu(mass, 1).T, pin.rnea(model, data, q, qd, qdd)


def assert_family_is_pinocchio(
    model_spec: ChainSpec, reduced: Reduced, verdict: Verdict, seed: int, locked: Sequence[int] = ()
) -> None:
    """The family chain with the verdict's mapping has the M and tau of Pinocchio's model of model_spec (with
    `locked` joints locked at zero), at random parameters and states."""
    from pin_engine import random_parameters

    rng = np.random.default_rng(seed)
    values = random_parameters(model_spec, rng)
    params = reduced.linkage.parameters
    numbers = np.array([[values[p] for p in params]])
    family_raw = derive_raw(family_linkage(verdict.form, params))
    n = reduced.linkage.numlinks
    for _ in range(3):
        q, qd, qdd = rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        g = rng.normal(size=3)
        mass, tau = family_in_model(verdict.form, family_raw, q[None], qd[None], qdd[None], g[None], numbers)
        ref_mass, ref_tau = pinocchio_torques(model_spec, values, list(locked), q, qd, qdd, g)
        assert np.max(np.abs(tau[0] - ref_tau)) <= 1e-9 * max(1.0, np.max(np.abs(ref_tau)))
        assert np.max(np.abs(mass[0] - ref_mass)) <= 1e-9 * max(1.0, np.max(np.abs(ref_mass)))


@pytest.mark.parametrize("spec", family_specs()[::2], ids=lambda s: s.name)
def test_locked_links_with_mass_merge_as_pinocchio_says(spec: ChainSpec) -> None:
    """Two links appended on the last one and locked, keeping their mass: the family chain, with m_3 = m_3 +
    m_4 + m_5 and the merged COG and inertia substituted, has the torques of Pinocchio's model of the big
    linkage with those joints locked."""

    base = generic(spec, inertia=1)
    big = on_the_last_link(base, ("perp", "par"))
    extras = [big.numlinks - 1, big.numlinks]
    reduced = reduce_linkage(linkage_from_spec(big), {k: Fraction(0) for k in extras}, [])
    verdict = prove(reduced, ideal=False)
    assert verdict.reduces and verdict.exact and verdict.form.reframed.chain.parents == base.parents
    last = spec.numlinks
    assert sp.sstr(verdict.form.parameters[f"m_{last}"]) == f"m_{last} + m_{last + 1} + m_{last + 2}"
    assert_family_is_pinocchio(big, reduced, verdict, seed=11, locked=extras)


def test_what_a_body_on_the_base_does_not_show_is_not_held_against_the_family() -> None:
    """Link 1 turns about the fixed base axis: its COG along that axis and its products of inertia are no part
    of the dynamics. They are named as such, the model reduces without --ideal, the proof runs against the model
    itself, and Pinocchio's torques (with those quantities) are the family chain's. A COG off the line in y does
    show (through Izz and gravity) and still breaks it."""

    spec = parse_spec(
        "name: z\nlinks: [{cog: [xcog1, 0, zcog1]}, {relation: perp}, {relation: par}]\ninertia: full\n"
        "values: {Ixy2: 0, Ixz2: 0, Iyz2: 0, Ixy3: 0, Ixz3: 0, Iyz3: 0}\n",
        "z",
    )
    reduced = reduce_linkage(linkage_from_spec(spec), {}, [])
    verdict = prove(reduced, ideal=False)
    assert verdict.reduces and verdict.exact and not verdict.differing and not verdict.form.left_out
    assert verdict.form.unseen == [
        "link 1's COG sits zcog1 along the fixed axis it turns about",
        "link 1's inertia about its COG has products Ixy Ixy1, Ixz Ixz1, Iyz Iyz1 (it turns about a fixed axis)",
    ]
    assert_family_is_pinocchio(spec, reduced, verdict, seed=5)
    sideways = parse_spec("name: y\nlinks: [{cog: [xcog1, ycog1, 0]}, {relation: perp}, {relation: par}]\n", "y")
    broken = prove(reduce_linkage(linkage_from_spec(sideways), {}, []), ideal=False)
    assert not broken.reduces and broken.form.left_out == ["link 1's COG is off its link line by y ycog1"]


@pytest.mark.parametrize("seed", range(6))
def test_any_locks_merge_bodies_as_pinocchio_says(seed: int) -> None:
    """Random trees, random joints locked at random angles: the reduced model's equations are Pinocchio's
    with those joints locked there (whether or not a family chain comes out)."""
    import pinocchio as pin
    from pin_engine import random_parameters, random_trees

    tree = random_trees(seed=100 + seed, count=1, max_links=5, inertia="full", extended=True)[0]
    rng = np.random.default_rng(seed)
    if tree.numlinks < 3:
        tree = random_trees(seed=200 + seed, count=3, max_links=5, inertia="full", extended=True)[-1]
    locked = sorted(int(k) for k in rng.choice(range(2, tree.numlinks + 1), size=tree.numlinks // 2, replace=False))
    angles = {k: Fraction(int(rng.choice([0, 90, 30, -45]))) for k in locked}
    reduced = reduce_linkage(linkage_from_spec(tree), angles, [])
    values = random_parameters(tree, rng)
    from chaindyn_cli.check.independent import with_values

    values = with_values(tree, values)
    chain = build_model(tree, values)
    q_lock = pin.neutral(chain.model)
    for k, a in angles.items():
        q_lock[chain.model.joints[chain.model.getJointId(f"joint{k}")].idx_q] = math.radians(float(a))
    model = pin.buildReducedModel(chain.model, [chain.model.getJointId(f"joint{k}") for k in locked], q_lock)
    data = model.createData()
    raw = derive_raw(reduced.linkage)
    from chaindyn_cli.check.reduce import torques

    numbers = np.array([[values[p] for p in reduced.linkage.parameters]])
    n = reduced.linkage.numlinks
    order = [model.joints[model.getJointId(f"joint{k}")].idx_q for k in reduced.joints]
    for _ in range(2):
        q, qd, qdd = rng.uniform(-math.pi, math.pi, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        g = rng.normal(size=3)
        _, tau = torques(raw, q[None], qd[None], qdd[None], g[None], numbers)
        qp, vp, ap = (np.zeros(model.nq) for _ in range(3))
        qp[order], vp[order], ap[order] = q, qd, qdd
        model.gravity.linear = -g
        ref = pin.rnea(model, data, qp, vp, ap)[order]
        assert np.max(np.abs(tau[0] - ref)) <= 1e-9 * max(1.0, np.max(np.abs(ref))), tree.name


def test_a_tree_with_a_massless_branch_is_the_serial_chain_of_its_other_links() -> None:
    spec = parse_spec(
        "name: t\nlinks: [{}, {relation: perp}, {relation: par}, {relation: perpz, parent: 2}]\ninertia: 1\n", "t"
    )
    verdict = prove(reduce_linkage(linkage_from_spec(spec), {}, [4]), ideal=False)
    assert verdict.form.reframed.chain.name == "dneperppar3" and verdict.reduces and verdict.exact
    assert verdict.form.reframed.reduced.joints == (1, 2, 3)


DISGUISES = [(s, seed) for s in family_specs() for seed in (1, 2)]


@pytest.mark.parametrize(("spec", "seed"), DISGUISES, ids=[f"{s.name}-{seed}" for s, seed in DISGUISES])
def test_the_mapping_sees_through_offsets_flips_and_a_tilted_base(spec: ChainSpec, seed: int) -> None:
    """Each joint with a random quarter-turn zero-angle offset and a random turning direction: the same family
    chain comes back, theta_family = axis * theta + zero for every joint, and the proof is exact."""
    rng = np.random.default_rng(seed)
    base = generic(spec, inertia=1)
    links = []
    for link in base.links:
        links.append(replace(link, zero=Fraction(int(rng.choice([0, 90, 180, 270]))), axis=int(rng.choice([1, -1]))))
    disguised = replace(base, links=tuple(links))
    verdict = prove(reduce_linkage(linkage_from_spec(disguised), {}, []), ideal=False)
    rf = verdict.form.reframed
    assert rf.chain == family.identify(base.parents, base.relations)[0]
    assert verdict.reduces and verdict.exact and not verdict.differing, verdict.differing
    for link, frame in zip(disguised.links, rf.frames):
        assert frame.sign == link.axis
        if link.index > 1:
            assert frame.offset == link.zero % 360
    tilted = replace(disguised, links=(replace(disguised.links[0], relation="perp"), *disguised.links[1:]))
    verdict = prove(reduce_linkage(linkage_from_spec(tilted), {}, []), ideal=False)
    assert verdict.reduces and verdict.exact and verdict.form.reframed.chain == rf.chain


def test_an_offset_breaks_the_reduction_and_ideal_measures_it() -> None:
    spec = parse_spec("name: o\nlinks: [{}, {relation: perp, offset: d}, {relation: par}]\ninertia: 1\n", "o")
    reduced = reduce_linkage(linkage_from_spec(spec), {}, [])
    strict, ideal = prove(reduced, ideal=False), prove(reduced, ideal=True)
    assert not strict.reduces and ideal.reduces and ideal.exact
    assert strict.form.left_out == ["joint 2 sits d_2 along its own axis from where its parent's link arrives"]
    assert 0.01 < strict.neglected[0] and 0.01 < strict.neglected[1]


def test_what_changes_no_torque_anywhere_in_the_chain_is_not_held_against_the_family() -> None:
    """An all-parallel chain: offsets along the axes, COGs along them and every product of inertia change no
    torque (the link-1 rule, proven instead of known): named as such, the model reduces without --ideal, the
    proof runs against the model itself, and Pinocchio's torques (with those quantities) are the family
    chain's. A COG off the line across the axes, on a link with a child, does change them and still breaks it
    (a regression: anything the family has no place for made it 'does not reduce', 0 % of M and tau
    notwithstanding; on the last link, the family's x turns toward it)."""

    spec = parse_spec(
        "name: p\nlinks: [{}, {relation: par, offset: d, cog: [Lcog2, 0, zcog2]}, {relation: par}]\ninertia: full\n",
        "p",
    )
    reduced = reduce_linkage(linkage_from_spec(spec), {}, [])
    verdict = prove(reduced, ideal=False)
    assert verdict.reduces and verdict.exact and not verdict.differing and verdict.no_effect
    assert verdict.left_out == [] and verdict.without_effect == [
        "joint 2 sits d_2 along its own axis from where its parent's link arrives",
        "link 2's COG is off its link line by z zcog2",
        "link 2's inertia about its COG has products Ixy Ixy2, Ixz Ixz2, Iyz Iyz2",
        "link 3's inertia about its COG has products Ixy Ixy3, Ixz Ixz3, Iyz Iyz3",
    ]
    assert verdict.neglected == (0.0, 0.0)
    assert_family_is_pinocchio(spec, reduced, verdict, seed=7)
    across = parse_spec(
        "name: y\nlinks: [{}, {relation: par, offset: d, cog: [Lcog2, ycog2, 0]}, {relation: par}]\n", "y"
    )
    broken = prove(reduce_linkage(linkage_from_spec(across), {}, []), ideal=False)
    assert not broken.reduces and not broken.no_effect and broken.without_effect == []
    assert broken.left_out == [
        "joint 2 sits d_2 along its own axis from where its parent's link arrives",
        "link 2's COG is off its link line by y ycog2",
    ]
    assert min(broken.neglected) > 0.01


# -- the command, real robots, the user's own equations ------------------------------------------------


def run(args: list[str]) -> Result:
    return CliRunner().invoke(main, ["reduce", *args])


def robot(relative: str) -> Path:
    from test_urdf import ROBOTS

    if ROBOTS is None:
        missing("example-robot-data is not installed (test extras)")
    return ROBOTS / relative


@pytest.mark.parametrize(
    ("relative", "lock", "chain"),
    [
        ("ur_description/urdf/ur5_robot.urdf", "wrist_1_joint,wrist_2_joint,wrist_3_joint", "dneperzpar3"),
        ("so_arm_description/urdf/so101.urdf", "wrist_flex,wrist_roll,gripper", "dneperppar3"),
    ],
    ids=["ur5", "so101"],
)
def test_real_arms_with_the_wrist_locked(relative: str, lock: str, chain: str) -> None:
    path = robot(relative)
    strict = run([str(path), "--lock", lock])
    assert strict.exit_code == 1, strict.output
    assert f"does not reduce exactly to {chain}" in strict.output
    assert "along its own axis" in strict.output and "their size:" in strict.output
    ideal = run([str(path), "--lock", lock, "--ideal"])
    assert ideal.exit_code == 0, ideal.output
    assert f"reduces to {chain} " in ideal.output and "largest relative difference at random states" in ideal.output


def test_a_prismatic_torso_is_fixed_by_naming_the_joints_to_keep() -> None:
    """TIAGo's arm hangs from a prismatic torso: the import's hint says to name the joints to keep with
    --joints, which reduce takes as import does; the arm with its wrist locked then reduces."""
    path = robot("tiago_description/robots/tiago.urdf")
    refused = run([str(path), "--tip", "arm_7_link", "--ideal"])
    arm = ",".join(f"arm_{k}_joint" for k in range(1, 8))
    assert refused.exit_code == 2, refused.output
    assert refused.stderr.endswith(f"; to import without it, lock it: name the joints to keep with --joints {arm}\n")
    kept = run([str(path), "--joints", arm, "--lock", "4,5,6,7", "--ideal"])
    assert kept.exit_code == 0, kept.output
    assert "reduces to dneperpperz3 " in kept.output and "joint 1 (arm_1_joint) -> family joint 1" in kept.output
    both = run([str(path), "--joints", arm, "--tip", "arm_7_link"])
    assert both.exit_code == 2 and "give --joints or --tip, not both" in both.output


def test_angles_read_as_written_in_the_mapping_and_the_locks() -> None:
    """The UR5's shoulder turns by -90 deg from the family's zero (not 270), in the text and the JSON; a lock
    at 270 or -90 reads -90, one at -200 reads 160: angles in (-180, 180]."""
    path = robot("ur_description/urdf/ur5_robot.urdf")
    text = run([str(path), "--lock", "wrist_1_joint=270,wrist_2_joint=-200,wrist_3_joint", "--ideal"]).output
    assert "joint 4 (wrist_1_joint) at -90 deg, joint 5 (wrist_2_joint) at 160 deg, joint 6" in text, text
    plain = run([str(path), "--lock", "4,5,6", "--ideal"])
    assert "joint 2 (shoulder_lift_joint) -> family joint 2: theta_2 = theta - 90 deg\n" in plain.output
    assert "joint 1 (shoulder_pan_joint) -> family joint 1: theta_1 = theta + 90 deg\n" in plain.output
    report = json.loads(run([str(path), "--lock", "4,5,6", "--ideal", "--json"]).output)
    offsets = [joint["offset_degrees"] for joint in report["mapping"]]
    assert offsets[:2] == [90.0, -90.0], offsets


def locked_m4(tmp_path: Path, last_links: str, lock: str) -> tuple[Path, Result]:
    """A four-link spec (perp, then `last_links`) and reduce's report with `lock`: it does not reduce."""
    spec = tmp_path / "m4.yaml"
    spec.write_text(f"name: m4\nlinks: [{{}}, {{relation: perp}}, {last_links}]\ncog: 0.5\n")
    result = run([str(spec), "--lock", lock])
    assert result.exit_code == 1, result.output
    return spec, result


def test_a_lock_adds_to_the_zero_angle_exactly(tmp_path: Path) -> None:
    """A zero angle of 30 deg locked at 60 is a quarter turn: the link beyond is exactly perpendicular, so
    the family's link 2 turns toward joint 4 by atan(L_3/L_2) and is sqrt(L_2**2 + L_3**2) long, not by a
    1e-17 remainder of two rational rotations composed one by one."""
    _, result = locked_m4(tmp_path, "{relation: par, zero: 30}, {relation: par}", "3=60")
    assert "joint 2 -> family joint 2: theta_2 = theta + atan(L_3/L_2)\n" in result.output
    assert "L_2 = sqrt(L_2**2 + L_3**2)" in result.output and "breaks it" not in result.output
    assert "Izz2 = m_2*m_3*(L_2**2 + L_3**2)/(4*(m_2 + m_3))" in result.output
    assert not re.search(r"\d{12}", result.output)  # no long rationals anywhere


def test_a_lock_at_no_quarter_turn_reads_in_decimals(tmp_path: Path) -> None:
    """Locked at 30 deg, the tip's COG moves sin(30)/2 = 1/4 of L_4 off the link line (weighted by mass),
    and cos(30)/2 of it along: shown as 0.25 and 0.433012702, not as the 18-digit fractions of the rational
    rotation; the JSON keeps the exact fraction, within 1e-16 of sqrt(3)/4."""
    spec, result = locked_m4(tmp_path, "{relation: par}, {relation: par}", "4=30")
    assert "link 3's COG is off its link line by y 0.25*L_4*m_4/(m_3 + m_4)\n" in result.output
    assert "Lcog3 = (L_3*m_3/2 + L_3*m_4 + 0.433012702*L_4*m_4)/(m_3 + m_4)" in result.output
    assert not re.search(r"\d{12}", result.output)  # no long rationals anywhere
    exact = sp.sympify(json.loads(run([str(spec), "--lock", "4=30", "--json"]).output)["parameters"]["Lcog3"])
    along = exact.subs({"m_3": 0, "L_3": 0, "m_4": 1}) / sp.Symbol("L_4")
    assert along.is_Rational and abs(float(along) - math.sqrt(3) / 4) < 1e-16


def test_the_ideal_hint_comes_only_where_ideal_can_help(tmp_path: Path) -> None:
    """Terms the family has no place for and nothing else: --ideal leaves them out, and the report says so.
    A joint off its parent's link line breaks the reduction, which --ideal does not mend: no such hint (it
    was given, and --ideal then said "does not reduce" again)."""
    hint = "  with --ideal they are left out and the rest is checked\n"
    _, broken = locked_m4(tmp_path, "{relation: par}, {relation: par}", "3=30")
    assert "  breaks it: joint 4 is off its parent's link line" in broken.output and hint not in broken.output
    assert run([str(tmp_path / "m4.yaml"), "--lock", "3=30", "--ideal"]).exit_code == 1
    _, mendable = locked_m4(tmp_path, "{relation: par}, {relation: par}", "4=30")
    assert "breaks it" not in mendable.output and hint in mendable.output, mendable.output
    assert run([str(tmp_path / "m4.yaml"), "--lock", "4=30", "--ideal"]).exit_code == 0


def test_rotations_that_cancel_leave_no_rounding_in_the_text(tmp_path: Path) -> None:
    """Joints 4 and 5 locked at 45 deg each turn link 5 by a quarter turn in all: their rational rotations,
    each within 1e-16 rad, leave terms of order 1e-17 (8.8e-18*L_4*L_5*m_4*m_5) that exact rotations would
    cancel. The text shows the terms a reader can check, and none of the rounding."""
    _, result = locked_m4(tmp_path, "{relation: par}, {relation: perp}, {relation: perpz}", "4=45,5=45")
    assert "0.353553391*L_5*m_5/(m_3 + m_4 + m_5)" in result.output  # sin(45)/2 of L_5: kept
    assert not re.search(r"\de-1\d", result.output), result.output
    # a spec's own small numbers are no rounding: an inertia of 5e-16 merged into link 2, a mass of 3e-15
    small = tmp_path / "small.yaml"
    small.write_text(
        "name: small\nlinks: [{}, {relation: par}, {relation: par}]\ncog: 0.5\ninertia: 1\n"
        "values: {Izz3: 0.0000000000000005, m_3: 0.000000000000003}\n"
    )
    shown = run([str(small), "--lock", "3"]).output  # Izz2 over 1e15 m_2 + 3: Izz3 (m_2 + m_3) is m_2/2 + 1.5e-15
    assert "m_2/2 + 1.5e-15)/(1000000000000000*m_2 + 3)" in shown and "m_2 = m_2 + 3.0e-15" in shown, shown
    assert "m_2 = m_2 + 3.0e-15" in run([str(small), "--lock", "3=30", "--ideal"]).output


def test_a_models_own_equations_reduce_with_any_joint_locked_or_a_tip_massless(tmp_path: Path) -> None:
    """Locking a joint before the last merges bodies whose parameters keep the model's names (L_1 + L_2):
    the model's own equations, renumbered in their angles only, reduce to it; a massless tip link's joint
    moves no mass and drops out of the equations as it does from the model, with --family too. At any
    angle: a lock that is no quarter turn turns the model by rz's rational rotation, and the equations are
    locked at the angle it turns by, not the one asked for (a regression: at the angle asked for, 1e-17 away,
    or 1e-11 at 89.999999999 deg, which rz turns by 90 exactly, correct equations differed in G, M and C)."""
    planar = tmp_path / "g4.yaml"
    planar.write_text("name: g4\nlinks: [{}, {relation: par}, {relation: par}, {relation: par}]\n")
    arm = tmp_path / "a4.yaml"
    arm.write_text("name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    published = REPO / "specs" / "fourlink" / "dneperpparpar4.yaml"
    for spec in (planar, arm, published):
        (tmp_path / f"{spec.stem}.tex").write_text(render_chain(derive(load_spec(spec)), "tex"))
    cases = [
        (planar, ["--lock", "2"]),
        (arm, ["--lock", "3"]),
        (arm, ["--massless", "4"]),
        (planar, ["--lock", "2=30"]),
        (arm, ["--lock", "1=-17.5,3=123.456789"]),
        (arm, ["--lock", "2=89.999999999"]),
        (published, ["--lock", "1=30"]),
        (published, ["--lock", "3=45,4=200", "--massless", "4"]),
    ]
    for spec, options in cases:
        tex = tmp_path / f"{spec.stem}.tex"
        result = run([str(spec), "--equations", str(tex), *options])
        assert result.exit_code in (0, 1) and f"your equations ({tex}) reduce to it: every entry equal in meaning" in (
            result.output
        ), (options, result.output)
        assert (result.exit_code == 0) == result.output.splitlines()[1].startswith("reduces to "), result.output
    for options in (["--massless", "4"], ["--lock", "4=30", "--massless", "4"]):
        alone = run([str(tmp_path / "a4.tex"), "--family", "dneperppar3", *options])
        assert alone.exit_code == 0 and "equations of 4 links reduce to dneperppar3" in alone.output, alone.output


def test_a_point_mass_model_with_a_link_locked_onto_another_is_the_family_chain_with_inertia(tmp_path: Path) -> None:
    """Two point masses locked together are a body with moments of inertia: the verdict says the family chain
    has inertia: 1 (the published ones have point masses), in the text and the JSON; a massless tip needs
    none; a list of differing entries longer than twelve says how many more there are (equations held
    against another chain of their size: without a model, a locked link with its mass is bad input, as no
    family name holds the merged body, test_equations_alone_refuse_a_lock_no_family_name_holds)."""
    arm = tmp_path / "a4.yaml"
    arm.write_text("name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    locked = run([str(arm), "--lock", "4"])
    assert "reduces to dneperppar3 (⊥∥, one of the 18 published, with inertia: 1 for the moments of inertia of its" in (
        locked.output
    )
    assert json.loads(run([str(arm), "--lock", "4", "--json"]).output)["family"]["inertia"] == 1
    tip = run([str(arm), "--lock", "4", "--massless", "4"])
    assert "reduces to dneperppar3 (⊥∥, one of the 18 published)\n" in tip.output
    (tmp_path / "a4.tex").write_text(render_chain(derive(load_spec(arm)), "tex"))
    other = run([str(tmp_path / "a4.tex"), "--family", "dneplanar3", "--lock", "4", "--massless", "4"])
    assert other.exit_code == 1 and re.search(r"G_z\(2\) and \d+ more\n", other.output), other.output


def test_a_doctored_temporary_is_caught_through_the_display_that_uses_it(tmp_path: Path) -> None:
    """The check reads the matrices' % lines, in which the temporaries are substituted; a t_k whose own % line
    is changed contradicts the display of M that shows it, and that is named, with a model or without."""
    arm = tmp_path / "a4.yaml"
    arm.write_text("name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    lines = render_chain(derive(load_spec(arm)), "tex").splitlines()
    start = lines.index("\\[t_3=")
    text = next(k for k in range(start, len(lines)) if lines[k].startswith("% ") and "+" in lines[k])
    assert " + L_2*cos(theta_3)*" in lines[text]
    lines[text] = lines[text].replace(" + L_2*cos(theta_3)*", " - L_2*cos(theta_3)*", 1)
    doctored = tmp_path / "d.tex"
    doctored.write_text("\n".join(lines) + "\n")
    matrix = lines.index("\\[M=") + 1
    named = (  # M's display shows t_3, which now says something else than M's own % lines; so does t_3's
        f"M(3,2) (its display, line {matrix}), M(2,3) (its display, line {matrix}),"
        f" t_3 (its display, line {start + 1})\n"
    )
    with_model = run([str(arm), "--equations", str(doctored), "--lock", "4", "--massless", "4"])
    assert with_model.exit_code == 1 and f"differ from it in: {named}" in with_model.output, with_model.output
    # the model does reduce (exactly): the headline says so, and the line below that the equations do not
    assert with_model.output.splitlines()[1].startswith("reduces to dneperppar3 "), with_model.output
    assert "  proof: M, C, B and G equal exactly" in with_model.output
    as_json = json.loads(
        run([str(arm), "--equations", str(doctored), "--lock", "4", "--massless", "4", "--json"]).output
    )
    assert (as_json["reduces"], as_json["model_reduces"]) == (False, True)
    alone = run([str(doctored), "--family", "dneperppar3", "--lock", "4", "--massless", "4"])
    assert alone.exit_code == 1 and f"entries that differ in meaning: {named}" in alone.output, alone.output


def four_link_tex(tmp_path: Path) -> tuple[Path, Path]:
    """A 4-link spec (perp par par + a perpz link) and its own equations as chaindyn writes them."""
    text = "name: arm4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: perpz}]\ninertia: 1\n"
    spec_path = tmp_path / "arm4.yaml"
    spec_path.write_text(text + "meta: {datetime: 01-Jan-2026 00:00:00}\n")
    tex = tmp_path / "arm4.tex"
    tex.write_text(render_chain(derive(load_spec(spec_path)), "tex"))
    return spec_path, tex


def test_your_equations_reduce_and_a_doctored_one_is_named(tmp_path: Path) -> None:
    spec_path, tex = four_link_tex(tmp_path)
    alone = run([str(tex), "--family", "dneperppar3", "--lock", "4", "--massless", "4"])
    assert alone.exit_code == 0, alone.output
    assert "equations of 4 links reduce to dneperppar3" in alone.output
    with_model = run([str(spec_path), "--equations", str(tex), "--lock", "4", "--massless", "4"])
    assert with_model.exit_code == 0 and "reduce to it: every entry equal in meaning" in with_model.output
    # locked with its mass, the perpz link puts link 3's COG off the line: not the family chain, but the
    # equations still reduce to the reduced model's
    heavy = run([str(spec_path), "--equations", str(tex), "--lock", "4"])
    assert heavy.exit_code == 1 and "COG is off its link line" in heavy.output
    assert "reduce to it: every entry equal in meaning" in heavy.output
    # doctor the text expression of M(2,3): the first % line after \[M= is M(1,1); column-major
    lines = tex.read_text().split("\n")
    start = lines.index(r"\[M=")
    texts = [i for i in range(start, len(lines)) if lines[i].startswith("% ")][:16]
    target = texts[2 * 4 + 1]  # column 3, row 2
    lines[target] += " + L_2*m_2/1000"  # a term that survives the reduction (a doctored one that vanished
    tex.write_text("\n".join(lines))  # with theta_4 = 0 would be right not to be caught)
    doctored = run([str(tex), "--family", "dneperppar3", "--lock", "4", "--massless", "4"])
    assert doctored.exit_code == 1, doctored.output
    # the doctored % line also no longer says what the display of M shows: both are named
    assert f"entries that differ in meaning: M(2,3), M(2,3) (its display, line {start + 1})\n" in doctored.output
    checked = run([str(spec_path), "--equations", str(tex), "--lock", "4", "--massless", "4"])
    assert checked.exit_code == 1 and "differ from it in: M(2,3)" in checked.output


@pytest.mark.parametrize("lock", ["3=30", "3=89.999999999", "2=-17.5,3=123.456789"])
def test_a_doctored_entry_is_caught_at_a_lock_that_is_no_quarter_turn(lock: str, tmp_path: Path) -> None:
    """Locked at no quarter turn, the model's own equations reduce to it exactly (no tolerance: they are locked
    at the angle the model's rational rotation turns by), so a term a billionth of the entry it is added to is
    still caught and named, with the model and without (a lock of the massless tip the family chain ignores)."""
    spec_path, tex = four_link_tex(tmp_path)
    assert run([str(spec_path), "--equations", str(tex), "--lock", lock]).output.count("every entry equal") == 1
    lines = tex.read_text().split("\n")
    start = lines.index(r"\[M=")
    target = [i for i in range(start, len(lines)) if lines[i].startswith("% ")][2 * 4 + 1]  # M(2,3)
    lines[target] += " + L_2*m_2/1000000000"
    tex.write_text("\n".join(lines))
    checked = run([str(spec_path), "--equations", str(tex), "--lock", lock])
    assert checked.exit_code == 1 and "differ from it in: M(2,3)" in checked.output, checked.output
    alone = run([str(tex), "--family", "dneperppar3", "--lock", "4=30", "--massless", "4"])
    assert alone.exit_code == 1 and "entries that differ in meaning: M(2,3)" in alone.output, alone.output


def test_your_equations_in_a_robots_names_and_numbers_reduce(tmp_path: Path) -> None:
    """A model's own equations may use any name of its spec (an offset d_2, a COG vector, products of
    inertia) and, with values:, decimals our documents round to 15 digits: they reduce to it, as numbers do
    (the reader knew only the family's names, and decimals had to agree exactly), at any lock angle. A decimal
    changed in its ninth digit is still caught."""
    named = tmp_path / "named.yaml"
    named.write_text(
        "name: named\nlinks: [{}, {relation: perp, offset: d, cog: [xcog2, ycog2, zcog2]}, {relation: par}]\n"
        "inertia: full\n"
    )
    valued = tmp_path / "valued.yaml"
    valued.write_text(
        "name: valued\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n"
        "values: {L_1: 0.123456789012, m_1: 1.23456789012, Lcog2: 0.2987654321}\n"
    )
    for spec, lock in ((named, "3"), (valued, "4"), (named, "3=30"), (valued, "3=89.999999999")):
        tex = spec.with_suffix(".tex")
        tex.write_text(render_chain(derive(load_spec(spec)), "tex"))
        result = run([str(spec), "--equations", str(tex), "--lock", lock])
        assert "reduce to it: every entry equal in meaning" in result.output, result.output
    text = valued.with_suffix(".tex").read_text()
    number = re.search(r"^% .*?(\d\.\d{9,})", text, re.M)[1]  # type: ignore[index]
    doctored = f"{number[:-1]}{(int(number[-1]) + 5) % 10}"
    assert doctored != number and float(doctored) / float(number) - 1 < 1e-8
    valued.with_suffix(".tex").write_text(text.replace(number, doctored))
    result = run([str(valued), "--equations", str(valued.with_suffix(".tex")), "--lock", "4"])
    assert result.exit_code == 1 and "your equations (" in result.output and "differ from it in: " in result.output


BAD = [
    (["MODEL", "--lock", "9"], "--lock '9': no such joint (the model's: 1..3)"),
    (["MODEL", "--massless", "4"], "--massless '4': no such link (named by its joint) (the model's: 1..3)"),
    (["MODEL", "--equations", "absent.tex"], "absent.tex: cannot read the document: No such file or directory"),
    (["MODEL", "--lock", "2=right"], "--lock '2=right': the angle must be a number of degrees"),
    (["MODEL", "--massless", "2=90"], "--massless '2=90': a link has no angle"),
    (
        ["MODEL", "--lock", "1,2,3"],
        "MODEL: --lock '1,2,3': nothing is left to move: every joint is locked or carries no mass",
    ),
    (
        ["MODEL", "--lock", "1,2", "--massless", "3"],
        "MODEL: --lock '1,2', --massless '3': nothing is left to move: every joint is locked or carries no mass",
    ),
    (
        ["MASSLESS"],
        "MASSLESS: nothing is left to move: every joint is locked or carries no mass",
    ),
    (  # the joint below a branch locked: both branches stand on the base (a traceback, KeyError, before)
        ["HOOK", "--lock", "1"],
        "HOOK: --lock '1': joints 2, 4 are left on the base, each moving mass, and a chain of the family has one"
        " joint on its base (lock, or make massless, all but one of them)",
    ),
    (["MODEL", "--lock", "3="], "--lock '3=': the angle must be a number of degrees"),
    (["MODEL", "--lock", "3=1_0"], "--lock '3=1_0': the angle must be a number of degrees"),
    (["MODEL", "--lock", "3=1e400"], "--lock '3=1e400': the angle must be within +-36000 degrees"),
    (  # as a spec's zero: is no angle anyone means (1e-999 was taken)
        ["MODEL", "--lock", "3=1e-999"],
        "--lock '3=1e-999': the angle must be 0 or at least 1e-50 in size (the equations' products would"
        " underflow), got 1e-999",
    ),
    (  # 4300 digits stopped Python's int() with a traceback
        ["MODEL", "--lock", "3=0." + "7" * 4400],
        f"--lock '3=0.{'7' * 4400}': the angle must have at most 30 significant digits (a double holds 17), got 4400",
    ),
    (["MODEL", "--lock", "1" * 4400], f"--lock '{'1' * 4400}': no such joint (the model's: 1..3)"),  # int() raised
    (["MODEL", "--lock", "\u00b2"], "--lock '\u00b2': no such joint (the model's: 1..3)"),  # a digit to isdigit()
    (["MODEL", "--lock", ""], "--lock '': names no joint (leave --lock out for none)"),
    (["MODEL", "--massless", ",,"], "--massless ',,': names no link (leave --massless out for none)"),
    (["MODEL", "--massless", "=2"], "--massless '=2': no link is named before '='"),
    (["MODEL", "--lock", "3,3=90"], "--lock '3=90': joint 3 is named twice"),
    (["MODEL", "--massless", "2=", "--lock", "3"], "--massless '2=': a link has no angle"),
    (["MODEL", "--joints", "a,b"], "--joints is for URDF models"),
    (
        ["samples.csv"],
        "samples.csv: a model is a spec (.yaml) or a URDF (.urdf), and one without a suffix (a pipe) a URDF where it"
        " starts with '<', else a spec; equations (.tex) go with --equations, or alone with --family NAME",
    ),
    (["MODEL", "--tip", "a"], "--tip is for URDF models"),
    (
        ["MODEL", "--family", "dneperppar4"],
        "--family 'dneperppar4': not a family chain of 3 links (did you mean dneperppar3?)",
    ),
    (
        ["MODEL", "--lock", "3", "--family", "nonsense"],
        "--family 'nonsense': not a family chain of 2 links; they are dnepar2, dneperp2, dneperz2",
    ),
    (  # a chain of another size: named as such, not 'did you mean dneplanar3?'
        ["EQUATIONS", "--family", "dnepar2", "--lock", "4"],
        "--family 'dnepar2': a family chain of 2 links; these reduce to 3",
    ),
    (  # equations alone, every joint locked or massless: as a model's (they said "these reduce to 0")
        ["EQUATIONS", "--family", "dneperppar3", "--lock", "1,2,3,4"],
        "EQUATIONS: --lock '1,2,3,4': nothing is left to move: every joint is locked or carries no mass",
    ),
    (
        ["EQUATIONS", "--family", "dneperppar3", "--lock", "1", "--massless", "2,3,4"],
        "EQUATIONS: --lock '1', --massless '2,3,4': nothing is left to move: every joint is locked or carries no mass",
    ),
    (
        ["EQUATIONS", "--family", "x4", "--lock", "4"],
        "--family 'x4': not a family chain of 3 links; they are dneparperp3, dneparperz3, dneperppar3, "
        "dneperpperp3, dneperpperz3, dneperzpar3, dneperzperp3, dneperzperz3, dneplanar3, dnebrparperp3, "
        "dnebrparperz3, dnebrperpperp3, dnebrperpperz3, dnebrperzperz3, dnetypeA3",
    ),
]


@pytest.mark.parametrize(("args", "message"), BAD, ids=[m.split(":")[0] + f"-{k}" for k, (_, m) in enumerate(BAD)])
def test_bad_input(args: list[str], message: str, tmp_path: Path) -> None:
    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    four = tmp_path / "four.yaml"  # EQUATIONS: a four-link chain's published-layout .tex
    four.write_text("name: four\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    if "EQUATIONS" in args:
        assert CliRunner().invoke(main, ["derive", str(four), "--format", "tex", "--out", str(tmp_path)]).exit_code == 0
    massless = tmp_path / "massless.yaml"  # MASSLESS: a model whose links carry no mass
    massless.write_text("name: massless\nlinks: [{}, {relation: par}]\nvalues: {m_1: 0, m_2: 0}\n")
    hook = tmp_path / "hook.yaml"  # HOOK: link 1 carries two branches, joints 2 (with 3 on it) and 4
    hook.write_text("name: hook\nlinks: [{}, {relation: perp}, {relation: perp}, {relation: par, parent: 1}]\n")
    paths = {"MODEL": str(spec), "EQUATIONS": str(tmp_path / "four.tex"), "MASSLESS": str(massless), "HOOK": str(hook)}
    result = run([paths.get(a, a) for a in args])
    for placeholder, path in paths.items():  # a message names the file where it begins with its placeholder
        message = re.sub(rf"^{placeholder}:", f"{path}:", message)
    assert result.exit_code == 2 and result.stderr == f"chaindyn: error: {message}\n"


def test_rotor_inertias_are_what_the_family_has_no_place_for(tmp_path: Path) -> None:
    """armature: 1: without --ideal the rotors break the reduction, named with their size; with --ideal they
    are left out and the rest reduces exactly; a locked joint's rotor stands still and is gone, and a
    massless link takes its joint's rotor with it."""
    spec = tmp_path / "r.yaml"
    spec.write_text("name: r\nlinks: [{}, {relation: perpz}, {relation: par}]\ncog: 0.5\narmature: 1\n")
    plain = run([str(spec)])
    assert plain.exit_code == 1, plain.output
    assert "does not reduce exactly to dneperzpar3" in plain.output
    for i in (1, 2, 3):
        assert f"the family has no place for: joint {i}'s drive has a rotor inertia Ia_{i}" in plain.output
    size = next(line for line in plain.output.splitlines() if line.startswith("  their size: "))
    assert float(size.split()[2]) > 0
    ideal = run([str(spec), "--ideal"])
    assert ideal.exit_code == 0, ideal.output
    assert "reduces to dneperzpar3" in ideal.output and "M, C, B and G equal exactly" in ideal.output
    assert "left out by --ideal: joint 3's drive has a rotor inertia Ia_3" in ideal.output
    locked = run([str(spec), "--lock", "3", "--ideal"])
    assert locked.exit_code == 0 and "reduces to dneperz2" in locked.output and "Ia_3" not in locked.output
    light = run([str(spec), "--massless", "3", "--ideal"])
    assert light.exit_code == 0 and "reduces to dneperz2" in light.output and "Ia_3" not in light.output


def test_equations_alone_need_the_family(tmp_path: Path) -> None:
    _, tex = four_link_tex(tmp_path)
    result = run([str(tex)])
    assert result.exit_code == 2 and "--family NAME" in result.output


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--equations", "other.tex"], "--equations"),  # it was never read, and the run passed
        (["--tip", "x", "--joints", "a"], "--tip, --joints"),
        (["--ideal", "--max-links", "5"], "--ideal, --max-links"),
        (["--no-limit"], "--no-limit"),
    ],
)
def test_equations_alone_refuse_the_options_of_a_model(tmp_path: Path, extra: list[str], named: str) -> None:
    _, tex = four_link_tex(tmp_path)
    result = run([str(tex), "--family", "dneperppar3", "--lock", "4", "--massless", "4", *extra])
    assert result.exit_code == 2
    assert result.stderr == (
        f"chaindyn: error: {named}: for a model (a spec or URDF); equations alone (.tex) take --family, --lock,"
        " --massless and --json (see main reduce --help)\n"  # main: CliRunner's name for the program
    )


#: Equations alone whose locks leave a chain no family name holds: (document in output/fourlink, --family,
#: options, the problem after "FILE: "). A published fork says `parents: [0 1 2 2]`: link 4 is on link 2.
MODEL_HINT = "give the model (reduce MODEL --equations FILE)"
UNNAMED = [
    (
        "dneperpparpar4",
        "dneperppar3",
        ["--lock", "4"],
        "--lock 4: link 4 keeps its mass, which merges into link 3; without a model the check cannot name m_3 + m_4:"
        " give --massless 4, or the model (reduce MODEL --equations FILE)",
    ),
    (
        "dneperpparpar4",
        "dneperp2",
        ["--lock", "3,4"],
        "--lock 3,4: links 3, 4 keep their mass, which merges into link 2; without a model the check cannot name"
        " m_2 + m_3 + m_4: give --massless 3,4, or the model (reduce MODEL --equations FILE)",
    ),
    (
        "dneperpparpar4",
        "dneperp2",
        ["--lock", "3,4", "--massless", "3"],
        "--lock 4: link 4 keeps its mass, which merges into link 2; without a model the check cannot name m_2 + m_4:"
        " give --massless 4, or the model (reduce MODEL --equations FILE)",
    ),
    (
        "dneperpparpar4",
        "dnepar2",
        ["--lock", "1,4", "--massless", "4"],
        "--lock 1: joint 1 is locked before joint 2, which moves: link 1 becomes part of the base, and the family's"
        " base frame (z along joint 2's axis) and gravity's axes turn with it; without a model the check cannot"
        f" name that frame: {MODEL_HINT}",
    ),
    (
        "dneperpparpar4",
        "dneplanar3",
        ["--lock", "1", "--massless", "1"],  # massless or not, the base frame is link 1's
        "--lock 1: joint 1 is locked before joint 2, which moves: link 1 becomes part of the base, and the family's"
        " base frame (z along joint 2's axis) and gravity's axes turn with it; without a model the check cannot"
        f" name that frame: {MODEL_HINT}",
    ),
    (
        "dneperpparpar4",
        "dneperppar3",
        ["--lock", "3", "--massless", "3"],  # massless, link 3 still sets where joint 4 is on link 2
        "--lock 3: joint 3 is locked between joints 2 and 4, which move: link 3 merges into link 2, which carries"
        f" joint 4 where link 3 put it; without a model the check cannot name that merged link: {MODEL_HINT}",
    ),
    (  # the fork's link 4 is on link 2: its mass merges there, not into link 3
        "dneforkparparpar4",
        "dneplanar3",
        ["--lock", "4"],
        "--lock 4: link 4 keeps its mass, which merges into link 2; without a model the check cannot name m_2 + m_4:"
        " give --massless 4, or the model (reduce MODEL --equations FILE)",
    ),
    (
        "dneforkparparperp4",
        "dneparperp3",
        ["--lock", "3"],
        "--lock 3: link 3 keeps its mass, which merges into link 2; without a model the check cannot name m_2 + m_3:"
        " give --massless 3, or the model (reduce MODEL --equations FILE)",
    ),
    (  # without its parents line the fork is taken as a serial chain: joint 4 on link 3, so refused
        "dneforkparparperp4-serial",
        "dneparperp3",
        ["--lock", "3", "--massless", "3"],
        "--lock 3: joint 3 is locked between joints 2 and 4, which move: link 3 merges into link 2, which carries"
        f" joint 4 where link 3 put it; without a model the check cannot name that merged link: {MODEL_HINT}",
    ),
]


def published_tex(tmp_path: Path, name: str) -> Path:
    """A copy of a committed four-link document; `-serial`: with its `parents:` line taken out."""
    stem = name.removesuffix("-serial")
    text = (REPO / "output" / "fourlink" / f"{stem}.tex").read_text()
    if name.endswith("-serial"):
        assert "     parents: [0 1 2 2]\n" in text
        text = text.replace("     parents: [0 1 2 2]\n", "")
    tex = tmp_path / f"{name}.tex"
    tex.write_text(text)
    return tex


@pytest.mark.parametrize(
    ("document", "family_name", "options", "problem"), UNNAMED, ids=[" ".join(c[2]) + " " + c[0] for c in UNNAMED]
)
def test_equations_alone_refuse_a_lock_no_family_name_holds(
    tmp_path: Path, document: str, family_name: str, options: list[str], problem: str
) -> None:
    """A locked link that keeps its mass merges into the moving one below it (m_3 + m_4, its COG and inertia
    moved); a lock below a moving joint merges two links' geometry, or makes a link part of the base and turns
    the family's base frame and gravity's axes: no family name holds any of these, and honest equations (our
    own documents here, which the model says reduce) were said to "differ in meaning", exit 1. Bad input."""
    tex = published_tex(tmp_path, document)
    result = run([str(tex), "--family", family_name, *options])
    assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {tex}: {problem}\n"), result.output


#: Locks and massless links the check without a model holds by name: (document, --family, options).
NAMED = [
    ("dneperpparpar4", "dneperppar3", ["--lock", "4=30", "--massless", "4"]),  # a massless tip, at any angle
    ("dneperpparpar4", "dneperp2", ["--lock", "3,4", "--massless", "3,4"]),
    ("dneperpparpar4", "dneperp2", ["--lock", "3", "--massless", "3,4"]),  # joint 4 moves no mass: dropped
    ("dneperpparpar4", "dneperpparpar4", ["--massless", "2"]),  # link 2 massless, joint 2 moves links 3, 4
    ("dneperpparpar4", "dneperppar3", ["--massless", "2,4"]),
    ("dneforkparparperp4", "dneparperp3", ["--lock", "3", "--massless", "3"]),  # a fork's tip: link 4 is on 2
    ("dneforkparparpar4", "dneplanar3", ["--lock", "4=30", "--massless", "4"]),
]


@pytest.mark.parametrize(
    ("document", "family_name", "options"), NAMED, ids=[" ".join(c[2]) + " " + c[0] for c in NAMED]
)
def test_equations_alone_hold_massless_locks_by_name(
    tmp_path: Path, document: str, family_name: str, options: list[str]
) -> None:
    """Where every locked link is massless with no moving joint beyond it, the renumbered names are the family
    chain's (a massless link that still moves others is the family's link with no mass): our own equations
    reduce, exit 0; a term added to M(1,1) that survives the reduction is named, exit 1 (a massless link 2
    whose joint still moved links 3 and 4 was said to differ: the family chain kept m_2)."""
    tex = published_tex(tmp_path, document)
    honest = run([str(tex), "--family", family_name, *options])
    assert (honest.exit_code, honest.output) == (
        0,
        f"{tex}: equations of 4 links reduce to {family_name}\n",
    ), honest.stderr
    text, _ = edited(tex.read_text(), "M", 0, " + L_1*m_1/1000")
    tex.write_text(text)
    doctored = run([str(tex), "--family", family_name, *options])
    display = text.split("\n").index("\\[M=") + 1  # M's display now says another thing than its % line
    assert (doctored.exit_code, doctored.output.splitlines()[1:]) == (
        1,
        [f"  entries that differ in meaning: M(1,1), M(1,1) (its display, line {display})"],
    ), doctored.output


def test_json(tmp_path: Path) -> None:
    import json

    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    result = run([str(spec), "--lock", "4", "--massless", "4", "--json"])
    document = json.loads(result.output)
    assert result.exit_code == 0 and document["reduces"] and document["family"]["name"] == "dneperppar3"
    assert [m["family_joint"] for m in document["mapping"]] == [1, 2, 3] and document["proof"]["exact"]
    assert random_values and symbols  # (used by the helpers above)


MERGED = ", with inertia: 1 for the moments of inertia of its merged bodies"
PAR2OFF = "name: par2off\nlinks: [{}, {relation: par, offset: d, cog: [Lcog2, 0, zcog2]}]\n"
EXACTLY = "proven exactly (canonical trigonometric polynomials)"
NO_EFFECT = [
    (
        "par2off",
        PAR2OFF + "values: {L_1: 0.5, Lcog1: 0.2, m_1: 1, d_2: 0.1, Lcog2: 0.3, zcog2: 0.05, m_2: 2}\n",
        [],
        "dnepar2 (∥, one of the 18 published)",
        [
            "joint 2 sits 0.1 along its own axis from where its parent's link arrives",
            "link 2's COG is off its link line by z 0.05",
        ],
        EXACTLY,
    ),
    (
        "par2off-symbolic",
        PAR2OFF,
        [],
        "dnepar2 (∥, one of the 18 published)",
        [
            "joint 2 sits d_2 along its own axis from where its parent's link arrives",
            "link 2's COG is off its link line by z zcog2",
        ],
        EXACTLY,
    ),
    (
        "ur5-shoulder-and-wrist-locked",
        "ur_description/urdf/ur5_robot.urdf",
        ["--lock", "1,5,6"],
        "dneplanar3 (∥∥, one of the 18 published" + MERGED + ")",
        [
            "joint 3 sits -0.1197 along its own axis from where its parent's link arrives",
            "joint 4 sits 0.093 along its own axis from where its parent's link arrives",
            "link 4's COG is off its link line by z -0.0431726",
            "link 4's inertia about its COG has products Ixz -0.000767814",
        ],
        EXACTLY,
    ),
    (
        "ur5-wrist-locked-at-30",
        "ur_description/urdf/ur5_robot.urdf",
        ["--lock", "1,4=30,5,6"],
        "dnepar2 (∥, one of the 18 published" + MERGED + ")",
        [
            "joint 3 sits -0.1197 along its own axis from where its parent's link arrives",
            "link 3's COG is off its link line by z 0.0266975",
            "link 3's inertia about its COG has products Ixy -0.0994786, Ixz -0.00805973, Iyz -0.000943162",
        ],
        "(largest relative difference at random states: ",
    ),
]


@pytest.mark.parametrize(("model", "text", "args", "chain", "items", "proof"), NO_EFFECT, ids=[c[0] for c in NO_EFFECT])
def test_what_the_family_has_no_place_for_but_changes_no_torque_reduces(
    model: str, text: str, args: list[str], chain: str, items: list[str], proof: str, tmp_path: Path
) -> None:
    """Offsets along parallel axes, a COG along them, products of inertia in an all-parallel chain: the family
    has no place for them, but M, C, B and G are the same without them. The model reduces (exit 0, with or
    without --ideal), each is named as of no effect on the dynamics, and the JSON says the same (a regression:
    'does not reduce exactly', exit 1, with their size 0 %)."""
    if text.endswith(".urdf"):
        path = robot(text)
    else:
        path = tmp_path / f"{model}.yaml"
        path.write_text(text)
    for ideal in ([], ["--ideal"]):
        result = run([str(path), *args, *ideal])
        assert result.exit_code == 0, result.output
        lines = result.output.splitlines()
        assert lines[1] == f"reduces to {chain}"
        assert [line for line in lines if "no effect on the dynamics" in line] == [
            f"  no effect on the dynamics: {item}" for item in items
        ]
        said = lines[-1]
        assert said.startswith(
            "  the family has no place for them, but the model's M, C, B and G are the same with or without them"
        )
        assert proof in said
        if proof.startswith("(largest relative difference"):  # numerically: the difference is a rounding's
            assert float(said.split(proof)[1].rstrip(")")) < 1e-9, said
        assert not any(
            line.startswith(("  the family has no place for:", "  left out by", "  their size")) for line in lines
        )
        document = json.loads(run([str(path), *args, *ideal, "--json"]).output)
        assert (document["reduces"], document["left_out"], document["no_effect"]) == (True, [], items)


def test_what_the_family_has_no_place_for_and_changes_torques_still_breaks_it(tmp_path: Path) -> None:
    """A COG off the link line across a parallel axis (on a link with a child: a last link's x turns toward
    its COG) changes the torques: 'does not reduce exactly', exit 1, its size named, as before; --ideal
    leaves it out and reduces."""
    path = tmp_path / "y.yaml"
    path.write_text("name: y\nlinks: [{}, {relation: par, offset: d, cog: [Lcog2, ycog2, 0]}, {relation: par}]\n")
    result = run([str(path)])
    assert result.exit_code == 1, result.output
    lines = result.output.splitlines()
    assert lines[1] == "does not reduce exactly to dneplanar3 (∥∥, one of the 18 published)"
    assert "  the family has no place for: link 2's COG is off its link line by y ycog2" in lines
    assert "no effect on the dynamics" not in result.output
    size = next(line for line in lines if line.startswith("  their size: "))
    assert float(size.split()[2]) > 1
    document = json.loads(run([str(path), "--json"]).output)
    assert not document["reduces"] and document["no_effect"] == [] and len(document["left_out"]) == 2
    assert run([str(path), "--ideal"]).exit_code == 0


def test_the_size_of_what_ideal_leaves_out_is_of_the_models_m_and_tau(tmp_path: Path) -> None:
    """Link 2's mass is all off its link line, along its own axis, and joint 2 sits on joint 1's axis: the
    idealised chain has no M and no torque at all, so what --ideal leaves out is all of the model's M and tau,
    100 % of each (it was measured over the idealised chain's largest entry, 300 % of M here, and 112 % of
    M for the Panda with its last joint locked, where the robot's own is 56 %)."""
    path = tmp_path / "off.yaml"
    path.write_text(
        "name: offline\nlinks: [{}, {relation: perp, cog: [0, 0, 1]}]\ninertia: 0\n"
        "values: {L_1: 0, m_1: 0, m_2: 3, Lcog1: 0.2}\n"
    )
    result = run([str(path), "--ideal"])
    assert result.exit_code == 0, result.output
    assert "  left out by --ideal: link 2's COG is off its link line by z 1" in result.output
    assert (
        "  their size: 100 % of M and 100 % of tau (largest difference over the largest entry, at random states)"
        in (result.output)
    )


def test_a_size_beside_a_break_says_it_includes_the_break() -> None:
    """A symbolic chain locked at no quarter turn upstream keeps its offset as a break: the size printed for the
    COG the family has no place for then includes the break (it read 401 % for a COG 2.4 % off its line, and
    changed with the base joint's lock angle, which changes no M); the line and the JSON say so."""
    model = str(REPO / "specs/fourlink/dneperpparpar4.yaml")
    result = run([model, "--lock", "1=17.3,3=-45"])
    assert result.exit_code == 1, result.output
    lines = result.output.splitlines()
    assert any(line.startswith("  breaks it: ") for line in lines)
    assert any(line.startswith("  their size, with what breaks it: ") for line in lines), result.output
    document = json.loads(run([model, "--lock", "1=17.3,3=-45", "--json"]).output)
    assert document["breaks"] and document["neglected"]["with_breaks"] is True
    clean = json.loads(run([model, "--lock", "4", "--json"]).output)
    assert not clean["breaks"] and clean["neglected"]["with_breaks"] is False


ONE_JOINT = [
    ("SPEC", [], ""),
    ("ur_description/urdf/ur5_robot.urdf", ["--lock", "2,3,4,5,6"], MERGED),
    ("double_pendulum_description/urdf/double_pendulum.urdf", ["--massless", "2"], ", with inertia: 1"),
]


@pytest.mark.parametrize(("model", "args", "inertia"), ONE_JOINT, ids=["spec", "ur5-locked", "pendulum-massless"])
def test_one_joint_left_moving_is_the_family_chain_of_one_link(
    model: str, args: list[str], inertia: str, tmp_path: Path
) -> None:
    """One joint left moving (a one-link spec, a UR5 with all but its base joint locked, the double pendulum
    with its second link massless) is dne1, the chain `chaindyn family --links 1` lists: the report says so in
    text and JSON alike, exit 0 (a regression: "$$" built from no relations crashed the text)."""
    assert [c.name for c in family.family(1)] == ["dne1"]
    if model == "SPEC":
        path = tmp_path / "one.yaml"
        path.write_text("name: one\nlinks:\n  - {}\n")
    else:
        path = robot(model)
    text = run([str(path), *args])
    assert text.exit_code == 0, text.output
    lines = text.output.splitlines()
    assert lines[1] == f"reduces to dne1 (one joint, the family chain of one link{inertia})"
    assert lines[2].startswith("  joint 1") and " -> family joint 1: theta_1 = theta" in lines[2]
    if model == "SPEC":
        assert text.output == (
            f"{path}: 1 joint; locked: none; massless: none\n"
            "reduces to dne1 (one joint, the family chain of one link)\n"
            "  joint 1 -> family joint 1: theta_1 = theta\n"
            "  family base frame: x = model x, y = model y, z = model z\n"
            "  parameters: Lcog1 = Lcog1, m_1 = m_1\n"
            "  proof: M, C, B and G equal exactly (canonical trigonometric polynomials); largest relative difference"
            " at random states: 0\n"
        )
    document = json.loads(run([str(path), *args, "--json"]).output)
    assert document["reduces"] and document["family"] == {
        "name": "dne1",
        "links": 1,
        "parents": [0],
        "relations": [None],
        "inertia": 1 if inertia else 0,
    }
    assert [m["family_joint"] for m in document["mapping"]] == [1]


def test_a_model_that_is_another_chain_than_family_names_says_which_it_is() -> None:
    """--family dneperppar3 on the planar chain: the headline names the chain asked for and the one it is
    (whose mapping and proof follow), not the planar chain as if it had been asked for; the JSON says both."""
    spec = str(REPO / "specs" / "threelink" / "dneplanar3.yaml")
    result = run([spec, "--family", "dneperppar3"])
    assert result.exit_code == 1, result.output
    headline = "does not reduce to dneperppar3 (⊥∥, one of the 18 published): it is dneplanar3 (∥∥, one of the 18"
    assert result.output.splitlines()[1] == headline + " published)"
    assert "breaks it" not in result.output
    document = json.loads(run([spec, "--family", "dneperppar3", "--json"]).output)
    assert (document["reduces"], document["asked"], document["family"]["name"]) == (False, "dneperppar3", "dneplanar3")
    same = json.loads(run([spec, "--family", "dneplanar3", "--json"]).output)
    assert (same["reduces"], same["asked"], same["family"]["name"]) == (True, None, "dneplanar3")


TWO_LINK_URDF = (
    '<robot name="r">\n<link name="base"/>\n'
    + "".join(
        f'<link name="{n}"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>'
        f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>\n'
        for n in "ab"
    )
    + '<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0"/>'
    '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>\n'
    + '<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.5 0 0"/>'
    '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>\n</robot>\n'
)
TWO_LINK_SPEC = "name: two\nlinks: [{}, {relation: par}]\n"
SNIFFED = [
    ("urdf", TWO_LINK_URDF.encode(), False, "dnepar2 (∥, one of the 18 published, with inertia: 1)"),
    (
        "urdf-bom-and-declaration",
        b'\xef\xbb\xbf<?xml version="1.0"?>\n' + TWO_LINK_URDF.encode(),
        False,
        "dnepar2 (∥, one of the 18 published, with inertia: 1)",
    ),
    (
        "urdf-after-white-space",
        b"\n  " + TWO_LINK_URDF.encode(),
        False,
        "dnepar2 (∥, one of the 18 published, with inertia: 1)",
    ),
    ("urdf-through-a-pipe", TWO_LINK_URDF.encode(), True, "dnepar2 (∥, one of the 18 published, with inertia: 1)"),
    ("spec", TWO_LINK_SPEC.encode(), False, "dnepar2 (∥, one of the 18 published)"),
    ("spec-through-a-pipe", TWO_LINK_SPEC.encode(), True, "dnepar2 (∥, one of the 18 published)"),
]


def _feed(path: Path, data: bytes, pipe: bool) -> threading.Thread | None:
    """path holding data: a file, or a named pipe a thread writes into (read once, as <(...) is)."""
    if not pipe:
        path.write_bytes(data)
        return None
    os.mkfifo(path)

    def write() -> None:
        with path.open("wb") as handle:
            handle.write(data)

    thread = threading.Thread(target=write, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize(("case", "data", "pipe", "chain"), SNIFFED, ids=[c[0] for c in SNIFFED])
def test_a_model_without_a_suffix_is_read_as_what_it_holds(
    case: str, data: bytes, pipe: bool, chain: str, tmp_path: Path
) -> None:
    """`reduce <(xacro arm.xacro)`, or a file named without a suffix: a URDF where it starts with '<' (after a
    byte-order mark or white space), else a spec; a pipe is read once (a regression: refused as neither .yaml
    nor .urdf)."""
    path = tmp_path / "model"
    thread = _feed(path, data, pipe)
    result = run([str(path)])
    if thread is not None:
        thread.join(5)
    assert result.exit_code == 0, result.output
    assert result.output.splitlines()[:2] == [f"{path}: 2 joints; locked: none; massless: none", f"reduces to {chain}"]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"a" * ((1 << 20) + 1), "cannot read spec file: larger than 1 MiB (a spec is a few lines)"),
        (b"\xff\xfe", "cannot read spec file: not UTF-8 text (invalid start byte at byte 0)"),
        (b"<model/>", "1: the root element must be <robot>, got <model>"),
    ],
    ids=["spec-too-large", "spec-not-utf8", "xml-not-a-robot"],
)
def test_a_model_without_a_suffix_is_refused_as_what_it_holds_would_be(
    data: bytes, message: str, tmp_path: Path
) -> None:
    path = tmp_path / "model"
    thread = _feed(path, data, pipe=True)
    result = run([str(path)])
    if thread is not None:
        thread.join(5)
    separator = "" if message[0].isdigit() else " "
    assert result.exit_code == 2 and result.stderr == f"chaindyn: error: {path}:{separator}{message}\n"
    missing_file = run([str(tmp_path / "nothing")])
    assert missing_file.stderr == f"chaindyn: error: {tmp_path / 'nothing'}: cannot read: No such file or directory\n"
    device = run(["/dev/zero"])  # read without end: refused before a byte is read
    assert (
        device.stderr
        == "chaindyn: error: /dev/zero: cannot read: not a regular file or a pipe (a device or a socket)\n"
    )


def test_a_model_named_a_chain_of_another_size_says_which_it_is(tmp_path: Path) -> None:
    """--family dnepar2 on a four-link model whose tip is massless: dnepar2 is a family chain (of two links),
    the model is dneperppar3, and the report says so, exit 1, as for a chain of its own size (a regression:
    exit 2, 'not a family chain of 3 links (did you mean dneplanar3?)')."""
    spec = tmp_path / "pp4.yaml"
    spec.write_text("name: pp4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n")
    result = run([str(spec), "--massless", "4", "--family", "dnepar2"])
    assert result.exit_code == 1, result.output
    assert result.output.splitlines()[1] == (
        "does not reduce to dnepar2 (∥, one of the 18 published): it is dneperppar3 (⊥∥, one of the 18 published)"
    )
    document = json.loads(run([str(spec), "--massless", "4", "--family", "dnepar2", "--json"]).output)
    assert (document["reduces"], document["asked"], document["family"]["name"]) == (False, "dnepar2", "dneperppar3")
    typo = run([str(spec), "--massless", "4", "--family", "dneperppar"])
    assert typo.exit_code == 2
    assert (
        typo.stderr
        == "chaindyn: error: --family 'dneperppar': not a family chain of 3 links (did you mean dneperppar3?)\n"
    )


def test_a_seven_link_model_may_name_its_family_chain(tmp_path: Path) -> None:
    """--family is checked up front only where the family is listed in a blink (up to six links); a longer
    model names its chain all the same, and the proof decides (a regression of the up-front check)."""
    from chaindyn_cli.model import family

    chain = next(c for c in family.family(7) if c.name == "dneparparparparperpperz7")
    spec = tmp_path / "seven.yaml"
    spec.write_text(family.spec_text(chain, "01-Jan-2026 00:00:00"))
    named = run([str(spec), "--family", chain.name])
    assert named.exit_code == 0, named.output
    assert f"reduces to {chain.name}" in named.output
    other = run([str(spec), "--family", "dneparparparparperpperp7"])
    assert other.exit_code == 1, other.output
    headline = "does not reduce to dneparparparparperpperp7: it is dneparparparparperpperz7 (∥∥∥∥⊥⊥z, the family"
    assert other.output.splitlines()[1].startswith(headline), other.output
    document = json.loads(run([str(spec), "--family", "dneparparparparperpperp7", "--json"]).output)
    assert (document["reduces"], document["asked"]) == (False, "dneparparparparperpperp7")


def edited(text: str, name: str, k: int, suffix: str) -> tuple[str, int]:
    """The document with `suffix` appended to the k-th text expression (column-major, 0-based) of `name`, and
    that expression's line number."""
    lines = text.split("\n")
    start = lines.index(f"\\[{name}=")
    target = [i for i in range(start, len(lines)) if lines[i].startswith("% ")][k]
    lines[target] += suffix
    return "\n".join(lines), target + 1


#: (matrix, entry, appended text, extra arguments, the problem after "FILE: "; {line}: the edited line)
UNUSABLE = [
    ("M", 4, " + 1/0", [], "line {line}: M(2,2): undefined (division by zero)"),
    ("M", 4, " + 1/(L_1 - L_1)", [], "line {line}: M(2,2): undefined (division by zero)"),
    ("M", 3, " + 1e400", [], "line {line}: M(1,2): number 1e400 out of range (beyond what a double holds)"),
    ("M", 3, " + (L_1", [], "line {line}: M(1,2): unbalanced parentheses in text expression {text!r}"),
    (
        "M",
        0,
        " + 1/cos(theta_3)",
        ["--lock", "3=90"],
        "M(1,1): undefined (division by zero) once reduced (joints locked, links massless)",
    ),
    ("M", None, "", [], "no M matrix (expected M, G_x, G_y, G_z, C, B)"),
    ("B", None, "", [], "no B matrix (expected M, G_x, G_y, G_z, C, B)"),
]


@pytest.mark.parametrize("alone", [False, True], ids=["with-model", "alone"])
@pytest.mark.parametrize(
    ("name", "k", "suffix", "extra", "problem"), UNUSABLE, ids=[p.split(": ")[-1] + s for _, _, s, _, p in UNUSABLE]
)
def test_equations_that_cannot_be_checked_are_bad_input(
    tmp_path: Path, alone: bool, name: str, k: int | None, suffix: str, extra: list[str], problem: str
) -> None:
    """An entry without a value, or a matrix left out, would pass as "equal in meaning": exit 2, one line."""
    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    text = render_chain(derive(load_spec(spec)), "tex")
    if k is None:
        text, line = text.replace(f"\\[{name}=", f"\\[{name}x="), 0  # its text expressions now belong to Mx
    else:
        text, line = edited(text, name, k, suffix)
    tex = tmp_path / "mine.tex"
    tex.write_text(text)
    family_name = "dneperp2" if "--lock" in extra else "dneperppar3"
    args = [str(tex), "--family", family_name] if alone else [str(spec), "--equations", str(tex)]
    result = run([*args, *extra])
    expected = problem.format(line=line, text=text.split("\n")[line - 1][2:] if line else "")
    assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {tex}: {expected}\n"), result.output


def resized(text: str, name: str, rows: int, cols: int) -> tuple[str, int]:
    """The document with matrix `name` replaced by zeros of rows x cols, and the line its block starts on."""
    lines = text.split("\n")
    start = lines.index(f"\\[{name}=")
    end = lines.index("\\]", start) + 1
    while end < len(lines) and lines[end].startswith("% ") and not re.match(r"% \d+-\w+-\d{4} ", lines[end]):
        end += 1  # its text expressions, up to the next block's date
    body = "\\\\ ".join(" & ".join("0" for _ in range(cols)) for _ in range(rows))
    block = [f"\\[{name}=", f"\\begin{{bmatrix}} {body} \\end{{bmatrix}}", "\\]", *(["% 0"] * (rows * cols))]
    return "\n".join([*lines[:start], *block, *lines[end:]]), start + 1


#: (matrix, its rows and columns, or None: the header says 4 links; the problem after "FILE: line L: ")
MISSHAPEN = [
    ("M", 4, 4, "M: shape (4, 4), expected (3, 3) for 3 links"),
    ("G_x", 2, 1, "G_x: shape (2, 1), expected (3, 1) for 3 links"),
    ("G_x", 3, 2, "G_x: shape (3, 2), expected (3, 1) for 3 links"),
    ("C", 3, 2, "C: shape (3, 2), expected (3, 3) for 3 links"),
    ("B", 3, 2, "B: shape (3, 2), expected (3, 3) for 3 links"),
    ("M", None, None, "% nlinks=4, but no matrix has more than 3 rows (one per link)"),
]


@pytest.mark.parametrize("alone", [False, True], ids=["with-model", "alone"])
@pytest.mark.parametrize(("name", "rows", "cols", "problem"), MISSHAPEN, ids=[p for *_, p in MISSHAPEN])
def test_equations_of_the_wrong_size_are_bad_input(
    tmp_path: Path, alone: bool, name: str, rows: int | None, cols: int | None, problem: str
) -> None:
    """A matrix bigger than its links give passed where it overlapped ours, a smaller one crashed: exit 2."""
    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    text = render_chain(derive(load_spec(spec)), "tex")
    if rows is None:
        assert "% nlinks=3\n" in text
        text, line = text.replace("% nlinks=3\n", "% nlinks=4\n"), text.split("\n").index("% nlinks=3") + 1
    else:
        text, line = resized(text, name, rows, cols)
    tex = tmp_path / "mine.tex"
    tex.write_text(text)
    args = [str(tex), "--family", "dneperppar3"] if alone else [str(spec), "--equations", str(tex)]
    result = run(args)
    assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {tex}: line {line}: {problem}\n"), result.output


def test_a_division_by_zero_that_the_lock_removes_is_fine(tmp_path: Path) -> None:
    """1/cos(theta_3) is defined until joint 3 is locked at 90 deg; at 0 deg the entry is wrong, not undefined."""
    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    text, _ = edited(render_chain(derive(load_spec(spec)), "tex"), "M", 0, " + L_1*m_1/cos(theta_3)")
    tex = tmp_path / "mine.tex"
    tex.write_text(text)
    result = run([str(spec), "--equations", str(tex), "--lock", "3"])
    assert result.exit_code == 1 and "your equations" in result.output and "differ from it in: M(1,1)" in result.output


def test_joints_left_moving_are_limited_as_links_are_in_a_derivation(tmp_path: Path) -> None:
    """Each joint left moving multiplies the proof's time by 4-7: past --max-links, exit 2 before any work."""
    spec = tmp_path / "m.yaml"
    spec.write_text("name: m\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    refused = run([str(spec), "--max-links", "2"])
    assert (refused.exit_code, refused.stderr) == (
        2,
        f"chaindyn: error: {spec}: 3 joints left moving is more than the limit of 2; lock more with --lock,"
        " or --max-links 3 or --no-limit lifts it\n",
    )
    assert run([str(spec), "--max-links", "2", "--lock", "3"]).exit_code == 0
    assert run([str(spec), "--max-links", "2", "--no-limit"]).exit_code == 0


def test_a_long_model_locked_to_a_short_one_reduces(tmp_path: Path) -> None:
    """900 links with numbers, all but three locked: the merge walks the tree without recursion (it once
    overflowed); with symbols, merging more bodies into one than --max-links is refused before any work (its
    parameters grow as the fourth power of their number: 13 took half a minute, 27 hours)."""
    links = ["{}", *("{relation: par}" for _ in range(899))]
    values = ", ".join(f"L_{k}: 0.{k % 9 + 1}, Lcog{k}: 0.0{k % 9 + 1}, m_{k}: {k % 5 + 1}" for k in range(1, 901))
    spec = tmp_path / "long.yaml"
    spec.write_text(f"name: long\nlinks: [{', '.join(links)}]\nvalues: {{{values}}}\n")
    result = run([str(spec), "--lock", ",".join(str(k) for k in range(4, 901))])
    assert result.exit_code == 0, result.output
    assert "reduces to dneplanar3" in result.output
    symbolic = tmp_path / "symbolic.yaml"
    symbolic.write_text(f"name: symbolic\nlinks: [{', '.join(links[:12])}]\n")
    refused = run([str(symbolic), "--lock", ",".join(str(k) for k in range(4, 13))])
    assert (refused.exit_code, refused.stderr) == (
        2,
        f"chaindyn: error: {symbolic}: locking merges 10 bodies with symbols into link 3, more than the limit of 7;"
        " give their numbers under values:, or --max-links 10 or --no-limit lifts it\n",
    )
    assert run([str(symbolic), "--lock", ",".join(str(k) for k in range(4, 13)), "--max-links", "10"]).exit_code == 0


def test_ideal_warns_when_what_it_leaves_out_is_large(tmp_path: Path) -> None:
    """--ideal reduces by leaving things out; past 10 % of M or tau the report says the reduction is rough."""
    spec = tmp_path / "o.yaml"
    spec.write_text("name: o\nlinks: [{}, {relation: perp, offset: d}, {relation: par}]\ninertia: 1\n")
    ideal = run([str(spec), "--ideal", "--json"])
    document = json.loads(ideal.output)
    assert ideal.exit_code == 0 and document["reduces"]
    large = max(document["neglected"]["M"], document["neglected"]["tau"]) > 0.10
    assert document["neglected"]["large"] == large
    text = run([str(spec), "--ideal"]).output
    assert ("warning: that is more than 10 %" in text) == large
    # an offset ten times the link lengths is large whatever the random values
    far = tmp_path / "far.yaml"
    far.write_text(
        "name: far\nlinks: [{}, {relation: perp, offset: d}, {relation: par}]\ninertia: 1\n"
        "values: {d_2: 20, L_1: 1, L_2: 1, Lcog1: 0.5, Lcog2: 0.5, Lcog3: 0.5, m_1: 1, m_2: 1, m_3: 1}\n"
    )
    rough = run([str(far), "--ideal"])
    assert rough.exit_code == 0 and "warning: that is more than 10 %: the family chain is a rough" in rough.output


#: What --massless takes from link k: its mass, moments and products of inertia, and its joint's rotor.
_MASS_OF = (
    symbols.mass,
    symbols.armature,
    *(lambda k, axis=axis: symbols.inertia(axis, k) for axis in ("xx", "xy", "xz", "yy", "yz", "zz")),
)


def printed_mapping_against_the_model(
    path: Path, args: list[str], seed: int = 3, massless: bool = True
) -> tuple[dict, float, float]:
    """(reduce's JSON, |model - family| over the model's largest entry for M and for tau): the family chain
    built from what the report prints - its parents and relations, the mapping (sign, offset), the base frame
    and the parameters as expressions in the model's - against the model itself with its joints locked where
    the report says and its massless links without mass (it ignored --massless; `massless=False` keeps their
    masses), both as Pinocchio models, at random parameters and states (a reader's check, owing nothing to the
    proof's code)."""
    import pinocchio as pin
    from pin_engine import random_parameters

    document = json.loads(run([str(path), *args, "--json"]).output)
    model_spec = load_spec(path)
    rng = np.random.default_rng(seed)
    fam = document["family"]
    links = ", ".join(
        "{}" if parent == 0 else f"{{parent: {parent}, relation: {relation}}}"
        for parent, relation in zip(fam["parents"], fam["relations"])
    )
    family_spec = parse_spec(f"name: fam\nlinks: [{links}]\ncog: 0\ninertia: 1\n", "fam")
    base = np.array(sp.Matrix(sp.sympify(document["base"])).tolist(), dtype=float)
    moving = [m["joint"] - 1 for m in document["mapping"]]
    where = [m["family_joint"] - 1 for m in document["mapping"]]
    signs = np.array([m["sign"] for m in document["mapping"]], dtype=float)
    worst, largest = np.zeros(2), np.zeros(2)
    zeroed = {made(k) for k in document["massless"] for made in _MASS_OF} if massless else set()
    for _ in range(4):
        values = {s: 0.0 if s in zeroed else v for s, v in random_parameters(model_spec, rng).items()}
        by_name = {s.name: v for s, v in values.items()}
        offsets = np.array(  # in degrees, or in radians as an angle of the parameters (atan2 of them)
            [
                math.radians(m["offset_degrees"])
                if m["offset_radians"] is None
                else float(sp.sympify(m["offset_radians"]).subs(by_name))
                for m in document["mapping"]
            ]
        )
        family_values = {
            s: float(sp.sympify(document["parameters"].get(s.name, "0")).subs(by_name))
            for s in random_parameters(family_spec, rng)
        }
        model = build_model(model_spec, values)
        chain = build_model(family_spec, family_values)
        for _ in range(3):
            q = rng.uniform(-math.pi, math.pi, model_spec.numlinks)
            qd, qdd = np.zeros_like(q), np.zeros_like(q)
            for k, degrees in document["locked"].items():
                q[int(k) - 1] = math.radians(degrees)
            qd[moving], qdd[moving] = rng.uniform(-2, 2, len(moving)), rng.uniform(-2, 2, len(moving))
            g = rng.normal(size=3)
            fq, fqd, fqdd = (np.zeros(family_spec.numlinks) for _ in range(3))
            fq[where], fqd[where], fqdd[where] = signs * q[moving] + offsets, signs * qd[moving], signs * qdd[moving]
            model.model.gravity.linear, chain.model.gravity.linear = -g, -(base.T @ g)
            tau = np.array(pin.rnea(model.model, model.data, model._q(q), model._q(qd), model._q(qdd)))[model.order]
            family_tau = np.array(pin.rnea(chain.model, chain.data, chain._q(fq), chain._q(fqd), chain._q(fqdd)))
            mass = model.mass_matrix(q)[np.ix_(moving, moving)]
            family_mass = chain.mass_matrix(fq)[np.ix_(where, where)] * np.outer(signs, signs)
            pairs = ((mass, family_mass), (tau[moving], family_tau[chain.order][where] * signs))
            for k, (ours, theirs) in enumerate(pairs):
                worst[k] = max(worst[k], float(np.max(np.abs(ours - theirs))))
                largest[k] = max(largest[k], float(np.max(np.abs(ours))))
    return document, worst[0] / largest[0], worst[1] / largest[1]


MASSLESS_MAPPINGS = [
    (
        "tree-branch-massless",
        "name: t4\nlinks: [{}, {relation: perp}, {relation: par}, {parent: 2, relation: perpz}]\ngravity: all\n",
        ["--massless", "4"],
    ),
    (
        "arm-tip-massless",
        "name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: perp}]\ninertia: 1\ngravity: all\n",
        ["--massless", "4"],
    ),
    (
        "arm-middle-locked-tip-massless",
        "name: m4\nlinks: [{}, {relation: par}, {relation: par}, {relation: perp}]\ncog: 0\ngravity: all\n",
        ["--lock", "3=90", "--massless", "4"],
    ),
]


@pytest.mark.parametrize(("model", "text", "args"), MASSLESS_MAPPINGS, ids=[c[0] for c in MASSLESS_MAPPINGS])
def test_the_printed_mapping_of_a_model_with_massless_links_is_the_model(
    model: str, text: str, args: list[str], tmp_path: Path
) -> None:
    """With --massless, the family chain built from the printed mapping has the torques of the model whose
    massless links have no mass, inertia or rotor (the reader's check ignored --massless, so no test held a
    printed mapping of one against Pinocchio); the same model with its masses is not it."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert document["reduces"] and document["massless"], document
    assert max(mass, tau) < 1e-9, (mass, tau)
    _, mass, tau = printed_mapping_against_the_model(path, args, massless=False)  # the check sees the masses
    assert max(mass, tau) > 1e-3, (mass, tau)


FOUR_PLANAR = "name: p4\nlinks: [{}, {relation: par}, {relation: par}, {relation: par}]\n"
FOUR_ARM = "name: pp4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\ncog: 0\ngravity: all\n"
FOUR_OFFSET = (
    "name: o3\nlinks: [{offset: d}, {relation: par, offset: d}, {relation: par, offset: 0.2},"
    " {relation: perp, offset: d}]\ncog: 0\ngravity: all\n"
)
FIVE_PLANAR = "name: p5\nlinks: [{}, {relation: par}, {relation: par}, {relation: par}, {relation: par}]\ncog: 0\n"
OFF_THE_LINE = [
    ("planar-tip-locked-across", FOUR_PLANAR, ["--lock", "4=90"]),
    ("planar-tip-locked-across-ideal", FOUR_PLANAR, ["--lock", "4=90", "--ideal"]),
    ("arm-tip-locked-across-ideal", FOUR_ARM, ["--lock", "4=90", "--ideal"]),
    ("arm-tip-locked-at-30", FOUR_ARM, ["--lock", "4=30"]),
    ("offsets-tip-locked-across", FOUR_OFFSET, ["--lock", "4=90"]),
    ("planar-two-locked", FIVE_PLANAR, ["--lock", "4=90,5"]),
]


@pytest.mark.parametrize(("model", "text", "args"), OFF_THE_LINE, ids=[c[0] for c in OFF_THE_LINE])
def test_what_is_printed_is_what_was_proven_where_a_merged_cog_is_off_the_line(
    model: str, text: str, args: list[str], tmp_path: Path
) -> None:
    """A tip locked across its link leaves the merged COG off the line in symbols, as a fraction of them. The
    proof then runs on numbers for them, but in the frames of the mapping printed: substituted into the
    family chain, the printed mapping has the model's torques where the report says the model reduces (and
    what it calls of no effect is), and where something is left out its size is that of the difference
    between the model and the printed mapping (a regression: the proof re-framed the numbers, turning the
    last link toward its COG, proved a zero-angle offset of atan2(y, x) and printed 0, called the COG's y of
    no effect, and sized what was left out as 0 % where the printed mapping was 24 % off)."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    document, mass, tau = printed_mapping_against_the_model(path, args)
    if not document["left_out"]:  # nothing left out (what is named of no effect included): the model itself
        assert max(mass, tau) < 1e-9, (document["no_effect"], mass, tau)
    else:
        size = document["neglected"]
        assert max(mass, tau) > 1e-3
        assert max(size["M"], size["tau"]) > max(mass, tau) / 10, (size, mass, tau)
    assert document["reduces"] == ("--ideal" in args or not document["left_out"])


TURNED_BY_SYMBOLS = [
    (
        "child-at-x-y",
        "name: at\nlinks: [{}, {relation: par, at: [xa, ya, 0]}, {relation: par}]\n",
        [],
        ["theta_1 = theta + atan2(ya, xa)", "theta_2 = theta + atan2(-ya, xa)", "theta_3 = theta\n"],
    ),
    (
        "child-at-x-y-ideal",
        "name: at\nlinks: [{}, {relation: par, at: [xa, ya, 0]}, {relation: par}]\n",
        ["--ideal"],
        ["theta_1 = theta + atan2(ya, xa)", "L_1 = sqrt(xa**2 + ya**2), Lcog1 = Lcog1*xa/sqrt(xa**2 + ya**2)"],
    ),
    (
        "child-at-x-number-ideal",
        "name: at\nlinks: [{}, {relation: par, at: [xa, 0.3, 0]}, {relation: perp}]\n",
        ["--ideal"],
        ["theta_1 = theta + atan2(3, 10*xa)", "theta_2 = theta + atan2(-3, 10*xa)", "L_1 = sqrt(xa**2 + 9/100)"],
    ),
]


@pytest.mark.parametrize(("model", "text", "args", "printed"), TURNED_BY_SYMBOLS, ids=[c[0] for c in TURNED_BY_SYMBOLS])
def test_a_family_frame_turned_by_the_parameters_maps_with_that_angle(
    model: str, text: str, args: list[str], printed: list[str], tmp_path: Path
) -> None:
    """A child joint at [xa, ya, 0] on a parallel axis, in symbols: the family's link 1 turns toward it by
    atan2 of the parameters, and its length is the root of their squares. Link 1's COG then leaves its line
    (the model reduces with --ideal), and the printed mapping, evaluated at random parameters in Pinocchio,
    has the model's torques within what is left out, sized as the report sizes it (a regression: the offset
    was "along no axis of its frame", the mapping said L_1 = 0, and the proof line said "equal exactly"
    beside a difference of 72 %)."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    result = run([str(path), *args])
    for line in printed:
        assert line in result.output, result.output
    assert "numerically only (a zero-angle offset depends on the parameters; on numbers for them)" in result.output
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert not document["breaks"] and [s.split(" by ")[0] for s in document["left_out"]] == [
        "link 1's COG is off its link line"
    ]
    assert document["reduces"] == ("--ideal" in args) == (result.exit_code == 0)
    size = document["neglected"]
    assert max(size["M"], size["tau"]) > max(mass, tau) / 10 > 1e-4, (size, mass, tau)
    # with link 1's COG on the line the family leaves out nothing: the printed mapping has the model's torques
    on_line = tmp_path / f"{model}-on-line.yaml"
    on_line.write_text(
        text.replace("links: [{}", "links: [{cog: [xa, 0.3, 0]}" if "0.3" in text else "links: [{cog: [xa, ya, 0]}")
    )
    document, mass, tau = printed_mapping_against_the_model(on_line, [])
    assert document["reduces"] and not document["left_out"] and max(mass, tau) < 1e-9, (document["left_out"], mass, tau)


TURNED_CORNERS = [
    (  # the proof's draw of d is negative: framing the numbers afresh flipped link 2's x, which d keeps
        "a-length-drawn-negative",
        "name: t\nlinks: [{cog: [xa, ya, 0]}, {relation: par, at: [xa, ya, 0]}, {relation: perp, at: [d, 0, 0]}]\n",
        [],
    ),
    (
        "a-length-drawn-negative-ideal",
        "name: t\nlinks: [{}, {relation: par, at: [xa, ya, 0]}, {relation: perp, at: [xb, 0, 0]}]\n",
        ["--ideal"],
    ),
    (  # the merged COG's x part cancels its denominator, the y part keeps it: atan2 of their numerators was wrong
        "parts-over-different-denominators",
        "name: f\nlinks: [{}, {relation: par}, {relation: par, cog: 1}, {relation: par}]\n",
        ["--lock", "4=90"],
    ),
    (  # a zero of 30 deg, a family frame at a quarter turn from it: compared exactly, 'entries differ' at 0
        "a-zero-at-no-quarter-turn-under-a-family-frame-at-one",
        "name: t\nlinks: [{}, {relation: perp, zero: 30, cog: [0, 0, 0]}]\ninertia: 1\n",
        ["--ideal"],
    ),
]


@pytest.mark.parametrize(("model", "text", "args"), TURNED_CORNERS, ids=[c[0] for c in TURNED_CORNERS])
def test_turned_frames_in_their_corners_are_proven_as_printed(
    model: str, text: str, args: list[str], tmp_path: Path
) -> None:
    """Corners of a family frame turned by the parameters, and of a model's own turn under a family frame at
    a quarter turn: the model reduces (a regression: the first three raised 'the frames on numbers are not
    the symbolic model's', with a traceback; the last said 'does not reduce'), and the printed mapping has
    the model's torques in Pinocchio, or differs by what is left out, sized as the report sizes it."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    result = run([str(path), *args])
    assert result.exit_code == 0 and result.exception is None, result.output
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert document["reduces"] and not document["breaks"]
    if document["left_out"]:
        assert max(document["neglected"]["M"], document["neglected"]["tau"]) > max(mass, tau) / 10, document
    else:
        assert max(mass, tau) < 1e-9, (mass, tau)


LAST_COG_ACROSS = [
    ("cog-x-y", "name: cog\nlinks: [{}, {relation: par}, {relation: perp, cog: [xc, yc, 0]}]\n", [], "atan2(yc, xc)"),
    ("planar-tip-locked-across", FOUR_PLANAR, ["--lock", "4=90"], "atan(Lcog4*m_4/(L_3*m_4 + Lcog3*m_3))"),
]


@pytest.mark.parametrize(("model", "text", "args", "turn"), LAST_COG_ACROSS, ids=[c[0] for c in LAST_COG_ACROSS])
def test_a_last_links_cog_across_its_axis_in_symbols_turns_the_family_frame(
    model: str, text: str, args: list[str], turn: str, tmp_path: Path
) -> None:
    """A last link's COG at [xc, yc, 0], or a tip locked across its link (the merged COG a fraction of the
    parameters): the family's x turns toward the COG, as it does for numbers, and the model reduces, the
    printed mapping having the model's torques in Pinocchio (a regression: in symbols the COG was left off
    the line, and the model did not reduce where its numbers did)."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    result = run([str(path), *args])
    assert result.exit_code == 0 and f"theta_3 = theta + {turn}\n" in result.output, result.output
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert document["reduces"] and not document["left_out"] and max(mass, tau) < 1e-9, (document, mass, tau)


TURNED = (
    "name: z3\nlinks: [{zero: 30}, {relation: perp, zero: 45, axis: -1}, {relation: par, zero: -60},"
    " {relation: par, zero: 20}]\ncog: 0\ngravity: all\n"
)
ON_THE_LINE = [
    ("zeros-tip-locked-back-to-its-line", TURNED, ["--lock", "4=-20"], [30.0, 45.0, -60.0]),
    (
        "arm-zeros-tip-locked",
        "name: r4\nlinks: [{zero: 10}, {relation: perp, zero: 40}, {relation: par, zero: 25}, {relation: par}]\n"
        "cog: 0\n",
        ["--lock", "4"],
        [10.0, 40.0, 25.0],
    ),
]


@pytest.mark.parametrize(("model", "text", "args", "offsets"), ON_THE_LINE, ids=[c[0] for c in ON_THE_LINE])
def test_a_merged_cog_on_a_turned_link_line_is_on_it(
    model: str, text: str, args: list[str], offsets: list[float], tmp_path: Path
) -> None:
    """A tip locked in line with a link whose zero angle is no quarter turn: the merged COG, a fraction of the
    parameters, lies along the link's own x, and the last link's family x turns there (a zero-angle offset of
    the link's zero). The model reduces and the printed mapping has its torques (a regression: the COG's
    parts across the axes, fractions over denominators that differ by a number, were not seen to cancel, so
    it was off the line in two directions and the reduction broke, sized 0 % before that was fixed too)."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert document["reduces"] and not document["left_out"] and not document["no_effect"], document["left_out"]
    assert [m["offset_degrees"] for m in document["mapping"]] == pytest.approx(offsets, abs=1e-9)
    assert max(mass, tau) < 1e-9


LEANING = "name: t\nlinks: [{}, {relation: perpz}, {relation: perpz}]\n"
ON_A_LEANING_JOINT = [
    ("two-locks-at-no-quarter-turn", LEANING, ["--lock", "1=30,2=45"]),
    ("two-locks-at-no-quarter-turn-ideal", LEANING, ["--lock", "1=30,2=45", "--ideal"]),
    (
        "zero-angles-locked-at-0",
        "name: z\nlinks: [{zero: 30}, {relation: perpz, zero: 45}, {relation: perpz}]\n",
        ["--lock", "1,2"],
    ),
    (
        "a-chain-on-it",
        "name: t5\nlinks: [{}, {relation: perpz}, {relation: perpz}, {relation: par}, {relation: perp}]\ninertia: 1\n",
        ["--lock", "1=30,2=45,3=10"],
    ),
]


@pytest.mark.parametrize(("model", "text", "args"), ON_A_LEANING_JOINT, ids=[c[0] for c in ON_A_LEANING_JOINT])
def test_a_first_joint_leaning_toward_every_base_axis_has_a_base_frame_of_its_own(
    model: str, text: str, args: list[str], tmp_path: Path
) -> None:
    """Locks that lean the first joint left moving toward all three base axes leave no base axis across it to
    be the family's base x (a regression: StopIteration). The family's base frame is then the model's own
    frame of that joint, given in numbers: the model reduces, the proof is exact, and the family chain the
    report prints, with its mapping and base frame, has the locked model's torques in Pinocchio."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    result = run([str(path), *args])
    assert result.exit_code == 0, result.output
    assert "  family base frame: x = [" in result.output
    assert "  proof: M, C, B and G equal exactly (canonical trigonometric polynomials)" in result.output
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert max(mass, tau) < 1e-9, (mass, tau)
    assert document["reduces"] and document["proof"]["exact"], document
    assert all(sp.sympify(document["base"][k][2]) != 0 for k in range(3))  # z leans toward all three


def test_a_robots_wrist_leaning_toward_every_base_axis_reduces_as_pinocchio_says() -> None:
    """The UR5 with its shoulder turned 30 deg, its upper arm 45 deg and the elbow and first wrist joint
    locked: the second wrist joint leans toward all three base axes (a regression: StopIteration, with --json
    and --ideal too). The family chain printed, with its mapping, has the M and the torques of Pinocchio's UR5
    locked there, loaded from the URDF itself (the wrist's COGs are on its axes: gravity turns neither joint,
    and the base frame is held to the physics by the specs above)."""
    from test_urdf import PinRobot

    path = robot("ur_description/urdf/ur5_robot.urdf")
    args = ["--lock", "1=30,2=45,3,4"]
    for extra in ([], ["--ideal"]):
        text = run([str(path), *args, *extra])
        assert text.exit_code == 0 and "reduces to dneperz2 " in text.output, text.output
    document = json.loads(run([str(path), *args, "--json"]).output)
    assert document["reduces"] and document["proof"]["exact"]
    fam = document["family"]
    links = ", ".join(
        "{}" if p == 0 else f"{{parent: {p}, relation: {r}}}" for p, r in zip(fam["parents"], fam["relations"])
    )
    family_spec = parse_spec(f"name: fam\nlinks: [{links}]\ncog: 0\ninertia: 1\n", "fam")
    values = {
        s: float(sp.sympify(document["parameters"].get(s.name, "0"))) for s in linkage_from_spec(family_spec).parameters
    }
    chain = build_model(family_spec, values)
    base = np.array(sp.Matrix(sp.sympify(document["base"])).tolist(), dtype=float)
    names = document["joints"]
    ur5 = PinRobot(
        path.read_text(),
        tuple(names[m["joint"] - 1] for m in document["mapping"]),
        {names[int(k) - 1]: math.radians(a) for k, a in document["locked"].items()},
    )
    import pinocchio as pin

    where = [m["family_joint"] - 1 for m in document["mapping"]]
    signs = np.array([m["sign"] for m in document["mapping"]], dtype=float)
    offsets = np.radians([m["offset_degrees"] for m in document["mapping"]])
    rng = np.random.default_rng(5)
    for _ in range(4):
        q, qd, qdd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        g = rng.normal(size=3)
        ur5.model.gravity.linear = -g
        index = [joint.idx_v for joint in ur5.joints]
        accelerations = np.zeros(ur5.model.nv)
        accelerations[index] = qdd
        tau = pin.rnea(ur5.model, ur5.data, ur5.q(q), ur5.v(qd), accelerations)[index]
        mass = pin.crba(ur5.model, ur5.data, ur5.q(q))
        mass = (np.triu(mass) + np.triu(mass, 1).T)[np.ix_(index, index)]
        fq, fqd, fqdd = (np.zeros(2) for _ in range(3))
        fq[where], fqd[where], fqdd[where] = signs * q + offsets, signs * qd, signs * qdd
        chain.model.gravity.linear = -(base.T @ g)
        family_tau = np.array(pin.rnea(chain.model, chain.data, chain._q(fq), chain._q(fqd), chain._q(fqdd)))
        family_mass = chain.mass_matrix(fq)[np.ix_(where, where)] * np.outer(signs, signs)
        assert np.max(np.abs(family_tau[chain.order][where] * signs - tau)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))
        assert np.max(np.abs(family_mass - mass)) <= 1e-9 * max(1.0, np.max(np.abs(mass)))


ROTORS = "inertia: 1\narmature: 1\n"
BASE_ROTOR = [
    (
        "planar",
        "name: ar\nlinks: [{}, {relation: par}, {relation: par}]\n" + ROTORS + "values: {Ia_2: 0, Ia_3: 0}\n",
        [],
        {"Izz1": "Ia_1 + Izz1"},
        ["joint 1's rotor inertia Ia_1 is in Izz1: link 1 turns with that joint alone, about its fixed axis"],
        [],
    ),
    (
        "base-joint-locked",
        "name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n"
        + ROTORS
        + "values: {Ia_3: 0, Ia_4: 0}\n",
        ["--lock", "1"],
        {"Izz1": "Ia_2 + Izz2"},
        ["joint 2's rotor inertia Ia_2 is in Izz1: link 2 turns with that joint alone, about its fixed axis"],
        [],
    ),
    (  # joint 2's rotor turns with it, link 2 with joints 1 and 2: no Izz takes it
        "arm",
        "name: r2\nlinks: [{}, {relation: perp}, {relation: par}]\n" + ROTORS + "values: {Ia_3: 0}\n",
        [],
        {"Izz1": "Ia_1 + Izz1", "Izz2": "Izz2"},
        ["joint 1's rotor inertia Ia_1 is in Izz1: link 1 turns with that joint alone, about its fixed axis"],
        ["joint 2's drive has a rotor inertia Ia_2"],
    ),
    (  # a point mass has no Izz1 in the family chain
        "point-masses",
        "name: pm\nlinks: [{}, {relation: par}]\narmature: 1\nvalues: {Ia_2: 0}\n",
        [],
        {},
        [],
        ["joint 1's drive has a rotor inertia Ia_1"],
    ),
]


@pytest.mark.parametrize(
    ("model", "text", "args", "parameters", "folded", "left_out"), BASE_ROTOR, ids=[c[0] for c in BASE_ROTOR]
)
def test_the_base_joints_rotor_is_in_its_links_izz(
    model: str,
    text: str,
    args: list[str],
    parameters: dict[str, str],
    folded: list[str],
    left_out: list[str],
    tmp_path: Path,
) -> None:
    """The body of the joint on the base turns with that joint alone, about its fixed axis: the rotor's Ia qdd
    is the torque an Izz of that body adds, so Ia_1 is in the family chain's Izz1 exactly (as identify
    regroups it into ZZ_1R), and the model reduces with the rotor in the mapping; the proof is exact, and the
    family chain with the printed mapping has the torques of Pinocchio's model with its armature. Another
    joint's rotor, or a point mass's (no Izz to take it), is still what the family has no place for (a
    regression: every rotor was, and a planar arm with one rotor on its base did not reduce)."""
    path = tmp_path / f"{model}.yaml"
    path.write_text(text)
    document, mass, tau = printed_mapping_against_the_model(path, args)
    assert (document["folded"], document["left_out"]) == (folded, left_out)
    assert {name: document["parameters"][name] for name in parameters} == parameters
    assert document["reduces"] == (not left_out) and document["proof"]["exact"]
    if not left_out:
        assert max(mass, tau) < 1e-9 and document["proof"]["differing"] == []
        text_report = run([str(path), *args]).output
        assert all(f"  in the mapping: {item}\n" in text_report for item in folded), text_report


WITH_INERTIA = "name: i4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\ninertia: 1\n"
POINT_MASSES = "name: a4\nlinks: [{}, {relation: perp}, {relation: par}, {relation: par}]\n"
INERTIA_WORDS = [
    (
        "inertia-nothing-locked",
        WITH_INERTIA,
        ["--massless", "4"],
        "dneperppar3 (⊥∥, one of the 18 published, with inertia: 1)",
    ),
    (
        "inertia-locked-onto-the-base",
        WITH_INERTIA,
        ["--lock", "1"],
        "dneplanar3 (∥∥, one of the 18 published, with inertia: 1)",
    ),
    (
        "inertia-locked-onto-a-link",
        WITH_INERTIA,
        ["--lock", "4"],
        "dneperppar3 (⊥∥, one of the 18 published" + MERGED + ")",
    ),
    (
        "point-masses-locked-onto-a-link",
        POINT_MASSES,
        ["--lock", "4"],
        "dneperppar3 (⊥∥, one of the 18 published" + MERGED + ")",
    ),
    ("point-masses-locked-onto-the-base", POINT_MASSES, ["--lock", "1"], "dneplanar3 (∥∥, one of the 18 published)"),
    (
        "ur5-to-the-forearm",
        "ur_description/urdf/ur5_robot.urdf",
        ["--tip", "forearm_link"],
        "dneperzpar3 (⊥z∥, one of the 18 published, with inertia: 1)",
    ),
]


@pytest.mark.parametrize(("model", "text", "args", "chain"), INERTIA_WORDS, ids=[c[0] for c in INERTIA_WORDS])
def test_the_merged_bodies_are_named_only_where_bodies_were_merged(
    model: str, text: str, args: list[str], chain: str, tmp_path: Path
) -> None:
    """The family chain needs inertia: 1 where the mapping gives it moments of inertia; the report says they
    are those of merged bodies only where locking merged a body with mass into one that still moves (not for
    a model with inertias of its own and nothing merged, nor for bodies locked onto the base, which move
    nothing). A regression: the UR5 to its forearm and an arm with inertia: 1 and nothing locked were said
    to have merged bodies."""
    if text.endswith(".urdf"):
        path = robot(text)
    else:
        path = tmp_path / f"{model}.yaml"
        path.write_text(text)
    headline = run([str(path), *args]).output.splitlines()[1]
    assert headline.split(" to ", 1)[1] == chain, headline
    document = json.loads(run([str(path), *args, "--json"]).output)
    assert document["family"]["inertia"] == (1 if "inertia: 1" in chain else 0)
