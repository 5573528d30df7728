"""Height fields of the virtual grinder: the surface error h(x, y) and the dust transmission.

Units, stated once for `jaxbokeh.grinder`: positions x, y and the clear radius in mm, in the
surface's local frame (vertex at the origin, +z along the axis from object to sensor);
heights in nm along +z, so the imperfect surface is z = sag(x, y) + 1e-6 h(x, y) (mm);
slopes dz/dx, dz/dy are dimensionless (mm per mm): s = 1e-6 dh/dx with dh/dx in nm/mm.
Transmission is a factor in [0, 1] (dust and fungus on the surface).

A height field is an `AbstractHeightField`: `evaluate(x, y, radius) -> (h, t)` over a
surface of clear radius `radius` (mm). It is a smooth, deterministic function of position
(its random structure comes from a fixed PRNG key), so the analytic mode differentiates it
exactly (`analytic_slope`, forward-mode autodiff) and a texture sampled from it
(`jaxbokeh.grinder.normal_map`) agrees with it at the grid nodes. Library code takes its
dtype from (x, y): a field's parameters are cast to it.
"""

from __future__ import annotations

import abc
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.random as jr
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh._arrays import (  # _cast: also imported by grinder/_params.py
    as_leaf as _leaf,
    cast_floating as _cast,
    coords as _coords,
    safe_div as _safe_div,
    safe_sqrt as _safe_sqrt,
)

__all__ = [
    "NM_PER_MM",
    "AbstractHeightField",
    "SinusoidalRing",
    "analytic_slope",
    "height",
    "transmission",
]

NM_PER_MM = 1e6  # heights in nm, lengths in mm: slope = (dh/dx in nm/mm) / NM_PER_MM


def _polar(x, y):
    """(r, theta, r^2) with theta = atan2(y, x); r = 0 gives theta = 0 and zero gradients."""
    r2 = x * x + y * y
    ok = r2 > 0
    theta = jnp.arctan2(jnp.where(ok, y, 0), jnp.where(ok, x, 1))
    return _safe_sqrt(r2), theta, r2


def _draws(key, tag: int, uniform_shapes, normal_shapes, dtype):
    """Fixed random draws of one component: U[0, 1) arrays of `uniform_shapes` and N(0, 1)
    arrays of `normal_shapes` (Box-Muller), from one float32 call on fold_in(key, tag)
    (one threefry graph per component keeps compiling cheap; float32 then cast, so the
    pattern is the same in every precision)."""
    sizes_u = [math.prod(s) for s in uniform_shapes]
    sizes_n = [math.prod(s) for s in normal_shapes]
    pairs = (sum(sizes_n) + 1) // 2
    u = jr.uniform(jr.fold_in(key, tag), (sum(sizes_u) + 2 * pairs,), jnp.float32)
    out, start = [], 0
    for shape, size in zip(uniform_shapes, sizes_u, strict=True):
        out.append(u[start : start + size].reshape(shape).astype(dtype))
        start += size
    a, b = u[start : start + pairs], u[start + pairs : start + 2 * pairs]
    rad = jnp.sqrt(-2 * jnp.log1p(-a))  # 1 - a in (0, 1]: finite
    gauss = jnp.concatenate([rad * jnp.cos(2 * math.pi * b), rad * jnp.sin(2 * math.pi * b)])
    start = 0
    for shape, size in zip(normal_shapes, sizes_n, strict=True):
        out.append(gauss[start : start + size].reshape(shape).astype(dtype))
        start += size
    return out


def _bilinear(img, fx, fy):
    """Bilinear interpolation of img[..., rows, cols, *channels] at fractional (column fx,
    row fy) indices, clamped to the image (edge values extend beyond it)."""
    rows, cols = img.shape[0], img.shape[1]
    fx = jnp.clip(fx, 0, cols - 1)
    fy = jnp.clip(fy, 0, rows - 1)
    j = jnp.clip(jnp.floor(fx), 0, cols - 2).astype(jnp.int32)
    i = jnp.clip(jnp.floor(fy), 0, rows - 2).astype(jnp.int32)
    extra = (None,) * (img.ndim - 2)
    tx = (fx - j.astype(fx.dtype))[(..., *extra)]
    ty = (fy - i.astype(fy.dtype))[(..., *extra)]
    top = img[i, j] * (1 - tx) + img[i, j + 1] * tx
    bottom = img[i + 1, j] * (1 - tx) + img[i + 1, j + 1] * tx
    return top * (1 - ty) + bottom * ty


class AbstractHeightField(eqx.Module):
    """A surface error: height h(x, y) (nm) and transmission t(x, y) in [0, 1]."""

    @abc.abstractmethod
    def evaluate(
        self, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"], radius
    ) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"]]:
        """(h, t) at points (x, y) (mm) of a surface of clear radius `radius` (mm): height in
        nm and transmission; the dtype of x and y."""

    def height_and_slope(self, x, y, radius) -> tuple[Array, Array, Array, Array]:
        """(h, dh/dx, dh/dy, t) (nm, nm/mm, 1) at points (x, y) (mm) already of one floating
        dtype: by default forward-mode autodiff of `evaluate`; a field with a closed-form
        slope overrides it (`GrinderParams`: its rings)."""
        return _jvp_slope(lambda x, y: self.evaluate(x, y, radius), x, y)


def _jvp_slope(evaluate, x, y):
    """(h, dh/dx, dh/dy, t) of evaluate(x, y) -> (h, t), by two forward-mode tangents (each
    output depends only on its own point, so a tangent of ones gives every partial)."""
    one, zero = jnp.ones_like(x), jnp.zeros_like(x)
    (h, t), (hx, _) = jax.jvp(evaluate, (x, y), (one, zero))
    _, (hy, _) = jax.jvp(evaluate, (x, y), (zero, one))
    return h, hx, hy, t


class SinusoidalRing(AbstractHeightField):
    """One sinusoidal ring pattern, h = amplitude sin(2 pi r / period + phase) (nm).

    The analytic reference of the grinder's tests: dh/dr = amplitude (2 pi / period)
    cos(2 pi r / period + phase), so the slope is 1e-6 dh/dr (x / r, y / r). At r = 0 the
    field has a cone point unless cos(phase) = 0; its slope there is reported as 0.
    `amplitude` in nm, `period` in mm, `phase` in radians; transmission is 1.
    """

    amplitude: Float[Array, ""]
    period: Float[Array, ""]
    phase: Float[Array, ""]

    def __init__(self, amplitude=10.0, period=0.5, phase=0.0):
        self.amplitude = _leaf(amplitude)
        self.period = _leaf(period)
        self.phase = _leaf(phase)

    def evaluate(self, x, y, radius):
        x, y, dtype = _coords(x, y)
        p = _cast(self, dtype)
        r, _, _ = _polar(x, y)
        h = p.amplitude * jnp.sin(2 * math.pi * _safe_div(r, p.period) + p.phase)
        return h, jnp.ones_like(h)


@eqx.filter_jit
def _evaluate(field, x, y, radius):
    return field.evaluate(x, y, radius)


def height(
    field: AbstractHeightField, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"], radius
) -> Float[Array, "*shape"]:
    """Height h(x, y) in nm at points (x, y) (mm) of a surface of clear radius `radius` (mm)."""
    return _evaluate(field, jnp.asarray(x), jnp.asarray(y), _leaf(radius))[0]


def transmission(
    field: AbstractHeightField, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"], radius
) -> Float[Array, "*shape"]:
    """Transmission in [0, 1] (dust and fungus) at points (x, y) (mm)."""
    return _evaluate(field, jnp.asarray(x), jnp.asarray(y), _leaf(radius))[1]


def analytic_slope(
    field: AbstractHeightField, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"], radius
) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"], Float[Array, "*shape"]]:
    """Slopes (dz/dx, dz/dy) of the height error (dimensionless) and the transmission.

    sx = 1e-6 dh/dx, sy = 1e-6 dh/dy with h in nm and x, y in mm, from
    `field.height_and_slope` (forward-mode autodiff of `field.evaluate`, or the field's
    closed form). Finite everywhere, r = 0 included.
    """
    return _analytic_slope(field, jnp.asarray(x), jnp.asarray(y), _leaf(radius))


@eqx.filter_jit
def _analytic_slope(field, x, y, radius):
    x, y, _ = _coords(x, y)
    _, hx, hy, t = field.height_and_slope(x, y, radius)
    return hx / NM_PER_MM, hy / NM_PER_MM, t
