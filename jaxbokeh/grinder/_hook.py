"""The tracer's hook: the slope perturbation and transmission at a hit on a ground surface.

Contract (what `jaxbokeh.trace` does with it at every hit on a surface that has a grinder):

    dsx, dsy, t = perturb(grinder_surface, x, y)

* x, y: the hit point (mm) in the surface's local frame (vertex at the origin, +z along
  the axis), on the unperturbed surface: the error is nanometres, so moving the hit by it
  changes the hit point by ~1e-6 mm and is neglected.
* dsx, dsy: dimensionless slopes d(dz)/dx, d(dz)/dy of the height error dz = 1e-6 h(x, y)
  mm along +z. The tracer adds them to the surface slope before building the normal:
  with the sag's slope (sx, sy) = (g x, g y), g = (dz/dr) / r, the perturbed surface
  normal is proportional to (-(sx + dsx), -(sy + dsy), 1) (then oriented and normalised
  as the tracer does for the unperturbed one) and refraction uses it.
* t in [0, 1]: dust/fungus transmission; the tracer multiplies the ray's transmission
  (weight) by it. t = 0 blocks the ray, but it stays a traced ray (not a new status).
* Same shape and dtype as x, y (broadcast together); finite for every finite (x, y),
  including r = 0 and points beyond the clear aperture (a texture clamps to its border).
  Differentiable with respect to x, y and every floating leaf of `grinder_surface`.

`grinder_surface` is an `AbstractGrinderSurface`: a `NormalMap` texture (bilinear lookup,
the fast default, `normal_map`) or an `AnalyticGrinder` (height field + clear radius: the
height is differentiated at the hit point itself, no texture; the reference the texture is
checked against). Which surfaces get one is the caller's choice (the thesis: aspheres only).
"""

from __future__ import annotations

import abc

import equinox as eqx
from jaxtyping import Array, ArrayLike, Float

from jaxbokeh.grinder._field import AbstractHeightField, _leaf, analytic_slope

__all__ = ["AbstractGrinderSurface", "AnalyticGrinder", "perturb"]


class AbstractGrinderSurface(eqx.Module):
    """A ground surface error over a clear aperture of `radius` (mm), as the tracer sees it."""

    radius: eqx.AbstractVar[Float[Array, ""]]

    @abc.abstractmethod
    def perturb(
        self, x: Float[ArrayLike, "*shape"], y: Float[ArrayLike, "*shape"]
    ) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"], Float[Array, "*shape"]]:
        """(dsx, dsy, t) at hit points (x, y) (mm): see the module's contract."""


class AnalyticGrinder(AbstractGrinderSurface):
    """The analytic mode: `field`'s exact slope at the hit point (autodiff, no texture)."""

    field: AbstractHeightField
    radius: Float[Array, ""]

    def __init__(self, field: AbstractHeightField, radius):
        self.field = field
        self.radius = _leaf(radius)

    def perturb(self, x, y):
        return analytic_slope(self.field, x, y, self.radius)


def perturb(
    grinder_surface: AbstractGrinderSurface,
    x: Float[ArrayLike, "*shape"],
    y: Float[ArrayLike, "*shape"],
) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"], Float[Array, "*shape"]]:
    """Slope perturbation (dsx, dsy) (dimensionless) and transmission t at hits (x, y) (mm).

    The tracer adds (dsx, dsy) to the surface slope (dz/dx, dz/dy) before computing the
    normal and multiplies the ray's transmission by t (module docstring: the contract).
    """
    return grinder_surface.perturb(x, y)
