"""The chaindyn command: derive, regenerate, diff. Thin: parses options, calls the pipeline, reports.

Exit codes: 0 success, 1 differences found (diff), 2 bad usage or bad input, 130 interrupted (Ctrl-C).
Only ChaindynError is caught and shown as its message (the first problems and a count of the rest);
anything else is a bug and keeps its traceback. Every check that can fail without deriving (specs, limits,
dates, output paths) runs before the first derivation, and nothing is written before the last one ends.
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import os
import posixpath
import re
import stat
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import click

from chaindyn_cli import __version__
from chaindyn_cli.errors import ChaindynError

if TYPE_CHECKING:
    from fractions import Fraction

    from chaindyn_cli.cache import Cache
    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.pipeline import ChainJob, ChainOutput, Progress, Stamps
    from chaindyn_cli.publish.latex import BuiltPdf

EXIT_DIFFERENCES = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process it ended
EXIT_CLOSED_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a program whose reader left (| head)
#: Problems printed before the rest are only counted (1.5 million bad links must not print 179 MB).
SHOWN_PROBLEMS = 20
#: Changed files named one by one after regenerate.
SHOWN_FILES = 20


def _error_text(message: str) -> str:
    """The message, one problem a line: the first SHOWN_PROBLEMS, then how many more."""
    lines = message.splitlines() or [message]
    if len(lines) <= SHOWN_PROBLEMS + 1:
        return "\n".join(lines)
    rest = len(lines) - SHOWN_PROBLEMS
    return "\n".join([*lines[:SHOWN_PROBLEMS], f"... and {rest} more problems"])


def _terminated_as_interrupt() -> Callable[[], None]:
    """SIGTERM raises writer.Terminated (a KeyboardInterrupt), so a run stops as on Ctrl-C: workers stopped,
    temporary files removed, one line. Returns what puts the previous handler back (tests invoke in-process)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def stop(signum: int, frame: object) -> None:
        from chaindyn_cli.writer import Terminated

        raise Terminated

    previous = signal.signal(signal.SIGTERM, stop)
    return lambda: signal.signal(signal.SIGTERM, previous)


class _Group(click.Group):
    """Turns ChaindynError and click's usage errors into their lines on stderr and exit 2, output that cannot
    be written into one line and exit 2, and Ctrl-C (SIGTERM) into one line and exit 130 (143)."""

    def invoke(self, ctx: click.Context) -> object:
        for stream in (sys.stdout, sys.stderr):  # a terminal that cannot show ⊥ gets \u22a5, not a traceback
            with contextlib.suppress(AttributeError, ValueError, io.UnsupportedOperation):
                stream.reconfigure(errors="backslashreplace")  # type: ignore[union-attr]
        terminate = _terminated_as_interrupt()
        try:
            return super().invoke(ctx)
        except ChaindynError as exc:
            click.echo(f"chaindyn: error: {_error_text(str(exc))}", err=True)
            ctx.exit(exc.exit_code)
        except click.UsageError as exc:  # an error in a command's arguments
            if exc.ctx is not None:
                where = exc.ctx.command_path
            else:  # the parser's own (an option without its value): the command being parsed
                where = " ".join(filter(None, (ctx.command_path, ctx.invoked_subcommand)))
            _usage_error(exc, where)
        except KeyboardInterrupt as exc:
            from chaindyn_cli import writer

            # the set is all or nothing: if this run put one in place, it is complete (the interrupt may come
            # while the summary is printed)
            written = isinstance(exc, writer.InterruptedAfterWriting) or writer.completed_writes > 0
            done = "the files were written completely" if written else "nothing was written"
            after_caret = "\n" if sys.stderr.isatty() else ""  # past the terminal's ^C; no blank line in a log
            how = "terminated (SIGTERM)" if isinstance(exc, writer.Terminated) else "interrupted"
            click.echo(f"{after_caret}chaindyn: {how}; {done}", err=True)
            ctx.exit(EXIT_TERMINATED if isinstance(exc, writer.Terminated) else EXIT_INTERRUPTED)
        except OSError as exc:  # the terminal or pipe the output goes to (a full disk, a closed pipe)
            _output_failed(exc)
        finally:
            terminate()

    def make_context(
        self, info_name: str | None, args: list[str], parent: click.Context | None = None, **extra: Any
    ) -> click.Context:
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as exc:  # an error in chaindyn's own options (chaindyn --bogus)
            _usage_error(exc, info_name or "chaindyn")
        except OSError as exc:  # chaindyn --help or --version, printed here, into a full disk or a closed pipe
            _output_failed(exc)


def _output_failed(exc: OSError) -> NoReturn:
    """Output that cannot be written. A reader that left (`| head`) wants no more: the rest is dropped
    quietly, as a program SIGPIPE ends, exit 141. Anything else (a full disk) is one line, saying whether the
    files were written before the report failed, and exit 2."""
    from chaindyn_cli import writer

    if isinstance(exc, BrokenPipeError):
        with contextlib.suppress(OSError, ValueError):  # Python's own flush at exit must not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise click.exceptions.Exit(EXIT_CLOSED_PIPE) from None
    written = " (the files were written completely)" if writer.completed_writes > 0 else ""
    with contextlib.suppress(OSError):
        click.echo(f"chaindyn: error: cannot write the output: {exc.strerror or exc}{written}", err=True)
    raise click.exceptions.Exit(EXIT_BAD_INPUT) from None


def _usage_error(exc: click.UsageError, where: str) -> NoReturn:
    """click's usage errors as one line like every other error, not its Usage/Try/Error block; exit 2.
    `chaindyn` alone is no error to quote: it shows the help, as --help does (exit 2, as click has it)."""
    if isinstance(exc, click.exceptions.NoArgsIsHelpError):
        click.echo(exc.format_message(), err=True)
        raise click.exceptions.Exit(exc.exit_code)
    click.echo(f"chaindyn: error: {exc.format_message().rstrip('.')} (see {where} --help)", err=True)
    raise click.exceptions.Exit(exc.exit_code)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="chaindyn")
def main() -> None:
    """Equations of motion of robot linkages: M, G_x, G_y, G_z, C and B in Craig's form.

    \b
    Example:
      chaindyn derive specs/threelink/dneperppar3.yaml --out build/
      chaindyn regenerate
      chaindyn diff
    """
    from chaindyn_cli.model import budget

    budget.tune_collector()


def _jobs_default() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


_CHAIN_LIMITS_HELP = (
    "Refuse chains with more links where the closed form is needed (every format but code alone; each"
    " link multiplies its time and memory by 4-7).",
    "No limit on links and no memory limit on the derivation.",
)
_REDUCE_LIMITS_HELP = (
    "Refuse a model with more joints left moving (not locked), each multiplying the proof's time by 4-7, or"
    " more bodies with symbols merged into one by locking.",
    "No limit on the joints left moving nor on the bodies with symbols merged into one.",
)


def _limit_options(
    command: Callable[..., None], limits_help: tuple[str, str] = _CHAIN_LIMITS_HELP
) -> Callable[..., None]:
    """--max-links and --no-limit, shared by derive, regenerate, diff and reduce (each with its own help)."""
    from chaindyn_cli.model.budget import DEFAULT_MAX_LINKS

    max_links_help, no_limit_help = limits_help
    command = click.option("--no-limit", is_flag=True, help=no_limit_help)(command)
    return click.option(
        "--max-links",
        type=_IntRange(min=1),
        default=DEFAULT_MAX_LINKS,
        show_default=True,
        help=max_links_help,
    )(command)


def _preflight(*checks: Callable[[], object]) -> None:
    """Run every check; report all their problems in one error."""
    problems = []
    for check in checks:
        try:
            check()
        except ChaindynError as exc:
            problems.append(str(exc))
    if problems:
        raise ChaindynError("\n".join(problems))


def _stamps_and_jobs(specs_dir: Path) -> tuple[Stamps, list[ChainJob]]:
    """The run's date stamps (SOURCE_DATE_EPOCH) and the jobs of every spec below specs_dir, the problems of
    both in one error, as derive reports them (a bad SOURCE_DATE_EPOCH hid every spec's problems)."""
    from chaindyn_cli import pipeline

    read: dict[str, Any] = {}
    _preflight(
        lambda: read.update(stamps=pipeline.Stamps.now()),
        lambda: read.update(jobs=pipeline.collect_jobs(specs_dir)),
    )
    return read["stamps"], read["jobs"]


def _say(quiet: bool, prefix: str = "chaindyn: ") -> Callable[[str], None]:
    """A line to stderr (import's summary too: its stdout may be the spec), or nothing with -q."""
    return (lambda line: None) if quiet else (lambda line: click.echo(f"{prefix}{line}", err=True))


@contextmanager
def _progress(
    jobs: Sequence[ChainJob], show: bool, label: str, say: Callable[[str], None]
) -> Iterator[tuple[Progress | None, Callable[[str], None]]]:
    """A bar on stderr that moves with every stage of every chain, weighted by each chain's expected time,
    and a way to print a line above it."""
    if not show:
        yield None, say
        return
    from chaindyn_cli import pipeline
    from chaindyn_cli.model import budget

    weights = [max(100, round(budget.estimate_seconds(job.spec) * 1000)) for job in jobs]
    shares = pipeline.STAGE_SHARES
    order = list(shares)
    reached = [0.0] * len(jobs)
    with click.progressbar(length=sum(weights), label=label, file=sys.stderr, item_show_func=lambda item: item) as bar:

        def advance(index: int, stage: str) -> None:
            # a stage that begins completes the ones before it
            done = 1.0 if stage == "done" else sum(shares[s] for s in order[: order.index(stage)])
            step = round(done * weights[index]) - round(reached[index] * weights[index])  # no rounding drift
            reached[index] = done
            item = f"{jobs[index].spec.name}: {stage}"
            if step > 0:
                bar.update(step, current_item=item)
            else:  # a stage begins: show it now, not when the bar next moves
                bar.current_item = item
                bar.render_progress()

        def above(line: str) -> None:
            click.echo("\r\033[K", err=True, nl=False)  # clear the bar's line, print, draw the bar again
            say(line)
            bar.render_progress()

        yield advance, above


def _document_set(
    chain_jobs: Sequence[ChainJob],
    stamps: Stamps,
    jobs: int | None,
    store: Cache | None,
    no_limit: bool,
    quiet: bool,
    show_progress: bool,
) -> dict[str, str | bytes]:
    """Every chain built (from the cache where it can) and the files of the whole document set, as
    regenerate writes them and diff compares them."""
    from chaindyn_cli import pipeline

    outputs = _build(
        chain_jobs,
        pipeline.REGENERATE_FORMATS,
        stamps=stamps,
        jobs=jobs or _jobs_default(),
        store=store,
        limit=not no_limit,
        quiet=quiet,
        show_progress=show_progress,
        label="chains",
    )
    return pipeline.document_set(chain_jobs, outputs, store)


def _master_pdfs(files: Mapping[str, str | bytes], out_dir: Path) -> dict[str, BuiltPdf]:
    r"""Each master's PDF (relative path -> build), compiled in a temporary folder from the set's own text:
    a master and the chain files of its folder, which it \inputs. A build that fails stops the run before
    the set is written, so regenerate --pdf is all or nothing, and pdflatex's notes never reach out_dir."""
    from chaindyn_cli.publish import latex

    built = {}
    from chaindyn_cli.model.spec import is_master

    for relative in sorted(r for r in files if is_master(r)):
        folder = posixpath.dirname(relative)
        sources = {
            posixpath.basename(r): text
            for r, text in files.items()
            if posixpath.dirname(r) == folder and r.endswith(".tex") and isinstance(text, str)
        }
        label = str(out_dir / relative)
        built[relative[: -len(".tex")] + ".pdf"] = latex.build_pdf(sources, posixpath.basename(relative), name=label)
    return built


def _open_cache(no_cache: bool, cache_dir: Path | None) -> Cache | None:
    """The cache --cache or $CHAINDYN_CACHE_DIR names (one that cannot be used said so in one line: a run
    that silently caches nothing is slow for no reason anyone can see), else the user's, best effort."""
    if no_cache:
        return None
    from chaindyn_cli import cache

    folder = cache_dir if cache_dir is not None else cache.chosen_cache_dir()
    label = _cache_label(cache_dir)
    try:
        found = folder.stat() if folder is not None else None
    except (FileNotFoundError, NotADirectoryError):  # made when stored; unwritable() names what is in the way
        found = None
    except (OSError, ValueError) as exc:  # a folder above it the user cannot enter, a name too long to look up
        reason = getattr(exc, "strerror", None) or str(exc)
        click.echo(f"chaindyn: warning: {label}: cannot be used ({reason}); every chain is derived afresh", err=True)
        return None
    if found is not None and not stat.S_ISDIR(found.st_mode):
        raise ChaindynError(f"{label}: is not a folder (give a folder, or --no-cache)")
    home = cache.user_cache_dir()
    if home is None:  # not even a default: said, as a run that silently caches nothing is slow for no reason seen
        where = f"{label}: not used" if folder is not None else "no cache"
        click.echo(f"chaindyn: warning: {where} ({cache.NO_HOME}); every chain is derived afresh", err=True)
        return None
    store = cache.Cache.open(folder if folder is not None else home)
    if store is None:  # the default's too: a file where its folder belongs cached nothing without a word
        click.echo(
            f"chaindyn: warning: {label}: not used (the key in {home} cannot be read or made);"
            " every chain is derived afresh",
            err=True,
        )
    elif folder is None:
        return store  # best effort: a default cache that cannot be written only costs time
    elif (reason := store.unwritable()) is not None:  # a read-only cache still gives what it holds
        click.echo(
            f"chaindyn: warning: {label}: cannot be written ({reason}); what is derived now is not kept", err=True
        )
        store.read_only = True  # said once: no entry is tried, and none is named again
    return store


def _cache_label(cache_dir: Path | None) -> str:
    """The cache as the user named it (--cache, $CHAINDYN_CACHE_DIR), else as the folder it is."""
    from chaindyn_cli import cache

    if cache_dir is not None:
        return f"--cache {str(cache_dir)!r}"
    if (chosen := cache.chosen_cache_dir()) is not None:
        return f"$CHAINDYN_CACHE_DIR {str(chosen)!r}"
    return f"the cache {str(cache.user_cache_dir() or '')!r}"


def _close_cache(store: Cache | None, cache_dir: Path | None) -> None:
    """Bound the cache (the least recently used entries beyond its size go), and say in one line when an entry
    could not be stored: that chain is derived afresh on every run, and a cache that silently keeps nothing is
    slow for no reason anyone can see (a folder shared with another user, whose entries cannot be replaced, is
    the likely one)."""
    if store is not None:
        store.prune()
    if store is not None and store.failure is not None:
        click.echo(
            f"chaindyn: warning: {_cache_label(cache_dir)}: an entry could not be stored ({store.failure});"
            " what is not stored is derived again on the next run",
            err=True,
        )


def _build(
    chain_jobs: Sequence[ChainJob],
    formats: Sequence[str],
    *,
    stamps: Stamps,
    jobs: int,
    store: Cache | None,
    limit: bool,
    quiet: bool,
    show_progress: bool,
    label: str,
) -> list[ChainOutput]:
    from chaindyn_cli import pipeline

    show = show_progress and not quiet and sys.stderr.isatty()
    with _progress(chain_jobs, show, label, _say(quiet)) as (progress, say):
        builder = pipeline.Builder(formats, stamps, jobs, store, limit, progress, say)
        return builder.build(chain_jobs)


#: derive's and regenerate's --force: what it lets them replace.
FORCE_HELP = (
    "Replace files of yours at the paths the run writes (a README.md without chaindyn's mark), and with derive"
    " another chain's code of the same file name, or beside another chain's C code that defines one of its C names."
)


def _joined(ctx: click.Context, param: click.Parameter, values: tuple[str, ...]) -> str | None:
    """A comma-separated list option given more than once is one list (`--lock 4 --lock 5` locks both, as
    `--lock 4,5` does), not its last occurrence."""
    return ",".join(values) if values else None


class _Named(click.Path):
    """A path that must name something: an empty one (--out "$UNSET") is the current folder, written into (and
    with --prune pruned) or searched unasked; an empty argument ("$UNSET") was read as the folder `.`. A file
    to write named with a trailing slash (-o newdir/) names a folder, and Path() dropped the slash: the file
    was written under the folder's name."""

    def __init__(self, what: str, argument: bool = False, stdin: bool = False) -> None:
        super().__init__(path_type=Path)
        self.what, self.argument, self.stdin = what, argument, stdin

    def convert(self, value: object, param: click.Parameter | None, ctx: click.Context | None) -> object:
        if self.stdin and value == "-":  # standard input, read once: a second `-` would find it empty
            return _stdin_once(param, ctx)
        if isinstance(value, str) and not value.strip():
            hint = "" if self.argument else " (leave the option out for its default)"
            self.fail(f"an empty path names no {self.what}{hint}", param, ctx)
        if isinstance(value, str) and self.what == "file" and value.endswith(("/", os.sep)) and value != "-":
            self.fail(f"{value!r} ends with '/', which names a folder; give the file's name", param, ctx)
        return super().convert(value, param, ctx)


def _stdin_once(param: click.Parameter | None, ctx: click.Context | None) -> Path:
    """`-`: standard input (named `<stdin>` in messages), refused where the command line gave it already."""
    from chaindyn_cli.model.inputs import stdin_path

    if ctx is not None and param is not None:
        first = ctx.meta.setdefault("chaindyn.stdin", param)
        if ctx.meta.get("chaindyn.stdin.given"):
            again = "again" if first is param else f"for {_shown_name(first, ctx)} too"
            raise click.BadParameter(f"'-' (standard input) is given {again}; it can be read once", ctx, param)
        ctx.meta["chaindyn.stdin.given"] = True
    return stdin_path()


def _shown_name(param: click.Parameter, ctx: click.Context) -> str:
    """A parameter as a usage line names it: SPEC, DATA.csv, --equations."""
    return param.get_error_hint(ctx).strip("'")


FOLDER, FILE = _Named("folder"), _Named("file")
#: a command's path argument: a spec, data, a URDF, a model (derive takes spec folders too, and says so); `-`
#: is standard input
PATH_ARGUMENT = _Named("file or folder", argument=True, stdin=True)
#: an option's file to read (reduce --equations): `-` is standard input, as for a path argument
INPUT_FILE = _Named("file", stdin=True)

#: A number on the command line: ASCII digits, a sign, point and exponent (and, for a float, nan and inf, which
#: the option's own check refuses); click's INT and FLOAT take what int() and float() do, 1_0 as 10 and
#: Arabic-Indic digits as digits, as --value, --lock and the data's numbers do not.
_OPTION_INTEGER = re.compile(r"[-+]?[0-9]+")
_OPTION_FLOAT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|nan|inf|infinity", re.IGNORECASE)


class _AsciiDigits(click.ParamType):
    """Put before click's number type in a class's bases: ASCII numbers only, the rest (range, help) click's."""

    pattern = _OPTION_INTEGER

    def convert(self, value: object, param: click.Parameter | None, ctx: click.Context | None) -> object:
        if isinstance(value, str) and not self.pattern.fullmatch(value.strip()):
            whole = self.pattern is _OPTION_INTEGER and _OPTION_FLOAT.fullmatch(value.strip())
            self.fail(f"{value!r} is not {'a whole number' if whole else 'a number'}", param, ctx)
        return super().convert(value, param, ctx)


class _Int(_AsciiDigits, click.types.IntParamType):
    pass


class _IntRange(_AsciiDigits, click.IntRange):
    pass


class _FloatRange(_AsciiDigits, click.FloatRange):
    pattern = _OPTION_FLOAT


@main.command()
@click.argument("spec_files", metavar="SPEC...", nargs=-1, required=True, type=PATH_ARGUMENT)
@click.option("--out", "out_dir", type=FOLDER, default=None, help="Output folder [default: .]")
@click.option(
    "--format",
    "formats",
    multiple=True,
    callback=_joined,
    default=("tex,org,md",),
    show_default=True,
    help="Comma-separated: tex,org,md,json,py,c,m",
)
@click.option("--pdf", is_flag=True, help="Also a standalone PDF of each chain (<name>.pdf, with pdflatex).")
@click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
@click.option("--force", is_flag=True, help=FORCE_HELP)
@_limit_options
def derive(
    spec_files: tuple[Path, ...],
    out_dir: Path | None,
    formats: str,
    pdf: bool,
    quiet: bool,
    force: bool,
    max_links: int,
    no_limit: bool,
) -> None:
    """Derive one or more chains and write their files into one folder.

    Every spec is checked before anything is derived, and files are written only after the last chain is
    done: a bad spec, a failure or Ctrl-C writes nothing. Without --out the files go to the current folder
    (the command says where). A file whose content is unchanged is not rewritten, and keeps its date stamp.
    A SPEC given as - is read from standard input (as every command's input given so is).

    \b
    Example:
      chaindyn derive specs/threelink/dneperppar3.yaml --out build --format tex,json
    """
    from chaindyn_cli import pipeline, writer
    from chaindyn_cli.model import budget
    from chaindyn_cli.model.inputs import StdinPath
    from chaindyn_cli.model.spec import load_specs

    folders = [path for path in spec_files if not isinstance(path, StdinPath) and path.is_dir()]
    read: dict[str, Any] = {}  # what the first checks read, each reported with the others' problems

    def no_folders() -> None:
        if folders:
            raise ChaindynError(
                "\n".join(
                    f"{path}: is a folder; to derive every spec in it: chaindyn regenerate --specs {path} --out DIR"
                    for path in folders
                )
            )

    _preflight(
        no_folders,
        lambda: read.update(chosen=pipeline.parse_formats(formats)),
        lambda: read.update(stamps=pipeline.Stamps.now()),
        lambda: read.update(specs=load_specs([path for path in spec_files if path not in folders])),
    )
    chosen, stamps, specs = read["chosen"], read["stamps"], read["specs"]
    folder = out_dir if out_dir is not None else Path(".")
    chain_jobs = pipeline.jobs_for(specs)
    # a PDF is the .tex compiled: derived in the build like it (the closed form, its limit, a worker's memory
    # guard), whether or not the .tex itself is asked for
    built_formats = (*chosen, "tex") if pdf and "tex" not in chosen else chosen
    closed_form = [spec for spec in specs if pipeline.needs_closed_form(spec, built_formats)]
    _preflight(  # the files and names the run plans (one clashing with another's) with the other problems
        lambda: read.update(planned=pipeline.planned_files(chain_jobs, chosen, documents=False)),
        lambda: budget.check_links(closed_form, None if no_limit else max_links),
        lambda: writer.check_writable(folder),
        lambda: writer.check_paths(folder, read["planned"], inputs=list(spec_files)) if "planned" in read else None,
    )
    planned = read["planned"]
    outputs = _build(
        chain_jobs,
        built_formats,
        stamps=stamps,
        jobs=1,
        store=None,
        limit=not no_limit,
        quiet=quiet,
        show_progress=any(pipeline.estimate_seconds(s, built_formats) > budget.WORKER_SECONDS for s in specs),
        label="deriving",
    )
    wanted = set(planned)
    for output in outputs:  # a .tex made only for the PDF is not written
        output.files = {name: text for name, text in output.files.items() if name in wanted}
    files: dict[str, str | bytes] = {name: text for output in outputs for name, text in output.files.items()}
    overfull: dict[str, int] = {}  # chain -> lines of its PDF wider than the page
    with writer.locked(folder, waiting=_say(quiet)):
        settled = pipeline.settle_stamps(files, folder, stamps)
        for output in outputs:  # after the stamps are settled: a PDF bears its documents' stamp
            stamp = pipeline.settled_stamp(output.spec, files, settled, stamps)
            if pdf:
                d = output.derivation
                assert d is not None  # built with tex: the closed form
                name = d.spec.name
                label = f"{output.spec.source or name}: {name}.pdf"

                built = None
                # no document keeps a stamp (none written, or all new): the PDF on disk has its own, kept
                # where the PDF built with it is that file (a clock stamp alone made every run another PDF)
                earlier = pipeline.earlier_pdf(folder / f"{name}.pdf") if stamp == stamps.clock else None
                if earlier is not None and earlier[0] != stamp:
                    again = _chain_pdf(d, earlier[0], label)
                    if again.data == earlier[1]:
                        built, stamp = again, earlier[0]
                built = built or _chain_pdf(d, stamp, label)
                settled[f"{name}.pdf"], overfull[name] = built.data, len(built.overfull)
            pipeline.share_stamp(output.spec, files, settled, stamps, stamp)  # new documents beside kept files
        files = settled
        writer.check_paths(folder, sorted(files))  # again: --pdf adds files, and the folder may have changed
        owners = {name: output.spec.name for output in outputs for name in output.files}
        changed = set(writer.write_files(folder, files, keep_theirs=not force, owners=owners))
        # a chain's Octave code is its set of routine files: an earlier run's routine it no longer gets goes
        stale = (
            {output.spec.name: writer.stale_routines(folder, output.spec.name, output.files) for output in outputs}
            if "m" in chosen
            else {}
        )
        writer.remove_files(folder, [path for paths in stale.values() for path in paths])
    if quiet:
        return
    from chaindyn_cli.publish import notation

    where = str(folder) if out_dir is not None else f"the current folder ({Path.cwd()})"
    for output in outputs:
        spec, d = output.spec, output.derivation
        if d is None:
            beyond = not no_limit and spec.numlinks > max_links  # the closed form is then refused by the limit
            lift = f" and --max-links {spec.numlinks}" if beyond else ""
            sizes = (
                f"code from the recursions (no closed form beyond {pipeline.CLOSED_FORM_MAX_LINKS} links for code"
                f" alone, so no base regressors or parameters: add json to --format{lift} for them)"
            )
        else:
            sizes = ", ".join(f"{name} {d.matrices[name].rows}x{d.matrices[name].cols}" for name in d.published)
        click.echo(
            f"{spec.name}: {notation.type_text(spec)}  {spec.numlinks} link{'s' * (spec.numlinks != 1)}; {sizes}"
        )
        click.echo(f"  parameters p: {', '.join(output.parameters) or 'none'}")
        names = [*output.files, *([f"{spec.name}.pdf"] if pdf else [])]
        wrote = [n for n in names if folder / n in changed]
        kept = [n for n in names if folder / n not in changed]
        line = f"  wrote {', '.join(wrote)} in {where}" if wrote else f"  in {where}"
        click.echo(line + (f"; unchanged: {', '.join(kept)}" if kept else ""))
        if stale.get(spec.name):
            removed = ", ".join(path.name for path in stale[spec.name])
            click.echo(f"  removed {removed}: Octave routines of an earlier run that this one does not write")
        if overfull.get(spec.name):
            click.echo(f"  {spec.name}.pdf: {overfull[spec.name]} overfull boxes (lines wider than the page)")


def _chain_pdf(derivation: Derivation, stamp: str, label: str) -> BuiltPdf:
    """A chain's own PDF, its documents stamped with `stamp`; `label` names it in messages."""
    from chaindyn_cli.publish import latex, render

    name = derivation.spec.name
    sources = {
        f"{name}.tex": render.render_chain(derivation, "tex", stamp),
        f"{name}-standalone.tex": render.render_standalone(derivation, stamp),
    }
    return latex.build_pdf(sources, f"{name}-standalone.tex", name=label)


def _document_set_options(command: Callable[..., None]) -> Callable[..., None]:
    """--specs, --out and --jobs, shared by regenerate and diff."""
    for option in reversed(
        (
            click.option("--specs", "specs_dir", type=FOLDER, default=Path("specs"), show_default=True),
            click.option("--out", "out_dir", type=FOLDER, default=Path("output"), show_default=True),
            click.option("--jobs", "-j", type=_IntRange(min=1), default=None, help="Worker processes [default: cores]"),
        )
    ):
        command = option(command)
    return command


def _cache_folder(ctx: click.Context, param: click.Parameter, value: str | None) -> Path | None:
    """--cache's folder; an empty one (--cache "$UNSET") would be the current folder, filled unasked."""
    if value is not None and not value.strip():
        raise click.BadParameter("an empty path names no folder (leave --cache out for the default)")
    return Path(value) if value is not None else None


def _cache_options(command: Callable[..., None]) -> Callable[..., None]:
    command = click.option("--no-cache", is_flag=True, help="Derive every chain afresh.")(command)
    return click.option(
        "--cache",
        "cache_dir",
        type=click.Path(),
        default=None,
        callback=_cache_folder,
        help=(
            "Cache folder, safe to delete [default: $CHAINDYN_CACHE_DIR, else $XDG_CACHE_HOME/chaindyn or"
            " ~/.cache/chaindyn]"
        ),
    )(command)


@main.command()
@_document_set_options
@click.option("--pdf", is_flag=True, help="Also compile each master document to PDF with pdflatex.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar, no summary.")
@click.option(
    "--prune", is_flag=True, help="Remove the files of the set that no spec produces (specs removed or renamed)."
)
@click.option("--force", is_flag=True, help=FORCE_HELP)
@_cache_options
@_limit_options
def regenerate(
    specs_dir: Path,
    out_dir: Path,
    jobs: int | None,
    pdf: bool,
    quiet: bool,
    prune: bool,
    force: bool,
    cache_dir: Path | None,
    no_cache: bool,
    max_links: int,
    no_limit: bool,
) -> None:
    """Regenerate the whole document set: every chain, master documents and indexes.

    Unchanged chains come from the cache; unchanged files are not rewritten (a file that would differ only
    in a clock date stamp keeps its own). The files that changed are named.

    \b
    Example:
      chaindyn regenerate --specs specs --out output --jobs 2 --pdf
    """
    from chaindyn_cli import pipeline, writer
    from chaindyn_cli.model import budget

    stamps, chain_jobs = _stamps_and_jobs(specs_dir)
    _preflight(
        lambda: budget.check_links([job.spec for job in chain_jobs], None if no_limit else max_links),
        lambda: writer.check_writable(out_dir),
        lambda: writer.check_paths(
            out_dir,
            pipeline.planned_files(chain_jobs, pipeline.REGENERATE_FORMATS, documents=True),
            inputs=[job.spec_path for job in chain_jobs],
        ),
    )
    store = _open_cache(no_cache, cache_dir)
    files = _document_set(chain_jobs, stamps, jobs, store, no_limit, quiet, True)
    _close_cache(store, cache_dir)
    with writer.locked(out_dir, waiting=_say(quiet)):
        settled = pipeline.settle_stamps(files, out_dir, stamps)
        pipeline.share_chain_stamps(chain_jobs, files, settled, stamps)
        files = settled
        built = _master_pdfs(files, out_dir) if pdf else {}  # before anything is written: all or nothing
        files = {**files, **{relative: build.data for relative, build in built.items()}}
        writer.check_paths(out_dir, sorted(files))  # again: --pdf adds files, and the folder may have changed
        changed = writer.write_files(out_dir, files, keep_theirs=not force)
        stale = writer.stale_files(out_dir, files)
        if prune:
            writer.remove_files(out_dir, stale)
    if stale and (prune or not quiet):  # files left behind keep diff failing: say so even without --prune
        where = f"{len(stale)} file{'s' if len(stale) != 1 else ''} in {out_dir} that no spec produces"
        click.echo(
            f"removed {where}" if prune else f"chaindyn: {where} (regenerate --prune removes them)", err=not prune
        )
    if not quiet:
        for relative, build in built.items():
            overfull = f", {len(build.overfull)} overfull boxes" if build.overfull else ""
            click.echo(f"built {out_dir / relative} ({build.pages} pages{overfull})")
        for path in changed[:SHOWN_FILES]:
            click.echo(f"wrote {path}")
        if len(changed) > SHOWN_FILES:
            click.echo(f"... and {len(changed) - SHOWN_FILES} more")
        chains = f"{len(chain_jobs)} chain{'s' if len(chain_jobs) != 1 else ''}"
        click.echo(f"{chains}, {len(files)} files in {out_dir}; {len(changed)} changed")


@main.command()
@_document_set_options
@click.option(
    "--reference",
    "reference_dir",
    type=FOLDER,
    default=None,
    help="Compare published .tex documents in this folder with our derivation instead.",
)
@click.option("--seed", type=_Int(), default=0, show_default=True, help="Seed of the random test points.")
@_cache_options
@_limit_options
def diff(
    specs_dir: Path,
    out_dir: Path,
    reference_dir: Path | None,
    jobs: int | None,
    seed: int,
    cache_dir: Path | None,
    no_cache: bool,
    max_links: int,
    no_limit: bool,
) -> None:
    """Regenerate in memory and compare with the files on disk (exit 1 when regenerate would change any).

    For every matrix, entries that differ in meaning are told apart from layout-only changes. A file that
    differs only in its date stamp counts when the stamp comes from the spec or SOURCE_DATE_EPOCH (regenerate
    would rewrite it), not when it comes from the clock (regenerate keeps it). With --reference, published
    documents are checked entry by entry; one named after a spec that cannot be read, has an undefined entry
    or lacks a matrix is bad input (exit 2), one named after no spec is skipped.

    \b
    Examples:
      chaindyn diff
      chaindyn diff --reference ../shared/reference/threelink
    """
    from chaindyn_cli import pipeline, writer
    from chaindyn_cli.check import compare
    from chaindyn_cli.model import budget

    if reference_dir is not None:  # they were dropped in silence: --out named no folder the check reads
        ctx = click.get_current_context()
        unused = [
            f"--{name.replace('_dir', '').replace('_', '-')}"
            for name in ("out_dir", "jobs", "cache_dir", "no_cache")
            if ctx.get_parameter_source(name) not in (None, click.core.ParameterSource.DEFAULT)
        ]
        if unused:
            raise click.UsageError(
                f"{', '.join(unused)}: not used with --reference, which reads the published documents and derives"
                " each chain once, uncached"
            )
    stamps, chain_jobs = _stamps_and_jobs(specs_dir)
    checks = [lambda: budget.check_links([job.spec for job in chain_jobs], None if no_limit else max_links)]
    if reference_dir is None:
        checks.append(lambda: _check_compared_folder(out_dir))
        checks.append(lambda: pipeline.planned_files(chain_jobs, pipeline.REGENERATE_FORMATS, documents=True))
    _preflight(*checks)
    if reference_dir is not None:
        specs = {job.spec.name: job.spec for job in chain_jobs}
        report, differs = compare.compare_reference(specs, specs_dir, reference_dir, seed=seed)
    else:
        store = _open_cache(no_cache, cache_dir)
        files = pipeline.settle_stamps(
            _document_set(chain_jobs, stamps, jobs, store, no_limit, False, False), out_dir, stamps
        )
        _close_cache(store, cache_dir)
        written = {stamps.clock, *(stamps.of(job.spec) for job in chain_jobs)}
        stale = writer.stale_files(out_dir, files)
        report, differs = compare.compare_committed(
            files, specs_dir, out_dir, seed=seed, stamps=sorted(written), stale=stale
        )
    click.echo(report, nl=not report.endswith("\n"))
    sys.exit(EXIT_DIFFERENCES if differs else 0)


@main.command()
@click.argument("spec_file", metavar="SPEC", type=PATH_ARGUMENT)
@click.argument("data_file", metavar="DATA.csv", type=PATH_ARGUMENT)
@click.option(
    "--value",
    "values",
    multiple=True,
    metavar="NAME=NUMBER",
    help="Fix a parameter (every length must have a number); repeatable.",
)
@click.option(
    "--gravity",
    metavar="GX,GY,GZ",
    default=None,
    help="Upward acceleration of the base in m/s^2, unless DATA.csv has columns g_x, g_y, g_z"
    " [default: 9.81 along the spec's gravity axis, z when it is 'all'].",
)
@click.option(
    "--friction",
    metavar="KINDS",
    multiple=True,
    callback=_joined,
    help="Also estimate joint friction: viscous (Fv_i qd_i), coulomb (Fc_i sign(qd_i)), offset (Fo_i, a torque"
    " bias) or several, comma-separated (viscous,coulomb).",
)
@click.option(
    "--armature",
    is_flag=True,
    help="Also estimate each joint's rotor inertia Ia_i (tau_i + Ia_i qdd_i); where it cannot be told from the"
    " link's inertia (a joint on the base) it regroups into ZZ_iR.",
)
@click.option(
    "--weighted",
    is_flag=True,
    help="Weighted least squares: each joint's equations by 1 / its residual deviation (joints measured with"
    " different noise).",
)
@click.option(
    "--ignore-columns",
    metavar="NAMES",
    multiple=True,
    callback=_joined,
    help="Columns of DATA.csv to read past, comma-separated (a log's motor currents: current1,current2).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON, for scripts.")
def identify(
    spec_file: Path,
    data_file: Path,
    values: tuple[str, ...],
    gravity: str | None,
    friction: str | None,
    armature: bool,
    weighted: bool,
    ignore_columns: str | None,
    as_json: bool,
) -> None:
    """Estimate a chain's base parameters from measured samples by least squares.

    DATA.csv has a header line naming the columns q1..qn, qd1..qdn, qdd1..qddn, tau1..taun (rad, rad/s,
    rad/s^2, N m; any order), optionally g_x, g_y, g_z; one sample per line. Prints each base parameter's
    estimate, standard deviation and definition, and the condition number of the stacked Y_b.

    \b
    Example:
      chaindyn identify specs/threelink/dneplanar3.yaml samples.csv --value L_1=0.4 --value L_2=0.3
      chaindyn identify arm.yaml measured.csv --friction viscous,coulomb --armature
    """
    from chaindyn_cli import identify as identification
    from chaindyn_cli.model.spec import load_spec

    result = identification.identify_file(
        load_spec(spec_file), data_file, values, gravity, friction, armature, weighted, ignore_columns
    )
    click.echo(identification.render_json(result) if as_json else identification.render_text(result), nl=False)


def _joint_locks(text: str) -> dict[str, Fraction]:
    """import --lock wrist_1=-90,wrist_2: joint names with angles in degrees (0 where none is given); the
    import names the ones its URDF does not have."""
    from fractions import Fraction

    from chaindyn_cli.model.spec import joint_list

    items, problems = joint_list(text, "--lock")
    locks: dict[str, Fraction] = {}
    for key, degrees, written in items:
        if key in locks:
            problems.append(f"--lock {written!r}: {key} is given twice")
        else:
            locks[key] = degrees if degrees is not None else Fraction(0)
    if problems:
        raise ChaindynError("\n".join(problems))
    return locks


def _check_compared_folder(out_dir: Path) -> None:
    """diff reads the document set from out_dir: a file there is a mistake, not a set of missing files."""
    if out_dir.exists() and not out_dir.is_dir():
        raise ChaindynError(f"{out_dir}: the output path exists and is not a folder")


def _dash_is_stdout(ctx: click.Context, param: click.Parameter, value: Path | None) -> Path | None:
    """-o -: standard output, as the default is (not a file named `-`)."""
    return None if value is not None and str(value) == "-" else value


def _out_option(what: str) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """-o/--out of import and export: a file, or standard output (the default, or -)."""
    return click.option(
        "-o",
        "--out",
        "out_file",
        type=FILE,
        callback=_dash_is_stdout,
        default=None,
        help=f"{what}; - for stdout [default: stdout]",
    )


def _write_or_print(text: str, out_file: Path | None, source: Path, force: bool) -> bool:
    """The text to a file (atomically, through the writer) or, without -o, to standard output; never over
    the file it was made from, and over a different file only with --force: a spec or URDF written once is
    often edited by hand, and a second import would lose the edits. Whether the file changed (a file already
    holding the text is not rewritten: import said 'wrote' of it all the same)."""
    if out_file is None:
        click.echo(text, nl=False)
        return True
    from chaindyn_cli import writer

    folder = out_file.parent if str(out_file.parent) else Path(".")
    writer.check_writable(folder)
    writer.check_paths(folder, [out_file.name], inputs=[source])
    if not force and writer.differing(folder, {out_file.name: text}):
        raise ChaindynError(f"{out_file}: exists and differs from what this run writes; not replaced without --force")
    return bool(writer.write_files(folder, {out_file.name: text}))


def _a_number(value: float) -> float:
    """The value, refused if it is nan: click's FloatRange lets nan through (every comparison with it is false)."""
    if math.isnan(value):
        raise click.BadParameter("nan is not a number of radians (give one in 0..0.1, e.g. 1e-4)")
    return value


@main.command("import")
@click.argument("urdf_file", metavar="ROBOT.urdf", type=PATH_ARGUMENT)
@click.option(
    "--joints",
    multiple=True,
    callback=_joined,
    metavar="NAMES",
    help="Comma-separated joints to keep moving; the rest lock.",
)
@click.option("--tip", default=None, metavar="LINK", help="The revolute joints from the root to this link.")
@_out_option("Spec file")
@click.option("--name", default=None, help="The chain's name and title [default: the robot's name].")
@click.option(
    "--symbolic",
    is_flag=True,
    help="Leave the robot's numbers out (as a comment), at: coordinates too (xat<i>, ...); zeros and zero:"
    " angles stay.",
)
@click.option(
    "--symbolic-inertia",
    is_flag=True,
    help="Leave only the masses, COGs and inertias out: what `chaindyn identify` estimates.",
)
@click.option(
    "--lock",
    "lock_text",
    multiple=True,
    callback=_joined,
    metavar="JOINT[=DEG],...",
    help="Hold these joints (at 0, or at the angle in degrees) and merge their bodies: a wrist at a working pose.",
)
@click.option(
    "--free-zeros",
    is_flag=True,
    help="With --symbolic or --symbolic-inertia: the file's zero COG coordinates and inertias become parameters"
    " too (identification then estimates them instead of fixing them at the CAD file's 0).",
)
@click.option(
    "--tolerance",
    type=_FloatRange(min=0, max=0.1),
    callback=lambda _ctx, _param, value: _a_number(value),
    default=1e-4,
    show_default=True,
    help="Radians within which an angle of the file counts as a multiple of 90 degrees.",
)
@click.option("--force", is_flag=True, help="Replace a different file already at -o (your edits to it).")
@click.option("--quiet", "-q", is_flag=True, help="No summary (warnings and errors are still printed).")
def import_command(
    urdf_file: Path,
    joints: str | None,
    tip: str | None,
    out_file: Path | None,
    name: str | None,
    symbolic: bool,
    symbolic_inertia: bool,
    free_zeros: bool,
    lock_text: str | None,
    tolerance: float,
    force: bool,
    quiet: bool,
) -> None:
    """Read a URDF robot into a chain spec (theta_i are the URDF joint positions; gravity along its root axes).

    Its revolute and continuous joints from the root to the tip (or the named ones) move; every other joint
    locks at zero and its bodies merge into the body above (mass, COG and inertia combined exactly). The
    robot's numbers go under values:, so `chaindyn derive` gives its equations and code.

    \b
    Example:
      chaindyn import ur5_robot.urdf -o ur5.yaml
      chaindyn import so101.urdf --joints shoulder_pan,shoulder_lift,elbow_flex --symbolic -o so101_3.yaml
      chaindyn import ur5_robot.urdf --tip wrist_1_link --symbolic-inertia -o ur5_identify.yaml
    """
    from chaindyn_cli.model import urdf

    if joints is not None and tip is not None:
        raise click.UsageError("give --joints or --tip, not both")
    if symbolic and symbolic_inertia:
        raise click.UsageError("give --symbolic or --symbolic-inertia, not both")
    names = [j.strip() for j in joints.split(",") if j.strip()] if joints is not None else None
    imported = urdf.import_urdf(
        urdf_file,
        joints=names,
        tip=tip,
        name=name,
        symbolic=symbolic,
        tolerance=tolerance,
        symbolic_inertia=symbolic_inertia,
        out=out_file,
        free_zeros=free_zeros,
        locks=_joint_locks(lock_text) if lock_text is not None else None,
    )
    written = _write_or_print(imported.text, out_file, urdf_file, force)
    pattern = " ".join(imported.relations[1:]) or "one joint"
    counted = lambda count, what: f"{count} {what if count == 1 else what.replace('joint', 'joints')}"
    shown = str(urdf_file) if urdf.from_pipe(str(urdf_file)) else urdf_file.name  # /dev/fd/63, not 63
    say = _say(quiet, prefix="")
    say(
        f"{shown}: {counted(len(imported.joints), 'joint')} ({', '.join(imported.joints)}); relations"
        f" {pattern}; {counted(len(imported.locked), 'fixed or locked joint')} merged"
        + ((f"; wrote {out_file}" if written else f"; {out_file} unchanged") if out_file else "")
    )
    for warning in imported.warnings:  # with -q too, as derive's and regenerate's
        click.echo(f"chaindyn: warning: {warning}", err=True)
    if imported.rounded:
        say(f"  {len(imported.rounded)} moments of inertia a round-off below zero (above -1e-12 kg m^2) read as 0")
    if imported.snapped:
        worst = max(error for _, error in imported.snapped)
        say(
            f"  {len(imported.snapped)} angles within {tolerance:g} rad of a multiple of 90 deg read as that multiple"
            f" (largest difference {worst:.2g} rad)"
        )


@main.command("export")
@click.argument("spec_file", metavar="SPEC", type=PATH_ARGUMENT)
@click.option("--urdf", "as_urdf", is_flag=True, required=True, help="Write a URDF (the one export there is).")
@_out_option("File")
@click.option("--set", "settings", multiple=True, metavar="NAME=VALUE", help="A number for a parameter; repeatable.")
@click.option("--force", is_flag=True, help="Replace a different file already at -o (your edits to it).")
def export_command(
    spec_file: Path, as_urdf: bool, out_file: Path | None, settings: tuple[str, ...], force: bool
) -> None:
    """Write a chain as a URDF that Pinocchio and MuJoCo load, with numbers for every parameter.

    The numbers come from the spec's values: and --set NAME=VALUE (which wins).

    \b
    Example:
      chaindyn export specs/twolink/dnepar2.yaml --urdf -o dnepar2.urdf \\
        --set L_1=0.5 --set Lcog1=0.25 --set m_1=2 --set Lcog2=0.2 --set m_2=1
    """

    from chaindyn_cli.model import urdf
    from chaindyn_cli.model.spec import load_spec, split_setting, value_rule

    values: dict[str, Fraction] = {}
    problems = []
    for setting in settings:
        parsed = split_setting(setting)
        if parsed is None or parsed[1] is None:
            problems.append(f"--set {setting!r}: expected NAME=NUMBER, e.g. L_1=0.425")
            continue
        key, exact = parsed
        if isinstance(exact, str):
            problems.append(f"--set {setting!r}: {exact}")
            continue
        if key in values:
            problems.append(f"--set {setting!r}: {key} is given twice")
            continue
        values[key] = exact
        if (rule := value_rule(key, exact)) is not None:
            problems.append(f"--set {setting!r}: {rule}")
    try:
        spec = load_spec(spec_file)
    except ChaindynError as exc:  # reported with the --set problems, all at once
        problems.append(str(exc))
    if problems:
        raise ChaindynError("\n".join(problems))
    idle: list[str] = []
    if missing := urdf.missing_numbers(spec, values):  # say which of them change no torque (the error names them)
        from chaindyn_cli.engine.regressor import torque_parameter_names

        torque = set(torque_parameter_names(spec))
        idle = [name for name in missing if name not in torque]
    warnings: list[str] = []
    _write_or_print(urdf.export_urdf(spec, values, idle, warnings), out_file, spec_file, force)
    for warning in warnings:
        click.echo(f"chaindyn: warning: {warning}", err=True)
    for name in urdf.unused_by_urdf(spec, values):  # a number that changes nothing should not pass unseen
        click.echo(
            f"chaindyn: --set {name}: no effect on this chain's URDF (no joint, COG or inertia uses it)", err=True
        )


@main.command("family")
@click.option(
    "--links",
    "links",
    type=_IntRange(min=1, max=7),
    required=True,
    help="Links per chain, at most 7 (20,875 chains; 8 would be 142,773, each past derive's limit of 7 links).",
)
@click.option("--out", "out_dir", type=FOLDER, default=None, help="Write the specs here.")
@click.option("--force", is_flag=True, help="Replace specs in --out that differ from the family's (your edits).")
@click.option("--quiet", "-q", is_flag=True, help="No summary line (the chains are still listed without --out).")
def family_command(links: int, out_dir: Path | None, force: bool, quiet: bool) -> None:
    """Every distinct chain of the family's rules with that many links, unbranched and branched.

    Without --out, lists them; with it, writes one spec per chain (<name>.yaml) for `chaindyn regenerate`.
    A spec already there that differs (one you edited) is not replaced without --force.

    \b
    Example:
      chaindyn family --links 4 --out specs/fourlink && chaindyn regenerate
    """
    from chaindyn_cli.model import family

    if force and out_dir is None:
        raise ChaindynError("--force replaces specs in the folder --out names; without --out nothing is written")
    chains = family.family(links)
    branched = sum(chain.is_branched for chain in chains)
    if out_dir is None:
        for chain in chains:
            click.echo(f"{chain.name}  parents {' '.join(map(str, chain.parents))}")
    else:
        from chaindyn_cli import writer

        writer.check_writable(out_dir)
        writer.check_paths(out_dir, [f"{chain.name}.yaml" for chain in chains])
        with writer.locked(out_dir):
            # a spec already there keeps its date stamp: written on another day, it is still the family's
            files = {
                f"{chain.name}.yaml": family.spec_text(chain, family.stamp_of(out_dir / f"{chain.name}.yaml"))
                for chain in chains
            }
            edited = [] if force else writer.differing(out_dir, files)
            if edited:
                raise ChaindynError(
                    "\n".join(f"{p}: differs from the family's spec; not replaced without --force" for p in edited)
                )
            written = writer.write_files(out_dir, files)
    if quiet:
        return
    where = f" in {out_dir}" if out_dir is not None else ""
    click.echo(
        f"{len(chains)} chain{'s' * (len(chains) != 1)} of {links} link{'s' * (links != 1)}{where}:"
        f" {len(chains) - branched} unbranched, {branched} branched"
        + (f"; {len(written)} written, {len(chains) - len(written)} unchanged" if out_dir is not None else "")
    )


@main.command("reduce")
@click.argument("model", metavar="MODEL", type=PATH_ARGUMENT)
@click.option(
    "--lock", multiple=True, callback=_joined, metavar="JOINTS[=DEG]", help="Joints to lock, e.g. 4,5=90,wrist_3_joint."
)
@click.option(
    "--massless",
    multiple=True,
    callback=_joined,
    metavar="LINKS",
    help=(
        "Links without mass (by their joint's number or name), e.g. 5,6; bodies --lock puts onto them keep"
        " theirs, but a URDF's fixed joints are merged into their link on import, and go with it."
    ),
)
@click.option("--ideal", is_flag=True, help="Leave out what the family has no place for (offsets along axes, ...).")
@click.option("--tip", default=None, metavar="LINK", help="For a URDF model: its joints from the root to this link.")
@click.option(
    "--joints",
    multiple=True,
    callback=_joined,
    metavar="NAMES",
    help="For a URDF model: the joints to keep (commas), as import's; the others, a prismatic torso too, fixed at 0.",
)
@click.option("--equations", type=INPUT_FILE, default=None, help="Your equations of MODEL (.tex).")
@click.option("--family", "family_name", default=None, metavar="NAME", help="The family chain it must reduce to.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON, for scripts.")
@functools.partial(_limit_options, limits_help=_REDUCE_LIMITS_HELP)
def reduce_command(
    model: Path,
    lock: str | None,
    massless: str | None,
    ideal: bool,
    tip: str | None,
    joints: str | None,
    equations: Path | None,
    family_name: str | None,
    as_json: bool,
    max_links: int,
    no_limit: bool,
) -> None:
    """Which chain of the family does MODEL reduce to, with these joints locked and links massless?

    MODEL is a spec or a URDF (named without a suffix, as a pipe is: a URDF where it starts with '<', else a
    spec). Says the family chain (one of the 18, or the family's chain of that many links
    and that tree), the mapping (joint to joint, axis flips, zero-angle offsets, the family's parameters as
    the model's), and proves it: the family chain with the mapping substituted has the model's M, C, B and G,
    exactly (or numerically where an offset is no quarter turn). Where it does not reduce, says why and how
    much that matters. With --equations, your own equations of MODEL (the % lines of a .tex in the published
    layout) are reduced the same way and checked entry by entry. MODEL may also be such a .tex alone, with
    --family naming the chain its remaining links must be (parameters by the family's names).

    Exit codes: 0 reduces, 1 does not, 2 bad input (also equations with an undefined entry or a matrix left
    out: they cannot be checked).

    \b
    Examples:
      chaindyn reduce ur5_robot.urdf --lock wrist_1_joint,wrist_2_joint,wrist_3_joint --ideal
      chaindyn reduce tiago.urdf --joints arm_1_joint,arm_2_joint,arm_3_joint,arm_4_joint --lock 4 --ideal
      chaindyn reduce arm4.yaml --lock 4 --massless 4
      chaindyn reduce my4link.tex --family dneperppar3 --lock 4 --massless 4
    """
    from chaindyn_cli.check import reduce_command as reduction

    if model.suffix.lower() == ".tex":
        if family_name is None:
            raise click.UsageError("equations alone (.tex) need --family NAME: the chain they must reduce to")
        ctx = click.get_current_context()
        model_only = ("equations", "ideal", "tip", "joints", "max_links", "no_limit")
        given = [
            f"--{name.replace('_', '-')}"
            for name in model_only
            if ctx.get_parameter_source(name) not in (None, click.core.ParameterSource.DEFAULT)
        ]
        if given:  # they were dropped in silence: --equations unread, --tip with --joints accepted
            raise click.UsageError(
                f"{', '.join(given)}: for a model (a spec or URDF); equations alone (.tex) take --family, --lock,"
                " --massless and --json"
            )
        alone = reduction.run_equations(model, family_name, lock, massless)
        render = reduction.render_equations_json if as_json else reduction.render_equations_text
        click.echo(render(alone), nl=False)
        sys.exit(0 if alone.reduces else EXIT_DIFFERENCES)
    if joints is not None and tip is not None:
        raise click.UsageError("give --joints or --tip, not both")
    report = reduction.run(
        model,
        lock,
        massless,
        ideal,
        tip=tip,
        joints=[j.strip() for j in joints.split(",") if j.strip()] if joints is not None else None,
        equations=equations,
        family_name=family_name,
        max_links=None if no_limit else max_links,
    )
    for warning in report.warnings:
        click.echo(f"chaindyn: warning: {warning}", err=True)
    click.echo(reduction.render_json(report) if as_json else reduction.render_text(report), nl=False)
    sys.exit(0 if report.reduces else EXIT_DIFFERENCES)
