"""Rotationally symmetric surfaces: plane, sphere, conic and even (plus odd) asphere.

Sag (Joo et al. 2016, Eq. 1; the standard even asphere with optional odd terms):

    z(r) = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + sum_j E_j r^(2j) + sum_j O_j r^(2j-1)

with c = 1/R (1/mm), k the conic constant, E_j the coefficient of r^(2j) (j = 1..) and O_j
of r^(2j-1). A plane has c = 0 and no terms, a sphere k = 0. Everything is written on
r^2 so that no function is evaluated at sqrt(0) except the odd terms, which use a safe r.
Every square root and division uses the double-where so that values and gradients stay
finite outside the domain (1 - (1+k) c^2 r^2 < 0 gives the rim value, status is decided
by the tracer).
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Float

from jaxbokeh._arrays import safe_div, safe_sqrt

__all__ = ["conic_root", "sag", "sag_and_slope", "surface_normal"]


def conic_root(r2, c, k):
    """sqrt(1 - (1 + k) c^2 r^2), clamped at 0 beyond the domain, with finite gradients."""
    return safe_sqrt(1 - (1 + k) * c * c * r2)


def _poly_even(r2, even):
    # sum_j E_j r^(2j), j = 1..Ne, and its d/dr divided by r: sum_j 2j E_j r^(2j-2)
    ne = even.shape[-1]
    val = even[..., ne - 1]
    der = 2 * ne * even[..., ne - 1]
    for j in range(ne - 1, 0, -1):
        val = val * r2 + even[..., j - 1]
        der = der * r2 + 2 * j * even[..., j - 1]
    return val * r2, der


def _poly_odd(r2, odd):
    # sum_j O_j r^(2j-1) and d/dr / r = sum_j (2j-1) O_j r^(2j-3) (safe r at the apex)
    no = odd.shape[-1]
    r = safe_sqrt(r2)
    inv_r = safe_div(1, r, r2 > 0)
    val = odd[..., no - 1]
    der = (2 * no - 1) * odd[..., no - 1]
    for j in range(no - 1, 0, -1):
        val = val * r2 + odd[..., j - 1]
        der = der * r2 + (2 * j - 1) * odd[..., j - 1]
    return val * r, der * inv_r


def sag_and_slope(r2: Float[Array, ...], c, k, even, odd):
    """Sag z (mm) and g = (dz/dr) / r (1/mm) at squared radius r2 (mm^2).

    The surface normal follows from g: n ~ (-g x, -g y, 1).
    """
    s = conic_root(r2, c, k)
    z = c * r2 / (1 + s)
    g = safe_div(c, s, s > 0)
    if even.shape[-1]:
        pv, pd = _poly_even(r2, even)
        z, g = z + pv, g + pd
    if odd.shape[-1]:
        pv, pd = _poly_odd(r2, odd)
        z, g = z + pv, g + pd
    return z, g


def sag(r2, c, k, even, odd):
    """Sag z(r) in mm at squared radius r2 (mm^2); see the module docstring."""
    return sag_and_slope(r2, c, k, even, odd)[0]


def surface_normal(x, y, g):
    """Unit normal (+z facing) of z = sag(r) at (x, y), given g = (dz/dr)/r."""
    inv = 1 / jnp.sqrt(1 + g * g * (x * x + y * y))
    return -g * x * inv, -g * y * inv, inv
