"""Generated Python: every file imported (NumPy only) and every routine of every chain compared with Pinocchio;
p as a sequence or a mapping; clear errors for wrong input."""

from __future__ import annotations

import ast
from collections.abc import Callable, KeysView
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from export_cases import Prepared, cases, prepare
from export_harness import assert_base_torque, assert_close, import_module, references

from chaindyn_cli import ChainSpec, Derivation
from chaindyn_cli.engine.routines import Routine
from chaindyn_cli.export import render_code

CASES = cases()
#: The module's fixture: each case prepared, its generated module imported, and the module's text, by name.
Modules = dict[str, tuple[Prepared, ModuleType, str]]


@pytest.fixture(scope="module")
def modules(tmp_path_factory: pytest.TempPathFactory, derived: Callable[[ChainSpec], Derivation]) -> Modules:
    folder = tmp_path_factory.mktemp("py")
    out = {}
    for name, item in prepare(CASES, derived).items():
        ((file, text),) = render_code(item.chain, ("py",)).items()
        (folder / file).write_text(text, encoding="utf-8")
        out[name] = (item, import_module(folder / file), text)
    return out


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_every_routine_agrees_with_pinocchio(modules: Modules, name: str) -> None:
    item, module, _ = modules[name]
    chain = item.chain
    assert module.PARAMETERS == tuple(s.name for s in chain.parameters)
    for k, state in enumerate(item.states):
        expected = references(chain, state)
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


def test_only_numpy_and_the_standard_library_are_imported(modules: Modules) -> None:
    for _, _, text in modules.values():
        imported = set()
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                imported |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                imported.add((node.module or "").split(".")[0])
        assert imported <= {"numpy", "math", "collections"}, imported


def test_wrong_input_is_a_clear_error(modules: Modules) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = state.p(item.chain)
    with pytest.raises(ValueError, match="q: expected 3 values, got 2"):
        module.mass_matrix([0.1, 0.2], p)
    with pytest.raises(ValueError, match="p: expected 8 values, got 7"):
        module.mass_matrix(state.q, p[:-1])
    with pytest.raises(KeyError, match="p: no value for m_3"):
        module.mass_matrix(state.q, {name: 1.0 for name in module.PARAMETERS if name != "m_3"})


#: (q as given, the error, its message): what the one-state routines' quick check of a list or 1-D array let
#: through to a TypeError deep inside ('0.1', [0.2]), or to a wrong answer (None on one link was [nan]);
#: NaN and infinities, which sin(inf) ("math domain error") or a NaN pivot (not positive definite) met first
BAD_Q = {
    "strings": (["0.1", "0.2", "0.3"], TypeError, "q: entry 0 is not a real number: '0.1'"),
    "a string among numbers": ([0.1, "x", 0.3], TypeError, "q: entry 1 is not a real number: 'x'"),
    "a list among numbers": ([0.1, [0.2], 0.3], TypeError, "q: entry 1 is not a number: [0.2] (list)"),
    "a complex number": ([0.1, 0.2, 1j], TypeError, "q: entry 2 is not a real number: 1j"),
    "None": (None, TypeError, "q: expected 3 numbers, got None"),
    "a string": ("0.1 0.2 0.3", TypeError, "q: expected 3 numbers, got '0.1 0.2 0.3'"),
    "ragged": ([[0.1, 0.2], [0.3]], ValueError, "q: expected 3 values, got 2"),
    "states as rows": (np.zeros((2, 3)), ValueError, "q: expected 3 values, got 6 (shape (2, 3))"),
    "NaN": ([0.1, float("nan"), 0.3], ValueError, "q: entry 1 is nan, not a finite number"),
    "inf in an array": (np.array([0.1, np.inf, 0.3]), ValueError, "q: entry 1 is inf, not a finite number"),
    "-inf in a tuple": ((0.1, 0.2, -np.inf), ValueError, "q: entry 2 is -inf, not a finite number"),
    "too large": ([0.1, 0.2, 10**400], ValueError, "q: entry 2 is too large for a float"),
}


@pytest.mark.parametrize(("q", "error", "message"), BAD_Q.values(), ids=BAD_Q.keys())
def test_a_q_that_is_no_numbers_is_a_clear_error(modules: Modules, q: object, error: type, message: str) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    for routine, call in (
        ("forward_dynamics", lambda: module.forward_dynamics(q, state.qd, state.tau, state.p(item.chain), state.g)),
        ("mass_matrix", lambda: module.mass_matrix(q, state.p(item.chain))),
        ("regressor", lambda: module.regressor(q, state.qd, state.qdd, state.k(item.chain), state.g)),
    ):
        with pytest.raises(error) as raised:
            call()
        assert raised.value.args == (message,), routine
        assert type(raised.value) is error, routine


def test_p_k_and_the_other_vectors_are_checked_alike(modules: Modules) -> None:
    """Each argument is named, and an entry of p or k with its parameter's name, from a sequence or a mapping."""
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    q, p = state.q, dict(zip(module.PARAMETERS, state.p(item.chain).tolist()))
    cases = [
        (lambda: module.mass_matrix(q, {**p, "L_1": "0.3"}), TypeError, "p: L_1 (entry 0) is not a real number: '0.3'"),
        (
            lambda: module.mass_matrix(q, [*list(p.values())[:7], np.nan]),
            ValueError,
            "p: m_3 (entry 7) is nan, not a finite number",
        ),
        (lambda: module.mass_matrix(q, None), TypeError, "p: expected 8 numbers, got None"),
        (
            lambda: module.regressor(q, q, q, {"L_1": 0.3, "L_2": None}, [0, 0, 9.81]),
            TypeError,
            "k: L_2 (entry 1) is not a real number: None",
        ),
        (lambda: module.gravity(q, p, [0, 0, np.inf]), ValueError, "g: entry 2 is inf, not a finite number"),
        (lambda: module.velocity_terms(q, [0, "0", 0], p), TypeError, "qd: entry 1 is not a real number: '0'"),
        (lambda: module.gravity_many([q], p, [0, 0, np.nan]), ValueError, "g: entry 2 is nan, not a finite number"),
        (lambda: module.mass_matrix_many([[0.1, "x", 0.3]], p), TypeError, "q: entry (0, 1) is not a real number: 'x'"),
        (lambda: module.mass_matrix_many(None, p), TypeError, "q: expected an array of numbers, got None"),
    ]
    for call, error, message in cases:
        with pytest.raises(error) as raised:
            call()
        assert raised.value.args == (message,)


def test_numbers_of_any_kind_and_a_column_are_read_as_floats(modules: Modules) -> None:
    """What is a number is taken as one (Decimal, Fraction, ints, NumPy scalars), and a column (3, 1) as the
    array of that shape is; a state with NaN in a _many call is that state's NaN (as NumPy has it)."""
    from decimal import Decimal
    from fractions import Fraction

    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = state.p(item.chain)
    q = state.q.tolist()
    expected = module.mass_matrix(q, p)
    for same in ([[v] for v in q], np.array(q).reshape(3, 1), [Decimal(repr(v)) for v in q], tuple(map(np.float64, q))):
        assert np.array_equal(module.mass_matrix(same, p), expected)
    assert np.array_equal(module.mass_matrix([Fraction(1, 2), 0, 1], p), module.mass_matrix([0.5, 0.0, 1.0], p))
    assert np.array_equal(module.mass_matrix(q, [Decimal(repr(v)) for v in p.tolist()]), expected)
    states = np.array([q, [0.1, np.nan, 0.3]])
    taus = module.gravity_many(states, p, state.g)
    assert np.array_equal(taus[0], module.gravity(q, p, state.g)) and np.isnan(taus[1]).all()


def test_none_for_the_one_angle_of_one_link_is_an_error_not_nan(tmp_path: Path) -> None:
    """np.asarray(None, dtype=float) is nan, of one entry: a one-link chain's routines took q=None as [nan]."""
    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.model.spec import parse_spec

    ((file, code),) = render_code(build_routines(parse_spec("name: one1\nlinks: [{}]\n", "one1.yaml")), ("py",)).items()
    (tmp_path / file).write_text(code, encoding="utf-8")
    module = import_module(tmp_path / file)
    p = [1.0] * len(module.PARAMETERS)
    for call in (lambda: module.mass_matrix(None, p), lambda: module.gravity(None, p, [0, 9.81, 0])):
        with pytest.raises(TypeError) as raised:
            call()
        assert raised.value.args == ("q: expected 1 number, got None",)
    assert module.gravity([0.3], p, [0, 9.81, 0]).shape == (1,)


def test_forward_dynamics_raises_when_the_mass_matrix_is_not_positive_definite(modules: Modules) -> None:
    item, module, _ = modules["dneperppar3"]
    state = item.states[0]
    p = {name: (-1.0 if name.startswith("m_") else 1.0) for name in module.PARAMETERS}
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        module.forward_dynamics(state.q, state.qd, state.tau, p, state.g)


STATE_ARRAYS = ("q", "qd", "qdd", "tau")


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_many_states_at_once_equal_one_call_per_state(modules: Modules, name: str) -> None:
    """<routine>_many: the states as rows (p, k shared; g shared, or one per state) give the one-state
    routine's results, stacked; the first state's also equal Pinocchio's."""
    item, module, _ = modules[name]
    chain = item.chain
    shared = item.states[0].arguments(chain)
    rows = [state.arguments(chain) for state in item.states]
    expected = references(chain, item.states[0])

    def each_state_alone(routine: Routine, per_state: tuple[str, ...]) -> np.ndarray:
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


def test_many_states_with_mismatched_shapes_is_a_clear_error(modules: Modules) -> None:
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
def test_the_coriolis_matrix_is_the_one_controllers_rely_on(modules: Modules, name: str) -> None:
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


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_the_energies_are_those_of_the_equations_of_motion(modules: Modules, name: str) -> None:
    """By the physics rather than by Pinocchio: G = dV/dq (central differences of potential_energy), and along
    the motion forward_dynamics makes under tau the energy changes at the power put in,
    d(T + V)/dt = qd . tau (central differences along the trajectory through the state)."""
    item, module, _ = modules[name]
    for state in item.states[:2]:
        p = state.p(item.chain)
        q, qd, g = state.q, state.qd, state.g
        step = 1e-6
        unit = np.eye(len(q))
        dv = [
            (module.potential_energy(q + step * e, p, g) - module.potential_energy(q - step * e, p, g)) / (2 * step)
            for e in unit
        ]
        assert_close(np.array(dv), module.gravity(q, p, g), f"{name}: G = dV/dq", rel=1e-6)
        qdd = module.forward_dynamics(q, qd, state.tau, p, g)
        ahead, behind = (
            module.kinetic_energy(q + t * qd + t * t / 2 * qdd, qd + t * qdd, p)
            + module.potential_energy(q + t * qd + t * t / 2 * qdd, p, g)
            for t in (step, -step)
        )
        rate, power = (ahead - behind) / (2 * step), float(qd @ state.tau)
        assert abs(rate - power) <= 1e-5 * max(1.0, abs(power), abs(ahead)), f"{name}: dE/dt {rate} vs {power}"
        assert module.kinetic_energy(q, qd, p) == pytest.approx(qd @ module.mass_matrix(q, p) @ qd / 2, rel=1e-12)


@pytest.fixture(scope="module")
def fixed_module(tmp_path_factory: pytest.TempPathFactory) -> ModuleType:
    """A two-link chain whose spec fixes L_1 and m_1 by values: (so they are not in p) with d_2 in k."""
    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.model.spec import parse_spec

    text = "name: fixed2\nlinks: [{}, {relation: perp, offset: d}]\nvalues: {L_1: 0.5, m_1: 2}\n"
    ((file, code),) = render_code(build_routines(parse_spec(text, "fixed2.yaml")), ("py",)).items()
    path = tmp_path_factory.mktemp("fixed") / file
    path.write_text(code, encoding="utf-8")
    return import_module(path)


def test_the_fixed_values_and_the_parameters_are_named(fixed_module: ModuleType) -> None:
    assert fixed_module.VALUES == {"L_1": 0.5, "m_1": 2.0} and fixed_module.ZEROED == ()
    assert "L_1" not in fixed_module.PARAMETERS and "m_1" not in fixed_module.PARAMETERS
    assert fixed_module.KINEMATIC == ("d_2",)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"m_1": 9.0}, "p: fixed by the spec's values (VALUES; change them there, derive again): m_1"),
        ({"m_1": 9.0, "L_1": 1.0}, "p: fixed by the spec's values (VALUES; change them there, derive again): m_1, L_1"),
        ({"mass2": 1.0}, "p: not a parameter of this chain: 'mass2'"),
        ({"m_2": None, "m2": 1.0}, "p: no value for m_2; not a parameter of this chain: 'm2'"),
        ({"m_2": None}, "p: no value for m_2"),
        ({"m_2": None, "m_2 ": 1.0}, "p: no value for m_2; not a parameter of this chain: 'm_2 '"),  # shown as given
        (
            {"m_2": None, 2: 1.0},
            "p: no value for m_2; the keys must be the parameter names as strings (PARAMETERS), got 2 (int)",
        ),
    ],
)
def test_a_mapping_with_a_name_it_cannot_use_is_an_error(fixed_module: ModuleType, change: dict, message: str) -> None:
    """A value silently unused is a wrong answer the user does not see: a name fixed by values:, a misspelt
    or unknown one, each named (with any missing one) in one message; an unknown key as repr shows it (a
    trailing space was invisible), a key that is no string as such."""
    p = {name: 1.0 for name in fixed_module.PARAMETERS}
    p.update({k: v for k, v in change.items() if v is not None})
    for k in [k for k, v in change.items() if v is None]:
        del p[k]
    with pytest.raises(KeyError) as raised:
        fixed_module.mass_matrix([0.1, 0.2], p)
    assert raised.value.args == (message,)


def test_a_mapping_keyed_by_symbols_is_told_its_keys_must_be_the_names(fixed_module: ModuleType) -> None:
    """Keyed by sympy Symbols (what a sympy user holds), p got "no value for m_2, ...; not a parameter of this
    chain: m_2, ...", naming each parameter as both missing and unknown; the message says what keys it takes."""
    import sympy as sp

    names = fixed_module.PARAMETERS
    with pytest.raises(KeyError) as raised:
        fixed_module.mass_matrix([0.1, 0.2], {sp.Symbol(name): 1.0 for name in names})
    shown = ", ".join(f"{name} (Symbol)" for name in names)
    expected = f"p: no value for {', '.join(names)}; the keys must be the parameter names as strings (PARAMETERS), got"
    assert raised.value.args == (f"{expected} {shown}",)
    assert "not a parameter" not in raised.value.args[0]
    p = {**{name: 1.0 for name in names}, sp.Symbol(names[0]): 2.0}  # all there by name, and one more
    with pytest.raises(
        KeyError, match=rf"^'p: the keys must be the parameter names as strings .*{names[0]} \(Symbol\)'$"
    ):
        fixed_module.mass_matrix([0.1, 0.2], p)


def test_p_may_be_a_record_or_anything_with_keys(fixed_module: ModuleType) -> None:
    """A NumPy record and a keyed object (a pandas Series has keys()) are read by name, not by position."""

    class Keyed:  # what pandas.Series offers a reader: keys(), len, in, [name]
        def __init__(self, data: dict[str, float]) -> None:
            self.data = data

        def keys(self) -> KeysView[str]:
            return self.data.keys()

        def __len__(self) -> int:
            return len(self.data)

        def __contains__(self, name: object) -> bool:
            return name in self.data

        def __getitem__(self, name: str) -> float:
            return self.data[name]

    names = fixed_module.PARAMETERS
    p = {name: 1.0 + i for i, name in enumerate(names)}
    backwards = dict(reversed(list(p.items())))  # another order: read by position it would be wrong
    record = np.array(tuple(backwards.values()), dtype=[(name, float) for name in backwards])[()]
    q = [0.1, 0.2]
    expected = fixed_module.mass_matrix(q, p)
    assert np.array_equal(fixed_module.mass_matrix(q, Keyed(backwards)), expected)
    assert np.array_equal(fixed_module.mass_matrix(q, record), expected)
    with pytest.raises(KeyError) as raised:
        fixed_module.mass_matrix(q, Keyed({**backwards, "mass2": 1.0}))
    assert raised.value.args == ("p: not a parameter of this chain: 'mass2'",)


def test_k_may_be_given_all_of_p(fixed_module: ModuleType) -> None:
    """The regressors take k; all of p as a mapping holds k and is taken (the rest is not k's to use)."""
    p = {name: 1.0 + i for i, name in enumerate(fixed_module.PARAMETERS)}
    q = [0.1, 0.2]
    whole = fixed_module.regressor(q, q, q, p, [0, 0, 9.81])
    assert np.array_equal(whole, fixed_module.regressor(q, q, q, {"d_2": p["d_2"]}, [0, 0, 9.81]))
    with pytest.raises(KeyError) as raised:
        fixed_module.regressor(q, q, q, {**p, "d2": 1.0}, [0, 0, 9.81])
    assert raised.value.args == ("k: not a parameter of this chain: 'd2'",)
    with pytest.raises(ValueError, match=r"^k: expected 1 value, got 2$"):
        fixed_module.regressor(q, q, q, [1.0, 2.0], [0, 0, 9.81])


def test_what_a_massless_link_leaves_without_effect_is_named_and_may_be_given(tmp_path: Path) -> None:
    """m_2 = 0 by values: leaves L_1 (the length to the massless tip) and Lcog2 read by nothing: they are
    ZEROED (named, and a full mapping with them is taken everywhere, pi and V included: neither reads
    them), and k does not ask for L_1, which no regressor column reads."""
    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.model.spec import parse_spec

    text = "name: tip0\nlinks: [{}, {relation: par}]\nvalues: {m_2: 0}\n"
    ((file, code),) = render_code(build_routines(parse_spec(text, "tip0.yaml")), ("py",)).items()
    assert "Not in p (no effect on the equations of motion; pi and V read them as 0): L_1, Lcog2" in code
    (tmp_path / file).write_text(code, encoding="utf-8")
    module = import_module(tmp_path / file)
    assert (module.PARAMETERS, module.ZEROED, module.KINEMATIC) == (("Lcog1", "m_1"), ("L_1", "Lcog2"), ())
    p = {"Lcog1": 0.5, "m_1": 2.0}
    full = {**p, "L_1": 0.3, "Lcog2": 0.2}
    q, qd, qdd, g = [0.1, 0.2], [0.3, -0.4], [0.5, 0.6], [0.0, 9.81, 0.0]
    for call in (
        lambda p: module.mass_matrix(q, p),
        lambda p: module.inverse_dynamics(q, qd, qdd, p, g),
        lambda p: module.standard_parameters(p),
        lambda p: module.potential_energy(q, p, g),
        lambda p: module.regressor(q, qd, qdd, p, g),  # k given all of p
    ):
        assert np.array_equal(call(full), call(p))
    # one point mass m_1 at Lcog1 from joint 1, nothing on joint 2: M = [[m_1 Lcog1^2, 0], [0, 0]]
    assert np.array_equal(module.mass_matrix(q, p), [[2.0 * 0.25, 0.0], [0.0, 0.0]])
