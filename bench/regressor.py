"""Benchmark the regressor and base parameters (engine/regressor.py) on a four-link family and 5-link trees.

Run from the repository root:

    python bench/regressor.py                     # writes bench/RESULTS-regressor.md
    python bench/regressor.py --repeats 1 --out /tmp/regressor.md

For every chain, cold (sympy's cache and the regressor's cache cleared before each run), median of the runs:
- `derive`: chaindyn's derivation of the same chain (the yardstick: the regressor must not dominate
  regeneration);
- `regressor + base`: the exact Y and the base parameters (what documents, JSON and identification need first);
- `compact Y_b`, `compact Y`: the sympy forms on top (documents show Y_b, the JSON also Y);
- numeric peer: what identification without a symbolic tool does to find the number of base parameters -
  Pinocchio's computeJointTorqueRegressor stacked at 60 random samples and its SVD rank (the count only,
  no names or closed forms); its rank is checked against ours.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import platform
import statistics
import sys
import time
from collections.abc import Callable
from fractions import Fraction
from itertools import product
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
for folder in (ROOT, ROOT / "tests"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402

from chaindyn_cli import ChainSpec, LinkSpec, derive  # noqa: E402
from chaindyn_cli.engine import regressor as regressor_module  # noqa: E402
from chaindyn_cli.model.spec import RELATIONS  # noqa: E402

#: Parent patterns of four links: the unbranched chain and three branched trees.
PARENTS: tuple[tuple[int, ...], ...] = ((0, 1, 2, 3), (0, 1, 1, 1), (0, 1, 1, 2), (0, 1, 2, 2))
SAMPLES = 60


def four_link_family() -> list[ChainSpec]:
    chains = []
    for parents in PARENTS:
        for relations in product(RELATIONS, repeat=3):
            links = tuple(
                LinkSpec(index=i, parent=p, relation=None if i == 1 else relations[i - 2], cog=Fraction(0))
                for i, p in enumerate(parents, start=1)
            )
            name = "f4_" + "".join(map(str, parents)) + "_" + "_".join(relations)
            chains.append(ChainSpec(name=name, title=name, links=links))
    return chains


def five_link_trees() -> list[ChainSpec]:
    from pin_engine import random_trees

    return [t for t in random_trees(seed=20250321, count=40, max_links=5) if t.numlinks == 5]


def cold(run: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Median wall time of `run` with sympy's and the regressor's caches cleared before each repeat."""
    times, result = [], None
    for _ in range(repeats):
        sp.core.cache.clear_cache()
        regressor_module._regressor.cache_clear()
        gc.collect()
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def numeric_peer(spec: ChainSpec, rng: np.random.Generator) -> tuple[float, int]:
    """Stacked Pinocchio regressor at SAMPLES random samples, restricted to our pi's columns, and its rank."""
    import pinocchio as pin
    from pin_engine import build_model, random_parameters

    reg = regressor_module.regressor(spec)
    offset = {"m": 0, "MX": 1, "MY": 2, "MZ": 3, "XX": 4, "XY": 5, "YY": 6, "XZ": 7, "YZ": 8, "ZZ": 9}
    start = time.perf_counter()
    chain = build_model(spec, random_parameters(spec, rng))
    columns = []
    for p in reg.parameters:
        name, _, link = p.name.partition("_")
        columns.append(10 * int(chain.order[int(link) - 1]) + offset[name])
    blocks = []
    for _ in range(SAMPLES):
        chain.model.gravity.linear = rng.normal(0.0, 5.0, 3)
        q, v, a = (rng.uniform(-3.0, 3.0, chain.nq) for _ in range(3))
        regressor_rows = pin.computeJointTorqueRegressor(chain.model, chain.data, q, v, a)
        blocks.append(regressor_rows.reshape(chain.nq, -1)[:, columns])
    rank = int(np.linalg.matrix_rank(np.vstack(blocks)))
    return time.perf_counter() - start, rank


def measure(spec: ChainSpec, repeats: int, rng: np.random.Generator) -> dict[str, float]:
    t_derive, _ = cold(lambda: derive(spec), repeats)
    t_base, _ = cold(lambda: len(regressor_module.regressor(spec).base), repeats)
    t_compact_base, _ = cold(lambda: regressor_module.regressor(spec).base.Y, repeats)
    t_compact, _ = cold(lambda: regressor_module.regressor(spec).Y, repeats)
    t_peer, rank = numeric_peer(spec, rng)
    count = len(regressor_module.regressor(spec).base)
    assert rank == count, f"{spec.name}: Pinocchio's rank {rank} != {count} base parameters"
    return {
        "derive": t_derive,
        "base": t_base,
        "compact_base": t_compact_base - t_base,
        "compact": t_compact - t_base,
        "peer": t_peer,
        "count": count,
    }


def summary(label: str, rows: list[dict[str, float]]) -> str:
    med = lambda key: statistics.median(r[key] for r in rows)
    worst = lambda key: max(r[key] for r in rows)
    total = lambda key: sum(r[key] for r in rows)
    ratio = statistics.median(r["base"] / r["derive"] for r in rows)
    counts = sorted({int(r["count"]) for r in rows})
    return (
        f"| {label} | {len(rows)} | {med('derive'):.3f} | {med('base'):.4f} / {worst('base'):.4f} |"
        f" {total('base'):.2f} | {ratio:.2f} | {med('compact_base'):.3f} / {worst('compact_base'):.3f} |"
        f" {total('compact_base'):.1f} | {med('compact'):.3f} / {worst('compact'):.3f} |"
        f" {med('peer'):.4f} | {counts[0]}-{counts[-1]} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=BENCH / "RESULTS-regressor.md")
    args = parser.parse_args()
    rng = np.random.default_rng(1)
    groups = {"four-link family (point masses)": four_link_family(), "5-link trees with inertia": five_link_trees()}
    lines = [
        "# Regressor and base parameters",
        "",
        f"{datetime.date.today().isoformat()}, {platform.node()}, Python {platform.python_version()},"
        f" sympy {sp.__version__}, numpy {np.__version__}; cold, median of {args.repeats} runs per chain;"
        " times in seconds (median / worst over the chains).",
        "",
        "| chains | n | derive | regressor + base | regressor + base, all | ratio to derive | compact Y_b |"
        " compact Y_b, all | compact Y | numeric peer (rank only) | base parameters |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, chains in groups.items():
        rows = [measure(spec, args.repeats, rng) for spec in chains]
        lines.append(summary(label, rows))
        print(lines[-1], flush=True)
    lines += [
        "",
        "`regressor + base, all`: the sum over the group (what regenerating the group would add, one core).",
        "`ratio to derive`: median of regressor + base over derive, per chain.",
        "`compact Y_b`, `compact Y`: the sympy forms on top (only documents and JSON need them).",
        "The numeric peer's rank equals our number of base parameters for every chain (asserted).",
    ]
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
