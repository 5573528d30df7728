"""The tracer against closed-form optics (float64)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lenses import axial_fan, make_lens, surface

import jaxbokeh as jb
from jaxbokeh.solvers import build_proxy
from jaxbokeh.trace import quadric_hit, status

N_BK7 = 1.5168


def test_sphere_hit_matches_the_quadratic():
    rng = np.random.default_rng(0)
    for radius in (30.0, -30.0, 8.0, -8.0):
        c = 1 / radius
        o = rng.uniform([-3, -3, -4], [3, 3, -1], (200, 3))
        d = rng.normal([0, 0, 1], [0.15, 0.15, 0.0], (200, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        t, found = quadric_hit(tuple(jnp.asarray(o.T)), tuple(jnp.asarray(d.T)), c, 0.0)
        # |o + t d - centre|^2 = R^2 with centre (0, 0, R): roots of t^2 + 2 b t + q = 0
        oc = o - np.array([0, 0, radius])
        b = np.sum(oc * d, 1)
        q = np.sum(oc * oc, 1) - radius**2
        roots = np.stack([-b - np.sqrt(b * b - q), -b + np.sqrt(b * b - q)], 1)
        z = o[:, 2:3] + roots * d[:, 2:3]
        near_vertex = np.abs(z) < np.abs(z - 2 * radius)  # the vertex hemisphere
        expected = np.where(near_vertex[:, 0], roots[:, 0], roots[:, 1])
        assert np.all(np.asarray(found))
        np.testing.assert_allclose(np.asarray(t), expected, rtol=0, atol=1e-12)


def test_thick_singlet_efl_matches_lensmaker():
    for r1, r2, t, n in (
        (50.0, -50.0, 5.0, N_BK7),
        (20.0, 60.0, 3.0, 1.8),
        (-40.0, -15.0, 8.0, 1.6),
    ):
        lens = make_lens([surface(r1, t, n, sd=5.0, stop=True), surface(r2, 40.0)])
        power = (n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2))
        bfl = (1 - (n - 1) * t / (n * r1)) / power
        px = jb.paraxial(lens)
        np.testing.assert_allclose(float(px.efl), 1 / power, rtol=1e-13)
        np.testing.assert_allclose(float(px.bfl), bfl, rtol=1e-13)


def test_shipped_singlet_focus_matches_lensmaker(lens_dir):
    lens = jb.load_lens(
        lens_dir / "singlet_biconvex_spherical.yaml", jnp.float64, catalog_glass=False
    )
    n, r1, r2, t = N_BK7, 50.0, -50.0, 5.0
    power = (n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2))
    np.testing.assert_allclose(float(jb.paraxial(lens).efl), 1 / power, rtol=1e-13)
    # paraxial real rays (h = 1e-3 mm) cross the axis at the stated image plane
    o, d = axial_fan(3, 1e-3)
    res = jb.trace(lens, jb.Rays(o, d))
    assert np.all(np.asarray(res.status) == 0)
    np.testing.assert_allclose(np.asarray(res.positions[:, 1]), 0.0, atol=1e-9)


def test_hyperboloid_planoconvex_is_free_of_spherical_aberration(lens_dir):
    lens = jb.load_lens(lens_dir / "planoconvex_hyperboloid.yaml", jnp.float64, catalog_glass=False)
    radius = -25.84
    assert float(lens.conic[1]) == pytest.approx(-(N_BK7**2), abs=1e-12)
    focus = abs(radius) / (N_BK7 - 1)
    assert float(lens.thickness[-1]) == pytest.approx(focus, abs=1e-12)
    # the full aperture (12 mm semi-diameter, F/2.1), as a square grid cut by the stop
    rays = jb.collimated_grid(lens, 41, 0.0, dtype=jnp.float64)
    res = jb.trace(lens, rays)
    ok = np.asarray(res.valid)
    r_in = np.hypot(*np.asarray(rays.origins[:, :2]).T)
    assert ok.sum() > 1000 and np.all(ok == (r_in <= 12.0))
    p = np.asarray(res.positions)[ok]
    rms = np.sqrt(np.mean(np.sum(p[:, :2] ** 2, 1)))
    assert rms < 1e-9
    # and the image plane lies |R| / (n - 1) behind the exit vertex
    np.testing.assert_allclose(p[:, 2], 6.0 + focus, atol=1e-12)


def test_spherical_planoconvex_shows_the_seidel_spherical_aberration():
    """Same paraxial focus with a spherical exit: third-order transverse aberration.

    Collimated light in the glass meets one sphere (c = 1/R, glass n -> air). Seidel:
    S_I = -A^2 h Delta(u/n) with A = n h c, u' = h (n - 1) c, so S_I = -n^2 (n-1) c^3 h^4
    and the transverse aberration at the paraxial image is -S_I / (2 u') = n^2 c^2 h^3 / 2
    in magnitude, toward the axis' far side (under-corrected: the ray crosses early).
    """
    n, radius = N_BK7, -25.84
    c = 1 / radius
    lens = make_lens(
        [surface(None, 6.0, n, sd=12.0, stop=True), surface(radius, abs(radius) / (n - 1), sd=12.0)]
    )
    hs = np.array([0.25, 0.5, 1.0, 2.0])
    o = jnp.asarray(np.stack([0 * hs, hs, -np.ones_like(hs)], 1))
    d = jnp.broadcast_to(jnp.asarray([0.0, 0.0, 1.0]), o.shape)
    res = jb.trace(lens, jb.Rays(o, d))
    y = np.asarray(res.positions[:, 1])
    seidel = -(n**2) * c**2 * hs**3 / 2
    rel = np.abs(y / seidel - 1)
    assert np.all(rel < 2.0 * (hs / abs(radius)) ** 2 * n**2)  # fifth order ~ (h/R)^2
    assert rel[0] < 1e-3 and np.all(np.diff(rel) > 0)  # converges as h -> 0
    # the hyperboloid removes it at every height
    hyp = make_lens(
        [
            surface(None, 6.0, n, sd=12.0, stop=True),
            surface(radius, abs(radius) / (n - 1), sd=12.0, conic=-(n**2)),
        ]
    )
    np.testing.assert_allclose(
        np.asarray(jb.trace(hyp, jb.Rays(o, d)).positions[:, 1]), 0, atol=1e-12
    )


def test_asphere_path_with_k0_and_no_terms_reproduces_the_sphere():
    base = make_lens([surface(40.0, 4.0, 1.7, sd=9.0, stop=True), surface(-25.0, 30.0, sd=9.0)])
    # force the iterative (proxy + false position) path on both spheres
    import equinox as eqx

    proxies = [build_proxy(1 / 40.0, 0.0, {}, 9.0), build_proxy(-1 / 25.0, 0.0, {}, 9.0)]
    forced = eqx.tree_at(
        lambda l: (l.aspheric, l.proxy_curvature, l.proxy_lo, l.proxy_hi),
        base,
        (
            jnp.array([True, True]),
            jnp.array([p.curvature for p in proxies]),
            jnp.array([p.lo for p in proxies]),
            jnp.array([p.hi for p in proxies]),
        ),
    )
    rays = jb.collimated_grid(base, 21, 4.0, dtype=jnp.float64)
    a, b = jb.trace(base, rays, record_path=True), jb.trace(forced, rays, record_path=True)
    ok = np.asarray(a.valid)
    assert ok.sum() > 200 and np.array_equal(ok, np.asarray(b.valid))
    np.testing.assert_allclose(np.asarray(b.path)[:, ok], np.asarray(a.path)[:, ok], atol=1e-12)
    np.testing.assert_allclose(
        np.asarray(b.directions)[ok], np.asarray(a.directions)[ok], atol=1e-13
    )


def _cross(a, b):
    return np.cross(a, b)


def test_snell_invariant_on_every_surface_of_a_patent(lens_dir):
    """n (d x N) is preserved across each refraction (tangential momentum)."""
    from jaxbokeh.surfaces import sag_and_slope

    lens = jb.load_lens(
        lens_dir / "sony_fe55_f1.8_za_US20150092100_ex1.yaml", jnp.float64, catalog_glass=False
    )
    rays = jb.collimated_grid(lens, 15, 8.0, dtype=jnp.float64)
    res = jb.trace(lens, rays, record_path=True)
    ok = np.asarray(res.valid)
    path = np.asarray(res.path)[:, ok]
    start = np.asarray(rays.origins)[ok][None]
    pts = np.concatenate([start, path, np.asarray(res.positions)[ok][None]])
    seg = np.diff(pts, axis=0)
    dirs = seg / np.linalg.norm(seg, axis=-1, keepdims=True)  # directions between hits
    n = np.concatenate([[1.0], np.asarray(lens.nd)])
    vz = np.asarray(lens.vertices)
    for i in range(lens.num_surfaces):
        x, y = path[i, :, 0], path[i, :, 1]
        r2 = jnp.asarray(x * x + y * y)
        _, g = sag_and_slope(r2, lens.curvature[i], lens.conic[i], lens.even[i], lens.odd[i])
        g = np.asarray(g)
        nrm = np.stack([-g * x, -g * y, np.ones_like(x)], -1)
        nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
        before = n[i] * _cross(dirs[i], nrm)
        after = n[i + 1] * _cross(dirs[i + 1], nrm)
        # thin air gaps make the chord direction ill-conditioned only for zero-length hops
        np.testing.assert_allclose(after, before, atol=1e-9)
        assert np.all(np.abs(path[i, :, 2] - vz[i]) < 20)


def test_plane_parallel_plates_preserve_direction_and_shift_as_predicted():
    n, t = 1.7, 10.0
    lens = make_lens([surface(None, t, n, sd=30.0, stop=True), surface(None, 5.0, sd=30.0)])
    th = np.deg2rad(np.array([5.0, 20.0, 40.0]))
    d = np.stack([0 * th, np.sin(th), np.cos(th)], 1)
    o = np.stack([0 * th, 0 * th, -np.ones_like(th)], 1)
    res = jb.trace(lens, jb.Rays(jnp.asarray(o), jnp.asarray(d)))
    np.testing.assert_allclose(np.asarray(res.directions), d, atol=1e-14)
    th2 = np.arcsin(np.sin(th) / n)
    expected_y = np.tan(th) * (1 + 5.0) + t * np.tan(th2)
    np.testing.assert_allclose(np.asarray(res.positions[:, 1]), expected_y, atol=1e-12)


def test_statuses_vignetting_and_total_internal_reflection():
    n, radius = 1.8, -5.0  # glass -> air through a steep sphere: TIR beyond h = |R| / n
    lens = make_lens([surface(None, 4.5, n, sd=4.9, stop=True), surface(radius, 10.0, sd=4.9)])
    hs = np.array([0.0, 1.0, 2.7, 2.85, 4.0, 6.0])
    o = np.stack([0 * hs, hs, -np.ones_like(hs)], 1)
    d = np.broadcast_to([0.0, 0.0, 1.0], o.shape)
    res = jb.trace(lens, jb.Rays(jnp.asarray(o), jnp.asarray(d)))
    expected = [status.OK, status.OK, status.OK, status.TIR, status.TIR, status.VIGNETTED]
    assert np.asarray(res.status).tolist() == expected
    assert np.asarray(res.surface).tolist() == [-1, -1, -1, 1, 1, 0]
    assert np.all(np.isfinite(np.asarray(res.positions)))
    assert np.all(np.isfinite(np.asarray(res.directions)))


def test_missed_and_not_bracketed_are_statuses_not_nans():
    import equinox as eqx

    lens = make_lens([surface(10.0, 7.0, 1.5, sd=9.0, stop=True), surface(None, 5.0, sd=20.0)])
    o = np.array([[0.0, 0.0, -1.0], [0.0, 11.0, -1.0], [0.0, 0.0, -1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])  # last one goes away
    res = jb.trace(lens, jb.Rays(jnp.asarray(o), jnp.asarray(d)))
    assert np.asarray(res.status).tolist() == [status.OK, status.MISSED, status.MISSED]
    assert np.all(np.isfinite(np.asarray(res.positions)))
    # an asphere edited after its proxies were built: rays outside the stale bracket
    asph = make_lens(
        [
            surface(30.0, 4.0, 1.5, sd=8.0, aspheric={4: 1e-5}, stop=True),
            surface(None, 5.0, sd=20.0),
        ]
    )
    stale = eqx.tree_at(lambda l: l.even, asph, asph.even * 40)
    rays = jb.collimated_grid(asph, 11, 0.0, dtype=jnp.float64)
    res = jb.trace(stale, rays)
    st_ = np.asarray(res.status)
    assert np.any(st_ == status.NOT_BRACKETED) and np.any(st_ == status.OK)
    assert np.all(np.isfinite(np.asarray(res.positions)))
    # rebuilding the proxies from the edited numbers brackets every ray again
    fresh = jb.rebuild_proxies(stale)
    st_ = np.asarray(jb.trace(fresh, rays).status)
    assert not np.any(st_ == status.NOT_BRACKETED) and np.sum(st_ == status.OK) > 50


def test_ndvd_model_matches_nd_abbe_number_and_the_normal_line():
    from jaxbokeh.glass import (
        C_LINE_NM,
        D_LINE_NM,
        F_LINE_NM,
        G_LINE_NM,
        NORMAL_LINE,
        ndvd_index,
    )  # fmt: skip

    nd, vd = jnp.float64(1.7), jnp.float64(35.0)
    ng, nF, nd_, nC = (
        ndvd_index(nd, vd, jnp.float64(w)) for w in (G_LINE_NM, F_LINE_NM, D_LINE_NM, C_LINE_NM)
    )
    assert float(nd_) == pytest.approx(1.7, abs=1e-15)
    assert float((nd_ - 1) / (nF - nC)) == pytest.approx(35.0, rel=1e-12)
    pgf = NORMAL_LINE[0] + NORMAL_LINE[1] * 35.0
    assert float((ng - nF) / (nF - nC)) == pytest.approx(pgf, rel=1e-10)
    # normal dispersion: the index falls with wavelength
    assert float(ng) > float(nF) > float(nd_) > float(nC)
    # V_d = inf is non-dispersive, with finite gradients
    flat = [float(ndvd_index(1.6, jnp.inf, jnp.float64(w))) for w in (400.0, 587.5618, 700.0)]
    assert flat == [1.6, 1.6, 1.6]
    g = jax.grad(ndvd_index, (0, 1, 2))(jnp.float64(1.6), jnp.float64(jnp.inf), jnp.float64(500.0))
    assert [float(x) for x in g] == [1.0, 0.0, 0.0]
