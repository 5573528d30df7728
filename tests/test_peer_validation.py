"""jaxbokeh against independent tracers: ray-optics and Optiland (optional peers).

Both peers come with the `test` extra and the README's test command (Optiland with its
dependencies; ray-optics and opticalglass with --no-deps, their pure-Python dependencies
listed in the extra), so these tests run on every CI submission. Outside CI a missing
peer skips its tests; under CI (`CI` set, as `.ci/run` runs) it is a failure, so the
validation can never be skipped silently.

For every shipped lens (configs/lenses/*.yaml), the SAME prescription with IDENTICAL
constant indices (every medium non-dispersive at its nd: the jaxbokeh lens is built from
SurfaceSpecs that keep only geometry and nd; the peers get constant-index materials):

a. first-order data: jaxbokeh's paraxial EFL equals the peer's to 1e-9 relative; BFL,
   entrance-pupil position (and, for ray-optics, FFL and principal planes; for Optiland,
   the entrance-pupil diameter) to 1e-9 relative or 1e-12 mm;
b. real rays, float64: the same origins and directions injected into both tracers (no
   peer pupil sampling or ray aiming): sunflower samples over 1.05 x the paraxial entrance
   pupil (skew rays everywhere) at five fields up to about the full-frame corner
   (atan(21.6 mm / EFL), capped where the lens still passes light), on the y axis and on
   skew azimuths. The set of surviving rays is the same (a ray may survive in one tracer
   only if it passes within 1e-9 mm of an aperture rim); for rays both keep, image-plane
   intercepts agree to 1e-9 mm, direction cosines to 1e-9 and optical paths (origin to
   image plane) to 1e-9 mm.

The peers' aspheric conventions are checked on a known surface
(`test_*_asphere_convention`): both index even coefficients from r^2 (ray-optics
`EvenPolynomial.coefs[0]`, Optiland `even_asphere` `coefficients[0]`). `pytest -s`
prints the worst differences per lens.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pathlib
import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _peers import optiland_peer, rayoptics_peer

import jaxbokeh as jb
from jaxbokeh.surfaces import sag_numpy

LENS_DIR = pathlib.Path(__file__).resolve().parent.parent / "configs" / "lenses"
LENSES = sorted(f.stem for f in LENS_DIR.glob("*.yaml"))

# Largest field (deg) per lens: about the full-frame corner, atan(21.6 mm / EFL), capped
# where the lens still passes light (the telephoto's 5 deg is its corner).
FIELD_DEG = {
    "canon_ef50_f1.8_JP1987087922_ex1_spherical": 22.0,
    "canon_rf24_f1.8_US20220019061_ex3": 40.0,
    "canon_rf50_f1.2L_US20190265441_ex2": 22.0,
    "canon_rf50_f1.8_US20210263286_ex1": 23.0,
    "decam_ideal_f2.9_hyperboloid": 2.0,
    "dgauss50_US2673491_tronnier_spherical": 22.0,
    "nikon_ai28_f1.4d_US5315441_ex1": 37.0,
    "nikon_z14-30_f4_JP2019008031_ex1": 55.0,
    "pentax_dfa50_f1.4_US20190250367_ex1": 22.0,
    "planoconvex_hyperboloid": 20.0,
    "singlet_biconvex_spherical": 20.0,
    "sony_fe55_f1.8_za_US20150092100_ex1": 21.0,
    "telephoto250_sigler_spherical": 5.0,
    "us8427765_ex1_compact_f2.1": 30.0,
}
# (fraction of the largest field, azimuth in deg from +x): axis, y meridian, skew fields
FIELDS = ((0.0, 90.0), (0.5, 90.0), (0.75, 30.0), (1.0, 90.0), (1.0, 225.0))
PUPIL_SAMPLES = 60  # per field
PUPIL_FILL = 1.05  # x the paraxial entrance-pupil radius: the rims vignette some rays
EFL_RTOL = 1e-9
LENGTH_ATOL = 1e-12  # mm, for first-order lengths near 0 (a pupil on the first vertex)
RAY_TOL = 1e-9  # mm (positions, optical paths) and direction cosines
RIM_TOL = 1e-9  # mm: a ray kept by one tracer only must pass this close to a rim
MIN_RAYS = 50  # rays kept by both tracers, per lens

# geometry and nd: a SurfaceSpec with only these is non-dispersive (index nd everywhere)
_KEEP = ("radius", "thickness", "nd", "semi_diameter", "conic", "aspheric", "stop", "label")


def _constant_index(p):
    """The prescription with every medium non-dispersive at its nd (no vd, no glass), and
    without barrel stops (the peers trace surfaces only)."""
    surfaces = tuple(jb.SurfaceSpec(**{k: getattr(s, k) for k in _KEEP}) for s in p.surfaces)
    return dataclasses.replace(p, surfaces=surfaces, barrel=())


def test_table_covers_every_shipped_lens():
    assert sorted(FIELD_DEG) == LENSES


def _ray_set(px, p, field_max):
    """Origins and directions (N,3) and the field index of each ray (see FIELDS)."""
    k = np.arange(PUPIL_SAMPLES) + 0.5  # sunflower: even cover, every ray skew
    rho = PUPIL_FILL * 0.5 * float(px.epd) * np.sqrt(k / PUPIL_SAMPLES)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    pupil = np.stack([rho * np.cos(phi), rho * np.sin(phi)], -1)
    z_ep = float(px.entrance_pupil_z)
    r = np.linspace(0.0, p.surfaces[0].semi_diameter, 65)
    front = float(np.min(sag_numpy(p.surfaces[0], r)))
    z0 = min(z_ep, front) - 1.0  # start plane before the first surface and the pupil
    origins, directions, field = [], [], []
    for i, (frac, azimuth) in enumerate(FIELDS):
        th, az = math.radians(frac * field_max), math.radians(azimuth)
        d = np.array([math.sin(th) * math.cos(az), math.sin(th) * math.sin(az), math.cos(th)])
        back = (z0 - z_ep) / d[2]  # from the pupil point back along the ray to z0
        o = np.c_[pupil + back * d[:2], np.full(len(pupil), z0)]
        origins.append(o)
        directions.append(np.broadcast_to(d, o.shape))
        field.append(np.full(len(o), i))
    return np.concatenate(origins), np.concatenate(directions), np.concatenate(field)


@functools.cache
def _case(name):
    """Constant-index prescription, its float64 paraxial data, rays and jaxbokeh's trace."""
    p = _constant_index(jb.load_prescription(LENS_DIR / f"{name}.yaml"))
    lens = jb.lens_from_prescription(p, jnp.float64)
    nd = np.array([s.nd for s in p.surfaces])
    n = np.asarray(lens.indices(np.array([435.8, 587.5618, 656.3])))  # g, d, C lines
    assert np.array_equal(n, np.broadcast_to(nd, n.shape)), f"dispersion left in the lens: {n}"
    px = jb.paraxial(lens)
    o, d, field = _ray_set(px, p, FIELD_DEG[name])
    res = jb.trace(lens, jb.Rays(o, d, dtype=jnp.float64), record_path=True)
    return p, px, o, d, field, jax.tree_util.tree_map(np.asarray, res)


def _check_first_order(name, peer, pairs):
    print(f"\n{name} vs {peer}: " + ", ".join(f"{k} {a:.12g} ({a - b:+.2e})" for k, a, b in pairs))
    efl = pairs[0][1]
    assert pairs[0][0] == "efl" and abs(efl - pairs[0][2]) <= EFL_RTOL * abs(efl), pairs[0]
    for key, ours, theirs in pairs[1:]:
        assert math.isclose(ours, theirs, rel_tol=EFL_RTOL, abs_tol=LENGTH_ATOL), (
            f"{key}: jaxbokeh {ours!r}, {peer} {theirs!r}"
        )


def _rim_gap(p, hits, ray, surface):
    """Distance (mm) of a ray's hit on a surface from that surface's rim (inf: lost at the
    image plane or before any surface, not at a rim)."""
    if not 0 <= surface < len(p.surfaces):
        return math.inf
    r = math.hypot(*hits[surface, ray, :2])
    return abs(r - p.surfaces[surface].semi_diameter)


def _check_rays(name, peer, case, theirs):
    """Same surviving set (up to rim-grazing rays); intercepts, directions, paths agree."""
    p, _, _, _, field, res = case
    pos, dirs, opl, hits, valid, lost_at = theirs
    ours = res.status == 0
    for ray in np.nonzero(ours != valid)[0]:
        if ours[ray]:  # the peer lost it: where, and how far from the rim there (our hit)
            j = int(lost_at[ray])
            gap = _rim_gap(p, res.path, ray, j)
        else:
            j = int(res.surface[ray])
            gap = _rim_gap(p, hits, ray, j)
        assert gap <= RIM_TOL, (
            f"ray {ray} (field {field[ray]}) survives in {'jaxbokeh' if ours[ray] else peer} "
            f"only: lost at surface {j} by the other, {gap:.3g} mm from its rim (jaxbokeh "
            f"status {jb.status.NAMES[int(res.status[ray])]!r})"
        )
    both = ours & valid
    per_field = np.bincount(field[both], minlength=len(FIELDS))
    err_pos = np.abs(res.positions[both] - pos[both]).max()
    err_dir = np.abs(res.directions[both] - dirs[both]).max()
    err_opl = np.abs(res.optical_path[both] - opl[both]).max()
    err_hit = np.abs(res.path[:, both] - hits[:, both]).max()
    print(
        f"\n{name} vs {peer}: {both.sum()} of {len(both)} rays kept by both (per field "
        f"{per_field.tolist()}), {int(np.sum(ours != valid))} kept by one only; max "
        f"|image| {err_pos:.2e} mm, |direction| {err_dir:.2e}, |OPL| {err_opl:.2e} mm, "
        f"|surface hit| {err_hit:.2e} mm"
    )
    assert both.sum() >= MIN_RAYS and np.all(per_field > 0), per_field
    assert err_pos <= RAY_TOL, f"image-plane intercepts differ by {err_pos:.3g} mm"
    assert err_dir <= RAY_TOL, f"direction cosines differ by {err_dir:.3g}"
    assert err_opl <= RAY_TOL, f"optical paths differ by {err_opl:.3g} mm"
    assert err_hit <= RAY_TOL, f"surface hits differ by {err_hit:.3g} mm"


# ---- ray-optics ------------------------------------------------------------------------


def _rayoptics():
    return rayoptics_peer()


@functools.cache
def _rayoptics_model(name):
    ro = _rayoptics()
    p = _case(name)[0]
    if (why := ro.unsupported(p)) is not None:
        pytest.skip(f"ray-optics cannot take {name}: {why}")
    return ro.rayoptics_model(p)


@pytest.mark.parametrize("name", LENSES)
def test_rayoptics_first_order(name):
    ro = _rayoptics()
    p, px, *_ = _case(name)
    fo = ro.rayoptics_first_order(p, _rayoptics_model(name))
    last_vertex = float(px.total_track - px.image_distance)
    pairs = [
        ("efl", float(px.efl), fo["efl"]),
        ("bfl", float(px.bfl), fo["bfl"]),
        ("entrance_pupil_z", float(px.entrance_pupil_z), fo["enp_dist"]),
    ]
    if hasattr(px, "ffl"):  # newer ParaxialData: focal points, principal planes
        pairs += [
            ("ffl", float(px.ffl), fo["ffl"]),
            ("front_principal_z", float(px.front_principal_z), fo["pp1"]),
            ("rear_principal_z", float(px.rear_principal_z), last_vertex + fo["ppk"]),
        ]
    _check_first_order(name, "ray-optics", pairs)


@pytest.mark.parametrize("name", LENSES)
def test_rayoptics_rays(name):
    ro = _rayoptics()
    case = _case(name)
    p, _, o, d, *_ = case
    theirs = ro.rayoptics_trace(p, o, d, _rayoptics_model(name))
    _check_rays(name, "ray-optics", case, theirs)


def _known_asphere():
    """R = 20 mm, k = -0.7, A4 = 2e-5, A6 = -3e-8, A8 = 1e-10: sag at r = 0 .. 6 mm."""
    s = jb.SurfaceSpec(
        radius=20.0, thickness=5.0, nd=1.6, semi_diameter=6.0, conic=-0.7,
        aspheric={4: 2e-5, 6: -3e-8, 8: 1e-10}, stop=True,
    )  # fmt: skip
    r = np.linspace(0.0, 6.0, 13)
    c, k = 1 / 20.0, -0.7
    z = c * r**2 / (1 + np.sqrt(1 - (1 + k) * c**2 * r**2)) + 2e-5 * r**4 - 3e-8 * r**6
    z += 1e-10 * r**8
    air = jb.SurfaceSpec(radius=None, thickness=30.0, semi_diameter=10.0)
    p = types.SimpleNamespace(name="known", surfaces=(s, air), object_index=1.0, stop_index=0)
    return p, r, z


def test_rayoptics_asphere_convention():
    ro = _rayoptics()
    p, r, z = _known_asphere()
    prof = ro.rayoptics_model(p)["seq_model"].ifcs[1].profile
    assert type(prof).__name__ == "EvenPolynomial" and prof.coefs[0] == 0.0  # r^2 first
    assert prof.coefs[1:4] == [2e-5, -3e-8, 1e-10] and prof.cc == -0.7
    sag = np.array([prof.sag(0.0, ri) for ri in r])
    np.testing.assert_allclose(sag, z, rtol=0, atol=1e-14)


# ---- Optiland --------------------------------------------------------------------------


def _optiland():
    return optiland_peer()


def _optiland_case(name):
    ol = _optiland()
    case = _case(name)
    if (why := ol.unsupported(case[0])) is not None:
        pytest.skip(f"Optiland adapter cannot take {name}: {why}")
    return ol, case


@pytest.mark.parametrize("name", LENSES)
def test_optiland_first_order(name):
    ol, (p, px, *_) = _optiland_case(name)
    fo = ol.optiland_first_order(p)
    pairs = [
        ("efl", float(px.efl), fo["efl"]),
        ("bfl", float(px.bfl), fo["bfl"]),
        ("entrance_pupil_z", float(px.entrance_pupil_z), fo["epl"]),
        ("epd", float(px.epd), fo["epd"]),
    ]
    _check_first_order(name, "Optiland", pairs)


def _optiland_lost_at(p, hits, valid):
    """Surface where Optiland lost each ray: the first hit outside a rim or not finite
    (Optiland keeps tracing vignetted rays at zero intensity); -1 for kept rays."""
    sd = np.array([s.semi_diameter for s in p.surfaces])[:, None]
    bad = ~np.all(np.isfinite(hits), -1) | (np.hypot(hits[..., 0], hits[..., 1]) > sd)
    return np.where(valid, -1, np.where(bad.any(0), bad.argmax(0), len(p.surfaces)))


@pytest.mark.parametrize("name", LENSES)
def test_optiland_rays(name):
    ol, case = _optiland_case(name)
    p, _, o, d, *_ = case
    pos, dirs, opl, hits, valid = ol.optiland_rays(p, o, d)
    theirs = (pos, dirs, opl, hits, valid, _optiland_lost_at(p, hits, valid))
    _check_rays(name, "Optiland", case, theirs)


def test_optiland_asphere_convention():
    ol = _optiland()
    p, r, z = _known_asphere()
    geo = ol.optiland_lens(p).surfaces[1].geometry
    assert type(geo).__name__ == "EvenAsphere" and list(geo.coefficients)[:4] == [
        0.0, 2e-5, -3e-8, 1e-10,
    ]  # fmt: skip
    sag = np.asarray(geo.sag(np.zeros_like(r), r))
    np.testing.assert_allclose(sag, z, rtol=0, atol=1e-14)
