"""What the generated code is, beyond being right: operation counts within the bars and equal to what the
printed code does, sin/cos of each angle once, shared subexpressions, headers, determinism."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
import sympy as sp
from export_harness import import_module, mixed_chain

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.engine.dag import Graph
from chaindyn_cli.engine.routines import STATE_ARRAYS, UNIT_RATES, ChainRoutines, Routine, build_routines
from chaindyn_cli.export import code_file_names, render_code
from chaindyn_cli.export import python as python_export
from chaindyn_cli.export.common import MAX_INLINE_DEPTH, Schedule
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import parse_spec

REPO_ROOT = Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"(?<![\w.])\d+\.?\d*(?:e[+-]?\d+)?")


def general_rnea(n: int) -> tuple[int, int]:
    """The cost of the general recursive Newton-Euler algorithm (multiplications, additions)."""
    return 150 * n - 48, 131 * n - 48


def test_six_link_mixed_chain_with_inertia_meets_the_bar() -> None:
    tau = build_routines(mixed_chain(6)).routine("inverse_dynamics").counts
    assert tau.mul <= 300 and tau.add <= 250, tau
    assert tau.trig <= 12


def test_inverse_dynamics_grows_linearly_up_to_twelve_links() -> None:
    counts = {n: build_routines(mixed_chain(n)).routine("inverse_dynamics").counts for n in range(3, 13)}
    for kind in ("mul", "add"):
        steps = [getattr(counts[n + 1], kind) - getattr(counts[n], kind) for n in range(4, 12)]
        assert max(steps) <= 1.1 * min(steps), f"{kind} per added link: {steps}"
    for n, c in counts.items():
        mul, add = general_rnea(n)
        assert c.mul < mul / 2 and c.add < add / 2, (n, c)


def _functions(source: str) -> dict[str, str]:
    """Function name -> body of a generated C file."""
    return dict(re.findall(r"^\w+ \w+?_(\w+)\([^)]*\)\n\{\n(.*?)^\}", source, flags=re.S | re.M))


def test_header_counts_are_what_the_printed_code_does(
    spec: ChainSpec, derived: Callable[[ChainSpec], Derivation]
) -> None:
    chain = build_routines(spec, derived(spec))
    source = render_code(chain, ("c",))[f"{chain.identifier}.c"]
    bodies = _functions(source)
    assert set(bodies) == {r.name for r in chain.routines}
    width = max(len(r.name) for r in chain.routines)  # the header's name column
    for routine in chain.routines:
        body = bodies[routine.name]
        lines = [line for line in body.splitlines() if "if (" not in line]
        statements = [line.split("=", 1)[1] for line in lines if "=" in line]
        statements += [line.split("return", 1)[1] for line in lines if line.strip().startswith("return ")]  # T, V
        code = NUMBER.sub("1", " ".join(statements))
        counted = {
            "mul": code.count("*"),
            "add": code.count("+") + code.count("-"),
            "trig": code.count("sin(") + code.count("cos("),
            "div": code.count("/"),
            "sqrt": code.count("sqrt("),
        }
        c = routine.counts
        assert counted == {"mul": c.mul, "add": c.add, "trig": c.trig, "div": c.div, "sqrt": c.sqrt}, routine.name
        assert f"{routine.name:<{width}}  {c.text()}" in source


def test_sin_and_cos_of_each_angle_once_and_no_expression_twice(derived: Callable[[ChainSpec], Derivation]) -> None:
    for spec in [load_spec(p) for p in sorted(REPO_ROOT.glob("specs/**/*.yaml"))] + [mixed_chain(12)]:
        chain = build_routines(spec, derived(spec) if spec.numlinks <= 3 else None)
        source = render_code(chain, ("c",))[f"{chain.identifier}.c"]
        for name, body in _functions(source).items():
            calls = re.findall(r"\b(sin|cos)\(([^()]*)\)", body)
            assert all(re.fullmatch(r"q\[\d+\]", arg) for _, arg in calls), (spec.name, name, calls)
            assert len(calls) == len(set(calls)), (spec.name, name)
            right_sides = [
                line.split("=", 1)[1] for line in body.splitlines() if line.strip().startswith("const double t")
            ]
            assert len(right_sides) == len(set(right_sides)), f"{spec.name} {name}: a subexpression computed twice"


def test_long_chain_needs_no_closed_form() -> None:
    chain = build_routines(mixed_chain(12))
    assert not chain.closed_form
    assert [r.name for r in chain.routines] == [
        "mass_matrix",
        "gravity",
        "velocity_terms",
        "inverse_dynamics",
        "forward_dynamics",
        "B",  # at unit rates, from the recursion
        "C",
        "coriolis_matrix",  # from B and C
        "kinetic_energy",
        "potential_energy",
        "regressor",  # from the recursion; base_regressor and base_parameters need the exact regressor
        "standard_parameters",
    ]
    assert chain.routine("B").method == chain.routine("C").method == UNIT_RATES
    assert len(chain.standard) == chain.routine("regressor").shape[1] == 5 * 12  # m, MX, XX, YY, ZZ each
    # link 1 turns about the base z axis only: Ixx1 and Iyy1 have no effect, every other parameter has
    expected = [p for p in linkage_from_spec(chain.spec).parameters if p.name not in ("Ixx1", "Iyy1")]
    assert list(chain.parameters) == expected
    assert [s.name for s in chain.zeroed] == ["Ixx1", "Iyy1"]  # XX_1 and YY_1 of pi read them as 0


def test_headers_name_chain_parameters_equation_and_counts(derived: Callable[[ChainSpec], Derivation]) -> None:
    spec = load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml")
    chain = build_routines(spec, derived(spec))
    files = render_code(chain)
    assert len(files) == 2 + 1 + 16 + 13  # C, Python, Octave: a file per routine and one per routine of a state
    order = ", ".join(f"p[{k}] {s.name}" for k, s in enumerate(chain.parameters))
    one_based = ", ".join(f"p({k + 1}) {s.name}" for k, s in enumerate(chain.parameters))
    for file, text in files.items():
        head = text[:4000]
        assert "dneperppar3: ⊥∥ (perp par), 3 links." in head, file
        assert "cog 0, inertia 0, gravity all" in head and "chaindyn 0.1.0" in head
        assert "tau = M(q) qdd + B(q) [qd_j qd_k] + C(q) [qd^2] + G_x g_x + G_y g_y + G_z g_z" in head
        assert "sin/cos" in head
        if file.endswith(".m"):
            assert one_based in " ".join(head.split()), file
        else:
            assert order in " ".join(head.split()), file
    assert str(chain.parameters) == str(derived(spec).parameters)


HEADER_SPECS = [
    (
        "name: w\nlinks: [{relation: perp, offset: 0.1}, {relation: par, zero: 90, axis: -1, cog: [x, 0.02, 0]},"
        " {relation: perpz, at: [L_2, 0.1, 0], cog: 1/2}]\ncog: 0\n",
        "Spec: link 1 on the base (perp to the base's z axis, offset 0.1); link 2 par on link 1 (zero 90 deg, "
        "axis -1, cog [x, 0.02, 0]); link 3 perpz on link 2 (at [L_2, 0.1, 0], cog 0.5); cog 0, inertia 0, "
        "gravity all.",
    ),
    (
        "name: v\nlinks: [{}, {relation: par}, {relation: par, cog: [0, 0, zc]}]\ncog: vector\n",
        "Spec: link 1 on the base; link 2 par on link 1; link 3 par on link 2 (cog [0, 0, zc]); "
        "cog vector (xcog_i, ycog_i, zcog_i), inertia 0, gravity all.",
    ),
]


@pytest.mark.parametrize(("text", "spec_line"), HEADER_SPECS, ids=["placed", "vector"])
def test_the_header_says_how_the_spec_places_every_link(text: str, spec_line: str) -> None:
    """Code read alone says where q = 0 has turned or shifted frames, and every COG the spec sets."""
    from chaindyn_cli.model.spec import parse_spec

    chain = build_routines(parse_spec(text, "h.yaml"), None)
    for file, code in render_code(chain, ("py", "c", "m")).items():
        comment = " ".join(re.sub(r"^\s*[*%#]?", "", line) for line in code[:3000].splitlines())
        assert spec_line in " ".join(comment.split()), file


def test_the_spec_line_breaks_between_links() -> None:
    """A robot's Spec: line is long: it breaks after a link's "; ", not inside one (layout, pinned exactly)."""
    from chaindyn_cli.model.spec import parse_spec

    text = (
        "name: wrap4\nlinks: [{zero: 90, offset: d}, {relation: perpz, zero: -90, cog: [xc2, 0, 0]},"
        " {relation: par, offset: d, cog: [xc3, 0, 0]}, {relation: par, zero: 90, offset: d, cog: [0, 0, zc4]}]\n"
        "inertia: full\n"
    )
    code = render_code(build_routines(parse_spec(text, "wrap4.yaml"), None), ("py",))["wrap4.py"]
    assert code.splitlines()[2:6] == [
        "Spec: link 1 on the base (zero 90 deg, offset d_1);",
        "  link 2 perpz on link 1 (zero -90 deg, cog [xc2, 0, 0]);",
        "  link 3 par on link 2 (offset d_3, cog [xc3, 0, 0]);",
        "  link 4 par on link 3 (zero 90 deg, offset d_4, cog [0, 0, zc4]); cog 0, inertia full, gravity all.",
    ]


def test_generation_is_deterministic_across_processes() -> None:
    script = (
        "import hashlib; from chaindyn_cli import load_spec, derive; from chaindyn_cli.export import generate_code;"
        f"s = load_spec({str(REPO_ROOT / 'specs/threelink/dnetypeA3.yaml')!r});"
        "files = generate_code(s, derive(s));"
        "print(hashlib.sha256(repr(sorted(files.items())).encode()).hexdigest())"
    )
    digests = set()
    for seed in ("0", "1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=REPO_ROOT)
        assert run.returncode == 0, run.stderr
        digests.add(run.stdout.strip())
    assert len(digests) == 1


def test_a_parameter_the_closed_form_does_not_use_is_set_to_zero_and_left_out_of_p(
    derived: Callable[[ChainSpec], Derivation], tmp_path: Path
) -> None:
    """The family has no such parameter, so pretend the closed form showed that m_1 has no effect: the
    recursions still reach it, and the code must neither take it in p nor use it."""
    spec = load_spec(REPO_ROOT / "specs/twolink/dnepar2.yaml")
    derivation = derived(spec)
    dropped = next(p for p in derivation.parameters if p.name == "m_1")
    doctored = dataclasses.replace(derivation, parameters=tuple(p for p in derivation.parameters if p != dropped))
    honest = build_routines(spec, derivation)
    assert dropped in honest.parameters and not honest.zeroed
    chain = build_routines(spec, doctored)
    assert chain.zeroed == (dropped,) and chain.parameters == doctored.parameters
    for routine in chain.routines:
        assert dropped not in chain.graph.inputs((*routine.nodes, *routine.guards), "p"), routine.name
    (text,) = render_code(chain, ("py",)).values()
    assert "Not in p (no effect on the equations of motion; pi and V read them as 0): m_1" in text
    code = text.split('"""', 2)[2].split("\ndef ", 1)[1]  # the functions (m_1 is a standard parameter's name too)
    assert not re.search(r"\bm_1\b", code)  # only the header mentions it
    (tmp_path / "dnepar2.py").write_text(text, encoding="utf-8")
    module = import_module(tmp_path / "dnepar2.py")
    p = {name: 1.0 for name in module.PARAMETERS}
    assert module.ZEROED == ("m_1",)  # a mapping may name it where it has no effect
    assert np.array_equal(module.mass_matrix([0.1, 0.2], {**p, "m_1": 5.0}), module.mass_matrix([0.1, 0.2], p))
    for where, call in (  # not where it would count: pi and V read it as 0
        ("standard_parameters", lambda: module.standard_parameters({**p, "m_1": 5.0})),
        ("potential_energy", lambda: module.potential_energy([0.1, 0.2], {**p, "m_1": 5.0}, [0, 0, 9.81])),
    ):
        with pytest.raises(KeyError) as raised:
            call()
        message = "p: no effect on the equations of motion (ZEROED; pi and V read them as 0): m_1"
        assert raised.value.args == (message,), where


def _compact_base_regressor_cost(spec: ChainSpec, derived: Callable[[ChainSpec], Derivation]) -> float:
    """What the documents' compact Y_b would cost as code: the same DAG, CSE and counting."""
    from chaindyn_cli.engine.dag import Graph, SympyConverter
    from chaindyn_cli.engine.regressor import regressor
    from chaindyn_cli.model import symbols

    reg = regressor(spec)
    g = Graph()
    n = spec.numlinks
    nodes = {k: g.input("k", k) for k in reg.kinematic}
    for i in range(n):
        nodes[symbols.by_name(f"thetad_{i + 1}")] = g.input("qd", i)
        nodes[symbols.by_name(f"thetadd_{i + 1}")] = g.input("qdd", i)
    for w, axis in enumerate("xyz"):
        nodes[symbols.by_name(f"g_{axis}")] = g.input("g", w)
    convert = SympyConverter(g, nodes, list(reg.angles))
    return g.count([convert(e) for e in reg.base.Y]).cost()


def test_the_regressor_recursion_beats_the_closed_form(derived: Callable[[ChainSpec], Derivation]) -> None:
    """Why the regressors come from the recursion only: the documents' compact Y_b, as code, never needs
    fewer operations (a family chain, or a chain with inertia); one two-link chain ties."""
    specs = [load_spec(p) for p in sorted(REPO_ROOT.glob("specs/**/*.yaml"))] + [mixed_chain(4)]
    for spec in specs:
        chain = build_routines(spec, derived(spec))
        recursion = chain.routine("base_regressor").counts.cost()
        assert recursion <= _compact_base_regressor_cost(spec, derived), spec.name
        assert chain.routine("regressor").method == "customised Newton-Euler regressor"


def test_a_sum_thousands_of_terms_deep_prints_in_statements_no_deeper_than_the_bound() -> None:
    """A 7-link arm's closed form inlined sums 4,000 operations deep: past Python's recursion limit (the
    printers recurse) and the 200 nested parentheses Python's parser reads. Temporaries bound the nesting."""
    graph = Graph()
    masses = sp.symbols("m_1:41")
    terms = []
    for k in range(4000):
        sin_q, cos_q = graph.sincos(k % 3)
        terms.append(graph.mul(graph.input("p", masses[k % 40]), sin_q if k % 2 else cos_q))
    root = graph.neg(graph.sum(terms))
    routine = Routine("deep", ("q", "p"), "y", (1, 1), (root,), "test", graph.count([root]))
    schedule = Schedule(graph, routine, masses, python_export.DIALECT)
    statements = [f"{schedule.names[n]} = {schedule.expression(n)}" for n in schedule.temporaries]
    statements.append(f"y = {schedule.expression(root, top=root not in schedule.names)}")
    assert len(statements) > 4000 // MAX_INLINE_DEPTH
    assert max(s.count("+") + s.count("-") + s.count("*") for s in statements) <= MAX_INLINE_DEPTH
    rng = np.random.default_rng(7)
    q, p = rng.normal(size=3), rng.normal(size=40)
    scope = {"sin": math.sin, "cos": math.cos} | {f"q{i + 1}": q[i] for i in range(3)}
    scope |= {schedule.parameter_names[m]: p[k] for k, m in enumerate(masses)}
    exec(compile("\n".join(statements), "deep", "exec"), scope)
    expected = -sum(p[k % 40] * (math.sin(q[k % 3]) if k % 2 else math.cos(q[k % 3])) for k in range(4000))
    assert scope["y"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    "text",
    ["name: one-link\nlinks: [{}]\n", "name: 2perp\nlinks: [{}, {relation: perp}]\n", None],
    ids=["one link, no B", "two links, a name that is no identifier", "six links, code alone"],
)
def test_the_code_files_are_known_before_deriving(text: str | None, derived: Callable[[ChainSpec], Derivation]) -> None:
    """code_file_names (what the writer checks, and what tells two chains' files apart, before any work) is
    exactly what render_code writes: B only with two links, the base routines only with the closed form."""
    spec = mixed_chain(6) if text is None else parse_spec(text, "spec.yaml")
    closed_form = spec.numlinks <= 5
    routines = build_routines(spec, derived(spec) if closed_form else None)
    for formats in (("c", "py", "m"), ("m",), ("py",)):
        expected = sorted(render_code(routines, formats))
        assert sorted(code_file_names(spec.name, spec.numlinks, closed_form, formats)) == expected, formats
    if spec.numlinks == 1:  # and every file's header says why a routine the README lists is not there
        for name, text in render_code(routines, ("c", "py", "m")).items():
            if name.endswith((".h", ".py")) or name.endswith("_mass_matrix.m"):
                assert "one joint has no product of two rates, so B has no column and there is no B routine" in text


#: titles that a comment or docstring would obey: C's */ (end) and /* (within a comment: an error under
#: -Wall -Werror), both at once, Python's triple quotes, and Octave's block comment marks and continuation
TITLES = {
    "closing */ and triple quotes": 'a */ b """" c "',
    "opening /*": "arm /* nested ??/",
    "/*/ and //*": "x /*/ y //* z",
    "Octave %{ %} ... #{": "%{ a %} b ... #{",
}


@pytest.mark.parametrize("title", TITLES.values(), ids=TITLES.keys())
def test_a_title_that_would_close_the_header_comment_is_shown_not_obeyed(tmp_path: Path, title: str) -> None:
    """A title with */ (C's end of comment) or \"\"\" (Python's end of docstring) left the code unable to
    compile or import, and one with /* failed gcc -Wall -Werror ("/*" within comment) in .c and .h; the
    header shows the title and the code still compiles (strict C99 and GCC's default dialect), imports and
    runs, in Octave too. (A newline or backslash in a title the spec refuses.)"""
    from export_harness import STRICT_C_FLAGS, require_tool, run_octave

    quoted = title.replace("'", "''")
    spec = parse_spec(f"name: w\ntitle: '{quoted}'\nlinks: [{{}}, {{relation: par}}]\n", "w.yaml")
    assert spec.title == title
    files = render_code(build_routines(spec), ("c", "py", "m"))
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    (tmp_path / "only_header.c").write_text('#include "w.h"\nint main(void) { return 0; }\n', encoding="utf-8")
    for flags in (STRICT_C_FLAGS, ("-Wall", "-Wextra", "-Werror")):
        for source in ("w.c", "only_header.c"):
            compiled = subprocess.run(
                [require_tool("cc"), *flags, "-c", source], cwd=tmp_path, capture_output=True, text=True
            )
            assert compiled.returncode == 0, compiled.stderr
    module = import_module(tmp_path / "w.py")
    assert f"w: \u2225 ({title}), 2 links." == module.__doc__.splitlines()[0]
    p = [1.0] * len(module.PARAMETERS)
    expected = module.mass_matrix([0.1, 0.2], p)
    got = run_octave(tmp_path, [("M", "w_mass_matrix", [np.array([0.1, 0.2]), np.array(p)], 1)])
    np.testing.assert_allclose(got["M"][0], expected.reshape(-1, order="F"), rtol=1e-12)


#: chains whose kinematic symbols Y does not all contain (d_1 shifts along the base's z axis, which no torque
#: feels; L_1 of a one-link chain only places the tip), and ones where it contains them all
KINEMATIC_CASES = {
    "offset on link 1": "name: kin\nlinks: [{offset: d}, {relation: perp}]\n",
    "offset on link 2": "name: kin2\nlinks: [{}, {relation: perp, offset: d}]\n",
    "one link": "name: one\nlinks: [{}]\ninertia: 1\n",
    "joint placed (at)": "name: at3\nlinks: [{}, {relation: perp}, {relation: par, at: [L_2, h, 1/4]}]\n",
    "dneperppar3": None,
}


@pytest.mark.parametrize("text", KINEMATIC_CASES.values(), ids=KINEMATIC_CASES.keys())
def test_the_json_kinematic_list_is_the_k_the_code_takes(
    text: str | None, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """The JSON's "kinematic" (the lengths Y holds, as README says) listed d_1 of an offset first link, which
    neither Y nor the code's k has: a k built from the JSON was misread by C without a word. It is the
    code's k, name for name and in order: the routines', Python's KINEMATIC and the C header's k[i]."""
    import json

    from chaindyn_cli.publish.json_doc import chain_json

    spec = (
        load_spec(REPO_ROOT / "specs" / "threelink" / "dneperppar3.yaml")
        if text is None
        else parse_spec(text, "k.yaml")
    )
    derivation = derived(spec)
    listed = json.loads(chain_json(derivation))["regressor"]["kinematic"]
    chain = build_routines(spec, derivation)
    assert listed == [k.name for k in chain.kinematic]
    files = render_code(chain, ("c", "py"))
    namespace: dict[str, object] = {}
    exec(compile(files[f"{spec.name}.py"], f"{spec.name}.py", "exec"), namespace)
    assert listed == list(namespace["KINEMATIC"])
    header = files[f"{spec.name}.h"].split("Kinematic parameters k", 1)[1].split("Standard parameters", 1)[0]
    assert listed == re.findall(r"k\[\d+\] (\w+)", header)


# -- parameters named as the code names its own ------------------------------------------------------------
#: Names a spec may give a parameter that the generated code of some language uses itself: Octave's _many
#: locals and the functions it calls, Python's unpacked state (q1, gx) and the module's constants, C's output
#: arguments, keywords (asm and typeof in GCC's default gnu mode) and math.h macros (M_PI, linux and unix in a
#: GNU mode), the chain's own C macro ({macro}: R7_N for chain r7), and p_<k>, the fallback's own form.
#: (Python's, MATLAB's and Octave's keywords, end and function among them, the documents' M, B, C, G_x,
#: zeros, and names the documents would print as their symbols, tau1 as the torque tau_1, a spec refuses:
#: test_spec_extended.py, test_spec_errors.py.)
RISKY_NAMES = (
    "x y z S bad state status all any find reshape NaN nan size numel ndims error nargout"
    " q1 qd1 qdd1 gx gy gz q qd g h T V KINEMATIC PARAMETERS ZEROED N np float match"
    " Cqd NAN INFINITY HUGE_VAL HUGE_VALF M_PI FP_NAN linux unix double true bool asm typeof {macro} p_4"
).split()
HARMLESS = ("xa", "xb", "xc")
#: a names a COG coordinate of link 2 and a joint place of link 3 (so it is in p and in the regressors' k);
#: b and c COG coordinates of links 1 and 3, before and after a in p.
RISKY_SPEC = (
    "name: {name}\nlinks: [{{cog: ['{b}', 0, 0]}}, {{relation: perp, cog: ['{a}', 0.1, 0]}},"
    " {{relation: par, at: ['{a}', 0.2, 0], cog: ['{c}', 0, 0.1]}}]\ninertia: 1\n"
)
#: A name reserved in some language, and a parameter before or after it called what its fallback p_<k>
#: would be (p_<k>: a's place in p): the fallback must take a name no parameter has.
FALLBACK_CLASHES = [
    (("p", "{fallback}", "xc"), "p after p_<k>"),
    (("double", "{fallback}", "xc"), "double after p_<k>"),
    (("S", "{fallback}", "xc"), "S after p_<k>"),
    (("gx", "{fallback}", "xc"), "gx after p_<k>"),
    (("p", "xb", "{fallback}"), "p before p_<k>"),
]
RISKY_CASES = [(HARMLESS, "harmless")]
RISKY_CASES += [((a, *HARMLESS[1:]), a.replace("{macro}", "R<k>_N")) for a in RISKY_NAMES]
RISKY_CASES += FALLBACK_CLASHES
#: The risky fixture: the code's folder, the chains by case label, the files by name, and the arguments of
#: one state (chain, state) and of both states as rows (chain).
Risky = tuple[
    Path,
    dict[str, ChainRoutines],
    dict[str, str],
    Callable[[ChainRoutines, int], dict[str, np.ndarray]],
    Callable[[ChainRoutines], dict[str, np.ndarray]],
]


@pytest.fixture(scope="module")
def risky(derived: Callable[[ChainSpec], Derivation], tmp_path_factory: pytest.TempPathFactory) -> Risky:
    """Every case's chain (r0 the harmless one), its code written to one folder, and the arguments each
    routine is called with: two states (one g for both) and the same p (k: the same values) for every case."""
    folder = tmp_path_factory.mktemp("risky")
    a, b, c = HARMLESS
    harmless = build_routines(parse_spec(RISKY_SPEC.format(name="r", a=a, b=b, c=c), "r.yaml"))
    names = [s.name for s in harmless.parameters]
    assert names.index(b) < names.index(a) < names.index(c)
    fallback = f"p_{names.index(a) + 1}"
    chains = {}
    for k, (case, label) in enumerate(RISKY_CASES):
        name = f"r{k}"
        case = tuple(x.format(macro=f"{name.upper()}_N", fallback=fallback) for x in case)
        spec = parse_spec(RISKY_SPEC.format(name=name, a=case[0], b=case[1], c=case[2]), f"{name}.yaml")
        chain = build_routines(spec, derived(spec))
        assert [s.name for s in chain.parameters] == [dict(zip(HARMLESS, case)).get(n, n) for n in names], label
        chains[label] = chain
    files = {}
    for chain in chains.values():
        files.update(render_code(chain, ("c", "py", "m")))
    for file, text in files.items():
        (folder / file).write_text(text, encoding="utf-8")
    rng = np.random.default_rng(20251212)
    p = rng.uniform(0.3, 1.2, len(chains["harmless"].parameters))
    states = [
        {
            "q": rng.uniform(-3, 3, 3),
            "qd": rng.uniform(-2, 2, 3),
            "qdd": rng.uniform(-2, 2, 3),
            "tau": rng.uniform(-5, 5, 3),
        }
        for _ in range(2)
    ]
    g = np.array([1.5, -2.0, 9.81])

    def arguments(chain: ChainRoutines, state: int) -> dict[str, np.ndarray]:
        values = dict(zip(chain.parameters, p))
        return {**states[state], "g": g, "p": p, "k": np.array([values[s] for s in chain.kinematic])}

    def rows(chain: ChainRoutines) -> dict[str, np.ndarray]:  # both states as rows, for the _many routines
        return {**arguments(chain, 0), **{a: np.vstack([s[a] for s in states]) for a in STATE_ARRAYS}}

    return folder, chains, files, arguments, rows


def _flat(value: npt.ArrayLike) -> np.ndarray:
    return np.asarray(value, dtype=float).reshape(-1, order="F")


Results = tuple[dict[tuple[str, str, str], np.ndarray], dict[str, str]]  # (case, routine, state): value; errors


@pytest.fixture(scope="module")
def risky_c(risky: Risky) -> Results:
    """Every case's every routine through its own C library (strict C99; each case alone, so that one
    that does not compile fails alone), at both states."""
    from export_harness import call_c, compile_library, require_tool

    folder, chains, files, arguments, _ = risky
    sources = sorted(str(folder / f) for f in files if f.endswith(".c"))
    gnu = subprocess.run(  # a GNU mode defines M_PI, unix and linux besides: each file's errors, if any
        [require_tool("cc"), "-std=gnu17", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", *sources],
        capture_output=True,
        text=True,
    )
    out, errors = {}, {}
    for label, chain in chains.items():
        try:
            own = {f: t for f, t in files.items() if f in (f"{chain.identifier}.c", f"{chain.identifier}.h")}
            library = compile_library(own, folder / "c" / chain.identifier, chain.identifier)
            assert f"{chain.identifier}.c:" not in gnu.stderr, gnu.stderr[-3000:]
            for state in range(2):
                for routine in chain.routines:
                    result = call_c(library, chain, routine.name, arguments(chain, state))
                    if routine.name == "forward_dynamics":
                        status, result = result
                        assert status == 0, f"forward_dynamics: status {status}"
                    out[label, routine.name, str(state)] = _flat(result)
        except AssertionError as error:
            errors[label] = str(error)
    return out, errors


@pytest.fixture(scope="module")
def risky_python(risky: Risky) -> Results:
    """Every case's every routine from its imported module, at both states and as <routine>_many."""
    folder, chains, _, arguments, rows = risky
    out, errors = {}, {}
    for label, chain in chains.items():
        try:
            module = import_module(folder / f"{chain.identifier}.py")
            for routine in chain.routines:
                for state in range(2):
                    values = arguments(chain, state)
                    result = getattr(module, routine.name)(*(values[a] for a in routine.arguments))
                    out[label, routine.name, str(state)] = _flat(result)
                if routine.state_arrays:
                    values = rows(chain)
                    many = getattr(module, f"{routine.name}_many")(*(values[a] for a in routine.arguments))
                    out[label, routine.name, "many"] = _flat(many)
        except Exception as error:  # the case's test reports it
            errors[label] = f"{type(error).__name__}: {error}"
    return out, errors


@pytest.fixture(scope="module")
def risky_octave(risky: Risky) -> Results:
    """Every case's every file in one octave-cli process (a call that fails is that case's error), at both
    states and as _many.m."""
    from export_harness import run_octave

    folder, chains, _, arguments, rows = risky
    calls = []
    for chain in chains.values():
        for routine in chain.routines:
            function = f"{chain.identifier}_{routine.name}"
            nout = 2 if routine.name == "forward_dynamics" else 1
            for state in range(2):
                values = arguments(chain, state)
                calls.append(
                    (
                        f"{chain.identifier}|{routine.name}|{state}",
                        function,
                        [values[a] for a in routine.arguments],
                        nout,
                    )
                )
            if routine.state_arrays:
                values = rows(chain)
                calls.append(
                    (
                        f"{chain.identifier}|{routine.name}|many",
                        f"{function}_many",
                        [values[a] for a in routine.arguments],
                        nout,
                    )
                )
    failed: dict[str, str] = {}
    results = run_octave(folder, calls, errors=failed)
    labels = {chain.identifier: label for label, chain in chains.items()}  # keyed by identifier: labels have spaces
    out, errors = {}, {}
    for key, message in failed.items():
        errors.setdefault(labels[key.split("|")[0]], f"{key}: {message}")
    for key, outputs in results.items():
        identifier, routine, variant = key.split("|")
        out[labels[identifier], routine, variant] = outputs[0]
        if routine == "forward_dynamics" and outputs[1].any():
            errors.setdefault(labels[identifier], f"{key}: status {outputs[1]}")
    return out, errors


@pytest.mark.parametrize("language", ["risky_c", "risky_python", "risky_octave"], ids=["C", "Python", "Octave"])
@pytest.mark.parametrize("label", [label for _, label in RISKY_CASES[1:]])
def test_a_parameter_named_as_the_code_names_its_own_changes_no_result(
    request: pytest.FixtureRequest, language: str, label: str
) -> None:
    """A spec may call a parameter x, z, S, q1, gx, Cqd, NAN or p_4: the code renames it where its language
    uses the name (Octave's _many files' z = zeros(S, 1) overwrote a parameter z; Python unpacked the state
    into q1 and gx over parameters of those names; C did not compile Cqd or NAN; a renamed parameter took
    the p_<k> another parameter had), and every routine of every language gives what it gives for the same
    chain with harmless names (xa, xb, xc)."""
    results, errors = request.getfixturevalue(language)
    assert "harmless" not in errors, errors["harmless"]
    assert label not in errors, errors[label]
    expected = {key[1:]: value for key, value in results.items() if key[0] == "harmless"}
    found = {key[1:]: value for key, value in results.items() if key[0] == label}
    assert found.keys() == expected.keys()
    for (routine, variant), value in expected.items():
        assert np.all(np.isfinite(value)), (routine, variant)
        ours = found[routine, variant]
        assert ours.shape == value.shape, (routine, variant)
        np.testing.assert_allclose(
            ours,
            value,
            rtol=1e-12,
            atol=1e-12 * (1 + np.abs(value).max(initial=0)),
            err_msg=f"{label}: {routine} ({variant})",
        )


def _c_identifiers(code: str) -> set[str]:
    """The identifiers of C code, outside its comments, strings and #include lines."""
    code = re.sub(r"/\*.*?\*/", " ", code, flags=re.S)
    code = re.sub(r"^\s*#\s*include.*$", " ", code, flags=re.M)
    code = re.sub(r"^\s*#\s*\w+", " ", code, flags=re.M)  # the directive's word (#define, #ifndef)
    code = re.sub(r'"[^"\n]*"', " ", code)
    return set(re.findall(r"(?<![\w.])[A-Za-z_]\w*", code))


def _octave_identifiers(code: str) -> set[str]:
    """The identifiers of a MATLAB/Octave file, outside its comments and strings ('...', not the .' of a
    transpose)."""
    lines = [line for line in code.splitlines() if not line.lstrip().startswith("%")]
    text = re.sub(r"(?<![\w\].)'])'(?:[^'\n]|'')*'", " ", "\n".join(lines))
    return set(re.findall(r"(?<![\w.])[A-Za-z_]\w*", text))


def _python_identifiers(code: str) -> set[str]:
    """The names the routines of a generated module use (arguments, locals, globals they read): helpers and
    constants are the module's, out of a parameter's reach."""
    import ast

    names = set()
    for node in ast.parse(code).body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            for inner in ast.walk(node):
                if isinstance(inner, ast.Name):
                    names.add(inner.id)
                elif isinstance(inner, ast.arg):
                    names.add(inner.arg)
    return names


def test_every_name_the_generated_code_uses_is_reserved_or_a_local_of_its_own(
    risky: Risky, derived: Callable[[ChainSpec], Derivation]
) -> None:
    """What keeps a parameter from taking a name the code uses: each printer's reserved(chain) holds every
    identifier its code writes but the parameters' and temporaries' names (the keywords and functions it
    calls, its locals and arguments, C's macros). Read from the code of the risky chains, a chain without
    the closed form, a one-link chain and a family chain with rotors: a printer that starts writing a new
    name fails here until the name is reserved."""
    from chaindyn_cli.export import c, octave, python

    _, chains, *_ = risky
    others = [
        build_routines(mixed_chain(6)),
        build_routines(parse_spec("name: one\nlinks: [{}]\n", "one.yaml")),
    ]
    rotors = dataclasses.replace(load_spec(REPO_ROOT / "specs/threelink/dneperppar3.yaml"), armature=1)
    others.append(build_routines(rotors, derived(rotors)))
    languages = [
        (c, ("c",), (c.DIALECT,), _c_identifiers),
        (python, ("py",), (python.DIALECT, python.MANY_DIALECT), _python_identifiers),
        (octave, ("m",), (octave.DIALECT, octave.MANY_DIALECT), _octave_identifiers),
    ]
    for chain in [*chains.values(), *others]:
        for module, formats, dialects, identifiers in languages:
            reserved = module.reserved(chain)
            own: set[str] = set()  # the parameters' and temporaries' names
            for routine in chain.routines:
                for dialect in dialects:
                    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), dialect, reserved)
                    own |= {*schedule.parameter_names.values(), *schedule.names.values()}
            assert not {name for name in own if name in reserved}, (chain.identifier, module.__name__)
            for file, code in render_code(chain, formats).items():
                unknown = {name for name in identifiers(code) - own if name not in reserved}
                assert not unknown, f"{file}: {sorted(unknown)} not in {module.__name__}.reserved"


def test_a_renamed_parameter_takes_a_name_no_parameter_has_and_none_reserved() -> None:
    """p_<k> is the first choice; while a parameter has it (a spec may say p_2) or it is reserved, p_<k>_2,
    p_<k>_3, ..."""
    from chaindyn_cli.export.common import Reserved, parameter_names

    p_2_2, double, p_2, m_pi, b = sp.symbols("p_2_2 double p_2 M_PI b")
    reserved = Reserved(frozenset({"double", "p_4"}), prefixes=("M_",))
    names = parameter_names((p_2_2, double, p_2, m_pi, b), reserved)
    assert names == {p_2_2: "p_2_2", double: "p_2_3", p_2: "p_2", m_pi: "p_4_2", b: "b"}
