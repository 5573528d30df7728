"""jaxbokeh against an independent float64 tracer (and Optiland, when installed).

a. float64: every shipped aspheric patent, a 24 x 24 collimated grid on axis and at about
   two thirds of the lens's half field: every surface hit and image position within 1e-8
   mm of `reference_tracer` (Newton from the tangent plane, polished to 1e-13 mm), the
   same set of surviving rays up to rays within 1e-6 mm of an aperture edge, no NaN.
b. float32 `asphere_hit` (default solver, tol 1e-4) on every aspheric surface, fed the
   reference's rays arriving there (local frame, cast to float32), against the float64
   polished hit of the *same* float32 ray. Coordinates: within 1e-6 mm + 1 ulp(float32)
   of the coordinate. Along the ray: within 1e-6 mm + 1 ulp(float32) of the largest
   coordinate of the hit -- not 1e-6 mm flat: that is the float32 floor, not the solver.
   F(s) = z(s) - sag(r(s)) evaluated in float32 *at the exact root* is already off by up
   to ~8e-7 mm / |F'| (rounding of x, y ~ 13 mm, i.e. ulp/2 = 4.8e-7 mm, times the sag
   slope, plus rounding of z), and more solver iterations (FalsePosition(6), Bisection(30))
   leave the error unchanged; worst cases are nikon_z14-30 surface 1 (1.5e-6 mm) and
   sony_fe55 surface 10 (1.0e-6 mm). The printed table (pytest -s) lists the maxima.
c. Optiland (optional): two aspheric patents with nd-only materials, image positions and
   hits within 1e-8 mm.
"""

from __future__ import annotations

import functools
import math
import pathlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _peers import optiland_peer

import jaxbokeh as jb
from jaxbokeh.study.reference_tracer import intersect, trace_reference
from jaxbokeh.trace import DEFAULT_SOLVER, asphere_hit

LENS_DIR = pathlib.Path(__file__).resolve().parent.parent / "configs" / "lenses"

# shipped aspheric patents -> field angle (deg), ~65% of the half field on a 36 x 24 frame
FIELD_DEG = {
    "canon_rf24_f1.8_US20220019061_ex3": 27.0,
    "canon_rf50_f1.2L_US20190265441_ex2": 15.0,
    "canon_rf50_f1.8_US20210263286_ex1": 15.0,
    "nikon_ai28_f1.4d_US5315441_ex1": 24.0,
    "nikon_z14-30_f4_JP2019008031_ex1": 36.0,
    "pentax_dfa50_f1.4_US20190250367_ex1": 15.0,
    "sony_fe55_f1.8_za_US20150092100_ex1": 14.0,
    "us8427765_ex1_compact_f2.1": 20.0,
}
GRID = 24
HIT_TOL = 1e-8  # mm, float64 agreement
EDGE_TOL = 1e-6  # mm, rays this close to an aperture edge may survive in one tracer only
F32_TOL = 1e-6  # mm


def _aspheric_patents():
    out = []
    for f in sorted(LENS_DIR.glob("*.yaml")):
        p = jb.load_prescription(f)
        if "patent" in p.metadata and any(s.is_aspheric for s in p.surfaces):
            out.append(f.stem)
    return out


def test_table_covers_every_shipped_aspheric_lens():
    assert sorted(FIELD_DEG) == _aspheric_patents()


_grid = eqx.filter_jit(jb.collimated_grid)  # jitted: much faster than op by op


@functools.cache
def _case(name):
    """Prescription, float64 lens, the rays (axis + field), reference and jaxbokeh traces."""
    path = LENS_DIR / f"{name}.yaml"
    p = jb.load_prescription(path)
    lens = jb.load_lens(path, jnp.float64, catalog_glass=False)
    fields = (jnp.asarray(0.0), jnp.asarray(FIELD_DEG[name]))  # traced: one compilation
    grids = [_grid(lens, GRID, f, dtype=jnp.float64) for f in fields]
    o = np.concatenate([np.asarray(g.origins) for g in grids])
    d = np.concatenate([np.asarray(g.directions) for g in grids])
    ref = trace_reference(p, o, d)
    res = jb.trace(lens, jb.Rays(o, d, dtype=jnp.float64), record_path=True)
    return p, o, d, ref, jax.tree_util.tree_map(np.asarray, res)


def _check_valid_sets(p, ref, res):
    """Rays alive in one tracer only must be within EDGE_TOL of the failing aperture edge."""
    first_lost = ref.reached.sum(0)  # reference: index of the surface where a ray was lost
    bad = np.nonzero((res.status == 0) != ref.valid)[0]
    for ray in bad:
        j = int(res.surface[ray] if ref.valid[ray] else first_lost[ray] - 1)
        assert 0 <= j < len(p.surfaces), f"ray {ray}: lost at the image plane by one tracer only"
        r = math.hypot(*ref.hits[j, ray, :2])
        gap = abs(r - p.surfaces[j].semi_diameter)
        assert gap <= EDGE_TOL, (
            f"{len(bad)} rays survive in one tracer only, e.g. ray {ray} at surface {j}, "
            f"{gap:.3g} mm from the edge (jaxbokeh status "
            f"{jb.status.NAMES[int(res.status[ray])]!r}, reference valid: {ref.valid[ray]})"
        )


@pytest.mark.parametrize("name", sorted(FIELD_DEG))
def test_float64_matches_reference(name):
    p, o, d, ref, res = _case(name)
    for field in ("positions", "directions", "optical_path", "path"):
        assert np.all(np.isfinite(getattr(res, field))), f"NaN/inf in jaxbokeh {field}"
    valid = res.status == 0
    both = valid & ref.valid
    for half in (slice(0, GRID * GRID), slice(GRID * GRID, None)):  # each field passes light
        assert both[half].mean() > 0.25, f"only {both[half].mean():.0%} of the rays survive"
    _check_valid_sets(p, ref, res)
    err_hit = np.abs(res.path[:, both] - ref.hits[:, both]).max()
    err_img = np.abs(res.positions[both] - ref.positions[both]).max()
    print(
        f"\n{name}: {both.sum()} rays, {valid.sum() - ref.valid.sum():+d} valid vs reference, "
        f"max |hit| err {err_hit:.2e} mm, max |image| err {err_img:.2e} mm"
    )
    assert err_hit <= HIT_TOL and err_img <= HIT_TOL


def _pad(a, size):
    return np.concatenate([a, np.repeat(a[:1], size - len(a), 0)])


def _ulp32(x):
    return np.spacing(np.abs(x).astype(np.float32)).astype(np.float64)


@pytest.mark.parametrize("name", sorted(FIELD_DEG))
def test_float32_asphere_hit_accuracy(name):
    p, _, _, ref, _ = _case(name)
    lens = jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.float32, catalog_glass=False)
    solver32 = DEFAULT_SOLVER  # a solver, or (newer tracers) one per dtype
    if isinstance(solver32, dict):
        solver32 = solver32[jnp.dtype(jnp.float32)]
    hit = jax.jit(lambda o, d, surf: asphere_hit(o, d, surf, solver32, 1e-4, certify=False))
    for i, s in enumerate(p.surfaces):
        if not s.is_aspheric:
            continue
        r = np.hypot(ref.hits[i, :, 0], ref.hits[i, :, 1])
        sel = ref.reached[i] & (r <= s.semi_diameter)
        o32 = (ref.origins_in[i][sel] - [0.0, 0.0, ref.vertices[i]]).astype(np.float32)
        d32 = ref.directions_in[i][sel].astype(np.float32)
        surf = lens.surface(i)
        n = len(o32)  # pad to one shape for all surfaces: one compilation
        oj, dj = (tuple(jnp.asarray(_pad(a, 2 * GRID * GRID).T)) for a in (o32, d32))
        t32, _, code = hit(oj, dj, surf)
        t32, code = np.asarray(t32)[:n], np.asarray(code)[:n]
        p32 = (o32 + t32[:, None] * d32).astype(np.float64)  # float32 arithmetic, as the tracer
        o64, d64 = o32.astype(np.float64), d32.astype(np.float64)
        t64, converged = intersect(s, o64, d64)
        p64 = o64 + t64[:, None] * d64
        err = p32 - p64
        along = np.abs(np.sum(err * d64, 1)) / np.linalg.norm(d64, axis=1)
        excess = np.abs(err) - _ulp32(p64)
        print(
            f"\n{name} surface {i}: {sel.sum()} rays, max along-ray err {along.max():.2e} mm "
            f"(> {F32_TOL:g}: {np.sum(along > F32_TOL)}), max coord err {np.abs(err).max():.2e}"
            f" mm, max (coord err - 1 ulp) {excess.max():.2e} mm"
        )
        assert converged.all() and np.all(code == jb.status.OK), f"surface {i}: rays lost"
        assert np.all(excess <= F32_TOL), f"surface {i}: coordinate error {excess.max():.3g} mm"
        bound = F32_TOL + _ulp32(np.abs(p64).max(1))
        assert np.all(along <= bound), f"surface {i}: along-ray error {along.max():.3g} mm"


# ---- Optiland (optional peer) ---------------------------------------------------------

OPTILAND_LENSES = ["canon_rf50_f1.2L_US20190265441_ex2", "sony_fe55_f1.8_za_US20150092100_ex1"]


@pytest.mark.parametrize("name", OPTILAND_LENSES)
def test_float64_matches_optiland(name):
    optiland_trace = optiland_peer().optiland_trace  # under CI never skipped

    p, o, d, ref, res = _case(name)
    pos, hits, valid = optiland_trace(p, o, d)
    valid = valid & ~ref.barrel  # Optiland traces no barrel stops: the reference's stops
    for ray in np.nonzero(valid != (res.status == 0))[0]:  # only rays grazing an edge
        r = np.hypot(ref.hits[:, ray, 0], ref.hits[:, ray, 1])
        gaps = np.abs(r - [s.semi_diameter for s in p.surfaces])
        assert np.nanmin(gaps) <= EDGE_TOL, f"ray {ray} survives in one tracer only"
    both = valid & (res.status == 0)
    err_img = np.abs(res.positions[both] - pos[both]).max()
    err_hit = np.abs(res.path[:, both] - hits[:, both]).max()
    print(
        f"\n{name} vs Optiland: {both.sum()} rays, max |image| err {err_img:.2e} mm, "
        f"max |hit| err {err_hit:.2e} mm"
    )
    assert err_img <= HIT_TOL and err_hit <= HIT_TOL
