"""Compile a master document to PDF with pdflatex (used by `chaindyn regenerate --pdf` and the tests)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from chaindyn_cli.errors import ChaindynError

OVERFULL = re.compile(r"^Overfull \\hbox .*$", re.MULTILINE)
PAGES = re.compile(r"Output written on .*? \((\d+) pages?")


@dataclass(frozen=True)
class PdfBuild:
    pdf: Path
    pages: int
    overfull: tuple[str, ...]  # the log's "Overfull \hbox" lines


def compile_pdf(master: Path, timeout: float = 300) -> PdfBuild:
    """pdflatex in the master's folder (chain files are \\input from there); the PDF lands beside it.

    SOURCE_DATE_EPOCH and FORCE_SOURCE_DATE make pdfTeX's own dates reproducible too.
    """
    executable = shutil.which("pdflatex")
    if executable is None:
        raise ChaindynError("pdflatex not found: install TeX (Debian: texlive-latex-base texlive-latex-recommended)")
    env = dict(os.environ)
    if "SOURCE_DATE_EPOCH" in env:
        env["FORCE_SOURCE_DATE"] = "1"
    command = [executable, "-interaction=nonstopmode", "-halt-on-error", master.name]
    try:
        run = subprocess.run(
            command, cwd=master.parent, capture_output=True, text=True, errors="replace", timeout=timeout, env=env
        )
    except subprocess.TimeoutExpired:
        raise ChaindynError(f"{master}: pdflatex did not finish in {timeout:.0f} s") from None
    log_path = master.with_suffix(".log")
    log = log_path.read_text(encoding="latin-1") if log_path.exists() else run.stdout
    if run.returncode != 0:
        errors = [line for line in log.splitlines() if line.startswith("!")]
        raise ChaindynError(f"{master}: pdflatex failed: {errors[0] if errors else 'see ' + str(log_path)}")
    pages = PAGES.search(log.replace("\n", ""))
    return PdfBuild(master.with_suffix(".pdf"), int(pages.group(1)) if pages else 0, tuple(OVERFULL.findall(log)))
