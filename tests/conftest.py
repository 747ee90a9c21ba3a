"""Shared fixtures: the repository's spec files and one derivation per chain for the whole session."""

from __future__ import annotations

import functools
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # run from a checkout without installing the package
    sys.path.insert(0, str(REPO_ROOT))

from chaindyn_cli import ChainSpec, Derivation, derive, load_spec  # noqa: E402


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--regen-golden",
        action="store_true",
        help="rewrite tests/golden/ from the current templates instead of comparing with it",
    )


def pytest_configure(config: pytest.Config) -> None:
    """The golden-file tests read this switch (also settable as CHAINDYN_REGEN_GOLDEN=1).

    The tests (and the processes they start) keep their cache and its secret in a folder of their own,
    never in the user's ~/.cache/chaindyn.
    """
    if config.getoption("--regen-golden"):
        os.environ["CHAINDYN_REGEN_GOLDEN"] = "1"
    _TEST_CACHE.append(tempfile.mkdtemp(prefix="chaindyn-test-cache-"))
    os.environ["XDG_CACHE_HOME"] = _TEST_CACHE[-1]
    os.environ.pop("CHAINDYN_CACHE_DIR", None)


def pytest_unconfigure(config: pytest.Config) -> None:
    for folder in _TEST_CACHE:
        shutil.rmtree(folder, ignore_errors=True)


_TEST_CACHE: list[str] = []


def spec_files() -> list[Path]:
    """Every spec of the repository (specs/**/*.yaml), sorted."""
    return sorted(REPO_ROOT.glob("specs/**/*.yaml"))


def rational_chain() -> ChainSpec:
    """Offsets along perpendicular axes and a COG off the link line: a base parameter rational in the
    lengths, m_2R = m_2 + m_3 zcog3 / (L_1 + d_2) (found by bench/estimate.py's robot-like sample, which it
    crashed: the relations of the constants and the generated code took definitions to be polynomials)."""
    from chaindyn_cli.model.spec import parse_spec

    return parse_spec(
        "name: rational4\n"
        "links: [{zero: 90, cog: [0, 0, 0]}, {relation: perpz, offset: d, zero: 180, cog: [0, ycog2, 0]},"
        " {relation: par, zero: 90, cog: [xcog3, 0, zcog3]},"
        " {relation: perpz, offset: d, zero: 180, cog: [0, ycog4, zcog4]}]\n"
        "inertia: full\n",
        "rational4.yaml",
    )


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """A test asking for `spec_path` runs once per spec file (skipped while there are none)."""
    if "spec_path" in metafunc.fixturenames:
        files = spec_files()
        if files:
            metafunc.parametrize("spec_path", files, ids=[p.stem for p in files])
        else:
            skip = pytest.mark.skip(reason="no spec files under specs/ yet")
            metafunc.parametrize("spec_path", [pytest.param(None, marks=skip)])


@pytest.fixture
def spec(spec_path: Path) -> ChainSpec:
    return load_spec(spec_path)


@pytest.fixture(scope="session")
def derived() -> Callable[[ChainSpec], Derivation]:
    """derive(), cached across all test modules (derivations of 5-link trees take seconds)."""
    return functools.cache(derive)
