"""First-order (paraxial) data from a y-nu trace.

Per surface i (power phi_i = (n'_i - n_i) c_i, with the r^2 term E_1 adding 2 E_1 to c_i):

    n'u' = n u - y phi,        y_next = y + t u'

For a ray from infinity (y_1 = 1, u = 0): system power Phi = -(n'u')_last / y_1,
EFL = n_image / Phi, BFL = -y_last / u'_last (from the last vertex), and the entrance-pupil
diameter from the marginal-ray height at the stop, EPD = 2 * semi_diameter_stop / |y_stop|,
so F/# = EFL / EPD (infinite conjugates).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from jaxbokeh.lens._system import D_LINE_NM, LensSystem

__all__ = ["ParaxialData", "paraxial", "focus_at_infinity", "paraxial_trace"]


class ParaxialData(eqx.Module):
    """First-order data (mm): EFL, BFL (last vertex to paraxial focus), F-number, EPD, track."""

    efl: Float[Array, ""]
    bfl: Float[Array, ""]
    fno: Float[Array, ""]
    epd: Float[Array, ""]
    total_track: Float[Array, ""]
    image_distance: Float[Array, ""]
    entrance_pupil_z: Float[Array, ""]


def paraxial_trace(lens: LensSystem, y0, u0, wavelength_nm=D_LINE_NM):
    """Heights y_i at each surface and n'u' after it, for an input ray (y0, u0) in object space."""
    n_after = lens.indices(wavelength_nm)
    n_before = jnp.concatenate([lens.object_index[None], n_after[:-1]])
    c = lens.curvature + (2 * lens.even[:, 0] if lens.even.shape[1] else 0)
    t_before = jnp.concatenate([jnp.zeros((1,), lens.dtype), lens.thickness[:-1]])

    def step(carry, xs):
        y, u = carry
        ci, nb, na, tb = xs
        y = y + tb * u
        nu = nb * u - y * (na - nb) * ci
        u = nu / na
        return (y, u), (y, nu)

    init = (jnp.asarray(y0, lens.dtype), jnp.asarray(u0, lens.dtype))
    _, (ys, nus) = jax.lax.scan(step, init, (c, n_before, n_after, t_before))
    return ys, nus, n_after


def paraxial(lens: LensSystem, wavelength_nm=D_LINE_NM) -> ParaxialData:
    """First-order data of the lens at one wavelength (nm), object at infinity."""
    ys, nus, n_after = paraxial_trace(lens, 1.0, 0.0, wavelength_nm)
    power = -nus[-1] / ys[0]
    efl = n_after[-1] / power
    u_last = nus[-1] / n_after[-1]
    bfl = -ys[-1] / u_last
    epd = 2 * lens.semi_diameter[lens.stop] / jnp.abs(ys[lens.stop])
    track = jnp.sum(lens.thickness)
    # chief ray: y_stop = A y1 + B u1 is linear; it crosses the axis at the pupil z = B / A
    y_a = ys[lens.stop]
    y_b = paraxial_trace(lens, 0.0, 1.0, wavelength_nm)[0][lens.stop]
    z_ep = y_b / y_a
    return ParaxialData(efl, bfl, efl / epd, epd, track, lens.thickness[-1], z_ep)


def focus_at_infinity(lens: LensSystem, wavelength_nm=D_LINE_NM) -> LensSystem:
    """The lens with its image plane moved to the paraxial focus for an object at infinity."""
    return lens.with_image_distance(paraxial(lens, wavelength_nm).bfl)
