"""Real robots in and out: URDF files read into chain specs, and chain specs written as URDF.

Reading (``import_urdf``). The URDF's revolute and continuous joints from the root to the tip (or the named
ones) become the chain's joints; every other joint is locked at zero and the bodies it carries are merged
into the body of the nearest moving joint above them (mass, COG and inertia combined by the parallel-axis
theorem). One of them may move on the base (a spec's link 1 alone sits there): other limbs are imported one
at a time. The spec's theta_i are the URDF joint positions (same zero, same sign), and its gravity vectors lie
along the URDF root frame's axes, so equations and URDF compare directly.

The engine is exact because every rotation between link frames is a signed permutation. That holds when
every moving joint's axis, in the zero configuration, lies along an axis of the root frame: the axes are then
parallel or perpendicular to each other and to gravity's. Frame i takes the joint's axis as its z axis (or
the opposite one, with ``axis: -1``) and, where it can, its x axis along the common normal to the next joint,
so that the family's words fit: ``relation``, the link length ``L_i``, the offset ``d_i`` along the joint's
own axis, and ``at`` only where a joint is off its parent's link line. Angles in the file within a tolerance
of a multiple of 90 degrees are read as that multiple (files write pi/2 as 1.5708); any other angle is used
as it is, in floating point, for the numbers it produces, and an axis that then does not lie along a root
axis is an error naming the joint and the angle between its axis and its parent's.

We read URDF with the standard library's XML parser (expat) rather than a URDF package: urdf-parser-py on
PyPI (0.0.4) fails on Python >= 3.10, yourdfpy brings trimesh and about 35 packages (375 MB) for meshes we
never read, and Pinocchio's parser merges bodies in floating point itself, which would make the tests'
comparison with Pinocchio no longer independent. Reading the text ourselves keeps every number exactly as
written (0.425 is 17/40).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from xml.parsers import expat

from chaindyn_cli.errors import ChaindynError, SpecError
from chaindyn_cli.model.code_names import CODE_FORMATS, code_name_problem
from chaindyn_cli.model.inertia import ROUND_OFF_INERTIA, inertia_fault
from chaindyn_cli.model.inputs import MIB, read_bytes
from chaindyn_cli.model.spec import (
    ASCII_DECIMAL,
    LONG_EXPONENT,
    MAX_LINKS,
    MAX_META_LENGTH,
    ChainSpec,
    name_problem,
    parse_spec,
    signed_degrees,
    untypesettable,
    xml_char,
    yaml_number,
)

Number = Fraction | float
Vec = tuple[Number, Number, Number]
Mat = tuple[Vec, Vec, Vec]

MOVING_TYPES = ("revolute", "continuous")
TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
DEFAULT_TOLERANCE = 1e-4  # radians: 1.5708 for pi/2 is 3.7e-6 off
MAX_URDF_BYTES = 256 * MIB  # example-robot-data's largest (TIAGo dual) is 0.2 MiB; meshes are other files
URDF_SIZE_REASON = "robot descriptions are a few MiB at most"
#: Radians within which an angle is the file writing pi/2 to its last digit (1.57079632679), not rounding it:
#: read as meant whatever --tolerance says (even 0), and not counted as snapped.
WRITTEN_EXACTLY = 1e-9
#: decimal places kept of lengths (metres) and masses (kilograms): a picometre and a nanogram, below which
#: what a file or a float rotation leaves where a zero belongs (1.249e-15 in an xyz) is dropped
DIGITS = 12
#: significant digits kept of an inertia tensor's entries, counted from its largest entry: a small body's
#: moments (1e-9 kg m^2, an SO-101 link's products) are all digits, not a decimal place or two of DIGITS
INERTIA_DIGITS = 15
#: The largest magnitude of a number in a URDF (metres, kilograms, kg m^2): a trillion metres is beyond the
#: solar system and no robot weighs a trillion kilograms, so a bigger number is a typo or a fuzzer's; and
#: below it, the products the merge and the frames form (inertia times length squared, ...) stay far inside
#: a float's range (1e308), where 1e300 overflowed.
MAX_MAGNITUDE = 1e12
#: A number as urdfdom (Pinocchio's parser) reads one, through a C++ stream in the classic locale: ASCII
#: digits, an optional sign, point and exponent (0.15, -.5e1, 5.). Python's Fraction and float read more that
#: urdfdom refuses ("Inertial: mass [1_5] is not a float"): 1_5 (15), Arabic-Indic digits, 3/10, inf, nan.
URDF_NUMBER = ASCII_DECIMAL
#: What a message on a number urdfdom refuses says a number is
URDF_NUMBER_WORDS = "a number as urdfdom reads one (ASCII digits, an optional sign, point and exponent: -1.5e-3)"

#: The largest angle in an rpy= (radians): beyond it a float no longer tells one quarter turn from the next
#: (1e16 rad has a spacing of 2 rad), so such an angle would be snapped to an arbitrary multiple of 90 deg.
MAX_ANGLE = 1e6


#: (cos, sin) of k quarter turns, k = 0..3: exact, for angles a file (or a --lock) gives as right angles
QUARTER_TURNS: tuple[tuple[Fraction, Fraction], ...] = (
    (Fraction(1), Fraction(0)),
    (Fraction(0), Fraction(1)),
    (Fraction(-1), Fraction(0)),
    (Fraction(0), Fraction(-1)),
)


class UrdfError(ChaindynError):
    """A URDF file that cannot be read, or a robot chaindyn cannot model exactly; names file and place."""


# ---------------------------------------------------------------------------------------------------
# Reading the file
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Inertial:
    mass: Fraction
    origin: tuple[Vec, Mat]  # the COG's frame in the link frame
    inertia: Mat  # about the COG, in the COG's frame
    line: int = 0  # of its <inertia>, for messages about the tensor
    written: Mat | None = None  # the COG frame's rotation by the file's angles as written, where rpy snapped them


@dataclass(frozen=True)
class Link:
    name: str
    inertial: Inertial | None
    line: int


@dataclass(frozen=True)
class Mimic:
    """<mimic joint= multiplier= offset=>: this joint's position is multiplier x the other's + offset (rad)."""

    joint: str
    multiplier: Fraction
    offset: Fraction


@dataclass(frozen=True)
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: tuple[Vec, Mat]  # the child link's frame in the parent link's frame
    axis: Vec
    mimic: Mimic | None
    line: int
    limits: tuple[float, float] | None = None  # a revolute joint's <limit lower= upper=> in radians
    limitless: bool = False  # a revolute joint with no <limit> at all, which urdfdom refuses
    written: Mat | None = None  # origin's rotation by the file's angles as written, where rpy snapped them


@dataclass(frozen=True)
class Urdf:
    name: str
    source: str
    links: dict[str, Link]
    joints: dict[str, Joint]  # in file order
    root: str
    snapped: tuple[tuple[str, float], ...] = ()  # (where, how far an angle was from its multiple of 90 deg)
    line: int = 1  # of the <robot> element, for messages about the robot's name
    rounded: tuple[str, ...] = ()  # moments of inertia a round-off below zero, read as 0 ("link 'a' ixx=-5e-20")
    unreadable: tuple[str, ...] = ()  # file:line: numbers urdfdom cannot read for their white space (_Reader.spacing)
    _children: dict[str, list[Joint]] = field(default_factory=dict, init=False, repr=False, compare=False)
    _parent: dict[str, Joint] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Index the joints by link once: a scan per call made a 5000-link chain's walks quadratic."""
        for joint in self.joints.values():
            self._children.setdefault(joint.parent, []).append(joint)
            self._parent.setdefault(joint.child, joint)

    def children(self, link: str) -> list[Joint]:
        return list(self._children.get(link, ()))

    def joint_to(self, link: str) -> Joint | None:
        return self._parent.get(link)


#: A namespace that is xacro's: ros.org/wiki/xacro with or without www (the two the ROS wiki has used), or
#: wiki.ros.org/xacro; xacro itself treats any URI ending in "xacro" so.
XACRO_NAMESPACE = re.compile(r"xacro/?$")


#: xacro's substitution args, $(arg x), $(find pkg), $(eval ...), $(env X), $(optenv X), $(dirname), ...: xacro
#: reads any $( as one (its lexer's EXTENSION, "$(" up to ")"); the group is the command's name.
XACRO_SUBSTITUTION = re.compile(r"\$\(\s*([^\s)]*)")


def _parse_xml(data: bytes, source: str) -> tuple[ET.Element, dict[int, int]]:
    """The element tree, and the line of every element (by id), for messages that point into the file.

    A xacro file not run through xacro (its macros, properties, ${...} expressions and $(arg ...) substitutions
    still there) is refused: read as URDF it would be a partial robot, the links its macros make missing, with
    no word, or a $(arg x) reported as no number. The robot element's xmlns:xacro declaration alone is no sign
    of it (xacro's output keeps it)."""
    parser = expat.ParserCreate()
    builder = ET.TreeBuilder()
    lines: dict[int, int] = {}
    prefixes = {"xacro"}  # the prefix every xacro file uses, declared or not; and any bound to xacro's URI
    xacro: list[tuple[int, str]] = []  # (line, what) of every xacro element, attribute or expression

    def start(tag: str, attrs: dict[str, str]) -> None:
        line = parser.CurrentLineNumber
        lines[id(builder.start(tag, attrs))] = line
        for key, value in attrs.items():
            if key.startswith("xmlns:") and XACRO_NAMESPACE.search(value):
                prefixes.add(key.removeprefix("xmlns:"))
        if ":" in tag and tag.partition(":")[0] in prefixes:
            xacro.append((line, f"<{tag}> is a xacro element"))
        for key, value in attrs.items():
            if ":" in key and key.partition(":")[0] in prefixes:
                xacro.append((line, f"<{tag} {key}=...> is a xacro attribute"))
            elif "${" in value:
                xacro.append((line, f"<{tag} {key}={_shorten(value)!r}> holds a xacro expression"))
            elif substitution := XACRO_SUBSTITUTION.search(value):
                what = f"$({substitution[1]} ...)" if substitution[1] else "$(...)"
                xacro.append((line, f"<{tag} {key}={_shorten(value)!r}> holds a xacro substitution {what}"))

    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        problem = expat.ErrorString(exc.code)
        raise UrdfError(f"{source}:{exc.lineno}:{exc.offset + 1}: not well-formed XML: {problem}") from None
    if xacro:  # one cause, one line: what else is wrong with the file is its macros not expanded
        line, what = xacro[0]
        more = f" (the first of {len(xacro)} in the file)" if len(xacro) > 1 else ""
        raise UrdfError(
            f"{source}:{line}: {what}{more}: this is a xacro file, not yet URDF; run xacro first, e.g."
            f" chaindyn import <(xacro {Path(source).name})"
        )
    return builder.close(), lines


class _Reader:
    def __init__(self, source: str, tolerance: float) -> None:
        self.source = source
        self.tolerance = tolerance
        self.lines: dict[int, int] = {}
        self.problems: list[str] = []
        self.snapped: list[tuple[str, float]] = []
        self.rounded: list[str] = []
        self.unreadable: list[str] = []  # file:line: numbers urdfdom cannot read for their white space

    def line(self, element: ET.Element) -> int:
        return self.lines.get(id(element), 0)

    def fail_at(self, line: int, problem: str) -> None:
        self.problems.append(f"{self.source}:{line}: {problem}")

    def fail(self, element: ET.Element | None, problem: str) -> None:
        where = f"{self.source}:{self.line(element)}" if element is not None else self.source
        self.problems.append(f"{where}: {problem}")

    def numbers(self, element: ET.Element, attribute: str, count: int, default: str | None) -> tuple[Fraction, ...]:
        text = element.get(attribute, default)
        if text is None:
            self.fail(element, f"<{element.tag}> needs {attribute}=")
            return (Fraction(0),) * count
        parts = text.split()
        self.spacing(element, attribute, text, count)
        if long := next((part for part in parts if LONG_EXPONENT.search(part)), None):
            self.fail(element, f"<{element.tag} {attribute}={text!r}>: {long} has an exponent beyond 999")
            return (Fraction(0),) * count
        if len(parts) != count:
            self.fail(
                element, f"<{element.tag} {attribute}={text!r}>: expected {count} number{'s' if count > 1 else ''}"
            )
            return (Fraction(0),) * count
        if self.not_numbers(element, attribute, text, parts):
            return (Fraction(0),) * count
        values = tuple(Fraction(part) for part in parts)
        angle = attribute == "rpy"
        huge = [part for part, value in zip(parts, values) if abs(value) > (MAX_ANGLE if angle else MAX_MAGNITUDE)]
        if huge:
            what = "an angle beyond +-1e6 rad" if angle else "beyond +-1e12 (no robot's length, mass or inertia is)"
            self.fail(element, f"<{element.tag} {attribute}={text!r}>: {huge[0]} is {what}")
            return (Fraction(0),) * count
        return values

    def spacing(self, element: ET.Element, attribute: str, text: str, count: int) -> None:
        """urdfdom reads a number up to the end of its text, so white space after one (mass value="1 ") fails,
        and splits vectors at spaces alone, so a tab or line break (&#9;, &#10;) fails: it refuses the element
        (Pinocchio then builds the link without its <inertial>, mass 0), where we read the numbers. Noted, for
        a warning of the import."""
        breaks = count > 1 and any(character in text for character in "\t\n\r\f\v")
        if (count == 1 and text != text.rstrip()) or breaks:
            why = "a tab or line break between numbers" if breaks else "white space after the number"
            self.unreadable.append(
                f"{self.source}:{self.line(element)}: <{element.tag} {attribute}={text!r}>: urdfdom (ROS, Pinocchio)"
                f" cannot read it ({why}), so they do not load this file as chaindyn does; imported as written"
            )

    def not_numbers(self, element: ET.Element, attribute: str, text: str, parts: Sequence[str]) -> bool:
        """Whether a part is no number as urdfdom reads one (URDF_NUMBER), reported naming the first: read by
        Fraction or float, 1_5 was 15 and 3/10 three tenths, where Pinocchio refuses the file."""
        bad = next((part for part in parts if not URDF_NUMBER.fullmatch(part)), None)
        if bad is not None:
            self.fail(element, f"<{element.tag} {attribute}={text!r}>: {bad!r} is not {URDF_NUMBER_WORDS}")
        return bad is not None

    def origin(self, parent: ET.Element, where: str) -> tuple[tuple[Vec, Mat], Mat | None]:
        """The origin (xyz, rotation with angles near a quarter turn read as it), and the rotation by the
        angles as written where that differs (None where it does not)."""
        element = parent.find("origin")
        if element is None:
            return ((Fraction(0), Fraction(0), Fraction(0)), _identity()), None
        xyz = self.numbers(element, "xyz", 3, "0 0 0")
        rpy = self.numbers(element, "rpy", 3, "0 0 0")
        snapped = len(self.snapped)
        rotation = self.rpy(rpy, f"{where} rpy")
        if len(self.snapped) == snapped:  # every angle as written: no other rotation to keep
            return ((xyz[0], xyz[1], xyz[2]), rotation), None
        written = _rpy_matrix([_cos_sin(float(angle), WRITTEN_EXACTLY) for angle in rpy])
        return ((xyz[0], xyz[1], xyz[2]), rotation), written

    def rpy(self, rpy: Sequence[Fraction], where: str) -> Mat:
        """Rz(yaw) Ry(pitch) Rx(roll), exact for angles within the tolerance of a multiple of 90 degrees."""
        return _rpy_matrix([self.cos_sin(float(angle), where) for angle in rpy])

    def cos_sin(self, angle: float, where: str) -> tuple[Number, Number]:
        quarter = round(angle / (math.pi / 2))
        error = abs(angle - quarter * math.pi / 2)
        if WRITTEN_EXACTLY < error <= self.tolerance:
            self.snapped.append((where, error))
        return _cos_sin(angle, self.tolerance)


def _cos_sin(angle: float, tolerance: float) -> tuple[Number, Number]:
    """cos and sin of an angle: exact for one within tolerance (radians) of a multiple of 90 degrees."""
    quarter = round(angle / (math.pi / 2))
    if abs(angle - quarter * math.pi / 2) <= tolerance:
        return QUARTER_TURNS[quarter % 4]
    return math.cos(angle), math.sin(angle)


def _rpy_matrix(cs: Sequence[tuple[Number, Number]]) -> Mat:
    """Rz(yaw) Ry(pitch) Rx(roll) from the (cos, sin) of roll, pitch and yaw."""
    (cr, sr), (cp, sp_), (cy, sy) = cs
    rx = ((1, 0, 0), (0, cr, -sr), (0, sr, cr))
    ry = ((cp, 0, sp_), (0, 1, 0), (-sp_, 0, cp))
    rz = ((cy, -sy, 0), (sy, cy, 0), (0, 0, 1))
    return matmul(rz, matmul(ry, rx))  # type: ignore[arg-type]


def read_urdf(path: str | Path, tolerance: float = DEFAULT_TOLERANCE, data: bytes | None = None) -> Urdf:
    """Parse a URDF file; every problem is reported at once, each with the file and line. `data`: the file's
    bytes, already read (a pipe, read once to see what it holds, cannot be read again)."""
    source = str(path)
    if math.isnan(tolerance) or tolerance < 0:
        raise UrdfError(f"{source}: --tolerance must be a number of radians >= 0, got {tolerance}")
    tolerance = max(tolerance, WRITTEN_EXACTLY)
    try:
        text = read_bytes(path, MAX_URDF_BYTES, URDF_SIZE_REASON) if data is None else data
    except OSError as exc:
        raise UrdfError(f"{source}: cannot read: {exc.strerror or exc}") from None
    root, lines = _parse_xml(text, source)
    reader = _Reader(source, tolerance)
    reader.lines = lines
    if root.tag != "robot":
        raise UrdfError(f"{source}:{reader.line(root)}: the root element must be <robot>, got <{root.tag}>")
    links: dict[str, Link] = {}
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            reader.fail(element, "<link> needs a name")
            continue
        if name in links:
            reader.fail(element, f"link {name!r} is defined twice")
        links[name] = Link(name, _inertial(reader, element, name), reader.line(element))
    joints: dict[str, Joint] = {}
    parent_of: dict[str, Joint] = {}  # link -> the joint it is the child of
    for element in root.findall("joint"):
        joint = _joint(reader, element, links, joints)
        if joint is None:
            continue
        if joint.parent == joint.child:
            reader.fail(element, f"joint {joint.name!r}: its parent and child are both link {joint.child!r}")
        elif joint.child in parent_of:
            reader.fail(
                element,
                f"joint {joint.name!r}: link {joint.child!r} is already the child of joint "
                f"{parent_of[joint.child].name!r} (a URDF is a tree: each link has one parent joint)",
            )
        else:
            parent_of[joint.child] = joint
        joints[joint.name] = joint
    roots = [name for name in links if name not in parent_of]
    if not reader.problems and not links:
        reader.fail(root, "no <link> elements: the robot is empty")
    elif not reader.problems and len(roots) != 1:
        found = ", ".join(roots) or "none (the joints form a loop)"
        reader.fail(root, f"a URDF is a tree with one root link; roots found: {found}")
    elif not reader.problems:
        _report_loops(reader, roots[0], links, joints.values())
    if reader.problems:
        raise UrdfError("\n".join(reader.problems))
    name = root.get("name", "robot" if from_pipe(source) else Path(path).stem)
    return Urdf(
        name,
        source,
        links,
        joints,
        roots[0],
        tuple(reader.snapped),
        reader.line(root),
        tuple(reader.rounded),
        tuple(reader.unreadable),
    )


#: The paths a shell passes for a pipe or standard input (`chaindyn import <(xacro arm.xacro)` reads /dev/fd/63):
#: their last part is a descriptor's number, no file name to name a robot or a spec's source by (nor is
#: `<stdin>`, standard input given as `-`).
PIPE_PATH = re.compile(r"<stdin>|/dev/stdin|/dev/fd/\d+|/proc/(self|\d+)/fd/\d+")


def from_pipe(source: str) -> bool:
    """Whether the URDF comes from a pipe or standard input (by the path a shell gives for one)."""
    return PIPE_PATH.fullmatch(source) is not None


def source_name(source: str) -> str:
    """The URDF's file name for the spec's comment and meta.source: 'a pipe' or 'standard input' for those,
    not the descriptor's number ('63') that their path ends in."""
    if not from_pipe(source):
        return Path(source).name
    return "standard input" if source in ("<stdin>", "/dev/stdin") or source.endswith("/fd/0") else "a pipe"


def _report_loops(reader: _Reader, root: str, links: dict[str, Link], joints: Iterable[Joint]) -> None:
    """One line per loop of joints the root does not reach: with one parent per link and one root, every link
    the walk from the root misses lies on a loop, and a walk up from it (--tip) would never end."""
    kids: dict[str, list[Joint]] = {}
    up: dict[str, Joint] = {}
    for joint in joints:
        kids.setdefault(joint.parent, []).append(joint)
        up[joint.child] = joint
    reached = {root}
    stack = [root]
    while stack:
        for joint in kids.get(stack.pop(), ()):
            if joint.child not in reached:
                reached.add(joint.child)
                stack.append(joint.child)
    for name in links:
        if name in reached:
            continue
        path: list[str] = []
        link = name
        while link not in reached:  # up from here until a link seen before: on this walk, it closes a loop
            reached.add(link)
            path.append(link)
            link = up[link].parent
        if link in path:  # else this walk ran into a loop reported already
            cycle = sorted((up[each] for each in path[path.index(link) :]), key=lambda j: j.line)
            names = ", ".join(repr(j.name) for j in cycle)
            reader.fail_at(
                cycle[0].line, f"joints {names} form a loop the root link {root!r} does not reach (a URDF is a tree)"
            )


def _inertial(reader: _Reader, link: ET.Element, name: str) -> Inertial | None:
    element = link.find("inertial")
    if element is None:
        return None
    # As urdfdom (Pinocchio's parser) reads it: an <inertial> has a <mass value=> and an <inertia> with all six
    # entries, or the link fails; zeros in their place made a typo a massless link, or a body with no Ixx.
    mass_element = element.find("mass")
    if mass_element is None:
        reader.fail(
            element, f"link {name!r}: <inertial> has no <mass value=...> (leave the <inertial> out for a massless link)"
        )
    mass = reader.numbers(mass_element, "value", 1, None)[0] if mass_element is not None else Fraction(0)
    inertia_element = element.find("inertia")
    entries = {key: Fraction(0) for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    if inertia_element is None:
        reader.fail(element, f"link {name!r}: <inertial> has no <inertia ixx= ixy= ixz= iyy= iyz= izz=>")
    elif absent := [key for key in entries if inertia_element.get(key) is None]:
        reader.fail(
            inertia_element,
            f"link {name!r}: <inertia> has no {', '.join(f'{key}=' for key in absent)} (a URDF gives all six of"
            " ixx, ixy, ixz, iyy, iyz, izz)",
        )
    else:
        for key in entries:
            entries[key] = reader.numbers(inertia_element, key, 1, None)[0]
        for key in ("ixx", "iyy", "izz"):  # a moment of inertia, like a mass, is never negative
            if -ROUND_OFF_INERTIA < entries[key] < 0:  # but an exporter's round-off of 0 may be
                reader.rounded.append(f"link {name!r} {key}={inertia_element.get(key)}")
                entries[key] = Fraction(0)
            elif entries[key] < 0:
                reader.fail(
                    inertia_element, f"link {name!r}: negative moment of inertia {key}={inertia_element.get(key)}"
                )
    xx, xy, xz, yy, yz, zz = entries.values()
    tensor: Mat = ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))
    if mass < 0:
        reader.fail(mass_element, f"link {name!r}: negative mass {mass_element.get('value')}")
    where = reader.line(inertia_element) if inertia_element is not None else reader.line(element)
    origin, written = reader.origin(element, f"link {name} inertial")
    return Inertial(mass, origin, tensor, where, written)


def _joint(reader: _Reader, element: ET.Element, links: dict[str, Link], known: dict[str, Joint]) -> Joint | None:
    name = element.get("name")
    kind = element.get("type")
    if not name:
        reader.fail(element, "<joint> needs a name")
        return None
    if name in known:
        reader.fail(element, f"joint {name!r} is defined twice")
    if kind is None:
        reader.fail(element, f"joint {name!r} has no type attribute (URDF types: {', '.join(TYPES)})")
        return None
    if kind not in TYPES:
        reader.fail(element, f"joint {name!r}: unknown type {kind!r} (URDF types: {', '.join(TYPES)})")
        return None
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = tag.get("link") if tag is not None else None
        if link is None:
            reader.fail(element, f"joint {name!r} needs <{end} link=...>")
            return None
        if link not in links:
            reader.fail(tag, f"joint {name!r}: {end} link {link!r} is not defined")
            return None
        ends[end] = link
    axis_element = element.find("axis")
    axis = (Fraction(1), Fraction(0), Fraction(0))
    if axis_element is not None:
        before = len(reader.problems)
        given = reader.numbers(axis_element, "xyz", 3, "1 0 0")
        norm = math.sqrt(sum(float(a) ** 2 for a in given))
        if len(reader.problems) > before:  # reported as written; its stand-in zeros are no second problem
            pass
        elif norm == 0 and kind in MOVING_TYPES:
            written = axis_element.get("xyz")
            reader.fail(axis_element, f"joint {name!r}: <axis xyz={written!r}> has no direction to turn about")
        elif norm:
            axis = _unit(given)
    origin, written = reader.origin(element, f"joint {name}")
    mimic = None
    if (follows := element.find("mimic")) is not None:
        if not follows.get("joint"):
            reader.fail(follows, f"joint {name!r}: <mimic> needs joint= (the joint it follows)")
        multiplier, offset = (
            reader.numbers(follows, key, 1, default)[0] for key, default in (("multiplier", "1"), ("offset", "0"))
        )
        mimic = Mimic(follows.get("joint", ""), multiplier, offset)
    limits = _limits(reader, element)  # any joint's <limit>: urdfdom reads (and refuses) it whatever the type
    limits = limits if kind == "revolute" else None
    limitless = kind == "revolute" and element.find("limit") is None
    line = reader.line(element)
    return Joint(name, kind, ends["parent"], ends["child"], origin, axis, mimic, line, limits, limitless, written)


def _limits(reader: _Reader, element: ET.Element) -> tuple[float, float] | None:
    """A joint's <limit> range, as urdfdom reads it (lower and upper default to 0; a revolute joint's is kept);
    None where there is none (no <limit>, lower above upper). The range only warns (a lock outside it), but
    a number urdfdom cannot read in it (lower='abc', '1_5', 'inf'; effort= and velocity= too, which it reads
    with them) is refused as any other: urdfdom refuses the file for it."""
    limit = element.find("limit")
    if limit is None:
        return None
    given = {key: text for key in ("lower", "upper", "effort", "velocity") if (text := limit.get(key)) is not None}
    refused = [reader.not_numbers(limit, key, text, [text.strip()]) for key, text in given.items()]  # each said
    if any(refused):
        return None
    lower, upper = (float(given.get(key, "0")) for key in ("lower", "upper"))
    return (lower, upper) if math.isfinite(lower) and math.isfinite(upper) and lower <= upper else None


def _limitless_warnings(urdf: Urdf) -> list[str]:
    """A revolute joint without <limit>, in the chain or not: urdfdom (ROS, Pinocchio) refuses the whole file,
    so whatever else reads it will not load it; imported as a joint without a range (`continuous`)."""
    return [
        f"{urdf.source}:{joint.line}: joint {joint.name!r}: a revolute joint without <limit>, which urdfdom (ROS,"
        " Pinocchio) refuses: give it one, or make it continuous; imported as a joint without a range"
        for joint in sorted(urdf.joints.values(), key=lambda joint: joint.line)
        if joint.limitless
    ]


def _lock_warnings(urdf: Urdf, locked: Sequence[str], locks: Mapping[str, Fraction]) -> list[str]:
    """A revolute joint locked outside its range (at zero, where the range leaves zero out: a Panda's joint 4)
    is a pose the robot cannot take: imported as asked, with a warning naming the range."""
    warnings = []
    for name in locked:
        joint = urdf.joints[name]
        if joint.limits is None:
            continue
        degrees = locks.get(name, Fraction(0))
        lower, upper = joint.limits
        if not lower - 1e-9 <= math.radians(float(degrees)) <= upper + 1e-9:
            master = _master(urdf, joint)
            hint = (
                f"--lock {name}=DEG within them"
                if master is None
                else f"it mimics {master!r}: --lock {master} where it puts this joint within them"
            )
            warnings.append(
                f"{urdf.source}:{joint.line}: joint {name!r} locked at {degrees_text(degrees)} deg,"
                f" outside its limits {math.degrees(lower):.4g} .. {math.degrees(upper):.4g} deg ({hint})"
            )
    return warnings


def _master(urdf: Urdf, joint: Joint) -> str | None:
    """The joint a locked mimic follows (where _mimicked placed it), if it is one: a --lock of its own is
    refused, so a hint names the master."""
    master = urdf.joints.get(joint.mimic.joint) if joint.mimic is not None else None
    return master.name if master is not None and master.type in MOVING_TYPES else None


def _unit(vector: Sequence[Fraction]) -> Vec:
    """A unit vector: exact when the given one already has length 1 (0 0 1), else in floating point."""
    squared = sum(v * v for v in vector)
    if squared == 1:
        return (vector[0], vector[1], vector[2])
    norm = math.sqrt(float(squared))
    return (float(vector[0]) / norm, float(vector[1]) / norm, float(vector[2]) / norm)


# ---------------------------------------------------------------------------------------------------
# Small exact-or-float linear algebra (Fractions stay Fractions; a float anywhere makes a float)
# ---------------------------------------------------------------------------------------------------


def _identity() -> Mat:
    one, zero = Fraction(1), Fraction(0)
    return ((one, zero, zero), (zero, one, zero), (zero, zero, one))


def matmul(a: Sequence[Sequence[Number]], b: Sequence[Sequence[Number]]) -> Mat:
    return tuple(tuple(sum((a[i][k] * b[k][j] for k in range(3)), Fraction(0)) for j in range(3)) for i in range(3))  # type: ignore[return-value]


def apply(a: Sequence[Sequence[Number]], v: Sequence[Number]) -> Vec:
    return tuple(sum((a[i][k] * v[k] for k in range(3)), Fraction(0)) for i in range(3))  # type: ignore[return-value]


def transpose(a: Sequence[Sequence[Number]]) -> Mat:
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))  # type: ignore[return-value]


def add(a: Sequence[Number], b: Sequence[Number]) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Sequence[Number], b: Sequence[Number]) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a: Sequence[Number], b: Sequence[Number]) -> Number:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def scale(k: Number, a: Sequence[Number]) -> Vec:
    return (k * a[0], k * a[1], k * a[2])


def exact(value: Number) -> Fraction:
    """A length or mass for the spec, to DIGITS decimal places: what the file wrote (0.425 stays 17/40),
    without the 1e-16 that files and floating-point rotations leave where a zero belongs."""
    if isinstance(value, Fraction):
        scaled = value * 10**DIGITS
        return value if scaled.denominator == 1 else Fraction(round(scaled), 10**DIGITS)
    return Fraction(format(value, f".{DIGITS}f"))


def exact_inertia(tensor: Sequence[Sequence[Number]], noise: Number = 0) -> list[list[Fraction]]:
    """An inertia tensor for the spec, to INERTIA_DIGITS significant digits of its largest entry or of the
    size of its float noise (`noise`: what _merge says the parts' floats carry), whichever is larger: what
    the file wrote, and what merging bodies makes of it, without the float noise of rotations where a zero
    belongs (1e-21 beside 1e-5; and beside nothing, a point mass's 1e-35, where the tensor's own largest
    entry is the noise). An exact zero tensor stays 0."""
    largest = max(max(abs(Fraction(value)) for row in tensor for value in row), abs(Fraction(noise)))
    if not largest:
        return [[Fraction(0)] * len(row) for row in tensor]
    # the logarithm of numerator and denominator: a Fraction below a float's range (1e-330) is no float
    place = math.floor(math.log10(largest.numerator) - math.log10(largest.denominator)) - (INERTIA_DIGITS - 1)
    quantum = Fraction(10) ** place
    return [[round(Fraction(value) / quantum) * quantum for value in row] for row in tensor]


def angle_between(a: Sequence[Number], b: Sequence[Number]) -> float:
    """Degrees between two unit vectors."""
    cosine = max(-1.0, min(1.0, float(dot(a, b))))
    return math.degrees(math.acos(cosine))


def cross(a: Sequence[Number], b: Sequence[Number]) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Sequence[Number]) -> float:
    return math.sqrt(float(dot(a, a)))


def rz_degrees(degrees: float) -> Mat:
    """Rz as the spec's zero: exact quarter turns, else floating point (the spec's own rotation is within 1e-16)."""
    quarter = degrees / 90
    if quarter == round(quarter):
        c, s = ((1, 0), (0, 1), (-1, 0), (0, -1))[round(quarter) % 4]
        return ((Fraction(c), Fraction(-s), Fraction(0)), (Fraction(s), Fraction(c), Fraction(0)), E[2])
    radians = math.radians(degrees)
    return ((math.cos(radians), -math.sin(radians), 0.0), (math.sin(radians), math.cos(radians), 0.0), (0.0, 0.0, 1.0))


E = (
    (Fraction(1), Fraction(0), Fraction(0)),
    (Fraction(0), Fraction(1), Fraction(0)),
    (Fraction(0), Fraction(0), Fraction(1)),
)


# ---------------------------------------------------------------------------------------------------
# From a URDF to a chain
# ---------------------------------------------------------------------------------------------------


@dataclass
class _Body:
    """A moving joint and everything it carries, in the root frame at zero."""

    joint: Joint
    parent: int  # index of the parent body, 0 for the base
    point: Vec  # the joint's origin
    axis: Vec  # the joint's axis (unit)
    links: list[str] = field(default_factory=list)
    index: int = 0


@dataclass
class _Frame:
    """Our frame of a body in the root frame: rotation (columns x, y, z), origin; and the spec's words for it."""

    rotation: Mat
    origin: Vec
    axis_sign: int
    relation: str
    zero: Fraction


@dataclass(frozen=True)
class ImportedChain:
    """What import_urdf found: the spec's text, and what it decided along the way (for the user)."""

    text: str
    joints: tuple[str, ...]
    locked: tuple[str, ...]
    relations: tuple[str, ...]
    snapped: tuple[tuple[str, float], ...]
    rounded: tuple[str, ...] = ()  # moments of inertia a round-off below zero, read as 0
    warnings: tuple[str, ...] = ()  # file:line: what the import took as written but no body has


def _poses(urdf: Urdf, angles: Mapping[str, Fraction] | None = None) -> dict[str, tuple[Vec, Mat]]:
    """Every link frame in the root frame at the zero configuration, but for the joints locked at an angle
    (degrees, by joint name): their child turned about the joint's axis."""
    angles = angles or {}
    poses: dict[str, tuple[Vec, Mat]] = {urdf.root: ((Fraction(0), Fraction(0), Fraction(0)), _identity())}
    stack = [urdf.root]
    while stack:
        link = stack.pop()
        p, r = poses[link]
        for joint in urdf.children(link):
            xyz, rot = joint.origin
            turned = matmul(rot, _about_axis(joint.axis, angles[joint.name])) if angles.get(joint.name) else rot
            poses[joint.child] = (add(p, apply(r, xyz)), matmul(r, turned))
            stack.append(joint.child)
    return poses


def _mass_poses(
    urdf: Urdf, bodies: Sequence[_Body], poses: Mapping[str, tuple[Vec, Mat]], angles: Mapping[str, Fraction]
) -> dict[str, tuple[Vec, Mat]]:
    """Where each body's links are, for their masses: from the body's joint, where the chain's frames put it
    (_poses: angles near a quarter turn read as it, which the family's relations need), down through the
    locked joints it carries by the file's angles as written: merging is exact whatever the angles, so a
    1.5708 there read as pi/2 would only move the body's COG and inertia off the file's (SO-101's wrist:
    its gravity torque by 1.9e-4)."""
    out: dict[str, tuple[Vec, Mat]] = {}
    for body in bodies:
        links = set(body.links)
        out[body.joint.child] = poses[body.joint.child]
        stack = [body.joint.child]
        while stack:
            link = stack.pop()
            p, r = out[link]
            for joint in urdf.children(link):
                if joint.child not in links:
                    continue
                xyz, snapped = joint.origin
                rotation = joint.written if joint.written is not None else snapped
                if angles.get(joint.name):
                    rotation = matmul(rotation, _about_axis(joint.axis, angles[joint.name]))
                out[joint.child] = (add(p, apply(r, xyz)), matmul(r, rotation))
                stack.append(joint.child)
    return out


def _chain_paths(urdf: Urdf, bodies: Sequence[_Body]) -> set[str]:
    """The joints from the root to each moving joint, the moving ones among them: the joints whose origins
    place the chain's frames (where an angle near a quarter turn is read as it)."""
    names: set[str] = set()
    for body in bodies:  # up from each until a joint seen: linear in the tree, not quadratic in a long chain
        joint: Joint | None = body.joint
        while joint is not None and joint.name not in names:
            names.add(joint.name)
            joint = urdf.joint_to(joint.parent)
    return names


def _about_axis(axis: Vec, degrees: Fraction) -> Mat:
    """The rotation by degrees about a unit axis (Rodrigues): exact for a quarter turn about a frame axis,
    floating point otherwise (as the file's own non-right angles are)."""
    quarter = degrees / 90
    exact_axis = sorted(abs(c) for c in axis) == [0, 0, 1]
    if quarter.denominator == 1 and exact_axis:
        cos, sin = QUARTER_TURNS[int(quarter) % 4]
        k = tuple(Fraction(v) for v in axis)
    else:
        radians = math.radians(float(degrees))
        cos, sin = math.cos(radians), math.sin(radians)  # type: ignore[assignment]
        length = norm(axis)
        k = tuple(float(v) / length for v in axis)  # type: ignore[assignment]
    skew = ((0, -k[2], k[1]), (k[2], 0, -k[0]), (-k[1], k[0], 0))
    return tuple(tuple(cos * (i == j) + sin * skew[i][j] + (1 - cos) * k[i] * k[j] for j in range(3)) for i in range(3))  # type: ignore[return-value]


def _path_to(urdf: Urdf, tip: str) -> list[Joint]:
    if tip not in urdf.links:
        leaves = [name for name in urdf.links if not urdf.children(name)]
        raise UrdfError(f"{urdf.source}: --tip {tip!r}: no such link (its leaf links: {', '.join(leaves)})")
    path: list[Joint] = []
    link = tip
    while (joint := urdf.joint_to(link)) is not None:
        path.append(joint)
        link = joint.parent
    return path[::-1]


def select_joints(urdf: Urdf, joints: Sequence[str] | None = None, tip: str | None = None) -> list[Joint]:
    """The moving joints: the named ones, the revolute ones from the root to the tip, or every revolute one."""
    problems: list[str] = []
    if joints is not None:
        if not joints:
            raise UrdfError(f"{urdf.source}: --joints: no joint names given (name the joints to keep, with commas)")
        twice = [name for name, count in Counter(joints).items() if count > 1]
        if twice:
            raise UrdfError(f"{urdf.source}: --joints: {', '.join(map(repr, twice))} named more than once")
        chosen = []
        for name in joints:
            joint = urdf.joints.get(name)
            if joint is None:
                movable = [j.name for j in urdf.joints.values() if j.type in MOVING_TYPES and j.mimic is None]
                problems.append(f"{urdf.source}: --joints: no joint {name!r} (revolute joints: {', '.join(movable)})")
            elif joint.type not in MOVING_TYPES or joint.mimic is not None:
                problems.append(_unsupported(urdf, joint))
            else:
                chosen.append(joint)
        if problems:
            raise UrdfError("\n".join(problems))
        order = {name: k for k, name in enumerate(urdf.joints)}
        return _within_limit(urdf, sorted(chosen, key=lambda j: order[j.name]))
    candidates = _path_to(urdf, tip) if tip is not None else list(urdf.joints.values())
    unsupported = [joint for joint in candidates if _cannot_move(joint)]
    if unsupported:
        masters = _masters(urdf)
        raise UrdfError(
            "\n".join(f"{_unsupported(urdf, j)}; {_lock_hint(urdf, j, candidates, masters)}" for j in unsupported)
        )
    chosen = [j for j in candidates if j.type in MOVING_TYPES]
    if not chosen:
        raise UrdfError(f"{urdf.source}: no revolute or continuous joints to model")
    return _within_limit(urdf, chosen)


def _within_limit(urdf: Urdf, chosen: list[Joint]) -> list[Joint]:
    """The chosen joints, if a spec can hold them: refused here, before the frames of thousands are worked out."""
    if len(chosen) > MAX_LINKS:
        raise UrdfError(
            f"{urdf.source}: {len(chosen)} revolute joints to model, more than a chain may have ({MAX_LINKS}): "
            "name the joints to keep with --joints, or end the chain sooner with --tip"
        )
    return chosen


def _lock_hint(urdf: Urdf, joint: Joint, candidates: Sequence[Joint], masters: Collection[str]) -> str:
    """What to do about a joint chaindyn cannot move, on its problem's line, in words that work as given: lock
    it - and, for a mimic, the joint it moves with, which cannot move while its mimic is held - by ending the
    chain above both with --tip (only where a revolute joint lies above: a prismatic torso under an arm can
    only be locked), or by naming the joints to keep with --joints (every one of the chain's that is neither
    such a joint nor a master of a mimic: `masters`, _masters)."""
    follows = _followed(urdf, joint) if joint.mimic is not None else None
    followed = follows if follows is not None and follows in candidates else None  # a master the chain moves
    path = _path_to(urdf, joint.child)
    stop = next(j for j in path if _cannot_move(j) or j.name in masters)  # the chain must end above that one
    above = [j.name for j in path[: path.index(stop)] if j.type in MOVING_TYPES]
    keep = [j.name for j in candidates if j.type in MOVING_TYPES and not _cannot_move(j) and j.name not in masters]
    locked = f"it and {followed.name!r}, which it moves with" if followed is not None else "it"
    ways = []
    if above:
        if stop is joint:
            where = "before it"
        elif stop is followed:
            where = f"above {stop.name!r}"
        elif _cannot_move(stop):
            where = f"before {stop.name!r}"
        else:  # a master of another mimic, which must not move either
            mimic = next(j.name for j in urdf.joints.values() if j.mimic is not None and _followed(urdf, j) is stop)
            where = f"above {stop.name!r} (which {mimic!r} moves with)"
        ways.append(f"end the chain {where} with --tip {stop.parent}")
    if keep and keep != above:
        listed = ",".join(keep)
        if len(listed) > 200:  # a list no one types: say which to leave out
            # every joint that would move and is not kept: the prismatic one reported among them
            out = [j.name for j in candidates if (j.type in MOVING_TYPES or _cannot_move(j)) and j.name not in keep]
            ways.append(f"name the joints to keep with --joints, leaving out {', '.join(map(repr, out))}")
        else:
            ways.append(f"name the joints to keep with --joints {listed}")
    if not ways:
        return f"locking {locked}{',' if followed is not None else ''} leaves no joint to move"
    return f"to import without it, lock {locked}: " + ", or ".join(ways)


def _followed(urdf: Urdf, joint: Joint) -> Joint | None:
    """The independent revolute joint a mimic moves with (through mimics of mimics), as _mimicked places it:
    None where it follows nothing that turns (no such joint, a prismatic one, a loop of mimics)."""
    seen = {joint.name}
    while joint.mimic is not None:
        master = urdf.joints.get(joint.mimic.joint)
        if master is None or master.type not in MOVING_TYPES or master.name in seen:
            return None
        seen.add(master.name)
        joint = master
    return joint


def _masters(urdf: Urdf) -> set[str]:
    """The joints some revolute mimic joint moves with: none of them can move in a chain, since its mimic,
    locked, would have to follow it (_mimicked refuses that)."""
    followed = (_followed(urdf, j) for j in urdf.joints.values() if j.mimic is not None and j.type in MOVING_TYPES)
    return {master.name for master in followed if master is not None}


def _cannot_move(joint: Joint) -> bool:
    return joint.type in ("prismatic", "floating", "planar") or (joint.mimic is not None and joint.type in MOVING_TYPES)


def _moves_above(urdf: Urdf, joint: Joint) -> bool:
    """Whether a revolute (non-mimic) joint lies between the root and this one: a chain could end before it."""
    above = urdf.joint_to(joint.parent)
    while above is not None:
        if above.type in MOVING_TYPES and above.mimic is None:
            return True
        above = urdf.joint_to(above.parent)
    return False


def _unsupported(urdf: Urdf, joint: Joint) -> str:
    if joint.mimic is not None and joint.mimic.joint not in urdf.joints:  # a typo, or a name left from elsewhere
        master = joint.mimic.joint
        return f"{urdf.source}:{joint.line}: joint {joint.name!r} mimics {master!r}: no joint {master!r} in the file"
    if joint.mimic is not None:
        return (
            f"{urdf.source}:{joint.line}: joint {joint.name!r} mimics {joint.mimic.joint!r} (it moves with it): "
            "chaindyn models independent revolute joints only"
        )
    return f"{urdf.source}:{joint.line}: joint {joint.name!r} is {joint.type}: chaindyn models revolute joints only"


def _mimicked(
    urdf: Urdf, moving: Sequence[Joint], locks: dict[str, Fraction], named: bool = False
) -> dict[str, Fraction]:
    """The locks with every locked mimic joint where its master puts it (multiplier x the master's angle +
    offset; the master at its own lock, or 0): a gripper's mimic finger held at 0 while its master is locked
    at 30 deg merges its body in the wrong place. A mimic of a joint that moves cannot be locked (it moves
    too), nor locked by --lock at another angle than its master gives. A mimic of a joint the file does not
    have (alex_psyonic_hands.urdf's fingers name 'index_q1' for 'Left_index_q1') is an independent joint, as
    Pinocchio reads it."""
    moving_names = {joint.name for joint in moving}
    problems: list[str] = []
    out = dict(locks)
    masters = _masters(urdf)
    held = [joint.name for joint in moving if joint.name in masters]  # what must be locked for the mimics
    if named:  # --joints without the masters (--lock cannot hold what --joints names)
        kept = ",".join(joint.name for joint in moving if joint.name not in masters)
        fix = f"leave it out of --joints: --joints {kept}" if kept else "then no joint is left to move"
    else:  # --tip: hold the masters with the locks given
        given = [f"{name}={degrees_text(angle)}" if angle else name for name, angle in locks.items()]
        fix = f"--lock {','.join([*given, *held])}"

    def angle(joint: Joint, seen: tuple[str, ...]) -> Fraction | None:
        if joint.mimic is None:
            return locks.get(joint.name, Fraction(0))
        master = urdf.joints.get(joint.mimic.joint)
        if master is None or master.type not in MOVING_TYPES or master.name in seen:
            return locks.get(joint.name, Fraction(0))  # a mimic of nothing that turns is no mimic (so Pinocchio)
        if master.name in moving_names:
            problems.append(
                f"{urdf.source}:{joint.line}: joint {joint.name!r} mimics {master.name!r}, which moves: it moves too,"
                f" and chaindyn models independent joints only (lock {master.name!r} too: {fix})"
            )
            return None
        followed = angle(master, (*seen, joint.name))
        if followed is None:
            return None
        offset = Fraction(math.degrees(joint.mimic.offset)) if joint.mimic.offset else Fraction(0)
        return joint.mimic.multiplier * followed + offset

    for joint in urdf.joints.values():
        if joint.mimic is None or joint.type not in MOVING_TYPES or joint.name in moving_names:
            continue
        placed = angle(joint, ())
        if placed is None:
            continue
        if joint.name in locks and abs(locks[joint.name] - placed) > Fraction(1, 10**9):
            problems.append(
                f"{urdf.source}: --lock {joint.name!r}: it mimics {joint.mimic.joint!r}, which puts it at"
                f" {float(placed):g} deg, not {float(locks[joint.name]):g} (leave it out of --lock)"
            )
        elif placed:
            out[joint.name] = placed
    if problems:
        raise UrdfError("\n".join(dict.fromkeys(problems)))
    return out


def _by_name(joints: list[Joint]) -> list[Joint]:
    """Sibling joints in urdfdom's order: by name, byte by byte (a code point order is UTF-8's byte order)."""
    return sorted(joints, key=lambda joint: joint.name)


def _bodies(urdf: Urdf, moving: Sequence[Joint], poses: Mapping[str, tuple[Vec, Mat]]) -> tuple[list[_Body], list[str]]:
    """The moving bodies in depth-first order (parents first) with the links each carries; the locked joints
    (their poses, _poses', at zero or at the angles they are locked at)."""
    moving_names = {j.name for j in moving}
    bodies: list[_Body] = []
    locked: list[str] = []

    # Depth first, parents first, siblings by name, as Pinocchio numbers its joints (urdfdom keeps a link's
    # child joints in a map by name), so that a tree's theta_i are Pinocchio's q_i; with a stack of its own: a
    # recursion would stop at Python's limit (a 2000-joint chain did).
    stack = [(joint, 0) for joint in reversed(_by_name(urdf.children(urdf.root)))]
    while stack:
        joint, body = stack.pop()
        if joint.name in moving_names:
            p, r = poses[joint.child]
            bodies.append(_Body(joint, body, p, apply(r, joint.axis), index=len(bodies) + 1))
            body = len(bodies)
        else:
            locked.append(joint.name)
        if body:
            bodies[body - 1].links.append(joint.child)
        stack += [(kid, body) for kid in reversed(_by_name(urdf.children(joint.child)))]
    on_base = [b for b in bodies if b.parent == 0]
    if len(on_base) > 1:  # the spec's rule: link 1 alone sits on the base; other limbs are other chains
        raise UrdfError("\n".join(_several_on_base(urdf, on_base)))
    return bodies, locked


def _several_on_base(urdf: Urdf, on_base: Sequence[_Body]) -> list[str]:
    first = on_base[0].joint.name
    problems = [
        f"{urdf.source}:{b.joint.line}: joint {b.joint.name!r} moves on the base, as joint {first!r} does: "
        "a chain has one joint on its base"
        for b in on_base[1:]
    ]
    leaves: list[str] = []
    for body in on_base:
        stack = [body.joint.child]
        while stack:
            link = stack.pop()
            kids = urdf.children(link)
            leaves += [] if kids else [link]
            stack += [j.child for j in reversed(kids)]
    hint = f"import one limb at a time with --tip LINK (leaf links: {', '.join(leaves)})"
    hint += " or name its joints with --joints"
    return [f"{problem}; {hint}" for problem in problems]


#: T(relation) e_z: where each relation puts the joint's axis in its parent's frame.
RELATION_Z: dict[str, Vec] = {"par": E[2], "perp": scale(Fraction(-1), E[1]), "perpz": E[0]}
RELATION_T: dict[str, Mat] = {
    "par": E,
    "perp": ((Fraction(1), Fraction(0), Fraction(0)), (Fraction(0), Fraction(0), Fraction(-1)), E[1]),
    "perpz": ((Fraction(0), Fraction(0), Fraction(1)), E[1], (Fraction(-1), Fraction(0), Fraction(0))),
}


def _quarter(degrees: float, tolerance: float) -> int | None:
    """The multiple of 90 degrees an angle is within tolerance (radians) of, else None."""
    quarter = round(degrees / 90)
    return 90 * quarter % 360 if abs(math.radians(degrees - 90 * quarter)) <= tolerance else None


def _zero(base: Mat, body: _Body, kids: Sequence[_Body], tolerance: float) -> Fraction:
    """The zero-angle offset of a frame (degrees about its z, from T(relation)): a quarter turn wherever the
    geometry allows - the frames then stay signed permutations, fast and exact - and any other angle only when
    the first child's axis needs it (it must lie along the frame's x or y axis).

    Among the quarter turns, x points along the common normal toward the first child (its axis skew to ours),
    along the child's axis (the axes meet), or along the offset to a parallel child where that is a root axis;
    elsewhere the child's place is given with at:.
    """
    if not kids:
        return Fraction(0)
    child = kids[0]
    z = apply(base, E[2])
    to_local = transpose(base)
    angle = lambda v: math.degrees(math.atan2(float(apply(to_local, v)[1]), float(apply(to_local, v)[0])))
    r = sub(child.point, body.point)
    normal = cross(z, child.axis)
    if norm(normal) > 1e-9:  # perpendicular axes: x along the child's axis or along the common normal
        normal = scale(1 / norm(normal), normal)
        along = float(dot(r, normal))
        preferred = (normal if along > 0 else scale(-1, normal)) if abs(along) > 1e-12 else child.axis
        quarter = _quarter(angle(child.axis), tolerance)
        if quarter is None:  # the child's axis is at an odd angle about ours: only an odd zero fits
            return Fraction(format(angle(preferred) % 360, ".12f"))
        return Fraction(_quarter(angle(preferred), tolerance) or 0)
    offset = sub(r, scale(dot(r, z), z))
    if norm(offset) > 1e-12:
        quarter = _quarter(angle(offset), tolerance)
        return Fraction(quarter or 0)
    return Fraction(0)


def _frames(
    urdf: Urdf,
    bodies: Sequence[_Body],
    tolerance: float,
    given: float | None = None,
    snapped: list[tuple[str, float]] | None = None,
    locks: Mapping[str, Fraction] | None = None,
) -> list[_Frame]:
    """Frame of every body: z along the joint's axis (or against it, axis: -1), x toward its first child.

    The joint's axis must be parallel or perpendicular to its parent's and, for the first joint, lie along an
    axis of the root frame; one error per joint that is not, with the angle. `given`: the --tolerance the
    user gave, which an error names (`tolerance` is at least WRITTEN_EXACTLY, even for --tolerance 0).
    """
    children: dict[int, list[_Body]] = {}
    for body in bodies:
        children.setdefault(body.parent, []).append(body)
    frames: list[_Frame] = []
    problems: list[str] = []
    skewed: set[int] = set()  # joints reported, and those whose frame only they put wrong
    for body in bodies:
        parent = frames[body.parent - 1].rotation if body.parent else E
        local = apply(transpose(parent), body.axis)
        fits = [
            (float(norm(sub(scale(sign, local), target))), relation, sign)
            for relation, target in RELATION_Z.items()
            for sign in (1, -1)
        ]
        error, relation, sign = min(fits)
        if error > tolerance:
            skewed.add(body.index)
            if body.parent not in skewed or not _quarter_to_parent(body, bodies):
                problem = _misaligned(urdf, body, bodies, error, tolerance if given is None else given)
                problems.append(problem + _turned_by_locks(urdf, body, bodies, locks or {}))
            frames.append(_Frame(parent, body.point, 1, "par", Fraction(0)))
            continue
        if error > WRITTEN_EXACTLY and snapped is not None:  # an axis 0 -1 -4.37114e-08: read as 0 -1 0, and said
            snapped.append((f"joint {body.joint.name!r} axis", error))
        base = matmul(parent, RELATION_T[relation])  # the frame at zero angle offset; z along the axis
        zero = _zero(base, body, children.get(body.index, []), tolerance)
        rotation = matmul(base, rz_degrees(int(zero)) if zero % 90 == 0 else rz_degrees(float(zero)))
        frames.append(_Frame(rotation, body.point, sign, relation, zero))
    if problems:
        raise UrdfError("\n".join(problems))
    for body, frame in zip(bodies, frames):  # slide each origin to the foot of the common normal with its child
        kids = children.get(body.index, [])
        z = apply(frame.rotation, E[2])
        if kids and norm(cross(z, kids[0].axis)) > 1e-9:
            frame.origin = add(frame.origin, scale(dot(sub(kids[0].point, body.point), z), z))
    return frames


def _square(degrees: float) -> bool:
    """Whether an angle between two axes is 0, 90 or 180 degrees (to 1e-3 deg): parallel or perpendicular."""
    return min(degrees, abs(90 - degrees), 180 - degrees) < 1e-3


def _quarter_to_parent(body: _Body, bodies: Sequence[_Body]) -> bool:
    """Whether the joint's axis is parallel or perpendicular to its parent's: below a skewed joint such a
    joint is wrong only through the frame its parent could not be given, so it is not reported."""
    return _square(angle_between(body.axis, bodies[body.parent - 1].axis))


def _turned_by_locks(urdf: Urdf, body: _Body, bodies: Sequence[_Body], locks: Mapping[str, Fraction]) -> str:
    """Where joints above this one are locked at angles that are no quarter turn and its axis would be the
    family's with them at 0, the locks turned it off: say so, or the message blames the file for what --lock
    did. (An axis skewed in the file stays skewed with the locks at 0: the file is then to blame.)"""
    turning, link = [], body.joint.parent
    while (joint := urdf.joint_to(link)) is not None:
        if locks.get(joint.name, 0) % 90:
            turning.append(joint.name)
        link = joint.parent
    if not turning:
        return ""
    plain = _poses(urdf, {name: angle for name, angle in locks.items() if name not in turning})
    axis = apply(plain[body.joint.child][1], body.joint.axis)
    if body.parent:
        above = bodies[body.parent - 1].joint
        square = _square(angle_between(axis, apply(plain[above.child][1], above.axis)))
    else:
        square = max(abs(float(c)) for c in axis) / norm(axis) > math.cos(math.radians(1e-3))  # a root axis
    named = ", ".join(_locked_text(name, locks) for name in reversed(turning))
    return f" (--lock turned it there: {named})" if square else ""


def _misaligned(urdf: Urdf, body: _Body, bodies: Sequence[_Body], error: float, tolerance: float) -> str:
    if error < 1e-3:  # a quarter turn missed by little: the tolerance decides, so say so
        of = f"the axis of joint {bodies[body.parent - 1].joint.name!r}" if body.parent else "the root axes"
        return (
            f"{urdf.source}:{body.joint.line}: joint {body.joint.name!r}: its axis misses a multiple of 90 deg to"
            f" {of} by {error:.2g} rad, more than --tolerance {tolerance:g} (raise it to read the angle as that"
            " multiple)"
        )
    if body.parent:
        parent = bodies[body.parent - 1]
        to_parent = angle_between(body.axis, parent.axis)
        what = f"at {to_parent:.6g} deg to the axis of joint {parent.joint.name!r}"
        if _square(to_parent):
            what += " but not toward it (a second branch on its link must be parallel, or meet it on the link line)"
    else:
        to_z = angle_between(body.axis, E[2])
        what = f"at {to_z:.6g} deg to the root frame's z axis and not along any root axis"
    return (
        f"{urdf.source}:{body.joint.line}: joint {body.joint.name!r}: its axis is {what}; chaindyn is exact only "
        "for axes parallel or perpendicular to the one before (and the first along a root axis)"
    )


def _merge(
    urdf: Urdf, poses: dict[str, tuple[Vec, Mat]], links: Iterable[str], frame: _Frame
) -> tuple[Fraction, Vec, Mat, Fraction]:
    """Mass, COG and inertia about the COG of the links of one body, in the body's frame (a massless body: COG 0,
    and its parts' inertias, which no point of reference changes, summed); and the size of the float noise in
    the inertia (0 where every part is exact), for exact_inertia.

    Each part's COG and tensor in the body's frame are floats where a rotation on the way is no quarter turn;
    the merge itself is exact, in Fractions of those floats: a single part's tensor then comes out as it went
    in (its COG is the body's: no shift), and an all-zero tensor stays 0. In floats, COG = first moment / mass
    left d ~ 1e-17 where it is 0, and m d^2 a 1e-35 "inertia" of a point mass, which a spec refuses
    (below 1e-50) or reads as a parameter to identify. Where several parts are shifted, their floats' own
    noise is of the size of their moments m |c|^2 + |I| times a float's precision: that is the noise."""
    rotation_t = transpose(frame.rotation)
    parts: list[tuple[Fraction, Vec, Mat]] = []
    rounded = False  # whether any part's numbers are floats (a rotation on the way no quarter turn)
    for name in links:
        inertial = urdf.links[name].inertial
        if inertial is None or (inertial.mass == 0 and not any(any(row) for row in inertial.inertia)):
            continue
        p, r = poses[name]
        xyz, rot = inertial.origin
        rot = inertial.written if inertial.written is not None else rot
        to_frame = matmul(rotation_t, matmul(r, rot))
        cog = apply(rotation_t, sub(add(p, apply(r, xyz)), frame.origin))
        inertia = matmul(to_frame, matmul(inertial.inertia, transpose(to_frame)))
        rounded = rounded or any(isinstance(v, float) for v in (*cog, *(v for row in inertia for v in row)))
        parts.append((inertial.mass, _fractions(cog), tuple(_fractions(row) for row in inertia)))  # type: ignore[misc]
    zero = Fraction(0)
    mass = sum((m for m, _, _ in parts), zero)
    first: Vec = (zero, zero, zero)
    for m, c, _ in parts:
        first = add(first, scale(m, c))
    # With no mass the COG is nowhere in particular (the spec's 0): each part's inertia then only turns with the
    # body, the same about any point (the parallel-axis terms below are m d^2 = 0), and adds up as it is - a
    # flywheel on a massless link still resists turning, as Pinocchio and MuJoCo read it.
    cog = scale(1 / mass, first) if mass else first
    total = [[zero] * 3 for _ in range(3)]
    for m, c, inertia in parts:  # the parallel-axis theorem, about the body's COG
        d = sub(c, cog)
        d2 = dot(d, d)
        for i in range(3):
            for j in range(3):
                total[i][j] = total[i][j] + inertia[i][j] + m * ((d2 if i == j else 0) - d[i] * d[j])
    noise = zero
    if rounded:
        sizes = [max(abs(v) for row in inertia for v in row) for _, _, inertia in parts]
        if len(parts) > 1:  # shifted: the moments of the parts' positions carry their noise too
            sizes += [m * dot(c, c) for m, c, _ in parts]
        noise = sum(sizes, zero)
    return mass, cog, tuple(tuple(row) for row in total), noise  # type: ignore[return-value]


def _fractions(values: Iterable[Number]) -> Vec:
    """Numbers as exact Fractions (a float's own value, every bit of it), for arithmetic that adds no noise."""
    return tuple(Fraction(v) for v in values)  # type: ignore[return-value]


def import_urdf(
    path: str | Path,
    joints: Sequence[str] | None = None,
    tip: str | None = None,
    name: str | None = None,
    symbolic: bool = False,
    tolerance: float = DEFAULT_TOLERANCE,
    symbolic_inertia: bool = False,
    out: str | Path | None = None,
    free_zeros: bool = False,
    locks: Mapping[str, Fraction] | None = None,
    data: bytes | None = None,
) -> ImportedChain:
    """A spec (YAML text) of the robot's moving joints; see the module docstring. `symbolic` leaves every
    number out of values: (as a comment), `symbolic_inertia` the masses, COGs and inertias only: what
    `chaindyn identify` estimates, the geometry it needs staying numbers. `free_zeros` (with either) leaves
    the file's zeros out too: a real robot's COG coordinates and products of inertia are not exactly the
    CAD file's 0, and identification fixing them there is biased. `locks` holds joints at an angle (degrees)
    instead of 0 - a wrist at a working pose, or within its limits where 0 is not - and merges their bodies
    there. `out`, the file it will be written to, decides which names are reserved there (<folder>dynamics).
    `data`: the file's bytes where they have been read already (see read_urdf)."""
    if free_zeros and not (symbolic or symbolic_inertia):
        raise UrdfError(f"{path}: --free-zeros frees what --symbolic or --symbolic-inertia leaves out; give one")
    where = str(out) if out is not None else "spec.yaml"
    if name is not None and (problem := name_problem(name, where)):
        raise UrdfError(f"{path}: --name {_shorten(name)!r}: {problem}")
    if name is not None and (problem := code_name_problem(name, CODE_FORMATS)):
        raise UrdfError(f"{path}: --name {problem}")
    given, tolerance = tolerance, max(tolerance, WRITTEN_EXACTLY)  # the messages echo what was given (0)
    urdf = read_urdf(path, tolerance, data)
    locks = dict(locks or {})
    moving = _unlocked(urdf, select_joints(urdf, joints, tip), locks, named=joints is not None)
    locks = _mimicked(urdf, moving, locks, named=joints is not None)
    poses = _poses(urdf, locks)  # once: the bodies' axes and places, and the spec's numbers, come from it
    bodies, locked = _bodies(urdf, moving, poses)
    _check_names(urdf, [b.joint for b in bodies], [urdf.joints[name] for name in locked])
    warnings = (
        *_check_inertias(urdf, [link for body in bodies for link in body.links]),
        *_lock_warnings(urdf, locked, locks),
        *_limitless_warnings(urdf),
        *urdf.unreadable,
    )
    axes: list[tuple[str, float]] = []
    frames = _frames(urdf, bodies, tolerance, given, axes, locks)
    placing = {f"joint {name} rpy" for name in _chain_paths(urdf, bodies)}  # the angles read as quarter turns
    urdf = replace(urdf, snapped=(*(snap for snap in urdf.snapped if snap[0] in placing), *axes))
    left_out = ("",) if symbolic else INERTIAL_PREFIXES if symbolic_inertia else ()  # "": every name begins so
    masses = _mass_poses(urdf, bodies, poses, locks)
    lines = _spec_lines(urdf, bodies, frames, masses, locked, name, left_out, tolerance, free_zeros, locks)
    relations = tuple(f.relation for f in frames)
    text = "\n".join(lines) + "\n"
    _loads(urdf, text, name, where)
    joints = tuple(b.joint.name for b in bodies)
    return ImportedChain(text, joints, tuple(locked), relations, urdf.snapped, urdf.rounded, warnings)


def _check_inertias(urdf: Urdf, links: Iterable[str]) -> tuple[str, ...]:
    """Refuse an inertia tensor of the chain's bodies that is not positive semi-definite (a negative moment of
    inertia about some axis: M would not be positive definite, and no body has it); warn, and import as
    written, where the principal moments break the triangle inequality I1 + I2 >= I3 (no body has those either,
    but vendors' files do: Allegro's fingertips, PR2's sensor mounts, and its equations are still a chain's).
    Only the links the chain carries: a tensor elsewhere (TIAGo's antennas on its base) changes no equation."""
    problems: list[str] = []
    warnings: list[str] = []
    for name in sorted(links, key=lambda link: urdf.links[link].line):  # in the file's order
        inertial = urdf.links[name].inertial
        if inertial is None:
            continue
        problem, warning = inertia_fault(inertial.inertia)
        where = f"{urdf.source}:{inertial.line}: link {name!r}"
        if problem is not None:
            problems.append(f"{where}: {problem}")
        elif warning is not None:
            warnings.append(f"{where}: {warning}; imported as written")
    if problems:
        raise UrdfError("\n".join(problems))
    return tuple(warnings)


def _check_names(urdf: Urdf, moving: Sequence[Joint], locked: Sequence[Joint]) -> None:
    """The joint names the spec keeps: in its comment lines (each one line) and, for the moving joints, in
    meta.joints, a list separated by spaces - so no line break or control character in any, and no space in
    a moving joint's (reduce would read 'my joint' as two joints)."""
    problems = []
    for joint, listed in [*((j, True) for j in moving), *((j, False) for j in locked)]:
        odd = next((c for c in joint.name if not c.isprintable()), None)
        if odd is not None:
            problems.append(
                f"{urdf.source}:{joint.line}: joint {joint.name!r}: its name has {odd!r} (U+{ord(odd):04X}), which"
                " the spec's one-line fields cannot hold; rename the joint"
            )
        elif listed and any(c.isspace() for c in joint.name):
            problems.append(
                f"{urdf.source}:{joint.line}: joint {joint.name!r}: its name has a space, and the spec lists the"
                " joints' names separated by spaces; rename the joint"
            )
    if problems:
        raise UrdfError("\n".join(problems))


def _unlocked(urdf: Urdf, moving: list[Joint], locks: Mapping[str, Fraction], named: bool) -> list[Joint]:
    """The moving joints without those --lock holds; each lock must name a revolute joint, not one --joints
    keeps moving, and leave one joint moving."""
    problems = []
    movable = [j.name for j in urdf.joints.values() if j.type in MOVING_TYPES]
    for name in locks:
        joint = urdf.joints.get(name)
        if joint is None:
            problems.append(f"{urdf.source}: --lock: no joint {name!r} (revolute joints: {', '.join(movable)})")
        elif joint.type not in MOVING_TYPES:
            problems.append(f"{urdf.source}:{joint.line}: --lock {name!r}: a {joint.type} joint does not turn")
        elif named and joint in moving:
            problems.append(f"{urdf.source}: --lock {name!r}: --joints keeps it moving; name it in one of the two")
    if problems:
        raise UrdfError("\n".join(problems))
    kept = [joint for joint in moving if joint.name not in locks]
    if not kept:
        raise UrdfError(f"{urdf.source}: --lock holds every joint of the chain; nothing is left to move")
    return kept


def _loads(urdf: Urdf, text: str, name: str | None, where: str) -> None:
    """Refuse a spec our own loader would refuse (chaindyn derive would fail on what import wrote, after import
    said it worked): each of its problems as an import error, pointing at the robot's name where it is that.
    A name derive's code could not take (numpy, class, math: code_names.code_name_problem) is refused too: the
    spec loads, but derive --format py or c would stop at its name."""
    try:
        spec = parse_spec(text, where)
    except SpecError as exc:
        problems = []
        for line in str(exc).splitlines():
            problem = line.removeprefix(where)
            problem = re.sub(r"^(:\d+(:\d+)?)?: ", "", problem)
            if problem.startswith(("name: ", "title: ")) and name is None:
                problems.append(
                    f"{urdf.source}:{urdf.line}: the robot's name {_shorten(urdf.name)!r} as the chain's "
                    f"{problem.replace(': ', ' ', 1)} (give one with --name)"
                )
            else:
                problems.append(f"{urdf.source}: the spec imported from it does not load: {problem}")
        raise UrdfError("\n".join(problems)) from None
    if name is None and (problem := code_name_problem(spec.name, CODE_FORMATS)):
        raise UrdfError(f"{urdf.source}:{urdf.line}: the robot's name {problem} with --name")


def _shorten(text: str, length: int = 40) -> str:
    """A name to quote in a message: a 300-character one would drown the message."""
    return text if len(text) <= length else text[: length - 3] + "..."


def _placement(
    body: _Body, frame: _Frame, parent: _Frame | None, first_child: bool, named: bool = False
) -> tuple[list[str], dict]:
    """The spec's words for where a joint sits: the family form [L_parent, 0, 0] + d along its own axis where
    it fits (the first child of its parent), else at: [x, y, z] in the parent's frame - `named` (--symbolic):
    its coordinates other than 0 as parameters xat<i>, yat<i>, zat<i>, their numbers among the values."""
    i = body.index
    rotation = parent.rotation if parent else E
    origin = parent.origin if parent else (Fraction(0),) * 3
    t = [exact(c) for c in apply(transpose(rotation), sub(frame.origin, origin))]
    direction = RELATION_Z[frame.relation]  # T(relation) e_z: the joint's axis in the parent's frame
    k = next(c for c in range(3) if direction[c])
    along = t[k] * direction[k]
    keys: list[str] = []
    values: dict[str, Fraction] = {}
    if parent is None:  # on the base, only the offset along its own axis has a meaning (none, dynamically)
        if along and all(t[c] == 0 for c in range(3) if c != k):
            keys.append("offset: d")
            values[f"d_{i}"] = along
        return keys, values
    if frame.relation == "perpz":  # the axes meet on the link line: the link runs along the joint's axis
        family, length, along = t[1] == 0 and t[2] == 0, t[0], Fraction(0)
    else:
        family, length = all(t[c] == 0 for c in (1, 2) if c != k), t[0]
    if family and first_child:
        values[f"L_{body.parent}"] = length
        if along:
            keys.append("offset: d")
            values[f"d_{i}"] = along
    elif named:
        coordinates = [f"{axis}at{i}" if c else "0" for axis, c in zip("xyz", t)]
        keys.append("at: [" + ", ".join(coordinates) + "]")
        values.update({symbol: c for symbol, c in zip(coordinates, t) if c})
    else:
        keys.append("at: [" + ", ".join(yaml_number(c) for c in t) + "]")
    return keys, values


def _spec_lines(
    urdf: Urdf,
    bodies: Sequence[_Body],
    frames: Sequence[_Frame],
    poses: dict[str, tuple[Vec, Mat]],
    locked: Sequence[str],
    name: str | None,
    left_out: tuple[str, ...],
    tolerance: float,
    free_zeros: bool = False,
    locks: Mapping[str, Fraction] | None = None,
) -> list[str]:
    values: dict[str, Fraction] = {}
    link_lines: list[str] = []
    for body, frame in zip(bodies, frames):
        i = body.index
        keys: list[str] = []
        if frame.relation != "par" or body.parent:
            keys.append(f"relation: {frame.relation}")
        if body.parent and body.parent != i - 1:
            keys.append(f"parent: {body.parent}")
        if frame.zero:
            keys.append(f"zero: {yaml_number(signed_degrees(frame.zero))}")
        if frame.axis_sign == -1:
            keys.append("axis: -1")
        parent = frames[body.parent - 1] if body.parent else None
        first_child = next(b for b in bodies if b.parent == body.parent) is body
        placement, numbers = _placement(body, frame, parent, first_child, named=left_out == ("",))
        keys += placement
        values.update(numbers)
        mass, cog, inertia, noise = _merge(urdf, poses, body.links, frame)
        names = []
        for axis_name, c in zip("xyz", (exact(c) for c in cog)):
            symbol = f"{axis_name}cog{i}"
            kept = c != 0 or (free_zeros and symbol.startswith(left_out))  # a zero left free is a symbol too
            names.append(symbol if kept else "0")
            if kept:
                values[symbol] = c
        keys.append("cog: [" + ", ".join(names) + "]")
        values[f"m_{i}"] = exact(mass)
        moments = exact_inertia(inertia, noise)
        for key, (r, c) in zip(("xx", "xy", "xz", "yy", "yz", "zz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            values[f"I{key}{i}"] = moments[r][c]
        link_lines.append("  - {" + ", ".join(keys) + "}" + f"  # joint {body.joint.name}")
    used_lengths = {b.parent for b in bodies if b.parent}
    for body in bodies:  # a link that carries no joint has no length of its own
        if body.index not in used_lengths:
            values.pop(f"L_{body.index}", None)
    title = name or urdf.name
    if untypesettable(title):  # a title goes into every .tex: in characters pdflatex has
        title = _stem(title)
    joint_names = " ".join(b.joint.name for b in bodies)
    lines = [
        f"# Imported by chaindyn from {source_name(urdf.source)}: joints {', '.join(b.joint.name for b in bodies)}.",
        f"# Locked (at zero unless an angle is given) and merged into the body above them: "
        f"{', '.join(_locked_text(joint, locks) for joint in locked) or 'none'}.",
        f"# theta_i are the URDF joint positions; G_x, G_y, G_z lie along the axes of the root link {urdf.root}.",
    ]
    if urdf.snapped:
        worst = max(e for _, e in urdf.snapped)
        lines.append(
            f"# {len(urdf.snapped)} angles within {tolerance:g} rad of a multiple of 90 deg were read as that "
            f"multiple (largest difference {worst:.2g} rad)."
        )
    if urdf.rounded:
        lines.append(f"# Read as 0, a round-off below zero: {', '.join(urdf.rounded)}.")
    # quoted as the title is: YAML reads a bare 2024, 1.5, on or null as no string, which name: refuses
    lines += [f"name: {_quote(_stem(title))}", f"title: {_quote(title)}", "links:", *link_lines, "inertia: full"]
    ordered = sorted(values.items(), key=lambda kv: _value_rank(kv[0]))
    hidden = [(k, v) for k, v in ordered if (v != 0 or free_zeros) and k.startswith(left_out)]
    shown = [(k, v) for k, v in ordered if (k, v) not in hidden]
    if shown:
        lines.append("values:")
        lines += [f"  {k}: {yaml_number(v)}" for k, v in shown]
    if hidden:
        option = ("--symbolic" if left_out == ("",) else "--symbolic-inertia") + (" --free-zeros" if free_zeros else "")
        lines.append(f"# the robot's numbers, left out by {option}:")
        lines += [f"#   {k}: {yaml_number(v)}" for k, v in hidden]
    lines += ["meta:", f"  source: {_quote(source_name(urdf.source))}"]
    if len(joint_names) <= MAX_META_LENGTH:
        lines.append(f"  joints: {_quote(joint_names)}")
    else:  # a spec's header field holds so much; reduce then numbers the joints (the comment above names them)
        lines.append(f"  # joints: left out, {len(joint_names)} characters (a header field holds {MAX_META_LENGTH})")
    return lines


def _locked_text(joint: str, locks: Mapping[str, Fraction] | None) -> str:
    angle = (locks or {}).get(joint)
    return f"{joint} at {degrees_text(angle)} deg" if angle else joint


def degrees_text(angle: Fraction) -> str:
    """An angle in degrees as a reader writes it: as given (-30, 12.5), or, where it came from radians (a
    mimic's offset: 37.18873385392469543830884504131972789764404296875), to 12 significant digits."""
    text = yaml_number(signed_degrees(angle))
    return text if len(text) <= 16 else f"{float(signed_degrees(angle)):.12g}"


#: The names of the inertial parameters in an imported spec (what identification estimates).
INERTIAL_PREFIXES = ("xcog", "ycog", "zcog", "m_", "I")


def _value_rank(name: str) -> tuple[int, int, str]:
    match = re.search(r"(\d+)$", name)
    index = int(match.group(1)) if match else 0
    order = ("L_", "d_", "xat", "yat", "zat", "xcog", "ycog", "zcog", "m_", "I")
    return index, next((k for k, p in enumerate(order) if name.startswith(p)), 9), name


def _stem(text: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_.-") or "robot"
    return stem if stem[0].isalnum() else f"r{stem}"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# ---------------------------------------------------------------------------------------------------
# From a chain to a URDF
# ---------------------------------------------------------------------------------------------------


def _rpy(rotation: Sequence[Sequence[Number]]) -> tuple[float, float, float]:
    """URDF's roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll); quarter turns come out as exact multiples."""
    r = [[float(x) for x in row] for row in rotation]
    pitch = math.atan2(-r[2][0], math.hypot(r[0][0], r[1][0]))
    if math.hypot(r[0][0], r[1][0]) > 1e-12:
        roll, yaw = math.atan2(r[2][1], r[2][2]), math.atan2(r[1][0], r[0][0])
    else:  # pitch of +-90 degrees: only roll - yaw (or roll + yaw) is defined; put it all in yaw
        roll, yaw = 0.0, math.atan2(-r[0][1], r[1][1])
    return roll, pitch, yaw


def _text(value: float | Fraction) -> str:
    """A number for the URDF: a terminating fraction exactly as a decimal, anything else to 17 digits."""
    if isinstance(value, Fraction):
        text = yaml_number(value)
        if "/" not in text:
            return text
        value = float(value)
    return repr(float(value)) if value != 0 else "0"


def unused_by_urdf(spec: ChainSpec, names: Iterable[str]) -> list[str]:
    """The given parameter names that nothing of the chain's URDF depends on (the length of a tip link whose
    COG is given apart: L_2 of dnepar2), in the order given."""
    from chaindyn_cli.model.linkage import linkage_from_spec

    used = {p.name for p in linkage_from_spec(replace(spec, values=())).parameters}
    return [name for name in names if name not in used]


def missing_numbers(spec: ChainSpec, values: dict[str, Fraction] | None = None) -> tuple[str, ...]:
    """The chain's parameters that neither the spec's values: nor these values give a number."""
    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import parameter_names

    merged = dict(spec.values)
    merged.update(values or {})
    known = set(parameter_names(spec))
    given = tuple((name, number) for name, number in merged.items() if name in known)
    return tuple(p.name for p in linkage_from_spec(replace(spec, values=given)).parameters)


def export_urdf(
    spec: ChainSpec,
    values: dict[str, Fraction] | None = None,
    idle: Collection[str] = (),
    warnings: list[str] | None = None,
) -> str:
    """A URDF of the chain, with the spec's numbers (and these values, which win), for Pinocchio and MuJoCo.

    Every parameter needs a number. Joints are revolute (with limits far out of the way: continuous joints
    take two coordinates in Pinocchio) about +z or -z of their frame; each
    link's inertial sits at its COG with the inertia about the COG in the link frame (chaindyn's frames).
    A <mujoco> block asks MuJoCo to keep the links apart and to accept point masses (boundinertia) and
    massless links (boundmass). Rotor inertias, which a URDF has no field for, are comments, with a warning.
    `idle`: the parameters no torque depends on (Ixx1 of a first joint about z), named apart when missing.
    An inertia no body has is refused as import refuses it (not positive semi-definite: the numbers given
    together); one whose principal moments break the triangle inequality, which MuJoCo refuses, is written
    with a warning appended to `warnings`.
    """
    import sympy as sp

    from chaindyn_cli.model.linkage import linkage_from_spec
    from chaindyn_cli.model.spec import parameter_names

    merged = dict(spec.values)
    merged.update(values or {})
    unknown = sorted(set(merged) - set(parameter_names(spec)))
    if unknown:
        raise UrdfError(f"{spec.source or spec.name}: --set: not parameters of this chain: {', '.join(unknown)}")
    # a rotor's inertia is a comment only (a URDF has no field for it): one not given is left out, not asked for
    # (the export stopped: "a URDF needs numbers for every parameter; missing: Ia_1, Ia_2")
    rotors = [f"Ia_{i}" for i in range(1, spec.numlinks + 1)] if spec.armature else []
    unrotored = [name for name in rotors if name in parameter_names(spec) and name not in merged]
    merged.update({name: Fraction(0) for name in unrotored})
    if unrotored and warnings is not None:
        warnings.append(
            f"{spec.source or spec.name}: no number for {', '.join(unrotored)} (armature: 1): those rotors are left"
            " out of the file's comments"
        )
    linkage = linkage_from_spec(replace(spec, values=tuple(merged.items())))
    if linkage.parameters:
        missing = [p.name for p in linkage.parameters]
        inert = [name for name in missing if name in idle]
        note = (
            f"; no torque depends on {', '.join(inert)}, but a URDF holds each body's whole inertia: any numbers"
            " that make a physical inertia will do"
            if inert
            else ""
        )
        raise UrdfError(
            f"{spec.source or spec.name}: a URDF needs numbers for every parameter; missing: {', '.join(missing)} "
            f"(give them under values: or with --set NAME=VALUE){note}"
        )

    def number(expr: sp.Expr) -> str:
        rational = sp.Rational(expr)
        return _text(Fraction(int(rational.p), int(rational.q)))

    source = spec.source or spec.name
    problems: list[str] = []
    about_cog = {body.index: body.inertia_about_cog() for body in linkage.bodies}  # the tensors written
    for body in linkage.bodies:
        tensor = about_cog[body.index]
        problem, warning = inertia_fault([[float(tensor[r, c]) for c in range(3)] for r in range(3)])
        names = [f"I{axis}{body.index}" for axis in spec.inertia_axes]
        link = f"link 'link{body.index}' ({', '.join(names)})"
        if problem is not None:
            given = [name for name in names if name in (values or {})]  # else values: alone, which load_spec checks
            problems.append(f"{source}: {'--set ' + ', '.join(given) if given else 'values'}: {link}: {problem}")
        elif warning is not None and warnings is not None:
            warnings.append(
                f"{source}: {link}: {warning}; exported as written, but MuJoCo refuses it (inertia must satisfy"
                " A + B >= C)"
            )
    if problems:
        raise UrdfError("\n".join(problems))
    joint_names = _exported_joint_names(spec.meta.joints, len(linkage.bodies))
    rotors = [(body.index, body.rotor) for body in linkage.bodies if body.rotor != 0]
    if rotors and warnings is not None:
        given = ", ".join(f"Ia_{i} = {number(rotor)} ({joint_names[i - 1]})" for i, rotor in rotors)
        warnings.append(
            f"{source}: a URDF has no field for a rotor's inertia: {given} written as comments only; a simulator"
            " loading the file leaves them out of M unless set by hand (Pinocchio's model.armature, MuJoCo's joint"
            " armature)"
        )

    written_from = f"{_in_comment(spec.source or spec.name)}: chain {_in_comment(spec.name)}"
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Written by chaindyn from {written_from}. Frames are",
        "     chaindyn's: joint i turns about +z (or -z) of link i's frame; gravity is along the base link's axes. -->",
        f'<robot name="{_xml(spec.name)}">',
        "  <mujoco>",
        # MuJoCo refuses a moving body without mass or inertia; a massless link (reduce --massless, a URDF link
        # without <inertial>) gets a picogram and 1e-12 kg m^2, which change no torque a double shows
        '    <compiler fusestatic="false" discardvisual="true" boundmass="1e-12" boundinertia="1e-12"'
        ' balanceinertia="false"/>',
        "  </mujoco>",
        '  <link name="base_link"/>',
    ]
    for body in linkage.bodies:
        i = body.index
        mass = sp.Rational(body.mass)
        cog = [sp.Rational(c) for c in body.cog]
        entries = " ".join(
            f'i{a}="{number(about_cog[i][r, c])}"'
            for a, (r, c) in zip(("xx", "xy", "xz", "yy", "yz", "zz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)))
        )
        lines += [
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{" ".join(number(c) for c in cog)}" rpy="0 0 0"/>',
            f'      <mass value="{number(mass)}"/>',
            f"      <inertia {entries}/>",
            "    </inertial>",
            "  </link>",
        ]
    for body in linkage.bodies:
        i = body.index
        parent = "base_link" if body.parent == 0 else f"link{body.parent}"
        rpy = " ".join(_text(a) for a in _rpy(body.rotation))
        xyz = " ".join(number(c) for c in body.translation)
        lines += [
            f'  <joint name="{_xml(joint_names[i - 1])}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f'    <origin xyz="{xyz}" rpy="{rpy}"/>',
            f'    <axis xyz="0 0 {body.axis}"/>',
            '    <limit lower="-1000000" upper="1000000" effort="1000000" velocity="1000000"/>',
            *(
                [
                    f"    <!-- rotor inertia Ia_{i} = {number(body.rotor)}: URDF has no field for it (MuJoCo's joint"
                    " armature, Pinocchio's model.armature) -->"
                ]
                if body.rotor != 0
                else []
            ),
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _exported_joint_names(meta_joints: str | None, count: int) -> list[str]:
    """The joints' names in an exported URDF: those of the file the spec was imported from (meta.joints), so
    a controller's joint names survive the round trip; joint1..N where the spec has none, or not one each, or
    one that a link of the export has (a joint base_link beside the root link base_link: Pinocchio's frame
    lookup by that name failed, 'several frames match')."""
    names = meta_joints.split() if meta_joints else []
    links = {"base_link", *(f"link{i}" for i in range(1, count + 1))}  # the links the export writes
    if len(names) == count and len(set(names)) == count and not links & set(names):
        return names
    return [f"joint{i}" for i in range(1, count + 1)]


def _in_comment(text: str) -> str:
    """Text for an XML comment, which may not hold `--` (a chain named `a--b`, a spec at `my--spec.yaml`) nor
    end in `-`, nor a character XML has no place for (a control character or an undecodable byte of a path:
    written as \\xNN); entities are not read there, so nothing else is escaped."""
    text = "".join(c if xml_char(c) else _escaped(c) for c in text)
    while "--" in text:
        text = text.replace("--", "- -")
    return text + (" " if text.endswith("-") else "")


def _escaped(c: str) -> str:
    """\\xNN for a control character or a path's undecodable byte (os.fsdecode's surrogate escape), else \\uNNNN."""
    code = ord(c)
    if code < 0x100 or 0xDC80 <= code <= 0xDCFF:
        return f"\\x{code & 0xFF:02x}"
    return f"\\u{code:04x}"


def _xml(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
