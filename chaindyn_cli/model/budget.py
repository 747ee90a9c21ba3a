"""What a chain will cost before it is derived, and the limits that keep absurd work from exhausting the machine.

The time estimate is a fit, by `bench/estimate.py`, of ln(seconds to derive and render every format) on the
spec's shape: links; the summed length of every link's path from the base (a link's velocity carries every
joint below it, so a long serial chain costs more than a bushy tree of as many links); the summed number of
spatial joints (perp, perpz) on those paths (each multiplies the trigonometric terms); inertia; COGs at
fractions of the links. It only needs to tell seconds from minutes (to say so before a long chain starts)
and from hours; `bench/ESTIMATE.md` shows how well it does over 76 measured chains of 2 to 8 links, serial
and trees, and robot-like ones with offsets, zero angles, COGs anywhere and full inertia (estimate /
measured 0.33 .. 2.18, median 1.00). Fitted on up to six links only, it had said "about 6 minutes" for
an eight-link chain that takes 43 s (ESTIMATE.md's l2).
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
from collections.abc import Iterable, Iterator

from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model.spec import ChainSpec

FEATURE_NAMES: tuple[str, ...] = ("1", "links", "path lengths", "spatial joints on paths", "inertia", "cog fractions")
#: ln(seconds) = COEFFICIENTS . features (bench/estimate.py, bench/ESTIMATE.md)
COEFFICIENTS: tuple[float, ...] = (-0.983, -0.491, 0.173, 0.136, 0.300, -0.105)

#: Chains above this many links are refused unless --max-links or --no-limit says otherwise.
DEFAULT_MAX_LINKS = 7
#: Announce a chain expected to take longer than this.
LONG_SECONDS = 60.0
#: Derive in a separate, memory-limited process above this.
WORKER_SECONDS = 2.0


class LimitError(ChaindynError):
    """Work refused or stopped by a limit; the message says how to lift it."""


def features(spec: ChainSpec) -> list[float]:
    path_lengths = spatial_on_paths = 0
    for link in spec.links:
        index = link.index
        while index:  # down to the base
            below = spec.links[index - 1]
            path_lengths += 1
            spatial_on_paths += below.relation in ("perp", "perpz")
            index = below.parent
    fractions = 1.0 if any(link.cog != 0 for link in spec.links) else 0.0
    return [1.0, float(spec.numlinks), float(path_lengths), float(spatial_on_paths), _inertia(spec), fractions]


def _inertia(spec: ChainSpec) -> float:
    """0 point masses, 1 diagonal inertia; a full tensor (six entries, not in the calibration) counts double."""
    return {0: 0.0, 1: 1.0, "full": 2.0}.get(spec.inertia, 1.0)


def estimate_seconds(spec: ChainSpec) -> float:
    """Expected wall time to derive and render the chain on one core of the development machine."""
    exponent = sum(c * f for c, f in zip(COEFFICIENTS, features(spec)))
    return math.exp(min(exponent, 50.0))


def code_only_seconds(numlinks: int) -> float:
    """Code from the recursions alone (no closed form): its graph and printing grow about as the cube of
    the links. Measured (a mixed chain with inertia, `chaindyn derive --format c`, this 2-core machine):
    12 links 1.5 s, 25 links 8.2 s, 40 links 31 s; 100 links then say about 9 minutes."""
    return 0.6 + 8.2 * (numlinks / 25) ** 3


def describe(spec: ChainSpec) -> str:
    """Short words for a chain's shape: 6 links, 4 spatial, inertia, cog 1/2, tree."""
    spatial = sum(1 for link in spec.links if link.relation in ("perp", "perpz"))
    words = [f"{spec.numlinks} links", f"{spatial} spatial"]
    if spec.inertia:
        words.append("full inertia" if spec.inertia == "full" else "inertia")
    if any(link.cog != 0 for link in spec.links):
        words.append(f"cog {spec.cog}" if all(link.cog == spec.cog for link in spec.links) else "cog mixed")
    if spec.is_branched:
        words.append("tree")
    return ", ".join(words)


def duration(seconds: float) -> str:
    """About how long, in words a person reads at a glance."""
    if seconds < 90:
        return f"{max(1, round(seconds))} s"
    if seconds < 90 * 60:
        return f"{round(seconds / 60)} minutes"
    if seconds < 48 * 3600:
        return f"{round(seconds / 3600)} hours"
    return "days or more"


def check_links(specs: Iterable[ChainSpec], max_links: int | None) -> None:
    """Refuse, all at once and before any work, the chains with more links than max_links (None: no limit)."""
    if max_links is None:
        return
    lines = []
    for spec in specs:
        if spec.numlinks > max_links:
            lines.append(
                f"{spec.source or spec.name}: links: {spec.numlinks} links is more than the limit of {max_links} "
                f"(expected time: {duration(estimate_seconds(spec))}); "
                f"--max-links {spec.numlinks} or --no-limit lifts it"
            )
    if lines:
        raise LimitError("\n".join(lines))


def memory_limit(workers: int) -> int | None:
    """Bytes of address space one worker may use: three quarters of the machine's memory shared by the workers."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None
    return max(1 << 30, total * 3 // 4 // max(1, workers))


#: The cyclic garbage collector's first threshold while the command line works (CPython's default: 700).
#: A derivation and its documents make millions of small objects without cycles (sympy expressions, printed
#: strings) that live until the run ends; with the default, the collector walks that growing heap again and
#: again: 15-20 % of rendering a six-link chain, 5-10 % of deriving a large one (bench/RENDER.md).
COLLECTOR_THRESHOLD = 10_000


def tune_collector() -> None:
    """Collect cyclic garbage less often (COLLECTOR_THRESHOLD): for the command line and its workers only; a
    program that calls the library keeps its own settings."""
    gc.set_threshold(COLLECTOR_THRESHOLD, 10, 10)


@contextlib.contextmanager
def keeping_heap() -> Iterator[None]:
    """Where tune_collector has run (the collector's first threshold says so): the collector leaves every object
    alive on entry out of its walks until exit (gc.freeze). Rendering a chain keeps its derivation alive
    throughout, and a large chain's is millions of objects the collector walked again in every full collection
    and in the first young ones: a fifth of rendering bench/corners.py's r20 (bench/RENDER.md). Objects made
    inside are collected as ever; cyclic garbage among the frozen waits for the exit, which returns them to the
    oldest generation (gc.unfreeze). A program that calls the library is left its own collector, and a freeze
    already in place (an outer keeping_heap, or the caller's own) is left to end where it began."""
    if gc.get_threshold()[0] != COLLECTOR_THRESHOLD or gc.get_freeze_count() or not gc.isenabled():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
