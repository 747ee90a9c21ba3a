"""MATLAB/Octave code for one chain: one function file per routine, `<name>_<routine>.m`.

    M    = <name>_mass_matrix(q, p)
    G    = <name>_gravity(q, p, g)
    h    = <name>_velocity_terms(q, qd, p)
    tau  = <name>_inverse_dynamics(q, qd, qdd, p, g)
    [qdd, status] = <name>_forward_dynamics(q, qd, tau, p, g)
    B    = <name>_B(q, p);   C = <name>_C(q, p);   Cqd = <name>_coriolis_matrix(q, qd, p)
    T    = <name>_kinetic_energy(q, qd, p);   V = <name>_potential_energy(q, p, g)
    Y    = <name>_regressor(q, qd, qdd, k, g);   Yb = <name>_base_regressor(q, qd, qdd, k, g)
    pi   = <name>_standard_parameters(p);   beta = <name>_base_parameters(p)
    Ybf  = <name>_floor_base_regressor(q, qd, qdd, k, g);   betaf = <name>_floor_base_parameters(p)

Vectors (rows or columns, of any numeric class: taken as double) in the order of the header; results are
column vectors and full matrices.
forward_dynamics: status 0, or k when the k-th Cholesky pivot of M is not positive (then qdd is NaN);
called with one output it raises an error instead. The regressors take the kinematic parameters k (in the
order of the header), not p: tau = Y pi = Yb beta, beta = base_parameters(p); for gravity along the
header's floor axis also tau = Ybf betaf, with fewer columns (the base parameters of a robot on the floor).

Every routine of a state also comes as `<name>_<routine>_many.m`, as Python's `<routine>_many`: q, qd, qdd
and tau S x N, one state per row (a trajectory as the Robotics Toolbox and a CSV of samples hold it), p and
k shared, g shared or S x 3; vectors come back S x N (the energies S x 1), matrices N x N x S
(M(:, :, s) is state s's). The same statements with element-wise products on columns of S states: in
Octave a state then costs a fraction of a microsecond, where one call costs tens. The one-state files
stay scalar code, for an ODE solver's calls.
"""

from __future__ import annotations

from collections.abc import Callable, Set

from chaindyn_cli.engine import dag
from chaindyn_cli.engine.routines import STATE_ARRAYS, ChainRoutines, Routine
from chaindyn_cli.export.common import Dialect, Reserved, Schedule, c_number, chain_names, header_lines, wrap

LAYOUT = "vectors may be rows or columns and come back as columns; matrices are M(i, j), from 1."
MANY_LAYOUT = "states are rows: vectors come back S x N, the energies S x 1, matrices N x N x S (M(i, j, s))."
FAILURE = (
    "[qdd, status] = {name}(...): status 0, or k > 0 when the k-th Cholesky pivot of M is not"
    " positive (M is not positive definite), qdd then NaN; with one output it raises an error instead."
)

#: What a local of the generated MATLAB/Octave may not be called, besides the chain's own names (arguments
#: and results: reserved(chain)): the keywords of Octave (iskeyword) and MATLAB, every function the files call (a
#: variable of that name would hide it), and their locals: forward_dynamics' status, and a _many file's S
#: (the number of states), z (a column of S zeros), bad (the states whose pivot fails) and state.
RESERVED = Reserved(
    frozenset(
        (
            "__FILE__ __LINE__ arguments break case catch classdef continue do else elseif end end_try_catch"
            " end_unwind_protect endarguments endclassdef endenumeration endevents endfor endfunction endif"
            " endmethods endparfor endproperties endspmd endswitch endwhile enumeration events for function global"
            " if methods otherwise parfor persistent properties return spmd switch try until unwind_protect"
            " unwind_protect_cleanup while"
            " all any cos double error find nan NaN nargout ndims numel reshape sin size sqrt zeros"
            " status S z bad state"
        ).split()
    )
)

DIALECT = Dialect(number=c_number, element=lambda array, i: f"{array}({i + 1})", parameter=lambda k: f"p({k + 1})")


def reserved(chain: ChainRoutines) -> Reserved:
    """What no local of the chain's files may be called (a _many file's as its one-state file's):
    RESERVED, and the chain's own names: arguments, results and its functions."""
    functions = {f"{chain.identifier}_{r.name}{many}" for r in chain.routines for many in ("", "_many")}
    return RESERVED | chain_names(chain, DIALECT) | functions


def _file(chain: ChainRoutines, routine: Routine) -> str:
    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), DIALECT, reserved(chain))
    name = f"{chain.identifier}_{routine.name}"
    result = "[qdd, status]" if routine.name == "forward_dynamics" else routine.result
    header = header_lines(chain, lambda array, k: f"{array}({k + 1})", LAYOUT, [routine], FAILURE.format(name=name))
    lines = [f"% {line}".rstrip() for line in header]
    if routine.state_arrays:
        lines += ["%", f"% Many states at once (a trajectory, one state per row): {name}_many.m."]
    lines.append(f"function {result} = {name}({', '.join(routine.arguments)})")
    for array in routine.arguments:
        lines += _size_check(name, array, _size(chain, array))
    lines += _as_double(routine, schedule)
    lines += _parameter_locals(schedule)
    rows, cols = routine.shape
    if routine.guards:
        lines.append("  status = 0;")

    def check(expression: str, k: int, _of_state: bool) -> list[str]:
        message = f"{name}: the mass matrix is not positive definite (pivot {k})"
        return [
            f"  if {expression} <= 0",  # a NaN pivot (a NaN in q) is no failure of M: the NaN goes on
            f"    status = {k};",
            f"    qdd = nan({rows}, 1);",
            "    if nargout < 2",
            f"      error('{name}:notPositiveDefinite', '{message}');",
            "    end",
            "    return;",
            "  end",
        ]

    lines += _temporaries(schedule, check, frozenset())  # one state: every pivot checked alike
    values = [schedule.expression(node, top=False) for node in routine.nodes]
    if routine.is_scalar:
        lines.append(f"  {routine.result} = {values[0]};")
    elif not values:  # no entries (a massless chain has no base parameters): still a column, or N x 0
        lines.append(f"  {routine.result} = zeros({rows}, {cols});")
    elif routine.is_vector:
        lines.append(f"  {routine.result} = [{'; '.join(values)}];")
    else:
        matrix = "; ".join(", ".join(values[j * rows + i] for j in range(cols)) for i in range(rows))
        lines.append(f"  {routine.result} = reshape([{matrix}], {rows}, {cols});")
    lines.append("end")
    return "\n".join(lines) + "\n"


MANY = (
    "This is the routine for many states: q, qd, qdd and tau are S x N, one state per row; p and k are"
    " shared, g is shared (3 numbers) or S x 3, one per state. Vectors come back S x N, the energies S x 1,"
    " matrices N x N x S (Y and Y_b: N x len x S), each state's as {name}.m gives it."
)
MANY_FAILURE = (
    "[qdd, status] = {name}(...): status S x 1, per state 0, or k > 0 when the k-th Cholesky pivot of its M"
    " is not positive (M is not positive definite), its row of qdd then NaN; with one output it raises an"
    " error instead."
)
#: Element-wise products and quotients on columns of S states: q(:,1) is every state's theta_1.
MANY_DIALECT = Dialect(
    number=c_number,
    element=lambda array, i: f"{array}(:,{i + 1})",
    parameter=lambda k: f"p({k + 1})",
    times=".*",
    over="./",
)


def _many_file(chain: ChainRoutines, routine: Routine) -> str:
    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), MANY_DIALECT, reserved(chain))
    single = f"{chain.identifier}_{routine.name}"
    name = f"{single}_many"
    n = chain.numlinks
    result = "[qdd, status]" if routine.name == "forward_dynamics" else routine.result
    header = header_lines(
        chain, lambda array, k: f"{array}({k + 1})", MANY_LAYOUT, [routine], MANY_FAILURE.format(name=name)
    )
    lines = [f"% {line}".rstrip() for line in header]
    lines += ["%", *(f"% {line}" for line in wrap(MANY.format(name=single), 100, ""))]
    lines.append(f"function {result} = {name}({', '.join(routine.arguments)})")
    arrays = routine.state_arrays
    lines.append(f"  S = size({arrays[0]}, 1);")
    for a in arrays:
        same = "" if a == arrays[0] else f" || size({a}, 1) ~= S"
        rule = "one state per row" if a == arrays[0] else f"one state per row, S = %d as {arrays[0]}"
        lines += [
            f"  if ndims({a}) ~= 2 || size({a}, 2) ~= {n}{same}",
            f"    error('{name}:size', '{name}: {a} must be S x {n}, {rule}'{'' if a == arrays[0] else ', S'});",
            "  end",
        ]
    for array in ("p", "k"):
        if array in routine.arguments:
            lines += _size_check(name, array, _size(chain, array))
    if "g" in routine.arguments:  # g(:, 1) is then g_x of every state, or the one g_x all share
        lines += [
            "  if numel(g) == 3",
            "    g = reshape(g, 1, 3);",
            "  elseif ndims(g) ~= 2 || size(g, 1) ~= S || size(g, 2) ~= 3",
            f"    error('{name}:size', '{name}: g must be [g_x, g_y, g_z] for every state, or S x 3, S = %d as q', S);",
            "  end",
        ]
    lines += _as_double(routine, schedule)
    lines += _parameter_locals(schedule)
    rows, cols = routine.shape
    if routine.guards:
        lines.append("  status = zeros(S, 1);")
    message = f"{name}: the mass matrix is not positive definite"

    def fail_all(expression: str, k: int) -> list[str]:
        """A pivot of the parameters alone: not positive in any state, so nothing more to compute (a state
        whose earlier pivot failed keeps that one's number, the first that fails, as a Cholesky's). Asked for
        qdd alone it raises: "in every state" where this pivot is every state's (as Python says; so with no
        states at all, where status(1) does not exist), else the first state's pivot."""
        return [
            f"  if {expression} <= 0",  # a NaN pivot (a NaN in q) is no failure of M: the NaN goes on
            f"    status(status == 0) = {k};",
            f"    qdd = nan(S, {rows});",
            "    if nargout < 2",
            f"      if all(status == {k})",
            f"        error('{name}:notPositiveDefinite', '{message} (pivot {k} in every state)');",
            "      end",
            f"      error('{name}:notPositiveDefinite', '{message} (pivot %d at state 1)', status(1));",
            "    end",
            "    return;",
            "  end",
        ]

    def fail_some(variable: str, k: int) -> list[str]:
        """A pivot of the state: the states where it is not positive get status k (unless an earlier pivot
        failed) and go on as NaN, so that no square root of a negative number makes the results complex."""
        return [
            f"  bad = {variable} <= 0;",  # a state's NaN pivot is that state's NaN, not a failing M
            "  if any(bad)",
            f"    status(status == 0 & bad) = {k};",
            f"    {variable}(bad) = NaN;",
            "  end",
        ]

    def check(expression: str, k: int, of_state: bool) -> list[str]:
        return fail_some(expression, k) if of_state else fail_all(expression, k)

    varying = _of_state(chain, routine)
    lines += _temporaries(schedule, check, varying)
    # one column of S per entry, column-major; an entry of the parameters alone is made a column of S
    if not all(node in varying for node in routine.nodes):
        lines.append("  z = zeros(S, 1);")
    values = [_column(chain, schedule, node, node in varying) for node in routine.nodes]
    if not values:  # no entries: S x 0, or N x 0 x S
        shape = f"S, {rows}" if routine.is_vector else f"{rows}, {cols}, S"
        lines.append(f"  {routine.result} = zeros({shape});")
    elif routine.is_vector or routine.is_scalar:  # S x N, or S x 1
        lines.append(f"  {routine.result} = [{', '.join(values)}];")
    else:
        lines.append(f"  {routine.result} = reshape([{', '.join(values)}].', {rows}, {cols}, S);")
    if routine.guards:
        lines += [
            "  if any(status)",
            "    qdd(status > 0, :) = NaN;",
            "    if nargout < 2",
            "      state = find(status, 1);",
            f"      error('{name}:notPositiveDefinite', '{message} (pivot %d at state %d)', status(state), state);",
            "    end",
            "  end",
        ]
    lines.append("end")
    return "\n".join(lines) + "\n"


def _size(chain: ChainRoutines, array: str) -> int:
    """How many entries an argument of one state has: N for a state vector, 3 for g, P for p, K for k."""
    return {"p": len(chain.parameters), "k": len(chain.kinematic), "g": 3}.get(array, chain.numlinks)


def _size_check(function: str, array: str, size: int) -> list[str]:
    """An argument of the wrong length stops with its name and both sizes (Octave would index past its end,
    or quietly use a leading part of a longer vector: a p passed where k belongs)."""
    entries = "entry" if size == 1 else "entries"
    message = f"{function}: {array} must have {size} {entries}, got %d"
    return [f"  if numel({array}) ~= {size}", f"    error('{function}:size', '{message}', numel({array}));", "  end"]


def _as_double(routine: Routine, schedule: Schedule) -> list[str]:
    """Every argument the routine reads as a double: Octave computes with an integer class where one enters
    (int32 parameters made an int32 M, its entries rounded), and with single where a single does."""
    return [f"  {array} = double({array});" for array in routine.arguments if array in schedule.arrays]


def _parameter_locals(schedule: Schedule) -> list[str]:
    return [
        f"  {schedule.parameter_names[sym]} = {schedule.array}({schedule.position(sym) + 1});"
        for sym in schedule.parameters
    ]


def _temporaries(
    schedule: Schedule,
    check: Callable[[str, int, bool], list[str]],
    varying: Set[int],
) -> list[str]:
    """The temporaries in evaluation order, and for each Cholesky pivot k (in Schedule.statements' place)
    the lines check(expression, k, of_state) gives, of_state when it is among the nodes that vary with the
    state."""
    lines = []
    for node, pivot in schedule.statements():
        if pivot:
            lines += check(schedule.pivot(node), pivot, node in varying)
        else:
            lines.append(f"  {schedule.names[node]} = {schedule.expression(node)};")
    return lines


def _of_state(chain: ChainRoutines, routine: Routine) -> set[int]:
    """The routine's nodes that vary with the state (q, qd, qdd or tau; g may be one for all states), found
    in one pass in evaluation order (a node's arguments come first)."""
    graph = chain.graph
    varying: set[int] = set()
    for node in graph.reach([*routine.nodes, *routine.guards]):
        if graph.ops[node] == dag.INPUT:
            if graph.values[node][0] in STATE_ARRAYS:  # type: ignore[index]
                varying.add(node)
        elif any(a in varying for a in graph.args[node]):
            varying.add(node)
    return varying


def _column(chain: ChainRoutines, schedule: Schedule, node: int, varying: bool) -> str:
    """An entry as a column of S: as it is when it varies with the state, else z (zeros(S, 1)) plus it."""
    text = schedule.expression(node, top=False)
    if varying:
        return text
    zero = chain.graph.ops[node] == dag.CONST and chain.graph.values[node] == 0
    return "z" if zero else f"z + {text}"


def generate(chain: ChainRoutines) -> dict[str, str]:
    files = {}
    for r in chain.routines:
        files[f"{chain.identifier}_{r.name}.m"] = _file(chain, r)
        if r.state_arrays:
            files[f"{chain.identifier}_{r.name}_many.m"] = _many_file(chain, r)
    return files
