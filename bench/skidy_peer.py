"""skidy peer for bench/run.py: derive one chain with skidy's screw-theory closed form, print JSON lines.

Runs inside skidy's own virtual environment (bench/.venv-skidy), never in the project's: it imports only
skidy, sympy and numpy, and reads the chain and the check point as JSON written by run.py.

    bench/.venv-skidy/bin/python bench/skidy_peer.py --chain CHAIN.json --point POINT.json
        [--no-simplify] [--repeats N] [--budget S] [--keep-regressor] [--no-check]

Frames follow the project's conventions (shared/docs/conventions.md): joint i turns about its own z axis, the
child joint sits at [L_i, 0, 0] in frame i, and R_parent_child = T(relation) Rz(theta). In skidy's body-fixed
representation that is B_i = (T(relation), [L_parent, 0, 0]) and X_i = [0, 0, 1, 0, 0, 0].

Output, one JSON object per line (so a run killed by the timeout still leaves the finished runs):
    {"run": k, "seconds": t, "maxrss_kib": rss}       for every timed run
    {"ops": ..., "ops_parts": {...}, "M": [[...]], "tau": [...]}   once, after the first run
skidy's own progress messages go to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import resource
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp
from sympy.core.cache import clear_cache

if TYPE_CHECKING:
    from skidy import SymbolicKinDyn  # imported in build: skidy is installed in the bench's own venv only

T_ROTATION: dict[str | None, sp.Matrix] = {
    None: sp.eye(3),
    "par": sp.eye(3),
    "perp": sp.Matrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]]),  # Rx(+90 deg)
    "perpz": sp.Matrix([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]),  # Ry(+90 deg)
}


def emit(obj: dict[str, Any]) -> None:
    """One JSON line on stdout, flushed at once."""
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def parameters(i: int) -> dict[str, sp.Symbol]:
    """The symbols of link i, named as chaindyn names them (L_1, Lcog1, m_1, Ixx1, ...)."""
    names = {"L": f"L_{i}", "Lcog": f"Lcog{i}", "m": f"m_{i}", "Ixx": f"Ixx{i}", "Iyy": f"Iyy{i}", "Izz": f"Izz{i}"}
    return {key: sp.Symbol(name, positive=True) for key, name in names.items()}


def cog_length(link: dict[str, Any]) -> sp.Expr:
    """Lcog_i for cog 0, else f * L_i."""
    p = parameters(link["index"])
    f = sp.Rational(link["cog"])
    return p["Lcog"] if f == 0 else f * p["L"]


def build(
    chain: dict[str, Any], simplify: bool, keep_regressor: bool
) -> tuple[SymbolicKinDyn, sp.Matrix, sp.Matrix, sp.Matrix]:
    """Run skidy's closed_form_inv_dyn_body_fixed on the chain; returns (skd, q, qd, q2d)."""
    import skidy
    from skidy import kinematics_generator

    if not keep_regressor:
        # skidy computes a regressor matrix (n x 10n, every entry expanded, collected and simplified) whenever
        # the inertia parameters are symbolic. It is not part of the equations of motion; a Float among the
        # parameter-vector entries is skidy's own switch to skip it. The EOM (M, C, Qgrav, Q) are unchanged.
        original = kinematics_generator.mass_matrix_to_parameter_vector
        kinematics_generator.mass_matrix_to_parameter_vector = lambda mb: (*original(mb)[:-1], sp.Float(0.0))

    links = chain["links"]
    n = len(links)
    q = sp.Matrix([sp.Symbol(f"theta_{i}", real=True) for i in range(1, n + 1)])
    qd = sp.Matrix([sp.Symbol(f"thetad_{i}", real=True) for i in range(1, n + 1)])
    q2d = sp.Matrix([sp.Symbol(f"thetadd_{i}", real=True) for i in range(1, n + 1)])
    g = sp.Matrix(sp.symbols("g_x g_y g_z", real=True))

    body_ref: list[sp.Matrix] = []
    screws: list[sp.Matrix] = []
    mass_inertia: list[sp.Matrix] = []
    for link in links:
        i, parent = link["index"], link["parent"]
        offset = [parameters(parent)["L"], 0, 0] if parent else [0, 0, 0]
        body_ref.append(skidy.transformation_matrix(T_ROTATION[link["relation"]], sp.Matrix(offset)))
        screws.append(skidy.joint_screw([0, 0, 1], [0, 0, 0]))
        p = parameters(i)
        theta = sp.diag(p["Ixx"], p["Iyy"], p["Izz"]) if chain["inertia"] else sp.zeros(3, 3)
        mass_inertia.append(skidy.mass_matrix_mixed_data(p["m"], theta, sp.Matrix([cog_length(link), 0, 0]), "com"))

    tree: dict[str, Any] = {}
    if any(link["parent"] != link["index"] - 1 for link in links):
        parent_of = {link["index"]: link["parent"] for link in links}

        def support(i: int) -> list[int]:
            return [*support(parent_of[i]), i] if i else []

        tree = {
            "parent": [parent_of[i] for i in range(1, n + 1)],
            "support": [support(i) for i in range(1, n + 1)],
            "child": [[j for j in range(1, n + 1) if parent_of[j] == i] for i in range(1, n + 1)],
        }

    skd = skidy.SymbolicKinDyn(
        gravity_vector=-g,  # skidy's gravity vector is the gravity acceleration: minus the base's upward g
        body_ref_config=body_ref,
        joint_screw_coord=screws,
        config_representation="body_fixed",
        Mb=mass_inertia,
        q=q,
        qd=qd,
        q2d=q2d,
        **tree,
    )
    try:
        with contextlib.redirect_stdout(sys.stderr):
            skd.closed_form_inv_dyn_body_fixed(q, qd, q2d, simplify=simplify, cse=False, parallel=False)
    finally:
        if not keep_regressor:
            kinematics_generator.mass_matrix_to_parameter_vector = original
    return skd, q, qd, q2d


def numbers(
    skd: SymbolicKinDyn, q: sp.Matrix, qd: sp.Matrix, q2d: sp.Matrix, point: dict[str, float]
) -> dict[str, Any]:
    """skidy's M and tau = Q(q, qd, q2d) at the point, as plain floats."""
    exprs = [skd.M, skd.Q]
    syms = sorted(set().union(*(e.free_symbols for e in exprs)), key=str)
    values = [point[s.name] for s in syms]
    f: Callable[..., Any] = sp.lambdify(syms, exprs, "numpy")
    m, tau = f(*values)
    return {"M": np.asarray(m, dtype=float).tolist(), "tau": np.asarray(tau, dtype=float).ravel().tolist()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chain", required=True, help="chain JSON file written by run.py")
    parser.add_argument("--point", required=True, help="check point JSON file (symbol name -> value)")
    parser.add_argument("--no-simplify", action="store_true", help="simplify=False in skidy")
    parser.add_argument("--keep-regressor", action="store_true", help="also compute skidy's regressor matrix")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--budget", type=float, default=0.0, help="no further run once this many seconds are used")
    parser.add_argument("--no-check", action="store_true", help="times only: no op counts, no check values")
    args = parser.parse_args()
    with open(args.chain) as fh:
        chain = json.load(fh)
    with open(args.point) as fh:
        point = json.load(fh)

    used = 0.0
    for run in range(1, args.repeats + 1):
        clear_cache()
        gc.collect()
        start = time.perf_counter()
        skd, q, qd, q2d = build(chain, not args.no_simplify, args.keep_regressor)
        seconds = time.perf_counter() - start
        used += seconds
        emit({"run": run, "seconds": seconds, "maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss})
        if run == 1 and not args.no_check:
            parts = {
                "M": sum(sp.count_ops(e) for e in skd.M),
                "C": sum(sp.count_ops(e) for e in skd.C),
                "Qgrav": sum(sp.count_ops(e) for e in skd.Qgrav),
            }
            emit({"ops": sum(parts.values()), "ops_parts": parts, **numbers(skd, q, qd, q2d, point)})
        if used + seconds > args.budget:
            break


if __name__ == "__main__":
    main()
