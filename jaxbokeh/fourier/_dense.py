"""Dense FrFT operators: the chirp pipeline as a matrix, and the thesis's sampled kernel.

* `frft_matrix(n, a)`: M with M @ x == chirp_frft(x, a), built by running the Ozaktas
  pipeline on the identity. It is the same discretization (so it agrees with the default
  method to rounding), O(N^3) to apply but GEMM-shaped, which suits a GPU at N <= 1024 and
  many images sharing one order. Always applied with `precision=HIGHEST`: the default
  precision rounds float32 GEMM inputs to TF32 on A100/H100 (~1e-3 error).
* `direct_matrix(n, a, oversample)`: the kernel of Eq. (6)-(7) sampled on the grid,
  K[k, m] = A_phi exp(i pi (cot phi (u_k^2 + x_m^2) - 2 csc phi u_k x_m)) dx, with the input
  linearly interpolated `oversample`-fold (the GPU bilinear taps of the thesis). A
  benchmark baseline only: below |a| = 0.5 the kernel's phase advances by up to
  pi cot(|a| pi / 4) per sample (12.7 pi at a = 0.1), so it aliases unless oversampled
  that much, and linear taps cap the error near 1e-4 even then. Undefined at even orders.
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex

from jaxbokeh.fourier._chirp import chirp_frft
from jaxbokeh.fourier._grid import check_length, complex_dtype, real_dtype
from jaxbokeh.fourier.closed_forms import wrap_order

__all__ = ["apply_matrix", "direct_matrix", "frft_matrix"]


@functools.partial(jax.jit, static_argnames=("n", "dtype"))
def frft_matrix(n: int, alpha, dtype=jnp.complex64) -> Complex[Array, "n n"]:
    """The N x N matrix of the default (Ozaktas) FrFT of order alpha: out = M @ x."""
    check_length(n)
    eye = jnp.eye(n, dtype=complex_dtype(dtype))
    return chirp_frft(eye, alpha).T  # row j of chirp_frft(eye) is F^a e_j, a column of M


def apply_matrix(m: Complex[Array, "n n"], x: Array, axis: int = -1) -> Array:
    """m applied along `axis` of x (full float32/float64 GEMM precision, never TF32)."""
    x = jnp.moveaxis(x, axis, -1)
    out = jnp.einsum("...j,kj->...k", x, m, precision=jax.lax.Precision.HIGHEST)
    return jnp.moveaxis(out, -1, axis)


@functools.partial(jax.jit, static_argnames=("n", "oversample", "dtype"))
def direct_matrix(n: int, alpha, oversample: int = 1, dtype=jnp.complex64) -> Array:
    """Sampled kernel acting on the input interpolated `oversample`-fold (see module doc).

    Returned as the N x N matrix (kernel on the fine grid times the linear-interpolation
    matrix), so that out = K @ x. alpha must not be an even integer.
    """
    check_length(n)
    cdt = complex_dtype(dtype)
    rdt = real_dtype(cdt)
    phi = wrap_order(jnp.asarray(alpha, rdt)) * (np.pi / 2)
    cot, csc = jnp.cos(phi) / jnp.sin(phi), 1 / jnp.sin(phi)
    k = oversample
    u = (jnp.arange(n, dtype=rdt) - n // 2) / math.sqrt(n)
    x = (jnp.arange(n * k, dtype=rdt) / k - n // 2) / math.sqrt(n)  # fine input positions
    ph = np.pi * (cot * (u[:, None] ** 2 + x[None, :] ** 2) - 2 * csc * u[:, None] * x[None, :])
    amp = jnp.sqrt(jax.lax.complex(jnp.ones_like(cot), -cot)) / (k * math.sqrt(n))
    kern = amp * jax.lax.complex(jnp.cos(ph), jnp.sin(ph))
    return kern @ jnp.asarray(_linear_taps(n, k), cdt)


def _linear_taps(n: int, k: int) -> np.ndarray:
    """(N k) x N matrix of periodic linear interpolation at positions m / k."""
    pos = np.arange(n * k) / k
    lo = np.floor(pos).astype(int)
    w = pos - lo
    taps = np.zeros((n * k, n))
    taps[np.arange(n * k), lo % n] += 1 - w
    taps[np.arange(n * k), (lo + 1) % n] += w
    return taps
