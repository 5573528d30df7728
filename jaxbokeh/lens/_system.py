"""The lens as a pytree: surfaces stacked into arrays so the tracer can `lax.scan` them.

Frame and units: millimetres, z = 0 at the first vertex, +z toward the image; curvature
c = 1/R with the patents' sign (+ = centre of curvature on the image side). Wavelengths
in nanometres.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from jaxbokeh._arrays import cast_floating
from jaxbokeh.glass._dispersion import (
    C_LINE_NM,
    D_LINE_NM,
    F_LINE_NM,
    coefficient_index,
    ndvd_index,
)

__all__ = ["LensSystem", "SurfaceParams", "D_LINE_NM", "F_LINE_NM", "C_LINE_NM"]


class SurfaceParams(eqx.Module):
    """What a ray-surface hit needs of one surface, or of S surfaces stacked along a leading
    axis (`LensSystem.surface_params()`, the sequence `lax.scan` iterates in `trace`).

    Fields as in `LensSystem`: `curvature` (1/mm), `conic`, `even`/`odd` coefficient rows
    (mm^(1-p)), `semi_diameter` (mm), the proxy bracket (`proxy_curvature` 1/mm, axial
    shifts `proxy_lo` <= 0 <= `proxy_hi` mm, curvature envelope `proxy_bend` 1/mm),
    `aspheric` (needs the iterative solver), the tuned `iterations` and `tolerance` (mm;
    0: the tracer's own).
    """

    curvature: Float[Array, "*s"]
    conic: Float[Array, "*s"]
    even: Float[Array, "*s ne"]
    odd: Float[Array, "*s no"]
    semi_diameter: Float[Array, "*s"]
    proxy_curvature: Float[Array, "*s"]
    proxy_lo: Float[Array, "*s"]
    proxy_hi: Float[Array, "*s"]
    proxy_bend: Float[Array, "*s knots"]
    aspheric: Bool[Array, "*s"]
    iterations: Int[Array, "*s"]
    tolerance: Float[Array, "*s"]


class LensSystem(eqx.Module):
    """A rotationally symmetric lens: S surfaces from object to image, stacked.

    Differentiable leaves (all float): `curvature` (1/mm), `conic`, `even` (S, Ne)
    coefficients of r^2, r^4, ... (mm^(1-p)), `odd` (S, No) coefficients of r^1, r^3, ...,
    `thickness` (S,) to the next surface (last: to the image plane), `semi_diameter`,
    `nd`, `vd` (medium after each surface; vd = inf: non-dispersive), `object_index`,
    and `glass` (S, 15) catalog dispersion coefficients (`jaxbokeh.glass`), used where
    `catalog` is set; elsewhere the index follows the n_d/V_d model (`ndvd_index`).
    Proxy spheres for the aspheric bracket (`proxy_*`) are built offline in float64 and
    are not differentiated; `proxy_bend` bounds each asphere's curvature as a function of
    radius (it certifies that a solved hit is the ray's first crossing). `aspheric` flags
    surfaces that need the iterative solver;
    `iterations` holds per-surface solver iteration counts chosen for a tolerance
    (`jaxbokeh.tune_lens`; used by `trace` when `tuned` and no solver is given) and
    `tolerance` the largest final Newton step (mm) of a converged hit per surface (0: the
    tracer's `tolerance` argument).

    Mechanical vignetting: `barrel_z` (B,) and `barrel_radius` (B,) are planar circular stops
    of the barrel (mm; z from the first vertex, global frame), checked on every ray segment
    that crosses their plane (`trace`). B is static (the arrays' shape): a lens without them
    (B = 0, the default) compiles no barrel check at all.
    """

    curvature: Float[Array, " s"]
    conic: Float[Array, " s"]
    even: Float[Array, "s ne"]
    odd: Float[Array, "s no"]
    thickness: Float[Array, " s"]
    semi_diameter: Float[Array, " s"]
    nd: Float[Array, " s"]
    vd: Float[Array, " s"]
    object_index: Float[Array, ""]
    glass: Float[Array, "s 15"]
    catalog: Bool[Array, " s"]
    proxy_curvature: Float[Array, " s"]
    proxy_lo: Float[Array, " s"]
    proxy_hi: Float[Array, " s"]
    proxy_bend: Float[Array, "s knots"]
    aspheric: Bool[Array, " s"]
    iterations: Int[Array, " s"]
    tolerance: Float[Array, " s"]
    stop: int = eqx.field(static=True)
    barrel_z: Float[Array, " b"] = eqx.field(default_factory=lambda: jnp.zeros((0,)))
    barrel_radius: Float[Array, " b"] = eqx.field(default_factory=lambda: jnp.zeros((0,)))
    name: str = eqx.field(static=True, default="lens")
    labels: tuple[str, ...] = eqx.field(static=True, default=())
    tuned: bool = eqx.field(static=True, default=False)
    # the distinct per-surface counts of a tuned lens, ascending (static: `trace` compiles one
    # solver branch per count; empty: every count 1..MAX_TUNED_ITERATIONS)
    tuned_counts: tuple[int, ...] = eqx.field(static=True, default=())

    @property
    def num_surfaces(self) -> int:
        return self.curvature.shape[0]

    @property
    def num_barrel_stops(self) -> int:
        return self.barrel_z.shape[0]

    @property
    def dtype(self):
        return self.curvature.dtype

    @property
    def vertices(self) -> Float[Array, " s"]:
        """Axial position of each surface vertex (mm), first vertex at z = 0."""
        return jnp.concatenate(
            [jnp.zeros((1,), self.thickness.dtype), jnp.cumsum(self.thickness[:-1])]
        )

    @property
    def image_z(self) -> Float[Array, ""]:
        """Axial position of the image plane (mm)."""
        return jnp.sum(self.thickness)

    def indices(self, wavelength_nm) -> Float[Array, "... s"]:
        """Refractive index after each surface at the given wavelength(s) (nm)."""
        lam = jnp.asarray(wavelength_nm, self.dtype)[..., None]
        model = ndvd_index(self.nd, self.vd, lam)
        return jnp.where(self.catalog, coefficient_index(self.glass, lam), model)

    def surface_params(self) -> SurfaceParams:
        """Every surface's hit parameters, stacked (S leading)."""
        return SurfaceParams(**{f: getattr(self, f) for f in SurfaceParams.__dataclass_fields__})

    def surface(self, i: int) -> SurfaceParams:
        """Surface `i`'s hit parameters (0-based)."""
        return jax.tree_util.tree_map(lambda a: a[i], self.surface_params())

    def astype(self, dtype) -> LensSystem:
        """The same lens with every floating leaf cast to `dtype`."""
        return cast_floating(self, dtype)

    def with_image_distance(self, distance) -> LensSystem:
        """The lens with the last thickness (last vertex to image plane) set to `distance` mm."""
        return eqx.tree_at(lambda l: l.thickness, self, self.thickness.at[-1].set(distance))
