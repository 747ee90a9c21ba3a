"""No slow corners (issue 14): derive() of a seeded sample of 6-link chains over every spec option, the issue's two
chains and four imported robots, before and after, in the same run.

Run from the repository root:

    python bench/corners.py                      # before (git main) and after (this tree); writes bench/CORNERS.md
    python bench/corners.py --baseline none --out /tmp/c.md           # this tree only
    python bench/corners.py --before bench/corners.json               # reuse the saved before numbers
    python bench/corners.py --only r07 issue-cog05 panda --repeats 1  # a few specs
    python bench/corners.py --show r07                                # print a sample spec

Every run of derive() is a fresh worker process (this script with --worker; PYTHONHASHSEED=0) that imports the
code under test from its own folder (the baseline is `git archive` of --baseline into a temporary folder),
clears sympy's cache, and reports wall time, CPU time (time.process_time: this machine is shared and noisy),
peak RSS (ru_maxrss) before and after derive, Derivation.operation_count() and a digest of the derivation
(srepr of every matrix and constant), so that before and after are seen to give the same result. Runs of the
two trees are interleaved (before, after, before, ...); the median of the repeats is quoted.

The robots come from `example-robot-data` (PyPI) through chaindyn's own URDF importer; where that package is
absent they are skipped with a note.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import hashlib
import json
import os
import platform
import random
import re
import resource
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from cpu import cpu_model

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
RESULTS_MD = BENCH / "CORNERS.md"
RESULTS_JSON = BENCH / "corners.json"
SEED = 14
SAMPLE_SIZE = 32
RELATIONS = ("par", "perp", "perpz")
MIXED = ("perp", "par", "perpz", "perp", "par")  # links 2..6 of the README's and the issue's 6-link chains
BAR_EACH, BAR_MEDIAN, BAR_ROBOT, BAR_RSS_MIB = 30.0, 10.0, 60.0, 1024


# ---------------------------------------------------------------------------------------------------
# The sample
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Sample:
    name: str
    group: str  # "random", "issue", "robot"
    about: str
    text: str  # the spec's YAML


def _fraction_text(value: Fraction) -> str:
    """A cog fraction as the spec reads it (a decimal: 0.25)."""
    return str(value.numerator) if value.denominator == 1 else str(value.numerator / value.denominator)


def _decimal(rng: random.Random, low: float, high: float) -> str:
    """A number with 12 decimals, as the URDF importer writes them."""
    return f"{rng.uniform(low, high):.12f}"


def random_sample(seed: int = SEED, count: int = SAMPLE_SIZE) -> list[Sample]:
    """count random 6-link specs. Every option is covered by cycling through its values (so that each appears
    several times) while the rest is drawn at random: serial chains and trees, every relation, cog 0 and
    fractions, per-link cog overrides, inertia 0 / 1 / full, every gravity choice; every fourth spec also has
    the newer options (offsets, zero angles, reversed axes, at:, COG vectors, values: with 12-decimal numbers)."""
    rng = random.Random(seed)
    gravities = ("g_x", "g_y", "g_z", "all")
    cogs = (Fraction(0), Fraction(1, 2), Fraction(0), Fraction(1), Fraction(1, 4), Fraction(3, 5))
    samples = []
    for k in range(count):
        extended = k % 4 == 3
        tree = k % 8 == 7 if extended else k % 2 == 1
        parents = [0] + [i - 1 for i in range(2, 7)]
        if tree:
            while parents == [0, 1, 2, 3, 4, 5]:
                parents = [0] + [rng.randint(1, i - 1) for i in range(2, 7)]
        relations = [None] + [rng.choice(RELATIONS) for _ in range(5)]
        if extended and k % 8 == 7:
            relations[0] = rng.choice(("perp", "perpz"))
        cog = "vector" if extended and k % 8 == 3 else cogs[k % len(cogs)]
        inertia: int | str = ("full" if k % 8 == 7 else 1) if extended else (k // 2) % 2
        gravity = gravities[k % 4] if not extended else gravities[(k // 4) % 4]
        lines = [f"name: r{k + 1:02d}", f"title: random {k + 1}", "links:"]
        about = ["tree " + "".join(map(str, parents)) if tree else "serial"]
        about.append(" ".join(r or "-" for r in relations))
        about.append(f"cog {cog if cog == 'vector' else _fraction_text(cog)}")
        overrides = []
        value_names: list[str] = []
        for i in range(1, 7):
            entries = []
            if relations[i - 1]:
                entries.append(f"relation: {relations[i - 1]}")
            if tree and i > 1:
                entries.append(f"parent: {parents[i - 1]}")
            vector_cog = extended and cog != "vector" and rng.random() < 0.4
            if k % 3 == 2 and rng.random() < 0.4 and not vector_cog:  # a per-link override of the top-level cog
                override = rng.choice((Fraction(0), Fraction(1, 2), Fraction(1), Fraction(1, 4)))
                if override != cog:
                    entries.append(f"cog: {_fraction_text(override)}")
                    overrides.append(f"{i}:{_fraction_text(override)}")
            if extended:
                choice = rng.random()
                if choice < 0.3:
                    entries.append("offset: d")
                    value_names.append(f"d_{i}")
                elif choice < 0.5:
                    entries.append(f"offset: {_decimal(rng, -0.2, 0.2)}")
                entries.append(f"zero: {rng.choice((0, 90, 180, 270, 90, 30))}")
                if rng.random() < 0.3:
                    entries.append("axis: -1")
                if i > 1 and rng.random() < 0.2:
                    entries.append(f"at: [ax{i}, {_decimal(rng, -0.1, 0.1)}, 0]")
                if vector_cog:
                    entries.append(f"cog: [{_decimal(rng, -0.1, 0.1)}, ycog{i}, {_decimal(rng, -0.1, 0.1)}]")
                    overrides.append(f"{i}:vector")
            lines.append("  - {" + ", ".join(entries) + "}")
        if overrides:
            about.append("link cogs " + " ".join(overrides))
        lines.append(f"cog: {cog if cog == 'vector' else _fraction_text(cog)}")
        lines.append(f"inertia: {inertia}")
        lines.append(f"gravity: {gravity}")
        about += [f"inertia {inertia}", gravity]
        if extended:
            about.append("offsets/zero/axis/at/values")
            numbers = {f"L_{i}": _decimal(rng, 0.05, 0.5) for i in range(1, 7) if rng.random() < 0.6}
            numbers.update({f"m_{i}": _decimal(rng, 0.2, 4.0) for i in range(1, 7) if rng.random() < 0.5})
            numbers.update({name: _decimal(rng, -0.2, 0.2) for name in value_names if rng.random() < 0.5})
            lines.append("values:")
            lines += [f"  {name}: {number}" for name, number in numbers.items()]
        samples.append(Sample(f"r{k + 1:02d}", "random", ", ".join(about), "\n".join(lines) + "\n"))
    return samples


def issue_chains() -> list[Sample]:
    """The two chains issue 14 names: 6 links of mixed relations with cog 0.5, without and with inertia."""
    links = "links:\n  - {}\n" + "".join(f"  - {{relation: {r}}}\n" for r in MIXED)
    relations = " ".join(MIXED)
    return [
        Sample(
            "issue-cog05", "issue", f"serial {relations}, cog 1/2, inertia 0", f"name: issue-cog05\n{links}cog: 0.5\n"
        ),
        Sample(
            "issue-cog05-inertia",
            "issue",
            f"serial {relations}, cog 1/2, inertia 1",
            f"name: issue-cog05-inertia\n{links}cog: 0.5\ninertia: 1\n",
        ),
        Sample(
            "mixed6i", "issue", f"serial {relations}, cog 0, inertia 1 (README)", f"name: mixed6i\n{links}inertia: 1\n"
        ),
    ]


ROBOTS: tuple[tuple[str, str, str | None], ...] = (
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    ("so101", "so_arm_description/urdf/so101.urdf", None),
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand"),
    ("z1", "z1_description/urdf/z1.urdf", None),
)


def robots_folder() -> Path | None:
    """example-robot-data's robots/ folder (under the cmeel prefix in site-packages), if installed."""
    for entry in sys.path:
        folder = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    return None


def robot_samples() -> tuple[list[Sample], str]:
    """The imported robots, and a note (empty, or why they are missing)."""
    folder = robots_folder()
    if folder is None:
        return [], "example-robot-data is not installed (`pip install example-robot-data`): robots skipped"
    sys.path.insert(0, str(ROOT))
    from chaindyn_cli.model.urdf import import_urdf

    samples = []
    for name, path, tip in ROBOTS:
        imported = import_urdf(folder / path, tip=tip, name=name)
        about = f"{path.split('/')[-1]}{f' to {tip}' if tip else ''}, {len(imported.joints)} joints, numbers"
        samples.append(Sample(name, "robot", about, imported.text))
    return samples, ""


# ---------------------------------------------------------------------------------------------------
# Worker: one derive() in a fresh process
# ---------------------------------------------------------------------------------------------------


def worker(code: Path, spec_file: Path) -> None:
    # An editable install's finder answers for chaindyn_cli's submodules wherever chaindyn_cli itself came
    # from, so without this the baseline's package ran this tree's engine (and before equalled after).
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sys.path.insert(0, str(code))
    import sympy as sp
    from sympy.core.cache import clear_cache

    import chaindyn_cli

    try:
        from chaindyn_cli.engine.derivation import derive
        from chaindyn_cli.model.spec import load_spec
    except ImportError:  # a baseline from before the package was grouped by stage
        from chaindyn_cli.derivation import derive  # type: ignore[no-redef]
        from chaindyn_cli.spec import load_spec  # type: ignore[no-redef]

    for module in (chaindyn_cli, sys.modules[derive.__module__], sys.modules[load_spec.__module__]):
        if not Path(module.__file__ or "").resolve().is_relative_to(code.resolve()):
            raise SystemExit(f"imported {module.__file__}, not the code under {code}")
    spec = load_spec(spec_file)
    clear_cache()
    gc.collect()
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    wall, cpu = time.perf_counter(), time.process_time()
    derivation = derive(spec)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    digest = hashlib.sha256()
    for name in sorted(derivation.matrices):
        digest.update(f"{name}={sp.srepr(derivation.matrices[name])}\n".encode())
    for symbol, definition in derivation.constants:
        digest.update(f"{symbol}={sp.srepr(definition)}\n".encode())
    result = {
        "wall": wall,
        "cpu": cpu,
        "rss_kib": rss,
        "rss_before_kib": rss_before,
        "ops": derivation.operation_count(),
        "digest": digest.hexdigest()[:16],
    }
    print(json.dumps(result), flush=True)


def run_once(code: Path, spec_file: Path, timeout: float) -> dict[str, Any]:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(code), str(spec_file)]
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=tempfile.gettempdir())
    except subprocess.TimeoutExpired:
        return {"error": f"> {timeout:.0f} s (killed)"}
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        return {"error": (lines[-1] if lines else f"exit {done.returncode}")[:200]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    good = [r for r in runs if "error" not in r]
    if not good:
        return {"error": runs[0]["error"] if runs else "no run", "runs": runs}
    digests = sorted({r["digest"] for r in good})
    return {
        "wall": statistics.median(r["wall"] for r in good),
        "cpu": statistics.median(r["cpu"] for r in good),
        "rss_mib": max(r["rss_kib"] for r in good) / 1024,
        "rss_before_mib": max(r["rss_before_kib"] for r in good) / 1024,
        "ops": good[0]["ops"],
        "digest": digests[0] if len(digests) == 1 else "varies: " + " ".join(digests),
        "n": len(good),
        "runs": runs,
    }


def baseline_tree(rev: str, folder: Path) -> str:
    """`git archive` of rev's package into folder; the commit it names."""
    commit = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, capture_output=True, text=True, check=True)
    archive = folder / "base.tar"
    with archive.open("wb") as out:
        subprocess.run(["git", "archive", rev, "chaindyn_cli", "templates"], cwd=ROOT, stdout=out, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    return commit.stdout.strip()


# ---------------------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------------------


def percentile90(values: Sequence[float]) -> float:
    return statistics.quantiles(values, n=10, method="inclusive")[8] if len(values) > 1 else values[0]


def fmt_s(value: float | None) -> str:
    if value is None:
        return "n/a"
    return f"{value:.3g} s" if value < 100 else f"{value:.0f} s"


def cell(result: dict[str, Any] | None, key: str) -> str:
    if not result:
        return "—"
    if "error" in result:
        error = result["error"]
        if "unknown key" in error or "must be" in error:
            return "n/a (options the tree cannot read)"
        return f"failed: {error[:80]}"
    return fmt_s(result[key])


def distribution(results: dict[str, dict[str, Any]], names: list[str], key: str) -> tuple[str, str, str, str]:
    values = [(results[n][key], n) for n in names if n in results and "error" not in results[n]]
    if not values:
        return "n/a", "n/a", "n/a", "no run succeeded (options the tree cannot read)"
    times = [v for v, _ in values]
    top, top_name = max(values)
    missing = f" ({len(values)} of {len(names)}: the tree cannot read the others)" if len(values) < len(names) else ""
    return fmt_s(statistics.median(times)), fmt_s(percentile90(times)), fmt_s(top), top_name + missing


def machine() -> str:
    cpu = cpu_model()
    import sympy

    python = f"Python {platform.python_version()}, sympy {sympy.__version__}"
    return f"{platform.platform()}, {os.cpu_count()} CPUs, {cpu}; {python}"


def git_describe() -> str:
    done = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True, text=True)
    return done.stdout.strip() or "unknown"


def sample_groups(data: dict[str, Any], samples: list[Sample]) -> dict[str, list[str]]:
    """The names measured after, by group (random sample, the issue's chains, robots)."""
    after = data["after"]
    return {g: [s.name for s in samples if s.group == g and s.name in after] for g in ("random", "issue", "robot")}


def distribution_table(data: dict[str, Any], groups: dict[str, list[str]]) -> list[str]:
    """Median, 90th percentile and max, wall and CPU, per group and tree (and after over the specs before
    read, where it could not read them all)."""
    before, after = data["before"], data["after"]
    rows = [["specs", "tree", "median wall", "p90 wall", "max wall", "slowest", "median CPU", "p90 CPU", "max CPU"]]
    for group, label in (
        ("random", f"random sample ({len(groups['random'])} specs, seed {SEED})"),
        ("issue", "issue 14's chains"),
        ("robot", "imported robots"),
    ):
        names = groups[group]
        if not names:
            continue
        both = [n for n in names if n in before and "error" not in before[n]]
        trees = [("before", before, names), ("after", after, names)]
        if before and 0 < len(both) < len(names):  # the same specs as before, for a like-for-like distribution
            trees.append((f"after, the {len(both)} specs before read", after, both))
        for tree, results, chosen in trees:
            if not results:
                continue
            w = distribution(results, chosen, "wall")
            c = distribution(results, chosen, "cpu")
            rows.append([label, tree, w[0], w[1], w[2], w[3], c[0], c[1], c[2]])
    return table(rows)


def render(data: dict[str, Any], samples: list[Sample]) -> str:
    before, after = data["before"], data["after"]
    groups = sample_groups(data, samples)
    out = [
        "# No slow corners: derive() over every option (`python bench/corners.py`)",
        "",
        f"{data['when']}, {data['seconds']:.0f} s: `{data['command']}`",
        "",
        f"- machine: {data['machine']}; load average at start {data['load_start']}, at end {data['load_end']}"
        " (shared: other sessions run their tests here, so CPU time is quoted next to wall time)",
        f"- before: {data['before_label']}; after: {data['after_label']}",
        f"- {data['repeats']} runs per spec and tree, each a fresh process (PYTHONHASHSEED=0, sympy cache cleared), "
        "before and after interleaved; medians quoted. Peak RSS: ru_maxrss of the worker after derive (the "
        f"interpreter with sympy and chaindyn imported: about {data.get('rss_floor', 0):.0f} MiB before derive).",
        "- ops: `Derivation.operation_count()` (count_ops of the published matrices, grouped constants once); "
        "same result: the digest (srepr of every matrix and constant) of after equals before's.",
    ]
    if data.get("robot_note"):
        out.append(f"- {data['robot_note']}")
    out += ["", "## Distribution", ""]
    out += distribution_table(data, groups)
    out += ["", "## Every spec", ""]
    rows = [
        [
            "spec",
            "options",
            "before wall / CPU",
            "after wall / CPU",
            "speed-up (CPU)",
            "peak RSS after",
            "ops before",
            "ops after",
            "same result",
        ]
    ]
    for s in samples:
        if s.name not in after:
            continue
        b, a = before.get(s.name), after[s.name]
        ok_b, ok_a = bool(b) and "error" not in b, "error" not in a
        speed = f"{b['cpu'] / a['cpu']:.1f}x" if ok_b and ok_a else "—"
        same = ("yes" if b["digest"] == a["digest"] else "**no**") if ok_b and ok_a else "—"
        rows.append(
            [
                s.name,
                s.about,
                f"{cell(b, 'wall')} / {cell(b, 'cpu')}",
                f"{cell(a, 'wall')} / {cell(a, 'cpu')}",
                speed,
                f"{a['rss_mib']:.0f} MiB" if ok_a else "—",
                f"{b['ops']:,}" if ok_b else "—",
                f"{a['ops']:,}" if ok_a else "—",
                same,
            ]
        )
    out += table(rows)
    out += ["", "## Bars", ""]
    out += bars(data, groups)
    return "\n".join(out) + "\n"


def table(rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])] + [
        "| " + " | ".join(r) + " |" for r in rows[1:]
    ]


def bars(data: dict[str, Any], groups: dict[str, list[str]]) -> list[str]:
    after, before = data["after"], data["before"]
    lines = []
    sample = [after[n] for n in groups["random"] + groups["issue"]]
    ok = [r for r in sample if "error" not in r]
    if ok and len(ok) == len(sample):
        worst = max(r["wall"] for r in ok)
        median = statistics.median(r["wall"] for r in ok)
        worst_cpu = max(r["cpu"] for r in ok)
        lines.append(
            f"- every sample spec (random and issue) < {BAR_EACH:.0f} s: max {fmt_s(worst)} wall, "
            f"{fmt_s(worst_cpu)} CPU: {'met' if worst < BAR_EACH else '**not met**'}"
        )
        lines.append(
            f"- median < {BAR_MEDIAN:.0f} s: {fmt_s(median)}: {'met' if median < BAR_MEDIAN else '**not met**'}"
        )
    everything = [r for r in after.values() if "error" not in r]
    if everything:
        top = max(r["rss_mib"] for r in everything)
        lines.append(f"- peak RSS < 1 GiB: max {top:.0f} MiB: {'met' if top < BAR_RSS_MIB else '**not met**'}")
    robots = [after[n] for n in groups["robot"]]
    if robots and all("error" not in r for r in robots):
        worst = max(r["wall"] for r in robots)
        lines.append(
            f"- every robot < {BAR_ROBOT:.0f} s: max {fmt_s(worst)} wall, "
            f"{fmt_s(max(r['cpu'] for r in robots))} CPU: {'met' if worst < BAR_ROBOT else '**not met**'}"
        )
    higher = [
        n
        for n, a in after.items()
        if n in before and "error" not in a and "error" not in before[n] and a["ops"] > before[n]["ops"]
    ]
    compared = [n for n, a in after.items() if n in before and "error" not in a and "error" not in before[n]]
    if compared:
        lines.append(
            f"- operation counts never higher than before: {len(compared) - len(higher)} of {len(compared)} "
            f"specs{'' if not higher else ' (higher: ' + ', '.join(higher) + ')'}"
        )
        differ = [n for n in compared if after[n]["digest"] != before[n]["digest"]]
        lines.append(
            f"- same derivation as before (digest): {len(compared) - len(differ)} of {len(compared)}"
            f"{'' if not differ else ' (differs: ' + ', '.join(differ) + ')'}"
        )
    return lines


# ---------------------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worker", nargs=2, metavar=("CODE", "SPEC"), help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=3, help="runs per spec and tree (default 3)")
    parser.add_argument("--baseline", default="main", help="git revision of the before tree, or none (default main)")
    parser.add_argument("--before", type=Path, help="take the before numbers from this JSON (an earlier run's)")
    parser.add_argument("--only", nargs="+", help="only these specs (names as in the table)")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per run before it is killed")
    parser.add_argument("--out", type=Path, default=RESULTS_MD, help="Markdown results (default bench/CORNERS.md)")
    parser.add_argument("--json", type=Path, default=RESULTS_JSON, help="raw results (default bench/corners.json)")
    parser.add_argument("--before-only", action="store_true", help="measure only the before tree (to save it)")
    parser.add_argument("--show", metavar="NAME", help="print the spec NAME and exit")
    parser.add_argument("--report-only", action="store_true", help="write the reports again from --json")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker:
        worker(Path(args.worker[0]), Path(args.worker[1]))
        return 0
    robots, robot_note = robot_samples()
    samples = random_sample() + issue_chains() + robots
    if args.show:
        found = [s for s in samples if s.name == args.show]
        if not found:
            print(f"no spec {args.show}; there are {', '.join(s.name for s in samples)}", file=sys.stderr)
            return 2
        print(found[0].text, end="")
        return 0
    if args.only:
        unknown = set(args.only) - {s.name for s in samples}
        if unknown:
            print(f"unknown specs: {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        samples = [s for s in samples if s.name in args.only]
    if args.report_only:  # the tables again from the saved run
        data = json.loads(args.json.read_text())
        write_reports(args, data, samples)
        return 0
    start = time.time()
    load_start = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    saved_before = json.loads(args.before.read_text())["before"] if args.before else {}
    with tempfile.TemporaryDirectory(prefix="chaindyn-corners-") as tmp_name:
        tmp = Path(tmp_name)
        trees = {"after": ROOT}
        before_label = "none"
        if args.before:
            before_label = f"saved in {args.before} ({json.loads(args.before.read_text())['before_label']})"
        elif args.baseline != "none":
            (tmp / "base").mkdir()
            commit = baseline_tree(args.baseline, tmp / "base")
            trees["before"] = tmp / "base"
            before_label = f"`{args.baseline}` (git {commit})"
            if args.before_only:
                del trees["after"]
        results: dict[str, dict[str, Any]] = {"before": {}, "after": {}}
        for s in samples:
            spec_file = tmp / f"{s.name}.yaml"
            spec_file.write_text(s.text)
            runs: dict[str, list[dict[str, Any]]] = {tree: [] for tree in trees}
            for _ in range(args.repeats):
                for tree, code in trees.items():
                    if runs[tree] and "error" in runs[tree][-1]:
                        continue  # a killed or failed run is not repeated
                    runs[tree].append(run_once(code, spec_file, args.timeout))
            for tree in trees:
                results[tree][s.name] = summarise(runs[tree])
            if args.before and s.name in saved_before:
                results["before"][s.name] = saved_before[s.name]
            line = [s.name]
            for tree in ("before", "after"):
                r = results[tree].get(s.name)
                if r:
                    line.append(
                        f"{tree} {cell(r, 'wall')} wall {cell(r, 'cpu')} CPU"
                        + (f" {r['ops']:,} ops {r['rss_mib']:.0f} MiB" if "error" not in r else "")
                    )
            print("  ".join(line), flush=True)
    floor = [r["rss_before_mib"] for r in results["after"].values() if "error" not in r]
    data = {
        "when": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
        "seconds": time.time() - start,
        "command": "python bench/corners.py"
        + ("" if argv is None and len(sys.argv) == 1 else " " + " ".join(argv or sys.argv[1:])),
        "machine": machine(),
        "load_start": load_start,
        "load_end": " / ".join(f"{x:.2f}" for x in os.getloadavg()),
        "before_label": before_label,
        "after_label": f"this tree (git {git_describe()})",
        "repeats": args.repeats,
        "robot_note": robot_note,
        "rss_floor": statistics.median(floor) if floor else 0,
        **results,
    }
    args.json.write_text(json.dumps(data, indent=1) + "\n")
    write_reports(args, data, samples)
    print(f"wrote {args.out} and {args.json}")
    return 0


SUMMARY_BEGIN, SUMMARY_END = "<!-- corners: begin (bench/corners.py writes this section) -->", "<!-- corners: end -->"


def write_reports(args: argparse.Namespace, data: dict[str, Any], samples: list[Sample]) -> None:
    """The full report to --out; with the default --out also its distribution and bars into bench/RESULTS.md
    (between markers that bench/run.py keeps)."""
    args.out.write_text(render(data, samples))
    if args.out != RESULTS_MD:
        return
    groups = sample_groups(data, samples)
    section = "\n".join(
        [
            SUMMARY_BEGIN,
            "## No slow corners (issue 14; details in bench/CORNERS.md)",
            "",
            f"{data['when']}, {data['seconds']:.0f} s: `{data['command']}`",
            "",
            *distribution_table(data, groups),
            "",
            *bars(data, groups),
            SUMMARY_END,
            "",
        ]
    )
    results = BENCH / "RESULTS.md"
    text = results.read_text() if results.exists() else ""
    pattern = re.compile(re.escape(SUMMARY_BEGIN) + r".*?" + re.escape(SUMMARY_END) + r"\n?", re.S)
    text = pattern.sub(lambda _: section, text) if pattern.search(text) else text.rstrip("\n") + "\n\n" + section
    results.write_text(text)


if __name__ == "__main__":
    sys.exit(main())
