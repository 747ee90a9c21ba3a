"""C99 code for one chain: `<name>.h` and `<name>.c`, no allocation, no globals, only <math.h>.

Signatures (N links, P parameters, matrices column-major):

    void <name>_mass_matrix(const double q[N], const double p[P], double M[N*N]);
    void <name>_gravity(const double q[N], const double p[P], const double g[3], double G[N]);
    void <name>_velocity_terms(const double q[N], const double qd[N], const double p[P], double h[N]);
    void <name>_inverse_dynamics(const double q[N], const double qd[N], const double qdd[N],
                                 const double p[P], const double g[3], double tau[N]);
    int  <name>_forward_dynamics(const double q[N], const double qd[N], const double tau[N],
                                 const double p[P], const double g[3], double qdd[N]);
    void <name>_B(const double q[N], const double p[P], double B[N*N*(N-1)/2]);
    void <name>_C(const double q[N], const double p[P], double C[N*N]);
    void <name>_coriolis_matrix(const double q[N], const double qd[N], const double p[P], double Cqd[N*N]);
    double <name>_kinetic_energy(const double q[N], const double qd[N], const double p[P]);
    double <name>_potential_energy(const double q[N], const double p[P], const double g[3]);
    void <name>_regressor(const double q[N], const double qd[N], const double qdd[N], const double k[K],
                          const double g[3], double Y[N*NPI]);
    void <name>_standard_parameters(const double p[P], double pi[NPI]);
    void <name>_base_regressor(const double q[N], const double qd[N], const double qdd[N], const double k[K],
                               const double g[3], double Yb[N*NBETA]);
    void <name>_base_parameters(const double p[P], double beta[NBETA]);
    void <name>_floor_base_regressor(const double q[N], const double qd[N], const double qdd[N],
                                     const double k[K], const double g[3], double Yb_floor[N*NFLOOR]);
    void <name>_floor_base_parameters(const double p[P], double beta_floor[NFLOOR]);

forward_dynamics returns 0, or k > 0 when the k-th Cholesky pivot of M is not positive (qdd untouched).
The regressors take the kinematic parameters k (the lengths and offsets that place the frames, K of them),
not p: tau = Y pi = Y_b beta holds for any inertial parameters. Y (N x NPI, the standard parameters pi) and
Y_b (N x NBETA, the base parameters beta) are column-major; base_parameters gives beta from p, so
base_regressor(...) times base_parameters(p) is inverse_dynamics(...). The floor versions hold the base
parameters of the robot on the floor (gravity along the header's floor axis only): fewer, and of full rank
stacked over such samples; floor_base_regressor(...) times floor_base_parameters(p) is inverse_dynamics(...)
for such g. <NAME>_K, _NPI, _NBETA and _NFLOOR are defined in the header. A chain whose parameters are all
numbers (P = 0, or K = 0) declares p[1] (k[1]), unused: C has no zero-length arrays.
"""

from __future__ import annotations

import re

from chaindyn_cli.engine.names import C_MACRO_SUFFIXES, c_macro
from chaindyn_cli.engine.routines import ChainRoutines, Routine
from chaindyn_cli.export.common import Dialect, Reserved, Schedule, c_number, chain_names, header_lines, wrap

LAYOUT = "matrices are stored column-major: X[i + N*j] is row i+1, column j+1 of every N-row matrix X."
FAILURE = (
    "forward_dynamics returns 0, or k > 0 when the k-th Cholesky pivot of M is not positive (M is not positive"
    " definite); qdd is then not written."
)

#: What a local of the generated C may not be called, besides the chain's own names (reserved(chain)): C's
#: keywords (C99 to C23, and asm, a keyword in GCC's default gnu dialects), the functions the code calls,
#: and what <math.h> defines as an object-like macro, a name that would be replaced by its value (NAN,
#: INFINITY, HUGE_VAL; in a GNU or POSIX mode M_PI and its kin, MAXFLOAT, and the system's unix and linux):
#: whole families by their start, FP_ and MATH_ (the standard keeps them for math.h), M_, HUGE_VAL, SNAN,
#: and _ (the implementation's).
RESERVED = Reserved(
    frozenset(
        (
            "auto break case char const continue default do double else enum extern float for goto if inline int"
            " long register restrict return short signed sizeof static struct switch typedef union unsigned void"
            " volatile while alignas alignof bool constexpr false nullptr static_assert thread_local true typeof"
            " typeof_unqual asm"
            " sin cos sqrt"
            " NAN INFINITY MAXFLOAT HUGE math_errhandling DOMAIN SING OVERFLOW UNDERFLOW TLOSS PLOSS X_TLOSS"
            " unix linux i386 sun sparc mips vax"
        ).split()
    ),
    prefixes=("_", "FP_", "MATH_", "M_", "HUGE_VAL", "SNAN"),
)

DIALECT = Dialect(number=c_number, element=lambda array, i: f"{array}[{i}]", parameter=lambda k: f"p[{k}]")


def reserved(chain: ChainRoutines) -> Reserved:
    """What no local of the chain's C code may be called: RESERVED, and the chain's own names (arguments,
    results, its functions and its header's macros)."""
    functions = {f"{chain.identifier}_{routine.name}" for routine in chain.routines}
    macros = {c_macro(chain.identifier, suffix) for suffix in C_MACRO_SUFFIXES}
    return RESERVED | chain_names(chain, DIALECT) | functions | macros


def _size(chain: ChainRoutines, array: str) -> str:
    n = chain.numlinks
    sizes = {"q": n, "qd": n, "qdd": n, "tau": n, "g": 3, "p": max(len(chain.parameters), 1)}
    sizes["k"] = max(len(chain.kinematic), 1)
    return str(sizes[array])


def signature(chain: ChainRoutines, routine: Routine) -> str:
    args = [f"const double {a}[{_size(chain, a)}]" for a in routine.arguments]
    if not routine.is_scalar:
        args.append(f"double {routine.result}[{max(routine.size, 1)}]")  # C has no arrays of size 0
    kind = "int" if routine.name == "forward_dynamics" else "double" if routine.is_scalar else "void"
    return f"{kind} {chain.identifier}_{routine.name}({', '.join(args)})"


#: a slash next to a star, either way round: */ would end the comment early, /* inside it is an error under
#: -Wall -Werror ("/*" within comment) and in C a comment does not nest
_COMMENT_MARK = re.compile(r"(?<=\*)(?=/)|(?<=/)(?=\*)")


def _comment(lines: list[str]) -> str:
    """A block comment; a */ or /* in its text (a title's) is written * / or / * (and /*/ as / * /)."""
    body = "\n".join(f" * {_COMMENT_MARK.sub(' ', line)}".rstrip() for line in lines)
    return f"/*\n{body}\n */\n"


def header(chain: ChainRoutines) -> str:
    macro = lambda suffix: c_macro(chain.identifier, suffix)
    guard = macro("H")
    lines = [
        _comment(header_lines(chain, lambda array, k: f"{array}[{k}]", LAYOUT, failure=FAILURE)),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        f"#define {macro('N')} {chain.numlinks}",
        f"#define {macro('P')} {len(chain.parameters)}",
        f"#define {macro('K')} {len(chain.kinematic)}",
        f"#define {macro('NPI')} {len(chain.standard)}",
        *([f"#define {macro('NBETA')} {len(chain.base)}"] if chain.base else []),
        *([f"#define {macro('NFLOOR')} {len(chain.floor)}"] if chain.floor else []),
        *_empty_arrays(chain),
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
    ]
    for routine in chain.routines:
        lines.append(f"{signature(chain, routine)};")
    lines += ["", "#ifdef __cplusplus", "}", "#endif", "", f"#endif /* {guard} */", ""]
    return "\n".join(lines)


def _empty_arrays(chain: ChainRoutines) -> list[str]:
    """A note for a chain whose p (or k) is empty, every parameter fixed by the spec's values: the routines
    take p[1], unused, as ISO C has no arrays of size 0; a caller's double p[<NAME>_P] would be one."""
    empty = [a for a, size in (("p", len(chain.parameters)), ("k", len(chain.kinematic))) if not size]
    if not empty:
        return []
    macros = [c_macro(chain.identifier, a.upper()) for a in empty]
    text = (
        f"{' and '.join(macros)} {'are' if len(empty) > 1 else 'is'} 0 (every parameter fixed by the spec's values):"
        f" the routines take {' and '.join(f'{a}[1]' for a in empty)}, unused, as C has no arrays of size 0; pass"
        f" any double array of one entry ({', '.join(f'double {a}[1] = {{0.0}}' for a in empty)}), not double"
        f" {empty[0]}[{macros[0]}]."
    )
    return ["", _comment(wrap(text, 100, "")).rstrip("\n")]


def _body(chain: ChainRoutines, routine: Routine) -> list[str]:
    schedule = Schedule(chain.graph, routine, chain.parameters_of(routine), DIALECT, reserved(chain))
    lines: list[str] = []
    for array in routine.arguments:
        if array == schedule.array:
            if not schedule.parameters:
                lines.append(f"    (void){array};")
        elif array not in schedule.arrays:
            lines.append(f"    (void){array};")
    for sym in schedule.parameters:
        lines.append(f"    const double {schedule.parameter_names[sym]} = {schedule.array}[{schedule.position(sym)}];")
    for node, pivot in schedule.statements():
        if pivot:
            lines.append(f"    if (!({schedule.pivot(node)} > 0.0)) return {pivot};")
        else:
            lines.append(f"    const double {schedule.names[node]} = {schedule.expression(node)};")
    if routine.is_scalar:
        (node,) = routine.nodes
        return [*lines, f"    return {schedule.expression(node, top=False)};"]
    if not routine.nodes:  # nothing to write (a massless chain has no base parameters)
        lines.append(f"    (void){routine.result};")
    for k, node in enumerate(routine.nodes):
        lines.append(f"    {routine.result}[{k}] = {schedule.expression(node, top=False)};")
    if routine.name == "forward_dynamics":
        lines.append("    return 0;")
    return lines


def source(chain: ChainRoutines) -> str:
    parts = [
        _comment(header_lines(chain, lambda array, k: f"{array}[{k}]", LAYOUT, failure=FAILURE)),
        "#include <math.h>",
        f'#include "{chain.identifier}.h"',
        "",
    ]
    for routine in chain.routines:
        parts.append(f"{signature(chain, routine)}\n{{")
        parts.extend(_body(chain, routine))
        parts.append("}\n")
    return "\n".join(parts)


def generate(chain: ChainRoutines) -> dict[str, str]:
    return {f"{chain.identifier}.h": header(chain), f"{chain.identifier}.c": source(chain)}
