"""The family's chains by rule: counts, names, the committed specs, and recognising any numbering of a tree."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from chaindyn_cli.cli import main
from chaindyn_cli.model.family import chain_name, family, identify, spec_text
from chaindyn_cli.model.spec import find_specs, load_spec, parse_spec

REPO = Path(__file__).resolve().parents[1]
GENERIC_STAMP = "14-Dec-2026 00:00:00"


@pytest.mark.parametrize(("links", "count"), [(1, 1), (2, 3), (3, 15), (4, 82), (5, 495)])
def test_counts(links: int, count: int) -> None:
    chains = family(links)
    assert len(chains) == count
    assert len({c.name for c in chains}) == count
    assert len({(c.parents, c.relations) for c in chains}) == count


@pytest.mark.parametrize("links", [2, 3, 4, 5])
def test_every_chain_has_a_title_of_its_own(links: int) -> None:
    """A title is what a master's heading and an index show: trees of one kind and another shape (four links:
    star, fork and hook of par par par) once shared 'branched par par par'."""
    titles = [parse_spec(spec_text(c), f"{c.name}.yaml").title for c in family(links)]
    assert len(set(titles)) == len(titles)


def test_four_links_by_shape() -> None:
    """27 serial, 27 with one branch on link 1 and a child on it, 10 with three branches on link 1, 18 with two
    branches on link 2 - every labelled tree of four nodes up to reordering children, counted by hand."""
    shapes = Counter(c.parents for c in family(4))
    assert shapes == {(0, 1, 2, 3): 27, (0, 1, 2, 1): 27, (0, 1, 1, 1): 10, (0, 1, 2, 2): 18}


def committed() -> dict[str, object]:
    return {spec.name: spec for spec in (load_spec(p) for p in find_specs(REPO / "specs"))}


@pytest.mark.parametrize("links", [2, 3])
def test_two_and_three_links_are_the_committed_chains(links: int) -> None:
    specs = {name: s for name, s in committed().items() if s.numlinks == links}
    chains = {c.name: c for c in family(links)}
    assert set(chains) == set(specs)
    for name, chain in chains.items():
        assert (specs[name].parents, specs[name].relations) == (chain.parents, chain.relations), name


def test_generated_specs_equal_the_committed_ones_except_the_published_four() -> None:
    published = {"dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3"}
    for chain in family(2) + family(3):
        folder = "twolink" if chain.numlinks == 2 else "threelink"
        text = (REPO / "specs" / folder / f"{chain.name}.yaml").read_text()
        if chain.name in published:
            assert text != spec_text(chain, GENERIC_STAMP)  # they carry the published headers
        else:
            assert text == spec_text(chain, GENERIC_STAMP), chain.name


def test_the_committed_four_link_specs_are_the_family_of_four() -> None:
    """specs/fourlink is exactly what `chaindyn family --links 4` writes: nothing missing, added or edited."""
    folder = REPO / "specs" / "fourlink"
    chains = family(4)
    assert sorted(p.name for p in find_specs(folder)) == sorted(f"{c.name}.yaml" for c in chains)
    for chain in chains:
        assert (folder / f"{chain.name}.yaml").read_text() == spec_text(chain, GENERIC_STAMP), chain.name


def test_every_generated_spec_loads_and_says_what_it_is() -> None:
    for chain in family(4):
        spec = parse_spec(spec_text(chain), f"{chain.name}.yaml")
        assert (spec.name, spec.parents, spec.relations) == (chain.name, chain.parents, chain.relations)


def test_any_numbering_of_a_tree_is_recognised() -> None:
    """Shuffle the children of every chain of four links: the same family chain comes back, with a link map
    that carries each link's parent and relation over."""
    rng = np.random.default_rng(7)
    for chain in family(4):
        n = chain.numlinks
        # a random order that keeps parents before children
        order = [1]
        remaining = list(range(2, n + 1))
        while remaining:
            ready = [i for i in remaining if chain.parents[i - 1] in order]
            pick = ready[int(rng.integers(len(ready)))]
            order.append(pick)
            remaining.remove(pick)
        new_index = {old: k + 1 for k, old in enumerate(order)}
        parents = tuple(0 if old == 1 else new_index[chain.parents[old - 1]] for old in order)
        relations = tuple(chain.relations[old - 1] for old in order)
        found, mapping = identify(parents, relations)
        assert found == chain
        for k, family_link in enumerate(mapping, start=1):
            assert chain.relations[family_link - 1] == relations[k - 1]
            parent = parents[k - 1]
            assert chain.parents[family_link - 1] == (0 if parent == 0 else mapping[parent - 1])


def test_names_follow_the_published_scheme() -> None:
    assert chain_name((0, 1), (None, "perpz")) == "dneperz2"
    assert chain_name((0, 1, 2), (None, "par", "par")) == "dneplanar3"
    assert chain_name((0, 1, 1), (None, "perp", "perpz")) == "dnebrperpperz3"
    assert chain_name((0, 1, 2, 2), (None, "perp", "par", "perpz")) == "dneforkperpparperz4"


@pytest.mark.parametrize("links", [1, 2, 3, 4])
def test_every_spec_the_family_writes_loads(links: int) -> None:
    """Every chain's spec text is a spec (family --links 1 wrote dne1 with an empty title, which derive refused:
    'title: must be a non-empty string')."""
    for chain in family(links):
        spec = parse_spec(spec_text(chain, GENERIC_STAMP), f"{chain.name}.yaml")
        assert (spec.name, spec.parents, spec.relations) == (chain.name, chain.parents, chain.relations)


def test_cli_family(tmp_path: Path) -> None:
    runner = CliRunner()
    listed = runner.invoke(main, ["family", "--links", "3"])
    assert listed.exit_code == 0 and listed.output.endswith("15 chains of 3 links: 9 unbranched, 6 branched\n")
    written = runner.invoke(main, ["family", "--links", "4", "--out", str(tmp_path / "fourlink")])
    assert written.exit_code == 0, written.output
    assert len(list((tmp_path / "fourlink").glob("*.yaml"))) == 82
    assert runner.invoke(main, ["family", "--links", "0"]).exit_code == 2
    one = runner.invoke(main, ["family", "--links", "1"])  # it said "1 chains of 1 links"
    assert one.exit_code == 0 and one.output.endswith("1 chain of 1 link: 1 unbranched, 0 branched\n"), one.output
    assert runner.invoke(main, ["family", "--links", "1", "--out", str(tmp_path / "one")]).exit_code == 0
    derived = runner.invoke(main, ["derive", str(tmp_path / "one" / "dne1.yaml"), "--out", str(tmp_path / "o1")])
    assert derived.exit_code == 0 and derived.output.startswith("dne1: none (one joint)  1 link; M 1x1,"), (
        derived.output
    )


def test_family_out_does_not_replace_an_edited_spec_unasked(tmp_path: Path) -> None:
    """Specs are inputs: one the user edited stays, with one line naming it, unless --force; the rest of the
    folder is not touched either (all or nothing)."""
    runner = CliRunner()
    out = tmp_path / "two"
    first = runner.invoke(main, ["family", "--links", "2", "--out", str(out)])
    assert first.output == f"3 chains of 2 links in {out}: 3 unbranched, 0 branched; 3 written, 0 unchanged\n"
    edited = out / "dneperp2.yaml"
    edited.write_text(edited.read_text(encoding="utf-8") + "cog: 0.5\n", encoding="utf-8")
    (out / "dnepar2.yaml").unlink()
    refused = runner.invoke(main, ["family", "--links", "2", "--out", str(out)])
    assert refused.exit_code == 2
    message = f"{edited}: differs from the family's spec; not replaced without --force"
    assert refused.stderr == f"chaindyn: error: {message}\n"
    assert edited.read_text(encoding="utf-8").endswith("cog: 0.5\n") and not (out / "dnepar2.yaml").exists()
    forced = runner.invoke(main, ["family", "--links", "2", "--out", str(out), "--force"])
    assert forced.exit_code == 0 and forced.output.endswith("; 2 written, 1 unchanged\n")
    assert "cog: 0.5" not in edited.read_text(encoding="utf-8")


def test_family_out_another_day_keeps_the_specs_it_wrote(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The specs carry the day they were written; run again on another day, they are still the family's:
    unchanged, not refused as edited."""
    from chaindyn_cli.model import family

    out = tmp_path / "two"
    monkeypatch.setattr(family, "_today", lambda: "01-Jan-2026 00:00:00")
    assert CliRunner().invoke(main, ["family", "--links", "2", "--out", str(out)]).exit_code == 0
    monkeypatch.setattr(family, "_today", lambda: "02-Jan-2026 00:00:00")
    again = CliRunner().invoke(main, ["family", "--links", "2", "--out", str(out)])
    assert again.exit_code == 0, again.output
    assert again.output.endswith("; 0 written, 3 unchanged\n")
    assert "datetime: 01-Jan-2026 00:00:00" in (out / "dnepar2.yaml").read_text(encoding="utf-8")


def test_family_dates_follow_source_date_epoch_and_force_mends_a_bad_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SOURCE_DATE_EPOCH stamps the specs as it stamps the chain files (its day, at midnight); a spec whose
    date was edited into no date is refused as edited, and --force writes it with a good one (keeping the
    bad text would leave a spec that does not load)."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "86400")  # 2 January 1970
    out = tmp_path / "two"
    assert CliRunner().invoke(main, ["family", "--links", "2", "--out", str(out)]).exit_code == 0
    spec = out / "dnepar2.yaml"
    assert "  datetime: 02-Jan-1970 00:00:00\n" in spec.read_text(encoding="utf-8")
    spec.write_text(spec.read_text(encoding="utf-8").replace("02-Jan-1970 00:00:00", "32-Foo-2026 99:00:00"))
    refused = CliRunner().invoke(main, ["family", "--links", "2", "--out", str(out)])
    assert refused.exit_code == 2 and "dnepar2.yaml: differs from the family's spec" in refused.stderr
    forced = CliRunner().invoke(main, ["family", "--links", "2", "--out", str(out), "--force"])
    assert forced.exit_code == 0 and forced.output.endswith("; 1 written, 2 unchanged\n"), forced.output
    assert "  datetime: 02-Jan-1970 00:00:00\n" in spec.read_text(encoding="utf-8")
    assert load_spec(spec).meta.datetime == "02-Jan-1970 00:00:00"
