"""The observation model: what a camera does to the render before it is a target pixel.

    render (energy per sensor pixel)
      -> resample onto the target grid (shift, rotation about the centre, scale; bilinear,
         times the pixel-area ratio so the flux is kept)
      -> Gaussian blur (sigma in target px; separable, a normalised sampled kernel)
      -> exposure * x + background                 (linear target units)
      -> camera response (linear | sRGB | gamma g; encoded responses clipped to [0, 1])
      -> block average by `bin` (coarse stages of a fit)

Pixel coordinates are index coordinates: the centre of pixel (row i, column j) is at
(x, y) = (j, i), +x right, +y down (rows), as NumPy and scikit-image index. Every step is
pure and differentiable with respect to the `Observation` leaves.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh.render import Sensor

__all__ = [
    "Observation",
    "bin_image",
    "decode_response",
    "encode_response",
    "gaussian_blur",
    "observe",
    "resample",
    "srgb_decode",
    "srgb_encode",
]

_SRGB_T = 0.0031308  # IEC 61966-2-1: linear threshold of the encode
_SRGB_V = 0.04045  # ... and of the decode (12.92 * _SRGB_T)


class Observation(eqx.Module):
    """The nuisance values of one observation (every field a scalar leaf, fittable).

    exposure: gain from render energy per pixel to linear target units; background:
    additive level (linear target units); shift_x_px, shift_y_px: where the sensor centre
    moves on the target (target px, +x right, +y down); rotation_deg: counter-clockwise
    as displayed (row 0 at the top), about the sensor centre; scale: target px per render
    px beyond the pitch ratio; blur_px: Gaussian sigma in target px (0: none)."""

    exposure: Float[ArrayLike, ""] = 1.0
    background: Float[ArrayLike, ""] = 0.0
    shift_x_px: Float[ArrayLike, ""] = 0.0
    shift_y_px: Float[ArrayLike, ""] = 0.0
    rotation_deg: Float[ArrayLike, ""] = 0.0
    scale: Float[ArrayLike, ""] = 1.0
    blur_px: Float[ArrayLike, ""] = 0.0


def _bilinear(image, u, v):
    """image sampled at continuous index coordinates (u column, v row), 0 outside."""
    h, w = image.shape
    j0, i0 = jnp.floor(u), jnp.floor(v)
    fu, fv = u - j0, v - i0
    j0, i0 = j0.astype(jnp.int32), i0.astype(jnp.int32)

    def at(i, j):
        ok = (i >= 0) & (i < h) & (j >= 0) & (j < w)
        return jnp.where(ok, image[jnp.clip(i, 0, h - 1), jnp.clip(j, 0, w - 1)], 0)

    top = (1 - fu) * at(i0, j0) + fu * at(i0, j0 + 1)
    bottom = (1 - fu) * at(i0 + 1, j0) + fu * at(i0 + 1, j0 + 1)
    return (1 - fv) * top + fv * bottom


def resample(
    image: Float[Array, "h w"],
    obs: Observation,
    target_shape: tuple[int, int],
    *,
    source_centre_px: tuple[float, float] | None = None,
    target_centre_px: tuple[float, float] | None = None,
    pitch_ratio: float | Float[ArrayLike, ""] = 1.0,
) -> Float[Array, "H W"]:
    """`image` (energy per source pixel) on the target grid: the source centre pixel
    `source_centre_px` (x, y; default the middle, ((w - 1) / 2, (h - 1) / 2)) lands at
    `target_centre_px` + (shift_x_px, shift_y_px), the image turned by rotation_deg
    (counter-clockwise as displayed) and magnified by m = scale * pitch_ratio target px
    per source px (pitch_ratio = source pitch / target pitch). Each target pixel takes the
    bilinear value at its centre's pre-image times 1 / m^2 (the pixel-area ratio), so the
    sum is kept under scale for images smooth on the pixel scale; outside the source: 0.

    The inverse map of target centre (x, y): d = (x, y) - centre - shift,
    source = source_centre + R(-theta) d / m, with R(-theta) = [[c, -s], [s, c]] in
    these y-down coordinates (a counter-clockwise turn on screen)."""
    dtype = image.dtype
    h, w = image.shape
    H, W = (int(n) for n in target_shape)
    sc = ((w - 1) / 2, (h - 1) / 2) if source_centre_px is None else source_centre_px
    tc = ((W - 1) / 2, (H - 1) / 2) if target_centre_px is None else target_centre_px
    f = lambda x: jnp.asarray(x, dtype)  # noqa: E731
    x = jnp.arange(W, dtype=dtype)[None, :]
    y = jnp.arange(H, dtype=dtype)[:, None]
    dx = x - f(tc[0]) - f(obs.shift_x_px)
    dy = y - f(tc[1]) - f(obs.shift_y_px)
    theta = jnp.deg2rad(f(obs.rotation_deg))
    c, s = jnp.cos(theta), jnp.sin(theta)
    m = f(obs.scale) * f(pitch_ratio)
    u = f(sc[0]) + (c * dx - s * dy) / m
    v = f(sc[1]) + (s * dx + c * dy) / m
    return _bilinear(image, u, v) / (m * m)


def _gaussian_matrix(n: int, sigma, dtype):
    """(n, n) Toeplitz matrix of the sampled Gaussian exp(-k^2 / 2 sigma^2), normalised
    by its sum over all lags k in [-(n - 1), n - 1] (so flux leaves only through the
    edges); sigma = 0 (or below): the identity, with a zero derivative there."""
    k = jnp.arange(n, dtype=dtype)
    lag = k[:, None] - k[None, :]
    pos = sigma > 0
    s = jnp.where(pos, sigma, 1)
    kern = lambda d: jnp.exp(-0.5 * (d / s) ** 2)  # noqa: E731
    z = 1 + 2 * jnp.sum(kern(k[1:]))
    return jnp.where(pos, kern(lag) / z, (lag == 0).astype(dtype))


def gaussian_blur(image: Float[Array, "H W"], sigma_px: Float[ArrayLike, ""]) -> Array:
    """Separable Gaussian blur of sigma `sigma_px` (px) with the normalised sampled
    kernel g_k = exp(-k^2 / 2 sigma^2) / sum_k exp(...), applied as K_rows @ image @
    K_cols^T (no truncation; dense (n, n) matrices: cheap at fit sizes). sigma = 0 is
    exactly the identity. Note that below ~0.5 px the sampled kernel tends to the
    identity faster than sigma^2 (its variance is not sigma^2), and its derivative in
    sigma vanishes at 0: start a fitted blur at >= 0.5 px."""
    dtype = image.dtype
    sigma = jnp.asarray(sigma_px, dtype)
    kr = _gaussian_matrix(image.shape[0], sigma, dtype)
    kc = _gaussian_matrix(image.shape[1], sigma, dtype)
    return kr @ image @ kc.T


def srgb_encode(x: Array) -> Array:
    """IEC 61966-2-1 sRGB encode of linear x (not clipped): 12.92 x up to 0.0031308,
    else 1.055 x^(1/2.4) - 0.055; the power is taken of a safe input (finite derivative
    everywhere, the linear branch's below the threshold)."""
    above = x > _SRGB_T
    xs = jnp.where(above, x, _SRGB_T)
    return jnp.where(above, 1.055 * xs ** (1 / 2.4) - 0.055, 12.92 * x)


def srgb_decode(v: Array) -> Array:
    """Inverse of `srgb_encode` (the IEC 61966-2-1 decode)."""
    above = v > _SRGB_V
    vs = jnp.where(above, v, _SRGB_V)
    return jnp.where(above, ((vs + 0.055) / 1.055) ** 2.4, v / 12.92)


def encode_response(x: Array, response: str = "linear", gamma: float = 2.2) -> Array:
    """Linear light x -> target values: "linear" (unchanged), "srgb" (`srgb_encode`) or
    "gamma" (x^(1/g), 0 for x <= 0, with a safe input); encoded responses are clipped to
    [0, 1] as an 8-bit camera file is."""
    if response == "linear":
        return x
    if response == "srgb":
        y = srgb_encode(x)
    elif response == "gamma":
        pos = x > 0
        y = jnp.where(pos, jnp.where(pos, x, 1) ** (1 / gamma), 0)
    else:
        raise ValueError(f"response: expected linear, srgb or gamma, got {response!r}")
    return jnp.clip(y, 0, 1)


def decode_response(v: Array, response: str = "linear", gamma: float = 2.2) -> Array:
    """Inverse of `encode_response` on [0, 1] (target values -> linear light)."""
    if response == "linear":
        return v
    if response == "srgb":
        return srgb_decode(v)
    if response == "gamma":
        return jnp.maximum(v, 0) ** gamma
    raise ValueError(f"response: expected linear, srgb or gamma, got {response!r}")


def bin_image(image: Array, b: int) -> Array:
    """Mean over b x b blocks (the last partial rows and columns dropped)."""
    b = int(b)
    if b == 1:
        return image
    if b < 1:
        raise ValueError(f"bin: expected an integer >= 1, got {b}")
    h, w = image.shape[0] // b, image.shape[1] // b
    if h < 1 or w < 1:
        raise ValueError(f"bin: {b} is larger than the image {image.shape}")
    return image[: h * b, : w * b].reshape(h, b, w, b).mean(axis=(1, 3))


def observe(
    render_image: Float[Array, "h w"],
    obs: Observation,
    *,
    sensor: Sensor,
    target_shape: tuple[int, int] | None = None,
    target_pitch_mm: float | None = None,
    target_centre_px: tuple[float, float] | None = None,
    response: str = "linear",
    gamma: float = 2.2,
    bin: int = 1,  # noqa: A002 (the FitSpec stage's name)
) -> Float[Array, "H W"]:
    """The target-grid image a camera records of `render_image` (energy per pixel of
    `sensor`), in target units: resample (`resample`), blur (`gaussian_blur`),
    exposure * x + background, the response (`encode_response`), then `bin_image`.

    Args:
        render_image: the render (`jaxbokeh.scene.render_scene`), on `sensor`'s grid.
        obs: the nuisance values.
        sensor: the render's sensor (its shape and pitch).
        target_shape: (H, W) of the target (default: the sensor's shape).
        target_pitch_mm: the target's pixel pitch (default: the sensor's).
        target_centre_px: (x, y) index coordinates where the sensor centre lands before
            the shift (default: the target's middle, ((W - 1) / 2, (H - 1) / 2)).
        response, gamma: the camera response (`encode_response`).
        bin: block-average factor (1: full resolution).
    """
    dtype = render_image.dtype
    shape = tuple(sensor.shape) if target_shape is None else tuple(target_shape)
    ratio = 1.0 if target_pitch_mm is None else jnp.asarray(sensor.pitch, dtype) / target_pitch_mm
    x = resample(render_image, obs, shape, target_centre_px=target_centre_px, pitch_ratio=ratio)
    x = gaussian_blur(x, obs.blur_px)
    x = jnp.asarray(obs.exposure, dtype) * x + jnp.asarray(obs.background, dtype)
    return bin_image(encode_response(x, response, gamma), bin)
