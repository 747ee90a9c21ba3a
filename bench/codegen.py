"""Benchmark chaindyn's generated code against Pinocchio, and report its operation counts and generation times.

Run from the repository root (the script puts the root on sys.path itself):

    python bench/codegen.py                 # full run (a few minutes); writes its section of bench/RESULTS.md
    python bench/codegen.py --quick --out /tmp/codegen.md     # smoke run, results to another file
    python bench/codegen.py --skip-cpp      # op counts, generation times and Python only

What it measures:

- Operation counts per routine (from the DAG; the header comments print the same) of every family chain and
  of the mixed chains with 4, 5 and 6 links (inertia on), next to the general recursive Newton-Euler cost
  150n-48 multiplications, 131n-48 additions; the time to generate the code (C, Python, Octave).
- Long chains without the closed form: n = 3 .. 12, generation time and op counts.
- C against Pinocchio's C++ in ONE compiled harness (same run, same random states and parameters, the calls
  interleaved): every pair of PAIRS (mass_matrix vs crba, inverse_dynamics vs rnea, forward_dynamics vs aba,
  gravity vs computeGeneralizedGravity, velocity_terms vs nonLinearEffects at zero gravity, coriolis_matrix
  vs computeCoriolisMatrix, the energies vs computeKineticEnergy and computePotentialEnergy, regressor vs
  computeJointTorqueRegressor), ns per call (median of the repeats), for each three-link chain and the
  6-link mixed chain with inertia. The harness first checks that both give the same numbers. Pinocchio is
  compiled from the `pin` wheel's headers (cmeel.prefix, with the compile definitions of its CMake config)
  with the same -O3 as the generated C, so that its templates are inlined for the harness (faster than
  calling the wheel's instantiated library, measured here).
- The generated Python routine per call against Pinocchio's Python bindings, same states.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import random
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from types import ModuleType
from typing import Any

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402
import sympy as sp  # noqa: E402
from cpu import cpu_model  # noqa: E402

import chaindyn_cli  # noqa: E402
from chaindyn_cli import ChainSpec, LinkSpec, derive, load_spec  # noqa: E402
from chaindyn_cli.engine.newton_euler import centroidal_inertia  # noqa: E402
from chaindyn_cli.engine.routines import ChainRoutines, build_routines  # noqa: E402
from chaindyn_cli.export import render_code  # noqa: E402
from chaindyn_cli.model.linkage import linkage_from_spec  # noqa: E402

RESULTS = BENCH / "RESULTS.md"
BEGIN, END = "<!-- codegen: begin (bench/codegen.py writes this section) -->", "<!-- codegen: end -->"
MIXED: tuple[str, ...] = ("perp", "par", "perpz", "perp", "par")
SEED = 20251214
STATES = 64
MANY_STATES = 1024  # rows of one <routine>_many call
PAIRS = (  # (our routine, Pinocchio's algorithm)
    ("mass_matrix", "crba"),
    ("inverse_dynamics", "rnea"),
    ("forward_dynamics", "aba"),
    ("gravity", "computeGeneralizedGravity"),
    ("velocity_terms", "nonLinearEffects"),
    ("coriolis_matrix", "computeCoriolisMatrix"),
    ("kinetic_energy", "computeKineticEnergy"),
    ("potential_energy", "computePotentialEnergy"),
    ("regressor", "computeJointTorqueRegressor"),
)
ROUTINE_COLUMNS = (
    "mass_matrix",
    "gravity",
    "velocity_terms",
    "inverse_dynamics",
    "forward_dynamics",
    "B",
    "C",
    "coriolis_matrix",
    "kinetic_energy",
    "potential_energy",
    "regressor",
    "base_regressor",
)
SHORT = {
    "mass_matrix": "M",
    "gravity": "G g",
    "velocity_terms": "h",
    "inverse_dynamics": "tau",
    "forward_dynamics": "qdd",
    "B": "B",
    "C": "C",
    "coriolis_matrix": "C(q,qd)",
    "kinetic_energy": "T",
    "potential_energy": "V",
    "regressor": "Y",
    "base_regressor": "Y_b",
}
#: Pinocchio's dynamic parameters per body: [m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz].
PINOCCHIO_OFFSET = {"m": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8, "ZZ": 9}
CXX_DEFINES = (  # from cmeel.prefix/lib/cmake/pinocchio/pinocchioTargets.cmake (pinocchio_headers)
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
)
OPT = ("-O3", "-DNDEBUG")


def mixed_chain(n: int) -> ChainSpec:
    """bench/run.py's mixed chain (perp par perpz perp par, repeated) with n links, diagonal inertia."""
    relations = (MIXED * (n // len(MIXED) + 1))[: n - 1]
    links = tuple(
        LinkSpec(index=i, parent=i - 1, relation=None if i == 1 else relations[i - 2], cog=Fraction(0))
        for i in range(1, n + 1)
    )
    return ChainSpec(name=f"mixed{n}i", title=f"mixed {n} links + inertia", links=links, inertia=1)


def family() -> list[ChainSpec]:
    return [load_spec(p) for p in sorted((ROOT / "specs").glob("**/*.yaml"))]


# -- operation counts and generation -------------------------------------------------------------------------
@dataclass
class Generated:
    spec: ChainSpec
    chain: ChainRoutines
    derive_seconds: float | None
    generate_seconds: float  # build_routines + C, Python and Octave text, median
    files: dict[str, str]


def generate(spec: ChainSpec, closed_form: bool, repeats: int) -> Generated:
    derivation = None
    derive_seconds = None
    if closed_form:
        start = time.perf_counter()
        derivation = derive(spec)
        derive_seconds = time.perf_counter() - start
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        chain = build_routines(spec, derivation)
        files = render_code(chain)
        times.append(time.perf_counter() - start)
    return Generated(spec, chain, derive_seconds, statistics.median(times), files)


def general_rnea(n: int) -> str:
    return f"{150 * n - 48}/{131 * n - 48}"


def count_cell(chain: ChainRoutines, name: str) -> str:
    names = {r.name for r in chain.routines}
    if name not in names:
        return "—"
    c = chain.routine(name).counts
    extra = f", {c.div} div, {c.sqrt} sqrt" if c.div or c.sqrt else ""
    return f"{c.mul}/{c.add}/{c.trig}{extra}"


def method_letter(chain: ChainRoutines, name: str) -> str:
    method = chain.routine(name).method
    return "closed" if method.startswith("closed") else "CRBA" if "CRBA" in method else "RNEA"


def opcount_table(items: list[Generated]) -> str:
    header = [
        "chain",
        "n",
        *(SHORT[r] for r in ROUTINE_COLUMNS),
        "general RNEA mul/add",
        "tau mul: ours / general",
        "methods (M, G g, h)",
        "generate",
    ]
    rows = []
    for item in items:
        chain, n = item.chain, item.spec.numlinks
        tau = chain.routine("inverse_dynamics").counts
        methods = ", ".join(method_letter(chain, r) for r in ("mass_matrix", "gravity", "velocity_terms"))
        rows.append(
            [
                f"{item.spec.name} ({item.spec.title})",
                str(n),
                *(count_cell(chain, r) for r in ROUTINE_COLUMNS),
                general_rnea(n),
                f"{tau.mul / (150 * n - 48):.2f}",
                methods,
                f"{item.generate_seconds * 1000:.0f} ms",
            ]
        )
    return markdown(header, rows)


def growth_table(items: list[Generated]) -> str:
    header = ["n", "generate (no closed form)", "tau mul/add/trig", "per added link", "M", "qdd", "general RNEA"]
    rows = []
    previous = None
    for item in items:
        c = item.chain.routine("inverse_dynamics").counts
        step = f"+{c.mul - previous.mul}/+{c.add - previous.add}" if previous else "—"
        previous = c
        n = item.spec.numlinks
        rows.append(
            [
                str(n),
                f"{item.generate_seconds:.3f} s",
                f"{c.mul}/{c.add}/{c.trig}",
                step,
                count_cell(item.chain, "mass_matrix"),
                count_cell(item.chain, "forward_dynamics"),
                general_rnea(n),
            ]
        )
    return markdown(header, rows)


# -- numbers of one chain ----------------------------------------------------------------------------------
def random_values(chain: ChainRoutines, rng: random.Random) -> dict[sp.Symbol, float]:
    values: dict[sp.Symbol, float] = {}
    linkage = linkage_from_spec(chain.spec)
    for sym in linkage.parameters:
        name = sym.name
        if name.startswith("L_"):
            values[sym] = rng.uniform(0.3, 1.5)
        elif name.startswith("Lcog"):
            values[sym] = rng.uniform(0.1, 0.9)
        elif name.startswith("m_"):
            values[sym] = rng.uniform(0.5, 3.0)
        elif name[:3] in ("Ixx", "Iyy", "Izz"):
            values[sym] = rng.uniform(0.01, 0.5)
        else:
            values[sym] = rng.uniform(-0.05, 0.05)
    return values


@dataclass
class Numbers:
    """One chain with numbers: bodies for Pinocchio, the parameter vector, gravity and random states."""

    bodies: list[dict[str, Any]]
    p: list[float]
    k: list[float]  # the kinematic parameters (the regressors' k)
    columns: list[int]  # the column of Pinocchio's regressor that holds each of our standard parameters
    g: list[float]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


def numbers(chain: ChainRoutines, seed: int, states: int) -> Numbers:
    rng = random.Random(seed)
    values = random_values(chain, rng)
    number = lambda e: float(sp.sympify(e).xreplace({k: sp.Float(v) for k, v in values.items()}))
    linkage = linkage_from_spec(chain.spec)
    bodies = []
    for body in linkage.bodies:
        xx, xy, xz, yy, yz, zz = (number(e) for e in centroidal_inertia(body.inertia, body.mass, body.cog))
        bodies.append(
            {
                "parent": body.parent,
                "rotation": [list(map(float, row)) for row in body.rotation],
                "translation": [number(e) for e in body.translation],
                "axis": body.axis,
                "mass": number(body.mass),
                "cog": [number(e) for e in body.cog],
                "inertia": [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]],
            }
        )
    n = chain.numlinks
    generator = np.random.default_rng(seed)
    return Numbers(
        bodies=bodies,
        p=[values[s] for s in chain.parameters],
        k=[values[s] for s in chain.kinematic],
        columns=[
            10 * (int(i) - 1) + PINOCCHIO_OFFSET[name] for name, _, i in (s.name.partition("_") for s in chain.standard)
        ],
        g=[0.0, 9.81, 0.0],  # gravity along -y: the base accelerates upward
        q=generator.uniform(-np.pi, np.pi, (states, n)),
        qd=generator.uniform(-2.0, 2.0, (states, n)),
        qdd=generator.uniform(-2.0, 2.0, (states, n)),
        tau=generator.uniform(-5.0, 5.0, (states, n)),
    )


def depth_first_is_link_order(bodies: list[dict[str, Any]]) -> bool:
    """Pinocchio wants subtrees contiguous; the bench's chains keep link order then (checked, not assumed)."""
    children: dict[int, list[int]] = {}
    for i, body in enumerate(bodies, start=1):
        children.setdefault(body["parent"], []).append(i)
    order, stack = [], list(reversed(children.get(0, [])))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(children.get(i, [])))
    return order == list(range(1, len(bodies) + 1))


# -- the C++ harness ---------------------------------------------------------------------------------------
def numbers_text(values: npt.ArrayLike) -> str:
    return ", ".join(repr(float(v)) for v in np.asarray(values, dtype=float).reshape(-1))


def cxx_array(values: npt.ArrayLike) -> str:
    return "{" + ", ".join(repr(float(v)) for v in np.asarray(values).reshape(-1)) + "}"


def cxx_case(chain: ChainRoutines, nums: Numbers) -> str:
    name, n = chain.identifier, chain.numlinks
    lines = [
        f"static void bench_{name}(int repeats, int inner) {{",
        "  pin::Model model;",
        "  std::vector<pin::JointIndex> joint(1, 0);",
    ]
    for i, body in enumerate(nums.bodies, start=1):
        joint = "pin::JointModelRZ()" if body["axis"] == 1 else "pin::JointModelRevoluteUnaligned(0.0, 0.0, -1.0)"
        lines += [
            "  {",
            "    Eigen::Matrix3d R, I;",
            f"    R << {numbers_text(body['rotation'])};",
            f"    I << {numbers_text(body['inertia'])};",
            f"    const Eigen::Vector3d t({numbers_text(body['translation'])}), c({numbers_text(body['cog'])});",
            f'    joint.push_back(model.addJoint(joint[{body["parent"]}], {joint}, pin::SE3(R, t), "joint{i}"));',
            f"    model.appendBodyToJoint(joint.back(), pin::Inertia({body['mass']!r}, c, I), pin::SE3::Identity());",
            "  }",
        ]
    size = lambda r: chain.routine(r).size
    lines += [
        f"  static const double P[] = {cxx_array(nums.p or [0.0])};",
        f"  static const double KIN[] = {cxx_array(nums.k or [0.0])};",
        f"  static const int COLUMNS[] = {{{', '.join(map(str, nums.columns))}}};",
        f"  const int NPI = {len(nums.columns)};",
        f"  static const double G[3] = {cxx_array(nums.g)};",
        f"  static const double Q[] = {cxx_array(nums.q)};",
        f"  static const double QD[] = {cxx_array(nums.qd)};",
        f"  static const double QDD[] = {cxx_array(nums.qdd)};",
        f"  static const double TAU[] = {cxx_array(nums.tau)};",
        f"  const int N = {n}, K = {len(nums.q)};",
        "  model.gravity.linear(-Eigen::Map<const Eigen::Vector3d>(G));",
        "  pin::Model model0 = model;",
        "  model0.gravity.linear(Eigen::Vector3d::Zero());",
        "  pin::Data data(model), data0(model0);",
        "  std::vector<Eigen::VectorXd> q, v, a, u;",
        "  for (int k = 0; k < K; ++k) {",
        "    q.push_back(Eigen::Map<const Eigen::VectorXd>(Q + k * N, N));",
        "    v.push_back(Eigen::Map<const Eigen::VectorXd>(QD + k * N, N));",
        "    a.push_back(Eigen::Map<const Eigen::VectorXd>(QDD + k * N, N));",
        "    u.push_back(Eigen::Map<const Eigen::VectorXd>(TAU + k * N, N));",
        "  }",
        f"  double out[{max(size('mass_matrix'), n)}], y_out[{size('regressor')}], y_pin[{size('regressor')}];",
        "  double e_pin[1];",
        "  volatile double sink = 0.0;",
        "  int status = 0;",
        "  // ours and theirs, as lambdas over state k, returning where the result is",
        f"  auto m_ours = [&](int k) {{ {name}_mass_matrix(Q + k * N, P, out); return out; }};",
        f"  auto id_ours = [&](int k) {{ {name}_inverse_dynamics(Q + k * N, QD + k * N, QDD + k * N, P, G, out);"
        " return out; };",
        f"  auto fd_ours = [&](int k) {{ status |= {name}_forward_dynamics(Q + k * N, QD + k * N, TAU + k * N, P, G,"
        " out); return out; };",
        f"  auto g_ours = [&](int k) {{ {name}_gravity(Q + k * N, P, G, out); return out; }};",
        f"  auto h_ours = [&](int k) {{ {name}_velocity_terms(Q + k * N, QD + k * N, P, out); return out; }};",
        f"  auto cq_ours = [&](int k) {{ {name}_coriolis_matrix(Q + k * N, QD + k * N, P, out); return out; }};",
        f"  auto t_ours = [&](int k) {{ out[0] = {name}_kinetic_energy(Q + k * N, QD + k * N, P); return out; }};",
        f"  auto v_ours = [&](int k) {{ out[0] = {name}_potential_energy(Q + k * N, P, G); return out; }};",
        "  auto m_pin = [&](int k) { pin::crba(model, data, q[k]); return data.M.data(); };",
        "  auto id_pin = [&](int k) { pin::rnea(model, data, q[k], v[k], a[k]); return data.tau.data(); };",
        "  auto fd_pin = [&](int k) { pin::aba(model, data, q[k], v[k], u[k]); return data.ddq.data(); };",
        "  auto g_pin = [&](int k) { pin::computeGeneralizedGravity(model, data, q[k]); return data.g.data(); };",
        "  auto h_pin = [&](int k) { pin::nonLinearEffects(model0, data0, q[k], v[k]); return data0.nle.data(); };",
        "  auto cq_pin = [&](int k) { pin::computeCoriolisMatrix(model0, data0, q[k], v[k]); return data0.C.data(); };",
        "  auto t_pin = [&](int k) { e_pin[0] = pin::computeKineticEnergy(model, data, q[k], v[k]); return e_pin; };",
        "  auto v_pin = [&](int k) { e_pin[0] = pin::computePotentialEnergy(model, data, q[k]); return e_pin; };",
        f"  auto y_ours = [&](int k) {{ {name}_regressor(Q + k * N, QD + k * N, QDD + k * N, KIN, G, y_out);"
        " return y_out; };",
        "  auto y_theirs = [&](int k) {  // all 10 N columns, then ours gathered (a copy of N NPI numbers)",
        "    pin::computeJointTorqueRegressor(model, data, q[k], v[k], a[k]);",
        "    for (int c = 0; c < NPI; ++c)",
        "      for (int i = 0; i < N; ++i) y_pin[c * N + i] = data.jointTorqueRegressor(i, COLUMNS[c]);",
        "    return y_pin;",
        "  };",
        f'  compare_and_time("{name}", "mass_matrix", m_ours, m_pin, N, K, repeats, inner, true, sink);',
        f'  compare_and_time("{name}", "inverse_dynamics", id_ours, id_pin, N, K, repeats, inner, false, sink);',
        f'  compare_and_time("{name}", "forward_dynamics", fd_ours, fd_pin, N, K, repeats, inner, false, sink);',
        f'  compare_and_time("{name}", "gravity", g_ours, g_pin, N, K, repeats, inner, false, sink);',
        f'  compare_and_time("{name}", "velocity_terms", h_ours, h_pin, N, K, repeats, inner, false, sink);',
        f'  compare_and_time("{name}", "coriolis_matrix", cq_ours, cq_pin, N, K, repeats, inner, false, sink, N * N);',
        f'  compare_and_time("{name}", "kinetic_energy", t_ours, t_pin, N, K, repeats, inner, false, sink, 1);',
        f'  compare_and_time("{name}", "potential_energy", v_ours, v_pin, N, K, repeats, inner, false, sink, 1);',
        f'  compare_and_time("{name}", "regressor", y_ours, y_theirs, N, K, repeats, inner, false, sink, N * NPI);',
        f'  if (status) report_status("{name}", status);',
        "}",
    ]
    return "\n".join(lines)


CXX_PRELUDE = r"""
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>
%(includes)s

namespace pin = pinocchio;
using Clock = std::chrono::steady_clock;

static void report_status(const char *name, int status) {
  std::printf("{\"case\": \"%%s\", \"error\": \"forward_dynamics returned %%d\"}\n", name, status);
}

template <class F> static double per_call(F &f, int K, int inner, volatile double &sink) {
  const auto start = Clock::now();
  for (int r = 0; r < inner; ++r)
    for (int k = 0; k < K; ++k) sink = sink + f(k)[0];
  return std::chrono::duration<double, std::nano>(Clock::now() - start).count() / (double(inner) * K);
}

// Same states for both; first the check (max relative difference), then the repeats, ours and theirs
// interleaved so that load on the machine hits both alike.
template <class A, class B>
static void compare_and_time(const char *name, const char *routine, A &ours, B &theirs, int N, int K, int repeats,
                             int inner, bool upper_only, volatile double &sink, int entries = 0) {
  double worst = 0.0, scale = 1.0;
  const int size = entries ? entries : upper_only ? N * N : N;
  std::vector<double> mine(size);
  for (int k = 0; k < K; ++k) {
    const double *x = ours(k);
    std::copy(x, x + size, mine.begin());
    const double *y = theirs(k);
    for (int i = 0; i < size; ++i) {
      if (upper_only && i %% N > i / N) continue;  // crba fills the upper triangle
      worst = std::max(worst, std::fabs(mine[i] - y[i]));
      scale = std::max(scale, std::fabs(y[i]));
    }
  }
  std::vector<double> a, b;
  for (int r = 0; r < repeats; ++r) {
    if (r %% 2) { b.push_back(per_call(theirs, K, inner, sink)); a.push_back(per_call(ours, K, inner, sink)); }
    else { a.push_back(per_call(ours, K, inner, sink)); b.push_back(per_call(theirs, K, inner, sink)); }
  }
  std::printf("{\"case\": \"%%s\", \"routine\": \"%%s\", ", name, routine);
  std::printf("\"rel_error\": %%.3e, \"ours_ns\": [", worst / scale);
  for (size_t i = 0; i < a.size(); ++i) std::printf("%%s%%.3f", i ? ", " : "", a[i]);
  std::printf("], \"pin_ns\": [");
  for (size_t i = 0; i < b.size(); ++i) std::printf("%%s%%.3f", i ? ", " : "", b[i]);
  std::printf("]}\n");
  std::fflush(stdout);
}
"""


def cmeel_prefix() -> Path:
    """Where the pin wheel keeps Pinocchio's headers and libraries (its Python package lives inside)."""
    import pinocchio

    path = Path(pinocchio.__file__).resolve()
    return next(parent for parent in path.parents if parent.name == "cmeel.prefix")


EIGEN_INCLUDE = Path("/usr/include/eigen3")


def missing_for_cpp(compilers: dict[str, str]) -> list[str]:
    """What the C++ comparison needs and this machine lacks, said before a minute of work, not after it."""
    missing = [f"`{cmd}` (a compiler)" for cmd in compilers.values() if shutil.which(cmd) is None]
    if not (EIGEN_INCLUDE / "Eigen" / "Core").is_file():
        missing.append(f"Eigen's headers in {EIGEN_INCLUDE} (Debian: apt-get install libeigen3-dev)")
    return missing


def build_harness(cases: list[tuple[ChainRoutines, Numbers]], folder: Path, compilers: dict[str, str]) -> Path:
    include = [f"-I{cmeel_prefix() / 'include'}"]
    objects = []
    for chain, _ in cases:
        for file, text in render_code(chain, ("c",)).items():
            (folder / file).write_text(text)
        obj = folder / f"{chain.identifier}.o"
        cmd = [compilers["cc"], "-std=c99", *OPT, "-c", str(folder / f"{chain.identifier}.c"), "-o", str(obj)]
        subprocess.run(cmd, check=True)
        objects.append(str(obj))
    includes = 'extern "C" {\n' + "\n".join(f'#include "{c.identifier}.h"' for c, _ in cases) + "\n}"
    body = [CXX_PRELUDE % {"includes": includes}]
    body += [cxx_case(chain, nums) for chain, nums in cases]
    body.append("int main(int argc, char **argv) {")
    body.append(
        "  const int repeats = argc > 1 ? std::atoi(argv[1]) : 21, inner = argc > 2 ? std::atoi(argv[2]) : 100;"
    )
    body += [f"  bench_{chain.identifier}(repeats, inner);" for chain, _ in cases]
    body += ["  return 0;", "}"]
    source = folder / "harness.cpp"
    source.write_text("\n".join(body) + "\n")
    binary = folder / "harness"
    cmd = [
        compilers["cxx"],
        "-std=c++17",
        *OPT,
        *CXX_DEFINES,
        *include,
        f"-I{EIGEN_INCLUDE}",
        f"-I{folder}",
        str(source),
        *objects,
        "-lm",
        "-o",
        str(binary),
    ]
    subprocess.run(cmd, check=True)
    return binary


def run_harness(binary: Path, repeats: int, inner: int) -> list[dict[str, Any]]:
    run = subprocess.run([str(binary), str(repeats), str(inner)], capture_output=True, text=True, check=True)
    return [json.loads(line) for line in run.stdout.splitlines() if line.strip()]


def cpp_table(results: list[dict[str, Any]], labels: dict[str, str]) -> tuple[str, list[str]]:
    by_case: dict[str, dict[str, dict[str, Any]]] = {}
    problems = []
    for r in results:
        if "error" in r:
            problems.append(f"{r['case']}: {r['error']}")
            continue
        by_case.setdefault(r["case"], {})[r["routine"]] = r
        if r["rel_error"] > 1e-9:
            problems.append(f"{r['case']} {r['routine']}: differs from Pinocchio by {r['rel_error']:.1e} (relative)")
    header = ["chain", *(f"{ours} vs {theirs}" for ours, theirs in PAIRS)]
    rows = []
    for case, routines in by_case.items():
        cells = []
        for ours, _ in PAIRS:
            r = routines[ours]
            a, b = statistics.median(r["ours_ns"]), statistics.median(r["pin_ns"])
            cells.append(f"{a:.0f} / {b:.0f} ns = **{b / a:.1f}x**")
        rows.append([labels[case], *cells])
    return markdown(header, rows), problems


# -- Python ------------------------------------------------------------------------------------------------
def import_generated(folder: Path, chain: ChainRoutines) -> ModuleType:
    import importlib.util

    ((file, text),) = render_code(chain, ("py",)).items()
    path = folder / file
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(f"bench_{chain.identifier}", path)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def python_times(chain: ChainRoutines, nums: Numbers, folder: Path, repeats: int) -> dict[str, tuple[float, float]]:
    """ns per call of the generated Python and of Pinocchio's Python bindings (median over repeats)."""
    import pinocchio as pin

    module = import_generated(folder, chain)
    model = pin.Model()
    joints = [0]
    for i, body in enumerate(nums.bodies, start=1):
        joint = pin.JointModelRZ() if body["axis"] == 1 else pin.JointModelRevoluteUnaligned(0.0, 0.0, -1.0)
        placement = pin.SE3(np.array(body["rotation"]), np.array(body["translation"]))
        joints.append(model.addJoint(joints[body["parent"]], joint, placement, f"joint{i}"))
        inertia = pin.Inertia(body["mass"], np.array(body["cog"]), np.array(body["inertia"]))
        model.appendBodyToJoint(joints[-1], inertia, pin.SE3.Identity())
    model.gravity.linear = -np.array(nums.g)
    model0 = pin.Model(model)
    model0.gravity.linear = np.zeros(3)
    data, data0 = model.createData(), model0.createData()
    p, g, kin = np.array(nums.p), np.array(nums.g), np.array(nums.k)
    states = list(zip(nums.q, nums.qd, nums.qdd, nums.tau))
    calls = {
        "mass_matrix": (lambda s: module.mass_matrix(s[0], p), lambda s: pin.crba(model, data, s[0])),
        "inverse_dynamics": (
            lambda s: module.inverse_dynamics(s[0], s[1], s[2], p, g),
            lambda s: pin.rnea(model, data, s[0], s[1], s[2]),
        ),
        "forward_dynamics": (
            lambda s: module.forward_dynamics(s[0], s[1], s[3], p, g),
            lambda s: pin.aba(model, data, s[0], s[1], s[3]),
        ),
        "gravity": (lambda s: module.gravity(s[0], p, g), lambda s: pin.computeGeneralizedGravity(model, data, s[0])),
        "velocity_terms": (
            lambda s: module.velocity_terms(s[0], s[1], p),
            lambda s: pin.nonLinearEffects(model0, data0, s[0], s[1]),
        ),
        "coriolis_matrix": (
            lambda s: module.coriolis_matrix(s[0], s[1], p),
            lambda s: pin.computeCoriolisMatrix(model0, data0, s[0], s[1]),
        ),
        "kinetic_energy": (
            lambda s: module.kinetic_energy(s[0], s[1], p),
            lambda s: pin.computeKineticEnergy(model, data, s[0], s[1]),
        ),
        "potential_energy": (
            lambda s: module.potential_energy(s[0], p, g),
            lambda s: pin.computePotentialEnergy(model, data, s[0]),
        ),
        "regressor": (
            lambda s: module.regressor(s[0], s[1], s[2], kin, g),
            lambda s: pin.computeJointTorqueRegressor(model, data, s[0], s[1], s[2]),
        ),
    }
    # a trajectory's worth of states for one _many call: the timed states repeated to MANY_STATES rows
    tiled = [states[k % len(states)] for k in range(MANY_STATES)]
    Q, QD, QDD, TAU = (np.array([s[i] for s in tiled]) for i in range(4))
    many = {  # the same routines over every state in one call, per state
        "mass_matrix": lambda: module.mass_matrix_many(Q, p),
        "inverse_dynamics": lambda: module.inverse_dynamics_many(Q, QD, QDD, p, g),
        "forward_dynamics": lambda: module.forward_dynamics_many(Q, QD, TAU, p, g),
        "gravity": lambda: module.gravity_many(Q, p, g),
        "velocity_terms": lambda: module.velocity_terms_many(Q, QD, p),
        "coriolis_matrix": lambda: module.coriolis_matrix_many(Q, QD, p),
        "kinetic_energy": lambda: module.kinetic_energy_many(Q, QD, p),
        "potential_energy": lambda: module.potential_energy_many(Q, p, g),
        "regressor": lambda: module.regressor_many(Q, QD, QDD, kin, g),
    }
    out = {}
    for name, (ours, theirs) in calls.items():
        for s in states[:4]:  # same numbers (crba: upper triangle)
            a, b = np.asarray(ours(s)), np.asarray(theirs(s))
            if name == "mass_matrix":
                a, b = np.triu(a), np.triu(b)
            if name == "regressor":  # Pinocchio's has all ten columns of every body
                b = b.reshape(len(a), -1)[:, nums.columns]
            if not np.allclose(a, b, rtol=1e-9, atol=1e-9):
                raise AssertionError(f"{chain.identifier} {name}: generated Python differs from Pinocchio")
        stacked = np.asarray(many[name]())
        for k, s in enumerate(states[:4]):
            if not np.allclose(stacked[k], np.asarray(ours(s)), rtol=1e-12, atol=1e-12):
                raise AssertionError(f"{chain.identifier} {name}_many: differs from {name} at state {k}")
        times: dict[str, list[float]] = {"ours": [], "pin": [], "many": []}
        for r in range(repeats):
            order = (("ours", ours), ("pin", theirs)) if r % 2 == 0 else (("pin", theirs), ("ours", ours))
            for key, function in order:
                start = time.perf_counter_ns()
                for s in states:
                    function(s)
                times[key].append((time.perf_counter_ns() - start) / len(states))
            start = time.perf_counter_ns()
            many[name]()
            times["many"].append((time.perf_counter_ns() - start) / MANY_STATES)
        out[name] = (
            statistics.median(times["ours"]),
            statistics.median(times["pin"]),
            statistics.median(times["many"]),
        )
    return out


def python_table(results: dict[str, dict[str, tuple[float, float, float]]], labels: dict[str, str]) -> str:
    """Per state: one call of ours, one call of Pinocchio's binding, and ours over all states at once."""
    header = ["chain", *(f"{ours} vs pin.{theirs}" for ours, theirs in PAIRS)]
    rows = []
    for case, routines in results.items():
        cells = []
        for ours, _ in PAIRS:
            a, b, c = routines[ours]
            cells.append(f"{a / 1000:.2f} / {b / 1000:.2f} µs = {b / a:.2f}x; _many {c / 1000:.3f} µs = {b / c:.1f}x")
        rows.append([labels[case], *cells])
    return markdown(header, rows)


# -- report ------------------------------------------------------------------------------------------------
def markdown(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def tool_version(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError, IndexError):
        return "not found"


def machine() -> str:
    import pinocchio

    cpu = cpu_model("unknown CPU")
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    git = tool_version(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"])
    return (
        f"- machine: {platform.platform()}, {os.cpu_count()} CPUs, {cpu}; load average (1/5/15 min) at start {load}\n"
        f"- versions: Python {platform.python_version()}, chaindyn {chaindyn_cli.__version__} (git {git}), "
        f"Pinocchio {pinocchio.__version__} (PyPI `pin`), NumPy {np.__version__}; {tool_version(['cc', '--version'])}; "
        f"{tool_version(['c++', '--version'])}"
    )


def replace_section(path: Path, section: str) -> None:
    """Put the section between the markers in path (appended when the markers are not there yet)."""
    text = path.read_text() if path.exists() else ""
    block = f"{BEGIN}\n{section.rstrip()}\n{END}\n"
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END) + r"\n?", re.S)
    text = pattern.sub(lambda _: block, text) if pattern.search(text) else text.rstrip("\n") + "\n\n" + block
    path.write_text(text)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repeats: a smoke run")
    parser.add_argument("--out", type=Path, default=RESULTS, help="file whose codegen section is (re)written")
    parser.add_argument("--skip-cpp", action="store_true", help="no C / C++ timings")
    parser.add_argument("--skip-python", action="store_true", help="no Python timings")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (default 21; --quick 5)")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    compilers = {"cc": "cc", "cxx": "c++"}
    if not args.skip_cpp and (missing := missing_for_cpp(compilers)):
        print(f"bench/codegen.py: the C++ comparison needs {'; '.join(missing)} (or --skip-cpp)", file=sys.stderr)
        return 2
    repeats = args.repeats or (5 if args.quick else 21)
    started = time.perf_counter()
    info = machine()

    def progress(text: str) -> None:
        print(f"[{time.perf_counter() - started:7.1f} s] {text}", file=sys.stderr, flush=True)

    gen_repeats = 1 if args.quick else 5
    progress("op counts: family chains and mixed 4, 5, 6 links (closed form derived)")
    counted = [generate(spec, True, gen_repeats) for spec in family()]
    counted += [generate(mixed_chain(n), True, gen_repeats) for n in (4, 5, 6)]
    progress("growth without closed form: n = 3 .. 12")
    growth = [generate(mixed_chain(n), False, gen_repeats) for n in range(3, 13)]

    timed = [g for g in counted if g.spec.numlinks == 3 or g.spec.name == "mixed6i"]
    labels = {g.chain.identifier: f"{g.spec.name} ({g.spec.title})" for g in timed}
    nums = {g.chain.identifier: numbers(g.chain, SEED + k, STATES) for k, g in enumerate(timed)}
    for g in timed:
        assert depth_first_is_link_order(nums[g.chain.identifier].bodies), g.spec.name

    cpp_section, problems = "(skipped: --skip-cpp)", []
    if not args.skip_cpp:
        with tempfile.TemporaryDirectory(prefix="chaindyn-codegen-") as tmp:
            progress("compiling the harness (generated C with cc, Pinocchio C++ with c++; about a minute)")
            binary = build_harness([(g.chain, nums[g.chain.identifier]) for g in timed], Path(tmp), compilers)
            progress("running the harness")
            results = run_harness(binary, repeats, 20 if args.quick else 100)
        cpp_section, problems = cpp_table(results, labels)

    py_section = "(skipped: --skip-python)"
    if not args.skip_python:
        py_results = {}
        with tempfile.TemporaryDirectory(prefix="chaindyn-codegen-py-") as tmp:
            for g in timed:
                progress(f"python: {g.spec.name}")
                py_results[g.chain.identifier] = python_times(g.chain, nums[g.chain.identifier], Path(tmp), repeats)
        py_section = python_table(py_results, labels)

    stamp = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    run_kind = "quick run (not for committing)" if args.quick else "full run"
    load_end = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    section = f"""## Generated code (`python bench/codegen.py`)

{run_kind}, {stamp}, {time.perf_counter() - started:.0f} s; load average at end {load_end}

{info}

### Operation counts per routine

mul/add/sin-cos calls per call (each shared subexpression once; forward dynamics also divisions and square
roots), as the header comment of every generated file states them. "general RNEA": the cost of the general
recursive Newton-Euler algorithm, 150n-48 multiplications and 131n-48 additions. Methods: which of the
closed form (with CSE), the customised CRBA or the customised recursive Newton-Euler (RNEA) the generator
kept for M, G g and h, by operation count; inverse dynamics is the customised RNEA for every chain here.
"generate": building the routines and printing C, Python and Octave (median of {gen_repeats}; the
closed-form derivation, which the documents need anyway, not included).

{opcount_table(counted)}

### Long chains without the closed form

The mixed chain (perp par perpz perp par, repeated; inertia on) with n links, code generated from the
recursions alone (no closed-form M, C, B: `chaindyn derive SPEC --format c,py,m` for a long chain).

{growth_table(growth)}

### Generated C vs Pinocchio C++ (one compiled harness)

ns per call, ours / Pinocchio's = speed-up; median of {repeats} repeats, each {STATES} random states x
{20 if args.quick else 100} rounds, ours and Pinocchio's interleaved. Both compiled with `{" ".join(OPT)}`
(the generated C with `cc -std=c99`, the harness and Pinocchio's header templates with `c++ -std=c++17`
and the definitions of Pinocchio's CMake config); the generated code is called through its C interface
(a separately compiled object, not inlined), Pinocchio's algorithms with `Eigen::VectorXd` states of the
same numbers. Gravity `g = [0, 9.81, 0]` (Pinocchio: `model.gravity.linear = -g`); nonLinearEffects on a copy
of the model with zero gravity (= velocity_terms). regressor: Pinocchio's computeJointTorqueRegressor
computes all ten columns of every body, ours only the chain's standard parameters pi; its time includes
gathering our columns from its matrix (a copy of N x len(pi) numbers). Before timing, every pair is checked
on all states.
{"Problems: " + "; ".join(problems) if problems else "All pairs agree to better than 1e-9 (relative)."}

{cpp_section}

### Generated Python vs Pinocchio's Python bindings

µs per state: one call of ours / one call of Pinocchio's binding = ratio (above 1: ours faster); then
`<routine>_many`, ours over {MANY_STATES} states in one call (rows of NumPy arrays, the {STATES} states
repeated; what a trajectory or an identification needs), per state, and its ratio to Pinocchio's call.
Same states, median of {repeats} repeats.

{py_section}
"""
    replace_section(args.out, section)
    print(section)
    progress(f"wrote the codegen section of {args.out}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
