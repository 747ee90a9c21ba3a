"""A chain whose mass matrix is singular at every configuration (joint 2 turns a point mass on its own axis:
it moves nothing) still gets its code: every routine but forward_dynamics agrees with Pinocchio, and
forward_dynamics reports pivot 2 in every language instead of the generator dividing by zero."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from export_harness import (
    State,
    assert_close,
    call_c,
    compile_library,
    import_module,
    random_states,
    references,
    run_octave,
)

from chaindyn_cli import ChainSpec, Derivation
from chaindyn_cli.engine.routines import ChainRoutines, build_routines
from chaindyn_cli.export import render_code
from chaindyn_cli.model.spec import load_spec, parse_spec

SPEC = "name: still2\nlinks:\n  - {}\n  - {relation: par, cog: [0, 0, 0]}\n"
#: A chain's routines and its random states (the chain and massless fixtures).
Routed = tuple[ChainRoutines, list[State]]
COMPARED = ("mass_matrix", "gravity", "velocity_terms", "inverse_dynamics")


@pytest.fixture(scope="module")
def chain(derived: Callable[[ChainSpec], Derivation]) -> Routed:
    spec = parse_spec(SPEC, "still2.yaml")
    return build_routines(spec, derived(spec)), random_states(spec, np.random.default_rng(7))


def test_the_header_says_forward_dynamics_always_fails(chain: Routed) -> None:
    routines, _ = chain
    files = render_code(routines, ("py", "c", "m"))
    saying = {
        file for file, text in files.items() if "M is singular at every q (pivot 2 is zero" in " ".join(text.split())
    }
    assert {"still2.h", "still2.py", "still2_forward_dynamics.m", "still2_forward_dynamics_many.m"} <= saying


def test_python_raises_for_pivot_2_and_the_rest_agrees_with_pinocchio(chain: Routed, tmp_path: Path) -> None:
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
        rows = [np.tile(arguments[a], (3, 1)) for a in ("q", "qd", "tau")]
        with pytest.raises(np.linalg.LinAlgError) as raised:  # pivot 2 is 0 whatever the state: no rows to name
            module.forward_dynamics_many(*rows, arguments["p"], arguments["g"])
        message = "still2.forward_dynamics_many: the mass matrix is not positive definite (pivot 2) in every state"
        assert str(raised.value) == message


def test_c_returns_2_and_leaves_qdd_untouched(chain: Routed, tmp_path: Path) -> None:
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


def test_octave_gives_status_2(chain: Routed, tmp_path: Path) -> None:
    routines, states = chain
    for file, text in render_code(routines, ("m",)).items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    arguments = states[0].arguments(routines)
    inputs = [arguments[a] for a in routines.routine("forward_dynamics").arguments]
    results = run_octave(tmp_path, [("fd", "still2_forward_dynamics", inputs, 2)])
    qdd, status = results["fd"]
    assert status.tolist() == [2.0]
    assert np.isnan(qdd).all()


#: (states S, outputs) of still2's forward_dynamics_many, whose pivot 2 is zero whatever the state
ALWAYS_FAILING = {
    "no states, qdd alone": (0, 1),
    "no states, with status": (0, 2),
    "three states, qdd alone": (3, 1),
    "three states, with status": (3, 2),
}


@pytest.mark.parametrize(("count", "outputs"), ALWAYS_FAILING.values(), ids=ALWAYS_FAILING.keys())
def test_a_pivot_failing_in_every_state_is_said_so_for_any_number_of_states(
    chain: Routed, tmp_path: Path, count: int, outputs: int
) -> None:
    """With zero states (zeros(0, N)) and a pivot of the parameters alone, Octave's _many asked for qdd
    alone stopped with "index (1): out of bound" (it read status(1), of no state) where Python raises "...
    in every state". Octave now raises its own error, "in every state" like Python, for any S; with status
    it gives S x N NaN and S statuses 2, both empty for no states."""
    routines, states = chain
    files = render_code(routines, ("py", "m"))
    for file, text in files.items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    arguments = states[0].arguments(routines)
    rows = [np.tile(arguments[a], (count, 1)) for a in ("q", "qd", "tau")]
    inputs = [*rows, arguments["p"], arguments["g"]]
    module = import_module(tmp_path / "still2.py")
    with pytest.raises(np.linalg.LinAlgError, match=r"\(pivot 2\) in every state$"):
        module.forward_dynamics_many(*inputs)
    if outputs == 1:
        errors: dict[str, str] = {}
        assert run_octave(tmp_path, [("fd", "still2_forward_dynamics_many", inputs, 1)], errors=errors) == {}
        message = "still2_forward_dynamics_many: the mass matrix is not positive definite (pivot 2 in every state)"
        assert errors == {"fd": message}
        return
    (tmp_path / "fd_shape.m").write_text(
        "function r = fd_shape(q, qd, tau, p, g)\n  [qdd, status] = still2_forward_dynamics_many(q, qd, tau, p, g);\n"
        "  r = [size(qdd), size(status), all(isnan(qdd(:))), status(:)'];\nend\n",
        encoding="utf-8",
    )
    (found,) = run_octave(tmp_path, [("fd", "fd_shape", inputs, 1)])["fd"]
    assert found.tolist() == [count, 2, count, 1, 1, *[2] * count]


# -- a chain without mass ----------------------------------------------------------------------------------
MASSLESS = "name: massless2\nlinks: [{}, {relation: par}]\nvalues: {m_1: 0, m_2: 0}\n"
EMPTY = ("standard_parameters", "base_parameters", "floor_base_parameters")  # and their regressors


@pytest.fixture(scope="module")
def massless(derived: Callable[[ChainSpec], Derivation]) -> Routed:
    spec = parse_spec(MASSLESS, "massless2.yaml")
    return build_routines(spec, derived(spec)), random_states(spec, np.random.default_rng(3))


def _regressor_of(name: str) -> str:
    return name.replace("parameters", "regressor").replace("standard_", "")


def test_a_massless_chain_has_no_parameters_and_its_code_still_compiles_and_runs(
    massless: Routed, tmp_path: Path
) -> None:
    """Every mass fixed at 0: pi, beta and beta_floor are empty, their regressors N x 0. C has no arrays
    of size 0, so it takes [1] and writes nothing; Python and Octave give the empty shapes; the rest (all
    zero, as Pinocchio's) agrees."""
    routines, states = massless
    assert all(routines.routine(name).size == 0 for name in EMPTY)
    files = render_code(routines, ("py", "c", "m"))
    library = compile_library({f: t for f, t in files.items() if f.endswith((".c", ".h"))}, tmp_path, "massless2")
    module = import_module(write(tmp_path, files, "massless2.py"))
    arguments = states[0].arguments(routines)
    expected = references(routines, states[0])
    for name in (*COMPARED, "B", "C", "kinetic_energy", "potential_energy"):
        routine = routines.routine(name)
        inputs = [arguments[a] for a in routine.arguments]
        assert_close(call_c(library, routines, name, arguments), expected[name], f"massless2.{name} (C)")
        assert_close(getattr(module, name)(*inputs), expected[name], f"massless2.{name} (Python)")
    for name in EMPTY:
        for routine in (routines.routine(name), routines.routine(_regressor_of(name))):
            assert call_c(library, routines, routine.name, arguments).size == 0
            inputs = [arguments[a] for a in routine.arguments]
            assert getattr(module, routine.name)(*inputs).shape == ((2, 0) if "regressor" in routine.name else (0,))
    q = np.tile(arguments["q"], (4, 1))
    assert module.base_regressor_many(q, q, q, arguments["k"], arguments["g"]).shape == (4, 2, 0)
    for file in (f for f in files if f.endswith(".m")):
        write(tmp_path, files, file)
    wrappers = {f"shape_{name}": (f"{name}(p)", [arguments["p"]]) for name in EMPTY} | {
        "shape_base_regressor": (
            "base_regressor(q, qd, qdd, k, g)",
            [arguments[a] for a in ("q", "qd", "qdd", "k", "g")],
        ),
        "shape_base_regressor_many": (
            "base_regressor_many(q, qd, qdd, k, g)",
            [np.tile(arguments[a], (3, 1)) for a in ("q", "qd", "qdd")] + [arguments["k"], arguments["g"]],
        ),
    }
    calls = []
    for wrapper, (call, inputs) in wrappers.items():
        names = call[call.index("(") + 1 : -1]
        (tmp_path / f"{wrapper}.m").write_text(f"function s = {wrapper}({names})\n  s = size(massless2_{call});\nend\n")
        calls.append((wrapper, wrapper, inputs, 1))
    shapes = {key: value[0].tolist() for key, value in run_octave(tmp_path, calls).items()}
    assert shapes == {
        "shape_standard_parameters": [0.0, 1.0],
        "shape_base_parameters": [0.0, 1.0],
        "shape_floor_base_parameters": [0.0, 1.0],
        "shape_base_regressor": [2.0, 0.0],
        "shape_base_regressor_many": [2.0, 0.0, 3.0],
    }


def write(folder: Path, files: dict[str, str], name: str) -> Path:
    (folder / name).write_text(files[name], encoding="utf-8")
    return folder / name


# -- a mass matrix singular at some states: which pivot, which states --------------------------------------
# Link 1 massless and of no length: M = [[m_2 Lcog2^2 sin(q2)^2, 0], [0, m_2 Lcog2^2]]: pivot 1 is zero where
# sin(q2) = 0, pivot 2 never; with m_2 = 0 both are zero, and the first (pivot 1) is the one reported.
SOMETIMES = "name: sometimes2\nlinks: [{}, {relation: perpz}]\nvalues: {L_1: 0, m_1: 0}\n"


def test_the_first_failing_pivot_and_the_failing_states_are_named(
    derived: Callable[[ChainSpec], Derivation], tmp_path: Path
) -> None:
    """As a Cholesky reports it: the first pivot that is not positive, in every language (C checked pivot 2,
    a product of parameters alone, before pivot 1); a _many call names the states (rows) that fail, and
    Octave's gives NaN rows and a status per state, or, asked for qdd alone, an error naming the first
    failing state (1-based) that a caller could not otherwise tell from NaN."""
    spec = parse_spec(SOMETIMES, "sometimes2.yaml")
    routines = build_routines(spec, derived(spec))
    files = render_code(routines, ("py", "c", "m"))
    module = import_module(write(tmp_path, files, "sometimes2.py"))
    library = compile_library({f: t for f, t in files.items() if f.endswith((".c", ".h"))}, tmp_path, "sometimes2")
    q = np.array([[0.1, 0.5], [0.2, 0.0], [0.3, 1.0], [-0.4, 0.0]])
    zero, g = np.zeros((4, 2)), [0.0, 0.0, 9.81]
    assert list(module.PARAMETERS) == ["Lcog2", "m_2"]
    with pytest.raises(np.linalg.LinAlgError) as raised:
        module.forward_dynamics_many(q, zero, zero, [0.5, 1.0], g)
    message = "sometimes2.forward_dynamics_many: the mass matrix is not positive definite (pivot 1) in states 1, 3"
    assert str(raised.value) == message + " (rows, from 0)"
    with pytest.raises(np.linalg.LinAlgError) as raised:
        module.forward_dynamics_many(q, zero, zero, [0.5, 0.0], g)  # m_2 = 0: both pivots zero everywhere
    assert "(pivot 1) in states 0, 1, 2, 3 (rows, from 0)" in str(raised.value)
    for p, pivot in (([0.5, 1.0], 1), ([0.5, 0.0], 1)):
        arguments = {"q": q[1], "qd": zero[0], "tau": zero[0], "p": np.array(p), "g": np.array(g)}
        status, _ = call_c(library, routines, "forward_dynamics", arguments)
        assert status == pivot
        with pytest.raises(np.linalg.LinAlgError, match=rf"\(pivot {pivot}\)$"):
            module.forward_dynamics(q[1], zero[0], zero[0], p, g)
    for file in (f for f in files if f.endswith(".m")):
        write(tmp_path, files, file)
    some, none = ([q, zero, zero, np.array(p), np.array(g)] for p in ([0.5, 1.0], [0.5, 0.0]))
    errors: dict[str, str] = {}
    results = run_octave(
        tmp_path,
        [
            ("some", "sometimes2_forward_dynamics_many", some, 2),
            ("none", "sometimes2_forward_dynamics_many", none, 2),
            ("some1", "sometimes2_forward_dynamics_many", some, 1),  # no status asked for: an error instead
            ("none1", "sometimes2_forward_dynamics_many", none, 1),
        ],
        errors=errors,
    )
    (qdd, status), (_, every) = results["some"], results["none"]
    assert status.tolist() == [0.0, 1.0, 0.0, 1.0] and every.tolist() == [1.0, 1.0, 1.0, 1.0]
    rows = qdd.reshape(2, 4).T  # column-major 4 x 2
    assert np.isnan(rows[[1, 3]]).all() and np.isfinite(rows[[0, 2]]).all()
    message = "sometimes2_forward_dynamics_many: the mass matrix is not positive definite"
    assert errors == {"some1": f"{message} (pivot 1 at state 2)", "none1": f"{message} (pivot 1 at state 1)"}


# -- failing at different pivots in different states: every one named ---------------------------------------
#: dneperppar3 with a negative last mass: state 0 fails at pivot 2, state 1 at pivot 1 (the audit's states)
NEGATIVE_M3 = {"L_1": 0.3, "Lcog1": 0.15, "m_1": 2.0, "L_2": 0.5, "Lcog2": 0.25, "m_2": 1.5, "Lcog3": 0.2, "m_3": -1.0}
TWO_PIVOTS = np.array([[0.822, -1.381, -2.754], [1.329, 0.152, -1.139]])


def test_forward_dynamics_many_names_every_failing_state_with_its_own_pivot(
    derived: Callable[[ChainSpec], Derivation], tmp_path: Path
) -> None:
    """Python's forward_dynamics_many raised at the first pivot that failed in any state, naming only the states
    of that pivot (state 1, pivot 1), not state 0, which fails at pivot 2. Every failing state is named now,
    with its first failing pivot: the one its own forward_dynamics reports, and Octave's _many status."""
    spec = load_spec(Path(__file__).resolve().parents[1] / "specs" / "threelink" / "dneperppar3.yaml")
    routines = build_routines(spec, derived(spec))
    files = render_code(routines, ("py", "m"))
    for file, text in files.items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    module = import_module(tmp_path / "dneperppar3.py")
    p, g = [NEGATIVE_M3[name] for name in module.PARAMETERS], [0.0, 0.0, 9.81]
    zero = np.zeros_like(TWO_PIVOTS)
    for state, pivot in ((0, 2), (1, 1)):
        with pytest.raises(np.linalg.LinAlgError, match=rf"\(pivot {pivot}\)$"):
            module.forward_dynamics(TWO_PIVOTS[state], zero[state], zero[state], p, g)
    message = "dneperppar3.forward_dynamics_many: the mass matrix is not positive definite"
    with warnings.catch_warnings(), pytest.raises(np.linalg.LinAlgError) as raised:
        warnings.simplefilter("error")  # the failing states go on as NaN: no square root of a negative pivot
        module.forward_dynamics_many(TWO_PIVOTS, zero, zero, p, g)
    assert str(raised.value) == f"{message} (pivot 1) in state 1; (pivot 2) in state 0 (rows, from 0)"
    many = np.vstack([TWO_PIVOTS[[0, 1]]] * 4)  # eight states: five named per pivot at most
    with pytest.raises(np.linalg.LinAlgError) as raised:
        module.forward_dynamics_many(many, np.zeros_like(many), np.zeros_like(many), p, g)
    assert (
        str(raised.value) == f"{message} (pivot 1) in states 1, 3, 5, 7; (pivot 2) in states 0, 2, 4, 6 (rows, from 0)"
    )
    results = run_octave(
        tmp_path, [("fd", "dneperppar3_forward_dynamics_many", [TWO_PIVOTS, zero, zero, np.array(p), np.array(g)], 2)]
    )
    assert results["fd"][1].tolist() == [2.0, 1.0]


def test_a_nan_angle_in_forward_dynamics_is_that_states_nan_not_a_failing_mass_matrix(
    derived: Callable[[ChainSpec], Derivation], tmp_path: Path
) -> None:
    """A NaN in one state's q (a sensor dropout) makes its Cholesky pivots NaN: that state's qdd is NaN and the
    others are computed, as every other _many routine does; it was 'the mass matrix is not positive definite
    (pivot 1) in state 1' and stopped the whole call (Python), and blamed M (Octave), depending on which q was
    NaN."""
    spec = load_spec(Path(__file__).resolve().parents[1] / "specs" / "threelink" / "dneperppar3.yaml")
    routines = build_routines(spec, derived(spec))
    for file, text in render_code(routines, ("py", "m")).items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    module = import_module(tmp_path / "dneperppar3.py")
    p = [abs(NEGATIVE_M3[name]) for name in module.PARAMETERS]
    g = [0.0, 0.0, 9.81]
    q = np.array([[0.1, 0.2, 0.3], [0.1, np.nan, 0.3], [0.4, -0.5, 0.6]])
    zero = np.zeros_like(q)
    qdd = module.forward_dynamics_many(q, zero, zero, p, g)
    assert np.isnan(qdd[1]).all() and np.isfinite(qdd[[0, 2]]).all()
    for state in (0, 2):
        assert_close(qdd[state], module.forward_dynamics(q[state], zero[state], zero[state], p, g), "row")
    results = run_octave(
        tmp_path,
        [
            ("many", "dneperppar3_forward_dynamics_many", [q, zero, zero, np.array(p), np.array(g)], 2),
            ("one", "dneperppar3_forward_dynamics", [q[1], zero[1], zero[1], np.array(p), np.array(g)], 2),
        ],
    )
    assert results["many"][1].tolist() == [0.0, 0.0, 0.0] and results["one"][1].tolist() == [0.0]
    many = results["many"][0].reshape(3, 3, order="F")
    assert np.isnan(many[1]).all() and np.allclose(many[[0, 2]], qdd[[0, 2]], rtol=1e-12, atol=1e-12)
    assert np.isnan(results["one"][0]).all()
