"""Optiland (optional peer, float64 NumPy backend) fed a jaxbokeh `Prescription`.

Written against Optiland 0.6.3's public API: `Optic.surfaces.add`, `IdealMaterial` (nd
only, every wavelength), `RadialAperture` (semi-diameter), `RealRays`, and
`SurfaceGroup.trace`, `Optic.paraxial` (`f2`, `F2`, `EPL`, `EPD`). Rays are injected
directly (no pupil sampling or ray aiming), so both tracers see bit-identical rays; first
vertex at z = 0 in both frames.

Optiland's `even_asphere` sag is c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2))
+ sum_i coefficients[i] r^(2 i + 2): `coefficients[0]` is the r^2 term (checked by
`test_optiland_asphere_convention` in tests/test_peer_validation.py).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = [
    "optiland_first_order",
    "optiland_lens",
    "optiland_rays",
    "optiland_trace",
    "unsupported",
]


def unsupported(p):
    """Why this adapter cannot give Optiland the prescription as written (None if it can)."""
    for i, s in enumerate(p.surfaces):
        odd = [k for k, v in s.aspheric.items() if v != 0.0 and k % 2]
        if odd:
            return f"surface {i}: odd aspheric powers {odd} (the adapter builds even_asphere)"
    return None


def optiland_lens(p, tol=1e-12, max_iter=100):
    """An Optiland `Optic` from a Prescription's numbers, nd-only (IdealMaterial) media.

    `tol` bounds the residual |z - sag| (mm) of Optiland's aspheric Newton iterations; rays
    that never converge (in practice: rays already vignetted, which Optiland keeps tracing
    at zero intensity) run all `max_iter` iterations.
    """
    from optiland.materials import IdealMaterial
    from optiland.optic import Optic
    from optiland.physical_apertures import RadialAperture

    op = Optic()
    air0 = IdealMaterial(p.object_index)
    op.surfaces.add(index=0, radius=math.inf, thickness=math.inf, material=air0)
    for i, s in enumerate(p.surfaces, start=1):
        kw = dict(
            index=i,
            radius=math.inf if s.radius is None else s.radius,
            thickness=s.thickness,
            conic=s.conic,
            is_stop=s.stop,
            material=IdealMaterial(s.nd),
            aperture=RadialAperture(s.semi_diameter),
        )
        if s.is_aspheric:
            assert all(k % 2 == 0 for k in s.aspheric), "odd terms: use odd_asphere"
            coeffs = [s.aspheric.get(2 * j, 0.0) for j in range(1, max(s.aspheric) // 2 + 1)]
            kw.update(surface_type="even_asphere", coefficients=coeffs, tol=tol, max_iter=max_iter)
        op.surfaces.add(**kw)
    op.surfaces.add(index=len(p.surfaces) + 1)  # image plane
    return op


def optiland_trace(p, origins, directions, op=None, record=True):
    """Trace rays through Optiland (float64 NumPy); returns (positions, hits (S,N,3), valid).

    With `record=False` Optiland keeps no per-surface state and `hits` is None.
    """
    pos, _, _, hits, valid = optiland_rays(p, origins, directions, op, record)
    return pos, hits, valid


def optiland_rays(p, origins, directions, op=None, record=True):
    """Trace rays through Optiland (float64 NumPy).

    Returns (positions (N,3) at the image plane, direction cosines (N,3) there, optical
    path (N,) from the origin to the image plane, hits (S,N,3) on every surface or None
    with `record=False`, valid (N,)). Optiland keeps tracing vignetted rays (intensity 0):
    `valid` is what survives.
    """
    from optiland.rays import RealRays

    op = optiland_lens(p) if op is None else op
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    n = len(origins)
    rays = RealRays(*(np.array(v) for v in (*origins.T, *d.T)), np.ones(n), np.full(n, 0.5875618))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optiland warns (NaN, TIR) about lost rays
        op.surfaces.trace(rays, record=record)
        pos = np.stack([rays.x, rays.y, rays.z], 1)
        dirs = np.stack([rays.L, rays.M, rays.N], 1)
        valid = (rays.i > 0) & np.all(np.isfinite(pos), 1) & np.isfinite(rays.N)
    opl = np.asarray(rays.opd, float)
    if not record:
        return pos, dirs, opl, None, valid
    hits = np.stack([np.asarray(getattr(op.surfaces, c)) for c in "xyz"], -1)
    return pos, dirs, opl, hits[1:-1], valid


def optiland_first_order(p, op=None):
    """Optiland's paraxial first-order data (mm), object at infinity, at the d-line.

    Returns a dict: efl (`f2`), bfl (last vertex to the rear focus: `F2`, which Optiland
    gives from the image surface, plus the last thickness), epl (entrance pupil from the
    first vertex, + toward the image), epd (with the aperture floating by the stop's
    diameter, `float_by_stop_size`).
    """
    op = optiland_lens(p) if op is None else op
    op.set_aperture(
        aperture_type="float_by_stop_size", value=2.0 * p.surfaces[p.stop_index].semi_diameter
    )
    op.fields.set_type("angle")
    op.fields.add(y=0.0)
    op.wavelengths.add(value=0.5875618, is_primary=True)
    px = op.paraxial
    out = {
        "efl": px.f2(),
        "bfl": px.F2() + p.surfaces[-1].thickness,
        "epl": px.EPL(),
        "epd": px.EPD(),
    }
    return {k: float(np.ravel(v)[0]) for k, v in out.items()}
