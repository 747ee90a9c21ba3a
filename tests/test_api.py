"""The Python API for notebooks and scripts: load_spec and derive, returning an immutable result."""

from __future__ import annotations

import dataclasses
import json
import pickle
from pathlib import Path

import pytest
import sympy as sp

import chaindyn_cli
from chaindyn_cli import derive, load_spec
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import parse_spec

SPEC = Path(__file__).resolve().parents[1] / "specs" / "threelink" / "dneplanar3.yaml"


def test_derive_returns_an_immutable_result() -> None:
    d = derive(load_spec(SPEC))
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.spec = None  # type: ignore[misc]
    with pytest.raises(TypeError):
        d.matrices["M"] = sp.ImmutableMatrix([[0]])  # type: ignore[index]
    assert all(isinstance(m, sp.ImmutableMatrix) for m in d.matrices.values())
    assert set(d.matrices) == {"M", "G_x", "G_y", "G_z", "C", "B"}


def test_shapes_and_names() -> None:
    d = derive(load_spec(SPEC))
    assert d.matrices["M"].shape == (3, 3) and d.matrices["B"].shape == (3, 3) and d.matrices["G_x"].shape == (3, 1)
    assert d.angles == (symbols.theta(1), symbols.theta(2), symbols.theta(3))
    names = {s.name for s in d.parameters}
    assert names == {"L_1", "L_2", "Lcog1", "Lcog2", "Lcog3", "m_1", "m_2", "m_3"}
    # grouped constants only in M; expanded() removes them
    constants = {k for k, _ in d.constants}
    assert d.matrices["M"].free_symbols & constants
    assert not d.expanded("M").free_symbols & constants


def test_derivation_is_deterministic_and_picklable() -> None:
    a, b = derive(load_spec(SPEC)), derive(load_spec(SPEC))
    assert {k: sp.srepr(v) for k, v in a.matrices.items()} == {k: sp.srepr(v) for k, v in b.matrices.items()}
    assert a.constants == b.constants
    copy = pickle.loads(pickle.dumps(a))
    assert copy.matrices["B"] == a.matrices["B"]


def test_public_names() -> None:
    for name in ("load_spec", "derive", "Derivation", "ChainSpec", "ChaindynError", "__version__"):
        assert hasattr(chaindyn_cli, name)


def test_one_link_has_no_b_in_the_api_the_summary_or_the_json(tmp_path: Path) -> None:
    """One link has no products of two rates: Derivation.published, the JSON's "published" and the summary
    leave B out (the summary printed "B 1x0"; Derivation.published named B, which the JSON's "published"
    did not); the document keeps B's section, which says there is none."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main
    from chaindyn_cli.publish.layout import sections

    spec = tmp_path / "u2.yaml"
    spec.write_text("name: u2\nlinks: [{}]\ngravity: g_z\n")
    derivation = derive(load_spec(spec))
    assert derivation.published == ("M", "G_z", "C")
    layout = sections(derivation)
    assert [s.name for s in layout] == ["M", "G_z", "C", "B"] and layout[-1].blocks == () and layout[-1].note
    result = CliRunner().invoke(main, ["derive", str(spec), "--format", "json", "--out", str(tmp_path)])
    assert result.exit_code == 0 and "C 1x1\n" in result.output and "B 1x0" not in result.output, result.output
    assert json.loads((tmp_path / "u2.json").read_text())["published"] == ["M", "G_z", "C"]
    two = derive(parse_spec("name: u3\nlinks: [{}, {relation: par}]\ngravity: g_z\n", "u3.yaml"))
    assert two.published == ("M", "G_z", "C", "B")
