"""The LaTeX displays say what the text expressions say: every display of every committed chain document
(and of the published documents, where present) read back by check.display - a reader of the legends'
notation that shares nothing with the printers - means, entry by entry, what its `% ` lines mean. The
`% ` lines are what diff, reduce and the tests check against Pinocchio; the displays are what people read."""

from __future__ import annotations

import random
import re
from pathlib import Path

import pytest
import sympy as sp
from click.testing import CliRunner, Result

from chaindyn_cli.check.display import display_mismatches, read_definition, read_display
from chaindyn_cli.check.meaning import same_meaning
from chaindyn_cli.check.published import load_published, parse_published_tex
from chaindyn_cli.cli import main
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols

ROOT = Path(__file__).resolve().parents[1]
CHAIN_DOCUMENTS = sorted(p for p in (ROOT / "output").glob("*/*.tex") if not p.name.endswith("dynamics.tex"))
REFERENCE = ROOT / ".." / "shared" / "reference" / "threelink"
DOCUMENT = ROOT / "output" / "threelink" / "dneperzperz3.tex"
theta, L, m = symbols.theta, symbols.length, symbols.mass


def differences(path_or_text: Path | str, source: str = "d.tex") -> list[str]:
    rng = random.Random(0)
    document = (
        load_published(path_or_text) if isinstance(path_or_text, Path) else parse_published_tex(path_or_text, source)
    )
    found = display_mismatches(document, lambda a, b: same_meaning(a, b, rng))
    return [f"{document.source}: line {m.line}: {m.detail}" for m in found]


def test_every_committed_chain_document_is_here() -> None:
    assert len(CHAIN_DOCUMENTS) == 100


@pytest.mark.parametrize("path", CHAIN_DOCUMENTS, ids=lambda p: p.stem)
def test_every_display_means_what_its_text_says(path: Path) -> None:
    document = load_published(path)
    assert {"M", "C", "B", "Y_b"} <= set(document.displays)  # the base regressor and its parameters too
    assert differences(path) == []


#: The math of a Markdown file (GitHub's ```math fences) and of an org file (\begin{equation*}, as Emacs
#: exports it to LaTeX and MathJax).
MATH = {
    ".md": re.compile(r"^```math\n(.*?)\n```$", re.M | re.S),
    ".org": re.compile(r"^\\begin\{equation\*\}\n(.*?)\n\\end\{equation\*\}$", re.M | re.S),
}


@pytest.mark.parametrize("path", CHAIN_DOCUMENTS, ids=lambda p: p.stem)
def test_markdown_and_org_show_the_equations_the_tex_shows(path: Path) -> None:
    """Every display of the .tex is in the .md and the .org, and says the same there (their matrices are
    laid out a row a line, their long sums as aligned equations): a reader of any format reads one set of
    equations."""
    tex = {name: read_display(latex, name) for name, (_, latex) in load_published(path).displays.items()}
    rng = random.Random(0)
    for suffix, pattern in MATH.items():
        text = path.with_suffix(suffix).read_text(encoding="utf-8")
        shown = dict(filter(None, (read_definition(math, path.stem) for math in pattern.findall(text))))
        assert shown.keys() == tex.keys(), suffix
        for name, meaning in shown.items():
            assert meaning.shape == tex[name].shape and all(
                a == b or same_meaning(a, b, rng) for a, b in zip(meaning, tex[name])
            ), f"{path.with_suffix(suffix).name}: {name}"


@pytest.mark.skipif(not REFERENCE.is_dir(), reason=f"published reference documents not found at {REFERENCE}")
def test_the_published_documents_displays_mean_what_their_text_says() -> None:
    """Their wrong B entries are wrong in both: the displays were printed from the same expressions."""
    for path in sorted(REFERENCE.glob("*.tex")):
        assert load_published(path).displays and differences(path) == [], path.name


@pytest.mark.parametrize(
    ("latex", "meaning"),
    [
        (r"s_{23}\,c_1", sp.sin(theta(2) + theta(3)) * sp.cos(theta(1))),
        (r"c_{1,10}", sp.cos(theta(1) + theta(10))),
        (r"{L_{1}}^2\,m_{2}+\frac{{L_{2}}^2\,m_{3}}{2}", L(1) ** 2 * m(2) + L(2) ** 2 * m(3) / 2),
        (
            r"\frac{1}{8}\,m_{3}\,\bigl(8\,L_{1}\,s_3+2\,L_{2}\bigr)",
            m(3) * (8 * L(1) * sp.sin(theta(3)) + 2 * L(2)) / 8,
        ),
        (r"-\cos\left(2\,\theta _{2}-\theta _{3}\right)", -sp.cos(2 * theta(2) - theta(3))),  # MATLAB's spacing
        (r"\sin^{2}\left(\theta_{1}\right)", sp.sin(theta(1)) ** 2),
        (r"0.866025403784439\,L_{2}", sp.Rational("0.866025403784439") * L(2)),
        (
            r"\dot{\theta}_{1}\,\ddot{\theta}_{2}\,g_{x}",
            symbols.by_name("thetad_1") * symbols.by_name("thetadd_2") * symbols.by_name("g_x"),
        ),
        (
            r"ZZ_{1R}+I_{xx2}+x_{cog3}+I_{a1}+d_{2}",
            sum(map(symbols.by_name, ("ZZ_1R", "Ixx2", "xcog3", "Ia_1", "d_2"))),
        ),
        (
            "\\begin{aligned}[t]\n&a_{1}-t_{2}\\\\\n&\\quad +L_{cog3}\n\\end{aligned}",
            symbols.constant(1) - symbols.temporary(2) + symbols.cog_length(3),
        ),
        (  # a line that breaks after a product's \bigl( (layout.py): the next begins with a name, not a sign
            "\\begin{aligned}[t]\n&L_{1}\\,c_1\\,\\bigl(\\\\\n&\\quad c_5\\,m_{2}\\\\\n"
            "&\\quad +s_5\\bigr)\n\\end{aligned}",
            L(1) * sp.cos(theta(1)) * (sp.cos(theta(5)) * m(2) + sp.sin(theta(5))),
        ),
        (r"\begin{bmatrix} 0 & s_1\\ c_2 & 1 \end{bmatrix}", sp.Matrix([[0, sp.sin(theta(1))], [sp.cos(theta(2)), 1]])),
    ],
)
def test_the_notation_of_the_legends_is_read(latex: str, meaning: sp.Expr) -> None:
    shown = read_display(latex, "d.tex: line 1: X")
    expected = meaning if isinstance(meaning, sp.MatrixBase) else sp.Matrix([[meaning]])
    assert (shown - expected).expand() == sp.zeros(*expected.shape)


#: (what the display has, what it is doctored to, the one line that names it)
DOCTORED = [
    (
        r"t_{1} & t_{2} & -t_{3}\\",
        r"t_{1} & t_{2} & t_{3}\\",
        "line 93: M(1,3): the display differs in meaning from its text",
    ),
    (
        r"L_{2}\,a_{3}\,c_3\\ -t_{3}",
        r"L_{2}\,a_{3}\,s_3\\ -t_{3}",
        "line 93: M(2,3): the display differs in meaning from its text",
    ),
    (
        "&\\quad -\\frac{L_{cog3}\\,a_{3}\\,\\cos\\left(2\\,\\theta_{2}-2\\,\\theta_{3}\\right)}{8}",
        "&\\quad -\\frac{L_{cog3}\\,a_{3}\\,\\cos\\left(2\\,\\theta_{2}+2\\,\\theta_{3}\\right)}{8}",
        "line 107: t_1: the display differs in meaning from its text",
    ),
    (
        r"{L_{1}}^2\,m_{2}+{L_{1}}^2\,m_{3}+\frac",
        r"{L_{1}}^2\,m_{2}+{L_{1}}^3\,m_{3}+\frac",
        "line 126: a_1: the display differs in meaning from its text",
    ),
    (
        r"t_{1} & t_{2} & -t_{3}\\",
        r"t_{1} & t_{2} & -t_{x3}\\",
        "line 93: M(1,3): cannot read the display: unknown name at 't_{x3}'",
    ),
    (
        r"t_{1} & t_{2} & -t_{3}\\",
        r"t_{1} & t_{2} & -\left(t_{3}\\",
        "line 93: M(1,3): cannot read the display: expected '\\\\right)' at 'the end'",
    ),
    (
        r"\begin{bmatrix} t_{1} & t_{2} & -t_{3}\\",
        r"2\,\begin{bmatrix} t_{1} & t_{2} & -t_{3}\\",
        "line 93: M: cannot read the display: text outside its bmatrix",
    ),
]


@pytest.mark.parametrize(("old", "new", "message"), DOCTORED)
def test_a_display_that_says_something_else_is_named(old: str, new: str, message: str) -> None:
    text = DOCUMENT.read_text(encoding="utf-8")
    assert text.count(old) == 1
    found = differences(text.replace(old, new), "d.tex")
    assert found == [f"d.tex: {message}"]


def test_diff_reference_reports_a_display_that_differs_from_its_text(tmp_path: Path) -> None:
    """The published check reads the displays too: a document whose display says what its text does not is
    a difference (exit 1), named by line and entry."""
    text = DOCUMENT.read_text(encoding="utf-8")
    (tmp_path / "dneperzperz3.tex").write_text(
        text.replace(r"L_{2}\,a_{3}\,c_3\\ -t_{3}", r"L_{2}\,a_{3}\,s_3\\ -t_{3}")
    )
    result = CliRunner().invoke(main, ["diff", "--reference", str(tmp_path), "--specs", str(ROOT / "specs")])
    assert result.exit_code == 1, result.output
    assert "  displays: 1 entries of the LaTeX displays differ from their text expressions\n" in result.output
    assert "    line 93: M(2,3): the display differs in meaning from its text\n" in result.output
    (tmp_path / "dneperzperz3.tex").write_text(text)
    again = CliRunner().invoke(main, ["diff", "--reference", str(tmp_path), "--specs", str(ROOT / "specs")])
    assert again.exit_code == 0 and "  displays: all 38 mean what their text expressions say\n" in again.output


def _diff_after_editing_g_x(tmp_path: Path, instead_of_m_2: str) -> Result:
    """diff of the two-link set regenerated, after a hand edit of dnepar2.tex's G_x display alone (its first
    m_{2} written as something else; the % lines untouched)."""
    out = tmp_path / "out"
    options = ["--specs", str(ROOT / "specs" / "twolink"), "--out", str(out)]
    assert CliRunner().invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    tex = out / "dnepar2.tex"
    text = tex.read_text(encoding="utf-8")
    start = text.index("\\[G_x=")
    tex.write_text(text[:start] + text[start:].replace("m_{2}", instead_of_m_2, 1), encoding="utf-8")
    return CliRunner().invoke(main, ["diff", *options])


def test_diff_reports_an_edited_display_as_a_change_in_meaning(tmp_path: Path) -> None:
    """A hand edit of a committed display (its % lines untouched) is no layout change: diff names the entry
    whose display now says something else."""
    result = _diff_after_editing_g_x(tmp_path, "m_{1}")
    assert result.exit_code == 1, result.output
    assert re.search(r"^  line \d+: G_x\(1\): the display differs in meaning from its text$", result.output, re.M)
    assert "layout only" not in result.output
    assert "  1 line removed, 1 line added, e.g.:\n" in result.output  # lines counted once each, - and +


def test_an_unreadable_display_is_an_error_not_a_guess() -> None:
    with pytest.raises(ChaindynError, match=r"^d: cannot read the display: unknown name at 'Q_\{1\}'$"):
        read_display(r"Q_{1}", "d")


@pytest.mark.parametrize(
    ("latex", "parameters", "meaning"),
    [
        (
            r"xat_{4}+a_{5}\,z_{cog4}",
            ("xat4",),
            symbols.by_name("xat4") + symbols.constant(5) * symbols.by_name("zcog4"),
        ),
        (r"m_{1}\,{xc_{1}}^2+zc_{1}", ("xc1", "zc1"), m(1) * symbols.by_name("xc1") ** 2 + symbols.by_name("zc1")),
        (r"\frac{\delta_{4}\,h}{20}", ("delta4", "h"), symbols.by_name("delta4") * symbols.by_name("h") / 20),
        # the longest of the spec's names that ends there: not x, then at_{3}; and x_{cog1} is the legends'
        (
            r"xat_{3}\,x+x_{cog1}",
            ("x", "xat3"),
            symbols.by_name("xat3") * symbols.by_name("x") + symbols.by_name("xcog1"),
        ),
        (r"\theta_{x}\,\theta_{1}", ("theta_x",), symbols.by_name("theta_x") * theta(1)),  # no joint angle
    ],
)
def test_the_names_of_the_spec_are_read_as_they_print(
    latex: str, parameters: tuple[str, ...], meaning: sp.Expr
) -> None:
    """A spec's own names (a COG's xc1, an offset's delta4, the xat4 of import --symbolic) print as sympy prints
    them; the reader given the chain's names reads them back as those symbols."""
    assert sp.expand(read_display(latex, "d", parameters)[0, 0] - meaning) == 0


def test_a_name_of_the_spec_is_unknown_without_the_spec() -> None:
    with pytest.raises(ChaindynError, match=r"^d: cannot read the display: unknown name at 'xat_\{4\}\+a_\{5\}'$"):
        read_display(r"xat_{4}+a_{5}", "d", ("xat",))


#: A chain whose spec names its own parameters: a COG vector, the joint places of `import --symbolic`
#: (xat3, yat3, xat4) and an offset, d_3 and one of its own name (delta4, printed \delta_{4}).
OWN_NAMES_SPEC = """\
name: ownnames
links:
  - {cog: [xc1, 0, zc1]}
  - {relation: perp}
  - {relation: par, at: [xat3, yat3, 0.05], offset: d}
  - {relation: perp, at: [xat4, 0.05, 0], offset: delta4}
"""


def test_the_displays_of_a_chain_with_names_of_its_own_read_back(tmp_path: Path) -> None:
    """diff --reference on our own fresh document of such a chain: every display read back and agreeing; and
    diff after a layout-only edit of the regenerated document says layout only, no display unread."""
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "ownnames.yaml").write_text(OWN_NAMES_SPEC, encoding="utf-8")
    runner = CliRunner()
    derived = runner.invoke(
        main, ["derive", str(specs / "ownnames.yaml"), "--format", "tex", "--out", str(tmp_path / "o")]
    )
    assert derived.exit_code == 0, derived.output
    text = (tmp_path / "o" / "ownnames.tex").read_text(encoding="utf-8")
    assert all(name in text for name in (r"xc_{1}", r"zc_{1}", r"xat_{4}", r"yat_{3}", r"\delta_{4}"))
    result = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    count = len(
        load_published(
            tmp_path / "o" / "ownnames.tex", ("xc1", "zc1", "xat3", "yat3", "d_3", "xat4", "delta4")
        ).displays
    )
    assert f"  displays: all {count} mean what their text expressions say\n" in result.output
    assert "cannot read" not in result.output

    options = ["--specs", str(specs), "--out", str(tmp_path / "out")]
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    tex = tmp_path / "out" / "ownnames.tex"
    tex.write_text(tex.read_text(encoding="utf-8").replace("\\[M=", "\\[ M=", 1), encoding="utf-8")
    changed = runner.invoke(main, ["diff", *options])
    assert changed.exit_code == 1, changed.output
    assert "  layout only: every matrix entry's text expression (its % lines) is equal in meaning\n" in changed.output
    assert "cannot read" not in changed.output and "not read back" not in changed.output


def test_a_display_that_cannot_be_read_is_no_difference_in_meaning(tmp_path: Path) -> None:
    """A name neither the legends nor the spec have: the display is said to be unread, not counted among
    those that differ from their text, and the check still agrees (exit 0)."""
    text = DOCUMENT.read_text(encoding="utf-8")
    (tmp_path / "dneperzperz3.tex").write_text(text.replace(r"t_{1} & t_{2} & -t_{3}\\", r"t_{1} & t_{2} & -t_{x3}\\"))
    result = CliRunner().invoke(main, ["diff", "--reference", str(tmp_path), "--specs", str(ROOT / "specs")])
    assert result.exit_code == 0, result.output
    assert "agrees" in result.output and "differ from their text" not in result.output
    assert (
        "  displays: 1 display cannot be read back, so not compared with their text expressions:\n"
        "    line 93: M(1,3): cannot read the display: unknown name at 't_{x3}'\n"
        "  displays: the other 37 mean what their text expressions say\n"
    ) in result.output


def test_diff_names_a_display_it_cannot_read_apart_from_changes_in_meaning(tmp_path: Path) -> None:
    """An edit that leaves a display unreadable (a name no legend nor the spec has) is a change diff lists as
    not read back, under the verdict on the % lines: no change in meaning claimed."""
    result = _diff_after_editing_g_x(tmp_path, "q_{2}")
    assert result.exit_code == 1, result.output
    assert re.search(
        r"^  layout only: every matrix entry's text expression \(its % lines\) is equal in meaning\n"
        r"  1 display not read back, so not compared with the % lines:\n"
        r"    line \d+: G_x\(1,1\): cannot read the display: unknown name at 'q_\{2\}",
        result.output,
        re.M,
    ), result.output
    assert "differs in meaning" not in result.output
