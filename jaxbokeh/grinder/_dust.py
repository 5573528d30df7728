"""Dust and fungus on a lens surface: procedural blobs and filaments, or an image.

The thesis merges pre-made dust textures into the height map; here they are drawn from the
grinder's fixed key (or given as an image) and give both a transmission factor and a small
height bump. With expected counts n_b = `dust_density` pi R^2 and n_f = `fungus_density`
pi R^2 (densities per mm^2), blob j of a pool of `dust_max` is weighted by
clip(n_b - j, 0, 1) (the first floor(n_b) fully, the next one partly: continuous in the
density), and likewise for the `filaments` pool.

A blob is an ellipse, centre uniform over the clear disc, semi-axes s_j and s_j e_j with
s_j = `dust_size` exp(0.6 (2 u - 1)) (mm) and aspect e_j in [0.4, 1], random orientation,
and a flat-topped soft edge: coverage exp(-q^2), q = (a / s_j)^2 + (b / (e_j s_j))^2.
A filament (fungus hypha, fibre) is a random walk of `filament_segments` straight segments
of length 3 s (1/2 .. 3/2) with turning angles ~ N(0, 0.7^2), width 0.2 `dust_size`,
coverage exp(-(d / width)^2) from the distance d to the nearest segment. Transmission is
the product over particles of (1 - opacity x weight x coverage) times the optional image
(pixel-centre convention of `jaxbokeh.render.TextureAperture` over [-R, R]^2, 1 outside),
and the dust height is `dust_height` (nm) x (1 - procedural transmission). A zero
`dust_size` covers nothing (t = 1, like zero densities).

Cost: particle j >= n (n the expected count) has weight 0 and a zero derivative (the clip
is flat there), so its factor is exactly 1. Each pool is evaluated over its first k
particles only, k the smallest of `_PREFIXES` (or the whole pool) with n < k, chosen at
run time by `lax.switch`: the same transmission up to the order of the product's
roundings and the same derivatives, at a cost set by the expected count instead of the
pool (the defaults on a 12 mm surface: 2 of the 64 blobs, 2 of the 4 filaments).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from jaxbokeh._arrays import safe_div as _safe_div
from jaxbokeh.grinder._field import _bilinear, _draws

__all__ = ["dust"]

_KEY_BLOBS, _KEY_FILAMENTS = 3, 4
_PREFIXES = (2, 8)  # particles evaluated when the expected count is below (else the pool)


def _weights(density, radius, pool, dtype):
    return jnp.clip(_count(density, radius) - jnp.arange(pool, dtype=dtype), 0, 1)


def _count(density, radius):
    return density * math.pi * radius * radius


def _prefix(fn, count, pool: int, *args):
    """fn(k, *args) for the smallest k of `_PREFIXES` (or the pool) with count < k: the
    particles from k on have weight clip(count - j, 0, 1) = 0 with a zero derivative."""
    sizes = sorted({k for k in _PREFIXES if k < pool} | {pool})
    if len(sizes) == 1:
        return fn(pool, *args)
    count = jax.lax.stop_gradient(count)
    index = sum((count >= k).astype(jnp.int32) for k in sizes[:-1])
    return jax.lax.switch(index, [lambda *a, k=k: fn(k, *a) for k in sizes], *args)


def _blobs(p, x, y, radius):
    count = _count(p.dust_density, radius)
    return _prefix(lambda k, x, y: _some_blobs(p, x, y, radius, k), count, p.dust_max, x, y)


def _some_blobs(p, x, y, radius, k: int):
    """The product over the first k blobs of the pool (the pool's draws, cut)."""
    dtype = x.dtype
    (u,) = _draws(p.key, _KEY_BLOBS, [(p.dust_max, 5)], [], dtype)
    u = u[:k]
    rc, tc = radius * jnp.sqrt(u[:, 0]), 2 * math.pi * u[:, 1]
    cx, cy = rc * jnp.cos(tc), rc * jnp.sin(tc)
    size = p.dust_size * jnp.exp(0.6 * (2 * u[:, 2] - 1))
    co, so = jnp.cos(math.pi * u[:, 3]), jnp.sin(math.pi * u[:, 3])
    aspect = 0.4 + 0.6 * u[:, 4]
    dx, dy = x[..., None] - cx, y[..., None] - cy
    a = _safe_div(dx * co + dy * so, size)
    b = _safe_div(-dx * so + dy * co, size * aspect)
    q = a * a + b * b
    cover = jnp.where(size > 0, jnp.exp(-q * q), 0)  # zero size: no dust (not q = 0 everywhere)
    strength = jnp.clip(p.dust_opacity, 0, 1) * _weights(p.dust_density, radius, k, dtype)
    return jnp.prod(1 - strength * cover, axis=-1)


def _filament_vertices(p, radius, dtype):
    """Vertices (filaments, segments + 1, 2) of the random walks (mm)."""
    nf, ns = p.filaments, p.filament_segments
    s, length, turn = _draws(p.key, _KEY_FILAMENTS, [(nf, 3), (nf, ns)], [(nf, ns)], dtype)
    turn = 0.7 * turn
    step = 3 * p.dust_size * (0.5 + length)
    rc, tc = radius * jnp.sqrt(s[:, 0]), 2 * math.pi * s[:, 1]
    heading = 2 * math.pi * s[:, 2:3] + jnp.cumsum(turn, axis=1)
    dx = jnp.cumsum(step * jnp.cos(heading), axis=1)
    dy = jnp.cumsum(step * jnp.sin(heading), axis=1)
    zero = jnp.zeros((nf, 1), dtype)
    vx = rc[:, None] * jnp.cos(tc)[:, None] + jnp.concatenate([zero, dx], axis=1)
    vy = rc[:, None] * jnp.sin(tc)[:, None] + jnp.concatenate([zero, dy], axis=1)
    return jnp.stack([vx, vy], axis=-1)


def _filaments(p, x, y, radius):
    count = _count(p.fungus_density, radius)
    return _prefix(lambda k, x, y: _some_filaments(p, x, y, radius, k), count, p.filaments, x, y)


def _some_filaments(p, x, y, radius, k: int):
    dtype = x.dtype
    v = _filament_vertices(p, radius, dtype)[:k]
    ax, ay = v[:, :-1, 0], v[:, :-1, 1]
    ex, ey = v[:, 1:, 0] - ax, v[:, 1:, 1] - ay
    px, py = x[..., None, None] - ax, y[..., None, None] - ay
    t = jnp.clip(_safe_div(px * ex + py * ey, ex * ex + ey * ey), 0, 1)
    d2 = (px - t * ex) ** 2 + (py - t * ey) ** 2
    width = 0.2 * p.dust_size
    cover = jnp.max(jnp.exp(-_safe_div(d2, width * width)), axis=-1)
    cover = jnp.where(width > 0, cover, 0)
    w = _weights(p.fungus_density, radius, k, dtype)
    strength = jnp.clip(p.dust_opacity, 0, 1) * w
    return jnp.prod(1 - strength * cover, axis=-1)


def _image(img, x, y, radius):
    rows, cols = img.shape
    span = jnp.where(radius > 0, 2 * radius, 1)
    fx = (x + radius) / span * cols - 0.5
    fy = (radius - y) / span * rows - 0.5
    within = (jnp.abs(x) <= radius) & (jnp.abs(y) <= radius)
    return jnp.where(within, _bilinear(img, fx, fy), 1)


def dust(p, x, y, radius):
    """(height in nm, transmission) of the dust at (x, y) (mm) for params p cast to x's dtype."""
    t = jnp.ones_like(x)
    if p.dust_max:
        t = t * _blobs(p, x, y, radius)
    if p.filaments:
        t = t * _filaments(p, x, y, radius)
    h = p.dust_height * (1 - t)
    if p.dust_image is not None:
        t = t * jnp.clip(_image(p.dust_image, x, y, radius), 0, 1)
    return h, t
