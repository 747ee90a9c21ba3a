"""PDFs with pdflatex: a master document in place (`chaindyn regenerate --pdf`), or one chain standalone
(`chaindyn derive SPEC --pdf`) built in a temporary folder and handed back as bytes.

The temporary folder (`$TMPDIR/chaindyn-pdf-<pid>-<random>`) holds the documents' sources; a run killed
while it builds cannot remove it, so the next build removes those whose PID no longer runs (the user's own).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import stat
import subprocess
import tempfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import dates, processes

OVERFULL = re.compile(r"^Overfull \\hbox .*$", re.MULTILINE)
PAGES = re.compile(r"Output written on .*? \((\d+) pages?")
RERUN = re.compile(r"Rerun to get|Label\(s\) may have changed|Rerun LaTeX")
MAX_RUNS = 3  # a table of contents and bookmarks settle on the second run


@dataclass(frozen=True)
class PdfBuild:
    pdf: Path
    pages: int
    overfull: tuple[str, ...]  # the log's "Overfull \hbox" lines


def _pdflatex() -> str:
    executable = shutil.which("pdflatex")
    if executable is None:
        raise ChaindynError("pdflatex not found: install TeX (Debian: texlive-latex-base texlive-latex-recommended)")
    return executable


#: A TeX error: `! ...` at a line's start, or glued to what TeX wrote before it on that line (a file's `)`,
#: a page's `]`, a line number).
TEX_ERROR = re.compile(r"(?:^|(?<=[\])\d]))!\s.*$", re.MULTILINE)


def _failure(log: str, *printed: str) -> str:
    """What stopped pdflatex: the first error of its log, or of what it printed (a fatal error such as a line
    too long for TeX's buffer reaches only its stderr), with the input line TeX gives for it (`l.142 ...`);
    else the log's last line."""
    for text in (log, *printed):
        if (error := TEX_ERROR.search(text)) is not None:
            after = text[error.end() :].splitlines()[:12]
            where = next((line.strip() for line in after if re.match(r"l\.\d+", line)), "")
            return f"{error.group(0).strip()} ({where[:60]})" if where else error.group(0).strip()
    last = [line.strip() for line in (log or "\n".join(printed)).splitlines() if line.strip()]
    return last[-1] if last else "no log"


#: A chain document's stamp: the last item of its header's file line (render's _Header.file_lines), so a
#: title or an mfilename that holds a date is not taken for it.
HEADER_STAMP = re.compile(rf"datetime=({dates.STAMP.pattern})$", re.MULTILINE)
HEADER = re.compile(r"\\begin\{verbatim\}\n(.*?)\\end\{verbatim\}", re.DOTALL)


def document_stamp(texts: Iterable[str]) -> str | None:
    """The newest stamp of the chain documents among `texts` (a chain's own PDF has one, a master's one for
    each chain it \\inputs), None when no text has a chain's header."""
    found = []
    for text in texts:
        header = HEADER.search(text)
        stamp = HEADER_STAMP.search(header.group(1)) if header is not None else None
        if stamp is not None and dates.datetime_problem(stamp.group(1)) is None:
            found.append(stamp.group(1))
    return max(found, key=dates.epoch_of, default=None)


def compile_pdf(master: Path, timeout: float = 300, name: str | None = None, stamp: str | None = None) -> PdfBuild:
    """pdflatex in the master's folder (chain files are \\input from there); the PDF lands beside it.

    Runs again while LaTeX asks for it (table of contents, bookmarks). pdfTeX's own dates (the PDF's
    CreationDate and ModDate, from which its /ID comes) are the document's `stamp`, through
    SOURCE_DATE_EPOCH and FORCE_SOURCE_DATE, so the same document gives the same bytes whenever it is built;
    without a stamp, the user's SOURCE_DATE_EPOCH, else none at all (\\pdfinfoomitdate, an empty
    \\pdftrailerid): the clock's made every build another file. `name` stands for the master in messages
    (a temporary folder's path means nothing to the user).
    """
    where = name or str(master)
    executable = _pdflatex()
    env = dict(os.environ)
    if stamp is not None:
        env["SOURCE_DATE_EPOCH"] = str(dates.epoch_of(stamp))
    source = master.name
    if env.get("SOURCE_DATE_EPOCH", "").strip():
        env["FORCE_SOURCE_DATE"] = "1"
    else:
        source = rf"\pdfinfoomitdate=1 \pdftrailerid{{}}\input{{{master.name}}}"
    command = [executable, "-interaction=nonstopmode", "-halt-on-error", f"-jobname={master.stem}", source]
    log_path = master.with_suffix(".log")
    for _ in range(MAX_RUNS):
        try:
            run = subprocess.run(
                command, cwd=master.parent, capture_output=True, text=True, errors="replace", timeout=timeout, env=env
            )
        except subprocess.TimeoutExpired:
            raise ChaindynError(f"{where}: pdflatex did not finish in {timeout:.0f} s") from None
        # UTF-8: pdflatex writes a title's characters as the bytes it read (latin-1 made ∥ read "â¥")
        log = log_path.read_text(encoding="utf-8", errors="replace") if log_path.exists() else run.stdout
        if run.returncode != 0:
            raise ChaindynError(f"{where}: pdflatex failed: {_failure(log, run.stderr, run.stdout)}")
        if not RERUN.search(log):
            break
    pages = PAGES.search(log.replace("\n", ""))
    return PdfBuild(master.with_suffix(".pdf"), int(pages.group(1)) if pages else 0, tuple(OVERFULL.findall(log)))


@dataclass(frozen=True)
class BuiltPdf:
    data: bytes
    pages: int
    overfull: tuple[str, ...]  # the log's "Overfull \hbox" lines: text wider than the page


#: The build folder's prefix; what follows is the PID of the process that made it and mkdtemp's random part.
FOLDER_PREFIX = "chaindyn-pdf-"
_FOLDER = re.compile(rf"{re.escape(FOLDER_PREFIX)}(?P<pid>\d+)-[A-Za-z0-9_]+")


def sweep_build_folders(where: str | None = None) -> None:
    """Remove the build folders in `where` (default: the temporary folder) that killed runs left: the user's
    own (not a link), named by a PID that no longer runs. A live run's, even another of this user's, stays."""
    base = where if where is not None else tempfile.gettempdir()
    with contextlib.suppress(OSError), os.scandir(base) as entries:
        for entry in entries:
            match = _FOLDER.fullmatch(entry.name)
            if match is None or processes.alive(int(match.group("pid"))):
                continue
            with contextlib.suppress(OSError):
                info = entry.stat(follow_symlinks=False)
                if stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid():
                    shutil.rmtree(entry.path)


def build_pdf(files: Mapping[str, str], main: str, timeout: float = 300, name: str | None = None) -> BuiltPdf:
    """The PDF of `main` among `files` (name -> LaTeX), compiled in a temporary folder that is removed (and,
    where a killed run could not, by the next build: sweep_build_folders); `name` says in messages what is
    built (default: `main`). The PDF's dates are its chains' newest stamp (document_stamp): the same files
    give the same bytes."""
    sweep_build_folders()
    with tempfile.TemporaryDirectory(prefix=f"{FOLDER_PREFIX}{os.getpid()}-") as folder:
        for file_name, text in files.items():
            (Path(folder) / file_name).write_text(text, encoding="utf-8")
        stamp = document_stamp(files.values())
        build = compile_pdf(Path(folder) / main, timeout=timeout, name=name or main, stamp=stamp)
        return BuiltPdf(build.pdf.read_bytes(), build.pages, build.overfull)
