"""Running generated code for the tests: C compiled with strict flags and called through ctypes, Python
imported, Octave run in one octave-cli process; reference values from Pinocchio on the same chain.

Tools that are absent make a test skip with the reason, and fail under CI=true (CI installs them).
"""

from __future__ import annotations

import ctypes
import dataclasses
import importlib.util
import shutil
import subprocess
import sys
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from types import ModuleType

import numpy as np
import sympy as sp
from ci import missing
from pin_engine import build_model, pin_matrices, random_configuration, random_parameters

from chaindyn_cli import ChainSpec, LinkSpec
from chaindyn_cli.engine.regressor import regressor, standard_parameters
from chaindyn_cli.engine.routines import ChainRoutines
from chaindyn_cli.model.linkage import linkage_from_spec

STRICT_C_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic")
REL = 1e-10


def require_tool(name: str) -> str:
    """The tool's path; skip (or fail under CI=true) when it is not installed."""
    path = shutil.which(name)
    if path is None:
        missing(f"{name} is not installed (CI installs it: .ci/run)")
    return path


def unique(specs: list[ChainSpec]) -> list[ChainSpec]:
    """Random trees may share a name; give each its own so that generated files do not collide."""
    seen: dict[str, int] = {}
    out = []
    for spec in specs:
        count = seen.get(spec.name, 0)
        seen[spec.name] = count + 1
        out.append(spec if count == 0 else dataclasses.replace(spec, name=f"{spec.name}_{count}"))
    return out


# -- states and references -------------------------------------------------------------------------------
@dataclass(frozen=True)
class State:
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    g: np.ndarray
    values: dict[sp.Symbol, float]
    on_floor: bool = False  # g along the spec's floor axis: the floor base parameters hold too

    def p(self, chain: ChainRoutines) -> np.ndarray:
        return np.array([self.values[s] for s in chain.parameters], dtype=float)

    def k(self, chain: ChainRoutines) -> np.ndarray:
        """The kinematic parameters the regressors take."""
        return np.array([self.values[s] for s in chain.kinematic], dtype=float)

    def arguments(self, chain: ChainRoutines) -> dict[str, np.ndarray]:
        return {
            "q": self.q,
            "qd": self.qd,
            "qdd": self.qdd,
            "tau": self.tau,
            "g": self.g,
            "p": self.p(chain),
            "k": self.k(chain),
        }


def random_states(spec: ChainSpec, rng: np.random.Generator, parameter_sets: int = 2, points: int = 2) -> list[State]:
    """Random states; the last of each parameter set has gravity along the spec's floor axis only (a robot on
    the floor: what the floor base parameters are for), the others gravity in any direction."""
    n = spec.numlinks
    states = []
    floor = "xyz".index(spec.floor_axis)
    for _ in range(parameter_sets):
        values = random_parameters(spec, rng)
        for point in range(points):
            q, qd = random_configuration(spec, rng)
            qdd, tau = rng.uniform(-2.0, 2.0, n), rng.uniform(-5.0, 5.0, n)
            g = rng.normal(0.0, 6.0, 3)
            on_floor = point == points - 1
            if on_floor:
                g = np.where(np.arange(3) == floor, g, 0.0)
            states.append(State(q, qd, qdd, tau, g, values, on_floor))
    return states


#: Pinocchio's dynamic parameters per body: [m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz].
PINOCCHIO_OFFSET = {"m": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8, "ZZ": 9}


def references(routines: ChainRoutines, state: State) -> dict[str, np.ndarray]:
    """What every routine should return at the state, from Pinocchio (crba, computeGeneralizedGravity,
    nonLinearEffects, rnea, aba, computeCoriolisMatrix, computeKineticEnergy, computePotentialEnergy; B and C
    from rnea with unit rates, for every chain; the regressors are the columns of computeJointTorqueRegressor
    that hold our standard parameters, and of those the base parameters keep; standard_parameters the same
    entries of the bodies' toDynamicParameters, and the rotors' inertias).
    base_parameters: beta from its definitions (engine/regressor.py); the tests check base_regressor times
    it against rnea. A parameter the code leaves out (ChainRoutines.zeroed: no effect on the equations) is 0
    in standard_parameters' pi and in V (where it can only add a constant), as the header says: their
    references are taken from the model with those at 0."""
    import pinocchio as pin

    spec, with_closed_form = routines.spec, routines.closed_form
    chain = build_model(spec, state.values)
    model, data = chain.model, chain.data
    q, qd, qdd, tau = (chain._q(x) for x in (state.q, state.qd, state.qdd, state.tau))
    back = lambda x: np.array(x)[chain.order]
    model.gravity.linear = -state.g
    out = {
        "mass_matrix": chain.mass_matrix(state.q),
        "gravity": back(pin.computeGeneralizedGravity(model, data, q)),
        "inverse_dynamics": back(pin.rnea(model, data, q, qd, qdd)),
        "forward_dynamics": back(pin.aba(model, data, q, qd, tau)),
        "kinetic_energy": np.float64(pin.computeKineticEnergy(model, data, q, qd)),
    }
    rows = np.array(pin.computeJointTorqueRegressor(model, data, q, qd, qdd)).reshape(chain.nq, -1)[chain.order]
    standard, definitions = standard_parameters(linkage_from_spec(spec))
    n = spec.numlinks
    rotors = np.diag(state.qdd)  # a rotor inertia's column (Pinocchio's regressor has none): e_i qdd_i
    rows = np.hstack([rows, rotors])
    columns = [
        10 * int(chain.order[int(i) - 1]) + PINOCCHIO_OFFSET[name] if name != "Ia" else 10 * n + int(i) - 1
        for name, _, i in (s.name.partition("_") for s in standard)
    ]
    out["regressor"] = rows[:, columns]
    zeroed = {**state.values, **dict.fromkeys(routines.zeroed, 0)}
    without = build_model(spec, zeroed) if routines.zeroed else chain
    without.model.gravity.linear = -state.g
    out["potential_energy"] = np.float64(pin.computePotentialEnergy(without.model, without.data, q))
    dynamic = np.concatenate([inertia.toDynamicParameters() for inertia in without.model.inertias[1:]])
    rotor = lambda sym: float(definitions[sym].xreplace(zeroed))  # Pinocchio's armature is no parameter
    out["standard_parameters"] = np.array([dynamic[c] if c < 10 * n else rotor(s) for s, c in zip(standard, columns)])
    if with_closed_form:
        reg = regressor(spec)
        for prefix, base in (("", reg.base), ("floor_", reg.floor(spec.floor_axis))):
            out[f"{prefix}base_regressor"] = rows[:, [columns[k] for k in base.columns]]
            beta = [float(base.definitions[b].xreplace(state.values)) for b in base.parameters]
            out[f"{prefix}base_parameters"] = np.array(beta)
    model.gravity.linear = np.zeros(3)
    out["velocity_terms"] = back(pin.nonLinearEffects(model, data, q, qd))
    out["coriolis_matrix"] = np.array(pin.computeCoriolisMatrix(model, data, q, qd))[np.ix_(chain.order, chain.order)]
    matrices = pin_matrices(chain, state.q)
    out["B"], out["C"] = matrices["B"], matrices["C"]
    return out


def assert_base_torque(
    results: dict[str, np.ndarray], expected: dict[str, np.ndarray], what: str, state: State
) -> None:
    """Y pi and Y_b beta, each from the generated code, are RNEA's tau (Y_b where the chain has the base
    routines); and with gravity along the floor axis, so is Y_b,floor beta_floor."""
    torque = results["regressor"] @ results["standard_parameters"]
    assert_close(torque, expected["inverse_dynamics"], f"{what}: regressor times standard_parameters")
    if "base_regressor" in results:
        torque = results["base_regressor"] @ results["base_parameters"]
        assert_close(torque, expected["inverse_dynamics"], f"{what}: base_regressor times base_parameters")
    if "floor_base_regressor" in results and state.on_floor:
        torque = results["floor_base_regressor"] @ results["floor_base_parameters"]
        assert_close(torque, expected["inverse_dynamics"], f"{what}: floor_base_regressor times its parameters")


def assert_close(ours: np.ndarray, ref: np.ndarray, what: str, rel: float = REL) -> None:
    """|ours - ref| <= rel * max(1, max |ref|) entry by entry, naming the worst entry."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape, f"{what}: shape {ours.shape}, Pinocchio's {ref.shape}"
    if ref.size == 0:
        return
    err = np.abs(ours - ref)
    tol = rel * max(1.0, float(np.max(np.abs(ref))))
    worst = np.unravel_index(int(np.argmax(err)), err.shape)
    assert err[worst] <= tol, (
        f"{what}: entry {tuple(int(i) + 1 for i in worst)}: {ours[worst]!r} vs Pinocchio {ref[worst]!r}"
    )


# -- C -----------------------------------------------------------------------------------------------------
def compile_library(files: dict[str, str], folder: Path, name: str = "chains") -> ctypes.CDLL:
    """Compile every .c with the strict flags (warnings are errors) and link them into one shared library."""
    cc = require_tool("cc")
    folder.mkdir(parents=True, exist_ok=True)
    for file, text in files.items():
        (folder / file).write_text(text, encoding="utf-8")
    objects = []
    for file in sorted(f for f in files if f.endswith(".c")):
        obj = folder / (file[:-2] + ".o")
        run = subprocess.run(
            [cc, *STRICT_C_FLAGS, "-fPIC", "-c", str(folder / file), "-o", str(obj)], capture_output=True, text=True
        )
        assert run.returncode == 0 and not run.stderr, f"{file} does not compile cleanly:\n{run.stderr}"
        objects.append(str(obj))
    library = folder / f"lib{name}.so"
    run = subprocess.run([cc, "-shared", "-o", str(library), *objects, "-lm"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return ctypes.CDLL(str(library))


def call_c(
    library: ctypes.CDLL, chain: ChainRoutines, routine_name: str, arguments: dict[str, np.ndarray]
) -> np.float64 | np.ndarray | tuple[int, np.ndarray]:
    """One routine through ctypes: the result (shape of the routine), and forward_dynamics' status."""
    routine = chain.routine(routine_name)
    function = getattr(library, f"{chain.identifier}_{routine.name}")
    function.restype = ctypes.c_int if routine.name == "forward_dynamics" else None
    inputs = [np.ascontiguousarray(arguments[a], dtype=float) for a in routine.arguments]
    inputs = [x if x.size else np.zeros(1) for x in inputs]
    pointer = lambda x: x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    if routine.is_scalar:  # the energies: a return value
        function.restype = ctypes.c_double
        return np.float64(function(*(pointer(x) for x in inputs)))
    output = np.full(max(routine.size, 1), np.nan)
    status = function(*(pointer(x) for x in inputs), pointer(output))
    result = output[: routine.size].reshape(routine.shape, order="F")
    if routine.is_vector:
        result = result.reshape(-1)
    return (status, result) if routine.name == "forward_dynamics" else result


# -- Python ------------------------------------------------------------------------------------------------
def import_module(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"generated_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


# -- Octave ------------------------------------------------------------------------------------------------
def _octave_vector(x: np.ndarray) -> str:
    """A row of numbers; a 2-D array (one column per state) keeps its shape."""
    x = np.asarray(x)
    row = "[" + " ".join(repr(float(v)) for v in x.reshape(-1, order="F")) + "]"
    return f"reshape({row}, {x.shape[0]}, {x.shape[1]})" if x.ndim == 2 else row


def run_octave(
    folder: Path,
    calls: list[tuple[str, str, list[np.ndarray], int]],
    expect_error: tuple[str, str, list[np.ndarray]] | None = None,
    errors: dict[str, str] | None = None,
) -> dict[str, list[np.ndarray]]:
    """Run calls (key, function, arguments, number of outputs) in one octave-cli process; every output
    comes back flattened column-major. expect_error: (key, function, arguments) called with one output
    inside try/catch; its error identifier comes back as the key "<key>:<identifier>". errors: a dict to
    get the message of each call that fails (its key then has no result), instead of one failing call
    stopping them all."""
    octave = require_tool("octave-cli")
    out, failed = folder / "results.txt", folder / "errors.txt"
    lines = [f"addpath('{folder}');", f"fid = fopen('{out}', 'w');", f"fail = fopen('{failed}', 'w');"]
    for key, function, arguments, nout in calls:
        names = [f"r{k}" for k in range(nout)]
        args = ", ".join(_octave_vector(a) for a in arguments)
        call = [f"[{', '.join(names)}] = {function}({args});"]
        for k, name in enumerate(names):
            call.append(f"fprintf(fid, '{key}#{k}'); fprintf(fid, ' %.17g', {name}(:)); fprintf(fid, '\\n');")
        if errors is not None:
            message = "fprintf(fail, '%s\\t%s\\n', '" + key + "', strrep(err.message, sprintf('\\n'), ' '));"
            call = ["try", *call, "catch err", message, "end"]
        lines.extend(call)
    if expect_error is not None:
        key, function, arguments = expect_error
        args = ", ".join(_octave_vector(a) for a in arguments)
        lines += [
            f"try\n  r0 = {function}({args});\n  fprintf(fid, '{key}:none#0\\n');",
            f"catch err\n  fprintf(fid, '{key}:%s#0\\n', err.identifier);\nend",
        ]
    lines.append("fclose(fid); fclose(fail);")
    driver = folder / "driver.m"
    driver.write_text("\n".join(lines) + "\n", encoding="utf-8")
    run = subprocess.run(
        [octave, "--no-gui", "--norc", "--quiet", "--no-history", str(driver)],
        capture_output=True,
        text=True,
        cwd=folder,
        timeout=600,
    )
    assert run.returncode == 0, f"octave-cli failed:\n{run.stdout[-2000:]}\n{run.stderr[-4000:]}"
    results: dict[str, list[np.ndarray]] = {}
    for line in out.read_text().splitlines():
        head, *numbers = line.split(" ")
        key, _, index = head.rpartition("#")
        results.setdefault(key, []).append(np.array([float(x) for x in numbers if x]))
        assert len(results[key]) == int(index) + 1
    if errors is not None:
        for line in failed.read_text().splitlines():
            key, _, message = line.partition("\t")
            errors[key] = message
    return results


# -- the chains the export tests run ---------------------------------------------------------------------
MIXED = ("perp", "par", "perpz", "perp", "par")


def mixed_chain(n: int, inertia: int = 1) -> ChainSpec:
    """bench/'s mixed chain (perp par perpz perp par, repeated) with n links and diagonal inertia."""
    relations = (MIXED * (n // len(MIXED) + 1))[: n - 1]
    links = tuple(
        LinkSpec(index=i, parent=i - 1, relation=None if i == 1 else relations[i - 2], cog=Fraction(0))
        for i in range(1, n + 1)
    )
    return ChainSpec(name=f"mixed{n}i", title=f"mixed {n} links + inertia", links=links, inertia=inertia)
