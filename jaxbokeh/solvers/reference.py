"""A robust float64 NumPy reference for the first ray-asphere intersection (a test oracle).

For one surface in its local frame (vertex at the origin, +z along the axis) with sag

    z(r) = c r^2 / (1 + sqrt(1 - (1+k) c^2 r^2)) + sum_p A_p r^p,

and rays o + t d, the reference finds the *first* root t >= t_min of

    f(t) = z(t) - sag(r(t))

on the vertex branch, inside the conic's domain and within the extended aperture
r <= extension x semi_diameter (capped at the domain limit), without any starting guess:

1. the search interval is where the ray is within the extended aperture (a quadratic in t)
   and between the surface's lowest and highest sag over that aperture (a root can be
   nowhere else);
2. f is sampled densely on that interval; beyond the conic's domain f has no value (NaN),
   and a change of sign between two finite neighbours (or an exact zero) brackets a root;
3. bisection on the first bracket down to a width of `tol` (default 1e-13 mm along the
   ray), then one Newton polish that is kept only when it stays in the bracket and does
   not increase |f|.

A ray whose samples never change sign is a `MISS`; a first root beyond the clear
semi-diameter (but within the extension) is `OUTSIDE` (the tracer's vignetting). Two roots
closer together than the sample spacing (a ray almost tangent to the surface) can be
missed: raise `samples` where that matters. Pure NumPy float64, no file I/O.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxbokeh.surfaces._coefficients import powers_from_arrays
from jaxbokeh.surfaces._numpy_sag import sag_slope_numpy

__all__ = [
    "HIT",
    "MISS",
    "OUTSIDE",
    "ReferenceHit",
    "crossings",
    "first_hit",
    "sag_slope_reference",
]

HIT = 0  #: first root inside the clear aperture
MISS = 1  #: no sign change of f within the extended aperture
OUTSIDE = 2  #: first root beyond the semi-diameter, inside the extended aperture


@dataclasses.dataclass(frozen=True)
class ReferenceHit:
    """Per ray: distance t along d (o + t d is the hit), the hit point, r and a code."""

    t: np.ndarray
    point: np.ndarray
    r: np.ndarray
    code: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        return self.code == HIT


def _powers(coeffs=None, even=None, odd=None) -> dict[int, float]:
    """{power: A_p} from a dict and/or `LensSystem` coefficient rows (summed if both)."""
    out = {int(p): float(a) for p, a in (coeffs or {}).items() if a}
    rows = powers_from_arrays(() if even is None else even, () if odd is None else odd)
    for p, a in rows.items():
        out[p] = out.get(p, 0.0) + a
    return out


def sag_slope_reference(c: float, k: float, powers: dict[int, float], r2):
    """Sag z (mm) and g = (dz/dr)/r (1/mm) at squared radius r2; NaN beyond the domain
    (`jaxbokeh.surfaces.sag_slope_numpy` on r2)."""
    return sag_slope_numpy(c, k, powers, np.sqrt(np.asarray(r2, np.float64)), beyond="nan")


def _domain_radius(c: float, k: float) -> float:
    e = (1.0 + k) * c * c
    return np.inf if e <= 0 else 1.0 / np.sqrt(e)


def _interval(o, d, radius, zlo, zhi, t_min):
    """[lo, hi] of t where r(t) <= radius and zlo <= z(t) <= zhi, t >= t_min (lo > hi: empty)."""
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1]
    cc = o[:, 0] ** 2 + o[:, 1] ** 2 - radius * radius
    disc = b * b - a * cc
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        lo = np.where(a > 0, (-b - sq) / np.where(a > 0, a, 1), -np.inf)
        hi = np.where(a > 0, (-b + sq) / np.where(a > 0, a, 1), np.inf)
        empty = ((a > 0) & (disc < 0)) | ((a == 0) & (cc > 0))
        dz = d[:, 2]
        z1 = (zlo - o[:, 2]) / np.where(dz != 0, dz, 1)
        z2 = (zhi - o[:, 2]) / np.where(dz != 0, dz, 1)
        flat_in = (o[:, 2] >= zlo) & (o[:, 2] <= zhi)
        lo = np.maximum(
            lo, np.where(dz != 0, np.minimum(z1, z2), np.where(flat_in, -np.inf, np.inf))
        )
        hi = np.minimum(
            hi, np.where(dz != 0, np.maximum(z1, z2), np.where(flat_in, np.inf, -np.inf))
        )
    lo = np.maximum(lo, t_min)
    bad = empty | ~np.isfinite(lo) | ~np.isfinite(hi)
    return np.where(bad, 1.0, lo), np.where(bad, 0.0, hi)


def _f_and_df(o, d, t, c, k, powers):
    if t.ndim > 1:  # (rays, samples)
        o, d = o[:, None, :], d[:, None, :]
    p = o + t[..., None] * d
    z, g = sag_slope_reference(c, k, powers, p[..., 0] ** 2 + p[..., 1] ** 2)
    f = p[..., 2] - z
    df = d[..., 2] - g * (p[..., 0] * d[..., 0] + p[..., 1] * d[..., 1])
    return f, df


def _first_bracket(o, d, lo, hi, c, k, powers, samples):
    u = np.linspace(0.0, 1.0, samples)
    ts = lo[:, None] + (hi - lo)[:, None] * u[None, :]
    f, _ = _f_and_df(o, d, ts, c, k, powers)
    fin = np.isfinite(f)
    change = fin[:, :-1] & fin[:, 1:] & ((f[:, :-1] * f[:, 1:] < 0) | (f[:, :-1] == 0))
    last_zero = fin[:, -1] & (f[:, -1] == 0)
    found = change.any(axis=1) | last_zero
    i = np.where(change.any(axis=1), np.argmax(change, axis=1), samples - 2)
    rows = np.arange(len(lo))
    return ts[rows, i], ts[rows, i + 1], f[rows, i], found & (hi >= lo)


def _search(c, k, powers, semi_diameter, extension):
    radius = min(extension * semi_diameter, _domain_radius(c, k))
    rmax = radius if np.isfinite(radius) else 1e3
    rr = np.linspace(0.0, rmax, 4097)
    zs, _ = sag_slope_reference(c, k, powers, rr * rr)
    zs = zs[np.isfinite(zs)]
    margin = 1e-9 + 1e-12 * float(np.max(np.abs(zs)))
    return radius, float(zs.min()) - margin, float(zs.max()) + margin


def crossings(
    o, d, c, k=0.0, coeffs=None, semi_diameter=np.inf, *, even=None, odd=None,
    extension=1.02, samples=16385, t_min=0.0,
) -> np.ndarray:  # fmt: skip
    """Number of sign changes of f along each ray within the extended aperture (sampled)."""
    o = np.atleast_2d(np.asarray(o, np.float64))
    d = np.atleast_2d(np.asarray(d, np.float64))
    powers = _powers(coeffs, even, odd)
    radius, zlo, zhi = _search(c, k, powers, semi_diameter, extension)
    out = np.zeros(len(o), int)
    u = np.linspace(0.0, 1.0, samples)
    for s in range(0, len(o), 256):
        sl = slice(s, s + 256)
        lo, hi = _interval(o[sl], d[sl], radius, zlo, zhi, t_min)
        ts = lo[:, None] + (hi - lo)[:, None] * u[None, :]
        f, _ = _f_and_df(o[sl], d[sl], ts, c, k, powers)
        fin = np.isfinite(f[:, :-1]) & np.isfinite(f[:, 1:])
        n = np.sum(fin & (f[:, :-1] * f[:, 1:] < 0), axis=1)
        out[sl] = np.where(hi >= lo, n, 0)
    return out


def first_hit(
    o,
    d,
    c: float,
    k: float = 0.0,
    coeffs: dict[int, float] | None = None,
    semi_diameter: float = np.inf,
    *,
    even=None,
    odd=None,
    extension: float = 1.02,
    samples: int = 8193,
    tol: float = 1e-13,
    t_min: float = 0.0,
    chunk: int = 256,
) -> ReferenceHit:
    """The first intersection of rays (o, d) (mm, local frame, shape (N, 3)) with a surface.

    Args:
        o, d: ray origins (mm) and directions (any non-zero length; t is along d as given).
        c, k: curvature (1/mm) and conic constant.
        coeffs: {power: A_p} (mm^(1-p)); or `even` (coefficients of r^2, r^4, ...) and
            `odd` (of r^1, r^3, ...) arrays as in `LensSystem` (both may be given).
        semi_diameter: clear semi-aperture (mm); the search extends to `extension` x it,
            capped at the conic's domain radius.
        samples: points of f per ray on the search interval.
        tol: final bracket width along the ray (mm).
        t_min: smallest admissible t.

    Returns:
        `ReferenceHit` with t (0 for a miss), the hit point, its radius and a code
        (HIT, MISS or OUTSIDE).
    """
    o = np.atleast_2d(np.asarray(o, np.float64))
    d = np.atleast_2d(np.asarray(d, np.float64))
    powers = _powers(coeffs, even, odd)
    dn = np.linalg.norm(d, axis=1)
    radius, zlo, zhi = _search(c, k, powers, semi_diameter, extension)
    t = np.zeros(len(o))
    code = np.full(len(o), MISS)
    for s in range(0, len(o), chunk):
        sl = slice(s, s + chunk)
        oo, dd = o[sl], d[sl]
        lo, hi = _interval(oo, dd, radius, zlo, zhi, t_min)
        a, b, fa, found = _first_bracket(oo, dd, lo, hi, c, k, powers, samples)
        width = tol / np.where(dn[sl] > 0, dn[sl], 1)
        for _ in range(200):  # bisection: fa keeps its sign at a
            if np.all(np.abs(b - a) <= width):
                break
            m = 0.5 * (a + b)
            fm, _ = _f_and_df(oo, dd, m, c, k, powers)
            left = fm * fa > 0
            a, fa = np.where(left, m, a), np.where(left, fm, fa)
            b = np.where(left, b, m)
        tm = 0.5 * (a + b)
        fm, dfm = _f_and_df(oo, dd, tm, c, k, powers)
        with np.errstate(invalid="ignore", divide="ignore"):
            tn = tm - fm / dfm
        fn, _ = _f_and_df(oo, dd, tn, c, k, powers)
        keep = np.isfinite(tn) & (tn >= a) & (tn <= b) & (np.abs(fn) <= np.abs(fm))
        t[sl] = np.where(found, np.where(keep, tn, tm), 0.0)
        code[sl] = np.where(found, HIT, MISS)
    p = o + t[:, None] * d
    r = np.hypot(p[:, 0], p[:, 1])
    code = np.where((code == HIT) & (r > semi_diameter), OUTSIDE, code)
    return ReferenceHit(t, p, r, code)
