"""A chain's drawing is the same whatever the unit of the lengths its spec gives (`values`, numbers in `at`).

The drawing's glyphs (joint cylinders, axis arrows, COG markers, labels) have fixed sizes made for links
about 1 long, so the drawing measures the chain in its own unit (`drawing.length_unit`). Before it did, a
chain in millimetres or larger overflowed TeX's dimensions (``! Dimension too large``, from a hatch step of
the ground) or came out as a picture of x=0cm with zero stroke widths, and a small real arm (SO-101, links
of a few centimetres) had its cylinders, arrows and labels piled on each other. One chain is written here in
metres (SO-101-like, about 0.1), millimetres, 1e6 and 1e20 times that, and 1e-3 times (lengths about
1e-4); the audit's own chains and the SO-101 import (example-robot-data) come with them.
"""

from __future__ import annotations

import importlib.metadata
import math
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import test_documents
from ci import missing
from click.testing import CliRunner

from chaindyn_cli import load_spec
from chaindyn_cli.cli import main
from chaindyn_cli.engine.kinematics import frames
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.publish import drawing

#: One chain (an offset joint 2, a COG off its link, a mass that is no length), lengths in metres.
METRES = {"L_1": 0.09, "d_2": 0.02, "L_2": 0.12, "xcog2": 0.06, "ycog2": 0.01, "zcog2": -0.015, "L_3": 0.1}
CHAIN = """\
name: {name}
links:
  - {{}}
  - {{relation: perp, offset: d, cog: [xcog2, ycog2, zcog2]}}
  - {{relation: par, at: [{at}, 0, 0]}}
values: {{{values}, m_2: 1.5}}
"""
#: The chain's lengths in metres times these.
UNITS = {"metres": 1.0, "millimetres": 1e3, "huge": 1e6, "huger": 1e20, "tiny": 1e-3}
#: The audit's chains: two links of 1e6 (pdflatex stopped: Dimension too large), a UR5 in millimetres.
AUDIT = {
    "big2": "name: big2\nlinks: [{}, {relation: par}]\nvalues: {L_1: 1000000, L_2: 1000000}\n",
    "mm3": "name: mm3\nlinks: [{}, {relation: perp}, {relation: par}]\nvalues: {L_1: 89, L_2: 425, L_3: 392}\n",
}
SO101 = "so_arm_description/urdf/so101.urdf"


def number(value: float) -> str:
    return f"{value:.6e}"  # YAML reads 1.200000e-04 as a number (1.2e-4, without the point, as text)


def chain_text(unit: str) -> str:
    factor = UNITS[unit]
    values = ", ".join(f"{name}: {number(factor * v)}" for name, v in METRES.items())
    return CHAIN.format(name=f"scale{unit}", at=number(factor * 0.11), values=values)


def spec_file(folder: Path, name: str) -> Path:
    """The spec of a row of the tables below, written to a file: a unit of the chain, an audit chain, or the
    SO-101 import (skipped without example-robot-data, failed under CI)."""
    path = folder / f"{name}.yaml"
    if name == "so101":
        from chaindyn_cli.model.urdf import import_urdf

        path.write_text(import_urdf(robots() / SO101).text)
    else:
        path.write_text(chain_text(name) if name in UNITS else AUDIT[name])
    return path


def robots() -> Path:
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        files = []
    marker = next((f for f in files if str(f).endswith(SO101)), None)
    if marker is None:
        missing(f"example-robot-data is not installed, or has no {SO101} (test extras)")
    return Path(str(marker.locate())).parents[2]


ALL = [*UNITS, *AUDIT]


@pytest.mark.parametrize("name", [*ALL, "so101"])
def test_the_tex_drawing_compiles_in_the_standalone_pdf(tmp_path: Path, name: str) -> None:
    """derive --pdf sets the .tex, TikZ drawing and all, with pdflatex: no TeX error for any unit."""
    if shutil.which("pdflatex") is None:
        missing("pdflatex not installed (Debian: texlive-latex-base texlive-latex-recommended texlive-pictures)")
    spec = spec_file(tmp_path, name)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(out), "--pdf", "--format", "tex"])
    assert result.exit_code == 0, result.output
    pdfs = list(out.glob("*.pdf"))
    assert len(pdfs) == 1 and pdfs[0].read_bytes().startswith(b"%PDF"), sorted(p.name for p in out.iterdir())
    tex = next(out.glob("*.tex")).read_text()
    unit = re.search(r"\\begin\{tikzpicture\}\[x=([0-9.]+)cm,", tex)
    assert unit and float(unit.group(1)) >= 1.0, unit  # the chain's own unit: the drawing at its usual size


SVG = "{http://www.w3.org/2000/svg}"


@pytest.mark.parametrize("name", [*ALL, "so101"])
def test_the_svg_is_drawn_to_a_sane_scale_and_sits_on_the_kinematics(tmp_path: Path, name: str) -> None:
    """Non-zero scale, stroke widths and radii, the longest link about a drawing unit long; and every joint
    and COG where the forward kinematics (in the spec's unit) puts it, through data-scale, data-origin and
    data-unit (the spec's length per drawing unit)."""
    spec = load_spec(spec_file(tmp_path, name))
    root = ET.fromstring(drawing.svg(drawing.scene(spec), spec.name))
    scale = float(root.get("data-scale", "nan"))
    unit = float(root.get("data-unit", "1"))
    ox, oy = (float(v) for v in root.get("data-origin", "nan nan").split())
    assert 40 <= scale <= 90, scale
    for element in root.iter():
        for attribute in ("stroke-width", "r", "rx", "ry"):
            if element.get(attribute) is not None:
                assert float(element.get(attribute, "")) > 0, f"{element.tag} {attribute}={element.get(attribute)}"
    # the chain at the size its glyphs are made for: its longest link about 1 drawing unit, not a few pixels
    links = [e for e in root.iter(f"{SVG}line") if e.get("class") == "link"]
    longest = max(math.dist(*((float(e.get(f"x{k}", "")), float(e.get(f"y{k}", ""))) for k in "12")) for e in links)
    assert longest >= 0.5 * scale, f"the longest link is {longest} px long, at {scale} px per drawing unit"
    drawn = {
        (e.get("class"), int(e.get("data-index", "0"))): (float(e.get("cx", "nan")), float(e.get("cy", "nan")))
        for e in root.iter(f"{SVG}circle")
    }
    placed = frames(linkage_from_spec(spec), drawing.nominal_values(spec))
    assert sorted(drawn) == sorted((kind, f.index) for f in placed for kind in ("cog", "joint"))
    for frame in placed:
        for kind, point in (("joint", frame.origin), ("cog", frame.cog)):
            u, v = drawing.project([c / unit for c in point])
            want = (ox + scale * u, oy - scale * v)
            assert math.dist(drawn[kind, frame.index], want) < 0.02, f"{kind} {frame.index}: {drawn[kind, frame.index]}"


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def same_up_to_rounding(a: str, b: str) -> bool:
    """The same text, with numbers (rounded to 2 decimals where drawn) within one rounding step."""
    if NUMBER.split(a) != NUMBER.split(b):
        return False
    return all(abs(float(x) - float(y)) <= 0.0101 for x, y in zip(NUMBER.findall(a), NUMBER.findall(b)))


@pytest.mark.parametrize("unit", [u for u in UNITS if u != "metres"])
def test_a_chain_is_drawn_the_same_in_every_unit(tmp_path: Path, unit: str) -> None:
    """The chain in millimetres, 1e6 or 1e20 times metres or 1e-3 times: the drawing in metres, to the
    rounding, in the SVG (but for data-unit) and in the TikZ."""
    scenes = {u: drawing.scene(load_spec(spec_file(tmp_path, u))) for u in ("metres", unit)}
    svgs = {u: drawing.svg(s, "chain") for u, s in scenes.items()}
    plain = {u: re.sub(r' data-unit="[^"]*"', "", text) for u, text in svgs.items()}
    assert same_up_to_rounding(plain["metres"], plain[unit]), unit
    assert same_up_to_rounding(drawing.tikz(scenes["metres"]), drawing.tikz(scenes[unit])), unit
    units = {u: float(ET.fromstring(text).get("data-unit", "1")) for u, text in svgs.items()}
    assert math.isclose(units[unit] / units["metres"], UNITS[unit]), units


@pytest.mark.parametrize("name", [*ALL, "so101"])
def test_no_label_sits_on_a_marker_a_line_or_another_label(tmp_path: Path, name: str) -> None:
    """test_documents' checks of the committed chains' labels, on chains with lengths in other units: the
    SO-101 import had x1, x4, x5, x6 on the axis arrow of joint 1, among arrows sized for links of 1 m. The
    rendered one (the labels' ink as rsvg-convert draws it), and the placer's own box model."""
    spec = spec_file(tmp_path, name)
    test_documents.test_no_label_sits_on_a_marker_a_line_or_another_label(spec, tmp_path / "rendered")
    test_documents.test_label_boxes_keep_off_the_markers_the_lines_and_each_other(spec)


def test_a_tall_chain_is_shrunk_to_fit_and_its_tikz_compiles(tmp_path: Path) -> None:
    """300 joints stacked upright (`at: [0, 1, 0]`) are 300 link lengths tall: at the usual 2 cm a link
    that was 600 cm, past TeX's largest dimension (16383 pt). The picture is shrunk to a page's height, as a
    wide one is to its width, and its unit keeps three significant digits (rounded to two decimals it was
    0.04 cm for 0.0418 cm, 4 % off the strokes and text drawn in pt)."""
    pdflatex = shutil.which("pdflatex")
    if pdflatex is None:
        missing("pdflatex not installed (Debian: texlive-latex-base texlive-latex-recommended texlive-pictures)")
    links = ", ".join(["{}", *["{relation: par, at: [0, 1, 0]}"] * 299])
    path = tmp_path / "tall300.yaml"
    path.write_text(f"name: tall300\nlinks: [{links}]\n")
    scene = drawing.scene(load_spec(path))
    root = ET.fromstring(drawing.svg(scene, "tall300"))
    assert int(root.get("height", "0")) <= 640, root.get("height")
    tikz = drawing.tikz(scene)
    unit = re.search(r"\[x=([0-9.]+)cm,", tikz)
    assert unit and math.isclose(float(unit.group(1)), float(root.get("data-scale", "nan")) * 2 / 90, rel_tol=0.01)
    (tmp_path / "tall.tex").write_text(
        "\\documentclass{article}\n\\usepackage{tikz}\n\\usetikzlibrary{arrows.meta}\n"
        f"\\begin{{document}}\n{tikz}\n\\end{{document}}\n"
    )
    run = test_documents.run_pdflatex(pdflatex, tmp_path / "tall.tex")
    assert run.returncode == 0, "\n".join(line for line in run.stdout.splitlines() if line.startswith("!"))
