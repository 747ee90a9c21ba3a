"""Whether the process that named a temporary file or folder after itself (its PID) still runs.

Temporaries carry their maker's PID so that a later run can tell what a killed run left (remove it) from what
a live run is writing (leave it): a run's lock covers one folder, not every run that writes below it.
"""

from __future__ import annotations

import os


def alive(pid: int) -> bool:
    """Whether a process with this PID exists (one of another user's counts: it may be writing)."""
    if pid <= 0:  # 0 and negative PIDs name process groups, not a process
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # none, or a number no PID can be
        return False
    except OSError:  # exists, and belongs to someone else (EPERM)
        return True
    return True
