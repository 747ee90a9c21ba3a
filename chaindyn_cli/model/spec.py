"""Chain specifications: load YAML, validate everything, return frozen dataclasses.

The loader collects every problem in a file before raising one SpecError, so a user fixes a spec
in one pass. Each problem names the file, the place (YAML line:column or key path) and the allowed values.

Message format, one line per problem, sorted by position in the file::

    <file>:<line>:<col>: <key path>: <problem>
    <file>: <key path>: <problem>            (when there is no node to point at)

Line and column are 1-based and point at the offending value (for a missing key: at the mapping that
lacks it). Key paths use the user's 1-based link numbering: ``links[2].relation`` is the second link.
"""

from __future__ import annotations

import difflib
import keyword
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from decimal import MAX_EMAX, MIN_EMIN, Context, Decimal
from fractions import Fraction
from pathlib import Path
from typing import NamedTuple

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from chaindyn_cli.errors import SpecError
from chaindyn_cli.model import dates
from chaindyn_cli.model.inputs import STDIN_NAME, StdinPath, read_bytes, stdin_bytes, within
from chaindyn_cli.model.printed import OWN_SPELLING, look_alike

RELATIONS: tuple[str, ...] = ("par", "perp", "perpz")
SPEC_SUFFIXES: tuple[str, ...] = (".yaml", ".yml")
GRAVITY_CHOICES: tuple[str, ...] = ("g_x", "g_y", "g_z", "all")


#: A length-like spec value: a number (exact) or the name of a parameter symbol.
Quantity = Fraction | str


@dataclass(frozen=True)
class LinkSpec:
    """One link and the joint that turns it. Indices are 1-based; parent 0 is the base.

    The frame of link i is ``T(relation) Rz(zero) Rz(axis * theta_i)`` on its parent's frame, with its
    origin at ``[L_parent, 0, 0] + T(relation) [0, 0, offset]`` (``offset`` along the joint's own axis);
    ``at`` replaces ``[L_parent, 0, 0]`` where a joint does not sit on its parent's link line (imports).
    """

    index: int
    parent: int
    relation: str | None  # None only for link 1 when its joint turns about the base z axis (the family's case)
    cog: Fraction  # 0: explicit length Lcog<i>; 0 < f <= 1: COG at f * L_i (ignored when cog_vector is set)
    cog_vector: tuple[Quantity, Quantity, Quantity] | None = None  # the COG anywhere in frame i
    offset: Quantity | None = None  # translation along the joint's own axis (d_i, or a number)
    zero: Fraction = Fraction(0)  # zero-angle offset in degrees (quarter turns exact, others rational, see linkage)
    axis: int = 1  # +1: the joint turns about +z of its frame; -1: about -z
    at: tuple[Quantity, Quantity, Quantity] | None = None  # the joint's place in the parent's frame


@dataclass(frozen=True)
class Meta:
    """Optional header fields that reproduce a published document exactly."""

    mfilename: str | None = None
    outfilename: str | None = None
    datetime: str | None = None
    source: str | None = None  # where the chain came from, e.g. the URDF file it was imported from
    joints: str | None = None  # the source's names of joints 1..n, separated by spaces
    corrections: tuple[str, ...] = ()  # where a published document is wrong: one note per entry


@dataclass(frozen=True)
class ChainSpec:
    name: str
    title: str
    links: tuple[LinkSpec, ...]
    cog: Fraction | str = Fraction(0)  # a fraction as for links, or "vector" (xcog<i>, ycog<i>, zcog<i>)
    inertia: int | str = 0  # 0 point masses, 1 diagonal inertia, "full" the whole tensor (about the COG)
    gravity: str = "all"
    meta: Meta = field(default_factory=Meta)
    source: str | None = None  # where the spec came from, for messages
    values: tuple[tuple[str, Fraction], ...] = ()  # numbers substituted for parameters, by symbol name
    armature: int = 0  # 1: each joint's drive has a rotor inertia Ia_i, reflected to the joint (tau_i + Ia_i qdd_i)

    @property
    def numlinks(self) -> int:
        return len(self.links)

    @property
    def parents(self) -> tuple[int, ...]:
        return tuple(link.parent for link in self.links)

    @property
    def relations(self) -> tuple[str | None, ...]:
        return tuple(link.relation for link in self.links)

    @property
    def is_branched(self) -> bool:
        return any(link.parent != link.index - 1 for link in self.links)

    @property
    def gravity_axes(self) -> tuple[str, ...]:
        """Which of x, y, z have their G vector published."""
        return ("x", "y", "z") if self.gravity == "all" else (self.gravity[-1],)

    @property
    def floor_axis(self) -> str:
        """The base axis gravity lies along for a robot standing on the floor: the spec's gravity axis when it
        names one (y: a chain in a vertical x-y plane), else z (joint 1's axis)."""
        return self.gravity_axes[0] if len(self.gravity_axes) == 1 else "z"

    @property
    def inertia_axes(self) -> tuple[str, ...]:
        """The entries of each link's inertia about its COG that are parameters (xx, ..., see INERTIA_AXES)."""
        return {0: (), 1: DIAGONAL_AXES, "full": INERTIA_AXES}[self.inertia]


#: The six entries of an inertia tensor, and the three of a diagonal one (symbol names I<axes><i>).
INERTIA_AXES: tuple[str, ...] = ("xx", "xy", "xz", "yy", "yz", "zz")
DIAGONAL_AXES: tuple[str, ...] = ("xx", "yy", "zz")


def parameter_names(spec: ChainSpec) -> tuple[str, ...]:
    """Every parameter a chain's quantities may use, before values are substituted, in the published order:
    per link L_i, its offset, its COG (Lcog<i> or the coordinates), m_i, its inertias, its rotor's Ia_i."""
    names: list[str] = []
    for link in spec.links:
        i = link.index
        names.append(f"L_{i}")
        if link.at is not None:
            names.extend(q for q in link.at if isinstance(q, str))
        if isinstance(link.offset, str):
            names.append(link.offset)
        if link.cog_vector is not None:
            names.extend(q for q in link.cog_vector if isinstance(q, str))
        elif link.cog == 0:
            names.append(f"Lcog{i}")
        names.append(f"m_{i}")
        names.extend(f"I{axis}{i}" for axis in spec.inertia_axes)
        if spec.armature:
            names.append(f"Ia_{i}")
    return tuple(dict.fromkeys(names))


# ---------------------------------------------------------------------------------------------------
# Loader
# ---------------------------------------------------------------------------------------------------

TOP_KEYS: tuple[str, ...] = ("name", "title", "links", "cog", "inertia", "armature", "gravity", "values", "meta")
LINK_KEYS: tuple[str, ...] = ("relation", "parent", "cog", "offset", "zero", "axis", "at")
META_KEYS: tuple[str, ...] = ("mfilename", "outfilename", "datetime", "source", "joints", "corrections")
_TYPESET_META = ("mfilename", "outfilename")  # the header fields a .tex shows (source and joints it does not)

# A name becomes the stem of every output file, so it must not escape the output folder.
_STEM = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
_STEM_RULE = "a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..'"
_COG_RULE = "0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i)"
_COG_VECTOR_RULE = "vector (xcog_i, ycog_i, zcog_i) or a list [x, y, z] of numbers and parameter names"
_INERTIA_RULE = (
    "0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i about the COG) or full (also Ixy_i, Ixz_i, Iyz_i)"
)
_ARMATURE_RULE = "0 (no rotors) or 1 (each joint's rotor inertia Ia_i, reflected to the joint)"
_QUANTITY_RULE = "a number or a parameter name ([A-Za-z][A-Za-z0-9_]*)"
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: Names a parameter may not take: the angles, rates, gravity, grouped constants, temporaries, functions, and
#: what the base-parameter section names (the standard and base parameters, masses among them, and Y_b; the
#: rotor inertias Ia_i identification can add):
#: the quantities that take parameter names (offsets, COG coordinates, joint places) are all lengths.
#: the names the documents' MATLAB blocks assign (M, B, C, G_x, ...: a COG named C there was overwritten by the
#: matrix, silently), and the keywords of the languages the equations are read in - Python's (the JSON's strings,
#: sympify) and MATLAB's and Octave's (the documents' text expressions and MATLAB blocks): `if` or `None` as a COG
#: name made documents that nothing, chaindyn included, could read back.
_KEYWORDS = (
    *keyword.kwlist,
    *"break case catch classdef continue do else elseif end end_try_catch end_unwind_protect endclassdef".split(),
    *"endenumeration endevents endfor endfunction endif endmethods endparfor endproperties endspmd".split(),
    *"endswitch endwhile enumeration events for function global if methods otherwise parfor persistent".split(),
    *"properties return spmd switch try until unwind_protect unwind_protect_cleanup while".split(),
)
_RESERVED = re.compile(
    r"(theta|thetad|thetadd)_\d+|[at]_\d+|g_[xyz]|pi|sin|cos|tan|sqrt|E|I|i|j|[cs]\d*"
    r"|(m|MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ|Ia)_\d+R?|Y_b|"
    + "|".join(sorted(set(_KEYWORDS)))
    # the matrices and the function the documents' MATLAB blocks assign and call (M = zeros(3, 3); ...)
    + r"|M|B|C|G_[xyz]|zeros"
    # what sympify makes of the JSON's numbers and names (2 -> Integer(2), a_1 -> Symbol('a_1')) and lambdify's
    # numpy code calls (array): a parameter of that name, in the README's locals, broke reading the JSON back
    + r"|Integer|Float|Rational|Symbol|array"
)
_LINKS_RULE = "a list with one mapping per link"

# Bounds: a spec is a small hand-written file; anything far beyond is a mistake (or an attack) and must not
# cost minutes of validation or megabytes of messages.
MAX_SPEC_BYTES = 1 << 20
MAX_LINKS = 1000
MAX_NAME_LENGTH = 100
MAX_TEXT_LENGTH = 200  # a title
MAX_META_LENGTH = 1000  # a header field (an imported robot's joint names can be long)
_SHOWN_TEXT = 40  # characters of a long value quoted in a message

#: The characters beyond ASCII that pdflatex sets up with LaTeX's default fonts (OT1 text, TS1 symbols), read
#: off TeX Live 2022 by compiling each in a heading: a title goes into every .tex, and one outside this set
#: (a CJK character, Polish ą, ∥) stops pdflatex, as one in a header field does. tests/test_documents.py compiles
#: a title and a header field of all of them.
TEX_TEXT_RANGES = (  # inclusive code point ranges: Latin-1 and Latin Extended-A letters, punctuation, symbols
    (0x00A1, 0x00AA), (0x00AC, 0x00AC), (0x00AE, 0x00BA), (0x00BC, 0x00CF), (0x00D1, 0x00DD), (0x00DF, 0x00EF),
    (0x00F1, 0x00FD), (0x00FF, 0x0103), (0x0106, 0x010F), (0x0112, 0x0117), (0x011A, 0x0125), (0x0128, 0x012D),
    (0x0130, 0x0137), (0x0139, 0x013E), (0x0141, 0x0148), (0x014C, 0x0165), (0x0168, 0x0171), (0x0174, 0x017E),
    (0x0192, 0x0192), (0x01C4, 0x01D4), (0x01E2, 0x01E3), (0x01E6, 0x01E9), (0x01F0, 0x01F0), (0x01F4, 0x01F5),
    (0x0218, 0x021B), (0x0232, 0x0233), (0x0237, 0x0237), (0x2010, 0x2016), (0x2018, 0x2019), (0x201C, 0x201D),
    (0x2020, 0x2022), (0x2026, 0x2026), (0x2030, 0x2031), (0x203B, 0x203B), (0x203D, 0x203D), (0x2044, 0x2044),
    (0x204E, 0x204E), (0x2052, 0x2052), (0x2103, 0x2103), (0x2116, 0x2117), (0x211E, 0x211E), (0x2120, 0x2120),
    (0x2122, 0x2122), (0x2127, 0x2127), (0x212E, 0x212E), (0x2190, 0x2193),
)  # fmt: skip
_TEX_TEXT = frozenset(map(chr, range(0x20, 0x7F))) | frozenset(
    chr(c) for first, last in TEX_TEXT_RANGES for c in range(first, last + 1)
)


def untypesettable(text: str) -> str | None:
    """The first character of a title or header field that pdflatex cannot typeset, or None."""
    return next((c for c in text if c not in _TEX_TEXT), None)


def _untypeset(text: str) -> str | None:
    """Why pdflatex cannot typeset a title or header field, or None."""
    odd = untypesettable(text)
    return (
        None
        if odd is None
        else f"{odd!r} (U+{ord(odd):04X}) is not in the fonts pdflatex uses; write it in Latin letters"
    )


_TAG = "tag:yaml.org,2002:"
_Pos = tuple[int, int] | None


def _pos(node: Node | None) -> _Pos:
    """1-based (line, column) of a node, the place an editor should jump to."""
    if node is None:
        return None
    return node.start_mark.line + 1, node.start_mark.column + 1


class _Problems:
    """Collects problems of one file so they can all be reported in one error."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.items: list[tuple[_Pos, str, str]] = []
        # what can be checked only once the chain is known: the parameter names a spec writes and the notes
        # of meta.corrections, each with its node and key path
        self.named: list[tuple[Node, str, str]] = []
        self.notes: list[tuple[Node, str, str]] = []

    def add(self, where: Node | _Pos, path: str, problem: str) -> None:
        if isinstance(where, Node) and _foreign_tag(where) is not None:
            return  # _tag_problems named the tag, the problem with the value (a validator's "must be ...")
        pos = _pos(where) if isinstance(where, Node) else where
        self.items.append((pos, path, problem))

    def lines(self) -> list[str]:
        """One formatted line per problem, in file order (stable for problems at one place)."""
        ordered = sorted(self.items, key=lambda item: item[0] or (0, 0))
        return [_format(self.source, pos, path, problem) for pos, path, problem in ordered]


def _format(source: str, pos: _Pos, path: str, problem: str) -> str:
    place = f"{source}:{pos[0]}:{pos[1]}" if pos else source
    return f"{place}: {path}: {problem}"


#: The tags a spec's nodes have without one written: what YAML's core schema reads (`!!str 5` is one of them)
_CORE_TAGS = frozenset(_TAG + kind for kind in ("str", "int", "float", "bool", "null", "timestamp", "map", "seq"))


def _foreign_tag(node: Node) -> str | None:
    """The YAML tag written on a node (`!foo`, `!!binary`) that no value of a spec has, as written; else None."""
    tag = node.tag
    if tag in _CORE_TAGS:
        return None
    if tag.startswith(_TAG):
        return "!!" + tag[len(_TAG) :]
    return tag if tag.startswith("!") else f"!<{tag}>"


def _tag_problems(root: Node, problems: _Problems) -> None:
    """Every node with a tag (`name: !foo x`, `links: !seq [...]`, a tagged key): a spec is plain YAML, and a
    tag is named as the problem, not the value under it ("must be a file stem ..., got 'x'" of a name that
    is one); a tagged list or mapping was read as if untagged. Paths as the validators write them."""
    seen: set[int] = set()  # an alias reaches a node again
    stack: list[tuple[Node, str]] = [(root, "top level")]
    while stack:
        node, path = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        tag = _foreign_tag(node)
        if tag is not None:
            got = _quote(str(node.value)) if isinstance(node, ScalarNode) else _describe(node)
            problem = f"must have no YAML tag (write it without {tag}), got {tag} {got}"
            problems.items.append((_pos(node), path, problem))
        within = "" if path == "top level" else path
        if isinstance(node, MappingNode):
            for key_node, value_node in node.value:
                stack.append((key_node, f"{within} keys" if within else "top level keys"))
                key = key_node.value if isinstance(key_node, ScalarNode) else None
                stack.append((value_node, (f"{within}.{key}" if within else str(key)) if key is not None else path))
        elif isinstance(node, SequenceNode):
            stack += [(item, f"{within}[{k + 1}]") for k, item in enumerate(node.value)]


def _describe(node: Node) -> str:
    """What the user wrote, short enough for the end of a message ("got ...")."""
    if isinstance(node, MappingNode):
        return "an empty mapping" if not node.value else "a mapping"
    if isinstance(node, SequenceNode):
        return "an empty list" if not node.value else "a list"
    tag = node.tag
    if tag == _TAG + "str":
        return _quote(node.value)
    if tag == _TAG + "null":
        return "null"
    if tag == _TAG + "bool":
        return f"{node.value} (a boolean)"
    if tag in (_TAG + "int", _TAG + "float"):  # a number of a thousand digits is not repeated in full
        value = str(node.value)
        return value if len(value) <= _SHOWN_TEXT else f"{value[:_SHOWN_TEXT]}... ({len(value)} characters)"
    if tag == _TAG + "timestamp":
        return f"{node.value} (a date)"
    return f"{node.value!r} (tagged {_foreign_tag(node) or tag})"


def _describe_sized(node: Node) -> str:
    """As _describe, with a list's length: where three items are asked for, "got a list" would not say why."""
    if isinstance(node, SequenceNode) and node.value:
        count = len(node.value)
        return f"a list of {count} item{'s' if count != 1 else ''}"
    return _describe(node)


def _quote(value: str) -> str:
    """repr of a value, shortened when long: a message line stays readable whatever the spec holds."""
    if len(value) <= _SHOWN_TEXT:
        return repr(value)
    return f"{value[:_SHOWN_TEXT]!r}... ({len(value)} characters)"


def _is(node: Node, kind: str) -> bool:
    """True if node is a plain scalar of the given YAML core type (booleans are not ints)."""
    return isinstance(node, ScalarNode) and node.tag == _TAG + kind


def _suggest(word: str, choices: Iterable[str]) -> str:
    """A did-you-mean suffix, empty when nothing is close."""
    options = list(choices)
    lowered = word.lower()
    close = (
        [c for c in options if c.lower() == lowered]
        or [c for c in options if c.lower().endswith("_" + lowered)]  # the axis alone: z for g_z
        or difflib.get_close_matches(word, options, n=1)
    )
    return f" (did you mean {close[0]!r}?)" if close else ""


def _entries(node: MappingNode, prefix: str, allowed: tuple[str, ...], problems: _Problems) -> dict[str, Node]:
    """The known keys of a mapping; reports unknown, duplicate and non-string keys."""
    found: dict[str, Node] = {}
    first: dict[str, Node] = {}
    for key_node, value_node in node.value:
        where = f"{prefix} keys" if prefix else "top level keys"
        if not isinstance(key_node, ScalarNode):
            problems.add(key_node, where, f"must be plain strings, got {_describe(key_node)}")
            continue
        key = str(key_node.value)
        path = f"{prefix}.{key}" if prefix else key
        if key in first:
            line, col = _pos(first[key]) or (0, 0)
            problems.add(key_node, path, f"duplicate key (first given at {line}:{col})")
            continue
        first[key] = key_node
        if key not in allowed:
            problems.add(key_node, path, f"unknown key, allowed: {', '.join(allowed)}{_suggest(key, allowed)}")
            continue
        found[key] = value_node
    return found


# A number in a spec is what a reader takes it for: decimal digits, a point, an exponent (1e-3 too, which
# YAML 1.1 leaves a string). YAML 1.1's other forms are not numbers here: 010 would be 8 (octal), 1:30 would
# be 90 (base 60), 0x10 16, 1_000 1000.
_DECIMAL = re.compile(r"[-+]?(?:(?:0|[1-9][0-9]*)(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]{1,3})?")
_INTEGER = re.compile(r"[-+]?(?:0|[1-9][0-9]*)")


def _plain_scalar(node: Node, grammar: re.Pattern[str]) -> str | None:
    """The text of an unquoted scalar that the grammar reads in full, or None."""
    if isinstance(node, ScalarNode) and node.style is None and grammar.fullmatch(node.value):
        return str(node.value)
    return None


def _not_decimal(node: Node) -> str:
    """What to say of a YAML 1.1 number that is not read as one (1_000, 010, 0x10, 1:30), or nothing."""
    if _is(node, "float") and node.value.lstrip("+-").lower() in (".inf", ".nan"):
        return " (not a finite number)"
    if (_is(node, "int") or _is(node, "float")) and _plain_scalar(node, _DECIMAL) is None:
        return " (YAML's digit separators, octal, hex and base-60 forms are not read; write plain decimal digits)"
    return ""


def _int(node: Node) -> int | None:
    """The integer a node holds, or None (floats and booleans are not integers here, nor 010 or 0x1)."""
    text = _plain_scalar(node, _INTEGER) if _is(node, "int") else None  # of at most MAX_DIGITS: int() refuses 4300
    return int(text) if text is not None and len(text.lstrip("+-")) <= MAX_DIGITS else None


_FRACTION = re.compile(r"\s*(\d{1,9})\s*/\s*(\d{1,9})\s*")


def _cog(node: Node, path: str, problems: _Problems, rule: str = _COG_RULE) -> Fraction | None:
    """A cog value as an exact Fraction (0.5 -> 1/2, and '1/2' as the JSON writes it), or None after reporting
    that it must be `rule`."""
    fraction: Fraction | str | None = None
    if (text := _plain_scalar(node, _DECIMAL)) is not None:
        fraction = exact_decimal(text)
    elif _is(node, "str") and (match := _FRACTION.fullmatch(node.value)) and int(match.group(2)) != 0:
        fraction = Fraction(int(match.group(1)), int(match.group(2)))
    if isinstance(fraction, str):  # too many digits, or too small a fraction to be a place on a link
        problems.add(node, path, fraction)
        return None
    if fraction is not None and (fraction == 0 or 0 < fraction <= 1):
        return fraction
    problems.add(node, path, f"must be {rule}, got {_describe(node)}")
    return None


def _number(node: Node) -> Fraction | str | None:
    """An exact number: a decimal as written (0.425 -> 17/40, 1e-3) or a string p/q; a string saying why
    where it is written as one but no spec takes it (see exact_decimal); None where it is no number."""
    if (text := _plain_scalar(node, _DECIMAL)) is not None:
        return exact_decimal(text)
    if _is(node, "str") and re.fullmatch(r"[-+]?\d+\s*/\s*\d+", node.value.strip()):
        return exact_fraction(node.value)
    return None


def _quantity(node: Node, path: str, problems: _Problems) -> Quantity | None:
    """A length-like value: an exact number or a parameter name."""
    number = _number(node)
    if isinstance(number, str) or (number is not None and abs(number) > LARGEST_VALUE):
        problems.add(node, path, number if isinstance(number, str) else _too_large(number))
        return None
    if number is not None:
        return number
    if _is(node, "str") and _NAME.fullmatch(node.value) and not _RESERVED.fullmatch(node.value):
        if (alike := look_alike(node.value)) is not None:  # sympy's printer would make L1 look like L_1
            tex, symbol = map(_few_digits, alike)
            problem = f"{_quote(node.value)} prints as {tex}, as the documents print {symbol}; choose another name"
            problems.add(node, path, problem)
            return None
        problems.named.append((node, path, str(node.value)))
        return str(node.value)
    reserved = " (a reserved name)" if _is(node, "str") and _RESERVED.fullmatch(node.value) else ""
    problems.add(node, path, f"must be {_QUANTITY_RULE}, got {_describe(node)}{reserved}{_not_decimal(node)}")
    return None


def _few_digits(text: str) -> str:
    """A message's text with a run of more than 12 digits (a name's index of thousands) shortened."""
    return re.sub(r"\d{13,}", lambda match: f"{match.group(0)[:6]}... ({len(match.group(0))} digits)", text)


def _cog_vector(node: Node, index: int, path: str, problems: _Problems) -> tuple[Quantity, Quantity, Quantity] | None:
    """cog: vector (the default symbols) or cog: [x, y, z]."""
    if _is(node, "str") and node.value == "vector":
        return (f"xcog{index}", f"ycog{index}", f"zcog{index}")
    if not isinstance(node, SequenceNode) or len(node.value) != 3:
        problems.add(node, path, f"must be {_COG_RULE}, or {_COG_VECTOR_RULE}, got {_describe_sized(node)}")
        return None
    parts = [_quantity(item, f"{path}[{k + 1}]", problems) for k, item in enumerate(node.value)]
    return None if any(p is None for p in parts) else (parts[0], parts[1], parts[2])  # type: ignore[return-value]


def _choice(node: Node, path: str, choices: tuple[str, ...], problems: _Problems) -> str | None:
    """One of a fixed set of strings, with a did-you-mean on a near miss."""
    if _is(node, "str") and node.value in choices:
        return str(node.value)
    hint = _suggest(str(node.value), choices) if _is(node, "str") else ""
    problems.add(node, path, f"must be one of {', '.join(choices)}, got {_describe(node)}{hint}")
    return None


def _string(
    node: Node, path: str, problems: _Problems, *, allow_date: bool = False, typeset: bool = False
) -> str | None:
    """A one-line string of bounded length (it goes into a document header, in pdflatex's fonts if `typeset`);
    a date is checked to be one."""
    if not (_is(node, "str") or (allow_date and _is(node, "timestamp"))):
        example = f" such as {dates.EXAMPLE}" if allow_date else ""
        problems.add(node, path, f"must be a string{example}, got {_describe(node)}")
        return None
    value = str(node.value)
    if allow_date:
        problem = dates.datetime_problem(value)
        if problem is not None:
            problems.add(node, path, problem)
            return None
    elif len(value) > MAX_META_LENGTH:
        problems.add(node, path, f"must be at most {MAX_META_LENGTH} characters, got {len(value)}")
        return None
    elif "\n" in value or "\r" in value or r"\end{verbatim}" in value:
        problems.add(node, path, f"must be a single line of text (it is a header field), got {_describe(node)}")
        return None
    elif (odd := next((c for c in value if not xml_char(c)), None)) is not None:
        problems.add(
            node,
            path,
            f"{odd!r} (U+{ord(odd):04X}) is no character of text (a control character, a lone surrogate or a"
            " noncharacter), which the documents' UTF-8 or an exported URDF's XML cannot hold",
        )
        return None
    elif typeset and (problem := _untypeset(value)):
        problems.add(node, path, problem)
        return None
    return value


def xml_char(c: str) -> bool:
    """A character XML 1.0 allows (its Char production), tab included, line ends not: what a header field may
    hold (a meta.joints name goes into the exported URDF) and what the export writes as is in a comment."""
    code = ord(c)
    return 0x20 <= code <= 0xD7FF or 0xE000 <= code <= 0xFFFD or code >= 0x10000 or c == "\t"


def _meta(node: Node, problems: _Problems) -> Meta:
    """The optional header fields; every value must be a string."""
    if not isinstance(node, MappingNode):
        problems.add(node, "meta", f"must be a mapping with keys {', '.join(META_KEYS)}, got {_describe(node)}")
        return Meta()
    entries = _entries(node, "meta", META_KEYS, problems)
    corrections = _corrections(entries.pop("corrections"), problems) if "corrections" in entries else ()
    values = {
        key: _string(value, f"meta.{key}", problems, allow_date=key == "datetime", typeset=key in _TYPESET_META)
        for key, value in entries.items()
    }
    return Meta(**values, corrections=corrections)


def _corrections(node: Node, problems: _Problems) -> tuple[str, ...]:
    """meta.corrections: a list of non-empty strings, one note per published entry that is wrong."""
    rule = "must be a list of non-empty strings (one note per wrong published entry)"
    if not isinstance(node, SequenceNode):
        problems.add(node, "meta.corrections", f"{rule}, got {_describe(node)}")
        return ()
    notes = []
    for index, item in enumerate(node.value, start=1):
        if _is(item, "str") and str(item.value).strip():
            for problem in (_untypeset(str(item.value)), _math_problem(str(item.value))):  # the .tex sets each note
                if problem is not None:
                    problems.add(item, f"meta.corrections[{index}]", problem)
            notes.append(str(item.value))
            problems.notes.append((item, f"meta.corrections[{index}]", str(item.value)))
        else:
            problems.add(item, f"meta.corrections[{index}]", f"must be a non-empty string, got {_describe(item)}")
    return tuple(notes)


def _math_problem(note: str) -> str | None:
    """Why a note's $...$ math cannot be typeset, or None: every $ opens or closes math (an odd one stopped
    the documents' rendering with a traceback), the braces within each piece of math pair up, and none ends in
    a ^ or _ (TeX's "Missing { inserted": nothing follows to raise or lower; \\_, an underscore, may)."""
    pieces = note.split("$")
    if len(pieces) % 2 == 0:
        return "an odd number of $: each piece of math is $...$ (write the word 'dollars' for the currency)"
    for math in pieces[1::2]:
        body = math.rstrip()
        escapes = len(body[:-1]) - len(body[:-1].rstrip("\\"))  # the backslashes before its last character
        if body.endswith(("^", "_")) and escapes % 2 == 0:
            return f"the math ${math}$ ends in {body[-1]!r}, with nothing to raise or lower (write x^2, x_{{1}})"
        depth = 0
        for char in math.replace(r"\{", "").replace(r"\}", ""):
            depth += {"{": 1, "}": -1}.get(char, 0)
            if depth < 0:
                break
        if depth:
            return f"unbalanced braces in the math ${math}$"
    return None


def _link_cog(
    node: Node, index: int, path: str, problems: _Problems
) -> tuple[Fraction, tuple[Quantity, Quantity, Quantity] | None]:
    """A cog value, link- or top-level: a fraction of the link, or a vector."""
    if isinstance(node, SequenceNode) or (_is(node, "str") and node.value == "vector"):
        return Fraction(0), _cog_vector(node, index, path, problems)
    return _cog(node, path, problems, f"{_COG_RULE}, or {_COG_VECTOR_RULE}") or Fraction(0), None


def _links(
    root: MappingNode,
    node: Node | None,
    default_cog: Fraction | str,
    problems: _Problems,
) -> tuple[LinkSpec, ...]:
    """Every link with its parent, relation and resolved cog; checks the tree is rooted at link 1."""
    if node is None:
        problems.add(root, "links", f"missing (must be {_LINKS_RULE}, e.g. [{{}}, {{relation: par}}])")
        return ()
    if not isinstance(node, SequenceNode) or not node.value:
        problems.add(node, "links", f"must be {_LINKS_RULE}, got {_describe(node)}")
        return ()
    if len(node.value) > MAX_LINKS:
        problems.add(node, "links", f"has {len(node.value)} links; a spec may have at most {MAX_LINKS}")
        return ()
    links: list[LinkSpec] = []
    for index, item in enumerate(node.value, start=1):
        prefix = f"links[{index}]"
        if not isinstance(item, MappingNode):
            hint = " (write {} for a link without keys)" if _is(item, "null") else ""
            problems.add(
                item, prefix, f"must be a mapping with keys {', '.join(LINK_KEYS)}, got {_describe(item)}{hint}"
            )
            continue
        entries = _entries(item, prefix, LINK_KEYS, problems)
        relation: str | None = None
        parent = index - 1
        if default_cog == "vector":
            cog, cog_vector = Fraction(0), (f"xcog{index}", f"ycog{index}", f"zcog{index}")
        else:
            cog, cog_vector = default_cog, None  # type: ignore[assignment]
        if index == 1:
            if "relation" in entries:  # joint 1 relative to the base frame's z axis (default: along it)
                relation = _choice(entries["relation"], f"{prefix}.relation", RELATIONS, problems)
            if "parent" in entries:
                problems.add(entries["parent"], f"{prefix}.parent", "not allowed on link 1 (it sits on the base)")
        else:
            if "relation" in entries:
                relation = _choice(entries["relation"], f"{prefix}.relation", RELATIONS, problems)
            else:
                problems.add(item, f"{prefix}.relation", f"missing (must be one of {', '.join(RELATIONS)})")
            if "parent" in entries:
                value_node = entries["parent"]
                given = _int(value_node)
                earlier = f"an earlier link (1..{index - 1})"
                if given is None:
                    problems.add(
                        value_node, f"{prefix}.parent", f"must be an integer, {earlier}, got {_describe(value_node)}"
                    )
                elif not 1 <= given <= index - 1:
                    base = " (only link 1 sits on the base)" if given == 0 else ""
                    problems.add(
                        value_node, f"{prefix}.parent", f"must be {earlier}, got {_describe(value_node)}{base}"
                    )
                else:
                    parent = given
        if "cog" in entries:
            cog, cog_vector = _link_cog(entries["cog"], index, f"{prefix}.cog", problems)
        offset: Quantity | None = None
        if "offset" in entries:
            offset = _quantity(entries["offset"], f"{prefix}.offset", problems)
            offset = f"d_{index}" if offset == "d" else offset
        zero = Fraction(0)
        if "zero" in entries:
            given = _number(entries["zero"])
            if isinstance(given, str):
                problems.add(entries["zero"], f"{prefix}.zero", given)
            elif given is None:
                got = f"{_describe(entries['zero'])}{_not_decimal(entries['zero'])}"
                problems.add(entries["zero"], f"{prefix}.zero", f"must be a number of degrees, got {got}")
            elif abs(given) > MAX_DEGREES:  # 1e400 degrees is no angle anyone meant, whatever it is mod 360
                got = _describe(entries["zero"])
                problems.add(entries["zero"], f"{prefix}.zero", f"must be within +-{MAX_DEGREES} degrees, got {got}")
            else:
                zero = given % 360
        axis = 1
        if "axis" in entries:
            given = _int(entries["axis"])
            if given not in (1, -1):
                problems.add(
                    entries["axis"],
                    f"{prefix}.axis",
                    f"must be 1 (turns about +z) or -1 (about -z), got {_describe(entries['axis'])}",
                )
            else:
                axis = given
        at: tuple[Quantity, Quantity, Quantity] | None = None
        if "at" in entries:
            at_node = entries["at"]
            if index == 1:
                problems.add(at_node, f"{prefix}.at", "not allowed on link 1 (it sits on the base)")
            elif not isinstance(at_node, SequenceNode) or len(at_node.value) != 3:
                problems.add(
                    at_node,
                    f"{prefix}.at",
                    f"must be a list [x, y, z] in the parent's frame, got {_describe_sized(at_node)}",
                )
            else:
                parts = [_quantity(item, f"{prefix}.at[{k + 1}]", problems) for k, item in enumerate(at_node.value)]
                at = None if any(p is None for p in parts) else (parts[0], parts[1], parts[2])  # type: ignore[assignment]
        links.append(
            LinkSpec(
                index=index,
                parent=parent,
                relation=relation,
                cog=cog,
                cog_vector=cog_vector,
                offset=offset,
                zero=zero,
                axis=axis,
                at=at,
            )
        )
    return tuple(links)


#: Parameters no body can have negative: masses, rotor inertias, moments of inertia about an axis.
_NON_NEGATIVE = (
    (re.compile(r"m_\d+"), "a mass"),
    (re.compile(r"Ia_\d+"), "a rotor inertia"),
    (re.compile(r"I(?:xx|yy|zz)\d+"), "a moment of inertia"),
)


#: The largest size of a value: far beyond any physical quantity in any units (a robot's inertia in g mm^2
#: is about 1e10), and small enough that the products the equations form (L^2 m, I L^2) stay within a double.
LARGEST_VALUE = Fraction(10) ** 50
#: An angle in degrees beyond this (a hundred turns) is a mistake, not a pose: zero angles and locks.
MAX_DEGREES = 36000


#: The smallest size of a value other than 0, the mirror of LARGEST_VALUE: no quantity in any units is near
#: it (an imported robot's smallest is 1e-12 m, an inertia 1e-23 kg m^2), and its products stay within a double,
#: where 1e-400 overflowed a traceback out of the renderer (its reciprocal is no float).
SMALLEST_VALUE = Fraction(1, 10**50)
#: The most significant digits a number may have: a measurement has a few, a double 17, an imported robot's
#: lengths and masses 12 decimal places (24 digits below 1e12 m or kg), its inertias 15. Thousands made the
#: equations' numbers longer than Python writes out (4300 digits): a traceback from the renderer, or from
#: reading the spec.
MAX_DIGITS = 30
_SHOWN = Context(prec=3, Emax=MAX_EMAX, Emin=MIN_EMIN)  # a size in a message: 1e+400, 1e-999 (no float holds)


def _size(number: Fraction | Decimal) -> str:
    """A number's size, to three digits, for a message."""
    if isinstance(number, Fraction):
        number = _SHOWN.divide(Decimal(number.numerator), Decimal(number.denominator))
    return format(_SHOWN.normalize(number), "g")


def _too_large(number: Fraction) -> str:
    """The problem with a value past LARGEST_VALUE."""
    return f"must be at most 1e50 in size (the equations' products would overflow), got {_size(number)}"


def _too_small(number: Fraction | Decimal) -> str:
    """The problem with a value other than 0 below SMALLEST_VALUE."""
    return f"must be 0 or at least 1e-50 in size (the equations' products would underflow), got {_size(number)}"


def exact_decimal(text: str) -> Fraction | str:
    """A decimal as written (0.425, -1.5e-3; the grammar is the caller's), exactly, or why no spec or option
    takes it: more than MAX_DIGITS significant digits, or a size below SMALLEST_VALUE other than 0. The upper
    bound is the caller's (LARGEST_VALUE, MAX_DEGREES, 1 for a cog). Read as a Decimal, which takes any number of
    digits, and built from the significant ones: Fraction's int() refuses 4300 digits (0.000...1 too)."""
    written = Decimal(text.strip())
    significant = "".join(map(str, written.as_tuple().digits)).strip("0")
    if len(significant) > MAX_DIGITS:
        return f"must have at most {MAX_DIGITS} significant digits (a double holds 17), got {len(significant)}"
    if not significant:
        return Fraction(0)
    first = written.adjusted()  # the power of ten of the first significant digit
    if first < -60:  # far below: not to be made a Fraction over 10**1000000 first
        return _too_small(written)
    number = Fraction(int(significant)) * Fraction(10) ** (first - len(significant) + 1)
    number = -number if written.is_signed() else number
    return _too_small(number) if abs(number) < SMALLEST_VALUE else number


def exact_fraction(text: str) -> Fraction | str | None:
    """p/q as written (in a spec, '1/4'; on a command line, 1/4), exactly; why not where p or q has more than
    MAX_DIGITS digits or it is smaller than SMALLEST_VALUE other than 0 (as exact_decimal); None where q is 0."""
    top, _, bottom = text.strip().partition("/")
    top = top.strip()
    numerator, denominator = top.lstrip("+-").lstrip("0"), bottom.strip().lstrip("0")
    if max(len(numerator), len(denominator)) > MAX_DIGITS:
        counts = f"{len(numerator)} and {len(denominator)}"
        return f"must have at most {MAX_DIGITS} digits above and below the / each, got {counts}"
    if not denominator:
        return None
    number = Fraction(int(numerator or "0"), int(denominator)) * (-1 if top.startswith("-") else 1)
    return _too_small(number) if number and abs(number) < SMALLEST_VALUE else number


#: An exponent of four digits or more: no length, mass or angle, and Fraction('1e-99999999') takes minutes.
LONG_EXPONENT = re.compile(r"[eE][-+]?0*[1-9][0-9]{3}")  # leading zeros aside: 1e0005 is 1e5
#: A number on a command line, and in a URDF as urdfdom reads one (what Fraction reads, but only ASCII digits
#: and no digit separators).
ASCII_DECIMAL = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
_OPTION_FRACTION = re.compile(r"[-+]?[0-9]+/[0-9]+")


def split_setting(item: str) -> tuple[str, Fraction | str | None] | None:
    """NAME=NUMBER as a command line gives it (export --set, identify --value): the name and its exact number
    (None where it is no number, a string where no value may be that number: see exact_number), or None where
    there is no '=' or no name before it."""
    name, equals, text = item.partition("=")
    if not equals or not name.strip():
        return None
    return name.strip(), exact_number(text)


def exact_number(text: str) -> Fraction | str | None:
    """A number given as text (--value, --set, --lock): an exact decimal or fraction (0.25, 1e-3, 1/4), a string
    saying why where no number may be what it is (too many digits, too small: exact_decimal), or None.
    Python's digit separators are not numbers here: Fraction('0_4') is 4, not what anyone typing it meant;
    nor are exponents beyond three digits, as in a spec."""
    text = text.strip()
    if LONG_EXPONENT.search(text):
        return None
    if _OPTION_FRACTION.fullmatch(text):
        return exact_fraction(text)
    return exact_decimal(text) if ASCII_DECIMAL.fullmatch(text) else None


class JointItem(NamedTuple):
    """One item of a command line's joint list: the joint as named (a name or a 1-based number), its angle
    in degrees where '=' gave one, and the item as written (for messages)."""

    key: str
    degrees: Fraction | None
    written: str


def joint_list(text: str, option: str, thing: str = "joint", angles: bool = True) -> tuple[list[JointItem], list[str]]:
    """'wrist_1=-90, 2' -> its items and the problems of those that cannot be read: the one reader of the
    lists import --lock, reduce --lock and reduce --massless (angles=False) take. Which keys name joints and
    what is given twice are the caller's, who knows the model."""
    written = [part.strip() for part in text.split(",") if part.strip()]
    if not written:
        return [], [f"{option} {text!r}: names no {thing} (leave {option} out for none)"]
    items, problems = [], []
    for item in written:
        key, equals, angle = (piece.strip() for piece in item.partition("="))
        degrees = exact_number(angle) if equals else None
        if not key:
            problems.append(f"{option} {item!r}: no {thing} is named before '='")
        elif equals and not angles:
            problems.append(f"{option} {item!r}: a {thing} has no angle")
        elif equals and degrees is None:
            problems.append(f"{option} {item!r}: the angle must be a number of degrees")
        elif isinstance(degrees, str):
            problems.append(f"{option} {item!r}: the angle {degrees}")
        elif degrees is not None and abs(degrees) > MAX_DEGREES:
            problems.append(f"{option} {item!r}: the angle must be within +-{MAX_DEGREES} degrees")
        else:
            items.append(JointItem(key, degrees, item))
    return items, problems


def value_rule(key: str, number: Fraction) -> str | None:
    """Why a value cannot be what it is (a negative mass or moment of inertia, or a size no double product
    survives), or None: for values:, and for numbers given on the command line (identify --value, export
    --set)."""
    if abs(number) > LARGEST_VALUE:
        return _too_large(number)
    kind = next((what for pattern, what in _NON_NEGATIVE if pattern.fullmatch(key)), None)
    return f"must not be negative ({kind}), got {_plain(number)}" if kind and number < 0 else None


def signed_degrees(degrees: Fraction) -> Fraction:
    """An angle as a reader writes it, in (-180, 180]: -90, not 270 (the engine holds them in [0, 360); a lock
    may be given as -200, which is 160)."""
    turn = degrees % 360
    return turn - 360 if turn > 180 else turn


def yaml_number(value: Fraction) -> str:
    """A number as YAML the spec reads back exactly: a decimal where it terminates, else p/q."""
    rest = value.denominator
    for prime in (2, 5):
        while rest % prime == 0:
            rest //= prime
    if rest != 1:
        return f"{value.numerator}/{value.denominator}"
    if value.denominator == 1:
        return str(value.numerator)
    digits = 1
    while (value * 10**digits).denominator != 1:
        digits += 1
    scaled = abs(value.numerator) * 10**digits // value.denominator
    whole, fraction = divmod(scaled, 10**digits)
    return f"{'-' if value < 0 else ''}{whole}.{str(fraction).rjust(digits, '0')}"


def _plain(number: Fraction) -> str:
    return str(number.numerator) if number.denominator == 1 else str(float(number))


def _values(node: Node, problems: _Problems) -> list[tuple[str, Fraction, Node]]:
    """values: {parameter name: number}; the names are checked against the chain once the links are known."""
    if not isinstance(node, MappingNode):
        problems.add(node, "values", f"must be a mapping of parameter names to numbers, got {_describe(node)}")
        return []
    found: list[tuple[str, Fraction, Node]] = []
    seen: set[str] = set()
    for key_node, value_node in node.value:
        if not (_is(key_node, "str") and _NAME.fullmatch(key_node.value)):
            problems.add(key_node, "values keys", f"must be parameter names, got {_describe(key_node)}")
            continue
        key = str(key_node.value)
        if key in seen:
            problems.add(key_node, f"values.{key}", "duplicate key")
            continue
        seen.add(key)
        number = _number(value_node)
        if isinstance(number, str):  # as value_rule's problems: where the name is
            problems.add(key_node, f"values.{key}", number)
            continue
        if number is None:
            problems.add(
                value_node, f"values.{key}", f"must be a number, got {_describe(value_node)}{_not_decimal(value_node)}"
            )
            continue
        if (rule := value_rule(key, number)) is not None:  # with the others: it needs no chain
            problems.add(key_node, f"values.{key}", rule)
            continue
        found.append((key, number, key_node))
    return found


def _reserved(name: str, source: str) -> str | None:
    """Why a name is reserved (regenerate writes these files beside the chains), or None.

    Every folder of specs gets a master document <folder>dynamics.tex (dynamics.tex at the top) and an
    index README.md; a chain of that name would be overwritten by them. Compared without case, since
    some file systems do not tell README.md from readme.md.
    """
    folder = Path(source).parent.name
    lowered = name.lower()
    if lowered == "readme":
        return f"{name!r} is reserved for the index of the folder (README.md); choose another name"
    if lowered in ("dynamics", f"{folder}dynamics".lower()):
        return f"{name!r} is reserved for the master document of the folder ({name}.tex); choose another name"
    return None


def name_problem(name: str, source: str = "") -> str | None:
    """Why a chain name cannot be one (too long, not a file stem, reserved), or None: the rule name: follows,
    for names given elsewhere (import --name) to be refused up front rather than rewritten."""
    if len(name) > MAX_NAME_LENGTH:
        return f"must be at most {MAX_NAME_LENGTH} characters, got {len(name)}"
    if not _STEM.fullmatch(name) or ".." in name:
        return f"must be {_STEM_RULE}, got {_quote(name)}"
    return _reserved(name, source)


def _expands_beyond(root: Node | None, limit: int) -> bool:
    """Whether the document, each alias counted where it is used, holds more than `limit` characters: a
    few lines of anchors can stand for gigabytes (a list of twenty thousand aliases to a long string), which
    the validation would then read and the cache key hash. Stops as soon as it knows."""
    size, stack = 0, [root] if root is not None else []
    while stack:
        node = stack.pop()
        if isinstance(node, MappingNode):
            stack += [part for pair in node.value for part in pair]
        elif isinstance(node, SequenceNode):
            stack += node.value
        size += len(node.value) if isinstance(node.value, str) else 1
        if size > limit:
            return True
    return False


def _parse(text: str, source: str) -> tuple[ChainSpec, _Pos]:
    """Parse and validate; also return where the name was given, for cross-file messages."""
    problems = _Problems(source)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        pos = (mark.line + 1, mark.column + 1) if mark is not None else None
        raise SpecError(_format(source, pos, "YAML syntax", _plain_yaml(exc))) from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        problem = f"the character U+{exc.character:04X} (a control character) is not allowed in a spec; delete it"
        raise SpecError(_format(source, (line, col), "YAML syntax", problem)) from None

    if _expands_beyond(root, MAX_SPEC_BYTES):
        problem = f"anchors and aliases (&a, *a) repeat it to more than {MAX_SPEC_BYTES >> 20} MiB; write it out"
        raise SpecError(_format(source, None, "YAML syntax", problem))
    top_rule = f"must be a mapping with keys {', '.join(TOP_KEYS)}"
    if root is None:
        raise SpecError(_format(source, None, "top level", f"{top_rule}, got an empty document"))
    if not isinstance(root, MappingNode):
        raise SpecError(_format(source, _pos(root), "top level", f"{top_rule}, got {_describe(root)}"))

    _tag_problems(root, problems)
    entries = _entries(root, "", TOP_KEYS, problems)

    name: str | None = None
    name_node = entries.get("name")
    if name_node is None:
        problems.add(root, "name", f"missing (must be {_STEM_RULE})")
    elif _is(name_node, "str") and len(name_node.value) > MAX_NAME_LENGTH:
        problems.add(name_node, "name", f"must be at most {MAX_NAME_LENGTH} characters, got {len(name_node.value)}")
    elif _is(name_node, "str") and _STEM.fullmatch(name_node.value) and ".." not in name_node.value:
        name = str(name_node.value)
        reserved = _reserved(name, source)
        if reserved:
            problems.add(name_node, "name", reserved)
            name = None
    else:
        problems.add(name_node, "name", f"must be {_STEM_RULE}, got {_describe(name_node)}")

    title: str | None = None
    if "title" in entries:
        title_node = entries["title"]
        if _is(title_node, "str") and len(title_node.value) > MAX_TEXT_LENGTH:
            problem = f"must be at most {MAX_TEXT_LENGTH} characters, got {len(title_node.value)}"
            problems.add(title_node, "title", problem)
        elif _is(title_node, "str") and "\\" in title_node.value:  # Org has no escape for it: \word is a command
            problems.add(title_node, "title", "must not contain a backslash (Org and LaTeX read \\word as a command)")
        elif _is(title_node, "str") and (odd := next((c for c in title_node.value if not c.isprintable()), None)):
            problem = f"must be one line of printable text, got {odd!r} (U+{ord(odd):04X})"  # a heading, a header field
            problems.add(title_node, "title", problem)
        elif _is(title_node, "str") and (problem := _untypeset(title_node.value)):
            problems.add(title_node, "title", problem)
        elif _is(title_node, "str") and title_node.value:
            title = str(title_node.value)
        else:
            problems.add(title_node, "title", f"must be a non-empty string, got {_describe(title_node)}")

    cog: Fraction | str = Fraction(0)
    if "cog" in entries:
        cog_node = entries["cog"]
        if _is(cog_node, "str") and cog_node.value == "vector":
            cog = "vector"
        else:
            cog = _cog(cog_node, "cog", problems, f"{_COG_RULE}, or vector (xcog_i, ycog_i, zcog_i)") or Fraction(0)

    inertia: int | str = 0
    if "inertia" in entries:
        inertia_node = entries["inertia"]
        given = _int(inertia_node)
        if given is not None and given in (0, 1):
            inertia = given
        elif _is(inertia_node, "str") and inertia_node.value == "full":
            inertia = "full"
        else:
            problems.add(inertia_node, "inertia", f"must be {_INERTIA_RULE}, got {_describe(inertia_node)}")

    armature = 0
    if "armature" in entries:
        armature_node = entries["armature"]
        given = _int(armature_node)
        if given is not None and given in (0, 1):
            armature = given
        else:
            problems.add(armature_node, "armature", f"must be {_ARMATURE_RULE}, got {_describe(armature_node)}")

    gravity = "all"
    if "gravity" in entries:
        gravity = _choice(entries["gravity"], "gravity", GRAVITY_CHOICES, problems) or "all"

    meta = _meta(entries["meta"], problems) if "meta" in entries else Meta()
    links = _links(root, entries.get("links"), cog, problems)
    values = _values(entries["values"], problems) if "values" in entries else []

    if problems.items:
        raise SpecError("\n".join(problems.lines()))
    assert name is not None  # no problems means a name was found
    if title is None:
        title = " ".join(link.relation for link in links if link.relation) or name
    spec = ChainSpec(
        name=name,
        title=title,
        links=links,
        cog=cog,
        inertia=inertia,
        gravity=gravity,
        meta=meta,
        source=source,
        armature=armature,
    )
    _check_own_names(spec, problems)
    _check_corrections(spec, problems)
    if problems.items:
        raise SpecError("\n".join(problems.lines()))
    if values:
        known = parameter_names(spec)
        for key, _, key_node in values:
            if key not in known:
                problems.add(
                    key_node,
                    f"values.{key}",
                    f"not a parameter of this chain (its parameters: {', '.join(known)}){_suggest(key, known)}",
                )
        _check_tensors(spec, values, problems)
        if problems.items:
            raise SpecError("\n".join(problems.lines()))
        spec = replace(spec, values=tuple((key, number) for key, number, _ in values))
    return spec, _pos(name_node)


def _own_parameters(spec: ChainSpec) -> set[str]:
    """The names of chaindyn's own spelling (OWN_SPELLING) that are the parameters they are named for in this
    chain: every link's length, the inertias its inertia: has, and a link's offset and COG where the link
    itself has them in their place (its offset d_i, its COG Lcog<i> or x, y, z as xcog<i>, ycog<i>, zcog<i>)."""
    own = {f"L_{link.index}" for link in spec.links}
    own |= {f"I{axis}{link.index}" for link in spec.links for axis in spec.inertia_axes}
    for link in spec.links:
        i = link.index
        if link.offset == f"d_{i}":
            own.add(link.offset)
        if link.cog_vector is None and link.cog == 0:
            own.add(f"Lcog{i}")
        elif link.cog_vector is not None:
            first, *_ = link.cog_vector
            own |= {f"Lcog{i}"} & {first}
            own |= {f"{a}cog{i}" for a, q in zip("xyz", link.cog_vector, strict=True) if q == f"{a}cog{i}"}
    return own


#: What a name of chaindyn's own spelling stands for in the documents' legend, and where the chain must have it.
_OWN_MEANING: tuple[tuple[re.Pattern[str], str, str], ...] = (
    (re.compile(r"L_(\d+)"), "the length of link {0}", ""),
    (re.compile(r"d_(\d+)"), "the offset of joint {0}", "links[{0}].offset is not d_{0}"),
    (
        re.compile(r"Lcog(\d+)"),
        "the distance of the COG of link {0} from its joint",
        "link {0}'s COG is not Lcog{0} along its x axis",
    ),
    (
        re.compile(r"([xyz])cog(\d+)"),
        "the {0} coordinate of the COG of link {1}",
        "it is not the {0} of links[{1}].cog",
    ),
    (re.compile(r"I(xx|yy|zz)(\d+)"), "a moment of inertia of link {1}", "inertia: {inertia} has no I{0}{1}"),
    (re.compile(r"I(xy|xz|yz)(\d+)"), "a product of inertia of link {1}", "inertia: {inertia} has no I{0}{1}"),
)


def _check_own_names(spec: ChainSpec, problems: _Problems) -> None:
    """Refuse a parameter the spec names in chaindyn's own spelling (L_9, d_5, xcog8, Izz9) that is not that
    parameter of this chain: the documents' legend describes a symbol by its name (xcog8 as the COG of link 8),
    and the name, in this chain, is no such thing."""
    own = _own_parameters(spec)
    for node, path, name in problems.named:
        if not OWN_SPELLING.fullmatch(name) or name in own:
            continue
        pattern, meaning, where = next(entry for entry in _OWN_MEANING if entry[0].fullmatch(name))
        groups = pattern.fullmatch(name).groups()  # type: ignore[union-attr]
        link, n = groups[-1], spec.numlinks
        leading = len(link) > 1 and link.startswith("0")
        known = not leading and len(link) <= len(str(n)) and 1 <= int(link) <= n  # no int() of 5000 digits
        if leading:
            why = "a link's number has no leading zeros"
        else:
            why = where.format(*groups, inertia=spec.inertia) if known else f"its links are 1..{n}"
        problem = f"{_quote(name)} is chaindyn's name of {_few_digits(meaning.format(*groups))}, not so in this "
        problem += f"chain ({why}); "
        problems.add(node, path, problem + "choose another name")


#: The entry a correction note starts with: M(i,j), C(i,j), B(i,j) or G_x(i), G_y(i), G_z(i).
_ENTRY = re.compile(r"(?:([MCB])\((\d+),\s*(\d+)\)|G_([xyz])\((\d+)\))(?![\w(])")
_ENTRY_RULE = "must start with the entry it corrects, M(i,j), C(i,j), B(i,j) or G_x(i) as published (B(1,2), ...)"


def _check_corrections(spec: ChainSpec, problems: _Problems) -> None:
    """Each note of meta.corrections names an entry of this chain's published matrices, within their shapes:
    the document says that entry differs from the published one and that ours agrees with Pinocchio, which
    of an entry the chain does not have (B of one link, B(7,9) of two) is false."""
    n = spec.numlinks
    shapes = {"M": (n, n), "C": (n, n), "B": (n, n * (n - 1) // 2)}
    for node, path, note in problems.notes:
        match = _ENTRY.match(note)
        if match is None:
            problems.add(node, path, f"{_ENTRY_RULE}, got {_quote(note)}")
            continue
        matrix, row, column, axis, gravity_row = match.groups()
        if axis is not None:
            name, shape, place = f"G_{axis}", (n, 1), (int(gravity_row), 1)
            if axis not in spec.gravity_axes:
                problems.add(node, path, f"{match.group(0)}: G_{axis} is not published (gravity: {spec.gravity})")
                continue
        else:
            name, shape, place = matrix, shapes[matrix], (int(row), int(column))
        if shape[1] == 0:
            problems.add(node, path, f"{match.group(0)}: a chain of one link has no B (no products of two rates)")
        elif not (1 <= place[0] <= shape[0] and 1 <= place[1] <= shape[1]):
            size = f"{shape[0]} x {shape[1]}" if axis is None else f"{shape[0]} x 1"
            problems.add(node, path, f"{match.group(0)}: no entry of {name}, which is {size} in this chain")


def _check_tensors(spec: ChainSpec, values: list[tuple[str, Fraction, Node]], problems: _Problems) -> None:
    """Refuse a full inertia whose six entries values: all gives and that no body has (not positive
    semi-definite), as import refuses such a URDF; with an entry left a parameter nothing can be said yet
    (export --urdf checks the tensor it writes)."""
    if spec.inertia != "full":
        return
    from chaindyn_cli.model.inertia import inertia_fault

    given = {key: (number, node) for key, number, node in values}
    for link in spec.links:
        names = [f"I{axis}{link.index}" for axis in INERTIA_AXES]
        if not all(name in given for name in names):
            continue
        xx, xy, xz, yy, yz, zz = (given[name][0] for name in names)
        problem, _ = inertia_fault(((xx, xy, xz), (xy, yy, yz), (xz, yz, zz)))
        if problem is not None:
            first = min((given[name][1] for name in names), key=lambda node: _pos(node) or (0, 0))
            problems.add(first, "values", f"link {link.index} ({', '.join(names)}): {problem}")


# PyYAML's wording -> what went wrong in the user's terms: (what the parser was reading, its problem) as
# patterns, and the plain message; {at} is where that construct began, groups fill {0}, {1}, ...
_YAML_WORDS: tuple[tuple[str, str, str], ...] = (
    (
        "",
        r"mapping values are not allowed here",
        "a ': ' inside a value starts a mapping; put quotes around the value, or start the key on a new line",
    ),
    (
        "while parsing a flow sequence",
        r"expected ',' or '\]', but got",
        "the list opened with '[' at {at} is not closed: a ',' or ']' is missing before this",
    ),
    (
        "while parsing a flow mapping",
        r"expected ',' or '\}', but got",
        "the mapping opened with '{{' at {at} is not closed: a ',' or '}}' is missing before this",
    ),
    (
        "while parsing a block (?:mapping|collection)",
        r"expected <block end>, but found '([\]}])'",
        "this '{0}' closes no list or mapping (the block it is in starts at {at})",
    ),
    (
        "while parsing a block (?:mapping|collection)",
        r"expected <block end>",
        "this line is indented differently from the entries of the block that starts at {at}; "
        "indent the keys of one mapping (and the '-' of one list) by the same number of spaces",
    ),
    ("", r"found character '\\t' that cannot start any token", "a tab character; YAML indents with spaces only"),
    ("", r"found character '(.)' that cannot start any token", "a value cannot begin with {0!r}; put quotes around it"),
    (
        "expected a single document in the stream",
        r"but found another document",
        "a second document (after '---') follows the one that starts at {at}; a spec file holds one document",
    ),
    ("", r"found undefined alias '(.*)'", "'*{0}' refers to an anchor '&{0}' that is not defined before it"),
    (
        "found duplicate anchor '(.*)'",
        r"second occurrence",
        "the anchor '&{0}' is defined a second time (first at {at})",
    ),
    (
        "while scanning a quoted scalar",
        r"found unexpected end of stream",
        "the quoted text at {at} has no closing quote",
    ),
    (
        "while scanning a double-quoted scalar",
        r"found unknown escape character '(.*)'",
        "'\\{0}' is not an escape YAML knows inside double quotes; write '\\\\' for a backslash or use single quotes",
    ),
    ("while scanning a simple key", r"could not find expected ':'", "the key at {at} has no ':' after it"),
    (
        "",
        r"sequence entries are not allowed here",
        "a '- ' list entry cannot follow a key on the same line; start the list on the next line, indented",
    ),
    (
        "while scanning an alias",
        r"",
        "a '*' must be followed by the name of an anchor (or put quotes around the value)",
    ),
)


def _plain_yaml(exc: yaml.MarkedYAMLError) -> str:
    """PyYAML's error in plain words; its own wording (with where it began) when no rule knows it."""
    at = f"{exc.context_mark.line + 1}:{exc.context_mark.column + 1}" if exc.context_mark is not None else "?"
    for context, problem, message in _YAML_WORDS:
        in_context = re.match(context, exc.context or "")
        in_problem = re.match(problem, exc.problem or "")
        if in_context and in_problem:
            return message.format(*in_context.groups(), *in_problem.groups(), at=at)
    problem = exc.problem or exc.context or "cannot be parsed"
    if exc.context and exc.problem and exc.context_mark is not None:
        problem += f" ({exc.context} at {at})"
    return f"not valid YAML: {problem}"


def _parse_guarded(text: str, source: str) -> tuple[ChainSpec, _Pos]:
    """_parse with a last line of defence: whatever goes wrong, the user sees one SpecError, not a traceback."""
    try:
        return _parse(text, source)
    except SpecError:
        raise
    except RecursionError:
        raise SpecError(_format(source, None, "YAML syntax", "nested too deeply to read")) from None
    except Exception as exc:  # the promise: no traceback ever reaches the user
        raise SpecError(f"{source}: cannot read spec: {type(exc).__name__}: {exc}") from exc


def _read(path: str | Path, data: bytes | None = None) -> str:
    """The file's text (from `data`, its bytes, where they are read already); any OS or decoding failure, or a
    file far too big to be a spec, is a SpecError naming it."""
    why = "a spec is a few lines"
    try:
        raw = read_bytes(path, MAX_SPEC_BYTES, why) if data is None else within(data, MAX_SPEC_BYTES, why)
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: cannot read spec file: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise SpecError(f"{path}: cannot read spec file: {exc.strerror or exc}") from None


def at_name(source: str, problem: str) -> str:
    """A problem with a spec's name as a line of the spec's own messages (file:line:column: name: problem),
    its place read again from the file; the file alone where it cannot be read or holds no spec."""
    given = stdin_bytes() if source == STDIN_NAME else None  # standard input cannot be read again
    try:
        _, position = _parse_guarded(_read(source, given), source)
    except SpecError:
        position = None
    return _format(source, position, "name", problem)


def parse_spec(text: str, source: str) -> ChainSpec:
    """Validate spec text; source names it in messages (usually the file path)."""
    return _parse_guarded(text, source)[0]


def load_spec(path: str | Path, data: bytes | None = None) -> ChainSpec:
    """Read and validate one spec file (UTF-8); `data`: its bytes, where they are read already (a pipe, read
    once to see whether it holds a spec or a URDF)."""
    return parse_spec(_read(path, data), str(path))


def load_specs(paths: Iterable[str | Path]) -> tuple[ChainSpec, ...]:
    """Load several specs, reporting the problems of all files in one error.

    Names must be unique because they are the stems of the output files: two specs with one name would
    overwrite each other's documents.
    """
    specs: list[ChainSpec] = []
    lines: list[str] = []
    first: dict[str, ChainSpec] = {}
    seen: dict[Path, str | Path] = {}
    for path in paths:
        try:  # standard input (-) as itself: no file of the current folder
            resolved = path if isinstance(path, StdinPath) else Path(path).resolve()
        except (OSError, RuntimeError):  # a loop of links (RuntimeError before Python 3.13): _read names it
            resolved = Path(path).absolute()
        if resolved in seen:
            lines.append(f"{path}: the same file as {seen[resolved]}, given before (give each spec once)")
            continue
        seen[resolved] = path
        try:
            spec, name_pos = _parse_guarded(_read(path), str(path))
        except SpecError as exc:
            lines.append(str(exc))
            continue
        if spec.name in first:
            earlier = first[spec.name].source
            problem = (
                f"{spec.name!r} is already the name of {earlier}; names must be unique (they are output file stems)"
            )
            lines.append(_format(str(path), name_pos, "name", problem))
            continue
        first[spec.name] = spec
        specs.append(spec)
    if lines:
        raise SpecError("\n".join(lines))
    return tuple(specs)


def _spec_files(base: Path) -> list[Path]:
    """The spec files below base, into linked folders too (a group shared from elsewhere; Path.glob does not
    follow them and dropped them without a word), but not round a link to a folder above it."""
    found: list[Path] = []
    above: dict[str, frozenset[str]] = {str(base): frozenset({os.path.realpath(base)})}
    for folder, subfolders, files in os.walk(base, followlinks=True):
        ancestors = above.pop(folder, frozenset())
        kept = []
        for name in subfolders:
            real = os.path.realpath(os.path.join(folder, name))
            if not name.startswith(".") and real not in ancestors:
                above[os.path.join(folder, name)] = ancestors | {real}
                kept.append(name)
        subfolders[:] = kept
        found += [
            Path(folder, name) for name in files if not name.startswith(".") and Path(name).suffix in SPEC_SUFFIXES
        ]
    return found


def master_name(group: str) -> str:
    """The file name of a group's master document: <folder>dynamics.tex, dynamics.tex for the top folder."""
    return f"{Path(group).name}dynamics.tex" if group not in (".", "") else "dynamics.tex"


def is_master(relative: str) -> bool:
    """Whether a path of the set (relative to its output folder, / separated) is its folder's master; a chain
    named armdynamics has a file armdynamics.tex that is none."""
    folder, _, name = relative.rpartition("/")
    return name == master_name(folder or ".")


def find_specs(folder: str | Path) -> list[Path]:
    """Every ``*.yaml`` and ``*.yml`` below a folder, sorted so runs and outputs are reproducible; hidden ones
    (a name or folder starting with '.') left out: Emacs' lock file ``.#arm.yaml``, a link to nothing while
    arm.yaml is open, is no spec."""
    base = Path(folder)
    if not base.exists():
        raise SpecError(f"{folder}: spec folder not found")
    if not base.is_dir():
        raise SpecError(f"{folder}: not a folder")
    found = sorted(_spec_files(base))
    broken = [path for path in found if not path.is_file()]  # a dangling link, a FIFO: not to be skipped quietly
    if broken:
        what = lambda path: "it is a link to nothing" if path.is_symlink() else "not a regular file"
        raise SpecError("\n".join(f"{path}: cannot read: {what(path)}" for path in broken))
    return found
