"""Reading a published document's text expressions: an entry without a value (a division by zero), a number
no double holds and unbalanced parentheses are bad input, named by file, line and entry; a missing equation
matrix is named; the comparison by meaning never calls an undefined value equal. Runs without ../shared."""

from __future__ import annotations

import random

import pytest
import sympy as sp
from published_sample import SMALL

from chaindyn_cli.check.meaning import same_meaning
from chaindyn_cli.check.published import missing_matrices, parse_published_tex
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols

PARSE_ERRORS = [
    ("% 0\n", "% 1/0\n", "bad.tex: line 6: M(2,1): undefined (division by zero)"),
    ("% 0\n", "% m_1/(L_1 - L_1)\n", "bad.tex: line 6: M(2,1): undefined (division by zero)"),
    ("% 0\n", "% 0/0\n", "bad.tex: line 6: M(2,1): undefined (not a number, as 0/0 gives)"),
    ("% 0\n", "% 1e400\n", "bad.tex: line 6: M(2,1): number 1e400 out of range (beyond what a double holds)"),
    ("% 0\n", "% 1e-400*m_1\n", "bad.tex: line 6: M(2,1): number 1e-400 out of range (beyond what a double holds)"),
    (
        "% cos(theta_2)\n",
        "% cos(theta_2\n",
        "bad.tex: line 8: M(2,2): unbalanced parentheses in text expression 'cos(theta_2'",
    ),
    ("% 0\n", "% m_1)*(m_2\n", "bad.tex: line 6: M(2,1): unbalanced parentheses in text expression 'm_1)*(m_2'"),
    ("% 0\n", "% m_1 m_2\n", "bad.tex: line 6: M(2,1): cannot parse text expression 'm_1 m_2': invalid syntax"),
    ("% 0\n", "% e400\n", "bad.tex: line 6: M(2,1): unknown name 'e400' in text expression"),
    ("% m_1\n", "% 1/(m_1 - m_1)\n", "bad.tex: line 13: a_1: undefined (division by zero)"),
    # a grouped constant or temporary no block defines: a value of ours in its place would be made up
    ("% 0\n", "% a_9*m_1\n", "bad.tex: line 6: M(2,1): a_9 is not defined"),
    ("% 0\n", "% m_1 + t_4\n", "bad.tex: line 6: M(2,1): t_4 is not defined"),
    # MATLAB reads 2^3^2 as (2^3)^2 = 64, sympy as 2^(3^2) = 512: refused, not read the other way
    (
        "% 0\n",
        "% 2^3^2*m_1\n",
        "bad.tex: line 6: M(2,1): a^b^c in text expression '2^3^2*m_1': MATLAB reads it as (a^b)^c; write it so",
    ),
    (
        "% 0\n",
        "% 2^sin(theta_2)^2*m_1\n",
        "bad.tex: line 6: M(2,1): a^b^c in text expression '2^sin(theta_2)^2*m_1': MATLAB reads it as (a^b)^c;"
        " write it so",
    ),
    # Python's power is not MATLAB's, and would pass the checks of ^ below unseen (10**(10**8) ran for hours)
    (
        "% 0\n",
        "% 10**(10**8)\n",
        "bad.tex: line 6: M(2,1): ** in text expression '10**(10**8)': MATLAB writes a power as a^b",
    ),
    (
        "% 0\n",
        "% m_1 * *m_2\n",
        "bad.tex: line 6: M(2,1): ** in text expression 'm_1 * *m_2': MATLAB writes a power as a^b",
    ),
    # numbers or expansions that exact arithmetic would take hours to write out: refused before they are made
    (
        "% 0\n",
        "% 9^(9^(9^9))*m_1\n",
        "bad.tex: line 6: M(2,1): text expression '9^(9^(9^9))*m_1' makes a number of more than 4000 digits",
    ),
    (
        "% 0\n",
        "% 0.5^1e5\n",
        "bad.tex: line 6: M(2,1): text expression '0.5^1e5' makes a number of more than 4000 digits",
    ),
    (
        "% 0\n",
        "% m_1 + ((3^999)^999)^9\n",
        # 3^8991009: a number (the estimate of it before read the unevaluated (3^999)^999 as a sum's power)
        "bad.tex: line 6: M(2,1): text expression 'm_1 + ((3^999)^999)^9' makes a number of more than 4000 digits",
    ),
    (
        "% 0\n",
        "% (m_1 + m_2)^100000\n",
        "bad.tex: line 6: M(2,1): text expression '(m_1 + m_2)^100000' has a power beyond ^64",
    ),
    # Python's compiler nests a long sum, or a chain of unary minus, past its recursion limit or memory
    (
        "% 0\n",
        "% " + " + ".join(["m_1"] * 4000) + "\n",
        "bad.tex: line 6: M(2,1): text expression too long or too deeply nested to read (23997 characters)",
    ),
    (
        "% 0\n",
        "% " + "-" * 100000 + "m_1\n",
        "bad.tex: line 6: M(2,1): text expression too long or too deeply nested to read (100003 characters)",
    ),
]


@pytest.mark.parametrize(
    ("edits", "message"),
    [
        ([("% nlinks=2\n", "% nlinks=1000000\n")], "line 1: % nlinks=1000000, but no matrix has more than 2 rows"),
        ([("% nlinks=2\n", "% nlinks=3\n")], "line 1: % nlinks=3, but no matrix has more than 2 rows"),
        (
            [("% nlinks=2\n", ""), ("% a_1 + m_2\n", "% a_1 + m_2 + L_1000000\n")],
            "a name of link 1000000 in its text expressions, but no matrix has more than 2 rows",
        ),
    ],
    ids=["million", "three", "no-header"],
)
def test_more_links_than_the_matrices_have_rows_is_refused(edits: list[tuple[str, str]], message: str) -> None:
    """The names of a million links a header claims filled GBs before any matrix was read; a matrix has a row
    per link, so a document claims no more links than its matrices have rows."""
    text = SMALL
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    with pytest.raises(ChaindynError) as caught:
        parse_published_tex(text, "bad.tex")
    assert str(caught.value) == f"bad.tex: {message} (one per link)"


@pytest.mark.parametrize(("old", "new", "message"), PARSE_ERRORS, ids=[m.split(": ", 2)[2] for _, _, m in PARSE_ERRORS])
def test_an_entry_that_cannot_be_read_is_named(old: str, new: str, message: str) -> None:
    assert old in SMALL
    with pytest.raises(ChaindynError) as caught:
        parse_published_tex(SMALL.replace(old, new), "bad.tex")
    assert str(caught.value) == message


def test_a_display_without_its_closing_bracket_is_named_where_it_runs_on() -> None:
    """M's \\] gone: M would swallow a_1's display and report a count of text expressions that misleads."""
    text = SMALL.replace("\\end{bmatrix}\n\\]\n", "\\end{bmatrix}\n", 1)
    with pytest.raises(ChaindynError) as caught:
        parse_published_tex(text, "bad.tex")
    assert str(caught.value) == "bad.tex: line 2: M has no closing \\] before the next display (line 9)"


def test_powers_of_numbers_within_bounds_are_read() -> None:
    """(a^b)^c as MATLAB writes it, and numbers to powers of up to four thousand digits, with or without a
    parenthesised base beside them."""
    text = SMALL.replace("% 0\n", "% (2^3)^2*m_1 + 10^999 + 0.5^2\n")
    entry = parse_published_tex(text, "ok.tex").matrices["M"][1, 0]
    assert entry == 64 * symbols.mass(1) + sp.Integer(10) ** 999 + sp.Rational(1, 4)


def test_numbers_as_matlab_writes_them_are_exact() -> None:
    text = SMALL.replace("% 0\n", "% 2.5E+2*m_1 + 1e-3 + .5\n")
    entry = parse_published_tex(text, "ok.tex").matrices["M"][1, 0]
    assert entry == 250 * symbols.mass(1) + sp.Rational(501, 1000)


def test_matlabs_element_wise_operators_read_as_on_scalars() -> None:
    """matlabFunction writes .* ./ .^ (also after a number: 2.*x is 2 .* x, 1.5.^2 is 1.5 .^ 2): on scalars
    they are * / ^, read so; they were "invalid syntax", sympy's words."""
    text = SMALL.replace("% 0\n", "% 2.*m_1.*L_1./L_2 + 1.5.^2 + m_1 .^ 2\n")
    entry = parse_published_tex(text, "ok.tex").matrices["M"][1, 0]
    m_1, L_1, L_2 = symbols.mass(1), symbols.length(1), symbols.length(2)
    assert entry == 2 * m_1 * L_1 / L_2 + sp.Rational(9, 4) + m_1**2


def test_an_entry_undefined_once_its_constants_are_in_is_named() -> None:
    """1/a_1 reads fine; with a_1 = m_1 - m_1 it has no value, which only the substitution shows."""
    text = SMALL.replace("% a_1 + m_2\n", "% m_2/a_1\n").replace("% m_1\n", "% m_1 - 2*m_1 + m_1\n")
    document = parse_published_tex(text, "bad.tex")
    with pytest.raises(ChaindynError) as caught:
        document.expanded("M")
    assert (
        str(caught.value) == "bad.tex: M(1,1): undefined (division by zero) once the constants and temporaries are in"
    )


def _small_with(matrices: str) -> str:
    """SMALL with more 2 x 1 blocks (G_x, ...) and a 2 x 1 B after M, as a two-link document has them."""
    blocks = "".join(
        f"\\[{name}=\n\\begin{{bmatrix}} x\\\\ y \\end{{bmatrix}}\n\\]\n% m_1\n% m_2\n" for name in matrices.split()
    )
    return SMALL.replace("where\n", blocks + "where\n")


MISSING = [
    ("G_x G_y G_z C B", None, None),
    ("G_y C B", ("y",), None),
    ("G_y C B", None, None),  # without the chain: any one G will do
    ("G_x G_y G_z C", None, "doc.tex: no B matrix (expected M, G_x, G_y, G_z, C, B)"),
    ("G_x G_z C B", ("x", "y", "z"), "doc.tex: no G_y matrix (expected M, G_x, G_y, G_z, C, B)"),
    ("G_x C B", ("y",), "doc.tex: no G_y matrix (expected M, G_y, C, B)"),
    ("C B", None, "doc.tex: no G matrix (expected M, C, B, at least one of G_x, G_y, G_z)"),
    ("G_z", ("z",), "doc.tex: no C, B matrices (expected M, G_z, C, B)"),
]


@pytest.mark.parametrize(("present", "axes", "message"), MISSING)
def test_a_missing_matrix_is_named(present: str, axes: tuple[str, ...] | None, message: str | None) -> None:
    document = parse_published_tex(_small_with(present), "doc.tex")
    assert missing_matrices(document, axes) == message
    without_m = parse_published_tex(_small_with(present).replace("\\[M=", "\\[Mx="), "doc.tex")
    complaint = missing_matrices(without_m, axes)
    assert complaint is not None and complaint.startswith("doc.tex: no M")


x = sp.Symbol("x", positive=True)
SAME = [
    (x + sp.zoo, x, False),
    (sp.zoo, sp.zoo, False),
    (sp.nan, sp.nan, False),
    (x * sp.oo, x * sp.oo, False),
    (1 / (x + 1), 1 / (x + 1), True),
    (sp.cos(x) ** 2 + sp.sin(x) ** 2, sp.Integer(1), True),
    (x + 1, x, False),
]


@pytest.mark.parametrize(("a", "b", "same"), SAME, ids=[f"{a}-vs-{b}" for a, b, _ in SAME])
def test_an_undefined_value_is_never_equal_in_meaning(a: sp.Expr, b: sp.Expr, same: bool) -> None:
    assert same_meaning(a, b, random.Random(0)) is same


def test_a_long_sum_of_decimals_is_not_taken_for_a_huge_number() -> None:
    """A robot's entry (300 decimals of 15 digits, and a power that has the size checked): its terms' numbers
    add over a common denominator of 10^15, not to 9000 digits, as the estimate before said, refusing it."""
    terms = " + ".join(f"0.12345678901234{k % 10}*m_1*L_{1 + k % 2}" for k in range(300))
    document = parse_published_tex(SMALL.replace("% 0\n", f"% (m_1 + m_2)^2 + {terms}\n"), "robot.tex")
    assert document.matrices["M"][1, 0].has(symbols.by_name("m_2"))
