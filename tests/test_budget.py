"""What a chain will cost before it is derived, the limits, and the engine's progress hook."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.model import budget
from chaindyn_cli.model.spec import parse_spec


def chain(relations: str, *, inertia: int = 0, cog: str = "0", name: str = "c") -> str:
    links = ", ".join(["{}", *(f"{{relation: {r}}}" for r in relations.split())])
    return f"name: {name}\nlinks: [{links}]\ninertia: {inertia}\ncog: {cog}\n"


def test_progress_hook_names_each_stage_and_changes_nothing() -> None:
    spec = parse_spec(chain("perp par", inertia=1), "c.yaml")
    stages: list[str] = []
    with_hook = derive(spec, stages.append)
    assert stages == ["M", "compaction", "C and B"]
    assert dict(with_hook.matrices) == dict(derive(spec).matrices)


def test_estimate_grows_with_links_and_spatial_joints() -> None:
    small = budget.estimate_seconds(parse_spec(chain("perp par"), "a.yaml"))
    planar6 = budget.estimate_seconds(parse_spec(chain("par par par par par", inertia=1), "b.yaml"))
    spatial6 = budget.estimate_seconds(parse_spec(chain("perp perp perp perp perp", inertia=1), "c.yaml"))
    assert small < 1 < planar6 < spatial6


LIMITS = [
    ("within", chain("par"), 3, None),
    ("at", chain("par par"), 3, None),
    (
        "above",
        chain("par par perp"),
        3,
        "SPEC: links: 4 links is more than the limit of 3 (expected time: 1 s); --max-links 4 or --no-limit lifts it",
    ),
]


@pytest.mark.parametrize(("case", "text", "limit", "message"), LIMITS, ids=[c[0] for c in LIMITS])
def test_link_limit(case: str, text: str, limit: int, message: str | None, tmp_path: Path) -> None:
    spec = parse_spec(text, "SPEC")
    if message is None:
        budget.check_links([spec], limit)
    else:
        with pytest.raises(budget.LimitError) as info:
            budget.check_links([spec], limit)
        assert str(info.value) == message
    budget.check_links([spec], None)  # no limit


@pytest.mark.parametrize(
    ("seconds", "words"), [(0.2, "1 s"), (42, "42 s"), (200, "3 minutes"), (7200, "2 hours"), (1e9, "days or more")]
)
def test_duration_words(seconds: float, words: str) -> None:
    assert budget.duration(seconds) == words


def _address_space() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
    raise AssertionError("no VmSize")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the address space from /proc")
def test_memory_limit_stops_a_derivation_with_a_clear_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A derivation that outgrows the worker's memory limit stops with one line and writes nothing."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "grows.yaml"
    spec.write_text(chain("perp par perpz", inertia=1, name="grows"), encoding="utf-8")
    limit = _address_space() + (32 << 20)  # the worker is forked from here: 32 MiB more than we use now
    monkeypatch.setattr(budget, "WORKER_SECONDS", 0.0)
    monkeypatch.setattr(budget, "memory_limit", lambda workers: limit)
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out")])
    print(result.stderr)
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {spec}: the derivation of grows (4 links, 2 spatial, inertia) needed more than "
        f"{limit / (1 << 30):.1f} GiB, the memory limit; --no-limit lifts it\n"
    )
    assert not (tmp_path / "out").exists()
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out"), "--no-limit", "-q"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "grows.tex").is_file()


def test_estimate_agrees_with_the_committed_measurements() -> None:
    """bench/estimate-measurements*.json (2 to 8 links, serial and trees): every chain that took more than a
    second is estimated within 4x."""
    import json

    bench = Path(__file__).resolve().parents[1] / "bench"
    entries = [
        entry
        for path in sorted(bench.glob("estimate-measurements*.json"))
        for entry in json.loads(path.read_text())["measurements"]
    ]
    checked = 0
    for entry in entries:
        seconds = entry["measured"]["seconds"] if entry["measured"] else None
        if seconds is None or seconds < 1:
            continue
        # the estimate reads a chain's structure, not its numbers; the older samples' numbers were drawn for
        # timing, and some of their inertia tensors are no body's, which a spec now refuses
        structure = re.sub(r"(?m)^values: .*\n?", "", entry["spec"])
        estimate = budget.estimate_seconds(parse_spec(structure, "sample.yaml"))
        assert seconds / 4 <= estimate <= seconds * 4, (entry["spec"], seconds, estimate)
        checked += 1
    assert checked >= 30
