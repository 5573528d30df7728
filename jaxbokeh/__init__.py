"""jaxbokeh: differentiable ray tracing through real aspheric lenses, for bokeh.

Units: millimetres, nanometres for wavelengths; z = 0 at the first lens vertex, +z toward
the image; radii signed as in patents (+: centre of curvature on the image side).

Every public name is imported on first use (PEP 562, `jaxbokeh._lazy`): `import jaxbokeh`
starts no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh._parallel import use_cpu_cores
    from jaxbokeh.fourier import fresnel_alpha, frft, frft2, ringing
    from jaxbokeh.grinder import GrinderParams, grinder_surface, normal_map
    from jaxbokeh.io import (
        Prescription,
        PrescriptionError,
        RaysFileError,
        SurfaceSpec,
        load_lens,
        load_prescription,
        load_rays,
        load_scene,
        parse_prescription,
    )
    from jaxbokeh.lens import (
        LensSystem,
        ParaxialData,
        focus_at_infinity,
        lens_from_prescription,
        paraxial,
        rebuild_proxies,
    )
    from jaxbokeh.render import (
        AnnularAperture,
        CircularAperture,
        PointLight,
        PolygonAperture,
        Sensor,
        TextureAperture,
        rasterize,
        render_bokeh,
    )
    from jaxbokeh.scene import RenderInfo, Scene, render_scene
    from jaxbokeh.solvers import (
        AndersonBjorck,
        Bisection,
        FalsePosition,
        Illinois,
        Newton,
        make_solver,
    )
    from jaxbokeh.trace import (
        BestFocus,
        Rays,
        TraceResult,
        best_focus,
        collimated_grid,
        focus,
        pupil_rays,
        status,
        trace,
        tune_lens,
    )

__getattr__, __dir__ = attach(__name__, __file__)

__version__ = "0.1.0"

__all__ = [
    "AnnularAperture",
    "CircularAperture",
    "PointLight",
    "PolygonAperture",
    "Sensor",
    "TextureAperture",
    "GrinderParams",
    "fresnel_alpha",
    "frft",
    "frft2",
    "grinder_surface",
    "normal_map",
    "ringing",
    "rasterize",
    "render_bokeh",
    "BestFocus",
    "AndersonBjorck",
    "Bisection",
    "FalsePosition",
    "Illinois",
    "Newton",
    "LensSystem",
    "ParaxialData",
    "Prescription",
    "PrescriptionError",
    "Rays",
    "RaysFileError",
    "SurfaceSpec",
    "TraceResult",
    "best_focus",
    "collimated_grid",
    "focus",
    "focus_at_infinity",
    "lens_from_prescription",
    "load_lens",
    "load_prescription",
    "load_rays",
    "load_scene",
    "RenderInfo",
    "Scene",
    "render_scene",
    "make_solver",
    "paraxial",
    "parse_prescription",
    "pupil_rays",
    "rebuild_proxies",
    "status",
    "trace",
    "tune_lens",
    "use_cpu_cores",
]
