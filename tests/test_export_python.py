"""Generated Python: every file imported (NumPy only) and every routine of every chain compared with Pinocchio;
p as a sequence or a mapping; clear errors for wrong input."""

from __future__ import annotations

import ast

import numpy as np
import pytest
from export_cases import Prepared, cases, prepare
from export_harness import assert_base_torque, assert_close, import_module, references

from chaindyn_cli.export import render_code

CASES = cases()


@pytest.fixture(scope="module")
def modules(tmp_path_factory: pytest.TempPathFactory, derived) -> dict[str, tuple[Prepared, object, str]]:
    folder = tmp_path_factory.mktemp("py")
    out = {}
    for name, item in prepare(CASES, derived).items():
        ((file, text),) = render_code(item.chain, ("py",)).items()
        (folder / file).write_text(text, encoding="utf-8")
        out[name] = (item, import_module(folder / file), text)
    return out


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_every_routine_agrees_with_pinocchio(modules, name: str) -> None:
    item, module, _ = modules[name]
    chain = item.chain
    assert module.PARAMETERS == tuple(s.name for s in chain.parameters)
    for k, state in enumerate(item.states):
        expected = references(chain.spec, state, chain.closed_form)
        arguments = state.arguments(chain)
        by_name = {
            "p": dict(zip(module.PARAMETERS, arguments["p"].tolist())),
            "k": dict(zip(module.KINEMATIC, arguments["k"].tolist())),
        }
        results = {}
        for routine in chain.routines:
            function = getattr(module, routine.name)
            args = [arguments[a] for a in routine.arguments]
            result = function(*args)
            assert_close(result, expected[routine.name], f"{name}.{routine.name} (Python) at state {k}")
            mapped = function(*[by_name.get(a, arguments[a].tolist()) for a in routine.arguments])
            assert np.array_equal(mapped, result), f"{name}.{routine.name}: p and k as mappings, vectors as lists"
            results[routine.name] = result
        assert_base_torque(results, expected, f"{name} (Python) at state {k}", state)
    assert module.KINEMATIC == tuple(s.name for s in chain.kinematic)
    assert module.STANDARD_PARAMETERS == tuple(s.name for s in chain.standard)
    assert module.BASE_PARAMETERS == tuple(s.name for s in chain.base)


def test_only_numpy_and_the_standard_library_are_imported(modules) -> None:
    for _, _, text in modules.values():
        imported = set()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                imported |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                imported.add((node.module or "").split(".")[0])
        assert imported <= {"numpy", "math", "collections"}, imported


def test_wrong_input_is_a_clear_error(modules) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = state.p(item.chain)
    with pytest.raises(ValueError, match="q: expected 3 values, got 2"):
        module.mass_matrix([0.1, 0.2], p)
    with pytest.raises(ValueError, match="p: expected 8 values, got 7"):
        module.mass_matrix(state.q, p[:-1])
    with pytest.raises(KeyError, match="p: no value for m_3"):
        module.mass_matrix(state.q, {name: 1.0 for name in module.PARAMETERS if name != "m_3"})


def test_forward_dynamics_raises_when_the_mass_matrix_is_not_positive_definite(modules) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = {name: (-1.0 if name.startswith("m_") else 1.0) for name in module.PARAMETERS}
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        module.forward_dynamics(state.q, state.qd, state.tau, p, state.g)


STATE_ARRAYS = ("q", "qd", "qdd", "tau")


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_many_states_at_once_equal_one_call_per_state(modules, name: str) -> None:
    """<routine>_many: the states as rows (p, k shared; g shared, or one per state) give the one-state
    routine's results, stacked; the first state's also equal Pinocchio's."""
    item, module, _ = modules[name]
    chain = item.chain
    shared = item.states[0].arguments(chain)
    rows = [state.arguments(chain) for state in item.states]
    expected = references(chain.spec, item.states[0], chain.closed_form)

    def each_state_alone(routine, per_state: tuple[str, ...]) -> np.ndarray:
        """<routine>_many with the arrays in per_state one row per state (the others shared, state 0's),
        checked row by row against the one-state routine; its result."""
        many = getattr(module, f"{routine.name}_many")(
            *[np.array([r[a] for r in rows]) if a in per_state else shared[a] for a in routine.arguments]
        )
        assert many.shape[0] == len(rows)
        for k, r in enumerate(rows):
            single = getattr(module, routine.name)(*[r[a] if a in per_state else shared[a] for a in routine.arguments])
            np.testing.assert_allclose(many[k], single, rtol=1e-12, atol=1e-12 * (1 + np.abs(single).max()))
        return many

    for routine in chain.routines:
        if not any(a in STATE_ARRAYS for a in routine.arguments):
            assert not hasattr(module, f"{routine.name}_many")
            continue
        many = each_state_alone(routine, STATE_ARRAYS)
        assert_close(many[0], expected[routine.name], f"{name}.{routine.name}_many (Python) at state 0")
        if "g" in routine.arguments:  # one gravity per state, shape (S, 3): each state's own g
            each_state_alone(routine, (*STATE_ARRAYS, "g"))


def test_many_states_with_mismatched_shapes_is_a_clear_error(modules) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = state.p(item.chain)
    with pytest.raises(ValueError, match=r"q: expected an array of shape \(S, 3\), got shape \(3,\)"):
        module.mass_matrix_many(state.q, p)
    with pytest.raises(ValueError, match=r"qd: expected an array of shape \(2, 3\), got shape \(1, 3\)"):
        module.velocity_terms_many([state.q, state.q], [state.qd], p)
    with pytest.raises(ValueError, match=r"g: expected 3 values or an array of shape \(2, 3\), got shape \(3, 3\)"):
        module.gravity_many([state.q, state.q], p, [state.g] * 3)
    bad = {name: (-1.0 if name.startswith("m_") else 1.0) for name in module.PARAMETERS}
    with pytest.raises(np.linalg.LinAlgError, match="forward_dynamics_many: the mass matrix is not positive definite"):
        module.forward_dynamics_many([state.q], [state.qd], [state.tau], bad, state.g)


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_the_coriolis_matrix_is_the_one_controllers_rely_on(modules, name: str) -> None:
    """coriolis_matrix, by the physics rather than by Pinocchio: C(q, qd) qd is the velocity terms, and
    dM/dt - 2 C(q, qd) is skew-symmetric (dM/dt from the generated mass_matrix along qd, central differences),
    which makes passivity-based control work."""
    item, module, _ = modules[name]
    for state in item.states[:2]:
        p = state.p(item.chain)
        cqd = module.coriolis_matrix(state.q, state.qd, p)
        assert_close(cqd @ state.qd, module.velocity_terms(state.q, state.qd, p), f"{name}: C(q, qd) qd = h")
        step = 1e-6
        m_dot = (
            module.mass_matrix(state.q + step * state.qd, p) - module.mass_matrix(state.q - step * state.qd, p)
        ) / (2 * step)
        skew = m_dot - 2 * cqd
        assert_close(skew + skew.T, np.zeros_like(skew), f"{name}: dM/dt - 2 C(q, qd) skew", rel=1e-6)
