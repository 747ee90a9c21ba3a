"""Where a chain's time goes, stage by stage: the pipeline's own stages (those the progress bar reports: M,
compaction, C and B, the regressor, rendering, code), for specs of bench/corners.py's seeded sample, each in a
fresh process with every format (tex, org, md, json, c, py, m), as `chaindyn derive --format ...` builds it.

    python bench/stages.py r20 r12 r03        # a Markdown table: seconds per stage and in all, per spec
"""

from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
FORMATS = ["tex", "org", "md", "json", "c", "py", "m"]
#: the progress bar's stages, in order (setup: before the first is reported)
STAGES = ("setup", "M", "compaction", "C and B", "regressor", "rendering", "code")


def worker(name: str) -> str:
    """One spec's stages, timed in this process (imports before the clock, the collector as the CLI tunes it)."""
    sys.path[:0] = [str(ROOT), str(BENCH)]
    import corners

    from chaindyn_cli import pipeline
    from chaindyn_cli.engine import regressor, routines  # noqa: F401 - imported before the clock
    from chaindyn_cli.export import c, octave, python  # noqa: F401
    from chaindyn_cli.model import budget
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish import json_doc, render  # noqa: F401

    budget.tune_collector()
    texts = {sample.name: sample.text for sample in corners.random_sample()}
    spec = parse_spec(texts[name], f"{name}.yaml")
    marks: list[tuple[str, float]] = [("setup", time.perf_counter())]
    mark = lambda stage: marks.append((stage, time.perf_counter()))
    pipeline.build_chain(spec, FORMATS, "01-Jan-2025 00:00:00", mark)
    marks.append(("end", time.perf_counter()))
    seconds = {stage: end - start for (stage, start), (_, end) in itertools.pairwise(marks)}
    cells = [f"{seconds.get(stage, 0.0):.2f} s" for stage in STAGES]
    return f"| {name} | {' | '.join(cells)} | {marks[-1][1] - marks[0][1]:.2f} s |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="+", help="specs of bench/corners.py's sample (r01..r32)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(worker(args.names[0]))
        return
    environment = {**os.environ, "PYTHONHASHSEED": "0"}
    print(f"| spec | {' | '.join(STAGES)} | all |")
    print("|---" * (len(STAGES) + 2) + "|")
    for name in args.names:
        command = [sys.executable, __file__, "--worker", name]
        print(subprocess.run(command, check=True, capture_output=True, text=True, env=environment).stdout.strip())


if __name__ == "__main__":
    main()
