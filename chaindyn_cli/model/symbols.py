"""The symbols of the published text expressions: theta_i, L_i, Lcog<i>, m_i, Ixx<i>, ..., d_i, a_k, t_k.

Every name maps to exactly one sympy Symbol (`by_name`), so a spec that names a parameter of its own that
happens to be a standard one (``offset: L_2``) gets the very same symbol, with the same assumptions.
"""

from __future__ import annotations

import re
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


#: The inertia tensor entries about the COG in frame i, in the order of every parameter list.
INERTIA_AXES: tuple[str, ...] = ("xx", "xy", "xz", "yy", "yz", "zz")
DIAGONAL_AXES: tuple[str, ...] = ("xx", "yy", "zz")


@cache
def inertia(axis: str, i: int) -> sp.Symbol:
    """Inertia about the COG in frame i; axis is one of INERTIA_AXES (products of inertia may be negative)."""
    return sp.Symbol(f"I{axis}{i}", positive=True) if axis in DIAGONAL_AXES else sp.Symbol(f"I{axis}{i}", real=True)


@cache
def offset(i: int) -> sp.Symbol:
    """Translation of joint i along its own axis (the d of Denavit-Hartenberg)."""
    return sp.Symbol(f"d_{i}", real=True)


@cache
def cog_component(axis: str, i: int) -> sp.Symbol:
    """A coordinate of link i's COG in frame i (``cog: vector``): xcog<i>, ycog<i>, zcog<i>."""
    return sp.Symbol(f"{axis}cog{i}", real=True)


#: The standard inertial parameters of link i about its frame origin (SYMORO, Pinocchio's regressor).
STANDARD_NAMES: tuple[str, ...] = ("m", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")


@cache
def standard(name: str, i: int) -> sp.Symbol:
    """m_i, MX_i (first moments), XX_i, XY_i, ... (inertia about the origin of frame i)."""
    if name == "m":
        return mass(i)
    positive = name in ("XX", "YY", "ZZ")
    return sp.Symbol(f"{name}_{i}", positive=True) if positive else sp.Symbol(f"{name}_{i}", real=True)


@cache
def armature(i: int) -> sp.Symbol:
    """Ia_i: the rotor inertia of joint i's drive reflected to the joint (tau_i gains Ia_i thetadd_i)."""
    return sp.Symbol(f"Ia_{i}", positive=True)


def rotor_joint(symbol: sp.Symbol) -> int | None:
    """The joint whose rotor inertia the symbol is (Ia_3 -> 3), else None."""
    match = _ARMATURE.fullmatch(symbol.name)
    return int(match.group(1)) if match else None


_ARMATURE = re.compile(r"Ia_(\d+)")


@cache
def constant(k: int) -> sp.Symbol:
    """Grouped constant a_k."""
    return sp.Symbol(f"a_{k}", positive=True)


@cache
def temporary(k: int) -> sp.Symbol:
    """Temporary t_k that stands for a matrix entry too wide to print in place."""
    return sp.Symbol(f"t_{k}", real=True)


_PATTERNS: tuple[tuple[re.Pattern[str], object], ...] = (
    (re.compile(r"theta_(\d+)"), lambda i: theta(int(i))),
    (re.compile(r"L_(\d+)"), lambda i: length(int(i))),
    (re.compile(r"Lcog(\d+)"), lambda i: cog_length(int(i))),
    (re.compile(r"m_(\d+)"), lambda i: mass(int(i))),
    (re.compile(r"d_(\d+)"), lambda i: offset(int(i))),
    (re.compile(r"a_(\d+)"), lambda i: constant(int(i))),
    (re.compile(r"t_(\d+)"), lambda i: temporary(int(i))),
    (re.compile(r"I(xx|xy|xz|yy|yz|zz)(\d+)"), lambda a, i: inertia(a, int(i))),
    (re.compile(r"([xyz])cog(\d+)"), lambda a, i: cog_component(a, int(i))),
    (re.compile(r"(MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_(\d+)"), lambda a, i: standard(a, int(i))),
    (_ARMATURE, lambda i: armature(int(i))),
)


@cache
def by_name(name: str) -> sp.Symbol:
    """The one symbol of a name: the standard one where the name follows a pattern above, else a real symbol."""
    for pattern, make in _PATTERNS:
        match = pattern.fullmatch(name)
        if match:
            return make(*match.groups())  # type: ignore[operator]
    return sp.Symbol(name, real=True)


def parse_names(n_links: int) -> dict[str, sp.Symbol]:
    """Every name a text expression of an n-link chain may use, for sympify(locals=...): the angles and the
    family's parameters, and what the base regressor Y_b holds besides (rates, accelerations, gravity)."""
    names: dict[str, sp.Symbol] = {}
    for i in range(1, n_links + 1):
        motion = (by_name(f"thetad_{i}"), by_name(f"thetadd_{i}"))
        for sym in (theta(i), length(i), cog_length(i), mass(i), *(inertia(a, i) for a in ("xx", "yy", "zz")), *motion):
            names[sym.name] = sym
    for axis in "xyz":
        names[f"g_{axis}"] = by_name(f"g_{axis}")
    return names
