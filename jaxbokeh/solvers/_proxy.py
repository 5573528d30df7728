"""Proxy surfaces that bracket an asphere (Joo et al. 2016, Sec. 3), built offline in float64.

A proxy is a sphere of curvature c_p (c_p = 0: a plane) shifted along the axis. With the
residual d(r) = z_asphere(r) - z_sphere(r) over the clear aperture, the front proxy is the
sphere shifted by min d and the back proxy by max d (widened by a small margin), so that
every point of the asphere inside the aperture lies between them. A ray's hits on the two
proxies (closed form) then bracket its hit on the asphere: f = z - sag(r) is <= 0 on the
front proxy and >= 0 on the back one. c_p is chosen to minimise the bracket width
max d - min d; the plane slab (c_p = 0) is one of the candidates.

Each proxy also carries `bend`, a bound on the surface's curvature as a function of radius:
the running maximum of the larger of |z''(r)| and |z'(r) / r| (the two eigenvalues of the
sag's Hessian), tabulated at `BEND_KNOTS` radii. Along a ray segment that stays within
radius rho, f(s) = z(s) - sag(r(s)) has |f''| <= bend(rho) (dx^2 + dy^2), which certifies
that a root of f is the first one (see `jaxbokeh.trace.asphere_hit`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxbokeh.surfaces._numpy_sag import sag_parts_numpy

__all__ = [
    "BEND_KNOTS",
    "PROXY_KINDS",
    "RIM_EXTENSION",
    "Proxy",
    "build_proxy",
    "curvature_envelope",
]

RIM_EXTENSION = 1.02  # bound slightly beyond the clear aperture so rim rays stay bracketed
_SAMPLES = 4097


@dataclasses.dataclass(frozen=True)
class Proxy:
    """Front/back proxy spheres: curvature (1/mm), axial shifts lo <= 0 <= hi (mm), and the
    surface's curvature envelope `bend` (1/mm, `curvature_envelope`)."""

    curvature: float
    lo: float
    hi: float
    bend: tuple[float, ...] = ()

    @property
    def width(self) -> float:
        return self.hi - self.lo


def _radius_bound(c: float, k: float, sd: float) -> float:
    r = sd * RIM_EXTENSION
    if (1 + k) * c * c > 0:
        r = min(r, 0.999999 / (abs(c) * np.sqrt(1 + k)))
    return max(r, sd)


def _residual(c, k, coeffs, cp, r):
    return sag_parts_numpy(c, k, coeffs, r) - sag_parts_numpy(cp, 0.0, {}, r)


BEND_KNOTS = 8  # radii at which the curvature envelope is tabulated (32: same rays kept
# on the stress lenses, trace 10-20% slower than 8: each knot is a select per ray)


def curvature_envelope(c: float, k: float, coeffs: dict[int, float], semi_diameter: float):
    """Running maximum of the sag's curvature: entry j bounds max(|z''(r)|, |z'(r) / r|) over
    0 <= r <= (j + 1) R / BEND_KNOTS with R = semi_diameter x the rim extension (1/mm).

    Closed-form derivatives on a dense grid, widened by 5% plus the largest change between
    grid points (a peak between samples); +inf beyond the conic's domain.
    """
    r_ext = semi_diameter * RIM_EXTENSION
    rb = _radius_bound(c, k, semi_diameter)
    r = np.linspace(0.0, min(rb, r_ext), _SAMPLES)
    q = np.maximum(1.0 - (1.0 + k) * c * c * r * r, 1e-12)
    tang, radial = c / np.sqrt(q), c / q**1.5  # z'/r and z'' of the conic
    for p, a in coeffs.items():
        p = int(p)
        if p == 1:  # a cone tip: unbounded z'/r at the axis
            tang = tang + a / np.maximum(r, 1e-300)
        else:
            tang = tang + a * p * r ** (p - 2)
            radial = radial + a * p * (p - 1) * r ** (p - 2)
    b = np.maximum(np.abs(tang), np.abs(radial))
    b = 1.05 * np.maximum.accumulate(b) + np.abs(np.diff(b)).max(initial=0.0)
    knots = r_ext * np.arange(1, BEND_KNOTS + 1) / BEND_KNOTS
    idx = np.searchsorted(r, knots, side="right") - 1
    out = b[np.clip(idx, 0, len(b) - 1)]
    return np.where(knots <= rb * (1 + 1e-12), out, np.inf)


def _envelope(c, k, coeffs, semi_diameter) -> tuple[float, ...]:
    return tuple(float(v) for v in curvature_envelope(c, k, coeffs, semi_diameter))


PROXY_KINDS = ("sphere", "plane")


def build_proxy(
    c: float, k: float, coeffs: dict[int, float], semi_diameter: float, kind: str = "sphere"
) -> Proxy:
    """Tightest shifted-sphere (or plane) pair enclosing the surface over r <= ~semi_diameter.

    `kind="plane"`: the plane slab between the min and max sag over the aperture instead
    (the simplest bracket; wider for curved surfaces).
    """
    if kind not in PROXY_KINDS:
        raise ValueError(f"proxy kind must be one of {PROXY_KINDS}, got {kind!r}")
    rb = _radius_bound(c, k, semi_diameter)
    r = np.linspace(0.0, rb, _SAMPLES)
    if kind == "plane":
        d = _residual(c, k, coeffs, 0.0, r)
        lo, hi = float(d.min()), float(d.max())
        margin = 0.01 * (hi - lo) + 1e-5
        return Proxy(0.0, lo - margin, hi + margin, _envelope(c, k, coeffs, semi_diameter))
    cmax = 0.999 / rb

    def width(cp):
        d = _residual(c, k, coeffs, cp, r)
        return d.max() - d.min()

    grid = np.concatenate([np.linspace(-cmax, cmax, 401), [0.0, np.clip(c, -cmax, cmax)]])
    widths = np.array([width(cp) for cp in grid])
    best = grid[int(np.argmin(widths))]
    lo_c, hi_c = max(-cmax, best - 2 * cmax / 400), min(cmax, best + 2 * cmax / 400)
    g = (np.sqrt(5) - 1) / 2
    for _ in range(60):  # golden-section refinement around the best grid point
        x1, x2 = hi_c - g * (hi_c - lo_c), lo_c + g * (hi_c - lo_c)
        if width(x1) < width(x2):
            hi_c = x2
        else:
            lo_c = x1
    cp = 0.5 * (lo_c + hi_c)
    if width(0.0) <= width(cp):
        cp = 0.0
    d = _residual(c, k, coeffs, cp, r)
    lo, hi = float(d.min()), float(d.max())
    margin = 0.01 * (hi - lo) + 1e-5  # grid sampling, float32 evaluation noise, small edits
    return Proxy(float(cp), lo - margin, hi + margin, _envelope(c, k, coeffs, semi_diameter))
