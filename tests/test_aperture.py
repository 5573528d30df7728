"""Stop apertures (jaxbokeh.render._aperture): areas against closed forms, exact signed
distances, rotation, textures against the circle, finite gradients with soft edges."""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from jaxbokeh._arrays import cast_floating
from jaxbokeh.render._aperture import (
    CircularAperture,
    PolygonAperture,
    TextureAperture,
    edge_ramp,
)

R = 2.5  # mm
DTYPES = [jnp.float32, jnp.float64]


def _jitter_grid(n: int, half: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """One random point in each cell of an n x n grid over [-half, half]^2 (stratified
    sampling: no bias from edges that line up with the grid); returns x, y, cell area."""
    rng = np.random.default_rng(seed)
    cell = 2 * half / n
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = -half + (j + rng.random((n, n))) * cell
    y = -half + (i + rng.random((n, n))) * cell
    return x, y, cell * cell


@eqx.filter_jit
def _area(ap, x, y, da):
    return jnp.sum(ap.transmission(x, y)) * da


# one compilation per aperture structure and dtype (eager op-by-op dispatch is slow)
_sd = eqx.filter_jit(lambda ap, x, y: ap.signed_distance(x, y))
_transmission = eqx.filter_jit(lambda ap, x, y: ap.transmission(x, y))
_inside = eqx.filter_jit(lambda ap, x, y: ap.inside(x, y))
_closed_area = eqx.filter_jit(lambda ap: ap.area())


def _sampled_area(ap, dtype, n=1024, half=1.05 * R):
    x, y, da = _jitter_grid(n, half)
    return float(_area(ap, jnp.asarray(x, dtype), jnp.asarray(y, dtype), da))


def _ngon_area(n, r):
    return n / 2 * r * r * math.sin(2 * math.pi / n)


@pytest.mark.parametrize("dtype", DTYPES)
def test_circle_area(dtype):
    area = _sampled_area(CircularAperture(R), dtype)
    assert area == pytest.approx(math.pi * R * R, rel=1e-3)


@pytest.mark.parametrize(
    ("blades", "dtype"),
    [(3, jnp.float64), (5, jnp.float64), (6, jnp.float32), (6, jnp.float64), (9, jnp.float32)],
)
def test_straight_blades_area(blades, dtype):
    ap = PolygonAperture(R, blades, rotation_deg=0.0)
    assert float(_closed_area(ap)) == pytest.approx(_ngon_area(blades, R), rel=1e-12)
    assert _sampled_area(ap, dtype) == pytest.approx(_ngon_area(blades, R), rel=1e-3)


@pytest.mark.parametrize("blades", [3, 6, 9])
def test_curved_blades_area(blades):
    curv = [0.25, 0.5, 0.75, 1.0]
    for c in curv:
        ap = PolygonAperture(R, blades, rotation_deg=11.0, blade_curvature=c)
        assert _sampled_area(ap, jnp.float64) == pytest.approx(float(_closed_area(ap)), rel=1e-3)
    # closed form: monotone from the n-gon (0) to the circle (1)
    cs = np.linspace(0, 1, 201)
    areas = np.array([float(_closed_area(PolygonAperture(R, blades, 0.0, c))) for c in cs])
    assert areas[0] == pytest.approx(_ngon_area(blades, R), rel=1e-12)
    assert areas[-1] == pytest.approx(math.pi * R * R, rel=1e-12)
    assert np.all(np.diff(areas) > 0)


@pytest.mark.parametrize("blades", [3, 7])
def test_full_curvature_is_the_circle(blades):
    x, y, _ = _jitter_grid(64, 1.5 * R, seed=3)
    iris = PolygonAperture(R, blades, rotation_deg=17.0, blade_curvature=1.0)
    d_iris = _sd(iris, x, y)
    d_circle = _sd(CircularAperture(R), x, y)
    np.testing.assert_allclose(d_iris, d_circle, rtol=0, atol=1e-12 * R)


def _boundary_points(ap: PolygonAperture, per_edge=4000) -> np.ndarray:
    """Dense points on the iris outline, from the arcs' own geometry (float64 numpy)."""
    n, r, c = ap.blades, float(ap.radius), float(ap.blade_curvature)
    half = math.pi / n
    h, a = r * math.sin(half), r * math.cos(half)
    s = c * (r - a)
    v = np.linspace(-h, h, per_edge)
    if s == 0:
        u = np.full_like(v, a)
    else:
        rho = (h * h + s * s) / (2 * s)
        u = (a + s - rho) + np.sqrt(rho * rho - v * v)
    pts = []
    for j in range(n):
        t = math.radians(float(ap.rotation_deg)) + (2 * j + 1) * half
        pts.append(np.stack([u * math.cos(t) - v * math.sin(t), u * math.sin(t) + v * math.cos(t)]))
    return np.concatenate(pts, axis=1).T


@pytest.mark.parametrize(("blades", "curvature"), [(3, 0.0), (5, 0.4), (6, 0.9), (8, 1.0)])
def test_signed_distance_is_exact(blades, curvature):
    ap = PolygonAperture(R, blades, rotation_deg=23.0, blade_curvature=curvature)
    rng = np.random.default_rng(1)
    p = rng.uniform(-1.6 * R, 1.6 * R, (300, 2))
    d = np.asarray(_sd(ap, p[:, 0], p[:, 1]))
    edge = _boundary_points(ap)
    brute = np.min(np.linalg.norm(p[:, None, :] - edge[None], axis=-1), axis=1)
    np.testing.assert_allclose(np.abs(d), brute, atol=2e-5 * R)
    assert np.any(d < 0) and np.any(d > 0)


def test_rotation_rotates():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-1.2 * R, 1.2 * R, (2, 4000))
    base = PolygonAperture(R, 5, rotation_deg=0.0, blade_curvature=0.3)
    rot = 31.0
    turned = PolygonAperture(R, 5, rotation_deg=rot, blade_curvature=0.3)
    t = math.radians(rot)
    xb, yb = x * math.cos(t) + y * math.sin(t), -x * math.sin(t) + y * math.cos(t)
    np.testing.assert_allclose(_sd(turned, x, y), _sd(base, xb, yb), atol=1e-12)
    assert np.mean(_inside(turned, x, y) != _inside(base, x, y)) > 0.01  # it did move
    # a vertex lies on +x at rotation 0, on the rotated axis otherwise
    assert float(_sd(base, R, 0.0)) == pytest.approx(0.0, abs=1e-12)
    assert float(_sd(turned, R * math.cos(t), R * math.sin(t))) == pytest.approx(0.0, abs=1e-12)
    # the iris is symmetric under a turn by one blade
    step = PolygonAperture(R, 5, rotation_deg=72.0, blade_curvature=0.3)
    np.testing.assert_allclose(_sd(step, x, y), _sd(base, x, y), atol=1e-12)


def _disc_image(n: int, half: float, radius: float, sub: int = 8) -> np.ndarray:
    """Antialiased disc (coverage by sub x sub supersampling) over [-half, half]^2, row 0 at
    the top."""
    f = (np.arange(n * sub) + 0.5) / (n * sub) * 2 * half - half
    x, y = np.meshgrid(f, -f)
    cover = (x * x + y * y <= radius * radius).astype(np.float64)
    return cover.reshape(n, sub, n, sub).mean(axis=(1, 3))


@pytest.mark.parametrize("dtype", DTYPES)
def test_texture_of_a_disc_is_the_circle(dtype):
    n, half, r_disc = 200, 1.1 * R, R
    pixel = 2 * half / n
    tex = TextureAperture(_disc_image(n, half, r_disc), half)
    x, y, da = _jitter_grid(800, 1.3 * half, seed=4)
    x, y = jnp.asarray(x, dtype), jnp.asarray(y, dtype)
    t_tex, t_circ = _transmission(tex, x, y), _transmission(CircularAperture(r_disc), x, y)
    assert t_tex.dtype == dtype
    far = (
        np.abs(np.hypot(x, y) - r_disc) > 2.2 * pixel
    )  # beyond the 4 pixel centres that touch the rim
    np.testing.assert_allclose(np.asarray(t_tex)[far], np.asarray(t_circ)[far], atol=1e-6)
    area = float(jnp.sum(t_tex)) * da
    # pixel accuracy: the area is off by much less than one pixel row around the rim
    assert abs(area - math.pi * r_disc**2) < 0.05 * 2 * math.pi * r_disc * pixel


def test_texture_orientation():
    img = np.zeros((4, 6))
    img[0, -1] = 1.0  # top right
    tex = TextureAperture(img, 3.0)
    x, y = jnp.asarray([2.75, -2.75, 2.75]), jnp.asarray([2.75, 2.75, -2.75])
    # the centre of that pixel passes; the other corners do not
    np.testing.assert_allclose(_transmission(tex, x, y), [1, 0, 0], atol=1e-12)
    ones = TextureAperture(np.ones((4, 6)), 3.0)
    edge = jnp.asarray([3.0, -3.0, 3.01, 0.0, -3.01, 2.9])
    np.testing.assert_array_equal(_inside(ones, edge, edge[::-1]), [1, 0, 0, 0, 0, 1])


def _special_points(blades: int, rotation_deg: float, curvature: float) -> np.ndarray:
    """The centre, the vertices, the chord midpoints, the arc apices and points just
    outside the vertices of an iris (blades = 0: a circle of radius R)."""
    pts = [(0.0, 0.0), (R, 0.0), (0.0, R), (1.01 * R, 0.0)]
    rot = math.radians(rotation_deg)
    for j in range(blades):
        half = math.pi / blades
        a = R * math.cos(half)
        apex = a + curvature * (R - a)
        v, t = rot + 2 * j * half, rot + (2 * j + 1) * half
        pts += [(R * math.cos(v), R * math.sin(v)), (a * math.cos(t), a * math.sin(t))]
        pts += [(apex * math.cos(t), apex * math.sin(t))]
        pts += [(1.01 * R * math.cos(v), 1.01 * R * math.sin(v))]
    return np.array(pts)


@eqx.filter_jit
def _all_grads(ap, x, y):
    # points are independent: the gradient of the sum holds each point's own d/dx, d/dy
    return eqx.filter_grad(lambda args: jnp.sum(args[0].transmission(args[1], args[2])))((ap, x, y))


@pytest.mark.parametrize("dtype", DTYPES)
def test_gradients_are_finite(dtype):
    """At the centre (the arcs' centre at curvature 1), vertices, edges, with and without
    softness; one compilation per aperture class (every parameter is a dynamic leaf)."""
    cases = [(CircularAperture(R, softness=w), 0, 0.0, 0.0) for w in (0.0, 0.1)]
    cases += [
        (PolygonAperture(R, 6, 10.0, c, softness=w), 6, 10.0, c)
        for c in (0.0, 0.5, 1.0)
        for w in (0.0, 0.1)
    ]
    for ap, blades, rot, curv in cases:
        pts = jnp.asarray(_special_points(blades, rot, curv), dtype)
        g_ap, gx, gy = _all_grads(cast_floating(ap, dtype), pts[:, 0], pts[:, 1])
        for g in [gx, gy, *jax.tree_util.tree_leaves(g_ap)]:
            assert g.dtype == dtype
            assert bool(jnp.all(jnp.isfinite(g))), (ap, g)
        if float(ap.softness) > 0:  # the ramp is live at the vertices and edges
            assert float(jnp.max(jnp.abs(gx))) > 0
            assert float(jnp.abs(g_ap.radius)) > 0


@pytest.mark.parametrize(
    "ap",
    [CircularAperture(R, softness=0.3), PolygonAperture(R, 5, 10.0, 0.4, softness=0.3)],
    ids=["circle", "curved"],
)
def test_soft_gradients_match_finite_differences(ap):
    rng = np.random.default_rng(5)
    ang = rng.uniform(0, 2 * np.pi, 8)
    rho = R * rng.uniform(0.85, 1.0, 8)  # on the ramp: nonzero derivatives
    x, y = jnp.asarray(rho * np.cos(ang)), jnp.asarray(rho * np.sin(ang))
    params, static = eqx.partition(ap, eqx.is_inexact_array)

    def f(params, x, y):
        return eqx.combine(params, static).transmission(x, y)

    check_grads(jax.jit(f), (params, x, y), order=1, modes=("rev",), eps=1e-6)


def test_soft_edge_keeps_the_area():
    w = 0.2
    for hard, soft in [
        (CircularAperture(R), CircularAperture(R, softness=w)),
        (PolygonAperture(R, 6, 3.0, 0.5), PolygonAperture(R, 6, 3.0, 0.5, softness=w)),
    ]:
        a_hard = _sampled_area(hard, jnp.float64)
        a_soft = _sampled_area(soft, jnp.float64)
        assert a_soft == pytest.approx(a_hard, rel=(w / R) ** 2)
        out = float(soft.bounding_radius) * 1.0001
        assert not np.any(_inside(soft, jnp.asarray([out, 0.0]), jnp.asarray([0.0, -out])))


@pytest.mark.parametrize("dtype", DTYPES)
def test_dtype_comes_from_the_coordinates(dtype):
    x = jnp.linspace(-3.0, 3.0, 7, dtype=dtype)
    apertures = [CircularAperture(R, 0.1), PolygonAperture(R, 6, 10.0, 0.5, softness=0.1)]
    for ap in [*apertures, TextureAperture(np.ones((3, 3)), 2.0)]:
        t, inside = _transmission(ap, x, x), _inside(ap, x, x)
        assert t.dtype == dtype and t.shape == x.shape
        assert bool(jnp.all((t >= 0) & (t <= 1)))
        assert inside.dtype == jnp.bool_
    assert edge_ramp(jnp.zeros(3, dtype), 0.5).dtype == dtype


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="blades"):
        PolygonAperture(R, 2)
    with pytest.raises(ValueError, match="blades"):
        PolygonAperture(R, 5.0)
    with pytest.raises(ValueError, match="shape"):
        TextureAperture(np.ones((4, 4, 3)), R)
