"""A cache that never runs what it reads: JSON documents, each verified by an HMAC before it is used.

What `regenerate` keeps between runs: per chain, the rendered files and the derivation (sympy's srepr text,
read back by a parser that knows eight constructors and calls nothing else); per group, its master and
index. A cache folder may come from anywhere (a cloned repository can ship one), so nothing in it is
trusted: an entry is used only when it is a regular file of the user's own of bounded size, when its HMAC
- over its key and its content, with a secret that lives in the user's own cache folder (created 0600) -
verifies, and when it parses into exactly the expected shape. Anything else is recomputed and overwritten.
Another user's entries are skipped unread: made with another secret, they can never verify, and a folder
shared with a stranger would otherwise have every run read whatever they leave at its keys. Writing is
best effort: a cache that cannot be written only costs time, and the first entry that cannot be stored
(other than for a full disk) is kept as `failure`, for one warning line. The folder is bounded: after a run,
the entries used least recently beyond MAX_CACHE_BYTES are removed (every change of the engine or of a spec
keys a new set, and nothing else would ever remove the old ones).
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import hmac
import json
import os
import re
import secrets
import stat
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from chaindyn_cli.model import processes
from chaindyn_cli.model.inputs import read_up_to

if TYPE_CHECKING:  # sympy is imported only when a derivation is read or written
    import sympy as sp

    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.model.spec import ChainSpec

FORMAT = 1
SECRET_FILE = "secret.key"
SECRET_BYTES = 32
#: The largest entry read, refused from its size alone (fstat): real entries reach tens of MiB (a seven-link
#: chain with inertia and centres of mass, within the default limits: 46 MiB, its .tex 13 MiB), and --no-limit
#: chains are larger. Another user's entries are not read at all, whatever their size (_read_regular).
MAX_ENTRY_BYTES = 256 << 20
#: What the entries of one folder may hold together after a run (least recently used first out): the whole
#: committed document set is about 41 MiB, so this keeps some twenty versions of it. Entries the run used or
#: stored are kept whatever their size.
MAX_CACHE_BYTES = 1 << 30
#: Storing that fails for these is a full disk or quota, not a cache anyone could fix by choosing another one.
_FULL = frozenset({errno.ENOSPC, errno.EDQUOT})
_MAGIC = b"chaindyn-cache"
_KEY = re.compile(r"[0-9a-f]{64}")
_TEMPORARY = re.compile(r"(?P<key>[0-9a-f]{64})\.(?P<pid>\d+)\.[A-Za-z0-9_-]+\.tmp")


#: Why there is no user cache folder (user_cache_dir is None), in the words of a warning
NO_HOME = "no home folder to keep the cache's key in: set $HOME or $XDG_CACHE_HOME"


def user_cache_dir() -> Path | None:
    """$XDG_CACHE_HOME/chaindyn, else ~/.cache/chaindyn: where the secret (and by default the cache) lives.
    None where neither is known (no $HOME, and a uid with no entry in /etc/passwd, as in some containers; or
    a relative one): the secret is not to be made in whatever folder the run happens to start in."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    if base and os.path.isabs(base):
        return Path(base) / "chaindyn"
    try:
        home = Path.home()
    except (RuntimeError, KeyError, OSError):
        return None
    return home / ".cache" / "chaindyn" if home.is_absolute() else None


def chosen_cache_dir() -> Path | None:
    """$CHAINDYN_CACHE_DIR where it is set: a folder the user chose, as --cache is."""
    chosen = os.environ.get("CHAINDYN_CACHE_DIR", "")
    return Path(chosen) if chosen else None


def default_cache_dir() -> Path | None:
    """$CHAINDYN_CACHE_DIR, else the user's cache folder (never the working tree); None without either."""
    return chosen_cache_dir() or user_cache_dir()


def _read_regular(path: Path, limit: int) -> bytes | None:
    """The bytes of a regular file of the user's own (not a link, FIFO or device; not another user's, which
    is not read at all) of at most limit bytes, else None."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_uid != os.getuid() or info.st_size > limit:
            return None
        data = read_up_to(lambda n: os.read(fd, n), limit)
    except OSError:
        return None
    finally:
        os.close(fd)
    return data if len(data) <= limit else None


def _secret(folder: Path) -> bytes | None:
    """The user's cache secret, created (0600, in a 0700 folder) on first use; None when it cannot be had."""
    path = folder / SECRET_FILE
    try:
        info = path.lstat()
    except FileNotFoundError:
        info = None
    except OSError:
        return None
    if info is not None:
        private = stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid() and not info.st_mode & 0o077
        data = _read_regular(path, SECRET_BYTES) if private else None
        if data is not None and len(data) == SECRET_BYTES:
            return data
    temporary = folder / f".{SECRET_FILE}.{os.getpid()}.{secrets.token_hex(4)}"
    try:  # absent or not to be trusted: a fresh secret (entries made with the old one no longer verify)
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as handle:
            handle.write(secrets.token_bytes(SECRET_BYTES))
        os.replace(temporary, path)
    except OSError:  # e.g. a folder named secret.key: no cache, and no fresh secret left behind each run
        with contextlib.suppress(OSError):
            temporary.unlink()
        return None
    data = _read_regular(path, SECRET_BYTES)
    return data if data is not None and len(data) == SECRET_BYTES else None


class Cache:
    """Verified JSON documents by key (64 hex digits) in one folder."""

    def __init__(self, folder: Path, secret: bytes) -> None:
        self.folder = folder
        self._secret = secret
        #: Why the first entry that could not be stored was not (a full disk aside), for one warning line
        self.failure: str | None = None
        #: Set where the folder is known not to take entries (unwritable said so): store tries no more
        self.read_only = False
        #: When this run began using the folder: prune keeps what was used or stored since
        self.opened = time.time()

    @classmethod
    def open(cls, folder: Path) -> Cache | None:
        """The cache in folder, or None (no caching) when the user's secret cannot be read or made (nor found:
        no user cache folder)."""
        home = user_cache_dir()
        secret = _secret(home) if home is not None else None
        return None if secret is None else cls(folder, secret)

    def unwritable(self) -> str | None:
        """Why nothing can be stored in the folder (the system's word for it), or None. Asked where the user
        named the folder: a cache that silently stores nothing leaves them wondering why every run is slow.
        The probe is named like a temporary entry, so a run killed here leaves nothing sweep misses."""
        probe = self.folder / f"{'0' * 64}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        try:
            self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        except OSError as exc:
            return exc.strerror or str(exc)
        with contextlib.suppress(OSError):
            probe.unlink()
        return None

    def _mac(self, key: str, payload: bytes) -> str:
        return hmac.new(self._secret, key.encode("ascii") + b"\0" + payload, hashlib.sha256).hexdigest()

    def path(self, key: str) -> Path:
        if not _KEY.fullmatch(key):
            raise ValueError(f"not a cache key: {key!r}")
        return self.folder / f"{key}.json"

    def load(self, key: str) -> dict[str, Any] | None:
        """The document stored under key, or None when it is absent or fails any check."""
        data = _read_regular(self.path(key), MAX_ENTRY_BYTES)
        if data is None:
            return None
        header, _, payload = data.partition(b"\n")
        parts = header.split(b" ")
        if len(parts) != 3 or parts[0] != _MAGIC or parts[1] != str(FORMAT).encode():
            return None
        if not hmac.compare_digest(parts[2], self._mac(key, payload).encode("ascii")):
            return None
        try:
            document = json.loads(payload.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            return None
        if not isinstance(document, dict) or document.get("key") != key:
            return None
        with contextlib.suppress(OSError):  # used now: its modification time is its last use, for prune
            os.utime(self.path(key), follow_symlinks=False)
        return document

    def store(self, key: str, document: Mapping[str, Any]) -> None:
        """Write one document (atomically, 0600). A failure costs only time; the first one's reason (unless
        the disk is full) is kept in `failure`: an entry that is another user's (a shared folder, sticky as
        /tmp is) can never be replaced, so that chain would be derived afresh on every run."""
        if self.read_only:
            return
        payload = json.dumps({**document, "key": key}, ensure_ascii=False, sort_keys=True).encode("utf-8")
        header = b" ".join((_MAGIC, str(FORMAT).encode(), self._mac(key, payload).encode("ascii")))
        target = self.path(key)
        temporary = self.folder / f"{key}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
        try:
            self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as handle:
                handle.write(header + b"\n" + payload)
            os.replace(temporary, target)
        except OSError as exc:
            with contextlib.suppress(OSError):
                temporary.unlink()
            if self.failure is None and exc.errno not in _FULL:
                self.failure = f"{target.name}: {self._why(target, exc)}"
        except BaseException:  # Ctrl-C or SIGTERM while an entry is written: no temporary left behind either
            with contextlib.suppress(OSError):
                temporary.unlink()
            raise

    @staticmethod
    def _why(target: Path, exc: OSError) -> str:
        """The system's word for a failed store, and whose the entry in the way is where it is not ours."""
        reason = exc.strerror or str(exc)
        with contextlib.suppress(OSError):
            owner = target.lstat().st_uid
            if owner != os.getuid():
                return f"{reason}: the entry there is another user's (uid {owner})"
        return reason

    def sweep(self) -> None:
        """Remove temporary files that processes which no longer run (killed ones) left behind."""
        try:
            names = os.listdir(self.folder)
        except OSError:
            return
        for name in names:
            match = _TEMPORARY.fullmatch(name)
            if match and not processes.alive(int(match.group("pid"))):
                with contextlib.suppress(OSError):
                    (self.folder / name).unlink()

    def prune(self, limit: int | None = None) -> None:
        """Remove the entries of the user's own used least recently (modification time: stored, or loaded)
        until those left hold at most limit bytes (MAX_CACHE_BYTES), keeping every entry this run used or
        stored. Best effort: an entry that cannot be removed stays; another user's, temporaries and other files
        are not touched."""
        if self.read_only:
            return
        limit = MAX_CACHE_BYTES if limit is None else limit
        try:
            names = os.listdir(self.folder)
        except OSError:
            return
        entries: list[tuple[float, int, str]] = []
        for name in names:
            if not (name.endswith(".json") and _KEY.fullmatch(name[:-5])):
                continue
            try:
                info = os.lstat(self.folder / name)
            except OSError:
                continue
            if stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid():
                entries.append((info.st_mtime, info.st_size, name))
        total = sum(size for _, size, _ in entries)
        kept_since = self.opened - 2.0  # filesystems that keep whole (or even) seconds
        for used, size, name in sorted(entries):
            if total <= limit or used >= kept_since:
                break
            with contextlib.suppress(OSError):
                (self.folder / name).unlink()
                total -= size


# -- derivations as data ------------------------------------------------------------------------------
def derivation_data(derivation: Derivation) -> dict[str, Any]:
    """A derivation as JSON-able data: every expression as sympy's srepr text."""
    import sympy as sp

    return {
        "constants": [[sp.srepr(symbol), sp.srepr(value)] for symbol, value in derivation.constants],
        "matrices": {
            name: {"shape": [m.rows, m.cols], "entries": [sp.srepr(e) for e in m]}
            for name, m in derivation.matrices.items()
        },
        "parameters": [sp.srepr(p) for p in derivation.parameters],
    }


def derivation_from(data: Mapping[str, Any], spec: ChainSpec) -> Derivation:
    """The derivation derivation_data wrote, for spec; ValueError when data is not what it writes."""
    from types import MappingProxyType

    import sympy as sp

    from chaindyn_cli.engine.derivation import Derivation

    try:
        constants = tuple((read_srepr(symbol), read_srepr(value)) for symbol, value in data["constants"])
        matrices = {}
        for name, matrix in data["matrices"].items():
            rows, cols = matrix["shape"]
            entries = [read_srepr(e) for e in matrix["entries"]]
            if not (isinstance(rows, int) and isinstance(cols, int) and len(entries) == rows * cols):
                raise ValueError(f"matrix {name}: shape and entries disagree")
            matrices[str(name)] = sp.ImmutableMatrix(rows, cols, entries)
        parameters = tuple(read_srepr(p) for p in data["parameters"])
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"not a stored derivation: {exc}") from None
    if not all(isinstance(s, sp.Symbol) for s in (*parameters, *(s for s, _ in constants))):
        raise ValueError("not a stored derivation: parameters and constants must be symbols")
    return Derivation(spec, constants, MappingProxyType(matrices), parameters)


_SREPR_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_]\w*)|(?P<int>-?\d{1,4000})|'(?P<str>[^'\\]*)'|(?P<punct>[(),=]))")
_SYMBOL_ASSUMPTIONS = frozenset({"positive", "real", "nonnegative", "integer", "commutative"})
_MAX_DEPTH = 400


def read_srepr(text: object) -> sp.Expr:
    """Parse srepr text of the expressions a derivation holds (Add, Mul, Pow, Integer, Rational, Symbol, cos,
    sin) without eval: anything else - another name, keyword or token - is a ValueError."""
    import sympy as sp

    if not isinstance(text, str):
        raise ValueError("an expression must be a string")
    builders: dict[str, Callable[..., sp.Expr]] = {
        "Add": sp.Add,
        "Mul": sp.Mul,
        "Pow": sp.Pow,
        "cos": sp.cos,
        "sin": sp.sin,
    }
    tokens: list[tuple[str, str]] = []
    position = 0
    while position < len(text):
        match = _SREPR_TOKEN.match(text, position)
        if match is None or match.end() == position:
            if text[position:].strip():
                raise ValueError(f"unexpected text at {position}: {text[position : position + 20]!r}")
            break
        kind = match.lastgroup or ""
        tokens.append((kind, match.group(kind)))
        position = match.end()
    index = 0

    def take(kind: str, value: str | None = None) -> str:
        nonlocal index
        if index >= len(tokens) or tokens[index][0] != kind or (value is not None and tokens[index][1] != value):
            raise ValueError(f"expected {value or kind} at token {index}")
        index += 1
        return tokens[index - 1][1]

    def peek(value: str) -> bool:
        return index < len(tokens) and tokens[index] == ("punct", value)

    def expression(depth: int) -> sp.Expr:
        if depth > _MAX_DEPTH:
            raise ValueError("nested too deeply")
        name = take("name")
        take("punct", "(")
        if name == "Integer":
            value = sp.Integer(int(take("int")))
        elif name == "Rational":
            numerator = int(take("int"))
            take("punct", ",")
            denominator = int(take("int"))
            if denominator == 0:
                raise ValueError("zero denominator")
            value = sp.Rational(numerator, denominator)
        elif name == "Symbol":
            symbol_name = take("str")
            assumptions = {}
            while peek(","):
                take("punct", ",")
                keyword = take("name")
                take("punct", "=")
                flag = take("name")
                if keyword not in _SYMBOL_ASSUMPTIONS or flag not in ("True", "False"):
                    raise ValueError(f"unexpected assumption {keyword}={flag}")
                assumptions[keyword] = flag == "True"
            value = sp.Symbol(symbol_name, **assumptions)
        elif name in builders:
            args = [expression(depth + 1)]
            while peek(","):
                take("punct", ",")
                args.append(expression(depth + 1))
            if len(args) != {"Pow": 2, "cos": 1, "sin": 1}.get(name, len(args)):
                raise ValueError(f"{name} with {len(args)} arguments")
            value = builders[name](*args)
        else:
            raise ValueError(f"unexpected constructor {name!r}")
        take("punct", ")")
        return value

    result = expression(0)
    if index != len(tokens):
        raise ValueError("text after the expression")
    return result
