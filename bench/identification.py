"""What publishing the base parameters costs per chain (documents, code, masters), and the two choices it
involved: the separation search for Y_b, and M grouped by base parameters (issue 11 items 3 and 5).

Run from the repository root:

    python bench/identification.py                  # writes bench/RESULTS-identification.md
    python bench/identification.py --limit 20 --out /tmp/identification.md

On the four-link family (27 relation triples times 4 parent patterns, point masses: 108 chains; the
document set is to grow to about that) and the repository's 18 chains, per chain in one process, CPU time
(time.process_time: the machine is shared), sympy's, the regressor's and the printers' caches cleared
before each chain:

- `derive` (the yardstick) and the chain's documents (3 formats and the drawing, everything included);
- what the documents' base-parameter section costs: the exact regressor and base parameters, compact Y_b,
  the a_k relations and the layout of Y_b (sections with it less sections without);
- the compact Y_b without the separation search (only the linear form): time and sympy.count_ops of Y_b;
- the generated code with and without the regressor routines;
- master and index of the group: an outline of each chain once (now) against the full document of each
  chain for the master and again for the index (before);
- M grouped by base parameters (engine.regressor.mass_matrix_in_base): the operation count of M and its
  constants now, and of M written with base parameters plus the definitions of the base parameters it uses
  (they would be its grouped constants), and its cost.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
for folder in (ROOT, BENCH):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

import sympy as sp  # noqa: E402
from regressor import four_link_family  # noqa: E402

from chaindyn_cli import derive, load_spec  # noqa: E402
from chaindyn_cli.engine import regressor as regressor_module  # noqa: E402
from chaindyn_cli.engine import routines as routines_module  # noqa: E402
from chaindyn_cli.engine.compact import LinearCompactor  # noqa: E402
from chaindyn_cli.export import render_code  # noqa: E402
from chaindyn_cli.model.spec import ChainSpec  # noqa: E402
from chaindyn_cli.publish import layout, render  # noqa: E402


def clear_caches() -> None:
    sp.core.cache.clear_cache()
    regressor_module._regressor.cache_clear()
    layout.clear_memos()
    render._LAST_DOCUMENT.clear()
    gc.collect()


def timed(run: Callable[[], object]) -> tuple[float, object]:
    start = time.process_time()
    result = run()
    return time.process_time() - start, result


def ops(matrix: sp.MatrixBase) -> int:
    return sum(sp.count_ops(e) for e in matrix)


def measure(spec: ChainSpec) -> dict[str, float]:
    row: dict[str, float] = {}
    clear_caches()
    row["derive"], d = timed(lambda: derive(spec))
    row["documents"], _ = timed(
        lambda: [render.render_chain(d, f) for f in ("tex", "org", "md")] + [render.render_drawing(d)]
    )
    clear_caches()
    row["regressor"], reg = timed(lambda: regressor_module.regressor(d).base and regressor_module.regressor(d))
    row["compact Y_b"], y_b = timed(lambda: reg.base.Y)
    row["relations"], relations = timed(lambda: regressor_module.constant_relations(d))
    shown = layout.BaseShown.of(reg, relations)
    without, _ = timed(lambda: layout.sections(d))
    layout.clear_memos()
    with_base, _ = timed(lambda: layout.sections(d, shown))
    row["Y_b layout"] = max(0.0, with_base - without)
    row["Y_b ops"] = ops(y_b)
    clear_caches()
    reg = regressor_module.regressor(d)
    _ = reg.base
    reg.__dict__["_compactor"] = LinearCompactor(reg.kinematic, reg.angles)
    row["compact Y_b, linear"], linear = timed(lambda: reg.base.Y)
    row["Y_b ops, linear"] = ops(linear)
    clear_caches()
    row["code"], _ = timed(lambda: render_code(routines_module.build_routines(spec, d)))
    original = routines_module._regressor_routines
    routines_module._regressor_routines = lambda *args: []
    try:
        clear_caches()
        row["code without regressors"], _ = timed(lambda: render_code(routines_module.build_routines(spec, d)))
    finally:
        routines_module._regressor_routines = original
    reg = regressor_module.regressor(d)
    row["M in base"], (constants, matrix) = timed(lambda: regressor_module.mass_matrix_in_base(reg))
    used = set().union(*(e.free_symbols for e in matrix), *(v.free_symbols for _, v in constants))
    row["M+a ops"] = ops(d.matrices["M"]) + sum(sp.count_ops(v) for _, v in d.constants)
    row["M in base ops"] = ops(matrix) + sum(sp.count_ops(v) for _, v in constants)
    row["M in base ops"] += sum(sp.count_ops(reg.base.definitions[b]) for b in reg.base.parameters if b in used)
    row["_derivation"] = d  # type: ignore[assignment]
    return row


def masters(derivations: list) -> tuple[float, float]:
    """(now: master and index from outlines, before: the full document of every chain, twice)."""
    clear_caches()
    now, _ = timed(lambda: (render.render_master("group", derivations), render.render_index(derivations)))
    clear_caches()
    before, _ = timed(lambda: [render._document(d) for d in derivations for _ in range(2)])
    return now, before


def summary(label: str, rows: list[dict[str, float]], group: tuple[float, float]) -> list[str]:
    med = lambda key: statistics.median(r[key] for r in rows)
    worst = lambda key: max(r[key] for r in rows)
    total = lambda key: sum(r[key] for r in rows)
    ms = lambda key: f"{1000 * med(key):.0f} / {1000 * worst(key):.0f}"
    added = [r["regressor"] + r["compact Y_b"] + r["relations"] + r["Y_b layout"] for r in rows]
    code_added = [r["code"] - r["code without regressors"] for r in rows]
    lower = sum(r["M in base ops"] < r["M+a ops"] for r in rows)
    higher = sum(r["M in base ops"] > r["M+a ops"] for r in rows)
    more = 100 * (total("Y_b ops, linear") / total("Y_b ops") - 1)
    return [
        f"### {label} ({len(rows)} chains)",
        "",
        "| per chain (ms, median / worst) | |",
        "|---|---|",
        f"| derive | {ms('derive')} |",
        f"| documents (3 formats, drawing; everything) | {ms('documents')} |",
        f"| base section: exact regressor and base parameters | {ms('regressor')} |",
        f"| base section: compact Y_b (separation search) | {ms('compact Y_b')} |",
        f"| base section: a_k relations | {ms('relations')} |",
        f"| base section: layout of Y_b | {ms('Y_b layout')} |",
        f"| base section, all (median / worst / sum over the group, s) | {1000 * statistics.median(added):.0f} /"
        f" {1000 * max(added):.0f} / {sum(added):.1f} s |",
        f"| code (C, Python, Octave) | {ms('code')} |",
        f"| code: added by regressor, base_regressor, base_parameters | {1000 * statistics.median(code_added):.0f} /"
        f" {1000 * max(code_added):.0f} |",
        f"| compact Y_b without the separation search | {ms('compact Y_b, linear')} |",
        "",
        f"Y_b operation count (sympy.count_ops, sum over the group): {int(total('Y_b ops'))} with the separation"
        f" search, {int(total('Y_b ops, linear'))} without ({more:+.0f} %), for"
        f" {total('compact Y_b') - total('compact Y_b, linear'):.1f} s less compaction over the group.",
        "",
        f"Master and index of the group: {group[0]:.2f} s from outlines, {group[1]:.2f} s for the full documents"
        " twice (before).",
        "",
        f"M grouped by base parameters: lower for {lower}, the same for {len(rows) - lower - higher}, higher for"
        f" {higher} of {len(rows)}; M and its constants {int(total('M+a ops'))} -> {int(total('M in base ops'))}"
        f" operations over the group ({100 * (total('M in base ops') / total('M+a ops') - 1):+.0f} %); costs"
        f" {ms('M in base')} ms a chain.",
        "",
    ]


def main() -> None:
    os.environ.setdefault("SOURCE_DATE_EPOCH", "0")  # the generated family has no meta.datetime
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--limit", type=int, default=0, help="only the first N chains of each group")
    parser.add_argument("--out", type=Path, default=BENCH / "RESULTS-identification.md")
    args = parser.parse_args()
    groups = {
        "four-link family (point masses)": four_link_family(),
        "the repository's chains": [load_spec(p) for p in sorted((ROOT / "specs").glob("**/*.yaml"))],
    }
    lines = [
        "# Base parameters in the documents and the code: what they cost",
        "",
        f"{datetime.date.today().isoformat()}, {platform.node()}, Python {platform.python_version()},"
        f" sympy {sp.__version__}; CPU time per chain in one process, caches cleared before each chain"
        " (`python bench/identification.py`).",
        "",
    ]
    for label, chains in groups.items():
        chains = chains[: args.limit] if args.limit else chains
        rows = [measure(spec) for spec in chains]
        group = masters([r.pop("_derivation") for r in rows])  # type: ignore[misc]
        block = summary(label, rows, group)
        lines += block
        print("\n".join(block), flush=True)
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
