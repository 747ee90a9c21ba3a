"""The only module that writes documents to disk: atomic, and silent about files whose content is unchanged."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

from chaindyn_cli.errors import OutputError


def check_writable(folder: Path) -> None:
    """Fail before any work is done when the output folder cannot be created or written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create the output folder: {exc.strerror or exc}") from None
    if not folder.is_dir():
        raise OutputError(f"{folder}: the output path exists and is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{folder}: the output folder is not writable")


def write_files(folder: Path, files: Mapping[str, str | bytes]) -> list[Path]:
    """Write every file (relative path -> text, or bytes such as a PDF) under folder; return the paths whose
    content changed.

    Each file is written to a temporary file beside it and renamed into place, so a failure leaves the
    previous version intact, never a half-written one.
    """
    changed: list[Path] = []
    for relative, text in files.items():
        target = folder / relative
        data = text.encode("utf-8") if isinstance(text, str) else text
        try:
            if target.is_file() and target.read_bytes() == data:
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            fd, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
            try:
                with os.fdopen(fd, "wb") as handle:
                    handle.write(data)
                os.replace(temporary, target)
            except BaseException:
                Path(temporary).unlink(missing_ok=True)
                raise
        except OSError as exc:
            raise OutputError(f"{target}: cannot write: {exc.strerror or exc}") from None
        changed.append(target)
    return changed
