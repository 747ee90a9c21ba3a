"""Python code for one chain: `<name>.py`, needing only NumPy (and the standard library's math).

The module offers `mass_matrix(q, p)`, `gravity(q, p, g)`, `velocity_terms(q, qd, p)`,
`inverse_dynamics(q, qd, qdd, p, g)`, `forward_dynamics(q, qd, tau, p, g)`, `B(q, p)`, `C(q, p)`,
`coriolis_matrix(q, qd, p)` (C(q, qd) of the Christoffel symbols: C(q, qd) qd = h, dM/dt - 2 C(q, qd) skew),
`kinetic_energy(q, qd, p)` and `potential_energy(q, p, g)` (floats), `regressor(q, qd, qdd, k, g)`,
`standard_parameters(p)`, `base_regressor(q, qd, qdd, k, g)`, `base_parameters(p)`,
`floor_base_regressor(q, qd, qdd, k, g)`, `floor_base_parameters(p)` and `PARAMETERS` (the parameter names
in the order of p), `KINEMATIC` (those of k, what the regressors take: the lengths and offsets that place
the frames), `VALUES` (the numbers the spec fixed, not in p), `ZEROED` (names without effect, not in p),
`STANDARD_PARAMETERS` (pi, the columns of Y), `BASE_PARAMETERS` (beta, the columns of Y_b), `FLOOR_AXIS`
and `FLOOR_BASE_PARAMETERS` (the base parameters when gravity is fixed along that axis). `p` and `k` are
sequences in that order or mappings from those names (a name fixed by VALUES, or unknown, is an error).
Vectors come back as 1-D arrays, matrices as 2-D arrays. forward_dynamics raises numpy.linalg.LinAlgError
when a Cholesky pivot of M is not positive.

Each routine that takes a state also comes as `<routine>_many`, the same arithmetic on NumPy arrays: q, qd,
qdd and tau of shape (S, N), one state per row, p and k shared, g shared (3 numbers) or one per state
(shape (S, 3): a tilting base, or samples taken in several mountings); the results stacked along a first
axis of length S. One call for a trajectory instead of S calls: a state costs tens of nanoseconds, not the
microsecond of a Python call.
"""

from __future__ import annotations

import ast
import keyword
import re
from dataclasses import replace

from chaindyn_cli.engine.routines import NOT_OF_MOTION, STATE_ARRAYS, ChainRoutines, Routine
from chaindyn_cli.export.common import Dialect, Reserved, Schedule, c_number, chain_names, header_lines

_AXES = ("x", "y", "z")


def _element(array: str, i: int) -> str:
    return f"g{_AXES[i]}" if array == "g" else f"{array}{i + 1}"


LAYOUT = "vectors are 1-D NumPy arrays, matrices 2-D (M[i, j], from 0)."
FAILURE = (
    "forward_dynamics raises numpy.linalg.LinAlgError when a Cholesky pivot of M is not positive (M is not"
    " positive definite). p: a sequence in the order above, or a mapping from the names as strings (PARAMETERS)."
)

_HELPERS = '''

def _vector(x, n, name):
    """x as n finite numbers: a sequence, or an array of any shape with n entries. The common case, a 1-D
    array or a list of floats, costs one sum, a finite float only where every entry is a finite real number
    (a string, a list, None or a complex number cannot be added to a float); _numbers does the rest."""
    if type(x) is np.ndarray:
        values = x.tolist()  # a 1-D array's numbers; of another shape nested lists or one number: not summed
    elif type(x) is list or type(x) is tuple:
        values = x
    else:
        return _numbers(x, n, name)
    try:  # times 0: 0.0 for a finite float, NaN for NaN or an infinity; a complex number is not ordered
        if len(values) == n and 0.0 <= sum(values, 0.0) * 0.0:
            return values
    except (TypeError, ValueError, OverflowError):
        pass
    return _numbers(x, n, name)


def _numbers(x, n, name, names=None):
    """x as n finite floats, from any sequence or array of n entries (a column (n, 1) too), or the TypeError
    or ValueError that names the argument, the entry (and its parameter, from names) and what is wrong: a
    string is no number here, nor NaN or an infinity (sin(inf) has no value, a NaN pivot no Cholesky)."""
    numbers = f"{n} number{'s' if n != 1 else ''}"
    if x is None or isinstance(x, (str, bytes)):
        raise TypeError(f"{name}: expected {numbers}, got {x!r}")
    try:
        array = np.asarray(x, dtype=object)  # each entry as given (a list of a float and a str is no str array)
    except ValueError:  # nested sequences of different lengths
        raise ValueError(f"{name}: expected {numbers}, got nested sequences of different lengths") from None
    if array.size != n:
        shape = f" (shape {array.shape})" if array.ndim > 1 else ""
        raise ValueError(f"{name}: expected {n} value{'s' if n != 1 else ''}, got {array.size}{shape}")
    values = []
    for k, entry in enumerate(array.ravel().tolist()):
        where = f"{name}: entry {k}" if names is None else f"{name}: {names[k]} (entry {k})"
        if entry is None or isinstance(entry, (str, bytes, complex)):
            raise TypeError(f"{where} is not a real number: {entry!r}")
        try:
            value = float(entry)
        except (TypeError, ValueError):
            raise TypeError(f"{where} is not a number: {entry!r} ({type(entry).__name__})") from None
        except OverflowError:
            raise ValueError(f"{where} is too large for a float") from None
        if not np.isfinite(value):
            raise ValueError(f"{where} is {value!r}, not a finite number")
        values.append(value)
    return values


def _parameters(p, names=None, label="p", harmless=ZEROED):
    """p in the order of PARAMETERS (or of names), from a sequence in that order or a mapping from the names
    (anything with keys(): a dict, a pandas Series; or a NumPy record), as finite numbers (as _vector). A
    mapping may hold more than names only where that is harmless (by default the ZEROED names, which have
    no effect on the equations of motion; k may be given all of p); a name fixed by the spec's values
    (VALUES), unknown, or ZEROED where it would count (pi and V read those as 0) is an error, not a value
    silently unused."""
    names = PARAMETERS if names is None else names
    if type(p) is list or type(p) is tuple:  # the common cases first
        values = p
    elif type(p) is np.ndarray and p.dtype.names is None:
        values = p.tolist()
    elif type(p) is dict and len(p) == len(names):  # a dict with every name has no other key
        try:
            values = [p[name] for name in names]
        except KeyError:
            values = _named(p, names, label, harmless)
    elif type(p) is np.void or type(p) is np.ndarray or hasattr(p, "keys"):
        values = _named(p, names, label, harmless)
    else:
        return _numbers(p, len(names), label, names)
    try:
        if len(values) == len(names) and 0.0 <= sum(values, 0.0) * 0.0:
            return values
    except (TypeError, ValueError, OverflowError):
        pass
    return _numbers(values, len(names), label, names)


def _named(p, names, label, harmless):
    """The values of names from a mapping (or a NumPy record), or the KeyError that says which are missing,
    fixed, zeroed where they count, or unknown."""
    if type(p) is np.void or type(p) is np.ndarray:
        p = {name: p[name] for name in p.dtype.names}
    if len(p) == len(names) and all(name in p for name in names):
        return [p[name] for name in names]
    missing = [name for name in names if name not in p]
    extra = [key for key in p.keys() if key not in names and key not in harmless]
    problems = [f"no value for {', '.join(missing)}"] if missing else []
    others = [key for key in extra if not isinstance(key, str)]  # a sympy Symbol is not its name
    if others:
        shown = ", ".join(f"{key!r} ({type(key).__name__})" for key in others)
        problems.append(f"the keys must be the parameter names as strings (PARAMETERS), got {shown}")
    extra = [key for key in extra if isinstance(key, str)]
    fixed = "fixed by the spec's values (VALUES; change them there, derive again)"
    zeroed = "no effect on the equations of motion (ZEROED; pi and V read them as 0)"
    for kind, these in (
        (fixed, [k for k in extra if k in VALUES]),
        (zeroed, [k for k in extra if k in ZEROED]),
        ("not a parameter of this chain", [repr(k) for k in extra if k not in VALUES and k not in ZEROED]),
    ):
        if these:
            problems.append(f"{kind}: {', '.join(these)}")
    if problems:
        raise KeyError(f"{label}: {'; '.join(problems)}")
    return [p[name] for name in names]


def _states(x, n, name, count=None):
    """x as n columns of S states: an array (or nested sequence) of shape (S, n), one state per row. NaN or
    an infinity in a state is that state's own (its results are NaN, as NumPy's are)."""
    values = _array(x, name)
    if values.ndim != 2 or values.shape[1] != n or (count is not None and values.shape[0] != count):
        rows = "S" if count is None else str(count)
        raise ValueError(f"{name}: expected an array of shape ({rows}, {n}), got shape {values.shape}")
    return values.T


def _array(x, name):
    """x as an array of floats, or the TypeError or ValueError that names the argument and the entry that is
    not a real number (a string, None, a complex number: np.asarray(x, float) reads '0.1' as 0.1)."""
    if x is None:
        raise TypeError(f"{name}: expected an array of numbers, got None")
    try:
        values = np.asarray(x)
        if values.dtype.kind in "fiub":
            return values.astype(float, copy=False)
        objects = np.asarray(x, dtype=object)  # each entry as given (a float beside a str is no str)
    except ValueError:  # nested sequences of different lengths
        raise ValueError(f"{name}: got nested sequences of different lengths") from None
    for index, entry in np.ndenumerate(objects):
        where = f"{name}: entry {index if objects.ndim != 1 else index[0]}"
        if entry is None or isinstance(entry, (str, bytes, complex)):
            raise TypeError(f"{where} is not a real number: {entry!r}")
        try:
            float(entry)
        except (TypeError, ValueError, OverflowError):
            raise TypeError(f"{where} is not a number: {entry!r} ({type(entry).__name__})") from None
    return values.astype(float)


def _gravity(g, count):
    """g for S states: 3 numbers shared by every state, or an array of shape (S, 3), one gravity per state."""
    values = _array(g, "g")
    if values.shape == (count, 3):
        return values.T
    if values.size == 3:
        return _vector(values.ravel().tolist(), 3, "g")
    raise ValueError(f"g: expected 3 values or an array of shape ({count}, 3), got shape {values.shape}")


def _failing(message, status, pivot, k, count):
    """Cholesky pivot k of a _many routine, not positive in some states: those states get k unless an earlier
    pivot failed there (their first failing pivot, as a Cholesky reports it), and the pivot NaN there, so
    the others go on and every failing state is found (status: None until a pivot fails). A pivot of the
    parameters alone fails in every state that has not failed yet: nothing more to find."""
    if status is None:
        status = np.zeros(count, dtype=int)
    # a NumPy bool for a number too; a NaN pivot (a state's NaN q) is no failure of M: that state's NaN, which
    # goes on to its results (it was 'not positive definite', and stopped every state of the call)
    bad = np.less_equal(pivot, 0.0)
    status[bad & (status == 0)] = k
    if np.ndim(pivot) == 0:
        raise _not_definite(message, status, k)
    return status, np.where(bad, np.nan, pivot)


def _not_definite(message, status, every=None):
    """The error of a _many routine whose mass matrix is not positive definite in some states: each failing
    pivot and its states (rows, from 0); `every`: the pivot of the parameters alone that failed last (so
    with no states at all, and where no earlier pivot failed, it fails "in every state")."""
    if every is not None and np.all(status == every):
        return np.linalg.LinAlgError(f"{message} (pivot {every}) in every state")
    parts = []
    for k in np.unique(status[status > 0]).tolist():
        rows = np.flatnonzero(status == k)
        shown = ", ".join(str(r) for r in rows[:5]) + (f" and {len(rows) - 5} more" if len(rows) > 5 else "")
        parts.append(f"(pivot {k}) in state{'s' if len(rows) > 1 else ''} {shown}")
    return np.linalg.LinAlgError(f"{message} {'; '.join(parts)} (rows, from 0)")


def _stack(values, count, shape):
    """Entries (arrays over the states, or numbers) as one array of shape (count, *shape), row-major."""
    out = np.empty((count, len(values)))
    for i, value in enumerate(values):
        out[:, i] = value
    return out.reshape((count, *shape))
'''

#: The locals of a routine besides its arguments, parameters and temporaries: _ for a value it does not need,
#: and in a _many routine the states as columns (_q, ...), their number and which pivot failed in each.
_LOCALS = ("_", "_count", "_status", *(f"_{array}" for array in STATE_ARRAYS))

#: What a local of the generated Python may not be called, besides the chain's own names (reserved(chain)):
#: the keywords (soft ones too, whatever Python runs the generator), what the module imports (np, math's
#: functions) and defines (_HELPERS' functions), the builtins a routine calls, and its locals.
RESERVED = Reserved(
    frozenset(
        {
            *keyword.kwlist,
            "_",
            "case",
            "match",
            "type",
            "np",
            "sin",
            "cos",
            "sqrt",
            "float",
            *(node.name for node in ast.parse(_HELPERS).body if isinstance(node, ast.FunctionDef)),
            *_LOCALS,
        }
    )
)

DIALECT = Dialect(number=c_number, element=_element, parameter=lambda k: f"p[{k}]")
MANY_DIALECT = replace(DIALECT, function=lambda f: f"np.{f}")  # the same, with NumPy's sin/cos/sqrt on arrays

_DOCS = {
    "mass_matrix": "The mass matrix M(q), N x N.",
    "gravity": "G_x g_x + G_y g_y + G_z g_z: the joint torques that hold the chain against g.",
    "velocity_terms": "B [qd_j qd_k] + C [qd^2]: the centrifugal and Coriolis torques.",
    "inverse_dynamics": "tau = M qdd + B [qd_j qd_k] + C [qd^2] + G g.",
    "forward_dynamics": "qdd with M qdd = tau - (B [qd_j qd_k] + C [qd^2] + G g), by Cholesky.",
    "B": "Craig's Coriolis matrix B(q), N x N(N-1)/2 (columns: qd_j qd_k, j < k, lexicographic).",
    "C": "Craig's centrifugal matrix C(q), N x N (columns: qd_i^2); not coriolis_matrix's C(q, qd).",
    "coriolis_matrix": (
        "C(q, qd), N x N, of the Christoffel symbols: C(q, qd) qd = velocity_terms, dM/dt - 2 C(q, qd) skew."
    ),
    "kinetic_energy": "T = qd^T M qd / 2, the kinetic energy (rotors included).",
    "potential_energy": "V with G = dV/dq: the potential energy in g (sum of m_i g.c_i, c_i each COG from the base).",
    "regressor": "Y with tau = Y pi, N x len(STANDARD_PARAMETERS); k in the order of KINEMATIC.",
    "standard_parameters": "pi, the standard parameters (STANDARD_PARAMETERS) of the chain's parameters p.",
    "base_regressor": "Y_b with tau = Y_b beta, N x len(BASE_PARAMETERS); k in the order of KINEMATIC.",
    "base_parameters": "beta, the base parameters (BASE_PARAMETERS) of the chain's parameters p.",
    "floor_base_regressor": (
        "Y_b,floor with tau = Y_b,floor beta_floor when g lies along FLOOR_AXIS, N x len(FLOOR_BASE_PARAMETERS)."
    ),
    "floor_base_parameters": "beta_floor (FLOOR_BASE_PARAMETERS) of the chain's parameters p: the robot on the floor.",
}


def _unpack(names: list[str], source: str) -> str:
    if len(names) == 1:
        return f"    ({names[0]},) = {source}"
    return f"    {', '.join(names)} = {source}"


def _function(chain: ChainRoutines, routine: Routine, names: Reserved, many: bool = False) -> list[str]:
    """The routine for one state, or with many=True its <routine>_many over S states (the same statements on
    arrays, the states as rows; see the module's docstring); `names`: what no local may be called (reserved)."""
    dialect = MANY_DIALECT if many else DIALECT
    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), dialect, names)
    n = chain.numlinks
    name = f"{routine.name}_many" if many else routine.name
    if many:
        states = ", ".join(routine.state_arrays)
        per_state = ", g of shape (S, 3) or 3 numbers" if "g" in routine.arguments else ""
        doc = [f'    """{routine.name} for S states: {states} of shape (S, N), one state per row{per_state}.', ""]
        doc.append(f'    Operations per state: {routine.counts.text()}."""')
    else:
        doc = [f'    """{_DOCS[routine.name]}', "", f'    Operations: {routine.counts.text()}."""']
    lines = [f"def {name}({', '.join(routine.arguments)}):", *doc]
    used = set(schedule.parameters)
    used_elements = set(schedule.elements)
    counted = False  # _many: the first state array gives S, the others are checked against it
    for array in routine.arguments:  # every argument is checked; values the routine does not need become _
        if array == "p":
            names = [schedule.parameter_names[s] if s in used else "_" for s in chain.parameters]
            source = "_parameters(p)"
            if routine.name in NOT_OF_MOTION:  # pi and V: a value for a zeroed name they would read counts
                source = f"_parameters(p, harmless={tuple(s.name for s in chain.harmless(routine))!r})"
        elif array == "k":
            names = [schedule.parameter_names[s] if s in used else "_" for s in chain.kinematic]
            source = '_parameters(k, KINEMATIC, "k", PARAMETERS + ZEROED)'
        else:
            size = 3 if array == "g" else n
            names = [_element(array, i) if (array, i) in used_elements else "_" for i in range(size)]
            source = f'_vector({array}, {size}, "{array}")'
            if many and array == "g":
                source = "_gravity(g, _count)"
            if many and array in STATE_ARRAYS:
                lines.append(f'    _{array} = _states({array}, {n}, "{array}"{", _count" if counted else ""})')
                if not counted:
                    lines.append(f"    _count = _{array}.shape[1]")
                    counted = True
                if any(name != "_" for name in names):
                    lines.append(_unpack(names, f"_{array}"))
                continue
        lines.append(_unpack(names, source) if any(name != "_" for name in names) else f"    {source}")

    message = f"{chain.identifier}.{name}: the mass matrix is not positive definite"

    def check(node: int, k: int) -> str:
        expression = schedule.pivot(node)
        if many:  # every failing state with its pivot: one bad row of a trajectory should not hide another
            target = schedule.names.get(node, "_")  # a constant or parameter fails in every state: raised
            call = f'_failing("{message}", _status, {expression}, {k}, _count)'
            # a NaN pivot (a state's NaN q) is that state's NaN, no failure of M
            return f"    if np.any({expression} <= 0.0):\n        _status, {target} = {call}"
        return f'    if not {expression} > 0.0:\n        raise np.linalg.LinAlgError("{message} (pivot {k})")'

    if many and routine.guards:
        lines.append("    _status = None")
    for node, pivot in schedule.statements():
        if pivot:
            lines.append(check(node, pivot))
        else:
            lines.append(f"    {schedule.names[node]} = {schedule.expression(node)}")
    if many and routine.guards:
        lines.append(f'    if _status is not None:\n        raise _not_definite("{message}", _status)')
    values = [schedule.expression(node, top=False) for node in routine.nodes]
    rows, cols = routine.shape
    if many:
        row_major = [values[j * rows + i] for i in range(rows) for j in range(cols)]
        shape = "()" if routine.is_scalar else f"({rows},)" if routine.is_vector else f"({rows}, {cols})"
        lines.append(f"    return _stack([{', '.join(row_major)}], _count, {shape})")
    elif routine.is_scalar:
        lines.append(f"    return float({values[0]})")
    elif not values:  # no columns (every base parameter fixed by the spec's values)
        lines.append(f"    return np.zeros({rows if routine.is_vector else (rows, cols)})")
    elif routine.is_vector:  # a flat tuple: NumPy builds an array from it faster than from a list
        lines.append(f"    return np.array(({', '.join(values)},))")
    else:  # row-major and reshaped: a third faster than from nested lists
        row_major = ", ".join(values[j * rows + i] for i in range(rows) for j in range(cols))
        lines.append(f"    return np.array(({row_major},)).reshape({rows}, {cols})")
    return lines


def _math_functions(chain: ChainRoutines) -> set[str]:
    """The math functions the module calls (forward_dynamics always needs sqrt)."""
    ops = {chain.graph.ops[n] for r in chain.routines for n in chain.graph.reach((*r.nodes, *r.guards))}
    return {"sqrt", *(name for name in ("cos", "sin") if name in ops)}


def _constants(chain: ChainRoutines) -> dict[str, str]:
    """The module's constants: name and value as printed."""
    return {
        "N": str(chain.numlinks),
        "PARAMETERS": repr(tuple(s.name for s in chain.parameters)),
        "KINEMATIC": repr(tuple(s.name for s in chain.kinematic)),
        "VALUES": f"{{{', '.join(f'{name!r}: {float(v)!r}' for name, v in chain.spec.values)}}}",
        "ZEROED": repr(tuple(s.name for s in chain.zeroed)),
        "STANDARD_PARAMETERS": repr(tuple(s.name for s in chain.standard)),
        "BASE_PARAMETERS": repr(tuple(s.name for s in chain.base)),
        "FLOOR_AXIS": repr(chain.spec.floor_axis),
        "FLOOR_BASE_PARAMETERS": repr(tuple(s.name for s in chain.floor)),
    }


def reserved(chain: ChainRoutines) -> Reserved:
    """What no local of the chain's module may be called: RESERVED, and the chain's own names: arguments,
    the state's entries as the routines unpack them (q1 .. qN, qd1, .., gx, gy, gz), the module's constants (a
    routine reads PARAMETERS, KINEMATIC and ZEROED: a local of that name would hide them) and functions."""
    functions = {f"{r.name}{many}" for r in chain.routines for many in ("", "_many")}
    return RESERVED | chain_names(chain, DIALECT) | _constants(chain).keys() | functions


def generate(chain: ChainRoutines) -> dict[str, str]:
    doc = "\n".join(header_lines(chain, lambda array, k: f"{array}[{k}]", LAYOUT, failure=FAILURE))
    # shown, not obeyed: a backslash, and each quote of a run of three or more (which would end the docstring)
    doc = re.sub(r'"{3,}', lambda run: '\\"' * len(run.group()), doc.replace("\\", "\\\\"))
    constants = _constants(chain)
    parts = [
        f'"""{doc}\n"""\n',
        f"from math import {', '.join(sorted(_math_functions(chain)))}",
        "",
        "import numpy as np",
        "",
        *(f"{name} = {value}" for name, value in constants.items()),
        _HELPERS,
    ]
    names = reserved(chain)
    for routine in chain.routines:
        parts.append("")
        parts.extend(_function(chain, routine, names))
        parts.append("")
    for routine in chain.routines:
        if routine.state_arrays:
            parts.append("")
            parts.extend(_function(chain, routine, names, many=True))
            parts.append("")
    return {f"{chain.identifier}.py": "\n".join(parts)}
