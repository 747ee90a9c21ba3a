"""URDF in and out, on robot files no one here wrote (PyPI example-robot-data), against Pinocchio loading them.

(a) the first three joints move and the rest are locked, parameters symbolic: the symbolic equations with the
    robot's numbers equal Pinocchio's reduced model; (b) every revolute joint moves, the robot's numbers
    substituted. Files that write pi/2 as 1.5708 (SO-101) are read with that angle as pi/2 where it places the
    chain's frames (the importer's documented rule); Pinocchio then loads the same file with those angles
    written as pi/2, and against the file as it is the difference is the size of the file's rounding.
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from fractions import Fraction
from pathlib import Path
from typing import ParamSpec, TypeVar

import numpy as np
import pytest
import sympy as sp
from ci import missing, require_module
from click.testing import CliRunner
from numeric_eval import evaluate_matrix

from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.engine.dynamics import derive_raw
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec, parse_spec
from chaindyn_cli.model.urdf import UrdfError, export_urdf, import_urdf

pin = require_module("pinocchio", "Pinocchio is not installed (test extras: pin)")
REL = 1e-9
P = ParamSpec("P")
R = TypeVar("R")


def robots_folder() -> Path | None:
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    marker = next((f for f in files if str(f).endswith("ur_description/urdf/ur5_robot.urdf")), None)
    if marker is None:
        return None
    return Path(str(marker.locate())).parents[2]


ROBOTS = robots_folder()


def needs_robots(test: Callable[P, R]) -> Callable[P, R]:
    """The test, run where example-robot-data is installed: skipped without it, failed under CI."""

    @functools.wraps(test)
    def run(*args: P.args, **kwargs: P.kwargs) -> R:
        if ROBOTS is None:
            missing("example-robot-data is not installed, or has no ur_description/urdf/ur5_robot.urdf (test extras)")
        return test(*args, **kwargs)

    return run


# (id, file under the robots folder, tip link or None for every revolute joint)
ROBOT_CASES = [
    ("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf", None),
    ("so101", "so_arm_description/urdf/so101.urdf", None),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand"),
    ("z1", "z1_description/urdf/z1.urdf", "link06"),
    ("bolt-leg", "bolt_description/robots/bolt.urdf", "FR_FOOT"),  # a biped: one leg, the other locked
    ("a1-leg", "a1_description/urdf/a1.urdf", "RL_foot"),  # a quadruped's fourth leg
]
IDS = [case[0] for case in ROBOT_CASES]


def snapped_text(path: Path, moving: Sequence[str], tolerance: float = 1e-4) -> str:
    """The URDF with every rpy angle within tolerance of a multiple of pi/2 written as that multiple where it
    places the chain's frames: in the origins of the joints from the root to each moving joint. The bodies
    merged into a link keep the file's angles (the importer's documented rule), as do their COG frames."""
    root = ET.fromstring(path.read_text())
    joints = {element.get("name"): element for element in root.findall("joint")}
    above = {element.find("child").get("link"): element for element in joints.values()}
    placing = set()
    for name in moving:
        element = joints[name]
        while element is not None and element.get("name") not in placing:
            placing.add(element.get("name"))
            element = above.get(element.find("parent").get("link"))
    for name in placing:
        origin = joints[name].find("origin")
        if origin is None or origin.get("rpy") is None:
            continue
        angles = []
        for text in origin.get("rpy").split():
            angle = float(text)
            quarter = round(angle / (math.pi / 2))
            angles.append(repr(quarter * math.pi / 2) if abs(angle - quarter * math.pi / 2) <= tolerance else text)
        origin.set("rpy", " ".join(angles))
    return ET.tostring(root, encoding="unicode")


class PinRobot:
    """Pinocchio's model of a URDF text with every joint but `moving` locked at zero (or at locked_at)."""

    def __init__(self, text: str, moving: tuple[str, ...], locked_at: dict[str, float] | None = None) -> None:
        full = pin.buildModelFromXML(text)
        lock = [full.getJointId(name) for name in full.names[1:] if name not in moving]
        reference = pin.neutral(full)
        for name, angle in (locked_at or {}).items():  # radians
            reference[full.joints[full.getJointId(name)].idx_q] = angle
        self.model = pin.buildReducedModel(full, lock, reference) if lock else full
        self.data = self.model.createData()
        self.joints = [self.model.joints[self.model.getJointId(name)] for name in moving]

    def q(self, angles: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.model)
        for joint, angle in zip(self.joints, angles):
            if joint.nq == 1:
                q[joint.idx_q] = angle
            else:  # continuous joints: cos, sin
                q[joint.idx_q : joint.idx_q + 2] = (math.cos(angle), math.sin(angle))
        return q

    def v(self, rates: np.ndarray) -> np.ndarray:
        v = np.zeros(self.model.nv)
        for joint, rate in zip(self.joints, rates):
            v[joint.idx_v] = rate
        return v

    def matrices(self, angles: np.ndarray, rates: np.ndarray) -> dict[str, np.ndarray]:
        index = [joint.idx_v for joint in self.joints]
        q = self.q(angles)
        mass = pin.crba(self.model, self.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        out = {"M": mass[np.ix_(index, index)]}
        zero = np.zeros(self.model.nv)
        for w, axis in enumerate("xyz"):
            self.model.gravity.linear = -np.eye(3)[w]
            out[f"G_{axis}"] = pin.rnea(self.model, self.data, q, zero, zero)[index]
        self.model.gravity.linear = np.zeros(3)
        out["h"] = pin.rnea(self.model, self.data, q, self.v(rates), zero)[index]
        return out


def ours(spec: ChainSpec, numbers: dict[sp.Symbol, float], angles: np.ndarray, rates: np.ndarray) -> dict:
    """M, G_x, G_y, G_z and B [qd qd] + C [qd^2] of our derivation at the states (one per row)."""
    d = derive(spec)
    n, count = spec.numlinks, len(angles)
    values = {**numbers, **{symbols.theta(i + 1): angles[:, i] for i in range(n)}}
    out = {name: evaluate_matrix(d.expanded(name), values, count) for name in ("M", "G_x", "G_y", "G_z")}
    c = evaluate_matrix(d.expanded("C"), values, count)
    h = np.einsum("kij,kj->ki", c, rates**2)
    if n > 1:
        b = evaluate_matrix(d.expanded("B"), values, count)
        pairs = [(j, k) for j in range(n) for k in range(j + 1, n)]
        products = np.stack([rates[:, j] * rates[:, k] for j, k in pairs], axis=1)
        h = h + np.einsum("kij,kj->ki", b, products)
    out["h"] = h
    return out


def largest_difference(spec: ChainSpec, numbers: dict, robot: PinRobot, seed: int, points: int = 4) -> float:
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-math.pi, math.pi, (points, spec.numlinks))
    rates = rng.uniform(-2, 2, (points, spec.numlinks))
    mine = ours(spec, numbers, angles, rates)
    worst = 0.0
    for k in range(points):
        theirs = robot.matrices(angles[k], rates[k])
        for name, value in theirs.items():
            ref = np.asarray(value, dtype=float).reshape(mine[name][k].shape)
            scale = max(1e-300, float(np.max(np.abs(ref))))
            worst = max(worst, float(np.max(np.abs(mine[name][k] - ref))) / scale)
    return worst


def left_out(spec_text: str) -> dict[str, Fraction]:
    """The numbers --symbolic left out of values:, from the comment that keeps them."""
    comment = spec_text.partition("# the robot's numbers, left out by")[2].partition("\nmeta:")[0]
    return {k: Fraction(v) for k, v in re.findall(r"^#   (\w+): (\S+)$", comment, flags=re.M)}


@needs_robots
def test_symbolic_names_where_a_joint_sits_too() -> None:
    """--symbolic leaves every number of the robot out: an elbow off its link line is at: [xat3, yat3, 0], its
    coordinates among the numbers left out, those at: has without --symbolic (it kept at: [0.028, 0.11257, 0])."""
    path = ROBOTS / "so_arm_description/urdf/so101.urdf"
    joints = ["shoulder_pan", "shoulder_lift", "elbow_flex"]
    symbolic = import_urdf(path, joints=joints, symbolic=True).text
    plain = import_urdf(path, joints=joints).text
    assert "  - {relation: par, axis: -1, at: [xat3, yat3, 0], cog: [xcog3, ycog3, zcog3]}  # joint elbow_flex" in (
        symbolic
    )
    assert "at: [0.028, 0.11257, 0]" in plain
    hidden = left_out(symbolic)
    assert (hidden["xat3"], hidden["yat3"]) == (Fraction("0.028"), Fraction("0.11257"))
    assert {k: v for k, v in hidden.items() if "at" not in k} == dict(parse_spec(plain, "p").values)
    links = symbolic.partition("links:")[2].partition("inertia:")[0]
    assert not re.findall(r"(?<![\w.])(?!0\b|1\b)\d[\d.]*", links.replace("axis: -1", "")), links


#: j2's origin turns 1.5708 (pi/2 as files write it) and places the chain's frame 2; the fixed joint to the tool
#: and the tool's COG frame turn 1.5708 too, and only place the tool's mass.
TOOL_AT_A_FILES_ANGLE = """<?xml version="1.0"?>
<robot name="tool">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.01 0.02 0.1"/><mass value="1.5"/>
    <inertia ixx="0.02" iyy="0.03" izz="0.025" ixy="0.001" ixz="0.002" iyz="-0.001"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.2 0.0 0.01"/><mass value="1.2"/>
    <inertia ixx="0.01" iyy="0.04" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0.02 0.03 0.04" rpy="0 1.5708 0"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0.001" ixz="0" iyz="0.002"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0.05 0.2" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="b"/><child link="tool"/>
    <origin xyz="0.3 0.05 0.02" rpy="1.5708 0 0"/></joint>
</robot>
"""


def test_a_merged_body_is_placed_by_the_files_angles(tmp_path: Path) -> None:
    """An angle near a quarter turn is read as it only where it places the chain's frames (j2's origin,
    counted); the tool merged into link 2, through a fixed joint and a COG frame turned 1.5708, is merged
    where the file puts it: Pinocchio, loading the file with j2's angle alone written as pi/2, agrees to
    1e-9 (the tool merged at pi/2 was 3.7e-6 rad off, and two more angles counted as read so)."""
    path = tmp_path / "tool.urdf"
    path.write_text(TOOL_AT_A_FILES_ANGLE)
    imported = import_urdf(path)
    assert [where for where, _ in imported.snapped] == ["joint j2 rpy"]
    spec = parse_spec(imported.text, "tool.yaml")
    assert largest_difference(spec, {}, PinRobot(snapped_text(path, imported.joints), imported.joints), 5) < REL


@needs_robots
def test_so101s_wrist_agrees_with_pinocchio_where_its_angles_place_the_chain() -> None:
    """SO-101's wrist with the arm locked: the arm's 1.5708 and 3.14159 turn the wrist's axes, and are read
    as quarter turns (with --tolerance 0 the wrist's axis misses the root's by 6.9e-6 rad: refused); the
    gripper's bodies are merged by the file's angles. Pinocchio, with the chain's angles alone snapped,
    agrees to 1e-9."""
    path = ROBOTS / "so_arm_description/urdf/so101.urdf"
    imported = import_urdf(path, joints=["wrist_flex", "wrist_roll", "gripper"])
    spec = parse_spec(imported.text, "so101_wrist.yaml")
    assert largest_difference(spec, {}, PinRobot(snapped_text(path, imported.joints), imported.joints), 8) < REL


def robot_numbers(spec_text: str) -> dict[sp.Symbol, float]:
    spec = parse_spec(spec_text, "imported")
    return {symbols.by_name(name): float(value) for name, value in spec.values}


@needs_robots
@pytest.mark.parametrize(("case", "relative", "tip"), ROBOT_CASES, ids=IDS)
def test_all_joints_with_the_robots_numbers_agree_with_pinocchio(case: str, relative: str, tip: str | None) -> None:
    path = ROBOTS / relative
    imported = import_urdf(path, tip=tip)
    spec = parse_spec(imported.text, f"{case}.yaml")
    assert spec.numlinks == len(imported.joints) >= 2
    assert not linkage_from_spec(spec).parameters  # every number substituted
    robot = PinRobot(snapped_text(path, imported.joints), imported.joints)
    assert largest_difference(spec, {}, robot, seed=1) < REL
    if imported.snapped:  # the file as it is differs by its own rounding of pi/2, no more
        raw = PinRobot(path.read_text(), imported.joints)
        assert largest_difference(spec, {}, raw, seed=1) < 1e-3


@needs_robots
@pytest.mark.parametrize(("case", "relative", "tip"), ROBOT_CASES, ids=IDS)
def test_first_three_joints_symbolic_agree_with_pinocchio(case: str, relative: str, tip: str | None) -> None:
    path = ROBOTS / relative
    everything = import_urdf(path, tip=tip)
    first = everything.joints[:3]
    symbolic = import_urdf(path, joints=first, symbolic=True)
    numbers = {symbols.by_name(name): float(value) for name, value in left_out(symbolic.text).items()}
    spec = parse_spec(symbolic.text, f"{case}3.yaml")
    assert len(linkage_from_spec(spec).parameters) > 5  # the robot's numbers are symbols now
    robot = PinRobot(snapped_text(path, first), first)
    assert largest_difference(spec, numbers, robot, seed=2) < REL


@needs_robots
@pytest.mark.parametrize(
    ("options", "locks"),
    [
        ({"tip": "panda_hand"}, {"panda_joint4": -90, "panda_joint5": 0, "panda_joint6": 90, "panda_joint7": 45}),
        ({"joints": ["panda_joint1", "panda_joint2", "panda_joint4"]}, {"panda_joint3": 90}),
    ],
    ids=["wrist at a working pose", "a locked joint between moving ones"],
)
def test_joints_locked_at_an_angle_agree_with_pinocchio_locked_there(options: dict, locks: dict) -> None:
    """The Panda's joint 4 must stay within [-176, -4] deg, so a lock at 0 is no pose it can take: --lock
    holds it at -90 (and the wrist at 90 and 45), bodies merged there; a joint locked between moving ones
    turns the axes below it. Pinocchio's buildReducedModel at the same angles agrees."""
    path = ROBOTS / "panda_description/urdf/panda.urdf"
    held = {name: Fraction(angle) for name, angle in locks.items()}
    imported = import_urdf(path, locks=held, **options)
    assert not set(held) & set(imported.joints)
    spec = parse_spec(imported.text, "panda_locked.yaml")
    assert "panda_joint6 at 90 deg" in imported.text or "panda_joint3 at 90 deg" in imported.text
    robot = PinRobot(path.read_text(), imported.joints, {k: math.radians(v) for k, v in held.items()})
    assert largest_difference(spec, {}, robot, seed=6) < REL


#: Three links on revolute joints; body 3 weighs nothing but has an inertia (a flywheel on a massless arm), and
#: {tip} holds what hangs below it.
MASSLESS_TIP = """<?xml version="1.0"?>
<robot name="arm3">
  <link name="base"><inertial><origin xyz="0 0 0.05"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
    <inertia ixx="0.02" iyy="0.03" izz="0.025" ixy="0.001" ixz="0.002" iyz="-0.001"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0.0 0.01"/><mass value="1.2"/>
    <inertia ixx="0.01" iyy="0.04" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.15 0.01 0" rpy="0 0.4 0"/><mass value="0"/>
    <inertia ixx="0.005" iyy="0.02" izz="0.02" ixy="0.0005" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  {tip}
</robot>
"""
#: A second massless link fixed below l3, turned a quarter turn and off its axis: its inertia joins l3's.
MASSLESS_BELOW = """<link name="l4"><inertial><origin xyz="0.3 -0.2 0.1"/><mass value="0"/>
    <inertia ixx="0.003" iyy="0.004" izz="0.006" ixy="0" ixz="0.001" iyz="0"/></inertial></link>
  <joint name="f4" type="fixed"><parent link="l3"/><child link="l4"/>
    <origin xyz="0.1 0.2 0" rpy="0 1.5707963267948966 0"/></joint>"""


@pytest.mark.parametrize("tip", ["", MASSLESS_BELOW], ids=["massless-tip", "two-massless-links-merged"])
def test_a_massless_body_keeps_its_inertia_as_pinocchio_does(tip: str, tmp_path: Path) -> None:
    """A body of mass 0 with an inertia is a flywheel: it resists turning (Pinocchio's and MuJoCo's M(3,3) is
    its Izz), with no weight and no COG to speak of. It was imported with no inertia at all, and M singular."""
    text = MASSLESS_TIP.replace("{tip}", tip)
    path = tmp_path / "arm3.urdf"
    path.write_text(text)
    imported = import_urdf(path)
    spec = parse_spec(imported.text, "arm3.yaml")
    values = dict(spec.values)
    assert values["m_3"] == 0 and values["Izz3"] > 0
    assert largest_difference(spec, {}, PinRobot(text, imported.joints), seed=7) < REL


#: A tree whose file lists link 1's children j4 before j2; Pinocchio (urdfdom: a map by name) numbers j2 first.
SIBLINGS_OUT_OF_ORDER = """<robot name="tree">
<link name="l0"></link>
<link name="l1">
  <inertial><origin xyz="-0.077266 -0.021754 0.003348"/><mass value="1.145942"/>
    <inertia ixx="0.11871581" ixy="-0.00092093" ixz="-0.03891631"
      iyy="0.01573736" iyz="0.01438408" izz="0.05882730"/>
  </inertial></link>
<link name="l2">
  <inertial><origin xyz="-0.040320 -0.037203 0.078342"/><mass value="1.377744"/>
    <inertia ixx="0.02712354" ixy="-0.00444545" ixz="-0.00496229"
      iyy="0.02206481" iyz="0.01378442" izz="0.03430072"/>
  </inertial></link>
<link name="l3">
  <inertial><origin xyz="-0.040367 0.048351 0.044433"/><mass value="0.828073"/>
    <inertia ixx="0.04876582" ixy="0.02249624" ixz="0.01529027"
      iyy="0.02875544" iyz="0.00343426" izz="0.02124056"/>
  </inertial></link>
<link name="l4">
  <inertial><origin xyz="-0.021215 -0.004063 -0.070733"/><mass value="1.547640"/>
    <inertia ixx="0.04351478" ixy="0.00462882" ixz="0.01000180"
      iyy="0.02357150" iyz="-0.01470008" izz="0.03537107"/>
  </inertial></link>
<joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
<joint name="j4" type="revolute"><parent link="l1"/><child link="l4"/>
    <origin xyz="0.2 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.1 0.2" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
<joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
</robot>"""


def test_a_trees_joints_are_numbered_as_pinocchio_numbers_q() -> None:
    """identify's q1..qn of an imported tree are Pinocchio's q: theta_i is Pinocchio's q_i, siblings by
    name, not in the order the file lists them (a Pinocchio log had been fitted to the wrong joints)."""
    text = SIBLINGS_OUT_OF_ORDER
    imported = import_urdf("tree.urdf", data=text.encode())
    assert imported.joints == tuple(pin.buildModelFromXML(text).names[1:]) == ("j1", "j2", "j3", "j4")
    robot = PinRobot(text, imported.joints)
    assert [joint.idx_q for joint in robot.joints] == [0, 1, 2, 3]
    assert largest_difference(parse_spec(imported.text, "tree.yaml"), {}, robot, seed=3) < REL


SMALL_BODIES = """<?xml version="1.0"?>
<robot name="small">
  <link name="base"/>
  <link name="l1"><inertial><mass value="2e-5"/><origin xyz="0.0005 0 0"/>
    <inertia ixx="1.3e-13" ixy="0" ixz="0" iyy="4.4e-13" iyz="0" izz="4.4e-13"/></inertial></link>
  <link name="l2"><inertial><mass value="0.3"/><origin xyz="0.0005 0.0002 0" rpy="0.3 0.2 0.1"/>
    <inertia ixx="2e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial></link>
  <link name="l3"><inertial><mass value="0.1"/><origin xyz="0.001 0 0"/>
    <inertia ixx="1.2e-6" ixy="7.55525e-8" ixz="-4.03016e-8" iyy="3.1e-6" iyz="8.97326e-9" izz="3.3e-6"/>
  </inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0.001 0 0"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="0.001 0 0"/>
    <axis xyz="0 0 1"/></joint>
</robot>
"""


def test_small_inertias_keep_every_digit_and_float_noise_is_dropped(tmp_path: Path) -> None:
    """A millimetre link's moments (1e-13 kg m^2) and an SO-101 link's products of inertia (9e-9) as the file
    writes them: they were cut to 12 decimal places, to 0 and to 4 digits (M 1.9 % off, and 1.7e-9 off on the
    SO-101). A sphere's inertia turned by a non-right rpy stays diagonal, not 1e-21 off it."""
    path = tmp_path / "small.urdf"
    path.write_text(SMALL_BODIES)
    imported = import_urdf(path)
    values = dict(parse_spec(imported.text, "small.yaml").values)
    assert (values["Ixx1"], values["Iyy1"], values["Izz1"]) == tuple(map(Fraction, ("1.3e-13", "4.4e-13", "4.4e-13")))
    assert (values["Ixy3"], values["Ixz3"], values["Iyz3"]) == tuple(
        map(Fraction, ("7.55525e-8", "-4.03016e-8", "8.97326e-9"))
    )
    assert (values["Ixx2"], values["Ixy2"], values["Ixz2"], values["Iyz2"]) == (Fraction("2e-4"), 0, 0, 0)
    spec = parse_spec(imported.text, "small.yaml")
    assert largest_difference(spec, {}, PinRobot(SMALL_BODIES, imported.joints), seed=3) < REL


#: A point mass (link c: all-zero inertia) below a turn that is no quarter turn (j1's yaw, 30 deg): its place in
#: its body's frame is a float; {more} adds links fixed below it.
POINT_MASS_BELOW_A_TURN = """<?xml version="1.0"?>
<robot name="pm">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <link name="c"><inertial><origin xyz="0.0727 0 0"/><mass value="0.873"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin rpy="0 0 0.5235987755982988"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="-0.211 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.328 -0.07 0"
    rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  {more}
</robot>
"""
#: A second point mass fixed below c, through a joint turned 1 rad, at c's own COG (0.05 + 0.0227 along c's x
#: axis, by other float sums, and different in the last bits) or further along that axis: the two a point
#: mass still, or a rod with no moment about its own axis.
SECOND_POINT_MASS = """<link name="d"><inertial><origin xyz="{x} {y} 0"/><mass value="0.4"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="f" type="fixed"><parent link="c"/><child link="d"/><origin xyz="0.05 0 0" rpy="0 0 1"/></joint>"""
# (id, what {more} is, link 3's moments of inertia that are exactly 0); d at 0.0227 (cos 1, -sin 1) and 0.2 (cos 1,
# -sin 1) in the frame of f
POINT_MASSES = [
    ("one-point-mass", "", ["Ixx3", "Ixy3", "Ixz3", "Iyy3", "Iyz3", "Izz3"]),
    (
        "two-at-one-place",
        SECOND_POINT_MASS.format(x="0.012264862343206773", y="-0.01910139135513925"),
        ["Ixx3", "Ixy3", "Ixz3", "Iyy3", "Iyz3", "Izz3"],
    ),
    (
        "two-on-a-line",
        SECOND_POINT_MASS.format(x="0.10806046117362796", y="-0.16829419696157932"),
        ["Ixx3", "Ixy3", "Ixz3", "Iyz3"],
    ),
]


@pytest.mark.parametrize(("more", "zeros"), [case[1:] for case in POINT_MASSES], ids=[c[0] for c in POINT_MASSES])
def test_a_point_mass_below_a_turn_has_no_inertia_of_float_noise(more: str, zeros: list[str]) -> None:
    """A point mass's moments about its own COG are 0, whatever the turns above it: they were m d^2 of the
    1e-17 a float COG (first moment / mass) missed itself by, 5e-67 (a spec refuses a value below 1e-50: the
    import failed on a number not in the file) or 1.7e-34 (and --symbolic-inertia left Iyy3, Izz3 to
    identify, which the file sets to 0). Two point masses at one place are one; on a line, no moment about
    it. Pinocchio agrees."""
    text = POINT_MASS_BELOW_A_TURN.replace("{more}", more)
    imported = import_urdf("pm.urdf", data=text.encode())
    values = dict(parse_spec(imported.text, "pm.yaml").values)
    moments = {key: values[key] for key in values if re.fullmatch(r"I\w\w3", key)}
    assert {key: value for key, value in moments.items() if value == 0} == dict.fromkeys(zeros, 0)
    assert all(abs(value) > 1e-4 for value in moments.values() if value)  # the rod's m1 m2 / (m1 + m2) L^2
    assert largest_difference(parse_spec(imported.text, "pm.yaml"), {}, PinRobot(text, imported.joints), 3) < REL
    symbolic = import_urdf("pm.urdf", data=text.encode(), symbolic_inertia=True).text
    hidden = {key for key in left_out(symbolic) if re.fullmatch(r"I\w\w3", key)}
    assert hidden == {key for key, value in moments.items() if value}


@pytest.mark.parametrize("zero", [30, 45, 17.5])
def test_a_spec_with_a_zero_no_quarter_turn_exports_and_imports_back(zero: float, tmp_path: Path) -> None:
    """cog: 0.5 and no inertia (point masses), link 1 turned zero deg: the exported URDF imports back with
    link 3's tensor 0 (at 45 deg the import failed on a 5e-67 Ixx3) and Pinocchio agrees."""
    spec = parse_spec(
        f"name: rt\nlinks: [{{zero: {zero}}}, {{relation: par}}, {{relation: perp}}]\ncog: 0.5\n"
        "values: {L_1: 0.211, m_1: 1, L_2: 0.328, m_2: 1.7, L_3: 0.218, m_3: 0.873}\n",
        "rt.yaml",
    )
    text = export_urdf(spec)
    imported = import_urdf("rt.urdf", data=text.encode())
    values = dict(parse_spec(imported.text, "rt.yaml").values)
    assert [key for key, value in values.items() if key.startswith("I") and value] == []
    assert largest_difference(parse_spec(imported.text, "rt.yaml"), {}, PinRobot(text, imported.joints), 3) < REL


@needs_robots
def test_ur5_structure_as_the_issue_describes_it() -> None:
    """Joint 2 sits 0.13585 m along its own axis from joint 1's (they meet: perpz); joint 3 0.425 m along the
    arm (L_2) and -0.1197 m along its own axis (d_3)."""
    text = import_urdf(ROBOTS / "ur_description/urdf/ur5_robot.urdf").text
    spec = parse_spec(text, "ur5")
    values = dict(spec.values)
    assert spec.relations == (None, "perpz", "par", "par", "perpz", "perpz")
    assert (values["L_1"], values["L_2"], values["d_3"]) == (
        Fraction("0.13585"),
        Fraction("0.425"),
        Fraction("-0.1197"),
    )
    assert spec.meta.source == "ur5_robot.urdf" and spec.meta.joints.split()[0] == "shoulder_pan_joint"
    # the zero angles as a reader writes them, in (-180, 180]: the shoulder's -90, not 270
    zeros = [line.split("zero: ")[1].split(",")[0] for line in text.splitlines() if "zero: " in line]
    assert zeros == ["90", "-90", "90", "180"], zeros


@needs_robots
def test_so101_joint_2_offsets() -> None:
    """SO-101: joint 2 is 0.0304 m along the common normal and -0.0183 m along its axis from joint 1."""
    spec = parse_spec(import_urdf(ROBOTS / "so_arm_description/urdf/so101.urdf").text, "so101")
    values = dict(spec.values)
    assert spec.links[1].relation == "perp"
    assert abs(float(values["L_1"]) - 0.0303992) < 1e-12 and abs(abs(float(values["d_2"])) - 0.0182778) < 1e-12


# -- export -------------------------------------------------------------------------------------------


def numbers_for(spec: ChainSpec, seed: int) -> dict[str, Fraction]:
    """Terminating decimals for every parameter (so URDF text carries them exactly)."""
    from chaindyn_cli.model.spec import parameter_names

    rng = np.random.default_rng(seed)
    out = {}
    for name in parameter_names(spec):
        if name.startswith("I"):
            diagonal = name[1:3] in ("xx", "yy", "zz")
            out[name] = Fraction(int(rng.integers(20, 40)) if diagonal else int(rng.integers(-4, 5)), 1000)
        else:
            out[name] = Fraction(int(rng.integers(100, 900)), 1000)
    return out


def family_specs() -> list[ChainSpec]:
    from chaindyn_cli.model.spec import find_specs, load_spec

    return [load_spec(p) for p in find_specs(Path(__file__).resolve().parents[1] / "specs")]


@pytest.mark.parametrize("spec", family_specs(), ids=lambda s: s.name)
def test_export_then_import_derives_the_same_equations(spec: ChainSpec, tmp_path: Path) -> None:
    from dataclasses import replace

    numbers = numbers_for(spec, seed=len(spec.name))
    path = tmp_path / f"{spec.name}.urdf"
    path.write_text(export_urdf(spec, numbers))
    back = parse_spec(import_urdf(path).text, "back")
    original = derive_raw(linkage_from_spec(replace(spec, values=tuple(numbers.items()))))
    again = derive_raw(linkage_from_spec(back))
    for name in ("M", "C", "B"):
        assert [[e.terms for e in row] for row in getattr(original, name)] == [
            [e.terms for e in row] for row in getattr(again, name)
        ], name
    for axis in "xyz":
        assert [e.terms for e in original.G[axis]] == [e.terms for e in again.G[axis]]


@pytest.mark.parametrize("spec", family_specs()[::4], ids=lambda s: s.name)
def test_exported_urdf_loads_in_pinocchio_and_mujoco_with_our_equations(spec: ChainSpec) -> None:
    mujoco = require_module("mujoco", "MuJoCo is not installed (test extras)")
    from dataclasses import replace

    numbers = numbers_for(spec, seed=3)
    text = export_urdf(spec, numbers)
    numeric = replace(spec, values=tuple(numbers.items()))
    robot = PinRobot(text, tuple(f"joint{i}" for i in range(1, spec.numlinks + 1)))
    assert largest_difference(numeric, {}, robot, seed=4) < 1e-12
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(5)
    q = rng.uniform(-math.pi, math.pi, spec.numlinks)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    mine = ours(numeric, {}, q[None, :], np.zeros((1, spec.numlinks)))["M"][0]
    assert np.max(np.abs(full - mine)) < 1e-9  # MuJoCo bounds point masses' inertia at 1e-12


# (id, links, joint 2's rpy in the export): link 2 pitched a quarter turn either way, where roll and yaw are
# one angle and the export puts it all in yaw
PITCHED = [
    ("pitch-down", "[{}, {relation: perp, zero: 90}, {relation: par}]", "0 -1.5707963267948966 1.5707963267948966"),
    ("pitch-up", "[{}, {relation: perp, zero: -90}, {relation: par}]", "0 1.5707963267948966 -1.5707963267948966"),
]


@pytest.mark.parametrize(("links", "rpy"), [case[1:] for case in PITCHED], ids=[case[0] for case in PITCHED])
def test_a_frame_pitched_a_quarter_turn_exports_with_our_equations(links: str, rpy: str) -> None:
    """At a pitch of +-90 degrees the rpy angles are not unique (gimbal lock): the export's yaw there must
    still turn the frame as the spec does, or Pinocchio loads a different robot from the same file."""
    from dataclasses import replace

    spec = parse_spec(f"name: pitched\nlinks: {links}\n", "pitched.yaml")
    numbers = numbers_for(spec, seed=3)
    text = export_urdf(spec, numbers)
    robot = PinRobot(text, ("joint1", "joint2", "joint3"))
    assert largest_difference(replace(spec, values=tuple(numbers.items())), {}, robot, seed=4) < 1e-12
    assert re.findall(r'<joint name="joint2".*?rpy="([^"]*)"', text, re.DOTALL) == [rpy]  # the branch is reached


def test_export_keeps_the_imported_joint_names(tmp_path: Path) -> None:
    """A spec imported from a URDF names its joints (meta.joints); the exported URDF uses those names, so a
    controller's joint names survive the round trip, and importing it again names them the same."""
    path = tmp_path / "r.urdf"
    path.write_text(robot(joint("shoulder", "base", "a"), joint("elbow", "a", "b", axis="0 1 0")))
    spec = parse_spec(import_urdf(path).text, "r.yaml")
    assert spec.meta.joints == "shoulder elbow"
    exported = tmp_path / "out.urdf"
    exported.write_text(export_urdf(spec))
    assert re.findall(r'<joint name="([^"]+)"', exported.read_text()) == ["shoulder", "elbow"]
    assert import_urdf(exported).joints == ("shoulder", "elbow")
    plain = parse_spec(
        "name: p\nlinks: [{}, {relation: perp}]\nvalues: {L_1: 1, Lcog1: 0.5, m_1: 1, Lcog2: 0.5, m_2: 1}\n", "p"
    )
    assert re.findall(r'<joint name="([^"]+)"', export_urdf(plain)) == ["joint1", "joint2"]


# (id, meta.joints): names that cannot each name one joint of a two-link chain
NOT_ONE_NAME_EACH = [
    ("a-name-twice", "a a"),
    ("too-few", "a"),
    ("too-many", "a b c"),
    ("a-link-name", "link1 b"),  # the export names its links base_link, link1..N
    ("the-root-link-name", "a base_link"),  # Pinocchio: "Several frames match the filter" for base_link
]


@pytest.mark.parametrize("joints", [case[1] for case in NOT_ONE_NAME_EACH], ids=[case[0] for case in NOT_ONE_NAME_EACH])
def test_export_names_the_joints_joint1_to_n_where_meta_joints_cannot(joints: str, tmp_path: Path) -> None:
    """meta.joints is the user's to edit: names that are not one distinct name per joint (or that a link
    has) would make a URDF whose names clash, so the export falls back to joint1..N, which Pinocchio loads
    and the importer reads back."""
    spec = parse_spec(
        f"name: p\nlinks: [{{}}, {{relation: perp}}]\nmeta: {{joints: {joints}}}\n"
        "values: {L_1: 1, Lcog1: 0.5, m_1: 1, Lcog2: 0.5, m_2: 1}\n",
        "p.yaml",
    )
    assert spec.meta.joints == joints
    text = export_urdf(spec)
    assert re.findall(r'<joint name="([^"]+)"', text) == ["joint1", "joint2"]
    assert list(pin.buildModelFromXML(text).names) == ["universe", "joint1", "joint2"]
    path = tmp_path / "p.urdf"
    path.write_text(text)
    assert import_urdf(path).joints == ("joint1", "joint2")


def test_export_keeps_rotor_inertias_as_comments_and_still_loads() -> None:
    """URDF has no field for a rotor's inertia: each joint's is written as a comment beside it (what a reader
    puts into MuJoCo's armature or Pinocchio's model.armature), and Pinocchio still loads the file."""
    import pinocchio as pin

    spec = parse_spec(
        "name: two\nlinks: [{}, {relation: perp}]\narmature: 1\n"
        "values: {L_1: 0.5, Lcog1: 0.2, m_1: 1, Lcog2: 0.3, m_2: 2, L_2: 0.4, Ia_1: 0.25, Ia_2: 0}\n",
        "two.yaml",
    )
    text = export_urdf(spec)
    assert text.count("<!-- rotor inertia") == 1  # joint 2's is 0: no rotor
    assert "<!-- rotor inertia Ia_1 = 0.25: URDF has no field for it" in text
    assert pin.buildModelFromXML(text).nq == 2


def test_export_leaves_out_the_rotors_it_has_no_number_for() -> None:
    """A rotor's inertia is a comment only: one not given is left out, with a warning, not asked for (the export
    stopped with 'a URDF needs numbers for every parameter; missing: Ia_1, Ia_2')."""
    spec = parse_spec(
        "name: two\nlinks: [{}, {relation: perp}]\narmature: 1\n"
        "values: {L_1: 0.5, Lcog1: 0.2, m_1: 1, Lcog2: 0.3, m_2: 2, Ia_2: 0.1}\n",
        "two.yaml",
    )
    warnings: list[str] = []
    text = export_urdf(spec, warnings=warnings)
    assert "<!-- rotor inertia Ia_1" not in text and "<!-- rotor inertia Ia_2 = 0.1: URDF has no field for it" in text
    assert warnings[0] == "two.yaml: no number for Ia_1 (armature: 1): those rotors are left out of the file's comments"
    assert pin.buildModelFromXML(text).nq == 2


def test_export_needs_a_number_for_every_parameter() -> None:
    spec = parse_spec("name: two\nlinks: [{}, {relation: perp}]\nvalues: {L_1: 0.5}\n", "two.yaml")
    with pytest.raises(UrdfError) as caught:
        export_urdf(spec)
    assert str(caught.value) == (
        "two.yaml: a URDF needs numbers for every parameter; missing: Lcog1, m_1, Lcog2, m_2 "
        "(give them under values: or with --set NAME=VALUE)"
    )


def test_export_names_the_missing_numbers_no_torque_depends_on(tmp_path: Path) -> None:
    """Joint 1 turns about z, so Ixx1 and Iyy1 change no torque; a URDF still needs them. The CLI says so, so a
    user is not left wondering why the equations' parameters are not enough."""
    spec = tmp_path / "arm.yaml"
    spec.write_text("name: arm\nlinks: [{}, {relation: perp}]\ninertia: 1\ncog: 0.5\n")
    result = CliRunner().invoke(main, ["export", str(spec), "--urdf"])
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {spec}: a URDF needs numbers for every parameter; missing: L_1, m_1, Ixx1, Iyy1, Izz1,"
        " L_2, m_2, Ixx2, Iyy2, Izz2 (give them under values: or with --set NAME=VALUE); no torque depends on"
        " Ixx1, Iyy1, but a URDF holds each body's whole inertia: any numbers that make a physical inertia will do\n"
    )


# -- bad input ------------------------------------------------------------------------------------------

LINK = (
    '<link name="{0}"><inertial><mass value="1"/>'
    '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)


def robot(*joints: str) -> str:
    """A robot of unit-mass links, every link a joint names (in the order they appear)."""
    names = list(dict.fromkeys(re.findall(r'link="([^"]+)"', "".join(joints)))) or ["base"]
    body = "\n".join(LINK.format(name) for name in names) + "\n" + "\n".join(joints)
    return f'<robot name="r">\n{body}\n</robot>\n'


def joint(name: str, parent: str, child: str, kind: str = "revolute", axis: str = "0 0 1", extra: str = "") -> str:
    """A joint as urdfdom reads it: a revolute one has a <limit> (unless `extra` gives its own, or "nolimit")."""
    if kind == "revolute" and "<limit" not in extra:
        extra = extra.replace("nolimit", "") if "nolimit" in extra else f"{extra}{WIDE_LIMIT}"
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="{axis}"/>{extra}</joint>'
    )


WIDE_LIMIT = '<limit lower="-6.3" upper="6.3" effort="1" velocity="1"/>'


BAD_URDFS = [
    ("not-xml", "<robot><link name='a'></robot>", {}, "URDF:1:25: not well-formed XML: mismatched tag"),
    ("not-robot", "<model/>", {}, "URDF:1: the root element must be <robot>, got <model>"),
    ("empty-robot", "<robot name='r'>\n</robot>", {}, "URDF:1: no <link> elements: the robot is empty"),
    (
        "two-roots",
        robot(joint("j1", "base", "a")).replace("</robot>", "<link name='stray'/></robot>"),
        {},
        "URDF:1: a URDF is a tree with one root link; roots found: base, stray",
    ),
    (
        "loop",
        "<robot name='r'><link name='a'/><link name='b'/>" + joint("j1", "a", "b") + joint("j2", "b", "a") + "</robot>",
        {},
        "URDF:1: a URDF is a tree with one root link; roots found: none (the joints form a loop)",
    ),
    (
        "unknown-link",
        robot(joint("j1", "base", "a")).replace('<child link="a"/>', '<child link="nowhere"/>'),
        {},
        "URDF:4: joint 'j1': child link 'nowhere' is not defined",
    ),
    (
        "prismatic-on-the-chain",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", kind="prismatic"), joint("j3", "b", "c")),
        {},
        "URDF:7: joint 'j2' is prismatic: chaindyn models revolute joints only; to import without it, lock it: end"
        " the chain before it with --tip a, or name the joints to keep with --joints j1,j3",
    ),
    (
        "mimic",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", extra='<mimic joint="j1"/>')),
        {},
        "URDF:6: joint 'j2' mimics 'j1' (it moves with it): chaindyn models independent revolute joints only;"
        " locking it and 'j1', which it moves with, leaves no joint to move",
    ),
    (  # the chain must end above the master, not just above the mimic (where the master still moves)
        "mimic-below-its-master",
        robot(
            joint("j1", "base", "a"),
            joint("j2", "a", "b", axis="0 1 0"),
            joint("j3", "b", "c", axis="0 1 0", extra='<mimic joint="j2"/>'),
            joint("j4", "c", "d", axis="0 1 0"),
        ),
        {"tip": "d"},
        "URDF:9: joint 'j3' mimics 'j2' (it moves with it): chaindyn models independent revolute joints only;"
        " to import without it, lock it and 'j2', which it moves with: end the chain above 'j2' with --tip a, or"
        " name the joints to keep with --joints j1,j4",
    ),
    (
        "axis-without-direction",
        robot(joint("j1", "base", "a", axis="0 0 0")),
        {},
        "URDF:4: joint 'j1': <axis xyz='0 0 0'> has no direction to turn about",
    ),
    (  # derive --format py or c would refuse the name the spec has: import says so, before writing it
        "robot-named-numpy",
        robot(joint("j1", "base", "a")).replace('<robot name="r">', '<robot name="numpy">'),
        {},
        "URDF:1: the robot's name 'numpy' cannot name the chain's code: numpy.py would import itself for the"
        " numpy its code needs; choose another name with --name",
    ),
    (
        "robot-named-class",
        robot(joint("j1", "base", "a")).replace('<robot name="r">', '<robot name="class">'),
        {},
        "URDF:1: the robot's name 'class' cannot name the chain's code: class is a Python keyword, so `import"
        " class` cannot read class.py; choose another name with --name",
    ),
    (
        "name-math",
        robot(joint("j1", "base", "a")),
        {"name": "math"},
        "URDF: --name 'math' cannot name the chain's code: math.py would import itself for the math its code"
        " needs; math.h would stand for the C standard header <math.h> in every file compiled with its folder on"
        " the include path (-I), the chain's own .c among them; choose another name",
    ),
    (
        "skewed-axis",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", axis="0 0.5 0.8660254037844386")),
        {},
        "URDF:6: joint 'j2': its axis is at 30 deg to the axis of joint 'j1'; chaindyn is exact only for axes "
        "parallel or perpendicular to the one before (and the first along a root axis)",
    ),
    (  # j3 parallel to j2: wrong only through the frame j2 could not be given, so not reported
        "skewed-axis-and-one-below-it",
        robot(
            joint("j1", "base", "a"),
            joint("j2", "a", "b", axis="0 0.5 0.8660254037844386"),
            joint("j3", "b", "c", axis="0 0.5 0.8660254037844386"),
        ),
        {},
        "URDF:7: joint 'j2': its axis is at 30 deg to the axis of joint 'j1'; chaindyn is exact only for axes "
        "parallel or perpendicular to the one before (and the first along a root axis)",
    ),
    (  # the spec keeps joint names in one-line comments and in meta.joints, separated by spaces
        "joint-names-a-spec-cannot-hold",
        robot(
            joint("my joint", "base", "a"), joint("j&quot;2&#10;x: y", "a", "b"), joint("f&#9;", "b", "c", kind="fixed")
        ),
        {},
        "URDF:6: joint 'my joint': its name has a space, and the spec lists the joints' names separated by spaces;"
        " rename the joint\n"
        "URDF:7: joint 'j\"2\\nx: y': its name has '\\n' (U+000A), which the spec's one-line fields cannot hold;"
        " rename the joint\n"
        "URDF:8: joint 'f\\t': its name has '\\t' (U+0009), which the spec's one-line fields cannot hold;"
        " rename the joint",
    ),
    (  # one prismatic joint above another: the chain must end before the first, which is what --tip names
        "two-prismatic-joints-on-one-path",
        robot(
            joint("j1", "base", "a"),
            joint("p1", "a", "b", kind="prismatic"),
            joint("j2", "b", "c"),
            joint("p2", "c", "d", kind="prismatic"),
            joint("j3", "d", "e"),
        ),
        {},
        "URDF:9: joint 'p1' is prismatic: chaindyn models revolute joints only; to import without it, lock it:"
        " end the chain before it with --tip a, or name the joints to keep with --joints j1,j2,j3\n"
        "URDF:11: joint 'p2' is prismatic: chaindyn models revolute joints only; to import without it, lock it:"
        " end the chain before 'p1' with --tip a, or name the joints to keep with --joints j1,j2,j3",
    ),
    (  # Fraction('1e-99999999') alone takes minutes
        "four-digit-exponent",
        robot(joint("j1", "base", "a")).replace('<origin xyz="0.1 0 0"', '<origin xyz="1e-99999999 0 0"', 1),
        {},
        "URDF:4: <origin xyz='1e-99999999 0 0'>: 1e-99999999 has an exponent beyond 999",
    ),
    (
        "axis-a-little-off-beyond-the-tolerance",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", axis="0.00001 0 1")),
        {"tolerance": 1e-6},
        "URDF:6: joint 'j2': its axis misses a multiple of 90 deg to the axis of joint 'j1' by 1e-05 rad, more"
        " than --tolerance 1e-06 (raise it to read the angle as that multiple)",
    ),
    (  # a regression: the tolerance below which the file's own digits are read exactly (1e-9) was named
        "axis-a-little-off-with-no-tolerance",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", axis="0.00001 0 1")),
        {"tolerance": 0},
        "URDF:6: joint 'j2': its axis misses a multiple of 90 deg to the axis of joint 'j1' by 1e-05 rad, more"
        " than --tolerance 0 (raise it to read the angle as that multiple)",
    ),
    (
        "two-limbs-on-the-base",
        robot(joint("j1", "base", "a"), joint("j2", "base", "b"), joint("j3", "b", "c")),
        {},
        "URDF:7: joint 'j2' moves on the base, as joint 'j1' does: a chain has one joint on its base; import one"
        " limb at a time with --tip LINK (leaf links: a, c) or name its joints with --joints",
    ),
    (
        "free-zeros-alone",
        robot(joint("j1", "base", "a")),
        {"free_zeros": True},
        "URDF: --free-zeros frees what --symbolic or --symbolic-inertia leaves out; give one",
    ),
    (
        "lock-unknown-or-fixed",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"), joint("f", "b", "c", kind="fixed")),
        {"locks": {"j9": Fraction(0), "f": Fraction(90)}},
        "URDF: --lock: no joint 'j9' (revolute joints: j1, j2)\nURDF:8: --lock 'f': a fixed joint does not turn",
    ),
    (
        "lock-a-joint-kept-moving",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b")),
        {"joints": ["j1", "j2"], "locks": {"j2": Fraction(90)}},
        "URDF: --lock 'j2': --joints keeps it moving; name it in one of the two",
    ),
    (
        "lock-everything",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b")),
        {"locks": {"j1": Fraction(0), "j2": Fraction(-90)}},
        "URDF: --lock holds every joint of the chain; nothing is left to move",
    ),
    (
        "tip-unknown",
        robot(joint("j1", "base", "a")),
        {"tip": "hand"},
        "URDF: --tip 'hand': no such link (its leaf links: a)",
    ),
    (
        "joints-unknown",
        robot(joint("j1", "base", "a")),
        {"joints": ["j1", "j9"]},
        "URDF: --joints: no joint 'j9' (revolute joints: j1)",
    ),
    (
        "joints-names-a-fixed-one",
        robot(joint("j1", "base", "a"), joint("f", "a", "b", kind="fixed")),
        {"joints": ["j1", "f"]},
        "URDF:6: joint 'f' is fixed: chaindyn models revolute joints only",
    ),
    (  # nothing moves above the torso: ending the chain before it (--tip) would leave no joint
        "prismatic-torso-under-the-arm",
        robot(joint("torso", "base", "t", kind="prismatic"), joint("j1", "t", "a"), joint("j2", "a", "b")),
        {},
        "URDF:6: joint 'torso' is prismatic: chaindyn models revolute joints only; to import without it, lock it:"
        " name the joints to keep with --joints j1,j2",
    ),
    (
        "link-with-two-parents",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"), joint("j3", "b", "a")),
        {},
        "URDF:7: joint 'j3': link 'a' is already the child of joint 'j1' (a URDF is a tree: each link has one"
        " parent joint)",
    ),
    (
        "joint-on-its-own-link",
        robot(joint("j1", "base", "a"), joint("jx", "a", "a")),
        {},
        "URDF:5: joint 'jx': its parent and child are both link 'a'",
    ),
    (  # one root, one parent each, and still a loop: b and c hang from each other, apart from the root
        "loop-apart-from-the-root",
        robot(joint("j1", "base", "a"), joint("j2", "b", "c"), joint("j3", "c", "b")),
        {"tip": "c"},
        "URDF:7: joints 'j2', 'j3' form a loop the root link 'base' does not reach (a URDF is a tree)",
    ),
    (
        "huge-coordinate",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b").replace('xyz="0.1 0 0"', 'xyz="1e300 0 0"')),
        {},
        "URDF:6: <origin xyz='1e300 0 0'>: 1e300 is beyond +-1e12 (no robot's length, mass or inertia is)",
    ),
    (
        "huge-angle",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b").replace('rpy="0 0 0"', 'rpy="0 1e300 0"')),
        {},
        "URDF:6: <origin rpy='0 1e300 0'>: 1e300 is an angle beyond +-1e6 rad",
    ),
    (
        "negative-inertia",
        robot(joint("j1", "base", "a")).replace('ixx="1"', 'ixx="-0.01"', 2),
        {},
        "URDF:2: link 'base': negative moment of inertia ixx=-0.01\nURDF:3: link 'a': negative moment of inertia"
        " ixx=-0.01",
    ),
    (  # a round-off of zero is read as 0 (see below); a tenth of a milligram square metre is no round-off
        "negative-inertia-above-round-off",
        robot(joint("j1", "base", "a")).replace('iyy="1"', 'iyy="-1e-10"', 1),
        {},
        "URDF:2: link 'base': negative moment of inertia iyy=-1e-10",
    ),
    (
        "negative-mass",
        robot(joint("j1", "base", "a")).replace('value="1"', 'value="-0.5"', 1),
        {},
        "URDF:2: link 'base': negative mass -0.5",
    ),
    (  # one cause, one line: not also 'axis 0 0 0' for the stand-in of the numbers it could not read
        "axis-of-two-numbers",
        robot(joint("j1", "base", "a", axis="0 1")),
        {},
        "URDF:4: <axis xyz='0 1'>: expected 3 numbers",
    ),
    (
        "joints-none",
        robot(joint("j1", "base", "a")),
        {"joints": []},
        "URDF: --joints: no joint names given (name the joints to keep, with commas)",
    ),
    (
        "joints-twice",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b")),
        {"joints": ["j1", "j2", "j1"]},
        "URDF: --joints: 'j1' named more than once",
    ),
    (
        "name-reserved",
        robot(joint("j1", "base", "a")),
        {"name": "dynamics"},
        "URDF: --name 'dynamics': 'dynamics' is reserved for the master document of the folder (dynamics.tex);"
        " choose another name",
    ),
    (
        "name-a-path",
        robot(joint("j1", "base", "a")),
        {"name": "../x"},
        "URDF: --name '../x': must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '../x'",
    ),
    (
        "name-too-long",
        robot(joint("j1", "base", "a")),
        {"name": "a" * 300},
        "URDF: --name 'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa...': must be at most 100 characters, got 300",
    ),
    (
        "robot-named-readme",
        robot(joint("j1", "base", "a")).replace('<robot name="r">', '<robot name="README">'),
        {},
        "URDF:1: the robot's name 'README' as the chain's name 'README' is reserved for the index of the folder"
        " (README.md); choose another name (give one with --name)",
    ),
    (
        "more-joints-than-a-chain-holds",
        robot(*(joint(f"j{k}", f"l{k - 1}" if k > 1 else "base", f"l{k}") for k in range(1, 1002))),
        {},
        "URDF: 1001 revolute joints to model, more than a chain may have (1000): name the joints to keep with"
        " --joints, or end the chain sooner with --tip",
    ),
    # An <inertial> as urdfdom (Pinocchio's parser) reads it, or refused as it refuses it: a <mass value=> and an
    # <inertia> with all six entries; zeros in their place made a body with no Ixx, or a massless one.
    (
        "inertia-without-ixx-and-iyz",
        robot(joint("j1", "base", "a"))
        .replace(
            '<link name="a"><inertial><mass value="1"/><inertia ixx="1"',
            '<link name="a"><inertial><mass value="1"/><inertia',
        )
        .replace(' iyz="0"/></inertial></link>\n<joint', "/></inertial></link>\n<joint"),  # link a's: the last
        {},
        "URDF:3: link 'a': <inertia> has no ixx=, iyz= (a URDF gives all six of ixx, ixy, ixz, iyy, iyz, izz)",
    ),
    (
        "inertial-without-mass-or-inertia",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"))
        .replace('<link name="a"><inertial><mass value="1"/>', '<link name="a"><inertial>')
        .replace(
            '<link name="b"><inertial><mass value="1"/><inertia', '<link name="b"><inertial><mass value="1"/><inertio'
        ),
        {},
        "URDF:3: link 'a': <inertial> has no <mass value=...> (leave the <inertial> out for a massless link)\n"
        "URDF:4: link 'b': <inertial> has no <inertia ixx= ixy= ixz= iyy= iyz= izz=>",
    ),
    (
        "mass-without-value",
        robot(joint("j1", "base", "a")).replace('<mass value="1"/>', "<mass/>", 1),
        {},
        "URDF:2: <mass> needs value=",
    ),
    (  # principal moments -0.5, 1, 2.5: a negative moment about the axis (1, -1, 0); M not positive definite
        "inertia-not-positive-semi-definite",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b")).replace(
            '<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0"',
            '<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="1.5"',
        ),
        {},
        "URDF:3: link 'a': its inertia is not positive semi-definite (principal moments -0.5, 1, 2.5): a negative"
        " moment of inertia about some axis, which no body has",
    ),
    # A number as urdfdom reads one (ASCII digits, sign, point, exponent), or refused as it refuses it: read by
    # Python's Fraction, 1_5 was 15, Arabic-Indic digits their digits, and 3/10 three tenths.
    (
        "a-number-that-is-not-one",
        robot(joint("j1", "base", "a")).replace('<mass value="1"/>', '<mass value="0.8kg"/>', 1),
        {},
        "URDF:2: <mass value='0.8kg'>: '0.8kg' is not a number as urdfdom reads one (ASCII digits, an optional"
        " sign, point and exponent: -1.5e-3)",
    ),
    (
        "digit-separator-other-digits-and-a-fraction",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"))
        .replace('<mass value="1"/>', '<mass value="1_5"/>', 1)
        .replace('<link name="a"><inertial><mass value="1"/>', '<link name="a"><inertial><mass value="\u0661"/>')
        .replace('<origin xyz="0.1 0 0"', '<origin xyz="3/10 0 0"', 1),
        {},
        "URDF:2: <mass value='1_5'>: '1_5' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)\n"
        "URDF:3: <mass value='\u0661'>: '\u0661' is not a number as urdfdom reads one (ASCII digits, an optional"
        " sign, point and exponent: -1.5e-3)\n"
        "URDF:5: <origin xyz='3/10 0 0'>: '3/10' is not a number as urdfdom reads one (ASCII digits, an optional"
        " sign, point and exponent: -1.5e-3)",
    ),
    (
        "infinite-or-not-a-number",
        robot(joint("j1", "base", "a", axis="0 0 1e"))
        .replace('ixx="1"', 'ixx="inf"', 1)
        .replace('izz="1"', 'izz="NaN"', 1),
        {},
        "URDF:2: <inertia ixx='inf'>: 'inf' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)\n"
        "URDF:2: <inertia izz='NaN'>: 'NaN' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)\n"
        "URDF:4: <axis xyz='0 0 1e'>: '1e' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)",
    ),
    (  # a range only warns, but urdfdom refuses the file for it; on any joint, and its effort and velocity too
        "limits-that-are-no-numbers",
        robot(
            joint("j1", "base", "a", extra='<limit lower="abc" upper="inf" effort="1" velocity="1"/>'),
            joint("j2", "a", "b", kind="continuous", extra='<limit effort="1_0" velocity="1"/>'),
        ),
        {},
        "URDF:5: <limit lower='abc'>: 'abc' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)\n"
        "URDF:5: <limit upper='inf'>: 'inf' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)\n"
        "URDF:6: <limit effort='1_0'>: '1_0' is not a number as urdfdom reads one (ASCII digits, an optional sign,"
        " point and exponent: -1.5e-3)",
    ),
    (
        "joint-without-type",
        robot(joint("j1", "base", "a")).replace(' type="revolute"', ""),
        {},
        "URDF:4: joint 'j1' has no type attribute (URDF types: revolute, continuous, prismatic, fixed, floating,"
        " planar)",
    ),
    (  # a moving one; a locked one is an independent joint, as Pinocchio reads it (_mimicked)
        "mimic-of-no-joint",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", extra='<mimic joint="zz"/>')),
        {},
        "URDF:6: joint 'j2' mimics 'zz': no joint 'zz' in the file; to import without it, lock it: end the chain"
        " before it with --tip a",
    ),
    (
        "joints-names-a-mimic-of-no-joint",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b", extra='<mimic joint="zz"/>')),
        {"joints": ["j1", "j2"]},
        "URDF:6: joint 'j2' mimics 'zz': no joint 'zz' in the file",
    ),
    # A xacro file not run through xacro read as a partial robot (its macros' links missing) with no word: its
    # first xacro element, attribute or ${...} is named, and what to do (the rest follows from it).
    (
        "xacro-expression",
        robot(joint("j1", "base", "a")).replace('<mass value="1"/>', '<mass value="${m_base}"/>', 1),
        {},
        "URDF:2: <mass value='${m_base}'> holds a xacro expression: this is a xacro file, not yet URDF; run xacro"
        " first, e.g. chaindyn import <(xacro r.urdf)",
    ),
    (  # xacro's substitution args: the first named (and what it is), not "expected 3 numbers" of an origin
        "xacro-substitution-args",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"), joint("j3", "b", "c"))
        .replace('<origin xyz="0.1 0 0"', '<origin xyz="$(arg x) 0 0"', 1)
        .replace('<link name="b">', '<link name="$( find pkg)/b">')
        .replace('<mass value="1"/>', '<mass value="$(eval 2 * m)"/>', 1),
        {},
        "URDF:2: <mass value='$(eval 2 * m)'> holds a xacro substitution $(eval ...) (the first of 3 in the file):"
        " this is a xacro file, not yet URDF; run xacro first, e.g. chaindyn import <(xacro r.urdf)",
    ),
    (
        "xacro-env-in-a-name",
        robot(joint("j1", "base", "a")).replace('<robot name="r">', '<robot name="$(env ROBOT)">'),
        {},
        "URDF:1: <robot name='$(env ROBOT)'> holds a xacro substitution $(env ...): this is a xacro file, not yet"
        " URDF; run xacro first, e.g. chaindyn import <(xacro r.urdf)",
    ),
    (  # the prefix undeclared (not namespace-well-formed, which expat does not ask): xacro's all the same
        "xacro-macro",
        robot(joint("j1", "base", "a"), joint("j2", "a", "b")).replace(
            "</robot>", '<xacro:macro name="tip" params="prefix"><link name="${prefix}c"/></xacro:macro>\n</robot>'
        ),
        {},
        "URDF:7: <xacro:macro> is a xacro element (the first of 2 in the file): this is a xacro file, not yet URDF;"
        " run xacro first, e.g. chaindyn import <(xacro r.urdf)",
    ),
    (  # xacro's namespace under another prefix; an attribute in it
        "xacro-under-another-prefix",
        robot(joint("j1", "base", "a"))
        .replace('<robot name="r">', '<robot name="r" xmlns:x="http://www.ros.org/wiki/xacro">')
        .replace('<link name="a">', '<link name="a" x:if="1">'),
        {},
        "URDF:3: <link x:if=...> is a xacro attribute: this is a xacro file, not yet URDF; run xacro first, e.g."
        " chaindyn import <(xacro r.urdf)",
    ),
]


@pytest.mark.parametrize(("written", "value"), [("+2", 2), (".5", 0.5), ("5.", 5), ("1E+2", 100), ("2.5e-1", 0.25)])
def test_every_form_of_number_urdfdom_reads_is_read(written: str, value: float) -> None:
    """The forms urdfdom reads (a sign, no digit before or after the point, an exponent) are read as it reads
    them; Pinocchio loads the same mass."""
    text = robot(joint("j1", "base", "a")).replace(
        '<link name="a"><inertial><mass value="1"/>', f'<link name="a"><inertial><mass value="{written}"/>'
    )
    values = dict(parse_spec(import_urdf("r.urdf", data=text.encode()).text, "r.yaml").values)
    assert values["m_1"] == Fraction(value) == pin.buildModelFromXML(text).inertias[1].mass


@pytest.mark.parametrize(("case", "text", "options", "expected"), BAD_URDFS, ids=[c[0] for c in BAD_URDFS])
def test_bad_urdf_gives_one_clear_line_per_problem(
    case: str, text: str, options: dict, expected: str, tmp_path: Path
) -> None:
    path = tmp_path / "r.urdf"
    path.write_text(text)
    with pytest.raises(UrdfError) as caught:
        import_urdf(path, **options)
    assert str(caught.value) == expected.replace("URDF:", f"{path}:")


def test_an_inertia_no_body_has_is_imported_with_a_warning_or_refused_only_where_the_chain_has_it(
    tmp_path: Path,
) -> None:
    """Principal moments 1, 1, 3 break the triangle inequality (I1 + I2 >= I3 for every body): vendors' files
    have such (Allegro's fingertips, PR2's sensor mounts), so the import warns, naming file:line, and goes
    on. A tensor on the base, which no equation uses, is not looked at (TIAGo's antennas are not positive
    semi-definite); nor is a singular one (a thin rod, tilted) that the file's six digits put 2e-7 below."""
    path = tmp_path / "r.urdf"
    text = (
        robot(joint("j1", "base", "a"), joint("j2", "a", "b"))
        .replace(
            '<link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0"',
            '<link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="5"',
        )
        .replace(
            '<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"',
            '<link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="3"',
        )
        .replace(
            '<link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0"',
            '<link name="b"><inertial><mass value="1"/><inertia ixx="0.5" iyy="0.5" izz="1" ixy="-0.5000004"',
        )
    )
    path.write_text(text)
    warning = (
        f"{path}:3: link 'a': its principal moments 1, 1, 3 break the triangle inequality (1 + 1 < 3: no body has"
        " such moments); imported as written"
    )
    imported = import_urdf(path)
    assert imported.warnings == (warning,)
    assert dict(parse_spec(imported.text, "r.yaml").values)["Izz1"] == 3
    result = CliRunner().invoke(main, ["import", str(path), "-o", str(tmp_path / "r.yaml")])
    assert result.exit_code == 0, result.output
    assert f"chaindyn: warning: {warning}\n" in result.stderr
    reduced = CliRunner().invoke(main, ["reduce", str(path)])  # reduce imports the URDF too, and says so
    assert reduced.exit_code in (0, 1), reduced.output
    assert f"chaindyn: warning: {warning}\n" in reduced.stderr


def test_a_joint_locked_outside_its_limits_is_imported_with_a_warning(tmp_path: Path) -> None:
    """A revolute joint merged at an angle its <limit> leaves out (at zero where the range leaves zero out, as
    a Panda's joint 4) is a pose the robot cannot take: the import goes on, with one warning naming the range;
    locked within the range, no warning."""
    path = tmp_path / "r.urdf"
    limited = joint("j3", "b", "c", extra='<limit lower="-3.0718" upper="-0.0698" effort="1" velocity="1"/>')
    path.write_text(robot(joint("j1", "base", "a"), joint("j2", "a", "b"), limited))
    line = next(k for k, text in enumerate(path.read_text().splitlines(), 1) if '<joint name="j3"' in text)
    assert import_urdf(path, joints=["j1", "j2"]).warnings == (
        f"{path}:{line}: joint 'j3' locked at 0 deg, outside its limits -176 .. -3.999 deg (--lock j3=DEG within them)",
    )
    assert import_urdf(path, joints=["j1", "j2"], locks={"j3": Fraction(-90)}).warnings == ()
    result = CliRunner().invoke(main, ["import", str(path), "--joints", "j1,j2", "-o", str(tmp_path / "r.yaml")])
    assert result.exit_code == 0 and "chaindyn: warning: " in result.stderr and "outside its limits" in result.stderr


def test_a_link_without_inertial_is_massless(tmp_path: Path) -> None:
    """No <inertial> at all is a massless link, as urdfdom reads it (an <inertial> must be whole, see above)."""
    path = tmp_path / "r.urdf"
    text = robot(joint("j1", "base", "a"), joint("j2", "a", "b"))
    path.write_text(re.sub(r'<link name="b">.*?</link>', '<link name="b"/>', text))
    values = dict(parse_spec(import_urdf(path).text, "r.yaml").values)
    assert values["m_2"] == 0 and values["Izz2"] == 0 and values["m_1"] == 1


def test_xacro_output_keeps_its_namespace_and_comments_and_imports(tmp_path: Path) -> None:
    """What xacro writes keeps the robot's xmlns:xacro, and comments may quote the macros (Bolt's file has
    <!--xacro:if value="${is_right}">): neither is unexpanded xacro, so the file imports as before."""
    path = tmp_path / "r.urdf"
    text = robot(joint("j1", "base", "a")).replace(
        '<robot name="r">',
        '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n<!--<xacro:if value="${x}">-->',
    )
    path.write_text(text)
    assert import_urdf(path).joints == ("j1",)


def test_a_moment_of_inertia_a_round_off_below_zero_is_read_as_zero(tmp_path: Path) -> None:
    """iCub's files hold ixx="-5.42101e-20" (2^-64) where a body has no inertia: an exporter's round-off of 0,
    which Pinocchio loads; the import reads it as 0 and says so, in the spec and on the terminal."""
    path = tmp_path / "r.urdf"
    text = robot(joint("j1", "base", "a"), joint("j2", "a", "b")).replace('ixx="1" iyy="1"', 'ixx="0" iyy="0"')
    path.write_text(
        text.replace(
            '<link name="b"><inertial><mass value="1"/><inertia ixx="0" iyy="0"',
            '<link name="b"><inertial><mass value="1"/><inertia ixx="-5.42101e-20" iyy="-5.42101e-20"',
        )
    )
    imported = import_urdf(path)
    assert imported.rounded == ("link 'b' ixx=-5.42101e-20", "link 'b' iyy=-5.42101e-20")
    assert "# Read as 0, a round-off below zero: link 'b' ixx=-5.42101e-20, link 'b' iyy=-5.42101e-20." in imported.text
    spec = parse_spec(imported.text, "r.yaml")
    values = dict(spec.values)
    assert (values["Ixx2"], values["Iyy2"], values["Izz2"]) == (0, 0, 1)  # body b is link 2
    result = CliRunner().invoke(main, ["import", str(path), "-o", str(tmp_path / "r.yaml")])
    assert result.exit_code == 0, result.output
    assert "  2 moments of inertia a round-off below zero (above -1e-12 kg m^2) read as 0\n" in result.stderr


def test_a_robot_named_in_characters_pdflatex_lacks_imports_as_a_spec_that_loads(tmp_path: Path) -> None:
    """The title goes into every .tex, so a robot called 机械臂 is titled by its file stem; its joint names,
    which no .tex shows, are kept as they are."""
    path = tmp_path / "arm.urdf"
    path.write_text(robot(joint("肩", "base", "a"), joint("肘", "a", "b")).replace('name="r"', 'name="机械臂 arm"'))
    spec = parse_spec(import_urdf(path).text, "arm.yaml")
    assert (spec.title, spec.meta.joints) == ("arm", "肩 肘")
    accented = path.read_text().replace('name="机械臂 arm"', 'name="Greifarm für Türen"')
    path.write_text(accented)
    assert parse_spec(import_urdf(path).text, "arm.yaml").title == "Greifarm für Türen"


def test_a_chain_deeper_than_pythons_recursion_limit_imports(tmp_path: Path) -> None:
    """5000 links, one joint in ten revolute: the walks down the tree keep their own stack, so depth does not
    matter; the 500 joints' names do not fit a header field, so meta: leaves them out and the spec loads."""
    joints = [
        joint(f"j{k}", f"l{k - 1}" if k > 1 else "base", f"l{k}", kind="revolute" if k % 10 == 0 else "fixed")
        for k in range(1, 5001)
    ]
    path = tmp_path / "r.urdf"
    path.write_text(robot(*joints))
    imported = import_urdf(path)
    assert len(imported.joints) == 500 and len(imported.locked) == 4500
    assert parse_spec(imported.text, "r").numlinks == 500


def test_import_refuses_bad_options_and_writes_nothing(tmp_path: Path) -> None:
    """--tolerance nan (click's FloatRange lets it through), and a --name the chain's own loader would refuse:
    exit 2, one line, no spec file."""
    urdf = tmp_path / "r.urdf"
    urdf.write_text(robot(joint("j1", "base", "a")))
    out = tmp_path / "r.yaml"
    runner = CliRunner()
    cases = [
        (["--tolerance", "nan"], "Invalid value for '--tolerance': nan is not a number of radians (give one in"),
        (["--name", "README"], f"{urdf}: --name 'README': 'README' is reserved for the index of the folder"),
        (["--joints", ","], f"{urdf}: --joints: no joint names given"),
    ]
    for options, expected in cases:
        result = runner.invoke(main, ["import", str(urdf), "-o", str(out), *options])
        assert result.exit_code == 2, result.output
        assert expected in result.stderr and result.stderr.count("\n") == 1 and "Traceback" not in result.output
        assert not out.exists()


def test_pi_over_2_written_to_its_last_digit_is_exact_whatever_the_tolerance(tmp_path: Path) -> None:
    """rpy 1.57079632679 (4.9e-12 rad short of pi/2, as the UR5's file writes it) is the file meaning pi/2:
    read so even with --tolerance 0, which governs rounding (1.5708), not the file's last digit."""
    turned = joint("j2", "a", "b").replace('rpy="0 0 0"', 'rpy="1.57079632679 0 0"')
    path = tmp_path / "r.urdf"
    path.write_text(robot(joint("j1", "base", "a"), turned))
    exact = import_urdf(path, tolerance=0)
    assert exact.relations == ("par", "perp") and not exact.snapped
    assert exact.text == import_urdf(path).text


@needs_robots
def test_import_for_identification_keeps_the_geometry_and_leaves_the_inertia() -> None:
    """--symbolic-inertia: the lengths and offsets stay numbers (identify needs them), the masses, COGs and
    inertias become the parameters to estimate (their numbers kept as a comment); zeros stay."""
    path = ROBOTS / "ur_description/urdf/ur5_robot.urdf"
    joints = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    spec = parse_spec(import_urdf(path, joints=joints, symbolic_inertia=True).text, "ur5")
    values = {name: value for name, value in spec.values}
    assert {name for name in values if value_is_geometry(name)} == {"L_1", "d_1", "L_2", "d_3"}
    assert all(values[name] == 0 for name in values if not value_is_geometry(name))  # Ixy1, ... of the file
    everything = dict(parse_spec(import_urdf(path, joints=joints).text, "ur5").values)
    assert {k: v for k, v in everything.items() if value_is_geometry(k)} == {
        k: v for k, v in values.items() if value_is_geometry(k)
    }
    assert everything["m_2"] == Fraction("8.393") and "m_2" not in values
    result = CliRunner().invoke(main, ["import", str(path), "--symbolic", "--symbolic-inertia"])
    assert result.exit_code == 2 and "give --symbolic or --symbolic-inertia, not both" in result.stderr


def value_is_geometry(name: str) -> bool:
    return name.startswith(("L_", "d_"))


@pytest.mark.parametrize(
    ("lock", "message"),
    [
        ("j2=abc", "--lock 'j2=abc': the angle must be a number of degrees"),
        ("j2=90,j2", "--lock 'j2': j2 is given twice"),
        (",", "--lock ',': names no joint (leave --lock out for none)"),
        ("=90", "--lock '=90': no joint is named before '='"),
        ("j2=1e400", "--lock 'j2=1e400': the angle must be within +-36000 degrees"),
        (
            "j2=1e-400",
            "--lock 'j2=1e-400': the angle must be 0 or at least 1e-50 in size (the equations' products would"
            " underflow), got 1e-400",
        ),
    ],
)
def test_cli_import_lock_options(tmp_path: Path, lock: str, message: str) -> None:
    path = tmp_path / "r.urdf"
    path.write_text(robot(joint("j1", "base", "a"), joint("j2", "a", "b"), joint("j3", "b", "c")))
    result = CliRunner().invoke(main, ["import", str(path), "--lock", lock])
    assert result.exit_code == 2 and result.stderr.startswith(f"chaindyn: error: {message}\n")
    good = CliRunner().invoke(main, ["import", str(path), "--lock", "j2=90"])
    assert good.exit_code == 0 and "j2 at 90 deg" in good.stdout and "joints j1, j3." in good.stdout
    at_zero = CliRunner().invoke(main, ["import", str(path), "--lock", "j3"])  # no angle: at 0
    assert at_zero.exit_code == 0, at_zero.output
    assert "Locked (at zero unless an angle is given) and merged into the body above them: j3." in at_zero.stdout


GRIPPER = (
    joint("j1", "base", "a"),
    joint("j2", "a", "b", axis="0 1 0"),
    joint("j3", "b", "c", axis="0 1 0"),  # a finger's master
    joint("j4", "c", "d", axis="0 1 0", extra='<mimic joint="j3" multiplier="2" offset="{offset}"/>'),
)


@pytest.mark.parametrize(("master", "offset", "where"), [(30, "0", 60), (0, "0.5", math.degrees(0.5))])
def test_a_locked_mimic_joint_is_where_its_master_puts_it(
    tmp_path: Path, master: int, offset: str, where: float
) -> None:
    """j4 follows j3 (2 x j3 + offset): with j3 locked, j4's body merges at its master's pose, as if the file
    had no mimic and --lock said where j4 is; at 0 it merged in the wrong place, with no word."""
    mimic = tmp_path / "mimic.urdf"
    mimic.write_text(robot(*GRIPPER).replace("{offset}", offset))
    plain = tmp_path / "plain.urdf"
    plain.write_text(robot(*GRIPPER[:3], GRIPPER[3].split("<mimic")[0] + "</joint>"))
    followed = import_urdf(mimic, joints=["j1", "j2"], locks={"j3": Fraction(master)})
    placed = import_urdf(plain, joints=["j1", "j2"], locks={"j3": Fraction(master), "j4": Fraction(where)})
    assert dict(parse_spec(followed.text, "m").values) == dict(parse_spec(placed.text, "p").values)
    assert parse_spec(followed.text, "m").links == parse_spec(placed.text, "p").links
    assert "j4 at " in followed.text


def test_a_mimic_joint_that_cannot_be_held_is_named(tmp_path: Path) -> None:
    """Locked by --lock where its master does not put it, or following a joint that moves: one line each."""
    path = tmp_path / "mimic.urdf"
    path.write_text(robot(*GRIPPER).replace("{offset}", "0"))
    runner = CliRunner()
    result = runner.invoke(main, ["import", str(path), "--joints", "j1,j2", "--lock", "j3=30,j4=10"])
    assert result.exit_code == 2 and result.stderr == (
        f"chaindyn: error: {path}: --lock 'j4': it mimics 'j3', which puts it at 60 deg, not 10 (leave it out of"
        " --lock)\n"
    )
    result = runner.invoke(main, ["import", str(path), "--joints", "j1,j2,j3"])
    assert result.exit_code == 2 and result.stderr == (
        f"chaindyn: error: {path}:10: joint 'j4' mimics 'j3', which moves: it moves too, and chaindyn models"
        " independent joints only (lock 'j3' too: leave it out of --joints: --joints j1,j2)\n"
    )


def _advice(message: str) -> list[list[str]]:
    """The options a hint tells the user to give (--tip LINK, --joints A,B, --lock A), each as argv."""
    return [option.split() for option in re.findall(r"--(?:tip|joints|lock) [\w=.-]+(?:,[\w=.-]+)*", message)]


#: j3 (a finger's master) and j5 below it, which mimics it; j6 moves below both, and j4 on a branch of c
#: mimics j3 too: the chain to f or to g holds j3 moving, which its mimics cannot follow.
MIMIC_BELOW = (
    joint("j1", "base", "a"),
    joint("j2", "a", "b", axis="0 1 0"),
    joint("j3", "b", "c", axis="0 1 0"),
    joint("j5", "c", "e", axis="0 1 0", extra='<mimic joint="j3" multiplier="-1"/>'),
    joint("j6", "e", "f", axis="0 1 0"),
    joint("j4", "c", "g", axis="0 1 0", extra='<mimic joint="j3"/>'),
)


@pytest.mark.parametrize(
    "asked",
    [["--tip", "f"], ["--joints", "j1,j2,j3,j6"], ["--tip", "g"], ["--tip", "c"]],
    ids=["tip", "joints", "tip-to-the-other-mimic", "tip-above-both-mimics"],
)
def test_a_mimic_hint_given_literally_imports(tmp_path: Path, asked: list[str]) -> None:
    """The hint for a mimic whose master moves names the master and options that lock it: each, given as
    written, imports (it used to say --tip <the mimic's parent>, which kept the master moving: the same
    error again)."""
    path = tmp_path / "mimic.urdf"
    path.write_text(robot(*MIMIC_BELOW))
    runner = CliRunner()
    refused = runner.invoke(main, ["import", str(path), *asked])
    assert refused.exit_code == 2 and "'j3'" in refused.stderr, refused.output
    options = _advice(refused.stderr)
    assert options, refused.stderr
    for option in options:
        argv = option if option[0] != "--lock" else [*asked, *option]  # --lock goes with what was asked
        result = runner.invoke(main, ["import", str(path), *argv])
        assert result.exit_code == 0, (option, result.output)
        assert "j3" not in parse_spec(result.stdout, "m").meta.joints.split()


@needs_robots
def test_romeos_finger_hint_ends_the_chain_above_the_hand() -> None:
    """Romeo's LFinger12 and LFinger13 mimic LHand, on the path to LFinger13Link: the hint is --tip l_wrist,
    above LHand (--tip LFinger11Link kept LHand moving, and its thumb's mimics failed)."""
    path = ROBOTS / "romeo_description/urdf/romeo.urdf"
    with pytest.raises(UrdfError) as refused:
        import_urdf(path, tip="LFinger13Link")
    assert all(
        line.endswith("lock it and 'LHand', which it moves with: end the chain above 'LHand' with --tip l_wrist")
        for line in str(refused.value).splitlines()
    ), str(refused.value)
    with pytest.raises(UrdfError) as then:  # Romeo's shoulder is skewed; no word of a mimic any more
        import_urdf(path, tip="l_wrist")
    assert "mimic" not in str(then.value) and "'LShoulderPitch': its axis is at 99.079 deg" in str(then.value)


@pytest.mark.parametrize("name", ["2024", "63", "1.5", "on", "yes", "true", "null", "1e3"])
def test_a_name_yaml_reads_as_no_string_is_imported_as_a_name(tmp_path: Path, name: str) -> None:
    """name: is written quoted, as title: is: a bare 2024 or on is a number or a boolean in YAML, which the
    spec's name: refuses; as --name and as the robot's name."""
    path = tmp_path / "r.urdf"
    path.write_text(robot(joint("j1", "base", "a")))
    assert parse_spec(import_urdf(path, name=name).text, "r").name == name
    path.write_text(robot(joint("j1", "base", "a")).replace('<robot name="r">', f'<robot name="{name}">'))
    assert parse_spec(import_urdf(path).text, "r").name == name


@pytest.mark.parametrize("named", [True, False], ids=["named", "unnamed"])
def test_a_urdf_from_a_pipe_is_not_named_by_its_descriptor(tmp_path: Path, named: bool) -> None:
    """<(cat ur5.urdf) is /dev/fd/63: its last part is no file name. The spec's comment, meta.source and the
    import's line say it came from a pipe; a robot without a name is called robot, not 63."""
    text = robot(joint("j1", "base", "a"))
    text = text if named else text.replace('<robot name="r">', "<robot>")
    read, write = os.pipe()
    os.write(write, text.encode())
    os.close(write)
    try:
        result = CliRunner().invoke(main, ["import", f"/dev/fd/{read}"])
    finally:
        os.close(read)
    assert result.exit_code == 0, result.output
    spec = parse_spec(result.stdout, "r")
    assert spec.name == ("r" if named else "robot") and spec.meta.source == "a pipe"
    assert result.stdout.startswith("# Imported by chaindyn from a pipe: joints j1.")
    assert result.stderr.startswith(f"/dev/fd/{read}: 1 joint (j1);")


def test_a_locked_mimic_is_spoken_of_through_its_master(tmp_path: Path) -> None:
    """A mimic cannot take a --lock of its own, so: outside its limits, the hint names its master; --joints'
    list of choices leaves it out; its angle from a radian offset reads to 12 digits, not the float's 50."""
    limits = '<limit lower="-0.5" upper="0" effort="1" velocity="1"/>'
    path = tmp_path / "mimic.urdf"
    mimic = joint("j4", "c", "d", axis="0 1 0", extra=f'<mimic joint="j3" multiplier="2" offset="0.3"/>{limits}')
    path.write_text(robot(*GRIPPER[:3], mimic))
    line = next(k for k, text in enumerate(path.read_text().splitlines(), 1) if '<joint name="j4"' in text)
    imported = import_urdf(path, joints=["j1", "j2"], locks={"j3": Fraction(10)})
    assert imported.warnings == (
        f"{path}:{line}: joint 'j4' locked at 37.1887338539 deg, outside its limits -28.65 .. 0 deg (it mimics"
        " 'j3': --lock j3 where it puts this joint within them)",
    )
    assert "j3 at 10 deg, j4 at 37.1887338539 deg." in imported.text
    with pytest.raises(UrdfError) as refused:
        import_urdf(path, joints=["j1", "nope"])
    assert str(refused.value) == f"{path}: --joints: no joint 'nope' (revolute joints: j1, j2, j3)"


def test_numbers_urdfdom_cannot_read_for_their_white_space_are_imported_with_a_warning(tmp_path: Path) -> None:
    """urdfdom reads a number to the end of its text and splits vectors at spaces only: mass value="1 " and an
    origin with a tab (&#9;) are refused, and Pinocchio builds the link without its <inertial> (mass 0), where
    the import reads the numbers as written. Each such number is a warning naming its line (they passed
    silently, so equations and Pinocchio's model of the same file differed without a word)."""
    text = robot(joint("j1", "base", "a")).replace(
        '<link name="a"><inertial><mass value="1"/>', '<link name="a"><inertial><mass value="1 "/>'
    )
    assert pin.buildModelFromXML(text).inertias[1].mass == 0  # what urdfdom leaves of the link
    text = text.replace('<origin xyz="0.1 0 0"', '<origin xyz="0.1&#9;0 0"')
    with pytest.raises(ValueError, match="does not contain a valid URDF model"):  # the joint refused: the file
        pin.buildModelFromXML(text)
    urdf = tmp_path / "spaced.urdf"
    urdf.write_text(text)
    lines = text.splitlines()
    mass_line = next(k for k, line in enumerate(lines, 1) if 'mass value="1 "' in line)
    origin_line = next(k for k, line in enumerate(lines, 1) if "&#9;" in line)
    imported = import_urdf(urdf)
    assert imported.warnings == (
        f"{urdf}:{mass_line}: <mass value='1 '>: urdfdom (ROS, Pinocchio) cannot read it (white space after the"
        " number), so they do not load this file as chaindyn does; imported as written",
        f"{urdf}:{origin_line}: <origin xyz='0.1\\t0 0'>: urdfdom (ROS, Pinocchio) cannot read it (a tab or line"
        " break between numbers), so they do not load this file as chaindyn does; imported as written",
    )
    assert "m_1: 1" in imported.text
    assert import_urdf(tmp_path / "plain.urdf", data=robot(joint("j1", "base", "a")).encode()).warnings == ()


def test_a_revolute_joint_without_limit_is_imported_with_a_warning(tmp_path: Path) -> None:
    """urdfdom (ROS, Pinocchio) refuses a file with a revolute joint without <limit>: what else reads it will
    not load it, so import says so, at the joint (in the chain or not), and imports it as a joint without a
    range; one joint is counted in the singular."""
    urdf = tmp_path / "r.urdf"
    bare, bent, fixed = (
        joint("j1", "base", "a", extra="nolimit"),
        joint("j2", "a", "b", axis="0 1 0"),
        joint("f", "b", "c", "fixed"),
    )
    urdf.write_text(robot(bare, bent, fixed))
    line = next(k for k, text in enumerate(urdf.read_text().splitlines(), 1) if '<joint name="j1"' in text)
    imported = import_urdf(urdf)
    assert imported.warnings == (
        f"{urdf}:{line}: joint 'j1': a revolute joint without <limit>, which urdfdom (ROS, Pinocchio) refuses: give"
        " it one, or make it continuous; imported as a joint without a range",
    )
    result = CliRunner().invoke(main, ["import", str(urdf), "--joints", "j1", "-o", str(tmp_path / "r.yaml")])
    assert result.exit_code == 0, result.output
    assert "r.urdf: 1 joint (j1); relations one joint; 2 fixed or locked joints merged" in result.stderr
    assert f"; wrote {tmp_path / 'r.yaml'}\n" in result.stderr
    again = CliRunner().invoke(main, ["import", str(urdf), "--joints", "j1", "-o", str(tmp_path / "r.yaml")])
    assert f"merged; {tmp_path / 'r.yaml'} unchanged\n" in again.stderr  # it said 'wrote' of the file it left
    assert f"chaindyn: warning: {imported.warnings[0]}" in result.stderr
    result = CliRunner().invoke(main, ["import", str(urdf), "--joints", "j2", "-o", str(tmp_path / "s.yaml")])
    assert "r.urdf: 1 joint (j2); relations one joint; 2 fixed or locked joints merged" in result.stderr
    assert f"chaindyn: warning: {imported.warnings[0]}" in result.stderr
    urdf.write_text(robot(joint("j1", "base", "a"), bent, fixed))
    assert import_urdf(urdf).warnings == ()


def test_cli_import_and_export(tmp_path: Path) -> None:
    urdf = tmp_path / "r.urdf"
    urdf.write_text(robot(joint("j1", "base", "a"), joint("j2", "a", "b", axis="0 1 0")))
    runner = CliRunner()
    result = runner.invoke(main, ["import", str(urdf), "-o", str(tmp_path / "r.yaml")])
    assert result.exit_code == 0, result.output
    assert "r.urdf: 2 joints (j1, j2); relations perp; 0 fixed or locked joints merged" in result.stderr
    spec = (tmp_path / "r.yaml").read_text()
    assert 'name: "r"\n' in spec and "m_2: 1\n" in spec
    result = runner.invoke(main, ["export", str(tmp_path / "r.yaml"), "--urdf"])
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith('<?xml version="1.0"?>') and 'type="revolute"' in result.stdout
    result = runner.invoke(main, ["export", str(tmp_path / "r.yaml"), "--urdf", "--set", "L_1=long"])
    assert result.exit_code == 2 and "--set 'L_1=long': expected NAME=NUMBER, e.g. L_1=0.425" in result.stderr
    result = runner.invoke(main, ["export", str(tmp_path / "r.yaml"), "--urdf", "--set", "m_2=-1"])
    assert (
        result.exit_code == 2
        and result.stderr == "chaindyn: error: --set 'm_2=-1': must not be negative (a mass), got -1\n"
    )
    result = runner.invoke(main, ["export", str(tmp_path / "r.yaml"), "--urdf", "--set", "m_2=1", "--set", "m_2=2"])
    assert result.exit_code == 2 and result.stderr == "chaindyn: error: --set 'm_2=2': m_2 is given twice\n"
    result = runner.invoke(main, ["import", str(tmp_path / "missing.urdf")])
    assert result.exit_code == 2 and result.stderr.startswith("chaindyn: error: ") and "Traceback" not in result.output


def test_export_says_a_set_number_nothing_uses(tmp_path: Path) -> None:
    """dnepar2's L_2 places nothing (the tip's COG is Lcog2 from its joint): --set L_2 changes no byte of the
    URDF, and export says so rather than let it pass as if it counted."""
    spec = Path(__file__).resolve().parents[1] / "specs" / "twolink" / "dnepar2.yaml"
    numbers = ["--set", "L_1=0.3", "--set", "Lcog1=0.1", "--set", "m_1=1", "--set", "Lcog2=0.2", "--set", "m_2=1"]
    runner = CliRunner()
    plain = runner.invoke(main, ["export", str(spec), "--urdf", *numbers])
    extra = runner.invoke(main, ["export", str(spec), "--urdf", *numbers, "--set", "L_2=123.25"])
    assert plain.exit_code == extra.exit_code == 0 and plain.stdout == extra.stdout and plain.stderr == ""
    assert extra.stderr == "chaindyn: --set L_2: no effect on this chain's URDF (no joint, COG or inertia uses it)\n"


#: A two-link full-inertia spec; link 2's six entries are filled in per case (under values: or with --set).
_FULL = "name: arm\nlinks: [{}, {relation: perp}]\ninertia: full\ncog: 0.5\nvalues:\n" + "".join(
    f"  {name}: {number}\n"
    for name, number in [("L_1", 0.5), ("m_1", 1), ("L_2", 0.4), ("m_2", 1)]
    + [(f"I{axis}1", 0.1 if axis[0] == axis[1] else 0) for axis in ("xx", "xy", "xz", "yy", "yz", "zz")]
)
_LINK2 = ("Ixx2", "Ixy2", "Ixz2", "Iyy2", "Iyz2", "Izz2")
_NOT_PSD = (
    "link 'link2' (Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2): its inertia is not positive semi-definite (principal moments"
    " -4.9, 0.1, 5.1): a negative moment of inertia about some axis, which no body has"
)
_TRIANGLE = (
    "link 'link2' (Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2): its principal moments 0.1, 0.1, 1 break the triangle"
    " inequality (0.1 + 0.1 < 1: no body has such moments); exported as written, but MuJoCo refuses it (inertia"
    " must satisfy A + B >= C)"
)


@pytest.mark.parametrize(
    ("written", "settings", "error", "warning"),
    [
        pytest.param(  # all six numbers under values:, not PSD: the spec itself is refused, at its first entry
            {"Ixx2": 0.1, "Ixy2": 5, "Ixz2": 0, "Iyy2": 0.1, "Iyz2": 0, "Izz2": 0.1},
            [],
            "{spec}:16:3: values: link 2 (Ixx2, Ixy2, Ixz2, Iyy2, Iyz2, Izz2): its inertia is not positive"
            " semi-definite (principal moments -4.9, 0.1, 5.1): a negative moment of inertia about some axis,"
            " which no body has",
            None,
            id="values-not-psd",
        ),
        pytest.param(  # the audit's repro: values: PSD, --set makes it not
            {"Ixx2": 0.1, "Ixy2": 0, "Ixz2": 0, "Iyy2": 0.1, "Iyz2": 0, "Izz2": 0.1},
            ["Ixy2=5"],
            "{spec}: --set Ixy2: " + _NOT_PSD,
            None,
            id="set-not-psd",
        ),
        pytest.param(  # values: leaves Ixy2 a parameter: nothing can be said of the spec; --set completes it
            {"Ixx2": 0.1, "Ixz2": 0, "Iyy2": 0.1, "Iyz2": 0, "Izz2": 0.1},
            ["Ixy2=5"],
            "{spec}: --set Ixy2: " + _NOT_PSD,
            None,
            id="set-completes-not-psd",
        ),
        pytest.param(
            {"Ixx2": 0.1, "Ixy2": 0, "Ixz2": 0, "Iyy2": 0.1, "Iyz2": 0, "Izz2": 0.1},
            ["Izz2=1"],
            None,
            "{spec}: " + _TRIANGLE,
            id="set-breaks-triangle",
        ),
        pytest.param(
            {"Ixx2": 0.1, "Ixy2": 0, "Ixz2": 0, "Iyy2": 0.1, "Iyz2": 0, "Izz2": 1},
            [],
            None,
            "{spec}: " + _TRIANGLE,
            id="values-break-triangle",
        ),
    ],
)
def test_export_refuses_an_inertia_no_body_has_and_warns_of_one_mujoco_refuses(
    written: dict[str, float], settings: list[str], error: str | None, warning: str | None, tmp_path: Path
) -> None:
    """A full inertia whose six entries are numbers (values:, --set) and not positive semi-definite is refused,
    as import refuses such a URDF: values: and --set checked only each entry's sign. One that breaks the
    triangle inequality is written with a warning, as import warns: MuJoCo refuses it."""
    spec = tmp_path / "arm.yaml"
    spec.write_text(_FULL + "".join(f"  {name}: {number}\n" for name, number in written.items()))
    out = tmp_path / "arm.urdf"
    args = ["export", str(spec), "--urdf", "-o", str(out), *(a for s in settings for a in ("--set", s))]
    result = CliRunner().invoke(main, args)
    if error is not None:
        assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {error.format(spec=spec)}\n")
        assert not out.exists()
    else:
        assert result.exit_code == 0, result.output
        assert result.stderr == f"chaindyn: warning: {warning.format(spec=spec)}\n"
        assert out.exists()


TWO = "links: [{}, {relation: perp}]\nvalues: {L_1: 0.5, Lcog1: 0.2, m_1: 1, Lcog2: 0.3, m_2: 2, L_2: 0.4}\n"


@pytest.mark.parametrize(
    "folder", ["my--specs", "ctl\x1bdir", os.fsdecode(b"bad\xffdir")], ids=["dashes", "control", "bytes"]
)
def test_export_writes_well_formed_xml_whatever_the_name_or_path(folder: str, tmp_path: Path) -> None:
    """`--` may not stand in an XML comment, nor a control character or a path's undecodable byte: a chain
    named a--b, or a spec in such a folder, made a file that ElementTree and our own import refused (Pinocchio
    and MuJoCo are lenient), or a traceback."""
    import xml.etree.ElementTree as ElementTree

    folder = tmp_path / folder
    folder.mkdir()
    spec = folder / "arm-.yaml"
    spec.write_text("name: a--b-\n" + TWO)
    out = tmp_path / "a.urdf"
    result = CliRunner().invoke(main, ["export", str(spec), "--urdf", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert ElementTree.parse(out).getroot().get("name") == "a--b-"
    assert import_urdf(out).joints == ("joint1", "joint2")


def test_an_exported_massless_link_loads_in_mujoco() -> None:
    """A massless link (reduce --massless, a URDF link without <inertial>) is a chain's own; MuJoCo refused
    the export ("mass and inertia of moving bodies must be larger than mjMINVAL") until it bounded the mass."""
    mujoco = require_module("mujoco", "MuJoCo is not installed (test extras)")
    spec = parse_spec("name: massless\n" + TWO.replace("m_2: 2", "m_2: 0"), "massless.yaml")
    text = export_urdf(spec)
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    data.qpos[:] = (0.3, -1.1)
    mujoco.mj_forward(model, data)
    full = np.zeros((2, 2))
    mujoco.mj_fullM(model, data, full)
    mine = ours(spec, {}, np.array([[0.3, -1.1]]), np.zeros((1, 2)))["M"][0]
    assert np.max(np.abs(full - mine)) < 1e-9


def test_export_warns_that_a_urdf_loses_the_rotor_inertias(tmp_path: Path) -> None:
    spec = tmp_path / "geared.yaml"
    spec.write_text("name: geared\narmature: 1\n" + TWO.replace("L_2: 0.4}", "L_2: 0.4, Ia_1: 0.25, Ia_2: 0}"))
    result = CliRunner().invoke(main, ["export", str(spec), "--urdf", "-o", str(tmp_path / "g.urdf")])
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"chaindyn: warning: {spec}: a URDF has no field for a rotor's inertia: Ia_1 = 0.25 (joint1) written as"
        " comments only; a simulator loading the file leaves them out of M unless set by hand (Pinocchio's"
        " model.armature, MuJoCo's joint armature)\n"
    )


@pytest.mark.parametrize("command", ["export", "import"])
def test_out_dash_is_standard_output(command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """-o - writes to standard output, as without -o; it wrote a file named `-`."""
    monkeypatch.chdir(tmp_path)
    Path("two.yaml").write_text("name: two\n" + TWO)
    Path("two.urdf").write_text(export_urdf(parse_spec("name: two\n" + TWO, "two.yaml")))
    args = ["export", "two.yaml", "--urdf"] if command == "export" else ["import", "two.urdf"]
    plain = CliRunner().invoke(main, args)
    dash = CliRunner().invoke(main, [*args, "-o", "-"])
    assert plain.exit_code == dash.exit_code == 0, dash.output
    assert dash.stdout == plain.stdout and dash.stdout.startswith("<?xml" if command == "export" else "#")
    assert not Path("-").exists()


TILTED_BY = """<robot name="tilt">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0" rpy="{rpy}"/>
    <axis xyz="{axis}"/></joint>
</robot>"""


@pytest.mark.parametrize(
    ("rpy", "axis"),
    [("5e-5 0 0", "0 0 1"), ("0 0 0", "0 -5e-5 1"), ("0 0 0", "0 -1 -4.37114e-08")],
    ids=["rpy", "axis", "romeo-axis"],
)
def test_an_axis_read_as_its_quarter_turn_is_said_as_an_angle_is(rpy: str, axis: str) -> None:
    """An axis a little off a quarter turn is read as that quarter turn, as an rpy angle is, and the import
    says so in the spec and on stderr: it was rounded silently (the README: it "says how many and how far")."""
    imported = import_urdf("tilt.urdf", data=TILTED_BY.format(rpy=rpy, axis=axis).encode())
    assert len(imported.snapped) == 1
    assert "# 1 angles within 0.0001 rad of a multiple of 90 deg were read as that multiple" in imported.text


def test_an_axis_a_lock_turned_off_the_family_says_the_lock_did_it(tmp_path: Path) -> None:
    """j2 locked at 30 deg tilts j3's axis by 30 deg from j1's: the error named only the file's axis."""
    third = (
        '  <link name="c"/>\n  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>'
        '<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/></joint>\n</robot>'
    )
    text = TILTED_BY.format(rpy="0 0 0", axis="1 0 0").replace("</robot>", third)
    path = tmp_path / "tilt.urdf"
    path.write_text(text)
    result = CliRunner().invoke(main, ["import", str(path), "--lock", "j2=30"])
    assert result.exit_code == 2
    assert result.stderr.endswith("(--lock turned it there: j2 at 30 deg)\n"), result.stderr
    assert CliRunner().invoke(main, ["import", str(path), "--lock", "j2=90"]).exit_code == 0


def test_an_axis_skewed_in_the_file_is_not_blamed_on_a_lock(tmp_path: Path) -> None:
    """j3's axis (0 1 1) is 45 deg off whatever j2 is locked at: the file's fault, not --lock's."""
    third = (
        '  <link name="c"/>\n  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>'
        '<origin xyz="0.2 0 0"/><axis xyz="0 1 1"/></joint>\n</robot>'
    )
    path = tmp_path / "skew.urdf"
    path.write_text(TILTED_BY.format(rpy="0 0 0", axis="0 0 1").replace("</robot>", third))
    result = CliRunner().invoke(main, ["import", str(path), "--lock", "j2=30"])
    assert result.exit_code == 2
    assert "its axis is at 45 deg" in result.stderr and "--lock turned it" not in result.stderr


@needs_robots
def test_a_hint_too_long_to_list_names_the_joints_to_leave_out() -> None:
    """TIAGo's arm stands on a prismatic torso: the joints to keep make a list no one types, so the hint says
    which to leave out - the torso itself, which the list once left out of what it named (it ended in an
    empty "leaving out ")."""
    path = ROBOTS / "tiago_description/robots/tiago.urdf"
    result = CliRunner().invoke(main, ["import", str(path), "-o", "-"])
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.startswith(f"chaindyn: error: {path}:754: joint 'torso_lift_joint' is prismatic: ")
    assert result.stderr.endswith(
        "; to import without it, lock it: name the joints to keep with --joints, leaving out 'torso_lift_joint'\n"
    ), result.stderr
