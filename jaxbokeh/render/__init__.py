"""Ray generation, apertures, the sensor rasterizer, bokeh textures."""

from jaxbokeh.render._aperture import (
    AbstractAperture,
    AbstractShapeAperture,
    CircularAperture,
    PolygonAperture,
    TextureAperture,
    edge_ramp,
)

__all__ = [
    "AbstractAperture",
    "AbstractShapeAperture",
    "CircularAperture",
    "PolygonAperture",
    "TextureAperture",
    "edge_ramp",
]
