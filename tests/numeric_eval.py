"""Evaluate big sympy expressions at many points at once with NumPy, without recursion (the closed forms of
7-joint robots run to millions of operations, which sympy.lambdify cannot compile)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp

_FUNCTIONS = {sp.cos: np.cos, sp.sin: np.sin}


def evaluate(exprs: list[sp.Expr], values: Mapping[sp.Symbol, np.ndarray | float]) -> list[np.ndarray]:
    """Each expression at the points given by values (arrays of one length, or scalars), sharing work between
    repeated sub-expressions."""
    memo: dict[sp.Basic, np.ndarray | float] = {}
    for expr in exprs:
        stack: list[tuple[sp.Basic, bool]] = [(expr, False)]
        while stack:
            node, ready = stack.pop()
            if node in memo:
                continue
            if node.is_Number:
                memo[node] = float(node)
                continue
            if node.is_Symbol:
                if node not in values:
                    raise KeyError(f"no value for {node}")
                memo[node] = values[node]
                continue
            if not ready:
                stack.append((node, True))
                stack.extend((arg, False) for arg in node.args if arg not in memo)
                continue
            args = [memo[arg] for arg in node.args]
            if node.is_Add:
                result = args[0]
                for a in args[1:]:
                    result = result + a
            elif node.is_Mul:
                result = args[0]
                for a in args[1:]:
                    result = result * a
            elif node.is_Pow:
                result = args[0] ** args[1]
            elif node.func in _FUNCTIONS:
                result = _FUNCTIONS[node.func](args[0])
            else:
                raise TypeError(f"cannot evaluate {node.func}")
            memo[node] = result
    return [memo[e] for e in exprs]


def evaluate_matrix(matrix: sp.MatrixBase, values: Mapping[sp.Symbol, np.ndarray | float], count: int) -> np.ndarray:
    """The matrix at `count` points: an array of shape (count, rows, cols)."""
    entries = evaluate(list(matrix), values)
    out = np.empty((count, matrix.rows * matrix.cols))
    for k, value in enumerate(entries):
        out[:, k] = np.broadcast_to(value, (count,))
    return out.reshape(count, matrix.rows, matrix.cols)
