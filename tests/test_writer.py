"""writer.py: checked before writing, all or nothing, honest file modes, one writer per folder at a time."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from chaindyn_cli import writer
from chaindyn_cli.errors import OutputError

REPO = Path(__file__).resolve().parents[1]
PERPPAR = REPO / "specs" / "threelink" / "dneperppar3.yaml"


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _run(args: list[str], *, umask: int, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "chaindyn", *args], cwd=cwd, env=env, umask=umask, capture_output=True, text=True
    )


def test_modes_follow_the_umask_for_new_files_and_are_kept_for_replaced_ones(tmp_path: Path) -> None:
    """The issue: mkstemp gave 0600 even to files replacing committed 0644 ones."""
    out = tmp_path / "out"
    run = _run(["derive", str(PERPPAR), "--out", str(out), "-q"], umask=0o027, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert {p.name: _mode(p) for p in out.iterdir()} == {f"dneperppar3.{f}": 0o640 for f in ("tex", "org", "md", "svg")}
    (out / "dneperppar3.tex").chmod(0o604)
    old = "% This file may get overwritten, make edits on a copy\nold\n"  # an older file of chaindyn's
    (out / "dneperppar3.org").write_text(old, encoding="utf-8")
    (out / "dneperppar3.org").chmod(0o664)
    (out / "dneperppar3.tex").write_text(old, encoding="utf-8")
    run = _run(["derive", str(PERPPAR), "--out", str(out), "--format", "tex,org,json", "-q"], umask=0o077, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert _mode(out / "dneperppar3.tex") == 0o604  # replaced: its mode is kept
    assert _mode(out / "dneperppar3.org") == 0o664
    assert _mode(out / "dneperppar3.json") == 0o600  # new: what the umask 077 gives
    assert (out / "dneperppar3.tex").read_text(encoding="utf-8") != old


def test_regenerate_modes_through_a_real_process(tmp_path: Path) -> None:
    specs = tmp_path / "specs" / "two"
    specs.mkdir(parents=True)
    (specs / "a.yaml").write_text(
        "name: a\nlinks: [{}, {relation: par}]\nmeta: {datetime: 01-Jan-2026 00:00:00}\n", "utf-8"
    )
    run = _run(["regenerate", "--specs", "specs", "--out", "out", "-q", "--no-cache"], umask=0o002, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    modes = {p.relative_to(tmp_path / "out").as_posix(): _mode(p) for p in (tmp_path / "out").rglob("*") if p.is_file()}
    assert set(modes.values()) == {0o664}, modes


def test_write_is_all_or_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A failure while writing the third file changes nothing: no file, no temporary, no new folder."""
    (tmp_path / "keep.txt").write_text("old", encoding="utf-8")
    real_open = os.open
    calls: list[str] = []

    def failing_open(path: str, flags: int, mode: int = 0o777) -> int:
        calls.append(str(path))
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real_open(path, flags, mode)

    monkeypatch.setattr(writer.os, "open", failing_open)
    files = {"keep.txt": "new", "a/b/one.txt": "1", "a/c/two.txt": "2", "three.txt": "3"}
    with pytest.raises(OutputError, match=r"two\.txt: cannot write: No space left on device"):
        writer.write_files(tmp_path, files)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == ["keep.txt"]
    assert (tmp_path / "keep.txt").read_text(encoding="utf-8") == "old"


def _everything_in(folder: Path) -> list[str]:
    """Every file and folder below folder, hidden ones too, as relative paths, sorted."""
    found = []
    for root, folders, names in os.walk(folder):
        found += [(Path(root) / name).relative_to(folder).as_posix() for name in (*folders, *names)]
    return sorted(found)


def test_a_write_that_replaces_files_leaves_nothing_else_behind(tmp_path: Path) -> None:
    """Each replaced file is kept aside (.<name>.old.<...>.tmp, hidden) until the whole set is in place, so
    that a failure can put it back; once the set is in, those copies must go, or every regenerate leaves a
    hidden copy of each file it changed in the user's output folder."""
    (tmp_path / "sub").mkdir()
    for name, text in (("a.txt", "old a"), ("sub/b.txt", "old b"), ("same.txt", "same")):
        (tmp_path / name).write_text(text, encoding="utf-8")
    files = {"a.txt": "new a", "sub/b.txt": "new b", "same.txt": "same", "sub/c/new.txt": "new"}
    written = writer.write_files(tmp_path, files)
    assert written == [tmp_path / "a.txt", tmp_path / "sub/b.txt", tmp_path / "sub/c/new.txt"]
    assert _everything_in(tmp_path) == ["a.txt", "same.txt", "sub", "sub/b.txt", "sub/c", "sub/c/new.txt"]
    assert {name: (tmp_path / name).read_text(encoding="utf-8") for name in files} == files


def test_a_rename_that_fails_halfway_puts_every_replaced_file_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The third rename fails (an immutable file, say): the two files already replaced get their old
    content back, the new one is gone, no temporary or kept copy is left, and the message says so."""
    for name in ("a.txt", "b.txt", "c.txt"):
        (tmp_path / name).write_text(f"old {name}", encoding="utf-8")
    real_replace = os.replace
    calls: list[str] = []

    def failing_replace(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
        calls.append(str(target))
        if str(target).endswith("c.txt") and ".old." not in str(source):
            raise OSError(1, "Operation not permitted")
        real_replace(source, target)

    monkeypatch.setattr(writer.os, "replace", failing_replace)
    files = {"a.txt": "new a", "new.txt": "brand new", "c.txt": "new c", "d.txt": "new d"}
    with pytest.raises(OutputError) as raised:
        writer.write_files(tmp_path, files)
    assert str(raised.value) == f"{tmp_path / 'c.txt'}: cannot write: Operation not permitted; nothing was changed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt", "c.txt"]
    assert [(tmp_path / n).read_text(encoding="utf-8") for n in ("a.txt", "b.txt", "c.txt")] == [
        "old a.txt",
        "old b.txt",
        "old c.txt",
    ]


@pytest.mark.parametrize(
    ("signum", "code", "how"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)")],
    ids=["SIGINT", "SIGTERM"],
)
def test_a_signal_while_the_files_are_renamed_waits_for_the_set_and_keeps_its_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, signum: int, code: int, how: str
) -> None:
    """A signal during the renames is held until every file is in place; then the run ends as that signal
    ends it: SIGTERM with 143, not 130 (it was always reported as Ctrl-C)."""
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    real_replace = os.replace
    sent: list[int] = []

    def signalling_replace(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> None:
        if not sent:
            sent.append(signum)
            os.kill(os.getpid(), signum)  # arrives now, in the middle of the set
        real_replace(source, target)

    monkeypatch.setattr(writer.os, "replace", signalling_replace)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["derive", str(PERPPAR), "--out", str(out), "-q"])
    assert (result.exit_code, result.stderr) == (code, f"chaindyn: {how}; the files were written completely\n")
    assert sorted(p.name for p in out.iterdir()) == sorted(f"dneperppar3.{s}" for s in ("md", "org", "svg", "tex"))


def test_an_interrupt_after_the_set_is_in_place_says_it_was_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C while derive prints its summary, after the files are in place: the message must not say that
    nothing was written."""
    import click
    from click.testing import CliRunner

    from chaindyn_cli.cli import main

    spec = tmp_path / "two.yaml"
    spec.write_text("name: two\nlinks: [{}, {relation: par}]\n", encoding="utf-8")
    real_echo = click.echo

    def echo(message: object = None, *args: object, **kwargs: object) -> None:
        if message is not None and "wrote" in str(message):
            raise KeyboardInterrupt
        return real_echo(message, *args, **kwargs)

    monkeypatch.setattr(click, "echo", echo)
    monkeypatch.setattr(writer, "completed_writes", 0)
    result = CliRunner().invoke(main, ["derive", str(spec), "--out", str(tmp_path / "out"), "--format", "tex"])
    assert (result.exit_code, result.stderr) == (130, "chaindyn: interrupted; the files were written completely\n")
    assert (tmp_path / "out" / "two.tex").is_file()


def test_unchanged_files_are_not_touched(tmp_path: Path) -> None:
    (tmp_path / "same.txt").write_text("same", encoding="utf-8")
    before = (tmp_path / "same.txt").stat().st_mtime_ns
    assert writer.write_files(tmp_path, {"same.txt": "same", "new.txt": "x"}) == [tmp_path / "new.txt"]
    assert (tmp_path / "same.txt").stat().st_mtime_ns == before


def test_path_problems_are_all_found_before_writing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "taken").mkdir()
    (tmp_path / "group").write_text("a file where a folder must go", encoding="utf-8")
    monkeypatch.setattr(writer.os, "pathconf", lambda path, name: 64 if name == "PC_NAME_MAX" else 4096)
    relatives = ["fine.tex", "n" * 40 + ".json", "taken", "group/x.tex"]
    with pytest.raises(OutputError) as info:
        writer.check_paths(tmp_path, relatives)
    assert str(info.value).splitlines() == [
        f"{tmp_path / ('n' * 40 + '.json')}: cannot write: the file name has 45 bytes; this file system allows "
        "33 (with room for the temporary file)",
        f"{tmp_path / 'taken'}: cannot write: a folder is in the way",
        f"{tmp_path / 'group' / 'x.tex'}: cannot write: {tmp_path / 'group'} is a file, not a folder",
    ]
    writer.check_paths(tmp_path, ["fine.tex", "other/fine.tex"])


LINK = "cannot write: it is a symbolic link, not a regular file"
LINK_CASES = [  # (what the output path links to, relative to the folder; the problem named, if any)
    ("gone.tex", LINK),  # dangling: a failed stat was read as no file there, and the link replaced
    ("elsewhere/a.tex", LINK),  # a file chaindyn wrote elsewhere: replaced by a file, the other one stale
    ("elsewhere", "cannot write: a folder is in the way"),
    ("/dev/null", "cannot write: it is not a regular file (a FIFO, a device or a socket)"),
]


@pytest.mark.parametrize(("to", "problem"), LINK_CASES, ids=[case[0] for case in LINK_CASES])
def test_an_output_path_that_is_a_symbolic_link_is_refused(tmp_path: Path, to: str, problem: str) -> None:
    """A rename over a symbolic link replaces the link by a file: a link is no regular file, refused before
    anything is written, as the README says; a link to a folder or a device is named as what it links to."""
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "a.tex").write_text("% This file may get overwritten, make edits on a copy\n")
    (tmp_path / "a.tex").symlink_to(to)
    with pytest.raises(OutputError) as info:
        writer.check_paths(tmp_path, ["fine.tex", "a.tex"])
    assert str(info.value) == f"{tmp_path / 'a.tex'}: {problem}"


def test_path_too_long(tmp_path: Path) -> None:
    deep = tmp_path.joinpath(*["d" * 200] * 21)
    with pytest.raises(OutputError, match="the path is longer than this file system allows"):
        writer.check_paths(deep, ["x.tex"])


def test_check_writable_creates_nothing(tmp_path: Path) -> None:
    writer.check_writable(tmp_path / "a" / "b" / "c")
    assert list(tmp_path.iterdir()) == []


def test_temporary_files_a_killed_run_left_are_removed(tmp_path: Path) -> None:
    leftover = tmp_path / "g" / ".x.tex.chaindyn-999999999-0123abcd.tmp"  # above any PID Linux gives
    leftover.parent.mkdir()
    leftover.write_text("half", encoding="utf-8")
    mine = tmp_path / ".notes.tmp"
    mine.write_text("not ours", encoding="utf-8")
    with writer.locked(tmp_path):
        pass
    assert not leftover.exists() and mine.exists()


def test_a_live_run_writing_below_the_folder_keeps_its_temporary_files(tmp_path: Path) -> None:
    """derive --out out/g locks out/g, regenerate --out out locks out: neither lock keeps the other out, so
    the sweep under out's lock must leave the temporaries of a process that still runs (a real one here)."""
    below = tmp_path / "out" / "g"
    script = textwrap.dedent(
        f"""
        import os, sys
        from pathlib import Path
        from chaindyn_cli import writer
        with writer.locked(Path({str(below)!r})):
            path = Path({str(below)!r}) / f".g.tex.chaindyn-{{os.getpid()}}-0123abcd.tmp"
            path.write_text("half written", encoding="utf-8")
            print(path, flush=True)
            sys.stdin.readline()
            print(path.exists(), flush=True)
        """
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    holder = subprocess.Popen(
        [sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    )
    assert holder.stdin is not None and holder.stdout is not None
    try:
        live = Path(holder.stdout.readline().strip())
        dead = below / ".h.tex.chaindyn-999999999-0123abcd.tmp"
        dead.write_text("left by a killed run", encoding="utf-8")
        with writer.locked(tmp_path / "out"):
            pass
        assert live.exists() and not dead.exists()
        holder.stdin.write("done\n")
        holder.stdin.flush()
        assert holder.stdout.readline().strip() == "True"
    finally:
        holder.kill()
        holder.wait(10)
    with writer.locked(tmp_path / "out"):  # its process gone, the same file is a leftover
        pass
    assert not live.exists()


def test_lock_keeps_a_second_writer_waiting(tmp_path: Path) -> None:
    """Two runs cannot interleave their files: the second waits for the first's lock."""
    out = tmp_path / "out"
    script = textwrap.dedent(
        f"""
        import sys, time
        from pathlib import Path
        from chaindyn_cli import writer
        with writer.locked(Path({str(out)!r}), waiting=lambda line: print(line, flush=True)):
            print("locked", time.time(), flush=True)
        """
    )
    with writer.locked(out):
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=env)
        assert child.stdout is not None
        assert child.stdout.readline().strip() == f"waiting for another chaindyn writing to {out}"
        time.sleep(0.5)
        assert child.poll() is None  # still waiting
        released = time.time()
    line = child.stdout.readline()
    child.wait(10)
    assert line.startswith("locked") and float(line.split()[1]) >= released


def test_a_failed_block_removes_the_folders_the_lock_created(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), writer.locked(tmp_path / "new" / "out"):
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []


def test_what_counts_as_a_file_chaindyn_wrote(tmp_path: Path) -> None:
    """--prune removes only what written_by_chaindyn recognises: marked files that name themselves (or a
    chain .tex beside its .org), a folder's master and index, and drawings from before they were marked."""
    from chaindyn_cli.writer import written_by_chaindyn

    mark = "% This file may get overwritten, make edits on a copy\n"
    files = {
        "code/arm_mass_matrix_many.m": ("% arm: ∥ (par), 2 links.\n% Generated by chaindyn 0.1.0; do not edit\n", True),
        "arm.md": ("<!-- Do not edit! This file may get overwritten, make edits on a copy. -->\n# par (arm)\n", True),
        "arm.tex": (mark, True),  # beside arm.md
        # the heading escapes the name's _ (Arm\_B): the .md and the .tex beside it were never stale
        "Arm_B.md": (
            "<!-- Do not edit! This file may get overwritten, make edits on a copy. -->\n# par (Arm\\_B)\n",
            True,
        ),
        "Arm_B.tex": (mark, True),
        "arm-mine.tex": (mark, False),  # a copy, beside nothing of its name
        "arm-copy.tex": (mark, False),  # a copy beside a copy of arm.md, which names arm, not arm-copy
        "arm-copy.md": (
            "<!-- Do not edit! This file may get overwritten, make edits on a copy. -->\n# par (arm)\n",
            False,
        ),
        "arm-notes.tex": (mark, False),  # beside notes of the user's of its name, unmarked
        "arm-notes.org": ("my notes on arm-notes.tex (arm-notes)\n", False),
        "notes.md": ("notes on arm.md\n" + mark, False),  # quotes the mark, names no file of its own
        "gdynamics.tex": (mark, False),  # a master is named after its folder: this folder is not g
        "old.svg": ("<svg><title>old: zero configuration</title>\n", True),  # a drawing from before the mark
        "mine.svg": ("<svg><title>my sketch</title>\n", False),
    }
    folder = tmp_path / "tmp_folder"
    for name, (text, _) in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text, encoding="utf-8")
    assert {name: written_by_chaindyn(folder / name) for name in files} == {n: v for n, (_, v) in files.items()}
    (folder / "tmp_folderdynamics.tex").write_text(mark, encoding="utf-8")
    assert written_by_chaindyn(folder / "tmp_folderdynamics.tex")
