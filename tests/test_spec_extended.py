"""The extended spec: offsets along joint axes, zero-angle offsets, reversed axes, COGs anywhere, full inertia and
values: what each key means, and every way to get it wrong (exact messages, SPEC for the file's path)."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from chaindyn_cli import Derivation
from chaindyn_cli.engine.trigpoly import TrigPoly
from chaindyn_cli.errors import SpecError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.linkage import RX90, linkage_from_spec, matmul, rz_quarter
from chaindyn_cli.model.spec import ChainSpec, load_spec, parameter_names, parse_spec


def parse(text: str) -> ChainSpec:
    return parse_spec(text, "SPEC")


def test_defaults_keep_the_family_meaning() -> None:
    spec = parse("name: x\nlinks: [{}, {relation: perp}]\n")
    assert [(link.offset, link.zero, link.axis, link.cog_vector) for link in spec.links] == [(None, 0, 1, None)] * 2
    assert spec.values == () and spec.inertia == 0


def test_offset_zero_axis_and_cog_vector() -> None:
    spec = parse(
        "name: x\n"
        "links:\n"
        "  - {offset: 0.089}\n"
        "  - {relation: perpz, offset: d, zero: -90, axis: -1, cog: [0.1, y2, 1/4]}\n"
        "  - {relation: par, offset: e3, cog: vector}\n"
        "inertia: full\n"
    )
    one, two, three = spec.links
    assert one.offset == Fraction(89, 1000)
    assert (two.offset, two.zero, two.axis, two.cog_vector) == ("d_2", 270, -1, (Fraction(1, 10), "y2", Fraction(1, 4)))
    assert (three.offset, three.cog_vector) == ("e3", ("xcog3", "ycog3", "zcog3"))
    assert parameter_names(spec) == (
        "L_1", "Lcog1", "m_1", "Ixx1", "Ixy1", "Ixz1", "Iyy1", "Iyz1", "Izz1",
        "L_2", "d_2", "y2", "m_2", "Ixx2", "Ixy2", "Ixz2", "Iyy2", "Iyz2", "Izz2",
        "L_3", "e3", "xcog3", "ycog3", "zcog3", "m_3", "Ixx3", "Ixy3", "Ixz3", "Iyy3", "Iyz3", "Izz3",
    )  # fmt: skip


def test_the_linkage_says_what_the_spec_means() -> None:
    """Frame 2 = Ry(90) Rz(-90) Rz(-theta_2), origin [L_1, 0, 0] + Ry(90) [0, 0, d_2]; COG [0.1, y2, 1/4]."""
    spec = parse(
        "name: x\nlinks:\n  - {}\n  - {relation: perpz, offset: d, zero: -90, axis: -1, cog: [0.1, y2, 1/4]}\n"
    )
    body = linkage_from_spec(spec).bodies[1]
    assert body.rotation == matmul(((0, 0, 1), (0, 1, 0), (-1, 0, 0)), rz_quarter(270)) and body.axis == -1
    assert body.translation == (symbols.length(1) + symbols.offset(2), 0, 0)
    m2, y2 = symbols.mass(2), symbols.by_name("y2")
    assert body.cog == (sp.Rational(1, 10), y2, sp.Rational(1, 4))
    assert body.moment == (m2 / 10, m2 * y2, m2 / 4)


def test_a_zero_angle_that_is_no_quarter_turn_is_an_exactly_orthogonal_rational_rotation() -> None:
    spec = parse("name: x\nlinks: [{}, {relation: perp, zero: 2.789}]\n")
    rotation = linkage_from_spec(spec).bodies[1].rotation
    matrix = sp.Matrix(
        3, 3, [sp.Rational(Fraction(v).numerator, Fraction(v).denominator) for row in rotation for v in row]
    )
    assert matrix * matrix.T == sp.eye(3) and matrix.det() == 1
    angle = float(sp.atan2(matrix[2, 0], matrix[0, 0]))  # Rx(90) Rz(a): column 1 is (cos a, 0, sin a)
    assert abs(angle - 2.789 * 3.141592653589793 / 180) < 1e-15


@pytest.mark.parametrize(
    "links",
    [
        "{relation: par, zero: 30}, {relation: par, zero: 60}",  # 90 in all: cos(theta_2 + theta_3 + 90)
        "{relation: par, zero: 30}, {relation: par, zero: 30, axis: -1}",  # 0 in all (axis reversed)
        "{relation: perp, zero: 45}, {relation: par, zero: 45}",
        "{relation: par, zero: 12.5}, {relation: perpz, zero: 77.5, offset: d}",
        # 135 = 90 + 45, whose cosine and sine are one number: A cos c + B sin c = 0 for A = -B, exactly
        "{relation: perpz, zero: 60}, {relation: par, zero: 30}, {relation: perp, offset: d, axis: -1},"
        " {relation: perpz, zero: 45}",
    ],
)
def test_zero_angles_are_turns_of_the_joint_angles_and_leave_no_round_off(links: str) -> None:
    """Rz(zero) Rz(axis theta) = Rz(axis (theta + axis zero)): a chain with zero angles is the same chain
    without them, at the shifted angles. Where the angles add up to quarter turns (30 + 60) the equations
    are exact, and no coefficient is a remainder of approximating cos 45 and sin 45 (or cos 135, sin 225)
    apart: none is smaller than 1e-6, where the rotations of the angles one by one left 1e-17."""
    from chaindyn_cli.engine.dynamics import derive_raw

    text = f"name: x\nlinks: [{{}}, {links}]\ncog: 0.5\ninertia: 1\ngravity: all\n"
    turned = linkage_from_spec(parse(text))
    raw = derive_raw(turned)
    matrices = (raw.M, raw.C, raw.B, *((column,) for column in raw.G.values()))
    coefficients = [abs(c) for rows in matrices for row in rows for entry in row for c in entry.terms.values()]
    assert coefficients and min(coefficients) > Fraction(1, 10**6), "a round-off remainder is left"
    plain = derive_raw(linkage_from_spec(parse(re.sub(r", zero: [\d.]+", "", text))))
    rng = np.random.default_rng(7)
    names = [*raw.parameters]
    for _ in range(5):
        theta = rng.uniform(-np.pi, np.pi, turned.numlinks)
        values = dict(zip(names, rng.uniform(0.5, 2.0, len(names))))
        shifted = theta + np.radians([body.axis * float(body.zero) for body in turned.bodies])
        for ours, theirs in zip((raw.M, raw.C, raw.B), (plain.M, plain.C, plain.B)):
            for row, row0 in zip(ours, theirs):
                for entry, entry0 in zip(row, row0):
                    assert evaluate(entry, theta, names, values) == pytest.approx(
                        evaluate(entry0, shifted, names, values), rel=1e-12, abs=1e-12
                    )


def test_the_equations_of_a_robot_with_45_degree_zeros_have_no_round_off_terms(
    derived: Callable[[ChainSpec], Derivation],
) -> None:
    """Zeros of 60, 30 and 45 degrees with a robot's numbers: compaction groups terms whose numbers are
    equal in exact arithmetic (cos 135 = -sin 135); with the two taken apart as approximations it left
    terms such as 0.39225 c_23 (1 - 7.9e-17 d_4). Every number in the equations is a real one here."""
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.publish.render import render_chain

    spec = parse(
        "name: five\nlinks: [{}, {relation: perpz, zero: 60}, {relation: par, zero: 30},"
        " {relation: perp, offset: d, axis: -1}, {relation: perpz, zero: 45}]\ncog: 1/2\ninertia: 1\n"
        "values: {L_1: 0.1, L_2: 0.425, L_3: 0.39225, L_4: 0.09465, L_5: 0.0823, m_1: 3.7, m_2: 8.393,"
        " m_3: 2.275, m_4: 1.219, m_5: 0.1879}\n"
    )
    tex = render_chain(derive(spec), "tex")
    assert "0.39225" in tex and not re.search(r"0\.0{9}", tex), re.findall(r".{40}0\.0{9}.{40}", tex)[:3]


def evaluate(poly: TrigPoly, theta: np.ndarray, names: Sequence[sp.Symbol], values: Mapping[sp.Symbol, float]) -> float:
    """A TrigPoly at angles theta (radians) and parameter values, in floating point."""
    total = 0.0
    for (kind, freq, mono), coefficient in poly.terms.items():
        phase = float(np.dot(freq, theta))
        weight = np.prod([values[name] ** power for name, power in zip(names, mono)])
        total += float(coefficient) * weight * (np.cos(phase) if kind == 0 else np.sin(phase))
    return total


def test_values_are_substituted_and_leave_the_parameter_list() -> None:
    spec = parse("name: x\nlinks: [{}, {relation: perp, offset: d}]\nvalues: {L_1: 0.425, d_2: -1/8, m_2: 2}\n")
    assert spec.values == (("L_1", Fraction(17, 40)), ("d_2", Fraction(-1, 8)), ("m_2", Fraction(2)))
    linkage = linkage_from_spec(spec)
    assert linkage.bodies[1].translation == (sp.Rational(17, 40), sp.Rational(1, 8), 0)  # Rx(90) [0, 0, d]
    assert symbols.length(1) not in linkage.parameters and symbols.mass(2) not in linkage.parameters
    assert RX90 == linkage.bodies[1].rotation


def test_inertia_full_adds_products_of_inertia_about_the_cog() -> None:
    spec = parse("name: x\nlinks: [{}]\ninertia: full\ncog: 0.5\n")
    body = linkage_from_spec(spec).bodies[0]
    ixy, m, length = symbols.inertia("xy", 1), symbols.mass(1), symbols.length(1)
    assert body.inertia[1] == ixy  # xy entry: no parallel-axis term for a COG on the x axis
    assert body.inertia[3] == sp.expand(symbols.inertia("yy", 1) + m * length**2 / 4)


def test_at_places_a_joint_anywhere_in_its_parents_frame() -> None:
    spec = parse("name: x\nlinks: [{}, {relation: par, at: [0.3, -0.4, h2], offset: d}]\n")
    assert spec.links[1].at == (Fraction(3, 10), Fraction(-2, 5), "h2")
    body = linkage_from_spec(spec).bodies[1]
    assert body.translation == (sp.Rational(3, 10), sp.Rational(-2, 5), symbols.by_name("h2") + symbols.offset(2))
    assert "L_1" in parameter_names(spec)  # the parent's length stays a parameter (its COG may use it)


def test_top_level_cog_vector_gives_every_link_its_own_symbols() -> None:
    spec = parse("name: x\ncog: vector\nlinks: [{}, {relation: par, cog: 0.5}]\n")
    assert spec.links[0].cog_vector == ("xcog1", "ycog1", "zcog1") and spec.links[1].cog_vector is None
    assert spec.links[1].cog == Fraction(1, 2)


def test_the_example_spec_in_the_repository_loads(tmp_path: Path) -> None:
    path = tmp_path / "arm.yaml"
    path.write_text("name: arm\nlinks:\n  - {}\n  - {relation: perp, offset: 0.1, axis: -1}\ncog: vector\n")
    assert load_spec(path).links[1].axis == -1


BAD: list[tuple[str, str, str]] = [
    (
        "at-on-link-1",
        "name: x\nlinks: [{at: [1, 0, 0]}]\n",
        "SPEC:2:14: links[1].at: not allowed on link 1 (it sits on the base)",
    ),
    (
        "at-two-entries",
        "name: x\nlinks: [{}, {relation: par, at: [1, 0]}]\n",
        "SPEC:2:33: links[2].at: must be a list [x, y, z] in the parent's frame, got a list of 2 items",
    ),
    (
        "zero-not-a-number",
        "name: x\nlinks: [{}, {relation: par, zero: right}]\n",
        "SPEC:2:35: links[2].zero: must be a number of degrees, got 'right'",
    ),
    (
        "axis-two",
        "name: x\nlinks: [{axis: 2}]\n",
        "SPEC:2:16: links[1].axis: must be 1 (turns about +z) or -1 (about -z), got 2",
    ),
    (
        "offset-list",
        "name: x\nlinks: [{offset: [1]}]\n",
        "SPEC:2:18: links[1].offset: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), got a list",
    ),
    (
        "offset-reserved",
        "name: x\nlinks: [{offset: theta_1}]\n",
        (
            "SPEC:2:18: links[1].offset: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'theta_1' (a reserved name)"
        ),
    ),
    (
        "offset-standard-parameter",
        "name: x\nlinks: [{offset: MX_2}, {relation: perp}]\n",
        (
            "SPEC:2:18: links[1].offset: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'MX_2' (a reserved name)"
        ),
    ),
    (  # sympify reads 2 as Integer(2) and a_1 as Symbol('a_1'); lambdify's code calls array: in the README's
        "cog-sympy-reading-names",  # locals, a parameter of such a name broke reading the JSON back
        "name: x\nlinks: [{}, {relation: perp, cog: [Integer, Symbol, array]}]\n",
        (
            "SPEC:2:36: links[2].cog[1]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'Integer' (a reserved name)\n"
            "SPEC:2:45: links[2].cog[2]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'Symbol' (a reserved name)\n"
            "SPEC:2:53: links[2].cog[3]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'array' (a reserved name)"
        ),
    ),
    (  # keywords: the JSON's strings (Python) and the documents' MATLAB text could not be read back
        "cog-matlab-block-names",  # the documents' MATLAB blocks assign them: a COG named C was overwritten
        "name: x\nlinks: [{}, {relation: perp, cog: [C, G_x, zeros]}]\n",
        (
            "SPEC:2:36: links[2].cog[1]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'C' (a reserved name)\n"
            "SPEC:2:39: links[2].cog[2]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'G_x' (a reserved name)\n"
            "SPEC:2:44: links[2].cog[3]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'zeros' (a reserved name)"
        ),
    ),
    (
        "cog-keywords",
        "name: x\nlinks: [{}, {relation: perp, cog: [if, None, end]}]\n",
        (
            "SPEC:2:36: links[2].cog[1]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'if' (a reserved name)\n"
            "SPEC:2:40: links[2].cog[2]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'None' (a reserved name)\n"
            "SPEC:2:46: links[2].cog[3]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'end' (a reserved name)"
        ),
    ),
    (
        "cog-base-parameter-and-mass",
        "name: x\nlinks: [{}, {relation: par, cog: [ZZ_1R, m_1, 0]}]\n",
        (
            "SPEC:2:35: links[2].cog[1]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'ZZ_1R' (a reserved name)\n"
            "SPEC:2:42: links[2].cog[2]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), "
            "got 'm_1' (a reserved name)"
        ),
    ),
    (
        "cog-two-entries",
        "name: x\nlinks: [{cog: [1, 2]}]\n",
        (
            "SPEC:2:15: links[1].cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i), "
            "or vector (xcog_i, ycog_i, zcog_i) or a list [x, y, z] of numbers and parameter names, "
            "got a list of 2 items"
        ),
    ),
    (
        "cog-entry-bad",
        "name: x\nlinks: [{cog: [1, 'a b', 0]}]\n",
        ("SPEC:2:19: links[1].cog[2]: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), got 'a b'"),
    ),
    (
        "inertia-unknown-word",
        "name: x\nlinks: [{}]\ninertia: tensor\n",
        (
            "SPEC:3:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i about the COG) "
            "or full (also Ixy_i, Ixz_i, Iyz_i), got 'tensor'"
        ),
    ),
    (
        "values-not-mapping",
        "name: x\nlinks: [{}]\nvalues: [1]\n",
        "SPEC:3:9: values: must be a mapping of parameter names to numbers, got a list",
    ),
    (  # YAML's infinity and not-a-number: no digit separator or octal form to blame
        "values-nan",
        "name: x\nlinks: [{}]\nvalues: {L_1: .nan}\n",
        "SPEC:3:15: values.L_1: must be a number, got .nan (not a finite number)",
    ),
    (
        "values-not-number",
        "name: x\nlinks: [{}]\nvalues: {L_1: long}\n",
        "SPEC:3:15: values.L_1: must be a number, got 'long'",
    ),
    (
        "values-unknown-parameter",
        "name: x\nlinks: [{}, {relation: par}]\nvalues: {Lcog3: 1}\n",
        (
            "SPEC:3:10: values.Lcog3: not a parameter of this chain (its parameters: L_1, Lcog1, m_1, L_2, "
            "Lcog2, m_2) (did you mean 'Lcog2'?)"
        ),
    ),
    (
        "values-negative-mass-rotor-moment",
        "name: x\nlinks: [{}, {relation: perp}]\ninertia: 1\narmature: 1\n"
        "values: {m_1: -2, Ia_2: -1/2, Izz1: -0.1, Lcog1: -0.3}\n",
        (
            "SPEC:5:10: values.m_1: must not be negative (a mass), got -2\n"
            "SPEC:5:19: values.Ia_2: must not be negative (a rotor inertia), got -0.5\n"
            "SPEC:5:31: values.Izz1: must not be negative (a moment of inertia), got -0.1"
        ),
    ),
    (
        "values-negative-mass-beside-another-problem",  # every problem at once: the sign needs no chain
        "name: x\nlinks: [{}]\nvalues: {m_1: -1, L_1: abc}\n",
        "SPEC:3:10: values.m_1: must not be negative (a mass), got -1\n"
        "SPEC:3:24: values.L_1: must be a number, got 'abc'",
    ),
    *(  # YAML 1.1 would read these as 1000, 8 (octal), 16 and 90 (base 60): not what anyone typing them meant
        (
            f"values-yaml11-{label}",
            f"name: x\nlinks: [{{}}]\nvalues: {{L_1: {text}}}\n",
            f"SPEC:3:15: values.L_1: must be a number, got {text} (YAML's digit separators, octal, hex and base-60"
            " forms are not read; write plain decimal digits)",
        )
        for label, text in (("separator", "1_000"), ("octal", "010"), ("hex", "0x10"), ("base60", "1:30"))
    ),
    (
        "offset-and-zero-yaml11",
        "name: x\nlinks: [{}, {relation: par, offset: 0b1, zero: 1:30}]\n",
        (
            "SPEC:2:37: links[2].offset: must be a number or a parameter name ([A-Za-z][A-Za-z0-9_]*), got 0b1"
            " (YAML's digit separators, octal, hex and base-60 forms are not read; write plain decimal digits)\n"
            "SPEC:2:48: links[2].zero: must be a number of degrees, got 1:30 (YAML's digit separators, octal, hex"
            " and base-60 forms are not read; write plain decimal digits)"
        ),
    ),
    (
        "zero-beyond-a-hundred-turns",
        "name: x\nlinks: [{}, {relation: par, zero: 1e400}]\n",
        "SPEC:2:35: links[2].zero: must be within +-36000 degrees, got '1e400'",
    ),
    (
        "title-backslash",
        'name: x\ntitle: "a \\\\alpha arm"\nlinks: [{}]\n',
        "SPEC:2:8: title: must not contain a backslash (Org and LaTeX read \\word as a command)",
    ),
    (  # a heading and a header field: a line break would end them, a bell is written as it is
        "title-two-lines",
        'name: x\ntitle: "an arm\\nof two lines"\nlinks: [{}]\n',
        "SPEC:2:8: title: must be one line of printable text, got '\\n' (U+000A)",
    ),
    (
        "title-control",
        'name: x\ntitle: "a\\x07b"\nlinks: [{}]\n',
        "SPEC:2:8: title: must be one line of printable text, got '\\x07' (U+0007)",
    ),
    (  # a title goes into every .tex: pdflatex stops at a character its default fonts lack
        "title-cjk",
        'name: x\ntitle: "robot \u673a"\nlinks: [{}]\n',
        "SPEC:2:8: title: '\u673a' (U+673A) is not in the fonts pdflatex uses; write it in Latin letters",
    ),
    (
        "title-parallel",
        'name: x\ntitle: "arm \u2225 arm"\nlinks: [{}]\n',
        "SPEC:2:8: title: '\u2225' (U+2225) is not in the fonts pdflatex uses; write it in Latin letters",
    ),
    (  # a header field the .tex shows; meta.source and meta.joints it does not show, so they may hold any
        "meta-field-ogonek",
        'name: x\nlinks: [{}]\nmeta: {mfilename: "ramię.m", source: "ramię.urdf", joints: "łokieć"}\n',
        "SPEC:3:19: meta.mfilename: '\u0119' (U+0119) is not in the fonts pdflatex uses; write it in Latin letters",
    ),
    (
        "axis-hex",
        "name: x\nlinks: [{}, {relation: par, axis: 0x1}]\n",
        "SPEC:2:35: links[2].axis: must be 1 (turns about +z) or -1 (about -z), got 0x1",
    ),
]


@pytest.mark.parametrize(("case_id", "text", "expected"), BAD, ids=[c[0] for c in BAD])
def test_exact_message(case_id: str, text: str, expected: str) -> None:
    with pytest.raises(SpecError) as caught:
        parse(text)
    assert str(caught.value) == expected


def test_numbers_are_read_as_written() -> None:
    """Exactly the decimal digits written (not through a double), with an exponent as 1e-3 (which YAML 1.1
    leaves a string), and 1/3 as a fraction."""
    spec = parse(
        "name: x\nlinks: [{}, {relation: par, offset: 1e-3, zero: 1.5e1}]\n"
        "values: {L_1: 0.12345678901234567890123, m_1: 2.5E+2, Lcog1: '1/3', m_2: -0.0}\n"
    )
    assert dict(spec.values) == {
        "L_1": Fraction(12345678901234567890123, 10**23),
        "m_1": Fraction(250),
        "Lcog1": Fraction(1, 3),
        "m_2": Fraction(0),
    }
    assert (spec.links[1].offset, spec.links[1].zero) == (Fraction(1, 1000), Fraction(15))


def test_numbers_print_as_decimals_and_read_back_exactly() -> None:
    """A chain with values: its documents show 0.425, not 17/40, and the text expressions of the .tex read back
    to exactly the derived entries (decimals are read as the rationals they are; a product's number may sit
    inside its sum, where it writes fewer digits, so the entries are compared as values, exactly)."""
    from chaindyn_cli.check.published import parse_published_tex
    from chaindyn_cli.engine.derivation import derive
    from chaindyn_cli.publish.render import render_chain

    spec = parse(
        "name: nums\nlinks: [{}, {relation: perp, offset: d}, {relation: par}]\n"
        "values: {L_1: 0.425, d_2: -0.1197, Lcog2: 0.13585, m_2: 2.5}\nmeta: {datetime: 01-Jan-2026 00:00:00}\n"
    )
    d = derive(spec)
    tex = render_chain(d, "tex")
    assert "0.425" in tex and "17/40" not in tex and r"\frac{17}{40}" not in tex
    published = parse_published_tex(tex, "nums.tex")
    assert "(8000*L_2*m_3 + 2717)" not in tex and "(L_2*m_3 + 0.339625)" in tex  # not 1197*(8000 ...)/80000000
    for name in ("M", "G_x", "G_y", "G_z", "C", "B"):
        difference = (published.expanded(name) - d.expanded(name)).applyfunc(sp.expand)
        assert difference.is_zero_matrix, name
