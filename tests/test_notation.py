"""Notation: the published LaTeX shorthands, MATLAB text that parses back exactly, and type lines."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from sympy.parsing.sympy_parser import convert_xor, parse_expr, rationalize, standard_transformations
from sympy.printing.precedence import precedence

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.engine.derivation import MATRIX_NAMES
from chaindyn_cli.engine.regressor import regressor
from chaindyn_cli.model import symbols
from chaindyn_cli.model.spec import LinkSpec, Meta
from chaindyn_cli.publish import layout, notation
from chaindyn_cli.publish.notation import (
    decimal_numbers,
    latex,
    latex_pieces,
    latex_text,
    matlab,
    sympy_term_order,
    text,
    type_line,
    type_math,
    type_text,
)
from chaindyn_cli.publish.texwidth import joined_width, latex_width

th = symbols.theta
L, Lc, m, a, t = symbols.length, symbols.cog_length, symbols.mass, symbols.constant, symbols.temporary
TRANSFORMATIONS = (*standard_transformations, convert_xor)


def parse(text: str, n_links: int, extra: dict[str, sp.Symbol] | None = None) -> sp.Expr:
    """The published way of reading a text expression back."""
    names = symbols.parse_names(n_links) | {f"a_{k}": a(k) for k in range(1, 40)} | (extra or {})
    return parse_expr(text, local_dict=names, transformations=TRANSFORMATIONS)


LATEX_CASES: list[tuple[sp.Expr, str]] = [
    # symbols
    (L(1), "L_{1}"),
    (Lc(2), "L_{cog2}"),
    (m(3), "m_{3}"),
    (symbols.inertia("xx", 2), "I_{xx2}"),
    (a(4), "a_{4}"),
    (t(1), "t_{1}"),
    (th(2), r"\theta_{2}"),
    # shorthands: one angle, or a sum of angles each with coefficient 1
    (sp.cos(th(1)), "c_1"),
    (sp.sin(th(2)), "s_2"),
    (sp.cos(th(2) + th(3)), "c_{23}"),
    (sp.sin(th(2) + th(3)), "s_{23}"),
    (sp.cos(th(1) + th(2) + th(3)), "c_{123}"),
    (sp.sin(th(3) + th(1)), "s_{13}"),
    (sp.cos(th(10)), "c_{10}"),
    (sp.cos(th(1) + th(10)), "c_{1,10}"),
    # no shorthand: written out
    (sp.cos(2 * th(2) + th(3)), r"\cos\left(2\,\theta_{2}+\theta_{3}\right)"),
    (sp.cos(2 * th(2) + 2 * th(3)), r"\cos\left(2\,\theta_{2}+2\,\theta_{3}\right)"),
    (sp.sin(th(2) - th(3)), r"\sin\left(\theta_{2}-\theta_{3}\right)"),
    (sp.sin(2 * th(2)), r"\sin\left(2\,\theta_{2}\right)"),
    (sp.cos(-th(2)), "c_2"),  # sympy makes cos(-x) cos(x)
    # products, powers, fractions, signs
    (2 * L(1) * a(4) * sp.cos(th(2) + th(3)), r"2\,L_{1}\,a_{4}\,c_{23}"),
    (L(1) ** 2 * m(2), r"{L_{1}}^2\,m_{2}"),
    (Lc(3) ** 12, r"{L_{cog3}}^{12}"),
    (sp.cos(th(2)) ** 2, r"{c_2}^2"),
    (sp.cos(2 * th(2)) ** 2, r"\cos^{2}\left(2\,\theta_{2}\right)"),
    (
        Lc(3) * a(4) * sp.cos(2 * th(2) + 2 * th(3)) / 2,
        r"\frac{L_{cog3}\,a_{4}\,\cos\left(2\,\theta_{2}+2\,\theta_{3}\right)}{2}",
    ),
    (-L(1) * Lc(3) * m(3) * sp.sin(th(2) + th(3)), r"-L_{1}\,L_{cog3}\,m_{3}\,s_{23}"),
    (a(4) * (Lc(3) + L(2) * sp.cos(th(3))), r"a_{4}\,\left(L_{cog3}+L_{2}\,c_3\right)"),
    (-sp.sin(th(1)) * (L(1) * m(2) + Lc(1) * m(1)), r"-s_1\,\left(L_{1}\,m_{2}+L_{cog1}\,m_{1}\right)"),
    (a(3) + 2 * L(2) * a(4) * sp.cos(th(3)), r"a_{3}+2\,L_{2}\,a_{4}\,c_3"),  # constant terms first
    (a(1) - L(2) * m(3) * sp.cos(th(2)) / 2, r"a_{1}-\frac{L_{2}\,m_{3}\,c_2}{2}"),
    (sp.Rational(3, 4) * Lc(3) ** 2 * m(3), r"\frac{3\,{L_{cog3}}^2\,m_{3}}{4}"),
    (sp.Rational(1, 2), r"\frac{1}{2}"),
]


@pytest.mark.parametrize(("expr", "expected"), LATEX_CASES, ids=[e for _, e in LATEX_CASES])
def test_latex(expr: sp.Expr, expected: str) -> None:
    assert latex(expr) == expected


MATLAB_CASES: list[tuple[sp.Expr, str]] = [
    (th(2), "theta_2"),
    (L(1), "L_1"),
    (Lc(3), "Lcog3"),
    (m(3), "m_3"),
    (a(4), "a_4"),
    (L(2) ** 2 * m(3) / 2, "(L_2^2*m_3)/2"),
    (a(1) / 2, "a_1/2"),
    (sp.cos(th(2) + th(3)), "cos(theta_2 + theta_3)"),
    (Lc(3) * a(4) * sp.cos(2 * th(2) + 2 * th(3)) / 2, "(Lcog3*a_4*cos(2*theta_2 + 2*theta_3))/2"),
    (a(3) + 2 * L(2) * a(4) * sp.cos(th(3)), "a_3 + 2*L_2*a_4*cos(theta_3)"),
    (-sp.sin(th(1)) * (L(1) * m(2) + Lc(1) * m(1)), "-sin(theta_1)*(L_1*m_2 + Lcog1*m_1)"),
    (-L(2) * Lc(3) * m(3) * sp.sin(th(2) - th(3)) / 2, "-(L_2*Lcog3*m_3*sin(theta_2 - theta_3))/2"),
]


@pytest.mark.parametrize(("expr", "expected"), MATLAB_CASES, ids=[e for _, e in MATLAB_CASES])
def test_matlab(expr: sp.Expr, expected: str) -> None:
    assert matlab(expr) == expected
    assert parse(expected, 3) == expr


x, y, z, w = L(1), L(2), m(1), m(2)
TRICKY: list[sp.Expr] = [
    # Numbers and minus signs must never meet a bracketed sum first (sympy would distribute them).
    2 * (x + y) * (z + w),
    -(x + y) * (z + w),
    (x + y) * (z + w) / 2,
    -sp.Rational(3, 4) * (x + y) * (z + w),
    -(x + y) * sp.sin(th(1)),
    sp.Rational(3, 4) * x,
    -x / 2,
    x**-2 * y,
    sp.cos(th(2)) ** 3 * (x + y) ** 2,
    sp.Integer(0),
    sp.Integer(-7),
    sp.Rational(-5, 3),
]


@pytest.mark.parametrize("expr", TRICKY, ids=[str(e) for e in TRICKY])
def test_matlab_round_trip_tricky(expr: sp.Expr) -> None:
    assert parse(matlab(expr), 3) == expr


def test_matlab_round_trip_every_entry(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """Every entry of every matrix (and every constant) of every chain reads back to itself, exactly."""
    d = derived(load_spec(spec_path))
    constants = {sym.name: sym for sym, _ in d.constants}
    failures = []
    exprs = [(f"{name}{ij}", e) for name in MATRIX_NAMES for ij, e in _entries(d.matrices[name])]
    exprs += [(sym.name, definition) for sym, definition in d.constants]
    for label, expr in exprs:
        text = matlab(expr)
        back = parse(text, d.spec.numlinks, constants)
        if back != expr:
            failures.append(f"{label}: {text}")
    assert not failures, "\n".join(failures)


def _entries(matrix: sp.ImmutableMatrix) -> list[tuple[tuple[int, int], sp.Expr]]:
    return [((i + 1, j + 1), matrix[i, j]) for j in range(matrix.cols) for i in range(matrix.rows)]


def _spec(relations: list[str], parents: list[int] | None = None) -> ChainSpec:
    parents = parents or list(range(len(relations) + 1))
    links = [LinkSpec(1, 0, None, Fraction(0))]
    links += [LinkSpec(i + 2, parents[i + 1], r, Fraction(0)) for i, r in enumerate(relations)]
    return ChainSpec(name="x", title="x", links=tuple(links), meta=Meta())


TYPE_CASES = [
    (["par", "par"], None, r"$\parallel \parallel $", "∥∥"),
    (["perp", "par"], None, r"$\perp \parallel $", "⊥∥"),
    (["perpz", "par"], None, r"$\perp_z \parallel $", "⊥z∥"),
    (["perpz", "perpz"], None, r"$\perp_z \perp_z $", "⊥z⊥z"),
    (["perp"], None, r"$\perp $", "⊥"),
    (
        ["par", "par"],
        [0, 1, 1],
        r"$\parallel \parallel $ (tree: links 2, 3 on link 1)",
        "∥∥ (tree: links 2, 3 on link 1)",
    ),
    (
        ["perp", "par", "perpz", "par"],
        [0, 1, 2, 1, 4],
        r"$\perp \parallel \perp_z \parallel $ (tree: links 2, 4 on link 1; link 3 on link 2; link 5 on link 4)",
        "⊥∥⊥z∥ (tree: links 2, 4 on link 1; link 3 on link 2; link 5 on link 4)",
    ),
]


@pytest.mark.parametrize(("relations", "parents", "line", "text"), TYPE_CASES, ids=[c[3] for c in TYPE_CASES])
def test_type_line(relations: list[str], parents: list[int] | None, line: str, text: str) -> None:
    spec = _spec(relations, parents)
    assert type_line(spec) == line
    assert type_text(spec) == text
    assert type_math(spec) in line


def test_published_type_lines() -> None:
    """The type lines of the published documents, from the real spec files."""
    root = Path(__file__).resolve().parents[1] / "specs" / "threelink"
    expected = {"dneplanar3": r"$\parallel \parallel $", "dneperppar3": r"$\perp \parallel $"}
    expected["dneperzpar3"] = r"$\perp_z \parallel $"
    for name, line in expected.items():
        assert type_line(load_spec(root / f"{name}.yaml")) == line


def test_latex_text() -> None:
    assert latex_text(r"$\perp_z \parallel $") == "⊥z∥"
    assert latex_text(r"plain \& text") == "plain & text"


# -- the printers' shortcuts print what sympy's own machinery would -----------------------------------


def _sums(exprs: list[sp.Expr]) -> list[sp.Add]:
    found = {a for e in exprs for a in sp.preorder_traversal(e) if isinstance(a, sp.Add)}
    return sorted(found, key=sp.default_sort_key)


def _shown(d: Derivation) -> list[sp.Expr]:
    """Every expression a chain's documents and JSON print: matrices, constants, Y and Y_b."""
    reg = regressor(d)
    exprs = [e for name in MATRIX_NAMES for e in (*d.matrices[name], *d.expanded(name))]
    exprs += [value for _, value in d.constants]
    return exprs + list(reg.Y) + list(reg.base.Y) + list(reg.base.definitions.values())


def test_term_order_is_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """sympy_term_order is as_ordered_terms without its recomputed sort keys: the same order, every sum."""
    sums = _sums(_shown(derived(load_spec(spec_path))))
    assert sums
    wrong = [str(s) for s in sums if sympy_term_order(s) != s.as_ordered_terms()]
    assert not wrong, wrong[:3]


def test_dense_term_order_is_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The dense exponent vectors (for sums with a negative power) order every sum as sympy does too."""
    sums = [s for s in _sums(_shown(derived(load_spec(spec_path)))) if len(s.args) > 2]  # not the 2-term case
    wrong = [str(s) for s in sums if notation.dense_term_order(s.args) != s.as_ordered_terms()]
    assert not wrong, wrong[:3]


@pytest.mark.parametrize(
    "expr",
    [
        1 - L(1),  # sympy's special case: a number first
        2 - 3 * L(1),
        -L(1) + L(2) * sp.sqrt(2) + L(2),  # a number factor folded into the coefficient
        L(1) ** 2 + L(1) + 1,
        sp.sin(th(1)) ** 2 + sp.cos(th(1)) * L(1) - sp.Rational(1, 3) * m(2),
        L(1) ** 2 * m(2) + L(1) * m(2) ** 2 + L(1) * m(2) + m(2) + L(1) ** 3,  # one a prefix of another
        L(1) / m(2) + L(1) * m(2) + m(2) ** -2,  # negative exponents: the dense vector
    ],
    ids=str,
)
def test_term_order_edge_cases(expr: sp.Add) -> None:
    assert sympy_term_order(expr) == expr.as_ordered_terms()
    if len(expr.args) > 2:
        assert notation.dense_term_order(expr.args) == expr.as_ordered_terms()


def test_printed_once_prints_as_sympy(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The memoised text printer writes sympy.sstr's characters, in both term orders."""
    exprs = _shown(derived(load_spec(spec_path)))
    for order in (None, "none"):
        wrong = [str(e) for e in exprs if text(e, order=order) != sp.sstr(e, order=order)]
        assert not wrong, (order, wrong[:3])


def test_memo_follows_decimal_numbers() -> None:
    """Decimal numbers are part of what is remembered: the same expression prints both ways."""
    expr = sp.Rational(1, 4) * L(1) * m(2)
    plain = (latex(expr), matlab(expr), latex_pieces(expr))
    with decimal_numbers():
        decimals = (latex(expr), matlab(expr), latex_pieces(expr))
    assert plain == (r"\frac{L_{1}\,m_{2}}{4}", "(L_1*m_2)/4", (r"\frac{L_{1}\,m_{2}}{4}",))
    assert decimals == (r"0.25\,L_{1}\,m_{2}", "0.25*L_1*m_2", ("0.25", r"\,", "L_{1}", r"\,", "m_{2}"))
    assert (latex(expr), matlab(expr)) == plain[:2]


x5, y6 = symbols.by_name("xcog5"), symbols.by_name("ycog6")
#: (product, its LaTeX and MATLAB text with decimal numbers on) - a chain with values: prints its numbers
#: where they take fewest digits, inside or outside a bracketed sum
READABLE: list[tuple[sp.Expr, str, str]] = [
    (  # a robot's 12-decimal mass under a common factor: the factor moves into the sum
        sp.Rational(1, 4 * 10**12) * L(1) * sp.cos(th(2)) * (10**12 * a(7) + 2902434423391 * x5),
        r"0.25\,L_{1}\,c_2\,\left(a_{7}+2.902434423391\,x_{cog5}\right)",
        "0.25*L_1*cos(theta_2)*(a_7 + 2.902434423391*xcog5)",
    ),
    (  # and a constant term of the sum too
        sp.Rational(1197, 80000000) * sp.sin(th(2)) * (8000 * L(2) * m(3) + 2717),
        r"0.1197\,s_2\,\left(L_{2}\,m_{3}+0.339625\right)",
        "0.1197*sin(theta_2)*(L_2*m_3 + 0.339625)",
    ),
    (  # nothing gets shorter: as it was
        sp.Rational(1, 8) * L(1) * (3 * a(7) + 7 * m(2)),
        r"0.125\,L_{1}\,\left(3\,a_{7}+7\,m_{2}\right)",
        "0.125*L_1*(3*a_7 + 7*m_2)",
    ),
    (  # fewer characters, but 2284863086/1112368457 inside: decimals are never traded for a fraction
        sp.cos(th(5))
        * (
            sp.Rational(17136473145, 10**12) * sp.sin(th(2) + th(3) + th(4))
            + sp.Rational(83427634275, 10**13) * (sp.sin(th(2) - 2 * th(6)) + sp.sin(th(2) + 2 * th(6)))
        ),
        r"c_5\,\left(0.0083427634275\,\sin\left(\theta_{2}-2\,\theta_{6}\right)"
        r"+0.0083427634275\,\sin\left(\theta_{2}+2\,\theta_{6}\right)+0.017136473145\,s_{234}\right)",
        "cos(theta_5)*(0.0083427634275*sin(theta_2 - 2*theta_6) + 0.0083427634275*sin(theta_2 + 2*theta_6) "
        "+ 0.017136473145*sin(theta_2 + theta_3 + theta_4))",
    ),
    (  # a fraction that does not terminate and fits a double stays a fraction: no digits are invented
        sp.Rational(600488, 31499) * x5 * (a(7) + x5),
        r"\frac{600488\,x_{cog5}\,\left(a_{7}+x_{cog5}\right)}{31499}",
        "(600488*xcog5*(a_7 + xcog5))/31499",
    ),
]
#: cos 30 degrees as the engine holds it, to 30 digits, times 10^30
COS30 = 866025403784438646763723170753
#: numbers longer than a double (a zero angle of 30 degrees: (x + sqrt(3) y)/32 within 1e-16; products of a
#: robot's numbers) print rounded
ROUNDED: list[tuple[sp.Expr, str, str]] = [
    (
        a(7) * sp.cos(th(2)) * (145744576428100647 * x5 + 252437011301075696 * y6) / 4663826445699220880,
        r"0.03125\,a_{7}\,c_2\,\left(x_{cog5}+1.73205080756888\,y_{cog6}\right)",
        "0.03125*a_7*cos(theta_2)*(xcog5 + 1.73205080756888*ycog6)",
    ),
    (
        -sp.Rational(11223484165855852605101606641804775547, 120725699535646902500000000000000000000000000)
        * sp.sin(th(5)),
        r"-0.0000000929668182418928\,s_5",
        "-0.0000000929668182418928*sin(theta_5)",
    ),
    (  # an exact decimal of 22 significant digits, a product of a robot's numbers (the SO-101's M(1,1))
        sp.Rational("0.0056164071651343439823923291061275") + sp.Rational("0.002492673079497995888") * sp.sin(th(2)),
        r"0.00561640716513434+0.002492673079498\,s_2",
        "0.00561640716513434 + 0.002492673079498*sin(theta_2)",
    ),
    (  # a 45-degree zero angle's cos and sin differ by 5e-17: a number that rounds to 1 is not written
        sp.sin(th(1))
        * (140281745063256665 * sp.sin(th(2)) - 140281745063256672 * sp.cos(th(2)))
        * m(3)
        / 198388346421822553,
        r"0.707106781186547\,m_{3}\,s_1\,\left(s_2-c_2\right)",
        "0.707106781186547*m_3*sin(theta_1)*(sin(theta_2) - cos(theta_2))",
    ),
    (  # an integer of 40 digits (cos 30 deg times a mass of 1e40) rounds as a fraction does; it kept 31 digits
        sp.Integer(8660254037844386467637231707529361834) * 10**3 * m(3) * sp.cos(th(2)),
        r"8660254037844390000000000000000000000000\,m_{3}\,c_2",
        "8660254037844390000000000000000000000000*m_3*cos(theta_2)",
    ),
    (  # the long numbers sit in the terms' own sums: they come out through the terms
        L(3)
        * (
            (-2914891528562012940 * L(1) - 145744576428100647) * sp.sin(th(2) + th(3))
            + (5048740226021513920 * L(1) + 252437011301075696) * sp.cos(th(2) + th(3))
        )
        / 11659566114248052200,
        r"0.0125\,L_{3}\,\left(s_{23}\,\left(-20\,L_{1}-1\right)+1.73205080756888\,c_{23}\,\left(20\,L_{1}+1\right)\right)",
        "0.0125*L_3*(sin(theta_2 + theta_3)*(-20*L_1 - 1) + 1.73205080756888*cos(theta_2 + theta_3)*(20*L_1 + 1))",
    ),
    (  # a 30-digit cosine's content, taken out of sums two levels deep by compaction: taken back in, level by
        # level, not weighed out to 0.0000000000000000000000000000005 s_2 (866025403784438646763723170753 ...)
        sp.sin(th(2))
        * (
            sp.Rational(1, 2 * 10**30)
            * L(4)
            * m(4)
            * (COS30 * L(4) * sp.sin(2 * th(4)) + (2 * COS30 * L(3) + 5 * 10**28) * sp.sin(th(4)))
            * sp.sin(th(3))
            + sp.Rational(1, 2 * 10**31)
            * L(4)
            * m(4)
            * (5 * 10**30 * L(4) * sp.sin(2 * th(4)) + (10**31 * L(3) - COS30) * sp.sin(th(4)))
            * sp.cos(th(3))
        ),
        r"s_2\,\left(0.433012701892219\,L_{4}\,m_{4}\,s_3\,\left(L_{4}\,\sin\left(2\,\theta_{4}\right)+2\,s_4\,"
        r"\left(L_{3}+0.0288675134594813\right)\right)+0.25\,L_{4}\,m_{4}\,c_3\,\left(L_{4}\,\sin\left(2\,\theta_{4}"
        r"\right)+2\,s_4\,\left(L_{3}-0.0866025403784439\right)\right)\right)",
        "sin(theta_2)*(0.433012701892219*L_4*m_4*sin(theta_3)*(L_4*sin(2*theta_4) + 2*sin(theta_4)*(L_3"
        " + 0.0288675134594813)) + 0.25*L_4*m_4*cos(theta_3)*(L_4*sin(2*theta_4) + 2*sin(theta_4)*(L_3"
        " - 0.0866025403784439)))",
    ),
]


@pytest.mark.parametrize(("expr", "tex", "matlab_text"), READABLE, ids=[str(e)[:40] for e in READABLE])
def test_decimal_numbers_sit_where_they_are_shortest(expr: sp.Expr, tex: str, matlab_text: str) -> None:
    """With decimals on, the same number, exactly: the MATLAB text reads back (decimals as the rationals they
    are) to expr's value, and to the product the printers wrote; without decimals, nothing moves."""
    plain = (latex(expr), matlab(expr))
    with decimal_numbers():
        assert (latex(expr), matlab(expr)) == (tex, matlab_text)
        written = notation.coefficient_and_factors(expr)
    names = symbols.parse_names(6) | {"a_7": a(7), "xcog5": x5, "ycog6": y6}
    back = parse_expr(matlab_text, local_dict=names, transformations=(*TRANSFORMATIONS, rationalize))
    assert sp.expand(back - expr) == 0
    assert back == sp.Mul(*written)
    assert "." not in "".join(plain)  # fractions, the number outside its sums, as the published documents


@pytest.mark.parametrize(("expr", "tex", "matlab_text"), ROUNDED, ids=[str(e)[:40] for e in ROUNDED])
def test_numbers_longer_than_a_double_print_rounded(expr: sp.Expr, tex: str, matlab_text: str) -> None:
    """With decimals on, a fraction of more than 15 digits above or below the line, or a decimal of more than
    15 significant digits, prints to 15 significant digits (each within 5e-15 of itself): read back, within
    1e-14 of the terms' size at random points (a term's number is a product of two rounded ones at most);
    without decimals, exactly as it is."""
    with decimal_numbers():
        assert (latex(expr), matlab(expr)) == (tex, matlab_text)
    names = symbols.parse_names(6) | {"a_7": a(7), "xcog5": x5, "ycog6": y6}
    back = parse_expr(matlab_text, local_dict=names, transformations=(*TRANSFORMATIONS, rationalize))
    assert back != expr  # rounded, not exact
    rng = np.random.default_rng(5)
    terms = sp.Add.make_args(sp.expand(expr))
    for _ in range(20):
        point = {s: sp.Float(rng.uniform(-2, 2), 30) for s in expr.free_symbols}
        exact, shown = expr.xreplace(point).evalf(30), back.xreplace(point).evalf(30)
        size = sum(abs(term.xreplace(point).evalf(30)) for term in terms)
        assert abs(shown - exact) <= 1e-14 * size
    assert parse(matlab(expr), 6, {"a_7": a(7), "xcog5": x5, "ycog6": y6}) == expr


ROBOT_NUMBERS = """\
name: numbers
links:
  - {offset: d}
  - {relation: perpz, cog: [0.028720000001, ycog2, 0.003495]}
  - {relation: perp, offset: -0.102349389178}
cog: vector
inertia: full
values: {d_1: 0.333, L_2: 0.316000000017, m_1: 4.970684, m_2: 1.118276760247, xcog1: 0.002081}
"""


def test_readable_products_of_a_robot_are_the_same_numbers() -> None:
    """Over every product of a chain with a robot's 12-decimal numbers: where the printers move a number, the
    product they write is the same exactly, and the sum divided term by term is sympy's own Add of those
    terms, argument for argument (readable_product builds it without sympy's flattening)."""
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.model.spec import parse_spec

    d = derive(parse_spec(ROBOT_NUMBERS, "numbers.yaml"))
    products = {
        node
        for matrix in d.matrices.values()
        for entry in matrix
        for node in sp.preorder_traversal(entry)
        if isinstance(node, sp.Mul) and not notation.is_negative_term(node)
    }
    moved = 0
    for product in sorted(products, key=sp.default_sort_key):
        readable = notation.readable_product(product)
        if readable is None:
            continue
        moved += 1
        coeff, rest = readable
        assert sp.expand(coeff * rest - product) == 0, product
        for total, written in zip(sp.Mul.make_args(product.as_coeff_Mul()[1]), sp.Mul.make_args(rest)):
            if isinstance(written, sp.Add) and written != total:
                divisor = sp.cancel(total / written)
                assert divisor.is_Rational and written.args == sp.Add(*(t / divisor for t in total.args)).args
    assert moved >= 20, moved  # the chain's numbers do move: the test reaches what it checks
    with decimal_numbers():
        shown = [latex(e) for e in d.matrices["M"]]
    assert not any("000000000" in tex for tex in shown), [tex for tex in shown if "000000000" in tex][:1]


def test_pieces_join_to_the_latex_and_measure_alike(
    spec_path: Path, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """latex_pieces joins to latex exactly, and the width summed over its pieces is the whole string's."""
    for expr in _shown(derived(load_spec(spec_path))):
        pieces = latex_pieces(expr)
        tex = latex(expr)
        assert "".join(pieces) == tex
        for display in (False, True):
            assert joined_width(pieces, display) == pytest.approx(latex_width(tex, display), rel=1e-12, abs=1e-9)


class _DirectLatex(notation.ChainLatexPrinter):
    JOIN_PIECES = False


def test_joined_pieces_print_as_the_printer_does(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """Sums and products print as their pieces joined: the characters the printer writes directly."""
    direct = _DirectLatex()
    for decimals in (False, True):
        with decimal_numbers(decimals):
            wrong = [str(e) for e in _shown(derived(load_spec(spec_path))) if latex(e) != direct.doprint(e)]
        assert not wrong, (decimals, wrong[:3])


def test_negative_terms_are_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """is_negative_term reads the sign of sympy's as_coeff_Mul coefficient, for every subexpression."""
    exprs = _shown(derived(load_spec(spec_path)))
    parts = sorted({s for e in exprs for s in sp.preorder_traversal(e)}, key=sp.default_sort_key)
    parts += [-p for p in parts]
    wrong = [str(p) for p in parts if notation.is_negative_term(p) != _sympy_negative(p)]
    assert not wrong, wrong[:3]


def _sympy_negative(expr: sp.Basic) -> bool:
    if isinstance(expr, sp.Add) or not isinstance(expr, sp.Expr):
        return False
    coeff = expr.as_coeff_Mul()[0]
    return bool(coeff.is_Number and coeff.is_negative)


@pytest.mark.parametrize(
    ("expr", "negative"),
    [
        (-L(1), True),
        (L(1), False),
        (-2 * L(1) * m(2), True),
        (sp.Rational(-1, 2) * L(1), True),
        (sp.Float(-0.5) * L(1), True),
        (sp.Integer(-3), True),
        (sp.S.Zero, False),
        (-sp.pi, True),
        (sp.pi, False),
        (sp.S.NegativeInfinity, False),  # only extended negative: sympy calls it not negative
        (L(1) - L(2), False),  # a sum has no leading sign of its own
        (-sp.sin(th(1)), True),
    ],
    ids=str,
)
def test_negative_term_edge_cases(expr: sp.Expr, negative: bool) -> None:
    assert notation.is_negative_term(expr) is negative
    assert _sympy_negative(expr) is negative


def test_sort_keys_are_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The remembered sort keys equal sympy's own, for every subexpression a chain prints, and order them
    the same; they hold Python numbers only (compared without sympy)."""
    exprs = _shown(derived(load_spec(spec_path)))
    subexpressions = sorted({s for e in exprs for s in sp.preorder_traversal(e)}, key=sp.default_sort_key)
    wrong = [str(s) for s in subexpressions if notation.sort_key(s) != s.sort_key()]
    assert not wrong, wrong[:3]
    sympy_objects = [str(s) for s in subexpressions if _holds_sympy(notation.sort_key(s))]
    assert not sympy_objects, sympy_objects[:3]
    shuffled = subexpressions[::-1]
    assert sorted(shuffled, key=notation.sort_key) == sorted(shuffled, key=lambda s: s.sort_key())


def _holds_sympy(key: object) -> bool:
    return isinstance(key, sp.Basic) or (isinstance(key, tuple) and any(_holds_sympy(part) for part in key))


def test_precedence_is_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The text printers' remembered precedence equals sympy's for every subexpression a chain prints."""
    exprs = _shown(derived(load_spec(spec_path)))
    subexpressions = sorted({s for e in exprs for s in sp.preorder_traversal(e)}, key=sp.default_sort_key)
    subexpressions += [-s for s in subexpressions if isinstance(s, sp.Mul)] + [sp.zoo * L(1), -2 * L(1) * m(2)]
    wrong = [str(s) for s in subexpressions if notation._precedence(s) != precedence(s)]
    assert not wrong, wrong[:3]


@pytest.mark.parametrize(
    "expr",
    [
        -L(1) * m(2) / 2,
        sp.Rational(3, 4) * L(1) * (L(2) + m(3)),
        -(L(2) + m(3)) * sp.sin(th(1)),
        L(1) / (2 * m(2)),  # a negative power: StrPrinter's own path
        2 * sp.sqrt(2) * L(1),
        sp.Mul(1, L(1), evaluate=False),  # unevaluated
        -(sp.cos(th(1) - th(2)) ** 2) * L(1) ** 3,
        sp.Float(0.5) * L(1),
    ],
    ids=str,
)
def test_text_products_as_sympy(expr: sp.Expr) -> None:
    for order in (None, "none"):
        assert text(expr, order=order) == sp.sstr(expr, order=order)


def test_minus_outside_is_sympys(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    """The layout's remembered could_extract_minus_sign equals sympy's, for every sum and product a chain
    prints and their negations."""
    exprs = _shown(derived(load_spec(spec_path)))
    parts = sorted(
        {s for e in exprs for s in sp.preorder_traversal(e) if isinstance(s, (sp.Add, sp.Mul))},
        key=sp.default_sort_key,
    )
    parts += [-p for p in parts] + [sp.zoo * L(1), L(1) - L(2), L(2) - L(1)]
    wrong = [str(p) for p in parts if layout._minus_outside(p) != p.could_extract_minus_sign()]
    assert not wrong, wrong[:3]


def test_temporaries_are_found_for_either_sign() -> None:
    """A temporary stands for its expression and its negation, and for nothing else with the same terms."""
    temps = layout._Temporaries()
    long_sum = L(1) * m(2) * sp.sin(th(2)) - L(2) * m(3) * sp.cos(th(3)) + a(1)
    t_1 = temps.name(long_sum)
    assert temps.lookup(long_sum) == t_1
    assert temps.lookup(-long_sum) == -t_1
    assert temps.lookup(L(1) * m(2) * sp.sin(th(2)) + L(2) * m(3) * sp.cos(th(3)) + a(1)) is None  # one sign flipped
    assert temps.lookup(long_sum + 1) is None
    t_2 = temps.name(-L(1) * m(2) - L(2) * m(3))  # kept without its leading minus: t_2 = L_1 m_2 + L_2 m_3
    assert t_2 == -t(2)
    assert temps.lookup(L(1) * m(2) + L(2) * m(3)) == t(2)
    assert temps.order[1] == (t(2), L(1) * m(2) + L(2) * m(3))
    t_3 = temps.name(-L(3))  # a single term, either sign
    assert (t_3, temps.lookup(L(3))) == (-t(3), t(3))
    # a diagonal entry of M is positive and prints as +t_k: where the known temporary would show -t_1, a new
    # one stands for it (t_4 = -long_sum), and is found again for it
    diagonal = temps.name(-long_sum, keep_sign=True)
    assert diagonal == t(4) and temps.order[3] == (t(4), -long_sum)
    assert temps.name(-long_sum, keep_sign=True) == t(4) and temps.name(long_sum) == t_1


def test_a_symbolic_chain_with_a_zero_angle_rounds_what_a_double_cannot_hold(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """No values: fractions stay fractions, but the 18-digit denominators of a 30-degree zero angle's
    rotation (70 digits after the products) print to 15 significant digits, as with values, and the legend
    says so; a chain of quarter turns keeps its exact fractions."""
    import re

    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish.render import render_chain

    text = (
        "name: z30\nlinks: [{}, {relation: perp, zero: 30}, {relation: par}]\nmeta: {datetime: 01-Jan-2026 00:00:00}\n"
    )
    tex = render_chain(derived(parse_spec(text, "z30.yaml")), "tex")
    fractions = re.findall(r"\\frac\{([^{}]*)\}\{([^{}]*)\}", tex)
    assert all(len(re.sub(r"\D", "", part)) <= 15 for pair in fractions for part in pair)
    assert not re.search(r"\d{16,}/\d|/\d{16,}", "\n".join(line for line in tex.splitlines() if line.startswith("% ")))
    assert "numbers are exact fractions but for those longer than a double holds" in tex
    assert "0.866025403784439" in tex  # cos 30 degrees, rounded
    quarter = render_chain(derived(load_spec(Path(__file__).parents[1] / "specs/threelink/dneperppar3.yaml")), "tex")
    assert "longer than a double holds" not in quarter


@pytest.mark.parametrize(
    "chain",
    [
        "links: [{}, {relation: perp, zero: 30}, {relation: perp, zero: 20}]\ncog: 0.5",
        # compaction takes a 30-digit content out of sums two levels deep (C, and the C code's temporaries)
        "links: [{}, {relation: perp}, {relation: par, zero: 30}, {relation: perp, offset: 0.05}]",
    ],
    ids=["30-20", "deep"],
)
def test_a_product_broken_across_lines_keeps_its_numbers_readable(
    derived: Callable[[ChainSpec], Derivation], chain: str
) -> None:
    """Zero angles that are not quarter turns: sums too wide for a line are broken inside their brackets
    (\\bigl( ... \\bigr)), and read as they do on one line and in the text - numbers of at most 15
    significant digits - not as a 36-digit factor 2.2e-36 times 36-digit integers, their exact form; in
    every format."""
    import re

    from chaindyn_cli.model.spec import parse_spec
    from chaindyn_cli.publish.render import render_chain

    text = f"name: e\n{chain}\nmeta: {{datetime: 01-Jan-2026 00:00:00}}\n"
    d = derived(parse_spec(text, "e.yaml"))
    for fmt in ("tex", "md", "org"):
        document = render_chain(d, fmt)
        assert document.count("\\bigl(") > 10, fmt  # the case: products cut inside their sums
        numbers = re.findall(r"(?<![\w.])\d+(?:\.\d+)?", document)
        assert max(len(n.replace(".", "").lstrip("0")) for n in numbers) <= 15, fmt


def test_coefficients_no_float_holds_are_printed() -> None:
    """A rational beyond a double's range is ordered by an infinity: int division overflowed, a traceback out
    of the renderer (a spec's values are bounded, 1e-50..1e50; the printer does not rest on it), and a fraction
    of 4300 digits is too long for the decimals without str() of it (which Python refuses)."""
    x, y = sp.symbols("L_1 m_1")
    huge = sp.Integer(10) ** 400
    assert notation.text(-huge * x * y + x) == f"-{huge}*L_1*m_1 + L_1"
    assert notation.text(x / huge + y) == f"L_1/{huge} + m_1"
    assert notation._too_long(10**5000 + 1, 3) and not notation._too_long(1, 10**5000)
