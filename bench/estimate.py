"""Calibrate chaindyn's time estimate (chaindyn_cli/model/budget.py) by measuring: derive + render a seeded sample.

Each spec is built in a fresh process (PYTHONHASHSEED=0) with `pipeline.build_chain`, the work `derive` and
`regenerate` do per chain; the wall time and peak RSS are recorded with the estimate's features, and a
least-squares fit of log(seconds) on the features is printed next to the current constants.

    python bench/estimate.py          # measure the sample (2-6 links, about 2 minutes), write bench/ESTIMATE.md
    python bench/estimate.py --count 12 --seed 11 --sizes 7,8 --prefix l --out /tmp/large.md \
        --measurements bench/estimate-measurements-large.json            # 7 and 8 links, mostly trees (3 min)
    python bench/estimate.py --count 10 --seed 12 --sizes 7,8 --prefix m --branching 0.05 --out /tmp/serial.md \
        --measurements bench/estimate-measurements-serial.json           # 7 and 8 links, mostly serial (6 min)
    python bench/estimate.py --report-only --also bench/estimate-measurements-large.json \
        --also bench/estimate-measurements-serial.json                   # bench/ESTIMATE.md: table and fit of all
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from chaindyn_cli.model import budget  # noqa: E402
from chaindyn_cli.model.spec import parse_spec  # noqa: E402

WORKER = """
import json, resource, sys, time
from chaindyn_cli.model.spec import parse_spec
from chaindyn_cli.pipeline import build_chain
spec = parse_spec(sys.argv[1], "sample.yaml")
start = time.perf_counter()
build_chain(spec, ("tex", "org", "md", "json"), "01-Jan-2026 00:00:00")
seconds = time.perf_counter() - start
print(json.dumps({"seconds": seconds, "rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


#: Links per sample spec, drawn uniformly from this tuple (more of the big ones).
DEFAULT_SIZES = (2, 3, 4, 4, 5, 5, 5, 6, 6, 6)


def sample(
    count: int, seed: int, sizes: tuple[int, ...] = DEFAULT_SIZES, prefix: str = "s", branching: float = 0.25
) -> list[str]:
    """Spec texts: serial and trees (a link hangs off an earlier link than the last with probability
    `branching`), every relation, cog and inertia option; link counts drawn from sizes."""
    rng = random.Random(seed)
    texts = []
    for k in range(count):
        n = rng.choice(sizes)
        links = ["{}"]
        for i in range(2, n + 1):
            relation = rng.choice(("par", "perp", "perpz"))
            parent = rng.randint(1, i - 1) if rng.random() < branching else i - 1
            links.append(f"{{relation: {relation}, parent: {parent}}}")
        cog = rng.choice(("0", "0", "1/2", "1"))
        inertia = rng.choice((0, 1))
        texts.append(f"name: {prefix}{k}\nlinks: [{', '.join(links)}]\ncog: {cog}\ninertia: {inertia}\n")
    return texts


def _number(name: str, rng: random.Random) -> float:
    """A number for a parameter: products of inertia small beside the moments, so that every tensor is one a
    body can have (a spec refuses one that is not positive semi-definite)."""
    if name[:3] in ("Ixy", "Ixz", "Iyz"):
        return rng.uniform(-0.05, 0.05)
    return rng.uniform(0.2, 2.0) if name[:3] in ("Ixx", "Iyy", "Izz") else rng.uniform(0.01, 2.0)


def extended_sample(count: int, seed: int, sizes: tuple[int, ...], prefix: str = "x") -> list[str]:
    """Spec texts like imported robots': serial chains with offsets along the joint axes, zero angles, COGs
    anywhere, full inertia, and (half of them) numbers for every parameter, as `chaindyn import` writes."""
    from chaindyn_cli.model.linkage import linkage_from_spec

    rng = random.Random(seed)
    texts = []
    for k in range(count):
        n = rng.choice(sizes)
        links = []
        for i in range(1, n + 1):
            entries = [] if i == 1 else [f"relation: {rng.choice(('par', 'perp', 'perpz'))}"]
            if rng.random() < 0.5:
                entries.append("offset: d")
            if rng.random() < 0.4:
                entries.append(f"zero: {rng.choice((90, 180, 270))}")
            axes = [f"{a}cog{i}" if rng.random() < 0.6 else "0" for a in "xyz"]
            entries.append(f"cog: [{', '.join(axes)}]")
            links.append("{" + ", ".join(entries) + "}")
        text = f"name: {prefix}{k}\nlinks: [{', '.join(links)}]\ninertia: full\n"
        if rng.random() < 0.5:
            spec = parse_spec(text, "sample.yaml")
            names = [p.name for p in linkage_from_spec(spec).parameters]
            numbers = ", ".join(f"{name}: {_number(name, rng):.4g}" for name in names)
            text += f"values: {{{numbers}}}\n"
        texts.append(text)
    return texts


def measure(text: str, timeout: float) -> dict[str, float] | None:
    env = {**os.environ, "PYTHONHASHSEED": "0", "PYTHONPATH": str(REPO)}
    try:
        run = subprocess.run(
            [sys.executable, "-c", WORKER, text], capture_output=True, text=True, timeout=timeout, env=env, check=True
        )
    except subprocess.TimeoutExpired:
        return None
    return json.loads(run.stdout.strip().splitlines()[-1])


def _machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def fit(rows: list[tuple[list[float], float]]) -> list[float]:
    """Least squares of y on x (normal equations, Gauss-Jordan; a handful of features)."""
    k = len(rows[0][0])
    a = [[sum(x[i] * x[j] for x, _ in rows) for j in range(k)] + [sum(x[i] * y for x, y in rows)] for i in range(k)]
    for col in range(k):
        pivot = max(range(col, k), key=lambda r: abs(a[r][col]))
        a[col], a[pivot] = a[pivot], a[col]
        for r in range(k):
            if r != col and a[col][col]:
                factor = a[r][col] / a[col][col]
                a[r] = [v - factor * w for v, w in zip(a[r], a[col])]
    return [a[i][k] / a[i][i] if a[i][i] else 0.0 for i in range(k)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--count", type=int, default=40)
    parser.add_argument("--seed", type=int, default=9)
    parser.add_argument("--timeout", type=float, default=600)
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "ESTIMATE.md")
    parser.add_argument("--measurements", type=Path, default=REPO / "bench" / "estimate-measurements.json")
    parser.add_argument("--sizes", default=",".join(map(str, DEFAULT_SIZES)), help="Links per spec, drawn from these.")
    parser.add_argument("--branching", type=float, default=0.25, help="Chance that a link starts a branch.")
    parser.add_argument(
        "--extended", action="store_true", help="Imported-robot-like specs (offsets, zeros, COG vectors, full inertia)."
    )
    parser.add_argument("--prefix", default="s", help="Sample spec names: <prefix>0, <prefix>1, ...")
    parser.add_argument("--report-only", action="store_true", help="Do not measure: report the saved measurements.")
    parser.add_argument(
        "--also", type=Path, action="append", default=[], help="Further saved measurements to report and fit with."
    )
    args = parser.parse_args()
    if args.report_only:
        saved = json.loads(args.measurements.read_text(encoding="utf-8"))
    else:
        saved = {
            "count": args.count,
            "seed": args.seed,
            "sizes": args.sizes,
            "branching": args.branching,
            "prefix": args.prefix,
            "extended": args.extended,
            "machine": _machine(),
            "measurements": [],
        }
        sizes = tuple(int(n) for n in args.sizes.split(","))
        if args.extended:
            texts = extended_sample(args.count, args.seed, sizes, args.prefix)
        else:
            texts = sample(args.count, args.seed, sizes, args.prefix, args.branching)
        for text in texts:
            measured = measure(text, args.timeout)
            saved["measurements"].append({"spec": text, "measured": measured, "date": time.strftime("%Y-%m-%d")})
            spec = parse_spec(text, "sample.yaml")
            shown = f"{measured['seconds']:8.2f} s" if measured else "  timeout"
            print(f"{spec.name:>4} {budget.describe(spec):<44} {shown}", flush=True)
        args.measurements.write_text(json.dumps(saved, indent=1) + "\n", encoding="utf-8")
    samples = [(args.measurements, saved)]
    samples += [(path, json.loads(path.read_text(encoding="utf-8"))) for path in args.also]
    args.out.write_text(report(samples, args.timeout), encoding="utf-8")
    print(f"wrote {args.out}")


def _command(saved: dict) -> str:
    """The command that measured a saved sample."""
    words = [f"--count {saved['count']}", f"--seed {saved['seed']}"]
    if saved.get("sizes", ",".join(map(str, DEFAULT_SIZES))) != ",".join(map(str, DEFAULT_SIZES)):
        words.append(f"--sizes {saved['sizes']}")
    if saved.get("branching", 0.25) != 0.25:
        words.append(f"--branching {saved['branching']}")
    if saved.get("prefix", "s") != "s":
        words.append(f"--prefix {saved['prefix']}")
    if saved.get("extended"):
        words.append("--extended")
    return "python bench/estimate.py " + " ".join(words)


def report(samples: list[tuple[Path, dict]], timeout: float) -> str:
    """The table of every sample's measurements with the current estimate, the fit over all of them, and how
    far the estimate is off."""
    lines = ["# Time estimate calibration", ""]
    for path, saved in samples:
        date = saved["measurements"][0].get("date", "?")
        lines.append(f"- `{_command(saved)}` on {saved.get('machine', '?')}; measured {date} (`{path.name}`)")
    lines += [
        "",
        "Each spec: `pipeline.build_chain` (derive and render tex, org, md, json) in a fresh process, niced, on a",
        "shared machine (other work ran at the same time: read the times as an upper range).",
        "",
        "| spec | chain | seconds | peak RSS MiB | estimate s |",
        "|---|---|---:|---:|---:|",
    ]
    results = []
    for _, saved in samples:
        for entry in saved["measurements"]:
            spec = parse_spec(entry["spec"], "sample.yaml")
            results.append((spec, entry["measured"], budget.estimate_seconds(spec)))
    for spec, measured, estimate in results:
        seconds = f"{measured['seconds']:.2f}" if measured else f"> {timeout:.0f}"
        rss = f"{measured['rss_mib']:.0f}" if measured else "-"
        lines.append(f"| {spec.name} | {budget.describe(spec)} | {seconds} | {rss} | {estimate:.2f} |")
    timed = [(s, m, e) for s, m, e in results if m and m["seconds"] > 0.05]
    coefficients = fit([(budget.features(s), math.log(m["seconds"])) for s, m, _ in timed])
    lines.append("")
    for label, chosen in (("all", timed), ("above 1 s", [r for r in timed if r[1]["seconds"] > 1])):
        ratios = sorted(e / m["seconds"] for _, m, e in chosen)
        if ratios:
            median = ratios[len(ratios) // 2]
            lines.append(
                f"Estimate / measured, {label} ({len(ratios)} chains): median {median:.2f}, "
                f"range {ratios[0]:.2f} .. {ratios[-1]:.2f}."
            )
    lines += [
        "",
        f"Fit of ln(seconds) on ({', '.join(budget.FEATURE_NAMES)}): " + ", ".join(f"{c:.3f}" for c in coefficients),
        "",
        "Constants in use (budget.COEFFICIENTS): " + ", ".join(f"{c:.3f}" for c in budget.COEFFICIENTS),
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
