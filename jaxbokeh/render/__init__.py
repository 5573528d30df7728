"""Ray generation, apertures, the sensor rasterizer, bokeh textures.

May import: jaxbokeh._arrays, jaxbokeh.surfaces, jaxbokeh.lens, jaxbokeh.trace (and jax, equinox,
jaxtyping, numpy).
"""

from jaxbokeh.render._aperture import (
    AbstractAperture,
    AbstractShapeAperture,
    AnnularAperture,
    CircularAperture,
    PolygonAperture,
    TextureAperture,
    edge_ramp,
)
from jaxbokeh.render._bokeh import BokehProbe, aim_window, auto_sensor, render_bokeh
from jaxbokeh.render._lights import EntranceGrid, PointLight, entrance_grid, entrance_plane_z
from jaxbokeh.render._raster import Sensor, rasterize

__all__ = [
    "BokehProbe",
    "EntranceGrid",
    "PointLight",
    "aim_window",
    "auto_sensor",
    "entrance_grid",
    "entrance_plane_z",
    "render_bokeh",
    "AbstractAperture",
    "AbstractShapeAperture",
    "AnnularAperture",
    "CircularAperture",
    "PolygonAperture",
    "Sensor",
    "TextureAperture",
    "edge_ramp",
    "rasterize",
]
