"""Reading and writing formats: prescriptions, Zemax files, lenses, rays, render configs and
scenes (`load_scene`), fit configs (`load_fit_config`, `load_fit_scene`) and fit outputs
(`write_fit_outputs`), image files (OpenImageIO) and render outputs (`write_render`); the
bounded YAML reader (`read_yaml`), the vendor glass catalogs (`find_glass`), lens drawings
(matplotlib, `lens_figure`) and the checks and atomic writes of output files (`atomic_paths`,
`strict_json`).

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers, jaxbokeh.lens,
jaxbokeh.trace, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier, jaxbokeh.scene,
jaxbokeh.fitting (and jax, equinox, jaxtyping, numpy, yaml, matplotlib, OpenImageIO,
refractiveindex). It reads and writes
formats only: what it reads becomes a Scene or a lens, and no numerics live here.

Names are imported on first use (`jaxbokeh._lazy`): reading a prescription starts no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh.io._cache import cache_dir, cache_key, load_cached, save_cached
    from jaxbokeh.io._errors import InputError, OutputError, show_value
    from jaxbokeh.io._fit_config import (
        MAX_STEPS_MAX,
        FitConfig,
        FitConfigError,
        FitTarget,
        load_fit_config,
        load_fit_scene,
        read_image_metadata,
    )
    from jaxbokeh.io._fit_outputs import (
        FIT_OUTPUTS,
        fit_figure,
        fit_output_paths,
        loss_figure,
        params_mapping,
        radial_profile,
        write_fit_outputs,
    )
    from jaxbokeh.io._glass_catalog import (
        VENDORS,
        CatalogGlass,
        GlassError,
        catalog_glasses,
        catalog_names,
        find_glass,
        glass_from_file,
        is_plain_match,
    )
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
        write_jpeg_codes,
        write_png,
    )
    from jaxbokeh.io._lens_io import RaysFileError, load_lens, load_rays
    from jaxbokeh.io._limits import (
        MAX_RAYS,
        RAYS_MAX,
        RAYS_MIN,
        SOLVER_ITERATIONS_MAX,
        WAVELENGTH_RANGE_NM,
        index_problem,
        wavelength_problem,
    )
    from jaxbokeh.io._outputs import atomic_paths, check_output_dir, check_output_file, strict_json
    from jaxbokeh.io._plot import (
        MatplotlibMissing,
        default_fields,
        draw_lens,
        element_outlines,
        lens_figure,
        meridional_fan,
    )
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
    from jaxbokeh.io._yaml import YamlDocument, YamlError, parse_yaml, read_yaml
    from jaxbokeh.io._zemax import ZemaxError, decode_zmx, parse_zmx, read_zmx

__getattr__, __dir__ = attach(__name__, __file__)

__all__ = [
    "cache_dir",
    "cache_key",
    "load_cached",
    "save_cached",
    "InputError",
    "OutputError",
    "show_value",
    "atomic_paths",
    "check_output_dir",
    "check_output_file",
    "strict_json",
    "FitConfig",
    "FitConfigError",
    "FitTarget",
    "load_fit_config",
    "load_fit_scene",
    "read_image_metadata",
    "MAX_STEPS_MAX",
    "FIT_OUTPUTS",
    "fit_figure",
    "fit_output_paths",
    "loss_figure",
    "params_mapping",
    "radial_profile",
    "write_fit_outputs",
    "GlassWarning",
    "ImageError",
    "auto_exposure",
    "load_aperture_texture",
    "load_dust_image",
    "read_image",
    "write_jpeg_codes",
    "read_transmission",
    "to_grayscale",
    "tonemap",
    "write_exr",
    "write_png",
    "MAX_RAYS",
    "Prescription",
    "PrescriptionError",
    "RaysFileError",
    "SurfaceSpec",
    "WAVELENGTH_RANGE_NM",
    "index_problem",
    "load_lens",
    "load_prescription",
    "load_rays",
    "parse_prescription",
    "prescription_to_mapping",
    "wavelength_problem",
    "CatalogGlass",
    "GlassError",
    "VENDORS",
    "catalog_glasses",
    "catalog_names",
    "find_glass",
    "glass_from_file",
    "is_plain_match",
    "MatplotlibMissing",
    "default_fields",
    "draw_lens",
    "element_outlines",
    "lens_figure",
    "meridional_fan",
    "ApertureConfig",
    "FocusConfig",
    "FrftConfig",
    "GrinderConfig",
    "LightConfig",
    "PngConfig",
    "RAYS_MAX",
    "RAYS_MIN",
    "RenderConfig",
    "RenderConfigError",
    "SOLVER_ITERATIONS_MAX",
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
    "YamlDocument",
    "YamlError",
    "parse_yaml",
    "read_yaml",
    "ZemaxError",
    "decode_zmx",
    "parse_zmx",
    "read_zmx",
]
