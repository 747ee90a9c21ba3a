"""The one exception family the command line catches and reports as a single line."""

from __future__ import annotations


class ChaindynError(Exception):
    """Base class: anything a user can cause and fix (bad spec, unwritable folder, ...)."""

    exit_code = 2


class SpecError(ChaindynError):
    """A spec file that cannot be read or does not validate; the message names file and place."""


class OutputError(ChaindynError):
    """An output folder or file that cannot be written."""
