"""Surface geometry: sag, slope and normals of plane, sphere, conic and asphere.

May import: jaxbokeh._arrays (and jax, equinox, jaxtyping, numpy).
"""

from jaxbokeh.surfaces._numpy_sag import sag_numpy, sag_parts_numpy
from jaxbokeh.surfaces._sag import conic_root, sag, sag_and_slope, surface_normal

__all__ = ["conic_root", "sag", "sag_and_slope", "sag_numpy", "sag_parts_numpy", "surface_normal"]
