"""The root finders on the stress set (configs/stress/, `jaxbokeh.study`): the float64
reference against closed forms, the default solver's safety (no NaN, no wrong OK), the
phone lenses at large field, and Newton from the vertex plane failing where it is
expected to."""

from __future__ import annotations

import pathlib

import jax.numpy as jnp
import numpy as np
import pytest
import yaml

import jaxbokeh as jb
import jaxbokeh.study as st
from jaxbokeh.solvers.reference import HIT, MISS, OUTSIDE, crossings, first_hit
from jaxbokeh.trace import DEFAULT_SOLVER, quadric_hit

ROOT = pathlib.Path(__file__).resolve().parent.parent
STRESS = ROOT / "configs" / "stress"


@pytest.fixture(scope="module")
def small():
    """The stress set with fewer rays per family (same surfaces and generators)."""
    cfg = yaml.safe_load((STRESS / "stress_set.yaml").read_text())
    assert set(cfg) == set(st.STRESS_SET_KEYS)
    for fam in cfg["families"].values():
        fam["rays"] = min(fam["rays"], 48)
        if "candidates" in fam:
            fam["candidates"] = 3000
    lenses = {n: jb.load_prescription(STRESS / f"{n}.yaml") for n in cfg["lenses"]}
    surfaces = st.stress_surfaces(cfg, lenses)
    return cfg, surfaces, st.stress_set(cfg, surfaces)


# ------------------------------------------------------------------ the reference


@pytest.mark.parametrize(
    "c, k", [(0.2, 0.0), (-0.3, 0.0), (0.25, -1.0), (0.4, -3.0), (0.3, 2.0), (-0.5, -0.5)]
)
def test_reference_equals_closed_form_quadric(c, k):
    rng = np.random.default_rng(3)
    rdom = np.inf if (1 + k) <= 0 else 1 / (abs(c) * np.sqrt(1 + k))
    sd = 0.9 * min(5.0, rdom)
    n = 300
    o = np.stack([rng.uniform(-sd, sd, n), rng.uniform(-sd, sd, n), np.full(n, -3.0)], 1)
    d = np.stack([rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), np.ones(n)], 1)
    ref = first_hit(o, d, c, k, None, sd)
    t, found = quadric_hit(tuple(jnp.asarray(o.T)), tuple(jnp.asarray(d.T)), c, k)
    t, found = np.asarray(t), np.asarray(found)
    assert ref.hit.sum() > 100
    assert found[ref.hit].all()
    dn = np.linalg.norm(d, axis=1)
    np.testing.assert_array_less(np.abs(t - ref.t)[ref.hit] * dn[ref.hit], 1e-12)
    r_closed = np.hypot(*(o + t[:, None] * d)[:, :2].T)
    inside = found & (r_closed < 0.999 * sd)
    assert (ref.code[inside] == HIT).all()


def test_reference_takes_the_first_of_several_roots():
    # W-shaped profile; a meridional ray skimming it crosses it three times
    coeffs = {4: -0.05, 6: 0.009}
    o = np.array([[0.0, -3.0, 0.02]])
    d = np.array([[0.0, 1.0, 0.001]])
    assert crossings(o, d, 0.05, 0.0, coeffs, 2.4)[0] >= 2
    ref = first_hit(o, d, 0.05, 0.0, coeffs, 2.4)
    ts = np.linspace(0, ref.t[0], 20001)[:-1]
    p = o + ts[:, None] * d
    r = np.hypot(p[:, 0], p[:, 1])
    sag = 0.05 * r**2 / (1 + np.sqrt(1 - 0.0025 * r**2)) - 0.05 * r**4 + 0.009 * r**6
    inside = r <= 2.4 * 1.02
    f = p[inside, 2] - sag[inside]
    assert np.all(np.sign(f) == np.sign(f[0]))
    r = ref.r[0]
    z = 0.05 * r**2 / (1 + np.sqrt(1 - 0.0025 * r**2)) - 0.05 * r**4 + 0.009 * r**6
    assert abs(ref.point[0, 2] - z) < 1e-13


def test_reference_miss_and_outside():
    o = np.array([[5.0, 0.0, -1.0], [0.0, 1.0, -1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    ref = first_hit(o, d, 0.1, 0.0, None, 0.99)
    assert list(ref.code) == [MISS, OUTSIDE]


# ------------------------------------------------------------------ the phone lenses


@pytest.mark.parametrize("stem, efl, fno", [("phone4_f1.9", 4.0, 1.9), ("phone5_f1.8", 4.3, 1.8)])
def test_phone_lenses_load_and_focus(stem, efl, fno):
    lens = jb.load_lens(STRESS / f"{stem}.yaml", jnp.float64)
    px = jb.paraxial(lens)
    assert abs(float(px.efl) - efl) < 0.05
    assert abs(float(px.fno) - fno) < 0.05
    bf = jb.best_focus(lens, n=24)
    assert abs(float(bf.image_distance) - float(px.image_distance)) < 0.02
    assert float(bf.rms) < 0.02


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["phone4_f1.9", "phone5_f1.8"])
def test_phone_lenses_large_field_beyond_rim_float32_vs_float64(stem):
    results = {}
    for dt in (jnp.float32, jnp.float64):
        lens = jb.load_lens(STRESS / f"{stem}.yaml", dt)
        rays = [jb.collimated_grid(lens, 16, f, fill=1.3) for f in (0.0, 38.0, 45.0)]
        res = [jb.trace(lens, r) for r in rays]
        pos = np.concatenate([np.asarray(r.positions, np.float64) for r in res])
        drc = np.concatenate([np.asarray(r.directions, np.float64) for r in res])
        ok = np.concatenate([np.asarray(r.valid) for r in res])
        assert np.isfinite(pos).all() and np.isfinite(drc).all()
        results[dt] = pos, ok
    (p32, ok32), (p64, ok64) = results[jnp.float32], results[jnp.float64]
    both = ok32 & ok64
    assert both.sum() > 100
    assert np.abs(p32[both] - p64[both]).max() < 1e-4


# ------------------------------------------------------------------ the solvers


@pytest.mark.slow
@pytest.mark.parametrize("dtype", [np.float32, np.float64], ids=["float32", "float64"])
def test_default_solver_no_nan_on_the_stress_set(small, dtype):
    """No NaN in values or gradients and no divergence, on every ray of the stress set."""
    cfg, surfaces, cases = small
    res = st.run_local(cases, surfaces, DEFAULT_SOLVER[jnp.dtype(dtype)], "sphere", np.dtype(dtype))
    ref_t, ref_code = st.references(cases, surfaces, np.dtype(dtype))
    lab = st.classify(res, ref_t, ref_code, np.dtype(dtype), cfg["wrong_root_mm"], 1e3)
    counts = {c: int(lab[c].sum()) for c in st.STRESS_COUNTS}
    assert counts["nan"] == 0 and counts["grad_nan"] == 0 and counts["diverged"] == 0, counts


@pytest.mark.slow
@pytest.mark.parametrize("dtype", [np.float32, np.float64], ids=["float32", "float64"])
def test_default_solver_ok_rays_within_tolerance(small, dtype):
    """Every ray the default reports OK is within tolerance of the reference first hit.

    Before the first-crossing certificate, float64 returned a ray crossing the wavy surface
    three times on its third root with status OK; the float32 tolerance includes the floor
    of evaluating the sag in float32 (phone-lens rims cancel terms of ~30 mm)."""
    cfg, surfaces, cases = small
    solver = DEFAULT_SOLVER[jnp.dtype(dtype)]
    res = st.run_local(cases, surfaces, solver, "sphere", np.dtype(dtype))
    ref_t, ref_code = st.references(cases, surfaces, np.dtype(dtype))
    lab = st.classify(res, ref_t, ref_code, np.dtype(dtype), cfg["wrong_root_mm"], 1e3)
    counts = {c: int(lab[c].sum()) for c in st.STRESS_COUNTS}
    assert counts["wrong_root"] == 0 and counts["outside_tol"] == 0, counts


@pytest.mark.slow
def test_newton_from_the_vertex_fails_on_the_stress_set(small):
    """Newton from the vertex plane (no bracket) returns wrong roots with status OK."""
    cfg, surfaces, cases = small
    pick = [c for c in cases if c["family"] in ("grazing", "double_crossing", "large_field")]
    res = st.run_local(pick, surfaces, jb.Newton(8, start="vertex"), "sphere", np.dtype(np.float64))
    ref_t, ref_code = st.references(pick, surfaces, np.dtype(np.float64))
    lab = st.classify(res, ref_t, ref_code, np.dtype(np.float64), cfg["wrong_root_mm"], 1e3)
    assert int(lab["wrong_root"].sum()) + int(lab["diverged"].sum()) >= 1
