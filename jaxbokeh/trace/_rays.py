"""Rays as arrays with a leading ray axis, and the results of a trace."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from jaxbokeh.lens._system import D_LINE_NM

__all__ = ["Rays", "TraceResult"]


class Rays(eqx.Module):
    """Rays: origins (mm), directions (need not be unit length), wavelengths (nm).

    `wavelength` is one scalar shared by every ray (monochromatic: the tracer evaluates
    each medium's index once) or one value per ray (spectral: per ray and surface).
    """

    origins: Float[Array, "rays 3"]
    directions: Float[Array, "rays 3"]
    wavelength: Float[Array, ""] | Float[Array, " rays"]

    def __init__(self, origins, directions, wavelength=D_LINE_NM, dtype=None):
        o = jnp.asarray(origins, dtype)
        dtype = o.dtype if dtype is None else dtype
        if o.ndim != 2 or o.shape[-1] != 3:
            raise ValueError(f"origins must have shape (N, 3), got {o.shape}")
        d = jnp.asarray(directions, dtype)
        if d.shape != o.shape:
            raise ValueError(f"directions must have shape {o.shape}, got {d.shape}")
        self.origins = o
        self.directions = d
        w = jnp.asarray(wavelength, dtype)
        if w.ndim > 1 or (w.ndim == 1 and w.shape[0] != o.shape[0]):
            raise ValueError(
                f"wavelength must be a scalar or have shape ({o.shape[0]},), got {w.shape}"
            )
        self.wavelength = w

    @property
    def count(self) -> int:
        return self.origins.shape[0]

    @property
    def monochromatic(self) -> bool:
        return self.wavelength.ndim == 0

    @property
    def wavelengths(self) -> Float[Array, " rays"]:
        """The wavelength of every ray (nm)."""
        return jnp.broadcast_to(self.wavelength, self.origins.shape[:1])


class TraceResult(eqx.Module):
    """Rays at the image plane (global frame), with a status per ray (`jaxbokeh.status`).

    A ray that failed keeps the position and direction it had when it failed, `surface`
    holds the index of the surface where it failed (-1 for rays that arrived), and `path`
    (when requested) holds the hit points on every surface, shape (surfaces, rays, 3).
    `transmission` is the stop aperture's transmission of each arrived ray (0 for failed
    rays; 1 without an aperture).
    """

    positions: Float[Array, "rays 3"]
    directions: Float[Array, "rays 3"]
    status: Int[Array, " rays"]
    surface: Int[Array, " rays"]
    optical_path: Float[Array, " rays"]
    path: Float[Array, "surfaces rays 3"] | None = None
    transmission: Float[Array, " rays"] | None = None

    @property
    def valid(self):
        return self.status == 0
