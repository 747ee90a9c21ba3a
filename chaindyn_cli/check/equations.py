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


def massless_zeros(massless: Iterable[int]) -> dict[sp.Symbol, sp.Expr]:
    """What a massless link's parameters are: its mass, inertia and standard parameters zero."""
    zero: dict[sp.Symbol, sp.Expr] = {}
    for k in massless:
        zero[symbols.mass(k)] = ZERO
        for axis in symbols.INERTIA_AXES:
            zero[symbols.inertia(axis, k)] = ZERO
        for name in ("MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ"):
            zero[symbols.standard(name, k)] = ZERO
    return zero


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

    zero = massless_zeros(massless)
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


def document_parents(metadata: Mapping[str, str], n: int) -> tuple[int, ...]:
    """The links' parents (0 for the base) from a document's `parents: [0 1 2 2]` header line, where it gives a
    tree of n links numbered parents first (each parent before its link); else a serial chain's, 0, 1, ..., n-1:
    by number, which can only make the check refuse a lock it could have held (see `unnamed_lock`)."""
    serial = tuple(range(n))
    text = metadata.get("parents", "").strip()
    if not (text.startswith("[") and text.endswith("]")):
        return serial
    items = text[1:-1].replace(",", " ").split()
    if len(items) != n or not all(item.isascii() and item.isdigit() for item in items):
        return serial
    parents = tuple(int(item) for item in items)
    return parents if all(p < k for k, p in enumerate(parents, start=1)) else serial


def unnamed_lock(
    parents: Sequence[int], locks: Iterable[int], massless: Iterable[int], keep: Sequence[int]
) -> str | None:
    """Why equations alone, locked and renumbered, cannot be held against the family chain by its parameter
    names (None where they can): the problem, naming the first lock that makes it (the locked links with
    mass that merge into one link together).

    By name, joint k left moving becomes family joint keep.index(k)+1 and its link's names (L_k, m_k, ...) the
    family link's. That is the reduced chain exactly where every locked joint moves nothing that matters: its
    link is massless and no joint in its subtree moves (each link there is locked and massless too, or its
    joint carries no mass and has dropped out), or it is fixed to the base with nothing moving on it. Else:
    - a locked joint with a moving joint in its subtree and one below it: link j merges into that link p,
      which then carries the joint beyond it where link j put it (a length and direction no name holds);
    - a locked joint with a moving joint in its subtree and none below: link j is part of the base, and the
      family's base frame (z along the first moving joint's axis) and gravity's axes are turned by it;
    - a locked link with mass and a moving joint below it: its mass, COG and inertia merge into link p
      (m_p + m_j, and a moved COG and inertia).
    A massless link whose joint still moves others is the family link with no mass (its names zero there too).
    """
    light, kept = set(massless), set(keep)

    def below(k: int) -> int:  # the nearest moving joint between link k and the base (0: none)
        k = parents[k - 1]
        while k and k not in kept:
            k = parents[k - 1]
        return k

    def beyond(j: int) -> int | None:  # the first moving joint in link j's subtree
        for k in sorted(kept):
            a = parents[k - 1]
            while a and a != j:
                a = parents[a - 1]
            if a == j:
                return k
        return None

    model = "the model (reduce MODEL --equations FILE)"
    heavy: dict[int, list[int]] = {}  # the moving link each locked link with mass merges into
    for j in sorted(locks):
        p, k = below(j), beyond(j)
        if k is not None and p:
            return (
                f"--lock {j}: joint {j} is locked between joints {p} and {k}, which move: link {j} merges into link"
                f" {p}, which carries joint {k} where link {j} put it; without a model the check cannot name that"
                f" merged link: give {model}"
            )
        if k is not None:
            return (
                f"--lock {j}: joint {j} is locked before joint {k}, which moves: link {j} becomes part of the base,"
                f" and the family's base frame (z along joint {k}'s axis) and gravity's axes turn with it; without a"
                f" model the check cannot name that frame: give {model}"
            )
        if p and j not in light:
            heavy.setdefault(p, []).append(j)
    for p, links in heavy.items():
        which = ",".join(str(j) for j in links)
        plural = "s" if len(links) > 1 else ""
        merged = " + ".join(f"m_{k}" for k in (p, *links))
        keeps = "keep their mass, which merges" if plural else "keeps its mass, which merges"
        return (
            f"--lock {which}: link{plural} {', '.join(map(str, links))} {keeps} into link {p}; without a model"
            f" the check cannot name {merged}: give --massless {which}, or {model}"
        )
    return None


def read_equations(
    path: str | Path, gravity_axes: Sequence[str] | None = None, parameters: Iterable[str] = ()
) -> tuple[dict[str, sp.Matrix], int, list[str], bool, tuple[int, ...]]:
    """The matrices of a .tex in the published layout (its % lines), expanded; its number of links; the
    entries whose LaTeX display says something other than their % lines ("M(2,3) (its display, line 93)"),
    which the check reads: a doctored temporary t_k is seen only there; whether the % lines have decimals;
    and the links' parents (`document_parents`).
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
    parents = document_parents(published.metadata, published.nlinks)
    return matrices, published.nlinks, contradicting, published.decimals, parents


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
    parents: Sequence[int] | None = None,
) -> tuple[list[str], family.FamilyChain]:
    """The user's equations of an n-link model (a tree of `parents`, else serial), reduced by locks and
    massless links, against a family chain of the same parameter names: (differing entries, the chain).
    Where locks leave a chain no name of the family's holds (`unnamed_lock`), that is bad input: a
    comparison would say "differ" of honest equations."""
    from dataclasses import replace as copy

    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import parse_spec

    reduced, keep = reduce_equations(theirs, n, locks, massless, source)
    if not keep:  # as a model's: no family chain of no links to hold them against
        raise NoChainLeftError(NOTHING_LEFT)
    chain = family_chain(family_name, len(keep))
    problem = unnamed_lock(parents or tuple(range(n)), locks, massless, keep)
    if problem is not None:
        raise ReduceError(f"{source}: {problem}")
    inertia = any(s.name.startswith("I") for m in reduced.values() for s in m.free_symbols)
    spec = parse_spec(family.spec_text(chain, "01-Jan-2000 00:00:00"), family_name)
    spec = copy(spec, inertia=1 if inertia else 0)
    ours = expanded_matrices(linkage_from_spec(spec))
    renumber = {old: new for new, old in enumerate(keep, start=1)}
    zero = massless_zeros(renumber[k] for k in massless if k in renumber)  # a massless link that still moves
    if zero:  # others
        ours = {name: matrix.xreplace(zero) for name, matrix in ours.items()}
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
