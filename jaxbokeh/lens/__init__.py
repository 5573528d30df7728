"""Lens systems as pytrees, their construction from prescriptions, and paraxial data; the
prescription itself as plain data (`Prescription`, `SurfaceSpec`, `GlassWarning`; read and
validated by `jaxbokeh.io`).

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers (and jax,
equinox, jaxtyping, numpy).
"""

from jaxbokeh.lens._build import lens_from_prescription, rebuild_proxies, surface_params
from jaxbokeh.lens._paraxial import ParaxialData, focus_at_infinity, paraxial, paraxial_trace
from jaxbokeh.lens._spec import GlassWarning, Prescription, SurfaceSpec
from jaxbokeh.lens._system import (
    C_LINE_NM,
    D_LINE_NM,
    F_LINE_NM,
    LensSystem,
    SurfaceParams,
)

__all__ = [
    "C_LINE_NM",
    "D_LINE_NM",
    "F_LINE_NM",
    "GlassWarning",
    "LensSystem",
    "ParaxialData",
    "Prescription",
    "SurfaceParams",
    "SurfaceSpec",
    "focus_at_infinity",
    "lens_from_prescription",
    "paraxial",
    "paraxial_trace",
    "rebuild_proxies",
    "surface_params",
]
