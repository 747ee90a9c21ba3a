"""The four published three-link documents (../shared/reference/threelink/*.tex) against derive() and Pinocchio.

derive() reproduces every published M, G and C exactly (symbolically), and every other published entry
too, except for the entries in WRONG: those disagree with Pinocchio, while ours agree with it. The
right values are in CORRECTIONS.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from pin_engine import build_model, lambdify_matrix, pin_matrices, random_configuration, random_parameters
from published_sample import SMALL as GOOD

from chaindyn_cli import ChaindynError, ChainSpec, Derivation, LinkSpec
from chaindyn_cli.check.published import PublishedDocument, load_published, parse_published_tex
from chaindyn_cli.model import symbols

REPO_ROOT = Path(__file__).resolve().parents[1]
REFERENCE = REPO_ROOT / ".." / "shared" / "reference" / "threelink"
if not REFERENCE.is_dir():
    pytest.skip(
        f"published reference documents not found at {REFERENCE} (a fresh clone has no ../shared)",
        allow_module_level=True,
    )

Derive = Callable[[ChainSpec], Derivation]
Entry = tuple[str, str, int, int]  # (document, published name, row, column), 1-based

#: (parents, relations, per-link COG option, gravity) of each published chain.
CHAINS: dict[str, tuple[tuple[int, ...], tuple[str | None, ...], tuple[int, ...], str]] = {
    "dneplanar3": ((0, 1, 2), (None, "par", "par"), (0, 0, 0), "all"),
    "dneperppar3": ((0, 1, 2), (None, "perp", "par"), (0, 0, 0), "all"),
    "dneperzpar3": ((0, 1, 2), (None, "perpz", "par"), (0, 0, 0), "all"),
    "dnetypeA3": ((0, 1, 1), (None, "par", "par"), (1, 0, 0), "g_y"),  # link 1's COG at its end
}

#: The published entries that are wrong. B's columns are the pairs (1,2), (1,3), (2,3): B(1,1) is the
#: coefficient of qd_1 qd_2 in tau_1, B(1,2) that of qd_1 qd_3. B1, B2 repeat B's columns and t_1 is B(1,1).
WRONG: tuple[Entry, ...] = (
    ("dneperppar3", "B", 1, 1),
    ("dneperppar3", "B", 1, 2),
    ("dneperppar3", "B1", 1, 1),
    ("dneperppar3", "B2", 1, 1),
    ("dneperppar3", "t_1", 1, 1),
    ("dneperzpar3", "B", 1, 1),
    ("dneperzpar3", "B", 1, 2),
)

#: The right values of the wrong entries (MATLAB syntax, as in the documents' text expressions).
CORRECTIONS: dict[tuple[str, int, int], str] = {
    ("dneperppar3", 1, 1): "-2*L_1*(L_2*m_3*sin(theta_2) + Lcog2*m_2*sin(theta_2) + Lcog3*m_3*sin(theta_2 + theta_3))"
    " - (L_2^2*m_3 + Lcog2^2*m_2)*sin(2*theta_2) - 2*L_2*Lcog3*m_3*sin(2*theta_2 + theta_3)"
    " - Lcog3^2*m_3*sin(2*theta_2 + 2*theta_3)",
    (
        "dneperppar3",
        1,
        2,
    ): "-2*Lcog3*m_3*sin(theta_2 + theta_3)*(L_1 + Lcog3*cos(theta_2 + theta_3) + L_2*cos(theta_2))",
    ("dneperzpar3", 1, 1): "(L_2^2*m_3 + Lcog2^2*m_2)*sin(2*theta_2) + 2*L_2*Lcog3*m_3*sin(2*theta_2 + theta_3)"
    " + Lcog3^2*m_3*sin(2*theta_2 + 2*theta_3)",
    ("dneperzpar3", 1, 2): "2*Lcog3*m_3*cos(theta_2 + theta_3)*(Lcog3*sin(theta_2 + theta_3) + L_2*sin(theta_2))",
}

#: Temporaries with no meaning of their own (pieces of t_1 in the generator); no expression uses them.
UNCOMPARED: dict[str, set[str]] = {"dneperppar3": {"t_2", "t_3"}}
#: Published names that stand for one of our matrices: name -> (matrix, rows, columns) as slices.
ALIASES: dict[str, tuple[str, slice, slice]] = {
    "B1": ("B", slice(None), slice(0, 1)),
    "B2": ("B", slice(None), slice(1, 2)),
    "B3": ("B", slice(None), slice(2, 3)),
    "t_1": ("B", slice(0, 1), slice(0, 1)),
}
POINTS = 6


def chain_spec(name: str) -> ChainSpec:
    parents, relations, cogs, gravity = CHAINS[name]
    links = tuple(
        LinkSpec(index=i + 1, parent=p, relation=r, cog=Fraction(c))
        for i, (p, r, c) in enumerate(zip(parents, relations, cogs))
    )
    return ChainSpec(name=name, title=name, links=links, gravity=gravity)


@functools.cache
def document(name: str) -> PublishedDocument:
    return load_published(REFERENCE / f"{name}.tex")


def meaning(name: str) -> tuple[str, slice, slice]:
    """Which part of which of our matrices a published name stands for."""
    return ALIASES.get(name, (name, slice(None), slice(None)))


def compared_names(doc: str) -> list[str]:
    return [name for name in document(doc).matrices if name not in UNCOMPARED.get(doc, set())]


def all_entries() -> list[Entry]:
    entries = []
    for doc in CHAINS:
        for name in compared_names(doc):
            rows, cols = document(doc).matrices[name].shape
            entries.extend((doc, name, i + 1, j + 1) for i in range(rows) for j in range(cols))
    return entries


def symbolically_equal(a: sp.Expr, b: sp.Expr) -> bool:
    """a == b as functions: sufficient test first (expand after expand_trig), simplify as a fallback."""
    difference = sp.expand(sp.expand_trig(a - b))
    return difference == 0 or sp.simplify(difference) == 0


class Evidence:
    """Ours, theirs and Pinocchio's value of one published entry at random parameters and angles."""

    def __init__(self, doc: str, derived: Derive) -> None:
        self.spec = chain_spec(doc)
        self.derivation = derived(self.spec)
        self.document = document(doc)
        self._ours: dict[str, Callable[[np.ndarray, dict[sp.Symbol, float]], np.ndarray]] = {}
        self._theirs: dict[str, Callable[[np.ndarray, dict[sp.Symbol, float]], np.ndarray]] = {}
        rng = np.random.default_rng(sum(map(ord, doc)))
        self.points = []
        for _ in range(POINTS):
            values = random_parameters(self.spec, rng)
            q, _ = random_configuration(self.spec, rng)
            self.points.append((q, values, pin_matrices(build_model(self.spec, values), q)))

    def values(self, name: str, row: int, col: int) -> list[tuple[float, float, float]]:
        """(ours, theirs, Pinocchio) at every point."""
        if name not in self._theirs:
            self._theirs[name] = lambdify_matrix(self.document.expanded(name), self.spec)
        ours_name, rows, cols = meaning(name)
        if ours_name not in self._ours:
            self._ours[ours_name] = lambdify_matrix(self.derivation.expanded(ours_name), self.spec)
        out = []
        for q, values, pin in self.points:
            ours = self._ours[ours_name](q, values)[rows, cols][row - 1, col - 1]
            theirs = self._theirs[name](q, values)[row - 1, col - 1]
            out.append((float(ours), float(theirs), float(pin[ours_name][rows, cols][row - 1, col - 1])))
        return out


_EVIDENCE: dict[str, Evidence] = {}


@pytest.fixture
def evidence(derived: Derive) -> Callable[[str], Evidence]:
    def get(doc: str) -> Evidence:
        if doc not in _EVIDENCE:
            _EVIDENCE[doc] = Evidence(doc, derived)
        return _EVIDENCE[doc]

    return get


def test_the_four_documents_are_there() -> None:
    assert sorted(p.stem for p in REFERENCE.glob("*.tex")) == sorted(CHAINS)


@pytest.mark.parametrize("doc", CHAINS)
def test_header_matches_chain(doc: str) -> None:
    published, spec = document(doc), chain_spec(doc)
    assert published.name == doc
    assert published.nlinks == spec.numlinks == 3
    published_g = {name for name in published.matrices if name.startswith("G_")}
    assert published_g == {f"G_{w}" for w in spec.gravity_axes}
    if published.type_line is None:  # the older generator of dnetypeA3: no header
        assert doc == "dnetypeA3"
        assert published.metadata == {}
    else:
        assert published.relations == spec.relations[1:]
        assert published.metadata["cog"] == "0"
        assert published.metadata["inertia"] == "0"
        assert published.metadata["numlinks"] == "3"
        assert published.metadata["gravity"] == spec.gravity


@pytest.mark.parametrize("doc", CHAINS)
def test_spec_file_is_the_published_chain(doc: str) -> None:
    """The repository's spec of the same name describes the chain this module checks."""
    from chaindyn_cli import load_spec

    path = next(iter(REPO_ROOT.glob(f"specs/**/{doc}.yaml")), None)
    if path is None:
        pytest.skip(f"no specs/**/{doc}.yaml yet")
    spec, expected = load_spec(path), chain_spec(doc)
    assert (spec.name, spec.links, spec.inertia, spec.gravity) == (
        expected.name,
        expected.links,
        expected.inertia,
        expected.gravity,
    )


@pytest.mark.parametrize(
    ("doc", "name"),
    [(doc, name) for doc in CHAINS for name in ("M", "G_x", "G_y", "G_z", "C") if name in document(doc).matrices],
)
def test_published_m_g_c_reproduced_symbolically(doc: str, name: str, derived: Derive) -> None:
    ours = derived(chain_spec(doc)).expanded(name)
    theirs = document(doc).expanded(name)
    assert ours.shape == theirs.shape
    for i in range(ours.rows):
        for j in range(ours.cols):
            assert symbolically_equal(ours[i, j], theirs[i, j]), f"{doc} {name}({i + 1},{j + 1})"


@pytest.mark.parametrize("entry", WRONG, ids=["{}-{}({},{})".format(*e) for e in WRONG])
def test_wrong_published_entry(entry: Entry, evidence: Callable[[str], Evidence]) -> None:
    """Ours equals Pinocchio's at every point, the published value differs from it at every point."""
    doc, name, row, col = entry
    for ours, theirs, pin in evidence(doc).values(name, row, col):
        scale = max(1.0, abs(pin))
        assert abs(ours - pin) <= 1e-9 * scale
        assert abs(theirs - pin) > 1e-3 * scale, f"published {doc} {name}({row},{col}) agrees with Pinocchio here"


@pytest.mark.parametrize("doc", CHAINS)
def test_all_other_published_entries_agree(doc: str, evidence: Callable[[str], Evidence]) -> None:
    assert {"M", "C", "B"} <= set(compared_names(doc))
    for entry in all_entries():
        if entry[0] != doc or entry in WRONG:
            continue
        _, name, row, col = entry
        for ours, theirs, pin in evidence(doc).values(name, row, col):
            scale = max(1.0, abs(pin))
            assert abs(ours - pin) <= 1e-9 * scale, f"ours {entry}"
            assert abs(theirs - pin) <= 1e-9 * scale, f"published {entry}"


@pytest.mark.parametrize(("doc", "row", "col"), list(CORRECTIONS), ids=["{}-B({},{})".format(*k) for k in CORRECTIONS])
def test_corrections_are_ours(doc: str, row: int, col: int, derived: Derive) -> None:
    """The right values stated in CORRECTIONS are exactly our B entries."""
    right = sp.parse_expr(CORRECTIONS[(doc, row, col)].replace("^", "**"), local_dict=symbols.parse_names(3))
    ours = derived(chain_spec(doc)).expanded("B")[row - 1, col - 1]
    assert symbolically_equal(ours, right)
    assert not symbolically_equal(document(doc).expanded("B")[row - 1, col - 1], right)


def test_wrong_entries_are_exactly_the_published_b_row_1_of_the_perpendicular_chains() -> None:
    """The columns B1, B2, B3 and t_1 repeat B; nothing else refers to the pieces t_2, t_3."""
    published = document("dneperppar3")
    b = published.matrices["B"]
    for k in (1, 2, 3):
        assert published.matrices[f"B{k}"] == b[:, k - 1]
    assert published.matrices["t_1"][0, 0] == b[0, 0]
    temporaries = {symbols.temporary(k) for k in (1, 2, 3)}
    assert set(published.temporaries) == temporaries
    assert not any(m.free_symbols & temporaries for m in published.matrices.values())
    assert set(published.matrices) - set(compared_names("dneperppar3")) == {"t_2", "t_3"}
    wrong_b = {(doc, row, col) for doc, name, row, col in WRONG if name == "B"}
    assert wrong_b == set(CORRECTIONS)


# ---------------------------------------------------------------------------------------------------
# The reader itself
# ---------------------------------------------------------------------------------------------------


def test_constants_in_both_spellings_are_our_symbols() -> None:
    assert set(document("dnetypeA3").constants) == {symbols.constant(1)}  # published as a1
    assert set(document("dneperppar3").constants) == {symbols.constant(k) for k in (1, 2, 3, 4)}
    assert set(document("dneplanar3").constants) == {symbols.constant(k) for k in (1, 3, 4)}
    a1 = document("dnetypeA3").constants[symbols.constant(1)]
    l1, m1 = symbols.length(1), symbols.mass(1)
    assert a1.coeff(l1**2 * m1) == 1  # the symbols are ours, assumptions included
    assert symbols.constant(1) in document("dnetypeA3").matrices["M"][0, 0].free_symbols
    assert document("dnetypeA3").expanded("M").free_symbols.isdisjoint({symbols.constant(1)})


def test_column_major_and_shapes() -> None:
    published = document("dneplanar3")
    assert published.matrices["M"].shape == (3, 3)
    assert published.matrices["G_x"].shape == (3, 1)
    b = published.matrices["B"]  # 2nd text line is B(2,1) = 0, 3rd is B(3,1) = 2 L_2 Lcog3 m_3 s_3
    assert b[1, 0] == 0
    assert b[2, 0] == 2 * symbols.length(2) * symbols.cog_length(3) * symbols.mass(3) * sp.sin(symbols.theta(3))


def test_parse_small_document() -> None:
    published = parse_published_tex(GOOD, "dir/small.tex")
    assert published.name == "small"
    m = published.matrices["M"]
    assert m[1, 0] == 0 and m[0, 1] == symbols.length(1) ** 2 * symbols.mass(2)
    assert published.expanded("M")[0, 0] == symbols.mass(1) + symbols.mass(2)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        (GOOD.replace("% cos(theta_2)\n", ""), "M is 2 x 2 but has 3 text expressions"),
        (GOOD.replace("cos(theta_2)", "cos(theta_2"), "line 8: M(2,2): unbalanced parentheses"),
        (GOOD.replace("cos(theta_2)", "cos(theta_2) m_1"), "cannot parse"),
        (GOOD.replace("cos(theta_2)", "foo(theta_2)"), "unknown name 'foo'"),
        (GOOD.replace("cos(theta_2)", "__import__('os')"), "unexpected character"),
        (GOOD.replace("m_1\n\\]", "m_1\n"), "has no closing"),
        (GOOD.replace("z & w", "z"), "rows of different lengths"),
        ("nothing here\n", "no \\[NAME= ... \\] blocks"),
    ],
)
def test_parse_errors_name_the_file(text: str, problem: str) -> None:
    with pytest.raises(ChaindynError) as caught:
        parse_published_tex(text, "bad.tex")
    assert str(caught.value).startswith("bad.tex: ")
    assert problem in str(caught.value)


def test_a_type_line_it_cannot_read_is_a_note_not_an_error() -> None:
    """No check uses the Type= line: one with a relation the reader does not know is noted, with its line, and
    the document is read."""
    published = parse_published_tex("Type= $\\bot \\parallel $\n" + GOOD, "odd.tex")
    assert published.relations is None
    assert published.header_notes == ("line 1: unknown relation '\\\\bot' in the Type= line",)
    assert published.matrices["M"].shape == (2, 2)


@pytest.mark.parametrize("column", [0, 4, 10])
def test_a_column_of_b_the_chain_does_not_have_is_refused(tmp_path: Path, column: int) -> None:
    """B0 was compared with B's last column (B[:, -1]) and crashed Pinocchio's evidence; B4 of a three-link
    chain passed unchecked: one line naming the file, the line and the column."""
    from chaindyn_cli.check.compare import compare_reference

    text = (REFERENCE / "dneperppar3.tex").read_text(encoding="utf-8")
    assert "\n\\[B2=\n" in text
    (tmp_path / "dneperppar3.tex").write_text(text.replace("\n\\[B2=\n", f"\n\\[B{column}=\n"), encoding="utf-8")
    line = text.split("\n").index("\\[B2=") + 1
    with pytest.raises(ChaindynError) as caught:
        compare_reference({"dneperppar3": chain_spec("dneperppar3")}, tmp_path, tmp_path)
    assert str(caught.value) == (
        f"{tmp_path / 'dneperppar3.tex'}: line {line}: B{column}: no such column of B"
        " (a chain of 3 links has columns B1 to B3)"
    )
