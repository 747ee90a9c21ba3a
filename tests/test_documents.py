"""Every committed document passes the reader its readers use, and so do a few extreme ones.

- .tex: pdflatex compiles each master (every chain file \\input, drawings in TikZ), with a table of contents,
  bookmarks, no overfull boxes and each chain's heading on the page of its first equation; a chain's own
  PDF comes from `chaindyn derive --pdf`.
- .md: GitHub's engine, cmark-gfm (PyPI cmarkgfm), hands every math block and inline math to the math
  renderer byte-identical to what we wrote, and KaTeX renders all of it.
- .org: Emacs (Org) exports every file to HTML and to LaTeX in one batch process; the HTML shows the
  options, has no literal \\[ and keeps our math as written; pdflatex compiles the exported LaTeX.
- The MATLAB blocks of every .md and .org run in order in Octave (one process for all files) and give the
  derivation's matrices at random angles and parameters.
- Every drawing (.svg) parses, rsvg-convert renders it, and its joints and COGs sit where the engine's
  forward kinematics puts them at zero angles, through the drawing's projection.

The committed output/ is copied to a temporary folder first (the readers write files beside their input).
A missing reader skips its test, except under CI (CI=true), where it fails: CI must run every check.
Readers come from Debian (texlive, emacs-nox, octave, librsvg2-bin, poppler-utils), PyPI (cmarkgfm, in the
test extras) and npm (KaTeX: `npm install --prefix tests`); `.ci/run` installs them all.
"""

from __future__ import annotations

import calendar
import html
import json
import math
import random
import re
import shutil
import subprocess
import time
import unicodedata
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from fractions import Fraction
from html.parser import HTMLParser
from pathlib import Path
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pytest
import sympy as sp
from ci import missing, require_module

from chaindyn_cli import ChainSpec, Derivation, LinkSpec, load_spec
from chaindyn_cli.engine.kinematics import frames
from chaindyn_cli.engine.regressor import BaseParameters, regressor
from chaindyn_cli.model import dates, symbols
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import Meta, parse_spec
from chaindyn_cli.pipeline import render_chain_files
from chaindyn_cli.publish import drawing, latex, render
from chaindyn_cli.publish.prose import ORG_JOINER
from chaindyn_cli.publish.render import render_index, render_master

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
OUTPUT = REPO / "output"
KATEX_SCRIPT = TESTS / "katex_check.mjs"
KATEX_PACKAGE = TESTS / "node_modules" / "katex"
EXTRA = "extra"  # the folder of the extreme documents


def require(available: bool, reason: str) -> None:
    """Skip without the tool; under CI a missing tool is a failure."""
    if not available:
        missing(reason)


def tool(name: str, package: str) -> str:
    found = shutil.which(name)
    require(found is not None, f"{name} not installed (Debian: {package})")
    assert found is not None
    return found


@pytest.mark.parametrize(("ci", "outcome"), [("true", pytest.fail.Exception), ("", pytest.skip.Exception)])
def test_missing_tool_fails_only_in_ci(monkeypatch: pytest.MonkeyPatch, ci: str, outcome: type) -> None:
    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome):
        require(False, "some tool not installed")


# ---------------------------------------------------------------------------------------------------
# The documents
# ---------------------------------------------------------------------------------------------------


def specs_by_name() -> dict[str, ChainSpec]:
    return {spec.name: spec for spec in (load_spec(p) for p in sorted((REPO / "specs").glob("**/*.yaml")))}


def huge_chain(derived: Callable[[ChainSpec], Derivation]) -> Derivation:
    """A real chain with one very long G_z entry (too wide for a line, too tall for a page), a 3 x 15 B and
    more than ten temporaries."""
    base = derived(load_spec(REPO / "specs" / "threelink" / "dneperppar3.yaml"))
    th, L, m = symbols.theta, symbols.length, symbols.mass
    huge = sp.Add(*(k * L(1) * m(2) * sp.cos(k * th(2) + th(3)) / (k + 1) for k in range(1, 120)))
    matrices = dict(base.matrices)
    matrices["G_z"] = sp.ImmutableMatrix([huge, 0, huge / 3])
    # 15 columns (B of a six-link chain): more than amsmath's 10, too wide even with temporaries only
    wide = [[-(i + 1) * L(1) * m(2) * sp.sin((j + 1) * th(2) - th(3)) for j in range(15)] for i in range(3)]
    matrices["B"] = sp.ImmutableMatrix(wide)
    spec = ChainSpec(name="hugeperppar3", title="huge entries", links=base.spec.links, meta=base.spec.meta)
    return Derivation(spec, base.constants, MappingProxyType(matrices), base.parameters)


def wide_chain(derived: Callable[[ChainSpec], Derivation]) -> Derivation:
    """A real chain with a made-up 3 x 24 B (the width of a four-link tree's Y_b with full inertia): too wide
    for the page even with its columns 1 pt apart, so it is set in smaller type."""
    base = derived(load_spec(REPO / "specs" / "threelink" / "dneperppar3.yaml"))
    th, L, m = symbols.theta, symbols.length, symbols.mass
    wide = [[-(i + 1) * L(1) * m(2) * sp.sin((j + 1) * th(2) - th(3)) for j in range(24)] for i in range(3)]
    matrices = dict(base.matrices) | {"B": sp.ImmutableMatrix(wide)}
    spec = ChainSpec(name="wideperppar3", title="a very wide B", links=base.spec.links, meta=base.spec.meta)
    return Derivation(spec, base.constants, MappingProxyType(matrices), base.parameters)


def extreme_chains(derived: Callable[[ChainSpec], Derivation]) -> list[Derivation]:
    return [huge_chain(derived), wide_chain(derived), one_link(derived), every_option(derived)]


#: The extreme documents whose matrices are made up for the layout: no torque to agree with.
MADE_UP = ("hugeperppar3", "wideperppar3")


def one_link(derived: Callable[[ChainSpec], Derivation]) -> Derivation:
    """One joint: no products of two rates, so no B."""
    links = (LinkSpec(1, 0, None, Fraction(1, 2)),)
    return derived(ChainSpec("onelink1", "one link", links, meta=Meta(datetime="01-Jan-2025 00:00:00")))


EVERY_OPTION = """\
name: options3
title: "every option _u_ *b* /i/ =v= ~c~ +s+ $d$ <b> |p| a^b"  # markup Org and LaTeX must show as written
links:
  - {offset: 0.1, zero: 30}
  - {relation: perpz, offset: d, axis: -1, cog: [0.1, y2, 1/4]}
  - {relation: par, at: [L_2, 0.2, h3], cog: vector}
cog: 0.5
inertia: full
gravity: g_z
values: {L_1: 0.3}
meta: {datetime: 01-Jan-2025 00:00:00}
"""


def every_option(derived: Callable[[ChainSpec], Derivation]) -> Derivation:
    """A chain that uses every spec option: offsets, a zero angle that is not a quarter turn (its fractions of
    more than 15 digits print rounded, and the readers' checks run on that), a reversed axis, COG vectors, a joint
    placed off the link line (by a length of its own, h3, drawn at a nominal length), full inertia, a number
    for a parameter, one gravity vector."""
    return derived(parse_spec(EVERY_OPTION, "options3.yaml"))


@pytest.fixture(scope="session")
def documents(tmp_path_factory: pytest.TempPathFactory, derived: Callable[[ChainSpec], Derivation]) -> Path:
    """A copy of the committed output/, plus a folder `extra` with extreme documents and their master."""
    if not (OUTPUT / "threelink").is_dir():
        pytest.skip("no committed output/ (run chaindyn regenerate)")
    root = tmp_path_factory.mktemp("documents")
    shutil.copytree(OUTPUT, root, dirs_exist_ok=True)
    chains = extreme_chains(derived)
    folder = root / EXTRA
    folder.mkdir()
    for d in chains:
        for name, text in render_chain_files(d, ("tex", "org", "md")).items():
            (folder / name).write_text(text, encoding="utf-8")
    (folder / f"{EXTRA}dynamics.tex").write_text(render_master("Extremes", chains, folder=EXTRA), encoding="utf-8")
    (folder / "README.md").write_text(render_index(chains, title="Extremes"), encoding="utf-8")
    return root


@pytest.fixture(scope="session")
def derivations(derived: Callable[[ChainSpec], Derivation]) -> dict[str, Derivation]:
    """The derivation behind every document, by chain name."""
    found = {name: derived(spec) for name, spec in specs_by_name().items()}
    for d in extreme_chains(derived):
        found[d.spec.name] = d
    return found


def chain_files(root: Path, suffix: str) -> list[Path]:
    return sorted(p for p in root.glob(f"*/*{suffix}") if p.name != "README.md" and "dynamics" not in p.name)


def test_the_committed_set_is_complete(documents: Path) -> None:
    names = set(specs_by_name())
    for suffix in (".tex", ".org", ".md", ".svg"):
        found = {p.stem for p in chain_files(documents, suffix) if p.parent.name != EXTRA}
        assert found == names, suffix


# ---------------------------------------------------------------------------------------------------
# LaTeX: the masters with pdflatex, a chain's own PDF
# ---------------------------------------------------------------------------------------------------


def run_pdflatex(pdflatex: str, tex: Path) -> subprocess.CompletedProcess[str]:
    """One pdflatex run over tex, in its folder, stopping at the first error; its log as text."""
    return subprocess.run(
        [pdflatex, "-interaction=nonstopmode", "-halt-on-error", tex.name],
        cwd=tex.parent,
        capture_output=True,
        text=True,
        errors="replace",
        timeout=300,
    )


def pages_text(pdf: Path) -> list[str]:
    run = subprocess.run(
        [tool("pdftotext", "poppler-utils"), "-layout", str(pdf), "-"], capture_output=True, text=True, check=True
    )
    return run.stdout.split("\f")


def bookmark_titles(out: Path) -> list[str]:
    """The titles of the PDF bookmarks hyperref writes to the .out file (UTF-16 in octal escapes)."""
    titles = []
    for raw in re.findall(r"\\BOOKMARK \[\d+\]\[-\]\{[^}]*\}\{(.*)\}\{[^}]*\}", out.read_text(encoding="latin-1")):
        data = re.sub(rb"\\([0-7]{3})", lambda m: bytes([int(m.group(1), 8)]), raw.encode("latin-1"))
        titles.append(data[2:].decode("utf-16-be") if data.startswith(b"\xfe\xff") else data.decode("latin-1"))
    return titles


def pdf_objects(pdf: Path) -> bytes:
    """A PDF's bytes with every Flate stream inflated (pdflatex packs the catalog into an object stream)."""
    data = pdf.read_bytes()
    inflated = [data]
    for stream in re.findall(rb"stream\r?\n(.*?)endstream", data, re.S):
        try:
            inflated.append(zlib.decompressobj().decompress(stream))
        except zlib.error:
            continue  # not Flate (an image, a font of its own kind)
    return b"\n".join(inflated)


def bitmap_fonts(pdf: Path) -> list[str]:
    """pdffonts' lines of a PDF's Type 3 fonts: bitmaps, blurred when zoomed and printed (LaTeX's default
    list bullet is TS1's, a 600 dpi bitmap where cm-super is not installed)."""
    run = subprocess.run([tool("pdffonts", "poppler-utils"), str(pdf)], capture_output=True, text=True, check=True)
    return [line for line in run.stdout.splitlines()[2:] if " Type 3 " in line]


def pdf_info(pdf: Path) -> dict[str, str]:
    """pdfinfo's fields of a PDF: Title, Pages, ..."""
    run = subprocess.run([tool("pdfinfo", "poppler-utils"), str(pdf)], capture_output=True, text=True, check=True)
    return dict(line.split(":", 1) for line in run.stdout.splitlines() if ":" in line)


def test_masters_compile_with_contents_bookmarks_and_no_orphaned_heading(documents: Path) -> None:
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    problems: list[str] = []
    for master in sorted(documents.glob("*/*dynamics.tex")):
        build = latex.compile_pdf(master)
        problems += [f"{master.name}: {line}" for line in build.overfull]
        names = re.findall(r"\\input\{([^}]*)\.tex\}", master.read_text(encoding="utf-8"))
        assert names, master
        contents = master.with_suffix(".toc").read_text(encoding="utf-8")
        bookmarks = "\n".join(bookmark_titles(master.with_suffix(".out")))
        pages = pages_text(build.pdf)
        for name in names:
            assert name in contents, f"{name} not in the contents"
            assert name in bookmarks, f"{name} has no bookmark"
            # The page with the chain's heading also shows its first equation (the equation of motion).
            heading = re.compile(rf"^\s*\d+\.\d+\s.*(?:\n.*)?\({re.escape(name)}\)\s*$", re.M)  # on 1 or 2 lines
            heading_pages = [text for text in pages if heading.search(text) and "Contents" not in text]
            assert heading_pages, f"{master.name}: no page has the heading of {name}"
            assert "Equation of motion" in heading_pages[0] and "τ" in heading_pages[0], f"{name}: heading alone"
        title = re.search(r"\\title\{(.*)\}", master.read_text(encoding="utf-8")).group(1)  # type: ignore[union-attr]
        assert pdf_info(build.pdf)["Title"].strip() == title, "the PDF's title is what its first page says"
        if master.parent.name != EXTRA:  # a title's TS1 characters (~, ^, <, | in text) are bitmaps there still
            assert bitmap_fonts(build.pdf) == [], master.name  # every list's bullet was one
        print(f"{master.name}: {build.pages} pages")
    assert not problems, "\n".join(problems)


def test_derive_pdf_gives_a_standalone_pdf_of_a_chain(tmp_path: Path) -> None:
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = REPO / "specs" / "twolink" / "dneperz2.yaml"
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "md"])
    assert result.exit_code == 0, result.output
    pdf = tmp_path / "dneperz2.pdf"
    assert pdf.read_bytes().startswith(b"%PDF")
    text = "\f".join(pages_text(pdf))
    assert "(dneperz2)" in text and "Equation of motion" in text and "Notation and conventions" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dneperz2.md", "dneperz2.pdf", "dneperz2.svg"]
    info = pdf_info(pdf)
    assert info["Title"].strip() == "perpz (dneperz2)"
    assert b"/PageMode/UseNone" in pdf_objects(pdf)  # no bookmarks, so no empty sidebar when it opens
    assert bitmap_fonts(pdf) == []  # the legend's bullets were a bitmap font


def test_derive_pdf_says_when_lines_run_wider_than_the_page(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """pdflatex's log says so; derive --pdf passes it on, as regenerate --pdf does for the masters (the
    build is stood in for: no committed chain overflows)."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    built = latex.BuiltPdf(b"%PDF-1.5", 3, ("Overfull \\hbox (75.0pt too wide) in paragraph at lines 93--95",) * 3)
    monkeypatch.setattr(latex, "build_pdf", lambda *args, **kwargs: built)
    spec = REPO / "specs" / "twolink" / "dneperz2.yaml"
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "md"])
    assert result.exit_code == 0, result.output
    assert "  dneperz2.pdf: 3 overfull boxes (lines wider than the page)\n" in result.output


def test_derive_pdf_of_code_alone_keeps_the_link_limit_and_writes_no_tex(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--pdf needs the closed form whatever --format says: the link limit holds (an 8-link chain was derived
    in-process, unlimited, with --format c --pdf --max-links 2), and the .tex made for it is not written
    unasked (the build is stood in for)."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    monkeypatch.setattr(latex, "build_pdf", lambda *args, **kwargs: latex.BuiltPdf(b"%PDF-1.5", 1, ()))
    long = tmp_path / "p8.yaml"
    long.write_text("name: p8\nlinks: [{}" + ", {relation: par}" * 7 + "]\n", encoding="utf-8")
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main, ["derive", str(long), "--format", "c", "--pdf", "--max-links", "2", "--out", str(out)]
    )
    assert result.exit_code == 2 and not out.exists()
    assert result.stderr.startswith(f"chaindyn: error: {long}: links: 8 links is more than the limit of 2 (")
    spec = REPO / "specs" / "twolink" / "dneperz2.yaml"
    result = CliRunner().invoke(main, ["derive", str(spec), "--format", "c", "--pdf", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["dneperz2.c", "dneperz2.h", "dneperz2.pdf"]
    assert "wrote dneperz2.h, dneperz2.c, dneperz2.pdf in" in result.output


def test_regenerate_pdf_leaves_pdfs_not_pdflatexs_notes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """regenerate --pdf builds each master before the set is written: the PDF lands in the set's folder and
    pdflatex's .aux, .log, .out and .toc never do; a build that fails writes nothing at all (the set stays
    as it was), and the error a character causes is read as the UTF-8 it is."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    (group / "a2.yaml").write_text("name: a2\nlinks: [{}, {relation: par}]\n", encoding="utf-8")
    out = tmp_path / "out"
    options = ["regenerate", "--specs", str(tmp_path / "specs"), "--out", str(out), "--pdf", "-q"]
    assert CliRunner().invoke(main, options).exit_code == 0
    assert (out / "g" / "gdynamics.pdf").is_file()
    assert not [p.name for p in (out / "g").iterdir() if p.suffix in (".aux", ".log", ".out", ".toc")]
    (group / "a2.yaml").write_text("name: a2\ntitle: arm 2\nlinks: [{}, {relation: par}]\n", encoding="utf-8")
    master = render.render_master  # a character pdflatex lacks, as no spec can put there any more
    monkeypatch.setattr(
        render,
        "render_master",
        lambda *args, **kwargs: master(*args, **kwargs).replace("\\end{document}", "∥\\end{document}"),
    )
    before = {p.name: p.read_bytes() for p in (out / "g").iterdir() if p.is_file()}
    failed = CliRunner().invoke(main, options)
    assert failed.exit_code == 2 and "∥" in failed.stderr and "â" not in failed.stderr, failed.stderr
    # all or nothing: the failed build wrote nothing (a2's new title is in no file), and no notes of pdflatex
    assert {p.name: p.read_bytes() for p in (out / "g").iterdir() if p.is_file()} == before


def test_a_pdf_is_the_same_file_on_every_run_without_source_date_epoch(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same specs give byte-identical files, PDFs too, with nothing set by the user: pdfTeX's dates (and the
    /ID made from them) are the document's own stamp, the spec's date or an unchanged file's clock stamp
    (regenerate --pdf and derive --pdf rewrote every PDF on every run, their dates the clock's)."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    monkeypatch.delenv("FORCE_SOURCE_DATE", raising=False)
    clock = iter(1742578380.0 + 3600 * k for k in range(100))  # each run an hour later
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(next(clock)))
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    (group / "a2.yaml").write_text(
        "name: a2\nlinks: [{}, {relation: par}]\nmeta: {datetime: 21-Mar-2024 17:33:00}\n", encoding="utf-8"
    )
    (group / "b2.yaml").write_text("name: b2\nlinks: [{}, {relation: perp}]\n", encoding="utf-8")  # the clock's
    out, derived = tmp_path / "out", tmp_path / "derived"
    regenerate = ["regenerate", "--specs", str(tmp_path / "specs"), "--out", str(out), "--pdf", "--no-cache"]
    derive = ["derive", str(group / "a2.yaml"), str(group / "b2.yaml"), "--format", "tex", "--pdf", "--out"]
    pdfs = [out / "g" / "gdynamics.pdf", derived / "a2.pdf", derived / "b2.pdf"]
    first = {}
    for run in range(2):
        result = CliRunner().invoke(main, regenerate)
        assert result.exit_code == 0, result.output
        assert result.output.endswith("; 0 changed\n") if run else "gdynamics.pdf" in result.output, result.output
        result = CliRunner().invoke(main, [*derive, str(derived)])
        assert result.exit_code == 0, result.output
        if run:
            assert "unchanged: a2.tex, a2.pdf" in result.output and "unchanged: b2.tex, b2.pdf" in result.output
            assert {pdf: pdf.read_bytes() for pdf in pdfs} == first
        first = {pdf: pdf.read_bytes() for pdf in pdfs}
    assert pdf_date(derived / "a2.pdf") == "21-Mar-2024 17:33:00"  # the spec's
    for pdf, chain in ((derived / "b2.pdf", derived / "b2.tex"), (out / "g" / "gdynamics.pdf", out / "g" / "b2.tex")):
        stamp = re.search(r"datetime=(.*)", chain.read_text(encoding="utf-8"))[1]  # type: ignore[index]
        assert pdf_date(pdf) == stamp  # the first run's clock, kept by the second; the master's newest chain's


def hourly_clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """No date but the clock's, and the clock an hour later at each run (one time() per run): the hours."""
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    monkeypatch.delenv("FORCE_SOURCE_DATE", raising=False)
    hours = [1742578380.0 + 3600 * k for k in range(3)]
    clock = iter(hours)
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(next(clock)))
    return hours


@pytest.mark.parametrize("formats", ["json", "py"])
def test_a_pdf_without_its_documents_keeps_its_stamp_while_unchanged(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, formats: str
) -> None:
    """derive --pdf with no document written (json, code) on a spec without a date: no document keeps the clock
    stamp, so the PDF keeps its own (its CreationDate) while the PDF built with it is the same file; a changed
    chain gets this run's (every run rewrote the PDF, stamped with its clock)."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    hours = hourly_clock(monkeypatch)
    spec, out = tmp_path / "b2.yaml", tmp_path / "out"
    spec.write_text("name: b2\nlinks: [{}, {relation: perp}]\n", encoding="utf-8")
    derive = ["derive", str(spec), "--format", formats, "--pdf", "--out", str(out)]
    first = CliRunner().invoke(main, derive)
    assert first.exit_code == 0 and "b2.pdf in" in first.output, first.output
    built = (out / "b2.pdf").read_bytes()
    again = CliRunner().invoke(main, derive)
    assert again.exit_code == 0, again.output
    assert "unchanged: " in again.output and "b2.pdf" in again.output.split("unchanged: ")[1], again.output
    assert (out / "b2.pdf").read_bytes() == built
    assert pdf_date(out / "b2.pdf") == dates.format_epoch(hours[0])
    spec.write_text("name: b2\ntitle: another arm\nlinks: [{}, {relation: perp}]\n", encoding="utf-8")
    changed = CliRunner().invoke(main, derive)
    assert changed.exit_code == 0 and "b2.pdf in" in changed.output, changed.output
    assert pdf_date(out / "b2.pdf") == dates.format_epoch(hours[2])  # this run's clock, not the old PDF's


@pytest.mark.parametrize(
    ("first", "then", "pdf"),
    [
        ("json", "json,tex", True),  # the PDF kept its own stamp, the new .tex had the clock's
        ("json", "tex,org,md", True),
        ("tex", "tex,md", True),  # the .tex kept its stamp, the new .md had the clock's
        ("tex", "tex,md", False),
    ],
)
def test_documents_written_beside_kept_files_bear_their_stamp(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, first: str, then: str, pdf: bool
) -> None:
    """derive (--pdf) on a spec without a date, documents added to an unchanged chain's files: the new documents
    bear the stamp the PDF (or a document) on disk keeps, not this run's clock, so the files written together
    share one stamp; and the next run rewrites nothing."""
    if pdf:
        tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    hours = hourly_clock(monkeypatch)
    spec, out = tmp_path / "b2.yaml", tmp_path / "out"
    spec.write_text("name: b2\nlinks: [{}, {relation: perp}]\n", encoding="utf-8")
    derive = ["derive", str(spec), *(["--pdf"] if pdf else []), "--out", str(out), "--format"]
    assert CliRunner().invoke(main, [*derive, first, "-q"]).exit_code == 0
    built = _files(out)
    added = CliRunner().invoke(main, [*derive, then])
    assert added.exit_code == 0, added.output
    assert {name: data for name, data in _files(out).items() if name in built} == built
    kept = dates.format_epoch(hours[0])
    documents = [out / f"b2.{fmt}" for fmt in then.split(",") if fmt != "json"]
    assert {path.name: set(dates.STAMP.findall(path.read_text(encoding="utf-8"))) for path in documents} == {
        path.name: {kept} for path in documents
    }
    assert not pdf or pdf_date(out / "b2.pdf") == kept
    before = _files(out)
    again = CliRunner().invoke(main, [*derive, then])
    assert again.exit_code == 0 and " wrote " not in again.output, again.output
    assert _files(out) == before


def _files(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in sorted(folder.iterdir())}


def pdf_date(pdf: Path) -> str:
    """A PDF's CreationDate (as pdfTeX writes it, D:20250321173300Z) as a stamp: 21-Mar-2025 17:33:00."""
    found = re.search(rb"/CreationDate \(D:(\d{14})Z\)", pdf_objects(pdf))
    assert found is not None, f"{pdf.name}: no CreationDate in UTC"
    return dates.format_epoch(calendar.timegm(time.strptime(found[1].decode(), "%Y%m%d%H%M%S")))


def test_every_character_a_title_or_header_field_may_have_is_typeset_by_pdflatex(tmp_path: Path) -> None:
    """The spec accepts beyond ASCII only the characters pdflatex has in LaTeX's default fonts: a master whose
    chain titles and header fields hold every one of them compiles, and the page shows them."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main
    from chaindyn_cli.model.spec import TEX_TEXT_RANGES

    extra = "".join(chr(c) for first, last in TEX_TEXT_RANGES for c in range(first, last + 1))
    ascii_text = "".join(map(chr, range(0x20, 0x7F))).replace("\\", "")  # a backslash is refused on its own
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    words = [extra[k : k + 8] for k in range(0, len(extra), 8)]  # words that the heading may break between
    pieces = [" ".join(words[k : k + 18]) for k in range(0, len(words), 18)] + [ascii_text]
    for k, piece in enumerate(pieces):
        text = json.dumps(piece, ensure_ascii=False)
        spec = f"name: a{k}\ntitle: {text}\nlinks: [{{}}]\nmeta:\n  mfilename: {text}\n"
        (group / f"a{k}.yaml").write_text(spec, encoding="utf-8")
    out = tmp_path / "out"
    options = ["regenerate", "--specs", str(tmp_path / "specs"), "--out", str(out), "--pdf", "-q"]
    result = CliRunner().invoke(main, options)
    assert result.exit_code == 0, result.output
    text = unicodedata.normalize("NFKC", "".join(pages_text(out / "g" / "gdynamics.pdf")))
    assert "mfilename=¡¢£¤¥" in text and "ABCDEFGHIJKLMNOPQRSTUVWXYZ" in text
    for word in ("ÄÅÆÇÈÉÊË", "ŅņŇňŌōŎŏ", "ŘřŚśŜŝŞş"):  # the text of accents on letters reads back composed
        assert word in words and unicodedata.normalize("NFKC", word) in text, word


LIGATURES = "a -- b ``c'' !`d ?`e ,,f 'g'"  # TeX joins -- `` '' !` ?` ,, into other glyphs; Org makes -- a dash
LEGEND_COMMAND = "chaindyn derive --pdf"


def org_export(org: Path, suffix: str) -> Path:
    """Where Emacs exports a chain's .org (its #+EXPORT_FILE_NAME): <name>+org.html, .tex, .pdf, beside the
    chain's own <name>.tex, which an export to <name>.tex overwrote (no chain's name has a +: not another
    chain's either, as <name>-org.tex was chain <name>-org's)."""
    return org.with_name(f"{org.stem}+org{suffix}")


def export_with_emacs(emacs: str, org: Path) -> str:
    """A chain's .org exported by Emacs to HTML and LaTeX (org_export names the files); the HTML page."""
    script = f"(progn (require 'ox-html) (require 'ox-latex) (find-file {json.dumps(str(org))})"
    script += " (org-html-export-to-html) (org-latex-export-to-latex))"
    run = subprocess.run([emacs, "--batch", "-Q", "--eval", script], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    return org_export(org, ".html").read_text(encoding="utf-8")


def seen(text: str) -> str:
    """HTML text as a reader sees it: its entities as characters, without the word joiners (invisible) by which
    an org title keeps Org from reading markup in it (prose.org_title_escape)."""
    return html.unescape(text).replace(ORG_JOINER, "")


def _words(text: str) -> str:
    return " ".join(unicodedata.normalize("NFKC", text).split())


def test_a_title_and_the_legend_command_read_as_written_in_every_reader(tmp_path: Path) -> None:
    """A title with TeX's ligatures and Org's special strings, and the command the legend names, come out as
    written: pdflatex (the chain's own PDF: pdftotext and the PDF's title), Emacs' HTML and LaTeX export
    (pdflatex on it), GitHub's Markdown."""
    pdflatex = tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    emacs = tool("emacs", "emacs-nox")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "lig2.yaml"
    title = json.dumps(LIGATURES)
    spec.write_text(f"name: lig2\ntitle: {title}\nlinks: [{{}}, {{relation: par}}]\n", encoding="utf-8")
    options = ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex,org,md"]
    result = CliRunner().invoke(main, options)
    assert result.exit_code == 0, result.output
    text = _words("".join(pages_text(tmp_path / "lig2.pdf")))
    assert f"{LIGATURES} (lig2)" in text and f"({LEGEND_COMMAND})" in text, text[:2000]
    assert pdf_info(tmp_path / "lig2.pdf")["Title"].strip() == f"{LIGATURES} (lig2)"

    org = tmp_path / "lig2.org"
    page = export_with_emacs(emacs, org)
    heading = re.search(r'<h1 class="title">(.*?)</h1>', page, re.S)
    assert heading and seen(heading[1]).endswith(f" {LIGATURES} (lig2)"), heading
    assert f"<code>{LEGEND_COMMAND}</code>" in page
    run = run_pdflatex(pdflatex, org_export(org, ".tex"))
    assert run.returncode == 0, run.stdout[-2000:]
    text = _words("".join(pages_text(org_export(org, ".pdf"))))
    assert f"{LIGATURES} (lig2)" in text and f"({LEGEND_COMMAND})" in text, text[:2000]
    assert pdf_info(org_export(org, ".pdf"))["Title"].strip().endswith(f"{LIGATURES} (lig2)")

    page = github_html((tmp_path / "lig2.md").read_text(encoding="utf-8"))
    heading = re.search(r"<h1>(.*?)</h1>", page, re.S)
    assert heading and html.unescape(heading[1]).endswith(f"{LIGATURES} (lig2)"), heading
    assert f"<code>{LEGEND_COMMAND}</code>" in page


#: Titles Org or TeX would show otherwise than written: Org's emphasis, math, objects (links, footnotes,
#: snippets, macros, dates, cookies, targets, inline code, sub- and superscripts) and special strings (-- ...),
#: TeX's ligatures and quotes, and ^ (which Org writes as LaTeX's accent \^{}).
HARD_TITLES = [
    "Arm|v2 [1/2] {{{x}}} a*b* under_score C++ -- x",
    "a -- b ``c'' !`d ?`e ,,f 'g' <<h>> i...",
    "*bold* /it/ _u_ =v= ~c~ +s+ **x** -*y*- (/z/)",
    "$x$ $$y$$ a $b$ c $ d $5 and $6 e$f$g",
    "[[x][click]] [fn::note] @@html:<b>b</b>@@ src_sh{ls} call_f() [2026-12-24] <2026-12-24> [50%] <<t>> <<<r>>>",
    "a^{b} c_{d} {}[] #1 %2 &3 ~4 x_{y}z a^b",
]


@pytest.mark.parametrize("title", HARD_TITLES)
def test_a_hard_title_is_shown_as_written_in_the_html_title_heading_and_pdf_of_the_org(
    tmp_path: Path, title: str
) -> None:
    """Emacs' HTML export builds <title> from the #+TITLE line's text as written (org-html--build-meta-info),
    where org_escape's entities and snippets showed (Arm\\vert{}v2, [@@latex:{}@@1/2]): the title's escape is
    the invisible word joiner alone, and <title>, the <h1> (no markup made of it) and the LaTeX export through
    pdflatex (its text and the PDF's title) show the title as written."""
    pdflatex = tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    emacs = tool("emacs", "emacs-nox")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "tt.yaml"
    spec.write_text(f"name: tt\ntitle: {json.dumps(title)}\nlinks: [{{}}, {{relation: par}}]\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--format", "org"])
    assert result.exit_code == 0, result.output
    shown = f"∥ {title} (tt)"
    org = tmp_path / "tt.org"
    page = export_with_emacs(emacs, org)
    head = re.search(r"<title>(.*?)</title>", page, re.S)[1]  # type: ignore[index]
    assert seen(head) == shown, head
    heading = re.search(r'<h1 class="title">(.*?)</h1>', page, re.S)[1]  # type: ignore[index]
    assert "<" not in heading and seen(heading) == shown, heading
    run = run_pdflatex(pdflatex, org_export(org, ".tex"))
    assert run.returncode == 0, run.stdout[-2000:]
    text = _words("".join(pages_text(org_export(org, ".pdf"))))
    assert f"{shown} 2" in text, text[:500]  # the title, then the date
    assert pdf_info(org_export(org, ".pdf"))["Title"].strip() == shown


#: Text Org reads as markup: a macro (one Emacs does not know stops the export), a link, a footnote, an export
#: snippet, inline code and a Babel call (which Emacs may run), a date, a cookie; an HTML entity for Markdown.
ORG_MARKUP = "price {{{foo}}} [[x][click]] [fn::note] @@html:<b>b</b>@@ src_sh{ls} call_f() [2026-12-24] [1/2] R&amp;D"
ORG_FIELD = r"run {{{x}}} [[y]] \alpha \\"  # a header field may hold a backslash: no entity, no line break


def test_org_markup_in_a_title_a_name_and_a_header_field_is_shown_as_written(tmp_path: Path) -> None:
    """Emacs' HTML export (the heading, the drawing's alt text, the header table, the drawing's link) and its
    LaTeX export through pdflatex, and GitHub's Markdown, show a title, a chain name with -- and a header
    field full of Org markup as written: no macro expanded (an unknown one aborted the export), no link,
    footnote, snippet or code made of them, and a " in the title leaves the <img> tag whole."""
    pdflatex = tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    emacs = tool("emacs", "emacs-nox")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    title = f'{ORG_MARKUP} "q"'
    spec = tmp_path / "markup.yaml"
    spec.write_text(
        f"name: arm--2\ntitle: {json.dumps(title)}\nlinks: [{{}}, {{relation: par}}]\n"
        f"meta: {{mfilename: {json.dumps(ORG_FIELD)}}}\n",
        encoding="utf-8",
    )
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--format", "org,md"])
    assert result.exit_code == 0, result.output
    heading = f"∥ {title} (arm--2)"
    org = tmp_path / "arm--2.org"
    page = export_with_emacs(emacs, org)
    shown = re.search(r'<h1 class="title">(.*?)</h1>', page, re.S)[1]  # type: ignore[index]
    assert seen(re.sub(r"<[^>]*>", "", shown)) == heading and "<a " not in shown, shown

    class Images(HTMLParser):
        alts: ClassVar[list[str | None]] = []

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            if tag == "img":
                self.alts.append(dict(attrs).get("alt"))

    images = Images()
    images.feed(page)
    assert images.alts == [f"{heading}: zero configuration"], images.alts
    cells = [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", page, re.S)]
    assert f"mfilename={ORG_FIELD}" in cells or ORG_FIELD in cells, cells
    assert ">arm--2.svg</a>" in page and "footnote" not in page
    run = run_pdflatex(pdflatex, org_export(org, ".tex"))
    assert run.returncode == 0, run.stdout[-2000:]
    text = _words("".join(pages_text(org_export(org, ".pdf"))))
    assert f"{_words(heading)} " in text, text[:1500]  # Org's LaTeX has T1 fonts: a " is one
    assert ORG_FIELD in text and "arm--2.svg" in text, text[:3000]

    page = github_html((tmp_path / "arm--2.md").read_text(encoding="utf-8"))
    shown = re.search(r"<h1>(.*?)</h1>", page, re.S)[1]  # type: ignore[index]
    assert html.unescape(shown) == heading, shown


def test_a_long_name_keeps_to_the_page_and_its_header_reads_back(tmp_path: Path) -> None:
    """An imported robot's name of 67 characters: the chain's PDF has no line off the page (the header's file
    line, a verbatim, ran 60 characters past it; the heading's typewriter name cannot break but after _ . -),
    and the .tex's header, its file line broken after the commas, reads back as the published one does."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.check.published import load_published
    from chaindyn_cli.cli import main

    name = "ur5_robot_shoulder_pan_to_wrist_3_joint_and_the_elbow_locked_too"
    spec = tmp_path / "long.yaml"
    title = "UR5 arm from the shoulder pan joint to the wrist, with the elbow locked for a test"
    spec.write_text(f"name: {name}\ntitle: {title}\nlinks: [{{}}, {{relation: perpz}}, {{relation: par}}]\n")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex"])
    assert result.exit_code == 0 and "overfull" not in result.output, result.output
    text = _words("".join(pages_text(tmp_path / f"{name}.pdf")))
    assert f"mfilename={name}, outfilename={name}.org, datetime=" in text, text[:1500]  # three lines
    assert f"({name})" in text.replace(" ", "")  # its own underscores, not rules copied as spaces
    assert pdf_info(tmp_path / f"{name}.pdf")["Title"].strip().endswith(f"({name})")
    published = load_published(tmp_path / f"{name}.tex", ())
    assert published.metadata["mfilename"] == name and published.metadata["outfilename"] == f"{name}.org"
    assert re.fullmatch(r"\d\d-[A-Z][a-z]{2}-\d{4} \d\d:\d\d:\d\d", published.metadata["datetime"])


def test_the_longest_name_keeps_to_the_page_in_the_pdf_and_the_master(tmp_path: Path) -> None:
    """A name of 100 letters, the limit: the header's verbatim lines break where they must, marked (fvextra,
    after an ASCII character: breakanywhere split a UTF-8 one's bytes), and the heading's typewriter name
    after any character; it ran 200 pt off the page in the chain's PDF, the master's heading and contents."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    name = "a" * 100
    (tmp_path / "s" / "g").mkdir(parents=True)
    spec = tmp_path / "s" / "g" / "long.yaml"
    spec.write_text(f"name: {name}\ntitle: the longest name\nlinks: [{{}}, {{relation: par}}]\n")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex"])
    assert result.exit_code == 0 and "overfull" not in result.output, result.output
    options = ["regenerate", "--specs", str(tmp_path / "s"), "--out", str(tmp_path / "o"), "--pdf", "--no-cache"]
    result = CliRunner().invoke(main, options)
    assert result.exit_code == 0 and "overfull" not in result.output, result.output
    assert name in "".join(_words("".join(pages_text(tmp_path / "o" / "g" / "gdynamics.pdf"))).split())


def test_a_seven_link_chains_order_of_the_products_in_b_keeps_to_the_page(tmp_path: Path) -> None:
    """The note on what the columns of B multiply lists a seven-link chain's 21 products, one formula that TeX
    could not break: it ran 107 pt off the page. pdflatex's log of the chain's PDF has no overfull box now."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "p7.yaml"
    spec.write_text("name: p7\nlinks: [{}" + ", {relation: par}" * 6 + "]\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex"])
    assert result.exit_code == 0, result.output
    assert "overfull" not in result.output, result.output
    text = "".join(_words("".join(pages_text(tmp_path / "p7.pdf"))).split())
    products = ",".join(f"θ̇{j}θ̇{k}" for j in range(1, 8) for k in range(j + 1, 8))
    assert f"ThecolumnsofBmultiply{products}(theproductsj<kinthisorder)." in text  # all 21, in order


def test_an_imported_robots_own_pdf_keeps_to_the_page(tmp_path: Path) -> None:
    """The SO-101 (example-robot-data), imported: its temporaries are products of 18-digit decimals, broken
    inside a bracket, and the coefficient and factors before the bracket (120 pt) went on a first line already
    full: pdflatex's log had 4 overfull boxes, up to 34.8 pt (layout._product_chunks). It has none now."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner
    from test_drawing_scale import SO101, robots

    from chaindyn_cli.cli import main
    from chaindyn_cli.model.urdf import import_urdf

    spec = tmp_path / "so101.yaml"
    spec.write_text(import_urdf(robots() / SO101).text, encoding="utf-8")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex"])
    assert result.exit_code == 0, result.output
    assert "overfull" not in result.output, result.output
    (pdf,) = tmp_path.glob("*.pdf")
    assert r"\bigl(" in pdf.with_suffix(".tex").read_text(encoding="utf-8")  # broken products are there


FIRST_FRAMES = {  # link 1 turned to the base, offset along its axis, a branch placed with at:
    "pp2": (
        "links: [{relation: perp}, {relation: par}]",
        "link1is⊥tothebase:R01=Rx(90◦)Rz(θ1)",
        "sharesthebaseorigin,R01=Rx(90◦)Rz(θ1)",
    ),
    "ur3": (
        "links: [{relation: perpz, offset: d_1}, {relation: par}, {relation: perp, parent: 1, at: [L_1, 0, h]}]",
        "link1is⊥ztothebase:R01=Ry(90◦)Rz(θ1)",
        "frame1sitsd1alongz1fromthebaseorigin,R01=Ry(90◦)Rz(θ1)",
    ),
}


@pytest.mark.parametrize("name", FIRST_FRAMES)
def test_the_notation_states_frame_1_and_the_placements_the_chain_has(tmp_path: Path, name: str) -> None:
    """A chain's own PDF (its legend, then the full notation) says how frame 1 sits on the base when link 1
    is turned to it, or its joint offset, and that a joint placed with at: is not at the end of its parent."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    links, legend, notation = FIRST_FRAMES[name]
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(f"name: {name}\ntitle: frames\n{links}\n", encoding="utf-8")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "tex"])
    assert result.exit_code == 0, result.output
    text = "".join(unicodedata.normalize("NFKC", "".join(pages_text(tmp_path / f"{name}.pdf"))).split())
    assert legend in text and notation in text, text
    assert "R01=Rz(θ1)" not in text
    if name == "ur3":
        assert "[Li,0,0],butforthejointsplacedwithat:below" in text
        assert "joint3sitsat(L1,0,h)inframe1(at:),notattheendoflink1" in text


def test_emacs_shows_an_org_title_as_written_in_the_html_title_and_in_latex(
    tmp_path: Path, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """Emacs 28's HTML export builds <title> from the #+TITLE as written: the relation symbols are Unicode there
    (not \\perp{}), and a URL in a title stays one (http://x, not a link to \\slash{}\\slash{}x); the LaTeX
    export typesets the symbols (newunicodechar) and pdflatex shows the title as the HTML does."""
    pdflatex = tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    emacs = tool("emacs", "emacs-nox")
    shutil.copy(OUTPUT / "threelink" / "dneperzpar3.org", tmp_path)
    spec = tmp_path / "url2.yaml"
    spec.write_text("name: url2\ntitle: see http://x/y\nlinks: [{}, {relation: perpz}]\n", encoding="utf-8")
    written = render_chain_files(derived(load_spec(spec)), ("org",))
    (tmp_path / "url2.org").write_text(written["url2.org"], encoding="utf-8")
    spec = tmp_path / "brk2.yaml"  # brackets and braces that begin no Org markup are not split (the <title>)
    spec.write_text("name: brk2\ntitle: Arm [v2] {a} x@y\nlinks: [{}, {relation: perpz}]\n", encoding="utf-8")
    written = render_chain_files(derived(load_spec(spec)), ("org",))
    (tmp_path / "brk2.org").write_text(written["brk2.org"], encoding="utf-8")
    titles = {
        "dneperzpar3": "⊥z∥ 3 link perpz parallel (dneperzpar3)",
        "url2": "⊥z see http://x/y (url2)",
        "brk2": "⊥z Arm [v2] {a} x@y (brk2)",
    }
    for name, title in titles.items():
        org = tmp_path / f"{name}.org"
        page = export_with_emacs(emacs, org)
        assert re.search(r"<title>(.*?)</title>", page)[1] == title  # type: ignore[index]
        heading = re.search(r'<h1 class="title">(.*?)</h1>', page, re.S)[1]  # type: ignore[index]
        assert html.unescape(re.sub(r"<[^>]*>", "", heading)) == title, heading
        if name == "url2":
            assert '<a href="http://x/y">http://x/y</a>' in heading
        run = run_pdflatex(pdflatex, org_export(org, ".tex"))
        assert run.returncode == 0, run.stdout[-2000:]
        assert pages_text(org_export(org, ".pdf"))[0].splitlines()[0].strip() == title
        assert pdf_info(org_export(org, ".pdf"))["Title"].strip() == title


def test_a_pdf_that_fails_says_what_stopped_pdflatex(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The error TeX stopped with (here a line longer than its buffer, which pdflatex prints only on stderr),
    named by the spec and the PDF, not a log in a temporary folder that is gone; nothing written."""
    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    monkeypatch.setenv("buf_size", "500")  # kpathsea reads texmf.cnf's variables from the environment too
    spec = REPO / "specs" / "twolink" / "dneperz2.yaml"
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--pdf", "--format", "md"])
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {spec}: dneperz2.pdf: pdflatex failed: ! Unable to read an entire line---bufsize=500.\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_an_entry_longer_than_a_tex_line_goes_on_in_continued_lines(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """TeX reads every line, comments too, whole into a buffer (200,000 characters in TeX Live; the closed form
    of a seven-joint arm had entries of 380,000, and pdflatex stopped). An entry longer than TEXT_LINE_LIMIT
    goes on in further % lines: pdflatex with a buffer a little above the limit, which the entry's single line
    would overflow, compiles the document; the tools' reader and Octave read the lines back as the entry."""
    from chaindyn_cli.check.published import parse_published_tex
    from chaindyn_cli.publish.layout import TEXT_LINE_LIMIT
    from chaindyn_cli.publish.render import render_standalone

    base = derived(load_spec(REPO / "specs" / "threelink" / "dneperppar3.yaml"))
    th, L, m = symbols.theta, symbols.length, symbols.mass
    long = sp.Add(*(k * L(1) * m(2) * sp.cos(k * th(2) + th(3)) for k in range(1, 650)))
    matrices = dict(base.matrices) | {"G_z": sp.ImmutableMatrix([long, 0, 0])}
    spec = ChainSpec(name="longperppar3", title="a long entry", links=base.spec.links, meta=base.spec.meta)
    d = Derivation(spec, base.constants, MappingProxyType(matrices), base.parameters)
    tex = render_chain_files(d, ("tex",))["longperppar3.tex"]
    lines = tex.splitlines()
    assert max(len(line) for line in lines) <= TEXT_LINE_LIMIT
    start = lines.index(r"\[G_z=")
    first = next(k for k in range(start, len(lines)) if lines[k].startswith("% "))
    entry = [lines[first]]
    while entry[-1].endswith(" ..."):
        entry.append(lines[first + len(entry)])
    assert len(entry) >= 3 and sum(map(len, entry)) > 2 * TEXT_LINE_LIMIT

    assert parse_published_tex(tex, "longperppar3.tex").matrices["G_z"] == d.matrices["G_z"]

    tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    monkeypatch.setenv("buf_size", str(TEXT_LINE_LIMIT + 1000))
    sources = {"longperppar3.tex": tex, "standalone.tex": render_standalone(d)}
    assert latex.build_pdf(sources, "standalone.tex").data.startswith(b"%PDF")

    octave = tool("octave-cli", "octave")
    values = {L(1): 0.7, m(2): 1.3, th(2): 0.4, th(3): -1.1}
    code = "\n".join(f"{symbol.name} = {value!r};" for symbol, value in values.items())
    code += "\nv = " + "\n".join(line[2:] for line in entry) + ";\nprintf('%.17g\\n', v);\n"
    (tmp_path / "entry.m").write_text(code, encoding="utf-8")
    run = subprocess.run([octave, "--no-gui", "--quiet", str(tmp_path / "entry.m")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) == pytest.approx(float(long.xreplace(values).evalf(30)), rel=1e-12)


# ---------------------------------------------------------------------------------------------------
# Markdown: cmark-gfm as on GitHub, then KaTeX
# ---------------------------------------------------------------------------------------------------

MATH_FENCE = re.compile(r"^```math\n(.*?)\n```$", re.S | re.M)
INLINE_MATH = re.compile(r"\$`([^`]+)`\$")
HTML_MATH_BLOCK = re.compile(r'<pre lang="math"><code>(.*?)</code></pre>', re.S)
HTML_INLINE_MATH = re.compile(r"\$<code>(.*?)</code>\$", re.S)


def github_html(text: str) -> str:
    cmarkgfm = require_module("cmarkgfm", "cmarkgfm is not installed (test extras)")
    from cmarkgfm.cmark import Options

    return cmarkgfm.github_flavored_markdown_to_html(text, options=Options.CMARK_OPT_GITHUB_PRE_LANG)


#: URLs in a title, with characters Markdown escapes: a scheme's (in capitals too) and a www one.
URL_TITLE = "see https://example.com/a_b~c*d#e[1]&x=$y, HTTP://X/y_z and www.example.org/~me_too"


def test_a_url_in_a_title_is_shown_as_written_by_github(
    tmp_path: Path, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """cmark-gfm's autolink takes a URL's characters from the source, backslash escapes and all: a title's
    https://example.com/a_b showed as https://example.com/a\\_b in the heading, the header table and the
    group's index. Each shows the title as written now."""
    require(_has_cmarkgfm(), "cmarkgfm not installed (pip install '.[test]')")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "url2.yaml"
    spec.write_text(f"name: url2\ntitle: {json.dumps(URL_TITLE)}\nlinks: [{{}}, {{relation: perpz}}]\n")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path), "--format", "md"])
    assert result.exit_code == 0, result.output

    def shown(fragment: str) -> str:
        return html.unescape(re.sub(r"<[^>]*>", "", fragment)).strip()

    page = github_html((tmp_path / "url2.md").read_text(encoding="utf-8"))
    assert shown(re.search(r"<h1>(.*?)</h1>", page, re.S)[1]) == f"⊥z {URL_TITLE} (url2)"  # type: ignore[index]
    assert shown(re.search(r"<td>title</td>\s*<td>(.*?)</td>", page, re.S)[1]) == URL_TITLE  # type: ignore[index]
    index = github_html(render_index([derived(load_spec(spec))]))
    cells = [shown(cell) for cell in re.findall(r"<td>(.*?)</td>", index, re.S)]
    assert URL_TITLE in cells, cells


def katex(items: list[dict[str, object]], *args: str) -> list[dict[str, object]]:
    node = tool("node", "nodejs")
    require(KATEX_PACKAGE.is_dir(), f"KaTeX not installed in {KATEX_PACKAGE.parent} (npm install --prefix tests)")
    run = subprocess.run(
        [node, str(KATEX_SCRIPT), *args], input=json.dumps(items), capture_output=True, text=True, timeout=600
    )
    out = [json.loads(line) for line in run.stdout.splitlines() if line.strip()]
    failures = sum("message" in item for item in out)
    # KaTeX ran over every item: its summary says how many, and the exit code is that of the failures (a script
    # that never ran - KaTeX not loading, an old Node - prints no failures, and must not pass for a clean run)
    summary = re.search(r"katex \S+: (\d+) formulas, (\d+) failures", run.stderr)
    assert summary is not None and run.returncode == (1 if failures else 0), f"KaTeX did not run: {run.stderr}"
    assert (int(summary[1]), int(summary[2])) == (len(items), failures), run.stderr
    return out


def test_markdown_math_reaches_the_renderer_as_written_and_katex_renders_it(documents: Path) -> None:
    require(_has_cmarkgfm(), "cmarkgfm not installed (pip install '.[test]')")
    formulas: list[dict[str, object]] = []
    where: list[str] = []
    problems: list[str] = []
    files = [*sorted(documents.glob("*/*.md")), REPO / "README.md"]
    for path in files:
        text = path.read_text(encoding="utf-8")
        written_blocks = MATH_FENCE.findall(text)
        written_inline = INLINE_MATH.findall(text)
        assert "$$" not in text, f"{path.name}: math outside ```math fences"
        assert path.parent == REPO or "\\[" not in text, f"{path.name}: LaTeX display outside ```math fences"
        rendered = github_html(text)
        blocks = [html.unescape(b).removesuffix("\n") for b in HTML_MATH_BLOCK.findall(rendered)]
        inline = [html.unescape(b) for b in HTML_INLINE_MATH.findall(rendered)]
        if blocks != written_blocks:
            problems.append(f"{path.name}: math blocks differ after cmark-gfm")
        if inline != written_inline:
            problems.append(f"{path.name}: inline math differs after cmark-gfm")
        if path.name != "README.md":
            assert written_blocks and written_inline, f"{path.name} has no math"
            rows = [b for b in written_blocks if r"\begin{bmatrix}" in b]
            assert rows and all(b.count("\\\\\n") == b.count("\\\\") for b in rows), f"{path.name}: a row a line"
        formulas += [{"tex": b, "display": True} for b in blocks] + [{"tex": i, "display": False} for i in inline]
        where += [path.name] * (len(blocks) + len(inline))
    failures = katex(formulas)
    problems += [f"{where[f['index']]}: KaTeX: {f['message']}" for f in failures]  # type: ignore[index]
    assert not problems, "\n".join(problems)
    print(f"{len(files)} Markdown files, {len(formulas)} formulas through cmark-gfm and KaTeX")


def _has_cmarkgfm() -> bool:
    try:
        import cmarkgfm  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------------------------------------------
# Org: Emacs exports to HTML and LaTeX; pdflatex on the LaTeX
# ---------------------------------------------------------------------------------------------------

EXPORT_ELISP = """
(require 'ox-html)
(require 'ox-latex)
(dolist (file (list {files}))
  (condition-case err
      (with-current-buffer (find-file-noselect file)
        (org-html-export-to-html)
        (org-latex-export-to-latex)
        (kill-buffer))
    (error (princ (format "CHAINDYN-EXPORT-ERROR %s: %S\\n" file err)))))
"""
EQUATION = re.compile(r"^\\begin\{equation\*\}\n.*?\n\\end\{equation\*\}$", re.S | re.M)


@pytest.fixture(scope="session")
def org_exports(documents: Path) -> list[Path]:
    """Every .org exported by one Emacs process; the list of .org files."""
    emacs = tool("emacs", "emacs-nox")
    files = sorted(documents.glob("*/*.org"))
    script = documents / "export.el"
    script.write_text(EXPORT_ELISP.format(files=" ".join(json.dumps(str(f)) for f in files)), encoding="utf-8")
    run = subprocess.run([emacs, "--batch", "-Q", "-l", str(script)], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    errors = [line for line in (run.stdout + run.stderr).splitlines() if "CHAINDYN-EXPORT-ERROR" in line]
    assert not errors, "\n".join(errors)
    return files


def test_emacs_exports_a_chain_beside_its_own_tex_and_leaves_that(org_exports: list[Path]) -> None:
    """Exported, a chain's .org becomes <name>+org.html and <name>+org.tex: Emacs' default, <name>.tex, was the
    chain's own document beside it, which one export to PDF overwrote with Org's LaTeX."""
    committed = 0
    for org in org_exports:
        assert org_export(org, ".html").is_file() and org_export(org, ".tex").is_file(), org.name
        original = OUTPUT / org.parent.name / f"{org.stem}.tex"
        if original.is_file():
            assert org.with_suffix(".tex").read_bytes() == original.read_bytes(), f"{org.name}: its .tex changed"
            committed += 1
    assert committed >= 100


def test_emacs_exports_no_file_of_another_chain(tmp_path: Path) -> None:
    """Chains arm and arm-org in one folder: arm.org exports to arm+org.*, which no chain's files are (a name
    has no +); with <name>-org it overwrote chain arm-org's own .tex."""
    emacs = tool("emacs", "emacs-nox")
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    for name, relation in (("arm", "par"), ("arm-org", "perp")):
        (tmp_path / f"{name}.yaml").write_text(f"name: {name}\nlinks: [{{}}, {{relation: {relation}}}]\n")
    specs = [str(tmp_path / "arm.yaml"), str(tmp_path / "arm-org.yaml")]
    result = CliRunner().invoke(main, ["derive", *specs, "--out", str(tmp_path), "--format", "tex,org"])
    assert result.exit_code == 0, result.output
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    export_with_emacs(emacs, tmp_path / "arm.org")
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert {name: data for name, data in after.items() if name in before} == before
    assert {"arm+org.html", "arm+org.tex"} <= set(after) - set(before)


def test_emacs_html_export_shows_the_options_and_the_math_as_written(
    org_exports: list[Path], derivations: dict[str, Derivation]
) -> None:
    problems: list[str] = []
    for org in org_exports:
        page = org_export(org, ".html").read_text(encoding="utf-8")
        source = org.read_text(encoding="utf-8")
        name = org.stem
        if "\\[" in page:
            problems.append(f"{org.name}: literal \\[ in the HTML")
        for equation in EQUATION.findall(source):
            if equation not in page:
                problems.append(f"{org.name}: an equation is not in the HTML as written: {equation[:80]}")
        spec = derivations[name].spec
        for key, value in (("cog", _cog(spec.cog)), ("inertia", str(spec.inertia)), ("gravity", spec.gravity)):
            shown = re.search(rf"<td[^>]*>{key}</td>\s*<td[^>]*>{re.escape(value)}</td>", page)
            if shown is None:
                problems.append(f"{org.name}: option {key}: {value} not shown on the page")
        author = re.search(r'<meta name="author" content="([^"]*)"', page)
        if author and author.group(1):
            problems.append(f"{org.name}: author {author.group(1)!r}")
        if "MathJax" not in page:
            problems.append(f"{org.name}: no MathJax for the math")
        if f'src="{name}.svg"' not in page:
            problems.append(f"{org.name}: the drawing is not on the page")
    assert not problems, "\n".join(problems)


def _cog(value: Fraction | str) -> str:
    if isinstance(value, str):
        return value
    return str(value.numerator) if value.denominator == 1 else repr(float(value))


def test_emacs_latex_export_compiles_with_pdflatex_within_the_page(org_exports: list[Path]) -> None:
    pdflatex = tool("pdflatex", "texlive-latex-base texlive-latex-recommended texlive-pictures")
    exported = [org_export(org, ".tex") for org in org_exports]
    for tex in exported:
        text = tex.read_text(encoding="utf-8")
        authors = re.findall(r"\\author\{([^}]*)\}", text) + re.findall(r"pdfauthor=\{([^}]*)\}", text)
        assert authors and not any(authors), f"{tex.name}: author {authors}"

    def compile_one(tex: Path) -> str | None:
        run = run_pdflatex(pdflatex, tex)
        if run.returncode != 0 or not tex.with_suffix(".pdf").is_file():
            errors = [line for line in run.stdout.splitlines() if line.startswith("!")]
            return f"{tex.parent.name}/{tex.name}: {errors[:2] or run.stdout[-500:]}"
        overfull = latex.OVERFULL.findall(tex.with_suffix(".log").read_text(encoding="latin-1"))
        if overfull:  # the .org sets the standalone page (10pt, 2 cm margins) and breaks long MATLAB lines
            return f"{tex.parent.name}/{tex.name}: {len(overfull)} overfull boxes: {overfull[0]}"
        if bitmaps := bitmap_fonts(tex.with_suffix(".pdf")):  # Org loads T1: without lmodern, EC bitmap fonts
            return f"{tex.parent.name}/{tex.name}: bitmap fonts: {bitmaps[0]}"
        return None

    with ThreadPoolExecutor(max_workers=2) as pool:
        problems = [p for p in pool.map(compile_one, exported) if p]
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------------------------------
# MATLAB blocks in Octave
# ---------------------------------------------------------------------------------------------------

MD_MATLAB = re.compile(r"^```matlab\n(.*?)^```$", re.S | re.M)
ORG_MATLAB = re.compile(r"^#\+begin_src matlab\n(.*?)^#\+end_src$", re.S | re.M)


def matlab_code(path: Path) -> str:
    text = path.read_text(encoding="utf-8")
    return "".join((MD_MATLAB if path.suffix == ".md" else ORG_MATLAB).findall(text))


def test_matlab_blocks_run_in_octave_and_give_the_derivation(
    documents: Path, derivations: dict[str, Derivation]
) -> None:
    """The blocks give the derivation's matrices, Y_b and the base parameters at random angles, rates,
    accelerations, gravity and parameters; and, from the document alone, Y_b beta is the torque
    M qdd + B [qd qd] + C [qd^2] + G g of the same document (gravity off the axes it shows)."""
    octave = tool("octave-cli", "octave")
    rng = random.Random(20250321)
    files = chain_files(documents, ".md") + chain_files(documents, ".org")
    script: list[str] = []
    expected: dict[tuple[str, str], list[float]] = {}
    for path in files:
        d = derivations[path.stem]
        n = d.spec.numlinks
        base = regressor(d).base
        tag = f"{path.parent.name}/{path.name}"
        point = {a: rng.uniform(-math.pi, math.pi) for a in d.angles}
        point |= {p: rng.uniform(0.3, 2.0) for p in sorted(d.parameters, key=str)}
        point |= {symbols.by_name(f"thetad_{i}"): rng.uniform(-2.0, 2.0) for i in range(1, n + 1)}
        point |= {symbols.by_name(f"thetadd_{i}"): rng.uniform(-3.0, 3.0) for i in range(1, n + 1)}
        point |= {symbols.by_name(f"g_{w}"): rng.uniform(-9.0, 9.0) for w in d.spec.gravity_axes}
        point |= {symbols.by_name(f"g_{w}"): 0.0 for w in "xyz" if w not in d.spec.gravity_axes}
        assignments = "\n".join(f"{symbol.name} = {value!r};" for symbol, value in point.items())
        shown = [name for name in d.published if d.matrices[name].cols]
        quantities = [*shown, "Y_b", *(b.name for b in base.parameters)]
        prints = "\n".join(f'printf("%s|{name}|%s\\n", tag, sprintf("%.17g,", {name}(:)));' for name in quantities)
        real = path.stem not in MADE_UP
        check = _torque_check(d, base) if real else ""
        script.append(
            f"clear;\ntag = '{tag}';\ntry\n{assignments}\n{matlab_code(path)}\n{prints}\n"
            f"{check}\ncatch err\nprintf('%s|ERROR|%s\\n', tag, err.message);\nend\n"
        )
        values = {symbol: sp.Float(value, 30) for symbol, value in point.items()}
        for name in shown:
            evaluated = d.expanded(name).xreplace(values).evalf(30)
            expected[(tag, name)] = [float(e) for e in evaluated.T]  # column-major, as M(:)
        expected[(tag, "Y_b")] = [float(e) for e in base.Y.xreplace(values).evalf(30).T]
        for beta in base.parameters:
            expected[(tag, beta.name)] = [float(base.definitions[beta].xreplace(values).evalf(30))]
        if real:
            expected[(tag, "tau")] = [0.0] * n
    source = documents / "blocks.m"
    source.write_text("\n".join(script), encoding="utf-8")
    run = subprocess.run([octave, "--no-gui", "--quiet", str(source)], capture_output=True, text=True, timeout=900)
    results: dict[tuple[str, str], list[float]] = {}
    problems = [f"octave exit {run.returncode}: {run.stderr[-1000:]}"] if run.returncode else []
    for line in run.stdout.splitlines():
        tag, name, values = line.split("|", 2)
        if name == "ERROR":
            problems.append(f"{tag}: {values}")
        else:
            results[(tag, name)] = [float(v) for v in values.rstrip(",").split(",")]
    for key, want in expected.items():
        got = results.get(key)
        scale = max([1.0, *(abs(w) for w in want)]) if key[1] == "tau" else 1.0
        if got is None:
            problems.append(f"{key}: not computed")
        elif len(got) != len(want) or any(abs(g - w) > 1e-9 * max(scale, abs(w)) for g, w in zip(got, want)):
            problems.append(f"{key}: Octave {got[:3]}..., expected {want[:3]}...")
    assert not problems, "\n".join(problems[:20])
    print(f"{len(files)} files, {len(results)} quantities agree")


def _torque_check(d: Derivation, base: BaseParameters) -> str:
    """Octave lines printing Y_b beta - (M qdd + B [qd qd] + C [qd^2] + G g), all from the document's blocks."""
    n = d.spec.numlinks
    vector = lambda names: "[" + "; ".join(names) + "]"
    qd = [f"thetad_{i}" for i in range(1, n + 1)]
    terms = [f"M*{vector([f'thetadd_{i}' for i in range(1, n + 1)])}", f"C*{vector([f'{r}^2' for r in qd])}"]
    if d.matrices["B"].cols:
        terms.append(f"B*{vector([f'{qd[j]}*{qd[k]}' for j in range(n) for k in range(j + 1, n)])}")
    terms += [f"G_{w}*g_{w}" for w in d.spec.gravity_axes]
    beta = vector([b.name for b in base.parameters])
    return f'tau = Y_b*{beta} - ({" + ".join(terms)});\nprintf("%s|tau|%s\\n", tag, sprintf("%.17g,", tau(:)));'


# ---------------------------------------------------------------------------------------------------
# Drawings
# ---------------------------------------------------------------------------------------------------


def test_drawings_parse_render_and_sit_on_the_forward_kinematics(
    documents: Path, derivations: dict[str, Derivation], tmp_path: Path
) -> None:
    rsvg = tool("rsvg-convert", "librsvg2-bin")
    drawings = chain_files(documents, ".svg")
    assert drawings
    for path in drawings:
        root = ET.parse(path).getroot()
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        scale = float(root.get("data-scale", "nan"))
        ox, oy = (float(v) for v in root.get("data-origin", "nan nan").split())
        unit = float(root.get("data-unit", "1"))  # the spec's length per drawing unit (drawing.length_unit)
        spec = derivations[path.stem].spec
        placed = frames(linkage_from_spec(spec), drawing.nominal_values(spec))

        circles = list(root.iter("{http://www.w3.org/2000/svg}circle"))
        joints, cogs = (
            {
                int(e.get("data-index", "0")): (float(e.get("cx", "nan")), float(e.get("cy", "nan")))
                for e in circles
                if e.get("class") == kind
            }
            for kind in ("joint", "cog")
        )
        assert sorted(joints) == sorted(cogs) == [f.index for f in placed], path.name
        for frame in placed:
            for kind, point, found in (("joint", frame.origin, joints), ("cog", frame.cog, cogs)):
                u, v = drawing.project([c / unit for c in point])
                want = (ox + scale * u, oy - scale * v)
                got = found[frame.index]
                assert math.dist(got, want) < 0.02, f"{path.name}: {kind} {frame.index} at {got}, kinematics {want}"
        png = tmp_path / f"{path.stem}.png"
        run = subprocess.run([rsvg, "-o", str(png), str(path)], capture_output=True, text=True, timeout=60)
        assert run.returncode == 0 and not run.stderr.strip(), f"{path.name}: {run.stderr}"
        assert png.read_bytes().startswith(b"\x89PNG"), path.name


def test_label_boxes_keep_off_the_markers_the_lines_and_each_other(spec_path: Path) -> None:
    """The placer's own promise, in its own model: every label's box (drawing.label_box, from its runs and
    anchor) against every marker's disc, 200 points along every line (and its width) and every other box.
    It shares label_box with the placer, so it cannot catch a wrong box model: the rendered check
    (test_no_label_sits_on_a_marker_a_line_or_another_label) does."""
    scene = drawing.scene(load_spec(spec_path))
    markers = [p for p in scene.primitives if isinstance(p, drawing.Dot)]
    lines = [p for p in scene.primitives if isinstance(p, drawing.Line)]
    labels = [p for p in scene.primitives if isinstance(p, drawing.Label)]
    assert labels and markers
    boxes = [drawing.label_box(label) for label in labels]
    text = lambda label: "".join(t for t, _ in label.runs)
    for label, box in zip(labels, boxes):
        for marker in markers:
            near = (min(max(marker.centre[0], box[0]), box[2]), min(max(marker.centre[1], box[1]), box[3]))
            assert math.dist(near, marker.centre) > marker.radius, (
                f"{spec_path.stem}: label {text(label)} over the {marker.kind} marker of link {marker.index}"
            )
        for line in lines:  # its drawn width too: a point within half of it of the box touches the label
            (u0, v0), (u1, v1) = line.start, line.end
            along = ((u0 + k / 200 * (u1 - u0), v0 + k / 200 * (v1 - v0)) for k in range(201))
            w = line.width / 2
            assert not any(box[0] - w < u < box[2] + w and box[1] - w < v < box[3] + w for u, v in along), (
                f"{spec_path.stem}: label {text(label)} on the {line.kind} line of link {line.index}"
            )
    for i, a in enumerate(boxes):
        for j in range(i + 1, len(boxes)):
            b = boxes[j]
            apart = a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
            assert apart, f"{spec_path.stem}: labels {text(labels[i])} and {text(labels[j])} overlap"


SVG = "{http://www.w3.org/2000/svg}"
#: Rendered pixels per SVG pixel: ink is any pixel not pure white, so two inks that share a pixel come
#: within about one SVG pixel of each other.
INK_ZOOM = 2


def _ink(pages: list[str], folder: Path) -> list[np.ndarray]:
    """Each SVG page as rsvg-convert draws it (one PDF of all pages, rasterised by pdftoppm in grey): True
    where anything is drawn, its faintest edge included, next to a pixel at least a quarter dark (which drops
    the lone faint seams where white shapes meet). The PDF route because pdftoppm writes PGM, which numpy
    reads as it is."""
    rsvg, pdftoppm = tool("rsvg-convert", "librsvg2-bin"), tool("pdftoppm", "poppler-utils")
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for k, page in enumerate(pages):
        files.append(folder / f"page{k:03d}.svg")
        files[-1].write_text(page, encoding="utf-8")
    pdf = folder / "pages.pdf"
    for command in (
        [rsvg, "-f", "pdf", "-o", str(pdf), *map(str, files)],
        [pdftoppm, "-gray", "-r", str(96 * INK_ZOOM), str(pdf), str(folder / "ink")],
    ):
        run = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert run.returncode == 0 and not run.stderr.strip(), f"{command[0]}: {run.stderr}"
    images = []
    for path in sorted(folder.glob("ink-*.pgm")):
        data = path.read_bytes()
        header = re.match(rb"P5\s+(\d+)\s+(\d+)\s+255\s", data)
        assert header, path
        width, height = int(header[1]), int(header[2])
        grey = np.frombuffer(data, np.uint8, width * height, header.end()).reshape(height, width)
        dark = np.pad(grey < 192, 1)
        near = np.zeros_like(grey, dtype=bool)
        for dy in range(3):
            for dx in range(3):
                near |= dark[dy : dy + height, dx : dx + width]
        images.append((grey < 255) & near)
    assert len(images) == len(pages)
    return images


def _page(
    svg_text: str, keep: Callable[[int, ET.Element], bool], white: Callable[[ET.Element], bool] | None = None
) -> str:
    """The drawing with only the top-level elements `keep` accepts (by position and element; the definitions
    stay), those `white` accepts outlined in white: they still cover what lies behind them, but leave no ink."""
    root = ET.fromstring(svg_text)
    for k, element in enumerate(list(root)):
        if element.tag in (f"{SVG}defs", f"{SVG}title"):
            continue
        if not keep(k, element):
            root.remove(element)
        elif white is not None and white(element):
            for part in element.iter():
                if part.get("stroke"):
                    part.set("stroke", "white")
    return ET.tostring(root, encoding="unicode")


_DRAWN = {
    "link": "link line", "axis": "axis arrow", "base-axis": "base axis arrow", "joint": "joint marker",
    "cog-marker": "COG marker", "ground": "ground", "label": "label", "caption": "caption",
}  # fmt: skip


def _drawn(element: ET.Element) -> str:
    """What an element of a drawing is, for a message: 'link line 3', 'COG marker 2', 'label x_2, z_4', ..."""
    kind = _DRAWN.get(element.get("class") or "", element.get("class") or element.tag.removeprefix(SVG))
    if element.tag == f"{SVG}text":
        return f"{kind} {' '.join(''.join(element.itertext()).split()).replace(' ,', ',')}"
    index = next((e.get("data-index") for e in element.iter() if e.get("data-index")), "")
    return f"{kind} {index}".strip()


def test_no_label_sits_on_a_marker_a_line_or_another_label(spec_path: Path, tmp_path: Path) -> None:
    """Labels keep off the COG and joint markers, the links, the axis arrows and the ground, and off each
    other, as rsvg-convert draws the SVG of the current code (a merged x_2, x_3 once covered the COG markers
    of the branched chains, the folded four-link chains stacked theirs, and dneperpperz3's x_3 sat on its
    upright link 3). Measured on the rendered ink, not with drawing.label_box, the model the placer itself
    uses (a test through it cannot catch a wrong model): each text (the labels and the caption) is drawn
    alone, and the rest once, with the joints' cylinders outlined in white (they may hold a label where
    joints crowd, but still hide what lies behind them). No text's ink may share a pixel (1/2 px of the SVG)
    with the rest's, and no two texts' ink boxes may overlap."""
    name = spec_path.stem
    svg_text = drawing.svg(drawing.scene(load_spec(spec_path)), name)
    elements = list(ET.fromstring(svg_text))
    is_text = lambda e: e.tag == f"{SVG}text"
    cylinder = lambda e: e.get("class") in ("joint-end", "joint-side")
    texts = [k for k, e in enumerate(elements) if is_text(e)]
    assert len(texts) > 1
    rest, *inks = _ink(
        [_page(svg_text, lambda _, e: not is_text(e), white=cylinder)]
        + [_page(svg_text, lambda k, _, t=t: k == t) for t in texts],
        tmp_path / "ink",
    )
    said = [_drawn(elements[k]) for k in texts]
    problems, touching = [], []
    for text, ink in zip(said, inks):
        assert ink.any(), f"{name}: {text} draws nothing"
        if (ink & rest).any():
            touching.append((text, ink & rest))
    boxes = []
    for ink in inks:
        rows, columns = np.nonzero(ink)
        boxes.append((columns.min(), rows.min(), columns.max(), rows.max()))
    for i, a in enumerate(boxes):
        for j in range(i + 1, len(boxes)):
            b = boxes[j]
            if not (a[2] < b[0] or b[2] < a[0] or a[3] < b[1] or b[3] < a[1]):
                problems.append(f"{said[i]} and {said[j]} overlap")
    if touching:  # what each text touches: every element of the rest drawn alone, where the two inks meet
        others = [k for k, e in enumerate(elements) if not is_text(e) and not cylinder(e) and e.get("class")]
        alone = _ink([_page(svg_text, lambda k, _, o=o: k == o) for o in others], tmp_path / "alone")
        for text, where in touching:
            hit = ", ".join(_drawn(elements[o]) for o, ink in zip(others, alone) if (ink & where).any())
            problems.append(f"{text} on the {hit or 'drawing'}")
    if problems:
        png = tmp_path / f"{name}.png"
        subprocess.run(["rsvg-convert", "-z", "3", "-o", str(png)], input=svg_text, text=True, timeout=60)
        pytest.fail(f"{name}: {'; '.join(problems)} (drawn in {png})")


def test_a_reversed_joint_axis_is_labelled_as_drawn() -> None:
    """axis: -1 draws the arrow along -z_i (the positive turning direction) and names it so, with a minus
    sign in the SVG and in the TikZ; a joint turning about +z_i keeps z_i."""
    spec = parse_spec("name: flip\nlinks: [{}, {relation: par, axis: -1}]\n", "flip.yaml")
    scene = drawing.scene(spec)
    names = {"".join(t for t, _ in p.runs) for p in scene.primitives if isinstance(p, drawing.Label)}
    assert {"z1", "-z2"} <= names and "z2" not in names
    svg, tikz = drawing.svg(scene, "flip"), drawing.tikz(scene)
    assert '<tspan font-style="italic">\u2212z</tspan><tspan font-size="70%" dy="4">2</tspan>' in svg
    assert "$-z_{2}$" in tikz


@pytest.mark.parametrize("deleted", ["b2.md", "b2.tex", "b2.org"])
def test_a_deleted_document_comes_back_with_the_stamp_its_chain_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, deleted: str
) -> None:
    """regenerate over an undated spec, one of an unchanged chain's documents deleted: it comes back with the
    stamp the chain's other documents kept, not this run's clock (the set then bore two stamps, and diff
    against a commit of the first run showed the restored file changed); the next run rewrites nothing."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    hours = hourly_clock(monkeypatch)
    (tmp_path / "specs" / "own").mkdir(parents=True)
    (tmp_path / "specs" / "own" / "b2.yaml").write_text("name: b2\nlinks: [{}, {relation: perp}]\n", "utf-8")
    out = tmp_path / "out"
    regenerate = ["regenerate", "--specs", str(tmp_path / "specs"), "--out", str(out), "--no-cache", "-q"]
    assert CliRunner().invoke(main, regenerate).exit_code == 0
    first = {path: path.read_bytes() for path in sorted(out.rglob("*")) if path.is_file()}
    (out / "own" / deleted).unlink()
    restored = CliRunner().invoke(main, regenerate[:-1])
    assert restored.exit_code == 0, restored.output
    assert {path: path.read_bytes() for path in first} == first, dates.format_epoch(hours[1])
    again = CliRunner().invoke(main, regenerate[:-1])
    assert again.exit_code == 0 and "; 0 changed" in again.output, again.output
