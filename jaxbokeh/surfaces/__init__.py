"""Surface geometry: sag, slope and normals of plane, sphere, conic and asphere.

May import: jaxbokeh._arrays (and jax, equinox, jaxtyping, numpy).

Names are imported on first use (`jaxbokeh._lazy`): the NumPy parts need no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh.surfaces._coefficients import coefficient_arrays, powers_from_arrays
    from jaxbokeh.surfaces._numpy_sag import sag_numpy, sag_parts_numpy, sag_slope_numpy
    from jaxbokeh.surfaces._sag import conic_root, sag, sag_and_slope, surface_normal

__getattr__, __dir__ = attach(__name__, __file__)

__all__ = [
    "coefficient_arrays",
    "conic_root",
    "powers_from_arrays",
    "sag",
    "sag_and_slope",
    "sag_numpy",
    "sag_parts_numpy",
    "sag_slope_numpy",
    "surface_normal",
]
