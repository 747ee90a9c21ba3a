"""Benchmark chaindyn's derivation against sympy.physics.mechanics and skidy, plus `chaindyn regenerate`.

Run from the repository root (the script puts the root on sys.path itself):

    python bench/run.py                    # full run, writes bench/RESULTS.md (takes about an hour)
    python bench/run.py --quick --timeout 120 --out /tmp/results.md
    python bench/run.py --skip-skidy --skip-regenerate

Every measurement runs in its own worker process (this script with --worker, or bench/skidy_peer.py in skidy's
own virtual environment bench/.venv-skidy, created on first use), so peak RSS is per chain and a peer that
would take hours is killed at --timeout and reported as "> timeout". Times are taken inside the worker
(no interpreter start-up), sympy's cache is cleared before every run, and the median of the runs is quoted.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import importlib.util
import json
import math
import os
import platform
import random
import re
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cpu import cpu_model

if TYPE_CHECKING:  # for the annotations: the script imports these inside the functions that use them
    import numpy.typing as npt
    import sympy as sp

    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.model.spec import ChainSpec

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SKIDY_VENV = BENCH / ".venv-skidy"
SKIDY_REQUIREMENTS = BENCH / "requirements-skidy.txt"
SKIDY_PEER = BENCH / "skidy_peer.py"
RESULTS = BENCH / "RESULTS.md"
ALL_MATRICES: tuple[str, ...] = ("M", "G_x", "G_y", "G_z", "C", "B")
POINT_SEED = 20250321
CHECK_TOLERANCE = 1e-9
MIXED: tuple[str, ...] = ("perp", "par", "perpz", "perp", "par")  # relations of links 2..6

Chain = dict[str, Any]  # JSON form of a chain, shared with skidy_peer.py
Point = dict[str, float]


# ---------------------------------------------------------------------------------------------------
# Chains
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One chain of the benchmark."""

    key: str
    label: str
    relations: tuple[str, ...]  # of links 2..n
    parents: tuple[int, ...] | None = None  # of links 1..n; None: serial
    first_cog: str = "0"  # link 1's cog (0: explicit Lcog1, f: at f * L_1)
    inertia: int = 0
    peers: bool = True

    @property
    def numlinks(self) -> int:
        return len(self.relations) + 1

    def chain(self) -> Chain:
        parents = self.parents or tuple(range(self.numlinks))
        links = [
            {
                "index": i,
                "parent": parents[i - 1],
                "relation": None if i == 1 else self.relations[i - 2],
                "cog": self.first_cog if i == 1 else "0",
            }
            for i in range(1, self.numlinks + 1)
        ]
        return {"name": self.key, "title": self.label, "links": links, "inertia": self.inertia}


CASES: tuple[Case, ...] = (
    Case("dneplanar3", "dneplanar3 (par par)", ("par", "par")),
    Case("dneperppar3", "dneperppar3 (perp par)", ("perp", "par")),
    Case("dneperzpar3", "dneperzpar3 (perpz par)", ("perpz", "par")),
    Case("dnetypeA3", "dnetypeA3 (branched par, par)", ("par", "par"), parents=(0, 1, 1), first_cog="1"),
    Case("serial4", "serial 4 links, par", ("par",) * 3),
    Case("serial5", "serial 5 links, par", ("par",) * 4),
    Case("serial6", "serial 6 links, par", ("par",) * 5),
    Case("mixed6i", "mixed 6 links + inertia (perp par perpz perp par)", MIXED, inertia=1),
)
GROWTH: tuple[Case, ...] = tuple(
    Case(
        f"mixed{n}i",
        f"growth: mixed {n} links + inertia ({' '.join(MIXED[: n - 1])})",
        MIXED[: n - 1],
        inertia=1,
        peers=False,
    )
    for n in range(2, 7)
)
SMALL_CASES = {"dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3"}  # skidy's full call is also timed


def chain_spec(chain: Chain) -> ChainSpec:
    """The chaindyn ChainSpec of a JSON chain."""
    from chaindyn_cli.model.spec import ChainSpec, LinkSpec

    links = tuple(
        LinkSpec(index=link["index"], parent=link["parent"], relation=link["relation"], cog=Fraction(link["cog"]))
        for link in chain["links"]
    )
    return ChainSpec(name=chain["name"], title=chain["title"], links=links, inertia=chain["inertia"])


def make_point(numlinks: int, seed: int = POINT_SEED) -> Point:
    """Random angles, rates, accelerations, parameters and gravity, by symbol name."""
    rng = random.Random(seed)
    point: Point = {}
    for i in range(1, numlinks + 1):
        point[f"theta_{i}"] = rng.uniform(-3.0, 3.0)
        point[f"thetad_{i}"] = rng.uniform(-1.0, 1.0)
        point[f"thetadd_{i}"] = rng.uniform(-1.0, 1.0)
        for name in (f"L_{i}", f"Lcog{i}", f"m_{i}", f"Ixx{i}", f"Iyy{i}", f"Izz{i}"):
            point[name] = rng.uniform(0.5, 2.0)
    for w in "xyz":
        point[f"g_{w}"] = rng.uniform(-10.0, 10.0)
    return point


# ---------------------------------------------------------------------------------------------------
# Workers (run in a child process: python bench/run.py --worker KIND --chain FILE --point FILE)
# ---------------------------------------------------------------------------------------------------


def emit(obj: dict[str, Any]) -> None:
    """One JSON line on stdout, flushed at once, so a killed worker still leaves its finished runs."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def maxrss_kib() -> int:
    """Peak resident set size of this process so far (KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def evaluate(exprs: Sequence[Any], point: Point) -> list[Any]:
    """Numeric values (numpy arrays) of sympy matrices at the point, symbols matched by name."""
    import sympy as sp

    syms = sorted(set().union(*(e.free_symbols for e in exprs)), key=str)
    f: Callable[..., Any] = sp.lambdify(syms, list(exprs), "numpy")
    return list(f(*(point[s.name] for s in syms)))


def chaindyn_numbers(derivation: Derivation, point: Point) -> dict[str, Any]:
    """chaindyn's M and tau = M qdd + B [qd_j qd_k] + C [qd^2] + sum_w G_w g_w at the point."""
    import numpy as np

    n = derivation.spec.numlinks
    values = dict(zip(ALL_MATRICES, evaluate([derivation.expanded(k) for k in ALL_MATRICES], point)))
    arrays = {k: np.asarray(v, dtype=float) for k, v in values.items()}
    qd = np.array([point[f"thetad_{i}"] for i in range(1, n + 1)])
    qdd = np.array([point[f"thetadd_{i}"] for i in range(1, n + 1)])
    pairs = np.array([qd[j] * qd[k] for j, k in combinations(range(n), 2)])
    tau = arrays["M"] @ qdd + arrays["B"].reshape(n, -1) @ pairs + arrays["C"] @ qd**2
    for w in "xyz":
        tau = tau + arrays[f"G_{w}"].reshape(n) * point[f"g_{w}"]
    return {"M": arrays["M"].tolist(), "tau": tau.tolist()}


def worker_chaindyn(chain: Chain, point: Point, repeats: int, budget: float, check: bool = True) -> None:
    """Time derive(spec); after the first run, report op count, check values and memory."""
    from sympy.core.cache import clear_cache

    from chaindyn_cli.engine.derivation import derive

    spec = chain_spec(chain)
    emit({"baseline_rss_kib": maxrss_kib()})
    used = 0.0
    for run in range(1, repeats + 1):
        clear_cache()
        gc.collect()
        start = time.perf_counter()
        derivation = derive(spec)
        seconds = time.perf_counter() - start
        used += seconds
        emit({"run": run, "seconds": seconds, "maxrss_kib": maxrss_kib()})
        if run == 1 and check:
            emit({"ops": derivation.operation_count(ALL_MATRICES), **chaindyn_numbers(derivation, point)})
        del derivation
        if used + seconds > budget:
            break


def mechanics_derive(chain: Chain) -> tuple[sp.Matrix, sp.Matrix, list[Any]]:
    """The chain with sympy.physics.mechanics: Lagrangian, LagrangesMethod, trigsimp'd M and forcing."""
    import sympy as sp
    from sympy.physics import mechanics as me

    links = chain["links"]
    q = [me.dynamicsymbols(f"theta_{i}") for i in range(1, len(links) + 1)]
    g = sp.symbols("g_x g_y g_z", real=True)
    n_frame = me.ReferenceFrame("N")
    origin = me.Point("O")
    origin.set_vel(n_frame, 0)
    frames: dict[int, Any] = {0: n_frame}
    joints: dict[int, Any] = {0: origin}
    bodies: list[Any] = []

    def sym(name: str) -> sp.Symbol:
        return sp.Symbol(name, positive=True)

    for link in links:
        i, parent, relation = link["index"], link["parent"], link["relation"]
        parent_frame = frames[parent]
        base = parent_frame
        if relation in ("perp", "perpz"):  # T(relation): Rx(+90 deg) or Ry(+90 deg), then Rz(theta_i)
            base = me.ReferenceFrame(f"T{i}")
            base.orient_axis(parent_frame, parent_frame.x if relation == "perp" else parent_frame.y, sp.pi / 2)
        frame = me.ReferenceFrame(f"F{i}")
        frame.orient_axis(base, base.z, q[i - 1])
        frames[i] = frame
        joint = origin
        if parent:
            joint = joints[parent].locatenew(f"J{i}", sym(f"L_{parent}") * parent_frame.x)
            joint.v2pt_theory(joints[parent], n_frame, parent_frame)
        joints[i] = joint
        fraction = sp.Rational(link["cog"])
        lcog = sym(f"Lcog{i}") if fraction == 0 else fraction * sym(f"L_{i}")
        cog = joint.locatenew(f"G{i}", lcog * frame.x)
        cog.v2pt_theory(joint, n_frame, frame)
        mass = sym(f"m_{i}")
        if chain["inertia"]:
            dyadic = me.inertia(frame, sym(f"Ixx{i}"), sym(f"Iyy{i}"), sym(f"Izz{i}"))
            body: Any = me.RigidBody(f"B{i}", cog, frame, mass, (dyadic, cog))
        else:
            body = me.Particle(f"P{i}", cog, mass)
        r = cog.pos_from(origin)
        body.potential_energy = mass * sum(gw * r.dot(e) for gw, e in zip(g, (n_frame.x, n_frame.y, n_frame.z)))
        bodies.append(body)

    lagrangian = me.Lagrangian(n_frame, *bodies)
    method = me.LagrangesMethod(lagrangian, q)
    method.form_lagranges_equations()
    return sp.trigsimp(method.mass_matrix), sp.trigsimp(method.forcing), q


def mechanics_numbers(mass_matrix: sp.Matrix, forcing: sp.Matrix, q: list[Any], point: Point) -> dict[str, Any]:
    """Op counts (q, q' as plain symbols) and M, tau = M qdd - forcing at the point."""
    import numpy as np
    import sympy as sp
    from sympy.physics import mechanics as me

    t = me.dynamicsymbols._t
    plain: dict[Any, Any] = {}
    for i, qi in enumerate(q, start=1):
        plain[qi.diff(t)] = sp.Symbol(f"thetad_{i}", real=True)
        plain[qi] = sp.Symbol(f"theta_{i}", real=True)
    m = me.msubs(mass_matrix, plain)
    f = me.msubs(forcing, plain)
    parts = {"M": sum(sp.count_ops(e) for e in m), "forcing": sum(sp.count_ops(e) for e in f)}
    m_num, f_num = (np.asarray(v, dtype=float) for v in evaluate([m, f], point))
    qdd = np.array([point[f"thetadd_{i}"] for i in range(1, len(q) + 1)])
    tau = m_num @ qdd - f_num.reshape(-1)
    return {"ops": sum(parts.values()), "ops_parts": parts, "M": m_num.tolist(), "tau": tau.tolist()}


def worker_mechanics(chain: Chain, point: Point, repeats: int, budget: float, check: bool = True) -> None:
    """Time the sympy.physics.mechanics derivation; report op count and check values after the first run."""
    from sympy.core.cache import clear_cache

    used = 0.0
    for run in range(1, repeats + 1):
        clear_cache()
        gc.collect()
        start = time.perf_counter()
        mass_matrix, forcing, q = mechanics_derive(chain)
        seconds = time.perf_counter() - start
        used += seconds
        emit({"run": run, "seconds": seconds, "maxrss_kib": maxrss_kib()})
        if run == 1 and check:
            emit(mechanics_numbers(mass_matrix, forcing, q, point))
        if used + seconds > budget:
            break


# ---------------------------------------------------------------------------------------------------
# Running workers
# ---------------------------------------------------------------------------------------------------


@dataclass
class Measured:
    """What one worker reported."""

    status: str  # "ok", "timeout", "error", "not available", "skipped"
    seconds: list[float] = field(default_factory=list)
    ops: int | None = None
    ops_parts: dict[str, int] = field(default_factory=dict)
    matrix: list[list[float]] | None = None
    tau: list[float] | None = None
    maxrss_kib: int | None = None
    baseline_rss_kib: int | None = None
    detail: str = ""
    timeout: float | None = None
    timeouts: int = 0  # runs killed at the timeout before their derivation finished

    @property
    def median(self) -> float | None:
        """Median time, a run killed at the timeout counting as infinitely long; None without any run."""
        values = self.seconds + [math.inf] * self.timeouts
        return statistics.median(values) if values else None


def run_worker(cmd: list[str], timeout: float | None, seed: int = 0) -> Measured:
    """Run a worker in its own process group with PYTHONHASHSEED=seed; parse its JSON lines; kill it at the timeout."""
    env = {**os.environ, "PYTHONHASHSEED": str(seed)}
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(
            cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=err, text=True, start_new_session=True
        )
        timed_out = False
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
        except BaseException:  # Ctrl-C: the worker has its own session, so end it here
            os.killpg(proc.pid, signal.SIGKILL)
            raise
        err.seek(0)
        stderr = err.read()
    result = Measured(status="timeout" if timed_out else "ok", timeout=timeout)
    for line in out.splitlines():
        try:
            obj = json.loads(line)
        except json.JSONDecodeError:
            continue
        if "run" in obj:
            result.seconds.append(obj["seconds"])
            if obj["run"] == 1:  # the derivation's own peak, before any checking
                result.maxrss_kib = obj.get("maxrss_kib")
        if "ops" in obj:
            result.ops, result.ops_parts = obj["ops"], obj.get("ops_parts", {})
            result.matrix, result.tau = obj["M"], obj["tau"]
        if "baseline_rss_kib" in obj:
            result.baseline_rss_kib = obj["baseline_rss_kib"]
    if timed_out and not result.seconds:
        result.timeouts = 1
    if not timed_out and proc.returncode != 0:
        lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
        result.status = "error"
        result.detail = f"exit {proc.returncode}: {lines[-1] if lines else 'no message'}"[:200]
    elif not timed_out and not result.seconds:
        result.status, result.detail = "error", "worker printed no result"
    return result


def write_inputs(tmp: Path, case: Case, point: Point) -> tuple[Path, Path]:
    """The chain and point JSON files a worker reads."""
    chain_file, point_file = tmp / f"{case.key}.chain.json", tmp / f"{case.key}.point.json"
    chain_file.write_text(json.dumps(case.chain()))
    point_file.write_text(json.dumps(point))
    return chain_file, point_file


def measure_chaindyn(case: Case, tmp: Path, repeats: int, budget: float) -> Measured:
    """chaindyn's derive(spec) in a worker process."""
    chain_file, point_file = write_inputs(tmp, case, make_point(case.numlinks))
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--worker",
        "chaindyn",
        "--chain",
        str(chain_file),
        "--point",
        str(point_file),
        "--repeats",
        str(repeats),
        "--budget",
        str(budget),
    ]
    return run_worker(cmd, timeout=None)


def measure_peer(cmd: list[str], repeats: int, timeout: float) -> Measured:
    """A peer, one fresh process per run with PYTHONHASHSEED = 0, 1, 2, ... (sympy's simplification time depends
    strongly on the hash seed); op counts and check values from the first run only. No further run after a
    timeout or once the runs so far exceed half the timeout."""
    result: Measured | None = None
    used = 0.0
    for seed in range(repeats):
        run = run_worker([*cmd, "--repeats", "1", *(["--no-check"] if seed else [])], timeout, seed)
        if result is None:
            result = run
        else:
            result.seconds += run.seconds
            result.timeouts += run.timeouts
            if run.status == "error":
                result.detail = f"seed {seed}: {run.detail}"
        if not run.seconds:
            break
        used += run.seconds[0]
        if used + run.seconds[0] > timeout / 2:
            break
    assert result is not None
    return result


def measure_mechanics(case: Case, tmp: Path, repeats: int, timeout: float) -> Measured:
    """The sympy.physics.mechanics peer in worker processes with a timeout."""
    chain_file, point_file = write_inputs(tmp, case, make_point(case.numlinks))
    worker = [sys.executable, str(Path(__file__).resolve()), "--worker", "mechanics"]
    return measure_peer([*worker, "--chain", str(chain_file), "--point", str(point_file)], repeats, timeout)


def measure_skidy(
    case: Case, tmp: Path, python: Path, repeats: int, timeout: float, *, simplify: bool, regressor: bool = False
) -> Measured:
    """skidy_peer.py in skidy's virtual environment, in worker processes with a timeout."""
    chain_file, point_file = write_inputs(tmp, case, make_point(case.numlinks))
    cmd = [str(python), str(SKIDY_PEER), "--chain", str(chain_file), "--point", str(point_file)]
    cmd += [*([] if simplify else ["--no-simplify"]), *(["--keep-regressor"] if regressor else [])]
    return measure_peer(cmd, repeats, timeout)


# ---------------------------------------------------------------------------------------------------
# skidy's virtual environment
# ---------------------------------------------------------------------------------------------------


def skidy_python() -> tuple[Path | None, str]:
    """The venv's python, creating the venv and installing skidy if needed; or None and why not."""
    python = SKIDY_VENV / "bin" / "python"
    probe = [str(python), "-c", "import skidy, sympy, numpy; print(skidy.__version__, sympy.__version__)"]

    def works() -> subprocess.CompletedProcess[str]:
        return subprocess.run(probe, capture_output=True, text=True, timeout=300)

    if python.exists():
        probed = works()
        if probed.returncode == 0:
            return python, probed.stdout.strip()
    steps = [
        [sys.executable, "-m", "venv", str(SKIDY_VENV)],
        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r", str(SKIDY_REQUIREMENTS)],
    ]
    if python.exists():
        steps = steps[1:]
    print(f"setting up {SKIDY_VENV} (skidy's own environment) ...", file=sys.stderr)
    for step in steps:
        try:
            done = subprocess.run(step, capture_output=True, text=True, timeout=1800)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return None, f"{' '.join(step[:3])} failed: {exc}"
        if done.returncode != 0:
            lines = [ln for ln in (done.stderr or done.stdout).splitlines() if ln.strip()]
            return None, f"`{' '.join(step[1:4])} ...` failed: {lines[-1] if lines else done.returncode}"
    probed = works()
    if probed.returncode != 0:
        lines = [ln for ln in probed.stderr.splitlines() if ln.strip()]
        return None, f"skidy installed but does not import: {lines[-1] if lines else probed.returncode}"
    return python, probed.stdout.strip()


# ---------------------------------------------------------------------------------------------------
# chaindyn regenerate
# ---------------------------------------------------------------------------------------------------


@dataclass
class Regenerate:
    """Cold and warm wall times of `chaindyn regenerate` for one --jobs value."""

    jobs: int
    status: str
    cold: list[float] = field(default_factory=list)
    warm: list[float] = field(default_factory=list)
    files: int | None = None
    detail: str = ""


def regenerate_available() -> str | None:
    """None when `python -m chaindyn_cli regenerate` can run, else why not."""
    if importlib.util.find_spec("chaindyn_cli.cli") is None:
        return "chaindyn_cli.cli does not exist yet"
    if importlib.util.find_spec("chaindyn_cli.__main__") is None:
        return "chaindyn_cli/__main__.py does not exist yet"
    return None


def measure_regenerate(jobs: int, repeats: int) -> Regenerate:
    """Cold (fresh --out, no cache) then warm (nothing changed) runs, each a new process, wall time."""
    why = regenerate_available()
    if why:
        return Regenerate(jobs, "not available", detail=why)
    base = [sys.executable, "-m", "chaindyn_cli", "regenerate"]
    help_text = subprocess.run([*base, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120).stdout
    result = Regenerate(jobs, "ok")
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="chaindyn-regen-", dir="/tmp") as tmp:
            out, cache = Path(tmp) / "out", Path(tmp) / "cache"
            cmd = [*base, "--specs", "specs", "--out", str(out), "--jobs", str(jobs), "--quiet"]
            if "--cache" in help_text:
                cmd += ["--cache", str(cache)]
            env = {**os.environ, "CHAINDYN_CACHE_DIR": str(cache)}
            for times in (result.cold, result.warm):
                start = time.perf_counter()
                done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=3600)
                elapsed = time.perf_counter() - start
                if done.returncode != 0:
                    lines = [ln for ln in (done.stderr or done.stdout).splitlines() if ln.strip()]
                    result.status = "error"
                    result.detail = f"exit {done.returncode}: {lines[-1] if lines else 'no message'}"[:200]
                    return result
                times.append(elapsed)
            result.files = sum(1 for p in out.rglob("*") if p.is_file())
    return result


# ---------------------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------------------


def fmt_seconds(seconds: float) -> str:
    return f"{seconds:.3g} s" if seconds < 1000 else f"{seconds:.0f} s"


def fmt_time(m: Measured | None) -> str:
    """A median time with its run count, or why there is none."""
    if m is None:
        return "—"
    median = m.median
    if median is None:
        return f"{m.status}: {m.detail}" if m.detail else m.status
    killed = f", {m.timeouts} killed at {m.timeout:g} s" if m.timeouts and m.seconds else ""
    if math.isinf(median):
        return f"> {m.timeout:g} s (timeout{killed})"
    return f"{fmt_seconds(median)} (n={len(m.seconds) + m.timeouts}{killed})"


def fmt_ops(m: Measured | None) -> str:
    if m is None or m.ops is None:
        if m is None or m.status in ("not available", "skipped"):
            return "—"
        return "not counted (timeout)" if m.status == "timeout" and m.seconds else "n/a"
    return f"{m.ops:,}"


def fmt_ratio(peer: Measured | None, ours: Measured) -> str:
    """peer time / chaindyn time; a lower bound when the peer timed out."""
    base = ours.median
    if peer is None or not base:
        return "—"
    median = peer.median
    if median is None:
        return "—"
    if math.isinf(median) and peer.timeout:
        return f"> {peer.timeout / base:.3g}x"
    return f"{median / base:.3g}x"


def fmt_mib(kib: int | None) -> str:
    return "—" if kib is None else f"{kib / 1024:.0f} MiB"


def compare(ours: Measured, peer: Measured | None) -> str:
    """'ok' when the peer's M and tau agree with chaindyn's at the check point."""
    if peer is None or peer.status in ("not available", "skipped"):
        return "—"
    if peer.matrix is None or ours.matrix is None or peer.tau is None or ours.tau is None:
        return "n/a"
    import numpy as np

    def rel(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))

    err_m, err_tau = rel(peer.matrix, ours.matrix), rel(peer.tau, ours.tau)
    if err_m < CHECK_TOLERANCE and err_tau < CHECK_TOLERANCE:
        return "ok"
    return f"DIFFERS (M {err_m:.1e}, tau {err_tau:.1e})"


@dataclass
class Row:
    """One line of the table."""

    label: str
    ours: Measured
    mechanics: Measured | None = None
    skidy: Measured | None = None
    skidy_raw: Measured | None = None
    skidy_full: Measured | None = None

    def cells(self) -> list[str]:
        skidy_time = fmt_time(self.skidy)
        if self.skidy_full is not None and self.skidy_full.seconds:
            skidy_time += f"; full call {fmt_seconds(self.skidy_full.seconds[0])}"
        checks = []
        for name, peer in (("mech", self.mechanics), ("skidy", self.skidy), ("skidy raw", self.skidy_raw)):
            verdict = compare(self.ours, peer)
            if verdict != "—":
                checks.append(f"{name} {verdict}")
        return [
            self.label,
            fmt_time(self.ours),
            fmt_ops(self.ours),
            fmt_mib(self.ours.maxrss_kib),
            fmt_time(self.mechanics),
            fmt_ops(self.mechanics),
            fmt_ratio(self.mechanics, self.ours),
            skidy_time,
            fmt_ops(self.skidy),
            fmt_ratio(self.skidy, self.ours),
            fmt_time(self.skidy_raw),
            fmt_ops(self.skidy_raw),
            "; ".join(checks) or "—",
        ]


HEADER = [
    "measurement",
    "chaindyn",
    "chaindyn ops",
    "chaindyn peak RSS",
    "sympy.mechanics + trigsimp",
    "mechanics ops",
    "mechanics / chaindyn",
    "skidy (simplify)",
    "skidy ops",
    "skidy / chaindyn",
    "skidy (no simplify)",
    "skidy ops (no simplify)",
    "checked",
]


def markdown_table(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "|".join("---" for _ in HEADER) + "|"]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def machine() -> dict[str, str]:
    """Machine, versions, date and the state of the repository."""
    import sympy

    import chaindyn_cli

    cpu = cpu_model()
    try:
        commit = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True, text=True, timeout=30
        ).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        commit = "unknown"
    return {
        "date": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
        "platform": platform.platform(),
        "cpus": str(os.cpu_count()),
        "cpu": cpu,
        "python": platform.python_version(),
        "sympy": sympy.__version__,
        "chaindyn": f"{chaindyn_cli.__version__} (git {commit or 'unknown'})",
    }


def load() -> str:
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


# ---------------------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats (3 small, 1 big chain): a smoke run")
    parser.add_argument("--repeats", type=int, default=None, help="runs per measurement (default 5; --quick 3)")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per peer run (default 300)")
    parser.add_argument("--skip-skidy", action="store_true", help="leave skidy out")
    parser.add_argument("--skip-regenerate", action="store_true", help="leave `chaindyn regenerate` out")
    parser.add_argument("--out", type=Path, default=RESULTS, help=f"results file (default {RESULTS.relative_to(ROOT)})")
    parser.add_argument("--only", nargs="*", default=None, help="only these chain keys (for development)")
    parser.add_argument("--worker", choices=("chaindyn", "mechanics"), help=argparse.SUPPRESS)
    parser.add_argument("--chain", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--point", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--budget", type=float, default=0.0, help=argparse.SUPPRESS)
    parser.add_argument("--no-check", action="store_true", help=argparse.SUPPRESS)
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    if args.worker:
        chain, point = json.loads(args.chain.read_text()), json.loads(args.point.read_text())
        worker = worker_chaindyn if args.worker == "chaindyn" else worker_mechanics
        worker(chain, point, repeats, args.budget, not args.no_check)
        return 0

    # chaindyn: keep repeating while the runs so far fit the budget (a 100 s chain gets about 3 runs)
    budget = 20.0 if args.quick else 360.0
    info = machine()
    load_start = load()
    started = time.perf_counter()

    skidy_py: Path | None = None
    skidy_status = "skipped (--skip-skidy)"
    if not args.skip_skidy:
        skidy_py, skidy_status = skidy_python()
        if skidy_py is not None:
            versions = skidy_status.split()
            skidy_status = f"skidy {versions[0]} (its venv's sympy {versions[1]})"

    def progress(text: str) -> None:
        print(f"[{time.perf_counter() - started:7.1f} s] {text}", file=sys.stderr, flush=True)

    rows: list[Row] = []
    chaindyn_results: dict[str, Measured] = {}
    wanted = set(args.only) if args.only else None
    with tempfile.TemporaryDirectory(prefix="chaindyn-bench-", dir="/tmp") as tmp_name:
        tmp = Path(tmp_name)
        for case in (*CASES, *GROWTH):
            if wanted is not None and case.key not in wanted:
                continue
            if case.key in chaindyn_results:  # the growth's 6-link chain is the mixed6i chain
                rows.append(Row(case.label, chaindyn_results[case.key]))
                continue
            progress(f"{case.key}: chaindyn")
            ours = chaindyn_results[case.key] = measure_chaindyn(case, tmp, repeats, budget)
            row = Row(case.label, ours)
            if case.peers:
                progress(f"{case.key}: sympy.physics.mechanics")
                row.mechanics = measure_mechanics(case, tmp, repeats, args.timeout)
                if skidy_py is None:
                    status = "skipped" if args.skip_skidy else "not available"
                    row.skidy = row.skidy_raw = Measured(status=status, detail="" if args.skip_skidy else skidy_status)
                else:
                    progress(f"{case.key}: skidy, simplify")
                    row.skidy = measure_skidy(case, tmp, skidy_py, repeats, args.timeout, simplify=True)
                    if case.key in SMALL_CASES:
                        progress(f"{case.key}: skidy, simplify, full call with regressor")
                        row.skidy_full = measure_skidy(
                            case, tmp, skidy_py, 1, args.timeout, simplify=True, regressor=True
                        )
                    progress(f"{case.key}: skidy, no simplify")
                    row.skidy_raw = measure_skidy(case, tmp, skidy_py, repeats, args.timeout, simplify=False)
            rows.append(row)

    table = [row.cells() for row in rows]
    big = chaindyn_results.get("mixed6i")
    if big is not None:
        memory = f"{fmt_mib(big.maxrss_kib)} (after imports, before derive: {fmt_mib(big.baseline_rss_kib)})"
        table.append(["peak RSS, chaindyn, mixed 6 links + inertia", memory, *["—"] * (len(HEADER) - 2)])

    if not args.skip_regenerate:
        for jobs in (1, 2):
            progress(f"regenerate --jobs {jobs}")
            regen = measure_regenerate(jobs, 1 if args.quick else min(repeats, 3))
            for kind, times in (("cold", regen.cold), ("warm", regen.warm)):
                if regen.status != "ok":
                    cell = f"{regen.status}: {regen.detail}"
                else:
                    cell = f"{fmt_seconds(statistics.median(times))} (n={len(times)}, {regen.files} files)"
                table.append([f"`chaindyn regenerate`, {kind}, --jobs {jobs}", cell, *["—"] * (len(HEADER) - 2)])

    document = render(info, load_start, load(), args, repeats, skidy_status, markdown_table(table))
    print(document)
    args.out.write_text(document + kept_codegen_section(args.out))
    progress(f"wrote {args.out}")
    return 0


def kept_codegen_section(path: Path) -> str:
    """bench/corners.py's and bench/codegen.py's sections of the results file, which this script's run
    leaves as they are."""
    if not path.exists():
        return ""
    text = path.read_text()
    kept = [
        found.group(0)
        for marker in ("corners", "codegen")
        if (found := re.search(rf"<!-- {marker}: begin.*?<!-- {marker}: end -->\n?", text, re.S))
    ]
    return "".join("\n" + section for section in kept)


def render(
    info: dict[str, str],
    load_start: str,
    load_end: str,
    args: argparse.Namespace,
    repeats: int,
    skidy_status: str,
    table: str,
) -> str:
    """The results document: header, the table, and what each column means."""
    command = "python bench/run.py " + " ".join(a for a in sys.argv[1:])
    kind = "QUICK RUN (smoke test, not final numbers)" if args.quick else "full run"
    return f"""# chaindyn benchmark results

{kind}, {info["date"]}: `{command.strip()}`

- machine: {info["platform"]}, {info["cpus"]} CPUs, {info["cpu"]}; load average (1/5/15 min) at start
  {load_start}, at end {load_end} (other work may share the machine)
- versions: Python {info["python"]}, sympy {info["sympy"]}, chaindyn {info["chaindyn"]}; peer skidy: {skidy_status}
- repeats: up to {repeats} per measurement; peer timeout {args.timeout:g} s per run. chaindyn: one worker process
  (PYTHONHASHSEED=0) repeating `derive` until the runs so far exceed {20 if args.quick else 360} s. A peer: one
  fresh process per run with PYTHONHASHSEED = 0, 1, 2, ..., because sympy's simplification takes very different
  times with different hash seeds (set iteration order); no further run after a timeout or once the runs so far
  exceed half the timeout.

{table}

Notes
- Times are medians over n runs of the derivation alone, measured inside a worker process (no interpreter
  start-up) with sympy's cache cleared before each run. chaindyn: `derive(spec)`. sympy.mechanics: build frames
  (`orient_axis`: T(relation), then Rz(theta)), points, `Particle`s (or `RigidBody`s with `inertia(frame, Ixx,
  Iyy, Izz)` when inertia is on), potential energy with symbolic g_x, g_y, g_z, `Lagrangian`,
  `LagrangesMethod(L, q).form_lagranges_equations()`, then `trigsimp` of the mass matrix and of the forcing
  vector, all timed together. "> T s (timeout)": the peer was killed at the timeout (a killed run counts as
  infinitely long in the median); the ratio is then a lower bound. trigsimp's time is erratic: for the 4-link
  serial chain, the mechanics derivation took 40 s, 107 s and more than 200 s with PYTHONHASHSEED 1, 2 and 3, so
  a peer's time need not grow monotonically with the chain; chaindyn's time does not depend on the seed.
- Op counts are `sympy.count_ops`. chaindyn: M, G_x, G_y, G_z, C, B (`operation_count`, grouped constants a_k
  counted once). sympy.mechanics: trigsimp'd mass matrix + forcing vector (gravity with symbolic g and the
  velocity terms; q, q' replaced by plain symbols first). skidy: M, C (its n x n Coriolis matrix, linear in the
  rates) and Qgrav. The same information in each case: tau = M qdd + B [qd_j qd_k] + C [qd^2] + G g
  = M qdd - forcing = M qdd + C_skidy qd + Qgrav.
- skidy: `SymbolicKinDyn(config_representation="body_fixed")` with B_i = (T(relation), [L_parent, 0, 0]),
  X_i = [0, 0, 1, 0, 0, 0], `mass_matrix_mixed_data(m, diag(I) or 0, [Lcog, 0, 0], "com")`, parent/support/child
  lists for the branched chain, then `closed_form_inv_dyn_body_fixed(simplify=..., parallel=False)` in its own
  virtual environment (bench/.venv-skidy). skidy also builds a regressor matrix for parameter identification
  whenever the parameters are symbolic; it is not part of the equations of motion, so the timed runs skip it
  (skidy's own switch: a Float in the parameter vector). "full call" is one run of the unmodified call, regressor
  included, for the 3-link chains. parallel=False keeps skidy on one core, like the other two.
- checked: the peer's M, and tau for random q, qd, qdd and g, agree with chaindyn's (`expanded`, i.e. with the
  a_k substituted) to a relative {CHECK_TOLERANCE:g} at a random point (seed {POINT_SEED}); "n/a": the peer gave
  no expressions to check (timeout).
- Peak RSS: `ru_maxrss` of the worker process after its first run, which includes the interpreter and sympy.
- The chains of the published documents use point masses and all three G vectors here; "serial N links" are
  point-mass chains.
- `chaindyn regenerate`: wall time of `python -m chaindyn_cli regenerate --specs specs --out TMP --jobs N
  --quiet` as a new process, cold (fresh output folder, empty cache via --cache and CHAINDYN_CACHE_DIR) and warm
  (the same command again, nothing changed).
"""


if __name__ == "__main__":
    sys.exit(main())
