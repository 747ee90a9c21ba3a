"""Derivation -> the machine-readable `.json` of a chain (a renderer: a string out, nothing written).

Everything a program needs to compute with the result is in the one document, as names and strings
that `sympy.sympify` reads back in those names alone: the symbols in the order every export uses
(`parameters` is Derivation.parameters, the single source of that order; `zeroed`, Derivation.zeroed, the
chain's parameters without effect, which only the regressor's definitions name), every matrix compact
(`matrices`, with the grouped constants a_k) and expanded (`expanded`, constants substituted), and which
rate pair each column of B multiplies. tau = M qdd + B [qd_j qd_k] + C [qd^2] + G_x g_x + G_y g_y + G_z g_z.
"""

from __future__ import annotations

import json
from fractions import Fraction
from itertools import combinations

import sympy as sp

from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.engine.regressor import BaseParameters, Regressor, regressor
from chaindyn_cli.model.spec import LinkSpec
from chaindyn_cli.publish.notation import option_number, text

GRAVITY: tuple[str, ...] = ("g_x", "g_y", "g_z")


def _rows(matrix: sp.MatrixBase) -> list[list[str]]:
    """Nested lists of strings, one list per row (a matrix without columns gives empty rows). The terms in
    sympy's own (canonical, hash-independent) order: sorting them for print cost 4x the printing itself."""
    return [[text(e, order="none") for e in matrix.row(i)] for i in range(matrix.rows)]


def _number(value: Fraction) -> int | float | str:
    """A value as JSON reads it exactly: an integer, a decimal that round-trips, else the fraction as text."""
    if value.denominator == 1:
        return value.numerator
    as_float = float(value)
    return as_float if Fraction(repr(as_float)) == value else f"{value.numerator}/{value.denominator}"


def rate_pairs(numlinks: int) -> list[list[int]]:
    """[j, k], 1-based, j < k in lexicographic order: the rate product theta_d_j theta_d_k of each B column."""
    return [[j + 1, k + 1] for j, k in combinations(range(numlinks), 2)]


def _base_document(base: BaseParameters) -> dict[str, object]:
    return {
        "parameters": [b.name for b in base.parameters],
        "definitions": {b.name: text(base.definitions[b]) for b in base.parameters},
        "regrouping": {b.name: text(base.regrouping[b]) for b in base.parameters},
        "Y": _rows(base.Y),
    }


def regressor_document(reg: Regressor, floor_axis: str = "z") -> dict[str, dict[str, object]]:
    """The JSON's "regressor", "base" and "floor" entries: names, definitions in the spec's parameters, and
    Y, Y_b as rows of strings sympy.sympify reads (in the angles theta_i, rates thetad_i, accelerations
    thetadd_i, gravity g_x, g_y, g_z and the kinematic parameters, listed as "kinematic": those Y contains,
    in their order, which is the generated code's k exactly; d_1, a shift along the base's z axis, places a
    frame but is in neither); "regrouping" gives each beta in pi (a row of K). "floor": the base parameters
    when gravity lies along `floor_axis` in every sample (Regressor.floor), its "Y" the columns of Y they
    keep: tau = Y beta_floor for such g."""
    return {
        "regressor": {
            "kinematic": [k.name for k in reg.kinematic if k in reg.kinematic_in_y],
            "parameters": [p.name for p in reg.parameters],
            "definitions": {p.name: text(reg.definitions[p]) for p in reg.parameters},
            "Y": _rows(reg.Y),
        },
        "base": _base_document(reg.base),
        "floor": {"axis": floor_axis, **_base_document(reg.floor(floor_axis))},
    }


def _link(link: LinkSpec) -> dict[str, object]:
    """A link as the spec gives it: the family's keys always, the extensions (a COG vector, an offset, a zero
    angle, a reversed axis, a joint's place) where the spec has them, numbers as the spec writes them."""
    out: dict[str, object] = {"index": link.index, "parent": link.parent, "relation": link.relation}
    out["cog"] = [option_number(q) for q in link.cog_vector] if link.cog_vector is not None else str(link.cog)
    if link.offset is not None:
        out["offset"] = option_number(link.offset)
    if link.zero:
        out["zero"] = option_number(link.zero)
    if link.axis != 1:
        out["axis"] = link.axis
    if link.at is not None:
        out["at"] = [option_number(q) for q in link.at]
    return out


def chain_json(derivation: Derivation) -> str:
    """The chain, its symbols and every matrix, compact and expanded, as indented JSON."""
    spec = derivation.spec
    n = spec.numlinks
    document = {
        "name": spec.name,
        "title": spec.title,
        "numlinks": n,
        "links": [_link(link) for link in spec.links],
        "options": {"cog": str(spec.cog), "inertia": spec.inertia, "armature": spec.armature, "gravity": spec.gravity},
        "parameters": [text(p) for p in derivation.parameters],
        # the chain's parameters without effect on the motion: only the regressor's definitions name them
        "zeroed": [text(p) for p in derivation.zeroed],
        "angles": [text(a) for a in derivation.angles],
        "rates": [f"thetad_{i}" for i in range(1, n + 1)],
        "accelerations": [f"thetadd_{i}" for i in range(1, n + 1)],
        "gravity": list(GRAVITY),
        "matrices": {name: _rows(matrix) for name, matrix in derivation.matrices.items()},
        "expanded": {name: _rows(derivation.expanded(name)) for name in derivation.matrices},
        "constants": {text(sym): text(value) for sym, value in derivation.constants},
        "B_products": rate_pairs(n),
        "values": {name: _number(value) for name, value in spec.values},
        "published": list(derivation.published),  # as the documents display them: a one-link chain has no B
        # "regressor" (Y, pi), "base" (Y_b, beta) and "floor" (the base parameters of the robot on the floor)
        **regressor_document(regressor(derivation), spec.floor_axis),
    }
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"
