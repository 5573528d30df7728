"""ray-optics (optional peer, float64 NumPy/Python) fed a jaxbokeh `Prescription`.

Written against the public API of ray-optics 0.9.x (`rayoptics`, M. J. Hayford):
`OpticalModel`, `SequentialModel.add_surface` (a lone number as the medium gives a
constant-index `ConstantIndex`, 1.0 gives `Air`), the surface profiles `Spherical`,
`Conic` and `EvenPolynomial`, `Circular` clear apertures, `compute_first_order` and
`raytrace.trace_raw`. Nothing is copied from it. Installed by the README's test command
without its Qt/Jupyter dependencies: `pip install --no-deps rayoptics opticalglass`, their
pure-Python dependencies coming with the `test` extra (pyproject.toml).

Conventions checked against its source and `test_rayoptics_asphere_convention`
(tests/test_peer_validation.py):

* `EvenPolynomial(r, cc, coefs)`: sag = c r^2 / (1 + sqrt(1 - (1 + cc) c^2 r^2))
  + sum_i coefs[i] r^(2 i + 2): `coefs[0]` is the r^2 term, `coefs[1]` r^4, ...; `cc` is
  the standard conic constant k (0 sphere, -1 paraboloid); odd powers are not supported
  (its `RadialPolynomial` would be needed).
* the paraxial power of a surface is `delta_n * cv`: an r^2 aspheric term is left out of
  its first-order data (no shipped lens has one; `unsupported` refuses such lenses).
* `radius_mode`: the first number of a surface is its radius, 0 = flat.

Rays are injected directly (`trace_raw(..., intersect_obj=False)`, no pupil sampling or
ray aiming): the object gap has thickness 0, so the ray's start point in the object
surface's frame is the jaxbokeh origin itself (z = 0 at the first vertex). Apertures:
each surface gets one `Circular` clear aperture of the prescription's semi-diameter, tested
with no fuzz (`pt_inside_fuzz=0`, ray-optics' default is 1e-5 mm); the image surface is
left unclipped.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rayoptics_model", "rayoptics_first_order", "rayoptics_trace", "unsupported"]

D_LINE_NM = 587.5618
IMAGE_APERTURE = 1e6  # mm: the image plane clips nothing
PUPIL_OBJECT_GAP = 1e3  # mm, object gap for ray-optics' chief ray (entrance pupil)


def unsupported(p):
    """Why ray-optics cannot take this prescription as written (None if it can)."""
    for i, s in enumerate(p.surfaces):
        odd = [k for k, v in s.aspheric.items() if v != 0.0 and k % 2]
        if odd:
            return f"surface {i}: odd aspheric powers {odd} (EvenPolynomial has even ones only)"
        if s.aspheric.get(2, 0.0) != 0.0:
            return f"surface {i}: an r^2 term, left out of ray-optics' paraxial power"
    return None


def _profile(s):
    from rayoptics.elem import profiles

    r = 0.0 if s.radius is None else s.radius
    if s.is_aspheric:
        coefs = [s.aspheric.get(2 * j, 0.0) for j in range(1, max(s.aspheric) // 2 + 1)]
        return profiles.EvenPolynomial(r=r, cc=s.conic, coefs=coefs)
    if s.conic != 0.0:
        return profiles.Conic(r=r, cc=s.conic)
    return profiles.Spherical(r=r)


def rayoptics_model(p, object_distance=0.0):
    """A ray-optics `OpticalModel` of the prescription: constant-index media (nd), the
    prescription's stop and semi-diameters, image plane at the last thickness.

    `object_distance` (mm) is the object gap: 0 for injected rays (the start point is then
    the ray's origin in the lens frame); first-order data do not depend on it. The model is
    first updated with the object at 1e10 mm (ray-optics' infinity; its first-order update
    divides by the object-to-pupil distance, 0 for a stop on the first surface and an object
    gap of 0), then the object gap is set and the sequence's frames are recomputed.
    """
    from opticalglass.opticalmedium import ConstantIndex
    from rayoptics.elem.surface import Circular
    from rayoptics.optical.opticalmodel import OpticalModel
    from rayoptics.raytr.opticalspec import FieldSpec, PupilSpec, WvlSpec

    if (why := unsupported(p)) is not None:
        raise ValueError(f"{p.name}: {why}")
    opm = OpticalModel()
    opm.radius_mode = True
    sm, osp = opm["seq_model"], opm["optical_spec"]
    sm.do_apertures = False  # keep the prescription's semi-diameters
    osp["wvls"] = WvlSpec([(D_LINE_NM, 1.0)], ref_wl=0)
    stop = p.surfaces[p.stop_index]
    osp["pupil"] = PupilSpec(osp, key=["object", "epd"], value=2.0 * stop.semi_diameter)
    osp["fov"] = FieldSpec(osp, key=["object", "angle"], flds=[0.0])
    sm.gaps[0].thi = 1e10
    if p.object_index != 1.0:
        sm.gaps[0].medium = ConstantIndex(p.object_index, f"n:{p.object_index}")
    for s in p.surfaces:
        r = 0.0 if s.radius is None else s.radius
        sm.add_surface([r, s.thickness, s.nd])
        ifc = sm.ifcs[sm.cur_surface]
        ifc.profile = _profile(s)
        ifc.clear_apertures = [Circular(radius=s.semi_diameter)]
        ifc.max_aperture = s.semi_diameter
        if s.stop:
            sm.set_stop()
    sm.ifcs[-1].max_aperture = IMAGE_APERTURE
    opm.update_model()
    sm.gaps[0].thi = object_distance
    sm.update_model()
    return opm


def rayoptics_first_order(p, opm=None):
    """ray-optics' paraxial first-order data (mm), object at infinity, stop as given.

    Returns a dict: efl, bfl (last vertex to the rear focus), ffl, pp1 (front principal
    point from the first vertex), ppk (rear principal point from the last vertex), enp_dist
    (entrance pupil from the first vertex, + toward the image).

    EFL, BFL, FFL and the principal points come from ray-optics' two unit rays from the
    first vertex and do not depend on the object distance; the entrance pupil comes from
    its chief ray, launched from the object: with the object at its "infinity" (1e10 mm)
    that loses about 1e-6 mm to cancellation, so it is computed with the object gap at
    `PUPIL_OBJECT_GAP` mm instead (the pupil itself does not depend on it).
    """
    from rayoptics.parax.firstorder import compute_first_order

    opm = rayoptics_model(p) if opm is None else opm
    sm = opm["seq_model"]
    gap = sm.gaps[0].thi
    sm.gaps[0].thi = PUPIL_OBJECT_GAP
    try:
        fod = compute_first_order(opm, sm.stop_surface, D_LINE_NM).fod
    finally:
        sm.gaps[0].thi = gap
    keys = ("efl", "bfl", "ffl", "pp1", "ppk", "enp_dist")
    return {k: float(getattr(fod, k)) for k in keys}


def rayoptics_trace(p, origins, directions, opm=None):
    """Trace rays one by one through ray-optics (float64).

    Returns (positions (N,3) at the image plane, directions (N,3) after the last surface,
    optical path (N,) from the origin to the image plane, hits (S,N,3) on every surface,
    valid (N,), lost_at (N,): the surface where a ray was lost (ray-optics raised a trace
    error there: missed, blocked by the aperture, TIR; S: at the image plane), -1 if kept);
    lost rays hold NaN. Global frame: z = 0 at the first vertex.
    """
    from rayoptics.raytr.raytrace import trace_raw
    from rayoptics.raytr.traceerror import TraceError

    opm = rayoptics_model(p) if opm is None else opm
    sm = opm["seq_model"]
    assert sm.gaps[0].thi == 0.0, "injected rays need an object gap of 0"
    nsurf = len(p.surfaces)
    vertices = np.concatenate([[0.0], np.cumsum([s.thickness for s in p.surfaces])])
    n = len(origins)
    pos, dirs = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    opl, valid, lost_at = np.full(n, np.nan), np.zeros(n, bool), np.full(n, -1)
    hits = np.full((nsurf, n, 3), np.nan)
    origins, directions = np.asarray(origins, float), np.asarray(directions, float)
    for i, (o, d) in enumerate(zip(origins, directions, strict=True)):
        d = d / math.sqrt(d @ d)
        try:
            ray, op, _ = trace_raw(
                sm.path(wl=D_LINE_NM),
                o,
                d,
                D_LINE_NM,
                intersect_obj=False,
                check_apertures=True,
                pt_inside_fuzz=0.0,
                first_surf=0,  # the optical path includes the object gap (origin -> surface 1)
                last_surf=nsurf + 1,
            )
        except TraceError as e:
            lost_at[i] = e.surf - 1  # ray-optics counts the object surface as 0
            continue
        pts = np.array([seg[0] for seg in ray])  # object, surfaces 1..S, image (local)
        if not np.all(np.isfinite(pts)) or ray[-2][1][2] <= 0:
            lost_at[i] = nsurf
            continue
        hits[:, i] = pts[1:-1] + np.c_[np.zeros((nsurf, 2)), vertices[:-1]]
        pos[i] = pts[-1] + [0.0, 0.0, vertices[-1]]
        dirs[i] = ray[-2][1]
        opl[i] = op
        valid[i] = True
    return pos, dirs, opl, hits, valid, lost_at
