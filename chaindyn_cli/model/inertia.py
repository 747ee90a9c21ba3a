"""Whether an inertia tensor is one a body can have: the one test `chaindyn import` applies to a URDF's
tensors, a spec's values: and `chaindyn export --urdf` to the numbers they are given."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

#: A negative moment of inertia smaller than this (kg m^2) is an exporter's round-off of zero (iCub's files hold
#: -5.42101e-20, 2^-64): far below any body's (a 1 g bead of 1 mm radius has 4e-10); read as 0 and said so.
ROUND_OFF_INERTIA = Fraction(1, 10**12)

#: How far below zero (relative to the trace, besides the round-off of ROUND_OFF_INERTIA) a principal moment, or
#: the triangle inequality's I1 + I2 - I3, may be and be the file's rounding: a tensor of six significant digits
#: is off by up to 5e-7 of its largest entry, so a singular one (a thin rod, tilted) can come out 1e-6 of its
#: trace below zero; what is wrong in example-robot-data's files is 9e-4 (Romeo's shoulder) to 1 of the trace.
INERTIA_ROUNDING = 1e-6


def inertia_fault(tensor: Sequence[Sequence[float | Fraction]]) -> tuple[str | None, str | None]:
    """(why no body has this symmetric 3x3 tensor, or None; a warning, or None). Refused: not positive
    semi-definite (a negative moment of inertia about some axis: M would not be positive definite). Warned of:
    principal moments that break the triangle inequality I1 + I2 >= I3 (no body has those either, but vendors'
    files do, and the equations are still a chain's; MuJoCo refuses them). The caller says whose tensor it is
    and what becomes of it."""
    import numpy as np

    matrix = np.array([[float(x) for x in row] for row in tensor])
    low, mid, high = (float(x) for x in np.linalg.eigvalsh(matrix))
    tolerance = INERTIA_ROUNDING * abs(float(np.trace(matrix))) + float(ROUND_OFF_INERTIA)
    moments = f"{low:.4g}, {mid:.4g}, {high:.4g}"
    if low < -tolerance:
        return (
            f"its inertia is not positive semi-definite (principal moments {moments}): a negative moment of"
            " inertia about some axis, which no body has"
        ), None
    if low + mid < high - tolerance:
        return None, (
            f"its principal moments {moments} break the triangle inequality ({low:.4g} + {mid:.4g} < {high:.4g}:"
            " no body has such moments)"
        )
    return None, None
