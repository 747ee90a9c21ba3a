"""The fast LaTeX reader behind the width estimate reads what pylatexenc reads, for everything we print."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import sympy as sp
from conftest import spec_files

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.engine.regressor import regressor
from chaindyn_cli.publish import notation
from chaindyn_cli.publish.texwidth import (
    FractionPiece,
    Node,
    joined_width,
    latex_width,
    parse,
    parse_fast,
    parse_pylatexenc,
)


def normalised(nodes: list[Node]) -> list[Node]:
    """Whitespace carries no width: drop it, and join the character runs it separated."""
    out: list[Node] = []
    for node in nodes:
        if node[0] == "c":
            chars = "".join(node[1].split())
            if not chars:
                continue
            if out and out[-1][0] == "c":
                out[-1] = ("c", out[-1][1] + chars)
            else:
                out.append(("c", chars))
        elif node[0] == "g":
            out.append(("g", normalised(node[1])))
        elif node[0] == "m":
            out.append(("m", node[1], tuple(normalised(a) for a in node[2])))
        else:
            out.append(node)
    return out


def printed(d: Derivation) -> set[str]:
    """The LaTeX of every entry, of every top-level term and of every constant of a derivation, and of Y_b
    and the base parameters."""
    exprs: list[sp.Expr] = [e for name in d.published for e in d.matrices[name]]
    exprs += [definition for _, definition in d.constants]
    base = regressor(d).base
    exprs += [*base.Y, *base.definitions.values()]
    found = set()
    for expr in exprs:
        found.add(notation.latex(expr))
        found.update(notation.latex(term) for _, term in notation.ordered_terms(expr))
    return found


def test_every_printed_entry_takes_the_fast_path_and_reads_as_pylatexenc_reads_it(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    files = spec_files()
    if not files:
        pytest.skip("no spec files under specs/")
    strings = set().union(*(printed(derived(load_spec(path))) for path in files))
    assert len(strings) > 300
    for tex in sorted(strings):
        fast = parse_fast(tex)
        assert fast is not None, tex
        assert normalised(fast) == normalised(parse_pylatexenc(tex)), tex


@pytest.mark.parametrize(
    "tex",
    [
        "{}={}",
        r"\bigl(x+y",
        r"x\bigr)",
        r"\quad -L_{1}",
        r"\frac{a_{1}\,\cos\left(2\,\theta_{2}\right)}{2}",
        r"{L_{cog3}}^2\,m_{3}",
        r"x_\theta",
        r"\frac {a} {b}",
        r"s_{1,10}\,c_{12}",
        r"{\dot{\theta}_{1}}^2\,\ddot{\theta}_{2}",
        r"x_\dot{\theta}",
    ],
)
def test_edge_cases_agree(tex: str) -> None:
    fast = parse_fast(tex)
    assert fast is not None
    assert normalised(fast) == normalised(parse_pylatexenc(tex))


@pytest.mark.parametrize("tex", [r"a & b", r"&\quad x", r"\sqrt{x}", r"\frac12", r"\mathrm{d}x", "~x"])
def test_other_latex_falls_back_to_pylatexenc(tex: str) -> None:
    assert parse_fast(tex) is None
    assert parse(tex) == parse_pylatexenc(tex)
    assert latex_width(tex) > 0


def test_unbalanced_braces_are_an_error_as_before() -> None:
    with pytest.raises(Exception, match=r"(?i)brace|group|unexpected|end"):
        latex_width("{x")


L1, L2, m2, m3, th2 = sp.symbols("L_1 L_2 m_2 m_3 theta_2")


@pytest.mark.parametrize(
    "expr",
    [
        L1 * m2 / 2,
        -3 * L1 * L2 * sp.sin(th2) / 4,
        L1 * (m2 / 2 + m3 / 3) * sp.cos(th2) / 5,  # fractions inside a fraction's bracketed numerator
        L1 / m2,
        2 * L1 + L2 * m3 / 8,  # a fraction after an ordinary atom and a binary sign
    ],
    ids=str,
)
def test_fractions_measured_from_their_parts_as_the_whole_string(expr: sp.Expr) -> None:
    """A fraction piece is measured from its numerator's and denominator's pieces: the width of its LaTeX."""
    pieces = notation.latex_pieces(expr)
    assert any(isinstance(piece, FractionPiece) for piece in pieces)
    for display in (False, True):
        assert joined_width(pieces, display) == pytest.approx(latex_width(notation.latex(expr), display), abs=1e-9)
