"""The only module that writes documents to disk: checked first, all or nothing, locked, with honest modes.

A run writes in two phases under an exclusive lock on the output folder: every changed file goes to a
temporary file beside its target first; only when all of them are written are they renamed into place. A
failure in the first phase removes the temporary files (and the folders it created), so nothing changes;
the second phase is a series of renames. New files get the mode the umask gives, replaced files keep
theirs. Temporary files are named `.<file>.chaindyn-<pid>-<random>.tmp`; the next run removes any that a
killed run left: those whose PID no longer runs. The lock is on the output folder alone, so a live run that
writes to a folder below it (derive --out output/threelink beside regenerate --out output) may own one.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import secrets
import shutil
import signal
import stat
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path

from chaindyn_cli.engine import names as names_
from chaindyn_cli.errors import OutputError
from chaindyn_cli.export import CODE_SUFFIXES
from chaindyn_cli.model import processes
from chaindyn_cli.model.inputs import InputError, read_bytes

_TEMPORARY = re.compile(r"\..+\.chaindyn-(?P<pid>\d+)-[0-9a-f]+\.tmp")
# What a temporary name adds to its target's: "." + ".chaindyn-<pid>-<8 hex>.tmp" (pids up to 7 digits)
_TEMPORARY_EXTRA = len(".") + len(".chaindyn-") + 7 + len("-") + 8 + len(".tmp")


class InterruptedAfterWriting(KeyboardInterrupt):
    """Ctrl-C that arrived while the files were renamed into place: the set was completed first."""


class Terminated(KeyboardInterrupt):
    """SIGTERM (timeout, kill, a service manager): stops the run as Ctrl-C does, cleaning up the same way."""


class TerminatedAfterWriting(InterruptedAfterWriting, Terminated):
    """SIGTERM that arrived while the files were renamed into place: the set was completed first, and the run
    ends as terminated (exit 143), not as interrupted."""


#: How many write_files calls of this process have put their whole set in place: what an interrupt that
#: arrives afterwards (while the run prints its summary) can truthfully say was written.
completed_writes = 0


def _stat(path: Path) -> os.stat_result | None:
    """os.stat, or None for a path that does not exist or is too long to look up."""
    try:
        return os.stat(path)
    except (OSError, ValueError):
        return None


def _lstat(path: str) -> os.stat_result | None:
    """os.lstat: the path itself, a symbolic link as a link; None as _stat."""
    try:
        return os.lstat(path)
    except (OSError, ValueError):
        return None


def _exists(path: Path) -> bool:
    """Like Path.exists, but a path too long to look up does not exist either."""
    return _stat(path) is not None


def _existing_ancestor(folder: Path) -> Path:
    path = folder.absolute()
    while not _exists(path) and path != path.parent:
        path = path.parent
    return path


def check_writable(folder: Path) -> None:
    """Fail before any work is done when the output folder could not be created or written; creates nothing."""
    if _exists(folder):
        if not folder.is_dir():
            raise OutputError(f"{folder}: the output path exists and is not a folder")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{folder}: the output folder is not writable")
        return
    ancestor = _existing_ancestor(folder)
    if not ancestor.is_dir():
        raise OutputError(f"{folder}: cannot create the output folder: {ancestor} is not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{folder}: cannot create the output folder: {ancestor} is not writable")


def _limit(folder: Path, name: str, default: int) -> int:
    with contextlib.suppress(OSError, ValueError, AttributeError):
        return os.pathconf(folder, name)
    return default


def _file_on_the_way(folder: Path, where: str) -> Path | None:
    """The first of folder/where's folders (from the top) that exists and is not a folder."""
    parent = folder
    for part in Path(where).parts:
        parent = parent / part
        found = _stat(parent)
        if found is not None and not stat.S_ISDIR(found.st_mode):
            return parent
    return None


def check_paths(folder: Path, relatives: Sequence[str], inputs: Sequence[Path] = ()) -> None:
    """Every problem with the paths a run will write, at once, before anything is written: names too long
    for the file system, paths too long, a folder where a file goes or a file where a folder goes, a path
    that is no regular file (a symbolic link, which the rename would replace by a file; a FIFO, a device),
    and a file the run reads (a spec, a URDF) that it would replace.

    One stat per target and per folder: the document set has thousands of files and a hundred inputs, and a
    warm regenerate does little else (inputs are known by device and inode, not compared pairwise)."""
    read = {(st.st_dev, st.st_ino) for st in map(_stat, inputs) if st is not None and stat.S_ISREG(st.st_mode)}
    base = _existing_ancestor(folder)
    name_max = _limit(base, "PC_NAME_MAX", 255)
    path_max = _limit(base, "PC_PATH_MAX", 4096)
    for part in folder.absolute().relative_to(base).parts:  # the folders still to be created
        size = len(part.encode("utf-8", "surrogateescape"))
        if size > name_max:
            raise OutputError(
                f"{folder}: cannot create the output folder: the name {part[:40]!r}... has {size} bytes; this "
                f"file system allows {name_max}"
            )
    absolute, here = str(folder.absolute()), str(folder)
    in_the_way: dict[str, Path | None] = {}  # a folder of relatives -> the file on its way, if one is
    problems: list[str] = []
    for relative in relatives:
        name = os.path.basename(relative).encode("utf-8", "surrogateescape")
        if len(name) + _TEMPORARY_EXTRA > name_max:
            problems.append(
                f"{folder / relative}: cannot write: the file name has {len(name)} bytes; this file system allows "
                f"{name_max - _TEMPORARY_EXTRA} (with room for the temporary file)"
            )
            continue
        if len(os.path.join(absolute, relative).encode("utf-8", "surrogateescape")) + _TEMPORARY_EXTRA >= path_max:
            problems.append(f"{folder / relative}: cannot write: the path is longer than this file system allows")
            continue
        target = os.path.join(here, relative)  # strings, not Paths: thousands of targets
        st = _lstat(target)  # the target itself: a rename would replace a link (dangling, or to a file elsewhere)
        if st is not None and stat.S_ISLNK(st.st_mode):
            st = _stat(target)  # a link to a folder or a device is named as that
            if st is None or stat.S_ISREG(st.st_mode):
                problems.append(f"{folder / relative}: cannot write: it is a symbolic link, not a regular file")
                continue
        if st is not None and stat.S_ISDIR(st.st_mode):
            problems.append(f"{folder / relative}: cannot write: a folder is in the way")
            continue
        if st is not None and not stat.S_ISREG(st.st_mode):  # renamed over, /dev/full would be gone
            problems.append(
                f"{folder / relative}: cannot write: it is not a regular file (a FIFO, a device or a socket)"
            )
            continue
        if st is not None and stat.S_ISREG(st.st_mode) and (st.st_dev, st.st_ino) in read:
            problems.append(f"{folder / relative}: cannot write: it is an input of this run, which would be lost")
            continue
        where = os.path.dirname(relative)
        if where and where not in in_the_way:
            in_the_way[where] = _file_on_the_way(folder, where)
        if where and in_the_way[where] is not None:
            problems.append(f"{folder / relative}: cannot write: {in_the_way[where]} is a file, not a folder")
    if problems:
        raise OutputError("\n".join(problems))


@contextlib.contextmanager
def locked(folder: Path, waiting: Callable[[str], None] | None = None) -> Iterator[list[Path]]:
    """Create the folder if need be and hold an exclusive lock on it, so two runs cannot interleave their files.

    Yields the folders this call created (removed again if the block fails and they are still empty). The
    lock is flock(2) on the folder itself: nothing extra is left in it, and the system releases the lock of
    a killed process.
    """
    import fcntl

    created = _make_folders(folder)
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError as exc:
        _remove_folders(created)
        raise OutputError(f"{folder}: cannot open the output folder: {exc.strerror or exc}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if waiting is not None:
                waiting(f"waiting for another chaindyn writing to {folder}")
            fcntl.flock(fd, fcntl.LOCK_EX)
        sweep(folder)
        yield created
    except BaseException:
        _remove_folders(created)
        raise
    finally:
        os.close(fd)


def _make_folders(folder: Path) -> list[Path]:
    """mkdir -p, returning the folders it made (outermost first)."""
    missing = []
    path = folder
    while not _exists(path):
        missing.append(path)
        if path == path.parent:
            break
        path = path.parent
    made = []
    for path in reversed(missing):
        try:
            path.mkdir()
        except FileExistsError:
            continue
        except OSError as exc:
            _remove_folders(made)
            raise OutputError(f"{folder}: cannot create the output folder: {exc.strerror or exc}") from None
        made.append(path)
    return made


def _remove_folders(folders: Sequence[Path]) -> None:
    for path in reversed(folders):
        with contextlib.suppress(OSError):
            path.rmdir()  # only when still empty


def sweep(folder: Path) -> None:
    """Remove temporary files a killed run left below folder: only those of a process that no longer runs. The
    lock held is on folder alone: a run writing below it (derive --out folder/threelink) holds another, and the
    temporaries it is writing are not leftovers."""
    with contextlib.suppress(OSError):
        for path in folder.rglob(".*.tmp"):
            match = _TEMPORARY.fullmatch(path.name)
            if match and not processes.alive(int(match.group("pid"))) and path.is_file():
                with contextlib.suppress(OSError):
                    path.unlink()


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: The signals that stop a run (Ctrl-C, and SIGTERM where the CLI turns it into Terminated)
_STOPPING = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def _deferred_interrupt() -> Iterator[None]:
    """Ctrl-C while files are being renamed into place waits until the set is complete, then takes effect."""
    if sys.platform == "win32" or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: received.append(signum)) for sig in _STOPPING}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if received:
        raise TerminatedAfterWriting if signal.SIGTERM in received else InterruptedAfterWriting


def differing(folder: Path, files: Mapping[str, str]) -> list[Path]:
    """The files already under folder whose content is not the text a run would write there (for outputs
    that are someone's inputs, such as specs, which a run must not replace unasked)."""
    out = []
    for relative, text in files.items():
        target = folder / relative
        data = text.encode("utf-8")
        try:
            if read_bytes(target, len(data), pipes=False) != data:
                out.append(target)
        except FileNotFoundError:
            continue
        except InputError as exc:
            if exc.errno != errno.EFBIG:  # a pipe or a device: check_paths refuses to write there
                raise OutputError(f"{target}: cannot read: {exc.strerror}") from None
            out.append(target)  # longer than the text: different
        except OSError as exc:
            raise OutputError(f"{target}: cannot read: {exc.strerror or exc}") from None
    return out


def _temporary_for(target: Path, kind: str = "") -> Path:
    """A hidden name beside target that sweep() knows for one of ours (.name[.old].chaindyn-<pid>-<hex>.tmp)."""
    return target.parent / f".{target.name}{kind}.chaindyn-{os.getpid()}-{secrets.token_hex(4)}.tmp"


def _keep_aside(target: Path, old: Path) -> None:
    """The file being replaced, kept under another name: a hard link (no copy), else a copy."""
    try:
        os.link(target, old)
    except OSError:
        shutil.copy2(target, old)


def _restore(kept: Sequence[tuple[Path | None, Path]], temporaries: Sequence[Path]) -> None:
    """Undo a set's renames (a rename failed halfway): every replaced file back, every new one gone."""
    for old, target in reversed(kept):
        with contextlib.suppress(OSError):
            if old is None:
                target.unlink()
                continue
            os.replace(old, target)  # does nothing where both are one file (a link to a target not yet replaced)
        if old is not None:
            with contextlib.suppress(OSError):
                old.unlink()
    for temporary in temporaries:
        with contextlib.suppress(OSError):
            temporary.unlink()


def write_files(
    folder: Path,
    files: Mapping[str, str | bytes],
    keep_theirs: bool = False,
    owners: Mapping[str, str] | None = None,
) -> list[Path]:
    """Write every file (relative path -> text, or bytes such as a PDF) under folder; return the paths whose
    content changed. `keep_theirs`: a different file already at a path of the set (.tex, .md, .py, ...) that
    is not chaindyn's to replace (_replaceable: the user's README.md where the index goes) is an error, all of
    them named at once, and nothing is written. `owners` (relative path -> chain name), with keep_theirs: so
    is a code file there that chaindyn wrote for another chain (code_chain), one line for each pair of
    chains: arm_base_regressor.m is chain arm's base_regressor and chain arm_base's regressor, my_arm.py
    chain my-arm's and chain my_arm's; a later derive of one replaced the other's without a word. And so is
    another chain's C code there (not replaced) that defines a name this run's C code defines (c_name_clashes):
    arm.c's arm_base_regressor beside arm_base.c's, which no program could link.

    Call with the folder locked (`locked`). All or nothing: see the module docstring.
    """
    mask = _umask()
    pending: list[tuple[Path, Path, bool]] = []  # (temporary, target, a file is there now)
    created: list[Path] = []
    theirs: list[str] = []
    others: dict[tuple[str, str], list[str]] = {}  # (the chain on disk, this run's) -> the files
    try:
        for relative, text in files.items():
            target = folder / relative
            data = text.encode("utf-8") if isinstance(text, str) else text
            try:
                found = _stat(target)
                if found is not None and not stat.S_ISREG(found.st_mode):
                    found = None  # only a file is replaced (and keeps its mode)
                if found is not None and target.read_bytes() == data:
                    continue
                ours = target.suffix in SET_SUFFIXES or target.suffix == ".pdf"  # --pdf's too
                if keep_theirs and found is not None and ours and not _replaceable(target):
                    theirs.append(f"{target}: a file chaindyn did not write is there; not replaced without --force")
                    continue
                chain = owners.get(relative) if keep_theirs and owners and found is not None else None
                there = code_chain(target) if chain is not None else None
                if there is not None and there != chain:
                    others.setdefault((there, chain), []).append(target.name)
                    continue
                replaced = found is not None
                mode = (found.st_mode & 0o7777) if found is not None else (0o666 & ~mask)
                created += _make_folders(target.parent)
                temporary = _temporary_for(target)
                pending.append((temporary, target, replaced))  # before it exists: an interrupt leaves nothing
                fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
                with os.fdopen(fd, "wb") as handle:
                    handle.write(data)
                    os.fchmod(handle.fileno(), mode)
            except OSError as exc:
                raise OutputError(f"{target}: cannot write: {exc.strerror or exc}") from None
        for (there, chain), names in others.items():
            shown = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
            where = folder / names[0] if len(names) == 1 else f"{folder}: {shown}"
            theirs.append(
                f"{where}: chain {there}'s code is there, which chain {chain}'s would replace (one file name for"
                f" both); not replaced without --force (or write the two chains to separate folders)"
            )
        if keep_theirs and owners:
            defines: dict[str, set[str]] = {}  # this run's chain -> the names its C code defines
            for relative, text in files.items():
                if Path(relative).suffix in (".c", ".h") and relative in owners and isinstance(text, str):
                    defines.setdefault(owners[relative], set()).update(c_names(text))
            theirs += c_name_clashes(folder, defines, [folder / relative for relative in files])
        if theirs:
            raise OutputError("\n".join(theirs))
    except BaseException:
        for temporary, _, _ in pending:
            with contextlib.suppress(OSError):
                temporary.unlink()
        _remove_folders(created)
        raise
    with _deferred_interrupt():
        kept: list[tuple[Path | None, Path]] = []  # (the old file's copy, or None for a new file; target)
        for index, (temporary, target, replaced) in enumerate(pending):
            try:
                old = None
                if replaced:  # kept aside until the whole set is in place: a failure restores it
                    old = _temporary_for(target, ".old")
                    _keep_aside(target, old)
                kept.append((old, target))
                os.replace(temporary, target)
            except OSError as exc:
                _restore(kept, [t for t, _, _ in pending[index:]])
                _remove_folders(created)
                raise OutputError(f"{target}: cannot write: {exc.strerror or exc}; nothing was changed") from None
        for old, _ in kept:
            if old is not None:
                with contextlib.suppress(OSError):
                    old.unlink()
    global completed_writes
    completed_writes += 1
    return [target for _, target, _ in pending]


def remove_files(folder: Path, paths: Sequence[Path]) -> None:
    """Remove files of the set no spec produces any more (regenerate --prune), and the folders that leaves
    empty below `folder` (a removed group's code/)."""
    for path in paths:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
    for parent in sorted({p.parent for p in paths}, key=lambda p: len(p.parts), reverse=True):
        while parent != folder and folder in parent.parents:
            try:
                parent.rmdir()  # only if empty
            except OSError:
                break
            parent = parent.parent


#: The kinds of file a document set holds (regenerate writes, diff compares, --prune removes).
SET_SUFFIXES = (".tex", ".org", ".md", ".json", ".svg", ".c", ".h", ".py", ".m")


#: What every file of the set says near its top (the documents' and drawings' warning, the code's header).
WRITTEN_MARKS = ("This file may get overwritten, make edits on a copy", "Generated by chaindyn")
_MARK_WITHIN = 4096  # bytes: the marks, and the chain's name, sit in the first lines


def written_by_chaindyn(path: Path) -> bool:
    """Whether chaindyn wrote the file, as far as it can tell: the mark near its top, and the file's own
    name where a file of the set names it. A chain's code, drawing, .md and .org name the chain in their
    first lines, as "arm: ..." or "(arm)" (a .m file's name adds the routine's); a chain's .tex, which
    names no chain, comes with the .org or .md of its name that is chaindyn's; a folder's master and index
    are named after the folder. So the user's copy `dnepar2-mine.tex` (with or without a copy
    `dnepar2-mine.md` beside it, which names dnepar2), or notes that quote the mark, are not the set's, and
    --prune leaves them. A drawing written before drawings had the mark is known by its title."""
    head = _head(path)
    if head is None:
        return False
    stem = path.stem
    if _old_drawing(path, head):
        return True
    if not any(mark in head for mark in WRITTEN_MARKS):
        return False
    if path.name in ("README.md", *_master_names(path.parent)):
        return True
    if path.suffix == ".tex":  # its .org or .md must be the set's too (dnepar2-mine.md, a copy, is not)
        return any(written_by_chaindyn(path.with_suffix(suffix)) for suffix in (".org", ".md"))
    names = [stem]
    if path.suffix == ".m":  # <chain>_<routine>[_many].m names its chain; dnepar2_mass_matrix_mine.m is a copy
        known = (*names_.ROUTINE_NAMES, *names_.RETIRED_ROUTINE_NAMES)
        routine = re.compile(rf"_(?:{'|'.join(map(re.escape, known))})(?:_many)?")
        names = [stem[:k] for k, char in enumerate(stem) if char == "_" and routine.fullmatch(stem[k:])]
    # "arm:", "(arm)"; code files are named by the chain's identifier (my_arm_v2.py for chain my-arm.v2), the
    # documents by its name (my_arm.md beside my-arm.md is a copy of yours)
    if path.suffix == ".md":  # the heading escapes a name's _ (`# ∥ par (Arm\_B)`): read as the name it is
        head = head.replace("\\_", "_")
    said = re.findall(r"(?<![\w.-])([\w.-]+)(?=[:)])", head)
    code = path.suffix in CODE_SUFFIXES
    return any(name in names or (code and names_.identifier(name) in names) for name in said)


#: A code file's opening line names its chain: `% arm: ...` (.m), `"""arm: ...` (.py), `/*` then ` * arm: ...`
#: (.c, .h); a chain's name has no colon (spec.py's _STEM).
_CODE_CHAIN = re.compile(r'(?:% |"""|/\*\n \* )([A-Za-z0-9][A-Za-z0-9_.-]*):')


def code_chain(path: Path) -> str | None:
    """The chain a code file of chaindyn's was written for, as its first line names it; None for any other
    file (one of the user's, a document). Files are named by the chain's identifier, which two chains can
    share: only the first line tells whose a file is (see stale_routines)."""
    if path.suffix not in CODE_SUFFIXES:
        return None
    head = _head(path)
    if head is None or not any(mark in head for mark in WRITTEN_MARKS):
        return None
    found = _CODE_CHAIN.match(head)
    return found.group(1) if found else None


#: What a C file of chaindyn's gives a whole program: its header's guard and macros (`#ifndef ARM_H`,
#: `#define ARM_N 2`), and its functions, declared in the .h and defined in the .c at the start of a line
#: (none of them static: every one is the chain's interface).
_C_MACRO = re.compile(r"^#[ \t]*(?:ifndef|define)[ \t]+([A-Za-z_]\w*)", re.MULTILINE)
_C_FUNCTION = re.compile(r"^(?!static\b|extern\b|typedef\b)[A-Za-z_][\w \t*]*?\b([A-Za-z_]\w*)[ \t]*\(", re.MULTILINE)


def c_names(text: str) -> set[str]:
    """The names a C file (.c or .h) of chaindyn's defines for every program that links or includes it."""
    return {*_C_MACRO.findall(text), *_C_FUNCTION.findall(text)}


def c_name_clashes(folder: Path, defines: Mapping[str, Iterable[str]], writing: Iterable[Path]) -> list[str]:
    """One line for each pair of chains, as one run's check between its own chains (pipeline.planned_files):
    a chain's C code already in folder (its .c and .h, whose first line names the chain: code_chain) that
    defines a name the C code of another chain of this run (defines: chain -> names) would define too. A
    later derive of arm_base beside arm's code wrote arm_base.c, whose arm_base_regressor is arm.c's too, and
    ARM.h beside arm.h, both guarded by ARM_H: no program could link or include both. The files this run
    writes are left out: a chain's own code is replaced by its new code, and another chain's at one of the
    paths is refused as a file in the way (write_files)."""
    skipped = set(writing)
    found: dict[str, tuple[list[str], set[str]]] = {}  # the chain on disk -> (its C files, the names they define)
    for path in sorted(folder.glob("*.[ch]")) if folder.is_dir() else []:
        there = code_chain(path) if path not in skipped and path.is_file() else None
        if there is not None:
            try:
                text = path.read_text(encoding="utf-8", errors="replace")
            except OSError:
                continue
            files, names = found.setdefault(there, ([], set()))
            files.append(path.name)
            names |= c_names(text)
    lines = []
    for there, (files, names) in found.items():
        for chain, symbols in defines.items():
            common = sorted(names.intersection(symbols)) if chain != there else []
            if common:
                lines.append(
                    f"{folder}: chain {there}'s C code is there ({', '.join(files)}), which defines"
                    f" {', '.join(common)}, as chain {chain}'s would (no program could link or include both);"
                    " not written without --force (or write the two chains to separate folders)"
                )
    return lines


def _master_names(folder: Path) -> tuple[str, str]:
    """What a master document in folder may be named: the folder's own (<folder>dynamics.tex), or a flat set's
    at the top of its output (dynamics.tex, which no chain may be named)."""
    return f"{folder.name}dynamics.tex", "dynamics.tex"


def _replaceable(path: Path) -> bool:
    """Whether a run may replace the file at one of its paths: chaindyn's, as its mark says (a copy of it there
    is the same file), or a chain's JSON (which has no room for a mark), or a drawing from before the mark. A
    file of the user's own there (a README.md of the project) is not."""
    head = _head(path)
    if head is None:
        return False
    if any(mark in head for mark in WRITTEN_MARKS):
        return True
    if path.suffix == ".json":
        return head.lstrip().startswith("{") and f'"name": {json.dumps(path.stem)}' in head and '"numlinks"' in head
    if path.suffix == ".pdf":  # a PDF at a PDF's path is a build of that document; notes of yours there are not
        return head.startswith("%PDF-")
    return _old_drawing(path, head)


def _head(path: Path) -> str | None:
    """The file's first _MARK_WITHIN bytes as text, where the marks and the chain's name sit; None if unread."""
    try:
        with path.open("rb") as file:
            return file.read(_MARK_WITHIN).decode("utf-8", errors="replace")
    except OSError:
        return None


def _old_drawing(path: Path, head: str) -> bool:
    """A chain's drawing written before drawings had the mark, known by its title."""
    return path.suffix == ".svg" and f"<title>{path.stem}: zero configuration</title>" in head


def _in_a_set_folder(path: Path) -> bool:
    """Whether the file sits where regenerate writes a chain's files: in a folder with the set's master or
    index (chaindyn's), or in the code/ folder of one. A copy of a chain's files in a folder of the user's
    own (mine/dnepar2.md, which names itself as the original does) is not the set's."""
    folder = path.parent.parent if path.parent.name == "code" else path.parent
    masters = ("README.md", *_master_names(folder))
    return any((folder / name).is_file() and written_by_chaindyn(folder / name) for name in masters)


def stale_routines(folder: Path, chain: str, produced: Iterable[str]) -> list[Path]:
    """The chain's Octave routine files in folder (<chain>_<routine>[_many].m, chaindyn's) that a run writing
    its Octave code does not write: an earlier run's routines the chain no longer gets (B of a chain cut to
    one link; the base regressor of code alone past CLOSED_FORM_MAX_LINKS links), which would still run, with
    the earlier run's numbers. A file is the chain's where its first line names it (`% arm: ...`): the name
    alone cannot tell, as arm_base_regressor.m is chain arm_base's regressor as well as arm's base_regressor.
    The files are named by the chain's identifier (my-arm.v2: my_arm_v2_B.m), their first line by its name."""
    made = {folder / relative for relative in produced}
    known = (*names_.ROUTINE_NAMES, *names_.RETIRED_ROUTINE_NAMES)
    routine = re.compile(rf"{re.escape(names_.identifier(chain))}_(?:{'|'.join(map(re.escape, known))})(?:_many)?\.m")
    if not folder.is_dir():
        return []
    return [
        path
        for path in sorted(folder.glob("*.m"))
        if routine.fullmatch(path.name)
        and path not in made
        and path.is_file()
        and written_by_chaindyn(path)
        and code_chain(path) == chain
    ]


def stale_files(out_dir: Path, produced: Iterable[str]) -> list[Path]:
    """The files chaindyn wrote in out_dir (written_by_chaindyn) that a run does not produce: those of a spec
    since removed or renamed, sorted. The user's own files there are none of them."""
    made = {out_dir / relative for relative in produced}
    if not out_dir.is_dir():
        return []
    stale = [
        p
        for p in sorted(out_dir.rglob("*"))
        if p.suffix in SET_SUFFIXES and p.is_file() and p not in made and written_by_chaindyn(p) and _in_a_set_folder(p)
    ]
    return sorted(stale + [pdf for pdf in map(_master_pdf, stale) if pdf is not None and pdf not in made])


def _master_pdf(path: Path) -> Path | None:
    """The PDF regenerate --pdf built of a stale master (a folder's <folder>dynamics.tex), which goes with it: a
    PDF is no file of the set (regenerate without --pdf keeps one it does not make), but one of a master that
    is gone documents chains that are gone."""
    if path.name not in _master_names(path.parent):
        return None
    pdf = path.with_suffix(".pdf")
    try:
        with pdf.open("rb") as file:
            return pdf if pdf.is_file() and file.read(5) == b"%PDF-" else None
    except OSError:
        return None
