"""Calibrate chaindyn's time estimate (chaindyn_cli/budget.py) by measuring: derive + render a seeded sample.

Each spec is built in a fresh process (PYTHONHASHSEED=0) with `pipeline.build_chain`, the work `derive` and
`regenerate` do per chain; the wall time and peak RSS are recorded with the estimate's features, and a
least-squares fit of log(seconds) on the features is printed next to the current constants.

    python bench/estimate.py                 # measure the sample (15-25 minutes on 2 cores), write bench/ESTIMATE.md
    python bench/estimate.py --report-only   # the table and fit again from bench/estimate-measurements.json
    python bench/estimate.py --count 10 --out /tmp/estimate.md --measurements /tmp/m.json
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

from chaindyn_cli import budget  # noqa: E402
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


def sample(count: int, seed: int) -> list[str]:
    """Spec texts: 2 to 6 links (more of the big ones), serial and trees, every relation, cog and inertia option."""
    rng = random.Random(seed)
    texts = []
    for k in range(count):
        n = rng.choice((2, 3, 4, 4, 5, 5, 5, 6, 6, 6))
        links = ["{}"]
        for i in range(2, n + 1):
            relation = rng.choice(("par", "perp", "perpz"))
            parent = rng.randint(1, i - 1) if rng.random() < 0.25 else i - 1
            links.append(f"{{relation: {relation}, parent: {parent}}}")
        cog = rng.choice(("0", "0", "1/2", "1"))
        inertia = rng.choice((0, 1))
        texts.append(f"name: s{k}\nlinks: [{', '.join(links)}]\ncog: {cog}\ninertia: {inertia}\n")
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
    parser.add_argument("--report-only", action="store_true", help="Do not measure: report the saved measurements.")
    args = parser.parse_args()
    if args.report_only:
        saved = json.loads(args.measurements.read_text(encoding="utf-8"))
        args.count, args.seed, measurements = saved["count"], saved["seed"], saved["measurements"]
    else:
        measurements = []
        for text in sample(args.count, args.seed):
            measurements.append(
                {"spec": text, "measured": measure(text, args.timeout), "date": time.strftime("%Y-%m-%d")}
            )
            spec = parse_spec(text, "sample.yaml")
            measured = measurements[-1]["measured"]
            shown = f"{measured['seconds']:8.2f} s" if measured else "  timeout"
            print(f"{spec.name:>4} {budget.describe(spec):<44} {shown}", flush=True)
        document = {"count": args.count, "seed": args.seed, "machine": _machine(), "measurements": measurements}
        args.measurements.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    results = []
    for entry in measurements:
        spec = parse_spec(entry["spec"], "sample.yaml")
        results.append((spec, entry["spec"], entry["measured"], budget.estimate_seconds(spec)))
    rows = [(budget.features(s), math.log(m["seconds"])) for s, _, m, _ in results if m and m["seconds"] > 0.05]
    coefficients = fit(rows)
    ratios = sorted(e / m["seconds"] for _, _, m, e in results if m and m["seconds"] > 0.05)
    lines = [
        "# Time estimate calibration",
        "",
        f"`python bench/estimate.py --count {args.count} --seed {args.seed}` on {_machine()}; measured "
        f"{measurements[0].get('date', '?')} (`{args.measurements.name}`).",
        "Each spec: `pipeline.build_chain` (derive and render tex, org, md, json) in a fresh process, niced, on a",
        "shared machine (other work ran at the same time: read the times as an upper range).",
        "",
        "| spec | chain | seconds | peak RSS MiB | estimate s |",
        "|---|---|---:|---:|---:|",
    ]
    for spec, _, measured, estimate in results:
        seconds = f"{measured['seconds']:.2f}" if measured else f"> {args.timeout:.0f}"
        rss = f"{measured['rss_mib']:.0f}" if measured else "-"
        lines.append(f"| {spec.name} | {budget.describe(spec)} | {seconds} | {rss} | {estimate:.2f} |")
    median = ratios[len(ratios) // 2] if ratios else float("nan")
    lines += [
        "",
        f"Estimate / measured: median {median:.2f}, range {ratios[0]:.2f} .. {ratios[-1]:.2f} (chains above 0.05 s).",
        "",
        f"Fit of ln(seconds) on ({', '.join(budget.FEATURE_NAMES)}): " + ", ".join(f"{c:.3f}" for c in coefficients),
        "",
        "Constants in use (budget.COEFFICIENTS): " + ", ".join(f"{c:.3f}" for c in budget.COEFFICIENTS),
    ]
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
