"""Reading an input file (a spec, a URDF, samples, equations) without trusting what the path is.

A path may name a FIFO (open() waits for a writer for ever), a device (/dev/zero reads without end and
fills the memory) or a file far larger than any input of its kind. Each reader asks `read_bytes` for at
most what such a file can be, and gets either the bytes or an OSError whose strerror says, in the words
its caller already prints for an unreadable file, what is wrong.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

MIB = 1 << 20


class InputError(OSError):
    """A path that is no regular file, or one too large for its kind: its strerror is the reason."""


def read_bytes(path: str | Path, limit: int, why: str = "") -> bytes:
    """The whole of a regular file of at most `limit` bytes; `why` (e.g. "a spec is a few lines") follows the
    size in the message of a larger one."""
    st = os.stat(path)  # follows links; a loop or a missing file is the OSError the caller reports
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR))
    if not stat.S_ISREG(st.st_mode):
        raise InputError(errno.EINVAL, "not a regular file (a FIFO, a device or a socket)")
    with Path(path).open("rb") as handle:
        data = handle.read(limit + 1)
    if len(data) > limit:
        size = f"{limit // MIB} MiB" if limit % MIB == 0 else f"{limit} bytes"
        raise InputError(errno.EFBIG, f"larger than {size}" + (f" ({why})" if why else ""))
    return data
