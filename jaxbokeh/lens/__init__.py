"""Lens systems as pytrees, their construction from prescriptions, and paraxial data; the
prescription itself as plain data (`Prescription`, `SurfaceSpec`, `GlassWarning`; read and
validated by `jaxbokeh.io`).

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers (and jax,
equinox, jaxtyping, numpy).

Names are imported on first use (`jaxbokeh._lazy`): the prescription types need no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh.lens._build import lens_from_prescription, rebuild_proxies, surface_params
    from jaxbokeh.lens._paraxial import ParaxialData, focus_at_infinity, paraxial, paraxial_trace
    from jaxbokeh.lens._paraxial64 import indices64, paraxial64, proxy_widths64
    from jaxbokeh.lens._spec import GlassWarning, Prescription, SurfaceSpec
    from jaxbokeh.lens._system import (
        C_LINE_NM,
        D_LINE_NM,
        F_LINE_NM,
        LensSystem,
        SurfaceParams,
    )

__getattr__, __dir__ = attach(__name__, __file__)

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
    "indices64",
    "lens_from_prescription",
    "paraxial",
    "paraxial64",
    "paraxial_trace",
    "proxy_widths64",
    "rebuild_proxies",
    "surface_params",
]
