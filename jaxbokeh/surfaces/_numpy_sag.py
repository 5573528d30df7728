"""Float64 NumPy sag of a data-sheet surface, for offline work (validation, proxy surfaces)."""

from __future__ import annotations

import numpy as np

__all__ = ["sag_numpy", "sag_parts_numpy"]


def sag_parts_numpy(c: float, k: float, coeffs: dict[int, float], r):
    """Even-asphere sag z(r) = c r^2 / (1 + sqrt(1 - (1+k) c^2 r^2)) + sum_p A_p r^p (mm).

    Beyond the conic's domain the square root is clamped at zero (the rim value).
    """
    r = np.asarray(r, dtype=np.float64)
    arg = np.maximum(1.0 - (1.0 + k) * c * c * r * r, 0.0)
    z = c * r * r / (1.0 + np.sqrt(arg))
    for p, a in coeffs.items():
        z = z + a * r ** int(p)
    return z


def sag_numpy(spec, r):
    """Sag of a `SurfaceSpec` at radius r (mm), float64."""
    return sag_parts_numpy(spec.curvature, spec.conic, dict(spec.aspheric), r)
