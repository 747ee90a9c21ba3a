"""A drawing of a chain in its zero configuration, made from its spec: SVG for .md / .org, TikZ for .tex.

Pure: a spec in, strings out. The geometry is the engine's forward kinematics
(`engine.kinematics.frames`) at zero angles, with nominal numbers for the symbolic lengths (`nominal_values`),
measured in the chain's own unit (`length_unit`, the largest length its spec gives a number for, so that
a drawing is the same, at one size, whatever the unit of the spec's lengths), drawn in one parallel
projection for every chain (`PROJECTION`): base x to the right, base y up, base z
towards the viewer and down to the right, foreshortened, the way the authors drew the published chains.
Joints are cylinders along their axes with an arrow for the positive turning direction (z_i, or -z_i for
``axis: -1``), links are thick lines from each joint to the end of the link (and on to a child joint
offset along its axis), a quartered disc marks each centre of gravity, and a small triad shows the base
axes. Coincident joints (branches of a tree at zero angles) are drawn where they are, with their labels
merged.

Both outputs come from one list of primitives in projected units (`scene`), so the SVG and the TikZ
picture show the same thing. The SVG states its mapping from projected units to pixels on its root
element (``data-scale``, ``data-origin``, and ``data-unit``, the spec's length a projected unit stands for,
where it is not 1) and marks every joint origin and COG with a ``class`` and a
``data-index``, so a test can read the drawn positions back and compare them with the kinematics.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace

import sympy as sp

from chaindyn_cli.engine.kinematics import Frame, frames
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec
from chaindyn_cli.publish import notation

__all__ = ["PROJECTION", "Scene", "nominal_values", "project", "scene", "svg", "tikz"]

Point2 = tuple[float, float]
Point3 = tuple[float, float, float]

#: Base coordinates -> projected (u to the right, v up): a dimetric view from the front, right and above.
#: x runs to the right and a little down, y straight up, z (towards the viewer) down to the left, shorter.
_X_IMAGE = (math.cos(math.radians(-15.0)), math.sin(math.radians(-15.0)))
_Z_IMAGE = (0.6 * math.cos(math.radians(215.0)), 0.6 * math.sin(math.radians(215.0)))
PROJECTION: tuple[Point3, Point3] = (
    (_X_IMAGE[0], 0.0, _Z_IMAGE[0]),
    (_X_IMAGE[1], 1.0, _Z_IMAGE[1]),
)

# Sizes in projected units (a link is about 1 long).
_JOINT_RADIUS = 0.13
_JOINT_LENGTH = 0.36
_AXIS_ARROW = 0.62
_COG_RADIUS = 0.075
_LINK_WIDTH = 0.075
_TRIAD = 0.32
_PIXELS_PER_UNIT = 90.0
_MAX_WIDTH_PX = 460.0
_MAX_HEIGHT_PX = 640.0  # a tall chain (many links stacked) is shrunk to this, as a wide one to _MAX_WIDTH_PX
_TIKZ_CM_PER_PX = 2.0 / 90.0  # 90 px in the SVG are 2 cm in the TikZ picture
_TIKZ_PT_PER_PX = _TIKZ_CM_PER_PX * 72.27 / 2.54
_MARGIN_PX = 28.0

_LINK_COLOUR = "#7a1424"
_AXIS_COLOUR = "#1565e0"
_TRIAD_COLOUR = "#555555"
_FONT_PX = 15.0
_OUTLINE_PX = 1.6  # the outline of a joint's cylinder
_COG_OUTLINE_PX = 1.4
_CAPTION_LINE_PX = 20.0


def project(point: Sequence[float]) -> Point2:
    """Projected coordinates (u, v) of a point in base coordinates."""
    return (
        sum(a * b for a, b in zip(PROJECTION[0], point)),
        sum(a * b for a, b in zip(PROJECTION[1], point)),
    )


def _flattened() -> Point3:
    """The direction PROJECTION maps to zero, (dx, dy, 1): the viewer looks along it from its far end."""
    dx = -PROJECTION[0][2] / PROJECTION[0][0]
    dy = -(PROJECTION[1][0] * dx + PROJECTION[1][2]) / PROJECTION[1][1]
    return (dx, dy, 1.0)


_VIEW: Point3 = _flattened()


def _depth(point: Sequence[float]) -> float:
    """Nearness to the viewer (larger is nearer), for drawing far things first."""
    return sum(a * b for a, b in zip(_VIEW, point))


# ---------------------------------------------------------------------------------------------------
# Nominal numbers for a drawing
# ---------------------------------------------------------------------------------------------------


def _nominal_length(i: int) -> float:
    return max(0.55, 1.0 - 0.12 * (i - 1))


def _length_symbols(spec: ChainSpec) -> set[sp.Symbol]:
    """The symbols a drawing reads as lengths: L_i, Lcog<i>, d_i, the COG coordinates, and every name in an
    offset, a COG vector or a joint's place `at` (not masses, inertias, ...)."""
    found: set[sp.Symbol] = set()
    for link in spec.links:
        i = link.index
        found |= {symbols.length(i), symbols.cog_length(i), symbols.offset(i)}
        found |= {symbols.cog_component(axis, i) for axis in "xyz"}
        for quantity in (link.offset, *(link.cog_vector or ()), *(link.at or ())):
            if isinstance(quantity, str):
                found.add(symbols.by_name(quantity))
    return found


def length_unit(spec: ChainSpec) -> float:
    """The chain's own unit of length: the largest length the spec gives a number for (in `values`, or as a
    number in an offset, a COG vector or a joint's place `at`), 1 where it gives none (or only zeros).

    A drawing is made in this unit, so that it comes out the same, at one size, whether the spec gives its
    lengths in metres, millimetres or light years: its glyphs (joints, arrows, markers, labels) have fixed
    sizes in drawing units, made for links about 1 long. The nominal lengths of the chains without numbers
    are such links, so their unit is 1 and their drawings are what they always were.
    """
    lengths = _length_symbols(spec)
    numbers = [abs(float(number)) for name, number in spec.values if symbols.by_name(name) in lengths]
    for link in spec.links:
        for quantity in (link.offset, *(link.cog_vector or ()), *(link.at or ())):
            if quantity is not None and not isinstance(quantity, str):
                numbers.append(abs(float(quantity)))
    largest = max(numbers, default=0.0)
    return largest if largest > 0.0 and math.isfinite(largest) else 1.0


def nominal_values(spec: ChainSpec) -> dict[sp.Symbol, float]:
    """Numbers for every symbol a drawing may need: the spec's own `values`, else a nominal value.

    Link lengths shrink along the chain (1, 0.88, 0.76, ...) so that branches of a tree can be told
    apart; COG lengths are half the link; offsets and other named lengths 0.3; COG coordinates off the
    link axis 0; any other named length (in an offset, a COG vector or a joint's place `at`) 0.3. The
    nominal lengths are in the chain's own unit (`length_unit`: 1 for a spec that gives no lengths), so
    that a link without a number is drawn about as long as those with one.
    """
    unit = length_unit(spec)
    values: dict[sp.Symbol, float] = {}
    for link in spec.links:
        i = link.index
        values[symbols.length(i)] = unit * _nominal_length(i)
        values[symbols.cog_length(i)] = unit * (0.5 * _nominal_length(i))
        values[symbols.offset(i)] = unit * 0.3
        values[symbols.cog_component("x", i)] = unit * (0.5 * _nominal_length(i))
        values[symbols.cog_component("y", i)] = 0.0
        values[symbols.cog_component("z", i)] = 0.0
        for quantity in (link.offset, *(link.cog_vector or ()), *(link.at or ())):
            if isinstance(quantity, str):
                values.setdefault(symbols.by_name(quantity), unit * 0.3)
    for name, number in spec.values:
        values[symbols.by_name(name)] = float(number)
    return values


# ---------------------------------------------------------------------------------------------------
# Primitives, in projected units
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Line:
    start: Point2
    end: Point2
    colour: str
    width: float  # projected units
    arrow: bool = False
    kind: str = "line"  # SVG class
    index: int = 0


@dataclass(frozen=True)
class Ellipse:
    centre: Point2
    radii: tuple[float, float]
    angle: float  # degrees, counter-clockwise from the u axis
    kind: str = "joint-end"
    index: int = 0


@dataclass(frozen=True)
class Polygon:
    points: tuple[Point2, ...]
    kind: str = "joint-side"
    index: int = 0


@dataclass(frozen=True)
class Dot:
    """A marker of a point the test reads back: a joint origin ("joint") or a centre of gravity ("cog")."""

    centre: Point2
    radius: float
    kind: str
    index: int


@dataclass(frozen=True)
class Label:
    at: Point2
    runs: tuple[tuple[str, str], ...]  # (text, "math" | "sub" | "text")
    anchor: str = "west"  # TikZ anchor: west, east, north, south, ...


@dataclass(frozen=True)
class Ground:
    """Hatched ground under the first joint."""

    left: Point2
    right: Point2


Primitive = Line | Ellipse | Polygon | Dot | Label | Ground


@dataclass(frozen=True)
class Scene:
    """What a drawing shows, in drawing order (far to near), and its extent in projected units."""

    primitives: tuple[Primitive, ...]
    low: Point2
    high: Point2
    caption: tuple[tuple[tuple[str, str], ...], ...] = field(default=())  # lines of runs
    unit: float = 1.0  # the spec's length one projected unit stands for (length_unit)


# ---------------------------------------------------------------------------------------------------
# Building the scene
# ---------------------------------------------------------------------------------------------------


def _add(a: Sequence[float], b: Sequence[float], scale: float = 1.0) -> Point3:
    return (a[0] + scale * b[0], a[1] + scale * b[1], a[2] + scale * b[2])


def _in_unit(point: Sequence[float], unit: float) -> Point3:
    return (point[0] / unit, point[1] / unit, point[2] / unit)


def _column(frame: Frame, k: int) -> Point3:
    return (frame.rotation[0][k], frame.rotation[1][k], frame.rotation[2][k])


def _cross(a: Point2, b: Point2) -> float:
    return a[0] * b[1] - a[1] * b[0]


def _ellipse(centre3: Point3, e1: Point3, e2: Point3, radius: float, kind: str, index: int) -> Ellipse:
    """The projection of a circle (centre, radius, in the plane of the unit vectors e1, e2): an ellipse."""
    a, b = project(e1), project(e2)
    # The 2x2 map [a b] times the radius; its singular values are the semi-axes.
    m11, m12, m21, m22 = a[0] * radius, b[0] * radius, a[1] * radius, b[1] * radius
    e, f = (m11 + m22) / 2, (m11 - m22) / 2
    g, h = (m21 + m12) / 2, (m21 - m12) / 2
    q, r = math.hypot(e, h), math.hypot(f, g)
    a1, a2 = math.atan2(g, f), math.atan2(h, e)
    angle = math.degrees((a2 + a1) / 2)
    return Ellipse(project(centre3), (q + r, abs(q - r)), angle, kind, index)


def _perpendiculars(axis: Point3) -> tuple[Point3, Point3]:
    """Two unit vectors perpendicular to a unit axis and to each other."""
    helper = (1.0, 0.0, 0.0) if abs(axis[0]) < 0.9 else (0.0, 1.0, 0.0)
    e1 = (
        axis[1] * helper[2] - axis[2] * helper[1],
        axis[2] * helper[0] - axis[0] * helper[2],
        axis[0] * helper[1] - axis[1] * helper[0],
    )
    norm = math.sqrt(sum(c * c for c in e1))
    e1 = (e1[0] / norm, e1[1] / norm, e1[2] / norm)
    e2 = (
        axis[1] * e1[2] - axis[2] * e1[1],
        axis[2] * e1[0] - axis[0] * e1[2],
        axis[0] * e1[1] - axis[1] * e1[0],
    )
    return e1, e2


def _cylinder(frame: Frame) -> tuple[list[tuple[float, Primitive]], Point3, Point3]:
    """A joint: far end, side, near end (with their depths), and the two end centres (near last)."""
    axis = _column(frame, 2)
    e1, e2 = _perpendiculars(axis)
    ends = [_add(frame.origin, axis, -_JOINT_LENGTH / 2), _add(frame.origin, axis, _JOINT_LENGTH / 2)]
    ends.sort(key=_depth)
    far, near = ends
    far_ellipse = _ellipse(far, e1, e2, _JOINT_RADIUS, "joint-end", frame.index)
    near_ellipse = _ellipse(near, e1, e2, _JOINT_RADIUS, "joint-end", frame.index)
    # The silhouette lines touch each end ellipse where its tangent is parallel to the projected axis.
    along = (project(near)[0] - project(far)[0], project(near)[1] - project(far)[1])
    a, b = project(e1), project(e2)
    a = (a[0] * _JOINT_RADIUS, a[1] * _JOINT_RADIUS)
    b = (b[0] * _JOINT_RADIUS, b[1] * _JOINT_RADIUS)
    t = math.atan2(_cross(b, along), _cross(a, along))
    side: list[Point2] = []
    for centre in (project(far), project(near)):
        for s in (t, t + math.pi) if centre == project(far) else (t + math.pi, t):
            side.append(
                (
                    centre[0] + math.cos(s) * a[0] + math.sin(s) * b[0],
                    centre[1] + math.cos(s) * a[1] + math.sin(s) * b[1],
                )
            )
    depth = _depth(frame.origin)
    parts: list[tuple[float, Primitive]] = [
        (depth - 1e-6, far_ellipse),
        (depth, Polygon(tuple(side), "joint-side", frame.index)),
        (depth + 1e-6, near_ellipse),
    ]
    return parts, far, near


def _merge_labels(labels: list[tuple[Point2, tuple[tuple[str, str], ...], str]]) -> list[Label]:
    """Labels at (nearly) one place become one label: 'z_2, z_3' for the coincident joints of a tree."""
    merged: list[tuple[Point2, list[tuple[str, str]], str]] = []
    for at, runs, anchor in labels:
        for place, existing, _ in merged:
            if math.dist(place, at) < 0.3:
                existing.extend([(", ", "text"), *runs])
                break
        else:
            merged.append((at, list(runs), anchor))
    return [Label(at, tuple(runs), anchor) for at, runs, anchor in merged]


#: A character's advance by kind of run, in drawing units (the font is _FONT_PX; generous, so labels keep
#: their distance); a minus sign (-z_i) a little wider than a letter.
_RUN_ADVANCE = {"math": 0.6 * _FONT_PX / _PIXELS_PER_UNIT, "sub": 0.45 * _FONT_PX / _PIXELS_PER_UNIT}
_TEXT_ADVANCE = 0.4 * _FONT_PX / _PIXELS_PER_UNIT
_MINUS_ADVANCE = 0.7 * _FONT_PX / _PIXELS_PER_UNIT
#: Where a label's ink lies about its baseline in the SVG, in pixels up: the subscript's dy="4" below it (and
#: a digit's round bottom), the letters' and the subscript's tops (x, z: about 0.56 of the font) above.
_SVG_INK_PX = (-4.25, 0.56 * _FONT_PX)
#: The height of a label's TikZ node (font=\small, inner sep=1pt), in pixels of the SVG (0.63 pt): the
#: tallest label's text (y_0, -z_2: 5.4 pt of height and depth) and 2 pt of inner sep. TikZ sets this box on
#: the anchor; its text is narrower than the SVG's, and as far from a west or east anchor.
_TIKZ_NODE_PX = 11.8
#: Ink is drawn with soft edges: a label's box reaches this far past the ink, in pixels.
_INK_MARGIN_PX = 1.0
#: How far a joint's cylinder reaches from its origin in the picture, about (radius and half its length).
_CYLINDER_REACH = 0.19
#: Where a label may move, in order, when it would cover a marker or another label: up first (labels sit
#: above what they name), then around, a little further each ring.
_NUDGES = [(0.0, 0.0)] + [
    (r * math.cos(math.radians(a)), r * math.sin(math.radians(a)))
    for r in (0.06, 0.12, 0.18, 0.26, 0.34)
    for a in (90, 60, 120, 30, 150, 0, 180, -30, -150, -90)
]


Box = tuple[float, float, float, float]  # (left, bottom, right, top)
Disc = tuple[Point2, float]  # (centre, radius)


def label_box(label: Label) -> Box:
    """(left, bottom, right, top) a label's ink covers as both renderers draw it, from its runs' width and its
    anchor: the SVG's text (its baseline _SVG_BASELINE from the anchor, the subscript below that) and the TikZ
    node (its box on the anchor), each at the canvas' usual _PIXELS_PER_UNIT, with _INK_MARGIN_PX around.

    A south label's SVG baseline is only 2.25 px above its anchor, so its subscript reaches 2 px below the
    anchor and its letters 10 px above: the box it had, a line of the font's height above the anchor, missed
    the subscript (dneperpperz3's x_3 was drawn on the link line it names) and kept the placer off lines that
    passed 4 px above the ink."""
    width = sum(
        _MINUS_ADVANCE * text.count("-") + (len(text) - text.count("-")) * _RUN_ADVANCE["math"]
        if kind == "math"
        else len(text) * _RUN_ADVANCE.get(kind, _TEXT_ADVANCE)
        for text, kind in label.runs
    )
    px = 1.0 / _PIXELS_PER_UNIT
    u, v = label.at
    # up from the anchor: the SVG's ink about its baseline, and the TikZ node's box
    baseline = -_SVG_BASELINE.get(label.anchor, 0.35) * _FONT_PX
    node = (0.0, _TIKZ_NODE_PX) if "south" in label.anchor else (-_TIKZ_NODE_PX, 0.0)
    if "south" not in label.anchor and "north" not in label.anchor:
        node = (-_TIKZ_NODE_PX / 2, _TIKZ_NODE_PX / 2)
    bottom = min(baseline + _SVG_INK_PX[0], node[0]) - _INK_MARGIN_PX
    top = max(baseline + _SVG_INK_PX[1], node[1]) + _INK_MARGIN_PX
    wide = width + 2 * _INK_MARGIN_PX * px
    if "west" in label.anchor:  # the SVG's text-anchor start, TikZ's west: the text to the right
        left = u - _INK_MARGIN_PX * px
    elif "east" in label.anchor:
        left = u - wide + _INK_MARGIN_PX * px
    else:
        left = u - wide / 2
    return (left, v + bottom * px, left + wide, v + top * px)


def _meets_disc(box: Box, centre: Point2, radius: float) -> bool:
    near = (min(max(centre[0], box[0]), box[2]), min(max(centre[1], box[1]), box[3]))
    return math.dist(near, centre) <= radius


def _meets_box(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def meets_line(box: Box, line: Line) -> bool:
    """Whether a line (its width included) crosses a box: the segment clipped to the box grown by half the
    width (Liang-Barsky) is not empty."""
    grow = line.width / 2
    (u0, v0), (u1, v1) = line.start, line.end
    du, dv = u1 - u0, v1 - v0
    low, high = 0.0, 1.0
    for step, room in (
        (-du, u0 - box[0] + grow),
        (du, box[2] + grow - u0),
        (-dv, v0 - box[1] + grow),
        (dv, box[3] + grow - v0),
    ):
        if step == 0:
            if room < 0:
                return False
            continue
        t = room / step
        if step < 0:
            low = max(low, t)
        else:
            high = min(high, t)
        if low > high:
            return False
    return True


def _placed(
    labels: list[Label], markers: Sequence[Disc], cylinders: Sequence[Disc], lines: Sequence[Line]
) -> list[Label]:
    """Each label at the first nudge that covers no marker, no cylinder, no line (links and axis arrows)
    and no label placed before it; failing that, the first that keeps off the markers, the lines and the
    labels (cylinders may be too close together to miss), then off the markers and the labels alone;
    failing all, where it was meant to be."""
    placed: list[Label] = []
    taken: list[Box] = []  # the boxes of the labels placed so far
    everything = [*markers, *cylinders]
    for label in labels:
        moved = label
        for discs, crossed in ((everything, lines), (markers, lines), (markers, ())):
            found = next((m for m in _nudged(label) if _free(label_box(m), discs, crossed, taken)), None)
            if found is not None:
                moved = found
                break
        placed.append(moved)
        taken.append(label_box(moved))
    return placed


def _nudged(label: Label) -> Iterator[Label]:
    for du, dv in _NUDGES:
        yield replace(label, at=(label.at[0] + du, label.at[1] + dv))


def _free(box: Box, discs: Sequence[Disc], lines: Sequence[Line], taken: Sequence[Box]) -> bool:
    """Whether a label's box covers none of the discs, none of the lines and none of the boxes taken so far."""
    return (
        not any(_meets_disc(box, c, r) for c, r in discs)
        and not any(meets_line(box, line) for line in lines)
        and not any(_meets_box(box, other) for other in taken)
    )


def _symbol(letter: str, index: int | str) -> tuple[tuple[str, str], ...]:
    return ((letter, "math"), (str(index), "sub"))


def scene(spec: ChainSpec) -> Scene:
    """Every primitive of the drawing of a chain at zero angles (see the module docstring)."""
    linkage = linkage_from_spec(spec)
    values = nominal_values(spec)
    # The geometry in the chain's own unit (see length_unit), where the glyphs' fixed sizes fit it.
    unit = length_unit(spec)
    placed = tuple(
        replace(frame, origin=_in_unit(frame.origin, unit), cog=_in_unit(frame.cog, unit))
        for frame in frames(linkage, values)
    )
    by_index = {frame.index: frame for frame in placed}
    children: dict[int, list[int]] = {}
    for link in spec.links:
        children.setdefault(link.parent, []).append(link.index)
    items: list[tuple[float, Primitive]] = []
    labels: list[tuple[Point2, tuple[tuple[str, str], ...], str]] = []
    points: list[Point2] = []

    for frame in placed:
        i = frame.index
        x_axis = _column(frame, 0)
        length = _number(symbols.length(i), values) / unit
        end = _add(frame.origin, x_axis, length)
        path = [frame.origin, end]
        kids = children.get(i, [])
        # A link runs to its end, then (when a child joint is offset along its axis) on to that joint.
        segments = [(frame.origin, end)] + [
            (end, by_index[k].origin) for k in kids if math.dist(end, by_index[k].origin) > 1e-9
        ]
        for start3, stop3 in segments:
            depth = (_depth(start3) + _depth(stop3)) / 2
            # Links go first, so that each joint's cylinder covers the link ends it holds.
            items.append(
                (depth - 1e6, Line(project(start3), project(stop3), _LINK_COLOUR, _LINK_WIDTH, kind="link", index=i))
            )
            path.append(stop3)
        points.extend(project(p) for p in path)
        # x_i between the COG (at half the link) and the next joint; a last link has no joint at its end, so
        # its label goes further out, clear of the COG markers (two coincident branches share one, wider)
        label_at = project(_add(frame.origin, x_axis, (0.74 if kids else 0.88) * length))
        labels.append((_offset(label_at, (0.0, 0.07)), _symbol("x", i), "south"))

        parts, far, near = _cylinder(frame)
        items.extend(parts)
        axis = _column(frame, 2)
        direction = axis if linkage.bodies[i - 1].axis > 0 else (-axis[0], -axis[1], -axis[2])
        base = _add(frame.origin, direction, _JOINT_LENGTH / 2)
        tip = _add(frame.origin, direction, _AXIS_ARROW)
        items.append(
            (
                _depth(tip) + 0.02,
                Line(project(base), project(tip), _AXIS_COLOUR, 0.035, arrow=True, kind="axis", index=i),
            )
        )
        points.extend([project(far), project(near), project(tip)])
        labels.append(
            (
                _offset(project(tip), _away(project(frame.origin), project(tip), 0.09)),
                _symbol("z" if linkage.bodies[i - 1].axis > 0 else "-z", i),  # the arrow's own name
                _anchor(project(frame.origin), project(tip)),
            )
        )

        items.append((_depth(frame.origin) + 0.03, Dot(project(frame.origin), 0.025, "joint", i)))
        items.append((_depth(frame.cog) + 0.04, Dot(project(frame.cog), _COG_RADIUS, "cog", i)))
        points.append(project(frame.cog))

    first = project(placed[0].origin)
    ground_y = min(p[1] for p in points if abs(p[0] - first[0]) < 0.4) - 0.12
    ground = Ground((first[0] - 0.28, ground_y), (first[0] + 0.28, ground_y))
    items.insert(0, (-1e9, ground))
    points.extend([(first[0] - 0.32, ground_y - 0.12), (first[0] + 0.32, ground_y)])

    # The base axes, to the left of everything else (labels included): x_0, y_0, z_0.
    low_u = min([p[0] for p in points] + [at[0] - 0.3 for at, _, _ in labels])
    corner = (low_u - 0.75, ground_y + 0.05)
    for axis3, name in (((1.0, 0.0, 0.0), "x"), ((0.0, 1.0, 0.0), "y"), ((0.0, 0.0, 1.0), "z")):
        direction = project(axis3)
        tip = (corner[0] + _TRIAD * direction[0], corner[1] + _TRIAD * direction[1])
        items.append((1e9, Line(corner, tip, _TRIAD_COLOUR, 0.022, arrow=True, kind="base-axis")))
        labels.append((_offset(tip, _away(corner, tip, 0.06)), _symbol(name, 0), _anchor(corner, tip)))
        points.append(tip)

    items.sort(key=lambda item: item[0])
    dots = [primitive for _, primitive in items if isinstance(primitive, Dot)]
    markers = [(d.centre, d.radius) for d in dots]
    cylinders = [(d.centre, _CYLINDER_REACH) for d in dots if d.kind == "joint"]  # a disc about each joint
    lines = [primitive for _, primitive in items if isinstance(primitive, Line)]
    lines.append(_ground_band(ground))  # labels keep off the ground too (mm3's z_2 sat on its hatching)
    primitives = [primitive for _, primitive in items] + _placed(_merge_labels(labels), markers, cylinders, lines)
    for label in primitives[len(items) :]:
        points.append((label.at[0] + 0.3, label.at[1] + 0.12))  # room for the text
        points.append((label.at[0] - 0.3, label.at[1] - 0.12))
    low = (min(p[0] for p in points), min(p[1] for p in points))
    high = (max(p[0] for p in points), max(p[1] for p in points))
    return Scene(tuple(primitives), low, high, _caption(spec), unit)


#: The ground's line and its hatching, in pixels: the line's width, and how far the hatching reaches below it.
_GROUND_PX = 2.5
_HATCH_PX = 9.0


def _ground_band(ground: Ground) -> Line:
    """The ground as the placer sees it: one line as wide as its line and hatching (drawn in pixels), along
    the middle of the two."""
    px = 1.0 / _PIXELS_PER_UNIT
    down = (_HATCH_PX - _GROUND_PX / 2) * px / 2
    width = (_HATCH_PX + _GROUND_PX / 2) * px
    return Line(_offset(ground.left, (0.0, -down)), _offset(ground.right, (0.0, -down)), "none", width, kind="ground")


def _caption(spec: ChainSpec) -> tuple[tuple[tuple[str, str], ...], ...]:
    """'Type' and the relation symbols, as the authors captioned their drawings; a tree's branches below."""
    relations = [r for r in spec.relations[1:] if r]
    first = (("Type ", "text"), *((notation.RELATION_LATEX[r], "relation") for r in relations))
    if not relations:
        first = (("One link", "text"),)
    lines: list[tuple[tuple[str, str], ...]] = [first]
    if spec.is_branched:
        lines.append(((f"tree: {notation.tree_note(spec)}", "text"),))
    return tuple(lines)


def _number(symbol: sp.Symbol, values: Mapping[sp.Symbol, float]) -> float:
    return float(values.get(symbol, 0.3))


def _offset(point: Point2, by: Point2) -> Point2:
    return (point[0] + by[0], point[1] + by[1])


def _away(origin: Point2, tip: Point2, distance: float) -> Point2:
    du, dv = tip[0] - origin[0], tip[1] - origin[1]
    norm = math.hypot(du, dv) or 1.0
    return (distance * du / norm, distance * dv / norm)


def _anchor(origin: Point2, tip: Point2) -> str:
    """The side of a label that faces the arrow it names."""
    du, dv = tip[0] - origin[0], tip[1] - origin[1]
    if abs(du) >= abs(dv):
        return "west" if du > 0 else "east"
    return "south" if dv > 0 else "north"


# ---------------------------------------------------------------------------------------------------
# SVG
# ---------------------------------------------------------------------------------------------------


def _fmt(value: float) -> str:
    text = f"{value:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _fmt_significant(value: float, digits: int = 3) -> str:
    """A positive number with at least `digits` significant digits, and at least two decimals as `_fmt` has
    (the same text as `_fmt` from 1 up): the unit of a TikZ picture, which `_fmt` would round to 0 below
    0.005 and which every coordinate is multiplied by, so it may not be rounded much."""
    decimals = max(2, digits - 1 - math.floor(math.log10(value)))
    text = f"{value:.{decimals}f}".rstrip("0").rstrip(".")
    return text or "0"


@dataclass(frozen=True)
class _Canvas:
    scale: float
    origin: Point2  # pixel position of projected (0, 0)
    size: Point2

    def px(self, point: Point2) -> Point2:
        return (self.origin[0] + self.scale * point[0], self.origin[1] - self.scale * point[1])


def _caption_width_px(drawn: Scene) -> float:
    return max((0.5 * _FONT_PX * sum(len(text) for text, _ in line) for line in drawn.caption), default=0.0)


def _canvas(drawn: Scene) -> _Canvas:
    width_units = drawn.high[0] - drawn.low[0]
    height_units = drawn.high[1] - drawn.low[1]
    room_px = _MAX_HEIGHT_PX - 2 * _MARGIN_PX - _CAPTION_LINE_PX * len(drawn.caption)
    scale = min(
        _PIXELS_PER_UNIT,
        (_MAX_WIDTH_PX - 2 * _MARGIN_PX) / max(width_units, 1e-9),
        room_px / max(height_units, 1e-9),
    )
    width = max(width_units * scale, _caption_width_px(drawn)) + 2 * _MARGIN_PX
    shift = (width - 2 * _MARGIN_PX - width_units * scale) / 2  # centre the chain over a wider caption
    height = height_units * scale + 2 * _MARGIN_PX + _CAPTION_LINE_PX * len(drawn.caption)
    origin = (_MARGIN_PX + shift - drawn.low[0] * scale, _MARGIN_PX + drawn.high[1] * scale)
    return _Canvas(scale, (round(origin[0], 2), round(origin[1], 2)), (math.ceil(width), math.ceil(height)))


_SVG_ANCHOR = {"west": "start", "south west": "start", "east": "end", "north": "middle", "south": "middle"}
_SVG_BASELINE = {"north": 0.85, "south": -0.15, "west": 0.35, "east": 0.35, "south west": -0.1}


def _svg_text(runs: Iterable[tuple[str, str]]) -> str:
    """tspans for runs of text; plain text and relation symbols are joined into one (rsvg drops the spaces
    at the ends of a tspan)."""
    merged: list[tuple[str, str]] = []
    for text, kind in runs:
        if kind == "relation":
            text, kind = _UNICODE_RELATION.get(text, text), "text"
        if merged and kind == "text" and merged[-1][1] == "text":
            merged[-1] = (merged[-1][0] + text, "text")
        else:
            merged.append((text, kind))
    out = []
    for text, kind in merged:
        text = _escape(text)
        if kind == "math":  # a minus sign, not a hyphen
            out.append(f'<tspan font-style="italic">{text.replace("-", chr(0x2212))}</tspan>')
        elif kind == "sub":
            out.append(f'<tspan font-size="70%" dy="4">{text}</tspan><tspan dy="-4"> </tspan>')
        else:
            out.append(f"<tspan>{text}</tspan>")
    return "".join(out)


_UNICODE_RELATION = {r"\parallel": "\u2225", r"\perp": "\u22a5", r"\perp_z": "\u22a5z"}


def svg(drawn: Scene, title: str) -> str:
    """The drawing as a standalone SVG document."""
    canvas = _canvas(drawn)
    width, height = canvas.size
    unit = "" if drawn.unit == 1.0 else f' data-unit="{drawn.unit!r}"'
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<!-- Do not edit! This file may get overwritten, make edits on a copy. -->",
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" data-scale="{_fmt(canvas.scale)}" '
        f'data-origin="{_fmt(canvas.origin[0])} {_fmt(canvas.origin[1])}"{unit}>',
        f"<title>{_escape(title)}</title>",
        "<defs>",
        '<marker id="arrow" viewBox="0 0 10 10" refX="7" refY="5" markerWidth="4" markerHeight="4" '
        'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="context-stroke"/></marker>',
        f'<marker id="arrow-axis" viewBox="0 0 10 10" refX="7" refY="5" markerWidth="3.2" markerHeight="3.2" '
        f'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="{_AXIS_COLOUR}"/></marker>',
        f'<marker id="arrow-base" viewBox="0 0 10 10" refX="7" refY="5" markerWidth="4" markerHeight="4" '
        f'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="{_TRIAD_COLOUR}"/></marker>',
        "</defs>",
        f'<rect width="{width}" height="{height}" fill="white"/>',
    ]
    for primitive in drawn.primitives:
        lines.append(_svg_primitive(primitive, canvas))
    for k, caption in enumerate(drawn.caption):
        caption_y = height - 10 - _CAPTION_LINE_PX * (len(drawn.caption) - 1 - k)
        lines.append(
            f'<text class="caption" x="{_fmt(width / 2)}" y="{_fmt(caption_y)}" text-anchor="middle" '
            f'font-family="serif" font-size="{_fmt(_FONT_PX)}">{_svg_text(caption)}</text>'
        )
    lines.append("</svg>")
    return "\n".join(lines) + "\n"


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _element(tag: str, body: str = "", **attributes: object) -> str:
    """<tag a="..." ...>body</tag> (or self-closing); attribute names with _ become -, numbers are rounded."""
    parts = []
    for key, value in attributes.items():
        text = _fmt(value) if isinstance(value, float) else str(value)
        parts.append(f'{key.rstrip("_").replace("_", "-")}="{text}"')
    opening = f"<{tag} {' '.join(parts)}"
    return f"{opening}>{body}</{tag}>" if body else f"{opening}/>"


def _svg_primitive(primitive: Primitive, canvas: _Canvas) -> str:
    s = canvas.scale
    if isinstance(primitive, Line):
        (x1, y1), (x2, y2) = canvas.px(primitive.start), canvas.px(primitive.end)
        extra: dict[str, object] = {"data_index": primitive.index} if primitive.index else {}
        if primitive.arrow:
            extra["marker_end"] = "url(#arrow-axis)" if primitive.kind == "axis" else "url(#arrow-base)"
        return _element(
            "line", class_=primitive.kind, x1=x1, y1=y1, x2=x2, y2=y2, stroke=primitive.colour,
            stroke_width=primitive.width * s, stroke_linecap="round", **extra,
        )  # fmt: skip
    if isinstance(primitive, Ellipse):
        cx, cy = canvas.px(primitive.centre)
        return _element(
            "ellipse", class_=primitive.kind, data_index=primitive.index, cx=cx, cy=cy,
            rx=primitive.radii[0] * s, ry=max(primitive.radii[1] * s, 0.01),
            transform=f"rotate({_fmt(-primitive.angle)} {_fmt(cx)} {_fmt(cy)})", fill="white", stroke="black",
            stroke_width=_OUTLINE_PX,
        )  # fmt: skip
    if isinstance(primitive, Polygon):
        a, b, c, d = (canvas.px(p) for p in primitive.points)
        points = " ".join(f"{_fmt(x)},{_fmt(y)}" for x, y in (a, b, c, d))
        outline = {"stroke": "black", "stroke_width": _OUTLINE_PX}
        body = (
            _element("polygon", points=points, fill="white")
            + _element("line", x1=a[0], y1=a[1], x2=d[0], y2=d[1], **outline)
            + _element("line", x1=b[0], y1=b[1], x2=c[0], y2=c[1], **outline)
        )
        return _element("g", body, class_=primitive.kind, data_index=primitive.index)
    if isinstance(primitive, Dot):
        cx, cy = canvas.px(primitive.centre)
        r = primitive.radius * s
        if primitive.kind == "joint":
            return _element("circle", class_="joint", data_index=primitive.index, cx=cx, cy=cy, r=r, fill="black")
        disc = _element(
            "circle", class_="cog", data_index=primitive.index, cx=cx, cy=cy, r=r, fill="white", stroke="black",
            stroke_width=_COG_OUTLINE_PX,
        )  # fmt: skip
        quarters = " ".join(
            f"M {_fmt(cx)} {_fmt(cy)} L {_fmt(cx + sign * r)} {_fmt(cy)} "
            f"A {_fmt(r)} {_fmt(r)} 0 0 1 {_fmt(cx)} {_fmt(cy + sign * r)} Z"
            for sign in (1, -1)
        )
        return _element("g", disc + _element("path", d=quarters, fill="black"), class_="cog-marker")
    if isinstance(primitive, Label):
        x, y = canvas.px(primitive.at)
        baseline = _SVG_BASELINE.get(primitive.anchor, 0.35) * _FONT_PX
        return _element(
            "text", _svg_text(primitive.runs), class_="label", x=x, y=y + baseline,
            text_anchor=_SVG_ANCHOR.get(primitive.anchor, "start"), font_family="serif", font_size=_FONT_PX,
        )  # fmt: skip
    if isinstance(primitive, Ground):
        (x1, y1), (x2, y2) = canvas.px(primitive.left), canvas.px(primitive.right)
        steps = [x1 + k * (x2 - x1) / 8 for k in range(1, 9)]
        hatch = " ".join(f"M {_fmt(x)} {_fmt(y1)} l -7 {_fmt(_HATCH_PX)}" for x in steps)
        body = _element("path", d=hatch, stroke="#2e7d32", stroke_width=1) + _element(
            "line", x1=x1, y1=y1, x2=x2, y2=y2, stroke="#2e7d32", stroke_width=_GROUND_PX
        )
        return _element("g", body, class_="ground")
    raise TypeError(primitive)


# ---------------------------------------------------------------------------------------------------
# TikZ
# ---------------------------------------------------------------------------------------------------


def _tikz_text(runs: Iterable[tuple[str, str]]) -> str:
    out = []
    for text, kind in runs:
        if kind == "math":
            out.append(f"${text}")
        elif kind == "sub":
            out.append(f"_{{{text}}}$")
        elif kind == "relation":
            out.append(f"${text}$")
        else:
            out.append(text.replace("_", r"\_"))
    return "".join(out).replace("$$", "")


def tikz(drawn: Scene) -> str:
    """The drawing as a tikzpicture (needs the tikz package and its arrows.meta library), the SVG's twin:
    the same primitives, strokes and text in the same proportions."""
    canvas = _canvas(drawn)
    unit = _fmt_significant(canvas.scale * _TIKZ_CM_PER_PX)
    colours = {_LINK_COLOUR: "chaindynlink", _AXIS_COLOUR: "chaindynaxis", _TRIAD_COLOUR: "chaindynbase"}
    lines = [
        rf"\begin{{tikzpicture}}[x={unit}cm,y={unit}cm,line join=round,font=\small]",
        *(rf"\definecolor{{{name}}}{{HTML}}{{{colour[1:]}}}" for colour, name in colours.items()),
    ]

    def p(point: Point2) -> str:
        return f"({_fmt(point[0])},{_fmt(point[1])})"

    def pt(px: float) -> str:
        return f"{_fmt(px * _TIKZ_PT_PER_PX)}pt"

    outline = f"line width={pt(_OUTLINE_PX)}"
    for primitive in drawn.primitives:
        if isinstance(primitive, Line):
            arrow = ",-{Latex[length=2mm]}" if primitive.arrow else ""
            colour = colours.get(primitive.colour, "black")
            lines.append(
                rf"\draw[{colour},line width={pt(primitive.width * canvas.scale)},line cap=round{arrow}] "
                f"{p(primitive.start)} -- {p(primitive.end)};"
            )
        elif isinstance(primitive, Ellipse):
            turn = f"rotate around={{{_fmt(primitive.angle)}:{p(primitive.centre)}}}"
            radii = f"({_fmt(primitive.radii[0])} and {_fmt(max(primitive.radii[1], 1e-3))})"
            lines.append(rf"\filldraw[fill=white,draw=black,{outline},{turn}] {p(primitive.centre)} ellipse {radii};")
        elif isinstance(primitive, Polygon):
            a, b, c, d = primitive.points
            lines.append(rf"\fill[white] {p(a)} -- {p(b)} -- {p(c)} -- {p(d)} -- cycle;")
            lines.append(rf"\draw[{outline}] {p(a)} -- {p(d)} {p(b)} -- {p(c)};")
        elif isinstance(primitive, Dot):
            r, centre = _fmt(primitive.radius), p(primitive.centre)
            if primitive.kind == "joint":
                lines.append(rf"\fill {centre} circle ({r});")
            else:
                lines.append(
                    rf"\filldraw[fill=white,draw=black,line width={pt(_COG_OUTLINE_PX)}] {centre} circle ({r});"
                )
                lines.append(rf"\fill {centre} -- ++(0:{r}) arc (0:-90:{r}) -- cycle;")
                lines.append(rf"\fill {centre} -- ++(180:{r}) arc (180:90:{r}) -- cycle;")
        elif isinstance(primitive, Label):
            text = _tikz_text(primitive.runs)
            lines.append(rf"\node[anchor={primitive.anchor},inner sep=1pt] at {p(primitive.at)} {{{text}}};")
        elif isinstance(primitive, Ground):
            (x1, y), (x2, _) = primitive.left, primitive.right
            ground = rf"\draw[green!50!black,line width={pt(_GROUND_PX)}]"
            lines.append(f"{ground} {p(primitive.left)} -- {p(primitive.right)};")
            for k in range(1, 9):
                x = x1 + k * (x2 - x1) / 8
                step = f"++({_fmt(-7 / canvas.scale)},{_fmt(-_HATCH_PX / canvas.scale)})"
                lines.append(rf"\draw[green!50!black,line width={pt(1)}] {p((x, y))} -- {step};")
    centre_u = (drawn.low[0] + drawn.high[0]) / 2
    caption = r"\\".join(_tikz_text(line) for line in drawn.caption)
    lines.append(rf"\node[anchor=north,align=center] at {p((centre_u, drawn.low[1] - 0.05))} {{{caption}}};")
    lines.append(r"\end{tikzpicture}")
    return "\n".join(lines)
