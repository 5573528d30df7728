"""Zonal rings: a few explicit, axially symmetric zone errors (a telescope mirror's zones).

Zone k has a centre rho_k and a Gaussian width w_k, both fractions of the clear radius R
(normalised pupil radius u = r / R), and an amplitude a_k (nm, signed: a bump or a
trench). The zone height is

    h_zones(r) = sum_k a_k exp(-(r / R - rho_k)^2 / (2 w_k^2)),

smooth and differentiable in every a_k, rho_k, w_k, with the radial slope

    dh/dr = -sum_k a_k exp(...) (r / R - rho_k) / (w_k^2 R),   dh/dx = dh/dr x / r, ...

A zone of width 0 is absent (h = 0, like a ring of width 0). At r = 0 the slope is
reported as 0 (autodiff through the polar radius gives the same), although a zone centred
off the axis has a cone point there.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxbokeh._arrays import safe_div as _safe_div
from jaxbokeh.grinder._field import _polar

__all__ = ["zone_height", "zone_height_and_slope"]


def _terms(p, x, y, radius):
    r, _, _ = _polar(x, y)
    w = p.zone_widths
    z = _safe_div(_safe_div(r, radius)[..., None] - p.zone_radii, w)
    bump = jnp.where(w > 0, jnp.exp(-0.5 * z * z), 0)
    return r, z, bump


def zone_height(p, x, y, radius):
    """h_zones (nm) at points (x, y) (mm) for `GrinderParams` p cast to the dtype of x."""
    _, _, bump = _terms(p, x, y, radius)
    return jnp.sum(p.zone_amplitudes * bump, axis=-1)


def zone_height_and_slope(p, x, y, radius):
    """(h_zones, dh/dx, dh/dy) (nm, nm/mm) in closed form."""
    r, z, bump = _terms(p, x, y, radius)
    h = jnp.sum(p.zone_amplitudes * bump, axis=-1)
    dhdu = -jnp.sum(_safe_div(p.zone_amplitudes * bump * z, p.zone_widths), axis=-1)
    radial = _safe_div(_safe_div(dhdu, radius), r)  # (dh/dr) / r
    return h, radial * x, radial * y
