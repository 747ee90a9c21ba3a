"""Derivations -> document text (.tex, .org, .md, master .tex, index .md). Pure: strings in, strings out.

Layout decisions are made in Python (layout.py: temporaries, line breaks); the Jinja templates (one per
format) only place them.

Dates. Every render function takes ``datetime``; when it is None the spec's ``meta.datetime`` is used,
then the environment variable SOURCE_DATE_EPOCH (formatted like ``21-Mar-2025 17:33:00``, UTC). Without any
of these a RenderError is raised: output never depends on the clock.
"""

from __future__ import annotations

import importlib.resources
import os
import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import jinja2

import chaindyn_cli
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model.spec import ChainSpec
from chaindyn_cli.publish import layout, notation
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
    "render_index",
    "render_master",
    "resolve_datetime",
    "template_dir",
]

CHAIN_FORMATS: tuple[str, ...] = ("tex", "org", "md")

#: The published chains come first in a master document, in the published order.
PUBLISHED_ORDER: tuple[str, ...] = ("dneplanar3", "dneperppar3", "dneperzpar3", "dnetypeA3")

_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")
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


def _format_epoch(epoch: int) -> str:
    """21-Mar-2025 17:33:00 in UTC, with English month names whatever the locale."""
    t = time.gmtime(epoch)
    return f"{t.tm_mday:02d}-{_MONTHS[t.tm_mon - 1]}-{t.tm_year} {t.tm_hour:02d}:{t.tm_min:02d}:{t.tm_sec:02d}"


def resolve_datetime(spec: ChainSpec | None = None, datetime: str | None = None) -> str:
    """The date stamp: the explicit argument, else spec.meta.datetime, else SOURCE_DATE_EPOCH, else an error."""
    value = datetime
    if value is None and spec is not None:
        value = spec.meta.datetime
    if value is None:
        epoch = os.environ.get("SOURCE_DATE_EPOCH")
        if epoch is None or not epoch.strip():
            where = f"{spec.source or spec.name}: " if spec is not None else ""
            raise RenderError(
                f"{where}no datetime: set meta.datetime in the spec or the environment variable "
                "SOURCE_DATE_EPOCH (seconds since 1970, UTC); documents are never stamped with the clock"
            )
        try:
            value = _format_epoch(int(epoch.strip()))
        except (ValueError, OverflowError, OSError):
            raise RenderError(f"SOURCE_DATE_EPOCH={epoch!r} is not a whole number of seconds") from None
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


def _number(value: Fraction) -> str:
    """0, 1, 0.5: a cog fraction the way the MATLAB header shows it."""
    return str(value.numerator) if value.denominator == 1 else repr(float(value))


def _options(spec: ChainSpec) -> list[str]:
    """The right-aligned option lines of the verbatim block (MATLAB's struct display)."""
    rows: list[tuple[str, str]] = [
        ("cog", _number(spec.cog)),
        ("inertia", str(spec.inertia)),
        ("numlinks", str(spec.numlinks)),
        ("gravity", f"'{spec.gravity}'"),
    ]
    if spec.is_branched:
        rows.append(("parents", "[" + " ".join(str(p) for p in spec.parents) + "]"))
    if any(link.cog != spec.cog for link in spec.links):
        rows.append(("cogs", "[" + " ".join(_number(link.cog) for link in spec.links) + "]"))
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
    fields: list[tuple[str, str]]  # for Markdown tables and org properties


def _header(spec: ChainSpec, datetime: str | None) -> _Header:
    stamp = resolve_datetime(spec, datetime)
    mfilename = _single_line(spec.meta.mfilename or spec.name, "meta.mfilename")
    outfilename = _single_line(spec.meta.outfilename or f"{spec.name}.org", "meta.outfilename")
    title = " ".join(spec.title.split())
    type_text = notation.type_text(spec)
    fields = [("name", spec.name), ("title", title), ("type", type_text), ("numlinks", str(spec.numlinks))]
    if spec.is_branched:
        fields.append(("parents", " ".join(str(p) for p in spec.parents)))
    fields += [("relations", " ".join(r or "base" for r in spec.relations)), ("cog", _number(spec.cog))]
    if any(link.cog != spec.cog for link in spec.links):
        fields.append(("cogs", " ".join(_number(link.cog) for link in spec.links)))
    fields += [
        ("inertia", str(spec.inertia)),
        ("gravity", spec.gravity),
        ("mfilename", mfilename),
        ("outfilename", outfilename),
        ("datetime", stamp),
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
# Text escaping for the surrounding prose
# ---------------------------------------------------------------------------------------------------

_TEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def tex_escape(text: str) -> str:
    """Plain text (a title, a file name) as LaTeX text-mode source."""
    return "".join(_TEX_SPECIAL.get(char, char) for char in " ".join(text.split()))


def md_escape(text: str) -> str:
    """Plain text as Markdown inline text (safe in headings and table cells)."""
    return re.sub(r"([\\`*_\[\]<>#|~$])", r"\\\1", " ".join(text.split()))


def org_escape(text: str) -> str:
    """Plain text on one org line (keyword values, property values)."""
    return " ".join(text.split())


# ---------------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------------


def render_chain(derivation: Derivation, fmt: str, datetime: str | None = None) -> str:
    """One chain's document in fmt ('tex', 'org' or 'md'); datetime overrides the spec's date."""
    if fmt not in CHAIN_FORMATS:
        raise ValueError(f"unknown chain format {fmt!r}; allowed: {', '.join(CHAIN_FORMATS)}")
    header = _header(derivation.spec, datetime)
    return _render_template(
        f"chain.{fmt}.j2",
        header=header,
        sections=_sections(derivation),
        md=md_escape,
        org=org_escape,
    )


_LAST_LAYOUT: list[tuple[Derivation, list[layout.Section]]] = []


def _sections(derivation: Derivation) -> list[layout.Section]:
    """The layout of a derivation, computed once for all the formats it is rendered in."""
    if _LAST_LAYOUT and _LAST_LAYOUT[0][0] is derivation:
        return _LAST_LAYOUT[0][1]
    computed = layout.sections(derivation)
    _LAST_LAYOUT[:] = [(derivation, computed)]
    return computed


def ordered(derivations: Iterable[Derivation]) -> tuple[list[Derivation], list[Derivation]]:
    """(unbranched, branched) chains, the published ones first in published order, then the rest as given."""
    items = list(derivations)

    def key(indexed: tuple[int, Derivation]) -> tuple[int, int]:
        index, d = indexed
        name = d.spec.name
        return (PUBLISHED_ORDER.index(name), index) if name in PUBLISHED_ORDER else (len(PUBLISHED_ORDER), index)

    chosen = [d for _, d in sorted(enumerate(items), key=key)]
    return [d for d in chosen if not d.spec.is_branched], [d for d in chosen if d.spec.is_branched]


def render_master(
    group_title: str, derivations: Iterable[Derivation], fmt: str = "tex", datetime: str | None = None
) -> str:
    """A compilable LaTeX document that \\input's every chain file (written next to it as <name>.tex).

    datetime (if given) becomes the document date; otherwise the date is left empty so that the PDF does
    not depend on the day it is compiled.
    """
    if fmt != "tex":
        raise ValueError(f"unknown master format {fmt!r}; allowed: tex")
    unbranched, branched = ordered(derivations)
    sections = [
        (title, [_master_entry(d) for d in chains])
        for title, chains in (("Unbranched chains", unbranched), ("Branched chains (trees)", branched))
        if chains
    ]
    return _render_template(
        "master.tex.j2",
        title=tex_escape(group_title),
        date=tex_escape(datetime) if datetime else "",
        paper=PAPER,
        margin=f"{MARGIN_CM}cm",
        max_matrix_cols=max([MAX_MATRIX_COLS, *(d.matrices["B"].cols for d in (*unbranched, *branched))]),
        sections=sections,
    )


def _master_entry(derivation: Derivation) -> dict[str, str]:
    name = derivation.spec.name
    return {
        "title": tex_escape(derivation.spec.title),
        "file": tex_escape(f"{name}.tex"),
        "input": f"{name}.tex",
    }


def render_index(derivations: Iterable[Derivation], title: str = "Chains") -> str:
    """Markdown index: one table row per chain, linking its .tex, .org and .md files."""
    unbranched, branched = ordered(derivations)
    rows = []
    for d in (*unbranched, *branched):
        spec = d.spec
        rows.append(
            {
                "name": md_escape(spec.name),
                "title": md_escape(spec.title),
                "type": md_escape(notation.type_text(spec)),
                "links": str(spec.numlinks),
                "kind": "tree" if spec.is_branched else "open chain",
                "files": " · ".join(f"[{fmt}]({spec.name}.{fmt})" for fmt in CHAIN_FORMATS),
            }
        )
    return _render_template("index.md.j2", title=md_escape(title), rows=rows)
