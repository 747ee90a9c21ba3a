"""The documents work in their tools: pdflatex compiles the masters without overfull boxes, KaTeX renders
every Markdown math block, pandoc reads every org file with its math as Math nodes.

A missing tool skips its test, except under CI (CI=true), where it fails: CI must run every check.
KaTeX comes from npm: `npm install --prefix tests` (installs into tests/node_modules, which git ignores).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path
from types import MappingProxyType

import pytest
import sympy as sp

from chaindyn_cli import ChainSpec, Derivation, load_spec
from chaindyn_cli.model import symbols
from chaindyn_cli.publish.render import render_chain, render_index, render_master

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
KATEX_SCRIPT = TESTS / "katex_check.mjs"
KATEX_PACKAGE = TESTS / "node_modules" / "katex"
GROUP_TITLES = {"twolink": "Dynamics of two link chains", "threelink": "Dynamics of three link chains"}


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def require(available: bool, reason: str) -> None:
    """Skip without the tool; under CI a missing tool is a failure."""
    if available:
        return
    if in_ci():
        pytest.fail(f"{reason} (required when CI=true)")
    pytest.skip(reason)


@pytest.mark.parametrize(("ci", "outcome"), [("true", pytest.fail.Exception), ("", pytest.skip.Exception)])
def test_missing_tool_fails_only_in_ci(monkeypatch: pytest.MonkeyPatch, ci: str, outcome: type) -> None:
    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome):
        require(False, "some tool not installed")


def groups() -> dict[str, list[Path]]:
    found: dict[str, list[Path]] = {}
    for path in sorted((REPO / "specs").glob("**/*.yaml")):
        found.setdefault(path.parent.name, []).append(path)
    return found


def huge_chain(derived: Callable[[ChainSpec], Derivation]) -> Derivation:
    """A real chain with one very long G_z entry (too wide for a line, too tall for a page) and a 3 x 15 B."""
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


@pytest.fixture(scope="module")
def documents(tmp_path_factory: pytest.TempPathFactory, derived: Callable[[ChainSpec], Derivation]) -> Path:
    """Every chain in every format, a master .tex and an index per spec folder, plus a chain with huge entries."""
    specs = groups()
    if not specs:
        pytest.skip("no spec files under specs/")
    root = tmp_path_factory.mktemp("documents")
    for group, paths in specs.items():
        folder = root / group
        folder.mkdir()
        chains = [derived(load_spec(p)) for p in paths]
        if group == "threelink":
            chains.append(huge_chain(derived))
        for d in chains:
            for fmt in ("tex", "org", "md"):
                (folder / f"{d.spec.name}.{fmt}").write_text(render_chain(d, fmt), encoding="utf-8")
        title = GROUP_TITLES.get(group, "Dynamics of link chains")
        (folder / f"{group}dynamics.tex").write_text(render_master(title, chains), encoding="utf-8")
        (folder / "README.md").write_text(render_index(chains, title=title), encoding="utf-8")
    return root


def masters(root: Path) -> list[Path]:
    return sorted(root.glob("*/*dynamics.tex"))


def test_pdflatex(documents: Path) -> None:
    require(shutil.which("pdflatex") is not None, "pdflatex not installed")
    problems: list[str] = []
    for master in masters(documents):
        run = subprocess.run(
            ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", master.name],
            cwd=master.parent,
            capture_output=True,
            text=True,
            encoding="utf-8",
            errors="replace",
            timeout=300,
        )
        log_lines = master.with_suffix(".log").read_text(encoding="utf-8", errors="replace").splitlines()
        if run.returncode != 0:
            errors = [line for line in log_lines if line.startswith("!")]
            problems.append(f"{master.name}: pdflatex exit {run.returncode}: {errors or run.stdout[-2000:]}")
        for k, line in enumerate(log_lines):
            if line.startswith(("Overfull \\hbox", "Overfull \\vbox")):
                context = " / ".join(log_lines[k + 1 : k + 3])
                problems.append(f"{master.name}: {line} :: {context[:300]}")
        assert master.with_suffix(".pdf").is_file()
        pages = re.search(r"Output written on .*\((\d+) pages?", "\n".join(log_lines))
        print(f"{master.name}: {pages.group(1) if pages else '?'} pages")
    assert not problems, "\n".join(problems)


def markdown_math(text: str) -> list[str]:
    """The bodies of the $$ ... $$ blocks ($$ on their own lines)."""
    return re.findall(r"^\$\$\n(.*?)\n\$\$$", text, flags=re.S | re.M)


def test_katex(documents: Path) -> None:
    node = shutil.which("node")
    require(node is not None, "node not installed")
    require(KATEX_PACKAGE.is_dir(), f"KaTeX not installed in {KATEX_PACKAGE.parent} (npm install --prefix tests)")
    formulas: list[str] = []
    sources: list[str] = []
    for path in sorted(documents.glob("*/*.md")):
        found = markdown_math(path.read_text(encoding="utf-8"))
        formulas += found
        sources += [path.name] * len(found)
        if path.name != "README.md":
            assert found, f"{path.name} has no $$ blocks"
            assert "\\[" not in path.read_text(encoding="utf-8"), f"{path.name} uses \\[ (GitHub wants $$)"
    run = subprocess.run(
        [node, str(KATEX_SCRIPT)],
        input=json.dumps(formulas),
        capture_output=True,
        text=True,
        encoding="utf-8",
        timeout=300,
    )
    failures = [json.loads(line) for line in run.stdout.splitlines() if line.strip()]
    report = [f"{sources[f['index']]}: {f['message']}\n    {formulas[f['index']][:200]}" for f in failures]
    assert run.returncode == 0 and not failures, "\n".join(report) or run.stderr


def _math_nodes(value: object, found: list[str]) -> list[str]:
    if isinstance(value, dict):
        if value.get("t") == "Math":
            found.append(value["c"][0]["t"])
        for item in value.values():
            _math_nodes(item, found)
    elif isinstance(value, list):
        for item in value:
            _math_nodes(item, found)
    return found


def test_pandoc_reads_org(documents: Path) -> None:
    pandoc = shutil.which("pandoc")
    require(pandoc is not None, "pandoc not installed")
    problems: list[str] = []
    for path in sorted(documents.glob("*/*.org")):
        run = subprocess.run(
            [pandoc, "-f", "org", "-t", "json", str(path)],
            capture_output=True,
            text=True,
            encoding="utf-8",
            timeout=120,
        )
        if run.returncode != 0 or run.stderr.strip():
            problems.append(f"{path.name}: pandoc exit {run.returncode}: {run.stderr.strip()}")
            continue
        document = json.loads(run.stdout)
        nodes = _math_nodes(document["blocks"], [])
        displays = path.read_text(encoding="utf-8").count("\n\\[\n")
        if nodes.count("DisplayMath") != displays or nodes.count("InlineMath") != 1:
            problems.append(f"{path.name}: {displays} \\[ displays but Math nodes {nodes}")
        if "title" not in document["meta"]:
            problems.append(f"{path.name}: no title in pandoc's metadata")
        blocks = [b for b in document["blocks"] if b.get("t") == "CodeBlock"]
        if not blocks or any("matlab" not in b["c"][0][1] for b in blocks):
            problems.append(f"{path.name}: text expressions are not matlab code blocks")
    assert not problems, "\n".join(problems)
