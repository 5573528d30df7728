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
    "FieldNormalMap",
    "HeightMap",
    "NormalMap",
    "grid",
    "grinder_surface",
    "height_map",
    "lookup",
    "normal_map",
    "normal_rgb",
    "slopes_from_heights",
    "sparse_normal_map",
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


def _corner_slopes(field, radius, n: int, x, y):
    """`lookup` of the texture `normal_map(field, radius, n)` with the four nodes around
    each point evaluated on the fly (`analytic_slope` at the same node coordinates as
    `grid`): the same bilinear interpolation, computed from the field at 4 points per
    lookup instead of n^2 nodes (what its derivative with respect to the field needs)."""
    x, y, dtype = _coords(x, y)
    r = jnp.asarray(radius).astype(dtype)
    n1 = n - 1
    fx = jnp.clip(_safe_div((x + r) * n1, 2 * r), 0, n1)
    fy = jnp.clip(_safe_div((r - y) * n1, 2 * r), 0, n1)
    j = jnp.clip(jnp.floor(fx), 0, n - 2).astype(jnp.int32)
    i = jnp.clip(jnp.floor(fy), 0, n - 2).astype(jnp.int32)
    tx, ty = fx - j.astype(dtype), fy - i.astype(dtype)
    s = jnp.linspace(-1, 1, n, dtype=dtype)  # the nodes of `grid`: x = r s_j, y = -r s_i
    cx = r * jnp.stack([s[j], s[j + 1], s[j], s[j + 1]], axis=-1)
    cy = -r * jnp.stack([s[i], s[i], s[i + 1], s[i + 1]], axis=-1)
    v = jnp.stack(analytic_slope(field, cx, cy, r), axis=-1)  # (..., 4 corners, 3)
    tx, ty = tx[..., None], ty[..., None]
    top = v[..., 0, :] * (1 - tx) + v[..., 1, :] * tx
    bottom = v[..., 2, :] * (1 - tx) + v[..., 3, :] * tx
    out = top * (1 - ty) + bottom * ty
    return out[..., 0], out[..., 1], out[..., 2]


def _is_none(v) -> bool:
    return v is None


def _tangent(primal, tangent):
    """An explicit tangent for a float leaf (zeros where none was given), None elsewhere."""
    if not eqx.is_inexact_array(primal):
        return None
    return jnp.zeros_like(primal) if tangent is None else tangent


@eqx.filter_custom_jvp
def _field_lookup(nmap, x, y):
    return lookup(NormalMap(data=nmap.data, radius=nmap.radius), x, y)


@_field_lookup.def_jvp
def _field_lookup_jvp(primals, tangents):
    nmap, x, y = primals
    tmap, tx, ty = tangents
    out = _field_lookup(nmap, x, y)
    tdata, trad, tfield = (None, None, None) if tmap is None else (
        tmap.data, tmap.radius, tmap.field)  # fmt: skip
    # along the hit point (and the texture's data): the texture's own bilinear derivative
    _, t_out = eqx.filter_jvp(
        lambda d, x, y: lookup(NormalMap(data=d, radius=nmap.radius), x, y), (nmap.data, x, y),
        (tdata, tx, ty),
    )  # fmt: skip
    # along the field and the radius: the field at the four nodes around each point
    t_out = tuple(jnp.zeros_like(o) if t is None else t for o, t in zip(out, t_out, strict=True))
    given = [t for t in jax.tree.leaves(tfield) if t is not None] + [trad]
    if all(t is None for t in given):
        return out, t_out
    if tfield is None:
        tfield = jax.tree.map(lambda _: None, nmap.field)
    tfield = jax.tree.map(_tangent, nmap.field, tfield, is_leaf=_is_none)
    trad = jnp.zeros_like(nmap.radius) if trad is None else trad
    n = nmap.data.shape[0]
    _, t_field = eqx.filter_jvp(
        lambda f, r: _corner_slopes(f, r, n, x, y), (nmap.field, nmap.radius), (tfield, trad)
    )  # fmt: skip
    return out, tuple(a + b for a, b in zip(t_out, t_field, strict=True))


class FieldNormalMap(AbstractGrinderSurface):
    """A `NormalMap` that keeps the field it was sampled from (`sparse_normal_map`).

    Its lookups are the texture's (`lookup`: the same values, bit for bit), but its
    derivatives with respect to the field's parameters and the radius come from the field
    at the four nodes around each lookup (`analytic_slope` there), not from the n x n
    texture: the same derivative to rounding, at a cost set by the number of lookups (a
    render's hits) instead of the texture's size, and with no texture-sized residuals in
    reverse mode. Along the hit point the derivative is the texture's own (bilinear)."""

    data: Float[Array, "n n 3"]
    radius: Float[Array, ""]
    field: AbstractHeightField

    @property
    def texture(self) -> NormalMap:
        return NormalMap(data=self.data, radius=self.radius)

    def perturb(self, x, y):
        return _field_lookup(self, jnp.asarray(x), jnp.asarray(y))


def sparse_normal_map(field: AbstractHeightField, radius, resolution: int, dtype=None):
    """`normal_map(field, radius, resolution)` (method "autodiff") as a `FieldNormalMap`:
    the texture is sampled with the field's and the radius's gradients stopped, and the
    derivatives of its lookups reach them through the field at the nodes looked up."""
    radius = _leaf(radius)
    tex = normal_map(jax.lax.stop_gradient(field), jax.lax.stop_gradient(radius),
                     resolution, dtype=dtype)  # fmt: skip
    return FieldNormalMap(data=tex.data, radius=radius.astype(tex.radius.dtype), field=field)


def suggested_resolution(field: AbstractHeightField, nodes_per_sigma: float = 4.0) -> int:
    """A texture resolution n that resolves `field` (outside jit: reads concrete values).

    For `GrinderParams`: nodes_per_sigma nodes per ring sigma = ring_width s R / N (s:
    ring_spacing), i.e. n = ceil(2 N nodes_per_sigma / (ring_width s)) + 1 (independent of
    R), as many per zone sigma (zone_widths R: n = 2 nodes_per_sigma / w + 1), at least four
    nodes per noise cell; 1024 for the defaults (set by the noise lattice; 2048 at
    ring_width 0.35). Other fields: 1025.
    """
    rings, width = getattr(field, "rings", None), getattr(field, "ring_width", None)
    if rings is None or width is None:
        return 1025
    spacing = float(getattr(field, "ring_spacing", 1.0))
    n = math.ceil(2 * rings * nodes_per_sigma / max(float(width) * spacing, 1e-3)) + 1
    zones = [float(w) for w in getattr(field, "zone_widths", ()) if float(w) > 0]
    if zones:
        n = max(n, math.ceil(2 * nodes_per_sigma / max(min(zones), 1e-4)) + 1)
    n = max(n, 4 * getattr(field, "noise_cells", 0) + 1)
    return int(2 ** math.ceil(math.log2(n - 1)))


def grinder_surface(
    field: AbstractHeightField,
    radius,
    resolution: int | str | None = "auto",
    method: str = "autodiff",
    sparse_gradient: bool = False,
) -> AbstractGrinderSurface:
    """What the tracer's hook takes for one surface: a `NormalMap` of the given resolution
    ("auto": `suggested_resolution`), or with resolution=None the `AnalyticGrinder` (exact
    slope at each hit, no texture). `sparse_gradient` (method "autodiff"): a
    `FieldNormalMap` instead, the same lookups with derivatives from the field at the
    nodes looked up (`sparse_normal_map`: what a gradient of a render wants)."""
    if resolution is None:
        return AnalyticGrinder(field, radius)
    if resolution == "auto":
        resolution = suggested_resolution(field)
    if sparse_gradient and method == "autodiff":
        return sparse_normal_map(field, radius, resolution)
    return normal_map(field, radius, resolution, method)


def normal_rgb(nmap: NormalMap, exaggeration=1.0) -> Float[Array, "n n 3"]:
    """RGB encoding in [0, 1] of the normals (-g sx, -g sy, 1) / |.| with gain g, as normal
    map images are drawn: (n + 1) / 2 per channel (flat: (0.5, 0.5, 1))."""
    g = jnp.asarray(exaggeration).astype(nmap.data.dtype)
    sx, sy = g * nmap.data[..., 0], g * nmap.data[..., 1]
    norm = jnp.sqrt(1 + sx * sx + sy * sy)
    n = jnp.stack([-sx, -sy, jnp.ones_like(sx)], axis=-1) / norm[..., None]
    return (n + 1) / 2
