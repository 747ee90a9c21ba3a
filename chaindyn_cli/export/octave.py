"""MATLAB/Octave code for one chain: one function file per routine, `<name>_<routine>.m`.

    M    = <name>_mass_matrix(q, p)
    G    = <name>_gravity(q, p, g)
    h    = <name>_velocity_terms(q, qd, p)
    tau  = <name>_inverse_dynamics(q, qd, qdd, p, g)
    [qdd, status] = <name>_forward_dynamics(q, qd, tau, p, g)
    B    = <name>_B(q, p);   C = <name>_C(q, p)
    Y    = <name>_regressor(q, qd, qdd, k, g);   Yb = <name>_base_regressor(q, qd, qdd, k, g)
    beta = <name>_base_parameters(p)

Vectors (rows or columns) in the order of the header; results are column vectors and full matrices.
forward_dynamics: status 0, or k when the k-th Cholesky pivot of M is not positive (then qdd is NaN);
called with one output it raises an error instead. The regressors take the kinematic parameters k (in the
order of the header), not p: tau = Y pi = Yb beta, beta = base_parameters(p).
"""

from __future__ import annotations

from chaindyn_cli.engine.routines import ChainRoutines, Routine
from chaindyn_cli.export.common import Dialect, Schedule, c_number, header_lines

FAILURE = (
    "[qdd, status] = {name}(...): status 0, or k > 0 when the k-th Cholesky pivot of M is not"
    " positive (M is not positive definite), qdd then NaN; with one output it raises an error instead."
)

DIALECT = Dialect(number=c_number, element=lambda array, i: f"{array}({i + 1})", parameter=lambda k: f"p({k + 1})")


def _file(chain: ChainRoutines, routine: Routine) -> str:
    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), DIALECT)
    name = f"{chain.identifier}_{routine.name}"
    result = "[qdd, status]" if routine.name == "forward_dynamics" else routine.result
    lines = [
        f"% {line}".rstrip()
        for line in header_lines(chain, lambda array, k: f"{array}({k + 1})", [routine], FAILURE.format(name=name))
    ]
    lines += [f"function {result} = {name}({', '.join(routine.arguments)})"]
    for sym in schedule.parameters:
        lines.append(f"  {schedule.parameter_names[sym]} = {schedule.array}({schedule.position(sym) + 1});")
    rows, cols = routine.shape
    checks = {node: k + 1 for k, node in enumerate(routine.guards)}
    if checks:
        lines.append("  status = 0;")

    def check(expression: str, k: int) -> list[str]:
        message = f"{name}: the mass matrix is not positive definite (pivot {k})"
        return [
            f"  if ~({expression} > 0)",
            f"    status = {k};",
            f"    qdd = nan({rows}, 1);",
            "    if nargout < 2",
            f"      error('{name}:notPositiveDefinite', '{message}');",
            "    end",
            "    return;",
            "  end",
        ]

    for node, k in checks.items():
        if node not in schedule.names:
            lines.extend(check(schedule.expression(node), k))
    for node in schedule.temporaries:
        lines.append(f"  {schedule.names[node]} = {schedule.expression(node)};")
        if node in checks:
            lines.extend(check(schedule.names[node], checks[node]))
    values = [schedule.expression(node, top=False) for node in routine.nodes]
    if routine.is_vector:
        lines.append(f"  {routine.result} = [{'; '.join(values)}];")
    else:
        matrix = "; ".join(", ".join(values[j * rows + i] for j in range(cols)) for i in range(rows))
        lines.append(f"  {routine.result} = reshape([{matrix}], {rows}, {cols});")
    lines.append("end")
    return "\n".join(lines) + "\n"


def generate(chain: ChainRoutines) -> dict[str, str]:
    return {f"{chain.identifier}_{r.name}.m": _file(chain, r) for r in chain.routines}
