"""`chaindyn regenerate` wall times (issue 14): the four-link family cold with --jobs 1 and --jobs 2, and
warm; the published 18 and the whole set (100 chains) with --jobs 2. Each run is a new process
(`python -m chaindyn regenerate`), cold means a fresh output folder and an empty cache (--cache), warm the
same command again.

    python bench/regenerate.py                  # 3 runs of each, writes bench/REGENERATE.md
    python bench/regenerate.py --repeats 1 --out /tmp/regenerate.md

Bars: the four-link set cold < 60 s with --jobs 2, warm < 1 s; --jobs 2 at least 1.6x faster than --jobs 1
cold; the 18 published chains warm < 0.5 s.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETS = {
    "fourlink": ("fourlink",),
    "published 18": ("twolink", "threelink"),
    "whole set (100)": ("twolink", "threelink", "fourlink"),  # what the README's main command does
}


def run(specs: Path, out: Path, cache: Path, jobs: int) -> float:
    command = [sys.executable, "-m", "chaindyn", "regenerate", "--specs", str(specs), "--out", str(out)]
    command += ["--jobs", str(jobs), "--cache", str(cache), "--quiet"]
    env = {**os.environ, "CHAINDYN_CACHE_DIR": str(cache)}
    start = time.perf_counter()
    subprocess.run(command, check=True, env=env, cwd=ROOT, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def measure(folders: tuple[str, ...], jobs: int, repeats: int, tmp: Path) -> tuple[list[float], list[float], int]:
    cold, warm = [], []
    specs = tmp / "specs"
    if not specs.exists():
        for folder in folders:
            shutil.copytree(ROOT / "specs" / folder, specs / folder)
    files = 0
    for k in range(repeats):
        out, cache = tmp / f"out-{jobs}-{k}", tmp / f"cache-{jobs}-{k}"
        cold.append(run(specs, out, cache, jobs))
        warm.append(run(specs, out, cache, jobs))
        files = sum(1 for p in out.rglob("*") if p.is_file())
    return cold, warm, files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "REGENERATE.md")
    args = parser.parse_args()
    load_start = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    rows = []
    medians: dict[tuple[str, int], tuple[float, float]] = {}
    for name, folders in SETS.items():
        for jobs in (1, 2):
            if name != "fourlink" and jobs == 1:
                continue
            with tempfile.TemporaryDirectory(prefix="chaindyn-regenerate-") as tmp:
                cold, warm, files = measure(folders, jobs, args.repeats, Path(tmp))
            medians[(name, jobs)] = (statistics.median(cold), statistics.median(warm))
            rows.append(
                f"| {name} | {jobs} | {files} | {statistics.median(cold):.2f} s ({', '.join(f'{c:.1f}' for c in cold)})"
                f" | {statistics.median(warm):.3f} s ({', '.join(f'{w:.2f}' for w in warm)}) |"
            )
            print(rows[-1], flush=True)
    speedup = medians[("fourlink", 1)][0] / medians[("fourlink", 2)][0]
    git = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout
    text = f"""# `chaindyn regenerate` timings

`python bench/regenerate.py --repeats {args.repeats}`, {datetime.datetime.now():%Y-%m-%d %H:%M} (git {git.strip()}).
Machine: {platform.platform()}, {os.cpu_count()} CPUs, shared; load average at start {load_start}, at end
{" / ".join(f"{x:.2f}" for x in os.getloadavg())}. Wall time of a new process
`python -m chaindyn regenerate --specs S --out O --jobs N --cache C --quiet`; cold: fresh O and empty C; warm:
the same command again. Median (runs).

| set | --jobs | files | cold | warm |
|---|---:|---:|---:|---:|
{chr(10).join(rows)}

--jobs 2 against --jobs 1, four-link family cold: {speedup:.2f}x.

Bars (issue 14): four-link cold with --jobs 2 < 60 s, warm < 1 s; --jobs 2 >= 1.6x --jobs 1 cold; the 18
published chains warm < 0.5 s.
"""
    args.out.write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
