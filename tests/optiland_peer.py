"""Optiland (optional peer, float64 NumPy backend) fed a jaxbokeh `Prescription`.

Written against Optiland 0.6.3's public API: `Optic.surfaces.add`, `IdealMaterial` (nd
only, every wavelength), `RadialAperture` (semi-diameter), `RealRays`, and
`SurfaceGroup.trace`. Rays are injected directly (no pupil sampling or ray aiming), so
both tracers see bit-identical rays; first vertex at z = 0 in both frames.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["optiland_lens", "optiland_trace"]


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
    from optiland.rays import RealRays

    op = optiland_lens(p) if op is None else op
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    n = len(origins)
    rays = RealRays(*(np.array(v) for v in (*origins.T, *d.T)), np.ones(n), np.full(n, 0.5875618))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optiland warns (NaN, TIR) about lost rays
        op.surfaces.trace(rays, record=record)
        pos = np.stack([rays.x, rays.y, rays.z], 1)
        valid = (rays.i > 0) & np.all(np.isfinite(pos), 1) & np.isfinite(rays.N)
    if not record:
        return pos, None, valid
    hits = np.stack([np.asarray(getattr(op.surfaces, c)) for c in "xyz"], -1)
    return pos, hits[1:-1], valid
