"""Prose with inline math, written once and set in each format.

A prose string marks its inline math with ``$...$`` (LaTeX inside, never a ``$``); everything else is plain
text. Each format gets the math the way its reader wants it: ``$...$`` for LaTeX, ``$`...`$`` for GitHub
Markdown (cmark-gfm leaves a code span untouched, GitHub renders it as math), ``\\(...\\)`` for Org; the
text is escaped for the format.
"""

from __future__ import annotations

import re

__all__ = ["md", "md_escape", "org", "org_escape", "runs", "tex", "tex_escape"]

_TEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "<": r"\textless{}",  # OT1 has no < > |: they would print as other glyphs
    ">": r"\textgreater{}",
    "|": r"\textbar{}",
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


#: Org entities for the characters Org reads as markup in text (emphasis *b* /i/ _u_ =v= ~c~ +s+, LaTeX
#: math $x$, targets <t>, table separators |): Emacs exports each as the character itself.
_ORG_SPECIAL = {
    "|": r"\vert{}",
    "*": r"\ast{}",
    "/": r"\slash{}",
    "_": r"\under{}",
    "=": r"\equal{}",
    "~": r"\tilde{}",
    "+": r"\plus{}",
    "$": r"\dollar{}",
    "<": r"\lt{}",
    ">": r"\gt{}",
    "^": r"\asciicirc{}",
}


_EMPHASIS = frozenset("*/_=~+")


def org_escape(text: str) -> str:
    """Plain text a user gave (a title, a table cell) on one org line: shown as written, not read as markup.
    An emphasis marker inside a word (G_x, 1/2) cannot open or close emphasis and stays as it is."""
    line = " ".join(text.split())
    out = []
    for k, char in enumerate(line):
        inside = char in _EMPHASIS and 0 < k < len(line) - 1
        if inside and line[k - 1].isalnum() and line[k + 1].isalnum():
            out.append(char)
        else:
            out.append(_ORG_SPECIAL.get(char, char))
    return "".join(out)


def runs(prose: str) -> list[tuple[bool, str]]:
    """(is math, text) pieces of a prose string."""
    parts = prose.split("$")
    if len(parts) % 2 == 0:
        raise ValueError(f"unbalanced $ in prose: {prose!r}")
    return [(k % 2 == 1, part) for k, part in enumerate(parts) if part]


def tex(prose: str) -> str:
    return "".join(f"${part}$" if is_math else tex_escape_keep_spaces(part) for is_math, part in runs(prose))


def md(prose: str) -> str:
    return "".join(f"$`{part}`$" if is_math else _md_text(part) for is_math, part in runs(prose))


def org(prose: str) -> str:
    return "".join(rf"\({part}\)" if is_math else org_text(part) for is_math, part in runs(prose))


def tex_escape_keep_spaces(text: str) -> str:
    """Like tex_escape, but a piece of prose keeps the spaces at its ends (they separate it from math)."""
    return "".join(_TEX_SPECIAL.get(char, char) for char in re.sub(r"\s+", " ", text))


def _md_text(text: str) -> str:
    return re.sub(r"([\\`*_\[\]<>#|~$])", r"\\\1", re.sub(r"\s+", " ", text))


def org_text(text: str) -> str:
    return re.sub(r"\s+", " ", text).replace("|", r"\vert{}")
