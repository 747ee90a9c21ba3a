"""Bad equation documents through the commands that read them, `diff --reference` and `reduce --equations`:
each is one line naming the file, the line and the problem, exit 2, nothing on stdout, and the same line from
both commands (one reader). What no check uses (the Type= line, the verbatim header) is read, or noted, never
fatal; a column block \\[Bk= is held against B; the lines are TeX's (a form feed ends none, a BOM is no text)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from click.testing import CliRunner

from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.model.spec import ChainSpec, load_spec

GOOD = "name: good\nlinks: [{}, {relation: par}]\nmeta: {datetime: 01-Jan-2026 00:00:00}\n"
FAMILY = "dnepar2"  # the family chain `good` is


def good_tex() -> str:
    """The two-link document as chaindyn writes it: M on line 81, M(2,2)'s text on line 87, B on 128."""
    from chaindyn_cli.publish.render import render_chain

    return render_chain(derive(load_spec_text(GOOD)), "tex")


def load_spec_text(text: str) -> ChainSpec:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "good.yaml"
        path.write_text(text)
        return load_spec(path)


def replaced(old: str, new: str) -> Callable[[str], str]:
    def edit(text: str) -> str:
        assert text.count(old) == 1, old
        return text.replace(old, new)

    return edit


def with_column_block(texts: str, name: str = "B1") -> Callable[[str], str]:
    """B's block again as its column block `name` (after B's), with the given % lines."""

    def edit(text: str) -> str:
        start = text.index("\\[B=")
        end = text.index("\\]\n", start) + 3
        display = text[start:end].replace("\\[B=", f"\\[{name}=")
        after = text.index("\n\n", end)
        return text[:after] + "\n" + display + texts + text[after:]

    return edit


def without_b(text: str) -> str:
    start = text.index("\\[B=")
    return text[:start] + text[text.index("% 0\n", start) + 4 :]


LONG_PRODUCT = "*".join(["9" * 300] * 15)  # no power, 4500 digits: the product has as many
TOWER = r"L_{cog2}\,a_{2}+{10}^{{10}^{12}}"

#: (id, the edit of the good document, the error line after "{file}: ")
BAD: list[tuple[str, Callable[[str], str], str]] = [
    (
        "display-power-tower",
        replaced(r"& L_{cog2}\,a_{2} \end", "& " + TOWER + r" \end"),
        "line 81: M(2,2): the display makes a number of more than 4000 digits",
    ),
    (
        "display-huge-integer",
        replaced(r"& L_{cog2}\,a_{2} \end", r"& L_{cog2}\,a_{2}+" + "7" * 5000 + r" \end"),
        "line 81: M(2,2): the display has a number of more than 4000 digits",
    ),
    (
        "display-huge-fraction",
        replaced(r"& L_{cog2}\,a_{2} \end", r"& \frac{1}{{2}^{20000}} \end"),
        "line 81: M(2,2): the display makes a number of more than 4000 digits",
    ),
    (
        "text-product-without-power",
        replaced("% Lcog2*a_2\n", f"% Lcog2*a_2*{LONG_PRODUCT}\n"),
        f"line 87: M(2,2): text expression {('Lcog2*a_2*' + LONG_PRODUCT)[:200]!r}..."
        f" ({len(LONG_PRODUCT) + 10} characters) makes a number of more than 4000 digits",
    ),
    (
        "text-power-tower",
        replaced("% Lcog2*a_2\n", "% Lcog2*a_2 + 10^(10^12)\n"),
        "line 87: M(2,2): text expression 'Lcog2*a_2 + 10^(10^12)' makes a number of more than 4000 digits",
    ),
    (
        "temporary-in-two-spellings",
        replaced("% Lcog2*a_2\n", "% Lcog2*a_2\n\\[t_1=\nm_1\n\\]\n% m_1\n\\[t1=\nm_2\n\\]\n% m_2\n"),
        "line 92: t1 defined twice (as t_1 on line 88)",
    ),
    (
        "constant-in-two-spellings",
        replaced("\\[a_2=", "\\[a1="),
        "line 95: constant a1 defined twice (as a_1 on line 90)",
    ),
    (
        "column-block-past-B",
        with_column_block("% -2*L_1*Lcog2*m_2*sin(theta_2)\n% 0\n", "B2"),
        "line 133: B2: no such column of B (a chain of 2 links has one column, B1)",
    ),
    (
        "only-column-blocks",
        lambda text: without_b(with_column_block("% -2*L_1*Lcog2*m_2*sin(theta_2)\n% 0\n")(text)),
        "no B matrix, only its column blocks B1 (checked against B, not in its place) (expected M, G_x, G_y, G_z,"
        " C, B)",
    ),
    (
        "verbatim-left-open",
        replaced("\\end{verbatim}\n", ""),
        "line 5: \\begin{verbatim} without \\end{verbatim} before the first display (line 80)",
    ),
    (
        "two-counts-of-links",
        replaced("% nlinks=2\n", "% nlinks=2\n% nlinks=1\n"),
        "line 4: % nlinks=1, but line 3 says % nlinks=2",
    ),
    (  # str.splitlines ended the line at the form feed: m_1 was read alone, and the lines after moved
        "form-feed-in-a-text-line",
        replaced("% Lcog2*a_2\n", "% Lcog2*a_2\f + m_1\n"),
        "line 87: M(2,2): unexpected character in text expression 'Lcog2*a_2\\x0c + m_1'",
    ),
    (
        "form-feed-in-the-header-keeps-the-lines",
        lambda text: replaced("% Lcog2*a_2\n", "% Lcog2*a_2/0\n")(text.replace("% Do not edit!", "% Do\fnot edit!")),
        "line 87: M(2,2): undefined (division by zero)",
    ),
]


@pytest.fixture
def folders(tmp_path: Path) -> tuple[Path, Path]:
    specs, reference = tmp_path / "specs", tmp_path / "reference"
    (specs / "g").mkdir(parents=True)
    (specs / "g" / "good.yaml").write_text(GOOD)
    reference.mkdir()
    return specs, reference


@pytest.mark.parametrize(("edit", "problem"), [case[1:] for case in BAD], ids=[case[0] for case in BAD])
def test_a_bad_document_is_one_line_exit_2_from_both_commands(
    folders: tuple[Path, Path], edit: Callable[[str], str], problem: str
) -> None:
    specs, reference = folders
    document = reference / "good.tex"
    document.write_bytes(edit(good_tex()).encode())
    expected = f"chaindyn: error: {document}: {problem}\n"
    runner = CliRunner()
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(reference)])
    assert (checked.exit_code, checked.stderr, checked.stdout) == (2, expected, "")
    reduced = runner.invoke(main, ["reduce", str(document), "--family", FAMILY])
    assert (reduced.exit_code, reduced.stderr, reduced.stdout) == (2, expected, "")
    with_model = runner.invoke(main, ["reduce", str(specs / "g" / "good.yaml"), "--equations", str(document)])
    assert (with_model.exit_code, with_model.stderr, with_model.stdout) == (2, expected, "")


#: (id, the edit, what diff --reference notes of the header: lines of its report)
UNUSED_HEADER: list[tuple[str, Callable[[str], str], list[str]]] = [
    (
        "unknown-relation",
        replaced("Type= $\\parallel $", "Type= $\\parallel \\foo $"),
        ["  header: line 4: unknown relation '\\\\foo' in the Type= line (not read: no check uses it)"],
    ),
    (
        "header-item",
        replaced("mfilename=good,", "mfilename=good, oops,"),
        ["  header: line 6: cannot read header item 'oops' (not read: no check uses it)"],
    ),
    # a UTF-8 byte order mark before a document without a header hid its first display (no M matrix)
    ("bom-headerless", lambda text: "\ufeff" + text[text.index("\\[M=") :], []),
    ("bom", lambda text: "\ufeff" + text, []),
]


@pytest.mark.parametrize(("edit", "notes"), [c[1:] for c in UNUSED_HEADER], ids=[c[0] for c in UNUSED_HEADER])
def test_what_no_check_uses_is_not_fatal(
    folders: tuple[Path, Path], edit: Callable[[str], str], notes: list[str]
) -> None:
    specs, reference = folders
    document = reference / "good.tex"
    document.write_bytes(edit(good_tex()).encode())
    runner = CliRunner()
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(reference)])
    assert (checked.exit_code, checked.stderr) == (0, ""), checked.output
    lines = checked.stdout.splitlines()
    assert lines[0].startswith(f"{document}: agrees (good, ")
    assert [line for line in lines if line.startswith("  header: ")] == notes
    assert "  M: all 4 entries equal" in lines
    reduced = runner.invoke(main, ["reduce", str(document), "--family", FAMILY])
    assert (reduced.exit_code, reduced.stdout) == (0, f"{document}: equations of 2 links reduce to {FAMILY}\n")


@pytest.mark.parametrize(
    ("texts", "differing"),
    [
        ("% -2*L_1*Lcog2*m_2*sin(theta_2)\n% 0\n", None),
        ("% -2*L_1*Lcog2*m_2*sin(theta_2)\n% m_1\n", "B1(2) (its column block, line 133, is not column 1 of B)"),
    ],
    ids=["B1-is-B", "B1-is-not-B"],
)
def test_reduce_holds_a_column_block_against_b_as_diff_reference_does(
    folders: tuple[Path, Path], texts: str, differing: str | None
) -> None:
    """A column block was left out by reduce --equations (B1 said anything), where diff --reference checks it
    against our B's column: reduce holds it against the document's B, which it checks against ours."""
    specs, reference = folders
    document = reference / "good.tex"
    document.write_text(with_column_block(texts)(good_tex()))
    runner = CliRunner()
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(reference)])
    reduced = runner.invoke(main, ["reduce", str(document), "--family", FAMILY])
    if differing is None:
        assert checked.exit_code == 0 and "  B1: all 2 entries equal\n" in checked.stdout, checked.output
        assert (reduced.exit_code, reduced.stdout) == (0, f"{document}: equations of 2 links reduce to {FAMILY}\n")
    else:
        assert checked.exit_code == 1 and "  B1: 1 of 2 entries differ\n" in checked.stdout, checked.output
        # the display of B1 still says B's 0: it differs from its own text too
        assert (reduced.exit_code, reduced.stdout) == (
            1,
            f"{document}: equations of 2 links do not reduce to {FAMILY}\n"
            f"  entries that differ in meaning: {differing}, B1(2) (its display, line 133)\n",
        )


def test_an_entry_that_expands_without_end_is_refused_by_reduce_and_compared_by_diff(
    folders: tuple[Path, Path],
) -> None:
    """reduce checks exactly, expanding every entry: M(2,2) + (m_1 + ... + a_2)^64, a billion terms, ran for
    hours. It is refused up front (expanded_terms counts them from the tree); diff --reference, which compares
    by numbers, finds it differs at once."""
    specs, reference = folders
    document = reference / "good.tex"
    power = "(m_1 + m_2 + L_1 + Lcog1 + Lcog2 + a_1 + a_2 + theta_2)^64"
    document.write_text(replaced("% Lcog2*a_2\n", f"% Lcog2*a_2 + {power}\n")(good_tex()))
    expected = (
        f"chaindyn: error: {document}: M(2,2): expands to more than 100,000 terms (once the constants and"
        " temporaries are in): too large to check exactly\n"
    )
    runner = CliRunner()
    reduced = runner.invoke(main, ["reduce", str(document), "--family", FAMILY])
    assert (reduced.exit_code, reduced.stderr, reduced.stdout) == (2, expected, "")
    with_model = runner.invoke(main, ["reduce", str(specs / "g" / "good.yaml"), "--equations", str(document)])
    assert (with_model.exit_code, with_model.stderr, with_model.stdout) == (2, expected, "")
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(reference)])
    assert checked.exit_code == 1 and "  M: 1 of 4 entries differ\n" in checked.stdout, checked.output


@pytest.mark.parametrize(
    ("text", "terms"),
    [
        ("a + b", 2),
        ("(a + b)*(c + d + e)", 6),
        ("(a + b + c)^3", 10),  # C(5, 3)
        ("(a + b)^-2", 3),  # expand writes the denominator out too
        ("cos((a + b)^2) * (c + d)", 2),  # a function is one term, whatever its argument
        ("(a + b + c + d + e + f + g + h)^64", 100_001),  # past the limit: counted no further
        ("cos((a + b + c + d + e + f + g + h)^64)", 100_001),  # an argument too large to expand
    ],
)
def test_expanded_terms_counts_what_expand_makes(text: str, terms: int) -> None:
    import sympy as sp

    from chaindyn_cli.check.published import expanded_terms

    value = sp.sympify(text.replace("^", "**"))
    assert expanded_terms(value) == terms
    if terms <= 100:  # where sympy can say: at least as many as expand makes (like terms may combine)
        assert terms >= len(sp.Add.make_args(sp.expand(value)))


def test_diff_says_which_temporaries_it_checks_through_the_matrices(folders: tuple[Path, Path]) -> None:
    """A temporary is checked through the matrices that use it (directly, or through another temporary); one
    that no matrix of the equations uses was called checked all the same."""
    specs, reference = folders
    document = reference / "good.tex"
    temporaries = "\\[t_1=\nt_2\n\\]\n% t_2\n\\[t_2=\nL_{cog2}\\,a_{2}\n\\]\n% Lcog2*a_2\n\\[t_3=\nm_1\n\\]\n% m_1\n"
    edit = replaced("% Lcog2*a_2\n", "% t_1\n" + temporaries)
    document.write_text(edit(good_tex()).replace(r"& L_{cog2}\,a_{2} \end", r"& t_{1} \end"))
    checked = CliRunner().invoke(main, ["diff", "--specs", str(specs), "--reference", str(reference)])
    assert checked.exit_code == 0, checked.output
    lines = checked.stdout.splitlines()
    assert "  t_1: a temporary, checked through the matrices that use it" in lines
    assert "  t_2: a temporary, checked through the matrices that use it" in lines  # through t_1
    assert "  t_3: a temporary no matrix of the equations uses: not checked" in lines
