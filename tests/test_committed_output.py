"""The committed output/: every text expression in every chain's .tex reads back to the derived entry, and
the base-parameter section to the regressor's Y_b and base parameters."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from chaindyn_cli.check.published import load_published
from chaindyn_cli.engine.derivation import MATRIX_NAMES, derive
from chaindyn_cli.engine.regressor import regressor
from chaindyn_cli.model.spec import find_specs, load_spec

REPO = Path(__file__).resolve().parents[1]
SPECS = find_specs(REPO / "specs")


@pytest.mark.parametrize("spec_file", SPECS, ids=[p.stem for p in SPECS])
def test_text_expressions_parse_back_to_the_derivation(spec_file: Path) -> None:
    spec = load_spec(spec_file)
    tex = REPO / "output" / spec_file.parent.relative_to(REPO / "specs") / f"{spec.name}.tex"
    document = load_published(tex)
    derivation = derive(spec)
    published = [name for name in MATRIX_NAMES if name in document.matrices]
    assert tuple(published) == derivation.published
    assert dict(document.constants) == dict(derivation.constants)
    for name in published:
        # the text lines use the grouped constants exactly as the derivation does ...
        assert document.matrices[name] == derivation.matrices[name], name
        # ... and mean the same once they are expanded
        difference = document.expanded(name) - derivation.expanded(name)
        assert difference.applyfunc(lambda e: sp.expand(sp.expand_trig(e))) == sp.zeros(*difference.shape), name
    base = regressor(derivation).base
    assert document.matrices["Y_b"] == base.Y  # exactly, in the rates, accelerations and g_x, g_y, g_z
    for beta in base.parameters:
        assert document.matrices[beta.name] == sp.ImmutableMatrix([[base.definitions[beta]]]), beta
    assert set(document.matrices) - set(published) - {"Y_b", *(b.name for b in base.parameters)} == set(
        document.matrices
    ) & {t.name for t in document.temporaries}
