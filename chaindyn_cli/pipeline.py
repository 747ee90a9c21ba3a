"""Specs -> the document set, in memory: {relative path: text}. The CLI writes or diffs the result.

Chains are derived in parallel worker processes and remembered in a content-addressed cache keyed by the
spec's bytes, the templates, the engine's source and the date settings, so an unchanged chain is never
derived twice. Nothing here touches output/: `diff` needs no disk writes, `regenerate` hands the result
to writer.write_files.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import tempfile
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

import chaindyn_cli
from chaindyn_cli.engine.derivation import Derivation, derive
from chaindyn_cli.engine.regressor import regressor, regressor_document
from chaindyn_cli.engine.routines import build_routines
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.export import CODE_FORMATS, CODE_SUFFIXES, render_code
from chaindyn_cli.model.spec import ChainSpec, find_specs, load_specs
from chaindyn_cli.publish import render

FORMATS: tuple[str, ...] = ("tex", "org", "md", "json", *CODE_FORMATS)
DOCUMENT_FORMATS: tuple[str, ...] = ("tex", "org", "md")
#: What `regenerate` writes (and `diff` checks): the documents, and every chain's code in <group>/code/.
REGENERATE_FORMATS: tuple[str, ...] = (*DOCUMENT_FORMATS, *CODE_FORMATS)
#: When only code is asked for, chains up to this many links still get the closed form (which adds the B and
#: C routines); longer ones get code from the recursions alone (the closed form grows about 4x per link).
CLOSED_FORM_MAX_LINKS = 5
PACKAGE_DIR = Path(chaindyn_cli.__file__).resolve().parent

_NUMBER_WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven", 8: "eight"}


@dataclass(frozen=True)
class ChainJob:
    """One chain to publish: where its spec is, which group (sub-folder) its files go to."""

    spec: ChainSpec
    spec_path: Path
    group: str


@dataclass(frozen=True)
class ChainOutput:
    derivation: Derivation | None  # None: code only, generated without the closed form
    files: dict[str, str]  # file name (no folder) -> text
    parameters: tuple[str, ...] = ()  # the chain's parameter order (p of the generated code)


def parse_formats(text: str) -> tuple[str, ...]:
    formats = tuple(f.strip() for f in text.split(",") if f.strip())
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats:
        raise ChaindynError(f"--format: unknown format {', '.join(unknown) or '(none)'}; allowed: {', '.join(FORMATS)}")
    return formats


def chain_json(derivation: Derivation) -> str:
    """Machine-readable result: the chain, every matrix as nested lists of sympify-able strings, constants."""
    spec = derivation.spec
    document = {
        "name": spec.name,
        "title": spec.title,
        "numlinks": spec.numlinks,
        "links": [
            {"index": link.index, "parent": link.parent, "relation": link.relation, "cog": str(link.cog)}
            for link in spec.links
        ],
        "options": {"cog": str(spec.cog), "inertia": spec.inertia, "gravity": spec.gravity},
        "matrices": {
            name: [[sp.sstr(e) for e in matrix.row(i)] for i in range(matrix.rows)]
            for name, matrix in derivation.matrices.items()
        },
        "constants": {sp.sstr(sym): sp.sstr(value) for sym, value in derivation.constants},
        "published": list(render.shown_matrices(derivation)),  # as the documents: a one-link chain has no B
        **regressor_document(regressor(derivation)),  # "regressor" (Y, pi) and "base" (Y_b, beta)
    }
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"


def render_chain_files(derivation: Derivation, formats: Sequence[str]) -> dict[str, str]:
    """The chain's file of each format; the .md and .org link a drawing, <name>.svg, which comes with them."""
    name = derivation.spec.name
    files = {}
    for fmt in formats:
        files[f"{name}.{fmt}"] = chain_json(derivation) if fmt == "json" else render.render_chain(derivation, fmt)
    if "md" in formats or "org" in formats:
        files[f"{name}.svg"] = render.render_drawing(derivation)
    return files


def build_chain(spec: ChainSpec, formats: Sequence[str]) -> ChainOutput:
    """Derive and render one chain (runs in a worker process). Code alone for a long chain needs no closed form."""
    documents = [f for f in formats if f not in CODE_FORMATS]
    code = [f for f in formats if f in CODE_FORMATS]
    derivation = derive(spec) if documents or spec.numlinks <= CLOSED_FORM_MAX_LINKS else None
    files = render_chain_files(derivation, documents) if derivation is not None else {}
    parameters = derivation.parameters if derivation is not None else ()
    if code:
        routines = build_routines(spec, derivation)
        files.update(render_code(routines, code))
        parameters = routines.parameters
    return ChainOutput(derivation, files, tuple(p.name for p in parameters))


# -- cache ------------------------------------------------------------------------------------------
def default_cache_dir() -> Path:
    return Path(os.environ.get("CHAINDYN_CACHE_DIR", ".chaindyn-cache"))


def _tree_digest(folder: Path, pattern: str) -> str:
    digest = hashlib.sha256()
    for path in sorted(folder.rglob(pattern)):
        digest.update(path.relative_to(folder).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def engine_digest() -> str:
    """Changes whenever the engine, the templates or the date setting change."""
    digest = hashlib.sha256()
    digest.update(chaindyn_cli.__version__.encode())
    digest.update(_tree_digest(PACKAGE_DIR, "*.py").encode())
    digest.update(_tree_digest(render.template_dir(), "*.j2").encode())
    digest.update(os.environ.get("SOURCE_DATE_EPOCH", "").encode())
    digest.update(sp.__version__.encode())
    return digest.hexdigest()


def cache_key(job: ChainJob, formats: Sequence[str], engine: str) -> str:
    digest = hashlib.sha256(engine.encode())
    digest.update(job.spec_path.read_bytes())
    digest.update(",".join(formats).encode())
    return digest.hexdigest()


def _cache_load(cache_dir: Path | None, key: str) -> ChainOutput | None:
    if cache_dir is None:
        return None
    path = cache_dir / f"{key}.pickle"
    try:
        with path.open("rb") as handle:
            value = pickle.load(handle)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
        return None
    return value if isinstance(value, ChainOutput) else None


def _cache_store(cache_dir: Path | None, key: str, value: ChainOutput) -> None:
    """Best effort: a cache that cannot be written only costs time."""
    if cache_dir is None:
        return
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        fd, temporary = tempfile.mkstemp(dir=cache_dir, suffix=".tmp")
        with os.fdopen(fd, "wb") as handle:
            pickle.dump(value, handle, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(temporary, cache_dir / f"{key}.pickle")
    except OSError:
        pass


# -- the document set -------------------------------------------------------------------------------
def collect_jobs(specs_dir: Path) -> list[ChainJob]:
    paths = find_specs(specs_dir)
    if not paths:
        raise ChaindynError(f"{specs_dir}: no spec files (*.yaml) found")
    specs = load_specs(paths)
    jobs = []
    for spec, path in zip(specs, paths):
        relative = path.parent.relative_to(specs_dir)
        jobs.append(ChainJob(spec, path, relative.as_posix() if relative.parts else "."))
    return jobs


def build_chains(
    jobs: Sequence[ChainJob],
    formats: Sequence[str],
    jobs_count: int = 1,
    cache_dir: Path | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[ChainOutput]:
    """Every chain's output, from the cache where possible, deriving the rest over jobs_count processes."""
    engine = engine_digest()
    keys = [cache_key(job, formats, engine) for job in jobs]
    results: list[ChainOutput | None] = [_cache_load(cache_dir, key) for key in keys]
    missing = [i for i, value in enumerate(results) if value is None]
    if progress:
        progress(len(jobs) - len(missing))
    if missing and jobs_count > 1 and len(missing) > 1:
        # biggest chains first so that the pool stays busy to the end
        missing.sort(key=lambda i: -(jobs[i].spec.numlinks * 10 + jobs[i].spec.inertia))
        with ProcessPoolExecutor(max_workers=min(jobs_count, len(missing))) as pool:
            futures = {i: pool.submit(build_chain, jobs[i].spec, formats) for i in missing}
            for i, future in futures.items():
                results[i] = future.result()
                _cache_store(cache_dir, keys[i], results[i])
                if progress:
                    progress(1)
    else:
        for i in missing:
            results[i] = build_chain(jobs[i].spec, formats)
            _cache_store(cache_dir, keys[i], results[i])
            if progress:
                progress(1)
    return [r for r in results if r is not None]


def group_title(outputs: Iterable[ChainOutput]) -> str:
    counts = sorted({o.derivation.spec.numlinks for o in outputs})
    if len(counts) == 1:
        return f"Dynamics of {_NUMBER_WORDS.get(counts[0], str(counts[0]))} link chains"
    return "Dynamics of link chains"


def master_name(group: str) -> str:
    return f"{Path(group).name}dynamics.tex" if group != "." else "dynamics.tex"


def document_set(
    jobs: Sequence[ChainJob],
    outputs: Sequence[ChainOutput],
) -> dict[str, str]:
    """Relative path -> text for every chain file, every group's master document and index."""
    files: dict[str, str] = {}
    groups: dict[str, list[ChainOutput]] = {}
    for job, output in zip(jobs, outputs):
        groups.setdefault(job.group, []).append(output)
        for name, text in output.files.items():
            files[_join(job.group, f"code/{name}" if name.endswith(CODE_SUFFIXES) else name)] = text
    for group, members in groups.items():
        derivations = [m.derivation for m in members if m.derivation is not None]
        files[_join(group, master_name(group))] = render.render_master(group_title(members), derivations, folder=group)
        files[_join(group, "README.md")] = render.render_index(derivations, title=group_title(members))
    return dict(sorted(files.items()))


def _join(group: str, name: str) -> str:
    return name if group == "." else f"{group}/{name}"
