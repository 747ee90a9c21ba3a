"""model/printed.py prints a parameter name as sympy's LaTeX printer does (the documents print a spec's own
names with it), without importing sympy; the spec refuses a name that would look like one of the documents'
symbols by what it prints."""

from __future__ import annotations

import random

import sympy as sp

from chaindyn_cli.model.printed import look_alike, printed

#: names with every rule of sympy's split: trailing digits, _ and __ pieces, Greek names (upper and lower
#: case, the upright capitals), the named symbols, accents and other endings, stacked
NAMED = (
    "L1 a1 theta1 t1 s_12 c_23 tau_1 beta Beta Mu Pi x_cog3 I_zz3 I_zz_3 thetadot1 thetaddot_2 alphahatdotprime "
    "L__1 x__a_b ab12cd a1b2 mu lamda Lamda khi varphi hbar xbar xvec xprime xnorm Xcal xbm omegadot G_x Gx x_1_2 "
    "y2 xc3 zeta gamma N Q Y Yb Y_b Lcog3 L_cog3 ddot dot_x x_dot tau"
).split()


def _names() -> list[str]:
    rng = random.Random(7)
    pieces = ("a", "L", "x", "I", "c", "s", "t", "_", "__", "1", "23", "cog", "zz", "theta", "tau", "dot", "hat")
    made = ["".join(rng.choice(pieces) for _ in range(rng.randint(1, 5))) for _ in range(5000)]
    return [*NAMED, *(name for name in made if name[0].isalpha())]


def test_names_print_as_sympys_printer_prints_them() -> None:
    differ = [(name, printed(name), sp.latex(sp.Symbol(name))) for name in _names()]
    assert [entry for entry in differ if entry[1] != entry[2]] == []


def test_a_name_that_prints_as_a_documents_symbol_is_named_with_it() -> None:
    assert look_alike("L1") == ("L_{1}", "L_1, the length of link 1")
    assert look_alike("x_cog3") == ("x_{cog3}", "xcog3, a coordinate of the COG of link 3")
    assert look_alike("thetadot1") == (r"\dot{\theta}_{1}", "thetad_1, the rate of joint 1")
    assert look_alike("beta") == (r"\beta", "the vector of base parameters")
    # chaindyn's own spellings print so because they are those symbols; names that print as none are free
    assert [look_alike(name) for name in ("L_1", "xcog3", "Izz2", "d_4", "y2", "zeta", "Beta", "xc3")] == [None] * 8
