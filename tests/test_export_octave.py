"""Generated MATLAB/Octave: every function file run in one octave-cli process (Debian's Octave), every
routine of every chain compared with Pinocchio; forward_dynamics' status and error."""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from export_cases import Prepared, cases, prepare
from export_harness import assert_base_torque, assert_close, references, require_tool, run_octave

from chaindyn_cli import ChainSpec, Derivation
from chaindyn_cli.engine.routines import Routine
from chaindyn_cli.export import render_code

CASES = cases()
#: The module's fixture: the cases prepared, and every Octave call's outputs by the call's key.
Octave = tuple[dict[str, Prepared], dict[str, list[np.ndarray]]]
STATE_ARRAYS = ("q", "qd", "qdd", "tau")
BAD = "dneperppar3"  # negative masses: M is not positive definite
PARTLY = "dneperp2"  # parameters L_1, Lcog1, m_1, Lcog2, m_2


@pytest.fixture(scope="module")
def octave(tmp_path_factory: pytest.TempPathFactory, derived: Callable[[ChainSpec], Derivation]) -> Octave:
    folder = tmp_path_factory.mktemp("m")
    prepared = prepare(CASES, derived)
    calls = []
    for name, item in prepared.items():
        chain = item.chain
        for file, text in render_code(chain, ("m",)).items():
            (folder / file).write_text(text, encoding="utf-8")
        for k, state in enumerate(item.states):
            arguments = state.arguments(chain)
            for routine in chain.routines:
                function = f"{chain.identifier}_{routine.name}"
                nout = 2 if routine.name == "forward_dynamics" else 1
                calls.append((f"{name}/{routine.name}/{k}", function, [arguments[a] for a in routine.arguments], nout))
        # <routine>_many: states 0 and 1 (one parameter set) as rows, g shared (state 0's), and state 1 alone
        # with that g to compare with
        first, second = item.states[0].arguments(chain), item.states[1].arguments(chain)
        rows = {a: np.vstack([first[a], second[a]]) for a in STATE_ARRAYS}
        for routine in chain.routines:
            if not any(a in STATE_ARRAYS for a in routine.arguments):
                continue
            function = f"{chain.identifier}_{routine.name}"
            nout = 2 if routine.name == "forward_dynamics" else 1
            many = [rows.get(a, first[a]) for a in routine.arguments]
            calls.append((f"{name}/{routine.name}/many", f"{function}_many", many, nout))
            if "g" in routine.arguments:  # one gravity per state (S x 3): each state's own
                own = [np.vstack([first["g"], second["g"]]) if a == "g" else x for a, x in zip(routine.arguments, many)]
                calls.append((f"{name}/{routine.name}/many-g", f"{function}_many", own, nout))
            alone = [second[a] if a in STATE_ARRAYS else first[a] for a in routine.arguments]
            calls.append((f"{name}/{routine.name}/1g0", function, alone, nout))
    bad = prepared[BAD]
    arguments = bad.states[0].arguments(bad.chain)
    arguments["p"] = np.array([-1.0 if s.name.startswith("m_") else 1.0 for s in bad.chain.parameters])
    bad_arguments = [arguments[a] for a in bad.chain.routine("forward_dynamics").arguments]
    calls.append(("bad", f"{BAD}_forward_dynamics", bad_arguments, 2))
    # a mass matrix positive definite at theta_2 = 0 and not at theta_2 = pi (m_1 < 0): M(1,1) = 3/4 - s2^2/4 + c2
    q = np.array([[0.3, 0.0], [0.3, np.pi]])
    qd, tau = np.array([[0.5, -0.2], [0.5, -0.2]]), np.array([[1.0, 2.0], [1.0, 2.0]])
    light = [np.array([1.0, 0.5, -2.0, 0.5, 1.0]), np.array([0.0, 9.81, 0.0])]
    calls.append(("partly", f"{PARTLY}_forward_dynamics_many", [q, qd, tau, *light], 2))
    calls.append(("partly0", f"{PARTLY}_forward_dynamics", [q[0], qd[0], tau[0], *light], 2))
    results = run_octave(folder, calls, expect_error=("bad1", f"{BAD}_forward_dynamics", bad_arguments))
    return prepared, results


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_every_routine_agrees_with_pinocchio(octave: Octave, name: str) -> None:
    prepared, results = octave
    item = prepared[name]
    chain = item.chain
    for k, state in enumerate(item.states):
        expected = references(chain, state)
        found = {}
        for routine in chain.routines:
            outputs = results[f"{name}/{routine.name}/{k}"]
            ours = outputs[0].reshape(routine.shape, order="F")
            if routine.is_vector:
                ours = ours.reshape(-1)
            elif routine.is_scalar:
                ours = ours.reshape(())
            if routine.name == "forward_dynamics":
                assert outputs[1].tolist() == [0.0], f"{name}: status {outputs[1]} at state {k}"
            assert_close(ours, expected[routine.name], f"{name}_{routine.name}.m at state {k}")
            found[routine.name] = ours
        assert_base_torque(found, expected, f"{name} (Octave) at state {k}", state)


def test_forward_dynamics_status_and_error(octave: Octave) -> None:
    _, results = octave
    qdd, status = results["bad"]
    assert status[0] >= 1 and np.isnan(qdd).all()
    assert f"bad1:{BAD}_forward_dynamics:notPositiveDefinite" in results


def test_forward_dynamics_status_per_state(octave: Octave) -> None:
    """Of two states, the one whose mass matrix is not positive definite gets its pivot's number and a row of
    NaN; the other is computed as alone."""
    prepared, results = octave
    assert [s.name for s in prepared[PARTLY].chain.parameters] == ["L_1", "Lcog1", "m_1", "Lcog2", "m_2"]
    qdd, status = results["partly"]
    alone, alone_status = results["partly0"]
    assert status[0] == 0 and status[1] >= 1 and alone_status.tolist() == [0.0]
    rows = qdd.reshape(2, 2, order="F")
    assert np.isnan(rows[1]).all() and np.isfinite(rows[0]).all()
    np.testing.assert_allclose(rows[0], alone, rtol=1e-13)


def _per_state(flat: np.ndarray, routine: Routine, states: int) -> np.ndarray:
    """A _many result as it comes back (column-major: S x N, or N x N x S) as one row per state, each row the
    one-state result flattened column-major."""
    size = routine.size
    assert flat.size == states * size, f"{routine.name}_many: {flat.size} numbers for {states} states"
    return flat.reshape(states, size, order="F") if routine.is_vector else flat.reshape(size, states, order="F").T


def _assert_each_state(rows: np.ndarray, singles: list[np.ndarray], label: str) -> None:
    for k, single in enumerate(singles):
        scale = 1e-12 * (1 + np.abs(single).max(initial=0.0))
        np.testing.assert_allclose(rows[k], single, rtol=1e-12, atol=scale, err_msg=f"{label} state {k}")


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_many_states_at_once_equal_one_call_per_state(octave: Octave, name: str) -> None:
    """<routine>_many takes S states as rows (p, k shared; g shared or S x 3) and gives S x N vectors and
    N x N x S matrices, state for state the one-state routine's."""
    prepared, results = octave
    chain = prepared[name].chain
    for routine in chain.routines:
        key = f"{name}/{routine.name}"
        if not any(a in STATE_ARRAYS for a in routine.arguments):
            assert f"{key}/many" not in results
            continue
        many = results[f"{key}/many"]  # g shared: state 0's, so state 1 alone was called with it too
        _assert_each_state(_per_state(many[0], routine, 2), [results[f"{key}/{k}"][0] for k in ("0", "1g0")], name)
        if routine.name == "forward_dynamics":
            assert many[1].tolist() == [0.0, 0.0]
        if "g" in routine.arguments:  # each state's own g: the one-state calls of states 0 and 1
            own = _per_state(results[f"{key}/many-g"][0], routine, 2)
            _assert_each_state(own, [results[f"{key}/{k}"][0] for k in ("0", "1")], f"{name} own g")


def test_an_argument_of_the_wrong_length_is_a_clear_error(
    tmp_path: Path, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """Octave indexes past a short vector with its own words and reads a leading part of a long one without a
    word (p passed where k belongs, a regressor of the wrong parameters): every routine checks every length.
    A _many routine checks every state array has q's rows too: Octave spreads a one-row qd over them unasked."""
    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.model.spec import parse_spec

    text = "name: sized2\nlinks: [{}, {relation: perp, offset: d}]\n"
    chain = build_routines(parse_spec(text, "sized2.yaml"))
    for file, code in render_code(chain, ("m",)).items():
        (tmp_path / file).write_text(code, encoding="utf-8")
    p, q, g = "ones(1, 6)", "[0.1 0.2]", "[0 0 9.81]"
    assert [s.name for s in chain.parameters] == ["L_1", "Lcog1", "m_1", "d_2", "Lcog2", "m_2"]
    assert [s.name for s in chain.kinematic] == ["L_1", "d_2"]
    cases = {  # call: the message it stops with
        f"sized2_mass_matrix([0.1 0.2 0.3], {p})": "sized2_mass_matrix: q must have 2 entries, got 3",
        f"sized2_mass_matrix({q}, ones(1, 7))": "sized2_mass_matrix: p must have 6 entries, got 7",
        f"sized2_gravity({q}, {p}, [0 9.81])": "sized2_gravity: g must have 3 entries, got 2",
        f"sized2_regressor({q}, {q}, {q}, {p}, {g})": "sized2_regressor: k must have 2 entries, got 6",
        f"sized2_inverse_dynamics({q}, [1], {q}, {p}, {g})": "sized2_inverse_dynamics: qd must have 2 entries, got 1",
        f"sized2_mass_matrix_many([{q}; {q}], ones(1, 5))": "sized2_mass_matrix_many: p must have 6 entries, got 5",
        f"sized2_regressor_many([{q}; {q}], [{q}; {q}], [{q}; {q}], [1 2 3], {g})": (
            "sized2_regressor_many: k must have 2 entries, got 3"
        ),
        f"sized2_inverse_dynamics_many([{q}; {q}], {q}, [{q}; {q}], {p}, {g})": (  # qd of one state, q of two
            "sized2_inverse_dynamics_many: qd must be S x 2, one state per row, S = 2 as q"
        ),
    }
    out = tmp_path / "messages.txt"
    lines = [f"addpath('{tmp_path}');", f"fid = fopen('{out}', 'w');"]
    for call in cases:
        caught = "catch err\n  fprintf(fid, '%s\\n', err.message);\nend"
        lines.append(f"try\n  {call};\n  fprintf(fid, 'no error\\n');\n{caught}")
    lines.append("fclose(fid);")
    (tmp_path / "driver.m").write_text("\n".join(lines) + "\n", encoding="utf-8")
    octave = require_tool("octave-cli")
    run = subprocess.run(
        [octave, "--no-gui", "--norc", "--quiet", "--no-history", str(tmp_path / "driver.m")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert out.read_text().splitlines() == list(cases.values())


def test_arguments_of_an_integer_or_single_class_are_taken_as_doubles(tmp_path: Path) -> None:
    """Octave computes in int32 where an int32 enters (M of int32 parameters came back int32, its entries
    rounded) and in single where a single does: every file takes its arguments as doubles."""
    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.model.spec import parse_spec

    chain = build_routines(parse_spec("name: classes2\nlinks: [{}, {relation: perp, offset: d}]\n", "c.yaml"))
    for file, code in render_code(chain, ("m",)).items():
        (tmp_path / file).write_text(code, encoding="utf-8")
    p, q, qd, g = "[1 1 2 1 1 2]", "[1 -2]", "[2 1]", "[0 0 10]"
    calls = {  # a call with the arguments of one class, and what it must equal
        "mass_matrix({c}({q}), {c}({p}))": "mass_matrix({q}, {p})",
        "inverse_dynamics({c}({q}), {c}({qd}), {c}({qd}), {c}({p}), {c}({g}))": (
            "inverse_dynamics({q}, {qd}, {qd}, {p}, {g})"
        ),
        "mass_matrix_many({c}([{q}; {qd}]), {c}({p}))": "mass_matrix_many([{q}; {qd}], {p})",
        "regressor_many({c}([{q}; {qd}]), {c}([{q}; {qd}]), {c}([{q}; {qd}]), {c}([1 2]), {c}({g}))": (
            "regressor_many([{q}; {qd}], [{q}; {qd}], [{q}; {qd}], [1 2], {g})"
        ),
    }
    out = tmp_path / "classes.txt"
    lines = [f"addpath('{tmp_path}');", f"fid = fopen('{out}', 'w');"]
    for kind in ("int32", "single"):
        for call, expected in calls.items():
            ours = f"classes2_{call.format(c=kind, p=p, q=q, qd=qd, g=g)}"
            theirs = f"classes2_{expected.format(p=p, q=q, qd=qd, g=g)}"
            lines.append(f"a = {ours}; b = {theirs};")
            lines.append(f"fprintf(fid, '%s %s %d\\n', '{kind}', class(a), isequal(a, b));")
    lines.append("fclose(fid);")
    (tmp_path / "driver.m").write_text("\n".join(lines) + "\n", encoding="utf-8")
    run = subprocess.run(
        [require_tool("octave-cli"), "--no-gui", "--norc", "--quiet", "--no-history", str(tmp_path / "driver.m")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert out.read_text().splitlines() == [f"{kind} double 1" for kind in ("int32", "single") for _ in calls]
