"""Candan's discrete FrFT: exactly unitary and index-additive, but not Fresnel-accurate.

C. Candan, M. A. Kutay, H. M. Ozaktas, "The discrete fractional Fourier transform",
IEEE Trans. Signal Process. 48(5), 1329-1337 (2000).

S = D2 + F D2 F^-1 (D2 the circulant second difference) is the tridiagonal-plus-corners
matrix with diagonal 2 cos(2 pi n / N) - 4 and unit off-diagonals; it commutes with the
(natural-order) DFT. Its eigenvectors, made even or odd (v[n] = +-v[-n mod N]) and sorted
by decreasing eigenvalue within each parity, are the discrete Hermite-Gauss vectors of
orders 0, 2, 4, ... (even) and 1, 3, 5, ... (odd); for even N the last even one gets order
N (order N - 1 does not exist). Then F^a = V diag(exp(-i pi a k / 2)) V^T.

Here V is computed once per N in float64 NumPy (`eigh`, cached) and conjugated by the
centring shift so that it acts on the centred grid of this package. Order 1 equals the
centred DFT to ~1e-13 and the transform is unitary for every a, but the discrete
Hermite-Gauss vectors only approximate the continuous ones (Gaussian closed forms are
missed by ~1e-4 .. 1e-2): use it where exact unitarity matters more than Fresnel physics.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex

from jaxbokeh.fourier._grid import check_length, real_dtype

__all__ = ["candan_basis", "candan_frft"]


@functools.lru_cache(maxsize=8)
def candan_basis(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(V, k): columns of V are the discrete Hermite-Gauss vectors on the centred grid,
    k their orders (float64 NumPy, cached per N)."""
    check_length(n)
    idx = np.arange(n)
    s = np.diag(2 * np.cos(2 * np.pi * idx / n) - 4)
    s[idx, (idx + 1) % n] = s[(idx + 1) % n, idx] = 1
    # orthonormal bases of the even and odd subspaces (natural order, v[n] = +-v[-n])
    half = n // 2
    even = np.zeros((n, half + 1))
    even[0, 0] = even[half, half] = 1
    odd = np.zeros((n, half - 1))
    for m in range(1, half):
        even[m, m] = even[n - m, m] = np.sqrt(0.5)
        odd[m, m - 1], odd[n - m, m - 1] = np.sqrt(0.5), -np.sqrt(0.5)
    vecs, orders = [], []
    for basis, first in ((even, 0), (odd, 1)):
        w, u = np.linalg.eigh(basis.T @ s @ basis)
        u = u[:, np.argsort(-w)]
        vecs.append(basis @ u)
        orders.append(first + 2 * np.arange(u.shape[1]))
    orders[0][-1] = n  # even N: the last even vector has order N, order N - 1 is absent
    v = np.roll(np.concatenate(vecs, axis=1), half, axis=0)  # natural -> centred grid
    return v, np.concatenate(orders).astype(np.float64)


def candan_frft(x: Complex[Array, "... n"], alpha) -> Complex[Array, "... n"]:
    """Candan's DFrFT of order alpha along the last axis (O(N^2) per row, HIGHEST GEMMs)."""
    v, k = candan_basis(x.shape[-1])
    rdt = real_dtype(x.dtype)
    v = jnp.asarray(v, rdt)
    theta = -jnp.asarray(alpha).astype(rdt) * (np.pi / 2) * jnp.asarray(k, rdt)
    lam = jax.lax.complex(jnp.cos(theta), jnp.sin(theta))
    hi = jax.lax.Precision.HIGHEST

    def real_gemm(z, m):  # complex z times real m, as two real GEMMs
        return jax.lax.complex(
            jnp.matmul(z.real, m, precision=hi), jnp.matmul(z.imag, m, precision=hi)
        )

    return real_gemm(real_gemm(x, v) * lam, v.T)
