"""Whether a chain's name can name its code: the rule derive applies before it writes C or Python, here in the
model so that import, which writes the name, can refuse what derive would (a robot called numpy or class)."""

from __future__ import annotations

import re
from collections.abc import Sequence

#: The code formats derive writes (export's printers): C, Python, MATLAB/Octave.
CODE_FORMATS: tuple[str, ...] = ("c", "py", "m")


def identifier(name: str) -> str:
    """A C / Python / Octave identifier from a spec name (letters, digits, '_'; never a leading digit)."""
    text = re.sub(r"\W", "_", name, flags=re.ASCII)
    return text if text[:1].isalpha() else f"chain_{text}"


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
