"""Small lenses built in code for the analytic tests (mm)."""

import jax.numpy as jnp

from jaxbokeh import lens_from_prescription, parse_prescription


def surface(radius, thickness, nd=None, sd=10.0, conic=0.0, aspheric=None, stop=False):
    return {
        "radius": radius,
        "thickness": thickness,
        "semi_diameter": sd,
        "conic": conic,
        "material": None if nd is None else {"nd": nd},
        "aspheric": aspheric or {},
        "stop": stop,
    }


def make_lens(surfaces, dtype=jnp.float64, name="test"):
    return lens_from_prescription(parse_prescription({"name": name, "surfaces": surfaces}), dtype)


def axial_fan(n, h_max, z0=-1.0, dtype=jnp.float64):
    """Rays parallel to the axis at heights 0 .. h_max along y (n of them)."""
    y = jnp.linspace(0.0, h_max, n, dtype=dtype)
    o = jnp.stack([jnp.zeros_like(y), y, jnp.full_like(y, z0)], -1)
    d = jnp.broadcast_to(jnp.asarray([0.0, 0.0, 1.0], dtype), o.shape)
    return o, d


# An afocal plate (no power: EFL infinite, no paraxial focus), as a lens YAML file.
PLATE_YAML = """\
name: plate
units: mm
surfaces:
  - {id: '1', radius: null, thickness: 5.0, material: {nd: 1.5168, vd: 64.17},
     semi_diameter: 10.0, stop: true}
  - {id: '2', radius: null, thickness: 20.0, material: null, semi_diameter: 10.0}
"""


def write_plate(directory):
    """The afocal plate written as `directory/plate.yaml`; returns the path."""
    path = directory / "plate.yaml"
    path.write_text(PLATE_YAML)
    return path
