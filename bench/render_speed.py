"""Rendering against derivation: the time to render every format of a chain, as a share of deriving it.

The bar (issue 14): rendering every format (tex, org, md with its SVG drawing, json) costs at most half the
derivation. Each run is a fresh worker process (this script with --worker) that clears sympy's cache,
derives the chain, computes its regressor (the pipeline's "regressor" stage: Y and Y_b compacted, the
engine's symbolic work the documents show since issue 11) and then renders it, so every number comes from
one process in the state the CLI is in (its garbage collector tuned as the CLI tunes it). The table gives
the ratio both ways: to derive + regressor (all the engine's work) and to derive alone. The modules of
both stages are imported before the clock starts (an import is not a derivation or a rendering; where
bytecode is not cached, PYTHONDONTWRITEBYTECODE, it is most of a small chain's rendering).

    python bench/render_speed.py                      # the default chains, 3 runs each, a Markdown table
    python bench/render_speed.py --repeats 5 --out bench/RENDER.md
    python bench/render_speed.py --only mixed6h
    python bench/render_speed.py --sample --only r20 r14    # a few of the sample's specs
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

MIXED = ("perp", "par", "perpz", "perp", "par")  # relations of links 2..6, as in bench/run.py
#: key -> (links, cog, inertia, what it is)
CASES: dict[str, tuple[int, str, int, str]] = {
    "mixed3h": (3, "0.5", 0, "3 links, mixed relations, cog 0.5, point masses"),
    "mixed5ih": (5, "0.5", 1, "5 links, mixed relations, cog 0.5, inertia"),
    "mixed6": (6, "0", 1, "6 links, mixed relations, cog 0, inertia"),
    "mixed6h": (6, "0.5", 0, "6 links, mixed relations, cog 0.5, point masses (issue 14: 3x)"),
    "mixed6ih": (6, "0.5", 1, "6 links, mixed relations, cog 0.5, inertia (issue 14)"),
}
FORMATS = ("tex", "org", "md", "json")


def sample_texts() -> dict[str, str]:
    """The seeded sample of bench/corners.py (32 six-link specs over every option), by name."""
    import corners  # bench/corners.py, beside this script

    return {sample.name: sample.text for sample in corners.random_sample()}


def spec_text(key: str) -> str:
    if key not in CASES:
        return sample_texts()[key]
    links, cog, inertia, _ = CASES[key]
    lines = [f"name: {key}", "links:", "  - {}"]
    lines += [f"  - {{relation: {relation}}}" for relation in MIXED[: links - 1]]
    lines += [f"cog: {cog}", f"inertia: {inertia}", "gravity: all", "meta:", "  datetime: 01-Jan-2025 00:00:00"]
    return "\n".join(lines) + "\n"


def worker(key: str) -> dict[str, float]:
    import sympy

    from chaindyn_cli import pipeline
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.engine.regressor import derive_identification
    from chaindyn_cli.model import budget
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish import json_doc, render  # noqa: F401 - imported before the clock, as the engine is

    spec = parse_spec(spec_text(key), f"{key}.yaml")
    budget.tune_collector()  # as the command line and its workers do
    sympy.core.cache.clear_cache()
    start = time.perf_counter()
    derivation = derive(spec)
    derived = time.perf_counter()
    # the pipeline's "regressor" stage (Y and Y_b compact, the constants' relations), handed to rendering as
    # pipeline.build_chain hands it: without it rendering derives the constants' relations again
    identification = derive_identification(derivation)
    identified = time.perf_counter()
    files = pipeline.render_chain_files(derivation, FORMATS, identification=identification)
    rendered = time.perf_counter()
    return {
        "derive": derived - start,
        "regressor": identified - derived,
        "render": rendered - identified,
        "operations": derivation.operation_count(),
        "files": len(files),
    }


def run(key: str) -> dict[str, float]:
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", key]
    environment = {**os.environ, "PYTHONHASHSEED": "0"}
    done = subprocess.run(command, capture_output=True, text=True, check=True, env=environment)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--only",
        nargs="*",
        default=None,
        metavar="CHAIN",
        help=f"these chains only: of {', '.join(CASES)}, or with --sample the sample's specs (r01..r32)",
    )
    parser.add_argument(
        "--sample", action="store_true", help="instead: bench/corners.py's random sample, each spec once"
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the table to this file")
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker)))
        return
    if args.sample:
        print(sample_report(args.repeats, args.only))
        return
    unknown = sorted(set(args.only or ()) - set(CASES))
    if unknown:
        parser.error(f"--only: not a chain of this bench: {', '.join(unknown)} (the sample's need --sample)")
    rows = [
        "| chain | what | operations | derive (s) | regressor (s) | render all formats (s) "
        "| render / (derive + regressor) | render / derive |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for key in args.only or list(CASES):
        runs = [run(key) for _ in range(args.repeats)]
        derive_s, regressor_s, render_s = (
            statistics.median(r[k] for r in runs) for k in ("derive", "regressor", "render")
        )
        ratio = statistics.median(r["render"] / (r["derive"] + r["regressor"]) for r in runs)
        plain = statistics.median(r["render"] / r["derive"] for r in runs)
        rows.append(
            f"| {key} | {CASES[key][3]} | {int(runs[0]['operations'])} | {derive_s:.2f} | {regressor_s:.2f} | "
            f"{render_s:.2f} | {100 * ratio:.0f} % | {100 * plain:.0f} % |"
        )
        print(rows[-1], file=sys.stderr)
    table = "\n".join(rows) + "\n"
    note = (
        f"Medians of {args.repeats} runs, each in a fresh process (sympy cache cleared); formats "
        f"{', '.join(FORMATS)} (md and org with the SVG drawing). Command: python bench/render_speed.py "
        f"--repeats {args.repeats}\n"
    )
    print(table + "\n" + note)
    if args.out:
        args.out.write_text(table + "\n" + note, encoding="utf-8")


def sample_report(repeats: int, only: list[str] | None = None) -> str:
    """The ratio render / derive over the seeded sample (or its specs `only`): its distribution and the specs
    above the bar."""
    names = list(sample_texts())
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise SystemExit(f"render_speed.py: --only: not a spec of the sample: {', '.join(unknown)}")
    ratios: dict[str, tuple[float, float, float]] = {}
    for name in [n for n in names if n in only] if only else names:
        runs = [run(name) for _ in range(repeats)]
        derive_s, render_s = (statistics.median(r[k] for r in runs) for k in ("derive", "render"))
        ratios[name] = (derive_s, render_s, statistics.median(r["render"] / r["derive"] for r in runs))
        share = ratios[name][2]
        print(f"{name}: derive {derive_s:.2f} s, render {render_s:.2f} s, {100 * share:.0f} %", file=sys.stderr)
    ordered = sorted(ratios.values(), key=lambda r: r[2])
    shares = [r[2] for r in ordered]
    p90 = shares[min(len(shares) - 1, int(0.9 * len(shares)))]
    worst = max(ratios, key=lambda k: ratios[k][2])
    worst_derive, worst_render, worst_share = ratios[worst]
    heavy = {k: v for k, v in ratios.items() if v[0] >= 1.0}  # chains that take a second or more to derive
    lines = [
        f"{len(ratios)} specs of bench/corners.py's sample, {repeats} run(s) each; render / derive: "
        f"median {100 * statistics.median(shares):.0f} %, 90th percentile {100 * p90:.0f} %, "
        f"max {100 * worst_share:.0f} % ({worst}: derive {worst_derive:.2f} s, render {worst_render:.2f} s)",
        f"specs deriving in 1 s or more ({len(heavy)}): max "
        + (f"{100 * max(v[2] for v in heavy.values()):.0f} %" if heavy else "n/a"),
        "",
        "| spec | derive (s) | render all formats (s) | render / derive |",
        "|---|---:|---:|---:|",
    ]
    lines += [f"| {k} | {v[0]:.2f} | {v[1]:.2f} | {100 * v[2]:.0f} % |" for k, v in ratios.items()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
