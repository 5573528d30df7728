"""Focusing: paraxial image planes against Gaussian optics, best RMS focus by real rays
against a hyperboloid that has no spherical aberration and against a brute-force scan of
image planes (float64)."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import LENS_DIR

import jaxbokeh as jb


def _load(name):
    return jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.float64)


def _glass_index(lens):
    """The d-line index of the lens's one glass (N-BK7, n_d = 1.5168 to 1e-7)."""
    n = np.asarray(lens.indices(jb.lens.D_LINE_NM))
    glass = n[n > 1]
    assert glass.size == 1 and abs(glass[0] - 1.5168) < 1e-6
    return float(glass[0])


def _rms(res):
    """RMS spot radius about the centroid of the rays with status 0 (NumPy)."""
    ok = np.asarray(res.status) == 0
    xy = np.asarray(res.positions)[ok, :2]
    return np.sqrt(np.mean(np.sum((xy - xy.mean(0)) ** 2, 1)))


def test_hyperboloid_best_rms_focus_is_the_paraxial_focus():
    lens = _load("planoconvex_hyperboloid")
    n = _glass_index(lens)
    # the data sheet's k = -1.5168^2; the catalog index differs by 3e-8: use k = -n^2 exactly
    assert not bool(lens.aspheric[1])  # a pure conic: closed-form hits, no proxies to rebuild
    lens = eqx.tree_at(lambda l: l.conic, lens, lens.conic.at[1].set(-(n**2)))
    focal = 25.84 / (n - 1)  # |R| / (n - 1) behind the exit vertex
    best = jb.best_focus(lens, n=41)
    assert int(best.rays) > 1000
    np.testing.assert_allclose(float(best.paraxial_image_distance), focal, rtol=1e-14)
    assert abs(float(best.image_distance) - focal) < 1e-9
    assert float(best.rms) < 1e-9
    focused = jb.focus(lens.with_image_distance(10.0), method="rms", n=41)
    assert abs(float(focused.thickness[-1]) - focal) < 1e-9
    assert _rms(jb.trace(focused, jb.pupil_rays(focused, 41))) < 1e-9


def _marginal_focus(lens, height, object_distance=math.inf):
    """Last vertex to where one real ray from the axial object point crosses the axis."""
    z_ep = float(jb.paraxial(lens).entrance_pupil_z)
    if math.isinf(object_distance):
        o, d = np.array([0.0, height, -1.0]), np.array([0.0, 0.0, 1.0])
    else:
        o = np.array([0.0, 0.0, -object_distance])
        d = np.array([0.0, height, z_ep]) - o
    res = jb.trace(lens, jb.Rays(o[None], d[None]))
    assert int(res.status[0]) == 0
    y, (dy, dz) = float(res.positions[0, 1]), np.asarray(res.directions[0, 1:])
    return float(lens.thickness[-1]) - y / (dy / dz)


@pytest.mark.parametrize(
    ("object_distance", "field_deg"), [(math.inf, 0.0), (math.inf, 3.0), (400.0, 0.0)]
)
def test_spherical_singlet_best_focus_beats_a_brute_force_scan(object_distance, field_deg):
    lens = _load("singlet_biconvex_spherical")
    kw = dict(field_deg=field_deg, n=33)
    best = jb.best_focus(lens, object_distance, **kw)
    paraxial = float(best.paraxial_image_distance)
    d_best, rms_best = float(best.image_distance), float(best.rms)
    if field_deg == 0:
        # under-corrected spherical aberration: the rim focuses closest to the lens
        marginal = _marginal_focus(lens, 0.999 * 5.0, object_distance)  # stop radius 5 mm
        assert marginal < d_best < paraxial
    rays = jb.pupil_rays(lens, 33, object_distance, field_deg)
    scan = np.linspace(d_best - 0.5, d_best + 0.5, 201)
    rms = np.array([_rms(jb.trace(lens.with_image_distance(d), rays)) for d in scan])
    i = int(np.argmin(rms))
    assert 0 < i < len(scan) - 1  # an interior minimum of the scan
    assert abs(scan[i] - d_best) <= scan[1] - scan[0]
    assert np.all(rms >= rms_best * (1 - 1e-12))
    # the closed form is the traced RMS, at best focus and off it
    at_best = jb.focus(lens, object_distance, method="rms", **kw)
    np.testing.assert_allclose(_rms(jb.trace(at_best, rays)), rms_best, rtol=1e-10)
    np.testing.assert_allclose(rms, [float(best.rms_at(d - d_best)) for d in scan], rtol=1e-9)


def test_finite_object_paraxial_focus_satisfies_the_gaussian_formula():
    lens = _load("singlet_biconvex_spherical")  # stop at z = 0, lens vertex at z = 2 mm
    r1, r2, t, n, z1 = 50.0, -50.0, 5.0, _glass_index(lens), 2.0
    f = 1 / ((n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2)))
    z_h = z1 - f * (n - 1) * t / (n * r2)
    z_h2 = z1 + t - f * (n - 1) * t / (n * r1)
    for distance in (150.0, 400.0, 2000.0):
        s = -distance - z_h
        s2 = 1 / (1 / f + 1 / s)  # 1/s' - 1/s = 1/f
        focused = jb.focus(lens, distance)
        np.testing.assert_allclose(float(focused.thickness[-1]), z_h2 + s2 - z1 - t, rtol=1e-12)
        # and paraxial real rays from the object point meet on the axis there
        o = np.array([[0.0, 0.0, -distance]] * 2)
        d = np.array([[0.0, 1e-7, 1.0], [1e-7, 0.0, 1.0]])
        res = jb.trace(focused, jb.Rays(o, d))
        np.testing.assert_allclose(np.asarray(res.positions[:, :2]), 0.0, atol=1e-13)
    np.testing.assert_allclose(float(jb.focus(lens).thickness[-1]), z_h2 + f - z1 - t, rtol=1e-13)


def test_defocus_moves_the_plane_from_focus():
    lens = _load("singlet_biconvex_spherical")
    best = jb.best_focus(lens, n=17)
    for delta in (-0.4, 0.25):
        rms_lens = jb.focus(lens, method="rms", defocus=delta, n=17)
        np.testing.assert_allclose(
            float(rms_lens.thickness[-1]), float(best.image_distance) + delta, rtol=1e-14
        )
        par = jb.focus(lens, defocus=delta)
        np.testing.assert_allclose(
            float(par.thickness[-1]), float(jb.paraxial(lens).bfl) + delta, rtol=1e-14
        )
    with pytest.raises(ValueError, match="method must be 'paraxial' or 'rms'"):
        jb.focus(lens, method="best")


def test_point_source_grid_starts_at_the_object_point():
    lens = _load("singlet_biconvex_spherical")
    px = jb.paraxial(lens)
    rays = jb.pupil_rays(lens, 9, 250.0, field_deg=5.0)
    y0 = (250.0 + float(px.entrance_pupil_z)) * np.tan(np.deg2rad(5.0))
    np.testing.assert_allclose(np.asarray(rays.origins), [[0.0, y0, -250.0]] * 81, atol=1e-13)
    # aimed at the entrance-pupil plane over 1.1 EPD; the centre ray at the pupil centre
    d = np.asarray(rays.directions)
    hit = np.asarray(rays.origins) + d * ((float(px.entrance_pupil_z) + 250.0) / d[:, 2:])
    np.testing.assert_allclose(hit[40], [0.0, 0.0, float(px.entrance_pupil_z)], atol=1e-12)
    np.testing.assert_allclose(np.ptp(hit[:, :2], 0), [1.1 * float(px.epd)] * 2, rtol=1e-13)
