"""Missing test tools and extras: skipped on a developer's machine, a failure under CI.

CI (`.ci/run`, which sets CI=true) installs every reader, engine and robot file the tests use, so a check
that would skip there is a check that did not run: it fails instead, naming what is missing.

One exception, on purpose: the published source documents (`../shared/reference`) are reference data that
never enters the project and that `.ci/run` cannot install, so the tests that read them (test_reference,
test_corrections, the published totals of test_compactness, ...) skip with that reason wherever the folder is
absent, CI or not; `.ci/run` says at its start whether it is there.
"""

from __future__ import annotations

import os
from types import ModuleType

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def missing(reason: str) -> None:
    """Skip, or under CI fail, for a tool or extra that is not installed."""
    if in_ci():
        pytest.fail(f"{reason}; under CI every check must run")
    pytest.skip(reason)


def require_module(name: str, reason: str) -> ModuleType:
    """The module, imported; else skipped (failed under CI)."""
    try:
        return __import__(name)
    except ImportError:
        missing(reason)
        raise  # not reached: missing() raises
