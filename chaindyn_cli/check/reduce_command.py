"""What `chaindyn reduce` does with its words: the model read (a spec or a URDF), the joints to lock and the
links to make massless parsed, the reduction proved (`check/reduce.py`), the user's equations checked
(`check/equations.py`), and the report written as text or JSON. Only `cli.py` calls it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import sympy as sp

from chaindyn_cli.check.equations import (
    MAX_FAMILY_LINKS,
    check_equations,
    compare_equations,
    expanded_matrices,
    family_chain,
    read_equations,
    reduce_equations,
)
from chaindyn_cli.check.reduce import (
    NoChainLeftError,
    ReduceError,
    Verdict,
    is_zero,
    plain_text,
    prove,
    reduce_linkage,
)
from chaindyn_cli.model import family
from chaindyn_cli.model.budget import LimitError
from chaindyn_cli.model.linkage import Linkage
from chaindyn_cli.model.spec import ChainSpec, joint_list, signed_degrees, yaml_number


@dataclass
class Report:
    model: str
    joint_names: tuple[str, ...]  # of the model, by model joint
    locks: dict[int, Fraction]
    massless: tuple[int, ...]
    ideal: bool
    verdict: Verdict
    equations: dict | None = None  # {"source", "differing": [...]} when the user's equations were checked
    asked: family.FamilyChain | str | None = None  # what --family named, where the model is another chain
    # (the chain up to MAX_FAMILY_LINKS links, else its name: longer families are not listed to look it up)
    warnings: tuple[str, ...] = ()  # what the import of a URDF model warns about (an impossible inertia)

    @property
    def reduces(self) -> bool:
        ok = self.verdict.reduces
        return ok and (self.equations is None or not self.equations["differing"])


def _label(report: Report, k: int) -> str:
    name = report.joint_names[k - 1]
    return f"joint {k}" if name == str(k) else f"joint {k} ({name})"


def _link_label(report: Report, k: int) -> str:
    """Link k, the one joint k turns (what --massless names)."""
    name = report.joint_names[k - 1]
    return f"link {k}" if name == str(k) else f"link {k} (turned by {name})"


def _number(value: sp.Expr) -> str:
    value = sp.sympify(value)
    if value.is_number:
        number = float(value)
        return f"{number:.9g}"
    return plain_text(value, factored=True)


def _direction(column: sp.Matrix) -> str:
    axes = "xyz"
    for c in range(3):
        if is_zero(column[c] - 1):
            return f"model {axes[c]}"
        if is_zero(column[c] + 1):
            return f"-model {axes[c]}"
    return "[" + ", ".join(_number(v) for v in column) + "]"


#: what --ideal may leave out, over the largest entry, before the report warns that the reduction is rough
LARGE_NEGLECT = 0.10


def _chain_text(chain: family.FamilyChain, inertia: str = "") -> str:
    """dneperppar3 (⊥∥, one of the 18 published); dne1 (one joint, the family chain of one link): a chain of
    one joint has no relation to show (and "$$" is no LaTeX to convert: it opens display math)."""
    from chaindyn_cli.publish.notation import RELATION_LATEX, latex_text

    relations = [RELATION_LATEX[r] for r in chain.relations[1:] if r]
    symbols_text = latex_text("$" + " ".join(relations) + "$") if relations else "one joint"
    n = chain.numlinks
    which = (
        "one of the 18 published" if n in (2, 3) else f"the family chain of {'one link' if n == 1 else f'{n} links'}"
    )
    return f"{chain.name} ({symbols_text}, {which}{inertia})"


def render_text(report: Report) -> str:
    v = report.verdict
    rf = v.form.reframed
    chain = rf.chain
    locked = ", ".join(
        f"{_label(report, k)} at {yaml_number(signed_degrees(a))} deg" for k, a in sorted(report.locks.items())
    )
    massless = ", ".join(_link_label(report, k) for k in report.massless)
    joints = f"{len(report.joint_names)} joint{'s' if len(report.joint_names) != 1 else ''}"
    lines = [
        f"{report.model}: {joints}; locked: {locked or 'none'}; massless: {massless or 'none'}"
        + ("; ideal" if report.ideal else "")
    ]
    inertia = ""
    if _needs_inertia(report):  # the merged bodies' words only where bodies were merged (locked onto moving ones)
        inertia = ", with inertia: 1" + (
            " for the moments of inertia of its merged bodies" if rf.reduced.merged else ""
        )
    if report.asked is not None:  # what follows maps and proves the chain it is, not the one asked for
        named = report.asked if isinstance(report.asked, str) else _chain_text(report.asked)
        lines.append(f"does not reduce to {named}: it is {_chain_text(chain, inertia)}")
    else:
        verb = "reduces to" if v.reduces else "does not reduce exactly to"  # the model; your equations below
        lines.append(f"{verb} {_chain_text(chain, inertia)}")
    for k, f in enumerate(rf.frames, start=1):
        model_joint = rf.reduced.joints[k - 1]
        j = rf.order[k - 1]
        sign = "" if f.sign == 1 else "-"
        turn = signed_degrees(f.offset) if f.offset else 0
        offset = f" {'+' if turn > 0 else '-'} {yaml_number(abs(turn))} deg" if turn else ""
        if f.turn is not None:  # an angle of the parameters, in radians
            negative = f.turn.could_extract_minus_sign()
            offset = f" {'-' if negative else '+'} {sp.sstr(-f.turn if negative else f.turn)}"
        flip = " (axis flipped)" if f.sign == -1 else ""
        lines.append(f"  {_label(report, model_joint)} -> family joint {j}: theta_{j} = {sign}theta{offset}{flip}")
    lines.append("  family base frame: " + ", ".join(f"{a} = {_direction(rf.base[:, c])}" for c, a in enumerate("xyz")))
    parameters = ", ".join(f"{name} = {_number(value)}" for name, value in v.form.parameters.items())
    lines.append(f"  parameters: {parameters}")
    if v.exact:
        proof = (
            "M, C, B and G equal exactly (canonical trigonometric polynomials)"
            if not v.differing
            else ("entries differ: " + ", ".join(v.differing[:8]))
        )
    else:
        proof = f"numerically only ({v.numeric_because})"
    if v.numeric == v.numeric:
        proof += f"; largest relative difference at random states: {v.numeric:.2g}"
    lines.append(f"  proof: {proof}")
    for reason in rf.breaks:
        lines.append(f"  breaks it: {reason}")
    lines += [f"  no part of the dynamics: {item}" for item in v.form.unseen]
    lines += [f"  in the mapping: {item}" for item in v.form.folded]
    if v.without_effect:
        lines += [f"  no effect on the dynamics: {item}" for item in v.without_effect]
        them = "it" if len(v.without_effect) == 1 else "them"
        lines.append(
            f"  the family has no place for {them}, but the model's M, C, B and G are the same with or without {them}"
            + (
                ": proven exactly (canonical trigonometric polynomials)"
                if v.exact
                else f" (largest relative difference at random states: {max(v.neglected):.2g})"
            )
        )
    if v.left_out:
        title = "left out by --ideal" if report.ideal else "the family has no place for"
        lines += [f"  {title}: {item}" for item in v.left_out]
        # the idealised model is the family's form: what breaks the reduction is left out of it too, and sized
        # with the items (a COG 2.4 % off its line read 401 % beside a lock at no quarter turn)
        lines.append(
            f"  their size{', with what breaks it' if rf.breaks else ''}: {100 * v.neglected[0]:.3g} % of M and"
            f" {100 * v.neglected[1]:.3g} % of tau (largest difference over the largest entry, at random states)"
        )
        if not report.ideal:
            if not rf.breaks:  # what breaks it, --ideal does not leave out
                lines.append("  with --ideal they are left out and the rest is checked")
        elif max(v.neglected) > LARGE_NEGLECT:
            lines.append(
                f"  warning: that is more than {100 * LARGE_NEGLECT:.0f} %: the family chain is a rough stand-in for"
                " this model, not a check of it"
            )
    if report.equations is not None:
        eq = report.equations
        if eq["differing"]:
            lines.append(f"  your equations ({eq['source']}) differ from it in: {_listed(eq['differing'])}")
        else:
            lines.append(f"  your equations ({eq['source']}) reduce to it: every entry equal in meaning")
    return "\n".join(lines) + "\n"


def _listed(entries: Sequence[str], shown: int = 12) -> str:
    """The first entries, then how many more there are."""
    more = f" and {len(entries) - shown} more" if len(entries) > shown else ""
    return ", ".join(entries[:shown]) + more


def _needs_inertia(report: Report) -> bool:
    """Whether the mapping gives the family chain moments of inertia (Ixx, Iyy, Izz): a point-mass model
    with a link locked onto another has them, and the family chain it is then has `inertia: 1`."""
    return any(re.fullmatch(r"I(xx|yy|zz)\d+", name) for name in report.verdict.form.parameters)


def render_json(report: Report) -> str:
    v = report.verdict
    rf = v.form.reframed
    document = {
        "model": report.model,
        "joints": list(report.joint_names),
        "locked": {str(k): float(a) for k, a in sorted(report.locks.items())},
        "massless": list(report.massless),
        "ideal": report.ideal,
        "reduces": report.reduces,  # the exit code's verdict: the model, and your equations where given
        "model_reduces": v.reduces,
        "asked": getattr(report.asked, "name", report.asked),  # --family's chain, where the model is another
        "family": {
            "name": rf.chain.name,
            "links": rf.chain.numlinks,
            "parents": list(rf.chain.parents),
            "relations": list(rf.chain.relations),
            "inertia": 1 if _needs_inertia(report) else 0,
        },
        "mapping": [
            {
                "joint": rf.reduced.joints[k - 1],
                "family_joint": rf.order[k - 1],
                "sign": f.sign,
                "offset_degrees": float(signed_degrees(f.offset)) if f.offset is not None else None,
                "offset_radians": sp.sstr(f.turn) if f.turn is not None else None,  # one of the parameters
            }
            for k, f in enumerate(rf.frames, start=1)
        ],
        "base": [[str(x) for x in rf.base.row(r)] for r in range(3)],
        "parameters": {name: sp.sstr(value) for name, value in v.form.parameters.items()},
        "proof": {"exact": v.exact, "differing": v.differing, "largest_relative_difference": v.numeric},
        "breaks": rf.breaks,
        "left_out": v.left_out,
        "no_effect": v.without_effect,  # the family has no place for them, but M, C, B and G are the same without
        "unseen": v.form.unseen,
        "folded": v.form.folded,  # what the mapping carries though the family has no word for it: a base rotor
        "neglected": {
            "M": v.neglected[0],
            "tau": v.neglected[1],
            "large": max(v.neglected) > LARGE_NEGLECT,
            "with_breaks": bool(rf.breaks),  # the sizes include what breaks the reduction
        },
        "equations": report.equations,
    }
    return json.dumps(document, indent=2) + "\n"


def parse_joints(text: str | None, names: Sequence[str], what: str, angles: bool) -> dict[int, Fraction]:
    """'4,5=90,wrist_1_joint' -> {4: 0, 5: 90, ...}: joints by number (1-based) or by the model's names."""
    if text is None:
        return {}
    thing = "link" if what == "--massless" else "joint"
    items, problems = joint_list(text, what, thing, angles)
    out: dict[int, Fraction] = {}
    for key, degrees, written in items:
        # ASCII digits, and few: int() of '²' or of 4300 digits raised
        number = key.isascii() and key.isdigit() and len(key) <= 9
        index = int(key) if number else (names.index(key) + 1 if key in names else None)
        if index is None or not 1 <= index <= len(names):
            known = ", ".join(names) if any(not n.isdigit() for n in names) else f"1..{len(names)}"
            named = "link (named by its joint)" if what == "--massless" else "joint"
            problems.append(f"{what} {key!r}: no such {named} (the model's: {known})")
        elif index in out:
            problems.append(f"{what} {written!r}: {thing} {index} is named twice")
        else:
            out[index] = degrees if degrees is not None else Fraction(0)
    if problems:
        raise ReduceError("\n".join(problems))
    return out


def _check_limits(model_path: Path, linkage: Linkage, locks: Mapping[int, Fraction], max_links: int) -> None:
    """Refuse, before any work, what would take hours: more joints left moving than max_links (the proof
    derives them), or more than max_links bodies with symbols merged into one (its parameters in the family's
    terms grow as the fourth power of their number; with numbers a merge is quick at any size)."""
    moving = linkage.numlinks - len(locks)
    if moving > max_links:
        raise LimitError(
            f"{model_path}: {moving} joints left moving is more than the limit of {max_links}; lock more with"
            f" --lock, or --max-links {moving} or --no-limit lifts it"
        )
    bodies = {body.index: body for body in linkage.bodies}
    groups: dict[int, list[int]] = {}
    for index in bodies:
        living = index
        while living in locks:
            living = bodies[living].parent
        if living:  # a body locked to the base moves nothing
            groups.setdefault(living, []).append(index)
    for living, members in sorted(groups.items()):
        symbolic = any(
            sp.sympify(q).free_symbols for k in members for q in (bodies[k].mass, *bodies[k].moment, *bodies[k].inertia)
        )
        if symbolic and len(members) > max_links:
            raise LimitError(
                f"{model_path}: locking merges {len(members)} bodies with symbols into link {living}, more than"
                f" the limit of {max_links}; give their numbers under values:, or --max-links {len(members)} or"
                " --no-limit lifts it"
            )


def _sniffed(path: Path) -> tuple[str, bytes]:
    """(".urdf" or ".yaml", the bytes) of a model named without a suffix: XML (a URDF) starts with '<' - its
    declaration, a comment or <robot> - after any byte-order mark and white space; anything else is a spec.
    Read once, as a pipe can be read only once, and up to a URDF's limit (a spec's is checked after)."""
    from chaindyn_cli.model.inputs import read_bytes
    from chaindyn_cli.model.urdf import MAX_URDF_BYTES, URDF_SIZE_REASON

    try:
        data = read_bytes(path, MAX_URDF_BYTES, URDF_SIZE_REASON)
    except OSError as exc:
        raise ReduceError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return (".urdf" if data.removeprefix(b"\xef\xbb\xbf").lstrip().startswith(b"<") else ".yaml"), data


def load_model(
    path: Path, tip: str | None = None, joints: Sequence[str] | None = None
) -> tuple[Linkage, tuple[str, ...], ChainSpec, tuple[str, ...]]:
    """(linkage, joint names, spec, warnings) of a spec or URDF file (of a URDF: its joints to tip, or those
    named; the warnings its import gives)."""
    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import load_spec, parse_spec

    path = path if isinstance(path, Path) else Path(path)  # a StdinPath (-) stays standard input
    suffix, data, warnings = path.suffix.lower(), None, ()
    if not suffix:  # a pipe (<(xacro arm.xacro)) or a file named without one: what it holds says which
        suffix, data = _sniffed(path)
    if suffix == ".urdf":
        from chaindyn_cli.model.urdf import import_urdf

        imported = import_urdf(path, joints=joints, tip=tip, data=data)
        spec, warnings = parse_spec(imported.text, str(path)), imported.warnings
    elif suffix in (".yaml", ".yml"):
        if tip is not None or joints is not None:
            raise ReduceError(f"{'--tip' if tip is not None else '--joints'} is for URDF models")
        spec = load_spec(path, data)
    else:
        raise ReduceError(
            f"{path}: a model is a spec (.yaml) or a URDF (.urdf), and one without a suffix (a pipe) a URDF where it"
            " starts with '<', else a spec; equations (.tex) go with --equations, or alone with --family NAME"
        )
    names = tuple(spec.meta.joints.split()) if spec.meta.joints else tuple(str(k) for k in range(1, spec.numlinks + 1))
    return linkage_from_spec(spec), names, spec, warnings


def _nothing_left(path: Path, lock: str | None, massless: str | None, exc: NoChainLeftError) -> ReduceError:
    """One line: the file, the options that left nothing, the problem."""
    given = [f"{name} {text!r}" for name, text in (("--lock", lock), ("--massless", massless)) if text]
    return ReduceError(": ".join([str(path), *([", ".join(given)] if given else []), str(exc)]))


def run(
    model_path: Path,
    lock: str | None,
    massless: str | None,
    ideal: bool,
    tip: str | None = None,
    equations: Path | None = None,
    family_name: str | None = None,
    max_links: int | None = None,
    joints: Sequence[str] | None = None,
) -> Report:
    """What `chaindyn reduce MODEL` does. max_links: how many joints may be left moving (each multiplies the
    proof's time by 4-7, as a derivation's); None: no limit."""
    linkage, names, spec, warnings = load_model(model_path, tip, joints)
    locks = parse_joints(lock, names, "--lock", angles=True)
    light = tuple(parse_joints(massless, names, "--massless", angles=False))
    if max_links is not None:
        _check_limits(model_path, linkage, locks, max_links)
    try:
        reduced = reduce_linkage(linkage, locks, light)
    except NoChainLeftError as exc:
        raise _nothing_left(model_path, lock, massless, exc) from None
    asked: family.FamilyChain | str | None = family_name  # longer than the listed families: by its name
    if family_name is not None and reduced.linkage.numlinks <= MAX_FAMILY_LINKS:
        asked = family_chain(family_name, reduced.linkage.numlinks, any_size=True)  # another size: not it
    verdict = prove(reduced, ideal)
    if family_name is not None and verdict.form.reframed.chain.name != family_name:
        verdict.reduces = False
    else:
        asked = None  # it is the chain asked for, or none was
    report = Report(str(model_path), names, locks, light, ideal, verdict, asked=asked, warnings=tuple(warnings))
    if equations is not None:
        model_names = [symbol.name for symbol in linkage.parameters]
        theirs, links, contradicting, decimals, _ = read_equations(equations, spec.gravity_axes, model_names)
        if links != linkage.numlinks:
            raise ReduceError(f"{equations}: equations of {links} links for a model of {linkage.numlinks}")
        reduced_theirs, keep = reduce_equations(  # locked where the model is: the angles of its rotations
            theirs,
            linkage.numlinks,
            locks,
            light,
            str(equations),
            reduced.joints,
            rename_parameters=False,
            angles=reduced.angles,
        )
        differing = compare_equations(reduced_theirs, expanded_matrices(reduced.linkage), keep, decimals)
        differing += contradicting
        report.equations = {"source": str(Path(equations)), "differing": differing}
    return report


@dataclass
class EquationsReport:
    """`chaindyn reduce EQUATIONS.tex --family NAME`: do the user's equations alone reduce to the chain?"""

    source: str
    links: int
    family: str
    differing: list[str]

    @property
    def reduces(self) -> bool:
        return not self.differing


def run_equations(path: Path, family_name: str, lock: str | None, massless: str | None) -> EquationsReport:
    """What `chaindyn reduce EQUATIONS.tex --family NAME` does: the joints are those of the equations, by number."""
    theirs, n, contradicting, _, parents = read_equations(path)
    names = tuple(str(k) for k in range(1, n + 1))
    locks = parse_joints(lock, names, "--lock", angles=True)
    light = tuple(parse_joints(massless, names, "--massless", angles=False))
    try:
        differing, chain = check_equations(theirs, n, family_name, locks, light, str(path), parents)
    except NoChainLeftError as exc:
        raise _nothing_left(path, lock, massless, exc) from None
    differing += contradicting
    return EquationsReport(str(path), n, chain.name, differing)


def render_equations_text(report: EquationsReport) -> str:
    verdict = "reduce to" if report.reduces else "do not reduce to"
    lines = [f"{report.source}: equations of {report.links} links {verdict} {report.family}"]
    if report.differing:
        lines.append(f"  entries that differ in meaning: {_listed(report.differing)}")
    return "\n".join(lines) + "\n"


def render_equations_json(report: EquationsReport) -> str:
    document = {
        "equations": report.source,
        "family": report.family,
        "reduces": report.reduces,
        "differing": report.differing,
    }
    return json.dumps(document, indent=2) + "\n"
