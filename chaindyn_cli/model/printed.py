"""How the documents' LaTeX prints a spec's own parameter names, without sympy.

A parameter a spec names (a COG coordinate, an offset, a joint's place) that is none of chaindyn's own symbols
is printed by sympy's LaTeX printer, which splits the name: trailing digits and ``_`` pieces become subscripts,
``__`` pieces superscripts, Greek letter names Greek letters, and endings such as ``dot`` accents. So ``L1``
printed ``L_{1}``, the length of link 1, and ``beta`` the base-parameter vector. `look_alike` tells which
symbol of the documents a name would print as; the spec refuses those names. The split is sympy's
(``sympy.printing.conventions.split_super_sub`` and ``sympy.printing.latex.translate``, sympy 1.14),
reimplemented here because warm regenerate reads specs without importing sympy; tests/test_printed.py compares
the two on many names.
"""

from __future__ import annotations

import re

__all__ = ["OWN_SPELLING", "look_alike", "printed"]

_GREEK = frozenset(
    "alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi omicron pi rho sigma tau upsilon "
    "phi chi psi omega".split()
)
_GREEK_TEX = {
    **{
        name: rf"\mathrm{{{letter}}}"
        for name, letter in zip(
            "Alpha Beta Epsilon Zeta Eta Iota Kappa Mu Nu Omicron Rho Tau Chi Khi".split(),
            "ABEZHIKMNOPTXX",
            strict=True,
        )
    },
    **{name: "\\" + name for name in "Gamma Delta Theta Lambda Xi Pi Sigma Upsilon Phi Psi Omega".split()},
    **{name: "\\" + name for name in "varepsilon varkappa varphi varpi varrho varsigma vartheta".split()},
    "omicron": "o",
    "lamda": r"\lambda",
    "Lamda": r"\Lambda",
    "khi": r"\chi",
}
_OTHER = frozenset("aleph beth daleth gimel ell eth hbar hslash mho wp".split())
_ACCENTS = ("mathring", "ddddot", "dddot", "ddot", "dot", "check", "breve", "acute", "grave", "tilde", "hat", "bar")
_MODIFIERS: dict[str, str] = {
    **{accent: rf"\{accent}{{{{{{0}}}}}}" for accent in _ACCENTS},
    "vec": r"\vec{{{0}}}",
    "prime": "{{{0}}}'",
    "prm": "{{{0}}}'",
    "bold": r"\boldsymbol{{{0}}}",
    "bm": r"\boldsymbol{{{0}}}",
    "cal": r"\mathcal{{{0}}}",
    "scr": r"\mathscr{{{0}}}",
    "frak": r"\mathfrak{{{0}}}",
    "norm": r"\left\|{{{0}}}\right\|",
    "avg": r"\left\langle{{{0}}}\right\rangle",
    "abs": r"\left|{{{0}}}\right|",
    "mag": r"\left|{{{0}}}\right|",
}
_BY_LENGTH = sorted(_MODIFIERS, key=len, reverse=True)
_NAME_WITH_DIGITS = re.compile(r"([^\W\d_]+)(\d+)")


def _translate(text: str) -> str:
    """A piece of a name as LaTeX: a Greek letter, a named symbol, an accent over the rest, or itself."""
    if text in _GREEK_TEX:
        return _GREEK_TEX[text]
    if text.lower() in _GREEK:
        return "\\" + text.lower()
    if text in _OTHER:
        return "\\" + text
    for key in _BY_LENGTH:
        if text.lower().endswith(key) and len(text) > len(key):
            return _MODIFIERS[key].format(_translate(text[: -len(key)]))
    return text


def _split(name: str) -> tuple[str, list[str], list[str]]:
    """The base, superscripts and subscripts of a name (sympy's split_super_sub, for names without ^)."""
    base: str | None = None
    supers: list[str] = []
    subs: list[str] = []
    pos = 0
    while pos < len(name):
        start = pos + (2 if name[pos : pos + 2] == "__" else 1)
        found = name.find("_", start)
        end = len(name) if found < 0 else found
        part, pos = name[pos:end], end
        if base is None:
            base = part
        elif part.startswith("__"):
            supers.append(part[2:])
        else:
            subs.append(part[1:])
    base = base or ""
    if match := _NAME_WITH_DIGITS.fullmatch(base):
        base = match.group(1)
        subs.insert(0, match.group(2))
    return base, supers, subs


def printed(name: str) -> str:
    """The LaTeX sympy's printer makes of a Symbol of this name ([A-Za-z][A-Za-z0-9_]*)."""
    base, supers, subs = _split(name)
    tex = _translate(base)
    if supers:
        tex += "^{" + " ".join(map(_translate, supers)) + "}"
    if subs:
        tex += "_{" + " ".join(map(_translate, subs)) + "}"
    return tex


#: The spellings of chaindyn's own parameters a spec may write (L_2, d_3, Lcog2, xcog3, Izz1): they print as
#: those parameters because they are them; whether the chain has them is the spec's check.
OWN_SPELLING = re.compile(r"L_\d+|Lcog\d+|[xyz]cog\d+|I(?:xx|xy|xz|yy|yz|zz)\d+|d_\d+")

_ANGLES = r"(?:\\theta|\\dot\{\\theta\}|\\ddot\{\\theta\})"
#: What the documents print, as sympy's printer writes it with the spaces between subscripts dropped, and what
#: it is there, with chaindyn's name of it ({0}, {1}: the pattern's groups).
_SHAPES: tuple[tuple[re.Pattern[str], str], ...] = tuple(
    (re.compile(pattern), meaning)
    for pattern, meaning in (
        (r"\\theta_\{(\d+)\}", "theta_{0}, the angle of joint {0}"),
        (r"\\dot\{\\theta\}_\{(\d+)\}", "thetad_{0}, the rate of joint {0}"),
        (r"\\ddot\{\\theta\}_\{(\d+)\}", "thetadd_{0}, the acceleration of joint {0}"),
        (_ANGLES, "the vector of joint angles, rates or accelerations"),
        (r"\\tau_\{(\d+)\}", "the torque at joint {0}"),
        (r"\\tau", "the vector of joint torques"),
        (r"\\beta", "the vector of base parameters"),
        (r"\\pi", "the vector of standard parameters"),
        (r"L_\{(\d+)\}", "L_{0}, the length of link {0}"),
        (r"L_\{cog(\d+)\}", "Lcog{0}, the distance of the COG of link {0} from its joint"),
        (r"([xyz])_\{cog(\d+)\}", "{0}cog{1}, a coordinate of the COG of link {1}"),
        (r"d_\{(\d+)\}", "d_{0}, the offset of joint {0}"),
        (r"m_\{(\d+)\}", "m_{0}, the mass of link {0}"),
        (r"I_\{(xx|yy|zz)(\d+)\}", "I{0}{1}, a moment of inertia of link {1}"),
        (r"I_\{(xy|xz|yz)(\d+)\}", "I{0}{1}, a product of inertia of link {1}"),
        (r"I_\{a(\d+)\}", "Ia_{0}, the rotor inertia of joint {0}"),
        (r"(MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_\{(\d+)\}", "{0}_{1}, a standard parameter of link {1}"),
        (r"(m|MX|MY|MZ|XX|XY|XZ|YY|YZ|ZZ)_\{(\d+R)\}", "{0}_{1}, a base parameter"),
        (r"a_\{(\d+)\}", "a_{0}, a grouped constant"),
        (r"t_\{(\d+)\}", "t_{0}, a temporary"),
        (r"s_\{(\d+)\}", "the sine of a joint angle or of a sum of them"),
        (r"c_\{(\d+)\}", "the cosine of a joint angle or of a sum of them"),
        (r"g_\{([xyz])\}", "g_{0}, the gravity acceleration along {0}"),
        (r"G_\{([xyz])\}", "G_{0}, the matrix of the gravity terms"),
        (r"Y_\{b\}", "Y_b, the base regressor"),
        (r"Y", "Y, the regressor"),
        (r"([MBC])", "{0}, a matrix of the equations"),
    )
)


def look_alike(name: str) -> tuple[str, str] | None:
    """(how the documents print the name, the symbol of theirs it would look like) for a name that is not
    chaindyn's own spelling but prints as one of the documents' symbols; else None."""
    if OWN_SPELLING.fullmatch(name):
        return None
    tex = printed(name)
    shape = tex.replace(" ", "")
    for pattern, meaning in _SHAPES:
        if match := pattern.fullmatch(shape):
            return tex, meaning.format(*match.groups())
    return None
