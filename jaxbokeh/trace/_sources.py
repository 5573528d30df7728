"""Ray sources: a collimated beam that fills the entrance pupil at a field angle."""

from __future__ import annotations

import jax.numpy as jnp

from jaxbokeh.lens._paraxial import paraxial
from jaxbokeh.lens._system import D_LINE_NM, LensSystem
from jaxbokeh.surfaces._sag import sag
from jaxbokeh.trace._rays import Rays

__all__ = ["collimated_grid"]


def collimated_grid(
    lens: LensSystem, n: int, field_deg=0.0, wavelength_nm=D_LINE_NM, fill=1.1, dtype=None
) -> Rays:
    """An n x n square grid of parallel rays at `field_deg` (in the y-z plane).

    The grid spans `fill` times the paraxial entrance-pupil diameter, centred on the pupil
    (at its paraxial axial position), so the stop, not the grid, sets the beam. Rays start
    on a plane 1 mm in front of the first surface (or of the pupil, if it lies further out).
    """
    lens = lens.astype(lens.dtype if dtype is None else dtype)
    dtype = lens.dtype
    px = paraxial(lens, wavelength_nm)
    half = 0.5 * fill * px.epd
    u = jnp.linspace(-1.0, 1.0, n, dtype=dtype) * half
    gx, gy = jnp.meshgrid(u, u, indexing="xy")
    th = jnp.deg2rad(jnp.asarray(field_deg, dtype))
    d = jnp.stack([jnp.zeros_like(th), jnp.sin(th), jnp.cos(th)])
    r = jnp.linspace(0, 1, 65, dtype=dtype) * lens.semi_diameter[0]
    front = sag(r * r, lens.curvature[0], lens.conic[0], lens.even[0], lens.odd[0])
    z_ep = px.entrance_pupil_z
    z0 = jnp.minimum(z_ep, jnp.min(front)) - 1
    back = (z0 - z_ep) / d[2]  # from the pupil plane back along the ray to the start plane
    origins = jnp.stack([gx.ravel(), gy.ravel() + back * d[1], jnp.full(n * n, z0, dtype)], -1)
    return Rays(origins, jnp.broadcast_to(d, (n * n, 3)), wavelength_nm, dtype=dtype)
