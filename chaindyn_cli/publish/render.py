"""Derivations -> document text (.tex, .org, .md, master .tex, index .md). Pure: strings in, strings out.

Layout decisions are made in Python (layout.py: temporaries, line breaks); the Jinja templates (one per
format) only place them.

Dates. Every render function takes ``datetime``; when it is None the spec's ``meta.datetime`` is used,
then the environment variable SOURCE_DATE_EPOCH, then the current time (formatted like
``21-Mar-2025 17:33:00``, UTC; see model/dates.py). The pipeline passes one stamp per run and keeps the
stamp of an unchanged file, so a clock stamp alone never changes a document.
"""

from __future__ import annotations

import contextlib
import importlib.resources
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import jinja2

import chaindyn_cli
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.engine.regressor import Identification, derive_identification
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import dates
from chaindyn_cli.model.spec import ChainSpec
from chaindyn_cli.publish import drawing, layout, notation, prose
from chaindyn_cli.publish import legend as legend_
from chaindyn_cli.publish.layout import MARGIN_CM, MAX_MATRIX_COLS, PAPER, TEXT_WIDTH_PT
from chaindyn_cli.publish.texwidth import latex_width

if TYPE_CHECKING:  # importlib.resources.abc is Python 3.11+
    from importlib.resources.abc import Traversable

__all__ = [
    "CHAIN_FORMATS",
    "PUBLISHED_ORDER",
    "TEXT_WIDTH_PT",
    "RenderError",
    "latex_width",
    "render_chain",
    "render_drawing",
    "render_index",
    "render_master",
    "render_standalone",
    "resolve_datetime",
    "template_dir",
]

CHAIN_FORMATS: tuple[str, ...] = ("tex", "org", "md")

#: The published chains come first in a master document, in the published order.
PUBLISHED_ORDER: tuple[str, ...] = ("dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3")

_DATETIME = re.compile(r"\d{1,2}-[A-Za-z]{3}-\d{4} \d{1,2}:\d{2}(:\d{2})?")


class RenderError(ChaindynError):
    """A document cannot be rendered as asked (no date to stamp it with, a header field that breaks it)."""


# ---------------------------------------------------------------------------------------------------
# Templates
# ---------------------------------------------------------------------------------------------------


def _templates() -> Traversable:
    """Where the *.j2 templates are: the checkout's templates/ folder, else the installed package data."""
    checkout = Path(chaindyn_cli.__file__).resolve().parent.parent
    if (checkout / "pyproject.toml").is_file() and (checkout / "templates" / "chain.tex.j2").is_file():
        return checkout / "templates"
    return importlib.resources.files("chaindyn_cli.templates")


def template_dir() -> Path:
    """The templates as a folder on disk (for digests of their contents)."""
    found = _templates().joinpath("chain.tex.j2")
    if isinstance(found, Path):
        return found.parent
    raise RenderError("the chaindyn templates are not in a folder on disk (zipped install?)")


class _PackageLoader(jinja2.BaseLoader):
    """Loads templates as UTF-8 text, from a checkout or from an installed package (wheel, zip)."""

    def get_source(self, environment: jinja2.Environment, template: str) -> tuple[str, str, Callable[[], bool]]:
        found = _templates().joinpath(template)
        try:
            source = found.read_text(encoding="utf-8")
        except (FileNotFoundError, NotADirectoryError):
            raise jinja2.TemplateNotFound(template) from None
        if isinstance(found, Path):
            mtime = found.stat().st_mtime
            return source, str(found), lambda: found.stat().st_mtime == mtime
        return source, template, lambda: True


@cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=_PackageLoader(),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        newline_sequence="\n",
        autoescape=False,
    )


def _render_template(name: str, **context: object) -> str:
    return _environment().get_template(name).render(**context)


# ---------------------------------------------------------------------------------------------------
# Dates and header fields
# ---------------------------------------------------------------------------------------------------


def resolve_datetime(spec: ChainSpec | None = None, datetime: str | None = None) -> str:
    """The date stamp: the explicit argument, else spec.meta.datetime, else SOURCE_DATE_EPOCH, else the clock."""
    value = datetime
    if value is None:
        value, _ = dates.resolve(spec.meta.datetime if spec is not None else None)
    if not _DATETIME.fullmatch(value):
        where = f"{spec.source or spec.name}: meta.datetime: " if spec is not None and datetime is None else ""
        raise RenderError(
            f"{where}datetime {value!r} must look like 21-Mar-2025 17:33:00 (readers of % stamps expect it)"
        )
    return value


def _single_line(value: str, what: str) -> str:
    if "\n" in value or "\r" in value or r"\end{verbatim}" in value:
        raise RenderError(f"{what} {value!r} must be a single line of text")
    return value


def _link_cogs(spec: ChainSpec) -> list[str] | None:
    """Each link's cog option, where they are not all the chain's (a COG vector shows as 'vector')."""
    cogs = ["vector" if link.cog_vector is not None else notation.option_number(link.cog) for link in spec.links]
    return cogs if any(cog != notation.option_number(spec.cog) for cog in cogs) else None


def _options(spec: ChainSpec) -> list[str]:
    """The right-aligned option lines of the verbatim block (MATLAB's struct display)."""
    rows: list[tuple[str, str]] = [
        ("cog", notation.option_number(spec.cog)),
        ("inertia", str(spec.inertia)),
        *([("armature", str(spec.armature))] if spec.armature else []),
        ("numlinks", str(spec.numlinks)),
        ("gravity", f"'{spec.gravity}'"),
    ]
    if spec.is_branched:
        rows.append(("parents", "[" + " ".join(str(p) for p in spec.parents) + "]"))
    cogs = _link_cogs(spec)
    if cogs:
        rows.append(("cogs", "[" + " ".join(cogs) + "]"))
    return [f"{key:>12}: {value}" for key, value in rows]


@dataclass(frozen=True)
class _Header:
    name: str
    title: str
    nlinks: int
    type_line: str
    type_math: str
    type_note: str
    type_text: str
    mfilename: str
    outfilename: str
    datetime: str
    options: list[str]
    fields: list[tuple[str, str, bool]]  # (key, value, value is LaTeX math) for the tables of .md and .org

    @property
    def file_lines(self) -> tuple[str, ...]:
        """The .tex header's file line, as the published documents have it; broken after its commas where it
        would run off the page (a name of some 25 characters and more). An item alone wider than the page (a
        name of more than some 83 characters, a long meta.mfilename) the standalone PDF's and the master's
        verbatim breaks, marked (fvextra); a document of yours that \\inputs the .tex needs the same."""
        items = (f"mfilename={self.mfilename}", f"outfilename={self.outfilename}", f"datetime={self.datetime}")
        line = ", ".join(items)
        return (line,) if len(line) <= HEADER_LINE_CHARACTERS else (f"{items[0]},", f"{items[1]},", items[2])


#: What a line of the .tex header's verbatim holds on the page: A4 less 2 cm margins in \small typewriter
#: (4.725 pt a character), as the standalone PDF and the master set it.
HEADER_LINE_CHARACTERS = 100


def _header(spec: ChainSpec, datetime: str | None) -> _Header:
    stamp = resolve_datetime(spec, datetime)
    mfilename = _single_line(spec.meta.mfilename or spec.name, "meta.mfilename")
    outfilename = _single_line(spec.meta.outfilename or f"{spec.name}.org", "meta.outfilename")
    title = " ".join(spec.title.split())
    type_text = notation.type_text(spec)
    type_math = notation.type_math(spec)
    fields = [
        ("name", spec.name, False),
        ("title", title, False),
        ("type", type_math, True) if type_math else ("type", notation.ONE_JOINT_TYPE, False),
        ("numlinks", str(spec.numlinks), False),
    ]
    if spec.is_branched:
        fields.append(("tree", notation.tree_note(spec), False))
        fields.append(("parents", " ".join(str(p) for p in spec.parents), False))
    fields += [
        ("relations", " ".join(r or "base" for r in spec.relations), False),
        ("cog", notation.option_number(spec.cog), False),
    ]
    cogs = _link_cogs(spec)
    if cogs:
        fields.append(("cogs", " ".join(cogs), False))
    fields += [
        ("inertia", str(spec.inertia), False),
        *([("armature", str(spec.armature), False)] if spec.armature else []),
        ("gravity", spec.gravity, False),
        ("mfilename", mfilename, False),
        ("outfilename", outfilename, False),
        ("datetime", stamp, False),
    ]
    return _Header(
        name=spec.name,
        title=title,
        nlinks=spec.numlinks,
        type_line=notation.type_line(spec),
        type_math=notation.type_math(spec),
        type_note=notation.tree_note(spec) if spec.is_branched else "",
        type_text=type_text,
        mfilename=mfilename,
        outfilename=outfilename,
        datetime=stamp,
        options=_options(spec),
        fields=fields,
    )


# ---------------------------------------------------------------------------------------------------
# Headings, drawings, the parts of a chain's document
# ---------------------------------------------------------------------------------------------------

tex_escape, md_escape, org_escape = prose.tex_escape, prose.md_escape, prose.org_escape


def _tex_name(name: str) -> str:
    """A chain's name in a heading, in typewriter type as it is typed: its underscores the font's own (which
    copy out of the PDF as _, where LaTeX's \\_ is a rule that copies as a space), a line break allowed after
    each _ . - of it, and after any character of a name too long for a line otherwise (TeX never breaks a word
    of typewriter type: an imported robot's long name ran off the page), and the name as text in the PDF's
    bookmarks."""
    if len(name) > LONG_NAME:
        typed = "".join(rf"{tex_escape(char)}\allowbreak{{}}" for char in name)
    else:
        typed = re.sub(r"(\\_|[.-])", r"\1\\allowbreak{}", tex_escape(name))
    typed = typed.replace(r"\_", r"\char95{}")
    shown = rf"\texttt{{{typed}}}"
    return rf"\texorpdfstring{{{shown}}}{{{tex_escape(name)}}}" if "_" in name else shown


#: A name longer than this may break after any character in a heading (half a line of the title's type).
LONG_NAME = 40


@dataclass(frozen=True)
class _Heading:
    """One naming scheme for a chain in every format: type symbols, title, name."""

    text: str  # ⊥∥ perp par (dneperppar3)
    tex: str  # for \subsection{...}: the symbols as math, with a Unicode bookmark
    md: str
    org: str


def _heading(spec: ChainSpec) -> _Heading:
    title = " ".join(spec.title.split())
    type_text = notation.type_text(spec).split(" (tree")[0]
    math = notation.type_math(spec)
    if not math:  # one link: no relations to show
        text = f"{title} ({spec.name})"
        tex = rf"{tex_escape(title)} ({_tex_name(spec.name)})"
        return _Heading(text, tex, md_escape(text), prose.org_title_escape(text))
    tex = rf"\texorpdfstring{{${math}$}}{{{type_text}}} {tex_escape(title)} ({_tex_name(spec.name)})"
    return _Heading(
        text=f"{type_text} {title} ({spec.name})",
        tex=tex,
        md=md_escape(f"{type_text} {title} ({spec.name})"),
        # the symbols in Unicode (⊥∥), as Emacs' HTML export builds <title> from the title as written (an Org
        # entity would show there as \perp{}); chain.org.j2's LaTeX header makes them math (newunicodechar)
        org=prose.org_title_escape(f"{type_text} {title} ({spec.name})"),
    )


_DRAWING_CAPTION = (
    r"The chain in its zero configuration (all $\theta_i = 0$), drawn from its spec with nominal lengths: "
    r"the blue arrows are the joint axes $z_i$ (the positive turning direction), the dark red lines the "
    r"links (link $i$ along $x_i$), the quartered discs the centres of gravity."
)


@dataclass(frozen=True)
class _Drawing:
    svg_name: str
    tikz: str
    caption: str  # prose


@dataclass(frozen=True)
class _Corrections:
    intro: str  # prose
    items: tuple[str, ...]


@dataclass(frozen=True)
class _Document:
    """Everything of a chain's document except its date: computed once for all formats."""

    heading: _Heading
    drawing: _Drawing
    svg: str
    legend: legend_.Legend
    corrections: _Corrections | None
    sections: tuple[layout.Section, ...]
    max_matrix_cols: int


_LAST_DOCUMENT: list[tuple[Derivation, _Document]] = []


def _document(derivation: Derivation, identification: Identification | None = None) -> _Document:
    """The parts of a chain's document, computed once for all the formats it is rendered in. `identification`:
    the regressor's part of the derivation where the caller has it (the pipeline's "regressor" stage);
    otherwise it is derived here."""
    if _LAST_DOCUMENT and _LAST_DOCUMENT[0][0] is derivation:
        return _LAST_DOCUMENT[0][1]
    spec = derivation.spec
    if identification is None:
        identification = derive_identification(derivation)
    base = layout.BaseShown.of(identification.regressor, identification.relations, identification.floor)
    with _numbers(spec):
        laid_out = tuple(layout.sections(derivation, base))
    scene = drawing.scene(spec)
    corrections = None
    if spec.meta.corrections:
        corrections = _Corrections(
            intro=(
                "These entries differ from the published document: ours agree with an independent engine "
                "(Pinocchio's CRBA and RNEA) at random configurations and parameters, the published ones do not."
            ),
            items=tuple(" ".join(item.split()) for item in spec.meta.corrections),
        )
    document = _Document(
        heading=_heading(spec),
        drawing=_Drawing(f"{spec.name}.svg", drawing.tikz(scene), _DRAWING_CAPTION),
        svg=drawing.svg(scene, f"{spec.name}: zero configuration"),
        legend=legend_.chain_legend(
            derivation,
            layout.temporaries(laid_out),
            "in the master document and the README.md that chaindyn regenerate writes in each folder of chains"
            ", such as threelink/threelinkdynamics.tex, and at the end of a chain's own PDF"
            f" ({prose.code('chaindyn derive --pdf')})",
            shown=base.expressions(),
            base=base.parameters,
        ),
        corrections=corrections,
        sections=laid_out,
        max_matrix_cols=max([MAX_MATRIX_COLS, *(m.cols for m in derivation.matrices.values()), len(base.parameters)]),
    )
    _LAST_DOCUMENT[:] = [(derivation, document)]
    return document


@dataclass(frozen=True)
class _Outline:
    """What a master document or an index needs of a chain: far less than its document."""

    heading: _Heading
    max_matrix_cols: int


def _outline(derivation: Derivation) -> _Outline:
    """A chain's heading and widest published matrix, without laying anything out: a master and an index of
    a hundred chains ask for every one (in the process that gathers them). The chain files set
    MaxMatrixCols themselves before a wider matrix, such as a wide Y_b; and every document has temporaries
    (Y_b's at least), which the full legend always explains."""
    return _Outline(
        heading=_heading(derivation.spec),
        max_matrix_cols=max([MAX_MATRIX_COLS, *(m.cols for m in derivation.matrices.values())]),
    )


def _cell_formatters(fmt: str) -> Callable[[str, bool], str]:
    """How a header field (plain text, or LaTeX when math) is written in a table cell of fmt."""
    if fmt == "md":
        return lambda text, math: f"$`{text}`$" if math else md_escape(text)
    if fmt == "org":
        return lambda text, math: rf"\({text}\)" if math else org_escape(text)
    return lambda text, math: f"${text}$" if math else tex_escape(text)


_PROSE: dict[str, Callable[[str], str]] = {"tex": prose.tex, "md": prose.md, "org": prose.org}


# ---------------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------------


def render_chain(
    derivation: Derivation, fmt: str, datetime: str | None = None, identification: Identification | None = None
) -> str:
    """One chain's document in fmt ('tex', 'org' or 'md'); datetime overrides the spec's date;
    `identification`: derive_identification(derivation), where the caller has derived it."""
    if fmt not in CHAIN_FORMATS:
        raise ValueError(f"unknown chain format {fmt!r}; allowed: {', '.join(CHAIN_FORMATS)}")
    with _numbers(derivation.spec):
        return _render_chain(derivation, fmt, datetime, identification)


def _numbers(spec: ChainSpec) -> contextlib.AbstractContextManager[None]:
    """How the chain's numbers print: decimals where the spec gives values; fractions otherwise, but one
    longer than a double holds rounded either way (a zero angle that is not a quarter turn makes them)."""
    return notation.decimal_numbers(bool(spec.values), rounded=legend_.rounds_numbers(spec))


#: The longest line of an .org's MATLAB block: Emacs' LaTeX export breaks code lines (fvextra) by boxing each
#: whole first, and a box wider than TeX's largest dimension (16384 pt, some 3,000 characters) stops
#: pdflatex; longer statements go on with MATLAB's ` ...`, as the .tex's `% ` lines do.
ORG_CODE_LINE_LIMIT = 2_000


def _render_chain(derivation: Derivation, fmt: str, datetime: str | None, identification: Identification | None) -> str:
    header = _header(derivation.spec, datetime)
    document = _document(derivation, identification)
    return _render_template(
        f"chain.{fmt}.j2",
        header=header,
        doc=document,
        sections=document.sections,
        p=_PROSE[fmt],
        cell=_cell_formatters(fmt),
        md=md_escape,
        org=org_escape,
        page=_preamble(document.max_matrix_cols),  # the .org's LaTeX export sets the standalone page
        code_lines=lambda line: layout.text_lines(line, ORG_CODE_LINE_LIMIT),
        # the .org's LaTeX header defines its title's escape (org_title_escape) where the title has one
        org_title_latex=prose.org_title_latex(document.heading.text, document.heading.org),
    )


def render_drawing(derivation: Derivation) -> str:
    """The SVG drawing of a chain (written as <name>.svg beside its .md and .org)."""
    return _document(derivation).svg


def ordered(derivations: Iterable[Derivation]) -> tuple[list[Derivation], list[Derivation]]:
    """(unbranched, branched) chains, the published ones first in published order, then the rest as given."""
    items = list(derivations)

    def key(indexed: tuple[int, Derivation]) -> tuple[int, int]:
        index, d = indexed
        name = d.spec.name
        return (PUBLISHED_ORDER.index(name), index) if name in PUBLISHED_ORDER else (len(PUBLISHED_ORDER), index)

    chosen = [d for _, d in sorted(enumerate(items), key=key)]
    return [d for d in chosen if not d.spec.is_branched], [d for d in chosen if d.spec.is_branched]


def _preamble(max_matrix_cols: int) -> dict[str, object]:
    return {"paper": PAPER, "margin": f"{MARGIN_CM}cm", "max_matrix_cols": max_matrix_cols}


def render_master(
    group_title: str,
    derivations: Iterable[Derivation],
    fmt: str = "tex",
    datetime: str | None = None,
    folder: str = "",
) -> str:
    """A compilable LaTeX document that \\input's every chain file (written next to it as <name>.tex).

    It opens with a table of contents and the full notation, then gives each chain a page of its own
    (a heading never ends a page), naming the chain's files by their path in the document set (folder is
    the group's folder there, e.g. "threelink"). datetime (if given) becomes the document date; otherwise
    the date is left empty so that the PDF does not depend on the day it is compiled.
    """
    if fmt != "tex":
        raise ValueError(f"unknown master format {fmt!r}; allowed: tex")
    unbranched, branched = ordered(derivations)
    chains = [*unbranched, *branched]
    sections = [
        (title, [_master_entry(d, folder) for d in group])
        for title, group in (("Unbranched chains", unbranched), ("Branched chains (trees)", branched))
        if group
    ]
    return _render_template(
        "master.tex.j2",
        title=tex_escape(group_title),
        date=tex_escape(datetime) if datetime else "",
        legend=legend_.full_legend(chains),
        p=prose.tex,
        sections=sections,
        **_preamble(max([MAX_MATRIX_COLS, *(_outline(d).max_matrix_cols for d in chains)])),
    )


def _master_entry(derivation: Derivation, folder: str) -> dict[str, str]:
    name = derivation.spec.name
    where = f"{folder}/" if folder and folder != "." else ""
    return {
        "heading": _outline(derivation).heading.tex,
        "label": f"chain:{name}",
        "files": (
            rf"{_tex_path(f'{where}{name}.tex')} (with the text expressions) and, beside it, "
            + ", ".join(_tex_path(f"{name}.{ext}") for ext in ("org", "md", "svg"))
        ),
        "input": f"{name}.tex",
    }


def _tex_path(path: str) -> str:
    """A file path in LaTeX that may break across lines (\\nolinkurl), escaped text where it cannot be."""
    if re.fullmatch(r"[A-Za-z0-9_.,/+=@:-]+", path):
        return rf"\nolinkurl{{{path}}}"
    return rf"\texttt{{{tex_escape(path)}}}"


def render_standalone(derivation: Derivation, datetime: str | None = None) -> str:
    """A compilable LaTeX document around one chain file: \\input{<name>.tex} with the full notation."""
    document = _document(derivation)
    return _render_template(
        "standalone.tex.j2",
        heading=document.heading.tex,
        pdf_title=tex_escape(f"{' '.join(derivation.spec.title.split())} ({derivation.spec.name})"),
        date=tex_escape(resolve_datetime(derivation.spec, datetime)),
        legend=legend_.full_legend([derivation], layout.temporaries(document.sections)),
        p=prose.tex,
        input=f"{derivation.spec.name}.tex",
        **_preamble(document.max_matrix_cols),
    )


def render_index(derivations: Iterable[Derivation], title: str = "Chains") -> str:
    """Markdown index: one table row per chain, linking its files, then the full notation."""
    unbranched, branched = ordered(derivations)
    chains = [*unbranched, *branched]
    rows = []
    for d in chains:
        spec = d.spec
        rows.append(
            {
                "name": md_escape(spec.name),
                "title": md_escape(spec.title),
                "type": md_escape(notation.type_text(spec)),
                "links": str(spec.numlinks),
                "kind": "tree" if spec.is_branched else "open chain",
                "files": " · ".join(f"[{fmt}]({spec.name}.{fmt})" for fmt in (*CHAIN_FORMATS, "svg")),
            }
        )
    return _render_template(
        "index.md.j2", title=md_escape(title), rows=rows, legend=legend_.full_legend(chains), p=prose.md
    )
