"""Fresnel ringing of a bokeh texture as a fractional Fourier transform (thesis Sec. 5.2).

Fresnel diffraction is an FrFT (Pellat-Finet, Opt. Lett. 19, 1388 (1994); Ozaktas &
Mendlovic, "Fractional Fourier optics", JOSA A 12, 743 (1995); Ozaktas, Zalevsky, Kutay,
*The Fractional Fourier Transform* (Wiley 2001), ch. 9). In one dimension, with the field
f(x) on a plane and wavelength lambda, the Fresnel integral over a distance z,

    U(x') = (i lambda z)^(-1/2) int exp(i pi (x' - x)^2 / (lambda z)) f(x) dx,

becomes the FrFT of order a = 2 phi / pi (kernel exp(i pi (cot phi (xi^2 + u^2) - 2 csc phi
xi u)), see `frft`) once x = s1 xi and x' = s2 u with

    s1^2 / (lambda z) = cot phi,   s1 s2 / (lambda z) = csc phi   =>   s2 = s1 / cos phi,

and what is left is a quadratic phase exp(i pi tan phi u^2) on the output (a sphere of
radius z / sin^2 phi, invisible in intensity) and the amplitude (s1^2 / (lambda z))^(1/2) /
|A_phi|, so that

    |U(x')|^2 = cos phi |F^a g(x' cos phi / s1)|^2,     g(xi) = f(s1 xi).          (1)

On the package's centred grid (x_n = n / sqrt(N), Ozaktas normalization) N samples of pitch
dx put s1 = dx sqrt(N), hence

    tan(a pi / 2) = lambda z / (N dx^2),                                          (2)

and output sample k lies at x' = k dx / cos phi: the pattern comes out shrunk by cos phi in
pixels, so it is resampled by 1 / cos phi back onto the input grid, with the Jacobian
cos phi per axis (1) keeping the energy. The kernel is separable, so a 2-D aperture of any
shape takes `frft2` with the order (2) of each axis.

A defocused point light: the exit pupil (diameter P) sends a spherical wave to a focus at
distance R (working f-number N# = R / P); the sensor at dz from the focus sees the
geometric blur disc of diameter D = dz / N#. Substituting x -> x dz / R in the Fresnel
integral from the pupil to the sensor (pupil-sensor distance L = R +- dz) shows the field
on the sensor is the Fresnel propagation of the *blur disc* itself (plane illumination)
over z = dz L / R = D N# (1 +- D / P) (+ behind the focus, - in front of it), with Fresnel
number N_F = (D/2)^2 / (lambda z) ~ D / (4 lambda N#) (the pupil's own N_F). The default
drops the D / P term (a blur far smaller than the pupil, ~2 % here). Behind and in front of
focus give orders +a and -a, whose intensities agree for a real amplitude (|F^-a f| =
|F^a f|). Thesis-sized blur discs give a in 0.1 .. 0.2 (docs: FRFT.md Sec. 5).

`ringing` applies this to an intensity texture: amplitude sqrt(I) in, 2-D FrFT, |.|^2 out,
resampled onto the input grid. Units: lengths in mm, wavelengths in nm.
"""

from __future__ import annotations

import functools
import math
import warnings

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh._arrays import safe_div, safe_sqrt
from jaxbokeh.fourier._api import frft2

__all__ = [
    "ApertureFillWarning",
    "aperture_fill",
    "fresnel_alpha",
    "fresnel_distance",
    "fresnel_number",
    "regrid_alpha",
    "ringing",
]

#: intensity below this fraction of the maximum counts as outside the aperture
FILL_THRESHOLD = 1e-4
#: the largest share of the FrFT grid (per axis) the aperture may span without a warning
MAX_FILL = 0.5


class ApertureFillWarning(UserWarning):
    """The aperture spans more than about half the FrFT grid: the chirp FrFT loses accuracy
    and the ringing wraps around (zero-pad, `ringing(..., pad=2)`)."""


def _f(*xs):
    """Inputs as float arrays of one dtype (the widest enabled float; weak Python floats)."""
    arrays = [jnp.asarray(x) for x in xs]
    floats = [a.dtype for a in arrays if jnp.issubdtype(a.dtype, jnp.floating)]
    dtype = max(floats, key=lambda d: d.itemsize) if floats else jnp.asarray(1.0).dtype
    return [a.astype(dtype) for a in arrays]


def fresnel_distance(
    blur_diameter_mm: ArrayLike,
    f_number: ArrayLike,
    *,
    pupil_diameter_mm: ArrayLike | None = None,
    behind_focus: bool = True,
) -> Float[Array, " *shape"]:
    """Equivalent Fresnel distance z (mm) of a defocused point light's blur disc.

    z = dz L / R with dz = D N# the defocus: the field on the sensor is the blur disc
    (diameter D, plane illumination) propagated over z = D N# (1 +- D / P) (module
    docstring). Without `pupil_diameter_mm` (P) the D / P term is dropped: z = D N#.

    Args:
        blur_diameter_mm: geometric blur-disc diameter D on the sensor, mm.
        f_number: working f-number N# of the cone converging to the focus.
        pupil_diameter_mm: exit-pupil diameter P, mm (optional correction).
        behind_focus: the sensor lies behind the focus (diverging light, + sign).
    """
    d, n = _f(blur_diameter_mm, f_number)
    z = d * n
    if pupil_diameter_mm is not None:
        (p,) = _f(pupil_diameter_mm)
        z = z * (1 + (1 if behind_focus else -1) * d / p.astype(z.dtype))
    return z


def fresnel_number(
    blur_diameter_mm: ArrayLike, f_number: ArrayLike, wavelength_nm: ArrayLike, **kw
) -> Float[Array, " *shape"]:
    """Fresnel number N_F = (D / 2)^2 / (lambda z) of the blur disc, ~ D / (4 lambda N#).

    Keywords as in `fresnel_distance`. Large N_F (hundreds for real bokeh) means fringes
    crowded against the edge; the ringing order is tan(a pi / 2) = rho^2 / (N N_F) with
    rho = D / (2 dx) the blur radius in pixels on an N-pixel grid.
    """
    d, lam = _f(blur_diameter_mm, wavelength_nm)
    z = fresnel_distance(d, f_number, **kw)
    return (d / 2) ** 2 / (lam * 1e-6 * z)


def fresnel_alpha(
    blur_diameter_mm: ArrayLike,
    f_number: ArrayLike,
    wavelength_nm: ArrayLike,
    grid_pixels: int,
    pixel_pitch_mm: ArrayLike,
    *,
    pupil_diameter_mm: ArrayLike | None = None,
    behind_focus: bool = True,
) -> Float[Array, " *shape"]:
    """FrFT order that models the Fresnel ringing of a defocused point light's blur disc.

        a = (2 / pi) arctan(lambda z / (N dx^2)),   z = D N# (1 +- D / P)

    (Eq. (2) of the module docstring: Ozaktas & Mendlovic, JOSA A 12, 743 (1995);
    Pellat-Finet, Opt. Lett. 19, 1388 (1994)), i.e. tan(a pi / 2) = rho^2 / (N N_F). The
    FrFT of the sqrt-intensity texture at this order equals the Fresnel field up to a
    quadratic phase, with output pixel k at k dx / cos(a pi / 2) (`ringing` rescales).
    Monotone increasing in D, N# and lambda; a -> 0 as lambda -> 0 (geometric optics) and
    a -> 1 (far field) as lambda z >> N dx^2. Broadcasts (one order per wavelength);
    differentiable in every array argument.

    Args:
        blur_diameter_mm: geometric blur-disc diameter D on the sensor, mm.
        f_number: working f-number N# of the converging cone.
        wavelength_nm: wavelength lambda, nm.
        grid_pixels: samples N along the axis the order is for: the texture's width as
            passed to `ringing` (which converts to its padded grid, `regrid_alpha`).
        pixel_pitch_mm: sensor pixel pitch dx, mm.
        pupil_diameter_mm, behind_focus: see `fresnel_distance`.

    Returns:
        The order a in [0, 1).
    """
    lam, dx = _f(wavelength_nm, pixel_pitch_mm)
    z = fresnel_distance(
        blur_diameter_mm, f_number, pupil_diameter_mm=pupil_diameter_mm, behind_focus=behind_focus
    )
    t = lam * 1e-6 * z.astype(lam.dtype) / (grid_pixels * dx**2)
    return jnp.arctan(t) * (2 / math.pi)


def regrid_alpha(alpha: ArrayLike, grid_pixels: int, new_grid_pixels: int) -> Array:
    """The order with the same physics on a grid of `new_grid_pixels` samples (same pitch).

    tan(a' pi / 2) = tan(a pi / 2) N / N' (Eq. (2): lambda z / dx^2 is fixed), so zero
    padding lowers the order: a = 0.15 on 512 px is a' = 0.0765 on 1024 px.
    """
    (a,) = _f(alpha)
    t = jnp.tan(a * (math.pi / 2)) * (grid_pixels / new_grid_pixels)
    return jnp.arctan(t) * (2 / math.pi)


def _extent(mask: Array, axis: int) -> Array:
    """Number of rows (axis -2) or columns (-1) from the first to the last set one."""
    hit = jnp.any(mask, axis=axis)
    idx = jnp.arange(hit.shape[-1])
    first = jnp.min(jnp.where(hit, idx, hit.shape[-1]), axis=-1)
    last = jnp.max(jnp.where(hit, idx, -1), axis=-1)
    return jnp.maximum(last - first + 1, 0)


def aperture_fill(texture: Float[Array, "... h w"], grid: tuple[int, int] | None = None) -> Array:
    """Largest share of the grid, over both axes, the texture's support spans.

    The support is where the intensity exceeds `FILL_THRESHOLD` times the maximum (1 % in
    amplitude). `grid` = (rows, columns) of the FrFT grid (default the texture's own).
    Returns the maximum over leading axes, a scalar in [0, 1].
    """
    t = jnp.asarray(texture)
    rows, cols = t.shape[-2:] if grid is None else grid
    peak = jnp.max(t, axis=(-2, -1), keepdims=True)
    mask = t > FILL_THRESHOLD * peak
    fill = jnp.maximum(_extent(mask, -1) / rows, _extent(mask, -2) / cols)
    return jnp.max(fill)


def _warn_fill(fill, shape) -> None:
    fill = float(fill)
    if fill > MAX_FILL:
        warnings.warn(
            f"ringing: the aperture spans {fill:.0%} of the {shape[0]}x{shape[1]} FrFT grid "
            f"(more than about {MAX_FILL:.0%}): the FrFT loses accuracy and fringes wrap "
            "around; zero-pad it (pad=2)",
            ApertureFillWarning,
            stacklevel=3,
        )


def _padded(n: int, pad: int) -> int:
    return 2 * math.ceil(n * pad / 2)


def _lerp(x: Array, t: Array, axis: int) -> Array:
    """Linear interpolation of `x` along `axis` at fractional indices `t` (0 outside)."""
    n = x.shape[axis]
    i0 = jnp.floor(jax.lax.stop_gradient(t))
    w = t - i0
    i0 = i0.astype(jnp.int32)
    shape = [1] * x.ndim
    shape[axis] = t.shape[0]

    def tap(i):
        v = jnp.take(x, jnp.clip(i, 0, n - 1), axis=axis)
        return jnp.where(((i >= 0) & (i < n)).reshape(shape), v, 0)

    w = w.reshape(shape).astype(x.dtype)
    return (1 - w) * tap(i0) + w * tap(i0 + 1)


def _rescale(intensity: Array, cos_y: Array, cos_x: Array) -> Array:
    """FrFT-grid intensity (pitch dx / cos) back onto the dx grid: pixel n (centred) reads
    the FrFT output at n cos, bilinearly, times the Jacobian cos_y cos_x (Eq. (1))."""
    ny, nx = intensity.shape

    def coords(n, c):
        return n // 2 + (jnp.arange(n) - n // 2).astype(c.dtype) * c

    out = _lerp(_lerp(intensity, coords(nx, cos_x), -1), coords(ny, cos_y), -2)
    return out * (cos_y * cos_x).astype(out.dtype)


def _one(texture: Array, alpha: Array, pad: int, conserve: bool, crop: bool) -> Array:
    h, w = texture.shape
    hp, wp = _padded(h, pad), _padded(w, pad)
    oy, ox = (hp - h) // 2, (wp - w) // 2
    amp = jnp.pad(safe_sqrt(texture), ((oy, hp - h - oy), (ox, wp - w - ox)))
    # the order is for the texture's width; the same physics on each padded axis (Eq. 2)
    ay, ax = regrid_alpha(alpha, w, hp), regrid_alpha(alpha, w, wp)
    field = frft2(amp, jnp.stack([ay, ax]).astype(texture.dtype))
    inten = jnp.real(field) ** 2 + jnp.imag(field) ** 2
    half = math.pi / 2
    out = _rescale(inten, jnp.cos(ay * half), jnp.cos(ax * half))
    if conserve:  # bilinear resampling is not flux-exact (~1e-4); restore the FrFT's sum
        total = jnp.sum(out)
        ok = total > 0
        out = out * safe_div(jnp.sum(inten), total, ok, fill=1)
    return out[oy : oy + h, ox : ox + w] if crop else out


@functools.partial(jax.jit, static_argnames=("pad", "conserve", "crop"))
def _ringing(texture, alpha, pad, conserve, crop):
    lead = jnp.broadcast_shapes(texture.shape[:-2], alpha.shape)
    tex = jnp.broadcast_to(texture, (*lead, *texture.shape[-2:]))
    a = jnp.broadcast_to(alpha, lead).reshape(-1)
    flat = tex.reshape(-1, *texture.shape[-2:])
    out = jax.vmap(lambda t, b: _one(t, b, pad, conserve, crop))(flat, a)
    return out.reshape(*lead, *out.shape[-2:])


def ringing(
    texture: Float[Array, "... h w"],
    alpha: ArrayLike,
    *,
    pad: int | None = 2,
    conserve: bool = True,
    crop: bool = True,
) -> Float[Array, "... h w"]:
    """Fresnel ringing of an intensity texture: |F^a sqrt(I)|^2 on the input pixel grid.

    1. amplitude sqrt(I) (Fresnel acts on the field; I <= 0 gives 0, with a zero
       derivative there: the true derivative of sqrt is infinite at 0);
    2. zero padding to `pad` times the size per axis (centred; even sizes), so that the
       aperture spans at most half the FrFT grid, where the chirp FrFT is accurate and the
       fringes have room. The order `alpha` is for the texture's own width W (what
       `fresnel_alpha(..., grid_pixels=W, ...)` returns); each padded axis of Np samples
       gets `regrid_alpha(alpha, W, Np)`, the same lambda z / dx^2 (module Eq. (2));
    3. `frft2` (Ozaktas chirp method), intensity |.|^2 out;
    4. the FrFT's output pixel k sits at k dx / cos(a pi / 2) (Eq. (1)): every input pixel
       centre n (centred index) reads the FrFT intensity at n cos(a pi / 2) by bilinear
       interpolation (separable, zero outside), times cos(a_y pi / 2) cos(a_x pi / 2)
       (the Jacobian: energy per pixel stays energy per pixel);
    5. Parseval: the FrFT is unitary, so sum |F^a sqrt(I)|^2 = sum I (~1e-13 relative in
       float64, ~1e-7 in float32); bilinear resampling onto a grid 1 / cos finer is not
       flux-exact (a beat of period ~1 / (1 - cos) px, ~1e-4 relative in the total), so
       with `conserve` one global factor restores the FrFT's total. Energy diffracted
       outside the texture's window is dropped by `crop` (none for apertures spanning
       <= half the window: the FrFT spreads a band-limited texture by at most
       tan(a pi / 2) W / 2 px).

    Orders in [0, 1) (a = 0 returns the texture to rounding; the sign of a does not change
    the intensity of a real amplitude). jit-compatible (`pad`, `conserve`, `crop` static)
    and differentiable in `texture` and `alpha`. One order per wavelength: `alpha` of shape
    (L,) with a texture stack (L, H, W) (any broadcastable leading shapes). Warns
    (`ApertureFillWarning`) when the support spans more than half the FrFT grid (only
    possible with `pad` 1 or None); under an outer jit the check runs as a debug callback.

    Args:
        texture: intensity (energy per pixel), real, (..., H, W).
        alpha: FrFT order(s) for the texture's width, broadcast against the leading axes.
        pad: padding factor per axis (integer >= 1; None or 1: no padding).
        conserve: rescale to the FrFT's total energy (see 5).
        crop: return the (H, W) window (else the padded grid, same pitch and centre).

    Returns:
        The ringing intensity, texture's dtype, (..., H, W) (or padded with crop=False).
    """
    pad = 1 if not pad else int(pad)
    if pad < 1:
        raise ValueError(f"ringing: pad must be an integer >= 1 or None, got {pad}")
    texture = jnp.asarray(texture)
    if not jnp.issubdtype(texture.dtype, jnp.floating):
        texture = texture.astype(float)
    if texture.ndim < 2:
        raise ValueError(f"ringing needs an (..., H, W) texture, got shape {texture.shape}")
    alpha = jnp.asarray(alpha).astype(texture.dtype)
    shape = (_padded(texture.shape[-2], pad), _padded(texture.shape[-1], pad))
    fill = aperture_fill(texture, shape)
    if isinstance(fill, jax.core.Tracer):
        jax.debug.callback(functools.partial(_warn_fill, shape=shape), fill)
    else:
        _warn_fill(fill, shape)
    return _ringing(texture, alpha, pad, conserve, crop)
