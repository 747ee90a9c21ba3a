"""Rendering: golden layouts, determinism, dates, and text expressions that read back exactly.

Golden files (tests/golden/) are rendered from a fixed, hand-written derivation (`golden_derivation`), so
that they change only when the layout changes, not when the engine finds a shorter form. They are
normalised for dates. Regenerate them with:  pytest tests/test_render.py --regen-golden
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from types import MappingProxyType

import pytest
import sympy as sp
from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.check.display import read_display
from chaindyn_cli.engine.regressor import regressor
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import LinkSpec, Meta
from chaindyn_cli.publish.layout import SMALLER_TYPE, text_lines
from chaindyn_cli.publish.notation import latex
from chaindyn_cli.publish.render import (
    TEXT_WIDTH_PT,
    RenderError,
    latex_width,
    render_chain,
    render_index,
    render_master,
    resolve_datetime,
    template_dir,
)

REPO = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"
REFERENCE = REPO.parent / "shared" / "reference" / "threelink"
REGENERATE = os.environ.get("CHAINDYN_REGEN_GOLDEN") == "1"
STAMP = re.compile(r"\d{1,2}-[A-Za-z]{3}-\d{4} \d{1,2}:\d{2}(:\d{2})?")
TRANSFORMATIONS = (*standard_transformations, convert_xor)

th, L, Lc, m, a = symbols.theta, symbols.length, symbols.cog_length, symbols.mass, symbols.constant
c, s = sp.cos, sp.sin


def _links(relations: list[str | None], parents: list[int], cogs: list[Fraction] | None = None) -> tuple:
    cogs = cogs or [Fraction(0)] * len(relations)
    return tuple(LinkSpec(i + 1, parents[i], relations[i], cogs[i]) for i in range(len(relations)))


def golden_derivation() -> Derivation:
    """A perp-par-like three-link chain written out by hand: long entries, symmetric and negated ones."""
    spec = ChainSpec(
        name="goldenperppar3",
        title="perp par (golden)",
        links=_links([None, "perp", "par"], [0, 1, 2]),
        meta=Meta(mfilename="golden21perppar3", outfilename="goldenperppar3.org", datetime="21-Mar-2025 17:33:00"),
    )
    m11 = (
        a(1) / 2
        + a(2)
        + 2 * L(1) * a(3) * c(th(2) + th(3))
        + 2 * L(1) * c(th(2)) * (L(2) * m(3) + Lc(2) * m(2))
        + L(2) * a(3) * c(th(3))
        + L(2) * a(3) * c(2 * th(2) + th(3))
        + Lc(3) * a(3) * c(2 * th(2) + 2 * th(3)) / 2
        + c(2 * th(2)) * (L(2) ** 2 * m(3) + Lc(2) ** 2 * m(2)) / 2
    )
    m22 = a(1) + 2 * L(2) * a(3) * c(th(3))
    m23 = a(3) * (Lc(3) + L(2) * c(th(3)))
    first = L(1) * m(2) + L(1) * m(3) + Lc(1) * m(1) + Lc(3) * m(3) * c(th(2) + th(3))
    first += c(th(2)) * (L(2) * m(3) + Lc(2) * m(2))
    second = Lc(3) * m(3) * s(th(2) + th(3)) + s(th(2)) * (L(2) * m(3) + Lc(2) * m(2))
    c21 = (
        L(1) * Lc(3) * m(3) * s(th(2) + th(3))
        + L(1) * s(th(2)) * (L(2) * m(3) + Lc(2) * m(2))
        + L(2) * Lc(3) * m(3) * s(2 * th(2) + th(3))
        + Lc(3) ** 2 * m(3) * s(2 * th(2) + 2 * th(3)) / 2
        + s(2 * th(2)) * (L(2) ** 2 * m(3) + Lc(2) ** 2 * m(2)) / 2
    )
    c23 = L(2) * Lc(3) * m(3) * s(th(3))
    matrices = {
        "M": sp.ImmutableMatrix([[m11, 0, 0], [0, m22, m23], [0, m23, Lc(3) * a(3)]]),
        "G_x": sp.ImmutableMatrix([-s(th(1)) * first, -c(th(1)) * second, -Lc(3) * m(3) * s(th(2) + th(3)) * c(th(1))]),
        "G_y": sp.ImmutableMatrix([c(th(1)) * first, -s(th(1)) * second, -Lc(3) * m(3) * s(th(1)) * s(th(2) + th(3))]),
        "G_z": sp.ImmutableMatrix([0, Lc(3) * m(3) * c(th(2) + th(3)), Lc(3) * m(3) * c(th(2) + th(3))]),
        "C": sp.ImmutableMatrix([[0, -c21, 0], [c21, 0, -c23], [c23 - L(1) * Lc(3) * m(3) * s(th(2) + th(3)), c23, 0]]),
        "B": sp.ImmutableMatrix([[-2 * c21, 0, 0], [0, 0, -2 * c23], [0, 0, 0]]),
    }
    constants = (
        (a(1), L(2) ** 2 * m(3) + Lc(2) ** 2 * m(2) + Lc(3) ** 2 * m(3)),
        (a(2), L(1) ** 2 * m(2) + L(1) ** 2 * m(3) + Lc(1) ** 2 * m(1)),
        (a(3), Lc(3) * m(3)),
    )
    parameters = (L(1), L(2), Lc(1), Lc(2), Lc(3), m(1), m(2), m(3))
    return Derivation(spec, constants, MappingProxyType(matrices), parameters)


def golden_tree() -> Derivation:
    """A small branched chain without meta fields (header defaults), only G_y, cog at the end of link 1."""
    spec = ChainSpec(
        name="goldentree3",
        title="branched par perpz (golden)",
        links=_links([None, "par", "perpz"], [0, 1, 1], [Fraction(1), Fraction(0), Fraction(0)]),
        gravity="g_y",
    )
    mm = sp.ImmutableMatrix(
        [
            [a(1) + 2 * L(1) * Lc(2) * m(2) * c(th(2)), Lc(2) * m(2) * (Lc(2) + L(1) * c(th(2))), 0],
            [Lc(2) * m(2) * (Lc(2) + L(1) * c(th(2))), Lc(2) ** 2 * m(2), 0],
            [0, 0, Lc(3) ** 2 * m(3)],
        ]
    )
    zero = sp.zeros(3, 1)
    matrices = {
        "M": mm,
        "G_x": sp.ImmutableMatrix(zero),
        "G_y": sp.ImmutableMatrix([Lc(2) * m(2) * c(th(1) + th(2)) + L(1) * m(1) * c(th(1)), 0, 0]),
        "G_z": sp.ImmutableMatrix(zero),
        "C": sp.ImmutableMatrix(
            [[0, -L(1) * Lc(2) * m(2) * s(th(2)), 0], [L(1) * Lc(2) * m(2) * s(th(2)), 0, 0], [0] * 3]
        ),
        "B": sp.ImmutableMatrix([[-2 * L(1) * Lc(2) * m(2) * s(th(2)), 0, 0], [0] * 3, [0] * 3]),
    }
    constants = ((a(1), L(1) ** 2 * m(1) + L(1) ** 2 * m(2) + Lc(2) ** 2 * m(2)),)
    return Derivation(spec, constants, MappingProxyType(matrices), (L(1), Lc(2), Lc(3), m(1), m(2), m(3)))


def normalise(text: str) -> str:
    """Dates replaced by a placeholder, so golden files do not pin the date."""
    return STAMP.sub("<DATETIME>", text)


def check_golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if REGENERATE:
        GOLDEN.mkdir(exist_ok=True)
        path.write_text(normalise(text), encoding="utf-8", newline="\n")
        return
    if not path.exists():
        pytest.fail(f"{path} is missing; create it with pytest {__file__} --regen-golden")
    expected = path.read_text(encoding="utf-8")
    assert normalise(text) == expected, f"{name} changed; if intended: pytest {__file__} --regen-golden"


# -- golden layouts ---------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["tex", "org", "md"])
def test_golden_chain(fmt: str) -> None:
    check_golden(f"goldenperppar3.{fmt}", render_chain(golden_derivation(), fmt))


def test_golden_tree_tex() -> None:
    check_golden("goldentree3.tex", render_chain(golden_tree(), "tex", datetime="07-Mar-2025 17:16:37"))


def test_golden_master_and_index() -> None:
    chains = [golden_tree(), golden_derivation()]
    check_golden("master.tex", render_master("Dynamics of three link chains", chains))
    check_golden("index.md", render_index(chains, title="Dynamics of three link chains"))


# -- layout rules -----------------------------------------------------------------------------------


def test_header_lines() -> None:
    lines = render_chain(golden_derivation(), "tex").splitlines()
    assert lines[:12] == [
        "% Do not edit!",
        "% This file may get overwritten, make edits on a copy",
        "% nlinks=3",
        r"Type= $\perp \parallel $",
        r"\begin{verbatim}",
        "mfilename=golden21perppar3, outfilename=goldenperppar3.org, datetime=21-Mar-2025 17:33:00",
        "         cog: 0",
        "     inertia: 0",
        "    numlinks: 3",
        "     gravity: 'all'",
        "",
        r"\end{verbatim}",
    ]
    # Drawing, legend and notes sit between the header and the first display, with no line a reader of
    # published documents would take for a text expression (%) or a display (\[).
    first = lines.index(r"\[M=")
    assert lines[12] == r"\begin{center}" and lines[13].startswith(r"\begin{tikzpicture}")
    assert not [line for line in lines[12 : first - 1] if line.startswith(("%", r"\["))]
    assert lines[first - 1 : first + 2] == ["% 21-Mar-2025 17:33:00", r"\[M=", lines[first + 1]]
    assert lines[first + 1].startswith(r"\begin{bmatrix} t_{1} & 0 & 0\\ ")


def test_header_defaults_for_missing_meta() -> None:
    """Without meta fields the name stands in: mfilename=<name>, outfilename=<name>.org."""
    text = render_chain(golden_tree(), "tex", datetime="07-Mar-2025 17:16:37")
    assert "mfilename=goldentree3, outfilename=goldentree3.org, datetime=07-Mar-2025 17:16:37" in text
    assert "     parents: [0 1 1]" in text
    assert "        cogs: [1 0 0]" in text
    assert r"Type= $\parallel \perp_z $ (tree: links 2, 3 on link 1)" in text


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="../shared/reference is not here (a fresh clone)")
@pytest.mark.parametrize("name", ["dneplanar3", "dneperppar3", "dneperzpar3"])
def test_header_as_published(name: str, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The first 12 lines (comments, type line, verbatim header) are exactly the published ones."""
    published = (REFERENCE / f"{name}.tex").read_text(encoding="utf-8").splitlines()[:12]
    rendered = render_chain(derived(load_spec(REPO / "specs" / "threelink" / f"{name}.yaml")), "tex")
    assert rendered.splitlines()[:12] == published


def test_wide_entries_become_temporaries() -> None:
    """M_11 and the long C/B entries are printed as t_k; C_12 = -C_21 shares t_k; -2 C_21 gets its own."""
    text = render_chain(golden_derivation(), "tex")
    blocks = parse_blocks(text)
    assert blocks["M"].cells[0][0] == "t_{1}"
    c_cells = blocks["C"].cells
    assert c_cells[1][0] == "t_{2}" and c_cells[0][1] == "-t_{2}"
    assert blocks["B"].cells[0][0] == "-t_{3}"
    temporaries = [name for name in blocks if name.startswith("t_")]
    assert temporaries[:3] == ["t_1", "t_2", "t_3"]
    # the others stand for wide entries of Y_b, numbered on after those of the published matrices
    shown = {cell.strip("-") for row in blocks["Y_b"].cells for cell in row}
    assert {f"t_{{{name[2:]}}}" for name in temporaries[3:]} == shown & {f"t_{{{k}}}" for k in range(4, 99)}
    lines = text.splitlines()
    assert lines[lines.index(r"\[M=") + 12] == "where"


def test_long_scalars_break_into_lines() -> None:
    text = render_chain(golden_derivation(), "tex")
    t1 = parse_blocks(text)["t_1"]
    assert t1.latex.startswith(r"\begin{aligned}[t] &")
    lines = t1.latex.split(r"\\")
    assert len(lines) >= 2
    assert all(
        latex_width(re.sub(r"\\begin\{aligned\}\[t\]|\\end\{aligned\}|&|\\quad", "", ln), True) < TEXT_WIDTH_PT
        for ln in lines
    )


def _broken_product(head: int, inner: int, angle: int) -> sp.Expr:
    """A product shaped like the so101 import's t_41 terms: `head` short factors, then a sum whose first term
    (itself a factor times a sum of `inner` terms) nearly fills a line on its own."""
    first = c(th(5)) * sp.Add(*(m(k) * s(th(k % 6 + 1)) for k in range(1, inner + 1)))  # six angles: s_{10}
    second = s(th(5)) * sp.Add(*(m(k) * c(th(k % 6 + 1)) for k in range(1, inner + 1)))  # is theta_1+theta_0
    return sp.Mul(*(L(k) for k in range(1, head + 1))) * c(th(angle)) * (first + second)


def _line_estimates(tex: str, name: str) -> list[float]:
    """The layout's estimate of each line of a display as set after `NAME=`: its name, the line, and a
    continuation line's quad. amsmath sets each cell of an ``aligned`` block after ``{}``, so a line's leading
    sign is a binary operator there, with a medium space either side of it (pdflatex: ``{}\\quad +y`` is 4.4 pt
    wider than ``\\quad +y``)."""
    from chaindyn_cli.publish import layout

    aligned = tex.startswith(r"\begin{aligned}")
    lines = tex.split("\n")[1:-1] if aligned else [tex]
    bodies = [line.removeprefix("&").removeprefix(r"\quad ").removesuffix("\\\\") for line in lines]
    return [
        layout._prefix_width(name)
        + latex_width(("{}" if aligned else "") + body, True)
        + (layout._QUAD_PT if k else 0.0)
        for k, body in enumerate(bodies)
    ]


#: (case, the sign before the long term, how much narrower than a continuation line the term is without it)
SIGNED_TERMS = [
    ("a plus that only its glyph makes too wide", "+", (0.0, 7.78)),
    ("a minus that only its glyph makes too wide", "-", (0.0, 7.78)),
    ("a plus that only its spaces make too wide", "+", (7.78, 12.22)),
    ("a minus that only its spaces make too wide", "-", (7.78, 12.22)),
]


@pytest.mark.parametrize(("case", "sign", "gap"), SIGNED_TERMS, ids=[c[0] for c in SIGNED_TERMS])
def test_a_terms_leading_sign_counts_in_the_width_of_its_line(case: str, sign: str, gap: tuple[float, float]) -> None:
    """A term that fits a continuation line only without its sign is not set there whole: the sign's glyph
    (7.8 pt) and, at the start of an aligned line where it is binary, its spaces (4.4 pt) are part of the
    line. Measured without them, t_3 of two committed four-link trees (L_cog3 m_3 c_1 c_3 + s_1 (...)) had a
    line estimated at 465.6 pt (470.0 as set) against the budget of 459.7 pt."""
    from chaindyn_cli.publish import layout

    room = layout.WIDTH_BUDGET_PT - layout._prefix_width("t_3") - layout._QUAD_PT  # a continuation line's
    inner = sp.Add(*(L(k) * m(k) for k in range(1, 10)))
    family = [s(th(1)) * (inner + int("7" * digits) * m(9) * c(th(2))) for digits in range(1, 12)]  # 5 pt apart
    fitting = [t for t in family if gap[0] <= room - layout._width(t, display=True) < gap[1]]
    assert fitting, "no term of this family is as wide as the case needs"
    term = fitting[0]
    first = Lc(3) * m(3) * c(th(1)) * c(th(3))
    expr = first + term if sign == "+" else first - term
    block = layout._scalar_blocks(symbols.temporary(3), expr, "temporary", layout._Temporaries())[0]
    widths = _line_estimates(block.tex, block.name)
    assert max(widths) <= layout.WIDTH_BUDGET_PT, [round(w, 1) for w in widths]
    assert sp.expand(read_display(block.tex, block.name)[0, 0] - expr) == 0


BROKEN_PRODUCTS = [
    # (case, factors before the sum, terms of each bracket in the sum, a line ends after \bigl()
    ("the head fits beside the first piece", 2, 8, False),
    ("the second product's sign makes it too wide", 2, 10, True),
    ("a longer head", 6, 10, True),
    ("a head of a third of a line", 10, 8, True),
    ("a head of half a line", 14, 10, True),
    ("the first piece broken again", 6, 14, False),
]


@pytest.mark.parametrize(("case", "head", "inner", "alone"), BROKEN_PRODUCTS, ids=[c[0] for c in BROKEN_PRODUCTS])
def test_every_line_of_a_broken_product_is_within_the_width(case: str, head: int, inner: int, alone: bool) -> None:
    """A product too long for a line is broken inside its widest sum, and its sign, coefficient and short
    factors with \\bigl( (the opening) went before the sum's first piece, which was sized for a line without
    them: the so101 import's t_41 ran to 525 pt (34.8 pt overfull in the PDF) where 483.7 pt fit, and a head
    of half a line to 642 pt. Every line's estimate keeps to the width budget: where the opening and the first
    piece are too wide together, the line breaks after \\bigl( (only there); the display still says the
    expression."""
    from chaindyn_cli.publish import layout

    expr = _broken_product(head, inner, 1) - _broken_product(head, inner, 2)
    block = layout._scalar_blocks(symbols.temporary(41), expr, "temporary", layout._Temporaries())[0]
    assert block.tex.count(r"\bigl(") >= 2  # the products are broken, as is the point here
    widths = _line_estimates(block.tex, block.name)
    assert max(widths) <= layout.WIDTH_BUDGET_PT, [round(w, 1) for w in widths]
    assert any(line.endswith("\\bigl(\\\\") for line in block.tex.split("\n")) == alone
    assert sp.expand(read_display(block.tex, block.name)[0, 0] - expr) == 0


def test_huge_sum_is_split_across_displays() -> None:
    """A sum too tall for one page is shown as a sum of temporaries, each displayed (and parsed) itself."""
    base = golden_derivation()
    huge = sp.Add(*(k * L(1) * m(2) * c(k * th(2) + th(3)) for k in range(1, 160)))
    matrices = dict(base.matrices)
    matrices["G_z"] = sp.ImmutableMatrix([huge, 0, 0])
    d = Derivation(base.spec, base.constants, MappingProxyType(matrices), base.parameters)
    text = render_chain(d, "tex")
    blocks = parse_blocks(text)
    check_text_expressions(d, blocks)
    g_z = blocks["G_z"].cells[0][0]
    assert re.fullmatch(r"t_\{\d+\}", g_z)
    parts = temporary_sum(blocks[g_z.replace("{", "").replace("}", "")].latex)
    assert parts is not None and len(parts) >= 2


def test_a_sum_within_the_width_budget_but_too_tall_is_halved_not_split_term_by_term() -> None:
    """_shorten is asked for a sum that is too tall for a page although its text fits one run (tall fractions,
    as in a five-link chain's M(1,1)): it gives a few runs of several terms, not a temporary per term (which
    had shown 23 one-term temporaries), and the runs add up to the sum."""
    from chaindyn_cli.publish import layout

    terms = [L(1) * m(2) * c(k * th(2) + th(3)) / (k + 1) for k in range(1, 9)]
    temps = layout._Temporaries()
    parts = layout._shorten(sp.Add(*terms), temps)
    assert 2 <= len(parts) < len(terms)
    defined = dict(temps.order)
    assert sp.expand(sp.Add(*(p.xreplace(defined) for p in parts)) - sp.Add(*terms)) == 0


LONG_SUM = " + ".join(f"{k}*L_1*cos({k}*theta_2)" for k in range(1, 40)) + " - m_2"
TEXT_LINES = [
    # (case, text, limit, expected lines)
    ("short", "L_1*m_2 + a_3", 20, ("L_1*m_2 + a_3",)),
    ("at the limit", "a_1 + a_2 - a_3", 15, ("a_1 + a_2 - a_3",)),
    ("before the last operator in reach", "a_1 + a_2 - a_3 + a_4", 16, ("a_1 + a_2 ...", "- a_3 + a_4")),
    ("three lines", "a_1 + a_2 + a_3 + a_4 + a_5", 14, ("a_1 + a_2 ...", "+ a_3 ...", "+ a_4 + a_5")),
    ("no name or number cut", "100000*L_1 + 200000*L_2", 16, ("100000*L_1 ...", "+ 200000*L_2")),
    (
        "no operator in reach: the next one",
        "sin(theta_1)*cos(theta_2) + a_1",
        12,
        ("sin(theta_1)*cos(theta_2) ...", "+ a_1"),
    ),
    ("no operator at all", "sin(theta_1)*cos(theta_2)", 12, ("sin(theta_1)*cos(theta_2)",)),
]


@pytest.mark.parametrize(("case", "text", "limit", "expected"), TEXT_LINES, ids=[c[0] for c in TEXT_LINES])
def test_a_long_text_expression_goes_on_in_matlab_continuation_lines(
    case: str, text: str, limit: int, expected: tuple[str, ...]
) -> None:
    assert text_lines(text, limit) == expected


def test_continued_lines_are_within_the_limit_and_join_back_to_the_text() -> None:
    for limit in (40, 100, 333):
        lines = text_lines(LONG_SUM, limit)
        assert len(lines) > 1 and all(len(line) <= limit for line in lines)
        assert all(line.endswith(" ...") for line in lines[:-1]) and not lines[-1].endswith("...")
        assert " ".join(line.removesuffix(" ...") for line in lines) == LONG_SUM


# -- dates ------------------------------------------------------------------------------------------


def _undated() -> Derivation:
    d = golden_derivation()
    spec = ChainSpec(name=d.spec.name, title=d.spec.title, links=d.spec.links, meta=Meta())
    return Derivation(spec, d.constants, d.matrices, d.parameters)


def test_source_date_epoch(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1742578380")
    text = render_chain(_undated(), "tex")
    assert "datetime=21-Mar-2025 17:33:00" in text
    assert "% 21-Mar-2025 17:33:00" in text
    assert resolve_datetime(None) == "21-Mar-2025 17:33:00"


def test_spec_datetime_wins_over_source_date_epoch(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    assert "| datetime | 21-Mar-2025 17:33:00 |" in render_chain(golden_derivation(), "md")
    assert "| datetime | 01-Jan-1970 00:00:00 |" in render_chain(_undated(), "md")


def test_explicit_datetime_wins(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    text = render_chain(golden_derivation(), "org", datetime="01-Apr-2025 08:00:00")
    assert "#+DATE: 01-Apr-2025 08:00:00" in text and "21-Mar-2025" not in text


def test_without_any_date_the_clock_stamps(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    monkeypatch.setattr("time.time", lambda: 1742578380.5)
    for fmt in ("tex", "org", "md"):
        assert "21-Mar-2025 17:33:00" in render_chain(_undated(), fmt)


@pytest.mark.parametrize("bad", ["yesterday", "1.5", "12 34", "\u0661\u0662", "1_000"])  # int() read the last two
def test_bad_source_date_epoch(monkeypatch: pytest.MonkeyPatch, bad: str) -> None:
    """Bad input, as a spec's problems are: a ChaindynError the CLI reports in one line (tests/test_cli.py)."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", bad)
    with pytest.raises(ChaindynError, match=f"SOURCE_DATE_EPOCH={bad!r} is not a whole number of seconds"):
        render_chain(_undated(), "tex")


def test_bad_datetime_format() -> None:
    with pytest.raises(RenderError, match="21-Mar-2025 17:33:00"):
        render_chain(golden_derivation(), "tex", datetime="2025-03-21")


def test_unknown_format() -> None:
    with pytest.raises(ValueError, match="tex, org, md"):
        render_chain(golden_derivation(), "html")
    with pytest.raises(ValueError):
        render_master("x", [golden_derivation()], fmt="md")


# -- every chain of the repository ------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["tex", "org", "md"])
def test_deterministic(spec_path: Path, derived: Callable[[ChainSpec], Derivation], fmt: str) -> None:
    d = derived(load_spec(spec_path))
    first = render_chain(d, fmt)
    assert render_chain(d, fmt) == first
    assert "\r" not in first and first.endswith("\n") and not first.endswith("\n\n")


def test_text_expressions_read_back(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """Every `% ` line of a rendered .tex parses to the derivation's entry; the shown LaTeX matches it."""
    d = derived(load_spec(spec_path))
    check_text_expressions(d, parse_blocks(render_chain(d, "tex")))


def test_master_and_index_of_all_chains(derived: Callable[[ChainSpec], Derivation]) -> None:
    specs = sorted((REPO / "specs").glob("threelink/*.yaml"))
    if not specs:
        pytest.skip("no spec files under specs/threelink")
    chains = [derived(load_spec(p)) for p in specs]
    master = render_master("Dynamics of three link chains", chains)
    inputs = re.findall(r"\\input\{([^}]*)\}", master)
    assert sorted(inputs) == sorted(f"{d.spec.name}.tex" for d in chains)
    names = [i.removesuffix(".tex") for i in inputs]
    published = [n for n in ("dneplanar3", "dneperppar3", "dneperzpar3") if n in names]
    assert names[: len(published)] == published
    unbranched, branched = master.index(r"\section{Unbranched chains}"), master.index(r"\section{Branched chains")
    assert all(
        unbranched < master.index(rf"\input{{{d.spec.name}.tex}}") < branched for d in chains if not d.spec.is_branched
    )
    assert all(master.index(rf"\input{{{d.spec.name}.tex}}") > branched for d in chains if d.spec.is_branched)
    index = render_index(chains)
    for d in chains:
        for fmt in ("tex", "org", "md"):
            assert f"]({d.spec.name}.{fmt})" in index


def test_templates_found() -> None:
    assert {"chain.tex.j2", "chain.org.j2", "chain.md.j2", "master.tex.j2", "index.md.j2"} <= {
        p.name for p in template_dir().iterdir()
    }


# -- reading a rendered .tex back -------------------------------------------------------------------


class ParsedBlock:
    """One `\\[NAME=` ... `\\]` display of a rendered file and the `% ` text lines after it."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.latex = ""
        self.texts: list[str] = []

    @property
    def cells(self) -> list[list[str]]:
        body = self.latex.split(r"\begin{bmatrix}", 1)[1].split(r"\end{bmatrix}", 1)[0]
        return [[cell.strip() for cell in row.split("&")] for row in body.split(r"\\")]


def parse_blocks(text: str) -> dict[str, ParsedBlock]:
    blocks: dict[str, ParsedBlock] = {}
    current: ParsedBlock | None = None
    in_math = False
    for line in text.splitlines():
        if in_math:
            if line == r"\]":
                in_math = False
            else:
                current.latex = f"{current.latex} {line}".strip()
            continue
        start = re.fullmatch(r"\\\[([A-Za-z][A-Za-z0-9_{}]*)=", line)
        if start:
            name = start.group(1).replace("{", "").replace("}", "")
            assert name not in blocks, f"{name} displayed twice"
            current = blocks[name] = ParsedBlock(name)
            in_math = True
        elif line.startswith("% ") and current is not None and not STAMP.fullmatch(line[2:]):
            if current.texts and current.texts[-1].endswith(" ..."):  # MATLAB's continuation
                current.texts[-1] = f"{current.texts[-1][:-4]} {line[2:]}"
            else:
                current.texts.append(line[2:])
    assert not in_math, "unclosed display"
    return blocks


def check_text_expressions(d: Derivation, blocks: dict[str, ParsedBlock]) -> None:
    n = d.spec.numlinks
    names = symbols.parse_names(n) | {sym.name: sym for sym, _ in d.constants}
    names |= {name: symbols.temporary(int(name[2:])) for name in blocks if name.startswith("t_")}

    def read(text: str) -> sp.Expr:
        return parse_expr(text, local_dict=names, transformations=TRANSFORMATIONS)

    temporaries = {names[name]: read(block.texts[0]) for name, block in blocks.items() if name.startswith("t_")}
    constants = dict(d.constants)
    for name in d.published:
        matrix, block = d.matrices[name], blocks[name]
        assert len(block.texts) == matrix.rows * matrix.cols
        parsed = sp.ImmutableMatrix(matrix.cols, matrix.rows, [read(t) for t in block.texts]).T  # column-major
        assert parsed == matrix, name  # exactly the compact form
        assert sp.expand(parsed.xreplace(constants) - d.expanded(name)) == sp.zeros(matrix.rows, matrix.cols)
        assert_display_means(block, matrix, temporaries)
    for symbol, definition in d.constants:
        assert read(blocks[symbol.name].texts[0]) == definition
        assert_display_means(blocks[symbol.name], definition, temporaries)
    check_base_parameters(d, blocks, read, temporaries)
    for symbol, value in temporaries.items():  # a temporary's display says what its text says
        assert_display_means(blocks[symbol.name], value, temporaries)


def untemporary(expr: sp.Expr, temporaries: dict) -> sp.Expr:
    """expr with every temporary t_k replaced by what it stands for, down to the parameters and angles."""
    for _ in range(len(temporaries) + 1):
        expr, before = expr.xreplace(temporaries), expr
        if expr == before:
            break
    return expr


def assert_display_means(block: ParsedBlock, expected: sp.Expr | sp.MatrixBase, temporaries: dict) -> None:
    """The display of a block, as a reader reads it (check.display, which shares no table with the printers
    that wrote it: a printer that set sin as cos would agree with itself), means `expected` exactly."""
    shown = read_display(block.latex, block.name)
    want = sp.ImmutableMatrix(expected) if isinstance(expected, sp.MatrixBase) else sp.ImmutableMatrix([[expected]])
    assert shown.shape == want.shape, f"{block.name}: the display is {shown.shape}, the entry {want.shape}"
    for k, (a, b) in enumerate(zip(shown.T, want.T)):  # column-major, as the text is written
        difference = sp.expand(untemporary(a, temporaries) - untemporary(b, temporaries))
        assert difference == 0, f"{block.name}: entry {k + 1} (column-major) shows {a}, which is not {b}"


def check_base_parameters(
    d: Derivation, blocks: dict[str, ParsedBlock], read: Callable[[str], sp.Expr], temporaries: dict
) -> None:
    """Y_b and every base parameter's definition read back to the regressor's, exactly; the cells shown
    are the entries or the temporaries that stand for them."""
    base = regressor(d).base
    block = blocks["Y_b"]
    rows, cols = base.Y.shape
    assert len(block.texts) == rows * cols
    assert sp.ImmutableMatrix(cols, rows, [read(t) for t in block.texts]).T == base.Y
    assert_display_means(block, base.Y, temporaries)
    for beta in base.parameters:
        assert read(blocks[beta.name].texts[0]) == base.definitions[beta], beta
        assert_display_means(blocks[beta.name], base.definitions[beta], temporaries)


def temporary_sum(tex: str) -> list[tuple[int, int]] | None:
    """[(sign, k), ...] when a display shows only a sum of temporaries, else None."""
    body = re.sub(r"\\begin\{aligned\}\[t\]|\\end\{aligned\}|\\quad|&|\\\\|\s", "", tex)
    if not re.fullmatch(r"(?:[+-]?t_\{\d+\})+", body):
        return None
    return [(-1 if sign == "-" else 1, int(k)) for sign, k in re.findall(r"([+-]?)t_\{(\d+)\}", body)]


def test_templates_load_from_an_installed_layout(tmp_path: Path) -> None:
    """Installed, the templates are package data chaindyn_cli/templates (read with importlib.resources)."""
    package = tmp_path / "site" / "chaindyn_cli"
    shutil.copytree(REPO / "chaindyn_cli", package, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "templates", package / "templates")
    script = (
        "import chaindyn_cli, sys\n"
        "from chaindyn_cli import derive, load_spec\n"
        "from chaindyn_cli.publish.render import render_chain, template_dir\n"
        f"assert template_dir() == __import__('pathlib').Path({str(package / 'templates')!r}), template_dir()\n"
        f"d = derive(load_spec({str(REPO / 'specs' / 'twolink' / 'dneperp2.yaml')!r}))\n"
        "sys.stdout.write(render_chain(d, 'tex', datetime='01-Jan-2025 00:00:00'))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    run = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("% Do not edit!\n") and r"Type= $\perp $" in run.stdout


def test_many_columns() -> None:
    """A 3 x 15 B (a six-link chain's shape): MaxMatrixCols raised, columns drawn closer, entries exact."""
    base = golden_derivation()
    matrices = dict(base.matrices)
    wide = [[-(i + 1) * L(1) * m(2) * s((j + 1) * th(2) - th(3)) for j in range(15)] for i in range(3)]
    matrices["B"] = sp.ImmutableMatrix(wide)
    d = Derivation(base.spec, base.constants, MappingProxyType(matrices), base.parameters)
    text = render_chain(d, "tex")
    lines = text.splitlines()
    b = lines.index(r"\[B=")
    assert lines[b - 2] == r"\setcounter{MaxMatrixCols}{15}"
    assert re.match(r"\\setlength\{\\arraycolsep\}\{\d+(\.5)?pt\}\\begin\{bmatrix\}", lines[b + 1])
    blocks = parse_blocks(text)
    assert len(blocks["B"].cells[0]) == 15
    check_text_expressions(d, blocks)
    assert r"\setlength" not in render_chain(d, "md")  # KaTeX has no \setlength; Markdown viewers scroll


def test_a_matrix_too_wide_even_with_close_columns_is_set_in_smaller_type() -> None:
    """A 3 x 24 B (as wide as a four-link tree's Y_b with full inertia) does not fit with its columns 1 pt
    apart: the display is set in a smaller type, in a group of its own; the entries stay exact."""
    base = golden_derivation()
    wide = [[-(i + 1) * L(1) * m(2) * s((j + 1) * th(2) - th(3)) for j in range(24)] for i in range(3)]
    d = Derivation(
        base.spec,
        base.constants,
        MappingProxyType(dict(base.matrices) | {"B": sp.ImmutableMatrix(wide)}),
        base.parameters,
    )
    text = render_chain(d, "tex")
    lines = text.splitlines()
    b = lines.index(r"\[B=")
    assert lines[b - 3] == r"\setcounter{MaxMatrixCols}{24}"
    assert lines[b - 2] in {rf"\begingroup\{size}" for size, _ in SMALLER_TYPE}
    assert re.match(r"\\setlength\{\\arraycolsep\}\{\d+(\.5)?pt\}\\begin\{bmatrix\}", lines[b + 1])
    assert lines[b + 2 : b + 4] == [r"\]", r"\endgroup"]
    assert text.count(r"\begingroup") == text.count(r"\endgroup") == 1
    blocks = parse_blocks(text)
    assert len(blocks["B"].cells[0]) == 24
    check_text_expressions(d, blocks)
    assert r"\begingroup" not in render_chain(d, "md")  # Markdown viewers scroll


# -- what every format must get right -----------------------------------------------------------------


def _many_temporaries() -> Derivation:
    """The golden chain with a C whose twelve distinct wide entries each need a temporary."""
    base = golden_derivation()
    wide = [
        [sum(k * L(1) * Lc(3) * m(3) * s(k * th(2) + (3 * i + j + 1) * th(3)) for k in range(1, 16)) for j in range(4)]
        for i in range(3)
    ]
    matrices = dict(base.matrices)
    matrices["B"] = sp.ImmutableMatrix([row[:3] for row in wide])
    matrices["C"] = sp.ImmutableMatrix([row[1:] for row in wide])
    return Derivation(base.spec, base.constants, MappingProxyType(matrices), base.parameters)


def test_two_digit_names_are_braced_in_every_format() -> None:
    d = _many_temporaries()
    tex = render_chain(d, "tex")
    blocks = parse_blocks(tex)
    assert "t_10" in blocks and r"\[t_{10}=" in tex and r"\[t_10=" not in tex
    assert r"\[t_1=" in tex  # one-digit names stay as published
    check_text_expressions(d, blocks)
    for fmt in ("md", "org"):
        text = render_chain(d, fmt)
        displays = re.findall(r"(?:```math|\\begin\{equation\*\})\n(.*?)\n(?:```|\\end\{equation\*\})", text, re.S)
        assert any("t_{10}" in x for x in displays), fmt
        assert not any(re.search(r"[at]_\d{2}", x) for x in displays), fmt


def test_a_diagonal_entry_of_m_never_shows_a_leading_minus() -> None:
    """An entry that reads -(...) is named as it is: t_k = -a_1 + ..., shown as t_k, never -t_k."""
    base = golden_derivation()
    m11 = -base.matrices["M"][0, 0]  # prints with a leading minus, and is wide
    matrices = dict(base.matrices)
    matrices["M"] = sp.ImmutableMatrix(3, 3, lambda i, j: m11 if (i, j) == (0, 0) else base.matrices["M"][i, j])
    d = Derivation(base.spec, base.constants, MappingProxyType(matrices), base.parameters)
    blocks = parse_blocks(render_chain(d, "tex"))
    assert blocks["M"].cells[0][0] == "t_{1}"
    assert (
        sp.sympify(blocks["t_1"].texts[0], locals=symbols.parse_names(3) | {"a_1": a(1), "a_2": a(2), "a_3": a(3)})
        == m11
    )


def test_no_diagonal_entry_of_m_shows_a_leading_minus(
    spec_path: Path, derived: Callable[[ChainSpec], Derivation]
) -> None:
    d = derived(load_spec(spec_path))
    cells = parse_blocks(render_chain(d, "tex"))["M"].cells
    assert not [cells[i][i] for i in range(len(cells)) if cells[i][i].startswith("-")]


def test_one_link_chain_has_no_b_in_any_format() -> None:
    from chaindyn_cli import derive
    from chaindyn_cli.publish.json_doc import chain_json

    spec = ChainSpec("one1", "one link", _links([None], [0]), meta=Meta(datetime="01-Jan-2025 00:00:00"))
    d = derive(spec)
    assert d.matrices["B"].shape == (1, 0)
    tex = render_chain(d, "tex")
    assert r"\[B=" not in tex and "No $B$" in tex and r"\begin{bmatrix}  \end{bmatrix}" not in tex
    for fmt in ("md", "org"):
        text = render_chain(d, fmt)
        assert "B = zeros" not in text and "B(" not in text and "B=" not in text, fmt  # no MATLAB, no matrix
        note = {"md": "No $`B`$: with one joint", "org": r"No \(B\): with one joint"}[fmt]
        assert note in text and text.count("the equation of motion has no") == 1, fmt
        assert r"\begin{bmatrix}  \end{bmatrix}" not in text
    assert "no $B$ term" in tex  # the legend says so too
    assert "B" not in __import__("json").loads(chain_json(d))["published"]


def test_master_has_contents_bookmarks_a_page_per_chain_and_names_the_files(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    chains = [derived(load_spec(p)) for p in sorted((REPO / "specs").glob("threelink/*.yaml"))]
    if not chains:
        pytest.skip("no spec files under specs/threelink")
    master = render_master("Dynamics of three link chains", chains, folder="threelink")
    assert r"\tableofcontents" in master and r"\usepackage[hidelinks,bookmarksnumbered]{hyperref}" in master
    assert r"\usepackage{tikz}" in master
    for d in chains:
        name = d.spec.name
        assert rf"\nolinkurl{{threelink/{name}.tex}}" in master, name
        heading = master.index(rf"\label{{chain:{name}}}")
        assert master.rfind(r"\clearpage", 0, heading) > master.rfind(r"\input{", 0, heading), name
    # The section title carries the type symbols, the title and the name, and a Unicode bookmark.
    assert r"\subsection{\texorpdfstring{$\perp \parallel$}{⊥∥} perp par (\texttt{dneperppar3})}" in master
    assert "Notation and conventions" in master


def test_legend_describes_every_symbol_and_option_of_a_chain() -> None:
    """Built from the data: symbols of the new spec options and the options themselves are explained."""
    from chaindyn_cli import derive

    links = (
        LinkSpec(1, 0, None, Fraction(0), cog_vector=("xcog1", "ycog1", Fraction(0)), zero=90),
        LinkSpec(2, 1, "perp", Fraction(1, 2), offset="d_2", axis=-1),
    )
    spec = ChainSpec(
        "opts2",
        "options",
        links,
        inertia="full",
        values=(("L_1", Fraction(3, 10)),),
        meta=Meta(datetime="01-Jan-2025 00:00:00"),
    )
    d = derive(spec)
    text = render_chain(d, "md")
    legend = text[text.index("## Notation") : text.index("## M")]
    used = set().union(*(d.matrices[n].free_symbols for n in d.published), *(v.free_symbols for _, v in d.constants))
    for symbol in used | {sym for sym, _ in d.constants}:
        assert f"$`{latex(symbol)}`$" in legend, symbol
    for phrase in (
        "offset of joint",
        "products of inertia",
        "coordinates of the COG",
        "turns about $`-z_{2}`$",
        "a further $`90^\\circ`$",
        "$`L_{1} = 0.3`$",  # numbers given by values: print as decimals
        "cog: vector",
        "cog: 0.5",
        "inertia: full",
        "B`$ is $`2 \\times 1`$",
        "\\dot{\\theta}_{1}\\dot{\\theta}_{2}",
    ):
        assert phrase in legend, phrase


def test_legend_explains_the_symbols_of_the_base_parameters(derived: Callable[[ChainSpec], Derivation]) -> None:
    """Y_b's rates, accelerations and gravity components, the base parameters and the standard ones: the
    legend names every one (dnetypeA3 shows only G_y, but Y_b holds g_x too)."""
    d = derived(load_spec(REPO / "specs" / "threelink" / "dnetypeA3.yaml"))
    text = render_chain(d, "md")
    legend = text[text.index("## Notation") : text.index("## M")]
    base = regressor(d).base
    shown = set().union(*(e.free_symbols for e in base.Y), *(e.free_symbols for e in base.definitions.values()))
    assert {symbols.by_name("g_x"), symbols.by_name("thetad_2"), symbols.by_name("thetadd_3")} <= shown
    for symbol in shown | {b for b in base.parameters if b.name.endswith("R")}:
        assert f"$`{latex(symbol)}`$" in legend, symbol
    for phrase in (
        "rate of joint",
        "acceleration of joint",
        "standard inertial parameters",
        "base parameters $`\\beta`$",
    ):
        assert phrase in legend, phrase
    assert "(see Base parameters)" in legend and "## Base parameters" in text


def test_a_y_b_too_large_to_print_is_named_not_printed(monkeypatch: pytest.MonkeyPatch) -> None:
    """Past YB_DISPLAY_TERM_LIMIT the section keeps pi, the regroupings and every base parameter's display,
    and says where Y_b is instead of printing it (what a six-joint arm imported from URDF needs)."""
    from chaindyn_cli.publish import layout

    monkeypatch.setattr(layout, "YB_DISPLAY_TERM_LIMIT", 0)
    d = golden_derivation()
    base = regressor(d).base
    tex = render_chain(d, "tex")
    blocks = parse_blocks(tex)
    assert "Y_b" not in blocks and "too large to print usefully" in tex
    assert {b.name for b in base.parameters} <= set(blocks)
    for fmt in ("md", "org"):
        text = render_chain(d, fmt)
        assert "too large to print usefully" in text and "Y_b(" not in text and "Y_{b}=" not in text
        assert all(f"{b.name} = " in text for b in base.parameters), fmt


def test_a_regrouped_mass_is_a_base_parameter_in_the_legend_and_its_regrouping_written_plainly(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """m_2R (a mass that other parameters regroup into, here with 1/(L_1 + d_2)) is explained as a base
    parameter, not as one named in the spec, its definition writes the lone sum below the bar
    without brackets, and a group regrouped with -1 reads - YY_3 - YY_4."""
    from conftest import rational_chain

    d = derived(rational_chain())
    text = render_chain(d, "md")
    legend = text[text.index("## Notation") : text.index("## M")]
    beta = regressor(d).base.parameters
    assert symbols.by_name("m_2R") in beta
    entry = next(part for part in legend.split("; ") if "($`ZZ_{iR}`$)" in part)  # the base parameters' entry
    assert f"({len(beta)} in all)" in entry and "base parameters $`\\beta`$" in entry  # every beta, R or not
    assert "named in the spec" not in legend  # where m_2R went before
    tex = render_chain(d, "tex")
    assert r"m_{2R} = m_{2}+\frac{MZ_{3}}{L_{1}+d_{2}}" in tex
    # a regrouping with coefficient -1, which sympy distributes over its group: joined by -, not by +-
    assert r"XX_{3R} = XX_{3}-YY_{3}-YY_{4}" in tex and "+-" not in tex


FLOOR_CASES = [
    (  # the family: the first moment only a turning gravity shows drops out
        "specs/threelink/dneperppar3.yaml",
        "on the floor (gravity along $z$ only, $g_x = g_y = 0$), 7 base parameters remain: $MX_{1R}$ does not "
        "enter $\\tau$ there (its column of $Y_b$ zero); the floor's $Y_b$ is the columns of $Y_b$ they keep, "
        "with $g_x = g_y = 0$ (in the JSON and the code: floor\\_base\\_regressor)",
    ),
    (  # a planar chain in a vertical plane, gravity along its y: nothing changes
        "specs/threelink/dnetypeA3.yaml",
        "on the floor (gravity along $y$ only, $g_x = g_z = 0$), the same 6 base parameters",
    ),
    (  # a shoulder offset: the next mass is seen only as inertia about the vertical joint 1
        "name: shoulder2\nlinks: [{}, {relation: perp, offset: d}]\n",
        "on the floor (gravity along $z$ only, $g_x = g_y = 0$), 4 base parameters remain: $MX_{1}$ does not "
        "enter $\\tau$ there (its column of $Y_b$ zero); $m_{2}$ is regrouped into $ZZ_{1R}$: there it stands for "
        "$ZZ_{1}+m_{2}\\,\\left({L_{1}}^2+{d_{2}}^2\\right)$ of the base parameters above; the floor's $Y_b$",
    ),
]


@pytest.mark.parametrize(("source", "line"), FLOOR_CASES, ids=["family", "same", "regrouped"])
def test_the_base_section_says_what_identification_gets_of_a_robot_on_the_floor(
    derived: Callable[[ChainSpec], Derivation], source: str, line: str
) -> None:
    """The documents' Y_b holds all three gravity components; with gravity in one direction only (a robot
    standing on the floor, the common case) its stacked columns lose rank, and the section says which base
    parameters drop out or regroup, as the JSON's "floor" and the generated floor routines have them."""
    from chaindyn_cli.model.spec import parse_spec

    spec = load_spec(REPO / source) if source.endswith(".yaml") else parse_spec(source, "shoulder2.yaml")
    tex = render_chain(derived(spec), "tex")
    assert f"\\item {line}" in tex


@pytest.mark.parametrize(
    ("zero", "written"),
    [("12.5", "12.5"), ("270", "-90"), ("-90", "-90"), ("180", "180"), ("-180", "180"), ("1/3", "1/3")],
)
def test_a_zero_angle_reads_as_a_reader_writes_it(zero: str, written: str) -> None:
    """The engine holds a zero angle in [0, 360) as a Fraction; the legend says 12.5 (not 25/2) and -90 (not 270)."""
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish.legend import _joint_items

    spec = parse_spec(f"name: z\nlinks: [{{}}, {{relation: perp, zero: {zero}}}]\n", "z.yaml")
    item = f"frame 2 is turned by a further ${written}^\\circ$ about $z_{{2}}$ at $\\theta_{{2}} = 0$"
    assert item in _joint_items(spec)


AT, HALF = r"$(\frac{3}{10}, \frac{1}{5}, \frac{1}{10})$", r"$\frac{1}{2}$"
JOINT_PLACES = {  # links of the chain: (its short legend's items for joint 2, the full notation's, if any)
    "at-and-offset": (
        "[{}, {relation: perp, at: [0.3, 0.2, 0.1], offset: 0.5, cog: [0.2, 0.1, 0.3]}]",
        [f"joint 2 sits {HALF} along its axis from {AT} in frame 1 (not from the end of link 1)"],
        f"joint 2 sits {HALF} along its axis (offset:) from {AT} in frame 1 (at:), not at the end of link 1",
    ),
    "offset": (
        "[{}, {relation: perp, offset: 0.5}]",
        [f"joint 2 sits {HALF} along its axis from the end of link 1"],
        None,
    ),
    "at": (
        "[{}, {relation: perp, at: [0.3, 0.2, 0.1]}]",
        [f"joint 2 sits at {AT} in frame 1 (not at the end of link 1)"],
        f"joint 2 sits at {AT} in frame 1 (at:), not at the end of link 1",
    ),
}
#: $math$ of the legend's LaTeX as each format delimits it
MATH = {"tex": r"$\1$", "org": r"\\(\1\\)", "md": r"$`\1`$"}


@pytest.mark.parametrize("case", JOINT_PLACES)
def test_the_legend_measures_an_offset_from_where_the_joint_is_placed(
    derived: Callable[[ChainSpec], Derivation], case: str
) -> None:
    """The engine places a joint at at: (else the end of its parent link), then its offset along its own axis
    (at + d z_i, tests/test_against_pinocchio.py): one sentence says so, in every format, never that the joint sits
    at at: and also d from the end of its parent link."""
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish.legend import _frame_items, _joint_items

    links, short, full = JOINT_PLACES[case]
    spec = parse_spec(f"name: zb\nlinks: {links}\n", "zb.yaml")
    assert [item for item in _joint_items(spec) if item.startswith("joint 2 ")] == short
    assert [item for item in _frame_items([spec]) if item.startswith("joint 2 ")] == ([full] if full else [])
    d = derived(spec)
    for fmt, math in MATH.items():
        text = render_chain(d, fmt)
        assert re.sub(r"\$(.*?)\$", math, short[0]) in text, fmt
        assert text.count("end of link 1") == 1, fmt  # that sentence's, no other saying where joint 2 sits


def test_the_offset_symbol_is_measured_from_where_the_joint_is_placed(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """d_i, in the symbols of a chain whose offset joint is placed with at:, runs from that place too."""
    from chaindyn_cli.model.spec import parse_spec

    spec = parse_spec("name: zd\nlinks: [{}, {relation: perp, at: [0.3, 0.2, 0.1], offset: d}]\n", "zd.yaml")
    assert (
        "$d_{2}$ ($d_i$): offset of joint $i$ along its own axis, from where the joint is placed without it: its "
        "place at: where it has one, else the end of its parent link (the base origin for joint 1);"
    ) in render_chain(derived(spec), "tex")


def test_a_title_is_shown_as_written_and_one_joint_has_no_type(derived: Callable[[ChainSpec], Derivation]) -> None:
    """Org's markup (emphasis, $math$, <targets>) in a title is kept from being read by a word joiner (U+2060)
    where it could begin (a slash that cannot open emphasis stays alone), which the .org's LaTeX header then
    defines, and only then; LaTeX's OT1 < > | become their text commands;
    one joint shows "none (one joint)" for its type in every format, and its legend names no parent-to-child
    transform; the gravity example follows the spec's gravity option. (tests/test_documents.py runs such a
    title through Emacs and pdflatex.)"""
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.pipeline import render_chain_files
    from chaindyn_cli.publish.render import render_standalone

    title = "a _u_ *b* /i/ =v= ~c~ +s+ $d$ <b> |p| a^b G_x 1/2"
    spec = parse_spec(f"name: one\ntitle: {title!r}\nlinks: [{{}}]\ngravity: g_z\n", "one.yaml")
    derivation = derived(spec)
    files = render_chain_files(derivation, ("tex", "org", "md"))
    org = files["one.org"].splitlines()[0]
    joiner = "\u2060"  # invisible: Emacs' HTML <title> shows the line as written, where entities showed
    assert org == (
        "#+TITLE: a \u2060_u_ \u2060*b* \u2060/i/ \u2060=v= \u2060~c~ \u2060+s+ $\u2060d$\u2060 <\u2060b> |p| a\u2060^b"
        " G_x 1/2 (one)"
    )
    assert org.replace(joiner, "") == f"#+TITLE: {title} (one)"
    assert rf"#+LATEX_HEADER: \newunicodechar{{{joiner}}}{{\chaindynjoin}}" in files["one.org"]  # pdflatex's
    plain = render_chain_files(derived(parse_spec("name: two\nlinks: [{}]\n", "two.yaml")), ("org",))["two.org"]
    assert joiner not in plain and "chaindynjoin" not in plain  # a title with nothing to escape: no header
    assert r"\textless{}b\textgreater{} \textbar{}p\textbar{}" in render_standalone(derivation)  # the title
    for name, text in ((n, t) for n, t in files.items() if not n.endswith(".svg")):
        assert "none (one joint)" in text, name
        assert "from parent to child" not in text and "with ;" not in text, name
        assert "0, 9.81]" in text and "for gravity along" in text, name


def test_an_option_fraction_is_shown_as_the_spec_and_the_json_write_it(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """cog: 1/3 reads 1/3 in the header and the legend (as in the spec and the JSON), not 0.3333333333333333."""
    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.pipeline import render_chain_files

    spec = parse_spec("name: third\nlinks: [{}, {relation: par}]\ncog: 1/3\n", "third.yaml")
    for name, text in render_chain_files(derived(spec), ("tex", "org", "md")).items():
        if not name.endswith(".svg"):
            assert "0.333" not in text and "cog: 1/3" in text, name


@pytest.mark.parametrize(
    ("values", "base"),
    [
        ("{m_1: 0, m_2: 0}", "it has no base parameters"),  # nothing moves a mass: no Y_b columns at all
        ("{Lcog1: 0, Lcog2: 0}", "the same base parameter"),  # m_2 alone, a base parameter as it is
    ],
)
def test_values_that_leave_little_to_identify_still_render(values: str, base: str) -> None:
    """Masses or COGs given as 0 leave the base parameters empty, or each one a spec parameter with nothing
    to define: every format is still written, the base section saying what is left."""
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.model.spec import parse_spec

    spec = parse_spec(f"name: z\nlinks: [{{}}, {{relation: par}}]\nvalues: {values}\n", "z.yaml")
    derivation = derive(spec)
    for fmt in ("tex", "org", "md"):
        text = render_chain(derivation, fmt, datetime="01-Jan-2026 00:00:00")
        assert "Base parameters" in text and base in " ".join(text.split()), fmt
