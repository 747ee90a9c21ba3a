"""Forward kinematics of a linkage with numbers: where every frame and COG is, in the base frame.

Drawings place joints, links and COGs with it, and the tests compare it with an independent engine. The
parameters that have no number yet (a symbolic chain) take the values the caller gives.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy as sp

from chaindyn_cli.model.linkage import Linkage

Matrix = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Point = tuple[float, float, float]


@dataclass(frozen=True)
class Frame:
    """Frame i in the base frame: origin, rotation (columns are the frame's x, y, z axes), and the COG."""

    index: int
    parent: int
    origin: Point
    rotation: Matrix
    cog: Point

    @property
    def axis(self) -> Point:
        """The direction the joint turns about (the frame's z axis), in the base frame."""
        return (self.rotation[0][2], self.rotation[1][2], self.rotation[2][2])


def _number(expr: sp.Expr, values: Mapping[sp.Symbol, sp.Float]) -> float:
    value = sp.sympify(expr).xreplace(values)
    if value.free_symbols:
        missing = ", ".join(sorted(s.name for s in value.free_symbols))
        raise ValueError(f"no number for {missing}")
    return float(value)


def _mul(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]]) -> Matrix:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))  # type: ignore[return-value]


def _apply(a: Sequence[Sequence[float]], v: Sequence[float]) -> Point:
    return tuple(sum(a[i][k] * v[k] for k in range(3)) for i in range(3))  # type: ignore[return-value]


def frames(
    linkage: Linkage, values: Mapping[sp.Symbol, float], angles: Sequence[float] | None = None
) -> tuple[Frame, ...]:
    """Every frame at the given joint angles (default: the zero configuration)."""
    q = list(angles) if angles is not None else [0.0] * linkage.numlinks
    numbers = {symbol: sp.Float(value) for symbol, value in values.items()}  # once, not per coordinate
    placed: dict[int, Frame] = {}
    identity: Matrix = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    for body in linkage.bodies:
        parent = placed.get(body.parent)
        parent_rotation = parent.rotation if parent else identity
        parent_origin = parent.origin if parent else (0.0, 0.0, 0.0)
        translation = [_number(e, numbers) for e in body.translation]
        offset = _apply(parent_rotation, translation)
        origin = tuple(o + t for o, t in zip(parent_origin, offset))
        angle = body.axis * q[body.index - 1]
        rz = ((math.cos(angle), -math.sin(angle), 0.0), (math.sin(angle), math.cos(angle), 0.0), (0.0, 0.0, 1.0))
        rotation = _mul(_mul(parent_rotation, body.rotation), rz)
        cog_local = [_number(e, numbers) for e in body.cog]
        cog = tuple(o + c for o, c in zip(origin, _apply(rotation, cog_local)))
        placed[body.index] = Frame(body.index, body.parent, origin, rotation, cog)  # type: ignore[arg-type]
    return tuple(placed[body.index] for body in linkage.bodies)
