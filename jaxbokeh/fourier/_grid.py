"""The centred grid, the centred unitary DFT, parity, and dtype/axis plumbing.

Convention (Ozaktas et al. 1996, the one fracF.m and torch-frft use): an even number N of
samples at n = -N/2 .. N/2-1, array index i = n + N/2, dimensionless position
x_n = n / sqrt(N), so time and frequency both span sqrt(N). The centred unitary DFT

    (F x)[k] = N^(-1/2) sum_n x[n] exp(-2 pi i k n / N),   k, n centred,

equals `fftshift(fft(ifftshift(x))) / sqrt(N)`; here the two shifts are folded into the
modulations (-1)^i (even N), so no roll is ever done.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Inexact

__all__ = [
    "centred_dft",
    "centred_grid",
    "centred_idft",
    "parity",
]


def complex_dtype(dtype) -> np.dtype:
    """The complex dtype a transform of `dtype` data returns (float32 -> complex64, ...)."""
    dtype = np.dtype(dtype)
    if jnp.issubdtype(dtype, jnp.complexfloating):
        return dtype
    if dtype == np.float64:
        return np.dtype(np.complex128)
    if jnp.issubdtype(dtype, jnp.floating):
        return np.dtype(np.complex64)
    return np.dtype(jax.dtypes.canonicalize_dtype(np.complex128))


def real_dtype(dtype) -> np.dtype:
    """The real dtype matching a complex one (complex64 -> float32)."""
    return np.dtype(jnp.finfo(dtype).dtype)


def table_dtype(dtype, order_dtype=None) -> np.dtype:
    """Real dtype for the O(N) tables (chirps, kernel): the wider of the data's real dtype
    and the order's (a floating order; an integer order does not widen).

    The dtype follows the inputs, never a global flag: float32 data with a float32 order
    gives float32 tables, and a float64 order (under x64, a Python float is one) float64
    tables for any data. The tables are 1-D, so float64 costs nothing against the N^2
    data path, which keeps the input's dtype; chirp phases reach ~N radians at the grid
    edge, and with float32 tables the relative L2 error of a complex64 transform is about
    twice that with float64 ones (3-4e-7 against 2e-7 on the closed forms of
    tests/test_frft.py at N = 256 and 1024).
    """
    data = real_dtype(dtype)
    if order_dtype is None or not jnp.issubdtype(order_dtype, jnp.floating):
        return data
    return max(data, np.dtype(order_dtype), key=lambda d: d.itemsize)


def as_complex(x) -> Array:
    x = jnp.asarray(x)
    return x.astype(complex_dtype(x.dtype))


def check_length(n: int) -> None:
    if n < 2 or n % 2:
        raise ValueError(f"FrFT length must be even and >= 2, got {n}")


def centred_grid(n: int, dtype=float) -> Float[Array, " n"]:
    """Positions x_i = (i - N/2) / sqrt(N) of the N-point centred grid."""
    check_length(n)
    return (jnp.arange(n, dtype=dtype) - n // 2) / jnp.sqrt(jnp.asarray(n, dtype))


def _sign(n: int, dtype) -> Array:
    """(-1)^i, i = 0 .. n-1."""
    return jnp.asarray(1 - 2 * (np.arange(n) % 2), dtype)


def centred_dft(x: Inexact[Array, "... n"], axis: int = -1) -> Array:
    """Centred unitary DFT along `axis`: `fftshift(fft(ifftshift(x))) / sqrt(N)`.

    With i = n + N/2, exp(-2 pi i k n / N) = (-1)^(N/2) (-1)^(i + j) exp(-2 pi i j i / N).
    """
    x = jnp.moveaxis(as_complex(x), axis, -1)
    n = x.shape[-1]
    check_length(n)
    e = _sign(n, x.dtype)
    y = ((-1) ** (n // 2) / math.sqrt(n)) * e * jnp.fft.fft(e * x, axis=-1)
    return jnp.moveaxis(y, -1, axis)


def centred_idft(x: Inexact[Array, "... n"], axis: int = -1) -> Array:
    """Inverse of `centred_dft` (its adjoint): `fftshift(ifft(ifftshift(x))) * sqrt(N)`."""
    x = jnp.moveaxis(as_complex(x), axis, -1)
    n = x.shape[-1]
    check_length(n)
    e = _sign(n, x.dtype)
    y = ((-1) ** (n // 2) * math.sqrt(n)) * e * jnp.fft.ifft(e * x, axis=-1)
    return jnp.moveaxis(y, -1, axis)


def parity(x: Inexact[Array, "... n"], axis: int = -1) -> Array:
    """x[-n] on the centred grid (F^2): index 0 (n = -N/2) stays, the rest reverses."""
    x = jnp.moveaxis(jnp.asarray(x), axis, -1)
    out = jnp.concatenate([x[..., :1], x[..., :0:-1]], axis=-1)
    return jnp.moveaxis(out, -1, axis)
