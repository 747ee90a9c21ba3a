"""Reading an input file (a spec, a URDF, samples, equations) without trusting what the path is.

A path may name a device (/dev/zero reads without end and fills the memory), a pipe (`<(xacro arm.xacro)`,
read like a file) or a file far larger than any input of its kind. Each reader asks `read_bytes` for at
most what such a file can be, and gets either the bytes or an OSError whose strerror says, in the words
its caller already prints for an unreadable file, what is wrong. An input argument given as `-` is
standard input (`StdinPath`), read the same way, to the same limit, and named `<stdin>` in messages.
"""

from __future__ import annotations

import errno
import os
import stat
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

MIB = 1 << 20
#: How messages name standard input, as they name a file by its path.
STDIN_NAME = "<stdin>"

if TYPE_CHECKING:
    _ConcretePath = Path
else:
    _ConcretePath = type(Path())  # PosixPath: Path itself cannot be subclassed before Python 3.12


class StdinPath(_ConcretePath):
    """Standard input where a path is read (`chaindyn derive -`): str() is `<stdin>`, which every message
    names it by, and read_bytes reads the stream. Its own type, so that a file named `-` (`./-`) or
    `<stdin>` stays a file."""


def stdin_path() -> StdinPath:
    return StdinPath(STDIN_NAME)


#: The stream standard input was read from and its bytes: it can be read only once, and a message that reads
#: its input again for a line number (spec.at_name) gets the same bytes.
_stdin_read: tuple[object, bytes] | None = None


def stdin_bytes() -> bytes | None:
    """What read_bytes read from standard input, if it did (from the stream that is standard input now)."""
    stream = getattr(sys.stdin, "buffer", None)
    return _stdin_read[1] if _stdin_read is not None and _stdin_read[0] is stream and stream is not None else None


def _read_stdin(limit: int, why: str) -> bytes:
    global _stdin_read
    stream = getattr(sys.stdin, "buffer", None)
    if stream is None:  # started with standard input closed (<&-)
        raise InputError(errno.EBADF, "standard input is closed")
    if (data := stdin_bytes()) is None:
        data = read_up_to(stream.read, limit)
        _stdin_read = (stream, data)
    if not data:
        raise InputError(errno.ENODATA, "standard input is empty (pipe the file into it)")
    return within(data, limit, why)


class InputError(OSError):
    """A path that is a device or a socket, or a file too large for its kind: its strerror is the reason."""


def read_bytes(path: str | Path, limit: int, why: str = "", pipes: bool = True) -> bytes:
    """The whole of a regular file or a pipe of at most `limit` bytes; `why` (e.g. "a spec is a few lines")
    follows the size in the message of a larger one. `pipes=False` for a file the run may replace (an
    output already there), which is never a pipe to wait on."""
    if isinstance(path, StdinPath):
        return _read_stdin(limit, why)
    st = os.stat(path)  # follows links; a loop or a missing file is the OSError the caller reports
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR))
    if not (stat.S_ISREG(st.st_mode) or (pipes and stat.S_ISFIFO(st.st_mode))):  # a pipe: read to the limit
        kind = "a device or a socket" if pipes else "a pipe, a device or a socket"
        raise InputError(errno.EINVAL, f"not a regular file{' or a pipe' if pipes else ''} ({kind})")
    if stat.S_ISREG(st.st_mode) and st.st_size > limit:  # known before a byte is read
        raise _too_large(limit, why)
    with Path(path).open("rb") as handle:
        return within(read_up_to(handle.read, limit), limit, why)


def within(data: bytes, limit: int, why: str = "") -> bytes:
    """data, if it is at most `limit` bytes, else the InputError read_bytes raises for such a file (for bytes
    read already: a pipe, which can be read only once)."""
    if len(data) > limit:
        raise _too_large(limit, why)
    return data


def _too_large(limit: int, why: str) -> InputError:
    size = f"{limit // MIB} MiB" if limit % MIB == 0 else f"{limit} bytes"
    return InputError(errno.EFBIG, f"larger than {size}" + (f" ({why})" if why else ""))


def read_up_to(read: Callable[[int], bytes], limit: int) -> bytes:
    """What read(n) gives up to limit + 1 bytes (more than `limit`: the source is larger), in pieces of at
    most a MiB: one read(limit + 1) would set aside the whole limit (1 GiB for samples) every time."""
    chunks, total = [], 0
    while total <= limit and (chunk := read(min(MIB, limit + 1 - total))):
        chunks.append(chunk)
        total += len(chunk)
    return b"".join(chunks)
