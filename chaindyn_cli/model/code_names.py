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
#: The modules of Python's standard library, as `sys.stdlib_module_names` lists them: the union over the
#: Pythons chaindyn supports, CPython 3.10 to 3.14 and 3.15 so far (binhex only in 3.10, asyncore and distutils
#: up to 3.11, aifc and lib2to3 up to 3.12, annotationlib from 3.14, ...). Fixed here, not read from the
#: Python that runs chaindyn: which chain names are refused, and so what a spec or regenerate gives, must not
#: depend on the interpreter; and a <stem>.py of one of these names is hidden by, or hides, the module in some
#: Python a user of the generated code may run.
PYTHON_STDLIB_MODULES: frozenset[str] = frozenset(
    (
        "__future__ _abc _aix_support _android_support _apple_support _ast _ast_unparse _asyncio _bisect _blake2 "
        "_bootsubprocess _bz2 _codecs _codecs_cn _codecs_hk _codecs_iso2022 _codecs_jp _codecs_kr _codecs_tw "
        "_collections _collections_abc _colorize _compat_pickle _compression _contextvars _crypt _csv _ctypes "
        "_curses _curses_panel _datetime _dbm _decimal _elementtree _frozen_importlib _frozen_importlib_external "
        "_functools _gdbm _hashlib _heapq _hmac _imp _interpchannels _interpqueues _interpreters _io _ios_support "
        "_json _locale _lsprof _lzma _markupbase _math_integer _md5 _msi _multibytecodec _multiprocessing _opcode "
        "_opcode_metadata _operator _osx_support _overlapped _pickle _posixshmem _posixsubprocess _py_abc "
        "_py_warnings _pydatetime _pydecimal _pyio _pylong _pyrepl _queue _random _remote_debugging _scproxy "
        "_sha1 _sha2 _sha256 _sha3 _sha512 _signal _sitebuiltins _socket _sqlite3 _sre _ssl _stat _statistics "
        "_string _strptime _struct _suggestions _symtable _sysconfig _thread _threading_local _tkinter _tokenize "
        "_tracemalloc _types _typing _uuid _warnings _weakref _weakrefset _winapi _wmi _zoneinfo _zstd abc aifc "
        "annotationlib antigravity argparse array ast asynchat asyncio asyncore atexit audioop base64 bdb "
        "binascii binhex bisect builtins bz2 cProfile calendar cgi cgitb chunk cmath cmd code codecs codeop "
        "collections colorsys compileall compression concurrent configparser contextlib contextvars copy copyreg "
        "crypt csv ctypes curses dataclasses datetime dbm decimal difflib dis distutils doctest email encodings "
        "ensurepip enum errno faulthandler fcntl filecmp fileinput fnmatch fractions ftplib functools gc "
        "genericpath getopt getpass gettext glob graphlib grp gzip hashlib heapq hmac html http idlelib imaplib "
        "imghdr imp importlib inspect io ipaddress itertools json keyword lib2to3 linecache locale logging lzma "
        "mailbox mailcap marshal math mimetypes mmap modulefinder msilib msvcrt multiprocessing netrc nis nntplib "
        "nt ntpath nturl2path numbers opcode operator optparse os ossaudiodev pathlib pdb pickle pickletools "
        "pipes pkgutil platform plistlib poplib posix posixpath pprint profile profiling pstats pty pwd "
        "py_compile pyclbr pydoc pydoc_data pyexpat queue quopri random re readline reprlib resource rlcompleter "
        "runpy sched secrets select selectors shelve shlex shutil signal site smtpd smtplib sndhdr socket "
        "socketserver spwd sqlite3 sre_compile sre_constants sre_parse ssl stat statistics string stringprep "
        "struct subprocess sunau symtable sys sysconfig syslog tabnanny tarfile telnetlib tempfile termios "
        "textwrap this threading time timeit tkinter token tokenize tomllib trace traceback tracemalloc tty "
        "turtle turtledemo types typing unicodedata unittest urllib uu uuid venv warnings wave weakref webbrowser "
        "winreg winsound wsgiref xdrlib xml xmlrpc zipapp zipfile zipimport zlib zoneinfo"
    ).split()
)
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

#: The headers of one name that the C libraries' <math.h> opens itself (the generated .c includes <math.h>
#: alone, and the .h nothing), each with the libraries it is theirs in: glibc's and musl's <math.h> include
#: <features.h>, macOS's <Availability.h>, which includes <AvailabilityVersions.h> and
#: <AvailabilityInternal.h>, and that <AvailabilityInternalLegacy.h>. With the chain's folder on the include
#: path (-I) its <stem>.h would be found first, in the chain's own .c too: `cc -Ifolder -c folder/features.c`
#: failed inside <math.h>. Their other headers are in folders (<bits/floatn.h>, <sys/cdefs.h>), or not
#: identifiers (<features-time64.h>, <stdc-predef.h>: no chain's file can be named so). Fixed, not probed on
#: the machine that derives: the code is compiled elsewhere. Lower case, compared without case, as above.
LIBC_MATH_HEADERS: dict[str, str] = {
    "features": "glibc's and musl's <math.h>",
    "availability": "macOS's <math.h>",
    "availabilityversions": "macOS's <math.h> (through <Availability.h>)",
    "availabilityinternal": "macOS's <math.h> (through <Availability.h>)",
    "availabilityinternallegacy": "macOS's <math.h> (through <AvailabilityInternal.h>)",
}


def code_name_problem(name: str, formats: Sequence[str]) -> str | None:
    """Why a chain of this name cannot have code of the formats, or None. Its Python file <stem>.py must be
    importable as `import <stem>`: not a keyword (class, None), not a module of the standard library (which
    import finds first, or which the file hides from every other module: abc, types, time), not what the
    code imports itself (numpy, math: the file would import itself). Its C header <stem>.h must not be
    named as a standard header (math.h would stand for <math.h>), nor as one <math.h> includes itself
    (features.h, glibc's and musl's). Octave's files are <stem>_<routine>.m,
    shadowing nothing. Documents alone are not concerned: their names are file names only."""
    import keyword

    stem = identifier(name)
    problems = []
    if "py" in formats:
        if keyword.iskeyword(stem):
            problems.append(f"{stem} is a Python keyword, so `import {stem}` cannot read {stem}.py")
        elif stem in PYTHON_IMPORTS:
            problems.append(f"{stem}.py would import itself for the {stem} its code needs")
        elif stem in PYTHON_STDLIB_MODULES:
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
    elif "c" in formats and stem.lower() in LIBC_MATH_HEADERS:
        problems.append(
            f"{stem}.h would stand for the header {LIBC_MATH_HEADERS[stem.lower()]} includes, in the chain's own .c"
            " (which includes <math.h>) and every file compiled with its folder on the include path (-I)"
        )
    if not problems:
        return None
    return f"{name!r} cannot name the chain's code: {'; '.join(problems)}; choose another name"
