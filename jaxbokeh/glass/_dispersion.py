"""Refractive index as a function of wavelength: catalog formulas and the nd/Vd model.

Every catalog glass of the supported vendors is written in one form, in the square of the
wavelength x = lambda^2 (lambda in micrometres):

    n^2 = A + sum_i B_i x / (x - C_i) + sum_k D_k x^k,   k in (2, 1, -1, -2, ..., -6)

which holds the refractiveindex.info "formula 1" and "formula 2" Sellmeier forms (three
terms; formula 1's C_i are squared on reading) and the "formula 3" polynomial (Schott's
old series) whose powers of lambda are the even integers 4, 2, -2, ..., -12. The 15
coefficients are stacked as `[A, B_1..B_3, C_1..C_3, D_2, D_1, D_-1, ..., D_-6]`.

Surfaces that give only n_d and V_d use `ndvd_index`, see its docstring.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh.glass._numpy_index import (  # defined without JAX (for `jaxbokeh info`)
    C_LINE_NM,
    D_LINE_NM,
    F_LINE_NM,
    G_LINE_NM,
    NORMAL_LINE,  # noqa: F401  (re-exported by jaxbokeh.glass)
    NUM_COEFFICIENTS,
    POWERS,
    inv2,
    ndvd_terms,
    sellmeier_index,
)

__all__ = [
    "D_LINE_NM",
    "F_LINE_NM",
    "C_LINE_NM",
    "G_LINE_NM",
    "NUM_COEFFICIENTS",
    "POWERS",
    "constant_coefficients",
    "coefficient_index",
    "ndvd_index",
    "ndvd_coefficients",
    "wavelength_basis",
    "basis_index",
]


def constant_coefficients(n: float) -> list[float]:
    """The 15 coefficients of a medium with the same index `n` at every wavelength."""
    return [n * n] + [0.0] * (NUM_COEFFICIENTS - 1)


def wavelength_basis(wavelength_nm) -> tuple[Array, Array]:
    """x = lambda^2 (um^2) and the powers x^k, k in `POWERS`, stacked on a last axis."""
    x = (jnp.asarray(wavelength_nm) * 1e-3) ** 2
    ix = 1 / x
    ix2 = ix * ix
    return x, jnp.stack([x * x, x, ix, ix2, ix2 * ix, ix2 * ix2, ix2 * ix2 * ix, ix2**3], -1)


def basis_index(coefficients, x, powers) -> Array:
    """`coefficient_index` from a precomputed `wavelength_basis` (one set of coefficients
    against many wavelengths, as in the tracer's per-surface step)."""
    c = coefficients
    sell = 0
    for i in range(3):
        den = x - c[..., 4 + i]
        sell = sell + c[..., 1 + i] * x / jnp.where(den == 0, 1, den)
    n2 = c[..., 0] + sell + jnp.sum(c[..., 7:] * powers, axis=-1)
    return jnp.sqrt(jnp.maximum(n2, 1e-6))


def coefficient_index(coefficients: Float[ArrayLike, "... 15"], wavelength_nm) -> Array:
    """Index n(lambda) from stacked catalog coefficients; broadcasts over leading axes.

    Differentiable in the wavelength and in the coefficients. Inside a formula's range the
    argument of the square root is positive; outside (far UV/IR) it is clamped so that
    no NaN appears, and the result is then meaningless (the catalog layer checks ranges).
    """
    c = jnp.asarray(coefficients)
    x = (jnp.asarray(wavelength_nm, c.dtype) * 1e-3) ** 2
    return sellmeier_index(c, x, jnp)


def ndvd_coefficients(nd, vd):
    """(A, B, C) of the nd/Vd model n = A + B / lambda^2 + C / lambda^4 (lambda in um).

    Three conditions fix the three terms, in closed form: n(d) = n_d exactly,
    n_F - n_C = (n_d - 1) / V_d exactly, and n_g - n_F = P_gF (n_F - n_C) with P_gF on the
    catalogs' normal line (`NORMAL_LINE`). vd = inf is non-dispersive (B = C = 0, n = n_d).
    """
    nd = jnp.asarray(nd)
    return ndvd_terms(nd, jnp.asarray(vd, nd.dtype), jnp)


def ndvd_index(nd, vd, wavelength_nm) -> Array:
    """Index at `wavelength_nm` of a glass known only by n_d and V_d (see `ndvd_coefficients`).

    Measured against the 1609 catalog glasses, each modelled from its own stated n_d and
    V_d, over 400-700 nm: median worst-case error 2.6e-4, 90th percentile 1.1e-3, largest
    1.3e-2 (glasses far off the normal line, e.g. fluorophosphate crowns and KZFS short
    flints); the two-term Cauchy fit of n_d and V_d alone does 3.6x worse at the median
    (experiments/glass_models.py, figures/glass_models.md).
    """
    a, b, c = ndvd_coefficients(nd, vd)
    w = inv2(jnp.asarray(wavelength_nm, jnp.result_type(a)))
    return a + b * w + c * w * w
