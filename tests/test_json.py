"""The .json of a chain is enough to compute with: the README's example, run as written, gives Pinocchio's tau."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from pin_engine import build_model, inverse_dynamics, random_parameters

from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.model.spec import load_spec, parse_spec
from chaindyn_cli.publish.json_doc import chain_json

REPO = Path(__file__).resolve().parents[1]
PERPPAR = REPO / "specs" / "threelink" / "dneperppar3.yaml"
TREE = (
    "name: tree4\nlinks: [{}, {relation: perp}, {relation: perpz, parent: 1}, {relation: par, parent: 2}]\ncog: 1/2\n"
)
ONE_LINK = "name: single\nlinks: [{}]\ninertia: 1\n"
#: parameters named as sympy's own functions and constants, which a plain sympify reads as those
SYMPY_NAMES = "name: names\nlinks: [{}, {relation: perp, cog: [beta, N, S]}]\ninertia: 1\n"
STAMP = "meta: {datetime: 01-Jan-2026 00:00:00}\n"


def readme_example() -> str:
    """The README's Python block that computes tau from the JSON."""
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    found = [block for block in blocks if "B_products" in block]
    assert len(found) == 1, "the README should have one example computing tau from the JSON"
    return found[0]


def test_readme_example_is_short() -> None:
    lines = [line for line in readme_example().splitlines() if line.strip()]
    assert len(lines) <= 11  # two imports and ten lines at most


@pytest.mark.parametrize(
    "spec_text", [None, TREE, ONE_LINK, SYMPY_NAMES], ids=["dneperppar3", "tree4-cog-half", "one-link", "sympy-names"]
)
def test_readme_example_computes_the_torques_pinocchio_does(tmp_path: Path, spec_text: str | None) -> None:
    if spec_text is None:
        spec_file = PERPPAR
    else:
        spec_file = tmp_path / "spec.yaml"
        spec_file.write_text(spec_text + STAMP, encoding="utf-8")
    spec = load_spec(spec_file)
    result = CliRunner().invoke(main, ["derive", str(spec_file), "--out", str(tmp_path), "--format", "json"])
    assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / f"{spec.name}.json").read_text(encoding="utf-8"))

    rng = np.random.default_rng(7)
    values = random_parameters(spec, rng)
    by_name = {str(symbol): value for symbol, value in values.items()}
    cases = []
    for _ in range(3):
        q, qd, qdd = (rng.uniform(-2, 2, spec.numlinks) for _ in range(3))
        g = rng.uniform(-10, 10, 3)
        p = [by_name[name] for name in document["parameters"]]
        cases.append([q.tolist(), qd.tolist(), qdd.tolist(), g.tolist(), p])
    (tmp_path / "points.json").write_text(json.dumps(cases), encoding="utf-8")
    example = readme_example().replace('"dneperppar3.json"', f'"{spec.name}.json"')
    check = (
        "\nfor case in json.load(open('points.json')):\n"
        "    print('tau', json.dumps([float(x) for row in torques(*case) for x in row]))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", example + check], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stderr
    printed = [json.loads(line[4:]) for line in run.stdout.splitlines() if line.startswith("tau ")]
    assert run.stdout.splitlines()[0].startswith("[[")  # the example's own print: a column of torques
    chain = build_model(spec, values)
    for (q, qd, qdd, g, _), ours in zip(cases, printed):
        reference = inverse_dynamics(chain, np.array(q), np.array(qd), np.array(qdd), np.array(g))
        np.testing.assert_allclose(ours, reference, rtol=1e-9, atol=1e-9)


def test_symbol_lists_and_rate_pairs() -> None:
    derivation = derive(parse_spec(TREE + STAMP, "tree4.yaml"))
    document = json.loads(chain_json(derivation))
    assert document["parameters"] == [str(p) for p in derivation.parameters]
    assert document["parameters"][:4] == ["L_1", "m_1", "L_2", "m_2"]  # cog 1/2: no Lcog_i
    assert document["angles"] == ["theta_1", "theta_2", "theta_3", "theta_4"]
    assert document["rates"] == ["thetad_1", "thetad_2", "thetad_3", "thetad_4"]
    assert document["accelerations"] == ["thetadd_1", "thetadd_2", "thetadd_3", "thetadd_4"]
    assert document["gravity"] == ["g_x", "g_y", "g_z"]
    assert document["B_products"] == [[1, 2], [1, 3], [1, 4], [2, 3], [2, 4], [3, 4]]
    assert len(document["matrices"]["B"][0]) == len(document["B_products"])
    assert set(document["expanded"]) == set(document["matrices"]) == {"M", "G_x", "G_y", "G_z", "C", "B"}
    constants = set(document["constants"])
    assert constants, "a four-link tree has grouped constants"
    for rows in document["expanded"].values():
        assert not any(re.search(rf"\b{c}\b", entry) for c in constants for row in rows for entry in row)


def test_one_link_chain_has_no_rate_products() -> None:
    document = json.loads(chain_json(derive(parse_spec(ONE_LINK + STAMP, "single.yaml"))))
    assert document["B_products"] == []
    assert document["matrices"]["B"] == [[]]  # one row, no columns
    assert "B" not in document["published"]  # as the documents show it


def test_values_are_the_specs_numbers_exactly() -> None:
    """ "values": each number of the spec's values:, as JSON reads it back to the same rational."""
    spec = parse_spec(
        "name: valued\nlinks:\n  - {}\n  - {relation: perp}\ncog: 0\ninertia: 0\n"
        "values: {L_1: 0.425, m_1: 3, Lcog1: 0.1, m_2: 1/3}\n",
        "valued.yaml",
    )
    document = json.loads(chain_json(derive(spec)))
    assert document["values"] == {"L_1": 0.425, "m_1": 3, "Lcog1": 0.1, "m_2": "1/3"}
    assert json.loads(chain_json(derive(load_spec(REPO / "specs" / "twolink" / "dnepar2.yaml"))))["values"] == {}


def test_links_are_the_chain_as_the_spec_gives_it() -> None:
    """ "links": the family's keys always; a COG vector, an offset, a zero angle, a reversed axis and a joint's
    place where the spec has them (they were left out, and a COG vector written as '0')."""
    spec = parse_spec(
        "name: geo\nlinks:\n  - {}\n  - {relation: perp, offset: d, zero: 30}\n  - {relation: par, cog: [x, 0.5, zc]}\n"
        "  - {relation: perpz, axis: -1, at: [L_3, 1/4, h]}\n",
        "geo.yaml",
    )
    assert json.loads(chain_json(derive(spec)))["links"] == [
        {"index": 1, "parent": 0, "relation": None, "cog": "0"},
        {"index": 2, "parent": 1, "relation": "perp", "cog": "0", "offset": "d_2", "zero": "30"},
        {"index": 3, "parent": 2, "relation": "par", "cog": ["x", "0.5", "zc"]},
        {"index": 4, "parent": 3, "relation": "perpz", "cog": "0", "axis": -1, "at": ["L_3", "0.25", "h"]},
    ]
