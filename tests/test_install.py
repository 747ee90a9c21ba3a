"""The package as pip installs it (not the checkout): `python -m chaindyn` and the templates travel with it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_installed_package_runs_as_python_dash_m_chaindyn(tmp_path: Path) -> None:
    source, target = tmp_path / "source", tmp_path / "site"
    source.mkdir()
    for part in ("pyproject.toml", "README.md", "chaindyn", "chaindyn_cli", "templates"):  # build outside the checkout
        if (REPO / part).is_dir():
            shutil.copytree(REPO / part, source / part, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy(REPO / part, source / part)
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--target",
            str(target),
            str(source),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert install.returncode == 0, install.stderr
    assert (target / "chaindyn" / "__main__.py").is_file()
    spec = tmp_path / "mine.yaml"
    spec.write_text("name: mine\nlinks: [{}, {relation: perp}]\nmeta: {datetime: 01-Jan-2026 00:00:00}\n", "utf-8")
    work = tmp_path / "work"
    work.mkdir()
    env = {**os.environ, "PYTHONPATH": str(target), "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    where = subprocess.run(
        [sys.executable, "-c", "import chaindyn_cli; print(chaindyn_cli.__file__)"],
        capture_output=True,
        text=True,
        cwd=work,
        env=env,
        check=True,
    )
    assert where.stdout.strip().startswith(str(target)), where.stdout  # the installed copy, not the checkout
    run = subprocess.run(
        [sys.executable, "-m", "chaindyn", "derive", str(spec), "--out", "built", "--format", "tex,md"],
        capture_output=True,
        text=True,
        cwd=work,
        env=env,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in (work / "built").iterdir()) == ["mine.md", "mine.svg", "mine.tex"]
    assert "\\[M=" in (work / "built" / "mine.tex").read_text(encoding="utf-8")
