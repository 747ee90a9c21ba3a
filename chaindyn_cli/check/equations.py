"""The user's own equations (the % lines of a .tex in the published layout) reduced like a model - joints
locked, links massless, the rest renumbered - and compared with ours entry by entry, by meaning.

This is the family as an oracle for a bigger model: `check_equations` reduces equations of n links and holds
them against the family chain they must become; `compare_equations` against a reduced model's own matrices.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction
from itertools import combinations
from pathlib import Path

import sympy as sp

from chaindyn_cli.check.meaning import same_meaning
from chaindyn_cli.check.published import undefined_reason
from chaindyn_cli.check.reduce import NOTHING_LEFT, ZERO, NoChainLeftError, ReduceError
from chaindyn_cli.engine.dynamics import derive_raw
from chaindyn_cli.engine.trigpoly import COS, TrigPoly
from chaindyn_cli.model import family, symbols
from chaindyn_cli.model.linkage import Linkage


def _renamed(expr: sp.Expr, renumber: Mapping[int, int], parameters: bool) -> sp.Expr:
    """The joint angles theta_k renumbered, and with `parameters` every symbol with a link number (L_4,
    Lcog4, m_4, Ixx4, d_4, ...) too; others kept."""
    table = {}
    for s in expr.free_symbols:
        match = re.fullmatch(r"(.*?)(\d+)", s.name)
        if match and int(match.group(2)) in renumber and (parameters or match.group(1) == "theta_"):
            table[s] = symbols.by_name(f"{match.group(1)}{renumber[int(match.group(2))]}")
    return expr.xreplace(table)


def reduce_equations(
    matrices: Mapping[str, sp.Matrix],
    n: int,
    locks: Mapping[int, Fraction],
    massless: Sequence[int],
    source: str = "the equations",
    keep: Sequence[int] | None = None,
    rename_parameters: bool = True,
    angles: Mapping[int, sp.Expr] | None = None,
) -> tuple[dict[str, sp.Matrix], tuple[int, ...]]:
    """Equations of an n-link model with joints locked (theta_k fixed, its row and column gone) and links
    massless (their masses and inertias zero), the remaining joints renumbered 1.. in order: those in `keep`
    (a reduced model's), else those not locked whose joint still moves a mass (a massless tip link's joint
    drops out, its row and column of M zero). The angles are renumbered; the parameters too where
    `rename_parameters` (equations held against a family chain in its own names), not where they are held
    against a reduced model, whose merged bodies keep the model's names (L_1 + L_2). A joint is locked at
    the angle it is given (degrees), or at `angles` (radians) where given: a reduced model's (its
    `Reduced.angles`), the angle its rational rotation turns by, whose matrices the equations locked there
    have exactly, where at the angle asked for they differ by its rounding (1e-17, or 1e-11 near a quarter
    turn). An entry that the locks make undefined (1/cos(theta_3) with joint 3 at 90 deg) is bad input,
    named in `source`."""

    zero: dict[sp.Symbol, sp.Expr] = {}
    for k in massless:
        zero[symbols.mass(k)] = ZERO
        for axis in symbols.INERTIA_AXES:
            zero[symbols.inertia(axis, k)] = ZERO
        for name in ("MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ"):
            zero[symbols.standard(name, k)] = ZERO
    for k, degrees in locks.items():
        if angles is not None and k in angles:
            zero[symbols.theta(k)] = angles[k]
        else:
            zero[symbols.theta(k)] = (
                sp.pi * sp.Rational(Fraction(degrees).numerator, Fraction(degrees).denominator) / 180
            )
    if keep is None:
        mass = matrices["M"].xreplace(zero)
        keep = [k for k in range(1, n + 1) if k not in locks and sp.expand(mass[k - 1, k - 1]) != 0]
    renumber = {old: new for new, old in enumerate(keep, start=1)}
    rows = [k - 1 for k in keep]
    pairs = list(combinations(range(n), 2))
    kept_pairs = [c for c, (a, b) in enumerate(pairs) if a in rows and b in rows]
    out: dict[str, sp.Matrix] = {}
    for name, matrix in matrices.items():
        m = matrix.xreplace(zero)
        if name in ("M", "C"):
            m = m.extract(rows, rows)
        elif name == "B":
            m = m.extract(rows, kept_pairs) if kept_pairs else sp.zeros(len(rows), 0)
        else:
            m = m.extract(rows, [0])
        out[name] = m.applyfunc(
            lambda e: _renamed(sp.expand_trig(e), renumber, rename_parameters) if e.free_symbols else e
        )
        for i in range(out[name].rows):
            for j in range(out[name].cols):
                if (reason := undefined_reason(out[name][i, j])) is not None:
                    entry = entry_in_model(name, i, j, keep)
                    raise ReduceError(f"{source}: {entry}: {reason} once reduced (joints locked, links massless)")
    return out, tuple(keep)


def entry_in_model(name: str, i: int, j: int, keep: Sequence[int]) -> str:
    """Entry (i, j) of a matrix named in the model's joint numbers `keep` (those left by a reduction, or
    1..n): M(2,3), B by the rate product its column multiplies, B(1, qd2 qd4), G_x(3), a column B1(3)."""
    if name in ("M", "C"):
        return f"{name}({keep[i]},{keep[j]})"
    if name == "B":
        a, b = list(combinations(keep, 2))[j]
        return f"B({keep[i]}, qd{a} qd{b})"
    return f"{name}({keep[i]})"


#: How far equations in decimals may be from ours, relative to the entry's size: what numbers of 15
#: significant digits (our documents' rounding, a double's) leave of an exact identity, with room for sums.
DECIMALS_TOLERANCE = 1e-12


def compare_equations(
    theirs: Mapping[str, sp.Matrix], ours: Mapping[str, sp.Matrix], keep: Sequence[int], decimals: bool = False
) -> list[str]:
    """Entries of the user's (reduced) equations that differ in meaning from ours, named in the model's joint
    numbers: M(2,3), B(1, qd2 qd4), G_x(3). `decimals`: their equations have decimal numbers (a robot's,
    rounded to 15 digits in our documents, or a user's doubles): they agree as numbers do, within
    DECIMALS_TOLERANCE; exact equations agree exactly."""
    import random

    rng = random.Random(0)
    differing = []
    for name, matrix in theirs.items():
        mine = ours[name]
        if mine.shape != matrix.shape:
            differing.append(f"{name} (shape {matrix.shape}, not {mine.shape})")
            continue
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                if not same_meaning(matrix[i, j], mine[i, j], rng, DECIMALS_TOLERANCE if decimals else None):
                    differing.append(entry_in_model(name, i, j, keep))
    return differing


EQUATION_NAMES = ("M", "G_x", "G_y", "G_z", "C", "B")
MAX_FAMILY_LINKS = 6  # --family is checked up front for at most this many links (family(6) takes 0.1 s, 8: 10 s)


def read_equations(
    path: str | Path, gravity_axes: Sequence[str] | None = None, parameters: Iterable[str] = ()
) -> tuple[dict[str, sp.Matrix], int, list[str], bool]:
    """The matrices of a .tex in the published layout (its % lines), expanded; its number of links; the
    entries whose LaTeX display says something other than their % lines ("M(2,3) (its display, line 93)"),
    which the check reads: a doctored temporary t_k is seen only there; and whether the % lines have decimals.
    Displays the reader of the legends' notation cannot read (your own LaTeX) are not held against you. Every
    matrix the check compares must be there (a missing one would pass unchecked): M, C, B (with two links or
    more) and G along `gravity_axes` (the model's), or along at least one axis without a model.
    `parameters`: the model's names the equations may use besides the family's (an imported robot's d_i,
    xcog_i, Ixy_i)."""
    import random

    from chaindyn_cli.check.display import display_mismatches, read_displays
    from chaindyn_cli.check.published import (
        COLUMN_BLOCK,
        MAX_EXPANDED_TERMS,
        column_out_of_range,
        entry_name,
        expanded_terms,
        load_published,
        missing_matrices,
        wrong_shapes,
    )

    published = load_published(path, parameters)
    missing = (
        missing_matrices(published, gravity_axes)
        or column_out_of_range(published, published.nlinks)
        or wrong_shapes(published)
    )
    if missing:
        raise ReduceError(missing)
    matrices = {name: published.expanded(name) for name in EQUATION_NAMES if name in published.matrices}
    for name, matrix in matrices.items():  # the check expands every entry: (a + b + ...)^64 would never end
        for k, value in enumerate(matrix.T):
            if expanded_terms(value) > MAX_EXPANDED_TERMS:
                entry = entry_name(name, matrix.shape, k)
                raise ReduceError(
                    f"{published.source}: {entry}: expands to more than {MAX_EXPANDED_TERMS:,} terms (once the"
                    " constants and temporaries are in): too large to check exactly"
                )
    displays = read_displays(published)  # one too large to compute is bad input
    rng = random.Random(0)
    contradicting = []
    for name in published.matrices:  # a column block of B (as diff --reference reads it) must be B's column
        if (column := COLUMN_BLOCK.fullmatch(name)) is not None:
            k, block = int(column.group(1)), published.expanded(name)
            line = published.displays[name][0]
            contradicting += [
                f"{entry_name(name, block.shape, i)} (its column block, line {line}, is not column {k} of B)"
                for i in range(block.rows)
                if not same_meaning(block[i, 0], matrices["B"][i, k - 1], rng)
            ]
    contradicting += [
        f"{m.entry} (its display, line {m.line})"
        for m in display_mismatches(published, lambda a, b: same_meaning(a, b, rng), displays)
        if m.kind == "meaning"
    ]
    return matrices, published.nlinks, contradicting, published.decimals


def family_chain(name: str, links: int, any_size: bool = False) -> family.FamilyChain:
    """The family chain --family names, for a result of that many links; a clear error if there is none.
    A chain of another size (of at most MAX_FAMILY_LINKS links) is returned with `any_size` (a model, whose
    report says which chain it is instead), else named as such: not one of that many links to suggest."""
    import difflib

    if links > MAX_FAMILY_LINKS:
        raise ReduceError(
            f"--family {name!r}: equations are checked against family chains of at most {MAX_FAMILY_LINKS} links,"
            f" these reduce to {links}"
        )
    chains = family.family(links) if links >= 1 else []
    found = next((c for c in chains if c.name == name), None)
    if found is not None:
        return found
    sizes = (k for k in range(1, MAX_FAMILY_LINKS + 1) if k != links)
    other = next((c for k in sizes for c in family.family(k) if c.name == name), None)
    if other is not None:
        if any_size:
            return other
        plural = "s" if other.numlinks != 1 else ""
        raise ReduceError(
            f"--family {name!r}: a family chain of {other.numlinks} link{plural}; these reduce to {links}"
        )
    names = [c.name for c in chains]
    close = difflib.get_close_matches(name, names, n=1)
    if close:
        hint = f" (did you mean {close[0]}?)"
    elif len(names) <= 15:
        hint = f"; they are {', '.join(names)}" if names else ""
    else:
        hint = f"; chaindyn family --links {links} lists them"
    raise ReduceError(f"--family {name!r}: not a family chain of {links} link{'s' if links != 1 else ''}{hint}")


def check_equations(
    theirs: Mapping[str, sp.Matrix],
    n: int,
    family_name: str,
    locks: Mapping[int, Fraction],
    massless: Sequence[int],
    source: str = "the equations",
) -> tuple[list[str], family.FamilyChain]:
    """The user's equations of an n-link model, reduced by locks and massless links, against a family chain
    of the same parameter names: (differing entries, the chain)."""
    from dataclasses import replace as copy

    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import parse_spec

    reduced, keep = reduce_equations(theirs, n, locks, massless, source)
    if not keep:  # as a model's: no family chain of no links to hold them against
        raise NoChainLeftError(NOTHING_LEFT)
    chain = family_chain(family_name, len(keep))
    inertia = any(s.name.startswith("I") for m in reduced.values() for s in m.free_symbols)
    spec = parse_spec(family.spec_text(chain, "01-Jan-2000 00:00:00"), family_name)
    spec = copy(spec, inertia=1 if inertia else 0)
    ours = expanded_matrices(linkage_from_spec(spec))
    differing = compare_equations({k: v for k, v in reduced.items() if k in ours}, ours, keep)
    return differing, chain


def expanded_matrices(linkage: Linkage) -> dict[str, sp.Matrix]:
    """The exact matrices of a linkage as sympy expressions (no compaction needed to compare by meaning)."""

    raw = derive_raw(linkage)
    n = linkage.numlinks
    angles = [symbols.theta(k) for k in range(1, n + 1)]

    def expr(tp: TrigPoly) -> sp.Expr:
        total = []
        for (kind, freq, mono), c in tp.terms.items():
            arg = sum(f * a for f, a in zip(freq, angles))
            trig = sp.cos(arg) if kind == COS else sp.sin(arg)
            term = sp.Rational(c.numerator, c.denominator) * trig
            for p, e in zip(linkage.parameters, mono):
                term *= p**e
            total.append(term)
        return sp.Add(*total)

    out = {name: sp.Matrix([[expr(e) for e in row] for row in getattr(raw, name)]) for name in ("M", "C")}
    out["B"] = sp.Matrix([[expr(e) for e in row] for row in raw.B]) if n > 1 else sp.zeros(n, 0)
    for axis in "xyz":
        out[f"G_{axis}"] = sp.Matrix([[expr(e)] for e in raw.G[axis]])
    return out
