"""The virtual grinder (jaxbokeh.grinder): zero fields, the sinusoidal ring's analytic
slope (analytic mode and textures), texture vs analytic mode at nodes and between them,
finite-difference gradients in float64, no NaN at r = 0 / the rim, float32 textures."""

from __future__ import annotations

import math
import pathlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbokeh.grinder import (
    NM_PER_MM,
    AnalyticGrinder,
    GrinderParams,
    NormalMap,
    SinusoidalRing,
    analytic_slope,
    grid,
    grinder_surface,
    height,
    height_map,
    lookup,
    normal_map,
    normal_rgb,
    perturb,
    slopes_from_heights,
    suggested_resolution,
    transmission,
)

R = 3.0  # mm
N = 33  # texture resolution of the shared tests: one compilation per shape, reused


def _nodes():
    return grid(R, N)


def _small(**kw) -> GrinderParams:
    """A cheap grinder for tests: 12 sharp 20 nm rings (not the defaults' faint, blended
    ones: the texture tests need slopes that vary on the node spacing), a coarse noise
    lattice, a few dust particles and a filament."""
    base = dict(
        rings=12,
        ring_amplitude=20.0,
        ring_width=0.35,
        jitter_amplitude=0.03,
        noise_cells=8,
        noise_level=3.0,
        dust_density=0.2,
        fungus_density=0.05,
        dust_size=0.3,
        dust_max=6,
        filaments=1,
        filament_segments=3,
    )
    base.update(kw)
    return GrinderParams(**base)


def _points(n: int, radius: float, seed: int = 0, rmin: float = 0.0):
    """n random points over the disc rmin <= r <= radius (mm)."""
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform((rmin / radius) ** 2, 1, n)) * radius
    t = rng.uniform(0, 2 * math.pi, n)
    return jnp.asarray(r * np.cos(t)), jnp.asarray(r * np.sin(t))


def _sin_slope(a, period, phase, x, y):
    r = np.hypot(x, y)
    dhdr = a * 2 * math.pi / period * np.cos(2 * math.pi * r / period + phase)
    return dhdr * x / r / NM_PER_MM, dhdr * y / r / NM_PER_MM


def test_zero_grinder_is_flat_and_clear():
    p = _small(ring_amplitude=0.0, noise_level=0.0, dust_density=0.0, fungus_density=0.0)
    x, y = _nodes()
    sx, sy, t = analytic_slope(p, x, y, R)
    assert np.all(np.asarray(sx) == 0) and np.all(np.asarray(sy) == 0)
    assert np.all(np.asarray(t) == 1) and np.all(np.asarray(height(p, x, y, R)) == 0)
    for method in ("autodiff", "central"):
        nm = normal_map(p, R, N, method)
        assert np.all(np.asarray(nm.data[..., :2]) == 0)
        assert np.all(np.asarray(nm.data[..., 2]) == 1)
        dsx, dsy, t = perturb(nm, x, y)
        assert np.all(np.asarray(dsx) == 0) and np.all(np.asarray(t) == 1)


def test_sinusoidal_ring_analytic_slope():
    a, period, phase = 10.0, 0.5, 0.3
    field = SinusoidalRing(a, period, phase)
    x, y = _points(500, R, rmin=0.01)
    sx, sy, t = analytic_slope(field, x, y, R)
    ex, ey = _sin_slope(a, period, phase, np.asarray(x), np.asarray(y))
    np.testing.assert_allclose(sx, ex, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(sy, ey, rtol=1e-12, atol=1e-18)
    assert np.all(np.asarray(t) == 1)


@pytest.mark.parametrize("method", ["autodiff", "central"])
def test_sinusoidal_ring_texture_within_one_percent(method):
    a, period, phase = 10.0, 0.5, 0.3
    n = 1201  # 0.005 mm nodes: 100 per period
    nm = normal_map(SinusoidalRing(a, period, phase), R, n, method)
    x, y = _points(4000, R, seed=1, rmin=0.05)  # away from the cone point at r = 0
    sx, sy, _ = lookup(nm, x, y)
    ex, ey = _sin_slope(a, period, phase, np.asarray(x), np.asarray(y))
    peak = a * 2 * math.pi / period / NM_PER_MM
    err = max(np.max(np.abs(sx - ex)), np.max(np.abs(sy - ey))) / peak
    assert err <= 0.01, err


def test_texture_matches_analytic_mode_at_nodes():
    p = _small()
    nm = normal_map(p, R, N)
    x, y = _nodes()
    sx, sy, t = analytic_slope(p, x, y, R)
    ref = jnp.stack([sx, sy, t], axis=-1)
    np.testing.assert_allclose(nm.data, ref, rtol=0, atol=1e-13 * float(jnp.max(jnp.abs(ref))))
    # lookup exactly at the nodes returns the node values
    np.testing.assert_allclose(jnp.stack(lookup(nm, x, y), axis=-1), nm.data, atol=1e-18)
    # the hook in both modes
    an = AnalyticGrinder(p, R)
    np.testing.assert_allclose(jnp.stack(perturb(an, x, y), -1), ref, atol=1e-18)
    assert isinstance(grinder_surface(p, R, None), AnalyticGrinder)
    assert isinstance(grinder_surface(p, R, N), NormalMap)


@pytest.mark.slow
def test_texture_converges_to_analytic_mode():
    """Bilinear lookup between nodes: second order in the node spacing."""
    p = _small(dust_height=0.0, dust_size=0.5)
    x, y = _points(3000, R, seed=2)
    ex, ey, _ = analytic_slope(p, x, y, R)
    errs = []
    for n in (97, 193, 385):
        sx, sy, _ = lookup(normal_map(p, R, n), x, y)
        errs.append(float(jnp.max(jnp.abs(jnp.stack([sx - ex, sy - ey])))))
    scale = float(jnp.max(jnp.abs(jnp.stack([ex, ey]))))
    assert errs[-1] < 0.02 * scale
    assert errs[0] / errs[1] > 3 and errs[1] / errs[2] > 3, errs


def test_central_differences_converge():
    """The height map's central differences at the nodes: second order, on the sinusoid."""
    a, period, phase = 10.0, 0.5, 0.3
    field = SinusoidalRing(a, period, phase)
    errs = []
    for n in (151, 301, 601):
        nm = slopes_from_heights(height_map(field, R, n))
        gx, gy = (np.asarray(g) for g in grid(R, n))
        ok = np.hypot(gx, gy) > 0.2  # the cone point at r = 0 spoils a few nodes
        ex, ey = _sin_slope(a, period, phase, gx[ok], gy[ok])
        d = np.stack([np.asarray(nm.data[..., 0])[ok] - ex, np.asarray(nm.data[..., 1])[ok] - ey])
        errs.append(np.max(np.abs(d)) / (a * 2 * math.pi / period / NM_PER_MM))
    assert errs[-1] < 0.01
    assert errs[0] / errs[1] > 3.5 and errs[1] / errs[2] > 3.5, errs


def test_gradients_match_finite_differences():
    """d/dtheta of a scalar of the slope map, theta = ring amplitude, jitter amplitude,
    noise level, spacing irregularity: autodiff against central differences (float64)."""
    names = ("ring_amplitude", "jitter_amplitude", "noise_level", "spacing_irregularity")
    p = _small()
    x, y = _nodes()

    @jax.jit
    def loss(v):
        q = eqx.tree_at(lambda q: [getattr(q, k) for k in names], p, list(v))
        nm = normal_map(q, R, N)
        sx, sy, t = nm.data[..., 0], nm.data[..., 1], nm.data[..., 2]
        return jnp.mean((sx * sx + sy * sy) * t) * 1e8 + jnp.mean(sx * jnp.sin(x) - sy * y) * 1e4

    v0 = jnp.stack([getattr(p, k) for k in names])
    g = jax.grad(loss)(v0)
    for i, name in enumerate(names):
        eps = 1e-5 * max(1.0, abs(float(v0[i])))
        e = jnp.zeros_like(v0).at[i].set(eps)
        fd = (loss(v0 + e) - loss(v0 - e)) / (2 * eps)
        assert np.isfinite(g[i]) and abs(float(g[i])) > 0, name
        np.testing.assert_allclose(g[i], fd, rtol=1e-6, err_msg=name)


def test_dust_transmission_and_opacity_gradient():
    p = _small()
    x, y = _nodes()
    t = transmission(p, x, y, R)
    assert float(jnp.min(t)) < 0.5 and float(jnp.max(t)) == 1.0
    assert float(jnp.min(t)) >= 0

    def mean_t(op):
        return jnp.mean(transmission(eqx.tree_at(lambda q: q.dust_opacity, p, op), x, y, R))

    g = jax.grad(mean_t)(p.dust_opacity)
    fd = (mean_t(p.dust_opacity + 1e-6) - mean_t(p.dust_opacity - 1e-6)) / 2e-6
    assert float(g) < 0
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    img = jnp.full((8, 8), 0.5)
    q = _small(dust_image=img)
    np.testing.assert_allclose(transmission(q, x, y, R), 0.5 * t, rtol=1e-12)


EDGE_POINTS = [(0.0, 0.0), (R, 0.0), (0.0, -R), (R, R), (1.5 * R, -2 * R), (1e-9, 0.0)]


def _edge_points():
    return jnp.asarray([a for a, _ in EDGE_POINTS]), jnp.asarray([b for _, b in EDGE_POINTS])


def _assert_finite_gradients(surf, x, y):
    def total(args):
        surf, x, y = args
        return jnp.sum(jnp.stack(perturb(surf, x, y)))

    grads = eqx.filter_grad(total)((surf, x, y))
    leaves = jax.tree.leaves(eqx.filter(grads, eqx.is_inexact_array))
    assert len(leaves) > 2 and all(bool(jnp.all(jnp.isfinite(g))) for g in leaves)


@pytest.mark.slow
def test_analytic_mode_gradients_finite_at_centre_and_rim():
    """Second order: d/d(hit point, every parameter) of the analytic slope (~15 s compile);
    the default run covers d/d(parameters) at r = 0 and the rim through the textures."""
    x, y = _edge_points()
    _assert_finite_gradients(AnalyticGrinder(_small(), R), x, y)


def test_no_nan_at_centre_rim_and_beyond():
    p = _small()
    x, y = _edge_points()
    nm = normal_map(p, R, N)
    for surf in (nm, AnalyticGrinder(p, R), AnalyticGrinder(SinusoidalRing(), R)):
        assert bool(jnp.all(jnp.isfinite(jnp.stack(perturb(surf, x, y)))))
    _assert_finite_gradients(nm, x, y)  # d/d(hit point) and d/d(the texture)
    assert bool(jnp.all(jnp.isfinite(nm.data)))
    rgb = normal_rgb(nm, 1e3)
    assert float(jnp.min(rgb)) >= 0 and float(jnp.max(rgb)) <= 1


def test_float32_texture_matches_float64():
    p = _small()
    r32 = jnp.asarray(R, jnp.float32)
    nm32 = normal_map(p, r32, N)
    nm64 = normal_map(p, R, N)
    assert nm32.data.dtype == jnp.float32
    scale = float(jnp.max(jnp.abs(nm64.data[..., :2])))
    np.testing.assert_allclose(nm32.data[..., :2], nm64.data[..., :2], atol=2e-4 * scale)
    np.testing.assert_allclose(nm32.data[..., 2], nm64.data[..., 2], atol=1e-5)
    x, y = _nodes()
    x32, y32 = x.astype(jnp.float32), y.astype(jnp.float32)
    out = lookup(nm32, x32, y32)
    assert all(o.dtype == jnp.float32 and bool(jnp.all(jnp.isfinite(o))) for o in out)


def test_ring_pattern_is_concentric_rings():
    """80 resolved rings (sigma 0.35 of their spacing; the default 0.8 blends neighbours)
    over the radius: the ring height oscillates about 80 times from the centre to the rim."""
    p = GrinderParams(
        ring_width=0.35, noise_level=0.0, dust_density=0.0, fungus_density=0.0,
        jitter_amplitude=0.0,
    )  # fmt: skip
    r = jnp.linspace(0.0, 12.0, 4001)
    h = np.asarray(height(p, r, jnp.zeros_like(r), 12.0))
    peaks = np.sum((h[1:-1] > h[:-2]) & (h[1:-1] > h[2:]))
    assert 60 <= peaks <= 80, peaks


def test_defaults_are_a_clean_molded_asphere():
    """A few nm of rings, sub-nm noise, ~1.4 specks (0.003 / mm^2 over 452 mm^2) and no
    fungus on a 12 mm clear radius: the surface passes > 99.9% of the light."""
    radius, p = 12.0, GrinderParams()
    s = jnp.linspace(-radius, radius, 161)
    x, y = jnp.meshgrid(s, s)
    inside = np.asarray(x * x + y * y <= radius * radius)
    evaluate = eqx.filter_jit(lambda p: p.evaluate(x, y, radius))  # eager: 3x slower
    h, t = (np.asarray(v)[inside] for v in evaluate(p))
    clear = t > 1 - 1e-9  # away from the dust bumps: rings and noise
    assert 0.2 < np.std(h[clear]) < 2.0  # nm: rings of A = 2 nm (0.4 A at the centre)
    assert np.max(np.abs(h)) < float(p.dust_height)
    assert np.mean(t) > 0.999 and np.mean(t < 0.99) < 1e-3
    # fungus is opt-in: the filament pool contributes nothing
    _, t_bare = evaluate(GrinderParams(filaments=0))
    np.testing.assert_allclose(t, np.asarray(t_bare)[inside], rtol=1e-14)


def test_invalid_parameters():
    with pytest.raises(ValueError, match="rings"):
        GrinderParams(rings=-1)
    with pytest.raises(ValueError, match="zone_radii"):
        GrinderParams(zone_radii=(0.5, 0.7), zone_amplitudes=(1.0,), zone_widths=(0.1, 0.1))
    with pytest.raises(ValueError, match="jitter_spectrum"):
        GrinderParams(jitter_harmonics=(1, 2), jitter_spectrum=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="method"):
        normal_map(SinusoidalRing(), R, 8, "sobel")
    with pytest.raises(ValueError, match="resolution"):
        grid(R, 1)


def test_suggested_resolution():
    # the defaults: 4 nodes per noise cell (1025) beat 4 per ring sigma (801)
    assert suggested_resolution(GrinderParams()) == 1024
    assert suggested_resolution(GrinderParams(ring_width=0.35)) == 2048  # 4 per ring sigma
    assert suggested_resolution(_small()) >= 4 * 12 * 2 / 0.35
    assert suggested_resolution(SinusoidalRing()) == 1025


def test_for_surface_gives_an_independent_pattern():
    p = _small()
    x, y = _nodes()
    h0, h1 = height(p, x, y, R), height(p.for_surface(1), x, y, R)
    assert float(jnp.max(jnp.abs(h0 - h1))) > 0.1 * float(jnp.max(jnp.abs(h0)))
    np.testing.assert_array_equal(height(p.for_surface(1), x, y, R), h1)


@pytest.mark.slow  # many small eager compiles: 1-3 minutes on the loaded 2-core machine
def test_field_normal_map_looks_up_the_texture_and_differentiates_the_field():
    """`sparse_normal_map`: the lookups of `normal_map` bit for bit; derivatives (reverse
    and forward, with respect to the field's leaves, the radius and the hit point) those
    of differentiating through the whole texture, to float32 rounding (both evaluate the
    field at the same nodes)."""
    from jaxbokeh.grinder import FieldNormalMap, sparse_normal_map

    p = _small()
    x = jnp.linspace(-2.9, 2.9, 41)
    y = 0.7 * jnp.sin(3 * x) + 0.3
    w = jnp.cos(jnp.arange(3 * x.size)).reshape(3, -1)

    def loss(build):
        return lambda p, r, x, y: jnp.sum(jnp.stack(build(p, r, N).perturb(x, y)) * w)

    sparse = sparse_normal_map(p, R, N)
    assert isinstance(sparse, FieldNormalMap)
    assert isinstance(grinder_surface(p, R, N, sparse_gradient=True), FieldNormalMap)
    plain = normal_map(p, R, N)
    assert np.array_equal(np.stack(sparse.perturb(x, y)), np.stack(plain.perturb(x, y)))
    ga = eqx.filter_grad(loss(sparse_normal_map))(p, R, x, y)
    gb = eqx.filter_grad(loss(normal_map))(p, R, x, y)
    for name in ("ring_amplitude", "ring_width", "jitter_amplitude", "noise_level", "dust_size",
                 "ring_profile", "jitter_spectrum"):  # fmt: skip
        a, b = np.asarray(getattr(ga, name)), np.asarray(getattr(gb, name))
        assert np.all(np.isfinite(a)) and np.any(a != 0), name
        np.testing.assert_allclose(a, b, rtol=2e-4, atol=1e-6 * np.max(np.abs(b)), err_msg=name)
    rest = jax.grad(loss(sparse_normal_map), argnums=(1, 2, 3))(p, jnp.float32(R), x, y)
    ref = jax.grad(loss(normal_map), argnums=(1, 2, 3))(p, jnp.float32(R), x, y)
    for a, b in zip(rest, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=2e-4, atol=1e-5 * np.max(np.abs(b)))
    t = jax.tree.map(lambda a: jnp.ones_like(a) if eqx.is_inexact_array(a) else None, p)
    _, ja = eqx.filter_jvp(lambda p: loss(sparse_normal_map)(p, R, x, y), (p,), (t,))
    _, jb_ = eqx.filter_jvp(lambda p: loss(normal_map)(p, R, x, y), (p,), (t,))
    np.testing.assert_allclose(ja, jb_, rtol=2e-4)


# ---- ring spacing and zonal rings -------------------------------------------------------

ZONES = dict(zone_radii=(0.3, 0.8), zone_amplitudes=(5.0, -3.0), zone_widths=(0.05, 0.1))
ONLY_ZONES = dict(rings=0, noise_level=0.0, dust_max=0, filaments=0, **ZONES)


def test_zones_height_and_slope_closed_form():
    """h = sum_k a_k exp(-(r/R - rho_k)^2 / 2 w_k^2), dh/dr = -sum_k a_k (...) (r/R - rho_k)
    / (w_k^2 R), slope = 1e-6 dh/dr (x, y) / r; rings=0 computes no rings at all."""
    p = GrinderParams(**ONLY_ZONES)
    x, y = _points(500, R, seed=4, rmin=1e-3)
    xn, yn = np.asarray(x), np.asarray(y)
    u = np.hypot(xn, yn)[:, None] / R
    rho, a, w = (np.asarray(ZONES[k]) for k in ("zone_radii", "zone_amplitudes", "zone_widths"))
    g = a * np.exp(-((u - rho) ** 2) / (2 * w**2))
    dhdr = np.sum(-g * (u - rho) / (w**2 * R), axis=1)
    r = np.hypot(xn, yn)
    np.testing.assert_allclose(height(p, x, y, R), g.sum(axis=1), rtol=1e-13, atol=1e-13)
    sx, sy, t = analytic_slope(p, x, y, R)
    peak = np.max(np.abs(dhdr)) / NM_PER_MM
    np.testing.assert_allclose(sx, dhdr * xn / r / NM_PER_MM, rtol=0, atol=1e-12 * peak)
    np.testing.assert_allclose(sy, dhdr * yn / r / NM_PER_MM, rtol=0, atol=1e-12 * peak)
    assert np.all(np.asarray(t) == 1)
    # zones add to the rest of the field
    q = _small(**ZONES)
    np.testing.assert_allclose(height(q, x, y, R), height(_small(), x, y, R) + g.sum(axis=1),
                               rtol=0, atol=1e-11)  # fmt: skip


def test_ring_spacing_places_the_rings():
    """Regular rings (no irregularity, jitter) at spacing s: peaks of h(r) at
    r_i = R (1 - s (i + 1/2) / N); s > 1 pushes the inner rings through the centre."""
    n, s = 6, 1.3
    p = GrinderParams(rings=n, ring_spacing=s, ring_width=0.1, ring_profile=(1.0,),
                      spacing_irregularity=0.0, amplitude_irregularity=0.0,
                      jitter_amplitude=0.0, noise_level=0.0, dust_max=0, filaments=0)  # fmt: skip
    r = jnp.linspace(0.0, R, 6001)
    h = np.asarray(height(p, r, jnp.zeros_like(r), R))
    k = np.flatnonzero((h[1:-1] > h[:-2]) & (h[1:-1] > h[2:])) + 1
    expected = R * (1 - s * (np.arange(n) + 0.5) / n)
    expected = np.sort(expected[expected > 0.05])
    np.testing.assert_allclose(np.sort(np.asarray(r)[k]), expected, atol=2 * R / 6000)


def test_zone_and_spacing_gradients_match_central_differences():
    """d/dtheta of a scalar of the slope map, theta = ring_spacing and every component of
    the three zone vectors (float64, rtol 1e-6)."""
    p = _small(**ZONES)
    x, y = _nodes()
    names = ("ring_spacing", "zone_radii", "zone_amplitudes", "zone_widths")
    sizes = [int(np.size(getattr(p, k))) for k in names]

    def rebuild(v):
        parts = jnp.split(v, np.cumsum(sizes)[:-1])
        parts = [parts[0][0]] + parts[1:]
        return eqx.tree_at(lambda q: [getattr(q, k) for k in names], p, parts)

    @jax.jit
    def loss(v):
        d = normal_map(rebuild(v), R, N).data
        return jnp.mean((d[..., 0] ** 2 + d[..., 1] ** 2) * d[..., 2]) * 1e8 + jnp.mean(
            d[..., 0] * jnp.sin(x) - d[..., 1] * y) * 1e4  # fmt: skip

    v0 = jnp.concatenate([jnp.atleast_1d(getattr(p, k)) for k in names])
    g = np.asarray(jax.grad(loss)(v0))
    for i in range(v0.size):
        eps = 1e-6 * abs(float(v0[i]))
        e = jnp.zeros_like(v0).at[i].set(eps)
        fd = float(loss(v0 + e) - loss(v0 - e)) / (2 * eps)
        assert abs(g[i] * float(v0[i])) > 1e-4, i
        np.testing.assert_allclose(g[i], fd, rtol=1e-6, err_msg=str(i))


def test_zones_from_a_render_config(tmp_path):
    """grinder.params accepts the new keywords, and they reach GrinderParams."""
    from jaxbokeh.io import load_render_config

    lens = pathlib.Path(__file__).resolve().parents[1] / "configs" / "lenses"
    params = ("{zone_radii: [0.7, 0.85], zone_amplitudes: [3.0, -2.0], "
              "zone_widths: [0.02, 0.03], ring_spacing: 0.9}")  # fmt: skip
    cfg = tmp_path / "z.yaml"
    cfg.write_text(
        f"lens: {lens / 'planoconvex_hyperboloid.yaml'}\ngrinder: {{params: {params}}}\n"
    )
    read = load_render_config(cfg).grinder.params
    p = GrinderParams(**read)
    np.testing.assert_array_equal(p.zone_radii, [0.7, 0.85])
    assert float(p.ring_spacing) == 0.9 and p.zone_widths.shape == (2,)
