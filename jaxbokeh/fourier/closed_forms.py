"""Closed-form fractional Fourier transforms (Ozaktas normalization), for tests and benchmarks.

Continuous transform, phi = a pi / 2, 0 < |phi| < pi:

    F^a f(u) = A_phi int exp(i pi (cot phi (x^2 + u^2) - 2 csc phi x u)) f(x) dx,
    A_phi = sqrt(1 - i cot phi) (principal root).

References: V. Namias, J. Inst. Math. Appl. 25, 241 (1980) (Hermite-Gauss eigenfunctions);
H. M. Ozaktas, Z. Zalevsky, M. A. Kutay, "The Fractional Fourier Transform" (Wiley 2001),
ch. 4 (generalized Gaussians, shift and modulation). All functions are jnp and
differentiable in the order, so d/da of a closed form comes from `jax.jvp`.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jaxtyping import Array, Complex, Float

from jaxbokeh.fourier._grid import complex_dtype, real_dtype

__all__ = [
    "gaussian",
    "gaussian_frft",
    "hermite_gauss",
    "hermite_gauss_frft",
    "wrap_order",
]


def wrap_order(alpha):
    """alpha mod 4 in (-2, 2] (the transform has period 4 in the order)."""
    return alpha - 4 * jnp.ceil((alpha - 2) / 4)


def gaussian(x: Float[Array, ...], c=1.0, x0=0.0, nu0=0.0) -> Complex[Array, ...]:
    """exp(-pi c (x - x0)^2 + 2 pi i nu0 x), Re c > 0 (c may be complex: a chirp)."""
    x = jnp.asarray(x)
    cdt = complex_dtype(x.dtype)
    xc = x.astype(cdt)
    return jnp.exp(-jnp.pi * jnp.asarray(c, cdt) * (xc - x0) ** 2 + 2j * jnp.pi * nu0 * xc)


def gaussian_frft(u: Float[Array, ...], alpha, c=1.0, x0=0.0, nu0=0.0) -> Complex[Array, ...]:
    """F^alpha of `gaussian(x, c, x0, nu0)` at u, alpha not an even integer.

    F^a f(u) = sqrt((1 - i cot phi) / (c - i cot phi)) exp(i pi cot phi u^2) exp(-pi c x0^2)
               * exp(pi (c x0 + i nu0 - i u csc phi)^2 / (c - i cot phi)).
    Both roots are principal (Re(1 - i cot), Re(c - i cot) > 0), so the root of the ratio
    is the ratio of the roots.
    """
    u = jnp.asarray(u)
    cdt = complex_dtype(u.dtype)
    rdt = real_dtype(cdt)
    phi = wrap_order(jnp.asarray(alpha, rdt)) * (jnp.pi / 2)
    cot = (jnp.cos(phi) / jnp.sin(phi)).astype(cdt)
    csc = (1 / jnp.sin(phi)).astype(cdt)
    c = jnp.asarray(c, cdt)
    uc = u.astype(cdt)
    den = c - 1j * cot
    pre = jnp.sqrt((1 - 1j * cot) / den) * jnp.exp(-jnp.pi * c * x0**2)
    expo = 1j * jnp.pi * cot * uc**2 + jnp.pi * (c * x0 + 1j * nu0 - 1j * uc * csc) ** 2 / den
    return pre * jnp.exp(expo)


def hermite_gauss(n: int, x: Float[Array, ...]) -> Float[Array, ...]:
    """psi_n(x) = 2^(1/4) (2^n n!)^(-1/2) H_n(sqrt(2 pi) x) exp(-pi x^2), unit L2 norm.

    Stable normalized recurrence h_(k+1) = sqrt(2/(k+1)) t h_k - sqrt(k/(k+1)) h_(k-1),
    t = sqrt(2 pi) x, started at psi_0 = 2^(1/4) exp(-pi x^2).
    The support radius is about sqrt((n + 1/2) / pi): keep n <= 0.4 N on an N grid.
    """
    x = jnp.asarray(x)
    t = math.sqrt(2 * math.pi) * x
    h_prev = jnp.zeros_like(t)
    h = jnp.exp(-(t**2) / 2) * (2.0 ** (1 / 4))
    for k in range(n):
        h, h_prev = math.sqrt(2 / (k + 1)) * t * h - math.sqrt(k / (k + 1)) * h_prev, h
    return h


def hermite_gauss_frft(n: int, x: Float[Array, ...], alpha) -> Complex[Array, ...]:
    """F^alpha psi_n = exp(-i n alpha pi / 2) psi_n (Namias 1980)."""
    psi = hermite_gauss(n, x)
    cdt = complex_dtype(psi.dtype)
    rdt = real_dtype(cdt)
    theta = -n * jnp.asarray(alpha, rdt) * (jnp.pi / 2)
    return psi.astype(cdt) * jnp.exp(1j * theta.astype(cdt))
