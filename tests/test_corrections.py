"""The "Corrections to the published document" notes (meta.corrections in a spec) name exactly the entries
in which the published document differs from our derivation, and the documents show them.

The published documents are read from ../shared/reference/threelink where present (a fresh clone has
none: the comparison is skipped). That the published entries are the wrong ones, by an independent
engine, is tests/test_reference.py's business.
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable
from pathlib import Path

import pytest

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.check.meaning import same_meaning
from chaindyn_cli.check.published import load_published
from chaindyn_cli.publish.render import render_chain

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO.parent / "shared" / "reference" / "threelink"
ENTRY = re.compile(r"^([A-Za-z]\w*)\((\d+),(\d+)\)")


def corrected_specs() -> list[ChainSpec]:
    return [spec for spec in (load_spec(p) for p in sorted(REPO.glob("specs/**/*.yaml"))) if spec.meta.corrections]


def named_entries(spec: ChainSpec) -> set[tuple[str, int, int]]:
    found = set()
    for note in spec.meta.corrections:
        match = ENTRY.match(note)
        assert match, f"{spec.name}: a correction must start with the entry it names, e.g. B(1,1): {note!r}"
        found.add((match.group(1), int(match.group(2)), int(match.group(3))))
    return found


def test_the_two_perpendicular_chains_carry_corrections() -> None:
    assert sorted(spec.name for spec in corrected_specs()) == ["dneperppar3", "dneperzpar3"]


@pytest.mark.parametrize("spec", corrected_specs(), ids=lambda s: s.name)
def test_the_note_names_exactly_the_entries_that_differ_from_the_published_document(
    spec: ChainSpec, derived: Callable[[ChainSpec], Derivation]
) -> None:
    published_file = REFERENCE / f"{spec.name}.tex"
    if not published_file.is_file():
        pytest.skip(f"{published_file} is not here (a fresh clone has no ../shared)")
    published = load_published(published_file)
    ours = derived(spec)
    rng = random.Random(7)
    differing = set()
    for name in ours.published:
        if name not in published.matrices:
            continue
        mine, theirs = ours.expanded(name), published.expanded(name)
        assert mine.shape == theirs.shape, name
        for i in range(mine.rows):
            for j in range(mine.cols):
                if not same_meaning(mine[i, j], theirs[i, j], rng):
                    differing.add((name, i + 1, j + 1))
    assert differing, f"{spec.name}: agrees with the published document; drop meta.corrections"
    assert named_entries(spec) == differing


@pytest.mark.parametrize("spec", corrected_specs(), ids=lambda s: s.name)
def test_every_format_shows_the_note(spec: ChainSpec, derived: Callable[[ChainSpec], Derivation]) -> None:
    d = derived(spec)
    for fmt in ("tex", "org", "md"):
        text = render_chain(d, fmt)
        heading, item, end = {
            "tex": (r"\paragraph{Corrections to the published document}", r"\item ", r"\end{itemize}"),
            "org": ("* Corrections to the published document", "- ", "\n* "),
            "md": ("## Corrections to the published document", "- ", "\n## "),
        }[fmt]
        assert heading in text, fmt
        start = text.index(heading) + len(heading)
        section = text[start : text.index(end, start)]  # the MATLAB blocks name every entry too
        for name, i, j in named_entries(spec):
            assert f"\n{item}{name}({i},{j}), the coefficient of" in section, (fmt, name)
