"""The .json of a chain is enough to compute with: the README's example, run as written, gives Pinocchio's tau."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from click.testing import CliRunner
from pin_engine import build_model, inverse_dynamics, random_parameters

from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.engine.routines import build_routines
from chaindyn_cli.model.spec import load_spec, parse_spec
from chaindyn_cli.publish.json_doc import chain_json

REPO = Path(__file__).resolve().parents[1]
PERPPAR = REPO / "specs" / "threelink" / "dneperppar3.yaml"
TREE = (
    "name: tree4\nlinks: [{}, {relation: perp}, {relation: perpz, parent: 1}, {relation: par, parent: 2}]\ncog: 1/2\n"
)
ONE_LINK = "name: single\nlinks: [{}]\ninertia: 1\n"
#: parameters named as sympy's own functions and constants, which a plain sympify reads as those
SYMPY_NAMES = "name: names\nlinks: [{}, {relation: perp, cog: [zeta, N, S]}]\ninertia: 1\n"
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


#: sympy's names as parameters of which some have no effect (zcog1 as zeta, Ixx1): the JSON's "zeroed"
ZEROED_NAMES = (
    "name: zn\nlinks: [{cog: [N, S, zeta]}, {relation: perp, cog: [0, O, Q]}, {relation: par}]\ninertia: full\n"
)


@pytest.mark.parametrize(
    "spec_text",
    [None, TREE, ONE_LINK, SYMPY_NAMES, ZEROED_NAMES],
    ids=["dneperppar3", "tree4-cog-half", "one-link", "sympy-names", "zeroed-sympy-names"],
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
        # the example's names read the regressor's definitions too: the chain's, none of sympy's nor free ones
        "for text in doc['regressor']['definitions'].values():\n"
        "    read = sp.sympify(text, locals=own)\n"
        "    assert all(a in own.values() or a.is_Rational for a in read.atoms()), text\n"
        "    assert not read.atoms(sp.Function), text\n"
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


# -- every expression reads back in the names the document declares ---------------------------------------

#: what sympy has of its own under a name a chain's parameter may have (a plain sympify reads these as sympy's)
SYMPY_OWN = ("N", "S", "E", "I", "O", "Q", "beta", "gamma", "zeta", "pi", "Lambda", "Sum")
#: specs whose parameters include some without effect on the motion, named as sympy's own where the spec
#: allows it: COG components along a joint's axis (zcog1 as zeta, Q), inertia about the first axis (Ixx1),
#: offsets, a joint's place, values and rotors
ZEROED_SPECS = {
    "full-sympy-names": ZEROED_NAMES,
    "full-offsets": "name: zo\nlinks: [{cog: [N, S, zeta]}, {relation: perp, cog: [0, O, Q], offset: d},"
    " {relation: par, offset: d}]\ninertia: full\n",
    "perpz-vector": "name: pz\nlinks: [{}, {relation: perpz, cog: vector}]\ninertia: full\ncog: vector\n",
    "offsets-floor": "name: of\nlinks: [{offset: d}, {relation: perp, offset: d},"
    " {relation: perpz, cog: [0, gamma, zeta]}]\ninertia: full\ngravity: g_z\n",
    "at-values-rotors": "name: av\nlinks: [{cog: [0, 0, N]}, {relation: perp}, {relation: perpz, at: [L_2, 0, h]}]\n"
    "inertia: full\narmature: 1\nvalues: {L_1: 0.5, Iyy1: 1/3}\n",
}


def _strings(content: object) -> list[str]:
    if isinstance(content, str):
        return [content]
    if isinstance(content, list):
        return [s for item in content for s in _strings(item)]
    if isinstance(content, dict):
        return [s for item in content.values() for s in _strings(item)]
    return []


def _expressions(document: dict) -> list[tuple[str, list[str], set[str]]]:
    """(where, the expression strings, the names they may use), by the README's account of each key."""
    names = {key: set(document[key]) for key in ("angles", "rates", "accelerations", "gravity", "parameters", "zeroed")}
    motion = names["angles"] | names["rates"] | names["accelerations"] | names["gravity"]
    kinematic = set(document["regressor"]["kinematic"])
    pi = set(document["regressor"]["parameters"])
    geometry = [_strings(link.get(key)) for link in document["links"] for key in ("cog", "offset", "zero", "at")]
    out = [
        (
            "matrices",
            _strings(document["matrices"]),
            names["angles"] | names["parameters"] | set(document["constants"]),
        ),
        ("expanded", _strings(document["expanded"]), names["angles"] | names["parameters"]),
        ("constants", _strings(document["constants"]), names["parameters"]),
        # the spec's names, some of them given numbers
        ("links", _strings(geometry), names["parameters"] | names["zeroed"] | set(document["values"])),
    ]
    for key in ("regressor", "base", "floor"):
        part = document[key]
        out.append((f"{key}.Y", _strings(part["Y"]), motion | kinematic))
        out.append((f"{key}.definitions", _strings(part["definitions"]), names["parameters"] | names["zeroed"]))
        if "regrouping" in part:
            out.append((f"{key}.regrouping", _strings(part["regrouping"]), pi | kinematic))
    assert kinematic <= names["parameters"] | names["zeroed"]
    return out


def assert_reads_in_its_own_names(document: dict) -> None:
    """Every expression, read by sympify with locals made ONLY of the names the document declares, has no free
    symbol it does not declare, and no name in it is sympy's own (a constant, a function other than sin
    and cos, a class) standing in for a parameter."""
    declared = {
        n for key in ("angles", "rates", "accelerations", "gravity", "parameters", "zeroed") for n in document[key]
    }
    declared |= set(document["constants"]) | set(document["regressor"]["parameters"])
    for key in ("base", "floor"):
        declared |= set(document[key]["parameters"])
    own = {name: sp.Symbol(name) for name in declared}
    for where, texts, allowed in _expressions(document):
        for text in texts:
            words = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text)) - {"sin", "cos"}
            assert words <= allowed, (where, text, words - allowed)
            expr = sp.sympify(text, locals=own)
            assert {str(s) for s in expr.free_symbols} <= allowed, (where, text)
            foreign = [a for a in sp.preorder_traversal(expr) if not isinstance(a, (sp.Symbol, sp.Number))]
            assert all(isinstance(a, (sp.Add, sp.Mul, sp.Pow, sp.sin, sp.cos)) for a in foreign), (where, text)


@pytest.mark.parametrize("name", sorted(ZEROED_SPECS))
def test_parameters_without_effect_are_declared_as_zeroed(name: str) -> None:
    """The regressor's definitions named parameters the JSON did not declare (XX_1 = Ixx1 of a first joint
    about z, MZ_1 = zeta m_1 of a COG along it), so the README's sympify read `zeta`, `N`, `S` as sympy's own
    or left free symbols no list declared: now "zeroed" lists them, as the generated code's ZEROED does."""
    spec = parse_spec(ZEROED_SPECS[name] + STAMP, f"{name}.yaml")
    derivation = derive(spec)
    document = json.loads(chain_json(derivation))
    assert document["zeroed"], "each of these chains has parameters without effect"
    assert document["zeroed"] == [p.name for p in build_routines(spec, derivation).zeroed]
    named = {w for d in document["regressor"]["definitions"].values() for w in re.findall(r"[A-Za-z_]\w*", d)}
    assert named - set(document["parameters"]) <= set(document["zeroed"])
    assert named & set(document["zeroed"]), "the definitions name some of them"
    assert_reads_in_its_own_names(document)


def test_every_chains_json_reads_in_its_own_names(spec_path: Path) -> None:
    """There is no JSON in output/ (regenerate writes .tex, .org, .md and code): each spec's JSON, as derive
    writes it."""
    assert_reads_in_its_own_names(json.loads(chain_json(derive(load_spec(spec_path)))))


def test_a_sum_too_long_for_sympify_is_written_in_groups_it_reads_back_exactly() -> None:
    """A Panda's M(1,1) is a sum of 6129 terms: written flat, `a + b + c + ...`, Python nests it a level per
    term and sympify stops with "RecursionError: maximum recursion depth exceeded during compilation" (past
    about 3000 terms). The JSON writes such a sum in parenthesised groups (of 100 terms), in the same order:
    sympify reads it back as the same expression, and no level of the text holds a thousand terms."""
    import sympy as sp

    from chaindyn_cli.publish.json_doc import _rows

    q, m = sp.symbols("theta_1:8"), sp.symbols("m_1:8")
    digits = lambda k: [(k // 3**j) % 3 for j in range(7)]  # distinct for k < 3**7
    terms = [
        (-1) ** k * sp.Rational(k + 1, 7) * m[k % 7] * sp.cos(sp.Add(*(d * a for d, a in zip(digits(k // 7), q))))
        for k in range(6200)
    ]
    entry = sp.Add(*terms)
    assert len(entry.args) > 6000
    ((written,),) = _rows(sp.Matrix([[entry]]))
    assert sp.sympify(written) == entry
    depth, counts = 0, [0]
    for a, b in zip(written, written[1:] + " "):
        if a == "(":
            depth += 1
            counts.append(0)
        elif a == ")":
            depth -= 1
            assert counts.pop() < 1000
        elif a == " " and b in "+-":
            counts[-1] += 1
            assert counts[-1] < 1000, "a level of the text holds a thousand terms"
    assert depth == 0
    short = sp.Add(*terms[:100])
    assert _rows(sp.Matrix([[short]])) == [[sp.sstr(short, order="none")]]  # a sum of 100 terms as before
