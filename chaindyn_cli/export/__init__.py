"""Generated code (C, Python, Octave) from a chain's routines. Returns strings; only the writer touches the disk."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the formats are known without importing sympy (a regenerate with nothing to do needs no more)
    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.engine.routines import ChainRoutines
    from chaindyn_cli.model.spec import ChainSpec

CODE_FORMATS: tuple[str, ...] = ("c", "py", "m")
CODE_SUFFIXES: tuple[str, ...] = (".c", ".h", ".py", ".m")


def generate_code(
    spec: ChainSpec, derivation: Derivation | None = None, formats: Sequence[str] = CODE_FORMATS
) -> dict[str, str]:
    """{file name: text} for the chosen code formats ("c": .h and .c, "py": .py, "m": one .m per routine and
    a _many.m per routine of a state).

    With a derivation the closed-form matrices compete with the recursions and B, C are generated;
    without one (long chains) only the recursions are used.
    """
    from chaindyn_cli.engine.routines import build_routines

    return render_code(build_routines(spec, derivation), formats)


def render_code(chain: ChainRoutines, formats: Sequence[str] = CODE_FORMATS) -> dict[str, str]:
    from chaindyn_cli.export import c, octave, python

    printers = {"c": c.generate, "py": python.generate, "m": octave.generate}
    unknown = [f for f in formats if f not in printers]
    if unknown:
        raise ValueError(f"unknown code formats {unknown}")
    files: dict[str, str] = {}
    for fmt in formats:
        files.update(printers[fmt](chain))
    return files
