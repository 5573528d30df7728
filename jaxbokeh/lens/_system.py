"""The lens as a pytree: surfaces stacked into arrays so the tracer can `lax.scan` them.

Frame and units: millimetres, z = 0 at the first vertex, +z toward the image; curvature
c = 1/R with the patents' sign (+ = centre of curvature on the image side). Wavelengths
in nanometres.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

__all__ = ["LensSystem", "D_LINE_NM", "F_LINE_NM", "C_LINE_NM", "cauchy_b", "cauchy_index"]

D_LINE_NM = 587.5618
F_LINE_NM = 486.1327
C_LINE_NM = 656.2725


def _inv2(lam_nm):
    return (1e3 / lam_nm) ** 2  # 1/um^2


def cauchy_b(nd, vd):
    """B (um^2) of the Cauchy model n = n_d + B (1/lambda^2 - 1/lambda_d^2)."""
    return (nd - 1) / (vd * (_inv2(F_LINE_NM) - _inv2(C_LINE_NM)))


def cauchy_index(nd, vd, wavelength_nm):
    """Two-term Cauchy index n = A + B / lambda^2 fixed by n_d and the Abbe number V_d.

    Exact at the d-line and with n_F - n_C = (n_d - 1) / V_d; vd = inf is non-dispersive.
    (A stand-in until catalog glasses arrive; its error against catalogs is not yet measured.)
    """
    return nd + cauchy_b(nd, vd) * (_inv2(wavelength_nm) - _inv2(D_LINE_NM))


class LensSystem(eqx.Module):
    """A rotationally symmetric lens: S surfaces from object to image, stacked.

    Differentiable leaves (all float): `curvature` (1/mm), `conic`, `even` (S, Ne)
    coefficients of r^2, r^4, ... (mm^(1-p)), `odd` (S, No) coefficients of r^1, r^3, ...,
    `thickness` (S,) to the next surface (last: to the image plane), `semi_diameter`,
    `nd`, `vd` (medium after each surface; vd = inf: non-dispersive), `object_index`.
    Proxy spheres for the aspheric bracket (`proxy_*`) are built offline in float64 and
    are not differentiated. `aspheric` flags surfaces that need the iterative solver.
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
    proxy_curvature: Float[Array, " s"]
    proxy_lo: Float[Array, " s"]
    proxy_hi: Float[Array, " s"]
    aspheric: Bool[Array, " s"]
    stop: int = eqx.field(static=True)
    name: str = eqx.field(static=True, default="lens")
    labels: tuple[str, ...] = eqx.field(static=True, default=())

    @property
    def num_surfaces(self) -> int:
        return self.curvature.shape[0]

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
    def dispersion(self) -> Float[Array, " s"]:
        """Cauchy B coefficient (um^2) of the medium after each surface (0: non-dispersive)."""
        return cauchy_b(self.nd, self.vd)

    @property
    def image_z(self) -> Float[Array, ""]:
        """Axial position of the image plane (mm)."""
        return jnp.sum(self.thickness)

    def indices(self, wavelength_nm) -> Float[Array, "... s"]:
        """Refractive index after each surface at the given wavelength(s) (nm)."""
        lam = jnp.asarray(wavelength_nm, self.dtype)[..., None]
        return cauchy_index(self.nd, self.vd, lam)

    def astype(self, dtype) -> LensSystem:
        """The same lens with every floating leaf cast to `dtype`."""

        def cast(x):
            if eqx.is_array(x) and jnp.issubdtype(x.dtype, jnp.floating):
                return x.astype(dtype)
            return x

        return jax.tree_util.tree_map(cast, self)

    def with_image_distance(self, distance) -> LensSystem:
        """The lens with the last thickness (last vertex to image plane) set to `distance` mm."""
        return eqx.tree_at(lambda l: l.thickness, self, self.thickness.at[-1].set(distance))
