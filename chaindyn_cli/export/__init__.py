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


#: What the generated code imports or includes by name: a chain's own file of that name would stand in for it.
PYTHON_IMPORTS: tuple[str, ...] = ("math", "numpy")
#: The C standard's headers (C99 to C23): a chain's <stem>.h would stand for one in every file compiled with
#: its folder on the include path (-I), <math.h> in the chain's own .c among them. Compared without case, as
#: a file system that does not tell math.h from Math.h finds either.
C_STANDARD_HEADERS: frozenset[str] = frozenset(
    (
        "assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal stdalign stdarg"
        " stdatomic stdbit stdbool stdckdint stddef stdint stdio stdlib stdnoreturn string tgmath threads time"
        " uchar wchar wctype"
    ).split()
)
#: POSIX's headers of one name (POSIX.1-2017; sys/ and arpa/ ones no chain's file can be): <unistd.h> and
#: <pthread.h> stand for as much on a POSIX system as a standard header does.
POSIX_HEADERS: frozenset[str] = frozenset(
    (
        "aio cpio dirent dlfcn fcntl fmtmsg fnmatch ftw glob grp iconv langinfo libgen monetary mqueue ndbm netdb"
        " nl_types poll pthread pwd regex sched search semaphore spawn strings stropts syslog tar termios trace"
        " ulimit unistd utime utmpx wordexp"
    ).split()
)


def code_name_problem(name: str, formats: Sequence[str]) -> str | None:
    """Why a chain of this name cannot have code of the formats, or None. Its Python file <stem>.py must be
    importable as `import <stem>`: not a keyword (class, None), not a module of the standard library (which
    import finds first, or which the file hides from every other module: abc, types, time), not what the
    code imports itself (numpy, math: the file would import itself). Its C header <stem>.h must not be
    named as a standard header (math.h would stand for <math.h>). Octave's files are <stem>_<routine>.m,
    shadowing nothing. Documents alone are not concerned: their names are file names only."""
    import keyword
    import sys

    from chaindyn_cli.engine.names import identifier

    stem = identifier(name)
    problems = []
    if "py" in formats:
        if keyword.iskeyword(stem):
            problems.append(f"{stem} is a Python keyword, so `import {stem}` cannot read {stem}.py")
        elif stem in PYTHON_IMPORTS:
            problems.append(f"{stem}.py would import itself for the {stem} its code needs")
        elif stem in sys.stdlib_module_names:
            problems.append(
                f"{stem} is a module of Python's standard library: `import {stem}` finds that one, not {stem}.py"
                f" (or {stem}.py hides it from every module that imports it)"
            )
    if "c" in formats and (stem.lower() in C_STANDARD_HEADERS or stem.lower() in POSIX_HEADERS):
        own = ", the chain's own .c among them" if stem.lower() == "math" else ""
        standard = "C standard" if stem.lower() in C_STANDARD_HEADERS else "POSIX"
        problems.append(
            f"{stem}.h would stand for the {standard} header <{stem.lower()}.h> in every file compiled with its"
            f" folder on the include path (-I){own}"
        )
    if not problems:
        return None
    return f"{name!r} cannot name the chain's code: {'; '.join(problems)}; choose another name"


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
