"""Results compact enough to publish: operation counts no larger than the published documents'."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from chaindyn_cli.check.published import load_published
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.model.spec import find_specs, load_spec

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO.parent / "shared" / "reference" / "threelink"
# Totals of the published documents (sympy.count_ops over M, the published G vectors, C and B, grouped
# constants counted once), as measured from ../shared/reference and quoted in the issue.
PUBLISHED_TOTALS = {"dneplanar3": 313, "dneperppar3": 368, "dneperzpar3": 414, "dnetypeA3": 109}
ALL_SPECS = find_specs(REPO / "specs")


@pytest.mark.parametrize("name", sorted(PUBLISHED_TOTALS))
def test_no_larger_than_the_published_document(name: str) -> None:
    derivation = derive(load_spec(REPO / "specs" / "threelink" / f"{name}.yaml"))
    assert derivation.operation_count() <= PUBLISHED_TOTALS[name]


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="../shared/reference is absent (a user's fresh clone has none)")
@pytest.mark.parametrize("name", sorted(PUBLISHED_TOTALS))
def test_published_totals_are_what_the_documents_give(name: str) -> None:
    document = load_published(REFERENCE / f"{name}.tex")
    shown = [n for n in ("M", "G_x", "G_y", "G_z", "C", "B") if n in document.matrices]
    total = sum(sp.count_ops(e) for n in shown for e in document.matrices[n])
    total += sum(sp.count_ops(v) for v in document.constants.values())
    assert total == PUBLISHED_TOTALS[name]
    derivation = derive(load_spec(REPO / "specs" / "threelink" / f"{name}.yaml"))
    assert tuple(shown) == derivation.published


@pytest.mark.parametrize("path", ALL_SPECS, ids=[p.stem for p in ALL_SPECS])
def test_angles_combined_and_no_pythagorean_leftovers(path: Path) -> None:
    """No sin^2 or cos^2 (so no sin^2 + cos^2 left over); no cos/sin of a negative leading angle."""
    derivation = derive(load_spec(path))
    for name, matrix in derivation.matrices.items():
        for entry in matrix:
            for node in sp.preorder_traversal(entry):
                if isinstance(node, sp.Pow) and isinstance(node.base, (sp.sin, sp.cos)):
                    pytest.fail(f"{path.stem} {name}: power of a trig function in {entry}")
                if isinstance(node, (sp.sin, sp.cos)):
                    assert node.args[0].could_extract_minus_sign() is False, f"{path.stem} {name}: {node}"
