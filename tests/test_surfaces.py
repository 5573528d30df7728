"""Contract tests over every surface kind, and property-based invariants of the hit."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lenses import make_lens, surface
from hypothesis import given, strategies as st

import jaxbokeh as jb
from jaxbokeh.surfaces import (
    coefficient_arrays,
    powers_from_arrays,
    sag,
    sag_and_slope,
    sag_parts_numpy,
    sag_slope_numpy,
    surface_normal,
)
from jaxbokeh.trace import status

KINDS = {  # (c, k, even r^2.., odd r^1..), semi-diameter
    "plane": ((0.0, 0.0, [], []), 10.0),
    "sphere convex": ((1 / 30.0, 0.0, [], []), 10.0),
    "sphere concave": ((-1 / 12.0, 0.0, [], []), 10.0),
    "paraboloid": ((1 / 20.0, -1.0, [], []), 10.0),
    "hyperboloid": ((-1 / 25.84, -2.3007, [], []), 10.0),
    "oblate ellipsoid": ((1 / 40.0, 1.5, [], []), 10.0),
    "even asphere": ((1 / 8.946, 0.02, [0.0, 1.10721e-05, 1.837e-07], []), 5.58),
    "asphere with r^2": ((1 / 50.0, -0.5, [2e-3, -1e-5, 3e-8], []), 8.0),
    "odd asphere": ((1 / 60.0, 0.0, [0.0, 1e-4], [0.0, 2e-5, -1e-7]), 8.0),
}


def _args(kind):
    (c, k, even, odd), sd = KINDS[kind]
    f = jnp.float64
    return f(c), f(k), jnp.asarray(even, f).reshape(-1), jnp.asarray(odd, f).reshape(-1), sd


def _sag_xy(x, y, c, k, even, odd):
    return sag(x * x + y * y, c, k, even, odd)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_surface_contract(kind):
    c, k, even, odd, sd = _args(kind)
    assert float(sag(jnp.float64(0.0), c, k, even, odd)) == 0.0
    rng = np.random.default_rng(3)
    r = rng.uniform(0, sd, 64)
    phi = rng.uniform(0, 2 * np.pi, 64)
    x, y = jnp.asarray(r * np.cos(phi)), jnp.asarray(r * np.sin(phi))
    _, g = sag_and_slope(x * x + y * y, c, k, even, odd)
    n = surface_normal(x, y, g)
    np.testing.assert_allclose(np.asarray(n[0] ** 2 + n[1] ** 2 + n[2] ** 2), 1.0, atol=1e-14)
    gx = jax.vmap(jax.grad(_sag_xy, argnums=0), (0, 0, None, None, None, None))(
        x, y, c, k, even, odd
    )
    gy = jax.vmap(jax.grad(_sag_xy, argnums=1), (0, 0, None, None, None, None))(
        x, y, c, k, even, odd
    )
    expected = np.stack([-gx, -gy, np.ones_like(gx)]) / np.sqrt(1 + gx**2 + gy**2)
    np.testing.assert_allclose(np.stack([np.asarray(v) for v in n]), expected, atol=1e-12)
    # the JAX sag and slope agree with the float64 NumPy ones used offline (proxies,
    # tuning, the reference oracle), and the coefficient rows survive the round trip
    coeffs = powers_from_arrays(np.asarray(even), np.asarray(odd))
    ev, od = coefficient_arrays([coeffs])
    np.testing.assert_array_equal(ev[0], np.trim_zeros(np.asarray(even), "b"))
    np.testing.assert_array_equal(od[0], np.trim_zeros(np.asarray(odd), "b"))
    z_jax, g_jax = sag_and_slope(jnp.asarray(r * r), c, k, even, odd)
    z_np, g_np = sag_slope_numpy(float(c), float(k), coeffs, r)
    np.testing.assert_allclose(np.asarray(z_jax), z_np, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(np.asarray(g_jax), g_np, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(sag_parts_numpy(float(c), float(k), coeffs, r), z_np)


def test_numpy_sag_beyond_the_conic_domain():
    c, k = 0.5, 0.0  # a sphere of radius 2: r = 3 lies beyond it
    z, g = sag_slope_numpy(c, k, {4: 1e-3}, np.array([0.0, 1.0, 3.0]))
    assert z[0] == 0.0 and np.isfinite(g[:2]).all()
    assert z[2] == pytest.approx(c * 9 + 1e-3 * 81)  # the rim value: root clamped at 0
    zn, gn = sag_slope_numpy(c, k, {4: 1e-3}, np.array([1.0, 3.0]), beyond="nan")
    assert zn[0] == z[1] and np.isnan(zn[1]) and np.isnan(gn[1])
    with pytest.raises(ValueError, match="beyond must be one of"):
        sag_slope_numpy(c, k, {}, 1.0, beyond="clip")


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_sag_gradient_finite_at_the_vertex_and_the_domain_edge(kind):
    c, k, even, odd, sd = _args(kind)
    no_odd = odd[:0]
    grad = jax.grad(lambda r2, c, k: sag(r2, c, k, even, no_odd), argnums=(0, 1, 2))
    for r2 in (0.0, sd * sd):
        assert all(np.isfinite(float(v)) for v in grad(jnp.float64(r2), c, k))
    if float((1 + k) * c * c) > 0:  # exactly at and beyond the conic's domain edge
        edge = 1 / float((1 + k) * c * c)
        for r2 in (edge, 1.5 * edge):
            vals = grad(jnp.float64(r2), c, k)
            assert all(np.isfinite(float(v)) for v in vals)


# property-based: random valid surfaces and rays

surfaces = st.tuples(
    st.floats(-0.08, 0.08),  # c (1/mm)
    st.floats(-3.0, 2.0),  # k
    st.floats(-2e-4, 2e-4),  # A4
    st.floats(-2e-6, 2e-6),  # A6
)


def _valid(c, k, a4, a6, sd):
    r = np.linspace(0, sd * 1.02, 200)
    if (1 + k) * c * c * (sd * 1.02) ** 2 >= 0.95:
        return False
    z = sag_parts_numpy(c, k, {4: a4, 6: a6}, r)
    return np.all(np.isfinite(z)) and np.max(np.abs(z)) < 4.0


@given(surfaces, st.floats(0.0, 1.0), st.floats(-0.3, 0.3))
def test_random_asphere_hits_lie_on_the_surface_and_obey_snell(params, frac, slope):
    c, k, a4, a6 = params
    c = 0.0 if abs(c) < 1e-9 else c
    sd = 6.0
    if not _valid(c, k, a4, a6, sd):
        return
    radius = None if c == 0 else 1 / c
    lens = make_lens(
        [
            surface(radius, 5.0, 1.6, sd=sd, conic=k, aspheric={4: a4, 6: a6}, stop=True),
            surface(None, 10.0, sd=40.0),
        ],
        name="random",
    )
    h = frac * sd * 0.98
    o = jnp.asarray([[0.0, h, -5.0]])
    dvec = np.array([0.0, slope * 0.05, 1.0])
    d = jnp.asarray(dvec / np.linalg.norm(dvec))[None]
    res = jb.trace(lens, jb.Rays(o, d), record_path=True)
    st_ = int(res.status[0])
    if st_ == status.VIGNETTED:
        return
    assert st_ == status.OK
    p = np.asarray(res.path[0, 0])
    z_surf = sag_parts_numpy(c, k, {4: a4, 6: a6}, np.hypot(p[0], p[1]))
    assert abs(p[2] - z_surf) < 1e-10
    # Snell: n (d x N) conserved
    _, g = sag_and_slope(
        jnp.float64(p[0] ** 2 + p[1] ** 2),
        lens.curvature[0],
        lens.conic[0],
        lens.even[0],
        lens.odd[0],
    )
    nrm = np.array(surface_normal(jnp.float64(p[0]), jnp.float64(p[1]), g))
    d_in = np.asarray(d[0])
    d_out = (np.asarray(res.path[1, 0]) - p) / np.linalg.norm(np.asarray(res.path[1, 0]) - p)
    np.testing.assert_allclose(1.6 * np.cross(d_out, nrm), np.cross(d_in, nrm), atol=1e-10)
