"""Generated code (C, Python, Octave) from a chain's routines. Returns strings; only the writer touches the disk."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from chaindyn_cli.model.code_names import CODE_FORMATS

if TYPE_CHECKING:  # the formats are known without importing sympy (a regenerate with nothing to do needs no more)
    from chaindyn_cli.engine.derivation import Derivation
    from chaindyn_cli.engine.routines import ChainRoutines
    from chaindyn_cli.model.spec import ChainSpec

CODE_SUFFIXES: tuple[str, ...] = (".c", ".h", ".py", ".m")


def code_file_names(name: str, numlinks: int, closed_form: bool, formats: Sequence[str]) -> list[str]:
    """The files render_code writes for a chain, known before it is derived (the writer checks them first,
    and two chains must not write the same one)."""
    from chaindyn_cli.engine.names import OF_PARAMETERS_ONLY, identifier, routine_names

    stem = identifier(name)
    names = [f"{stem}.h", f"{stem}.c"] if "c" in formats else []
    names += [f"{stem}.py"] if "py" in formats else []
    if "m" in formats:
        for routine in routine_names(numlinks, closed_form):
            names.append(f"{stem}_{routine}.m")
            if routine not in OF_PARAMETERS_ONLY:
                names.append(f"{stem}_{routine}_many.m")
    return names


def code_symbols(name: str, numlinks: int, closed_form: bool, formats: Sequence[str]) -> list[str]:
    """The names a chain's code gives a whole program, known before it is derived: with "c", its functions
    and its header's macros (two chains must not share one, or one program cannot link or include both;
    Python modules and Octave files are told apart by their file names)."""
    from chaindyn_cli.engine.names import c_symbols

    return c_symbols(name, numlinks, closed_form) if "c" in formats else []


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
