"""The chaindyn command through click's CliRunner, in temporary folders: exit codes, messages, files."""

from __future__ import annotations

import json
import os
import random
import re
import shutil
import stat
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pytest
import sympy as sp
from click.testing import CliRunner

from chaindyn_cli import __version__
from chaindyn_cli.cli import SHOWN_FILES, main
from chaindyn_cli.engine.derivation import derive
from chaindyn_cli.model import dates, symbols
from chaindyn_cli.model.spec import ChainSpec, load_spec

if TYPE_CHECKING:
    from chaindyn_cli.pipeline import ChainOutput

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"
PERPPAR = SPECS / "threelink" / "dneperppar3.yaml"
GOOD = "name: good\nlinks: [{}, {relation: par}]\nmeta: {datetime: 01-Jan-2026 00:00:00}\n"


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_version(runner: CliRunner) -> None:
    result = runner.invoke(main, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"chaindyn, version {__version__}"


@pytest.mark.parametrize("command", [[], ["derive"], ["regenerate"], ["diff"]])
def test_help_has_an_example(runner: CliRunner, command: list[str]) -> None:
    result = runner.invoke(main, [*command, "--help"])
    assert result.exit_code == 0
    assert "Example" in result.output


def test_derive_writes_requested_formats_and_json_reads_back(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "tex,json"])
    assert result.exit_code == 0, result.output
    assert sorted(_tree(tmp_path)) == ["dneperppar3.json", "dneperppar3.tex"]
    document = json.loads((tmp_path / "dneperppar3.json").read_text(encoding="utf-8"))
    assert [link["relation"] for link in document["links"]] == [None, "perp", "par"]
    assert [link["parent"] for link in document["links"]] == [0, 1, 2]
    derivation = derive(load_spec(PERPPAR))
    names = symbols.parse_names(3) | {sp.sstr(k): k for k, _ in derivation.constants}
    for name, matrix in derivation.matrices.items():
        rows = document["matrices"][name]
        read = (
            sp.Matrix([[sp.sympify(e, locals=names) for e in row] for row in rows]) if rows else sp.zeros(*matrix.shape)
        )
        assert (read - matrix).expand() == sp.zeros(*matrix.shape), name
    constants = {sp.sympify(k, locals=names): sp.sympify(v, locals=names) for k, v in document["constants"].items()}
    assert constants == dict(derivation.constants)


def test_json_regressor_and_base_parameters_give_the_torque_of_its_matrices(runner: CliRunner, tmp_path: Path) -> None:
    """From the JSON alone: Y pi and Y_b beta (definitions put in) equal M qdd + B [qd qd] + C [qd^2] + G g of
    its matrices at a random point, and with gravity along the floor axis so does the floor's Y beta_floor
    (but not at the point's own gravity: the floor base drops what only horizontal gravity turns); every
    string reads with sympify in the names the JSON gives."""
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "json"])
    assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / "dneperppar3.json").read_text(encoding="utf-8"))
    assert set(document["regressor"]) >= {"kinematic", "parameters", "definitions", "Y"}
    assert set(document["base"]) >= {"parameters", "definitions", "Y"}
    read = lambda text: sp.sympify(text)
    rng = random.Random(5)
    n = document["numlinks"]
    names = [f"{kind}_{i}" for kind in ("theta", "thetad", "thetadd") for i in range(1, n + 1)]
    names += ["g_x", "g_y", "g_z", *document["regressor"]["kinematic"], "Lcog1", "Lcog2", "Lcog3", "m_1", "m_2", "m_3"]
    point = {sp.Symbol(name): sp.Float(rng.uniform(0.3, 2.0), 30) for name in names}
    at = lambda expr: expr.xreplace(point)
    matrix = lambda rows: sp.Matrix([[read(e) for e in row] for row in rows])
    constants = {read(k): read(v) for k, v in document["constants"].items()}
    m = {name: matrix(rows).xreplace(constants) for name, rows in document["matrices"].items()}
    qd = [sp.Symbol(f"thetad_{i}") for i in range(1, n + 1)]
    qdd = sp.Matrix([sp.Symbol(f"thetadd_{i}") for i in range(1, n + 1)])
    products = sp.Matrix([qd[j] * qd[k] for j in range(n) for k in range(j + 1, n)])
    squares = sp.Matrix([r**2 for r in qd])
    tau = m["M"] * qdd + m["B"] * products + m["C"] * squares
    tau += sum((m[f"G_{w}"] * sp.Symbol(f"g_{w}") for w in "xyz"), sp.zeros(n, 1))
    for key in ("regressor", "base"):
        entry = document[key]
        values = sp.Matrix([read(entry["definitions"][name]) for name in entry["parameters"]])
        difference = at(matrix(entry["Y"]) * values - tau).evalf(30)
        assert max(abs(e) for e in difference) < 1e-20, key
    assert len(document["base"]["parameters"]) == 8
    floor = document["floor"]
    assert floor["axis"] == "z" and len(floor["parameters"]) == 7
    values = sp.Matrix([read(floor["definitions"][name]) for name in floor["parameters"]])
    residual = matrix(floor["Y"]) * values - tau
    on_floor = {sp.Symbol("g_x"): 0, sp.Symbol("g_y"): 0}
    assert max(abs(e) for e in at(residual.xreplace(on_floor)).evalf(30)) < 1e-20
    assert max(abs(e) for e in at(residual).evalf(30)) > 1e-3


def test_derive_without_out_prints_a_summary_and_writes_to_cwd(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, ["derive", str(PERPPAR)])
    assert result.exit_code == 0, result.output
    assert sorted(_tree(tmp_path)) == ["dneperppar3.md", "dneperppar3.org", "dneperppar3.svg", "dneperppar3.tex"]
    assert "dneperppar3: ⊥∥" in result.output
    assert "M 3x3" in result.output and "B 3x3" in result.output
    assert "wrote dneperppar3.tex" in result.output


def test_a_fault_in_a_worker_is_one_line_naming_the_exception_and_where(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bug of ours inside a worker: the parent prints what was raised and where, not a traceback cut to
    its first 20 lines (which never reach the exception), and writes nothing."""
    from chaindyn_cli import pipeline
    from chaindyn_cli.publish import render

    def faulty(
        spec: ChainSpec, formats: Sequence[str], stamp: str, progress: Callable[[str], None] | None = None
    ) -> str:
        return render.resolve_datetime(spec, 12)  # a fault deep inside chaindyn: a wrong type passed on

    monkeypatch.setattr(pipeline, "build_chain", faulty)  # the workers are forked: they inherit it
    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["--specs", str(specs), "--out", str(out), "--cache", str(tmp_path / "cache"), "--jobs", "2"]
    result = runner.invoke(main, ["regenerate", *args, "--quiet"])
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert lines, result.output
    pattern = (
        r"chaindyn: error: .*/dne\w+2\.yaml: the worker deriving dne\w+2 failed: TypeError: expected string or "
        r"bytes-like object, got 'int' at chaindyn_cli/publish/render\.py:\d+ in resolve_datetime; a fault in "
        r"chaindyn: please report it with the spec"
    )
    assert re.fullmatch(pattern, lines[0]), lines
    assert "Traceback" not in result.output
    assert not out.exists()


def test_regenerate_then_diff_is_clean_and_a_second_run_rewrites_nothing(runner: CliRunner, tmp_path: Path) -> None:
    specs, out, cache = tmp_path / "specs", tmp_path / "out", tmp_path / "cache"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["--specs", str(specs), "--out", str(out)]
    result = runner.invoke(main, ["regenerate", *args, "--jobs", "2", "--quiet", "--cache", str(cache)])
    assert result.exit_code == 0, result.output
    first = _tree(out)
    assert {"twolink/dnepar2.tex", "twolink/dnepar2.org", "twolink/dnepar2.md", "twolink/README.md"} <= set(first)
    assert "twolink/twolinkdynamics.tex" in first
    mtimes = {p: (out / p).stat().st_mtime_ns for p in first}
    result = runner.invoke(main, ["regenerate", *args, "--jobs", "1", "--cache", str(cache)])
    assert result.exit_code == 0, result.output
    assert "0 changed" in result.output
    assert {p: (out / p).stat().st_mtime_ns for p in first} == mtimes
    assert _tree(out) == first
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("no differences")


def test_regenerate_is_byte_identical_without_cache(runner: CliRunner, tmp_path: Path) -> None:
    specs = tmp_path / "specs"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    for out in ("a", "b"):
        result = runner.invoke(
            main, ["regenerate", "--specs", str(specs), "--out", str(tmp_path / out), "--no-cache", "-q"]
        )
        assert result.exit_code == 0, result.output
    assert _tree(tmp_path / "a") == _tree(tmp_path / "b")


def test_diff_tells_meaning_from_layout(runner: CliRunner, tmp_path: Path) -> None:
    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["--specs", str(specs), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *args, "-q", "--no-cache"]).exit_code == 0
    tex = out / "twolink" / "dnepar2.tex"
    text = tex.read_text(encoding="utf-8")
    lines = text.splitlines()
    # a layout-only change: write one text expression differently but equal in meaning
    expression = next(i for i, line in enumerate(lines) if line.startswith("% ") and "cos(theta_2)" in line)
    lines[expression] = "% " + "(" + lines[expression][2:] + ")*1"
    tex.write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1
    assert "layout only" in result.output
    # a change of meaning
    lines[expression] = lines[expression] + " + L_1"
    tex.write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1
    assert re.search(r"^  M\(\d,\d\): differs in meaning: ", result.output, re.M), result.output  # as displays name it
    # a spec's own names (an offset d_2, a COG vector, products of inertia) are read too: compared by meaning
    own = specs / "twolink" / "named.yaml"
    own.write_text("name: named\nlinks: [{}, {relation: par, offset: d, cog: [xcog2, ycog2, 0]}]\ninertia: full\n")
    assert runner.invoke(main, ["regenerate", *args, "-q", "--no-cache"]).exit_code == 0
    own.write_text(own.read_text().replace("relation: par", "relation: perp"))
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1 and "cannot compare by meaning" not in result.output, result.output
    assert re.search(r"^  G_z\(2\): differs in meaning: 0 -> ", result.output, re.M), result.output
    own.unlink()
    assert runner.invoke(main, ["regenerate", *args, "-q", "--prune"]).exit_code == 0
    # a stamp the spec fixes (meta.datetime) is content: diff and regenerate agree that it changed
    tex.write_text(text.replace("14-Dec-2026 00:00:00", "01-Jan-2030 12:34:56"), encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1, result.output
    assert result.output.splitlines() == [
        f"{tex}: timestamp only: 01-Jan-2030 12:34:56 -> 14-Dec-2026 00:00:00 (regenerate rewrites it)",
        f"differences in {out}: 1 timestamp only (of 110 files); chaindyn regenerate would write them",
    ]
    result = runner.invoke(main, ["regenerate", *args, "--no-cache"])
    assert result.exit_code == 0, result.output
    assert result.output.splitlines()[-2:] == [f"wrote {tex}", f"3 chains, 110 files in {out}; 1 changed"]
    assert tex.read_text(encoding="utf-8") == text
    assert runner.invoke(main, ["diff", *args]).exit_code == 0


def _set_of_one(runner: CliRunner, tmp_path: Path, group: str, name: str) -> tuple[list[str], Path]:
    """A document set of one committed chain, regenerated afresh: the options that name it, and its folder."""
    specs, out = tmp_path / "specs", tmp_path / "out"
    (specs / group).mkdir(parents=True)
    shutil.copy(SPECS / group / f"{name}.yaml", specs / group)
    args = ["--specs", str(specs), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *args, "-q", "--no-cache"]).exit_code == 0
    return args, out


def test_diff_names_an_edited_entry_of_a_square_matrix_where_it_is(runner: CliRunner, tmp_path: Path) -> None:
    """A display's % lines hold its entries column-major and diff compares them row by row: an edited
    off-diagonal entry must come out under its own name (M(1,2)), not its transpose's (M(2,1)), or a reader
    looks for the change at the wrong line and finds nothing wrong there."""
    args, out = _set_of_one(runner, tmp_path, "threelink", "dneperppar3")
    tex = out / "threelink" / "dneperppar3.tex"
    lines = tex.read_text(encoding="utf-8").splitlines()
    for name, k in (("M", 3), ("B", 6)):  # M(1,2) and B(1,3) (of qd1 qd3), both 0, edited to L_1
        first = next(i for i in range(lines.index(f"\\[{name}="), len(lines)) if lines[i].startswith("% "))
        assert lines[first + k] == "% 0", (name, lines[first + k])
        lines[first + k] = "% L_1"
    tex.write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1, result.output
    assert [re.sub(r"line \d+:", "line N:", line) for line in result.output.splitlines()[:5]] == [
        f"{tex}: changed",
        "  B(1,3): differs in meaning: L_1 -> 0",
        "  M(1,2): differs in meaning: L_1 -> 0",
        "  line N: M(1,2): the display differs in meaning from its text",  # the displays' check names it too
        "  line N: B(1,3): the display differs in meaning from its text",
    ], result.output


def test_diff_reports_an_edited_display_too_large_to_compute_as_that_files_change(
    runner: CliRunner, tmp_path: Path
) -> None:
    """A committed display edited to {10}^{{10}^{12}} is refused before sympy computes it; in diff it is that
    file's difference (exit 1, the other files compared), where it stopped the whole comparison as bad input."""
    args, out = _set_of_one(runner, tmp_path, "twolink", "dnepar2")
    tex = out / "twolink" / "dnepar2.tex"
    text = tex.read_text(encoding="utf-8")
    assert text.count(r"& L_{cog2}\,a_{2} \end") == 1
    tex.write_text(text.replace(r"& L_{cog2}\,a_{2} \end", r"& L_{cog2}\,a_{2}+{10}^{{10}^{12}} \end"))
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1, result.output
    assert result.output.splitlines()[:2] == [
        f"{tex}: changed",
        "  cannot read its displays back: twolink/dnepar2.tex: line 81: M(2,2): the display makes a number of more than"
        " 4000 digits",
    ], result.output
    assert result.output.splitlines()[-1].startswith(f"differences in {out}: 1 changed (of 38 files)")


def test_diff_on_the_repository_is_clean(runner: CliRunner) -> None:
    """The committed output/ is exactly what `chaindyn regenerate` produces."""
    result = runner.invoke(main, ["diff", "--specs", str(SPECS), "--out", str(REPO / "output")])
    assert result.exit_code == 0, result.output


# -- bad input: one line naming the file, place and problem; exit 2; nothing written ----------------
BAD_SPECS: list[tuple[str, str, str]] = [
    (
        "malformed-yaml",
        "name: a: b\nlinks: [{}]\n",
        (
            "SPEC:1:8: YAML syntax: a ': ' inside a value starts a mapping; put quotes around the value, or start the "
            "key on a new line"
        ),
    ),
    (
        "not-a-mapping",
        "- 1\n",
        "SPEC:1:1: top level: must be a mapping with keys name, title, links, cog, inertia, armature, gravity, "
        "values, meta, got a list",
    ),
    (
        "no-links",
        "name: x\n",
        "SPEC:1:1: links: missing (must be a list with one mapping per link, e.g. [{}, {relation: par}])",
    ),
    (
        "empty-links",
        "name: x\nlinks: []\n",
        "SPEC:2:8: links: must be a list with one mapping per link, got an empty list",
    ),
    (
        "unknown-relation",
        "name: x\nlinks: [{}, {relation: skew}]\n",
        "SPEC:2:24: links[2].relation: must be one of par, perp, perpz, got 'skew'",
    ),
    (
        "parent-not-earlier",
        "name: x\nlinks: [{}, {relation: par, parent: 2}]\n",
        "SPEC:2:37: links[2].parent: must be an earlier link (1..1), got 2",
    ),
    (
        "relation-on-link-1",
        "name: x\nlinks: [{relation: up}]\n",
        "SPEC:2:20: links[1].relation: must be one of par, perp, perpz, got 'up'",
    ),
    (
        "cog-out-of-range",
        "name: x\nlinks: [{}]\ncog: 2\n",
        "SPEC:3:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got 2",
    ),
    (
        "cog-not-a-number",
        "name: x\nlinks: [{}]\ncog: half\n",
        "SPEC:3:6: cog: must be 0 (explicit Lcog_i) or a number f with 0 < f <= 1 (COG at f * L_i),"
        " or vector (xcog_i, ycog_i, zcog_i), got 'half'",
    ),
    (
        "inertia",
        "name: x\nlinks: [{}]\ninertia: 2\n",
        (
            "SPEC:3:10: inertia: must be 0 (point masses), 1 (diagonal inertia Ixx_i, Iyy_i, Izz_i ab"
            "out the COG) or full (also Ixy_i, Ixz_i, Iyz_i), got 2"
        ),
    ),
    (
        "gravity",
        "name: x\nlinks: [{}]\ngravity: down\n",
        "SPEC:3:10: gravity: must be one of g_x, g_y, g_z, all, got 'down'",
    ),
    (
        "unknown-key",
        "name: x\nlinks: [{}]\ninertai: 1\n",
        (
            "SPEC:3:1: inertai: unknown key, allowed: name, title, links, cog, inertia, armature, gravity, values, "
            "meta (did you mean 'inertia'?)"
        ),
    ),
    (
        "unsafe-name",
        "name: ../evil\nlinks: [{}]\n",
        "SPEC:1:7: name: must be a file stem matching [A-Za-z0-9][A-Za-z0-9_.-]* without '..', got '../evil'",
    ),
]


@pytest.mark.parametrize(("case", "text", "message"), BAD_SPECS, ids=[c[0] for c in BAD_SPECS])
def test_bad_spec_gives_one_clear_line_and_writes_nothing(
    runner: CliRunner, tmp_path: Path, case: str, text: str, message: str
) -> None:
    spec = tmp_path / "spec.yaml"
    spec.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(main, ["derive", str(spec), "--out", str(out)])
    assert result.exit_code == 2
    assert result.stderr == f"chaindyn: error: {message.replace('SPEC', str(spec))}\n"
    assert "Traceback" not in result.output
    assert not out.exists()  # a failed run creates nothing, not even the folder


def test_missing_file(runner: CliRunner, tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    result = runner.invoke(main, ["derive", str(missing), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert result.stderr.startswith(f"chaindyn: error: {missing}: ")
    assert result.stderr.count("\n") == 1


def test_two_specs_with_the_same_name(runner: CliRunner, tmp_path: Path) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(GOOD, encoding="utf-8")
    b.write_text(GOOD, encoding="utf-8")
    result = runner.invoke(main, ["derive", str(a), str(b), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert str(a) in result.stderr and str(b) in result.stderr and "good" in result.stderr
    assert not (tmp_path / "out").exists()


def test_unknown_format(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "pdf"])
    assert result.exit_code == 2
    assert result.stderr == "chaindyn: error: --format: unknown format pdf; allowed: tex, org, md, json, c, py, m\n"


def test_every_problem_of_a_derive_or_export_is_reported_at_once(runner: CliRunner, tmp_path: Path) -> None:
    """A bad --format (or --set) and a bad spec, a folder among the specs: one run says all of it, not one
    problem per run."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nlinks: [{}, {relation: prep}]\n", encoding="utf-8")
    spec_problem = f"{bad}:2:24: links[2].relation: must be one of par, perp, perpz, got 'prep' (did you mean 'perp'?)"
    result = runner.invoke(main, ["derive", str(bad), str(tmp_path), "--format", "pdf", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        f"chaindyn: error: {tmp_path}: is a folder; to derive every spec in it: chaindyn regenerate --specs"
        f" {tmp_path} --out DIR",
        "--format: unknown format pdf; allowed: tex, org, md, json, c, py, m",
        spec_problem,
    ]
    result = runner.invoke(main, ["export", str(bad), "--urdf", "--set", "L_1"])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "chaindyn: error: --set 'L_1': expected NAME=NUMBER, e.g. L_1=0.425",
        spec_problem,
    ]


USAGE_ERRORS = [
    (["derive"], "Missing argument 'SPEC...' (see chaindyn derive --help)"),
    (
        ["derive", str(PERPPAR), "--bogus"],
        "No such option '--bogus'. Did you mean '--out'? (see chaindyn derive --help)",
    ),
    (["derive", str(PERPPAR), "--format"], "Option '--format' requires an argument (see chaindyn derive --help)"),
    (["nosuch"], "No such command 'nosuch' (see chaindyn --help)"),
    (["--bogus"], "No such option '--bogus' (see chaindyn --help)"),
    (
        ["regenerate", "--jobs", "0"],
        "Invalid value for '--jobs' / '-j': 0 is not in the range x>=1 (see chaindyn regenerate --help)",
    ),
    (  # an unset variable: --cache "$DIR" would be the current folder, filled with cache entries unasked
        ["regenerate", "--cache", ""],
        "Invalid value for '--cache': an empty path names no folder (leave --cache out for the default)"
        " (see chaindyn regenerate --help)",
    ),
    (  # --out "$UNSET": the current folder, written into (and with --prune, pruned) unasked
        ["regenerate", "--out", ""],
        "Invalid value for '--out': an empty path names no folder (leave the option out for its default)"
        " (see chaindyn regenerate --help)",
    ),
    (
        ["diff", "--specs", " "],
        "Invalid value for '--specs': an empty path names no folder (leave the option out for its default)"
        " (see chaindyn diff --help)",
    ),
    (
        ["derive", str(PERPPAR), "--out", ""],
        "Invalid value for '--out': an empty path names no folder (leave the option out for its default)"
        " (see chaindyn derive --help)",
    ),
    (
        ["family", "--links", "2", "--out", ""],
        "Invalid value for '--out': an empty path names no folder (leave the option out for its default)"
        " (see chaindyn family --help)",
    ),
    (
        ["diff", "--reference", ""],
        "Invalid value for '--reference': an empty path names no folder (leave the option out for its default)"
        " (see chaindyn diff --help)",
    ),
    (
        ["import", str(PERPPAR), "-o", ""],
        "Invalid value for '-o' / '--out': an empty path names no file (leave the option out for its default)"
        " (see chaindyn import --help)",
    ),
    (
        ["reduce", str(PERPPAR), "--equations", " "],
        "Invalid value for '--equations': an empty path names no file (leave the option out for its default)"
        " (see chaindyn reduce --help)",
    ),
    # an empty argument ("$UNSET") was the folder '.': "cannot read spec file: Is a directory"
    (
        ["derive", ""],
        "Invalid value for 'SPEC...': an empty path names no file or folder (see chaindyn derive --help)",
    ),
    (
        ["identify", " ", "data.csv"],
        "Invalid value for 'SPEC': an empty path names no file or folder (see chaindyn identify --help)",
    ),
    (["reduce", ""], "Invalid value for 'MODEL': an empty path names no file or folder (see chaindyn reduce --help)"),
    (  # Path() dropped the slash: a file named newdir was written
        ["import", str(PERPPAR), "-o", "newdir/"],
        "Invalid value for '-o' / '--out': 'newdir/' ends with '/', which names a folder; give the file's name"
        " (see chaindyn import --help)",
    ),
    (
        ["export", str(PERPPAR), "--urdf", "-o", "newdir/"],
        "Invalid value for '-o' / '--out': 'newdir/' ends with '/', which names a folder; give the file's name"
        " (see chaindyn export --help)",
    ),
    (  # dropped in silence: the check reads the published documents, derives once, uncached
        ["diff", "--reference", str(SPECS), "--out", "x", "--no-cache"],
        "--out, --no-cache: not used with --reference, which reads the published documents and derives each chain"
        " once, uncached (see chaindyn diff --help)",
    ),
    (  # 142,773 specs, each past derive's limit: minutes of silence, then a folder no run could derive
        ["family", "--links", "8"],
        "Invalid value for '--links': 8 is not in the range 1<=x<=7 (see chaindyn family --help)",
    ),
    # click's numbers are int()'s and float()'s: 1_0 was 10 and Arabic-Indic digits digits (--links 3 wrote the
    # three-link family); they are no numbers here, as in --value, --lock and the data
    (
        ["family", "--links", "\u0663"],
        "Invalid value for '--links': '\u0663' is not a number (see chaindyn family --help)",
    ),
    (
        ["family", "--links", "2.5"],
        "Invalid value for '--links': '2.5' is not a whole number (see chaindyn family --help)",
    ),
    (["diff", "--seed", "1_0"], "Invalid value for '--seed': '1_0' is not a number (see chaindyn diff --help)"),
    (
        ["regenerate", "--jobs", "\u0661"],
        "Invalid value for '--jobs' / '-j': '\u0661' is not a number (see chaindyn regenerate --help)",
    ),
    (
        ["derive", str(PERPPAR), "--max-links", "1_0"],
        "Invalid value for '--max-links': '1_0' is not a number (see chaindyn derive --help)",
    ),
    (
        ["import", str(PERPPAR), "--tolerance", "0_01"],
        "Invalid value for '--tolerance': '0_01' is not a number (see chaindyn import --help)",
    ),
]


@pytest.mark.parametrize(("args", "message"), USAGE_ERRORS, ids=[" ".join(a[:1] + a[2:]) for a, _ in USAGE_ERRORS])
def test_usage_errors_are_one_line_too(
    runner: CliRunner, args: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """click's own errors (missing argument, unknown option or command, a value out of range) read like every
    other error: one line, exit 2, no Usage/Try block; and nothing is written (an empty --out was the current
    folder: a run in an empty one shows it)."""
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, args, prog_name="chaindyn")
    assert list(tmp_path.iterdir()) == []
    assert result.exit_code == 2
    assert result.stderr == f"chaindyn: error: {message}\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_output_folder_not_writable(runner: CliRunner, tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(locked)])
    finally:
        locked.chmod(stat.S_IRWXU)
    assert result.exit_code == 2
    assert result.stderr == f"chaindyn: error: {locked}: the output folder is not writable\n"


@pytest.mark.parametrize("exists", [True, False], ids=["folder", "its parent"])
def test_an_unwritable_output_folder_is_refused_before_any_work(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exists: bool
) -> None:
    """The same refusal where the tests run as root (CI does), which writes through chmod: the file system's
    answer is stood in for. Nothing is derived and nothing is created."""
    from chaindyn_cli import pipeline, writer

    locked = tmp_path / "locked"
    target = locked if exists else locked / "new"
    locked.mkdir()
    real_access = os.access

    def access(path: str | Path, mode: int) -> bool:
        return not (Path(path) == locked and mode & os.W_OK) and real_access(path, mode)

    monkeypatch.setattr(writer.os, "access", access)
    monkeypatch.setattr(pipeline, "derive", lambda *_: pytest.fail("derived before the output was checked"))
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(target)])
    assert result.exit_code == 2
    problem = (
        "the output folder is not writable" if exists else f"cannot create the output folder: {locked} is not writable"
    )
    assert result.stderr == f"chaindyn: error: {target}: {problem}\n"
    assert list(locked.iterdir()) == []


def test_output_path_is_a_file(runner: CliRunner, tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x", encoding="utf-8")
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(target)])
    assert result.exit_code == 2
    assert result.stderr.startswith(f"chaindyn: error: {target}: ")
    assert target.read_text(encoding="utf-8") == "x"


def test_output_folder_under_a_file_cannot_be_created(runner: CliRunner, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(blocker / "sub")])
    assert result.exit_code == 2
    assert result.stderr == (
        f"chaindyn: error: {blocker / 'sub'}: cannot create the output folder: {blocker} is not a folder\n"
    )
    assert not (blocker / "sub").exists() and blocker.read_text(encoding="utf-8") == "x"


TWO_LINKS = (
    "name: {name}\nlinks: [{{}}, {{relation: perp}}]\nvalues: {{L_1: 0.5, Lcog1: 0.2, m_1: 1, Lcog2: 0.3, m_2: 2}}\n"
)


def _inputs_kept(runner: CliRunner, tmp_path: Path, args: list[str], spec: Path, message: str) -> None:
    before = spec.read_bytes()
    result = runner.invoke(main, args)
    assert result.exit_code == 2, result.output
    assert result.stderr == f"chaindyn: error: {message}\n"
    assert spec.read_bytes() == before


def test_a_run_never_writes_over_its_own_input(runner: CliRunner, tmp_path: Path) -> None:
    """A spec named like a document (a.md) derived into its own folder, import -o onto the URDF it reads,
    export -o onto its spec: each is refused before any work, and the input is untouched."""
    spec = tmp_path / "a.md"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    lost = "cannot write: it is an input of this run, which would be lost"
    _inputs_kept(
        runner, tmp_path, ["derive", str(spec), "--format", "md", "--out", str(tmp_path)], spec, f"{spec}: {lost}"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.md"]
    yaml_spec = tmp_path / "a.yaml"
    yaml_spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    export = ["export", str(yaml_spec), "--urdf", "-o", str(yaml_spec)]
    _inputs_kept(runner, tmp_path, export, yaml_spec, f"{yaml_spec}: {lost}")
    urdf = tmp_path / "a.urdf"
    assert runner.invoke(main, ["export", str(yaml_spec), "--urdf", "-o", str(urdf)]).exit_code == 0
    _inputs_kept(runner, tmp_path, ["import", str(urdf), "-o", str(urdf)], urdf, f"{urdf}: {lost}")


def test_the_files_of_a_removed_spec_are_named_and_pruned(runner: CliRunner, tmp_path: Path) -> None:
    """A spec removed: its files stay (they may be the user's to keep), regenerate says so in one line and
    diff counts them (exit 1); regenerate --prune removes them and the folders they leave empty, and diff is
    clean again - not failing forever with nothing to tell why. Files chaindyn did not write (a user's notes
    beside the documents, of the same kinds) are none of them: they are kept and not counted."""
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    for name in ("a", "b"):
        (group / f"{name}.yaml").write_text(TWO_LINKS.format(name=name), encoding="utf-8")
    out = tmp_path / "out"
    options = ["--specs", str(tmp_path / "specs"), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    users = [out / "g" / "mynotes.md", out / "top.tex", out / "other" / "x.tex", out / "g" / "code" / "b_plot.py"]
    for path in users:
        path.parent.mkdir(exist_ok=True)
        path.write_text("% my own notes (Generated by chaindyn? no: by me)\n", encoding="utf-8")
    copies = {  # a copy in a folder of the user's names itself as the original does; so does a renamed .m
        out / "g" / "b-mine.tex": out / "g" / "b.tex",
        out / "g" / "notes-from-b.md": out / "g" / "b.md",
        out / "mine" / "b.md": out / "g" / "b.md",
        out / "mine" / "b.tex": out / "g" / "b.tex",
        out / "g" / "code" / "b_mass_matrix_mine.m": out / "g" / "code" / "b_mass_matrix.m",
    }
    for copy, original in copies.items():  # "make edits on a copy": the copies carry the mark
        copy.parent.mkdir(exist_ok=True)
        copy.write_bytes(original.read_bytes())
    users += list(copies)
    kept_text = {path: path.read_bytes() for path in users}
    assert runner.invoke(main, ["diff", *options]).exit_code == 0
    (group / "b.yaml").unlink()
    kept = runner.invoke(main, ["regenerate", *options])
    assert kept.exit_code == 0 and (out / "g" / "b.tex").is_file()
    assert f"chaindyn: 36 files in {out} that no spec produces (regenerate --prune removes them)\n" in kept.stderr
    stale = runner.invoke(main, ["diff", *options])
    assert stale.exit_code == 1 and "36 stale" in stale.output
    pruned = runner.invoke(main, ["regenerate", *options, "--prune"])
    assert pruned.exit_code == 0 and f"removed 36 files in {out} that no spec produces\n" in pruned.stdout
    assert sorted(p for p in out.rglob("b*") if p.is_file()) == [
        out / "g" / "b-mine.tex",
        out / "g" / "code" / "b_mass_matrix_mine.m",
        out / "g" / "code" / "b_plot.py",
        out / "mine" / "b.md",
        out / "mine" / "b.tex",
    ]
    assert (out / "g" / "a.tex").is_file() and all(path.read_bytes() == kept_text[path] for path in users)
    assert runner.invoke(main, ["diff", *options]).exit_code == 0


def test_a_copy_of_a_chains_tex_beside_a_copy_of_its_md_is_the_users(runner: CliRunner, tmp_path: Path) -> None:
    """The user's copies a-mine.tex and a-mine.md beside the set's a.tex and a.md ("make edits on a copy"): the
    .tex was counted chaindyn's because a .md of its name was there, though that .md names chain a, not
    a-mine; diff called it stale (exit 1) and --prune deleted the user's edits. Both are the user's now."""
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    (group / "a.yaml").write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    out = tmp_path / "out"
    options = ["--specs", str(tmp_path / "specs"), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    for suffix in (".tex", ".md", ".org"):
        (out / "g" / f"a-mine{suffix}").write_bytes((out / "g" / f"a{suffix}").read_bytes() + b"% my edits\n")
    before = _tree(out)
    same = runner.invoke(main, ["diff", *options])
    assert (same.exit_code, "stale" in same.output) == (0, False), same.output
    pruned = runner.invoke(main, ["regenerate", *options, "--prune"])
    assert pruned.exit_code == 0 and "removed" not in pruned.output, pruned.output
    assert _tree(out) == before


@pytest.mark.parametrize("name", ["my-arm.v2", "3arm"])
def test_the_code_of_a_removed_chain_whose_name_is_no_identifier_is_pruned(
    runner: CliRunner, tmp_path: Path, name: str
) -> None:
    """Code files are named by the chain's identifier (my_arm_v2.py, chain_3arm.h) and name the chain in their
    first line by its spec name (`my-arm.v2:`): the 32 of a removed chain were not known as chaindyn's, so
    diff did not count them and --prune left them, with their old numbers."""
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    for stem, chain in (("a", "a"), ("b", name)):
        (group / f"{stem}.yaml").write_text(TWO_LINKS.format(name=chain), encoding="utf-8")
    out = tmp_path / "out"
    options = ["--specs", str(tmp_path / "specs"), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    stem = name.replace("-", "_").replace(".", "_") if name[0].isalpha() else f"chain_{name}"
    copies = [out / "g" / f"{stem}{suffix}" for suffix in (".md", ".org")]  # the user's, named as the code is
    for copy in copies:
        copy.write_bytes((out / "g" / f"{name}{copy.suffix}").read_bytes())
    (group / "b.yaml").unlink()
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    before = {p for p in out.rglob("*") if p.is_file()}
    stale = runner.invoke(main, ["diff", *options])
    assert stale.exit_code == 1 and "36 stale" in stale.output, stale.output
    pruned = runner.invoke(main, ["regenerate", *options, "--prune"])
    assert f"removed 36 files in {out} that no spec produces\n" in pruned.stdout, pruned.output
    left = {p for p in out.rglob("*") if p.is_file()}
    assert len(before - left) == 36 and sorted(p for p in left if p.name.startswith((name, stem))) == sorted(copies)
    assert runner.invoke(main, ["diff", *options]).exit_code == 0


def test_a_folder_of_specs_pdflatex_could_not_read_is_named_with_every_spec_problem(
    runner: CliRunner, tmp_path: Path
) -> None:
    """A folder's name becomes its output folder's and its master's (pc%tdynamics.tex): with %, ~, # or a space
    in it pdflatex cannot read the master, which regenerate --pdf found out only after deriving every chain.
    Each such folder is named, with the specs' own problems, before any work; nothing is written."""
    specs = tmp_path / "specs"
    for k, folder in enumerate(("pc%t", "ok/a b", "ok/fine")):
        (specs / folder).mkdir(parents=True)
        (specs / folder / "c.yaml").write_text(TWO_LINKS.format(name=f"c{k}"))
    (specs / "ok" / "bad.yaml").write_text("name: bad\nlinks: 3\n")
    out = tmp_path / "out"
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(out)])
    assert result.exit_code == 2 and not out.exists()
    rule = "a folder's name must match [A-Za-z0-9][A-Za-z0-9_.-]* (it names the output folder and the master"
    assert result.stderr.splitlines() == [
        f"chaindyn: error: {specs / 'ok' / 'a b'}: {rule} a bdynamics.tex, which pdflatex cannot read otherwise)",
        f"{specs / 'pc%t'}: {rule} pc%tdynamics.tex, which pdflatex cannot read otherwise)",
        f"{specs / 'ok' / 'bad.yaml'}:2:8: links: must be a list with one mapping per link, got 3",
    ]


def test_diff_reference_reads_a_document_in_its_specs_own_names(runner: CliRunner, tmp_path: Path) -> None:
    """Our own document of a chain with an offset d_2 (or a COG vector, products of inertia), compared as a
    published one: its names are the spec's, which the reader is given, as reduce gives them (it said
    "unknown name 'd_2'", exit 2)."""
    (tmp_path / "specs").mkdir()
    spec = tmp_path / "specs" / "arm.yaml"
    spec.write_text("name: arm\nlinks: [{}, {relation: perp, offset: d}]\ncog: vector\ninertia: full\n")
    pub = tmp_path / "pub"
    assert runner.invoke(main, ["derive", str(spec), "--format", "tex", "--out", str(pub)]).exit_code == 0
    result = runner.invoke(main, ["diff", "--specs", str(tmp_path / "specs"), "--reference", str(pub)])
    assert result.exit_code == 0 and f"{pub / 'arm.tex'}: agrees (arm, perp)" in result.output, result.output


@pytest.mark.parametrize(
    "spec",
    [
        "name: z30\nlinks: [{}, {relation: par, zero: 30}]\n",  # cos 30 degrees: 0.866025403784439
        "name: v17\nlinks: [{}, {relation: par}]\nvalues: {m_2: 0.12345678901234567}\n",  # longer than a double
    ],
)
def test_diff_reference_holds_our_own_rounded_decimals_equal_and_a_changed_digit_not(
    runner: CliRunner, tmp_path: Path, spec: str
) -> None:
    """Our own document of a chain whose numbers print rounded to 15 digits, compared as a published one: it
    agrees, as numbers do (every entry 'differed', 1.87138260103 against itself, exit 1); a digit changed in
    the 10th place of one text expression still differs."""
    (tmp_path / "specs").mkdir()
    name = spec.split("\n")[0].removeprefix("name: ")
    (tmp_path / "specs" / f"{name}.yaml").write_text(spec, encoding="utf-8")
    pub = tmp_path / "pub"
    derived = runner.invoke(
        main, ["derive", str(tmp_path / "specs" / f"{name}.yaml"), "--format", "tex", "--out", str(pub)]
    )
    assert derived.exit_code == 0, derived.output
    compare = ["diff", "--specs", str(tmp_path / "specs"), "--reference", str(pub)]
    result = runner.invoke(main, compare)
    assert result.exit_code == 0 and f"{pub / name}.tex: agrees ({name}, par)" in result.output, result.output
    assert "  M: all 4 entries equal (within 1e-12 of their size: the document's decimals)" in result.output
    tex = pub / f"{name}.tex"
    text = tex.read_text(encoding="utf-8")
    number = re.search(r"^% .*?(\d\.\d{14})", text, re.MULTILINE)
    assert number is not None, text
    doctored = number[1][:11] + str((int(number[1][11]) + 1) % 10) + number[1][12:]
    tex.write_text(text.replace(number[1], doctored), encoding="utf-8")
    changed = runner.invoke(main, compare)
    assert changed.exit_code == 1 and f"{tex}: DIFFERS" in changed.output, changed.output


def test_a_chain_named_like_a_master_is_a_chain(runner: CliRunner, tmp_path: Path) -> None:
    """A chain may be named armdynamics (only dynamics and <folder>dynamics are reserved): its .tex is a
    chain's document, which diff reads entry by entry and regenerate --pdf does not build as a master (it
    stopped with "Missing \\begin{document}"; diff compared it line by line only)."""
    if shutil.which("pdflatex") is None:
        pytest.skip("no pdflatex (texlive-latex-base): .ci/run installs it")
    (tmp_path / "s" / "grp").mkdir(parents=True)
    (tmp_path / "s" / "grp" / "a.yaml").write_text(TWO_LINKS.format(name="armdynamics"), encoding="utf-8")
    out = tmp_path / "o"
    options = ["--specs", str(tmp_path / "s"), "--out", str(out)]
    built = runner.invoke(main, ["regenerate", *options, "--pdf"])
    assert built.exit_code == 0, built.output
    assert [p.name for p in out.rglob("*.pdf")] == ["grpdynamics.pdf"]
    tex = out / "grp" / "armdynamics.tex"
    lines = tex.read_text(encoding="utf-8").splitlines()
    expression = next(i for i, line in enumerate(lines) if line.startswith("% ") and "cos(theta_2)" in line)
    lines[expression] += " + L_1"
    tex.write_text("\n".join(lines) + "\n", encoding="utf-8")
    result = runner.invoke(main, ["diff", *options])
    assert re.search(r"^  M\(\d,\d\): differs in meaning: ", result.output, re.M), result.output


def test_a_flat_sets_master_goes_when_its_specs_move(runner: CliRunner, tmp_path: Path) -> None:
    """A flat folder of specs has the master dynamics.tex at the top of its output. The specs moved into a
    subfolder, that master and its PDF are no file of the set any more: --prune removes them (they stayed,
    \\inputting files that were gone, and diff said clean)."""
    flat = tmp_path / "flat"
    flat.mkdir()
    (flat / "one.yaml").write_text(TWO_LINKS.format(name="one"), encoding="utf-8")
    out = tmp_path / "o"
    options = ["--specs", str(flat), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
    (out / "dynamics.pdf").write_bytes(b"%PDF-1.5\n% the master's PDF\n")
    (flat / "arms").mkdir()
    (flat / "one.yaml").rename(flat / "arms" / "one.yaml")
    stale = runner.invoke(main, ["diff", *options])
    assert stale.exit_code == 1 and f"{out / 'dynamics.tex'}: not produced" in stale.output, stale.output
    assert runner.invoke(main, ["regenerate", *options, "--prune", "-q"]).exit_code == 0
    assert not (out / "dynamics.tex").exists() and not (out / "dynamics.pdf").exists()
    assert runner.invoke(main, ["diff", *options]).exit_code == 0


def test_the_pdf_of_a_removed_groups_master_goes_with_it(runner: CliRunner, tmp_path: Path) -> None:
    """regenerate --pdf builds <group>dynamics.pdf beside each master. A group removed, its master is stale and
    so is that PDF (diff counts it, --prune removes it with the group's 38 files; it was left, documenting
    chains that are gone); a kept group's PDF, which a regenerate without --pdf does not make, stays."""
    for group in ("g1", "g2"):
        (tmp_path / "specs" / group).mkdir(parents=True)
        (tmp_path / "specs" / group / f"{group}.yaml").write_text(TWO_LINKS.format(name=group), encoding="utf-8")
    out = tmp_path / "out"
    options = ["--specs", str(tmp_path / "specs"), "--out", str(out)]
    for group in ("g1", "g2"):  # the PDFs pdflatex would build (compiling them is another test's)
        assert runner.invoke(main, ["regenerate", *options, "-q"]).exit_code == 0
        (out / group / f"{group}dynamics.pdf").write_bytes(b"%PDF-1.5\n% a master's PDF\n")
    shutil.rmtree(tmp_path / "specs" / "g2")
    stale = runner.invoke(main, ["diff", *options])
    assert stale.exit_code == 1 and "39 stale" in stale.output, stale.output
    pruned = runner.invoke(main, ["regenerate", *options, "--prune"])
    assert f"removed 39 files in {out} that no spec produces\n" in pruned.stdout, pruned.output
    assert not (out / "g2").exists() and (out / "g1" / "g1dynamics.pdf").is_file()
    assert runner.invoke(main, ["diff", *options]).exit_code == 0


def test_a_users_file_at_a_pdfs_path_is_replaced_only_with_force(runner: CliRunner, tmp_path: Path) -> None:
    """regenerate --pdf writes <group>dynamics.pdf: a file of yours there (notes, no PDF) stops the run, named,
    nothing written, unless --force (it was replaced without a word); a PDF there, the master's build, is
    replaced as ever."""
    if shutil.which("pdflatex") is None:
        pytest.skip("no pdflatex (texlive-latex-base): .ci/run installs it")
    (tmp_path / "s" / "g").mkdir(parents=True)
    (tmp_path / "s" / "g" / "a.yaml").write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    out = tmp_path / "o"
    options = ["regenerate", "--specs", str(tmp_path / "s"), "--out", str(out), "--pdf"]
    assert runner.invoke(main, options).exit_code == 0
    pdf = out / "g" / "gdynamics.pdf"
    assert pdf.read_bytes().startswith(b"%PDF-")
    (tmp_path / "s" / "g" / "a.yaml").write_text(TWO_LINKS.format(name="a").replace("perp", "par"))
    pdf.write_text("my notes\n")
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    refused = runner.invoke(main, options)
    assert refused.exit_code == 2, refused.output
    assert f"{pdf}: a file chaindyn did not write is there; not replaced without --force" in refused.stderr
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert runner.invoke(main, [*options, "--force"]).exit_code == 0 and pdf.read_bytes().startswith(b"%PDF-")


def test_a_users_file_at_a_path_of_the_set_is_replaced_only_with_force(runner: CliRunner, tmp_path: Path) -> None:
    """The project's own README.md where regenerate puts the index (--out the project folder), or a user's
    notes named as a chain's document: regenerate and derive name each, write nothing, exit 2; --force
    replaces them. Files chaindyn wrote (every format, the JSON too, which has no room for a mark) are
    replaced as ever when a spec changes."""
    project = tmp_path / "project"
    specs = project / "specs"
    specs.mkdir(parents=True)
    (specs / "a.yaml").write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    readme, notes = project / "README.md", project / "a.md"
    readme.write_text("# my project\n", encoding="utf-8")
    notes.write_text("my notes on chain a\n", encoding="utf-8")
    regenerate = ["regenerate", "--specs", str(specs), "--out", str(project), "-q"]
    result = runner.invoke(main, regenerate)
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        f"chaindyn: error: {readme}: a file chaindyn did not write is there; not replaced without --force\n"
        f"{notes}: a file chaindyn did not write is there; not replaced without --force\n"
    )
    assert sorted(p.name for p in project.iterdir()) == ["README.md", "a.md", "specs"]
    assert readme.read_text(encoding="utf-8") == "# my project\n"
    derive = ["derive", str(specs / "a.yaml"), "--out", str(project), "-q", "--format", "md"]
    result = runner.invoke(main, derive)
    assert result.exit_code == 2 and f"{notes}: a file chaindyn did not write is there" in result.stderr
    assert runner.invoke(main, [*regenerate, "--force"]).exit_code == 0
    assert "make edits on a copy" in readme.read_text(encoding="utf-8")
    out = tmp_path / "out"
    every = ["derive", str(specs / "a.yaml"), "--out", str(out), "-q", "--format", "tex,org,md,json,py,c,m"]
    assert runner.invoke(main, every).exit_code == 0
    (specs / "a.yaml").write_text(TWO_LINKS.format(name="a") + "gravity: g_z\n", encoding="utf-8")
    result = runner.invoke(main, every)
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("command", ["import", "export"])
def test_an_edited_file_at_out_is_replaced_only_with_force(runner: CliRunner, tmp_path: Path, command: str) -> None:
    """A spec from import (or a URDF from export) is often edited by hand: running the command again over it
    is refused with one line and the edits kept; the same text again is no change; --force replaces it."""
    spec = tmp_path / "a.yaml"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    urdf = tmp_path / "a.urdf"
    assert runner.invoke(main, ["export", str(spec), "--urdf", "-o", str(urdf)]).exit_code == 0
    args = (
        ["import", str(urdf), "-o", str(tmp_path / "b.yaml")]
        if command == "import"
        else ["export", str(spec), "--urdf", "-o", str(urdf)]
    )
    written = Path(args[-1])
    assert runner.invoke(main, args).exit_code == 0 and runner.invoke(main, args).exit_code == 0  # same text
    first = written.read_text(encoding="utf-8")
    written.write_text(first + "<!-- my edit -->\n" if command == "export" else first + "# my edit\n", encoding="utf-8")
    edited = written.read_bytes()
    message = f"{written}: exists and differs from what this run writes; not replaced without --force"
    _inputs_kept(runner, tmp_path, args, written, message)
    assert written.read_bytes() == edited
    result = runner.invoke(main, [*args, "--force"])
    assert result.exit_code == 0, result.output
    assert written.read_text(encoding="utf-8") == first


@pytest.mark.parametrize("command", ["derive", "regenerate", "diff"])
def test_two_chains_that_would_write_one_file_are_refused(runner: CliRunner, tmp_path: Path, command: str) -> None:
    """Chain a's base_regressor and chain a_base's regressor are both a_base_regressor.m: before any
    derivation, one line naming both specs and the files, and nothing written (diff: no verdict)."""
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    for name in ("a", "a_base"):
        (group / f"{name}.yaml").write_text(TWO_LINKS.format(name=name), encoding="utf-8")
    out = tmp_path / "out"
    if command == "derive":
        args = ["derive", str(group / "a.yaml"), str(group / "a_base.yaml"), "--format", "m", "--out", str(out)]
    else:
        args = [command, "--specs", str(tmp_path / "specs"), "--out", str(out)]
    result = runner.invoke(main, args)
    assert result.exit_code == 2, result.output
    c_too = "" if command == "derive" else "; both chains' C code would define a_base_regressor"  # all formats
    assert result.stderr == (
        f"chaindyn: error: {group / 'a.yaml'} and {group / 'a_base.yaml'}: both chains would write"
        f" a_base_regressor.m, a_base_regressor_many.m{c_too}: rename one\n"
    )
    assert not out.exists()


def test_two_chains_whose_c_code_would_define_one_name_are_refused(runner: CliRunner, tmp_path: Path) -> None:
    """Their files differ, but a's base_regressor and a_base's regressor are both the function
    a_base_regressor (one program cannot link both), and a's and A's headers define A_H, A_N, ... (one file
    cannot include both): before any derivation, one line per pair naming both specs, nothing written. Only
    C's names are shared by one program: as Python modules the same chains are no clash."""
    from chaindyn_cli import pipeline
    from chaindyn_cli.model.spec import load_spec

    paths = []
    for name in ("a", "a_base", "A"):
        paths.append(tmp_path / f"{name}.yaml")
        paths[-1].write_text(TWO_LINKS.format(name=name), encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(main, ["derive", *map(str, paths), "--format", "c,py", "--out", str(out)])
    assert result.exit_code == 2, result.output
    a, a_base, capital = paths
    assert result.stderr == (
        f"chaindyn: error: {a} and {a_base}: both chains' C code would define a_base_regressor: rename one\n"
        f"{a} and {capital}: both chains' C code would define A_H, A_K, A_N, A_NBETA, A_NFLOOR, A_NPI, A_P:"
        " rename one\n"
    )
    assert not out.exists()
    jobs = pipeline.jobs_for([load_spec(path) for path in paths])
    assert len(pipeline.planned_files(jobs, ("py",), documents=False)) == 3  # a.py, a_base.py, A.py


@pytest.mark.parametrize(
    ("setting", "problem"),
    [
        ("L_1=1e400", "must be at most 1e50 in size (the equations' products would overflow), got 1e+400"),
        ("L_1=-1e-51", "must be 0 or at least 1e-50 in size (the equations' products would underflow), got -1e-51"),
        ("L_1=0." + "1" * 31, "must have at most 30 significant digits (a double holds 17), got 31"),
        ("L_1=1_0", None),  # Python's digit separator: Fraction('1_0') is 10
        ("=1", None),  # no name: it reached the URDF writer, which named an empty list of unknown parameters
        (" =1", None),
    ],
)
def test_export_set_takes_numbers_a_urdf_can_hold(
    runner: CliRunner, tmp_path: Path, setting: str, problem: str | None
) -> None:
    spec = tmp_path / "a.yaml"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    result = runner.invoke(main, ["export", str(spec), "--urdf", "--set", setting])
    expected = (
        f"--set {setting!r}: {problem}" if problem else f"--set {setting!r}: expected NAME=NUMBER, e.g. L_1=0.425"
    )
    assert result.exit_code == 2 and result.stderr == f"chaindyn: error: {expected}\n"


def test_options_that_would_be_ignored_are_errors(runner: CliRunner, tmp_path: Path) -> None:
    """--force without --out (nothing to replace) and --cache naming a file (caching silently off) say so."""
    result = runner.invoke(main, ["family", "--links", "2", "--force"])
    assert result.exit_code == 2 and result.stderr == (
        "chaindyn: error: --force replaces specs in the folder --out names; without --out nothing is written\n"
    )
    cache = tmp_path / "cache"
    cache.write_text("x", encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(
        main, ["regenerate", "--specs", str(SPECS / "twolink"), "--out", str(out), "--cache", str(cache)]
    )
    assert result.exit_code == 2 and not out.exists()
    assert result.stderr == f"chaindyn: error: --cache {str(cache)!r}: is not a folder (give a folder, or --no-cache)\n"


@pytest.mark.parametrize(
    ("where", "reason"), [("file/cache", "Not a directory"), ("/proc/self/cache", "No such file or directory")]
)
def test_a_cache_folder_that_cannot_be_written_is_named(
    runner: CliRunner, tmp_path: Path, where: str, reason: str
) -> None:
    """--cache naming a folder that cannot be made: one warning line (not silence, nor a stop: the documents
    are still written, the cache only saves time), and a second run derives again."""
    (tmp_path / "file").write_text("x", encoding="utf-8")
    cache = tmp_path / where
    out = tmp_path / "out"
    args = ["regenerate", "--specs", str(SPECS / "twolink"), "--out", str(out), "--cache", str(cache), "-q"]
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"chaindyn: warning: --cache {str(cache)!r}: cannot be written ({reason}); what is derived now is not kept\n"
    )
    assert (out / "dnepar2.tex").is_file()


@pytest.mark.parametrize("case", ["a-parent-not-entered", "a-name-too-long"])
@pytest.mark.parametrize("command", ["regenerate", "diff"])
def test_a_cache_folder_that_cannot_be_looked_up_is_one_warning(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str, case: str
) -> None:
    """--cache below a folder the user cannot enter, or with a name too long to look up: one warning line and
    the run goes on without a cache (it was 'cannot write the output', even for diff, which writes nothing).
    Root enters any folder, so there the system's answer is stood in for."""
    out = tmp_path / "out"
    assert (
        runner.invoke(main, ["regenerate", "--specs", str(SPECS / "twolink"), "--out", str(out), "-q"]).exit_code == 0
    )
    if case == "a-name-too-long":
        cache, reason = tmp_path / ("c" * 300), "File name too long"
    else:
        cache, reason = tmp_path / "locked" / "cache", "Permission denied"
        (tmp_path / "locked").mkdir(mode=0o000)
        if os.geteuid() == 0:
            original = Path.stat

            def stat_(self: Path, **kwargs: bool) -> os.stat_result:
                if self == cache:
                    raise PermissionError(13, "Permission denied", str(self))
                return original(self, **kwargs)

            monkeypatch.setattr(Path, "stat", stat_)
    try:
        args = ["--specs", str(SPECS / "twolink"), "--out", str(out), "--cache", str(cache)]
        result = runner.invoke(main, [command, *args, *(["-q"] if command == "regenerate" else [])])
    finally:
        if (tmp_path / "locked").exists():
            (tmp_path / "locked").chmod(0o700)  # for pytest to remove it
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"chaindyn: warning: --cache {str(cache)!r}: cannot be used ({reason}); every chain is derived afresh\n"
    )
    if command == "diff":
        assert result.stdout.startswith("no differences")


def test_a_default_cache_whose_key_cannot_be_made_is_one_warning(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """$XDG_CACHE_HOME/chaindyn is a file: the key cannot be made, so nothing is cached - said in one line, as
    for a --cache folder (the default said nothing, and every run derived everything afresh)."""
    monkeypatch.delenv("CHAINDYN_CACHE_DIR", raising=False)
    (tmp_path / "xdg").mkdir()
    (tmp_path / "xdg" / "chaindyn").write_text("x", encoding="utf-8")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    out = tmp_path / "out"
    result = runner.invoke(main, ["regenerate", "--specs", str(SPECS / "twolink"), "--out", str(out), "-q"])
    assert result.exit_code == 0, result.output
    home = tmp_path / "xdg" / "chaindyn"
    assert result.stderr == (
        f"chaindyn: warning: the cache {str(home)!r}: not used (the key in {home} cannot be read or made); every"
        " chain is derived afresh\n"
    )


@pytest.mark.parametrize("given", [False, True], ids=["default", "--cache"])
def test_no_home_folder_is_no_cache_and_one_warning(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, given: bool
) -> None:
    """No $HOME, no $XDG_CACHE_HOME and a uid /etc/passwd does not know (a container's): the key has nowhere
    to live, so there is no cache - one line, not Path.home()'s traceback - with --cache too."""
    import pwd

    for name in ("HOME", "XDG_CACHE_HOME", "CHAINDYN_CACHE_DIR"):
        monkeypatch.delenv(name, raising=False)

    def unknown(uid: int) -> pwd.struct_passwd:
        raise KeyError(f"getpwuid(): uid not found: {uid}")

    monkeypatch.setattr(pwd, "getpwuid", unknown)
    monkeypatch.chdir(tmp_path)
    cache = tmp_path / "cache"
    args = ["regenerate", "--specs", str(SPECS / "twolink"), "--out", "out", "-q", *(["--cache", str(cache)] * given)]
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    where = f"--cache {str(cache)!r}: not used" if given else "no cache"
    assert result.stderr == (
        f"chaindyn: warning: {where} (no home folder to keep the cache's key in: set $HOME or $XDG_CACHE_HOME);"
        " every chain is derived afresh\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no key, no cache, in the working folder


def test_a_cache_folder_named_by_the_environment_is_checked_as_cache_is(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """$CHAINDYN_CACHE_DIR is the user's choice as --cache is: a file there is an error before any work, a
    folder that cannot be made one warning line; a cache no one named (the default) stays best effort."""
    (tmp_path / "file").write_text("x", encoding="utf-8")
    out = tmp_path / "out"
    args = ["regenerate", "--specs", str(SPECS / "twolink"), "--out", str(out), "-q"]
    monkeypatch.setenv("CHAINDYN_CACHE_DIR", str(tmp_path / "file"))
    result = runner.invoke(main, args)
    assert result.exit_code == 2 and not out.exists()
    assert result.stderr == (
        f"chaindyn: error: $CHAINDYN_CACHE_DIR {str(tmp_path / 'file')!r}: is not a folder (give a folder, or"
        " --no-cache)\n"
    )
    monkeypatch.setenv("CHAINDYN_CACHE_DIR", str(tmp_path / "file" / "cache"))
    result = runner.invoke(main, args)
    assert result.exit_code == 0 and result.stderr == (
        f"chaindyn: warning: $CHAINDYN_CACHE_DIR {str(tmp_path / 'file' / 'cache')!r}: cannot be written (Not a"
        " directory); what is derived now is not kept\n"
    )


def test_a_read_only_cache_still_gives_what_it_holds(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A cache filled once and then read-only (a shared or mounted one; root writes through chmod, so the
    file system's answer is stood in for): the warning, and every chain comes from the cache - a second
    regenerate into a fresh folder derives nothing, and its files are the first run's."""
    from chaindyn_cli import cache as cache_module
    from chaindyn_cli import pipeline

    cache = tmp_path / "cache"
    args = ["regenerate", "--specs", str(SPECS / "twolink"), "--cache", str(cache), "-q", "--jobs", "1"]
    assert runner.invoke(main, [*args, "--out", str(tmp_path / "a")]).exit_code == 0
    monkeypatch.setattr(cache_module.Cache, "unwritable", lambda self: "Read-only file system")
    monkeypatch.setattr(pipeline, "derive", lambda *_: pytest.fail("a chain was derived, not read from the cache"))
    result = runner.invoke(main, [*args, "--out", str(tmp_path / "b")])
    assert result.exit_code == 0, result.output
    assert "cannot be written (Read-only file system); what is derived now is not kept\n" in result.stderr
    first = sorted((p.relative_to(tmp_path / "a"), p.read_bytes()) for p in (tmp_path / "a").rglob("*.tex"))
    again = sorted((p.relative_to(tmp_path / "b"), p.read_bytes()) for p in (tmp_path / "b").rglob("*.tex"))
    assert first == again and len(first) >= 4


@pytest.mark.parametrize("jobs", ["1", "2"], ids=["here", "in-workers"])
def test_entries_that_cannot_be_stored_get_one_warning_line(runner: CliRunner, tmp_path: Path, jobs: str) -> None:
    """A cache whose entries cannot be replaced (another user's in a shared folder; a folder at each key
    stands in for them here): every chain is derived again on every run, which one line says (not one per
    entry, and not silence), whether the chains were derived in this process or in workers."""
    cache = tmp_path / "cache"
    args = ["regenerate", "--specs", str(SPECS / "twolink"), "--cache", str(cache), "-q", "--jobs", jobs]
    assert runner.invoke(main, [*args, "--out", str(tmp_path / "a")]).exit_code == 0
    entries = sorted(p for p in cache.glob("*.json") if b'"kind": "chain"' in p.read_bytes())
    assert len(entries) == 3  # the chains' (their group's is stored, where regenerate runs, either way)
    for entry in entries:
        entry.unlink()
        (entry / "in-the-way").mkdir(parents=True)
    result = runner.invoke(main, [*args, "--out", str(tmp_path / "b")])
    assert result.exit_code == 0, result.output
    assert re.fullmatch(
        rf"chaindyn: warning: --cache {re.escape(repr(str(cache)))}: an entry could not be stored \([0-9a-f]{{64}}"
        r"\.json: Is a directory\); what is not stored is derived again on the next run\n",
        result.stderr,
    ), result.stderr
    first, again = (sorted((p.name, p.read_bytes()) for p in (tmp_path / out).glob("*.tex")) for out in "ab")
    assert first == again and len(first) == 4  # the documents as ever: only the time is lost


def test_diff_against_a_file_is_bad_input(runner: CliRunner, tmp_path: Path) -> None:
    """--out naming a file: exit 2 with one line, not exit 1 with every document 'missing'."""
    target = tmp_path / "f"
    target.write_text("x", encoding="utf-8")
    result = runner.invoke(main, ["diff", "--specs", str(SPECS / "twolink"), "--out", str(target)])
    assert result.exit_code == 2
    assert result.stderr == f"chaindyn: error: {target}: the output path exists and is not a folder\n"


@pytest.mark.parametrize("command", ["derive", "regenerate"])
def test_an_output_folder_name_too_long_for_the_file_system(runner: CliRunner, tmp_path: Path, command: str) -> None:
    """A folder name longer than NAME_MAX is one line, not an OSError traceback (it used to be one)."""
    folder = tmp_path / "sub" / ("a" * 300)
    arguments = [str(PERPPAR)] if command == "derive" else ["--specs", str(SPECS / "twolink")]
    result = runner.invoke(main, [command, *arguments, "--out", str(folder)])
    assert result.exit_code == 2
    assert result.stderr == (
        f"chaindyn: error: {folder}: cannot create the output folder: the name {'a' * 40!r}... has 300 bytes; "
        "this file system allows 255\n"
    )
    assert list(tmp_path.iterdir()) == []


def test_failure_halfway_through_regenerate_leaves_committed_files_intact(runner: CliRunner, tmp_path: Path) -> None:
    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    assert (
        runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(out), "-q", "--no-cache"]).exit_code == 0
    )
    before = _tree(out)
    (specs / "twolink" / "dnepar2.yaml").write_text("name: dnepar2\nlinks: [{}, {relation: bad}]\n", encoding="utf-8")
    (specs / "twolink" / "dneperp2.yaml").write_text(
        (SPECS / "twolink" / "dneperp2.yaml").read_text(encoding="utf-8").replace("perp}", "par}"), encoding="utf-8"
    )
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(out), "-q", "--no-cache"])
    assert result.exit_code == 2
    assert "links[2].relation" in result.stderr
    assert _tree(out) == before


def test_write_failure_keeps_previous_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from chaindyn_cli import writer
    from chaindyn_cli.errors import OutputError

    (tmp_path / "a.txt").write_text("old", encoding="utf-8")

    def broken_replace(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(writer.os, "replace", broken_replace)
    with pytest.raises(OutputError, match="No space left on device"):
        writer.write_files(tmp_path, {"a.txt": "new"})
    assert (tmp_path / "a.txt").read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


REFERENCE = REPO.parent / "shared" / "reference" / "threelink"


@pytest.mark.skipif(not REFERENCE.is_dir(), reason="../shared/reference is absent (a user's fresh clone has none)")
def test_diff_reference_finds_the_wrong_published_entries(runner: CliRunner) -> None:
    result = runner.invoke(main, ["diff", "--specs", str(SPECS), "--reference", str(REFERENCE)])
    assert result.exit_code == 1, result.output
    report = result.output
    assert f"{REFERENCE / 'dneplanar3.tex'}: agrees" in report
    assert f"{REFERENCE / 'dnetypeA3.tex'}: agrees" in report
    for name in ("dneperppar3", "dneperzpar3"):
        assert f"{REFERENCE / (name + '.tex')}: DIFFERS" in report
    section = report.split(str(REFERENCE / "dneperppar3.tex"))[1].split(str(REFERENCE / "dneperzpar3.tex"))[0]
    assert "  M: all 9 entries equal" in section and "  C: all 9 entries equal" in section
    assert "  B: 2 of 9 entries differ" in section
    assert "B(1, qd1 qd2): ours" in section and "B(1, qd1 qd3): ours" in section and "independent engine" in section
    assert re.search(r"^    at L_1 = [\d.]+, .*theta_3 = -?[\d.]+$", section, re.M)  # where the evidence was taken
    # the independent engine sides with us: its value equals ours on every listed entry
    for line in report.splitlines():
        if "independent engine" in line:
            numbers = [float(part.split()[-1]) for part in line.split(":", 1)[1].split(",")]
            ours, _, engine = numbers
            assert ours == pytest.approx(engine, rel=1e-9, abs=1e-9), line


@pytest.mark.parametrize("module", ["chaindyn", "chaindyn_cli"])
def test_python_dash_m(module: str) -> None:
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-m", module, "--version"], capture_output=True, text=True, cwd=REPO, check=False
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == f"chaindyn, version {__version__}"


@pytest.mark.parametrize(
    "command",
    [
        ["derive", str(SPECS / "twolink" / "dnepar2.yaml")],
        ["regenerate", "--specs", str(SPECS / "twolink")],
        ["family", "--links", "1"],  # it stamps the specs it writes, and read the variable unguarded
    ],
    ids=["derive", "regenerate", "family"],
)
def test_a_bad_source_date_epoch_is_one_line_in_every_command_that_stamps(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: list[str]
) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "abc")
    result = runner.invoke(main, [*command, "--out", str(tmp_path / "out")])
    assert (result.exit_code, result.stderr) == (
        2,
        "chaindyn: error: SOURCE_DATE_EPOCH='abc' is not a whole number of seconds since 1970 (UTC)\n",
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["derive", "regenerate", "diff"])
def test_a_bad_source_date_epoch_comes_with_every_spec_problem(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    """As every problem is reported at once, a bad SOURCE_DATE_EPOCH does not hide the specs' own: regenerate
    and diff named only the variable, and a second run then the specs."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "abc")
    (tmp_path / "s").mkdir()
    bad = tmp_path / "s" / "bad.yaml"
    bad.write_text("name: bad\nlinks: 3\n")
    where = [str(bad)] if command == "derive" else ["--specs", str(tmp_path / "s")]
    result = runner.invoke(main, [command, *where, "--out", str(tmp_path / "out")])
    assert (result.exit_code, result.stderr.splitlines()) == (
        2,
        [
            "chaindyn: error: SOURCE_DATE_EPOCH='abc' is not a whole number of seconds since 1970 (UTC)",
            f"{bad}:2:8: links: must be a list with one mapping per link, got 3",
        ],
    )
    assert not (tmp_path / "out").exists()


def test_no_datetime_stamps_the_clock_and_source_date_epoch_stamps_reproducibly(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import calendar
    import time

    spec = tmp_path / "undated.yaml"
    spec.write_text("name: undated\nlinks: [{}, {relation: perp}]\n", encoding="utf-8")
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    before = int(time.time())
    result = runner.invoke(main, ["derive", str(spec), "--out", str(tmp_path / "now"), "--format", "tex"])
    after = int(time.time())
    assert result.exit_code == 0, result.output
    text = (tmp_path / "now" / "undated.tex").read_text(encoding="utf-8")
    stamp = text.split("datetime=")[1].splitlines()[0]
    stamped = calendar.timegm(time.strptime(stamp, "%d-%b-%Y %H:%M:%S"))
    assert before <= stamped <= after, stamp
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    result = runner.invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out"), "--format", "tex"])
    assert result.exit_code == 0, result.output
    text = (tmp_path / "out" / "undated.tex").read_text(encoding="utf-8")
    assert "datetime=14-Nov-2023 22:13:20" in text and "% 14-Nov-2023 22:13:20" in text


def test_regenerate_skips_unchanged_chains_through_the_cache(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from chaindyn_cli import pipeline

    specs, out, cache = tmp_path / "specs", tmp_path / "out", tmp_path / "cache"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["regenerate", "--specs", str(specs), "--out", str(out), "--cache", str(cache), "-j", "1", "-q"]
    assert runner.invoke(main, args).exit_code == 0
    derived: list[str] = []
    real_build = pipeline.build_chain

    def counting_build(spec: ChainSpec, *args: object) -> ChainOutput:
        derived.append(spec.name)
        return real_build(spec, *args)

    monkeypatch.setattr(pipeline, "build_chain", counting_build)
    assert runner.invoke(main, args).exit_code == 0
    assert derived == []  # nothing changed: everything from the cache
    spec = specs / "twolink" / "dneperp2.yaml"
    spec.write_text(spec.read_text(encoding="utf-8").replace("inertia: 0", "inertia: 1"), encoding="utf-8")
    assert runner.invoke(main, args).exit_code == 0
    assert derived == ["dneperp2"]  # only the changed spec is derived again
    assert "Izz2" in (out / "twolink" / "dneperp2.tex").read_text(encoding="utf-8")


# -- a newcomer's first hour (issue 9) ----------------------------------------------------------------
UNDATED = "name: mine\nlinks: [{}, {relation: perp}]\n"


def test_regenerating_an_undated_spec_twice_is_byte_identical(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A clock stamp never changes a file by itself: regenerate keeps the stamp of an unchanged file."""
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    specs, out = tmp_path / "specs", tmp_path / "out"
    (specs / "mine").mkdir(parents=True)
    (specs / "mine" / "mine.yaml").write_text(UNDATED, encoding="utf-8")
    args = ["--specs", str(specs), "--out", str(out)]
    clock = iter([1742578380.0, 1742578380.0 + 3600, 1742578380.0 + 7200])
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(next(clock)))
    assert runner.invoke(main, ["regenerate", *args, "-q"]).exit_code == 0
    first = _tree(out)
    assert b"datetime=21-Mar-2025 17:33:00" in first["mine/mine.tex"]
    result = runner.invoke(main, ["regenerate", *args])  # an hour later
    assert result.exit_code == 0, result.output
    assert result.output.splitlines()[-1] == f"1 chain, 38 files in {out}; 0 changed"
    assert _tree(out) == first
    result = runner.invoke(main, ["diff", *args])  # two hours later
    assert result.exit_code == 0, result.output
    # a timestamp-only edit of a clock-stamped file: diff and regenerate agree that there is nothing to do
    tex = out / "mine" / "mine.tex"
    tex.write_bytes(first["mine/mine.tex"].replace(b"21-Mar-2025 17:33:00", b"01-Apr-2025 09:00:00"))
    edited = _tree(out)
    clock = iter([1742578380.0 + 3 * 3600, 1742578380.0 + 4 * 3600])
    assert runner.invoke(main, ["diff", *args]).exit_code == 0
    result = runner.invoke(main, ["regenerate", *args])
    assert result.output.splitlines()[-1] == f"1 chain, 38 files in {out}; 0 changed"
    assert _tree(out) == edited


def test_a_changed_undated_spec_is_stamped_anew(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    specs, out = tmp_path / "specs", tmp_path / "out"
    specs.mkdir()
    (specs / "mine.yml").write_text(UNDATED, encoding="utf-8")  # .yml is a spec too
    args = ["regenerate", "--specs", str(specs), "--out", str(out)]
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(1742578380.0))
    assert runner.invoke(main, [*args, "-q"]).exit_code == 0
    (specs / "mine.yml").write_text(UNDATED.replace("perp", "par"), encoding="utf-8")
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(1742578380.0 + 60))
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    # every file changes: the relation is also in the code, the index and the master's title
    lines = result.output.splitlines()
    assert lines[-1] == f"1 chain, 38 files in {out}; 38 changed"
    written = sorted(f"wrote {path}" for path in out.rglob("*") if path.is_file())
    assert lines[:-1] == [*written[:SHOWN_FILES], f"... and {len(written) - SHOWN_FILES} more"]
    assert "datetime=21-Mar-2025 17:34:00" in (out / "mine.tex").read_text(encoding="utf-8")


def test_a_date_in_a_title_is_content_not_a_stamp(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A title holding a date, changed: regenerate writes every file that shows it and diff calls them
    changed (it had kept the .md and .org with the old title, and diff said clean, as both took any date for
    the run's stamp); a clock stamp alone still changes nothing."""
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    specs, out = tmp_path / "specs", tmp_path / "out"
    specs.mkdir()
    spec = specs / "mine.yaml"
    spec.write_text(UNDATED + 'title: "rev 01-Jan-2020 00:00:00"\n', encoding="utf-8")
    args = ["--specs", str(specs), "--out", str(out)]
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(1742578380.0))
    assert runner.invoke(main, ["regenerate", *args, "-q"]).exit_code == 0
    monkeypatch.setattr("chaindyn_cli.model.dates.now", lambda: dates.format_epoch(1742578380.0 + 60))
    assert runner.invoke(main, ["diff", *args]).exit_code == 0  # the clock alone
    spec.write_text(spec.read_text(encoding="utf-8").replace("01-Jan-2020", "02-Feb-2021"), encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1 and "timestamp only" not in result.output, result.output
    assert f"{out / 'mine.md'}: changed" in result.output and f"{out / 'mine.org'}: changed" in result.output
    assert runner.invoke(main, ["regenerate", *args, "-q"]).exit_code == 0
    for name in ("mine.md", "mine.org", "README.md", "code/mine.py"):
        text = (out / name).read_text(encoding="utf-8")
        assert "02-Feb-2021" in text and "01-Jan-2020" not in text, name
    assert runner.invoke(main, ["diff", *args]).exit_code == 0


def test_diff_sees_line_endings_and_what_is_in_the_way(runner: CliRunner, tmp_path: Path) -> None:
    """A checkout with CRLF line ends (git's autocrlf) is what regenerate would rewrite: diff says so (it read
    the file as text and called it clean); a folder where a file goes, or a file where a folder goes, is
    what regenerate refuses: diff says it is in the way, not that regenerate would create it."""
    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    args = ["--specs", str(specs), "--out", str(out)]
    assert runner.invoke(main, ["regenerate", *args, "-q"]).exit_code == 0
    tex = out / "twolink" / "dnepar2.tex"
    tex.write_bytes(tex.read_bytes().replace(b"\n", b"\r\n"))
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1, result.output
    assert f"{tex}: changed\n" in result.output
    assert "  line endings: the file has CRLF (Windows) line ends; regenerate writes LF\n" in result.output
    tex.unlink()
    tex.mkdir()
    code = out / "twolink" / "code"
    shutil.rmtree(code)
    code.write_text("", encoding="utf-8")
    result = runner.invoke(main, ["diff", *args])
    assert result.exit_code == 1, result.output
    assert f"{tex}: in the way (not a regular file): regenerate cannot write it\n" in result.output
    assert f"{code / 'dnepar2.c'}: in the way ({code} is a file where a folder goes): regenerate cannot write it\n" in (
        result.output
    )
    assert "missing" not in result.output and result.output.splitlines()[-1].endswith("in the way (of 110 files)")


def test_derive_says_where_the_files_went(runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(main, ["derive", str(PERPPAR), "--format", "TEX,Json"])
    assert result.exit_code == 0, result.output
    assert (
        result.output.splitlines()[2] == f"  wrote dneperppar3.tex, dneperppar3.json in the current folder ({tmp_path})"
    )
    result = runner.invoke(main, ["derive", str(PERPPAR), "--format", "tex", "--out", "built"])
    assert result.output.splitlines()[2] == "  wrote dneperppar3.tex in built"
    result = runner.invoke(main, ["derive", str(PERPPAR), "--format", "tex", "--out", "built"])
    assert result.output.splitlines()[2] == "  in built; unchanged: dneperppar3.tex"
    assert runner.invoke(main, ["derive", str(PERPPAR), "--out", "quiet", "-q"]).output == ""


def test_derive_a_folder_hints_at_regenerate(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(main, ["derive", str(SPECS / "twolink"), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert result.stderr == (
        f"chaindyn: error: {SPECS / 'twolink'}: is a folder; to derive every spec in it: chaindyn regenerate "
        f"--specs {SPECS / 'twolink'} --out DIR\n"
    )
    assert not (tmp_path / "out").exists()


def test_every_problem_is_reported_before_any_derivation(
    runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Bad specs, a bad date, a chain above the link limit and an unusable output path: one run says all."""
    from chaindyn_cli import pipeline

    monkeypatch.setattr(pipeline, "build_chain", lambda *args: pytest.fail("derived before all checks"))
    specs, out = tmp_path / "specs", tmp_path / "out"
    (specs / "g").mkdir(parents=True)
    (specs / "g" / "a.yaml").write_text("name: a\nlinks: [{}, {relation: bad}]\n", encoding="utf-8")
    (specs / "g" / "b.yaml").write_text("name: b\nlinks: [{}]\nmeta: {datetime: 2025-03-21}\n", encoding="utf-8")
    (specs / "g" / "gdynamics.yaml").write_text("name: gdynamics\nlinks: [{}]\n", encoding="utf-8")
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(out)])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"chaindyn: error: {specs / 'g' / 'a.yaml'}:2:24: links[2].relation:")
    assert lines[1].startswith(f"{specs / 'g' / 'b.yaml'}:3:18: meta.datetime:")
    assert lines[2].startswith(f"{specs / 'g' / 'gdynamics.yaml'}:1:7: name: 'gdynamics' is reserved")
    assert len(lines) == 3
    for name in ("a", "b", "gdynamics"):
        (specs / "g" / f"{name}.yaml").unlink()
    (specs / "g" / "big.yaml").write_text(chain_text(9), encoding="utf-8")
    (specs / "g" / "ok.yaml").write_text(chain_text(2, name="ok"), encoding="utf-8")
    (tmp_path / "file").write_text("x", encoding="utf-8")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "soon")
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(tmp_path / "file" / "out")])
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "chaindyn: error: SOURCE_DATE_EPOCH='soon' is not a whole number of seconds since 1970 (UTC)"
    ]
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", str(tmp_path / "file" / "out")])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert lines[0].startswith(
        f"chaindyn: error: {specs / 'g' / 'big.yaml'}: links: 9 links is more than the limit of 7"
    )
    blocked = tmp_path / "file"
    assert lines[1] == f"{blocked / 'out'}: cannot create the output folder: {blocked} is not a folder"
    assert len(lines) == 2


def chain_text(n: int, name: str = "big") -> str:
    links = ", ".join(["{}", *["{relation: perp}"] * (n - 1)])
    return f"name: {name}\nlinks: [{links}]\nmeta: {{datetime: 01-Jan-2026 00:00:00}}\n"


def test_the_link_limit_can_be_lifted(runner: CliRunner, tmp_path: Path) -> None:
    spec = tmp_path / "three.yaml"
    spec.write_text(chain_text(3, name="three"), encoding="utf-8")
    out = tmp_path / "out"
    result = runner.invoke(main, ["derive", str(spec), "--out", str(out), "--max-links", "2"])
    assert result.exit_code == 2
    assert "--max-links 3 or --no-limit lifts it" in result.stderr
    assert not out.exists()
    assert runner.invoke(main, ["derive", str(spec), "--out", str(out), "--max-links", "3", "-q"]).exit_code == 0
    assert runner.invoke(main, ["derive", str(spec), "--out", str(out), "--no-limit", "-q"]).exit_code == 0


def test_printed_problems_are_capped(runner: CliRunner, tmp_path: Path) -> None:
    paths = []
    for k in range(30):
        paths.append(tmp_path / f"bad{k:02d}.yaml")
        paths[-1].write_text(f"name: bad{k:02d}\nlinks: []\n", encoding="utf-8")
    result = runner.invoke(main, ["derive", *map(str, paths), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 21
    assert (
        lines[0]
        == f"chaindyn: error: {paths[0]}:2:8: links: must be a list with one mapping per link, got an empty list"
    )
    assert lines[1] == f"{paths[1]}:2:8: links: must be a list with one mapping per link, got an empty list"
    assert lines[-1] == "... and 10 more problems"


def test_a_long_chain_is_announced(runner: CliRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from chaindyn_cli.model import budget

    monkeypatch.setattr(budget, "LONG_SECONDS", 0.0)
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "tex"])
    assert result.exit_code == 0, result.output
    assert result.stderr.splitlines() == ["chaindyn: dneperppar3 (3 links, 1 spatial) may take about 1 s"]
    result = runner.invoke(main, ["derive", str(PERPPAR), "--out", str(tmp_path), "--format", "tex", "-q"])
    assert result.stderr == ""


def test_long_code_alone_is_announced_too() -> None:
    """Code from the recursions alone has no limit, but 100 links take minutes: the estimate says so (it
    said a second for any length, and 100 or 1000 links ran without a word)."""
    from chaindyn_cli import pipeline
    from chaindyn_cli.model import budget
    from chaindyn_cli.model.spec import parse_spec

    def chain(n: int) -> ChainSpec:
        links = "".join(f"  - {{relation: {('perp', 'par', 'perpz')[k % 3]}}}\n" for k in range(n - 1))
        return parse_spec(f"name: l{n}\nlinks:\n  - {{}}\n{links}inertia: 1\n", f"l{n}.yaml")

    assert pipeline.estimate_seconds(chain(12), ("c",)) < budget.WORKER_SECONDS
    assert 300 < pipeline.estimate_seconds(chain(100), ("c",)) < 1200  # measured 25 links 8 s, 40 links 31 s
    assert pipeline.estimate_seconds(chain(1000), ("c", "py")) > 24 * 3600
    assert budget.duration(pipeline.estimate_seconds(chain(100), ("c",))) == "9 minutes"


def test_regenerate_with_nothing_to_do_imports_neither_sympy_nor_the_renderers(tmp_path: Path) -> None:
    """Issue 14: a warm regenerate pays only for what it needs (measured: bench notes in the README)."""
    import subprocess
    import sys

    shutil.copytree(SPECS / "twolink", tmp_path / "specs" / "twolink")
    command = [
        sys.executable,
        "-X",
        "importtime",
        "-m",
        "chaindyn",
        "regenerate",
        "--specs",
        "specs",
        "--out",
        "out",
        "--cache",
        "c",
    ]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cold = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, env=env, check=False)
    assert cold.returncode == 0, cold.stderr
    assert " sympy" in cold.stderr  # the cold run derives
    warm = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, env=env, check=False)
    assert warm.returncode == 0, warm.stderr
    imported = {line.split("|")[-1].strip().split(".")[0] for line in warm.stderr.splitlines() if "|" in line}
    assert not imported & {"sympy", "jinja2", "pylatexenc", "mpmath"}, sorted(imported)
    assert warm.stdout.splitlines()[-1] == "3 chains, 110 files in out; 0 changed"


def test_the_command_line_collects_garbage_less_often_a_library_caller_keeps_its_own(
    runner: CliRunner, tmp_path: Path
) -> None:
    """The CLI raises the collector's first threshold (its runs keep millions of acyclic objects alive);
    importing the library and deriving with it leaves the caller's settings alone."""
    import gc
    import subprocess
    import sys

    from chaindyn_cli.model import budget

    before = gc.get_threshold()
    try:
        result = runner.invoke(main, ["family", "--links", "2", "--out", str(tmp_path / "family")])
        assert result.exit_code == 0, result.output
        assert gc.get_threshold() == (budget.COLLECTOR_THRESHOLD, 10, 10)
    finally:
        gc.set_threshold(*before)
    program = (
        "import gc; from chaindyn_cli import derive, load_spec; "
        "derive(load_spec('specs/twolink/dnepar2.yaml')); print(gc.get_threshold())"
    )
    ran = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, check=True, cwd=REPO)
    plain = subprocess.run(
        [sys.executable, "-c", "import gc; print(gc.get_threshold())"], capture_output=True, text=True
    )
    assert ran.stdout.strip() == plain.stdout.strip() != str((budget.COLLECTOR_THRESHOLD, 10, 10))


def test_rendering_in_the_command_lines_state_leaves_what_is_alive_out_of_the_collectors_walks(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where the CLI has tuned the collector, rendering runs with the objects alive before it frozen (the
    derivation: a large chain's millions, walked again in every full collection), and unfrozen after; a
    library caller's collector is left alone, and a rendering inside a frozen stretch does not end it."""
    import gc

    from chaindyn_cli import pipeline
    from chaindyn_cli.model import budget
    from chaindyn_cli.publish import json_doc

    frozen: list[int] = []
    monkeypatch.setattr(json_doc, "chain_json", lambda derivation: frozen.append(gc.get_freeze_count()) or "{}")
    derivation = derive(load_spec(REPO / "specs/twolink/dnepar2.yaml"))
    before = gc.get_threshold()
    try:
        gc.set_threshold(700, 10, 10)  # a library caller's (CPython's default)
        pipeline.render_chain_files(derivation, ("json",))
        budget.tune_collector()  # the command line or its worker
        pipeline.render_chain_files(derivation, ("json",))
        assert gc.get_freeze_count() == 0
        with budget.keeping_heap():
            outer = gc.get_freeze_count()
            pipeline.render_chain_files(derivation, ("json",))
            assert gc.get_freeze_count() == outer > 0
        assert gc.get_freeze_count() == 0
    finally:
        gc.set_threshold(*before)
    assert frozen[0] == 0 and frozen[1] > 0 and frozen[2] == outer


def _good_tex(tmp_path: Path) -> tuple[Path, str]:
    """A specs folder with the chain `good` and its own .tex, as chaindyn writes it."""
    from chaindyn_cli.publish.render import render_chain

    specs = tmp_path / "specs"
    (specs / "g").mkdir(parents=True)
    (specs / "g" / "good.yaml").write_text(GOOD)
    return specs, render_chain(derive(load_spec(specs / "g" / "good.yaml")), "tex")


def _m22_plus(text: str, suffix: str) -> tuple[str, int]:
    """M(2,2) of the two-link document (its 4th text expression) with `suffix` appended, and its line."""
    lines = text.split("\n")
    start = lines.index("\\[M=")
    target = [i for i in range(start, len(lines)) if lines[i].startswith("% ")][3]
    lines[target] += suffix
    return "\n".join(lines), target + 1


#: (documents in the reference folder: name -> "good", "div0", "noM" or raw bytes; the expected stderr lines)
REFERENCE_ERRORS = [
    ({"good.tex": "div0"}, ["{ref}/good.tex: line {line}: M(2,2): undefined (division by zero)"]),
    ({"good.tex": "noM"}, ["{ref}/good.tex: no M matrix (expected M, G_x, G_y, G_z, C, B)"]),
    ({"good.tex": b"garbage\n"}, ["{ref}/good.tex: no \\[NAME= ... \\] blocks found"]),
    ({"good.tex": b"\xff\xfe\x00"}, ["{ref}/good.tex: cannot read the document: not UTF-8 text (invalid start byte)"]),
    (
        {"good.tex": b"% nlinks=1\n\\[M=\n1\n\\]\n% 1e400\n"},  # one link: M is 1 x 1, read
        ["{ref}/good.tex: line 5: M: number 1e400 out of range (beyond what a double holds)"],
    ),
    ({"other.tex": "good"}, ["{ref}: no .tex document is named after a chain in {specs} (it has other.tex)"]),
]


@pytest.mark.parametrize(
    ("documents", "errors"), REFERENCE_ERRORS, ids=["div0", "noM", "garbage", "binary", "1e400", "no-match"]
)
def test_diff_reference_refuses_what_it_cannot_check(
    runner: CliRunner, tmp_path: Path, documents: dict[str, str | bytes], errors: list[str]
) -> None:
    """A reference document of one of the specs that cannot be read, or that leaves a matrix out, is bad
    input (exit 2, stderr), not a document "skipped" with exit 0; so is a folder where nothing was checked."""
    specs, good = _good_tex(tmp_path)
    ref = tmp_path / "ref"
    ref.mkdir()
    div0, line = _m22_plus(good, " + 1/0")
    texts = {"good": good, "div0": div0, "noM": good.replace("\\[M=", "\\[Mx=")}
    for name, content in documents.items():
        (ref / name).write_bytes(content if isinstance(content, bytes) else texts[content].encode())
    result = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref)])
    expected = "".join(f"chaindyn: error: {e.format(ref=ref, specs=specs, line=line)}\n" for e in errors)
    assert (result.exit_code, result.stderr, result.stdout) == (2, expected, "")


def test_diff_reference_says_a_file_is_no_folder_and_names_a_block_it_does_not_check(
    runner: CliRunner, tmp_path: Path
) -> None:
    specs, good = _good_tex(tmp_path)
    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "good.tex").write_text(good + "\\[Mass=\n1\n\\]\n% 1\n", encoding="utf-8")
    refused = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref / "good.tex")])
    message = f"chaindyn: error: {ref / 'good.tex'}: a file, not a folder (give the folder of the documents)\n"
    assert (refused.exit_code, refused.stderr) == (2, message)
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref)])
    assert "  Mass: not a matrix of the equations (M, G_x, G_y, G_z, C, B): not checked\n" in checked.stdout


def test_diff_reference_skips_documents_of_other_chains_and_reports_every_bad_one(
    runner: CliRunner, tmp_path: Path
) -> None:
    specs, good = _good_tex(tmp_path)
    (specs / "g" / "second.yaml").write_text(GOOD.replace("name: good", "name: second"))
    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "good.tex").write_text(good)
    (ref / "other.tex").write_text("garbage\n")  # no spec of that name: not ours to judge
    checked = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref)])
    assert checked.exit_code == 0, checked.output
    assert checked.stdout.startswith(f"{ref / 'other.tex'}: skipped: no spec named 'other' in {specs}\n")
    assert f"{ref / 'good.tex'}: agrees (good, " in checked.stdout and "  M: all 4 entries equal\n" in checked.stdout
    (ref / "good.tex").write_text(_m22_plus(good, " + 1")[0])
    differs = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref)])
    assert (
        differs.exit_code == 1 and "  M: 1 of 4 entries differ\n" in differs.stdout and "M(2,2): ours" in differs.stdout
    )
    (ref / "good.tex").write_text(_m22_plus(good, " + 1/0")[0])
    (ref / "second.tex").write_text("garbage\n")
    both = runner.invoke(main, ["diff", "--specs", str(specs), "--reference", str(ref)])
    assert both.exit_code == 2 and both.stdout == ""
    assert [line.removeprefix("chaindyn: error: ").split(": ")[0] for line in both.stderr.splitlines()] == [
        str(ref / "good.tex"),
        str(ref / "second.tex"),
    ]


def test_output_that_cannot_be_written_is_one_line_not_a_traceback(tmp_path: Path) -> None:
    """A full disk behind stdout (import's spec, family's list) and a terminal that cannot show the type
    symbols: one line and exit 2, or the symbols escaped, never a traceback (a real process: the streams are
    the process's own)."""
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    for arguments in (["family", "--links", "2"], ["--help"], ["--version"], ["derive", "--help"]):
        with open("/dev/full", "w") as full:
            run = subprocess.run(
                [sys.executable, "-m", "chaindyn", *arguments],
                stdout=full,
                stderr=subprocess.PIPE,
                text=True,
                env=env,
            )
        expected = (2, "chaindyn: error: cannot write the output: No space left on device\n")
        assert (run.returncode, run.stderr) == expected, arguments
    spec = REPO / "specs" / "twolink" / "dneperp2.yaml"
    with open("/dev/full", "w") as full:  # the summary after the files: the line says they were written
        run = subprocess.run(
            [sys.executable, "-m", "chaindyn", "derive", str(spec), "--format", "md", "--out", str(tmp_path / "o")],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
    message = "chaindyn: error: cannot write the output: No space left on device (the files were written completely)\n"
    assert (run.returncode, run.stderr) == (2, message) and (tmp_path / "o" / "dneperp2.md").is_file()
    latin = subprocess.run(
        [sys.executable, "-m", "chaindyn", "derive", str(spec), "--format", "json", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        env={**env, "PYTHONIOENCODING": "latin-1"},
    )
    assert latin.returncode == 0, latin.stderr
    assert latin.stdout.startswith("dneperp2: \\u22a5  2 links")


def test_a_reader_that_leaves_ends_the_output_quietly() -> None:
    """`chaindyn family --links 6 | head -1`: the reader has what it wanted; the rest is dropped with no error
    line and exit 141, as for a program SIGPIPE ends (a real process and a real pipe; the list, 180 kB, is
    more than a pipe holds, so the writer is still writing when the reader leaves)."""
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    command = [sys.executable, "-m", "chaindyn", "family", "--links", "6"]
    producer = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    assert producer.stdout is not None and producer.stderr is not None
    first = producer.stdout.readline()
    producer.stdout.close()  # what head does after its line
    error = producer.stderr.read()
    assert producer.wait() == 141 and first and error == b""


@pytest.mark.parametrize("value", ["-1", "253402300800"])
def test_source_date_epoch_outside_four_digit_years_is_refused(
    value: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """-1 stamped 31-Dec-1969; 253402300800 gave a year 10000 that no header reads, in a message naming
    neither the variable nor a file."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", value)
    spec = REPO / "specs" / "twolink" / "dnepar2.yaml"
    result = CliRunner().invoke(main, ["derive", str(spec), "--format", "json", "--out", str(tmp_path / "o")])
    message = f"SOURCE_DATE_EPOCH={value!r} is outside 0 .. 253402300799 (1970 to the end of 9999, UTC)"
    assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {message}\n")
    assert not (tmp_path / "o").exists()


def test_chaindyn_alone_shows_the_help_not_an_error_line(runner: CliRunner) -> None:
    result = runner.invoke(main, [], prog_name="chaindyn")
    assert result.exit_code == 2
    assert result.stderr.startswith("Usage: chaindyn [OPTIONS] COMMAND [ARGS]...\n")
    assert "chaindyn: error" not in result.stderr and "(see chaindyn --help)" not in result.stderr
    assert "  regenerate  " in result.stderr


def test_diff_counts_a_file_that_is_not_utf8_as_changed(runner: CliRunner, tmp_path: Path) -> None:
    """A document overwritten with bytes that are not text is a difference regenerate mends, not an error."""
    out = tmp_path / "out"
    specs = tmp_path / "specs" / "twolink"
    specs.mkdir(parents=True)
    shutil.copy(REPO / "specs" / "twolink" / "dnepar2.yaml", specs)
    assert runner.invoke(main, ["regenerate", "--specs", str(tmp_path / "specs"), "--out", str(out)]).exit_code == 0
    (out / "twolink" / "dnepar2.md").write_bytes(b"\xff\xfe garbage")
    result = runner.invoke(main, ["diff", "--specs", str(tmp_path / "specs"), "--out", str(out)])
    assert result.exit_code == 1, result.output
    changed = f"{out / 'twolink' / 'dnepar2.md'}: changed: not UTF-8 text (invalid start byte at byte 0)\n"
    assert changed in result.stdout


def test_every_file_of_the_committed_set_carries_chaindyns_mark() -> None:
    """--prune removes only marked files: a file of the set without the mark would be left behind for ever."""
    from chaindyn_cli import writer

    files = [p for p in (REPO / "output").rglob("*") if p.is_file() and p.suffix in writer.SET_SUFFIXES]
    assert len(files) == 3606
    assert [p for p in files if not writer.written_by_chaindyn(p)] == []
    assert [p for p in files if not writer._in_a_set_folder(p)] == []  # beside its folder's master or index


NOT_REGULAR = "not a regular file or a pipe (a device or a socket)"
CANNOT_WRITE = "cannot write: it is not a regular file (a FIFO, a device or a socket)"

DEVICE_CASES = [
    ("spec-device", ["derive", "{zero}.yaml"], "{zero}.yaml: cannot read spec file: " + NOT_REGULAR),
    ("urdf-device", ["reduce", "{zero}.urdf"], "{zero}.urdf: cannot read: " + NOT_REGULAR),
    ("samples-device", ["identify", "{spec}", "{zero}.csv"], "{zero}.csv: cannot read data file: " + NOT_REGULAR),
    (
        "equations-device",
        ["reduce", "{spec}", "--equations", "{zero}.tex"],
        "{zero}.tex: cannot read the document: " + NOT_REGULAR,
    ),
    ("out-device", ["export", "{spec}", "--urdf", "-o", "{zero}.urdf"], "{zero}.urdf: " + CANNOT_WRITE),
    ("out-fifo", ["import", "{urdf}", "-o", "{fifo}.yaml"], "{fifo}.yaml: " + CANNOT_WRITE),
]


@pytest.mark.parametrize(("case", "args", "message"), DEVICE_CASES, ids=[c[0] for c in DEVICE_CASES])
def test_a_device_is_named_not_read_for_ever(
    runner: CliRunner, tmp_path: Path, case: str, args: list[str], message: str
) -> None:
    """/dev/zero would fill the memory: each input and each -o onto a device (or a FIFO, which a rename
    would replace) is refused in one line, exit 2, and the device is left as it was."""
    spec = tmp_path / "a.yaml"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    urdf = tmp_path / "a.urdf"
    assert runner.invoke(main, ["export", str(spec), "--urdf", "-o", str(urdf)]).exit_code == 0
    fifo, zero = tmp_path / "fifo", tmp_path / "zero"
    for suffix in (".yaml", ".urdf", ".csv", ".tex"):
        os.mkfifo(f"{fifo}{suffix}")
        os.symlink("/dev/zero", f"{zero}{suffix}")
    names = {"fifo": str(fifo), "zero": str(zero), "spec": str(spec), "urdf": str(urdf)}
    result = runner.invoke(main, [a.format(**names) for a in args])
    assert (result.exit_code, result.stderr) == (2, f"chaindyn: error: {message.format(**names)}\n"), case
    assert os.path.realpath(f"{zero}.urdf") == "/dev/zero" and Path("/dev/zero").is_char_device()


@pytest.mark.parametrize("command", ["derive", "regenerate"])
@pytest.mark.parametrize("to", ["dangling", "chaindyns"])
def test_an_output_path_that_is_a_symbolic_link_is_refused_and_kept(
    runner: CliRunner, tmp_path: Path, command: str, to: str
) -> None:
    """A chain's output path that is a symbolic link, dangling or to a file chaindyn wrote elsewhere, was
    replaced by a regular file without a word (--force or not): refused in one line, exit 2, nothing written,
    the link as it was."""
    group = tmp_path / "specs" / "g"
    group.mkdir(parents=True)
    spec = group / "a.yaml"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    assert runner.invoke(main, ["derive", str(spec), "--out", str(tmp_path / "elsewhere"), "-q"]).exit_code == 0
    target = str(tmp_path / ("gone.md" if to == "dangling" else "elsewhere/a.md"))
    out = tmp_path / "out"
    folder = out / "g" if command == "regenerate" else out
    folder.mkdir(parents=True)
    (folder / "a.md").symlink_to(target)
    args = ["--specs", str(tmp_path / "specs"), "--no-cache"] if command == "regenerate" else [str(spec)]

    def tree() -> dict[Path, str | bytes | None]:
        return {
            path: os.readlink(path) if path.is_symlink() else None if path.is_dir() else path.read_bytes()
            for path in tmp_path.rglob("*")
        }

    before = tree()
    for force in ([], ["--force"]):
        result = runner.invoke(main, [command, *args, "--out", str(out), *force, "-q"])
        assert (result.exit_code, result.stderr) == (
            2,
            f"chaindyn: error: {folder / 'a.md'}: cannot write: it is a symbolic link, not a regular file\n",
        ), force
        assert tree() == before


def test_a_pipe_is_read_like_a_file(tmp_path: Path) -> None:
    """`chaindyn import <(xacro arm.xacro)` and `derive <(...)`: a pipe with a writer is read to its end, as
    a file is (a real shell and real pipes; an endless one, <(yes), stops at the size limit)."""
    import subprocess

    spec = tmp_path / "a.yaml"
    spec.write_text(TWO_LINKS.format(name="a"), encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    chaindyn = f"{sys.executable} -m chaindyn"
    script = (
        f"{chaindyn} derive <(cat {spec}) --format md --out {tmp_path / 'o'} -q"
        f" && {chaindyn} export {spec} --urdf -o {tmp_path / 'a.urdf'}"
        f" && {chaindyn} import <(cat {tmp_path / 'a.urdf'}) -o {tmp_path / 'b.yaml'}"
    )
    run = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "o" / "a.md").is_file() and (tmp_path / "b.yaml").is_file()
    endless = subprocess.run(
        ["bash", "-c", f"{chaindyn} derive <(yes) --format md"], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert (
        endless.returncode == 2 and "cannot read spec file: larger than 1 MiB (a spec is a few lines)" in endless.stderr
    )


@pytest.mark.parametrize(
    ("written", "shown"),
    [
        pytest.param("\x1b]0;PWNED\x07 ⊥ ∥", "\\x1b]0;PWNED\\x07 ⊥ ∥", id="terminal-title-escape"),
        pytest.param("\x00\x00", "\\x00\\x00", id="nul"),
        pytest.param("tab\there, del\x7f, csi\x9b2J", "tab\\there, del\\x7f, csi\\x9b2J", id="tab-del-c1"),
    ],
)
def test_diff_escapes_the_control_characters_of_the_files_it_quotes(
    runner: CliRunner, tmp_path: Path, written: str, shown: str
) -> None:
    """diff quotes changed lines of the files on disk: a control character in one (an OSC sequence retitling
    the terminal, NULs) reached the terminal raw. Escaped as the spec's messages escape (repr); Unicode as it is."""
    args, out = _set_of_one(runner, tmp_path, "twolink", "dnepar2")
    md = out / "twolink" / "dnepar2.md"
    md.write_text(md.read_text(encoding="utf-8") + written + "\n", encoding="utf-8")
    result = runner.invoke(main, ["diff", *args, "--no-cache"])
    assert result.exit_code == 1, result.output
    assert f"\n    -{shown}\n" in result.output
    assert not any((ord(c) < 0x20 and c != "\n") or 0x7F <= ord(c) <= 0x9F for c in result.output)


# -- list options given more than once ----------------------------------------------------------------------
FOUR = "name: four\nlinks: [{}, {relation: par}, {relation: perp}, {relation: par}]\n"
#: (command and the options before the list, the option, its pieces): a list option given twice is the list
#: of both, as the comma-separated option is, never its last occurrence alone.
REPEATED_LISTS = [
    (["reduce", "{spec}"], "--lock", ["3=30", "4"]),
    (["reduce", "{spec}"], "--massless", ["4", "3"]),
    (["reduce", "{spec}", "--lock", "4"], "--massless", ["3", "2"]),
    (["derive", "{spec}", "--out", "{out}"], "--format", ["json", "py"]),
    (
        ["identify", "{spec}", "{data}", "--value", "L_1=0.5", "--value", "L_2=0.4"],
        "--friction",
        ["viscous", "coulomb"],
    ),
]


def _planar_samples(tmp_path: Path) -> Path:
    """Samples of the planar three-link chain, moving every joint (torques of any numbers: only the list of
    friction terms estimated is compared)."""
    import numpy as np

    rng = np.random.default_rng(0)
    rows = rng.uniform(-1, 1, (40, 12))
    header = ",".join(f"{p}{i}" for p in ("q", "qd", "qdd", "tau") for i in (1, 2, 3))
    path = tmp_path / "samples.csv"
    path.write_text(header + "\n" + "".join(",".join(map(repr, row.tolist())) + "\n" for row in rows))
    return path


@pytest.mark.parametrize(("command", "option", "pieces"), REPEATED_LISTS)
def test_a_list_option_given_twice_is_one_list(
    tmp_path: Path, command: list[str], option: str, pieces: list[str]
) -> None:
    spec = tmp_path / "four.yaml"
    spec.write_text(FOUR)
    data = _planar_samples(tmp_path) if command[0] == "identify" else None
    spec = SPECS / "threelink" / "dneplanar3.yaml" if command[0] == "identify" else spec

    def run(name: str, options: list[str]) -> tuple[int, str, list[str]]:
        out = tmp_path / name
        args = [a.format(spec=spec, out=out, data=data) for a in command] + options
        result = CliRunner().invoke(main, args)
        written = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
        return result.exit_code, result.output.replace(str(out), "OUT"), written

    repeated = run("repeated", [part for piece in pieces for part in (option, piece)])
    joined = run("joined", [option, ",".join(pieces)])
    assert repeated == joined
    assert repeated[0] in (0, 1), repeated[1]
    assert repeated != run("last", [option, pieces[-1]])  # the last alone is something else


@pytest.mark.parametrize(("name", "stem"), [("arm", "arm"), ("my-arm.v2", "my_arm_v2"), ("3arm", "chain_3arm")])
def test_derive_removes_the_octave_routines_an_earlier_run_wrote_and_this_one_does_not(
    tmp_path: Path, name: str, stem: str
) -> None:
    """Cut to one link, a chain has no B: arm_B.m of the two-link run would still run, with its numbers. The
    user's own .m files beside them stay. The files are named by the chain's identifier (my_arm_v2_B.m for
    my-arm.v2), which the removal looked for under the spec's name and missed."""
    spec, out = tmp_path / "arm.yaml", tmp_path / "out"
    spec.write_text(f"name: {name}\nlinks: [{{}}, {{relation: par}}]\n")
    assert CliRunner().invoke(main, ["derive", str(spec), "--out", str(out), "--format", "m"]).exit_code == 0
    assert (out / f"{stem}_B.m").is_file() and (out / f"{stem}_B_many.m").is_file()
    mine = {
        f"{stem}_B_mine.m": f"% {name}: my copy\n",
        f"{stem}_notes.m": "% notes\n",
        "other_B.m": (out / f"{stem}_B.m").read_text(),
    }
    for file, text in mine.items():
        (out / file).write_text(text)
    spec.write_text(f"name: {name}\nlinks: [{{}}]\n")
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(out), "--format", "m"])
    assert result.exit_code == 0, result.output
    removed = f"removed {stem}_B.m, {stem}_B_many.m: Octave routines of an earlier run that this one does not write"
    assert removed in result.output, result.output
    left = {p.name for p in out.iterdir()}
    assert not {f"{stem}_B.m", f"{stem}_B_many.m"} & left
    assert set(mine) <= left and f"{stem}_mass_matrix.m" in left


def test_derive_leaves_the_octave_routines_of_a_chain_named_like_a_routine_of_another(tmp_path: Path) -> None:
    """arm_base_regressor.m is chain arm_base's regressor as well as arm's base_regressor, which a six-link
    arm's code alone lacks: removing it as arm's left over deleted arm_base's."""
    out = tmp_path / "out"
    for name, links in (("arm_base", 2), ("arm", 6)):
        spec = tmp_path / f"{name}.yaml"
        spec.write_text(f"name: {name}\nlinks: [{{}}{', {relation: par}' * (links - 1)}]\n")
        result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(out), "--format", "m"])
        assert result.exit_code == 0, result.output
        assert "removed" not in result.output
    assert (out / "arm_base_regressor.m").read_text().startswith("% arm_base:")
    assert not (out / "arm_base_parameters.m").exists()  # arm's own, which code alone past 5 links lacks


#: A two-link URDF whose first joint has no <limit>: import warns of it (urdfdom refuses such a file).
_WARNED_URDF = (
    '<robot name="r">\n'
    + "".join(
        f'<link name="{link}"><inertial><mass value="1"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
        for link in ("base", "a", "b")
    )
    + '<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>\n'
    '<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>'
    '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>\n'
    "</robot>\n"
)

#: (command line with {dir} for the temporary folder, the files it writes, a warning it gives or "")
_QUIET_CASES = [
    (["import", "{dir}/r.urdf", "-o", "{dir}/out/r.yaml"], ["r.yaml"], "joint 'j1': a revolute joint without <limit>"),
    (["family", "--links", "2", "--out", "{dir}/out"], ["dnepar2.yaml", "dneperp2.yaml", "dneperz2.yaml"], ""),
    (["derive", "{dir}/good.yaml", "--out", "{dir}/out", "--format", "md"], ["good.md", "good.svg"], ""),
]


@pytest.mark.parametrize(("args", "written", "warning"), _QUIET_CASES, ids=lambda case: str(case)[:20])
def test_quiet_prints_no_summary_writes_the_same_files_and_still_warns(
    tmp_path: Path, args: list[str], written: list[str], warning: str
) -> None:
    """-q/--quiet means what derive's does in every command that reports what it wrote: no summary or notes,
    the same files, warnings (and errors) still on stderr."""
    (tmp_path / "r.urdf").write_text(_WARNED_URDF)
    (tmp_path / "good.yaml").write_text(GOOD)
    runs = []
    for quiet in ([], ["-q"], ["--quiet"]):
        shutil.rmtree(tmp_path / "out", ignore_errors=True)
        result = CliRunner().invoke(main, [arg.format(dir=tmp_path) for arg in args] + quiet)
        assert result.exit_code == 0, result.output
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == written
        runs.append(result)
    loud, *quiet_runs = runs
    assert loud.output.strip()
    warned = [line for line in loud.stderr.splitlines() if line.startswith("chaindyn: warning: ")]
    assert bool(warned) == bool(warning) and all(warning in line for line in warned)
    for quiet_run in quiet_runs:
        assert quiet_run.stdout == "" and quiet_run.stderr.splitlines() == warned


def test_quiet_family_without_out_lists_the_chains_alone(runner: CliRunner) -> None:
    """The list is what `family` without --out is for; -q leaves out the count under it."""
    loud, quiet = (runner.invoke(main, ["family", "--links", "2", *q]) for q in ([], ["-q"]))
    assert loud.exit_code == quiet.exit_code == 0
    listed = ["dnepar2  parents 0 1", "dneperp2  parents 0 1", "dneperz2  parents 0 1"]
    assert quiet.stdout.splitlines() == listed
    assert loud.stdout.splitlines() == [*listed, "3 chains of 2 links: 3 unbranched, 0 branched"]


#: `-` as an input argument: (command line, {dir} the temporary folder; standard input; exit code; the whole
#: of stderr, or a line of stdout or stderr it must hold, or ""). The folder `out` is written only on success.
_SPEC = (SPECS / "twolink" / "dnepar2.yaml").read_text()
_EXPORTED = ["--set", "L_1=0.5", "--set", "Lcog1=0.25", "--set", "m_1=2", "--set", "Lcog2=0.2", "--set", "m_2=1"]
_STDIN_CASES = [
    (["derive", "-", "--out", "{dir}/out", "--format", "md"], GOOD, 0, "  wrote good.md, good.svg in {dir}/out"),
    (["derive", "{dir}/spec.yaml", "-", "--out", "{dir}/out", "--format", "md"], GOOD, 0, "  wrote good.md, good.svg"),
    (
        ["derive", "-", "--out", "{dir}/out"],
        "name: a\nlinks: [{}, {relation: bogus}]\n",
        2,
        "chaindyn: error: <stdin>:2:24: links[2].relation: must be one of par, perp, perpz, got 'bogus'\n",
    ),
    (
        ["derive", "-", "--out", "{dir}/out", "--format", "py"],
        "links: [{}]\nname: numpy\n",
        2,
        "chaindyn: error: <stdin>:2:7: name: 'numpy' cannot name the chain's code: numpy.py would import itself for"
        " the numpy its code needs; choose another name\n",
    ),
    (
        ["derive", "-", "--out", "{dir}/out"],
        "",
        2,
        "chaindyn: error: <stdin>: cannot read spec file: standard input is empty (pipe the file into it)\n",
    ),
    (
        ["derive", "-", "--out", "{dir}/out"],
        "#" * (1 << 20) + "\n",
        2,
        "chaindyn: error: <stdin>: cannot read spec file: larger than 1 MiB (a spec is a few lines)\n",
    ),
    (
        ["derive", "-", "-", "--out", "{dir}/out"],
        GOOD,
        2,
        "chaindyn: error: Invalid value for 'SPEC...': '-' (standard input) is given again; it can be read once"
        " (see main derive --help)\n",
    ),
    (
        ["derive", "-", "{dir}/spec.yaml", "--out", "{dir}/out"],
        GOOD.replace("name: good", "name: other"),
        2,
        "chaindyn: error: {dir}/spec.yaml:1:7: name: 'other' is already the name of <stdin>; names must be unique"
        " (they are output file stems)\n",
    ),
    (["derive", "./-", "--out", "{dir}/out", "--format", "md"], "", 0, "dash: "),  # the file named `-`, not stdin
    (["export", "-", "--urdf", *_EXPORTED], _SPEC, 0, '<robot name="dnepar2">'),
    (["export", "-", "--urdf", "-o", "{dir}/out/r.urdf", *_EXPORTED], _SPEC, 0, '<robot name="dnepar2">'),
    (
        ["identify", "-", "-"],
        _SPEC,
        2,
        "chaindyn: error: Invalid value for 'DATA.csv': '-' (standard input) is given for SPEC too; it can be read"
        " once (see main identify --help)\n",
    ),
    (
        ["identify", "{dir}/spec.yaml", "-", "--value", "L_1=1"],
        "q1,q2\n",
        2,
        "chaindyn: error: <stdin>:1: missing columns qd1, qd2, qdd1, qdd2, tau1, tau2\n",
    ),
    (["reduce", "-"], _SPEC, 0, "<stdin>: 2 joints; locked: none; massless: none\nreduces to dnepar2 (∥"),
    (
        ["reduce", "{dir}/spec.yaml", "--equations", "-"],
        "",
        2,
        "chaindyn: error: <stdin>: cannot read the document: standard input is empty (pipe the file into it)\n",
    ),
    (
        ["import", "-", "-o", "{dir}/out/r.yaml"],
        _WARNED_URDF,
        0,
        "<stdin>: 2 joints (j1, j2); relations perpz; 0 fixed or locked joints merged; wrote {dir}/out/r.yaml",
    ),
    (["import", "-"], _WARNED_URDF, 0, "# Imported by chaindyn from standard input: joints j1, j2."),
]


@pytest.mark.parametrize(("args", "stdin", "code", "said"), _STDIN_CASES, ids=lambda case: str(case)[:30])
def test_dash_reads_standard_input_in_every_command_that_reads_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: list[str], stdin: str, code: int, said: str
) -> None:
    """`-` for a spec, URDF, model, data or equations is standard input, named <stdin> in messages like a file
    (line:col included); read once, so a second `-` is refused; `./-` is the file `-`. Output files are named
    by the spec's name:, and a run that fails writes nothing."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.yaml").write_text(GOOD.replace("name: good", "name: other"))
    (tmp_path / "-").write_text(GOOD.replace("name: good", "name: dash"))
    argv = [arg.format(dir=tmp_path) for arg in args]
    result = CliRunner().invoke(main, argv, input=stdin)
    assert result.exit_code == code, result.output
    said = said.format(dir=tmp_path)
    if said.endswith("\n"):
        assert result.stderr == said
    else:  # printed, or in the file written (its text: from stdin, not from the file `-` of the folder)
        written = "".join(p.read_text() for p in sorted((tmp_path / "out").glob("*"))) if code == 0 else ""
        assert said in result.output + written
    assert (tmp_path / "out").exists() == ("{dir}/out" in " ".join(args) and code == 0)
    assert "Traceback" not in result.output


def test_a_spec_piped_into_a_real_process_is_derived(tmp_path: Path) -> None:
    """`cat arm.yaml | chaindyn derive -` in a real process: read from the pipe (and from /dev/null: empty)."""
    import subprocess

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    command = [sys.executable, "-m", "chaindyn_cli", "derive", "-", "--out", "out", "--format", "md"]
    run = subprocess.run(command, input=GOOD, cwd=tmp_path, capture_output=True, text=True, env=env, check=False)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["good.md", "good.svg"]
    run = subprocess.run(command, stdin=subprocess.DEVNULL, cwd=tmp_path, capture_output=True, text=True, env=env)
    assert run.returncode == 2
    assert (
        run.stderr
        == "chaindyn: error: <stdin>: cannot read spec file: standard input is empty (pipe the file into it)\n"
    )
