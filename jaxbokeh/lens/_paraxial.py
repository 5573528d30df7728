"""First-order (paraxial) data from a y-nu trace.

Per surface i (power phi_i = (n'_i - n_i) c_i, with the r^2 term E_1 adding 2 E_1 to c_i):

    n'u' = n u - y phi,        y_next = y + t u'

The trace is linear, so two rays launched at the first vertex, a = (y = 1, u = 0) and
b = (y = 0, u = 1), give every other ray as y_1 a + u_0 b. With w = n u after the last
surface and n' the image-space index:

- power Phi = -w_a, EFL = n' / Phi, BFL = -n' y_a / w_a (last vertex to the rear focus),
  front focal point z_F = w_b / w_a (the ray from it leaves parallel), principal planes
  z_H = z_F + n_0 / Phi and z_H' = z_F' - n' / Phi;
- entrance pupil (the stop imaged backwards into object space): the chief ray crosses the
  axis there, z_EP = y_b,stop / y_a,stop, and EPD = 2 semi_diameter_stop / |y_a,stop|;
- exit pupil (the stop imaged into image space): where the chief ray y_1 = -z_EP u_0
  crosses the axis after the last surface; its diameter is twice the height of the
  marginal ray there;
- a finite object at distance s before the first vertex: the marginal ray from the axial
  object point through the rim of the entrance pupil, u_0 = r_EP / (z_EP + s), images at
  s' = -n' y / w after the last vertex with lateral magnification m = n_0 u_0 / w
  (Lagrange invariant) and working F-number 1 / (2 |w|) = 1 / (2 n' |u'|).

The formulas after the trace live in `_paraxial64.first_order`, shared with the NumPy
float64 path that `jaxbokeh info` takes (`paraxial64`, no JAX).

Conventions (Smith, Modern Optical Engineering, ch. 2-4): lengths in mm, z = 0 at the
first vertex, +z toward the image, distances signed along +z. Infinite values (an image
or a pupil at infinity) come out as +inf.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from jaxbokeh._arrays import safe_div
from jaxbokeh.lens._paraxial64 import first_order
from jaxbokeh.lens._system import D_LINE_NM, LensSystem

__all__ = ["ParaxialData", "paraxial", "focus_at_infinity", "paraxial_trace"]


class ParaxialData(eqx.Module):
    """First-order data of a lens at one wavelength and one object distance (all in mm).

    Axial positions `*_z` are global: z = 0 at the first vertex, + toward the image.

    Attributes:
        efl: effective focal length n' / Phi (rear focal length; = 1 / Phi in air).
        bfl: back focal length, last vertex to the rear (paraxial) focal point.
        fno: F-number for an object at infinity, EFL / EPD.
        epd: entrance-pupil diameter (paraxial image of the stop in object space).
        total_track: first vertex to the image plane (sum of the thicknesses).
        image_distance: last vertex to the lens's current image plane (its last thickness).
        entrance_pupil_z: axial position of the entrance pupil.
        ffl: front focal length, first vertex to the front focal point, signed (negative when
            the focal point lies before the first vertex); equal to its z.
        front_principal_z, rear_principal_z: principal points H and H'.
        exit_pupil_z: axial position of the exit pupil (paraxial image of the stop in image
            space); relative to the last vertex it is `exit_pupil_z - (total_track -
            image_distance)`, see `exit_pupil_from_last_vertex`.
        exit_pupil_from_last_vertex: last vertex to the exit pupil, signed.
        xpd: exit-pupil diameter.
        object_distance: distance of the object before the first vertex (inf: at infinity;
            the object lies at z = -object_distance).
        paraxial_image_distance: last vertex to the paraxial image of that object (= BFL for
            an object at infinity).
        magnification: paraxial lateral magnification image height / object height (0 at
            infinity, negative for an inverted real image).
        working_fno: paraxial working F-number 1 / (2 n' |u'|) of the marginal ray from the
            axial object point (= fno / n' at infinity, so = fno in air).
    """

    efl: Float[Array, ""]
    bfl: Float[Array, ""]
    fno: Float[Array, ""]
    epd: Float[Array, ""]
    total_track: Float[Array, ""]
    image_distance: Float[Array, ""]
    entrance_pupil_z: Float[Array, ""]
    ffl: Float[Array, ""]
    front_principal_z: Float[Array, ""]
    rear_principal_z: Float[Array, ""]
    exit_pupil_z: Float[Array, ""]
    exit_pupil_from_last_vertex: Float[Array, ""]
    xpd: Float[Array, ""]
    object_distance: Float[Array, ""]
    paraxial_image_distance: Float[Array, ""]
    magnification: Float[Array, ""]
    working_fno: Float[Array, ""]


def paraxial_trace(lens: LensSystem, y0, u0, wavelength_nm=D_LINE_NM):
    """Heights y_i at each surface and n'u' after it, for an input ray (y0, u0) in object space.

    y0 is the height at the first vertex and u0 the slope in object space; both may carry a
    trailing ray axis (the outputs are then (surfaces, rays)).
    """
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


def _ratio(num, den):
    """num / den, +inf where den = 0 (double-where: finite gradients)."""
    return safe_div(num, den, fill=jnp.inf)


def paraxial(lens: LensSystem, wavelength_nm=D_LINE_NM, object_distance=math.inf) -> ParaxialData:
    """First-order data of the lens at one wavelength (nm) for an object at a distance (mm).

    Args:
        lens: the lens (its dtype sets the precision).
        wavelength_nm: wavelength in nm; indices come from `lens.indices`.
        object_distance: distance of the object plane before the first vertex in mm (the
            object sits at z = -object_distance); `math.inf` for an object at infinity.

    Returns:
        `ParaxialData` (see its attributes for each quantity and its sign convention).
        Pure JAX: jit-able and differentiable with respect to the lens.
    """
    ys, nus, n_after = paraxial_trace(lens, jnp.array([1.0, 0.0]), jnp.array([0.0, 1.0]),
                                      wavelength_nm)  # fmt: skip
    s = jnp.asarray(object_distance, lens.dtype)
    data = first_order(ys, nus, n_after[-1], lens.object_index, lens.thickness,
                       lens.semi_diameter[lens.stop], lens.stop, s, _ratio, jnp)  # fmt: skip
    return ParaxialData(**data)


def focus_at_infinity(lens: LensSystem, wavelength_nm=D_LINE_NM) -> LensSystem:
    """The lens with its image plane moved to the paraxial focus for an object at infinity."""
    return lens.with_image_distance(paraxial(lens, wavelength_nm).bfl)
