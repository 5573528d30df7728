"""Focusing a lens: the image plane at the paraxial image or at the best RMS spot.

Real-ray focus (after the last surface rays travel in straight lines): a ray that meets
the image plane at p_i with transverse slopes g_i = (dx/dz, dy/dz) meets the plane shifted
by dz at p_i + dz g_i. With P_i, G_i the deviations from the centroid over the rays that
arrived (status 0), the mean squared spot radius is the quadratic

    rms^2(dz) = a + 2 b dz + c dz^2,   a = <|P|^2>,  b = <P . G>,  c = <|G|^2>,

minimised at dz* = -b / c with rms^2 = a - b^2 / c: one trace, no search.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from jaxbokeh._arrays import safe_div
from jaxbokeh.lens._paraxial import paraxial
from jaxbokeh.lens._system import D_LINE_NM, LensSystem
from jaxbokeh.trace._rays import Rays, TraceResult
from jaxbokeh.trace._sources import collimated_grid
from jaxbokeh.trace._trace import trace

__all__ = ["BestFocus", "best_focus", "focus", "point_source_grid", "pupil_rays", "spot_moments"]


def _at_infinity(object_distance) -> bool:
    try:
        return math.isinf(float(object_distance))
    except jax.errors.ConcretizationTypeError:  # traced: a finite distance
        return False


def point_source_grid(
    lens: LensSystem,
    n: int,
    object_distance,
    field_deg=0.0,
    wavelength_nm=D_LINE_NM,
    fill=1.1,
    dtype=None,
) -> Rays:
    """n x n rays from one object point toward a square grid over the entrance pupil.

    The object point lies `object_distance` mm before the first vertex, at the height
    (object_distance + z_EP) tan(field_deg) along y, so that its chief ray meets the
    (paraxial) entrance-pupil centre at `field_deg`. The grid spans `fill` x EPD, so the
    stop, not the grid, trims the beam.
    """
    lens = lens.astype(lens.dtype if dtype is None else dtype)
    dtype = lens.dtype
    px = paraxial(lens, wavelength_nm)
    s = jnp.asarray(object_distance, dtype)
    th = jnp.deg2rad(jnp.asarray(field_deg, dtype))
    half = 0.5 * fill * px.epd
    u = jnp.linspace(-1.0, 1.0, n, dtype=dtype) * half
    gx, gy = jnp.meshgrid(u, u, indexing="xy")
    source = jnp.stack([jnp.zeros_like(s), (s + px.entrance_pupil_z) * jnp.tan(th), -s])
    targets = jnp.stack([gx.ravel(), gy.ravel(), jnp.full(n * n, px.entrance_pupil_z)], -1)
    origins = jnp.broadcast_to(source, targets.shape)
    return Rays(origins, targets - origins, wavelength_nm, dtype=dtype)


def pupil_rays(
    lens: LensSystem, n: int, object_distance=math.inf, field_deg=0.0, wavelength_nm=D_LINE_NM,
    fill=1.1,
) -> Rays:  # fmt: skip
    """An n x n pupil grid from an object point: collimated for `math.inf`, else a point source.

    See `collimated_grid` and `point_source_grid` (the choice is made outside jit: a traced
    `object_distance` is taken to be finite).
    """
    if _at_infinity(object_distance):
        return collimated_grid(lens, n, field_deg, wavelength_nm, fill=fill)
    return point_source_grid(lens, n, object_distance, field_deg, wavelength_nm, fill)


def spot_moments(result: TraceResult):
    """(a, b, c, count) of rms^2(dz) = a + 2 b dz + c dz^2 over the rays with status 0.

    dz (mm) shifts the image plane along +z from where `result` was traced.
    """
    ok = result.status == 0
    count = jnp.sum(ok)
    dtype = result.positions.dtype
    w = ok.astype(dtype) / jnp.maximum(count, 1).astype(dtype)
    dz = jnp.where(ok, result.directions[:, 2], 1)
    g = jnp.where(ok[:, None], result.directions[:, :2] / dz[:, None], 0)
    p = jnp.where(ok[:, None], result.positions[:, :2], 0)
    p = p - jnp.sum(w[:, None] * p, 0)
    g = g - jnp.sum(w[:, None] * g, 0)
    a = jnp.sum(w * jnp.sum(p * p, 1))
    b = jnp.sum(w * jnp.sum(p * g, 1))
    c = jnp.sum(w * jnp.sum(g * g, 1))
    return a, b, c, count


class BestFocus(eqx.Module):
    """The plane of least RMS spot radius (mm) and the quadratic around it.

    Attributes:
        image_distance: last vertex to the best-RMS image plane.
        rms: RMS spot radius about the centroid there.
        paraxial_image_distance: last vertex to the paraxial image of the same object.
        curvature: c = <|G|^2>, so that rms^2(best + dz) = rms^2 + c dz^2.
        rays: number of rays that reached the image plane (status 0) and were used.
    """

    image_distance: Float[Array, ""]
    rms: Float[Array, ""]
    paraxial_image_distance: Float[Array, ""]
    curvature: Float[Array, ""]
    rays: Int[Array, ""]

    def rms_at(self, defocus):
        """RMS spot radius (mm) with the image plane `defocus` mm behind the best plane."""
        return jnp.sqrt(self.rms**2 + self.curvature * defocus**2)


def best_focus(
    lens: LensSystem,
    object_distance=math.inf,
    *,
    wavelength_nm=D_LINE_NM,
    field_deg=0.0,
    n: int = 32,
    fill=1.1,
) -> BestFocus:
    """Best RMS focus by real rays: one trace of an n x n pupil grid, minimised in closed form.

    Args:
        lens: the lens.
        object_distance: object distance before the first vertex (mm); `math.inf` traces a
            collimated beam, a finite one a point source (`pupil_rays`).
        wavelength_nm: wavelength (nm).
        field_deg: field angle of the object point (degrees, in the y-z plane).
        n: rays per side of the pupil grid.
        fill: grid size in entrance-pupil diameters (> 1: the stop trims the beam).

    Returns:
        `BestFocus`; the RMS is about the centroid of the rays with status 0. Without any
        arriving ray the paraxial plane is returned with rms 0 and rays 0.
    """
    d0 = paraxial(lens, wavelength_nm, object_distance).paraxial_image_distance
    at_d0 = lens.with_image_distance(d0)
    res = trace(at_d0, pupil_rays(at_d0, n, object_distance, field_deg, wavelength_nm, fill))
    a, b, c, count = spot_moments(res)
    flat = c <= 0
    shift = safe_div(-b, c, ~flat)
    rms2 = jnp.maximum(a + b * shift, 0)
    pos = rms2 > 0
    rms = jnp.where(pos, jnp.sqrt(jnp.where(pos, rms2, 1)), 0)
    return BestFocus(d0 + shift, rms, d0, c, count)


def focus(
    lens: LensSystem,
    object_distance=math.inf,
    *,
    method: str = "paraxial",
    defocus=0.0,
    wavelength_nm=D_LINE_NM,
    field_deg=0.0,
    n: int = 32,
) -> LensSystem:
    """The lens with its image plane (last thickness) at focus for an object, plus `defocus`.

    Args:
        lens: the lens.
        object_distance: object distance before the first vertex (mm), `math.inf` allowed.
        method: "paraxial" (the paraxial image, `ParaxialData.paraxial_image_distance`) or
            "rms" (least RMS spot radius by real rays, `best_focus`).
        defocus: shift (mm) of the image plane from that focus, + away from the lens.
        wavelength_nm, field_deg, n: wavelength (nm), field (degrees) and grid size used by
            "rms" (the paraxial focus depends on the wavelength only).

    Returns:
        `lens.with_image_distance(focus + defocus)`.
    """
    if method == "paraxial":
        d = paraxial(lens, wavelength_nm, object_distance).paraxial_image_distance
    elif method == "rms":
        d = best_focus(
            lens, object_distance, wavelength_nm=wavelength_nm, field_deg=field_deg, n=n
        ).image_distance
    else:
        raise ValueError(f"focus: method must be 'paraxial' or 'rms', got {method!r}")
    return lens.with_image_distance(d + defocus)
