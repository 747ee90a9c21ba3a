"""Generated code through the command line: `chaindyn derive --format py,c,m` (mixed with documents, and for
long chains without the closed form), `regenerate` writing <group>/code/, `diff` checking it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np
import pytest
from click.testing import CliRunner
from export_harness import STRICT_C_FLAGS, import_module, require_tool

from chaindyn_cli import ChainSpec, derive, load_spec
from chaindyn_cli.cli import main

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"
PERPPAR = SPECS / "threelink" / "dneperppar3.yaml"
ROUTINES = (
    "mass_matrix",
    "gravity",
    "velocity_terms",
    "inverse_dynamics",
    "forward_dynamics",
    "B",
    "C",
    "coriolis_matrix",
    "kinetic_energy",
    "potential_energy",
    "regressor",
    "standard_parameters",
)
#: What the closed form adds: the base parameters (the exact regressor is derived like it).
CLOSED_FORM = ("base_regressor", "base_parameters", "floor_base_regressor", "floor_base_parameters")


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def _files(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def test_derive_writes_code_next_to_documents(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "py,c,m,tex"])
    assert result.exit_code == 0, result.output
    octave = [f"dneperppar3_{r}.m" for r in (*ROUTINES, *CLOSED_FORM)]
    octave += [f"dneperppar3_{r}_many.m" for r in (*ROUTINES, *CLOSED_FORM) if not r.endswith("_parameters")]
    assert _files(tmp_path) == sorted(["dneperppar3.py", "dneperppar3.c", "dneperppar3.h", "dneperppar3.tex", *octave])
    module = import_module(tmp_path / "dneperppar3.py")
    assert module.PARAMETERS == tuple(p.name for p in derive(load_spec(PERPPAR)).parameters)
    p = dict.fromkeys(module.PARAMETERS, 1.0)
    zero = np.zeros(3)
    # at rest, tau is G g: with g along the first joint axis (base z) no torque is needed at joint 1
    tau = module.inverse_dynamics(zero, zero, zero, p, [0.0, 0.0, 9.81])
    assert tau.shape == (3,) and abs(tau[0]) < 1e-12 and abs(tau[1]) > 1.0


def test_derive_prints_the_parameter_order(runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, ["derive", str(PERPPAR), "--format", "c"])
    assert result.exit_code == 0, result.output
    order = ", ".join(p.name for p in derive(load_spec(PERPPAR)).parameters)
    assert f"  parameters p: {order}\n" in result.output
    assert f"  wrote dneperppar3.h, dneperppar3.c in the current folder ({tmp_path})\n" in result.output
    header = (tmp_path / "dneperppar3.h").read_text(encoding="utf-8")
    assert "p[0] L_1, p[1] Lcog1, p[2] m_1" in header


LONG_SPEC = (
    """name: long12
title: mixed chain of twelve links
links:
  - {}
"""
    + "".join(f"  - {{relation: {r}}}\n" for r in (("perp", "par", "perpz", "perp", "par") * 3)[:11])
    + """cog: 0
inertia: 1
gravity: all
"""
)


def test_a_long_chain_gets_code_without_the_closed_form(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from chaindyn_cli import pipeline

    spec = tmp_path / "long12.yaml"
    spec.write_text(LONG_SPEC, encoding="utf-8")

    def no_closed_form(_spec: ChainSpec, *progress: Callable[[str], None]) -> NoReturn:
        raise AssertionError("code alone for a 12-link chain must not derive the closed form")

    monkeypatch.setattr(pipeline, "derive", no_closed_form)
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, ["derive", str(spec), "--format", "c,py,m"])
    assert result.exit_code == 0, result.output
    assert "long12: " in result.output and "12 links; code from the recursions" in result.output
    assert "so no base regressors or parameters: add json to --format and --max-links 12 for them)" in result.output
    octave = sorted(
        f"long12_{r}{many}.m" for r in ROUTINES for many in ("", "_many") if not (r.endswith("_parameters") and many)
    )
    assert [f for f in _files(tmp_path) if f != "long12.yaml"] == sorted(["long12.c", "long12.h", "long12.py", *octave])
    header = (tmp_path / "long12.h").read_text(encoding="utf-8")
    assert "long12_base" not in header and "long12_B(" in header and "long12_regressor(" in header
    said = " ".join(line.lstrip(" *") for line in header.splitlines())
    assert "B and C come from the recursion; the base regressors and parameters need" in said
    assert "e.g. --format py,json, to get them; past 7 links with --max-links N as well)" in said
    # documents need the closed form: for 12 links it is refused by the link limit, and lifting it derives it
    result = runner.invoke(main, ["derive", str(spec), "--format", "tex"])
    assert result.exit_code == 2 and "12 links is more than the limit of 7" in result.stderr
    result = runner.invoke(main, ["derive", str(spec), "--format", "tex", "--no-limit"])
    assert result.exit_code != 0 and "code alone for a 12-link chain must not derive the closed form" in result.stderr


def test_regenerate_writes_code_and_diff_checks_it(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["--specs", str(specs), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *args, "-q", "--no-cache"]).exit_code == 0
    code = out / "twolink" / "code"
    for name in ("dnepar2", "dneperp2", "dneperz2"):
        assert {f"{name}.c", f"{name}.h", f"{name}.py", f"{name}_inverse_dynamics.m", f"{name}_B.m"} <= set(
            _files(code)
        )
    assert runner.invoke(main, ["diff", *args]).exit_code == 0
    source = code / "dnepar2.c"
    text = source.read_text(encoding="utf-8")
    source.write_text(text.replace("tau[0] = ", "tau[0] = 2.0*"), encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1
    assert f"{source}: changed" in result.output
    source.write_text(text, encoding="utf-8")
    # a routine an earlier version wrote (retired since) is chaindyn's own; a .m named after no routine of any
    # version is the user's (a copy, dnepar2_B_mine.m), and diff and --prune leave it alone
    monkeypatch.setattr("chaindyn_cli.engine.names.RETIRED_ROUTINE_NAMES", ("old_routine",))
    stale, copy = code / "dnepar2_old_routine.m", code / "dnepar2_B_mine.m"
    for path in (stale, copy):
        path.write_bytes((code / "dnepar2_B.m").read_bytes())
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1
    assert f"{stale}: not produced by regenerate (stale? regenerate --prune removes it)" in result.output
    assert str(copy) not in result.output


def test_the_committed_code_compiles_cleanly(tmp_path: Path) -> None:
    cc = require_tool("cc")
    sources = sorted((REPO / "output").glob("*/code/*.c"))
    assert len(sources) == len(list(SPECS.glob("**/*.yaml")))
    for source in sources:
        run = subprocess.run(
            [cc, *STRICT_C_FLAGS, "-c", str(source), "-o", str(tmp_path / f"{source.stem}.o")],
            capture_output=True,
            text=True,
        )
        assert run.returncode == 0 and not run.stderr, f"{source}:\n{run.stderr}"


def test_the_readme_example_runs_on_the_committed_code(monkeypatch: pytest.MonkeyPatch) -> None:
    """The README's Python example, as written (it finds output/threelink/code/dneperppar3.py itself), run
    from the repository's root as a reader would."""
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    blocks = [b.split("```", 1)[0] for b in readme.split("```python\n")[1:]]
    (example,) = [b for b in blocks if "import dneperppar3 as chain" in b]
    monkeypatch.chdir(REPO)
    monkeypatch.setattr("sys.path", list(sys.path))  # the example's sys.path.insert does not outlive the test
    monkeypatch.delitem(sys.modules, "dneperppar3", raising=False)
    namespace: dict[str, object] = {}
    exec(compile(example, "README.md", "exec"), namespace)
    chain, p, q = namespace["chain"], namespace["p"], namespace["q"]
    assert np.allclose(namespace["tau"], chain.gravity(q, p, [0.0, 9.81, 0.0]))  # type: ignore[attr-defined]
    assert np.allclose(namespace["qdd"], 0.0, atol=1e-12)


#: (name, formats, what is wrong): a chain whose name its code cannot have - a Python file that imports
#: itself, cannot be imported, or hides or is hidden by the standard library's module; a C header standing
#: for a standard one under -I (a file system blind to case finds Stdio.h for <stdio.h>)
BAD_CODE_NAMES = [
    ("numpy", "py", "numpy.py would import itself for the numpy its code needs"),
    ("math", "py", "math.py would import itself for the math its code needs"),
    (
        "math",
        "c",
        "math.h would stand for the C standard header <math.h> in every file compiled with its folder on the"
        " include path (-I), the chain's own .c among them",
    ),
    ("class", "py,tex", "class is a Python keyword, so `import class` cannot read class.py"),
    ("None", "py", "None is a Python keyword, so `import None` cannot read None.py"),
    ("abc", "py", "abc is a module of Python's standard library: `import abc` finds that one, not abc.py"),
    ("types", "c,py,m", "types is a module of Python's standard library"),
    ("time", "c", "time.h would stand for the C standard header <time.h>"),
    ("Stdio", "c", "Stdio.h would stand for the C standard header <stdio.h>"),
    ("unistd", "c", "unistd.h would stand for the POSIX header <unistd.h>"),
    ("pthread", "c,py", "pthread.h would stand for the POSIX header <pthread.h>"),
    (
        "features",
        "c",
        "features.h would stand for the header glibc's and musl's <math.h> includes, in the chain's own .c (which"
        " includes <math.h>) and every file compiled with its folder on the include path (-I)",
    ),
    ("Availability", "c,m", "Availability.h would stand for the header macOS's <math.h> includes"),
    ("availabilityinternal", "c", "availabilityinternal.h would stand for the header macOS's <math.h> (through"),
]
#: the same names where the formats asked for are not concerned: documents, Octave (<name>_<routine>.m), C
#: for a Python name and Python for a C one
GOOD_CODE_NAMES = [
    ("numpy", "c,m,json"),
    ("class", "m,c"),
    ("math", "json,md"),
    ("time", "m"),
    ("Stdio", "py"),
    ("unistd", "py,m"),
    ("features", "py,m,tex"),
]


@pytest.mark.parametrize(("name", "formats", "problem"), BAD_CODE_NAMES, ids=[f"{n}-{f}" for n, f, _ in BAD_CODE_NAMES])
def test_a_chain_name_its_code_cannot_have_is_refused_before_any_work(
    runner: CliRunner, tmp_path: Path, name: str, formats: str, problem: str
) -> None:
    """name: numpy wrote numpy.py, which imports itself; math also a math.h standing for <math.h> under -I;
    class and None a class.py that `import` cannot read; abc, types, time one that the standard library's
    module hides (or that hides it). With a code format that concerns the name, derive refuses it in one
    line at the spec's name, exit 2, and writes nothing."""
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(f"name: {name}\nlinks: [{{}}]\n", encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(main, ["derive", str(spec), "--out", str(out), "--format", formats])
    assert result.exit_code == 2, result.output
    start = f"chaindyn: error: {spec}:1:7: name: '{name}' cannot name the chain's code: "
    assert result.output.startswith(start) and problem in result.output, result.output
    assert result.output.endswith("; choose another name\n") and result.output.count("\n") == 1, result.output
    assert not out.exists() or not _files(out)


def test_no_chain_may_be_named_as_a_header_that_math_h_opens_itself(tmp_path: Path) -> None:
    """A chain named features had features.h, which glibc's <math.h> includes as <features.h>: with the chain's
    folder on the include path its own .c did not compile. Every header the compiler opens for a generated
    .c by a name a chain's file could have (no folder, an identifier: not <bits/floatn.h>, <stdc-predef.h>)
    is one that a chain with C code may not be named (the fixed lists of code_names, not this machine's)."""
    import re

    from chaindyn_cli.engine.routines import build_routines
    from chaindyn_cli.export import render_code
    from chaindyn_cli.model.code_names import code_name_problem
    from chaindyn_cli.model.spec import parse_spec

    cc = require_tool("cc")
    routines = build_routines(parse_spec("name: arm\nlinks: [{}, {relation: perp}]\n", "arm.yaml"))
    for file, text in render_code(routines, ("c",)).items():
        (tmp_path / file).write_text(text, encoding="utf-8")
    run = subprocess.run(
        [cc, "-std=c99", f"-I{tmp_path}", "-M", str(tmp_path / "arm.c")], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    opened = [Path(p) for p in run.stdout.replace("\\\n", " ").split()[1:] if p.endswith(".h")]
    names: set[str] = set()
    for header in opened:
        if header.parent != tmp_path:  # the chain's own dneperppar3.h aside
            text = header.read_text(encoding="utf-8", errors="replace")
            names |= set(re.findall(r"^\s*#\s*include\s*[<\"]([A-Za-z_]\w*)\.h[>\"]", text, flags=re.MULTILINE))
    assert "math" in names or any(h.name == "math.h" for h in opened)
    allowed = {name for name in names if code_name_problem(name, ("c",)) is None}
    assert not allowed, f"a chain of these names would hide a header <math.h> opens: {sorted(allowed)}"
    assert code_name_problem("features", ("c",)) is not None  # glibc's and musl's, whatever this machine has


def test_a_later_derive_keeps_another_chains_file_of_the_same_name(runner: CliRunner, tmp_path: Path) -> None:
    """Chain five's base_regressor and chain five_base's regressor are both five_base_regressor.m (and _many):
    one run refuses the pair, but a second derive into the folder of the first replaced the other chain's
    files without a word. Now it stops at the first file in the way, in one line naming the chains, exit 2,
    nothing written; --force replaces them. five's C code defines five_base_regressor too, which five_base's
    C code there defines: a line of its own. my-arm and my_arm share every code file (my_arm.py, .c, .h)."""
    five, five_base = tmp_path / "five.yaml", tmp_path / "five_base.yaml"
    five.write_text("name: five\nlinks: [{}, {relation: perp}, {relation: par}]\n", encoding="utf-8")
    five_base.write_text("name: five_base\nlinks: [{}, {relation: par}]\n", encoding="utf-8")
    out = tmp_path / "out"
    first = runner.invoke(main, ["derive", str(five_base), "--out", str(out), "--format", "m,c", "-q"])
    assert first.exit_code == 0, first.output
    before = {path.name: path.read_bytes() for path in out.iterdir()}
    result = runner.invoke(main, ["derive", str(five), "--out", str(out), "--format", "m,c", "-q"])
    assert result.exit_code == 2, result.output
    assert result.output == (
        f"chaindyn: error: {out}: five_base_regressor.m, five_base_regressor_many.m: chain five_base's code is"
        " there, which chain five's would replace (one file name for both); not replaced without --force (or"
        " write the two chains to separate folders)\n"
        f"{out}: chain five_base's C code is there (five_base.c, five_base.h), which defines"
        " five_base_regressor, as chain five's would (no program could link or include both); not written without"
        " --force (or write the two chains to separate folders)\n"
    )
    assert {path.name: path.read_bytes() for path in out.iterdir()} == before
    again = runner.invoke(main, ["derive", str(five_base), "--out", str(out), "--format", "m,c", "-q"])
    assert again.exit_code == 0, again.output  # its own files: replaced as ever
    forced = runner.invoke(main, ["derive", str(five), "--out", str(out), "--format", "m,c", "-q", "--force"])
    assert forced.exit_code == 0, forced.output
    assert (out / "five_base_regressor.m").read_text(encoding="utf-8").startswith("% five: ")
    dashed, underscored = tmp_path / "my-arm.yaml", tmp_path / "my_arm.yaml"
    dashed.write_text("name: my-arm\nlinks: [{}]\n", encoding="utf-8")
    underscored.write_text("name: my_arm\nlinks: [{}, {relation: par}]\n", encoding="utf-8")
    assert runner.invoke(main, ["derive", str(dashed), "--out", str(out), "--format", "py", "-q"]).exit_code == 0
    result = runner.invoke(main, ["derive", str(underscored), "--out", str(out), "--format", "py", "-q"])
    assert result.exit_code == 2
    assert result.output == (
        f"chaindyn: error: {out / 'my_arm.py'}: chain my-arm's code is there, which chain my_arm's would replace"
        " (one file name for both); not replaced without --force (or write the two chains to separate folders)\n"
    )
    assert (out / "my_arm.py").read_text(encoding="utf-8").startswith('"""my-arm: ')


#: A chain's C code in a folder, and a chain derived into the folder after it: (the first chain's spec, the
#: second's, their formats, the C names both would define; None: none, the second is written).
C_NAME_CASES = [
    ("name: arm\nlinks: [{}, {relation: par}]\n", "name: arm_base\nlinks: [{}, {relation: perp}]\n", "c,json",
     "arm_base_regressor"),  # arm's base_regressor, arm_base's regressor
    ("name: arm_base\nlinks: [{}, {relation: perp}]\n", "name: arm\nlinks: [{}, {relation: par}]\n", "c,json",
     "arm_base_regressor"),
    ("name: arm\nlinks: [{}, {relation: par}]\n", "name: ARM\nlinks: [{}, {relation: perp}]\n", "c",
     "ARM_H, ARM_K, ARM_N, ARM_NBETA, ARM_NFLOOR, ARM_NPI, ARM_P"),  # the header's guard and macros
    ("name: arm\nlinks: [{}, {relation: par}]\n", "name: arm\nlinks: [{}, {relation: par}, {relation: perp}]\n",
     "c,json", None),  # the chain again, a link longer: its own code replaced
    ("name: arm\nlinks: [{}, {relation: par}]\n", "name: elbow\nlinks: [{}, {relation: perp}]\n", "c", None),
]  # fmt: skip


def _derive_both(runner: CliRunner, tmp_path: Path, first: str, second: str, formats: str) -> tuple[Path, Path, str]:
    """The first spec derived into tmp_path/out; the second spec's path, and its chain's name."""
    paths = []
    for place, text in (("first", first), ("second", second)):
        name = text.split("\n")[0].removeprefix("name: ")
        (tmp_path / place).mkdir()
        paths.append(tmp_path / place / f"{name}.yaml")
        paths[-1].write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(main, ["derive", str(paths[0]), "--out", str(out), "--format", formats, "-q"])
    assert result.exit_code == 0, result.output
    return out, paths[1], paths[1].stem


@pytest.mark.parametrize(("first", "second", "formats", "names"), C_NAME_CASES)
def test_a_later_derive_refuses_c_names_that_another_chains_code_in_the_folder_defines(
    runner: CliRunner, tmp_path: Path, first: str, second: str, formats: str, names: str | None
) -> None:
    """One run refuses arm with arm_base (one C function arm_base_regressor) and arm with ARM (one guard ARM_H),
    but a second derive into the folder of the first wrote the other's code beside it, exit 0, and the folder's
    C code no longer linked. Now that run stops before anything is written: one line naming the folder, both
    chains and the names, exit 2; --force writes it, as it replaces another chain's file of the same name. The
    chain itself derived again replaces its own code, and a chain of other names goes beside it."""
    out, spec, chain = _derive_both(runner, tmp_path, first, second, formats)
    there = first.split("\n")[0].removeprefix("name: ")
    before = {path.name: path.read_bytes() for path in out.iterdir()}
    result = runner.invoke(main, ["derive", str(spec), "--out", str(out), "--format", formats, "-q"])
    if names is None:
        assert result.exit_code == 0, result.output
        assert (out / f"{chain}.c").read_text(encoding="utf-8").startswith(f"/*\n * {chain}: ")
        return
    assert result.exit_code == 2, result.output
    assert result.output == (
        f"chaindyn: error: {out}: chain {there}'s C code is there ({there}.c, {there}.h), which defines {names}, as"
        f" chain {chain}'s would (no program could link or include both); not written without --force (or write"
        " the two chains to separate folders)\n"
    )
    assert {path.name: path.read_bytes() for path in out.iterdir()} == before
    forced = runner.invoke(main, ["derive", str(spec), "--out", str(out), "--format", formats, "-q", "--force"])
    assert forced.exit_code == 0, forced.output
    assert (out / f"{chain}.c").is_file() and (out / f"{there}.c").read_bytes() == before[f"{there}.c"]


@pytest.mark.parametrize(("first", "second", "formats", "names"), C_NAME_CASES)
def test_the_c_names_refused_are_those_no_program_could_link_or_include_together(
    runner: CliRunner, tmp_path: Path, first: str, second: str, formats: str, names: str | None
) -> None:
    """The refusal is the compiler's own answer: the pair a derive writes (with --force where it refuses) links
    into one program, and both headers are included into one file that calls both chains' mass_matrix,
    exactly when the derive did not refuse it. arm.c and arm_base.c both define arm_base_regressor; ARM.h is
    skipped after arm.h (ARM_H), so ARM_mass_matrix is undeclared."""
    cc = require_tool("gcc")
    out, spec, chain = _derive_both(runner, tmp_path, first, second, formats)
    there = first.split("\n")[0].removeprefix("name: ")
    result = runner.invoke(main, ["derive", str(spec), "--out", str(out), "--format", formats, "-q", "--force"])
    assert result.exit_code == 0, result.output
    chains = list(dict.fromkeys([there, chain]))
    empty, both = tmp_path / "empty.c", tmp_path / "both.c"
    empty.write_text("int main(void)\n{\n    return 0;\n}\n", encoding="utf-8")
    calls = "".join(  # each chain's arrays of its header's sizes
        f"    {{\n        double q[{c.upper()}_N] = {{0}}, p[{c.upper()}_P] = {{0}}, M[{c.upper()}_N * {c.upper()}_N];"
        f"\n        {c}_mass_matrix(q, p, M);\n    }}\n"
        for c in chains
    )
    includes = "".join(f'#include "{c}.h"\n' for c in chains)
    both.write_text(f"{includes}void both(void);\n\nvoid both(void)\n{{\n{calls}}}\n", encoding="utf-8")
    compile_ = [cc, *STRICT_C_FLAGS, f"-I{out}"]
    sources = [str(out / f"{c}.c") for c in chains]
    runs = [
        subprocess.run(command, capture_output=True, text=True, env={**os.environ, "LC_ALL": "C"})  # ASCII quotes
        for command in (
            [*compile_, str(empty), *sources, "-lm", "-o", str(tmp_path / "program")],
            [*compile_, "-c", str(both), "-o", str(tmp_path / "both.o")],
        )
    ]
    errors = "".join(run.stderr for run in runs)
    assert all(run.returncode == 0 for run in runs) == (names is None), errors
    if names is not None:
        expected = {
            "arm_base_regressor": "multiple definition of `arm_base_regressor'",
            "ARM_H": "implicit declaration of function 'ARM_mass_matrix'",
        }
        assert expected[names.split(", ")[0]] in errors, errors


@pytest.mark.parametrize("name", ["abc", "binhex", "asyncore", "lib2to3", "annotationlib", "compression"])
def test_the_standard_library_names_refused_do_not_depend_on_the_python_that_runs_chaindyn(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    """A chain named as a module of the standard library of any Python chaindyn supports is refused, whatever
    Python runs chaindyn (its sys.stdlib_module_names hidden here): binhex is 3.10's, asyncore 3.10-3.11's,
    lib2to3 up to 3.12's, annotationlib and compression from 3.14 on. The same spec gives the same answer
    on every interpreter; the generated abc.py would hide the module in some Python that runs it."""
    monkeypatch.setattr(sys, "stdlib_module_names", frozenset(), raising=False)
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(f"name: {name}\nlinks: [{{}}]\n", encoding="utf-8")
    result = runner.invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out"), "--format", "py"])
    assert result.exit_code == 2, result.output
    assert result.output == (
        f"chaindyn: error: {spec}:1:7: name: '{name}' cannot name the chain's code: {name} is a module of Python's"
        f" standard library: `import {name}` finds that one, not {name}.py (or {name}.py hides it from every"
        " module that imports it); choose another name\n"
    )


def test_the_fixed_standard_library_list_holds_the_running_pythons() -> None:
    """PYTHON_STDLIB_MODULES is the union over the supported Pythons: a Python that adds a module (a new
    release) makes this fail, and the list is extended in the source, not read from the interpreter."""
    from chaindyn_cli.model.code_names import PYTHON_STDLIB_MODULES

    assert set(sys.stdlib_module_names) <= PYTHON_STDLIB_MODULES, set(sys.stdlib_module_names) - PYTHON_STDLIB_MODULES
    assert {"abc", "types", "binhex", "asyncore", "distutils", "aifc", "annotationlib", "compression"} <= (
        PYTHON_STDLIB_MODULES
    )
    assert not {"numpy", "chaindyn_cli", "dneperppar3", "arm"} & PYTHON_STDLIB_MODULES


@pytest.mark.parametrize(("name", "formats"), GOOD_CODE_NAMES, ids=[f"{n}-{f}" for n, f in GOOD_CODE_NAMES])
def test_a_chain_name_only_other_formats_would_refuse_is_fine(
    runner: CliRunner, tmp_path: Path, name: str, formats: str
) -> None:
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(f"name: {name}\nlinks: [{{}}]\n", encoding="utf-8")
    result = runner.invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out"), "--format", formats, "-q"])
    assert result.exit_code == 0, result.output


def test_regenerate_refuses_every_name_its_code_cannot_have_with_the_other_problems(
    runner: CliRunner, tmp_path: Path
) -> None:
    """regenerate writes code for every chain: each such name is a line of the one error, beside two chains
    that would write one file, and nothing is written."""
    specs, out = tmp_path / "specs", tmp_path / "out"
    specs.mkdir()
    for name, text in {"numpy": "name: numpy\n", "class": "title: c\nname: class\n", "a": "name: a\n"}.items():
        (specs / f"{name}.yaml").write_text(text + "links: [{}]\n", encoding="utf-8")
    (specs / "a_base.yaml").write_text("name: a_base\nlinks: [{}]\n", encoding="utf-8")
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(out), "--no-cache", "-q"])
    assert result.exit_code == 2, result.output
    lines = result.output.splitlines()
    assert len(lines) == 3, result.output
    assert lines[0].startswith(f"chaindyn: error: {specs / 'class.yaml'}:2:7: name: 'class' cannot name")
    assert lines[1].startswith(f"{specs / 'numpy.yaml'}:1:7: name: 'numpy' cannot name the chain's code")
    assert lines[2].startswith(f"{specs / 'a.yaml'} and {specs / 'a_base.yaml'}: both chains would write")
    assert not out.exists()
