"""`chaindyn identify`: torques simulated by Pinocchio's RNEA from random true parameters along exciting
trajectories (sums of sinusoids) give the base parameters back; bad data files give one clear line each."""

from __future__ import annotations

import json
import math
import re
import warnings
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from click.testing import CliRunner
from pin_engine import build_model, random_parameters, random_trees

from chaindyn_cli import ChainSpec, load_spec
from chaindyn_cli.cli import main
from chaindyn_cli.engine.regressor import base_for_gravity, regressor
from chaindyn_cli.identify import Samples, column_names, identify, identify_file
from chaindyn_cli.model import symbols

REPO_ROOT = Path(__file__).resolve().parents[1]
PLANAR = REPO_ROOT / "specs/threelink/dneplanar3.yaml"
PUBLISHED = ("dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3")
TREE = next(t for t in random_trees(seed=20250321, count=20, max_links=5) if t.numlinks == 5)


def trajectory(n: int, rng: np.random.Generator, count: int = 400, harmonics: int = 5) -> tuple[np.ndarray, ...]:
    """q, qd, qdd along a finite Fourier series per joint (base frequency 0.1 Hz, 20 s): exciting, smooth."""
    t = np.linspace(0.0, 20.0, count)
    w = 2 * np.pi * 0.1 * np.arange(1, harmonics + 1)
    a = rng.uniform(-1.0, 1.0, (n, harmonics)) / np.arange(1, harmonics + 1)
    b = rng.uniform(-1.0, 1.0, (n, harmonics)) / np.arange(1, harmonics + 1)
    offset = rng.uniform(-1.0, 1.0, n)
    phase = np.outer(t, w)  # samples x harmonics
    q = offset + np.sin(phase) @ a.T + np.cos(phase) @ b.T
    qd = (np.cos(phase) * w) @ a.T - (np.sin(phase) * w) @ b.T
    qdd = -(np.sin(phase) * w**2) @ a.T - (np.cos(phase) * w**2) @ b.T
    return q, qd, qdd


def tilting_gravity(count: int) -> np.ndarray:
    """9.81 m/s^2 from a slowly tilting and turning base, so that every gravity column is excited."""
    t = np.linspace(0.0, 20.0, count)
    tilt, turn = 0.8 + 0.6 * np.sin(0.3 * t), 0.5 * t
    return 9.81 * np.column_stack([np.sin(tilt) * np.cos(turn), np.sin(tilt) * np.sin(turn), np.cos(tilt)])


def simulate(
    spec: ChainSpec,
    values: dict,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    g: np.ndarray,
    rotors: np.ndarray | None = None,
) -> np.ndarray:
    """Joint torques from Pinocchio's RNEA (the independent engine), gravity g the base's upward acceleration;
    `rotors`: each joint's rotor inertia, as Pinocchio's own armature model (added to M's diagonal)."""
    chain = build_model(spec, values)
    if rotors is not None:
        armature = np.zeros(chain.model.nv)
        armature[chain.order] = rotors
        chain.model.armature = armature
        chain.data = chain.model.createData()
    torques = []
    for k in range(q.shape[0]):
        chain.model.gravity.linear = -np.asarray(g[k], dtype=float)
        position, rate, accel = (np.empty(chain.nq) for _ in range(3))
        position[chain.order], rate[chain.order], accel[chain.order] = q[k], qd[k], qdd[k]
        torques.append(np.array(pin.rnea(chain.model, chain.data, position, rate, accel))[chain.order])
    return np.array(torques)


def write_csv(
    path: Path, n: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray, g: np.ndarray | None = None
) -> Path:
    header = list(column_names(n)) + (["g_x", "g_y", "g_z"] if g is not None else [])
    table = np.hstack([q, qd, qdd, tau] + ([g] if g is not None else []))
    path.write_text(",".join(header) + "\n" + "".join(",".join(map(repr, row.tolist())) + "\n" for row in table))
    return path


def length_options(spec: ChainSpec, values: dict) -> list[str]:
    """--value NAME=NUMBER for every kinematic symbol (the shortest decimal that round-trips the float)."""
    return [option for k in regressor(spec).kinematic for option in ("--value", f"{k}={values[k]!r}")]


def true_base(spec: ChainSpec, values: dict) -> dict[str, float]:
    base = regressor(spec).base
    return {b.name: float(base.definitions[b].xreplace(values)) for b in base.parameters}


def run_json(arguments: list[str]) -> dict:
    result = CliRunner().invoke(main, ["identify", *arguments, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def experiment(
    spec: ChainSpec, seed: int, tmp_path: Path, noise: float = 0.0, gravity: np.ndarray | None = None
) -> tuple[dict[sp.Symbol, float], Path]:
    rng = np.random.default_rng(seed)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    g = tilting_gravity(q.shape[0]) if gravity is None else np.tile(gravity, (q.shape[0], 1))
    tau = simulate(spec, values, q, qd, qdd, g) + rng.normal(0.0, noise, q.shape) * (noise > 0)
    path = write_csv(tmp_path / f"{spec.name}.csv", spec.numlinks, q, qd, qdd, tau, g if gravity is None else None)
    return values, path


@pytest.mark.parametrize("name", PUBLISHED)
def test_noise_free_samples_give_the_base_parameters_back(name: str, tmp_path: Path) -> None:
    spec = load_spec(REPO_ROOT / f"specs/threelink/{name}.yaml")
    values, path = experiment(spec, 1, tmp_path)
    result = run_json([str(spec.source), str(path), *length_options(spec, values)])
    truth = true_base(spec, values)
    estimates = {p["name"]: p for p in result["parameters"]}
    assert list(estimates) == list(truth)
    for beta, value in truth.items():
        assert abs(estimates[beta]["estimate"] - value) <= 1e-8 * max(1.0, abs(value)), beta
        assert sp.sympify(estimates[beta]["definition"]) == sp.sympify(
            sp.sstr(regressor(spec).base.definitions[symbols.by_name(beta)])
        )
    assert result["samples"] == 400 and result["equations"] == 1200
    assert 1 <= result["condition_number"] < 1e6 and result["residual_rms"] < 1e-9
    assert result["fixed"] == [] and result["not_excited"] == []
    assert result["values"] == {str(k): values[k] for k in regressor(spec).kinematic}


def test_noise_free_samples_of_a_five_link_tree_with_inertia(tmp_path: Path) -> None:
    values, path = experiment(TREE, 2, tmp_path)
    reg = regressor(TREE)
    fixed = [f"{k}={values[k]!r}" for k in reg.kinematic]  # the Python API takes NAME=NUMBER items
    result = identify_file(TREE, path, fixed)
    truth = true_base(TREE, values)
    assert [str(e.parameter) for e in result.estimates] == list(truth)
    for e in result.estimates:
        assert abs(e.value - truth[str(e.parameter)]) <= 1e-8 * max(1.0, abs(truth[str(e.parameter)]))


@pytest.mark.parametrize("name", PUBLISHED)
def test_noisy_samples_give_estimates_within_three_standard_deviations(name: str, tmp_path: Path) -> None:
    """Gaussian noise of 0.05 N m on every torque: each estimate within 3 of its standard deviations of the
    truth, and the standard deviations small (the data determine beta)."""
    spec = load_spec(REPO_ROOT / f"specs/threelink/{name}.yaml")
    values, path = experiment(spec, 3, tmp_path, noise=0.05)
    result = run_json([str(spec.source), str(path), *length_options(spec, values)])
    truth = true_base(spec, values)
    for p in result["parameters"]:
        error = abs(p["estimate"] - truth[p["name"]])
        assert 0 < p["std"] < 0.01 * max(1.0, abs(truth[p["name"]])), p
        assert error <= 3 * p["std"], (p, truth[p["name"]])
    assert 0.04 < result["residual_rms"] < 0.06  # the noise level, seen in the residuals


def test_constant_gravity_leaves_gravity_only_parameters_unexcited(tmp_path: Path) -> None:
    """A robot on the floor (g = 9.81 along z, the default of a spec with gravity: all): joint 1 turns about
    the vertical, so MX_1R never enters a torque; it is reported, the rest is estimated."""
    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    values, path = experiment(spec, 4, tmp_path, gravity=np.array([0.0, 0.0, 9.81]))
    result = run_json([str(spec.source), str(path), *length_options(spec, values)])
    assert [p["name"] for p in result["silent"]] == ["MX_1R"] and result["not_excited"] == []
    assert not result["ill_conditioned"]
    text = CliRunner().invoke(main, ["identify", str(spec.source), str(path), *length_options(spec, values)]).output
    assert (
        "enter no torque with gravity (0, 0, 9.81) in every sample, whatever the motion (not estimated): MX_1R\n"
        in text
    )
    assert "not excited by these samples" not in text  # a still joint's words, not the floor's
    truth = true_base(spec, values)
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]]))


def test_gravity_columns_that_only_carry_an_imus_noise_are_a_warning(tmp_path: Path) -> None:
    """A robot on the floor whose log has g_x, g_y, g_z from an IMU, 0.01 m/s^2 of noise on 9.81: the samples
    then 'excite' MX_1R through the noise alone, and its estimate is far off however small its deviation. The
    report says which parameters rest on so small a change; a tilting base (tens of percent) gets no warning."""
    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    rng = np.random.default_rng(5)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    steady = np.tile([0.0, 0.0, 9.81], (q.shape[0], 1))
    tau = simulate(spec, values, q, qd, qdd, steady) + rng.normal(0.0, 0.05, q.shape)
    logged = steady + rng.normal(0.0, 0.01, steady.shape)
    path = write_csv(tmp_path / "imu.csv", 3, q, qd, qdd, tau, logged)
    arguments = [str(spec.source), str(path), *length_options(spec, values)]
    result = run_json(arguments)
    assert result["gravity_barely_varies"]["parameters"] == ["MX_1R"]
    assert 0.01 < result["gravity_barely_varies"]["change"] < 0.1
    text = CliRunner().invoke(main, ["identify", *arguments]).output
    assert "warning: gravity changes by at most " in text
    assert " m/s^2 across the samples, which may be sensor noise; MX_1R reaches the torques only through that" in text
    truth, tilted = experiment(spec, 1, tmp_path)  # a tilting base: every column excited, no warning
    assert run_json([str(spec.source), str(tilted), *length_options(spec, truth)])["gravity_barely_varies"] is None


def true_base_for_gravity(spec: ChainSpec, values: dict, g: tuple[float, float, float]) -> dict[str, float]:
    base = base_for_gravity(regressor(spec), [Fraction(repr(w)) for w in g])
    return {b.name: float(base.definitions[b].xreplace(values)) for b in base.parameters}


#: A UR5's first three joints in the family's words: link 1's COG on joint 1's axis, joint 2 at L_1 from it.
SHOULDER = """\
name: shoulder3
links:
  - {cog: [0, 0, 0]}
  - {relation: perpz}
  - {relation: par}
cog: 0
inertia: 1
"""


def test_a_robot_on_the_floor_with_its_shoulder_off_the_vertical_axis(tmp_path: Path) -> None:
    """On the floor, joint 2 L_1 out from joint 1's vertical axis: the mass beyond it is seen only as inertia
    about joint 1 (m_2R regroups into ZZ_1R). The base parameters for any gravity are rank-deficient over
    such samples (identify used to stop there, asking for more motion, on the UR5's first three joints);
    those for this one gravity are estimated, to their true values."""
    source = tmp_path / "shoulder3.yaml"
    source.write_text(SHOULDER)
    spec = load_spec(source)
    g = (0.0, 0.0, 9.81)
    values, path = experiment(spec, 6, tmp_path, gravity=np.array(g))
    result = run_json([str(source), str(path), *length_options(spec, values)])
    assert result["gravity"] == list(g)
    assert result["regrouped"] == ["m_2R"]
    assert result["not_excited"] == []
    text = CliRunner().invoke(main, ["identify", str(source), str(path), *length_options(spec, values)])
    assert text.exit_code == 0, text.output
    assert text.stdout.splitlines()[-1] == (
        "regrouped into the others, with gravity (0, 0, 9.81) in every sample: m_2R"
        " (samples with the base tilted would estimate it apart)"
    )
    truth = true_base_for_gravity(spec, values, g)
    assert [p["name"] for p in result["parameters"]] == list(truth)
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]])), p["name"]
    definition = sp.sympify(next(p["definition"] for p in result["parameters"] if p["name"] == "ZZ_1R"))
    assert sp.Symbol("L_1") ** 2 * sp.Symbol("m_2") in sp.Add.make_args(sp.expand(definition))


def shoulder_experiment(tmp_path: Path, seed: int) -> tuple[Path, ChainSpec, dict, tuple[np.ndarray, ...]]:
    """SHOULDER's spec file, the spec, random true parameters and an exciting trajectory (q, qd, qdd)."""
    source = tmp_path / "shoulder3.yaml"
    source.write_text(SHOULDER)
    spec = load_spec(source)
    rng = np.random.default_rng(seed)
    return source, spec, random_parameters(spec, rng), trajectory(3, rng)


@pytest.mark.parametrize("direction", [(0.0, 0.0, 1.0), (0.6, 0.0, 0.8)], ids=["vertical", "tilted"])
def test_gravity_of_one_direction_and_changing_size_identifies_what_one_gravity_does(
    direction: tuple[float, float, float], tmp_path: Path
) -> None:
    """A heaving platform: gravity keeps its direction, its size changes (here through zero, to the other
    way). The base parameters depend on the direction only, so these samples estimate those of one gravity
    (ZZ_1R with m_2R in it), exactly; they had fallen to the general base, rank-deficient, with ZZ_1R and m_2R
    left out and advice to move the joints more, which no motion could satisfy."""
    source, spec, values, (q, qd, qdd) = shoulder_experiment(tmp_path, seed=11)
    size = 9.81 + 12.0 * np.sin(0.7 * np.arange(q.shape[0]) / 20)
    g = size[:, None] * np.array(direction)
    path = write_csv(tmp_path / "heave.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g), g)
    result = run_json([str(source), str(path), *length_options(spec, values)])
    assert result["gravity"] is None and result["gravity_direction"] == list(direction)
    assert result["undetermined"] == [] and result["not_excited"] == []
    truth = true_base_for_gravity(spec, values, direction)
    assert [p["name"] for p in result["parameters"]] == list(truth)
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]])), p["name"]
    assert result["regrouped"] == (["m_2R"] if direction[0] == 0 else [])


def test_fixed_values_leave_only_the_rest_to_estimate(tmp_path: Path) -> None:
    """--value m_3=2 --value Lcog3=0.25 fix MX_3 = 1/2 and ZZ_3 = 1/8: moved to the torque side."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(5)
    values = random_parameters(spec, rng)
    values[symbols.mass(3)], values[symbols.cog_length(3)] = 2.0, 0.25
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    path = write_csv(tmp_path / "fixed.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g), g)
    options = ["--value", "m_3=2", "--value", "Lcog3=0.25"]
    result = run_json([str(PLANAR), str(path), *options, *length_options(spec, values)])
    assert [(f["name"], f["value"]) for f in result["fixed"]] == [("MX_3", 0.5), ("ZZ_3", 0.125)]
    truth = true_base(spec, values)
    assert [p["name"] for p in result["parameters"]] == ["MX_1R", "ZZ_1R", "MX_2R", "ZZ_2R"]
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]]))


def test_as_many_equations_as_unknowns_says_why_there_are_no_deviations(tmp_path: Path) -> None:
    """Two samples of a three-joint chain with six base parameters: an exact solve, no residual, so no
    standard deviations, and the report says why instead of a bare n/a."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    lines = path.read_text(encoding="utf-8").splitlines()
    path.write_text("\n".join(lines[:3]) + "\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *length_options(spec, values)])
    assert result.exit_code == 0, result.output
    assert "from 2 samples (6 equations)" in result.output
    assert result.output.count(" n/a ") == 6
    assert result.output.endswith(
        "std. dev. n/a: as many equations as unknowns leave no residual to tell the noise from; more samples"
        " give them\n"
    )


def test_a_spreadsheet_export_with_a_byte_order_mark_and_a_time_column(tmp_path: Path) -> None:
    """What spreadsheets and loggers write: a UTF-8 byte-order mark before the header, a column of times
    (read past, even when it is not a number). The estimates are those of the plain file."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    header, *rows = path.read_text(encoding="utf-8").splitlines()
    logged = tmp_path / "logged.csv"
    lines = [f"Time,{header}", *(f"10:00:{k:02d},{row}" for k, row in enumerate(rows))]
    logged.write_text("\n".join(lines) + "\n", encoding="utf-8-sig")
    assert logged.read_bytes().startswith(b"\xef\xbb\xbfTime,")
    options = length_options(spec, values)
    plain, exported = (run_json([str(PLANAR), str(p), *options]) for p in (path, logged))
    assert plain["parameters"] == exported["parameters"] and exported["samples"] == 400


def test_a_log_with_columns_of_its_own(tmp_path: Path) -> None:
    """A logger's motor currents beside the torques: --ignore-columns reads past them (whatever they hold,
    a quoted comma too), and the estimates are those of the plain file; a quoted header reads as one."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    header, *rows = path.read_text(encoding="utf-8").splitlines()
    logged = tmp_path / "logged.csv"
    quoted = ",".join(f'"{name}"' for name in header.split(","))  # as spreadsheets write a header
    logged.write_text(
        "\n".join([f"current1,{quoted},mode", *(f'{k * 0.1},{row},"run, fast"' for k, row in enumerate(rows))])
    )
    options = length_options(spec, values)
    plain = run_json([str(PLANAR), str(path), *options])
    read_past = run_json([str(PLANAR), str(logged), *options, "--ignore-columns", "mode, current1"])
    assert read_past["parameters"] == plain["parameters"] and read_past["samples"] == plain["samples"]


def test_a_time_column_ignored_by_any_case_of_its_name(tmp_path: Path) -> None:
    """A header's Time or TIMESTAMP is the time column, whatever its case (the README says so): --ignore-columns
    names it as the header writes it, or in lower case, and it is read past as without the option. It said
    "no column 'Time' to ignore": the header's name was lower-cased, the option's not."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    header, *rows = path.read_text(encoding="utf-8").splitlines()
    options = length_options(spec, values)
    plain = run_json([str(PLANAR), str(path), *options])
    for name, ignored in (("Time", "Time"), ("TIMESTAMP", "TIMESTAMP"), ("Time", "time"), ("time", "Time")):
        logged = tmp_path / f"{name}.csv"
        logged.write_text("\n".join([f"{name},{header}", *(f"{k * 0.01},{row}" for k, row in enumerate(rows))]))
        read = run_json([str(PLANAR), str(logged), *options, "--ignore-columns", ignored])
        assert read["parameters"] == plain["parameters"] and read["samples"] == plain["samples"], (name, ignored)


def test_text_report(tmp_path: Path) -> None:
    """People get a table: one line per base parameter with its estimate, unit and definition. The unit is that
    of the definition: kg times metres to the power of its degree in the lengths (a mass moment, kg m)."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    options = length_options(spec, values)
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *options])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == f"dneplanar3: 6 base parameters from 400 samples (1200 equations) in {path}"
    assert lines[1].startswith("condition number of Y_b: ")
    assert lines[2].split() == ["parameter", "estimate", "std.", "dev.", "unit", "definition"]
    at_unit, at_definition = lines[2].index("unit"), lines[2].index("definition")
    truth = true_base(spec, values)
    reg = regressor(spec)
    symbols_ = {s.name: s for s in reg.linkage.parameters}
    lengths = [s for s in reg.linkage.parameters if s.name.startswith("L")]
    for line, (beta, value) in zip(lines[3:], truth.items()):
        name, estimate, _std = line[:at_unit].split()
        unit, definition = line[at_unit:at_definition].strip(), line[at_definition:]
        assert name == beta and math.isclose(float(estimate), value, rel_tol=1e-9)
        expression = sp.sympify(definition, locals=symbols_)
        degree = sp.log(sp.simplify(expression.subs({L: 2 * L for L in lengths}) / expression), 2)
        assert unit == {0: "kg", 1: "kg m", 2: "kg m^2"}[int(degree)], (name, unit, definition)
    assert len(lines) == 3 + len(truth)


# ---------------------------------------------------------------------------------------------------
# Bad input: one line per problem, exit code 2, nothing else
# ---------------------------------------------------------------------------------------------------

HEADER = "q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau1,tau2,tau3"
ROW = "0.1,0.2,0.3,0,0,0,1,1,1,0.5,0.5,0.5"
RULE = "q1..q3, qd1..qd3, qdd1..qdd3, tau1..tau3, and optionally g_x, g_y, g_z and a time column (t, time or timestamp)"
LENGTHS = ["--value", "L_1=0.5", "--value", "L_2=0.4"]


def test_files_as_numpy_old_macs_and_imus_write_them(tmp_path: Path) -> None:
    """numpy.savetxt(..., header=...) writes the header as a comment, `# q1,q2,...`; a classic Mac ends lines with
    CR alone: both read as the plain file. A log's g_x, g_y, g_z can be set aside with --ignore-columns and
    gravity given by --gravity instead, as the warning for an IMU's noise advises."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    options = length_options(spec, values)
    plain = run_json([str(PLANAR), str(path), *options])
    header, *rows = path.read_text(encoding="utf-8").splitlines()
    numpy_style = tmp_path / "numpy.csv"
    numpy_style.write_text("\n".join([f"# {header}", *rows]) + "\n")
    mac = tmp_path / "mac.csv"
    mac.write_text("\r".join([header, *rows]) + "\r")
    mixed = tmp_path / "mixed.csv"  # a Mac file with a line appended on Linux, and one on Windows
    mixed.write_bytes(("\r".join([header, *rows[:-2]]) + "\r" + rows[-2] + "\n" + rows[-1] + "\r\n").encode())
    for variant in (numpy_style, mac, mixed):
        read = run_json([str(PLANAR), str(variant), *options])
        assert read["parameters"] == plain["parameters"] and read["samples"] == plain["samples"], variant
    q, qd, qdd = trajectory(3, np.random.default_rng(2))
    steady = np.tile([0.0, 9.81, 0.0], (q.shape[0], 1))
    tau = simulate(spec, values, q, qd, qdd, steady)
    noisy = write_csv(tmp_path / "imu.csv", 3, q, qd, qdd, tau, steady + 0.001)
    clean = write_csv(tmp_path / "clean.csv", 3, q, qd, qdd, tau)
    expected = run_json([str(PLANAR), str(clean), *options, "--gravity", "0,9.81,0"])
    aside = ["--ignore-columns", "g_x,g_y,g_z", "--gravity", "0,9.81,0"]
    assert run_json([str(PLANAR), str(noisy), *options, *aside])["parameters"] == expected["parameters"]
    part = CliRunner().invoke(main, ["identify", str(PLANAR), str(noisy), *options, "--ignore-columns", "g_x"])
    assert (part.exit_code, part.stderr) == (  # it said "missing columns g_x", a column the file has
        2,
        "chaindyn: error: --ignore-columns g_x: the gravity columns g_x, g_y, g_z go together; ignore all three (and"
        " give --gravity) or none\n",
    )


BAD_DATA = [
    (  # a CR inside a line ends it, as every CR does: the csv module had stopped with a traceback
        "a carriage return inside a line",
        HEADER + "\n" + ROW.replace(",", "\r,", 1) + "\n",
        "{f}:2: 1 field, the header has 12\n{f}:3: q1: '' is not a number",
    ),
    ("empty", "", "{f}: no header line (expected the columns " + RULE + ")"),
    ("comments only", "# nothing\n\n", "{f}: no header line (expected the columns " + RULE + ")"),
    ("header only", HEADER + "\n", "{f}: no samples (only a header line)"),
    (  # a form feed or U+2028 in a comment ends no line: the line numbers after it stay right
        "a form feed in a comment",
        HEADER + "\n# page\x0cbreak\u2028here\n" + ROW + "\n1,2\n",
        "{f}:4: 2 fields, the header has 12",
    ),
    (  # float() reads Arabic-Indic digits and 1_000; a CSV of samples has neither
        "digits that are not ASCII",
        HEADER + "\n" + ROW.replace("0.1", "\u0660.\u0661", 1) + "\n" + ROW.replace("0.2", "1_0", 1) + "\n",
        "{f}:2: q1: '\u0660.\u0661' is not a number\n{f}:3: q2: '1_0' is not a number",
    ),
    (  # a commented header is taken only when numbers follow it: here a real header does
        "a commented header before a real one",
        "# " + HEADER + "\n" + HEADER + ",x\n" + ROW + ",1\n",
        "{f}:2: unknown column 'x'\n{f}:2: the columns are " + RULE + "; --ignore-columns reads past others",
    ),
    (  # a real header with a typo after the commented one is still the header: its every field was 'not a number'
        "a commented header before a real one with a typo",
        "# " + HEADER + "\n" + HEADER.replace("tau1", "tua1") + "\n" + ROW + "\n",
        "{f}:2: unknown column 'tua1'\n{f}:2: missing columns tau1\n{f}:2: the columns are "
        + RULE
        + "; --ignore-columns reads past others",
    ),
    (  # numpy's `# q1,...` header: the line after it names none of our columns, so it is the first row of
        # samples, read as under a plain header (it was the header, of columns '0.1', 'abc', ...)
        "a commented header, a bad value in the first row",
        "# " + HEADER + "\n" + ROW.replace("0.2", "abc", 1) + "\n" + ROW + "\n",
        "{f}:2: q2: 'abc' is not a number",
    ),
    (
        "a commented header, NA in the first row",
        "# " + HEADER + "\n" + ROW.replace("0.2", "NA", 1) + "\n" + ROW + "\n",
        "{f}:2: q2: 'NA' is not a number",
    ),
    (  # it said that the header (the row) ends with a comma
        "a commented header, the first row's last field empty",
        "# " + HEADER + "\n" + ROW.removesuffix("0.5") + "\n" + ROW + "\n",
        "{f}:2: tau3: '' is not a number",
    ),
    (
        "a commented header, the first row short",
        "# " + HEADER + "\n" + ROW.removesuffix(",0.5") + "\n" + ROW + "\n",
        "{f}:2: 11 fields, the header has 12",
    ),
    (
        "unknown column",
        HEADER + ",speed\n" + ROW + ",1\n",
        "{f}:1: unknown column 'speed'\n{f}:1: the columns are " + RULE + "; --ignore-columns reads past others",
    ),
    (  # the rule once, not on every line; a name in the wrong case says so
        "upper case",
        HEADER.replace("q1,", "Q1,").replace("tau3", "TAU3") + "\n" + ROW + "\n",
        "{f}:1: unknown column 'Q1' (names are lower case: 'q1')\n{f}:1: unknown column 'TAU3' (names are lower case:"
        " 'tau3')\n{f}:1: missing columns q1, tau3\n{f}:1: the columns are " + RULE + "; --ignore-columns reads past"
        " others",
    ),
    (
        "tabs",
        HEADER.replace(",", "\t") + "\n" + ROW.replace(",", "\t") + "\n",
        "{f}:1: the columns are separated by tabs; chaindyn reads commas (CSV)",
    ),
    (
        "trailing comma",
        HEADER + ",\n" + ROW + ",\n",
        "{f}:1: the header ends with a comma (an empty column name); delete it",
    ),
    ("twice", HEADER + ",q1\n" + ROW + ",0\n", "{f}:1: column 'q1' given twice"),
    ("missing", HEADER.replace(",tau3", "") + "\n", "{f}:1: missing columns tau3"),
    ("part of gravity", HEADER + ",g_x\n", "{f}:1: missing columns g_y, g_z"),
    ("fields", HEADER + "\n" + ROW + "\n" + ROW[:-4] + "\n", "{f}:3: 11 fields, the header has 12"),
    (
        "not a number",
        HEADER + "\n" + ROW.replace("0.5,0.5,0.5", "0.5,abc,0.5") + "\n",
        "{f}:2: tau2: 'abc' is not a number",
    ),
    ("nan", HEADER + "\n" + ROW.replace("0.1,", "nan,", 1) + "\n", "{f}:2: q1: 'nan' is not a finite number"),
    (
        "huge",
        HEADER + "\n" + ROW.replace("0.1,", "1e200,", 1) + "\n",
        "{f}:2: q1: '1e200' is out of range (at most 1e50 in size)",
    ),
    ("digit separators", HEADER + "\n" + ROW.replace("0.1,", "1_0,", 1) + "\n", "{f}:2: q1: '1_0' is not a number"),
    (
        "semicolons",
        HEADER.replace(",", ";") + "\n" + ROW.replace(",", ";") + "\n",
        "{f}:1: the columns are separated by ';'; chaindyn reads commas (CSV)",
    ),
    (
        "every problem, true line numbers",
        "# recorded 2025-03-21\n\n" + HEADER + "\n" + ROW + "\n" + "x" + ROW[3:] + "\n\n" + ROW + ",7\n",
        "{f}:5: q1: 'x' is not a number\n{f}:7: 13 fields, the header has 12",
    ),
    (  # qd = 0, qdd = (0, 1, 1): joint 1 does not accelerate, ZZ_1R is not excited; four are, too many
        "too few of those excited",
        HEADER + "\n" + "0.1,0.2,0.3,0,0,0,0,1,1,0.5,0.5,0.5" + "\n",
        "{f}: 1 sample gives 3 equations for 4 base parameters that it excites; at least 2 samples are needed",
    ),
    (  # standing still with gravity along the planar chain's joint axes: no torque depends on anything
        "nothing excited",
        HEADER + "\n" + "0.1,0.2,0.3,0,0,0,0,0,0,0.5,0.5,0.5" + "\n",
        "{f}: the samples excite none of the 5 parameters to estimate (the joints stand still, or move where no "
        "torque tells them apart)",
    ),
    (
        "no header",
        ROW + "\n" + ROW + "\n",
        "{f}:1: numbers where the header belongs (the first line names the columns: q1..q3, qd1..qd3, qdd1..qdd3,"
        " tau1..tau3, and optionally g_x, g_y, g_z and a time column (t, time or timestamp))",
    ),
    (  # pandas' df.to_csv(path) writes its index as an unnamed first column, read past; elsewhere '' is no name
        "an unnamed column not first",
        HEADER.replace("q2,", ",q2,", 1) + "\n" + ROW.replace("0.2,", "0,0.2,", 1) + "\n",
        "{f}:1: unknown column ''\n{f}:1: the columns are " + RULE + "; --ignore-columns reads past others",
    ),
    (  # 'Unnamed: 0' is pandas' index read back only where it leads: a column of that name after q1 is unknown
        "pandas' unnamed column after a data column",
        HEADER.replace("q2,", "Unnamed: 0,q2,", 1) + "\n" + ROW.replace("0.2,", "0,0.2,", 1) + "\n",
        "{f}:1: unknown column 'Unnamed: 0'\n{f}:1: the columns are " + RULE + "; --ignore-columns reads past others",
    ),
    (  # the unnamed first column is pandas' index, its field no number to read: the row's numbers are still read
        "pandas' index column, a bad value",
        '"",' + HEADER + "\n0," + ROW + "\n1," + ROW.replace("0.2,", "x,", 1) + "\n",
        "{f}:3: q2: 'x' is not a number",
    ),
    (  # Excel's first line names the separator: it said unknown column 'sep=;' and every column missing
        "Excel's sep=; line",
        "\ufeffsep=;\r\n" + HEADER.replace(",", ";") + "\r\n" + ROW.replace(".", ",").replace(",", ";") + "\r\n",
        "{f}:1: the columns are separated by ';'; chaindyn reads commas (CSV)",
    ),
    (
        "Excel's sep line of tabs",
        "sep=\t\n" + HEADER.replace(",", "\t") + "\n",
        "{f}:1: the columns are separated by tabs; chaindyn reads commas (CSV)",
    ),
    (  # sep=, says what chaindyn reads: read past, the line numbers after it true
        "Excel's sep=, line",
        "sep=,\n" + HEADER + "\n" + ROW + "\n" + ROW.replace("0.1,", "x,", 1) + "\n",
        "{f}:4: q1: 'x' is not a number",
    ),
    (  # `cat run1.csv run2.csv`: it was a line for each of the header's 12 fields, 'q1' is not a number ...
        "the header again",
        HEADER + "\n" + ROW + "\n" + HEADER + "\n" + ROW + "\n",
        "{f}:3: the header again (two files joined?): delete it",
    ),
    (  # pandas writes NaN as an empty field: a line for the row, not one for each of its 12 fields
        "an empty row",
        HEADER + "\n" + ROW + "\n" + "," * 11 + "\n",
        "{f}:3: no numbers in " + HEADER.replace(",", ", ") + " (an empty row: NaN as pandas writes it)",
    ),
    (
        "empty fields",
        HEADER + "\n" + ROW.replace("0,0,0,", ",,,") + "\n" + ROW + "\n",
        "{f}:2: no numbers in qd1, qd2, qd3 (empty fields: NaN as pandas writes it)",
    ),
    (  # pandas' index is no field of the row's: its numbers are all missing
        "an empty row after pandas' index",
        "," + HEADER + "\n0," + ROW + "\n1" + "," * 12 + "\n",
        "{f}:3: no numbers in " + HEADER.replace(",", ", ") + " (an empty row: NaN as pandas writes it)",
    ),
    (  # gravity along z by default: MX_1R of the planar chain is not excited, 5 are left to estimate
        "too few",
        HEADER + "\n" + ROW + "\n",
        "{f}: 1 sample gives 3 equations for 5 base parameters; at least 2 samples are needed",
    ),
]


def test_a_length_no_torque_depends_on_needs_no_number(tmp_path: Path) -> None:
    """d_1 shifts the whole arm along the base's z axis, which no torque sees: identify asks for L_1 and L_2
    only, and the estimates are the truth (the samples made with some d_1)."""
    spec_path = tmp_path / "shifted.yaml"
    spec_path.write_text("name: shifted\nlinks: [{offset: d}, {relation: perp}, {relation: par}]\n")
    spec = load_spec(spec_path)
    assert [str(k) for k in regressor(spec).kinematic] == ["L_1", "d_1", "L_2"]
    values, path = experiment(spec, 7, tmp_path)
    asked = CliRunner().invoke(main, ["identify", str(spec_path), str(path)])
    assert asked.exit_code == 2 and "identification needs numbers for L_1, L_2 (give" in asked.stderr
    lengths = [option for k in ("L_1", "L_2") for option in ("--value", f"{k}={values[symbols.by_name(k)]!r}")]
    result = run_json([str(spec_path), str(path), *lengths])
    truth = true_base(spec, values)
    assert [p["name"] for p in result["parameters"]] == list(truth)
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]])), p


def test_a_spec_whose_values_fix_every_parameter_is_refused(tmp_path: Path) -> None:
    """An imported robot's spec has all its numbers: nothing to estimate is an error with the way out, not a
    report of 0 base parameters and exit 0."""
    spec = tmp_path / "fixed.yaml"
    spec.write_text(
        "name: fixed\nlinks: [{}, {relation: par}, {relation: par}]\nvalues: {"
        + ", ".join(f"{name}: 0.5" for name in ("L_1", "Lcog1", "m_1", "L_2", "Lcog2", "m_2", "Lcog3", "m_3"))
        + "}\n"
    )
    data = tmp_path / "data.csv"
    data.write_text(HEADER + "\n" + ROW + "\n")
    result = CliRunner().invoke(main, ["identify", str(spec), str(data)])
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {spec}: nothing to estimate: the values fix every base parameter (an imported robot's"
        " spec has all its numbers; `chaindyn import --symbolic-inertia` leaves the masses, COGs and inertias to"
        " estimate)\n"
    )


def test_weighted_least_squares_for_joints_measured_with_different_noise(tmp_path: Path) -> None:
    """Joint 2's torque 30x noisier than the others': --weighted finds each joint's noise in its residuals,
    weighs its equations by it, and its estimates are an order of magnitude closer, with deviations that
    still cover the truth; plain least squares pools one noise level (and says so by not weighting)."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(0)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    g = np.tile([0.0, 9.81, 0.0], (q.shape[0], 1))
    noise = np.array([0.01, 0.3, 0.02])
    tau = simulate(spec, values, q, qd, qdd, g) + rng.normal(0.0, 1.0, q.shape) * noise
    path = write_csv(tmp_path / "noisy.csv", 3, q, qd, qdd, tau, g)
    options = [str(PLANAR), str(path), *length_options(spec, values)]
    plain, weighted = run_json(options), run_json([*options, "--weighted"])
    assert not plain["weighted"] and weighted["weighted"]
    assert plain["joints_barely_moving"] == []  # every joint moves
    np.testing.assert_allclose(weighted["residual_rms_per_joint"], noise, rtol=0.2)
    truth = true_base(spec, values)
    error = lambda result: sum(abs(p["estimate"] - truth[p["name"]]) for p in result["parameters"])
    assert error(weighted) < error(plain) / 5
    assert all(abs(p["estimate"] - truth[p["name"]]) < 4 * p["std"] for p in weighted["parameters"])
    text = CliRunner().invoke(main, ["identify", *options, "--weighted"]).output
    assert (
        "weighted least squares: each joint's equations by 1 / its residual deviation (RMS 0.00975, 0.292, 0.0199"
        " N m), the deviations re-estimated from each weighted fit: settled after 4 weighted fits\n"
    ) in text
    assert weighted["weighting_passes"] == 4 and weighted["weighting_settled"]
    exact = write_csv(tmp_path / "exact.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g), g)
    assert not run_json([str(PLANAR), str(exact), *length_options(spec, values), "--weighted"])["weighted"]


ONE_LINK = "name: one\nlinks:\n  - {}\n"


WITHOUT_FREEDOM = [
    ("one link, one sample", ONE_LINK, "q1,qd1,qdd1,tau1\n0.1,0.2,0.3,0.4\n", []),
    (  # 2 samples, 4 equations for dnepar2's 4 base parameters at this gravity
        "two links, two samples",
        None,
        "q1,q2,qd1,qd2,qdd1,qdd2,tau1,tau2\n-0.99,-0.34,0.33,0.08,0.07,0.05,-0.77,0.99\n"
        "-0.85,-0.31,0.35,0.08,0.02,-0.07,-0.73,0.88\n",
        ["--value", "L_1=0.5", "--gravity", "0,9.81,0"],
    ),
]


@pytest.mark.parametrize(
    ("case", "spec_text", "data_text", "options"), WITHOUT_FREEDOM, ids=[c[0] for c in WITHOUT_FREEDOM]
)
def test_weighting_without_residual_degrees_of_freedom_says_so(
    case: str, spec_text: str | None, data_text: str, options: list[str], tmp_path: Path
) -> None:
    """As many equations as unknowns: the residual is 0 whatever the noise, and no joint's deviation can be
    estimated. The report said the residual was "at rounding level, so there is no noise to weigh by", as of
    exact data; it names the lack of degrees of freedom, as the std. dev. n/a line does, and so does the JSON."""
    spec = REPO_ROOT / "specs/twolink/dnepar2.yaml"
    if spec_text is not None:
        spec = tmp_path / "one.yaml"
        spec.write_text(spec_text)
    data = tmp_path / "data.csv"
    data.write_text(data_text)
    arguments = [str(spec), str(data), *options, "--weighted"]
    text = CliRunner().invoke(main, ["identify", *arguments])
    assert text.exit_code == 0, text.output
    assert text.output.count(" n/a ") >= 1
    assert text.output.endswith(
        "--weighted: not applied: as many equations as unknowns leave no residual degrees of freedom to estimate"
        " each joint's noise from\n"
    )
    result = run_json(arguments)
    assert (result["weighted"], result["weighting_skipped"], result["weighting_skipped_reason"]) == (
        False,
        True,
        "no_residual_freedom",
    )
    assert all(p["std"] is None for p in result["parameters"])


def test_weighting_of_exact_samples_says_the_residual_is_at_rounding_level(tmp_path: Path) -> None:
    """Noise-free samples with residual degrees of freedom to spare: the residual is rounding's, nothing to weigh
    by; and the JSON says which of the two reasons it was. Without --weighted, nothing was skipped."""
    spec = load_spec(PLANAR)
    values, path = experiment(spec, 3, tmp_path)
    arguments = [str(PLANAR), str(path), *length_options(spec, values)]
    text = CliRunner().invoke(main, ["identify", *arguments, "--weighted"]).output
    assert "--weighted: not applied: the residual is at rounding level, so there is no noise to weigh by\n" in text
    weighted, plain = run_json([*arguments, "--weighted"]), run_json(arguments)
    assert (weighted["weighting_skipped"], weighted["weighting_skipped_reason"]) == (True, "rounding_level_residual")
    assert (plain["weighting_skipped"], plain["weighting_skipped_reason"]) == (False, None)


def test_weighted_standard_deviations_match_the_spread_of_the_estimates() -> None:
    """Monte Carlo, joint 2's torque 30x noisier than the others': the standard deviation --weighted reports
    is, on average, the spread of its estimates over 200 draws of the noise (within 25 %). Weights from one
    unweighted fit's residuals, where joint 2's error leaks into the others', reported up to 1.4x the spread;
    the deviations re-estimated from each weighted fit until they settle make it 0.95 .. 1.03."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(0)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng, count=200)
    gravity = (0.0, 9.81, 0.0)
    tau = simulate(spec, values, q, qd, qdd, np.tile(gravity, (q.shape[0], 1)))
    lengths = [(str(k), Fraction(repr(values[k]))) for k in regressor(spec).kinematic]
    noise = np.array([0.01, 0.3, 0.02])
    rng = np.random.default_rng(1)
    results = [
        identify(
            spec,
            Samples("mc", q, qd, qdd, tau + rng.normal(0.0, 1.0, q.shape) * noise, None),
            lengths,
            gravity,
            weighted=True,
        )
        for _ in range(200)
    ]
    estimates = [[e.value for e in result.estimates] for result in results]
    deviations = [[e.std for e in result.estimates] for result in results]
    ratio = np.mean(deviations, axis=0) / np.std(estimates, axis=0, ddof=1)
    assert np.all(np.abs(ratio - 1) < 0.25), ratio
    assert all(result.weighting_settled and 1 < result.weighting_passes < 20 for result in results)


def test_samples_that_hardly_move_a_joint_are_flagged(tmp_path: Path) -> None:
    """Joint 1 moving a millionth of the others' amplitude: the estimate comes out, with a warning that it is
    unreliable, in the text and the JSON."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(5)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    q[:, 0], qd[:, 0], qdd[:, 0] = 0.3 + 1e-6 * q[:, 0], 1e-6 * qd[:, 0], 1e-6 * qdd[:, 0]
    g = np.tile([0.0, 9.81, 0.0], (q.shape[0], 1))
    tau = simulate(spec, values, q, qd, qdd, g)
    path = write_csv(tmp_path / "still.csv", 3, q, qd, qdd, tau, g)
    result = run_json([str(PLANAR), str(path), *length_options(spec, values)])
    assert result["ill_conditioned"] and result["condition_number"] > 1e6
    text = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *length_options(spec, values)]).output
    assert "warning: Y_b is ill-conditioned (" in text and "move every joint more, faster" in text


def test_a_joint_held_still_whose_rates_are_sensor_noise_is_a_warning(tmp_path: Path) -> None:
    """Joint 1 held at 0.3 rad, its qd and qdd logged as a sensor's noise (1e-3 rad/s, 1e-2 rad/s^2): its
    columns are not zero, so ZZ_1R (and with friction Fv_1, Fc_1) is estimated from the noise alone - -0.80
    with a std of 0.06, the truth 5.07 - and the report says so, naming the joint and those estimates; the
    gravity terms of the joint's link (MX_1R) do not rest on its motion and come out right."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(5)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    q[:, 0], qd[:, 0], qdd[:, 0] = 0.3, 0.0, 0.0
    g = np.tile([0.0, 9.81, 0.0], (q.shape[0], 1))
    tau = simulate(spec, values, q, qd, qdd, g) + rng.normal(0.0, 0.01, q.shape)
    qd[:, 0], qdd[:, 0] = rng.normal(0.0, 1e-3, q.shape[0]), rng.normal(0.0, 1e-2, q.shape[0])
    path = write_csv(tmp_path / "still.csv", 3, q, qd, qdd, tau, g)
    options = [str(PLANAR), str(path), *length_options(spec, values)]
    result = run_json(options)
    (moving,) = result["joints_barely_moving"]
    assert moving["joint"] == 1 and moving["parameters"] == ["ZZ_1R"]
    assert math.isclose(moving["qd_rms"], np.sqrt(np.mean(qd[:, 0] ** 2)), rel_tol=1e-12)
    truth = true_base(spec, values)
    estimates = {p["name"]: p for p in result["parameters"]}
    assert abs(estimates["ZZ_1R"]["estimate"] - truth["ZZ_1R"]) > 50 * estimates["ZZ_1R"]["std"]
    assert abs(estimates["MX_1R"]["estimate"] - truth["MX_1R"]) < 4 * estimates["MX_1R"]["std"]
    text = CliRunner().invoke(main, ["identify", *options, "--friction", "viscous,coulomb"]).output
    assert (
        "warning: joint 1 hardly moves (RMS qd 0.001 rad/s, qdd 0.00965 rad/s^2, under 5% of the other joints'),"
        " which may be sensor noise; ZZ_1R, Fv_1, Fc_1 rest on its motion, and their estimates are the noise's if"
        " it is (move joint 1, or fix them by values)"
    ) in text.splitlines()
    qd[:, 0], qdd[:, 0] = 0.0, 0.0  # held exactly still: what it leaves out is reported as not excited
    exact = run_json([str(PLANAR), str(write_csv(tmp_path / "exact.csv", 3, q, qd, qdd, tau, g)), *options[2:]])
    assert exact["joints_barely_moving"] == [] and [p["name"] for p in exact["not_excited"]] == ["ZZ_1R"]


@pytest.mark.parametrize(("case", "text", "message"), BAD_DATA, ids=[c[0] for c in BAD_DATA])
def test_bad_data_files(case: str, text: str, message: str, tmp_path: Path) -> None:
    data = tmp_path / "data.csv"
    data.write_text(text)
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(data), *LENGTHS])
    assert result.exit_code == 2, result.output
    assert result.stderr == "chaindyn: error: " + message.format(f=data) + "\n"
    assert result.stdout == ""


def test_pandas_index_column_is_read_past(tmp_path: Path) -> None:
    """df.to_csv(path) writes pandas' index first, its header field empty (`,q1,...`, or `"",q1,...` quoted):
    it said unknown column '', and --ignore-columns '' is refused; the fit is the one without the index."""
    plain = good_data(tmp_path)
    lines = plain.read_text().splitlines()
    # and read back without index_col, the old index is a column pandas names 'Unnamed: 0', first (written with
    # index=False) or after the new index: it said unknown column 'Unnamed: 0'
    for header, index in ((",", "{k},"), ('"",', "{k},"), ("Unnamed: 0,", "{k},"), (",Unnamed: 0,", "{k},{k},")):
        indexed = tmp_path / "indexed.csv"
        rows = "".join(index.format(k=k) + f"{line}\n" for k, line in enumerate(lines[1:]))
        indexed.write_text(header + lines[0] + "\n" + rows)
        fitted = run_json([str(PLANAR), str(indexed), *LENGTHS])
        assert fitted == {**run_json([str(PLANAR), str(plain), *LENGTHS]), "data": str(indexed)}, header


def test_many_bad_rows_are_counted_after_twenty(tmp_path: Path) -> None:
    data = tmp_path / "data.csv"
    data.write_text(HEADER + "\n" + "".join("1,2\n" for _ in range(25)))
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(data), *LENGTHS])
    lines = result.stderr.splitlines()
    assert result.exit_code == 2 and len(lines) == 21
    assert lines[0] == f"chaindyn: error: {data}:2: 2 fields, the header has 12"
    assert lines[-1] == f"{data}: ... and 5 more problems"


def good_data(tmp_path: Path) -> Path:
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(8)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng, count=50)
    g = tilting_gravity(50)
    return write_csv(tmp_path / "good.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g), g)


BAD_OPTIONS = [
    (
        "no lengths",
        [],
        "{spec}: identification needs numbers for L_1, L_2 (give --value L_1=0.5, or values: in the spec)",
    ),
    (
        "one length",
        ["--value", "L_1=0.5"],
        "{spec}: identification needs numbers for L_2 (give --value L_2=0.5, or values: in the spec)",
    ),
    ("no equals", [*LENGTHS, "--value", "L_1"], "--value 'L_1': expected NAME=NUMBER, e.g. L_1=0.5"),
    (
        "unknown name",
        [*LENGTHS, "--value", "L_9=1"],
        "--value 'L_9=1': it is not a parameter of dneplanar3"
        " (its parameters: L_1, Lcog1, m_1, L_2, Lcog2, m_2, Lcog3, m_3)",
    ),
    (  # the tip link's length: the spec and its drawing have it, no torque does
        "a length no torque depends on",
        [*LENGTHS, "--value", "L_3=9"],
        "--value 'L_3=9': no torque of dneplanar3 depends on it (its parameters: L_1, Lcog1, m_1, L_2, Lcog2, m_2,"
        " Lcog3, m_3)",
    ),
    ("not a number", [*LENGTHS, "--value", "m_2=heavy"], "--value 'm_2=heavy': 'heavy' is not a number"),
    (  # leading zeros are no digits of the exponent: 1e-0001 is read (the unknown m_9 is the only problem)
        "a padded exponent",
        [*LENGTHS, "--value", "m_2=1e-0001", "--value", "m_9=1"],
        "--value 'm_9=1': it is not a parameter of dneplanar3 (its parameters: L_1, Lcog1, m_1, L_2, Lcog2, m_2,"
        " Lcog3, m_3)",
    ),
    (  # Fraction('1e-99999999') alone takes minutes: exponents have at most three digits, as in a spec
        "a four-digit exponent",
        [*LENGTHS, "--value", "m_2=1e-99999999"],
        "--value 'm_2=1e-99999999': '1e-99999999' is not a number",
    ),
    (
        "gravity",
        [*LENGTHS, "--gravity", "0,9.81"],
        "--gravity '0,9.81': expected three numbers GX,GY,GZ (m/s^2), e.g. 0,0,9.81",
    ),
    (  # float() read 9_81 as 981, and Arabic-Indic digits as digits: the data's rule for a number, and --value's
        "gravity with a digit separator",
        [*LENGTHS, "--gravity", "0,9_81,0"],
        "--gravity '0,9_81,0': '9_81' is not a number",
    ),
    (
        "gravity in digits that are not ASCII",
        [*LENGTHS, "--gravity", "0,0,\u0669.\u0668\u0661"],
        "--gravity '0,0,\u0669.\u0668\u0661': '\u0669.\u0668\u0661' is not a number",
    ),
    (
        "gravity not finite",
        [*LENGTHS, "--gravity", "nan, 0, x"],
        "--gravity 'nan, 0, x': 'x' is not a number\n--gravity 'nan, 0, x': 'nan' is not a finite number",
    ),
    (
        "gravity beyond 1e50",
        [*LENGTHS, "--gravity", "0,0,1e300"],
        "--gravity '0,0,1e300': out of range (each at most 1e50 in size)",
    ),
    (
        "friction",
        [*LENGTHS, "--friction", "dry"],
        "--friction 'dry': expected viscous, coulomb, offset or several, e.g. viscous,coulomb",
    ),
    (
        "gravity twice",
        [*LENGTHS, "--gravity", "0,9.81,0"],
        "{data}: gravity is given both as columns g_x, g_y, g_z and by --gravity",
    ),
    ("negative mass", [*LENGTHS, "--value", "m_1=-2"], "--value 'm_1=-2': must not be negative (a mass), got -2"),
    (
        "out of range",
        [*LENGTHS, "--value", "m_1=1e400"],
        "--value 'm_1=1e400': must be at most 1e50 in size (the equations' products would overflow), got 1e+400",
    ),
    ("digit separators", [*LENGTHS, "--value", "m_1=0_4"], "--value 'm_1=0_4': '0_4' is not a number"),
    (  # the mirror of 1e50, as in a spec
        "too small",
        [*LENGTHS, "--value", "m_1=1e-400"],
        "--value 'm_1=1e-400': must be 0 or at least 1e-50 in size (the equations' products would underflow), got"
        " 1e-400",
    ),
    (  # 4300 digits and more: Fraction's int() refused them; as in a spec
        "too many digits",
        [*LENGTHS, "--value", "m_1=0." + "7" * 4400],
        f"--value 'm_1=0.{'7' * 4400}': must have at most 30 significant digits (a double holds 17), got 4400",
    ),
    (
        "a fraction of too many digits",
        [*LENGTHS, "--value", "m_1=1/" + "3" * 31],
        f"--value 'm_1=1/{'3' * 31}': must have at most 30 digits above and below the / each, got 1 and 31",
    ),
    ("twice", [*LENGTHS, "--value", "L_1=0.6"], "--value 'L_1=0.6': L_1 is given twice"),
    (
        "ignoring a column we read",
        [*LENGTHS, "--ignore-columns", "tau2"],
        "--ignore-columns 'tau2': chaindyn needs that column; it cannot be ignored",
    ),
    (
        "ignoring a column not there",
        [*LENGTHS, "--ignore-columns", "current1"],
        "{data}:1: no column 'current1' to ignore (--ignore-columns)",
    ),
    (
        "ignoring nothing",
        [*LENGTHS, "--ignore-columns", " , "],
        "--ignore-columns ' , ': expected column names, comma-separated (current1,current2)",
    ),
]


@pytest.mark.parametrize(("case", "options", "message"), BAD_OPTIONS, ids=[c[0] for c in BAD_OPTIONS])
def test_bad_options(case: str, options: list[str], message: str, tmp_path: Path) -> None:
    data = good_data(tmp_path)
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(data), *options])
    assert result.exit_code == 2, result.output
    assert result.stderr == "chaindyn: error: " + message.format(spec=PLANAR, data=data) + "\n"


def test_a_value_for_an_inertia_no_torque_depends_on_is_refused(tmp_path: Path) -> None:
    """Joint 1 turns about z: Ixx1 and Iyy1 cancel out of every torque (only Izz1 is in a base parameter), so a
    value for them would be silently meaningless. Izz1 is accepted."""
    spec = tmp_path / "arm.yaml"
    spec.write_text("name: arm\nlinks: [{}, {relation: perp}, {relation: par}]\ninertia: 1\ncog: 0.5\n")
    chain = load_spec(spec)
    values, data = experiment(chain, 3, tmp_path)
    lengths = length_options(chain, values)
    known = "L_1, m_1, Izz1, L_2, m_2, Ixx2, Iyy2, Izz2, L_3, m_3, Ixx3, Iyy3, Izz3"
    result = CliRunner().invoke(main, ["identify", str(spec), str(data), *lengths, "--value", "Ixx1=0.1"])
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: --value 'Ixx1=0.1': no torque of arm depends on it (its parameters: {known})\n"
    )
    truth = {symbol.name: value for symbol, value in values.items()}
    izz1 = ["--value", f"Izz1={truth['Izz1']!r}"]
    result = CliRunner().invoke(main, ["identify", str(spec), str(data), *lengths, *izz1, "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["values"]["Izz1"] == truth["Izz1"]


def test_unreadable_data_files(tmp_path: Path) -> None:
    missing = tmp_path / "missing.csv"
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(missing), *LENGTHS])
    assert result.exit_code == 2
    assert result.stderr == f"chaindyn: error: {missing}: cannot read data file: No such file or directory\n"
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\xff\xfe q1")
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(binary), *LENGTHS])
    assert result.exit_code == 2
    assert result.stderr == (
        f"chaindyn: error: {binary}: cannot read data file: not UTF-8 text (invalid start byte at byte 0)\n"
    )


def test_a_file_read_when_the_memory_is_taken_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A MemoryError while the file is read (its text, then its numbers) was a traceback, exit 1."""
    from chaindyn_cli import identify as module

    def no_memory(*arguments: object) -> Samples:
        raise MemoryError

    monkeypatch.setattr(module, "parse_samples", no_memory)
    data = good_data(tmp_path)
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(data), *LENGTHS])
    assert result.exit_code == 2, result.output
    assert result.stderr == f"chaindyn: error: {data}: not enough free memory to read the samples; use fewer\n"
    assert result.stdout == ""


def test_samples_that_do_not_excite_every_parameter(tmp_path: Path) -> None:
    """The same sample 30 times cannot determine 6 parameters: the rank is named, no estimate is printed."""
    spec = load_spec(PLANAR)
    q, qd, qdd = (np.tile(np.array([[0.1, 0.2, 0.3]]) * k, (30, 1)) for k in (1, 2, 3))
    g = np.tile([0.0, 9.81, 0.0], (30, 1))
    values = random_parameters(spec, np.random.default_rng(9))
    path = write_csv(tmp_path / "still.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g))
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *LENGTHS, "--gravity", "0,9.81,0"])
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr.startswith(
        f"chaindyn: error: {path}: the samples do not determine any base parameter: Y_b (90 x 6) has numerical rank "
    )
    assert result.stderr.endswith(": use samples that move every joint more\n")


def test_the_joint_the_samples_never_move_is_named(tmp_path: Path) -> None:
    """A full-inertia arm whose joint 2 stands still: some columns then depend on each other. Those base
    parameters are named as undetermined, with the joint to move (not only the parameters); every other
    one is estimated, and right (noise-free samples give the true values). A joint that turns one way only
    leaves Coulomb friction and the offset one column: named for that, the rest estimated."""
    (tmp_path / "arm3.yaml").write_text(
        "name: arm3\nlinks: [{}, {relation: perp, offset: 0.1}, {relation: par}]\ncog: vector\ninertia: full\n"
        "values: {L_1: 0.2, L_2: 0.5}\n"
    )
    spec = load_spec(tmp_path / "arm3.yaml")
    rng = np.random.default_rng(11)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    q[:, 1], qd[:, 1], qdd[:, 1] = 0.3, 0.0, 0.0
    g = np.tile([0.0, 0.0, 9.81], (q.shape[0], 1))
    path = write_csv(tmp_path / "still2.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g))
    result = CliRunner().invoke(main, ["identify", str(tmp_path / "arm3.yaml"), str(path)])
    assert result.exit_code == 0, result.output
    assert "; joint 2 never moves in these samples (qd and qdd 0 throughout): move it too\n" in result.output
    document = run_json([str(tmp_path / "arm3.yaml"), str(path)])
    loose = [p["name"] for p in document["undetermined"]]
    assert loose and "warning: not determined by these samples" in result.output
    assert document["undetermined_advice"].startswith("joint 2 never moves")
    truth = true_base_for_gravity(spec, values, (0.0, 0.0, 9.81))
    estimated = {p["name"]: p["estimate"] for p in document["parameters"]}
    unexcited = {p["name"] for p in document["not_excited"]}  # ZZ_2R: joint 2 never accelerates
    assert estimated and set(estimated) | set(loose) | unexcited == set(truth), (estimated, loose, unexcited)
    for name, value in estimated.items():
        assert abs(value - truth[name]) <= 1e-8 * max(1.0, abs(truth[name])), (name, value, truth[name])
    planar = load_spec(PLANAR)
    values = random_parameters(planar, rng)
    q, qd, qdd = trajectory(3, rng)
    qd[:, 0] = 0.5 + np.abs(qd[:, 0])  # joint 1 turns one way only
    g = np.tile([0.0, 9.81, 0.0], (q.shape[0], 1))
    path = write_csv(tmp_path / "oneway.csv", 3, q, qd, qdd, simulate(planar, values, q, qd, qdd, g))
    options = [*LENGTHS, "--gravity", "0,9.81,0", "--friction", "coulomb,offset"]
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *options])
    assert result.exit_code == 0, result.output
    assert "; joint 1 turns one way only (Coulomb friction is then an offset): turn it both ways\n" in result.output
    document = run_json([str(PLANAR), str(path), *options])
    assert sorted(p["name"] for p in document["undetermined"]) == ["Fc_1", "Fo_1"], document["undetermined"]


def test_lengths_from_the_spec_values(tmp_path: Path) -> None:
    """A spec whose values: give the lengths needs no --value; --value overrides a spec value."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(10)
    values = random_parameters(spec, rng)
    values[symbols.length(1)], values[symbols.length(2)] = 0.5, 0.375
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    data = write_csv(tmp_path / "data.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g), g)
    text = PLANAR.read_text().replace("gravity: all", "gravity: all\nvalues: {L_1: 0.5, L_2: 0.25}")
    valued = tmp_path / "planar_valued.yaml"
    valued.write_text(text)
    result = run_json([str(valued), str(data), "--value", "L_2=0.375"])
    truth = true_base(spec, values)
    for p in result["parameters"]:
        assert abs(p["estimate"] - truth[p["name"]]) <= 1e-8 * max(1.0, abs(truth[p["name"]])), p
    assert result["values"] == {"L_1": 0.5, "L_2": 0.375}


def test_no_value_option_derives_no_symbolic_regressor_to_check_names(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Checking --value names derives the spec's regressor with every value a symbol (32 s of a Panda's 95 s):
    it was derived with no --value to check, or none naming a parameter."""
    from chaindyn_cli import identify as module

    def derived(spec: ChainSpec) -> list[str]:
        raise AssertionError("the symbolic regressor was derived")

    monkeypatch.setattr(module, "torque_parameter_names", derived)
    valued = tmp_path / "planar_valued.yaml"
    valued.write_text(PLANAR.read_text().replace("gravity: all", "gravity: all\nvalues: {L_1: 0.5, L_2: 0.25}"))
    data = good_data(tmp_path)
    assert run_json([str(valued), str(data)])["values"] == {"L_1": 0.5, "L_2": 0.25}
    result = CliRunner().invoke(main, ["identify", str(valued), str(data), "--value", "L_1"])
    assert result.exit_code == 2, result.output
    assert result.stderr == "chaindyn: error: --value 'L_1': expected NAME=NUMBER, e.g. L_1=0.5\n"


def test_value_options_are_exact_numbers() -> None:
    """--value takes decimals and fractions exactly (they become the spec's values)."""
    from chaindyn_cli.identify import parse_values

    spec = load_spec(PLANAR)
    assert parse_values(["L_1=0.1", "L_2=1/3", "m_3=2e-1"], spec) == (
        ("L_1", Fraction(1, 10)),
        ("L_2", Fraction(1, 3)),
        ("m_3", Fraction(1, 5)),
    )


# ---------------------------------------------------------------------------------------------------
# Joint friction
# ---------------------------------------------------------------------------------------------------

VISCOUS, COULOMB = np.array([0.4, 0.25, 0.1]), np.array([0.6, 0.3, 0.2])


def test_joint_friction_is_estimated_with_the_base_parameters(tmp_path: Path) -> None:
    """Torques of Pinocchio's RNEA plus Fv_i qd_i + Fc_i sign(qd_i): with --friction viscous,coulomb every
    base parameter and every friction coefficient comes back; without, the residuals show what is missing."""
    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    rng = np.random.default_rng(7)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    g = tilting_gravity(q.shape[0])
    tau = simulate(spec, values, q, qd, qdd, g) + VISCOUS * qd + COULOMB * np.sign(qd)
    path = write_csv(tmp_path / "friction.csv", spec.numlinks, q, qd, qdd, tau, g)
    options = [str(spec.source), str(path), *length_options(spec, values)]
    result = run_json([*options, "--friction", "viscous,coulomb"])
    truth = true_base(spec, values)
    truth |= {f"Fv_{i + 1}": float(v) for i, v in enumerate(VISCOUS)}
    truth |= {f"Fc_{i + 1}": float(v) for i, v in enumerate(COULOMB)}
    estimates = {p["name"]: p["estimate"] for p in result["parameters"]}
    assert list(estimates) == list(truth)
    for name, value in truth.items():
        assert abs(estimates[name] - value) <= 1e-8 * max(1.0, abs(value)), name
    assert result["friction"] == ["viscous", "coulomb"] and result["residual_rms"] < 1e-9
    viscous = run_json([*options, "--friction", "VISCOUS"])  # the Coulomb part left in the residuals
    assert viscous["friction"] == ["viscous"] and not any(p["name"].startswith("Fc") for p in viscous["parameters"])
    # a kind given twice is that kind, as a format given twice is (it was 'expected viscous, coulomb, ...')
    assert run_json([*options, "--friction", "viscous", "--friction", "viscous"]) == viscous
    plain = run_json(options)
    assert plain["friction"] == [] and plain["residual_rms"] > viscous["residual_rms"] > 0.05
    text = CliRunner().invoke(main, ["identify", *options, "--friction", "coulomb,viscous"])
    assert text.exit_code == 0, text.output
    lines = text.output.splitlines()
    counts = f"{len(truth) - 6} base parameters and 6 friction coefficients"
    assert lines[0] == f"dneperppar3: {counts} from 400 samples (1200 equations) in {path}"
    assert "friction: tau_i = (Y_b beta)_i + Fv_i qd_i + Fc_i sign(qd_i), estimated with the base parameters" in lines
    (fc3,) = [line for line in lines if line.split()[:1] == ["Fc_3"]]
    assert (
        math.isclose(float(fc3.split()[1]), 0.2, rel_tol=1e-8)
        and fc3.split()[3:5] == ["N", "m"]
        and fc3.endswith("Coulomb friction of joint 3")
    )


OFFSETS = np.array([0.3, -0.2, 0.05])


def test_a_torque_offset_per_joint_is_estimated_with_the_friction(tmp_path: Path) -> None:
    """A bias on every measured torque (and so Coulomb friction that differs by direction): with
    --friction viscous,coulomb,offset every base parameter and coefficient comes back; without offset the
    residuals keep it."""
    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    rng = np.random.default_rng(12)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    g = tilting_gravity(q.shape[0])
    tau = simulate(spec, values, q, qd, qdd, g) + VISCOUS * qd + COULOMB * np.sign(qd) + OFFSETS
    path = write_csv(tmp_path / "offsets.csv", spec.numlinks, q, qd, qdd, tau, g)
    options = [str(spec.source), str(path), *length_options(spec, values)]
    result = run_json([*options, "--friction", "offset,viscous,coulomb"])
    truth = true_base(spec, values)
    for prefix, coefficients in (("Fv", VISCOUS), ("Fc", COULOMB), ("Fo", OFFSETS)):
        truth |= {f"{prefix}_{i + 1}": float(v) for i, v in enumerate(coefficients)}
    estimates = {p["name"]: p["estimate"] for p in result["parameters"]}
    assert list(estimates) == list(truth)
    for name, value in truth.items():
        assert abs(estimates[name] - value) <= 1e-8 * max(1.0, abs(value)), name
    assert result["friction"] == ["viscous", "coulomb", "offset"] and result["residual_rms"] < 1e-9
    without = run_json([*options, "--friction", "viscous,coulomb"])
    assert without["residual_rms"] > 0.05
    text = CliRunner().invoke(main, ["identify", *options, "--friction", "viscous,coulomb,offset"]).output
    assert (
        "friction: tau_i = (Y_b beta)_i + Fv_i qd_i + Fc_i sign(qd_i) + Fo_i, estimated with the base parameters"
        in text
    )
    (fo2,) = [line for line in text.splitlines() if line.split()[:1] == ["Fo_2"]]
    assert fo2.endswith(
        "N m        torque offset of joint 2: a bias of the torque measured, or Coulomb friction's asymmetry"
    )


def test_a_joint_that_does_not_move_leaves_its_friction_unexcited(tmp_path: Path) -> None:
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(8)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    q[:, 2], qd[:, 2], qdd[:, 2] = 0.3, 0.0, 0.0  # joint 3 held still
    g = tilting_gravity(q.shape[0])
    tau = simulate(spec, values, q, qd, qdd, g) + VISCOUS * qd
    path = write_csv(tmp_path / "still.csv", spec.numlinks, q, qd, qdd, tau, g)
    result = identify_file(spec, path, [f"{k}={values[k]!r}" for k in regressor(spec).kinematic], None, "viscous")
    assert "Fv_3" in [str(e.parameter) for e in result.not_excited]
    found = {str(e.parameter): e.value for e in result.estimates}
    assert math.isclose(found["Fv_1"], 0.4, rel_tol=1e-6) and math.isclose(found["Fv_2"], 0.25, rel_tol=1e-6)


# ---------------------------------------------------------------------------------------------------
# Rotor inertia (armature)
# ---------------------------------------------------------------------------------------------------

ROTORS = np.array([0.8, 0.35, 0.12, 0.05, 0.02])


@pytest.mark.parametrize(
    ("name", "regrouped"), [("dneperppar3", {"Ia_1": "ZZ_1R", "Ia_2": "ZZ_2R"}), ("dnetypeA3", {"Ia_1": "ZZ_1R"})]
)
def test_rotor_inertia_is_estimated_where_the_links_do_not_hide_it(name: str, regrouped: dict, tmp_path: Path) -> None:
    """Torques from Pinocchio with armature: --armature gives every base parameter back, the rotor inertias
    it can tell apart as Ia_i and the others inside the link inertia they regroup into (joint 1 on the base:
    ZZ_1R = ZZ_1 + Ia_1 + ...; dneperppar3's joint 2, perpendicular to joint 1, too); without it the
    residuals show what is missing."""
    spec = load_spec(REPO_ROOT / f"specs/threelink/{name}.yaml")
    rng = np.random.default_rng(11)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    g = tilting_gravity(q.shape[0])
    rotors = ROTORS[: spec.numlinks]
    tau = simulate(spec, values, q, qd, qdd, g, rotors)
    path = write_csv(tmp_path / "rotors.csv", spec.numlinks, q, qd, qdd, tau, g)
    options = [str(spec.source), str(path), *length_options(spec, values)]
    result = run_json([*options, "--armature"])
    base = regressor(spec, armature=True).base
    with_rotors = values | {symbols.armature(i + 1): float(r) for i, r in enumerate(rotors)}
    truth = {b.name: float(base.definitions[b].xreplace(with_rotors)) for b in base.parameters}
    estimates = {p["name"]: p["estimate"] for p in result["parameters"]}
    assert list(estimates) == list(truth)
    for beta, value in truth.items():
        assert abs(estimates[beta] - value) <= 1e-8 * max(1.0, abs(value)), beta
    apart = [f"Ia_{i}" for i in range(1, spec.numlinks + 1) if f"Ia_{i}" not in regrouped]
    assert [b for b in estimates if b.startswith("Ia_")] == apart
    for rotor in apart:
        assert math.isclose(estimates[rotor], rotors[int(rotor[3:]) - 1], rel_tol=1e-8)
    assert result["armature"] is True and result["armature_regrouped"] == regrouped
    assert result["residual_rms"] < 1e-9
    plain = run_json(options)
    assert plain["armature"] is False and plain["residual_rms"] > 1e-3
    text = CliRunner().invoke(main, ["identify", *options, "--armature"])
    assert text.exit_code == 0, text.output
    held = ", ".join(f"{rotor} in {beta}" for rotor, beta in regrouped.items())
    assert (
        f"rotor inertia: tau_i gains Ia_i qdd_i, Ia_i among the base parameters; not apart from a link's inertia"
        f" (regrouped): {held}" in text.output.splitlines()
    )
    (ia3,) = [line for line in text.output.splitlines() if line.split()[:1] == ["Ia_3"]]
    assert ia3.split()[3:5] == ["kg", "m^2"] and ia3.endswith("rotor inertia of joint 3, reflected to the joint")


def test_rotor_inertia_regroups_exactly_and_agrees_with_pinocchio_in_rank() -> None:
    """With armature columns the exact elimination still proves Y_b beta = Y pi, and the number of base
    parameters is the numerical rank of Pinocchio's regressor with a unit column e_i qdd_i per joint."""
    from test_regressor import numeric_rank, pinocchio_column, pinocchio_regressor, samples

    from chaindyn_cli.engine.regressor import base_residuals

    for spec in (load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml"), TREE):
        reg = regressor(spec, armature=True)
        assert base_residuals(reg) == [], spec.name
        rng = np.random.default_rng(3)
        values = random_parameters(spec, rng)
        q, qd, qdd, g = samples(spec, rng)
        theirs, _, chain = pinocchio_regressor(spec, values, q, qd, qdd, g)
        n, count = spec.numlinks, q.shape[0]
        columns = []
        for p, parameter in enumerate(reg.parameters):
            if parameter.name.startswith("Ia_"):  # e_i qdd_i
                rotor = np.zeros((count, n))
                rotor[:, int(parameter.name[3:]) - 1] = qdd[:, int(parameter.name[3:]) - 1]
                columns.append(rotor)
            else:
                columns.append(theirs[:, :, pinocchio_column(reg, p, chain)])
        stacked = np.stack(columns, axis=2).reshape(count * n, -1)
        assert numeric_rank(stacked) == len(reg.base), spec.name
        assert len(reg.base) > len(regressor(spec).base), spec.name


def test_a_spec_with_rotors_identifies_them_without_the_option(tmp_path: Path) -> None:
    """armature: 1 in the spec: its regressor holds the Ia_i already, so identify estimates them (and says
    which regroup) with no --armature, and the definitions are the spec's (Ia_3 is itself)."""
    from dataclasses import replace

    spec = replace(load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml"), armature=1)
    rng = np.random.default_rng(13)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(spec.numlinks, rng)
    g = tilting_gravity(q.shape[0])
    rotors = np.array([values[symbols.armature(i + 1)] for i in range(spec.numlinks)])
    tau = simulate(spec, values, q, qd, qdd, g, rotors)
    path = write_csv(tmp_path / "rotors.csv", spec.numlinks, q, qd, qdd, tau, g)
    result = identify_file(spec, path, [f"{k}={values[k]!r}" for k in regressor(spec).kinematic])
    truth = true_base(spec, values)
    assert "Ia_3" in truth and [str(e.parameter) for e in result.estimates] == list(truth)
    for e in result.estimates:
        assert abs(e.value - truth[str(e.parameter)]) <= 1e-8 * max(1.0, abs(truth[str(e.parameter)]))
    assert result.armature and {str(r): str(b) for r, b in result.armature_regrouped} == {
        "Ia_1": "ZZ_1R",
        "Ia_2": "ZZ_2R",
    }


@pytest.mark.parametrize("given", ["values: {Ia_3: 0}\n", "--value Ia_3=0"])
def test_a_rotor_inertia_fixed_at_zero_stays_fixed_with_armature(given: str, tmp_path: Path) -> None:
    """armature: 1 with Ia_3 given as 0 (in the spec's values or by --value): --armature estimates the other
    rotors, and Ia_3 is fixed at 0 like any other fixed value, not estimated as a rotor the spec left out
    (the JSON's "values" said Ia_3: 0 while Ia_3 was among the estimates); so without --armature."""
    spec_path = tmp_path / "rotors.yaml"
    in_spec = given if given.startswith("values") else ""
    spec_path.write_text(f"name: rotors\nlinks: [{{}}, {{relation: perp}}, {{relation: par}}]\narmature: 1\n{in_spec}")
    spec = load_spec(spec_path)
    rng = np.random.default_rng(13)
    values = random_parameters(spec, rng) | {symbols.armature(3): 0.0}
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    rotors = np.array([values[symbols.armature(i)] for i in (1, 2, 3)])
    path = write_csv(tmp_path / "rotors.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g, rotors), g)
    options = [str(spec_path), str(path), *length_options(spec, values), *(given.split() if not in_spec else [])]
    for armature in (["--armature"], []):
        result = run_json([*options, *armature])
        assert result["values"]["Ia_3"] == 0.0
        assert [p["name"] for p in result["parameters"]] == [
            *("MX_1R", "ZZ_1R", "MX_2R", "YY_2R", "ZZ_2R", "MX_3", "YY_3", "ZZ_3")
        ]
        # the definition as the spec has it: its own value substituted, a --value's not
        assert result["fixed"] == [{"name": "Ia_3", "value": 0.0, "definition": "0" if in_spec else "Ia_3"}]
        assert result["residual_rms"] < 1e-9
        text = CliRunner().invoke(main, ["identify", *options, *armature]).output.splitlines()
        assert "fixed by the values: Ia_3 = 0" in text
        assert not any(line.split()[:1] == ["Ia_3"] for line in text)


def test_the_option_armature_takes_a_rotor_fixed_by_value(tmp_path: Path) -> None:
    """A spec without armature: 1: with --armature the Ia_i are unknowns of the fit, so --value Ia_3=0 (joint 3
    has no rotor) fixes one, as the README says; it was refused as no parameter of the chain. Without
    --armature there is no Ia_3 to fix."""
    spec_path = tmp_path / "plain.yaml"
    spec_path.write_text("name: plain\nlinks: [{}, {relation: perp}, {relation: par}]\n")
    spec = load_spec(spec_path)
    rng = np.random.default_rng(17)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    rotors = np.array([0.8, 0.35, 0.0])
    path = write_csv(tmp_path / "rotors.csv", 3, q, qd, qdd, simulate(spec, values, q, qd, qdd, g, rotors), g)
    options = [str(spec_path), str(path), *length_options(spec, values), "--value", "Ia_3=0"]
    result = run_json([*options, "--armature"])
    assert result["values"]["Ia_3"] == 0.0 and result["residual_rms"] < 1e-9
    assert result["fixed"] == [{"name": "Ia_3", "value": 0.0, "definition": "Ia_3"}]
    assert "Ia_3" not in [p["name"] for p in result["parameters"]]
    refused = CliRunner().invoke(main, ["identify", *options])
    assert refused.exit_code == 2 and "--value 'Ia_3=0': it is not a parameter of plain" in refused.stderr


def test_a_value_that_overrides_the_specs_own_keeps_the_definitions_readable(tmp_path: Path) -> None:
    """The spec fixes L_1 = 0.3 and m_3 = 1; --value L_1=0.351 overrides it. The definitions are the spec's
    with its own m_3 = 1 and L_1 left a symbol (L_1**2*m_2 + L_1**2 + ...), not 123201*m_2/1000000: the
    spec's definitions, which had L_1 = 0.3 in them, could never match and every one fell back to numbers."""
    spec_path = tmp_path / "ov.yaml"
    spec_path.write_text("name: ov\nlinks: [{}, {relation: perp}, {relation: par}]\nvalues: {L_1: 0.3, m_3: 1}\n")
    truth = replace(load_spec(spec_path), values=())  # the robot measured: L_1 = 0.351, m_3 = 1
    rng = np.random.default_rng(19)
    values = random_parameters(truth, rng) | {symbols.length(1): 0.351, symbols.mass(3): 1.0}
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    path = write_csv(tmp_path / "ov.csv", 3, q, qd, qdd, simulate(truth, values, q, qd, qdd, g), g)
    options = [str(spec_path), str(path), "--value", "L_1=0.351", "--value", f"L_2={values[symbols.length(2)]!r}"]
    result = run_json(options)
    definitions = {p["name"]: sp.sympify(p["definition"], locals=symbols.parse_names(3)) for p in result["parameters"]}
    L_1, m_1, m_2, Lcog1 = symbols.length(1), symbols.mass(1), symbols.mass(2), symbols.cog_length(1)
    zz_1r = L_1**2 * m_2 + L_1**2 + Lcog1**2 * m_1  # L_1^2 (m_2 + m_3) + Lcog1^2 m_1 with the spec's m_3 = 1
    assert sp.expand(definitions["ZZ_1R"] - zz_1r) == 0, definitions["ZZ_1R"]
    assert not [d for d in definitions.values() if any(abs(n.q) > 1000 for n in d.atoms(sp.Rational))]
    estimate = next(p["estimate"] for p in result["parameters"] if p["name"] == "ZZ_1R")
    assert math.isclose(estimate, float(zz_1r.xreplace(values)), rel_tol=1e-8)


def test_the_readme_example_as_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The README's recipe for samples (the committed generated code) and its identify report: the command
    prints what the README shows, within the last digits a platform's least squares may change."""
    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in readme.split("```python\n")[1:]]
    (recipe,) = [b for b in blocks if "import dnetypeA3 as chain" in b]
    command = "    $ chaindyn identify specs/threelink/dnetypeA3.yaml samples.csv --value L_1=0.4\n"
    shown = readme.split(command, 1)[1].split("\n\n", 1)[0].splitlines()
    (tmp_path / "output").symlink_to(REPO_ROOT / "output")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(REPO_ROOT / "output" / "threelink" / "code"))
    exec(compile(recipe, "README.md", "exec"), {})
    spec = str(REPO_ROOT / "specs" / "threelink" / "dnetypeA3.yaml")
    result = CliRunner().invoke(main, ["identify", spec, "samples.csv", "--value", "L_1=0.4"])
    assert result.exit_code == 0, result.output
    _numbers_agree(result.output.splitlines(), [line[4:] for line in shown])


def _numbers_agree(printed: list[str], shown: list[str]) -> None:
    """The same lines, word for word, every number within a relative 1e-6 of the shown one."""
    assert len(printed) == len(shown)
    for ours, theirs in zip(printed, shown):
        a, b = ours.split(), theirs.split()
        assert len(a) == len(b), (ours, theirs)
        for x, y in zip(a, b):
            try:
                assert math.isclose(float(x.rstrip(";")), float(y.rstrip(";")), rel_tol=1e-6), (ours, theirs)
            except ValueError:
                assert x == y, (ours, theirs)


ARM_JOINT = (
    '<joint name="{0}" type="revolute"><parent link="{1}"/><child link="{2}"/><origin xyz="{3}"/>'
    '<axis xyz="{4}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
)
ARM_URDF = "\n".join(
    [
        '<robot name="arm">',
        '<link name="base"/>',
        "{links}",
        ARM_JOINT.format("j1", "base", "l1", "0 0 0.1", "0 0 1"),
        ARM_JOINT.format("j2", "l1", "l2", "0 0 0.2", "0 1 0"),
        ARM_JOINT.format("j3", "l2", "l3", "0.4 0 0", "0 1 0"),
        "</robot>",
    ]
)
ARM_LINK = (
    '<link name="{0}"><inertial><origin xyz="0.1 0 0"/><mass value="1.5"/>'
    '<inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)


def test_free_zeros_let_identification_fit_a_robot_whose_cad_zeros_are_not_zero(tmp_path: Path) -> None:
    """A CAD file's zeros (COG on the link line, no products of inertia) are not the real robot's: samples of
    a robot with every inertial parameter random fit exactly with `import --symbolic-inertia --free-zeros`,
    and only with a bias when the file's zeros stay fixed."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(ARM_URDF.format(links="\n  ".join(ARM_LINK.format(f"l{i}") for i in (1, 2, 3))))
    specs = {}
    for label, extra in (("fixed", []), ("free", ["--free-zeros"])):
        specs[label] = tmp_path / f"{label}.yaml"
        result = CliRunner().invoke(main, ["import", str(urdf), "--symbolic-inertia", *extra, "-o", str(specs[label])])
        assert result.exit_code == 0, result.output
    free = load_spec(specs["free"])
    assert "cog: [xcog2, ycog2, zcog2]" in specs["free"].read_text() and "\n  Ixy2: 0" not in specs["free"].read_text()
    rng = np.random.default_rng(4)
    truth = random_parameters(free, rng)
    q, qd, qdd = trajectory(3, rng)
    g = tilting_gravity(q.shape[0])
    data = write_csv(tmp_path / "robot.csv", 3, q, qd, qdd, simulate(free, truth, q, qd, qdd, g), g)
    fitted = run_json([str(specs["free"]), str(data)])
    biased = run_json([str(specs["fixed"]), str(data)])
    assert fitted["residual_rms"] < 1e-9 and len(fitted["parameters"]) > len(biased["parameters"])
    assert biased["residual_rms"] > 1e-3, (fitted["residual_rms"], biased["residual_rms"])


def test_a_fit_beyond_the_memory_here_is_refused_before_it_is_built(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """400 samples of three joints with 6 base parameters: 1200 x 6 doubles four times (Y_b, and numpy's SVD's
    copy, LAPACK's U and the U returned) and 8 columns of 1200 (the samples, the torque, the residual), 300 KiB.
    With 64 KiB allowed, the fit is refused with the figures, before any matrix is built."""
    from chaindyn_cli.model import budget

    spec = load_spec(PLANAR)
    values, path = experiment(spec, 6, tmp_path)
    monkeypatch.setattr(budget, "memory_limit", lambda workers: 64 * 1024)
    result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *length_options(spec, values)])
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {path}: 400 samples make a fit of 1200 x 6 that needs about 300 KiB, more than the 64 KiB"
        " here; keep one sample in 5\n"
    )


@pytest.mark.parametrize(
    ("friction", "weighted"), [((), False), ((), True), (("viscous", "coulomb", "offset"), True)], ids=str
)
def test_the_memory_a_fit_is_said_to_need_is_at_least_what_it_takes(friction: tuple, weighted: bool) -> None:
    """The check counted Y_b twice (three times weighted); numpy's arrays alone (tracemalloc: not the buffers
    numpy's SVD mallocs for LAPACK, which fit_memory counts too) were 2.8 times it, 3.8 weighted, the samples
    besides. fit_memory, with the samples it holds, covers them."""
    import tracemalloc

    from chaindyn_cli.identify import fit_memory

    spec = load_spec(PLANAR)
    rng = np.random.default_rng(3)
    q, qd, qdd = trajectory(3, rng, count=20000)
    tau = rng.normal(0.0, 1.0, q.shape) * [1.0, 0.1, 0.01] + np.sin(3 * q)  # noise unlike per joint: passes
    samples = Samples("memory", q, qd, qdd, tau, tilting_gravity(20000))
    values = (("L_1", Fraction(1, 2)), ("L_2", Fraction(2, 5)))
    identify(spec, samples, values, None, friction, False, weighted)  # the regressor derived, cached
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        result = identify(spec, samples, values, None, friction, False, weighted)
        peak = tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()
    held = sum(a.nbytes for a in (q, qd, qdd, tau, samples.gravity))
    unknowns = len(regressor(spec).base) + 3 * len(friction)
    assert not weighted or result.weighting_passes > 1
    assert peak + held <= fit_memory(3 * 20000, unknowns, weighted), (peak + held) / (3 * 20000 * unknowns * 8)


@pytest.mark.parametrize(
    ("scale_q", "scale_qd", "warned"),
    [(1.0, 1.0, None), (180 / np.pi, 1.0, "q in degrees"), (1.0, 180 / np.pi, "qd (and qdd) in degrees per second")],
    ids=["radians", "q-degrees", "qd-degrees"],
)
def test_angles_logged_in_degrees_are_warned_of_by_the_time_column(
    scale_q: float, scale_qd: float, warned: str | None, tmp_path: Path
) -> None:
    """Angles in degrees fitted as radians gave confident wrong estimates with no word; a log's time column
    tells: q then changes 57.3 times as fast as qd says. Here two logs appended, each clock starting at 0."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(4)
    values = random_parameters(spec, rng)
    logs = [trajectory(3, rng) for _ in range(2)]  # two experiments, one file
    q, qd, qdd = (np.concatenate([log[k] for log in logs]) for k in range(3))
    time = np.tile(np.linspace(0.0, 20.0, 400), 2)
    tau = simulate(spec, values, q, qd, qdd, np.tile([0.0, 0.0, 9.81], (q.shape[0], 1)))
    path = write_csv(tmp_path / "log.csv", 3, q * scale_q, qd * scale_qd, qdd * scale_qd, tau)
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([f"t,{header}", *(f"{float(s)!r},{row}" for s, row in zip(time, rows))]) + "\n")
    result = run_json([str(PLANAR), str(path), *length_options(spec, values)])
    text = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *length_options(spec, values)]).output
    if warned is None:
        assert result["units_suspect"] == [] and "warning" not in text
    else:
        assert [entry["joint"] for entry in result["units_suspect"]] == [1, 2, 3]
        assert all(abs(entry["ratio"] / (scale_q / scale_qd) - 1) < 0.01 for entry in result["units_suspect"])
        assert f"warning: joint 1's q changes {scale_q / scale_qd:.3g} times as fast as its qd says" in text
        assert f"{warned}? identify reads radians" in text


def test_a_joint_stuck_while_its_rate_is_noise_is_not_judged_and_says_nothing(tmp_path: Path) -> None:
    """q constant (a stuck encoder), qd noise: no units to judge, and no numpy warning on stderr."""
    spec = load_spec(PLANAR)
    rng = np.random.default_rng(5)
    values = random_parameters(spec, rng)
    q, qd, qdd = trajectory(3, rng)
    q[:, 2] = 0.3
    tau = simulate(spec, values, q, qd, qdd, np.tile([0.0, 0.0, 9.81], (q.shape[0], 1)))
    path = write_csv(tmp_path / "log.csv", 3, q, qd, qdd, tau)
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([f"t,{header}", *(f"{0.05 * k!r},{row}" for k, row in enumerate(rows))]) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's divide warning had reached stderr
        result = CliRunner().invoke(main, ["identify", str(PLANAR), str(path), *length_options(spec, values), "--json"])
    assert result.exit_code == 0 and result.stderr == "", result.output
    assert json.loads(result.stdout)["units_suspect"] == []


def test_gravity_scattered_at_rounding_level_is_one_gravity_vector(tmp_path: Path) -> None:
    """9.81 along z with a direction scattered by 1e-14 (an IMU's values through a rotation): one gravity
    vector, as the exact (0, 0, 9.81) is; it was read as a tilted direction, "its size varying"."""
    source, spec, values, (q, qd, qdd) = shoulder_experiment(tmp_path, seed=8)
    scatter = np.random.default_rng(9).normal(size=q.shape[0]) * 1e-14
    g = 9.81 * np.column_stack([scatter, 0 * scatter, np.sqrt(1 - scatter**2)])
    tau = simulate(spec, values, q, qd, qdd, g)
    scattered = run_json(
        [str(source), str(write_csv(tmp_path / "s.csv", 3, q, qd, qdd, tau, g)), *length_options(spec, values)]
    )
    steady = np.tile([0.0, 0.0, 9.81], (q.shape[0], 1))
    exact = run_json(
        [str(source), str(write_csv(tmp_path / "e.csv", 3, q, qd, qdd, tau, steady)), *length_options(spec, values)]
    )
    assert scattered["gravity_direction"] is None
    assert scattered["gravity"] == pytest.approx([0.0, 0.0, 9.81], abs=1e-12)
    for key in ("regrouped", "silent", "not_excited"):
        assert scattered[key] == exact[key], key
    assert [p["name"] for p in scattered["parameters"]] == [p["name"] for p in exact["parameters"]]


def test_json_names_every_name_its_definitions_are_written_in(tmp_path: Path) -> None:
    """`--json` gave definitions but not the names they are written in, which a script needs as sympify's
    locals (a parameter may be called beta, N or S, which a plain sympify reads as sympy's own): "names" has
    the chain's parameters, the derive JSON's "parameters" and "zeroed" in the chain's order (with the
    rotors of --armature), then the friction coefficients; every definition reads in them alone."""
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish.json_doc import chain_json

    text = (
        "name: sn\nlinks: [{cog: [N, S, zeta]}, {relation: perp, cog: [O, Q, gamma]}, {relation: par}]\n"
        "inertia: full\nmeta: {datetime: 01-Jan-2026 00:00:00}\n"
    )
    source = tmp_path / "sn.yaml"
    source.write_text(text)
    spec = load_spec(source)
    values, path = experiment(spec, 5, tmp_path, gravity=np.array([0.0, 0.0, 9.81]))
    result = run_json([str(source), str(path), *length_options(spec, values), "--friction", "viscous", "--armature"])
    with_rotors = text.replace("inertia: full", "inertia: full\narmature: 1")
    derivation = derive(parse_spec(with_rotors, "sn.yaml"))
    derived = json.loads(chain_json(derivation))
    chain = [name for name in result["names"] if not name.startswith("Fv_")]
    assert sorted(chain) == sorted(derived["parameters"] + derived["zeroed"]) and "Ia_3" in chain
    assert chain == [p.name for p in linkage_from_spec(derivation.spec).parameters]  # the chain's order
    assert result["names"][len(chain) :] == ["Fv_1", "Fv_2", "Fv_3"]
    own = {name: sp.Symbol(name) for name in result["names"]}
    entries = [e for key in ("parameters", "fixed", "not_excited", "undetermined", "silent") for e in result[key]]
    words = {w for e in entries for w in re.findall(r"[A-Za-z_]\w*", e["definition"])}
    assert result["silent"] and {"N", "S", "O", "Q", "gamma"} <= words  # sympy's names, read as the chain's
    for entry in entries:
        read = sp.sympify(entry["definition"], locals=own)
        assert all(a in own.values() or a.is_Rational for a in read.atoms()), entry
        assert not read.atoms(sp.Function), entry
