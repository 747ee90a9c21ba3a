"""Generated C: compiled with cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic, called through ctypes, and every
routine of every chain compared with Pinocchio (crba, computeGeneralizedGravity, nonLinearEffects, rnea, aba)."""

from __future__ import annotations

import ctypes
import re
from collections.abc import Callable

import numpy as np
import pytest
from export_cases import Prepared, cases, prepare
from export_harness import assert_base_torque, assert_close, call_c, compile_library, references

from chaindyn_cli import ChainSpec, Derivation
from chaindyn_cli.export import render_code

CASES = cases()
#: The module's fixture: the one library of every case's C, the cases prepared, the generated files by name.
Built = tuple[ctypes.CDLL, dict[str, Prepared], dict[str, str]]


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory, derived: Callable[[ChainSpec], Derivation]) -> Built:
    prepared = prepare(CASES, derived)
    files: dict[str, str] = {}
    for item in prepared.values():
        files.update(render_code(item.chain, ("c",)))
    library = compile_library(files, tmp_path_factory.mktemp("c"))
    return library, prepared, files


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_every_routine_agrees_with_pinocchio(built: Built, name: str) -> None:
    library, prepared, _ = built
    item = prepared[name]
    chain = item.chain
    for k, state in enumerate(item.states):
        expected = references(chain, state)
        arguments = state.arguments(chain)
        results = {}
        for routine in chain.routines:
            result = call_c(library, chain, routine.name, arguments)
            if routine.name == "forward_dynamics":
                status, result = result
                assert status == 0, f"{name}: forward_dynamics returned {status} at state {k}"
            assert_close(result, expected[routine.name], f"{name}.{routine.name} (C) at state {k}")
            results[routine.name] = result
        assert_base_torque(results, expected, f"{name} (C) at state {k}", state)
    assert {r.name for r in chain.routines} >= {
        "mass_matrix",
        "gravity",
        "velocity_terms",
        "inverse_dynamics",
        "forward_dynamics",
        "C",
        "regressor",
    }
    if chain.closed_form:
        assert {"base_regressor", "base_parameters", "floor_base_regressor", "floor_base_parameters"} <= {
            r.name for r in chain.routines
        }


def test_forward_dynamics_reports_a_mass_matrix_that_is_not_positive_definite(built: Built) -> None:
    """Negative masses and inertias make M negative definite: a non-zero status, qdd left untouched."""
    library, prepared, _ = built
    item = prepared["dneperppar3"]
    state = item.states[0]
    arguments = state.arguments(item.chain)
    arguments["p"] = np.array(
        [-abs(v) if s.name.startswith(("m_", "I")) else v for s, v in zip(item.chain.parameters, arguments["p"])]
    )
    status, qdd = call_c(library, item.chain, "forward_dynamics", arguments)
    assert status >= 1
    assert np.isnan(qdd).all()


SIGNATURES = {
    "mass_matrix": r"void {n}_mass_matrix\(const double q\[{N}\], const double p\[{P}\], double M\[{NN}\]\);",
    "gravity": r"void {n}_gravity\(const double q\[{N}\], const double p\[{P}\], const double g\[3\], "
    r"double G\[{N}\]\);",
    "velocity_terms": r"void {n}_velocity_terms\(const double q\[{N}\], const double qd\[{N}\], const double p\[{P}\], "
    r"double h\[{N}\]\);",
    "inverse_dynamics": r"void {n}_inverse_dynamics\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double qdd\[{N}\], const double p\[{P}\], const double g\[3\], double tau\[{N}\]\);",
    "forward_dynamics": r"int {n}_forward_dynamics\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double tau\[{N}\], const double p\[{P}\], const double g\[3\], double qdd\[{N}\]\);",
    "B": r"void {n}_B\(const double q\[{N}\], const double p\[{P}\], double B\[{NB}\]\);",
    "C": r"void {n}_C\(const double q\[{N}\], const double p\[{P}\], double C\[{NN}\]\);",
    "coriolis_matrix": r"void {n}_coriolis_matrix\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double p\[{P}\], double Cqd\[{NN}\]\);",
    "kinetic_energy": r"double {n}_kinetic_energy\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double p\[{P}\]\);",
    "potential_energy": r"double {n}_potential_energy\(const double q\[{N}\], const double p\[{P}\], "
    r"const double g\[3\]\);",
    "standard_parameters": r"void {n}_standard_parameters\(const double p\[{P}\], double pi\[{NPI}\]\);",
    "regressor": r"void {n}_regressor\(const double q\[{N}\], const double qd\[{N}\], const double qdd\[{N}\], "
    r"const double k\[{K}\], const double g\[3\], double Y\[{NY}\]\);",
    "base_regressor": r"void {n}_base_regressor\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double qdd\[{N}\], const double k\[{K}\], const double g\[3\], double Yb\[{NYB}\]\);",
    "base_parameters": r"void {n}_base_parameters\(const double p\[{P}\], double beta\[{NBETA}\]\);",
    "floor_base_regressor": r"void {n}_floor_base_regressor\(const double q\[{N}\], const double qd\[{N}\], "
    r"const double qdd\[{N}\], const double k\[{K}\], const double g\[3\], double Yb_floor\[{NYF}\]\);",
    "floor_base_parameters": r"void {n}_floor_base_parameters\(const double p\[{P}\], double beta_floor\[{NFLOOR}\]\);",
}


def test_header_declares_the_documented_signatures(built: Built) -> None:
    _, prepared, files = built
    for item in prepared.values():
        chain = item.chain
        n = chain.numlinks
        header = files[f"{chain.identifier}.h"]
        sizes = {"n": chain.identifier, "N": n, "P": max(len(chain.parameters), 1), "NN": n * n}
        sizes |= {"NB": n * n * (n - 1) // 2, "K": max(len(chain.kinematic), 1), "NY": n * len(chain.standard)}
        sizes |= {"NYB": n * len(chain.base), "NBETA": len(chain.base), "NPI": len(chain.standard)}
        sizes |= {"NYF": n * len(chain.floor), "NFLOOR": len(chain.floor)}
        for routine in chain.routines:
            pattern = SIGNATURES[routine.name].format(**sizes)
            assert re.search(pattern, header), f"{chain.identifier}.h: no declaration matching {pattern}"
        source = files[f"{chain.identifier}.c"]
        assert "malloc" not in source and "static" not in source, "no allocation, no globals"


def test_a_chain_without_free_parameters_takes_p_and_k_of_one_entry(built: Built) -> None:
    """Every parameter fixed by the spec's values: P = K = 0, and ISO C has no arrays of size 0, so the
    routines take p[1] and k[1] (they compile under -pedantic -Werror and agree with Pinocchio above) and the
    header says so, where a caller would write double p[FIXED3_P]."""
    _, prepared, files = built
    chain = prepared["fixed3"].chain
    assert not chain.parameters and not chain.kinematic
    header = files["fixed3.h"]
    assert "#define FIXED3_P 0\n#define FIXED3_K 0\n" in header
    assert "void fixed3_mass_matrix(const double q[3], const double p[1], double M[9]);" in header
    assert "const double k[1], const double g[3], double Y[" in header
    comment = " ".join(line.removeprefix(" *").strip() for line in header.splitlines())  # as a reader reads it
    assert (
        "FIXED3_P and FIXED3_K are 0 (every parameter fixed by the spec's values): the routines take p[1] and k[1],"
        " unused, as C has no arrays of size 0"
    ) in comment
