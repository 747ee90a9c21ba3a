"""Prose with inline math, written once and set in each format.

A prose string marks its inline math with ``$...$`` (LaTeX inside, never a ``$``) and code (a command the
reader types) with `code` (control characters no spec text has); everything else is plain text. Each format
gets the math the way its reader wants it: ``$...$`` for LaTeX, ``$`...`$`` for GitHub Markdown (cmark-gfm
leaves a code span untouched, GitHub renders it as math), ``\\(...\\)`` for Org; code as ``\\texttt``, a
Markdown code span, Org verbatim; the text is escaped for the format, and shown as written: TeX's ligatures
(``--`` an en dash, two quotes a double quote, ``!``` an inverted !) are broken.
"""

from __future__ import annotations

import re
from collections.abc import Callable

__all__ = [
    "ORG_JOINER",
    "ORG_JOINER_LATEX",
    "code",
    "md",
    "md_escape",
    "org",
    "org_escape",
    "org_title_escape",
    "org_title_latex",
    "runs",
    "tex",
    "tex_escape",
]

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


#: Characters TeX's text fonts set otherwise than written, on their own: a grave accent and an apostrophe are
#: typeset as quotes (and begin ligatures: `` '' !` ?`).
_TEX_QUOTES = {"`": r"\textasciigrave{}", "'": r"\textquotesingle{}"}

#: Characters that TeX joins with the next one into another glyph (-- an en dash, ,, and << >> quotes in T1).
_TEX_LIGATURE_PAIRS = frozenset("-,")


def _tex_text(text: str, quotes: bool) -> str:
    """Text escaped for LaTeX with its ligatures broken (`-{}-`): shown as written. quotes: a grave accent and an
    apostrophe as themselves (a title, a file name), else only their pairs broken (prose, where an apostrophe is
    typeset as one: `'{}'`, `\\textasciigrave{}`)."""
    out = []
    for k, char in enumerate(text):
        nxt = text[k + 1] if k + 1 < len(text) else ""
        if char == "`" or (quotes and char == "'"):
            out.append(_TEX_QUOTES[char])
        else:
            out.append(_TEX_SPECIAL.get(char, char))
            if nxt == char and (char in _TEX_LIGATURE_PAIRS or char == "'"):
                out.append("{}")
    return "".join(out)


def tex_escape(text: str) -> str:
    """Plain text (a title, a file name) as LaTeX text-mode source, shown as written."""
    return _tex_text(" ".join(text.split()), quotes=True)


#: What begins a URL that GitHub's cmark-gfm links by itself (its autolink extension): `://` after a scheme, `www.`.
_AUTOLINK = re.compile(r"(?<=[A-Za-z]):(?=//)|(?<![A-Za-z0-9])(www)\.", re.IGNORECASE)


def md_escape(text: str) -> str:
    """Plain text as Markdown inline text (safe in headings and table cells), shown as written. A URL stays
    text: cmark-gfm's autolink takes a URL's characters from the source, its backslashes too (a title's
    https://x/a_b showed as https://x/a\\_b), so its `:` or `.` that would begin a link is escaped."""
    escaped = re.sub(r"([\\`*_\[\]<>#|~$&])", r"\\\1", " ".join(text.split()))  # &amp; as written
    return _AUTOLINK.sub(lambda found: f"{found[1] or ''}\\{found[0][-1]}", escaped)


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
    An emphasis marker inside a word (G_x, 1/2) cannot open or close emphasis and stays as it is, and so does a
    slash that cannot open emphasis by Org's rules (http://x: Org makes it a link to http://x, not to
    \\slash{}\\slash{}x)."""
    line = " ".join(text.split())
    out: list[str] = []
    for k, char in enumerate(line):
        if char == "_" and line[:k].endswith(("src", "call")):
            out.append(_ORG_BREAK)  # src_sh{ls} and call_f() are inline code, which a reader's Emacs may run
        inside = char in _EMPHASIS and 0 < k < len(line) - 1
        if inside and line[k - 1].isalnum() and line[k + 1].isalnum():
            out.append(char)
        elif char == "/" and not _may_open(out[-1][-1] if out else "", line[k + 1 : k + 2]):
            out.append(char)
        else:
            out.append(_ORG_LATEX_QUOTES.get(char) or _ORG_SPECIAL.get(char, char))
        if (char in _ORG_PAIRS and line[k + 1 : k + 2] == char) or _ORG_MARKUP_START.match(line, k):
            out.append(_ORG_BREAK)
    return "".join(out)


#: Where Org markup begins that no entity names, split after its first character: [[link]], [fn:x],
#: [cite:@x], a date [2026-12-24] or cookie [1/2] [50%], a macro {{{x}}}, an export snippet @@html:x@@. Only
#: there: Emacs builds the HTML <title> from the title as written, where each split shows (Arm [v2] stays).
_ORG_MARKUP_START = re.compile(r"\[(?=\[|fn:|cite[:/]|[0-9%/])|\{(?=\{\{)|@(?=@[A-Za-z0-9-]+:)")


#: The characters Org allows before an opening emphasis marker (org-emphasis-regexp-components).
_ORG_PRE = frozenset("-('\"{ ")


def _may_open(before: str, after: str) -> bool:
    """Whether a marker between the written character `before` ('' at the line's start) and the next character
    of the text, `after` ('' at its end), can open emphasis. One that cannot closes none either: every one that
    could open is written as an entity."""
    return (not before or before in _ORG_PRE) and after not in ("", " ")


#: Org passes these to LaTeX as they are, where T1 sets them as quotes (and begins ligatures with them: ``
#: '' !` ?`): LaTeX gets the character itself, HTML the character.
_ORG_LATEX_QUOTES = {
    "`": r"@@latex:\textasciigrave{}@@@@html:`@@",
    "'": r"@@latex:\textquotesingle{}@@@@html:'@@",
    "\\": r"@@latex:\textbackslash{}@@@@html:\@@",  # Org has no entity for it: \alpha is one, \\ a break
}
#: Between two of these, Org's HTML export makes -- an en dash and LaTeX's T1 fonts -- an en dash, ,, a
#: quote: an export snippet splits Org's text (no special string) and gives LaTeX an empty group.
_ORG_PAIRS = frozenset("-,")
_ORG_BREAK = "@@latex:{}@@"


#: The escape of an org title: U+2060 WORD JOINER, invisible (Unicode's "default ignorable": no glyph, no
#: break) and a word character to Org (the zero-width space Org's manual suggests is a space to it, which
#: neither stops a $ math fragment nor keeps a marker after it from opening emphasis). Emacs' HTML export
#: builds <title> from the title as written (org-html--build-meta-info), so an entity or a snippet of
#: org_escape showed there as \vert{} or @@latex:{}@@; the joiner shows as nothing in <title>, <h1> and the PDF.
ORG_JOINER = "\u2060"

#: What the joiner is to pdflatex (chain.org.j2's LaTeX header, where a title has one): an empty group, which
#: breaks TeX's ligatures (-- ,, << >>), and before ' ` ^ the character as written: T1 sets the quotes as
#: quotes, which Org passes on as they are, and Org writes ^ as the accent \^{}, which pdftotext and a
#: reader's copy do not read as ^ (org_escape's \asciicirc{} entity is \textasciicircum{}). hyperref puts
#: the joiner itself in the PDF's title, so org_title_latex sets that title anew.
ORG_JOINER_LATEX = (
    r"\newunicodechar{" + ORG_JOINER + r"}{\chaindynjoin}",
    r"\newcommand\chaindynjoin{{}\futurelet\chaindynnext\chaindynjoined}",
    r"\newcommand\chaindynjoined{\ifx\chaindynnext'\let\chaindynthen\chaindynquote\else\ifx\chaindynnext`"
    r"\let\chaindynthen\chaindyngrave\else\ifx\chaindynnext\^\let\chaindynthen\chaindyncirc\else"
    r"\let\chaindynthen\chaindynempty\fi\fi\fi\chaindynthen}",
    r"\newcommand\chaindynquote[1]{\textquotesingle{}}",
    r"\newcommand\chaindyngrave[1]{\textasciigrave{}}",
    r"\newcommand\chaindyncirc[2]{\textasciicircum{}}",
    r"\newcommand\chaindynempty{}",
)


def org_title_latex(title: str, escaped: str) -> tuple[str, ...]:
    """The LaTeX header lines an org file's export needs for its title `title` (plain text) as `escaped`
    (org_title_escape) has it: none without a joiner, else the joiner's definition and the PDF's title as
    written (Org's own, pdftitle={%t}, kept the joiners)."""
    if ORG_JOINER not in escaped:
        return ()
    return (*ORG_JOINER_LATEX, rf"\AtBeginDocument{{\hypersetup{{pdftitle={{{tex_escape(title)}}}}}}}")


#: Where the joiner goes after a character, so that no Org object begins there: before the next character of
#: [[link]], [fn:x], [cite:@x], a date [2026-12-24] or cookie [1/2] [50%], a macro {{{x}}}, an export snippet
#: @@html:x@@ (as org_escape splits them); after \ (an entity \alpha, \(math\), a line break \\); after every $
#: (Org's $math$ may close before a space, not before a word character); after < (a target <<t>>, a date or
#: link <...>) and a sub- or superscript's _ and ^ before {; between the characters of -- ,, << >> .. (Org's
#: en dash and ellipsis, TeX's ligatures).
_ORG_TITLE_AFTER = re.compile(r"\[(?=\[|fn:|cite[:/]|[0-9%/])|\{(?=\{\{)|@(?=@[A-Za-z0-9-]+:)|[\\<](?=\S)|\$|[_^](?={)")
_ORG_TITLE_PAIRS = frozenset("-,<>.")


def org_title_escape(text: str) -> str:
    """A chain's title (the #+TITLE line) shown as written in every reader of it: Emacs' HTML <title> (the
    line's text as written), its <h1> and its LaTeX export. Nothing but ORG_JOINER is added: before an emphasis
    marker that could open (a word character before one cannot), before src_ and call_'s _, before ' ` ^
    (pdflatex's header sets them as written), and where _ORG_TITLE_AFTER and the pairs say."""
    line = " ".join(text.split())
    out: list[str] = []
    for k, char in enumerate(line):
        before, after = (out[-1][-1] if out else ""), line[k + 1 : k + 2]
        if char in _EMPHASIS and (before == "" or before in _ORG_PRE or before.isspace()) and after.strip():
            out.append(ORG_JOINER)  # the marker now follows a word character: it opens nothing
        elif (char == "_" and line[:k].endswith(("src", "call"))) or char in "'`^":
            out.append(ORG_JOINER)
        out.append(char)
        if _ORG_TITLE_AFTER.match(line, k) or (char in _ORG_TITLE_PAIRS and after == char):
            out.append(ORG_JOINER)
    return "".join(out)


CODE_OPEN, CODE_CLOSE = "\x02", "\x03"
_CODE = re.compile("\x02([^\x02\x03]*)\x03")


def code(text: str) -> str:
    """Code (a command) in a prose string: set as code in each format, as written."""
    return f"{CODE_OPEN}{text}{CODE_CLOSE}"


def runs(prose: str) -> list[tuple[bool, str]]:
    """(is math, text) pieces of a prose string."""
    parts = prose.split("$")
    if len(parts) % 2 == 0:
        raise ValueError(f"unbalanced $ in prose: {prose!r}")
    return [(k % 2 == 1, part) for k, part in enumerate(parts) if part]


def _text_and_code(text: str, plain: Callable[[str], str], code_: Callable[[str], str]) -> str:
    parts = _CODE.split(text)
    return "".join(code_(part) if k % 2 else plain(part) for k, part in enumerate(parts) if part)


def tex(prose: str) -> str:
    def code_(text: str) -> str:  # as written in \texttt too: cmtt has the ligatures !` ?`, which tex_escape breaks
        return rf"\texttt{{{tex_escape(text)}}}"

    return "".join(
        f"${part}$" if is_math else _text_and_code(part, tex_escape_keep_spaces, code_) for is_math, part in runs(prose)
    )


def md(prose: str) -> str:
    return "".join(
        f"$`{part}`$" if is_math else _text_and_code(part, _md_text, lambda c: f"`{c}`")
        for is_math, part in runs(prose)
    )


def org(prose: str) -> str:
    return "".join(
        rf"\({part}\)" if is_math else _text_and_code(part, org_text, lambda c: f"={c}=")
        for is_math, part in runs(prose)
    )


def tex_escape_keep_spaces(text: str) -> str:
    """Like tex_escape, but a piece of prose keeps the spaces at its ends (they separate it from math), and an
    apostrophe is typeset as one."""
    return _tex_text(re.sub(r"\s+", " ", text), quotes=False)


def _md_text(text: str) -> str:
    return re.sub(r"([\\`*_\[\]<>#|~$])", r"\\\1", re.sub(r"\s+", " ", text))


def org_text(text: str) -> str:
    """Prose text on an org line, its -- not an en dash (in HTML or LaTeX)."""
    return re.sub(r"\s+", " ", text).replace("|", r"\vert{}").replace("--", f"-{_ORG_BREAK}-")
