"""Aspheric coefficients as a {power: A_p} dict and as a `LensSystem`'s arrays.

A `LensSystem` stores coefficient A_p of r^p (mm^(1-p)) in `even[:, j]` for p = 2 (j + 1)
and in `odd[:, j]` for p = 2 j + 1; prescriptions and the NumPy sag use {p: A_p}.
"""

from __future__ import annotations

import numpy as np

__all__ = ["coefficient_arrays", "powers_from_arrays"]


def coefficient_arrays(powers: list[dict[int, float]]) -> tuple[np.ndarray, np.ndarray]:
    """(even (S, Ne), odd (S, No)) float64 arrays from one {power: A_p} dict per surface.

    Ne and No are just large enough for the highest non-zero even and odd power.
    """
    nonzero = [int(p) for c in powers for p, a in c.items() if a != 0]
    ne = max((p for p in nonzero if p % 2 == 0), default=0) // 2
    no = (max((p for p in nonzero if p % 2 == 1), default=-1) + 1) // 2
    even = np.zeros((len(powers), ne))
    odd = np.zeros((len(powers), no))
    for i, c in enumerate(powers):
        for p, a in c.items():
            p = int(p)
            if a == 0:
                continue
            if p % 2 == 0:
                even[i, p // 2 - 1] = a
            else:
                odd[i, (p - 1) // 2] = a
    return even, odd


def powers_from_arrays(even=(), odd=()) -> dict[int, float]:
    """{power: A_p} (as Python floats) of one surface's `even` and `odd` rows; zeros left out."""
    out = {2 * (j + 1): float(a) for j, a in enumerate(np.ravel(np.asarray(even))) if a}
    out |= {2 * j + 1: float(a) for j, a in enumerate(np.ravel(np.asarray(odd))) if a}
    return out
