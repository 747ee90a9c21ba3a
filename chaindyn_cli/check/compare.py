"""`chaindyn diff`: what changed between a regenerated document set and the files on disk, by meaning.

Expressions are compared by meaning (check.meaning), so that "the physics changed" is told from "only the
layout changed".
"""

from __future__ import annotations

import difflib
import random
from collections.abc import Iterable
from pathlib import Path

import sympy as sp

from chaindyn_cli.check.display import display_mismatches, read_displays
from chaindyn_cli.check.equations import DECIMALS_TOLERANCE, entry_in_model
from chaindyn_cli.check.meaning import evaluate, random_point, same_meaning
from chaindyn_cli.check.published import (
    COLUMN_BLOCK,
    PublishedDocument,
    column_out_of_range,
    entry_name,
    load_published,
    missing_matrices,
    names_in_text_expressions,
    parse_published_tex,
)
from chaindyn_cli.engine.derivation import Derivation, derive
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import dates
from chaindyn_cli.model.spec import ChainSpec, is_master, parameter_names

TIMESTAMP = dates.STAMP


def without_timestamps(text: str) -> str:
    return TIMESTAMP.sub("<datetime>", text)


def compare_matrices(ours: PublishedDocument, theirs: PublishedDocument, rng: random.Random) -> list[str]:
    """One line per matrix entry whose meaning differs, or per matrix present on one side only."""
    lines = []
    for name in sorted(set(ours.matrices) | set(theirs.matrices)):
        if name not in ours.matrices or name not in theirs.matrices:
            side = "regenerated" if name in ours.matrices else "committed"
            lines.append(f"  {name}: only in the {side} file")
            continue
        a, b = ours.expanded(name), theirs.expanded(name)
        if a.shape != b.shape:
            lines.append(f"  {name}: shape {b.shape} -> {a.shape}")
            continue
        for i in range(a.rows):
            for j in range(a.cols):
                if not same_meaning(a[i, j], b[i, j], rng):
                    entry = entry_name(name, a.shape, j * a.rows + i)  # M(2,3), as the display lines name it
                    lines.append(f"  {entry}: differs in meaning: {sp.sstr(b[i, j])} -> {sp.sstr(a[i, j])}")
    return lines


def compare_committed(
    files: dict[str, str],
    specs_dir: Path,
    out_dir: Path,
    seed: int = 0,
    stamps: Iterable[str] = (),
    stale: Iterable[Path] = (),
) -> tuple[str, bool]:
    """Compare the files regenerate would write (relative path -> text) with out_dir, exactly: a file differs
    when regenerate would change it. Returns (report ending in a one-line summary, anything differs). `stamps`:
    the dates this run writes (its clock's, a spec's meta.datetime, SOURCE_DATE_EPOCH's): a file that differs
    only where they go is 'timestamp only'; a date elsewhere (a title's) is content. `stale`: chaindyn's files
    in out_dir that the run does not produce (the writer's stale_files), reported for --prune."""
    stamps = tuple(stamps)
    rng = random.Random(seed)
    report: list[str] = []
    counts = {"changed": 0, "timestamp only": 0, "missing": 0, "in the way": 0, "stale": 0}
    for relative, text in files.items():
        path = out_dir / relative
        if not path.is_file():
            in_the_way = next((p for p in (path, *path.parents) if p.exists() and not p.is_dir()), None)
            if path.exists() or (in_the_way is not None and in_the_way != path):  # regenerate would refuse it
                what = "not a regular file" if path.exists() else f"{in_the_way} is a file where a folder goes"
                report.append(f"{path}: in the way ({what}): regenerate cannot write it")
                counts["in the way"] += 1
                continue
            report.append(f"{path}: missing (regenerate would create it)")
            counts["missing"] += 1
            continue
        try:
            committed = path.read_bytes().decode("utf-8")  # as written: a CRLF is a change, as regenerate sees
        except UnicodeDecodeError as exc:  # a difference like any other: regenerate writes the text
            report.append(f"{path}: changed: not UTF-8 text ({exc.reason} at byte {exc.start})")
            counts["changed"] += 1
            continue
        except OSError as exc:
            raise ChaindynError(f"{path}: cannot read: {exc.strerror or exc}") from None
        if committed == text:
            continue
        if any(dates.restamped(committed, text, stamp) for stamp in stamps if stamp in text):
            old = sorted(set(TIMESTAMP.findall(committed)) - set(TIMESTAMP.findall(text)))
            new = sorted(set(TIMESTAMP.findall(text)) - set(TIMESTAMP.findall(committed)))
            report.append(f"{path}: timestamp only: {', '.join(old)} -> {', '.join(new)} (regenerate rewrites it)")
            counts["timestamp only"] += 1
            continue
        report.append(f"{path}: changed")
        report.extend(_describe_change(relative, committed, text, rng))
        counts["changed"] += 1
    for path in stale:
        report.append(f"{path}: not produced by regenerate (stale? regenerate --prune removes it)")
        counts["stale"] += 1
    if not report:
        return f"no differences: {len(files)} files in {out_dir} match {specs_dir}", False
    kinds = ", ".join(f"{n} {kind}" for kind, n in counts.items() if n)
    rewrites = (
        "; chaindyn regenerate would write them"
        if counts["changed"] + counts["timestamp only"] + counts["missing"]
        else ""
    )
    report.append(f"differences in {out_dir}: {kinds} (of {len(files)} files){rewrites}")
    return "\n".join(report), True


def _describe_change(relative: str, committed: str, regenerated: str, rng: random.Random) -> list[str]:
    lines: list[str] = []
    if relative.endswith(".tex") and not is_master(relative):
        try:
            # both are chaindyn's own, of one spec: whatever names they use are its parameters (d_2, xcog2, Ixy2)
            names = names_in_text_expressions(committed) | names_in_text_expressions(regenerated)
            old = parse_published_tex(committed, relative, names)
            new = parse_published_tex(regenerated, relative, names)
        except ChaindynError as exc:
            lines.append(f"  cannot compare by meaning: {exc}")
        else:
            meaning = compare_matrices(new, old, rng)
            # the committed displays read back: an edited display says something its % lines do not
            try:
                found = display_mismatches(old, lambda a, b: same_meaning(a, b, rng))
            except ChaindynError as exc:  # a display too large to compute: this file's difference, not bad input
                found, shown, unread = [], [f"  cannot read its displays back: {exc}"], []
            else:
                shown = [f"  line {m.line}: {m.detail}" for m in found if m.kind != "unread"]
                unread = [f"    line {m.line}: {m.detail}" for m in found if m.kind == "unread"]
            same = "  layout only: every matrix entry's text expression (its % lines) is equal in meaning"
            lines.extend(meaning + shown or [same])
            if unread:  # what it says is not known: no difference in meaning, nor the absence of one
                lines.append(f"  {_count(len(unread), 'display')} not read back, so not compared with the % lines:")
                lines.extend(unread)

    def changed_lines(old: str, new: str) -> list[str]:
        diff = difflib.unified_diff(old.splitlines(), new.splitlines(), lineterm="", n=0)
        return [line for line in diff if line[:1] in "+-" and not line.startswith(("+++", "---"))]

    if "\r\n" in committed and "\r\n" not in regenerated:
        lines.append("  line endings: the file has CRLF (Windows) line ends; regenerate writes LF")
    # the lines apart from their stamps; where only a date differs that is no stamp (a title's), those lines
    changed = changed_lines(without_timestamps(committed), without_timestamps(regenerated))
    changed = changed or changed_lines(committed, regenerated)
    removed, added = sum(line.startswith("-") for line in changed), sum(line.startswith("+") for line in changed)
    lines.append(f"  {_count(removed, 'line')} removed, {_count(added, 'line')} added, e.g.:")
    lines.extend(f"    {line[:160]}" for line in changed[:4])
    return [escaped(line) for line in lines]  # the files' text, which a terminal must not obey


def escaped(text: str) -> str:
    """Text from a file as a message may print it: a control character (C0, C1, DEL) or other unprintable one
    escaped as Python writes it (\\x1b, \\t, \\x00), as the spec's messages quote with repr; ordinary Unicode
    (a title's perpendicular sign) as it is."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


# -- published documents ----------------------------------------------------------------------------
def compare_reference(
    specs: dict[str, ChainSpec], specs_dir: Path, reference_dir: Path, seed: int = 0
) -> tuple[str, bool]:
    """Check every published .tex with text expressions against our derivation of the chain of the same name."""
    if not reference_dir.is_dir():
        what = "a file, not a folder (give the folder of the documents)" if reference_dir.exists() else "no such folder"
        raise ChaindynError(f"{reference_dir}: {what}")
    documents = sorted(reference_dir.glob("*.tex"))
    if not documents:
        raise ChaindynError(f"{reference_dir}: no .tex documents")
    rng = random.Random(seed)
    report: list[str] = []
    problems: list[str] = []
    checked: list[tuple[Path, ChainSpec, PublishedDocument, dict[str, sp.ImmutableMatrix | ChaindynError]]] = []
    for path in documents:  # every document read before any derivation: its problems all at once
        spec = specs.get(path.stem)
        if spec is None:  # a folder may hold documents of chains these specs do not have
            report.append(f"{path}: skipped: no spec named {path.stem!r} in {specs_dir}")
            continue
        try:
            published = load_published(path, parameter_names(spec))  # its own names too: d_2, xcog2, Ixy2
            for name in published.matrices:
                published.expanded(name)  # an entry undefined once its constants are in
            displays = read_displays(published)  # one too large to compute is bad input too
        except ChaindynError as exc:
            problems.append(str(exc))
            continue
        missing = missing_matrices(published, spec.gravity_axes) or column_out_of_range(published, spec.numlinks)
        if missing:
            problems.append(missing)
            continue
        checked.append((path, spec, published, displays))
    if problems:
        raise ChaindynError("\n".join(problems))
    if not checked:
        names = ", ".join(p.name for p in documents[:5]) + (", ..." if len(documents) > 5 else "")
        raise ChaindynError(f"{reference_dir}: no .tex document is named after a chain in {specs_dir} (it has {names})")
    differs = False
    for path, spec, published, displays in checked:
        derivation = derive(spec)
        lines, bad = _check_published(derivation, published, rng, displays)
        differs |= bad
        report.append(f"{path}: {'DIFFERS' if bad else 'agrees'} ({spec.name}, {spec.title})")
        report.extend(lines)
    return "\n".join(report), differs


def _our_matrix(derivation: Derivation, name: str) -> sp.ImmutableMatrix | None:
    """Our counterpart of a published quantity; columns B1, B2, ... are columns of B."""
    if name in derivation.matrices:
        return derivation.expanded(name)
    column = COLUMN_BLOCK.fullmatch(name)
    if column and 1 <= int(column.group(1)) <= derivation.matrices["B"].cols:
        return derivation.expanded("B")[:, int(column.group(1)) - 1]
    return None


def _temporaries_used(published: PublishedDocument, compared: Iterable[str]) -> set[str]:
    """The names of the temporaries the compared matrices use, directly or through other temporaries: only
    those are checked through them."""
    pending = [symbol for name in compared for symbol in published.matrices[name].free_symbols]
    used: set[sp.Symbol] = set()
    while pending:
        symbol = pending.pop()
        if symbol in published.temporaries and symbol not in used:
            used.add(symbol)
            pending.extend(published.temporaries[symbol].free_symbols)
    return {symbol.name for symbol in used}


def _check_published(
    derivation: Derivation,
    published: PublishedDocument,
    rng: random.Random,
    displays: dict[str, sp.ImmutableMatrix | ChaindynError],
) -> tuple[list[str], bool]:
    try:  # the independent engine needs numpy and Pinocchio, which only the tests require
        from chaindyn_cli.check import independent

        engine = independent.reference_engine(derivation.spec)
    except ImportError:
        engine = None
    lines = [f"  header: {note} (not read: no check uses it)" for note in published.header_notes]
    bad = False
    ours_of = {name: _our_matrix(derivation, name) for name in published.matrices}
    # decimals in the text expressions are a robot's numbers or what our documents round to 15 digits (cos 30
    # degrees, a value longer than a double): they agree as numbers do, as in reduce --equations; exact
    # documents agree exactly (our own of such chains were said to differ, 1.87138260103 against itself)
    tolerance = DECIMALS_TOLERANCE if published.decimals else None
    used = _temporaries_used(published, (name for name, ours in ours_of.items() if ours is not None))
    for name, ours in ours_of.items():
        if ours is None:
            if name in used:
                lines.append(f"  {name}: a temporary, checked through the matrices that use it")
            elif name in {t.name for t in published.temporaries}:
                lines.append(f"  {name}: a temporary no matrix of the equations uses: not checked")
            else:  # \[Mass= ...: no matrix of ours, so nothing checks it; say so rather than pass it by
                lines.append(f"  {name}: not a matrix of the equations (M, G_x, G_y, G_z, C, B): not checked")
            continue
        theirs = published.expanded(name)
        if ours.shape != theirs.shape:
            lines.append(f"  {name}: shape {theirs.shape}, ours {ours.shape}")
            bad = True
            continue
        wrong = [
            (i, j)
            for i in range(ours.rows)
            for j in range(ours.cols)
            if not same_meaning(ours[i, j], theirs[i, j], rng, tolerance)
        ]
        if not wrong:
            within = f" (within {tolerance:g} of their size: the document's decimals)" if tolerance else ""
            lines.append(f"  {name}: all {ours.rows * ours.cols} entries equal{within}")
            continue
        bad = True
        lines.append(f"  {name}: {len(wrong)} of {ours.rows * ours.cols} entries differ")
        point = random_point(ours.free_symbols | theirs.free_symbols | set(derivation.angles), rng)
        reference = engine(name, point) if engine else None
        at = ", ".join(
            f"{symbol} = {float(value):.6g}" for symbol, value in sorted(point.items(), key=lambda kv: str(kv[0]))
        )
        lines.append(f"    at {at}")
        for i, j in wrong:
            entry = entry_in_model(name, i, j, range(1, derivation.spec.numlinks + 1))
            ours_value = float(evaluate(ours[i, j], point))
            theirs_value = float(evaluate(theirs[i, j], point))
            evidence = f"ours {ours_value:.12g}, published {theirs_value:.12g}"
            if reference is not None:
                evidence += f", independent engine {reference[i][j]:.12g}"
            lines.append(f"    {entry}: {evidence}")
    found = display_mismatches(published, lambda a, b: same_meaning(a, b, rng), displays)
    unlike = [m for m in found if m.kind != "unread"]
    unread = [m for m in found if m.kind == "unread"]
    if unlike:  # what a reader reads is not what the text expressions (and so this check) say
        bad = True
        lines.append(f"  displays: {len(unlike)} entries of the LaTeX displays differ from their text expressions")
        lines.extend(f"    line {m.line}: {m.detail}" for m in unlike)
    if unread:  # what those say is not known: no difference found, and none ruled out
        lines.append(
            f"  displays: {_count(len(unread), 'display')} cannot be read back, so not compared with their text"
            " expressions:"
        )
        lines.extend(f"    line {m.line}: {m.detail}" for m in unread)
    if not unlike:
        shown = len(published.displays) - len(unread)
        every = f"the other {shown}" if unread else f"all {shown}"
        lines.append(f"  displays: {every} mean what their text expressions say")
    if engine is None:
        lines.append("  (install pin, Pinocchio, for the independent engine's values)")
    return lines, bad
