"""Generated MATLAB/Octave: every function file run in one octave-cli process (Debian's Octave), every
routine of every chain compared with Pinocchio; forward_dynamics' status and error."""

from __future__ import annotations

import numpy as np
import pytest
from export_cases import Prepared, cases, prepare
from export_harness import assert_base_torque, assert_close, references, run_octave

from chaindyn_cli.export import render_code

CASES = cases()
BAD = "dneperppar3"  # negative masses: M is not positive definite


@pytest.fixture(scope="module")
def octave(
    tmp_path_factory: pytest.TempPathFactory, derived
) -> tuple[dict[str, Prepared], dict[str, list[np.ndarray]]]:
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
    bad = prepared[BAD]
    arguments = bad.states[0].arguments(bad.chain)
    arguments["p"] = np.array([-1.0 if s.name.startswith("m_") else 1.0 for s in bad.chain.parameters])
    bad_arguments = [arguments[a] for a in bad.chain.routine("forward_dynamics").arguments]
    calls.append(("bad", f"{BAD}_forward_dynamics", bad_arguments, 2))
    results = run_octave(folder, calls, expect_error=("bad1", f"{BAD}_forward_dynamics", bad_arguments))
    return prepared, results


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_every_routine_agrees_with_pinocchio(octave, name: str) -> None:
    prepared, results = octave
    item = prepared[name]
    chain = item.chain
    for k, state in enumerate(item.states):
        expected = references(chain.spec, state, chain.closed_form)
        found = {}
        for routine in chain.routines:
            outputs = results[f"{name}/{routine.name}/{k}"]
            ours = outputs[0].reshape(routine.shape, order="F")
            if routine.is_vector:
                ours = ours.reshape(-1)
            if routine.name == "forward_dynamics":
                assert outputs[1].tolist() == [0.0], f"{name}: status {outputs[1]} at state {k}"
            assert_close(ours, expected[routine.name], f"{name}_{routine.name}.m at state {k}")
            found[routine.name] = ours
        assert_base_torque(found, expected, f"{name} (Octave) at state {k}")


def test_forward_dynamics_status_and_error(octave) -> None:
    _, results = octave
    qdd, status = results["bad"]
    assert status[0] >= 1 and np.isnan(qdd).all()
    assert f"bad1:{BAD}_forward_dynamics:notPositiveDefinite" in results
