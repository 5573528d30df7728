"""An independent float64 NumPy sequential ray tracer: the oracle of tests and experiments.

It reads nothing from jaxbokeh but a `Prescription`'s plain numbers (radius, conic,
aspheric coefficients, thickness, nd, semi-diameter) and shares none of its code or
algorithms:

* intersection after Spencer & Murty (JOSA 52, 1962): start on the vertex tangent plane
  z = 0, then Newton iterations on F(t) = z(t) - sag(r(t)) with the analytic derivative
  F'(t) = dz - (dsag/dr / r) (x dx + y dy), polished until the step is below `tol`
  (1e-13 mm); a step that would leave the conic's domain is halved until it does not;
* refraction by conserving the tangential component of n d (d'_t = mu d_t) and
  completing d' to a unit vector along the normal;
* a ray is lost when it does not converge, lands behind itself (t < -1e-6 mm), hits
  outside a semi-diameter, or is totally internally reflected.

Units: mm; global frame z = 0 at the first vertex, +z toward the image. Traces at the
d-line, where every index is exactly nd.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["ReferenceTrace", "intersect", "sag_slope", "trace_reference"]


def sag_slope(spec, r2):
    """Sag z (mm) and g = (dz/dr)/r of a `SurfaceSpec` at squared radius r2; NaN off-domain."""
    c, k = spec.curvature, spec.conic
    arg = 1.0 - (1.0 + k) * c * c * r2
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(arg)
        z = c * r2 / (1.0 + root)
        g = c / root
        r = np.sqrt(r2)
        for p, a in spec.aspheric.items():
            z = z + a * r**p
            g = g + (p * a * r ** (p - 2) if p >= 2 else np.where(r > 0, p * a / r, 0.0))
    return z, g


def _r2_at(o, d, t):
    x, y = o[:, 0] + t * d[:, 0], o[:, 1] + t * d[:, 1]
    return x * x + y * y


def intersect(spec, o, d, tol=1e-13, max_iter=50):
    """Distance t along d from o (local frame, vertex at 0) to the surface; (t, converged).

    `d` need not be unit length; the step test is on |step * d| (mm).
    """
    o, d = np.asarray(o, np.float64), np.asarray(d, np.float64)
    dn = np.linalg.norm(d, axis=1)
    t = -o[:, 2] / d[:, 2]  # the vertex tangent plane
    done = np.zeros(len(t), bool)
    c, k = spec.curvature, spec.conic
    limit = np.inf if (1 + k) * c * c <= 0 else 1.0 / ((1 + k) * c * c)  # r^2 domain
    for _ in range(max_iter):
        p = o + t[:, None] * d
        z, g = sag_slope(spec, p[:, 0] ** 2 + p[:, 1] ** 2)
        f = p[:, 2] - z
        df = d[:, 2] - g * (p[:, 0] * d[:, 0] + p[:, 1] * d[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            step = np.where(done, 0.0, f / df)
        for _ in range(60):  # damp steps that would leave the conic's domain
            out = _r2_at(o, d, t - step) > limit
            if not out.any():
                break
            step = np.where(out, 0.5 * step, step)
        t = t - step
        done |= np.abs(step) * dn < tol
        if done.all() or not np.isfinite(t[~done]).any():
            break
    return t, done & np.isfinite(t)


def _refract(d, nrm, mu):
    """Unit d, unit normal (+z side) and mu = n1/n2 -> new unit direction and TIR mask."""
    cos_i = np.sum(d * nrm, axis=1, keepdims=True)
    tangential = mu * (d - cos_i * nrm)
    along2 = 1.0 - np.sum(tangential * tangential, axis=1, keepdims=True)
    tir = along2[:, 0] < 0
    along = np.sign(cos_i) * np.sqrt(np.maximum(along2, 0.0))
    return tangential + along * nrm, tir


@dataclasses.dataclass(frozen=True)
class ReferenceTrace:
    """Float64 reference trace of N rays through S surfaces (global frame, mm).

    `hits[i]`: hit point on surface i (NaN where the ray did not reach it); `origins_in[i]`
    and `directions_in[i]`: the ray arriving at surface i (origin: the previous hit);
    `reached[i]`: alive when arriving at surface i; `valid`: reached the image plane;
    `barrel`: stopped by one of the prescription's barrel stops.
    """

    hits: np.ndarray
    origins_in: np.ndarray
    directions_in: np.ndarray
    reached: np.ndarray
    vertices: np.ndarray
    positions: np.ndarray
    directions: np.ndarray
    valid: np.ndarray
    barrel: np.ndarray | None = None


def _barrel_blocked(barrel, a, b):
    """Segments a -> b (N,3, global) that cross a barrel stop's plane z farther than its
    radius from the axis (the plane is crossed when min(z_a, z_b) <= z <= max(z_a, z_b))."""
    out = np.zeros(len(a), bool)
    for z, radius in barrel:
        crossing = (np.minimum(a[:, 2], b[:, 2]) <= z) & (z <= np.maximum(a[:, 2], b[:, 2]))
        with np.errstate(invalid="ignore", divide="ignore"):
            f = (z - a[:, 2]) / (b[:, 2] - a[:, 2])
            q = a[:, :2] + f[:, None] * (b[:, :2] - a[:, :2])
            out |= crossing & (np.hypot(q[:, 0], q[:, 1]) > radius)
    return out


def trace_reference(prescription, origins, directions, tol=1e-13, max_iter=50) -> ReferenceTrace:
    """Trace rays (N,3 origins before the first vertex, N,3 directions) to the image plane."""
    surfaces = prescription.surfaces
    o = np.array(origins, np.float64)
    d = np.array(directions, np.float64)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    thick = np.array([s.thickness for s in surfaces])
    vertices = np.concatenate([[0.0], np.cumsum(thick[:-1])])
    n1 = prescription.object_index
    alive = np.ones(len(o), bool)
    nan = np.full((len(surfaces), len(o), 3), np.nan)
    hits, o_in, d_in = nan.copy(), nan.copy(), nan.copy()
    reached = np.zeros((len(surfaces), len(o)), bool)
    barrel, stopped = getattr(prescription, "barrel", ()), np.zeros(len(o), bool)
    for i, s in enumerate(surfaces):
        o_in[i], d_in[i], reached[i] = o, d, alive
        local = o - np.array([0.0, 0.0, vertices[i]])
        t, ok = intersect(s, local, d, tol, max_iter)
        p = local + t[:, None] * d
        r2 = p[:, 0] ** 2 + p[:, 1] ** 2
        ok &= (t >= -1e-6) & (r2 <= s.semi_diameter**2)
        blocked = alive & ok & _barrel_blocked(barrel, o, p + np.array([0.0, 0.0, vertices[i]]))
        ok &= ~blocked
        stopped |= blocked
        _, g = sag_slope(s, r2)
        nrm = np.stack([-g * p[:, 0], -g * p[:, 1], np.ones_like(g)], 1)
        nrm /= np.sqrt(1.0 + g * g * r2)[:, None]
        d_new, tir = _refract(d, nrm, n1 / s.nd)
        hits[i] = np.where(alive[:, None], p + np.array([0.0, 0.0, vertices[i]]), np.nan)
        alive &= ok & ~tir & np.all(np.isfinite(d_new), axis=1)
        o, d = np.where(alive[:, None], hits[i], o), np.where(alive[:, None], d_new, d)
        n1 = s.nd
    z_image = vertices[-1] + thick[-1]
    alive &= d[:, 2] > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        pos = o + ((z_image - o[:, 2]) / d[:, 2])[:, None] * d
    blocked = alive & _barrel_blocked(barrel, o, pos)
    alive &= ~blocked
    stopped |= blocked
    pos = np.where(alive[:, None], pos, np.nan)
    return ReferenceTrace(hits, o_in, d_in, reached, vertices, pos, d, alive, stopped)
