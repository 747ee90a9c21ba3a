"""Parameter identification: samples of (q, qd, qdd, tau) in, the base parameters beta by least squares out.

tau = Y_b(q, qd, qdd, g) beta (engine/regressor.py) is stacked over the samples and solved with numpy's SVD
(numpy does lstsq and SVD better than code of ours would). Y_b is evaluated straight from the exact regressor:
every coefficient of Y is a sum of  rational * monomial(kinematic symbols) * cos/sin(k . theta)  times a
signal (thetadd_k, thetad_j thetad_k, thetad_j^2, g_w), so the stacked matrix is a product features @ C with
one feature column per distinct (trig function, signal) - vectorised over the samples.

The data file (CSV, comma-separated, one header line):

    q1,...,qn, qd1,...,qdn, qdd1,...,qddn, tau1,...,taun  [, g_x, g_y, g_z]

in any order: joint angles (rad), rates (rad/s), accelerations (rad/s^2), joint torques (N m), and optionally
the upward acceleration of the base per sample (m/s^2; otherwise --gravity). Blank lines and lines starting
with '#' are skipped.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from chaindyn_cli.engine.regressor import GRAVITY_AXES, Regressor, Signal
from chaindyn_cli.errors import ChaindynError


class DataError(ChaindynError):
    """A data file (or an identification option) that cannot be used; the message names file and line."""


# ---------------------------------------------------------------------------------------------------
# Numeric regressor
# ---------------------------------------------------------------------------------------------------


def _monomial_value(mono: tuple[int, ...], values: Sequence[float]) -> float:
    return math.prod(v**e for v, e in zip(values, mono) if e)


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
        return (block @ table).reshape(samples, n, len(chosen))

    return evaluate


def _signal_value(signal: Signal, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray) -> np.ndarray:
    if signal.kind == "acceleration":
        return qdd[:, signal.index[0]]  # type: ignore[index]
    if signal.kind == "product":
        j, k = signal.index  # type: ignore[misc]
        return qd[:, j] * qd[:, k]
    if signal.kind == "square":
        return qd[:, signal.index[0]] ** 2  # type: ignore[index]
    return g[:, GRAVITY_AXES.index(signal.index)]  # type: ignore[arg-type]
