"""Public entry points: `frft` (one axis) and `frft2` (separable 2-D), four methods."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Complex, Inexact

from jaxbokeh.fourier._candan import candan_frft
from jaxbokeh.fourier._chirp import chirp_frft, chirp_frft2
from jaxbokeh.fourier._dense import apply_matrix, direct_matrix, frft_matrix
from jaxbokeh.fourier._grid import as_complex, check_length, table_dtype

__all__ = ["METHODS", "frft", "frft2"]

METHODS = ("chirp", "matrix", "direct", "dfrft")


def _order(alpha, dtype) -> Array:
    """The order in the tables' dtype (`table_dtype`: the wider of the data's and the
    order's, so a float64 order is not rounded for complex64 data). Rounding a = 1.3 to
    float32 alone shifts the phase of Hermite-Gauss mode n by n pi/2 x 4.8e-8, 3e-5 rad at
    n = 400 on a 1024 grid."""
    alpha = jnp.asarray(alpha)
    if alpha.shape != ():
        raise ValueError(f"the order must be a scalar, got shape {alpha.shape}")
    return alpha.astype(table_dtype(dtype, alpha.dtype))


def _check_devices(devices) -> None:
    if devices is not None and (
        isinstance(devices, bool) or not isinstance(devices, int) or devices < 1
    ):
        raise ValueError(f"devices must be a positive integer or None, got {devices!r}")


def _last_axis(
    x: Array,
    alpha: Array,
    method: str,
    oversample: int,
    block_elems: int | None = None,
    devices: int | None = 1,
) -> Array:
    n = x.shape[-1]
    check_length(n)
    _check_devices(devices)
    if method == "chirp":
        return chirp_frft(x, alpha, block_elems, devices)
    if method == "dfrft":
        return candan_frft(x, alpha)
    if method == "matrix":
        return apply_matrix(frft_matrix(n, alpha, x.dtype), x)
    if method == "direct":
        return apply_matrix(direct_matrix(n, alpha, oversample, x.dtype), x)
    raise ValueError(f"unknown FrFT method {method!r}; expected one of {METHODS}")


@functools.partial(
    jax.jit, static_argnames=("axis", "method", "oversample", "block_elems", "devices")
)
def frft(
    x: Inexact[Array, ...],
    alpha: ArrayLike,
    axis: int = -1,
    *,
    method: str = "chirp",
    oversample: int = 1,
    block_elems: int | None = None,
    devices: int | None = 1,
) -> Complex[Array, ...]:
    """Fractional Fourier transform of order `alpha` along `axis` (batched over the rest).

    F^a f(u) = A_phi int exp(i pi (cot phi (x^2 + u^2) - 2 csc phi x u)) f(x) dx,
    phi = a pi / 2, A_phi = sqrt(1 - i cot phi), on the centred grid n = -N/2 .. N/2-1,
    x_n = n / sqrt(N) (Ozaktas normalization; N even). Order 0 is the identity, order 1
    the centred unitary DFT `fftshift(fft(ifftshift(x))) / sqrt(N)`, order 2 the parity
    x[-n], period 4, F^a F^b = F^(a+b).

    Args:
        x: real or complex samples; float32/complex64 give complex64, float64/complex128
            complex128.
        alpha: scalar order (any real; traced and differentiable, no Python branching).
        axis: the axis to transform.
        method: "chirp" (default) Ozaktas et al. 1996, O(N log N), exact at integer orders;
            "matrix" the same discretization as a dense N x N operator (GEMM, HIGHEST
            precision); "direct" the sampled kernel of the thesis (baseline only: aliased
            below |a| = 0.5 unless `oversample` is large; undefined at even orders);
            "dfrft" Candan's eigenvector DFrFT (exactly unitary, not Fresnel-accurate).
        oversample: input interpolation factor of "direct" (linear taps, as GPU textures).
        block_elems: "chirp" transforms rows in blocks of about this many samples
            (default 8192, the fastest on XLA:CPU; a speed knob, results identical).
        devices: "chirp" on XLA:CPU shares the row blocks out over this many host devices
            (None: every local one, see `jaxbokeh.use_cpu_cores`; XLA:CPU runs an FFT on
            one core). A speed knob: the result is the same bitwise for any count (d/da
            to rounding); the output is then sharded over the devices, and inputs must
            not be committed to one device.

    Returns:
        Complex array of x's shape. Accuracy (chirp): relative L2 ~2e-7 (complex64) and
        ~1e-14 (complex128) on inputs whose Wigner distribution stays inside the circle of
        diameter sqrt(N) (Gaussians, Hermite-Gauss n <= 0.4 N, apertures with edges softer
        than ~1.5 px); harder edges are limited by their sampling, not by the method.
    """
    x = as_complex(x)
    alpha = _order(alpha, x.dtype)
    x = jnp.moveaxis(x, axis, -1)
    out = _last_axis(x, alpha, method, oversample, block_elems, devices)
    return jnp.moveaxis(out, -1, axis)


@functools.partial(jax.jit, static_argnames=("method", "oversample", "block_elems", "devices"))
def frft2(
    x: Inexact[Array, "... ny nx"],
    alpha: ArrayLike,
    *,
    method: str = "chirp",
    oversample: int = 1,
    block_elems: int | None = None,
    devices: int | None = 1,
) -> Complex[Array, "... ny nx"]:
    """Separable 2-D FrFT over the last two axes: `frft` along -1, then along -2.

    `alpha` is a scalar (same order on both axes) or a pair (alpha_y, alpha_x) for axes
    (-2, -1). Other arguments as in `frft`.
    """
    x = as_complex(x)
    if x.ndim < 2:
        raise ValueError(f"frft2 needs at least 2 dimensions, got shape {x.shape}")
    alpha = jnp.asarray(alpha)
    if alpha.shape == ():
        alpha = jnp.stack([alpha, alpha])
    if alpha.shape != (2,):
        raise ValueError(f"frft2 order must be a scalar or a pair, got shape {alpha.shape}")
    ay, ax = _order(alpha[0], x.dtype), _order(alpha[1], x.dtype)
    if method == "chirp":  # the second pass over column slabs, no whole-array transposes
        _check_devices(devices)
        return chirp_frft2(x, ay, ax, block_elems, devices)
    out = _last_axis(x, ax, method, oversample, block_elems, devices)
    out = jnp.swapaxes(out, -1, -2)
    return jnp.swapaxes(_last_axis(out, ay, method, oversample, block_elems, devices), -1, -2)
