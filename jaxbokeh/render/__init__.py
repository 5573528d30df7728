"""Ray generation, apertures, the sensor rasterizer, bokeh textures."""

from jaxbokeh.render._aperture import (
    AbstractAperture,
    AbstractShapeAperture,
    CircularAperture,
    PolygonAperture,
    TextureAperture,
    edge_ramp,
)
from jaxbokeh.render._raster import Sensor, rasterize

__all__ = [
    "AbstractAperture",
    "AbstractShapeAperture",
    "CircularAperture",
    "PolygonAperture",
    "Sensor",
    "TextureAperture",
    "edge_ramp",
    "rasterize",
]
