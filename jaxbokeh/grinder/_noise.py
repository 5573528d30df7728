"""Polishing noise: smooth value noise on a fixed random lattice over the clear aperture.

The thesis adds white noise to the ring height map. A texel-wise random field is neither
differentiable in position nor evaluable without the texture, so here the noise is value
noise: unit normal draws on a (cells + 1) x (cells + 1) lattice of nodes spanning
[-R, R]^2 (cell size 2 R / cells, mm), interpolated with the C2 quintic fade
f(t) = t^3 (10 - 15 t + 6 t^2) along each axis and scaled by `noise_level` (nm, the RMS of
the lattice values). At the lattice's resolution it is white; between nodes it is smooth,
so the analytic mode and a texture sampled from it agree and autodiff gives its slope.
Outside the square the value of the border is continued. Lattice row 0 is y = +R (image
order, as every texture in the package).
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxbokeh._arrays import safe_div as _safe_div
from jaxbokeh.grinder._field import _draws

__all__ = ["value_noise"]

_KEY_NOISE = 2


def _fade(t):
    return t * t * t * (10 + t * (6 * t - 15))


def value_noise(p, x, y, radius):
    """Noise height (nm) at points (x, y) (mm) for `GrinderParams` p cast to x's dtype."""
    n = p.noise_cells
    (lattice,) = _draws(p.key, _KEY_NOISE, [], [(n + 1, n + 1)], x.dtype)
    fx = jnp.clip(_safe_div((x + radius) * n, 2 * radius), 0, n)
    fy = jnp.clip(_safe_div((radius - y) * n, 2 * radius), 0, n)
    j = jnp.clip(jnp.floor(fx), 0, n - 1).astype(jnp.int32)
    i = jnp.clip(jnp.floor(fy), 0, n - 1).astype(jnp.int32)
    wx, wy = _fade(fx - j.astype(x.dtype)), _fade(fy - i.astype(x.dtype))
    top = lattice[i, j] * (1 - wx) + lattice[i, j + 1] * wx
    bottom = lattice[i + 1, j] * (1 - wx) + lattice[i + 1, j + 1] * wx
    return p.noise_level * (top * (1 - wy) + bottom * wy)
