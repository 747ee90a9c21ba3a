"""Specs -> the document set, in memory: {relative path: text}. The CLI writes or diffs the result.

Chains are derived in worker processes and remembered in a verified cache (cache.py) keyed by the spec, the
engine's and templates' sources and the versions of the libraries that shape the output, so an unchanged
chain is never derived twice. A run with everything in the cache imports neither sympy nor the renderers.

Dates: each chain is stamped with its spec's meta.datetime, else SOURCE_DATE_EPOCH, else the time the run
started (one stamp for the whole run). A clock stamp never makes a file differ: `settle_stamps` keeps the
file already on disk when only its stamp would change, so regenerating twice is byte-identical.

Interrupts: workers ignore SIGINT and die with the parent (PR_SET_PDEATHSIG on Linux, and they watch their
parent everywhere); on Ctrl-C the parent kills them at once and nothing has been written yet.
"""

from __future__ import annotations

import calendar
import contextlib
import functools
import hashlib
import importlib.util
import os
import re
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from chaindyn_cli.cache import Cache, derivation_data, derivation_from
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.export import CODE_FORMATS, CODE_SUFFIXES, code_file_names, code_symbols
from chaindyn_cli.model import budget, dates
from chaindyn_cli.model.code_names import code_name_problem
from chaindyn_cli.model.inputs import read_bytes
from chaindyn_cli.model.spec import ChainSpec, at_name, find_specs, load_specs, master_name

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.engine.regressor import Identification

FORMATS: tuple[str, ...] = ("tex", "org", "md", "json", *CODE_FORMATS)
DOCUMENT_FORMATS: tuple[str, ...] = ("tex", "org", "md")
#: What `regenerate` writes (and `diff` checks): the documents, and every chain's code in <group>/code/.
REGENERATE_FORMATS: tuple[str, ...] = (*DOCUMENT_FORMATS, *CODE_FORMATS)
#: When only code is asked for, chains up to this many links still get the closed form (which adds the B and
#: C routines); longer ones get code from the recursions alone (the closed form grows about 4x per link).
CLOSED_FORM_MAX_LINKS = 5
PACKAGE_DIR = Path(__file__).resolve().parent
#: Libraries whose version changes what the renderers print.
OUTPUT_LIBRARIES: tuple[str, ...] = ("sympy", "jinja2", "pylatexenc")
#: Share of a chain's time each stage takes (measured on a 5-link chain with inertia, every format), for the bar.
STAGE_SHARES: dict[str, float] = {
    "M": 0.03,
    "compaction": 0.44,
    "C and B": 0.18,
    "regressor": 0.1,
    "rendering": 0.2,
    "code": 0.05,
}

_NUMBER_WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight"}

Progress = Callable[[int, str], None]  # (job index, stage that begins; "done" when the chain is finished)


@dataclass(frozen=True)
class ChainJob:
    """One chain to publish: where its spec is, which group (sub-folder) its files go to."""

    spec: ChainSpec
    spec_path: Path
    group: str


class ChainOutput:
    """One chain's files (name -> text, stamped `stamp`), its parameter order (p of the generated code) and
    its derivation (None: code only, generated without the closed form), read from the cache only if asked."""

    def __init__(
        self,
        spec: ChainSpec,
        files: dict[str, str],
        stamp: str,
        derivation: Derivation | None = None,
        data: Mapping[str, Any] | None = None,
        parameters: tuple[str, ...] = (),
    ) -> None:
        self.spec = spec
        self.files = files
        self.stamp = stamp
        self.parameters = parameters
        self._derivation = derivation
        self._data = data

    @property
    def derivation(self) -> Derivation | None:
        if self._derivation is None and self._data is not None:
            self._derivation = derivation_from(self._data, self.spec)
        return self._derivation

    def restamped(self, stamp: str) -> ChainOutput:
        """The same files with another stamp (a cached chain in a run with a different date).

        The stamp is a header field the templates print verbatim, so replacing its text is exact (a title
        that contained the very same date, to the second, would change with it).
        """
        if stamp == self.stamp:
            return self
        files = {name: text.replace(self.stamp, stamp) for name, text in self.files.items()}
        return ChainOutput(self.spec, files, stamp, self._derivation, self._data, self.parameters)


def parse_formats(text: str) -> tuple[str, ...]:
    """--format: comma-separated, any case (TEX, Json), in the order given, without repeats."""
    formats = tuple(dict.fromkeys(f.strip().lower() for f in text.split(",") if f.strip()))
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats:
        raise ChaindynError(f"--format: unknown format {', '.join(unknown) or '(none)'}; allowed: {', '.join(FORMATS)}")
    return formats


# -- dates ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stamps:
    """The run's dates: the clock's (one for the run) and each chain's."""

    clock: str
    epoch: str | None

    @classmethod
    def now(cls) -> Stamps:
        """Checks SOURCE_DATE_EPOCH before any work is done."""
        return cls(dates.now(), dates.source_date_epoch())

    def of(self, spec: ChainSpec) -> str:
        return spec.meta.datetime or self.epoch or self.clock


def settle_stamps(files: Mapping[str, str | bytes], folder: Path, stamps: Stamps) -> dict[str, str | bytes]:
    """The files to write: where a file carries this run's clock stamp and the file on disk differs only in
    its stamps, the file on disk (so a clock stamp never changes a file by itself). Dates given by the spec
    or SOURCE_DATE_EPOCH are kept as given."""
    settled = dict(files)
    for relative, text in files.items():
        if not isinstance(text, str) or stamps.clock not in text:  # bytes (a PDF) are what they are
            continue
        try:
            existing = read_bytes(folder / relative, 4 * len(text) + 4096, pipes=False).decode("utf-8")
        except (OSError, UnicodeDecodeError):  # missing, no regular file, or far from this text: no stamp kept
            continue
        if existing != text and dates.restamped(existing, text, stamps.clock):
            settled[relative] = existing
    return settled


def settled_stamp(
    spec: ChainSpec,
    files: Mapping[str, str | bytes],
    settled: Mapping[str, str | bytes],
    stamps: Stamps,
    group: str = ".",
) -> str:
    """The stamp the chain's documents carry once settled (settle_stamps): this run's, or, where a clock stamp
    gave way to an unchanged file's, that file's own; what its PDF is then stamped with, so that a PDF of an
    unchanged chain is the same file too (derive --pdf rewrote it on every run of a spec without a date).
    `group`: the chain's folder within `files` (regenerate's document set)."""
    stamp = stamps.of(spec)
    if stamp != stamps.clock:
        return stamp
    for name in document_names(spec, DOCUMENT_FORMATS):
        fresh, kept = files.get(_join(group, name)), settled.get(_join(group, name))
        if isinstance(fresh, str) and isinstance(kept, str) and kept != fresh:
            found = dates.STAMP.match(kept, fresh.index(stamp))  # restamped: the same text up to the stamp
            if found is not None:
                return found.group(0)
    return stamp


def share_stamp(
    spec: ChainSpec,
    files: Mapping[str, str | bytes],
    settled: dict[str, str | bytes],
    stamps: Stamps,
    stamp: str,
    group: str = ".",
) -> None:
    """Give the chain's documents that are written afresh with this run's clock stamp (new ones, beside files
    that kept theirs) the chain's settled `stamp`: the one an unchanged document or its PDF on disk keeps. The
    files written together then bear one stamp (a new .tex beside a kept PDF had the clock's, the PDF the
    earlier run's), and the next run keeps them all. Replacing the stamp's text is exact, as in
    ChainOutput.restamped. `group`: as in settled_stamp."""
    if stamps.of(spec) != stamps.clock or stamp == stamps.clock:
        return
    for name in (_join(group, name) for name in document_names(spec, DOCUMENT_FORMATS)):
        fresh = files.get(name)
        if isinstance(fresh, str) and settled.get(name) == fresh and stamps.clock in fresh:
            settled[name] = fresh.replace(stamps.clock, stamp)


def share_chain_stamps(
    jobs: Sequence[ChainJob], files: Mapping[str, str | bytes], settled: dict[str, str | bytes], stamps: Stamps
) -> None:
    """share_stamp for every chain of a document set: a deleted document of an unchanged chain comes back with
    the stamp its other documents kept, not this run's clock (regenerate restored it with two stamps in the set,
    and diff against the first run's commit showed it changed)."""
    for job in jobs:
        stamp = settled_stamp(job.spec, files, settled, stamps, job.group)
        share_stamp(job.spec, files, settled, stamps, stamp, job.group)


#: The creation date pdfTeX writes from SOURCE_DATE_EPOCH (compile_pdf sets it from the PDF's stamp), in UTC.
_PDF_CREATED = re.compile(rb"/CreationDate \(D:(\d{4})(\d{2})(\d{2})(\d{2})(\d{2})(\d{2})Z\)")

#: The largest PDF read back for its stamp (a chain's is a few hundred kB).
_PDF_READ_LIMIT = 64 * 2**20


def earlier_pdf(path: Path) -> tuple[str, bytes] | None:
    """The PDF an earlier run wrote at `path` and the stamp it was built with (its CreationDate), if any: a
    PDF whose documents are not written (derive --format json --pdf) keeps no stamp in a document, so its
    stamp is only known from the PDF itself (a clock stamp made every such run another PDF)."""
    try:
        data = read_bytes(path, _PDF_READ_LIMIT, pipes=False)
    except OSError:  # missing, no regular file, too large: built afresh
        return None
    found = _PDF_CREATED.search(data)
    if found is None:
        return None
    year, month, day, hour, minute, second = (int(part) for part in found.groups())
    epoch = calendar.timegm((year, month, day, hour, minute, second, 0, 0, 0))
    return dates.format_epoch(epoch), data


# -- building one chain -----------------------------------------------------------------------------
def document_names(spec: ChainSpec, formats: Sequence[str]) -> list[str]:
    """The chain's document files for these formats; the .md and .org link a drawing, <name>.svg, which comes
    with them."""
    names = [f"{spec.name}.{fmt}" for fmt in formats if fmt not in CODE_FORMATS]
    return names + ([f"{spec.name}.svg"] if "md" in formats or "org" in formats else [])


def render_chain_files(
    derivation: Derivation,
    formats: Sequence[str],
    stamp: str | None = None,
    identification: Identification | None = None,
) -> dict[str, str]:
    """The chain's file of each document format, and its drawing (see document_names). `identification`: the
    regressor's part of the derivation, where the caller has derived it."""
    from chaindyn_cli.publish import json_doc, render

    name = derivation.spec.name

    def one(fmt: str) -> str:
        if fmt == "json":
            return json_doc.chain_json(derivation)
        return render.render_chain(derivation, fmt, stamp, identification)

    with budget.keeping_heap():  # the derivation outlives the rendering: not walked by the collector again
        files = {f"{name}.{fmt}": one(fmt) for fmt in formats}
        if "md" in formats or "org" in formats:
            files[f"{name}.svg"] = render.render_drawing(derivation)
    return files


def needs_closed_form(spec: ChainSpec, formats: Sequence[str]) -> bool:
    """Documents need the closed form; code alone gets it only for chains short enough for it to pay."""
    return any(f not in CODE_FORMATS for f in formats) or spec.numlinks <= CLOSED_FORM_MAX_LINKS


def estimate_seconds(spec: ChainSpec, formats: Sequence[str]) -> float:
    """budget's estimate of the closed form, or of code from the recursions alone (a second at 12 links,
    minutes at 100: a long chain is announced either way)."""
    if needs_closed_form(spec, formats):
        return budget.estimate_seconds(spec)
    return budget.code_only_seconds(spec.numlinks)


def derive(spec: ChainSpec, progress: Callable[[str], None] | None = None) -> Derivation:
    """The engine's derive, imported when first needed."""
    from chaindyn_cli.engine.derivation import derive as derive_closed_form

    return derive_closed_form(spec, progress)


def build_chain(
    spec: ChainSpec,
    formats: Sequence[str],
    stamp: str,
    progress: Callable[[str], None] | None = None,
) -> ChainOutput:
    """Derive and render one chain (in this process or a worker). Code alone for a long chain needs no closed
    form."""
    documents = [f for f in formats if f not in CODE_FORMATS]
    code = [f for f in formats if f in CODE_FORMATS]
    derivation = derive(spec, progress) if needs_closed_form(spec, formats) else None
    identification = None
    if derivation is not None and documents:
        from chaindyn_cli.engine.regressor import derive_identification

        if progress:
            progress("regressor")
        identification = derive_identification(derivation)
    if progress:
        progress("rendering")
    files = render_chain_files(derivation, documents, stamp, identification) if derivation is not None else {}
    parameters = derivation.parameters if derivation is not None else ()
    if code:
        from chaindyn_cli.engine.routines import build_routines
        from chaindyn_cli.export import render_code

        if progress:
            progress("code")
        routines = build_routines(spec, derivation)
        files.update(render_code(routines, code))
        parameters = routines.parameters
    return ChainOutput(spec, files, stamp, derivation, parameters=tuple(p.name for p in parameters))


def _store_chain(cache: Cache | None, key: str, output: ChainOutput) -> None:
    if cache is not None:
        data = derivation_data(output.derivation) if output.derivation is not None else None
        cache.store(
            key,
            {
                "kind": "chain",
                "stamp": output.stamp,
                "files": output.files,
                "derivation": data,
                "parameters": list(output.parameters),
            },
        )


_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def _load_chain(cache: Cache | None, key: str, spec: ChainSpec, formats: Sequence[str]) -> ChainOutput | None:
    """A cached chain, or None when the entry is absent or not exactly what _store_chain writes."""
    document = cache.load(key) if cache is not None else None
    if document is None or document.get("kind") != "chain":
        return None
    files, stamp, data = document.get("files"), document.get("stamp"), document.get("derivation")
    parameters = document.get("parameters")
    if not (isinstance(files, dict) and isinstance(stamp, str) and isinstance(parameters, list)):
        return None
    if not (isinstance(data, dict) if needs_closed_form(spec, formats) else data is None):
        return None
    documents = set(document_names(spec, formats))
    for name, text in files.items():
        known = name in documents or (name.endswith(CODE_SUFFIXES) and _FILE_NAME.fullmatch(name) and ".." not in name)
        if not (known and isinstance(text, str)):
            return None
    if not documents <= set(files) or not all(isinstance(p, str) for p in parameters):
        return None
    return ChainOutput(spec, files, stamp, data=data, parameters=tuple(parameters))


# -- cache keys -------------------------------------------------------------------------------------
def _tree_digest(folder: Path, pattern: str) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob(pattern)):
        digest.update(path.relative_to(folder).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _library_digest(name: str) -> str:
    """What identifies an installed library's version, without importing it: its version files."""
    found = importlib.util.find_spec(name)
    if found is None or found.origin is None:
        return f"{name}: absent"
    folder = Path(found.origin).parent
    digest = hashlib.sha256(name.encode())
    for part in ("__init__.py", "release.py", "version.py", "_version.py"):
        with contextlib.suppress(OSError):
            digest.update((folder / part).read_bytes())
    return digest.hexdigest()


def _templates_dir() -> Path:
    checkout = PACKAGE_DIR.parent / "templates"
    if (PACKAGE_DIR.parent / "pyproject.toml").is_file() and (checkout / "chain.tex.j2").is_file():
        return checkout
    return PACKAGE_DIR / "templates"


@functools.cache
def engine_digest() -> str:
    """Changes whenever the engine, the templates or a library that shapes the output change (read once a run)."""
    from chaindyn_cli import __version__

    digest = hashlib.sha256(__version__.encode())
    digest.update(_tree_digest(PACKAGE_DIR, "*.py").encode())
    digest.update(_tree_digest(_templates_dir(), "*.j2").encode())
    for name in OUTPUT_LIBRARIES:
        digest.update(_library_digest(name).encode())
    return digest.hexdigest()


def cache_key(spec: ChainSpec, formats: Sequence[str], engine: str) -> str:
    """The spec as loaded (not its file's bytes: comments do not matter, where it lies does not either)."""
    digest = hashlib.sha256(engine.encode())
    digest.update(repr(replace(spec, source=None)).encode())
    digest.update(",".join(formats).encode())
    return digest.hexdigest()


# -- workers ----------------------------------------------------------------------------------------
def _die_with_parent(parent: int) -> None:
    """A worker must not outlive the command (a SIGKILLed regenerate leaves no workers behind)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG

    def watch() -> None:  # everywhere else, and in case the parent died before prctl
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


_RESERVE_BYTES = 16 << 20
#: A worker that could not even report its failure exits with this (the parent reads it as out of memory).
OUT_OF_MEMORY_EXIT = 75


def _worker(connection: Connection, parent: int, memory: int | None) -> None:
    """Derive what the parent sends, report stages and results; never prints, never catches Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (forked): stopping is its job
    _die_with_parent(parent)
    budget.tune_collector()  # inherited where the worker is forked, not where it is spawned
    if memory is not None:
        with contextlib.suppress(ValueError, OSError, ImportError):
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (memory, resource.getrlimit(resource.RLIMIT_AS)[1]))
    while True:
        task = connection.recv()
        if task is None:
            return
        index, spec, formats, stamp, cache, key = task
        reserve = None
        try:
            reserve = bytearray(_RESERVE_BYTES)  # freed when memory runs out, so that the report can be sent
            report = lambda stage, index=index: connection.send(("stage", index, stage))
            output = build_chain(spec, formats, stamp, report)
            _store_chain(cache, key, output)
            if cache is not None and cache.failure is not None:  # the parent says it, once
                connection.send(("unstored", index, cache.failure))
            connection.send(("done", index, output))
        except ChaindynError as exc:
            connection.send(("error", index, exc))
        except BaseException as exc:
            del reserve
            try:
                if _out_of_memory(exc, memory):
                    connection.send(("memory", index, None))
                else:
                    connection.send(("crash", index, _fault(exc)))
            except BaseException:
                os._exit(OUT_OF_MEMORY_EXIT if memory is not None else 1)


def _fault(exc: BaseException) -> str:
    """A worker's failure that is chaindyn's own, in one line: what was raised and where in chaindyn (a whole
    traceback from a worker would be cut to its first lines, which never hold the exception)."""
    text = str(exc).splitlines()[0] if str(exc) else ""
    ours = [f for f in traceback.extract_tb(exc.__traceback__) if f"{os.sep}chaindyn_cli{os.sep}" in f.filename]
    place = ""
    if ours:
        frame = ours[-1]
        path = frame.filename[frame.filename.rindex(f"{os.sep}chaindyn_cli{os.sep}") + 1 :]
        place = f" at {path}:{frame.lineno} in {frame.name}"
    return f"{type(exc).__name__}{': ' + text if text else ''}{place}"


def _out_of_memory(exc: BaseException, memory: int | None) -> bool:
    """A MemoryError, or any failure once the address space reached the limit (allocation failures inside
    the interpreter also surface as SystemError and the like)."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, MemoryError):
            return True
        seen = seen.__cause__ or seen.__context__
    if memory is None:
        return False
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmPeak:"):
                return int(line.split()[1]) * 1024 >= memory * 0.9
    return False


class _Workers:
    """Worker processes, each fed one chain at a time (largest first); killed at once on any exit."""

    def __init__(self, count: int, memory: int | None) -> None:
        import multiprocessing

        # What every worker needs, imported once here so that forked workers share it instead of each
        # importing sympy and the renderers again.
        import chaindyn_cli.engine.derivation
        import chaindyn_cli.publish.json_doc
        import chaindyn_cli.publish.render  # noqa: F401

        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        self.connections = []
        self.processes = []
        for _ in range(count):
            ours, theirs = context.Pipe()
            process = context.Process(target=_worker, args=(theirs, os.getpid(), memory), daemon=True)
            process.start()
            theirs.close()
            self.connections.append(ours)
            self.processes.append(process)

    def run(self, tasks: list[tuple[Any, ...]]) -> Iterator[tuple[str, int, Any]]:
        """Events (kind, job index, payload) until every task is done."""
        from multiprocessing.connection import wait

        queue = list(tasks)
        busy: dict[Any, int] = {}
        for connection in self.connections:
            if queue:
                task = queue.pop(0)
                connection.send(task)
                busy[connection] = task[0]
        while busy:
            for connection in wait(list(busy)):
                try:
                    kind, index, payload = connection.recv()
                except (EOFError, OSError):
                    index = busy.pop(connection)
                    process = self.processes[self.connections.index(connection)]
                    process.join(5)
                    yield ("memory" if process.exitcode == OUT_OF_MEMORY_EXIT else "died"), index, process.exitcode
                    continue
                yield kind, index, payload
                if kind not in ("stage", "unstored"):  # news of the task, not its end
                    busy.pop(connection)
                    if queue:
                        task = queue.pop(0)
                        connection.send(task)
                        busy[connection] = task[0]

    def stop(self) -> None:
        for process in self.processes:
            if process.is_alive():
                process.kill()
        for process in self.processes:
            process.join(5)
        for connection in self.connections:
            connection.close()


def _failure(
    kind: str, spec: ChainSpec, payload: ChaindynError | str | int | None, memory: int | None
) -> ChaindynError:
    where = spec.source or spec.name
    if kind == "memory":
        limit = f"{memory / (1 << 30):.1f} GiB" if memory else "the machine's memory"
        return budget.LimitError(
            f"{where}: the derivation of {spec.name} ({budget.describe(spec)}) needed more than {limit}, the "
            "memory limit; --no-limit lifts it"
        )
    if kind == "error":
        return payload
    if kind == "crash":
        detail = f": {payload}; a fault in chaindyn: please report it with the spec"
    elif isinstance(payload, int) and payload < 0:
        detail = f" (killed by {signal.Signals(-payload).name}; by the system, for lack of memory?)"
    else:
        detail = f" (it exited with {payload})"
    return ChaindynError(f"{where}: the worker deriving {spec.name} failed{detail}")


# -- the document set -------------------------------------------------------------------------------
#: A folder of specs names its group's output folder and master (<folder>dynamics.tex), which pdflatex reads:
#: `%` there is TeX's comment, `~` a space, `#` a parameter; a space splits the file name.
_GROUP_FOLDER = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def collect_jobs(specs_dir: Path) -> list[ChainJob]:
    """A job per spec below specs_dir, its group the folder it sits in; every problem of every spec, and of
    every folder's name, reported at once."""
    paths = find_specs(specs_dir)
    if not paths:
        raise ChaindynError(f"{specs_dir}: no spec files (*.yaml, *.yml) found")
    groups = [path.parent.relative_to(specs_dir) for path in paths]
    lines = [
        f"{specs_dir / folder}: a folder's name must match {_GROUP_FOLDER.pattern} (it names the output folder"
        f" and the master {folder.name}dynamics.tex, which pdflatex cannot read otherwise)"
        for folder in sorted({Path(*group.parts[: k + 1]) for group in groups for k in range(len(group.parts))})
        if not _GROUP_FOLDER.fullmatch(folder.name)
    ]
    try:
        specs = load_specs(paths)
    except ChaindynError as exc:
        raise ChaindynError("\n".join([*lines, str(exc)])) from None
    if lines:
        raise ChaindynError("\n".join(lines))
    names = [group.as_posix() if group.parts else "." for group in groups]
    return [ChainJob(spec, path, group) for spec, path, group in zip(specs, paths, names)]


def jobs_for(specs: Sequence[ChainSpec]) -> list[ChainJob]:
    """Jobs for specs given one by one (derive): every file goes into the output folder itself."""
    return [ChainJob(spec, Path(spec.source or spec.name), ".") for spec in specs]


def planned_files(jobs: Sequence[ChainJob], formats: Sequence[str], *, documents: bool) -> list[str]:
    """The relative paths a run will write, known before any derivation (to check them first): every chain's
    documents and code (with documents=True, the document set's layout: code in <group>/code/, and each
    group's master document and index). Two chains that would write one file - `a`'s base_regressor and
    `a_base`'s regressor are both a_base_regressor.m - are an error, not one silently lost; so are two
    chains of one folder whose C code would define one name (a_base_regressor, or ARM_H for `arm` and
    `ARM`), which no program could link or include together: one line per pair of specs. So is, with code
    formats, a chain whose name its code cannot have (code_names.code_name_problem: numpy.py, class.py, math.h):
    one line per spec, at its name."""
    code = [f for f in formats if f in CODE_FORMATS]
    named = [(job, code_name_problem(job.spec.name, code)) for job in jobs] if code else []
    lines = [at_name(str(job.spec_path), problem) for job, problem in named if problem is not None]
    owners: dict[str, list[ChainJob]] = {}
    definers: dict[tuple[str, str], list[ChainJob]] = {}  # (folder, C name): the chains that define it
    for job in jobs:
        names = document_names(job.spec, formats)
        if code:
            spec = job.spec
            closed_form = needs_closed_form(spec, formats)
            code_names = code_file_names(spec.name, spec.numlinks, closed_form, code)
            names += [f"code/{name}" for name in code_names] if documents else code_names
            for symbol in code_symbols(spec.name, spec.numlinks, closed_form, code):
                definers.setdefault((_join(job.group, "code" if documents else "."), symbol), []).append(job)
        for name in names:
            owners.setdefault(_join(job.group, name), []).append(job)
    clashes: dict[tuple[str, str], tuple[list[str], list[str]]] = {}  # two specs: (files, C names)
    shared = [(0, Path(path).name, writers) for path, writers in owners.items()]
    shared += [(1, symbol, chains) for (_, symbol), chains in definers.items()]
    for kind, name, chains in shared:
        for other in chains[1:]:
            clashes.setdefault((str(chains[0].spec_path), str(other.spec_path)), ([], []))[kind].append(name)
    for (first, second), (files, symbols) in clashes.items():
        problems = [f"both chains would write {', '.join(sorted(files))}"] if files else []
        if symbols:
            problems.append(f"both chains' C code would define {', '.join(sorted(symbols))}")
        lines.append(f"{first} and {second}: {'; '.join(problems)}: rename one")
    if lines:
        raise ChaindynError("\n".join(lines))
    paths = list(owners)
    if documents:
        for group in dict.fromkeys(job.group for job in jobs):
            paths += [_join(group, master_name(group)), _join(group, "README.md")]
    return sorted(paths)


@dataclass
class Builder:
    """Builds chains from the cache or by deriving them; `announce` gets one line per chain expected to be long."""

    formats: Sequence[str]
    stamps: Stamps
    jobs_count: int = 1
    cache: Cache | None = None
    max_memory: bool = True
    progress: Progress | None = None
    announce: Callable[[str], None] | None = None

    def build(self, jobs: Sequence[ChainJob]) -> list[ChainOutput]:
        """Every chain's output, in the order of jobs."""
        self.engine = engine_digest() if self.cache is not None else ""
        keys = [cache_key(job.spec, self.formats, self.engine) for job in jobs]
        if self.cache is not None:
            self.cache.sweep()
        results: list[ChainOutput | None] = []
        for job, key in zip(jobs, keys):
            cached = _load_chain(self.cache, key, job.spec, self.formats)
            results.append(cached.restamped(self.stamps.of(job.spec)) if cached else None)
        missing = [i for i, value in enumerate(results) if value is None]
        for i, value in enumerate(results):
            if value is not None and self.progress:
                self.progress(i, "done")
        estimates = {i: estimate_seconds(jobs[i].spec, self.formats) for i in missing}
        missing.sort(key=lambda i: -estimates[i])  # longest first, so that the workers stay busy to the end
        for i in missing:
            if estimates[i] > budget.LONG_SECONDS and self.announce:
                spec = jobs[i].spec
                self.announce(f"{spec.name} ({budget.describe(spec)}) may take about {budget.duration(estimates[i])}")
        here = [i for i in missing if estimates[i] <= budget.WORKER_SECONDS] if self.jobs_count == 1 else []
        away = [i for i in missing if i not in here]
        for i in here:
            results[i] = self._here(i, jobs[i], keys[i])
        if away:
            for i, output in self._away(away, jobs, keys):
                results[i] = output
        return [r for r in results if r is not None]

    def _report(self, index: int) -> Callable[[str], None] | None:
        progress = self.progress
        return None if progress is None else (lambda stage: progress(index, stage))

    def _here(self, index: int, job: ChainJob, key: str) -> ChainOutput:
        output = build_chain(job.spec, self.formats, self.stamps.of(job.spec), self._report(index))
        _store_chain(self.cache, key, output)
        if self.progress:
            self.progress(index, "done")
        return output

    def _away(self, order: list[int], jobs: Sequence[ChainJob], keys: list[str]) -> Iterator[tuple[int, ChainOutput]]:
        count = min(self.jobs_count, len(order))
        memory = budget.memory_limit(count) if self.max_memory else None
        workers = _Workers(count, memory)
        try:
            formats = tuple(self.formats)
            tasks = [(i, jobs[i].spec, formats, self.stamps.of(jobs[i].spec), self.cache, keys[i]) for i in order]
            for kind, index, payload in workers.run(tasks):
                if kind == "stage":
                    if self.progress:
                        self.progress(index, payload)
                elif kind == "unstored":
                    if self.cache is not None and self.cache.failure is None:
                        self.cache.failure = payload
                elif kind == "done":
                    if self.progress:
                        self.progress(index, "done")
                    yield index, payload
                else:
                    raise _failure(kind, jobs[index].spec, payload, memory)
        finally:
            workers.stop()
            if self.cache is not None:
                self.cache.sweep()  # what killed workers were writing


def group_title(specs: Iterable[ChainSpec]) -> str:
    counts = sorted({spec.numlinks for spec in specs})
    if len(counts) == 1:
        return f"Dynamics of {_NUMBER_WORDS.get(counts[0], str(counts[0]))} link chains"
    return "Dynamics of link chains"


def document_set(
    jobs: Sequence[ChainJob],
    outputs: Sequence[ChainOutput],
    cache: Cache | None = None,
) -> dict[str, str]:
    """Relative path -> text for every chain file, every group's master document and index."""
    files: dict[str, str] = {}
    groups: dict[str, list[tuple[ChainJob, ChainOutput]]] = {}
    for job, output in zip(jobs, outputs):
        groups.setdefault(job.group, []).append((job, output))
        for name, text in output.files.items():
            files[_join(job.group, f"code/{name}" if name.endswith(CODE_SUFFIXES) else name)] = text
    engine = engine_digest() if cache is not None else ""
    for group, members in groups.items():
        title = group_title(job.spec for job, _ in members)
        names = [_join(group, master_name(group)), _join(group, "README.md")]
        digest = hashlib.sha256(f"group\0{engine}\0{group}\0{title}".encode())
        for job, _ in members:
            digest.update(repr(replace(job.spec, source=None)).encode())
        key = digest.hexdigest()
        documents = _load_group(cache, key, names)
        if documents is None:
            from chaindyn_cli.publish import render

            derivations = [output.derivation for _, output in members if output.derivation is not None]
            documents = {
                names[0]: render.render_master(title, derivations, folder=group),
                names[1]: render.render_index(derivations, title=title),
            }
            if cache is not None:
                cache.store(key, {"kind": "group", "files": documents})
        files.update(documents)
    return dict(sorted(files.items()))


def _load_group(cache: Cache | None, key: str, names: list[str]) -> dict[str, str] | None:
    document = cache.load(key) if cache is not None else None
    if document is None or document.get("kind") != "group":
        return None
    files = document.get("files")
    if not isinstance(files, dict) or sorted(files) != sorted(names):
        return None
    if not all(isinstance(text, str) for text in files.values()):
        return None
    return files


def _join(group: str, name: str) -> str:
    return name if group == "." else f"{group}/{name}"
