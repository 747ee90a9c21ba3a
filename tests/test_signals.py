"""Ctrl-C and SIGKILL through real processes: workers stop at once, one line, exit 130, nothing left behind."""

from __future__ import annotations

import contextlib
import os
import pty
import re
import select
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"
# About 10 s to derive on the development machine: long enough to be interrupted in the middle.
BIG = (
    "name: big\n"
    "links: [{}, {relation: perp}, {relation: par}, {relation: perpz}, {relation: par}, {relation: perp}]\n"
    "inertia: 1\n"
    "meta: {datetime: 01-Jan-2026 00:00:00}\n"
)

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc to find the workers")


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _running(pid: int) -> bool:
    """Alive and not a zombie (a zombie has exited; only its parent has not collected it yet)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in status


@contextlib.contextmanager
def _started(args: list[str], cwd: Path) -> Iterator[subprocess.Popen[str]]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(
        [sys.executable, "-m", "chaindyn", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a terminal's foreground job
        # and Ctrl-C's default action, which a test run in the background (SIGINT ignored) would pass on
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        yield process
    finally:
        for child in _children(process.pid):
            with contextlib.suppress(OSError):
                os.kill(child, signal.SIGKILL)
        if process.poll() is None:
            process.kill()
        process.communicate()


def _wait_for_workers(process: subprocess.Popen[str], count: int, timeout: float = 30) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        workers = _children(process.pid)
        if len(workers) >= count:
            time.sleep(0.5)  # let them start deriving
            return workers
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    raise AssertionError("no workers started")


def _specs(tmp_path: Path) -> Path:
    specs = tmp_path / "specs"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    (specs / "big").mkdir()
    (specs / "big" / "big.yaml").write_text(BIG, encoding="utf-8")
    return specs


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_during_regenerate(tmp_path: Path, jobs: str) -> None:
    _specs(tmp_path)
    args = ["regenerate", "--specs", "specs", "--out", "out", "--cache", "cache", "-j", jobs, "-q"]
    with _started(args, tmp_path) as process:
        workers = _wait_for_workers(process, 1)
        sent = time.monotonic()
        os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C on a terminal does
        _, stderr = process.communicate(timeout=10)
        took = time.monotonic() - sent
    assert process.returncode == 130
    assert stderr == "chaindyn: interrupted; nothing was written\n"  # one line (no ^C to step past)
    assert took < 2.0, f"{took:.1f} s to stop"
    assert not any(_running(w) for w in workers)
    assert not (tmp_path / "out").exists()
    assert not [p.name for p in (tmp_path / "cache").glob("*.tmp")]


#: The command's entry, with Ctrl-C sent as `import click` starts (the first ~0.3 s of every run).
INTERRUPTED_IMPORT = """
import os, signal, sys
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == "click":
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, Interrupt())
sys.argv = ["chaindyn", "--version"]
from {module} import {function}
{function}()
"""


@pytest.mark.parametrize("entry", ["script", "python -m chaindyn"])
def test_ctrl_c_while_the_command_is_imported_is_one_line(tmp_path: Path, entry: str) -> None:
    """Ctrl-C while the command's modules load: one line and exit 130, as later (it was a traceback from the
    middle of `import click`); through the `chaindyn` script's entry point, as pyproject.toml names it, and
    through python -m chaindyn."""
    if entry == "script":
        target = re.search(r'^chaindyn = "([\w.]+):(\w+)"$', (REPO / "pyproject.toml").read_text(), re.M)
        assert target is not None
        module, function = target.groups()
    else:
        module, function = "runpy", "run_module"
    code = INTERRUPTED_IMPORT.format(module=module, function=function)
    if entry != "script":
        code = code.replace("run_module()", 'run_module("chaindyn", run_name="__main__")')
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    expected = (130, "chaindyn: interrupted; nothing was written\n", "")
    assert (result.returncode, result.stderr, result.stdout) == expected


def test_ctrl_c_during_derive(tmp_path: Path) -> None:
    (tmp_path / "big.yaml").write_text(BIG, encoding="utf-8")
    with _started(["derive", "big.yaml", "--out", "out", "-q"], tmp_path) as process:
        workers = _wait_for_workers(process, 1)
        os.killpg(process.pid, signal.SIGINT)
        _, stderr = process.communicate(timeout=10)
    assert process.returncode == 130
    assert stderr == "chaindyn: interrupted; nothing was written\n"  # one line (no ^C to step past)
    assert not any(_running(w) for w in workers)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("group", [True, False], ids=["to-the-group", "to-chaindyn-alone"])
def test_sigterm_stops_a_run_as_ctrl_c_does(tmp_path: Path, group: bool) -> None:
    """timeout, kill and service managers send SIGTERM: one line, exit 143, workers stopped, nothing written
    (it used to die at once and leave the new folder with temporary files in it)."""
    _specs(tmp_path)
    args = ["regenerate", "--specs", "specs", "--out", "out", "--cache", "cache", "-j", "2", "-q"]
    with _started(args, tmp_path) as process:
        workers = _wait_for_workers(process, 1)
        if group:
            os.killpg(process.pid, signal.SIGTERM)
        else:
            os.kill(process.pid, signal.SIGTERM)
        _, stderr = process.communicate(timeout=10)
    assert (process.returncode, stderr) == (143, "chaindyn: terminated (SIGTERM); nothing was written\n")
    assert not any(_running(w) for w in workers)
    assert not (tmp_path / "out").exists()


def test_workers_do_not_outlive_a_killed_regenerate(tmp_path: Path) -> None:
    _specs(tmp_path)
    args = ["regenerate", "--specs", "specs", "--out", "out", "--cache", "cache", "-j", "2", "-q"]
    with _started(args, tmp_path) as process:
        workers = _wait_for_workers(process, 2)
        os.kill(process.pid, signal.SIGKILL)  # the parent only: nobody tells the workers
        process.wait(10)
        deadline = time.monotonic() + 5
        while any(_running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_running(w) for w in workers), "workers outlived their parent"


def test_the_next_run_removes_what_a_killed_one_left(tmp_path: Path) -> None:
    """Temporary files of a run killed while writing (output folder) or caching (cache folder) are swept."""
    specs = tmp_path / "specs"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    out, store = tmp_path / "out" / "twolink", tmp_path / "cache"
    out.mkdir(parents=True)
    store.mkdir()
    leftovers = [out / ".dnepar2.tex.chaindyn-4000000-0badc0de.tmp", store / f"{'e' * 64}.4000000.dead.tmp"]
    for path in leftovers:
        path.write_text("half a file", encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.run(
        [sys.executable, "-m", "chaindyn", "regenerate", "--specs", "specs", "--out", "out", "--cache", "cache", "-q"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert not any(path.exists() for path in leftovers)
    assert not list(tmp_path.rglob("*.tmp"))


def test_progress_on_a_terminal_moves_through_the_stages(tmp_path: Path) -> None:
    specs = tmp_path / "specs"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    main, secondary = pty.openpty()
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "200"}
    process = subprocess.Popen(
        [sys.executable, "-m", "chaindyn", "regenerate", "--specs", "specs", "--out", "out", "--no-cache", "-j", "1"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=secondary,
    )
    os.close(secondary)
    shown = b""
    while True:
        ready, _, _ = select.select([main], [], [], 30)
        if not ready:
            break
        try:
            chunk = os.read(main, 4096)
        except OSError:  # the terminal closed: the command has ended
            break
        if not chunk:
            break
        shown += chunk
    os.close(main)
    assert process.wait(30) == 0
    text = shown.decode("utf-8", "replace")
    stages = ("dnepar2: M", "dnepar2: compaction", "dnepar2: C and B", "dnepar2: regressor", "dnepar2: rendering")
    for stage in (*stages, "100%"):
        assert stage in text, text


def test_regenerate_waits_for_another_writer_of_the_same_folder(tmp_path: Path) -> None:
    """Two regenerates into one folder cannot interleave: the second waits for the first's lock."""
    from chaindyn_cli import writer

    specs = tmp_path / "specs"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    out = tmp_path / "out"
    with _started(["regenerate", "--specs", "specs", "--out", "out", "--no-cache"], tmp_path) as process:
        with writer.locked(out):
            assert process.stderr is not None
            assert process.stderr.readline() == "chaindyn: waiting for another chaindyn writing to out\n"
            time.sleep(0.5)
            assert process.poll() is None and not list(out.iterdir())  # nothing written while we hold the lock
            writer.write_files(out, {"mine.txt": "ours"})
        stdout, _ = process.communicate(timeout=30)
    assert process.returncode == 0
    assert stdout.splitlines()[-1] == "3 chains, 110 files in out; 110 changed"
    assert (out / "mine.txt").read_text(encoding="utf-8") == "ours"


def test_the_next_pdf_build_removes_the_folder_a_killed_one_left(tmp_path: Path) -> None:
    """derive --pdf SIGKILLed while pdflatex runs leaves its build folder ($TMPDIR/chaindyn-pdf-<pid>-...,
    the documents' sources): the next build removes it, and leaves a live process's."""
    if shutil.which("pdflatex") is None:
        pytest.skip("no pdflatex (texlive-latex-base): .ci/run installs it")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(temporary)}
    spec = SPECS / "threelink" / "dneperppar3.yaml"
    command = [sys.executable, "-m", "chaindyn", "derive", str(spec), "--out", "out", "--pdf", "-q"]
    killed = subprocess.Popen(
        command, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 120
        while not list(temporary.glob("chaindyn-pdf-*/*.log")) and time.monotonic() < deadline:  # pdflatex runs
            if killed.poll() is not None:
                break
            time.sleep(0.05)
        assert killed.poll() is None, "the build ended before it could be killed"
        os.killpg(killed.pid, signal.SIGKILL)  # it and its pdflatex, as a killed terminal's job
    finally:
        if killed.poll() is None:
            os.killpg(killed.pid, signal.SIGKILL)
        killed.wait(10)
    left = sorted(temporary.iterdir())
    assert [p.name.startswith(f"chaindyn-pdf-{killed.pid}-") for p in left] == [True]
    assert list(left[0].glob("*.tex"))
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
    try:
        building = temporary / f"chaindyn-pdf-{live.pid}-abc_123"
        building.mkdir()
        run = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, check=False)
        assert run.returncode == 0, run.stderr
        assert sorted(temporary.iterdir()) == [building]
    finally:
        live.kill()
        live.wait(10)
    assert (tmp_path / "out" / "dneperppar3.pdf").is_file()


def test_the_pdf_sweep_removes_only_the_users_own_dead_build_folders(tmp_path: Path) -> None:
    """In a temporary folder shared by every user (/tmp): another user's build folder stays though its PID is
    dead here (it may be another PID namespace's), and a link named like one is not followed."""
    from chaindyn_cli.publish import latex

    if os.geteuid() != 0:
        pytest.skip("giving a folder to another user needs root")
    dead, theirs = tmp_path / "chaindyn-pdf-999999999-mine", tmp_path / "chaindyn-pdf-999999998-theirs"
    target = tmp_path / "elsewhere"
    for folder in (dead, theirs, target):
        folder.mkdir()
        (folder / "a.tex").write_text("x", encoding="utf-8")
    os.chown(theirs, 54321, 54321)
    (tmp_path / "chaindyn-pdf-999999997-link").symlink_to(target)
    latex.sweep_build_folders(str(tmp_path))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chaindyn-pdf-999999997-link", theirs.name, "elsewhere"]
    assert (target / "a.tex").exists()
