"""Reading and writing formats: prescriptions, Zemax files, lenses, rays, render configs and
scenes (`load_scene`), image files (OpenImageIO) and render outputs (`write_render`).

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers, jaxbokeh.lens,
jaxbokeh.trace, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier, jaxbokeh.scene (and jax,
equinox, jaxtyping, numpy, yaml, matplotlib, OpenImageIO, refractiveindex). It reads and writes
formats only: what it reads becomes a Scene or a lens, and no numerics live here.
"""

from jaxbokeh.io._errors import InputError, OutputError, show_value
from jaxbokeh.io._image import (
    ImageError,
    auto_exposure,
    load_aperture_texture,
    load_dust_image,
    read_image,
    read_transmission,
    to_grayscale,
    tonemap,
    write_exr,
    write_png,
)
from jaxbokeh.io._lens_io import RaysFileError, load_lens, load_rays
from jaxbokeh.io._prescription import (
    GlassWarning,
    Prescription,
    PrescriptionError,
    SurfaceSpec,
    load_prescription,
    parse_prescription,
    prescription_to_mapping,
)
from jaxbokeh.io._render_config import (
    ApertureConfig,
    FocusConfig,
    FrftConfig,
    GrinderConfig,
    LightConfig,
    PngConfig,
    RenderConfig,
    RenderConfigError,
    SensorConfig,
    SolverConfig,
    config_mapping,
    load_render_config,
    write_render_config,
)
from jaxbokeh.io._scene_io import (
    load_scene,
    output_paths,
    save_scene,
    scene_from_config,
    write_render,
)
from jaxbokeh.io._zemax import ZemaxError, parse_zmx, read_zmx

__all__ = [
    "InputError",
    "OutputError",
    "show_value",
    "GlassWarning",
    "ImageError",
    "auto_exposure",
    "load_aperture_texture",
    "load_dust_image",
    "read_image",
    "read_transmission",
    "to_grayscale",
    "tonemap",
    "write_exr",
    "write_png",
    "Prescription",
    "PrescriptionError",
    "RaysFileError",
    "SurfaceSpec",
    "load_lens",
    "load_prescription",
    "load_rays",
    "parse_prescription",
    "prescription_to_mapping",
    "ApertureConfig",
    "FocusConfig",
    "FrftConfig",
    "GrinderConfig",
    "LightConfig",
    "PngConfig",
    "RenderConfig",
    "RenderConfigError",
    "SensorConfig",
    "SolverConfig",
    "config_mapping",
    "load_render_config",
    "write_render_config",
    "load_scene",
    "output_paths",
    "save_scene",
    "scene_from_config",
    "write_render",
    "ZemaxError",
    "parse_zmx",
    "read_zmx",
]
