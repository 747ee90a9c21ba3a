"""The 18 published-family specs (specs/twolink, specs/threelink) load, are complete and unique, and the
loader resolves defaults as documented."""

from __future__ import annotations

import itertools
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

from chaindyn_cli.model.spec import (
    GRAVITY_CHOICES,
    RELATIONS,
    ChainSpec,
    LinkSpec,
    Meta,
    find_specs,
    load_spec,
    load_specs,
    parse_spec,
)

SPECS = Path(__file__).resolve().parents[1] / "specs"
FAMILY_FOLDERS = ("twolink", "threelink")  # specs/fourlink is `chaindyn family --links 4` (tests/test_family.py)


def family_specs() -> list[Path]:
    return [path for folder in FAMILY_FOLDERS for path in find_specs(SPECS / folder)]


FIXED_DATETIME = "14-Dec-2026 00:00:00"  # non-published specs: outputs must not depend on the clock
SHORT = {"par": "par", "perp": "perp", "perpz": "perz"}  # how a relation is spelled inside a name


@pytest.fixture(scope="module")
def specs() -> dict[str, ChainSpec]:
    """All shipped specs by name (load_specs also proves the names are unique)."""
    return {spec.name: spec for spec in load_specs(family_specs())}


def test_all_eighteen_load_with_unique_names(specs: dict[str, ChainSpec]) -> None:
    paths = family_specs()
    assert len(paths) == 18
    assert len(specs) == 18
    assert all(find_specs(SPECS / f) == sorted(find_specs(SPECS / f)) for f in FAMILY_FOLDERS)


def test_file_stem_is_the_name() -> None:
    """A file named after its spec is easy to find from an output file."""
    for path in find_specs(SPECS):
        assert load_spec(path).name == path.stem
        assert load_spec(path).source == str(path)


def test_every_file_starts_with_a_comment() -> None:
    for path in find_specs(SPECS):
        assert path.read_text(encoding="utf-8").startswith("# "), path


def test_family_counts_and_shapes(specs: dict[str, ChainSpec]) -> None:
    """3 two-link chains, 9 unbranched and 6 branched three-link chains, each relation combination once."""
    two = [s for s in specs.values() if s.numlinks == 2]
    unbranched = [s for s in specs.values() if s.numlinks == 3 and not s.is_branched]
    branched = [s for s in specs.values() if s.numlinks == 3 and s.is_branched]
    assert (len(two), len(unbranched), len(branched)) == (3, 9, 6)
    assert sorted(s.relations[1:] for s in two) == sorted((r,) for r in RELATIONS)
    assert sorted(s.relations[1:] for s in unbranched) == sorted(itertools.product(RELATIONS, repeat=2))
    assert sorted(s.relations[1:] for s in branched) == sorted(itertools.combinations_with_replacement(RELATIONS, 2))
    assert all(s.parents == (0, 1, 2) for s in unbranched)
    assert all(s.parents == (0, 1, 1) for s in branched)
    assert all(s.parents == (0, 1) for s in two)


def test_folders() -> None:
    assert [p.name for p in find_specs(SPECS / "twolink")] == ["dnepar2.yaml", "dneperp2.yaml", "dneperz2.yaml"]
    assert len(find_specs(SPECS / "threelink")) == 15


PUBLISHED = [
    (
        "dneplanar3",
        ("par", "par"),
        (0, 1, 2),
        "planar 3 link parallel",
        "all",
        Meta("mar21parpar3", "dneplanar3a.org", "21-Mar-2025 17:22:59"),
    ),
    (
        "dneperppar3",
        ("perp", "par"),
        (0, 1, 2),
        "perp par",
        "all",
        Meta("mar21perppar3", "dneperppar3.org", "21-Mar-2025 17:33:00"),
    ),
    (
        "dneperzpar3",
        ("perpz", "par"),
        (0, 1, 2),
        "3 link perpz parallel",
        "all",
        Meta("mar21perzpar3", "dneperzpar3.org", "21-Mar-2025 16:03:37"),
    ),
    ("dnetypeA3", ("par", "par"), (0, 1, 1), "3 link planar branched", "g_y", Meta(datetime="07-Mar-2025 17:16:37")),
]


@pytest.mark.parametrize(("name", "relations", "parents", "title", "gravity", "meta"), PUBLISHED)
def test_published_specs(
    specs: dict[str, ChainSpec],
    name: str,
    relations: tuple[str, str],
    parents: tuple[int, ...],
    title: str,
    gravity: str,
    meta: Meta,
) -> None:
    """The four documented chains reproduce their published headers exactly."""
    spec = specs[name]
    assert spec.relations == (None, *relations)
    assert spec.parents == parents
    assert spec.title == title
    assert spec.gravity == gravity
    assert replace(spec.meta, corrections=()) == meta  # the header fields; corrections: tests/test_corrections.py
    assert (spec.cog, spec.inertia, spec.numlinks) == (0, 0, 3)


def test_published_branched_has_link1_cog_at_its_end(specs: dict[str, ChainSpec]) -> None:
    assert [link.cog for link in specs["dnetypeA3"].links] == [1, 0, 0]
    assert specs["dnetypeA3"].gravity_axes == ("y",)


def test_other_specs_follow_the_scheme(specs: dict[str, ChainSpec]) -> None:
    """Non-published names are derived from the relations; titles spell the relations out."""
    published = {row[0] for row in PUBLISHED}
    for spec in specs.values():
        if spec.name in published:
            continue
        rels = spec.relations[1:]
        prefix = "dnebr" if spec.is_branched else "dne"
        assert spec.name == prefix + "".join(SHORT[r] for r in rels) + str(spec.numlinks)
        assert spec.title == ("branched " if spec.is_branched else "") + " ".join(rels)
        assert spec.meta == Meta(datetime=FIXED_DATETIME)
        assert (spec.cog, spec.inertia, spec.gravity) == (0, 0, "all")
        assert all(link.cog == 0 for link in spec.links)


def test_defaults() -> None:
    spec = parse_spec("name: x\nlinks: [{}, {relation: perp}, {relation: perpz}]\n", "x.yaml")
    assert spec == ChainSpec(
        name="x",
        title="perp perpz",
        links=(
            LinkSpec(1, 0, None, Fraction(0)),
            LinkSpec(2, 1, "perp", Fraction(0)),
            LinkSpec(3, 2, "perpz", Fraction(0)),
        ),
        source="x.yaml",
    )
    assert spec.gravity in GRAVITY_CHOICES and spec.gravity_axes == ("x", "y", "z")
    assert not spec.is_branched


def test_single_link_title_falls_back_to_name() -> None:
    assert parse_spec("name: one\nlinks: [{}]\n", "x.yaml").title == "one"


def test_per_link_cog_overrides_top_level() -> None:
    text = "name: x\ncog: 0.5\nlinks: [{cog: 1}, {parent: 1, relation: par}, {parent: 1, relation: par, cog: 0}]\n"
    spec = parse_spec(text, "x.yaml")
    assert spec.cog == Fraction(1, 2)
    assert [link.cog for link in spec.links] == [Fraction(1), Fraction(1, 2), Fraction(0)]
    assert spec.parents == (0, 1, 1) and spec.is_branched


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0", Fraction(0)),
        ("0.0", Fraction(0)),
        ("1", Fraction(1)),
        ("1.0", Fraction(1)),
        ("0.5", Fraction(1, 2)),
        ("0.1", Fraction(1, 10)),  # exact decimal, not the binary float 0.1000000000000000055...
        ("0.25", Fraction(1, 4)),
        ("1.0e-1", Fraction(1, 10)),
        (".75", Fraction(3, 4)),
    ],
)
def test_cog_converts_to_exact_fraction(text: str, expected: Fraction) -> None:
    spec = parse_spec(f"name: x\ncog: {text}\nlinks: [{{}}, {{relation: par, cog: {text}}}]\n", "x.yaml")
    assert spec.cog == expected and type(spec.cog) is Fraction
    assert spec.links[1].cog == expected and type(spec.links[1].cog) is Fraction


def test_inertia_and_gravity_values() -> None:
    spec = parse_spec("name: x\ninertia: 1\ngravity: g_z\nlinks: [{}]\n", "x.yaml")
    assert (spec.inertia, spec.gravity, spec.gravity_axes) == (1, "g_z", ("z",))


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("21-Mar-2025 17:33:00", "21-Mar-2025 17:33:00"),
        ("'21-Mar-2025 17:33:00'", "21-Mar-2025 17:33:00"),
        ("1-Mar-2025 7:33", "1-Mar-2025 7:33"),  # the published generator's short forms are kept as written
        ("29-Feb-2024 23:59:59", "29-Feb-2024 23:59:59"),
    ],
)
def test_meta_datetime_keeps_text(value: str, expected: str) -> None:
    spec = parse_spec(f"name: x\nlinks: [{{}}]\nmeta:\n  datetime: {value}\n  mfilename: m\n", "x.yaml")
    assert spec.meta == Meta(mfilename="m", datetime=expected)


def test_yaml_features_that_safe_load_accepts() -> None:
    """Anchors, quoting, flow and block style and comments behave as in yaml.safe_load."""
    text = (
        "\ufeff# comment\n"
        "name: 'x-1.a_b'\n"
        'title: &t "a title"\n'
        "links:\n"
        "  - {}\n"
        "  - relation: perp   # block style\n"
        "    parent: 1\n"
        "  - &l {relation: par, parent: 2}\n"
        "meta: {mfilename: *t}\n"
    )
    spec = parse_spec(text, "x.yaml")
    assert (spec.name, spec.title, spec.relations, spec.parents) == (
        "x-1.a_b",
        "a title",
        (None, "perp", "par"),
        (0, 1, 2),
    )
    assert spec.meta.mfilename == "a title"


def test_load_spec_reads_utf8(tmp_path: Path) -> None:
    path = tmp_path / "u.yaml"
    path.write_text("name: u\ntitle: Gelenk über Kreuz\nlinks: [{}]\n", encoding="utf-8")
    assert load_spec(path).title == "Gelenk über Kreuz"
    assert load_spec(str(path)).source == str(path)


def test_find_specs_sorted_and_recursive(tmp_path: Path) -> None:
    for rel in ("b/z.yaml", "a.yaml", "b/a.yaml", "c.yml", "d.txt", "e.yaml~"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("", encoding="utf-8")
    assert find_specs(tmp_path) == [tmp_path / p for p in ("a.yaml", "b/a.yaml", "b/z.yaml", "c.yml")]
    assert find_specs(tmp_path / "b") == [tmp_path / "b/a.yaml", tmp_path / "b/z.yaml"]


def test_find_specs_goes_into_linked_folders_but_not_round_a_loop(tmp_path: Path) -> None:
    """A group linked in from elsewhere (specs/g2 -> ../shared) is read as a linked spec file is: Path.glob
    passed over it without a word. A link to a folder above (g1/up -> ..) is not followed round; hidden
    folders stay out."""
    specs, shared = tmp_path / "specs", tmp_path / "shared"
    for rel in ("specs/g1/a.yaml", "shared/b.yaml", "specs/.hidden/c.yaml"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("", encoding="utf-8")
    (specs / "g2").symlink_to(shared, target_is_directory=True)
    (specs / "g1" / "up").symlink_to(specs, target_is_directory=True)
    assert find_specs(specs) == [specs / "g1/a.yaml", specs / "g2/b.yaml"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1/2", Fraction(1, 2)),
        ("'1/2'", Fraction(1, 2)),
        ("2/3", Fraction(2, 3)),
        ("1/1", 1),
        ("0/5", 0),
        ("0.25", Fraction(1, 4)),
    ],
)
def test_cog_as_the_json_writes_it(text: str, expected: Fraction) -> None:
    """The .json writes cog as an exact fraction ("1/2"); a spec accepts what we write."""
    spec = parse_spec(f"name: x\ncog: {text}\nlinks: [{{}}, {{relation: par, cog: {text}}}]\n", "x.yaml")
    assert spec.cog == expected and spec.links[1].cog == expected


def test_load_specs_keeps_order() -> None:
    paths = [SPECS / "twolink/dneperz2.yaml", SPECS / "twolink/dnepar2.yaml"]
    assert [s.name for s in load_specs(paths)] == ["dneperz2", "dnepar2"]
    assert load_specs([]) == ()
