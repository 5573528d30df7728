"""The virtual grinder: onion-ring height maps, dust and fungus, normal maps (thesis Sec. 4).

    field = GrinderParams(rings=80, ring_amplitude=2.0, ...)    # heights in nm
    nmap = normal_map(field, radius=12.0, resolution=2048)       # lengths in mm
    dsx, dsy, t = perturb(nmap, x, y)                            # the tracer's hook

Units and conventions: `_field` (heights nm along +z, lengths mm, slopes dimensionless);
the hook's contract: `_hook`; textures and their grid: `_texture`.

May import: jaxbokeh._arrays (and jax, equinox, jaxtyping, numpy).
"""

from jaxbokeh.grinder._field import (
    NM_PER_MM,
    AbstractHeightField,
    SinusoidalRing,
    analytic_slope,
    height,
    transmission,
)
from jaxbokeh.grinder._hook import AbstractGrinderSurface, AnalyticGrinder, perturb
from jaxbokeh.grinder._params import PARAM_LIMITS, GrinderParams, ParamLimit
from jaxbokeh.grinder._texture import (
    FieldNormalMap,
    HeightMap,
    NormalMap,
    grid,
    grinder_surface,
    height_map,
    lookup,
    normal_map,
    normal_rgb,
    slopes_from_heights,
    sparse_normal_map,
    suggested_resolution,
)

__all__ = [
    "NM_PER_MM",
    "PARAM_LIMITS",
    "AbstractGrinderSurface",
    "AbstractHeightField",
    "AnalyticGrinder",
    "FieldNormalMap",
    "GrinderParams",
    "HeightMap",
    "NormalMap",
    "ParamLimit",
    "SinusoidalRing",
    "analytic_slope",
    "grid",
    "grinder_surface",
    "height",
    "height_map",
    "lookup",
    "normal_map",
    "normal_rgb",
    "perturb",
    "slopes_from_heights",
    "sparse_normal_map",
    "suggested_resolution",
    "transmission",
]
