"""The grinder's fast evaluation (float64): the rings' closed-form slope equals forward-mode
autodiff of the height, and the dust's pools cut to the particles that can matter equal
the whole pools, on adversarial parameters (largest spacing irregularity, large jitter,
wide rings, expected particle counts on and around the cuts); the gradients of a texture
built the fast way match central differences."""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbokeh.grinder import NM_PER_MM, GrinderParams, analytic_slope, normal_map
from jaxbokeh.grinder._dust import _some_blobs, _some_filaments, dust

R = 4.0  # mm


def _points(n: int = 400, seed: int = 0):
    """n points over the square [-1.2 R, 1.2 R]^2 (beyond the rim too), the centre, a point
    1e-9 mm from it, and points on the axes."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-1.2 * R, 1.2 * R, (n, 2))
    extra = np.array([[0.0, 0.0], [1e-9, 0.0], [0.0, 0.5 * R], [-R, 0.0], [R, R]])
    xy = np.concatenate([xy, extra])
    return jnp.asarray(xy[:, 0]), jnp.asarray(xy[:, 1])


ADVERSARIAL = {
    "irregular": dict(spacing_irregularity=10.0, amplitude_irregularity=10.0),
    "jitter": dict(jitter_amplitude=2.0, jitter_coherence=0.0),
    "wide": dict(ring_width=6.0, jitter_amplitude=0.5),
    "narrow": dict(ring_width=0.05, spacing_irregularity=3.0),
    "all": dict(spacing_irregularity=10.0, jitter_amplitude=1.0, ring_width=3.0,
                ring_profile=(1.0, -2.0, 3.0)),
}  # fmt: skip


def _rings(**kw) -> GrinderParams:
    base = dict(rings=24, ring_amplitude=15.0, noise_level=0.0, dust_density=0.0,
                ring_profile=(0.4, 0.3, 0.3), jitter_harmonics=(1, 2, 7),
                jitter_spectrum=(1.0, 0.6, 0.4))  # fmt: skip
    return GrinderParams(**(base | kw))


def _autodiff_slope(p, x, y):
    """Forward-mode autodiff of the height: the definition the closed form must meet."""

    def h(x, y):
        return p.evaluate(x, y, R)[0]

    hx = jax.jvp(h, (x, y), (jnp.ones_like(x), jnp.zeros_like(y)))[1]
    hy = jax.jvp(h, (x, y), (jnp.zeros_like(x), jnp.ones_like(y)))[1]
    return hx / NM_PER_MM, hy / NM_PER_MM


@pytest.mark.parametrize("case", list(ADVERSARIAL))
def test_closed_form_ring_slope_equals_autodiff(case):
    p = _rings(**ADVERSARIAL[case])
    x, y = _points()
    sx, sy, _ = analytic_slope(p, x, y, R)
    ex, ey = jax.jit(_autodiff_slope)(p, x, y)
    scale = float(jnp.max(jnp.abs(jnp.stack([ex, ey]))))
    assert scale > 1e-6  # the rings are there
    np.testing.assert_allclose(sx, ex, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(sy, ey, rtol=0, atol=1e-12 * scale)
    assert float(sx[-5]) == 0.0 and float(sy[-5]) == 0.0  # the centre: 0, as autodiff


def test_zero_width_rings_have_zero_slope():
    x, y = _points()  # the shapes above: no new compilation
    sx, sy, _ = analytic_slope(_rings(ring_width=0.0), x, y, R)
    assert np.all(np.asarray(sx) == 0) and np.all(np.asarray(sy) == 0)


def _dusty(blobs: float, filaments: float, **kw) -> GrinderParams:
    area = math.pi * R * R
    base = dict(rings=2, ring_amplitude=0.0, noise_level=0.0, dust_density=blobs / area,
                fungus_density=filaments / area, dust_size=0.6, dust_max=20, filaments=12,
                filament_segments=3)  # fmt: skip
    return GrinderParams(**(base | kw))


def _whole_pools(p, x, y):
    """The transmission over the whole pools (what the cut pools must equal)."""
    t = _some_blobs(p, x, y, jnp.asarray(R), p.dust_max)
    return t * _some_filaments(p, x, y, jnp.asarray(R), p.filaments)


# expected counts: zero, just below / on / above the cuts at 2 and 8, beyond them, the pool
COUNTS = [0.0, 1.3, 2.0 - 1e-9, 2.0, 2.5, 8.0, 11.7, 20.0]
DUST_LEAVES = ("dust_density", "fungus_density", "dust_size", "dust_opacity")


def test_cut_pools_equal_the_whole_pools():
    """Transmission and its derivatives with respect to the dust's leaves (the densities
    on the cuts included), one compiled function over every count."""
    x, y = _points(300, seed=1)
    base = _dusty(1.0, 1.0)
    area = math.pi * R * R

    def total(q, fn):
        return jnp.sum(fn(q) * jnp.cos(x))

    @jax.jit
    def both(blobs, filaments):
        q = eqx.tree_at(lambda q: (q.dust_density, q.fungus_density), base,
                        (blobs / area, filaments / area))  # fmt: skip
        fast = lambda q: dust(q, x, y, jnp.asarray(R))[1]  # noqa: E731
        slow = lambda q: _whole_pools(q, x, y)  # noqa: E731
        grads = [eqx.filter_grad(total)(q, f) for f in (fast, slow)]
        leaves = [jnp.stack([getattr(g, k) for k in DUST_LEAVES]) for g in grads]
        return fast(q), slow(q), leaves[0], leaves[1]

    for count in COUNTS:
        t, ref, g, gref = both(jnp.asarray(count), jnp.asarray(min(count, 12.0)))
        if count > 1:
            assert float(jnp.min(ref)) < 0.9, count  # the dust is there
        np.testing.assert_allclose(t, ref, rtol=1e-14, atol=0, err_msg=str(count))
        np.testing.assert_allclose(g, gref, rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(gref))),
                                   err_msg=str(count))  # fmt: skip


def test_texture_gradients_of_the_fast_path_match_central_differences():
    """d/dtheta of a scalar of a texture built with the closed-form slope and the cut
    pools (2.5 expected blobs: the cut at 8), theta = every scalar float leaf, against central
    differences (rtol 1e-6)."""
    names = ("ring_amplitude", "ring_width", "spacing_irregularity", "jitter_amplitude",
             "jitter_coherence", "dust_density", "dust_size", "dust_opacity",
             "dust_height")  # fmt: skip
    p = _dusty(2.5, 0.0, rings=10, ring_amplitude=20.0, ring_width=1.5,
               spacing_irregularity=4.0, jitter_amplitude=0.4)  # fmt: skip
    n = 17
    w = jnp.asarray(np.random.default_rng(3).uniform(-1, 1, (n, n, 3)))
    gain = jnp.asarray([1e4, 1e4, 1.0])

    @jax.jit
    def loss(v):
        q = eqx.tree_at(lambda q: [getattr(q, k) for k in names], p, list(v))
        return jnp.sum(normal_map(q, R, n).data * gain * w)

    v0 = jnp.stack([getattr(p, k) for k in names])
    g = np.asarray(jax.grad(loss)(v0))
    for i, name in enumerate(names):
        h = 1e-6 * abs(float(v0[i]))
        e = jnp.zeros_like(v0).at[i].set(h)
        fd = float(loss(v0 + e) - loss(v0 - e)) / (2 * h)
        assert abs(g[i] * float(v0[i])) > 1e-3, name  # the leaf matters
        np.testing.assert_allclose(g[i], fd, rtol=1e-6, err_msg=name)
