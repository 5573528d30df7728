"""Float64 NumPy sag of a data-sheet surface, for offline work (validation, proxy surfaces,
tuning, test oracles): the one NumPy home of the even (plus odd) asphere.

    z(r) = c r^2 / (1 + sqrt(1 - (1+k) c^2 r^2)) + sum_p A_p r^p            (mm)
    g(r) = (dz/dr) / r = c / sqrt(1 - (1+k) c^2 r^2) + sum_p p A_p r^(p-2)  (1/mm)

with the coefficients as a {power: A_p} dict (`jaxbokeh.surfaces.powers_from_arrays`
turns a `LensSystem`'s even/odd rows into one). The JAX version is `sag_and_slope`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sag_numpy", "sag_parts_numpy", "sag_slope_numpy"]

_BEYOND = ("rim", "nan")


def sag_slope_numpy(c: float, k: float, powers: dict[int, float], r, *, beyond: str = "rim"):
    """Sag z (mm) and g = (dz/dr)/r (1/mm) at radius r (mm), float64.

    Beyond the conic's domain (1 - (1+k) c^2 r^2 < 0) `beyond="rim"` clamps the square root
    at zero (z takes the rim value, the conic's g is infinite) and `beyond="nan"` gives NaN.
    A term r^1 has g = A_1 / r, taken as 0 at r = 0.
    """
    if beyond not in _BEYOND:
        raise ValueError(f"beyond must be one of {_BEYOND}, got {beyond!r}")
    r = np.asarray(r, dtype=np.float64)
    arg = 1.0 - (1.0 + k) * c * c * r * r
    with np.errstate(invalid="ignore", divide="ignore"):
        if beyond == "rim":
            root = np.sqrt(np.maximum(arg, 0.0))
        else:
            root = np.where(arg >= 0, np.sqrt(np.abs(arg)), np.nan)
        z = c * r * r / (1.0 + root)
        g = c / root
        for p, a in powers.items():
            p = int(p)
            z = z + a * r**p
            g = g + (p * a * r ** (p - 2) if p >= 2 else np.where(r > 0, a / r, 0.0))
    return z, g


def sag_parts_numpy(c: float, k: float, coeffs: dict[int, float], r):
    """Sag z(r) (mm) at radius r (mm), float64; the rim value beyond the conic's domain."""
    return sag_slope_numpy(c, k, coeffs, r)[0]


def sag_numpy(spec, r):
    """Sag of a `SurfaceSpec` at radius r (mm), float64."""
    return sag_parts_numpy(spec.curvature, spec.conic, dict(spec.aspheric), r)
