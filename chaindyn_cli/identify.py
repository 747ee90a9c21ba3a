"""Parameter identification: samples of (q, qd, qdd, tau) in, the base parameters beta by least squares out.

tau = Y_b(q, qd, qdd, g) beta (engine/regressor.py) is stacked over the samples and solved with numpy's SVD
(numpy does lstsq and SVD better than code of ours would). Y_b is evaluated straight from the exact regressor:
every coefficient of Y is a sum of  rational * monomial(kinematic symbols) * cos/sin(k . theta)  times a
signal (thetadd_k, thetad_j thetad_k, thetad_j^2, g_w), so the stacked matrix is a product features @ C with
one feature column per distinct (trig function, signal) - vectorised over the samples.

The data file (CSV, comma-separated, one header line):

    q1,...,qn, qd1,...,qdn, qdd1,...,qddn, tau1,...,taun  [, g_x, g_y, g_z]

in any order: joint angles (rad), rates (rad/s), accelerations (rad/s^2), joint torques (N m), and optionally
the upward acceleration of the base per sample (m/s^2; otherwise --gravity). A time column and the columns
--ignore-columns names are read past; any other is an error. Blank lines and lines starting with '#' are
skipped.

Joint friction (`--friction viscous,coulomb`): tau_i = (Y_b beta)_i + Fv_i qd_i + Fc_i sign(qd_i), the
usual model of a real robot's joints (Khalil and Dombre; SymPyBotics' fv_i, fc_i); `offset` adds Fo_i (a
bias of the measured torque, or the asymmetry of Coulomb friction); each kind adds one column per joint to
the stacked Y_b and one estimate per joint to the report.

Rotor inertia (`--armature`): a geared drive adds Ia_i qdd_i to tau_i (Ia_i: the rotor's inertia times the
gear ratio squared). Unlike friction it is inertial and can coincide with a link's: the regressor gets a
column per joint (regressor(spec, armature=True)) and the exact base-parameter elimination decides, so a
joint on the base gives ZZ_1R = ZZ_1 + Ia_1 + ... and the report says that Ia_1 is not estimated apart.

With the same gravity in every sample, the base parameters are those for that gravity
(regressor.base_for_gravity): with the ones for gravity in every direction, the stacked Y_b of a robot on the
floor is rank-deficient whenever a mass sits on an offset from a vertical first joint.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import re
from array import array
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import sympy as sp

from chaindyn_cli.engine.regressor import (
    GRAVITY_AXES,
    BaseParameters,
    Regressor,
    Signal,
    base_for_gravity,
    gravity_columns,
    regressor,
    torque_parameter_names,
)
from chaindyn_cli.errors import ChaindynError
from chaindyn_cli.model import symbols
from chaindyn_cli.model.inputs import MIB, read_bytes
from chaindyn_cli.model.linkage import linkage_from_spec
from chaindyn_cli.model.spec import ChainSpec, parameter_names, split_setting, value_rule


class DataError(ChaindynError):
    """A data file (or an identification option) that cannot be used; the message names file and line."""


# ---------------------------------------------------------------------------------------------------
# Numeric regressor
# ---------------------------------------------------------------------------------------------------


def _monomial_value(mono: tuple[int, ...], values: Sequence[float]) -> float:
    return math.prod(v**e for v, e in zip(values, mono) if e)


#: Samples evaluated at a time: the features (a column per frequency and signal, hundreds) of a million
#: samples would take gigabytes.
EVALUATION_CHUNK = 4096


def numeric_regressor(
    reg: Regressor, values: Mapping[sp.Symbol, float], columns: Sequence[int] | None = None
) -> Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """f(q, qd, qdd, g) -> Y (samples x n x len(columns)) for arrays of samples (samples x n, g samples x 3),
    with the kinematic symbols at `values`. columns: indices into pi (default all of Y; base.columns gives Y_b)."""
    chosen = list(range(len(reg.parameters))) if columns is None else list(columns)
    missing = [k for k in reg.kinematic if k not in values]
    if missing:
        raise ValueError(f"{reg.name}: no value for {', '.join(map(str, missing))}")
    kin = [float(values[k]) for k in reg.kinematic]
    n = reg.numlinks
    features: dict[tuple[int, tuple[int, ...], int], int] = {}
    entries: list[tuple[int, int, float]] = []  # (feature, output column, coefficient)
    for out, p in enumerate(chosen):
        for (i, s, kind, freq), poly in reg.columns[p].items():
            coefficient = sum(float(c) * _monomial_value(mono, kin) for mono, c in poly.items())
            feature = features.setdefault((kind, freq, s), len(features))
            entries.append((feature, i * len(chosen) + out, coefficient))
    table = np.zeros((len(features), n * len(chosen)))
    for feature, column, coefficient in entries:
        table[feature, column] += coefficient
    order = sorted(features.items(), key=lambda item: item[1])
    sigs = reg.signals

    def evaluate(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray) -> np.ndarray:
        q, qd, qdd, g = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd, g))
        out = np.empty((q.shape[0], n * len(chosen)))
        for start in range(0, q.shape[0], EVALUATION_CHUNK):  # the features of a chunk at a time, not of all
            part = slice(start, start + EVALUATION_CHUNK)
            out[part] = evaluate_chunk(q[part], qd[part], qdd[part], g[part])
        return out.reshape(q.shape[0], n, len(chosen))

    def evaluate_chunk(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray) -> np.ndarray:
        samples = q.shape[0]
        signal_values = np.column_stack([_signal_value(sig, qd, qdd, g) for sig in sigs]) if sigs else None
        block = np.empty((samples, len(order)))
        trig_cache: dict[tuple[int, tuple[int, ...]], np.ndarray] = {}
        for (kind, freq, s), f in order:
            trig = trig_cache.get((kind, freq))
            if trig is None:
                angle = q @ np.array(freq, dtype=float)
                trig = trig_cache[(kind, freq)] = np.cos(angle) if kind == 0 else np.sin(angle)
            block[:, f] = trig * signal_values[:, s]  # type: ignore[index]
        return block @ table

    return evaluate


def _signal_value(signal: Signal, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray) -> np.ndarray:
    if signal.kind == "acceleration":
        return qdd[:, signal.joints[0]]
    if signal.kind == "product":
        j, k = signal.joints
        return qd[:, j] * qd[:, k]
    if signal.kind == "square":
        return qd[:, signal.joints[0]] ** 2
    return g[:, GRAVITY_AXES.index(signal.axis)]


# ---------------------------------------------------------------------------------------------------
# Samples
# ---------------------------------------------------------------------------------------------------

GRAVITY_COLUMNS: tuple[str, ...] = ("g_x", "g_y", "g_z")
#: Shown at most this many problems of a data file; the rest are counted.
MAX_PROBLEMS = 20


@dataclass(frozen=True)
class Samples:
    """Measured samples, one row each (samples x n); gravity per sample (samples x 3) when the file has it."""

    source: str
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    gravity: np.ndarray | None
    time: np.ndarray | None = None  # the time column, where the file has one of numbers (not timestamps)

    def __len__(self) -> int:
        return self.q.shape[0]


def column_names(n: int) -> tuple[str, ...]:
    """The required columns of an n-link chain's data file."""
    return tuple(f"{prefix}{i}" for prefix in ("q", "qd", "qdd", "tau") for i in range(1, n + 1))


#: The largest size of a measured number: no joint angle, rate, acceleration or torque comes near it, and
#: the regressor's products of them (qd_j qd_k, times a length) stay within a double.
LARGEST_SAMPLE = 1e50

#: A column of sample times, as logs have; read past (samples need no order).
TIME_COLUMNS = ("t", "time", "timestamp")
#: pandas' name for a column that has none (its index, read back without index_col)
_PANDAS_UNNAMED = re.compile(r"Unnamed: [0-9]+")


def _columns_rule(n: int) -> str:
    times = ", ".join(TIME_COLUMNS[:-1]) + f" or {TIME_COLUMNS[-1]}"
    return (
        f"q1..q{n}, qd1..qd{n}, qdd1..qdd{n}, tau1..tau{n}, and optionally {', '.join(GRAVITY_COLUMNS)} and a"
        f" time column ({times})"
    )


def _lines(text: str) -> Iterator[tuple[int, str]]:
    """(line number, line) of CSV text, one at a time (a large file is not copied into a list of lines). Lines
    end at LF, CRLF or CR, mixed as a file edited on two systems mixes them (a CR left inside a line would
    stop the csv module); a form feed or U+2028 in a comment ends no line."""
    start, number = 0, 1
    for end in _LINE_END.finditer(text):
        yield number, text[start : end.start()]
        start, number = end.end(), number + 1
    yield number, text[start:]


_LINE_END = re.compile(r"\r\n|\r|\n")


#: The first line `sep=;` Excel writes (and reads) to name a file's separator; `sep=,` is read past.
_SEPARATOR_LINE = re.compile(r"[ ]*sep=([^\r\n])[ \t]*(?:\r\n|\r|\n|$)", re.IGNORECASE)


def _commented_header(line: str, required: Sequence[str]) -> bool:
    """A comment that is the header: `# q1,q2,...`, as numpy.savetxt(..., header=...) writes it by default."""
    return _names_columns(line.lstrip().removeprefix("#"), required)


def _names_columns(line: str, required: Sequence[str]) -> bool:
    """The line names every required column: a header, for no row of samples names any."""
    names = _fields(line)
    return all(name in names for name in required)


def parse_samples(text: str, source: str, n: int, ignored: Sequence[str] = ()) -> Samples:
    """Samples of an n-link chain from CSV text; every problem is collected and reported in one DataError.
    ignored: columns a log carries besides ours (a motor current), read past like a time column; each must be
    in the header and none we need (gravity columns may be: --gravity then says what gravity is), so a typo in
    a column we need is not skipped silently."""
    required = column_names(n)
    allowed = (*required, *GRAVITY_COLUMNS, *TIME_COLUMNS)
    text = text.removeprefix("\ufeff")  # the byte-order mark spreadsheets write at the start of UTF-8
    declared = _SEPARATOR_LINE.match(text)  # Excel's `sep=;` first line: the separator, not a header
    if declared is not None and declared[1] != ",":
        said = "tabs" if declared[1] == "\t" else repr(declared[1])
        raise DataError(f"{source}:1: the columns are separated by {said}; chaindyn reads commas (CSV)")
    lines = ((number, line) for number, line in _lines(text) if line.strip() and not (declared and number == 1))
    commented = None  # the last comment before the first other line, if it is a header (numpy's `# q1,...`)
    for number, line in lines:
        if not line.lstrip().startswith("#"):
            break
        commented = (number, line.lstrip().removeprefix("#")) if _commented_header(line, required) else None
    else:
        raise DataError(f"{source}: no header line (expected the columns {_columns_rule(n)})")
    first = (number, line)
    # after a commented header, the first other line is the header only where it names a column we read (no row
    # of samples does: a header with a typo in one name is still the header, its rows were all 'not a number');
    # else it is the first row of samples, a bad value in it too: a row with one 'NA' is not all numbers, and was
    # taken for the header (of columns '0.1', 'NA', ...)
    names_one = any(name.lower() in allowed or name in ignored for name in _fields(line))
    header_line, header = commented if commented is not None and not names_one else first
    names = _fields(header)
    for separator, said in ((";", "';'"), ("\t", "tabs")):
        if len(names) == 1 and header.count(separator) >= len(required) - 1:
            raise DataError(f"{source}:{header_line}: the columns are separated by {said}; chaindyn reads commas (CSV)")
    if names and names[-1] == "" and len(names) > 1:
        raise DataError(f"{source}:{header_line}: the header ends with a comma (an empty column name); delete it")
    if all(_number(name) is not None for name in names):
        raise DataError(
            f"{source}:{header_line}: numbers where the header belongs (the first line names the columns:"
            f" {_columns_rule(n)})"
        )
    names = [name.lower() if name.lower() in TIME_COLUMNS else name for name in names]  # Time, TIMESTAMP
    # an unnamed first column is the index pandas' df.to_csv(path) writes (`,q1,...` or `"",q1,...`), and a file
    # read back without index_col keeps that index as a column pandas names `Unnamed: 0` (a column with no name,
    # by its place), written again after the new index (`,Unnamed: 0,q1,...`) or first: leading columns so named
    # are read past, as a time column is; an empty name elsewhere stays an error
    indexed = 0
    while indexed < len(names) - 1 and ((indexed == 0 and names[0] == "") or _PANDAS_UNNAMED.fullmatch(names[indexed])):
        indexed += 1
    # read past anyway, and matched as the header's names are: Time or TIMESTAMP too
    ignored = [name for name in dict.fromkeys(ignored) if name.lower() not in TIME_COLUMNS]
    problems: list[str] = []
    for name in ignored:
        if name in required:
            problems.append(f"--ignore-columns {name!r}: chaindyn needs that column; it cannot be ignored")
        elif name not in names:
            problems.append(f"{source}:{header_line}: no column {name!r} to ignore (--ignore-columns)")
    for position, name in enumerate(names):
        if position < indexed:
            continue
        if name in ignored:
            if name in names[:position]:
                problems.append(f"{source}:{header_line}: column {name!r} given twice")
        elif name not in allowed:
            case = f" (names are lower case: {name.lower()!r})" if name.lower() in allowed else ""
            problems.append(f"{source}:{header_line}: unknown column {name!r}{case}")
        elif name in names[:position]:
            problems.append(f"{source}:{header_line}: column {name!r} given twice")
    missing = [name for name in required if name not in names]
    gravity_given = [name for name in GRAVITY_COLUMNS if name in names and name not in ignored]
    gravity_ignored = [name for name in GRAVITY_COLUMNS if name in ignored and name in names]
    if gravity_given and gravity_ignored:  # a part of gravity is no gravity: all three columns or none
        listed = ", ".join(gravity_ignored)
        problems.append(
            f"--ignore-columns {listed}: the gravity columns g_x, g_y, g_z go together; ignore all three (and give"
            " --gravity) or none"
        )
    elif gravity_given and len(gravity_given) < 3:
        missing += [name for name in GRAVITY_COLUMNS if name not in gravity_given]
    if missing:
        problems.append(f"{source}:{header_line}: missing columns {', '.join(missing)}")
    if any(name not in allowed and name not in ignored for name in names[indexed:]):  # the rule once
        problems.append(
            f"{source}:{header_line}: the columns are {_columns_rule(n)}; --ignore-columns reads past others"
        )
    if problems:
        raise DataError("\n".join(problems))
    read = [
        name not in TIME_COLUMNS and name not in ignored and position >= indexed for position, name in enumerate(names)
    ]
    values = array("d")  # the numbers read, row after row: 8 bytes each, not a Python float in a list
    rows = 0
    body = lines if header_line == first[0] else itertools.chain([first], lines)
    for number, line in body:
        if line.lstrip().startswith("#"):
            continue
        fields = _fields(line)
        if all(name in fields for name in required):  # no row of samples names our columns: a header does
            problems.append(f"{source}:{number}: the header again (two files joined?): delete it")
            continue
        if len(fields) != len(names):
            count = f"{len(fields)} field{'' if len(fields) == 1 else 's'}"
            problems.append(f"{source}:{number}: {count}, the header has {len(names)}")
            continue
        row = []
        empty = [name for name, field_text, wanted in zip(names, fields, read) if wanted and not field_text]
        if len(empty) > 1:  # one line for the row (pandas writes NaN as nothing), not one for each field
            kind = "an empty row" if len(empty) == sum(read) else "empty fields"
            problems.append(f"{source}:{number}: no numbers in {', '.join(empty)} ({kind}: NaN as pandas writes it)")
            continue
        for name, field_text, wanted in zip(names, fields, read):
            if not wanted:  # a time column is read where it holds numbers (seconds), else read past
                clock = _number(field_text) if name in TIME_COLUMNS else None
                row.append(clock if clock is not None else math.nan)
                continue
            value = _number(field_text)
            if value is None:
                problems.append(f"{source}:{number}: {name}: {field_text!r} is not a number")
                continue
            if not math.isfinite(value):
                problems.append(f"{source}:{number}: {name}: {field_text!r} is not a finite number")
            elif abs(value) > LARGEST_SAMPLE:
                problems.append(f"{source}:{number}: {name}: {field_text!r} is out of range (at most 1e50 in size)")
            row.append(value)
        if len(row) == len(names):
            values.extend(row)
            rows += 1
    if problems:
        shown = problems[:MAX_PROBLEMS]
        if len(problems) > MAX_PROBLEMS:
            shown.append(f"{source}: ... and {len(problems) - MAX_PROBLEMS} more problems")
        raise DataError("\n".join(shown))
    if not rows:
        raise DataError(f"{source}: no samples (only a header line)")
    table = np.frombuffer(values, dtype=float).reshape(rows, len(names))
    column = {name: table[:, position] for position, name in enumerate(names)}
    stack = lambda prefix: np.column_stack([column[f"{prefix}{i}"] for i in range(1, n + 1)])
    gravity = np.column_stack([column[name] for name in GRAVITY_COLUMNS]) if gravity_given else None
    clock = next((column[name] for name in TIME_COLUMNS if name in column), None)
    time = clock if clock is not None and bool(np.all(np.isfinite(clock))) else None
    return Samples(source, stack("q"), stack("qd"), stack("qdd"), stack("tau"), gravity, time)


#: A number as a CSV of samples writes it: ASCII digits, an optional sign, point and exponent; nan, inf.
_NUMBER = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)", re.IGNORECASE | re.ASCII)


def _number(text: str) -> float | None:
    """The field's number, or None: Python's float() would also take 1_000 and Arabic-Indic digits."""
    text = text.strip()
    return float(text) if _NUMBER.fullmatch(text) else None


def _fields(line: str) -> list[str]:
    """One CSV line's fields, stripped; quoted as spreadsheets write them ("q1","q2") or not."""
    return [field.strip() for field in next(csv.reader([line]), [""])]


#: Samples in a CSV: a million rows of six joints are some 200 MiB; the fit's matrices would not fit beyond.
MAX_DATA_BYTES = 1024 * MIB


def read_samples(path: str | Path, n: int, ignored: Sequence[str] = ()) -> Samples:
    """Read a data file (UTF-8 CSV); a file that cannot be read is a DataError naming it."""
    try:
        text = read_bytes(path, MAX_DATA_BYTES, "more samples than a fit here can hold").decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: cannot read data file: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read data file: {exc.strerror or exc}") from None
    return parse_samples(text, str(path), n, ignored)


# ---------------------------------------------------------------------------------------------------
# Options: values and gravity
# ---------------------------------------------------------------------------------------------------


def parse_values(items: Sequence[str], spec: ChainSpec, armature: bool = False) -> tuple[tuple[str, Fraction], ...]:
    """--value NAME=NUMBER options as (name, exact number) pairs; names must be parameters some torque of the
    chain depends on: a tip link's length L_3, or the inertia Ixx1 of a first joint about z, is none of them.
    With `armature` (--armature) the rotor inertias Ia_i are such parameters too (Ia_3=0: no rotor there)."""
    known: list[str] | None = None  # derived from a fully symbolic regressor: only when a --value names one
    problems, pairs = [], []
    for item in items:
        parsed = split_setting(item)
        if parsed is None:
            problems.append(f"--value {item!r}: expected NAME=NUMBER, e.g. L_1=0.5")
            continue
        name, number = parsed
        if known is None:
            known = _value_names(spec, armature)
        if name not in known:
            what = "no torque of {} depends on it" if name in parameter_names(spec) else "it is not a parameter of {}"
            problems.append(f"--value {item!r}: {what.format(spec.name)} (its parameters: {', '.join(known)})")
        elif number is None:
            problems.append(f"--value {item!r}: {item.partition('=')[2].strip()!r} is not a number")
        elif isinstance(number, str):
            problems.append(f"--value {item!r}: {number}")
        elif (rule := value_rule(name, number)) is not None:
            problems.append(f"--value {item!r}: {rule}")
        elif any(given == name for given, _ in pairs):
            problems.append(f"--value {item!r}: {name} is given twice")
        else:
            pairs.append((name, number))
    if problems:
        raise DataError("\n".join(problems))
    return tuple(pairs)


def _value_names(spec: ChainSpec, armature: bool) -> list[str]:
    """The parameters a --value may fix: those some torque depends on (and the rotors, with --armature). It
    derives the spec's regressor with every value a symbol, a third of a Panda's run: not done without --value."""
    known = torque_parameter_names(spec)
    if armature:
        known += [rotor for i in range(1, spec.numlinks + 1) if (rotor := symbols.armature(i).name) not in known]
    return known


def parse_gravity(text: str) -> tuple[float, float, float]:
    """--gravity GX,GY,GZ: the upward acceleration of the base in m/s^2."""
    parts = text.split(",")
    if len(parts) != 3:
        raise DataError(f"--gravity {text!r}: expected three numbers GX,GY,GZ (m/s^2), e.g. 0,0,9.81")
    # the data's rule for a number (_number), not float()'s: 9_81 is no 9.81, and float() read it as 981
    read = [(part.strip(), _number(part)) for part in parts]
    problems = [f"--gravity {text!r}: {part!r} is not a number" for part, number in read if number is None]
    problems += [
        f"--gravity {text!r}: {part!r} is not a finite number"
        for part, number in read
        if number is not None and not math.isfinite(number)
    ]
    if problems:
        raise DataError("\n".join(problems))
    numbers = [number for _, number in read if number is not None]
    if any(abs(x) > LARGEST_SAMPLE for x in numbers):  # as the samples' own numbers: products would overflow
        raise DataError(f"--gravity {text!r}: out of range (each at most 1e50 in size)")
    return numbers[0], numbers[1], numbers[2]


@dataclass(frozen=True)
class FrictionKind:
    """One kind of joint friction: its coefficient's prefix, its term in tau_i, what it is, its signal."""

    prefix: str
    term: str
    meaning: str  # with {joint}
    signal: Callable[[np.ndarray], np.ndarray]  # from the joint rates qd (samples x n)


#: The kinds `--friction` takes, in the order they are reported.
FRICTION: dict[str, FrictionKind] = {
    "viscous": FrictionKind("Fv", "Fv_i qd_i", "viscous friction of joint {joint}", lambda qd: qd),
    "coulomb": FrictionKind("Fc", "Fc_i sign(qd_i)", "Coulomb friction of joint {joint}", np.sign),
    "offset": FrictionKind(
        "Fo",
        "Fo_i",
        "torque offset of joint {joint}: a bias of the torque measured, or Coulomb friction's asymmetry",
        np.ones_like,
    ),
}
FRICTION_KINDS = tuple(FRICTION)


def parse_column_list(text: str) -> tuple[str, ...]:
    """--ignore-columns current1,current2: the names, each once."""
    names = tuple(dict.fromkeys(part.strip() for part in text.split(",") if part.strip()))
    if not names:
        raise DataError(f"--ignore-columns {text!r}: expected column names, comma-separated (current1,current2)")
    return names


def parse_friction(text: str) -> tuple[str, ...]:
    """--friction viscous, coulomb, offset or any of them comma-separated: the joint friction to estimate
    with the parameters. A kind given twice (--friction viscous --friction viscous) is that kind, as a format
    given twice is (it was refused as no kind of friction)."""
    kinds = tuple(part.strip().lower() for part in text.split(",") if part.strip())
    if not kinds or any(kind not in FRICTION_KINDS for kind in kinds):
        raise DataError(f"--friction {text!r}: expected viscous, coulomb, offset or several, e.g. viscous,coulomb")
    return tuple(kind for kind in FRICTION_KINDS if kind in kinds)


def friction_columns(samples: Samples, n: int, kinds: Sequence[str]) -> tuple[np.ndarray, list[sp.Symbol]]:
    """The stacked regressor's friction columns (rows sample-major, as Y_b's) and their parameters: per
    kind, one column per joint, its signal in joint i's rows: qd_i (viscous, Fv_i), sign(qd_i) (Coulomb,
    Fc_i) or 1 (offset, Fo_i)."""
    count = len(samples)
    columns, names = [], []
    for kind in kinds:
        signal = FRICTION[kind].signal(samples.qd)
        for i in range(n):
            column = np.zeros((count, n))
            column[:, i] = signal[:, i]
            columns.append(column.reshape(-1))
            names.append(sp.Symbol(f"{FRICTION[kind].prefix}_{i + 1}"))
    return (np.column_stack(columns) if columns else np.zeros((count * n, 0))), names


STANDARD_GRAVITY = 9.81


def default_gravity(spec: ChainSpec) -> tuple[float, float, float]:
    """9.81 m/s^2 along the spec's floor axis (ChainSpec.floor_axis)."""
    return tuple(STANDARD_GRAVITY if a == spec.floor_axis else 0.0 for a in GRAVITY_AXES)  # type: ignore[return-value]


# ---------------------------------------------------------------------------------------------------
# Least squares
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Estimate:
    parameter: sp.Symbol
    definition: sp.Expr  # in the spec's parameters (with the given values substituted)
    value: float
    std: float | None  # None when there are no residual degrees of freedom


@dataclass(frozen=True)
class Identification:
    """The least-squares estimate of the base parameters from one data file."""

    chain: str
    source: str
    values: tuple[tuple[str, Fraction], ...]  # every number used for a parameter: the spec's and --value's
    samples: int
    equations: int
    estimates: tuple[Estimate, ...]
    known: tuple[Estimate, ...]  # base parameters the values fix (moved to the torque side)
    not_excited: tuple[Estimate, ...]  # base parameters that enter no torque of these samples
    condition_number: float
    residual_rms: float
    gravity: tuple[float, float, float] | None = None  # the one gravity vector of every sample, if so
    # (joint, q's rate over qd's) near 57.3 or 1/57.3: angles in degrees, or rates in degrees per second
    suspect_units: tuple[tuple[int, float], ...] = ()
    # the one direction of every sample's gravity where its size varies (a heaving platform), if so
    gravity_direction: tuple[float, float, float] | None = None
    regrouped: tuple[sp.Symbol, ...] = ()  # base parameters (gravity in every direction) this gravity regroups
    friction: tuple[str, ...] = ()  # the joint friction estimated with them: viscous, coulomb
    friction_parameters: tuple[sp.Symbol, ...] = ()  # Fv_i, Fc_i: among the estimates (or not excited)
    armature: bool = False  # each joint's rotor inertia Ia_i was in the model
    armature_regrouped: tuple[tuple[sp.Symbol, sp.Symbol], ...] = ()  # (Ia_i, the base parameter holding it)
    silent: tuple[Estimate, ...] = ()  # base parameters no sample can excite at this one gravity (the floor's)
    joint_rms: tuple[float, ...] = ()  # the residual RMS of each joint's torque
    weighted: bool = False  # each joint's equations weighted by 1 / its residual deviation (iterated)
    weighting_passes: int = 0  # the weighted fits made until each joint's deviation settled
    weighting_settled: bool = False  # the deviations settled (else WEIGHTING_PASSES fits were made)
    weighting_skipped: bool = False  # weighting was asked for, but not applied: why is weighting_skipped_reason
    weighting_skipped_reason: str | None = None  # a key of WEIGHTING_SKIPPED
    # gravity that varies by so little it may be noise: (largest change in m/s^2, the base parameters that
    # reach the torques only through the change, estimated from it)
    barely_varying: tuple[float, tuple[sp.Symbol, ...]] | None = None
    # base parameters whose columns these samples leave dependent on others (a joint held still where COG
    # vectors and inertia then mix): not estimated, the rest is; with what to change in the experiment
    undetermined: tuple[Estimate, ...] = ()
    undetermined_advice: str = ""
    # joints whose rates are tiny next to the others' (held still, their qd and qdd only a sensor's noise):
    # (joint, RMS qd, RMS qdd, the estimates resting on its motion)
    barely_moving: tuple[tuple[int, float, float, tuple[sp.Symbol, ...]], ...] = ()
    # every name a definition may be written in, so that a script can read them with sympify's locals (a
    # parameter may be called beta, N or S, sympy's own): the chain's parameters, those with effect and
    # those without (the derive JSON's "parameters" and "zeroed"), in the chain's order, then the friction's
    names: tuple[sp.Symbol, ...] = ()

    @property
    def ill_conditioned(self) -> bool:
        return self.condition_number > ILL_CONDITIONED


#: A base parameter is determined by the samples where each unit vector of Y_b's null space has a component
#: below this along it (exactly 0 in exact arithmetic; SVD's rounding is about 1e-15).
DETERMINED = 1e-8
#: Above this condition number of the stacked Y_b the report warns: noise is amplified that much.
ILL_CONDITIONED = 1e6
#: A joint whose RMS rate and RMS acceleration are both below this fraction of the median of the other
#: joints' moves so little that its rates may be a sensor's noise: the report warns.
BARELY_MOVING = 0.05
#: An estimate rests on such a joint's motion where its columns, with that joint's qd and qdd set to 0,
#: keep less than this fraction of their size.
RESTS_ON = 0.5
#: Why --weighted was not applied (JSON "weighting_skipped_reason"), and what the text report says of it. Both
#: leave no noise to weigh by, for different reasons: with no residual degree of freedom (as many equations
#: as unknowns) the residual is 0 whatever the noise, and no deviation can be estimated at all.
WEIGHTING_SKIPPED = {
    "no_residual_freedom": "as many equations as unknowns leave no residual degrees of freedom to estimate each"
    " joint's noise from",
    "rounding_level_residual": "the residual is at rounding level, so there is no noise to weigh by",
}
#: --weighted refits with each joint's deviation from the last weighted fit's residuals until no deviation
#: changes by more than this fraction, or WEIGHTING_PASSES weighted fits are made.
WEIGHTING_SETTLED = 1e-6
WEIGHTING_PASSES = 20
#: Gravity columns whose every sample lies within this fraction of their mean's size from it vary so
#: little that it may be an accelerometer's noise (a robot on the floor): the report warns.
BARELY_VARYING = 0.01


def identify(
    spec: ChainSpec,
    samples: Samples,
    values: Sequence[tuple[str, Fraction]] = (),
    gravity: tuple[float, float, float] | None = None,
    friction: Sequence[str] = (),
    armature: bool = False,
    weighted: bool = False,
) -> Identification:
    """Least squares tau = Y_b beta (+ the friction terms) over the samples, beta the base parameters not
    fixed by the values (with `armature`, of the links and the rotors). `weighted`: then again with each
    joint's equations divided by that joint's residual deviation (joints measured with different noise, as
    Gautier's weighted least squares), the deviations from the weighted residuals and the fit repeated until
    they settle (WEIGHTING_SETTLED, at most WEIGHTING_PASSES weighted fits)."""
    chain, reg, rotors = _fitted_chain(spec, values, armature)
    if samples.gravity is not None and gravity is not None:
        raise DataError(f"{samples.source}: gravity is given both as columns g_x, g_y, g_z and by --gravity")
    g = samples.gravity if samples.gravity is not None else np.tile(gravity or default_gravity(spec), (len(samples), 1))
    chosen = _base_for_gravity_of(reg, g, logged=samples.gravity is not None)
    base, silent = chosen.base, chosen.silent
    shown = _shown_definitions(spec, dict(values), base.definitions, chosen.exact, rotors)
    # the chain the shown definitions are written in: the spec's without the values --value overrides
    written = replace(chain, values=tuple(item for item in spec.values if item[0] not in dict(values)))
    _check_fit_memory(samples, reg.numlinks * len(samples), len(base) + len(friction) * reg.numlinks, weighted)
    unused = dict.fromkeys(set(reg.kinematic) - reg.kinematic_in_y, 0.0)  # d_1: no torque depends on it

    def stacked_rows(of: Samples) -> tuple[np.ndarray, list[str]]:
        """Y_b over the samples (sample-major rows: joint i of sample k is row k n + i), with the friction
        columns after it (a copy of Y_b only when friction adds to it), and the friction terms' names."""
        stacked = numeric_regressor(reg, unused, base.columns)(of.q, of.qd, of.qdd, g)
        rows = stacked.reshape(len(of) * reg.numlinks, len(base))
        extra, names = friction_columns(of, reg.numlinks, friction)
        return (np.hstack([rows, extra]) if extra.shape[1] else rows), names

    rows, friction_names = stacked_rows(samples)
    torque = samples.tau.reshape(-1).copy()
    known, unknown = _move_known(base, shown, rows, torque)
    parameters = [*base.parameters, *friction_names]
    shown.update({name: name for name in friction_names})
    unknown += range(len(base), len(parameters))
    norms = np.sqrt(np.einsum("ij,ij->j", rows, rows))[unknown]  # no copy of the rows, as linalg.norm makes
    scale = float(norms.max()) if norms.size else 0.0
    excited = [c for c, norm in zip(unknown, norms) if norm > 1e-12 * scale]
    general = _shown_definitions(spec, dict(values), reg.base.definitions, None, rotors) if silent else {}
    absent = [Estimate(beta, general[beta], math.nan, None) for beta in silent]
    not_excited = [Estimate(parameters[c], shown[parameters[c]], math.nan, None) for c in unknown if c not in excited]
    matrix = rows if excited == list(range(rows.shape[1])) else rows[:, excited]
    del rows
    _check_solvable(spec, samples, reg.numlinks, matrix.shape, len(unknown), len(excited), bool(friction_names))
    fit = _fit(matrix, torque, reg.numlinks, weighted)
    if len(fit.loose) == matrix.shape[1]:
        weakest = fit.weakest
        involved = [str(parameters[excited[k]]) for k in np.argsort(-np.abs(weakest)) if abs(weakest[k]) > 0.1]
        raise DataError(
            f"{samples.source}: the samples do not determine any base parameter: Y_b ({matrix.shape[0]} x"
            f" {matrix.shape[1]}) has numerical rank {fit.rank} (condition number {fit.condition:.3g}); the least"
            f" determined combination involves {', '.join(involved)}: {_rank_advice(samples, friction)}"
        )
    estimates = [
        Estimate(parameters[column], shown[parameters[column]], float(fit.solution[k]), fit.spread[k])
        for k, column in enumerate(excited)
        if k not in fit.loose
    ]
    undetermined = [Estimate(parameters[excited[k]], shown[parameters[excited[k]]], math.nan, None) for k in fit.loose]
    determined = [k for k in range(len(excited)) if k not in fit.loose]  # the estimates, as columns of matrix
    kept = [excited[k] for k in determined]  # and of the stacked regressor with the friction columns
    moving = _barely_moving(
        samples, matrix if not fit.loose else matrix[:, determined], lambda still: stacked_rows(still)[0][:, kept]
    )
    moving = tuple((joint, qd, qdd, tuple(parameters[kept[k]] for k in resting)) for joint, qd, qdd, resting in moving)
    barely = chosen.barely
    return Identification(
        chain=spec.name,
        source=samples.source,
        values=chain.values,
        samples=len(samples),
        equations=matrix.shape[0],
        estimates=tuple(estimates),
        known=tuple(known),
        not_excited=tuple(not_excited),
        condition_number=fit.condition,
        residual_rms=float(np.sqrt(np.mean(fit.residual**2))) if fit.residual.size else 0.0,
        gravity=chosen.fixed,
        suspect_units=tuple(_suspect_units(samples)),
        gravity_direction=chosen.direction,
        regrouped=chosen.regrouped,
        friction=tuple(friction),
        friction_parameters=tuple(friction_names),
        armature=rotors,
        armature_regrouped=_rotors_regrouped(reg, base) if rotors else (),
        silent=tuple(absent),
        joint_rms=_joint_rms(fit.residual, reg.numlinks),
        weighted=fit.weighted,
        weighting_passes=fit.passes,
        weighting_settled=fit.settled,
        weighting_skipped=fit.skipped is not None,
        weighting_skipped_reason=fit.skipped,
        barely_varying=barely if barely is None else (barely[0], tuple(p for p in barely[1] if p in parameters)),
        undetermined=tuple(undetermined),
        undetermined_advice=_rank_advice(samples, friction) if undetermined else "",
        barely_moving=moving,
        names=(*linkage_from_spec(written).parameters, *friction_names),
    )


def _fitted_chain(
    spec: ChainSpec, values: Sequence[tuple[str, Fraction]], armature: bool
) -> tuple[ChainSpec, Regressor, bool]:
    """The chain the fit is made for (the spec's values with the given ones over them), its regressor, and
    whether the rotors are in it (the option's, or the spec's own armature: 1). Every kinematic symbol a
    torque depends on needs a number: a length is no parameter to estimate."""
    given = dict(spec.values)
    given.update(dict(values))
    rotors = armature or bool(spec.armature)
    # the option's rotors as the spec's own: a --value Ia_3=0 then fixes that rotor, as a value in the spec does
    chain = replace(spec, values=tuple(sorted(given.items())), armature=1 if rotors else spec.armature)
    # with the spec's own rotors too: a rotor its values fix at 0 is then a base parameter fixed at 0 (reported
    # with the other fixed ones), not left out
    reg = regressor(chain, rotors)
    needed = [k for k in reg.kinematic if k in reg.kinematic_in_y]
    if needed:
        names = ", ".join(map(str, needed))
        where = spec.source or spec.name
        hint = f"--value {needed[0]}=0.5, or values: in the spec"
        raise DataError(f"{where}: identification needs numbers for {names} (give {hint})")
    return chain, reg, rotors


def _move_known(
    base: BaseParameters, shown: Mapping[sp.Symbol, sp.Expr], rows: np.ndarray, torque: np.ndarray
) -> tuple[list[Estimate], list[int]]:
    """The base parameters the values fix, as estimates, their columns times their values taken from
    `torque` (in place); and the columns of those left to estimate."""
    known: list[Estimate] = []
    unknown: list[int] = []
    for column, beta in enumerate(base.parameters):
        definition = base.definitions[beta]
        if definition.free_symbols:
            unknown.append(column)
        else:
            value = float(definition)
            torque -= rows[:, column] * value
            known.append(Estimate(beta, shown[beta], value, 0.0))
    return known, unknown


def _check_solvable(
    spec: ChainSpec,
    samples: Samples,
    links: int,
    shape: tuple[int, int],
    unknown: int,
    excited: int,
    friction: bool,
) -> None:
    """Refuse a fit with nothing to estimate, nothing the samples excite, or fewer equations than unknowns
    (`shape`: the stacked columns of the excited unknowns)."""
    if not unknown:
        where = spec.source or spec.name
        raise DataError(
            f"{where}: nothing to estimate: the values fix every base parameter (an imported robot's spec has all"
            " its numbers; `chaindyn import --symbolic-inertia` leaves the masses, COGs and inertias to estimate)"
        )
    if not excited:
        raise DataError(
            f"{samples.source}: the samples excite none of the {unknown} parameters to estimate (the joints"
            " stand still, or move where no torque tells them apart)"
        )
    equations, unknowns = shape
    if equations < unknowns:
        count = len(samples)
        gives = "1 sample gives" if count == 1 else f"{count} samples give"
        what = "base parameters" if not friction else "base parameters and friction coefficients"
        if excited < unknown:
            what += " that it excites" if count == 1 else " that they excite"
        raise DataError(
            f"{samples.source}: {gives} {equations} equations for {unknowns} {what};"
            f" at least {-(-unknowns // links)} samples are needed"
        )


@dataclass(frozen=True)
class _Fit:
    """The least squares of the stacked equations: the unknowns the samples determine, and how well."""

    solution: np.ndarray  # one value per column of the matrix (those in loose: not determined)
    spread: list[float | None]  # the standard deviations (None with no residual degree of freedom)
    residual: np.ndarray
    condition: float  # of the part the samples determine
    rank: int
    loose: list[int]  # columns these samples leave undetermined
    weakest: np.ndarray  # the least determined combination of the columns (the last right singular vector)
    weighted: bool  # Gautier's weighting was applied
    passes: int = 0
    settled: bool = False
    skipped: str | None = None  # it was asked for but not applied: why (a key of WEIGHTING_SKIPPED)


def _fit(matrix: np.ndarray, torque: np.ndarray, links: int, weighted: bool) -> _Fit:
    """Least squares through the SVD, restricted to the part the samples determine where they leave some
    columns dependent on others; with `weighted`, refitted by each joint's residual deviation."""
    equations, unknowns = matrix.shape
    u, s, vt = np.linalg.svd(matrix, full_matrices=False)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    rank = int(np.sum(s > s[0] * max(matrix.shape) * np.finfo(float).eps))
    weakest = vt[-1]
    loose: list[int] = []
    if rank < unknowns:
        # x_k is determined exactly where e_k is orthogonal to the null space, the last rows of vt
        loose = [k for k in range(unknowns) if np.max(np.abs(vt[rank:, k])) > DETERMINED]
        if len(loose) == unknowns:
            return _Fit(np.zeros(unknowns), [], np.zeros(0), condition, rank, loose, weakest, False)
        u, s, vt = u[:, :rank], s[:rank], vt[:rank]  # the part the samples determine
        condition = float(s[0] / s[-1])
    freedom = equations - rank
    solution, spread = _least_squares(u, s, vt, torque, freedom)
    residual = torque - matrix @ solution
    # each joint's deviation: its degrees of freedom the same share of its equations as overall
    deviations = _deviations(residual, links, freedom, equations) if weighted and freedom else np.zeros(0)
    # exact data (a residual at rounding level) leaves nothing to weigh by; no residual freedom, no deviation
    applied = bool(deviations.size and deviations.min() > 1e-12 * float(np.max(np.abs(torque), initial=0.0)))
    if not applied:
        skipped = None if not weighted else "rounding_level_residual" if freedom else "no_residual_freedom"
        return _Fit(solution, spread, residual, condition, rank, loose, weakest, False, skipped=skipped)
    del u
    solution, spread, residual, passes, settled = _weighted_fit(matrix, torque, deviations, rank, freedom, links)
    return _Fit(solution, spread, residual, condition, rank, loose, weakest, True, passes, settled)


@dataclass(frozen=True)
class _GravityBase:
    """The base parameters the samples' gravity calls for, and what it does to those for any gravity."""

    base: BaseParameters
    fixed: tuple[float, float, float] | None  # the one gravity vector of every sample
    direction: tuple[float, float, float] | None  # or the one direction of them all, their size varying
    regrouped: tuple[sp.Symbol, ...]  # base parameters (for any gravity) that this one regroups into others
    silent: tuple[sp.Symbol, ...]  # and those that enter no torque with it
    barely: tuple[float, tuple[sp.Symbol, ...]] | None  # logged gravity that barely varies (_barely_varying)

    @property
    def exact(self) -> list[Fraction] | None:
        """The vector or the direction, exactly: what base_for_gravity took."""
        along = self.fixed if self.fixed is not None else self.direction
        return [Fraction(repr(w)) for w in along] if along is not None else None


def _base_for_gravity_of(reg: Regressor, g: np.ndarray, logged: bool) -> _GravityBase:
    """One gravity vector, or one direction, in every sample: fewer combinations reach the torques than with
    gravity in every direction (base_for_gravity); else the general base. `logged`: g is the file's columns."""
    fixed = tuple(float(w) for w in g[0]) if len(g) and bool(np.all(g == g[0])) else None
    direction = _one_direction(g) if fixed is None else None
    if direction is not None:  # one direction, and one size, but for rounding: one gravity vector
        along_it = g @ np.array(direction)
        if along_it.min() > 0 and along_it.max() - along_it.min() <= PARALLEL * along_it.max():
            fixed, direction = tuple(float(w) * float(np.median(along_it)) for w in direction), None
    along = fixed if fixed is not None else direction
    if along is None:
        return _GravityBase(reg.base, None, None, (), (), _barely_varying(reg, g) if logged else None)
    exact = [Fraction(repr(w)) for w in along]
    base = base_for_gravity(reg, exact)
    columns = gravity_columns(reg, exact)
    left = [(beta, bool(columns[k])) for beta, k in zip(reg.base.parameters, reg.base.columns) if k not in base.columns]
    regrouped = tuple(beta for beta, moves in left if moves)
    silent = tuple(beta for beta, moves in left if not moves)
    return _GravityBase(base, fixed, direction, regrouped, silent, None)  # type: ignore[arg-type]


def _weighted_fit(
    matrix: np.ndarray, torque: np.ndarray, deviations: np.ndarray, rank: int, freedom: int, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, bool]:
    """Gautier's weighted least squares: (solution, spread, residual, weighted fits made, settled). The
    deviations of one unweighted fit carry a noisy joint's error into the others' residuals: weigh, take each
    joint's deviation from the weighted fit's residuals, weigh again, until they settle. Rows are
    sample-major: joint i of sample k is row k n + i."""
    equations = matrix.shape[0]
    passes, settled = 0, False
    while passes < WEIGHTING_PASSES:
        passes += 1
        weights = np.tile(1.0 / deviations, equations // n)
        u, s, vt = np.linalg.svd(matrix * weights[:, None], full_matrices=False)
        u, s, vt = u[:, :rank], s[:rank], vt[:rank]
        solution, spread = _least_squares(u, s, vt, torque * weights, freedom)
        del u  # not held while the next pass's SVD makes its own (fit_memory counts one)
        residual = torque - matrix @ solution
        previous, deviations = deviations, _deviations(residual, n, freedom, equations)
        settled = bool(deviations.min() <= 0 or np.max(np.abs(deviations / previous - 1)) < WEIGHTING_SETTLED)
        if settled:
            break
    return solution, spread, residual, passes, settled


def _barely_moving(
    samples: Samples, matrix: np.ndarray, columns: Callable[[Samples], np.ndarray]
) -> list[tuple[int, float, float, list[int]]]:
    """Each joint whose RMS qd and RMS qdd are both below BARELY_MOVING of the median of the other joints' -
    held still, with the rates a sensor's noise - and on whose motion some estimates rest: (joint, RMS qd,
    RMS qdd, those estimates, as columns of `matrix`). An estimate rests on it where its column, the joint's
    qd and qdd set to 0 (`columns` of those samples), keeps less than RESTS_ON of its size: what the samples
    say of it is then that noise's, however small its standard deviation."""
    n = samples.qd.shape[1]
    if n < 2:
        return []
    rate = np.sqrt(np.mean(samples.qd**2, axis=0))
    accel = np.sqrt(np.mean(samples.qdd**2, axis=0))
    size = np.sqrt(np.einsum("ij,ij->j", matrix, matrix))
    found = []
    for i in range(n):
        others = [j for j in range(n) if j != i]
        if rate[i] >= BARELY_MOVING * np.median(rate[others]) or accel[i] >= BARELY_MOVING * np.median(accel[others]):
            continue
        if not rate[i] and not accel[i]:
            continue  # held exactly still: what it leaves unexcited or undetermined is reported as such
        qd, qdd = samples.qd.copy(), samples.qdd.copy()
        qd[:, i] = qdd[:, i] = 0.0
        still = columns(replace(samples, qd=qd, qdd=qdd))
        kept = np.sqrt(np.einsum("ij,ij->j", still, still))
        resting = [k for k in range(matrix.shape[1]) if kept[k] < RESTS_ON * size[k]]
        if resting:
            found.append((i + 1, float(rate[i]), float(accel[i]), resting))
    return found


#: A joint's q changes this many times as fast as its qd says (through the time column), within UNIT_CLOSE:
#: the angles are in degrees, or (the inverse) the rates in degrees per second; identify reads radians.
DEGREES = 180 / math.pi
UNIT_CLOSE = 0.05


def _suspect_units(samples: Samples) -> list[tuple[int, float]]:
    """(joint, how many times as fast q changes as qd says) where that is a degree's 57.3 or its inverse:
    q logged in degrees with qd in rad/s, or the other way round. Read off the time column between rows that
    follow each other in the file, forward in time (logs appended one after another each start their clock
    again); a joint whose q steps do not follow qd (a wrap at +-pi, noise, a shuffled file) is not judged."""
    if samples.time is None or len(samples) < 3:
        return []
    step = np.diff(samples.time)
    keep = step > 0
    moved = np.diff(samples.q, axis=0)[keep]
    said = (0.5 * (samples.qd[1:] + samples.qd[:-1]))[keep] * step[keep][:, None]  # the trapezoid rule's step
    found = []
    for joint in range(samples.q.shape[1]):
        size, travel = float(said[:, joint] @ said[:, joint]), float(np.linalg.norm(moved[:, joint]))
        if size == 0 or travel == 0:  # a joint held still (or an encoder stuck while the rate is noise)
            continue
        ratio = float(moved[:, joint] @ said[:, joint]) / size
        misfit = float(np.linalg.norm(moved[:, joint] - ratio * said[:, joint])) / travel
        if misfit < 0.2 and any(abs(ratio / unit - 1) < UNIT_CLOSE for unit in (DEGREES, 1 / DEGREES)):
            found.append((joint + 1, ratio))
    return found


#: Gravity vectors lie along one direction where each is off it by at most this, relative to its size (a
#: double's rounding of a tilted direction times a varying size).
PARALLEL = 1e-12


def _one_direction(g: np.ndarray) -> tuple[float, float, float] | None:
    """The unit vector every sample's gravity lies along, either way, its size varying (a heaving platform;
    an IMU that logs its magnitude's noise), else None. The base parameters depend on gravity's direction
    only: at rest only Y's gravity part is left, so a combination of columns vanishing in every sample vanishes
    in its inertial and its gravity part apart, whatever gravity's size."""
    sizes = np.linalg.norm(g, axis=1)
    if not len(g) or not sizes.max() > 0:
        return None
    unit = g[int(np.argmax(sizes))] / sizes.max()
    off = np.linalg.norm(np.cross(g, unit), axis=1)
    if not bool(np.all(off <= PARALLEL * sizes)):
        return None
    unit = np.where(np.abs(unit) <= PARALLEL, 0.0, unit)  # a rounding's 3e-15 beside 1 is no tilt
    return tuple(float(w) for w in unit / np.linalg.norm(unit))  # type: ignore[return-value]


def _barely_varying(reg: Regressor, g: np.ndarray) -> tuple[float, tuple[sp.Symbol, ...]] | None:
    """(largest change, the base parameters the change alone excites) where the gravity columns vary by less
    than BARELY_VARYING of their size - as an IMU bolted to the floor logs its noise -, else None. Those
    parameters enter no torque at the steady gravity (or regroup into others there): what the samples say
    of them is the noise's, however small its standard deviation."""
    mean = g.mean(axis=0)
    size = float(np.linalg.norm(mean))
    change = float(np.max(np.linalg.norm(g - mean, axis=1)))
    if size == 0 or change > BARELY_VARYING * size:
        return None
    # the mean with its components below the change's scale read as 0: (0.0004, -0.0002, 9.81) is the floor's
    steady = [Fraction(float(w)).limit_denominator(10**6) if abs(w) > BARELY_VARYING * size else 0 for w in mean]
    at_mean = base_for_gravity(reg, steady)
    only = tuple(beta for beta, k in zip(reg.base.parameters, reg.base.columns) if k not in at_mean.columns)
    return (change, only) if only else None


def _rank_advice(samples: Samples, friction: Sequence[str]) -> str:
    """What to change in the experiment: the joints that never move (or, with Coulomb friction and an
    offset, turn one way only: sign(qd) is then the offset's constant column) where there are such, else
    more motion."""
    joints = range(samples.qd.shape[1])
    still = [i + 1 for i in joints if not np.any(samples.qd[:, i]) and not np.any(samples.qdd[:, i])]
    if still:
        names = ", ".join(map(str, still))
        one = len(still) == 1
        return (
            f"joint{'' if one else 's'} {names} never move{'s' if one else ''} in these samples (qd and qdd 0"
            f" throughout): move {'it' if one else 'them'} too"
        )
    if "coulomb" in friction and "offset" in friction:
        signs = np.sign(samples.qd)
        one_way = [i + 1 for i in joints if np.all(signs[:, i] == signs[0, i])]
        if one_way:
            names, one = ", ".join(map(str, one_way)), len(one_way) == 1
            return (
                f"joint{'' if one else 's'} {names} turn{'s' if one else ''} one way only (Coulomb friction is then"
                f" an offset): turn {'it' if one else 'them'} both ways"
            )
    return "use samples that move every joint more"


def fit_memory(equations: int, unknowns: int, weighted: bool) -> int:
    """Bytes held at the fit's peak, the samples with it: the SVD. The stacked Y_b (equations x unknowns), and
    inside numpy's SVD its copy for LAPACK, LAPACK's U and the U returned: four of Y_b's size, five weighted (the
    weighted copy of Y_b too). Besides, columns of one number per equation: the samples' q, qd, qdd, tau and
    gravity, the torque, the residual, and weighted the weights, the weighted torque and a pass's residual.
    Y_b's copies before (the friction columns joined, the excited columns taken) are fewer, and the file's text
    is freed by then. Measured (peak RSS of 200000 samples of three joints: 600000 x 6 and, with the three kinds
    of friction, 600000 x 15): 4.08 and 4.04 times Y_b, 5.93 and 5.51 weighted (three passes), and the samples'
    q, qd, qdd, tau (0.67 and 0.27 times Y_b) besides; this counts 4 + 8 / unknowns and 5 + 12 / unknowns."""
    return 8 * equations * (unknowns * (5 if weighted else 4) + (12 if weighted else 8))


def _check_fit_memory(samples: Samples, equations: int, unknowns: int, weighted: bool) -> None:
    """Refuse, before any of it is built, a fit whose matrices (fit_memory: the stacked Y_b, its SVD's copies,
    the weighted copy) would not fit in the memory a process here may take (budget.memory_limit)."""
    from chaindyn_cli.model.budget import memory_limit

    needed = fit_memory(equations, unknowns, weighted)
    limit = memory_limit(1)
    if limit is not None and needed > limit:
        every = math.ceil(needed / limit)
        raise DataError(
            f"{samples.source}: {len(samples)} samples make a fit of {equations} x {unknowns} that needs about"
            f" {_size(needed)}, more than the {_size(limit)} here; keep one sample in {every}"
        )


def _size(count: int) -> str:
    """Bytes in the unit a person reads: 115 KiB, 2.6 GiB."""
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20)):
        if count >= scale:
            return f"{count / scale:.1f} {unit}"
    return f"{math.ceil(count / 1024)} KiB"


def _least_squares(
    u: np.ndarray, s: np.ndarray, vt: np.ndarray, torque: np.ndarray, freedom: int
) -> tuple[np.ndarray, list[float | None]]:
    """The solution of the least squares whose matrix has the SVD u s vt, and each unknown's standard
    deviation sigma^2 (A^T A)^-1 (sigma^2 the residual variance; None with no residual degree of freedom)."""
    solution = vt.T @ ((u.T @ torque) / s)
    if not freedom:
        return solution, [None] * len(s)
    fitted = u @ (u.T @ torque)
    variance = float((torque - fitted) @ (torque - fitted)) / freedom
    return solution, [float(x) for x in np.sqrt(variance * np.sum((vt.T / s) ** 2, axis=1))]


def _deviations(residual: np.ndarray, n: int, freedom: int, equations: int) -> np.ndarray:
    """Each joint's residual deviation: its RMS, its degrees of freedom the same share of its equations as
    overall."""
    return np.array(_joint_rms(residual, n)) / math.sqrt(freedom / equations)


def _joint_rms(residual: np.ndarray, n: int) -> tuple[float, ...]:
    """The RMS of each joint's residuals (the rows are sample-major: joint i of sample k is row k n + i)."""
    return tuple(float(np.sqrt(np.mean(r**2))) for r in residual.reshape(-1, n).T)


def _rotors_regrouped(reg: Regressor, base: BaseParameters) -> tuple[tuple[sp.Symbol, sp.Symbol], ...]:
    """Each rotor inertia Ia_i that is no base parameter itself, with the base parameter its column went into."""
    out = []
    for i in range(reg.numlinks):
        rotor = symbols.armature(i + 1)
        if rotor in base.parameters:
            continue
        holder = next((b for b in base.parameters if rotor in base.regrouping[b].free_symbols), None)
        if holder is not None:
            out.append((rotor, holder))
    return tuple(out)


def _shown_definitions(
    spec: ChainSpec,
    values: Mapping[str, Fraction],
    definitions: Mapping[sp.Symbol, sp.Expr],
    gravity: Sequence[Fraction] | None = None,
    armature: bool = False,
) -> dict[sp.Symbol, sp.Expr]:
    """Each base parameter's definition as the spec has it (L_1 m_2 + ..., clearer than the numbers put in),
    wherever that is exactly the definition with the values substituted; else the latter. `gravity`: the
    base parameters are those for that one gravity vector (base_for_gravity). A --value overrides the spec's
    own value of that parameter, so the spec is taken without it (its definitions would never match)."""
    general = regressor(replace(spec, values=tuple(item for item in spec.values if item[0] not in values)), armature)
    symbolic = (general.base if gravity is None else base_for_gravity(general, gravity)).definitions
    substitution = {symbols.by_name(name): sp.Rational(v.numerator, v.denominator) for name, v in values.items()}
    shown = {}
    for beta, definition in definitions.items():
        general = symbolic.get(beta)
        same = general is not None and sp.expand(general.xreplace(substitution) - definition) == 0
        shown[beta] = general if same else definition
    return shown


# ---------------------------------------------------------------------------------------------------
# Reports
# ---------------------------------------------------------------------------------------------------


def render_text(result: Identification) -> str:
    """A table for people: each base parameter, its estimate, standard deviation and definition."""
    coefficients = sum(e.parameter in result.friction_parameters for e in result.estimates)
    friction = f" and {_count(coefficients, 'friction coefficient')}" if coefficients else ""
    lines = [
        f"{result.chain}: {_count(len(result.estimates) - coefficients, 'base parameter')}{friction} from"
        f" {result.samples}"
        f" sample{'s' if result.samples != 1 else ''} ({result.equations} equations) in {result.source}",
        f"condition number of Y_b{' (the part these samples determine)' if result.undetermined else ''}:"
        f" {result.condition_number:.4g}; residual RMS: {result.residual_rms:.3g} N m",
    ]
    table = [("parameter", "estimate", "std. dev.", "unit", "definition")]
    for e in result.estimates:
        std = "n/a" if e.std is None else f"{e.std:.3g}"
        definition = _definition_text(e, result.friction_parameters)
        table.append((str(e.parameter), f"{e.value:.10g}", std, unit(e.parameter), definition))
    widths = [max(len(row[c]) for row in table) for c in range(4)]
    for row in table:
        lines.append("  " + "  ".join(cell.ljust(width) for cell, width in zip(row[:4], widths)) + "  " + row[4])
    if any(e.std is None and not math.isnan(e.value) for e in result.estimates):
        lines.append(
            "std. dev. n/a: as many equations as unknowns leave no residual to tell the noise from; more samples"
            " give them"
        )
    if result.friction:
        terms = " + ".join(FRICTION[kind].term for kind in result.friction)
        lines.append(f"friction: tau_i = (Y_b beta)_i + {terms}, estimated with the base parameters")
    if result.armature:
        line = "rotor inertia: tau_i gains Ia_i qdd_i, Ia_i among the base parameters"
        if result.armature_regrouped:
            held = ", ".join(f"{rotor} in {beta}" for rotor, beta in result.armature_regrouped)
            line += f"; not apart from a link's inertia (regrouped): {held}"
        lines.append(line)
    if result.known:
        fixed = ", ".join(f"{e.parameter} = {e.value:.10g}" for e in result.known)
        lines.append(f"fixed by the values: {fixed}")
    if result.not_excited:
        names = ", ".join(str(e.parameter) for e in result.not_excited)
        lines.append(f"not excited by these samples (not estimated): {names}")
    if result.undetermined:
        names = ", ".join(str(e.parameter) for e in result.undetermined)
        lines.append(
            f"warning: not determined by these samples, each only in combination with others (not estimated):"
            f" {names}; {result.undetermined_advice}"
        )
    along = ", ".join(f"{w:.6g}" for w in result.gravity_direction or ())
    if result.gravity_direction is not None:
        lines.append(
            f"gravity lies along ({along}) in every sample, its size varying: the base parameters are those for"
            " that direction"
        )
    g = ", ".join(f"{w:g}" for w in result.gravity or ())
    with_gravity = f"gravity ({g})" if result.gravity is not None else f"gravity along ({along})"
    if result.silent:
        names = ", ".join(str(e.parameter) for e in result.silent)
        lines.append(
            f"enter no torque with {with_gravity} in every sample, whatever the motion (not estimated): {names}"
        )
    if result.weighted:
        rms = ", ".join(f"{x:.3g}" for x in result.joint_rms)
        fits = _count(result.weighting_passes, "weighted fit")
        until = (
            f"settled after {fits}"
            if result.weighting_settled
            else f"still changing by more than {WEIGHTING_SETTLED:g} after {fits}"
        )
        lines.append(
            f"weighted least squares: each joint's equations by 1 / its residual deviation (RMS {rms} N m), the"
            f" deviations re-estimated from each weighted fit: {until}"
        )
    if result.weighting_skipped_reason is not None:
        lines.append(f"--weighted: not applied: {WEIGHTING_SKIPPED[result.weighting_skipped_reason]}")
    if result.ill_conditioned:
        lines.append(
            f"warning: Y_b is ill-conditioned ({result.condition_number:.3g} > {ILL_CONDITIONED:g}): the samples"
            " hardly tell some parameters apart and their estimates are unreliable (see the std. dev.); move every"
            " joint more, faster"
        )
    for joint, rate, accel, resting in result.barely_moving:
        one = len(resting) == 1
        rest, estimates, them = ("rests", "its estimate is", "it") if one else ("rest", "their estimates are", "them")
        lines.append(
            f"warning: joint {joint} hardly moves (RMS qd {rate:.3g} rad/s, qdd {accel:.3g} rad/s^2, under"
            f" {BARELY_MOVING:.0%} of the other joints'), which may be sensor noise; {', '.join(map(str, resting))}"
            f" {rest} on its motion, and {estimates} the noise's if it is (move joint {joint}, or fix {them} by values)"
        )
    if result.barely_varying is not None and result.barely_varying[1]:
        change, only = result.barely_varying
        reach, estimates = ("reaches", "its estimate is") if len(only) == 1 else ("reach", "their estimates are")
        lines.append(
            f"warning: gravity changes by at most {change:.3g} m/s^2 across the samples, which may be sensor noise;"
            f" {', '.join(map(str, only))} {reach} the torques only through that change, and {estimates} the"
            " noise's if it is (give --gravity without the g_ columns to take gravity as constant)"
        )
    for joint, ratio in result.suspect_units:
        likely = "q in degrees" if ratio > 1 else "qd (and qdd) in degrees per second"
        lines.append(
            f"warning: joint {joint}'s q changes {ratio:.3g} times as fast as its qd says (by the time column):"
            f" {likely}? identify reads radians, rad/s and rad/s^2"
        )
    if result.regrouped:
        names = ", ".join(str(p) for p in result.regrouped)
        them = "them" if len(result.regrouped) > 1 else "it"
        lines.append(
            f"regrouped into the others, with {with_gravity} in every sample: {names}"
            f" (samples with the base tilted would estimate {them} apart)"
        )
    return "\n".join(lines) + "\n"


#: The SI unit of a base parameter or friction coefficient, by its name's prefix (a base parameter has the
#: unit of the standard parameter it is named after), with lengths in m, angles in rad and torques in N m.
UNITS = {
    "m": "kg",
    **dict.fromkeys(("MX", "MY", "MZ"), "kg m"),
    **dict.fromkeys(("XX", "XY", "XZ", "YY", "YZ", "ZZ", "Ia"), "kg m^2"),
    "Fv": "N m s/rad",
    "Fc": "N m",
    "Fo": "N m",
}


def unit(parameter: sp.Symbol) -> str:
    """The parameter's SI unit (kg m^2 for ZZ_1R), or '' for a name of no known kind."""
    return UNITS.get(parameter.name.split("_")[0], "")


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}{'' if number == 1 else 's'}"


def _definition_text(e: Estimate, friction: Sequence[sp.Symbol]) -> str:
    """A base parameter's definition; for a friction coefficient or a rotor inertia on its own, what it is
    (its definition is itself)."""
    joint = symbols.rotor_joint(e.parameter)
    if joint is not None and e.definition == e.parameter:
        return f"rotor inertia of joint {joint}, reflected to the joint"
    if e.parameter not in friction:
        return sp.sstr(e.definition)
    prefix, joint = e.parameter.name.split("_")
    kind = next(kind for kind in FRICTION.values() if kind.prefix == prefix)
    return kind.meaning.format(joint=joint)


def _entry(e: Estimate) -> dict[str, object]:
    value = None if math.isnan(e.value) else e.value
    return {
        "name": str(e.parameter),
        "estimate": value,
        "std": e.std,
        "unit": unit(e.parameter),
        "definition": sp.sstr(e.definition),
    }


def render_json(result: Identification) -> str:
    """The same for scripts: estimates as numbers, definitions as strings sympy.sympify reads."""
    document = {
        "chain": result.chain,
        "data": result.source,
        "samples": result.samples,
        "equations": result.equations,
        "condition_number": result.condition_number if math.isfinite(result.condition_number) else None,
        "residual_rms": result.residual_rms,
        "residual_rms_per_joint": list(result.joint_rms),
        "weighted": result.weighted,
        "weighting_passes": result.weighting_passes,
        "weighting_settled": result.weighting_settled,
        "weighting_skipped": result.weighting_skipped,
        "weighting_skipped_reason": result.weighting_skipped_reason,
        "values": {name: float(value) for name, value in result.values},
        "names": [str(name) for name in result.names],
        "parameters": [_entry(e) for e in result.estimates],
        "fixed": [
            {"name": str(e.parameter), "value": e.value, "definition": sp.sstr(e.definition)} for e in result.known
        ],
        "not_excited": [{"name": str(e.parameter), "definition": sp.sstr(e.definition)} for e in result.not_excited],
        "undetermined": [{"name": str(e.parameter), "definition": sp.sstr(e.definition)} for e in result.undetermined],
        "undetermined_advice": result.undetermined_advice or None,
        "silent": [{"name": str(e.parameter), "definition": sp.sstr(e.definition)} for e in result.silent],
        "ill_conditioned": result.ill_conditioned,
        "gravity_barely_varies": None
        if result.barely_varying is None
        else {"change": result.barely_varying[0], "parameters": [str(p) for p in result.barely_varying[1]]},
        "joints_barely_moving": [
            {"joint": joint, "qd_rms": rate, "qdd_rms": accel, "parameters": [str(p) for p in resting]}
            for joint, rate, accel, resting in result.barely_moving
        ],
        "gravity": list(result.gravity) if result.gravity is not None else None,
        "units_suspect": [{"joint": joint, "ratio": ratio} for joint, ratio in result.suspect_units],
        "gravity_direction": list(result.gravity_direction) if result.gravity_direction is not None else None,
        "regrouped": [str(p) for p in result.regrouped],
        "friction": list(result.friction),
        "armature": result.armature,
        "armature_regrouped": {str(rotor): str(beta) for rotor, beta in result.armature_regrouped},
    }
    return json.dumps(document, indent=2) + "\n"


def identify_file(
    spec: ChainSpec,
    data: str | Path,
    values: Sequence[str] = (),
    gravity: str | None = None,
    friction: str | None = None,
    armature: bool = False,
    weighted: bool = False,
    ignored_columns: str | None = None,
) -> Identification:
    """What `chaindyn identify` does: options parsed, data read, least squares solved."""
    pairs = parse_values(values, spec, armature)
    g = parse_gravity(gravity) if gravity is not None else None
    kinds = parse_friction(friction) if friction is not None else ()
    ignored = parse_column_list(ignored_columns) if ignored_columns is not None else ()
    try:  # a file near MAX_DATA_BYTES is read in text, then in numbers: that too may find the memory taken
        samples = read_samples(data, spec.numlinks, ignored)
    except MemoryError:
        raise DataError(f"{data}: not enough free memory to read the samples; use fewer") from None
    try:
        return identify(spec, samples, pairs, g, kinds, armature, weighted)
    except MemoryError:  # the fit was thought to fit (_check_fit_memory), but the machine's memory is taken
        raise DataError(f"{data}: not enough free memory for a fit of {len(samples)} samples; use fewer") from None
