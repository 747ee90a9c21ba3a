"""The cache never runs what it reads and never trusts an entry it did not make: hostile entries change nothing."""

from __future__ import annotations

import errno
import os
import pickle
import random
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest
import sympy as sp
from click.testing import CliRunner

from chaindyn_cli import cache
from chaindyn_cli.cli import main
from chaindyn_cli.engine.derivation import Derivation
from chaindyn_cli.model.spec import ChainSpec, load_spec
from chaindyn_cli.publish import render

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"
KEY = "ab" * 32


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def user_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh user cache folder (where the secret lives) for one test."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path / "xdg" / "chaindyn"


def test_default_location_is_the_users_cache_folder(user_cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CHAINDYN_CACHE_DIR", raising=False)
    assert cache.default_cache_dir() == user_cache
    monkeypatch.setenv("CHAINDYN_CACHE_DIR", "/somewhere/else")
    assert cache.default_cache_dir() == Path("/somewhere/else")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.delenv("CHAINDYN_CACHE_DIR")
    assert cache.default_cache_dir() == Path.home() / ".cache" / "chaindyn"


def test_secret_is_private_and_made_once(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path / "entries")
    assert store is not None
    secret = user_cache / cache.SECRET_FILE
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600
    assert stat.S_IMODE(user_cache.stat().st_mode) == 0o700
    store.store(KEY, {"x": 1})
    assert cache.Cache.open(tmp_path / "entries").load(KEY) == {"x": 1, "key": KEY}  # type: ignore[union-attr]
    assert stat.S_IMODE((tmp_path / "entries" / f"{KEY}.json").stat().st_mode) == 0o600


def test_a_secret_that_cannot_be_made_leaves_no_cache_and_nothing_behind(user_cache: Path, tmp_path: Path) -> None:
    """A folder where the secret goes: no cache (nothing is trusted), and no fresh secret left each run."""
    (user_cache / cache.SECRET_FILE).mkdir(parents=True)
    for _ in range(2):
        assert cache.Cache.open(tmp_path / "entries") is None
    assert sorted(p.name for p in user_cache.iterdir()) == [cache.SECRET_FILE]


def test_a_secret_others_can_read_is_replaced(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path / "entries")
    assert store is not None
    store.store(KEY, {"x": 1})
    secret = user_cache / cache.SECRET_FILE
    secret.chmod(0o644)
    again = cache.Cache.open(tmp_path / "entries")
    assert again is not None and again.load(KEY) is None  # made with a secret that may have leaked
    assert stat.S_IMODE(secret.stat().st_mode) == 0o600


def test_an_entry_made_with_another_secret_is_not_trusted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An entry planted in a repository (made on another machine) never verifies."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "theirs"))
    cache.Cache.open(tmp_path / "shipped").store(KEY, {"x": 1})  # type: ignore[union-attr]
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "ours"))
    assert cache.Cache.open(tmp_path / "shipped").load(KEY) is None  # type: ignore[union-attr]


def test_changed_or_moved_entries_fail_verification(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path)
    assert store is not None
    other = "cd" * 32
    store.store(KEY, {"text": "2*L_1"})
    store.store(other, {"text": "L_2"})
    path = tmp_path / f"{KEY}.json"
    genuine = path.read_bytes()
    path.write_bytes(genuine.replace(b"2*L_1", b"3*L_1"))  # one changed byte, the MAC left as it was
    assert store.load(KEY) is None
    path.write_bytes((tmp_path / f"{other}.json").read_bytes())  # another entry under this name
    assert store.load(KEY) is None
    path.write_bytes(genuine)
    assert store.load(KEY) == {"text": "2*L_1", "key": KEY}


def test_stale_temporary_files_of_dead_processes_are_swept(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path)
    assert store is not None
    dead = tmp_path / f"{KEY}.999999999.dead.tmp"
    alive = tmp_path / f"{KEY}.{os.getpid()}.live.tmp"
    unrelated = tmp_path / "notes.tmp"
    for path in (dead, alive, unrelated):
        path.write_text("x", encoding="utf-8")
    store.sweep()
    assert not dead.exists() and alive.exists() and unrelated.exists()


def _entry(folder: Path, key: str, size: int, used: float) -> Path:
    """A file named like an entry, of size bytes, last used (modified) at the given time."""
    path = folder / f"{key}.json"
    path.write_bytes(b"x" * size)
    os.utime(path, (used, used))
    return path


def test_prune_removes_the_least_recently_used_entries_beyond_the_limit(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path)
    assert store is not None
    now = store.opened
    ages = (("1", 3000), ("2", 2000), ("3", 1000))
    oldest, older, old = (_entry(tmp_path, digit * 64, 100, now - age) for digit, age in ages)
    current = _entry(tmp_path, "4" * 64, 1000, now + 1)  # used or stored by this run: kept, whatever its size
    others = [tmp_path / "notes.json", tmp_path / f"{'5' * 64}.json.old", tmp_path / f"{KEY}.999999999.dead.tmp"]
    for path in others:
        path.write_bytes(b"y" * 500)
        os.utime(path, (now - 9000, now - 9000))
    link = tmp_path / f"{'6' * 64}.json"
    link.symlink_to(others[0])
    store.prune(limit=1250)  # 1300 in entries: the oldest goes, and then the total fits
    assert [p.exists() for p in (oldest, older, old, current)] == [False, True, True, True]
    assert all(p.exists() for p in others) and link.is_symlink()
    store.prune(limit=0)  # nothing old is kept, but this run's entry is
    assert [p.exists() for p in (older, old, current)] == [False, False, True]


def test_an_entry_loaded_counts_as_used_and_outlives_one_only_stored_before(user_cache: Path, tmp_path: Path) -> None:
    earlier = cache.Cache.open(tmp_path)
    assert earlier is not None
    earlier.store("a" * 64, {"kind": "test"})
    earlier.store("b" * 64, {"kind": "test"})
    for key in ("a" * 64, "b" * 64):
        os.utime(earlier.path(key), (earlier.opened - 100, earlier.opened - 100))
    later = cache.Cache.open(tmp_path)
    assert later is not None and later.load("a" * 64) == {"kind": "test", "key": "a" * 64}
    later.prune(limit=0)
    assert later.path("a" * 64).exists() and not later.path("b" * 64).exists()


def test_a_read_only_cache_is_not_pruned(user_cache: Path, tmp_path: Path) -> None:
    store = cache.Cache.open(tmp_path)
    assert store is not None
    entry = _entry(tmp_path, "1" * 64, 100, store.opened - 1000)
    store.read_only = True  # a folder the user named that cannot be written: what it holds still serves
    store.prune(limit=0)
    assert entry.exists()


def test_regenerate_bounds_its_cache_and_keeps_what_it_used(
    user_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    specs, store = tmp_path / "specs", tmp_path / "store"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    store.mkdir()
    stale = _entry(store, "1" * 64, 4096, 1_000_000_000)  # an older engine's entry, used in 2001
    monkeypatch.setattr(cache, "MAX_CACHE_BYTES", 0)
    runner = CliRunner()
    command = ["regenerate", "--specs", str(specs), "--out", str(tmp_path / "out"), "-q", "-j", "1"]
    first = runner.invoke(main, [*command, "--cache", str(store)])
    assert first.exit_code == 0 and first.output == "", first.output
    assert not stale.exists()
    kept = sorted(p.name for p in store.glob("*.json"))
    assert len(kept) == 3 + 1  # three chains and their group, all used by this run
    second = runner.invoke(main, [*command, "--cache", str(store)])
    assert second.exit_code == 0 and second.output == "", second.output
    assert sorted(p.name for p in store.glob("*.json")) == kept


def test_an_interrupted_store_leaves_no_temporary_file(
    user_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C (or SIGTERM, raised as an exception) while an entry is written: the temporary goes with it, as
    on an OSError (only OSError removed it; the next run's sweep was left to)."""
    store = cache.Cache.open(tmp_path / "store")
    assert store is not None
    real_replace = os.replace

    def interrupted(source: object, target: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cache.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        store.store(KEY, {"text": "2*L_1"})
    monkeypatch.setattr(cache.os, "replace", real_replace)
    assert sorted(p.name for p in (tmp_path / "store").iterdir()) == []


# -- the engine digest: every cache key changes with what shapes the output ---------------------------------
# (id, layout, the file edited): a checkout (templates/ beside the package and pyproject.toml) or an installed
# package (chaindyn_cli/templates inside it); the library stands in for sympy, jinja2 and pylatexenc
ENGINE_CHANGES = [
    ("a-template", "checkout", "templates/chain.tex.j2"),
    ("an-installed-template", "installed", "chaindyn_cli/templates/chain.md.j2"),
    ("an-engine-module", "checkout", "chaindyn_cli/engine/derivation.py"),
    ("a-library-version", "checkout", "site/outlib/version.py"),
]


@pytest.mark.parametrize(
    ("layout", "edited"), [case[1:] for case in ENGINE_CHANGES], ids=[case[0] for case in ENGINE_CHANGES]
)
def test_the_engine_digest_changes_with_what_shapes_the_output(
    layout: str, edited: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A cached chain is served while its key matches: a template, a module or an output library that
    changed and left the digest as it was would serve documents the changed code no longer writes."""
    from chaindyn_cli import pipeline

    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(REPO / "chaindyn_cli", tmp_path / "chaindyn_cli", ignore=ignore)
    if layout == "checkout":
        shutil.copytree(REPO / "templates", tmp_path / "templates")
        shutil.copy(REPO / "pyproject.toml", tmp_path)
    else:
        shutil.copytree(REPO / "templates", tmp_path / "chaindyn_cli" / "templates")
    (tmp_path / "site" / "outlib").mkdir(parents=True)
    (tmp_path / "site" / "outlib" / "__init__.py").write_text("from .version import __version__\n")
    (tmp_path / "site" / "outlib" / "version.py").write_text('__version__ = "1.0"\n')
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    monkeypatch.setattr(pipeline, "PACKAGE_DIR", tmp_path / "chaindyn_cli")
    monkeypatch.setattr(pipeline, "OUTPUT_LIBRARIES", ("outlib",))

    def digest() -> str:
        pipeline.engine_digest.cache_clear()  # read once a run: a new run each time here
        return pipeline.engine_digest()

    try:
        before = digest()
        assert digest() == before  # nothing changed
        path = tmp_path / edited
        text = path.read_text(encoding="utf-8")
        path.write_text(text.replace('"1.0"', '"1.1"') if path.name == "version.py" else text + "\n", encoding="utf-8")
        assert digest() != before, edited
    finally:
        pipeline.engine_digest.cache_clear()  # the next test reads the real tree


# -- derivations as data: srepr read back without eval --------------------------------------------------
def test_every_chain_reads_back_equal(spec_path: Path, derived: Callable[[ChainSpec], Derivation]) -> None:
    spec = load_spec(spec_path)
    original = derived(spec)
    copy = cache.derivation_from(cache.derivation_data(original), spec)
    assert copy.constants == original.constants and copy.parameters == original.parameters
    assert dict(copy.matrices) == dict(original.matrices)
    assert [sp.srepr(e) for m in copy.matrices.values() for e in m] == [
        sp.srepr(e) for m in original.matrices.values() for e in m
    ]
    assert render.render_master("t", [copy]) == render.render_master("t", [original])
    assert render.render_index([copy]) == render.render_index([original])


def test_srepr_reader_builds_what_srepr_wrote() -> None:
    x, t = sp.Symbol("L_1", positive=True), sp.Symbol("theta_2", real=True)
    for expr in (-sp.Rational(1, 2) * x**2 * sp.cos(2 * t + 1) + 3, sp.sin(t) ** 3 / x, sp.Integer(-7), x):
        assert cache.read_srepr(sp.srepr(expr)) == expr


HOSTILE_EXPRESSIONS = [  # (case, text, the start of the reader's message: the check that refused it)
    ("python-call", "__import__('os').system('touch PWNED')", "unexpected text at 16"),
    ("unknown-constructor", "Function('f')(Symbol('x'))", "unexpected constructor 'Function'"),
    ("lambda-name", "Lambda(Symbol('x'), Symbol('x'))", "unexpected constructor 'Lambda'"),
    ("unknown-assumption", "Symbol('x', evaluate=True)", "unexpected assumption evaluate=True"),
    ("assumption-not-a-flag", "Symbol('x', positive=None)", "unexpected assumption positive=None"),
    ("assumption-a-number", "Symbol('x', positive=1)", "expected name at token 6"),
    ("truncated", "Add(Integer(1), Symbol('x'", "expected ) at token 10"),
    ("trailing", "Integer(1) Integer(2)", "text after the expression"),
    ("attribute", "Integer(1).__class__", "unexpected text at 10"),
    ("zero-denominator", "Rational(1, 0)", "zero denominator"),
    ("two-argument-cos", "cos(Integer(1), Integer(2))", "cos with 2 arguments"),
    ("not-a-string", 42, "an expression must be a string"),
    ("too-deep", "cos(" * 1000 + "Integer(1)" + ")" * 1000, "nested too deeply"),
]


@pytest.mark.parametrize(("case", "text", "reason"), HOSTILE_EXPRESSIONS, ids=[c for c, _, _ in HOSTILE_EXPRESSIONS])
def test_srepr_reader_refuses_anything_else(
    case: str, text: object, reason: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=f"^{re.escape(reason)}"):
        cache.read_srepr(text)
    assert not (tmp_path / "PWNED").exists()


# -- hostile entries under every name the cache uses -----------------------------------------------------
class Payload:
    """A pickle that runs `touch PWNED` when loaded."""

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return os.system, ("touch PWNED",)


def _variants(genuine: dict[str, bytes], rng: random.Random) -> dict[str, Callable[[str, Path], None]]:
    """Ways to plant something under an entry's name (name, path to write)."""
    names = sorted(genuine)

    def write(data: bytes) -> Callable[[str, Path], None]:
        return lambda name, path: path.write_bytes(data)

    def flipped(name: str, path: Path) -> None:
        data = bytearray(genuine[name])
        position = rng.randrange(len(data))
        data[position] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(data))

    def flipped_in_content(name: str, path: Path) -> None:
        data = bytearray(genuine[name])
        position = data.index(b"\n") + 1 + rng.randrange(len(data) - data.index(b"\n") - 1)
        data[position] = ord("3") if data[position] != ord("3") else ord("4")
        path.write_bytes(bytes(data))

    def swapped(name: str, path: Path) -> None:
        path.write_bytes(genuine[names[(names.index(name) + 1) % len(names)]])

    def truncated(name: str, path: Path) -> None:
        path.write_bytes(genuine[name][: rng.randrange(len(genuine[name]))])

    def link_to_zero(name: str, path: Path) -> None:
        path.symlink_to("/dev/zero")

    def fifo(name: str, path: Path) -> None:
        os.mkfifo(path)

    def folder(name: str, path: Path) -> None:
        path.mkdir()

    return {
        "pickle-payload": write(pickle.dumps(Payload())),
        "random-bytes": lambda name, path: path.write_bytes(rng.randbytes(rng.randrange(1, 5000))),
        "truncated": truncated,
        "empty": write(b""),
        "flipped-bit": flipped,
        "changed-byte-in-content": flipped_in_content,
        "swapped": swapped,
        "header-only": lambda name, path: path.write_bytes(genuine[name].split(b"\n")[0] + b"\n"),
        "symlink-to-dev-zero": link_to_zero,
        "fifo": fifo,
        "folder": folder,
    }


def test_hostile_entries_under_every_cache_name_change_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    specs, store = tmp_path / "specs", tmp_path / "store"
    shutil.copytree(SPECS / "twolink", specs / "twolink")
    shutil.copy(SPECS / "threelink" / "dneperppar3.yaml", specs / "dneperppar3.yaml")
    runner = CliRunner()

    def regenerate(out: str, *options: str) -> dict[str, bytes]:
        result = runner.invoke(main, ["regenerate", "--specs", str(specs), "--out", out, "-q", "-j", "1", *options])
        assert result.exit_code == 0, result.output
        assert "Traceback" not in result.output
        return _tree(tmp_path / out)

    expected = regenerate("reference", "--no-cache")
    assert regenerate("first", "--cache", str(store)) == expected
    genuine = {p.name: p.read_bytes() for p in store.iterdir() if p.suffix == ".json"}
    assert len(genuine) == 4 + 2  # four chains, two groups (the top folder and twolink)
    rng = random.Random(20250321)
    for variant, plant in _variants(genuine, rng).items():
        shutil.rmtree(store)
        store.mkdir()
        for name in genuine:
            plant(name, store / name)
            # and the names of the old pickle cache, which is never read any more
            (store / name.replace(".json", ".pickle")).write_bytes(pickle.dumps(Payload()))
        out = f"out-{variant}"
        assert regenerate(out, "--cache", str(store)) == expected, variant
        assert not (tmp_path / "PWNED").exists(), variant
        if variant not in ("folder",):  # recomputed entries replace what was planted
            assert {p.name: p.read_bytes() for p in store.iterdir() if p.suffix == ".json"}.keys() == genuine.keys()
        assert regenerate(out, "--cache", str(store)) == expected, variant  # and the repaired cache serves
    assert not (tmp_path / "PWNED").exists()


# -- a folder shared with other users ------------------------------------------------------------------------
STRANGER = 54321  # a uid with no account: setpriv takes any number


def test_another_users_entries_are_skipped_unread(
    user_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Another user's entries can never verify (their secret is theirs), and in a folder shared with a stranger
    they may be anything up to the size limit at every key: each run would read and HMAC them all. They are
    not read at all, whatever their size; one of the user's own of the same bytes is."""
    if os.geteuid() != 0:
        pytest.skip("giving a file to another user needs root")
    store = cache.Cache.open(tmp_path)
    assert store is not None
    store.store(KEY, {"x": 1})
    entry = tmp_path / f"{KEY}.json"
    os.chown(entry, STRANGER, STRANGER)
    read = []
    original = cache.read_up_to
    monkeypatch.setattr(cache, "read_up_to", lambda *args: read.append(1) or original(*args))
    assert store.load(KEY) is None and not read
    os.chown(entry, os.getuid(), os.getgid())
    assert store.load(KEY) == {"x": 1, "key": KEY} and read


def test_an_entry_larger_than_the_limit_is_refused_unread(
    user_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    store = cache.Cache.open(tmp_path)
    assert store is not None
    with (tmp_path / f"{KEY}.json").open("wb") as handle:
        handle.truncate(cache.MAX_ENTRY_BYTES + 1)  # sparse: no disk space
    monkeypatch.setattr(cache, "read_up_to", lambda *args: pytest.fail("read"))
    assert store.load(KEY) is None


def test_the_first_entry_that_cannot_be_stored_is_kept_as_the_failure(
    user_cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A store that fails costs the next run the derivation again: its reason is kept (the first one only) for
    the warning the command line prints; a full disk is no news about the cache, and is not."""
    store = cache.Cache.open(tmp_path)
    assert store is not None
    other = "cd" * 32
    for key in (KEY, other):
        (tmp_path / f"{key}.json" / "x").mkdir(parents=True)  # a folder in the way: os.replace cannot
    store.store(KEY, {"x": 1})
    store.store(other, {"x": 1})
    assert store.failure == f"{KEY}.json: Is a directory"
    full = cache.Cache.open(tmp_path / "full")
    assert full is not None

    def no_space(*args: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(cache.os, "replace", no_space)
    full.store(KEY, {"x": 1})
    assert full.failure is None and not list((tmp_path / "full").iterdir())


def _stranger_python() -> list[str]:
    """A command that runs Python as the stranger, with chaindyn_cli.cache importable (the test's own Python
    may sit where another user cannot reach it, as under /root; the cache needs only the standard library)."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("running a process as another user needs root and setpriv")
    as_stranger = ["setpriv", "--reuid", str(STRANGER), "--regid", str(STRANGER), "--clear-groups"]
    env = {"PYTHONPATH": str(REPO), "PYTHONDONTWRITEBYTECODE": "1", "PATH": os.environ.get("PATH", "")}
    for python in dict.fromkeys([sys.executable, "/usr/bin/python3"]):
        command = [*as_stranger, "env", "-i", *(f"{k}={v}" for k, v in env.items()), python]
        probe = subprocess.run([*command, "-c", "import chaindyn_cli.cache"], capture_output=True, check=False)
        if probe.returncode == 0:
            return command
    pytest.skip(f"no Python that uid {STRANGER} can run with {REPO} importable")


def test_a_cache_shared_with_another_user_says_what_it_cannot_store(user_cache: Path) -> None:
    """A folder shared with another user, sticky as /tmp is (a real process of another uid): the stranger's
    entry at a key cannot be replaced (EPERM) nor used; the reason is kept for the one warning line."""
    command = _stranger_python()
    shared = Path(tempfile.mkdtemp(prefix="chaindyn-shared-"))  # not under pytest's folder, which is 0700
    try:
        shared.chmod(0o1777)
        store = cache.Cache.open(shared)
        assert store is not None
        store.store(KEY, {"x": 1})  # root's entry, in the stranger's way
        script = (
            "import os, sys; from pathlib import Path; from chaindyn_cli import cache\n"
            f"os.environ['XDG_CACHE_HOME'] = {str(shared / 'home')!r}\n"
            f"store = cache.Cache.open(Path({str(shared)!r}))\n"
            f"print(store.load({KEY!r}), store.unwritable())\n"
            f"store.store({KEY!r}, {{'x': 2}})\n"
            "print(store.failure)\n"
        )
        run = subprocess.run([*command, "-c", script], capture_output=True, text=True, check=False)
        assert run.returncode == 0, run.stderr
        assert run.stdout.splitlines() == [
            "None None",  # nothing to use, and the folder does take new entries
            f"{KEY}.json: Operation not permitted: the entry there is another user's (uid 0)",
        ]
        assert store.load(KEY) == {"x": 1, "key": KEY}  # root's entry as it was
    finally:
        shutil.rmtree(shared)


def test_a_user_with_no_home_folder_has_no_cache(tmp_path: Path) -> None:
    """A real process of a uid /etc/passwd does not know, with no $HOME (a container's): Path.home() cannot
    tell, and there is no user cache folder for the key (no traceback), so no cache, even for a folder given."""
    command = _stranger_python()
    script = (
        "from pathlib import Path; from chaindyn_cli import cache\n"
        "print(cache.user_cache_dir(), cache.Cache.open(Path('/tmp')))\n"
    )
    run = subprocess.run([*command, "-c", script], capture_output=True, text=True, check=False, cwd="/")
    assert run.returncode == 0 and run.stderr == "", run.stderr
    assert run.stdout == "None None\n"


def test_a_home_that_is_no_absolute_path_is_no_home(monkeypatch: pytest.MonkeyPatch) -> None:
    """A relative $HOME would put the cache, and its key, in whatever folder the run starts in."""
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", "relative")
    assert cache.user_cache_dir() is None
