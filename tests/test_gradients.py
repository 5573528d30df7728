"""Gradients: implicit-function derivative through the asphere solver vs finite differences
(float64), small kernels with `check_grads`, and finiteness where methods usually fail."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lenses import make_lens, surface
from jax.test_util import check_grads

import jaxbokeh as jb
from jaxbokeh.surfaces import sag_and_slope
from jaxbokeh.trace import quadric_hit

LENS = "us8427765_ex1_compact_f2.1.yaml"


def _patent(lens_dir, catalog_glass):
    lens = jb.load_lens(lens_dir / LENS, jnp.float64, catalog_glass=catalog_glass)
    rays = jb.collimated_grid(lens, 7, 6.0, dtype=jnp.float64)
    mask = jb.trace(lens, rays).valid
    w = jnp.asarray(np.random.default_rng(1).normal(size=(rays.count, 3)))

    def loss(lens):
        res = jb.trace(lens, rays)
        p = res.positions - jnp.asarray([0.0, 0.0, 1.0]) * res.positions[:, 2:3]
        return jnp.sum(jnp.where(mask[:, None], w * (p + 10 * res.directions), 0.0))

    return lens, loss, mask


@pytest.fixture(scope="module")
def patent(lens_dir):
    """The patent with the n_d/V_d model on every surface: n_d and V_d are the leaves."""
    return _patent(lens_dir, False)


def _fd(loss, lens, where, index, h):
    leaf = where(lens)
    up = eqx.tree_at(where, lens, leaf.at[index].add(h))
    dn = eqx.tree_at(where, lens, leaf.at[index].add(-h))
    return (float(loss(up)) - float(loss(dn))) / (2 * h)


@pytest.mark.parametrize(
    "name, where, index, h",
    [
        ("curvature of the asphere", lambda l: l.curvature, 3, 1e-7),
        ("curvature of a sphere", lambda l: l.curvature, 7, 1e-7),
        ("conic of the asphere", lambda l: l.conic, 3, 1e-5),
        ("A4 of the asphere", lambda l: l.even, (3, 1), 1e-9),
        ("A6 of the asphere", lambda l: l.even, (3, 2), 1e-11),
        ("thickness before the asphere", lambda l: l.thickness, 2, 1e-6),
        ("thickness after the asphere", lambda l: l.thickness, 3, 1e-6),
        ("index of the first element", lambda l: l.nd, 0, 1e-7),
        ("index of the element after the stop", lambda l: l.nd, 5, 1e-7),
    ],
)
def test_lens_gradients_match_finite_differences(patent, name, where, index, h):
    lens, loss, mask = patent
    assert int(mask.sum()) > 20
    grad = eqx.filter_grad(loss)(lens)
    ad = float(where(grad)[index])
    fd = _fd(loss, lens, where, index, h)
    assert abs(fd) > 1e-3, name  # a derivative that is really there
    assert ad == pytest.approx(fd, rel=1e-6, abs=1e-6 * max(1.0, abs(fd))), name


@pytest.mark.parametrize(
    "name, index, h",
    [("A of the first element's catalog glass", (0, 0), 1e-7),
     ("B_1 of the element after the stop", (5, 1), 1e-7),
     ("C_1 of the element after the stop", (5, 4), 1e-8)],
)  # fmt: skip
def test_catalog_glass_coefficient_gradients(lens_dir, name, index, h):
    lens, loss, _ = _patent(lens_dir, True)
    assert bool(lens.catalog[index[0]])
    ad = float(eqx.filter_grad(loss)(lens).glass[index])
    fd = _fd(loss, lens, lambda l: l.glass, index, h)
    assert abs(fd) > 1e-3 and ad == pytest.approx(fd, rel=1e-6), name


def test_gradient_flows_only_through_the_final_newton_step(patent):
    """Same gradient with 2 or 6 iterations: the solver loop itself is not differentiated."""
    lens, _, mask = patent
    rays = jb.collimated_grid(lens, 5, 3.0, dtype=jnp.float64)

    def loss(lens, iters):
        res = jb.trace(lens, rays, jb.FalsePosition(iters))
        return jnp.sum(jnp.where(res.valid, res.positions[:, 1], 0.0))

    g2 = eqx.filter_grad(lambda l: loss(l, 2))(lens)
    g6 = eqx.filter_grad(lambda l: loss(l, 6))(lens)
    np.testing.assert_allclose(np.asarray(g2.even), np.asarray(g6.even), rtol=1e-7)


def test_sag_and_slope_kernels_check_grads():
    even = jnp.asarray([1e-3, 2e-5, -3e-7])
    odd = jnp.asarray([0.0, 1e-4])  # r^3: smooth in r, but its slope ~ sqrt(r2) is not at r2 = 0

    def f(r2, c, k, even, odd):
        z, g = sag_and_slope(r2, c, k, even, odd)
        return z + 0.3 * g

    c, k = jnp.float64(0.04), jnp.float64(-1.3)
    check_grads(
        f,
        (jnp.asarray([0.5, 1.0, 9.0, 30.0]), c, k, even, odd),
        order=2,
        modes=["fwd", "rev"],
        eps=1e-6,
    )
    no_odd = jnp.zeros((0,))
    check_grads(f, (jnp.asarray([0.0, 4.0]), c, k, even, no_odd), order=1, modes=["fwd", "rev"])


def test_quadric_hit_check_grads():
    o = (jnp.asarray([0.3, -1.2]), jnp.asarray([0.5, 2.0]), jnp.asarray([-2.0, -1.0]))
    d = (jnp.asarray([0.05, 0.0]), jnp.asarray([-0.1, 0.2]), jnp.asarray([0.99373, 0.9798]))
    check_grads(
        lambda c, k: quadric_hit(o, d, c, k)[0], (jnp.float64(0.03), jnp.float64(-0.5)), order=2
    )


def _all_finite(tree):
    leaves = [x for x in jax.tree_util.tree_leaves(eqx.filter(tree, eqx.is_inexact_array))]
    return all(bool(jnp.all(jnp.isfinite(x))) for x in leaves)


def test_gradients_are_finite_at_the_vertex_the_rim_and_the_tir_threshold():
    n, radius, sd = 1.8, -5.0, 4.9
    h_tir = abs(radius) / n
    lens = make_lens(
        [
            surface(20.0, 3.0, 1.6, sd=6.0, conic=-0.7, aspheric={4: 1e-4, 6: -1e-6}, stop=True),
            surface(None, 4.5, n, sd=sd),
            surface(radius, 10.0, sd=sd),
        ]
    )
    hs = jnp.asarray([0.0, 1e-9, h_tir, h_tir * (1 - 1e-12), sd, 6.0, 7.0])
    o = jnp.stack([jnp.zeros_like(hs), hs, -jnp.ones_like(hs)], -1)
    d = jnp.broadcast_to(jnp.asarray([0.0, 0.0, 1.0]), o.shape)

    def loss(lens, o):
        res = jb.trace(lens, jb.Rays(o, d))
        return jnp.sum(res.positions**2) + jnp.sum(res.directions) + jnp.sum(res.optical_path)

    res = jb.trace(lens, jb.Rays(o, d))
    assert len(set(np.asarray(res.status).tolist())) >= 3  # ok, TIR and vignetted among them
    g_lens, g_o = eqx.filter_grad(loss)(lens, o), jax.grad(loss, argnums=1)(lens, o)
    assert _all_finite(g_lens) and bool(jnp.all(jnp.isfinite(g_o)))


def test_float32_gradients_are_finite(lens_dir):
    lens = jb.load_lens(lens_dir / LENS, jnp.float32)
    rays = jb.collimated_grid(lens, 16, 10.0)

    def loss(lens):
        res = jb.trace(lens, rays)
        return jnp.sum(jnp.where(res.valid, res.positions[:, 1], jnp.float32(0)))

    g = eqx.filter_grad(loss)(lens)
    assert g.curvature.dtype == jnp.float32 and _all_finite(g)


def test_implicit_gradient_equals_differentiating_through_the_iterations(patent):
    """The implicit-function gradient and the gradient unrolled through the solver agree
    (float64), while the implicit one never differentiates the loop."""
    lens, _, _ = patent
    rays = jb.collimated_grid(lens, 5, 8.0, dtype=jnp.float64)

    def loss(lens, implicit):
        res = jb.trace(lens, rays, implicit_gradient=implicit)
        return jnp.sum(jnp.where(res.valid, res.positions[:, 0] + res.positions[:, 1], 0.0))

    a = eqx.filter_grad(lambda l: loss(l, True))(lens)
    b = eqx.filter_grad(lambda l: loss(l, False))(lens)
    for name in ("curvature", "conic", "even", "thickness", "nd"):
        np.testing.assert_allclose(
            np.asarray(getattr(a, name)), np.asarray(getattr(b, name)), rtol=1e-8, atol=1e-10
        )
