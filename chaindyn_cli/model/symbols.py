"""The symbols of the published text expressions: theta_i, L_i, Lcog<i>, m_i, Ixx<i>, Iyy<i>, Izz<i>, a_k."""

from __future__ import annotations

from functools import cache

import sympy as sp


@cache
def theta(i: int) -> sp.Symbol:
    return sp.Symbol(f"theta_{i}", real=True)


@cache
def length(i: int) -> sp.Symbol:
    return sp.Symbol(f"L_{i}", positive=True)


@cache
def cog_length(i: int) -> sp.Symbol:
    return sp.Symbol(f"Lcog{i}", positive=True)


@cache
def mass(i: int) -> sp.Symbol:
    return sp.Symbol(f"m_{i}", positive=True)


@cache
def inertia(axis: str, i: int) -> sp.Symbol:
    """Diagonal inertia about the COG in frame i; axis is 'xx', 'yy' or 'zz'."""
    return sp.Symbol(f"I{axis}{i}", positive=True)


@cache
def constant(k: int) -> sp.Symbol:
    """Grouped constant a_k."""
    return sp.Symbol(f"a_{k}", positive=True)


@cache
def temporary(k: int) -> sp.Symbol:
    """Temporary t_k that stands for a matrix entry too wide to print in place."""
    return sp.Symbol(f"t_{k}", real=True)


def parse_names(n_links: int) -> dict[str, sp.Symbol]:
    """Every name a text expression of an n-link chain may use, for sympify(locals=...)."""
    names: dict[str, sp.Symbol] = {}
    for i in range(1, n_links + 1):
        for sym in (theta(i), length(i), cog_length(i), mass(i), *(inertia(a, i) for a in ("xx", "yy", "zz"))):
            names[sym.name] = sym
    return names
