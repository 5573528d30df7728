"""Point lights and the virtual entrance plane their rays start on (Joo et al. 2016, Sec. 5).

Lens frame: z = 0 at the first vertex, +z towards the sensor, lengths in mm. A light is a
point at a finite position (z < 0, in front of the lens) or at infinity in a direction.
Its rays start on the pixels of an N x N grid on the entrance plane z = z_e, in front of
everything the first surface reaches, each aimed from the light through its pixel. The
grid covers a window (x0, x1, y0, y1) of that plane, chosen by `aim_window` so that it
just covers the bundle that passes the lens for that light (the entrance pupil seen from
the light, with the lens's own vignetting).

Energy: a light of unit intensity (finite; W/sr) or unit irradiance normal to the beam
(at infinity; W/mm^2) delivers per unit area of the entrance plane

    w = cos(theta) / r^2    (finite: r from the light, theta from the plane normal +z)
    w = cos(theta)          (at infinity),

the weights the sensor rasterizer spreads over each triangle.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from jaxbokeh.lens._system import LensSystem
from jaxbokeh.surfaces._coefficients import powers_from_arrays
from jaxbokeh.surfaces._numpy_sag import sag_parts_numpy
from jaxbokeh.trace._rays import Rays

__all__ = ["PointLight", "EntranceGrid", "entrance_plane_z", "entrance_grid"]


class PointLight(eqx.Module):
    """A point light: `position` (mm, lens frame) or, with `at_infinity`, the direction
    `position` points along (any length; light travels along it, +z into the lens)."""

    position: Float[Array, 3]
    at_infinity: bool = eqx.field(static=True, default=False)

    @classmethod
    def at_field(
        cls, field_deg: float = 0.0, distance: float = math.inf, azimuth_deg: float = 90.0
    ) -> PointLight:
        """A light at `field_deg` off axis, towards azimuth `azimuth_deg` (90: +y), at
        `distance` (mm) before the first vertex along its line of sight (inf: at infinity).

        The image of a light at +y field lands at -y on the sensor (an inverted image).
        """
        th, ph = math.radians(field_deg), math.radians(azimuth_deg)
        # direction of travel: from the light (at +azimuth) down through the first vertex
        d = np.array([-math.sin(th) * math.cos(ph), -math.sin(th) * math.sin(ph), math.cos(th)])
        if math.isinf(distance):
            return cls(jnp.asarray(d), True)
        return cls(jnp.asarray(-distance * d), False)

    def direction(self, dtype=float) -> Float[Array, 3]:
        """Unit direction of travel (at infinity)."""
        p = jnp.asarray(self.position).astype(dtype)
        return p / jnp.linalg.norm(p)


def entrance_plane_z(lens: LensSystem, margin: float = 1.0) -> float:
    """z (mm) of the entrance plane: `margin` in front of the first surface over its aperture."""
    c, k = float(lens.curvature[0]), float(lens.conic[0])
    sd = float(lens.semi_diameter[0])
    coeffs = powers_from_arrays(np.asarray(lens.even[0]), np.asarray(lens.odd[0]))
    r = np.linspace(0.0, sd, 257)
    return float(min(0.0, sag_parts_numpy(c, k, coeffs, r).min()) - margin)


class EntranceGrid(eqx.Module):
    """An N x N grid of rays on the entrance plane: `rays` (N^2, row-major, row 0 at y0),
    their energy `weights` per unit entrance area (N, N), the `cell_area` (mm^2), and the
    grid's `points` (N, N, 2) on the plane (a block of rows: R x N in place of N x N)."""

    rays: Rays
    weights: Float[Array, "n n"]
    cell_area: Float[Array, ""]
    points: Float[Array, "n n 2"]

    @property
    def n(self) -> int:
        return self.weights.shape[1]


def entrance_grid(
    light: PointLight,
    window,
    n: int,
    z_plane: float,
    wavelength_nm: float = 587.5618,
    dtype=jnp.float32,
    *,
    rows: tuple[int, int] | None = None,
) -> EntranceGrid:
    """N x N rays from `light` through the pixel centres of `window` = (x0, x1, y0, y1) (mm)
    on the plane z = `z_plane` (mm); differentiable in the light's position and the window.

    `rows = (a, b)` makes only grid rows a <= i < b (the same values as those rows of the
    whole grid): a block of (b - a) x N rays, so that a large grid is never held at once."""
    a, b = (0, n) if rows is None else (int(rows[0]), int(rows[1]))
    if not 0 <= a < b <= n:
        raise ValueError(f"rows must satisfy 0 <= a < b <= n = {n}, got {rows}")
    x0, x1, y0, y1 = (jnp.asarray(v, dtype) for v in window)
    u = (jnp.arange(n, dtype=dtype) + 0.5) / n
    xs, ys = x0 + (x1 - x0) * u, y0 + (y1 - y0) * u[a:b]
    gx, gy = jnp.meshgrid(xs, ys)  # (b - a, n): row i at ys[i]
    z = jnp.full_like(gx, z_plane)
    pts = jnp.stack([gx, gy, z], -1)
    if light.at_infinity:
        d = jnp.broadcast_to(light.direction(dtype), pts.shape)
        w = jnp.broadcast_to(d[..., 2], gx.shape)
    else:
        d = pts - jnp.asarray(light.position, dtype)
        r2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]  # in order
        # cos(theta) / r^2 = dz / r^3, by correctly rounded ops only (a vectorized pow can
        # round differently from its scalar tail: a block of rows would not match)
        w = d[..., 2] / (r2 * jnp.sqrt(r2))
    cell = (x1 - x0) * (y1 - y0) / (n * n)
    rays = Rays(pts.reshape(-1, 3), d.reshape(-1, 3), jnp.asarray(wavelength_nm, dtype))
    return EntranceGrid(rays, w, cell, pts[..., :2])
