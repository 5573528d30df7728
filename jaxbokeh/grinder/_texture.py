"""Height and normal maps: the grinder's field sampled on a grid over the clear aperture.

A map of resolution n holds n x n nodes spanning [-R, R]^2 (mm) including its border:
node (i, j) sits at x = -R + 2 R j / (n - 1), y = R - 2 R i / (n - 1) (row 0 is the top,
y = +R: image order, so `imshow(..., extent=(-R, R, -R, R))` shows it the right way up).
Lookups are bilinear between nodes and clamp to the border outside the square.

`normal_map` stores, per node, the slopes (dz/dx, dz/dy) of the height error
(dimensionless; 1e-6 dh/dx with h in nm and x in mm) and the transmission. Slopes come from
the analytic gradient at the nodes (`method="autodiff"`, exact there, so the lookup agrees
with the analytic mode at every node) or from central differences of a `HeightMap`
(`method="central"`, second-order one-sided at the border: the thesis' height -> normal
map). Between nodes both are second order in the node spacing: the spacing should resolve
the rings (some 4 nodes per ring sigma: `suggested_resolution`, 2048 for the default 80
rings at any R).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh._arrays import safe_div as _safe_div
from jaxbokeh.grinder._field import (
    NM_PER_MM,
    AbstractHeightField,
    _bilinear,
    _coords,
    _leaf,
    analytic_slope,
)
from jaxbokeh.grinder._hook import AbstractGrinderSurface, AnalyticGrinder

__all__ = [
    "HeightMap",
    "NormalMap",
    "grid",
    "grinder_surface",
    "height_map",
    "lookup",
    "normal_map",
    "normal_rgb",
    "slopes_from_heights",
    "suggested_resolution",
]

_BLOCK = 1 << 16  # points per evaluation block: bounds the (points x rings) intermediates


def grid(radius, resolution: int, dtype=None) -> tuple[Float[Array, "n n"], Float[Array, "n n"]]:
    """Node coordinates (x, y) (mm) of an n x n map over [-radius, radius]^2 (image order)."""
    if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 2:
        raise ValueError(f"resolution must be an integer >= 2, got {resolution!r}")
    r = jnp.asarray(radius)
    dtype = dtype or (r.dtype if jnp.issubdtype(r.dtype, jnp.floating) else jnp.result_type(float))
    r = r.astype(dtype)
    s = jnp.linspace(-1, 1, resolution, dtype=dtype)
    return jnp.meshgrid(r * s, -r * s, indexing="xy")


def _by_rows(fn, x, y):
    """fn(x, y) on (n, n) nodes, evaluated in equal blocks of rows (bounded memory; the
    last block is padded by repeating the last row, so one block shape is compiled)."""
    n = x.shape[0]
    rows = min(n, max(1, _BLOCK // x.shape[1]))
    blocks = -(-n // rows)
    if blocks == 1:
        return fn(x, y)
    pad = blocks * rows - n

    def split(a):
        a = jnp.concatenate([a, jnp.repeat(a[-1:], pad, axis=0)])
        return a.reshape(blocks, rows, *a.shape[1:])

    out = jax.lax.map(lambda xy: fn(*xy), (split(x), split(y)))
    return jax.tree.map(lambda a: a.reshape(blocks * rows, *a.shape[2:])[:n], out)


class HeightMap(eqx.Module):
    """Heights (nm) and transmission at the n x n nodes over [-radius, radius]^2 (mm)."""

    heights: Float[Array, "n n"]
    transmission: Float[Array, "n n"]
    radius: Float[Array, ""]


class NormalMap(AbstractGrinderSurface):
    """Slope texture: data[i, j] = (dz/dx, dz/dy, transmission) at node (i, j).

    Slopes are dimensionless (height error in mm per mm). `perturb(x, y)` is `lookup`.
    """

    data: Float[Array, "n n 3"]
    radius: Float[Array, ""]

    def perturb(self, x, y):
        return lookup(self, x, y)


def height_map(field: AbstractHeightField, radius, resolution: int, dtype=None) -> HeightMap:
    """Sample `field` (heights in nm, transmission) on the n x n nodes over the aperture."""
    return _height_map(field, _leaf(radius), resolution, dtype)


@eqx.filter_jit
def _height_map(field, radius, resolution, dtype):
    x, y = grid(radius, resolution, dtype)
    h, t = _by_rows(lambda x, y: field.evaluate(x, y, radius), x, y)
    return HeightMap(heights=h, transmission=t, radius=jnp.asarray(radius).astype(x.dtype))


def _central(h, step, axis):
    """dh/d(index) / step along `axis`: central inside, second-order one-sided at the ends."""
    h = jnp.moveaxis(h, axis, 0)
    inner = (h[2:] - h[:-2]) / 2
    first = (-3 * h[0] + 4 * h[1] - h[2]) / 2
    last = (3 * h[-1] - 4 * h[-2] + h[-3]) / 2
    d = jnp.concatenate([first[None], inner, last[None]])
    return jnp.moveaxis(d, 0, axis) / step


def slopes_from_heights(hmap: HeightMap) -> NormalMap:
    """Normal map of a height map by finite differences (needs n >= 3)."""
    n = hmap.heights.shape[0]
    if n < 3:
        raise ValueError(f"central differences need a resolution >= 3, got {n}")
    step = 2 * hmap.radius / (n - 1)
    sx = _central(hmap.heights, step, axis=1) / NM_PER_MM
    sy = -_central(hmap.heights, step, axis=0) / NM_PER_MM  # rows run towards -y
    return NormalMap(data=jnp.stack([sx, sy, hmap.transmission], axis=-1), radius=hmap.radius)


def normal_map(
    field: AbstractHeightField, radius, resolution: int, method: str = "autodiff", dtype=None
) -> NormalMap:
    """Sample `field`'s slopes and transmission on n x n nodes over [-radius, radius]^2 (mm).

    `method`: "autodiff" (analytic slope at each node) or "central" (differences of the
    sampled heights). dtype: that of `radius` unless given. Differentiable in the field.
    """
    if method == "central":
        return slopes_from_heights(height_map(field, radius, resolution, dtype))
    if method != "autodiff":
        raise ValueError(f"method must be 'autodiff' or 'central', got {method!r}")
    return _normal_map(field, _leaf(radius), resolution, dtype)


@eqx.filter_jit
def _normal_map(field, radius, resolution, dtype):
    x, y = grid(radius, resolution, dtype)
    sx, sy, t = _by_rows(lambda x, y: analytic_slope(field, x, y, radius), x, y)
    data = jnp.stack([sx, sy, t], axis=-1)
    return NormalMap(data=data, radius=jnp.asarray(radius).astype(x.dtype))


@eqx.filter_jit
def lookup(
    nmap: NormalMap, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"]
) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"], Float[Array, "*shape"]]:
    """Bilinear (dz/dx, dz/dy, transmission) at points (x, y) (mm); the dtype of x and y."""
    x, y, dtype = _coords(x, y)
    data = nmap.data.astype(dtype)
    r = nmap.radius.astype(dtype)
    n1 = data.shape[0] - 1
    fx = _safe_div((x + r) * n1, 2 * r)
    fy = _safe_div((r - y) * n1, 2 * r)
    v = _bilinear(data, fx, fy)
    return v[..., 0], v[..., 1], v[..., 2]


def suggested_resolution(field: AbstractHeightField, nodes_per_sigma: float = 4.0) -> int:
    """A texture resolution n that resolves `field` (outside jit: reads concrete values).

    For `GrinderParams`: nodes_per_sigma nodes per ring sigma = ring_width R / N, i.e.
    n = ceil(2 N nodes_per_sigma / ring_width) + 1 (independent of R), and at least four
    nodes per noise cell; 1024 for the defaults (set by the noise lattice; 2048 at
    ring_width 0.35). Other fields: 1025.
    """
    rings, width = getattr(field, "rings", None), getattr(field, "ring_width", None)
    if rings is None or width is None:
        return 1025
    n = math.ceil(2 * rings * nodes_per_sigma / max(float(width), 1e-3)) + 1
    n = max(n, 4 * getattr(field, "noise_cells", 0) + 1)
    return int(2 ** math.ceil(math.log2(n - 1)))


def grinder_surface(
    field: AbstractHeightField,
    radius,
    resolution: int | str | None = "auto",
    method: str = "autodiff",
) -> AbstractGrinderSurface:
    """What the tracer's hook takes for one surface: a `NormalMap` of the given resolution
    ("auto": `suggested_resolution`), or with resolution=None the `AnalyticGrinder` (exact
    slope at each hit, no texture)."""
    if resolution is None:
        return AnalyticGrinder(field, radius)
    if resolution == "auto":
        resolution = suggested_resolution(field)
    return normal_map(field, radius, resolution, method)


def normal_rgb(nmap: NormalMap, exaggeration=1.0) -> Float[Array, "n n 3"]:
    """RGB encoding in [0, 1] of the normals (-g sx, -g sy, 1) / |.| with gain g, as normal
    map images are drawn: (n + 1) / 2 per channel (flat: (0.5, 0.5, 1))."""
    g = jnp.asarray(exaggeration).astype(nmap.data.dtype)
    sx, sy = g * nmap.data[..., 0], g * nmap.data[..., 1]
    norm = jnp.sqrt(1 + sx * sx + sy * sy)
    n = jnp.stack([-sx, -sy, jnp.ones_like(sx)], axis=-1) / norm[..., None]
    return (n + 1) / 2
