"""A chain whose mass matrix is singular at every configuration (joint 2 turns a point mass on its own axis:
it moves nothing) still gets its code: every routine but forward_dynamics agrees with Pinocchio, and
forward_dynamics reports pivot 2 in every language instead of the generator dividing by zero."""

from __future__ import annotations

import numpy as np
import pytest
from export_harness import assert_close, call_c, compile_library, import_module, random_states, references, run_octave

from chaindyn_cli.engine.routines import build_routines
from chaindyn_cli.export import render_code
from chaindyn_cli.model.spec import parse_spec

SPEC = "name: still2\nlinks:\n  - {}\n  - {relation: par, cog: [0, 0, 0]}\n"
COMPARED = ("mass_matrix", "gravity", "velocity_terms", "inverse_dynamics")


@pytest.fixture(scope="module")
def chain(derived):
    spec = parse_spec(SPEC, "still2.yaml")
    return build_routines(spec, derived(spec)), random_states(spec, np.random.default_rng(7))


def test_the_header_says_forward_dynamics_always_fails(chain) -> None:
    routines, _ = chain
    files = render_code(routines, ("py", "c", "m"))
    saying = {
        file for file, text in files.items() if "M is singular at every q (pivot 2 is zero" in " ".join(text.split())
    }
    assert {"still2.h", "still2.py", "still2_forward_dynamics.m", "still2_forward_dynamics_many.m"} <= saying


def test_python_raises_for_pivot_2_and_the_rest_agrees_with_pinocchio(chain, tmp_path) -> None:
    routines, states = chain
    ((file, text),) = render_code(routines, ("py",)).items()
    (tmp_path / file).write_text(text, encoding="utf-8")
    module = import_module(tmp_path / file)
    for state in states:
        arguments = state.arguments(routines)
        expected = references(routines, state)
        for name in COMPARED:
            result = getattr(module, name)(*(arguments[a] for a in routines.routine(name).arguments))
            assert_close(result, expected[name], f"still2.{name} (Python)")
        with pytest.raises(np.linalg.LinAlgError, match=r"not positive definite \(pivot 2\)"):
            module.forward_dynamics(*(arguments[a] for a in routines.routine("forward_dynamics").arguments))


def test_c_returns_2_and_leaves_qdd_untouched(chain, tmp_path) -> None:
    routines, states = chain
    library = compile_library(render_code(routines, ("c",)), tmp_path, "still2")
    for state in states:
        arguments = state.arguments(routines)
        expected = references(routines, state)
        for name in COMPARED:
            assert_close(call_c(library, routines, name, arguments), expected[name], f"still2.{name} (C)")
        status, qdd = call_c(library, routines, "forward_dynamics", arguments)
        assert status == 2
        assert np.isnan(qdd).all()


def test_octave_gives_status_2(chain, tmp_path) -> None:
    routines, states = chain
    for file, text in render_code(routines, ("m",)).items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    arguments = states[0].arguments(routines)
    inputs = [arguments[a] for a in routines.routine("forward_dynamics").arguments]
    results = run_octave(tmp_path, [("fd", "still2_forward_dynamics", inputs, 2)])
    qdd, status = results["fd"]
    assert status.tolist() == [2.0]
    assert np.isnan(qdd).all()
