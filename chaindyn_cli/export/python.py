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
    """x as n numbers: a sequence, or an array of any shape with n entries (1-D arrays and lists fastest)."""
    if type(x) is np.ndarray and x.ndim == 1:
        values = x.tolist()
    elif type(x) in (list, tuple):
        values = x
    else:
        values = np.asarray(x, dtype=float).ravel().tolist()
    if len(values) != n:
        raise ValueError(f"{name}: expected {n} value{'s' if n != 1 else ''}, got {len(values)}")
    return values


def _parameters(p, names=None, label="p", harmless=ZEROED):
    """p in the order of PARAMETERS (or of names), from a sequence in that order or a mapping from the names
    (anything with keys(): a dict, a pandas Series; or a NumPy record). A mapping may hold more than names
    only where that is harmless (by default the ZEROED names, which have no effect on the equations of
    motion; k may be given all of p); a name fixed by the spec's values (VALUES), unknown, or ZEROED where
    it would count (pi and V read those as 0) is an error, not a value silently unused."""
    names = PARAMETERS if names is None else names
    if type(p) in (list, tuple) or (type(p) is np.ndarray and p.dtype.names is None):  # the common case first
        return _vector(p, len(names), label)
    if type(p) is np.void or (type(p) is np.ndarray and p.dtype.names):
        p = {name: p[name] for name in p.dtype.names}
    if type(p) is not np.ndarray and hasattr(p, "keys"):  # a dict, any Mapping, a pandas Series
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
    return _vector(p, len(names), label)


def _states(x, n, name, count=None):
    """x as n columns of S states: an array (or nested sequence) of shape (S, n), one state per row."""
    values = np.asarray(x, dtype=float)
    if values.ndim != 2 or values.shape[1] != n or (count is not None and values.shape[0] != count):
        rows = "S" if count is None else str(count)
        raise ValueError(f"{name}: expected an array of shape ({rows}, {n}), got shape {values.shape}")
    return values.T


def _gravity(g, count):
    """g for S states: 3 numbers shared by every state, or an array of shape (S, 3), one gravity per state."""
    values = np.asarray(g, dtype=float)
    if values.shape == (count, 3):
        return values.T
    if values.size == 3:
        return values.ravel().tolist()
    raise ValueError(f"g: expected 3 values or an array of shape ({count}, 3), got shape {values.shape}")


def _not_definite(message, pivot):
    """The error of a _many routine whose pivot is not positive in some states: which ones (rows, from 0)."""
    if np.ndim(pivot) == 0:  # a pivot of the parameters alone
        return np.linalg.LinAlgError(f"{message} in every state")
    bad = np.flatnonzero(~(np.asarray(pivot) > 0.0))
    shown = ", ".join(str(k) for k in bad[:5]) + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
    return np.linalg.LinAlgError(f"{message} in state{'s' if len(bad) > 1 else ''} {shown} (rows, from 0)")


def _stack(values, count, shape):
    """Entries (arrays over the states, or numbers) as one array of shape (count, *shape), row-major."""
    out = np.empty((count, len(values)))
    for i, value in enumerate(values):
        out[:, i] = value
    return out.reshape((count, *shape))
'''

#: The locals of a routine besides its arguments, parameters and temporaries: _ for a value it does not need,
#: and in a _many routine the states as columns (_q, ...) and their number.
_LOCALS = ("_", "_count", *(f"_{array}" for array in STATE_ARRAYS))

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

    def check(expression: str, k: int) -> str:
        message = f"{chain.identifier}.{name}: the mass matrix is not positive definite (pivot {k})"
        if many:  # which states: one bad row of a trajectory should not leave the user searching
            return f'    if not np.all({expression} > 0.0):\n        raise _not_definite("{message}", {expression})'
        return f'    if not {expression} > 0.0:\n        raise np.linalg.LinAlgError("{message}")'

    for node, pivot in schedule.statements():
        if pivot:
            lines.append(check(schedule.pivot(node), pivot))
        else:
            lines.append(f"    {schedule.names[node]} = {schedule.expression(node)}")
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
