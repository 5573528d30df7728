"""The lens prescription as plain data: `SurfaceSpec`, `Prescription`, `GlassWarning`.

Frozen dataclasses of Python numbers (lengths in mm, surfaces from the object side to the image
side), as a data sheet states them once validated. They are read and checked by
`jaxbokeh.io` (`load_prescription`, `parse_prescription`, `load_zmx`) and stacked into a
`LensSystem` pytree by `lens_from_prescription`; nothing here reads a file or validates.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["GlassWarning", "Prescription", "SurfaceSpec"]


class GlassWarning(UserWarning):
    """Glass names that were not used (unknown, or contradicting the stated n_d): the lens
    loaded with the stated n_d/V_d instead (`glass_source: auto`)."""


@dataclasses.dataclass(frozen=True)
class SurfaceSpec:
    """One refracting (or dummy) surface as written in a data sheet; lengths in mm."""

    radius: float | None
    thickness: float
    nd: float = 1.0
    vd: float | None = None
    semi_diameter: float = math.inf
    conic: float = 0.0
    aspheric: Mapping[int, float] = dataclasses.field(default_factory=dict)
    stop: bool = False
    label: str = ""
    glass: str | None = None  # glass name as written in the data sheet
    catalog_glass: str | None = None  # 'VENDOR:NAME' it resolved to (None: nd/vd model)
    dispersion: tuple[float, ...] | None = None  # its 15 coefficients (jaxbokeh.glass)
    fallback_nd_vd: bool = False  # nd/vd only for an unresolved name (Zemax GLAS semantics)
    not_in_catalogs: bool = False  # the sheet says: name not in the catalogs, nd/vd are the data

    @property
    def curvature(self) -> float:
        return 0.0 if self.radius is None else 1.0 / self.radius

    @property
    def is_aspheric(self) -> bool:
        return any(v != 0.0 for v in self.aspheric.values())


@dataclasses.dataclass(frozen=True)
class Prescription:
    """A validated lens prescription: surfaces from object to image, all lengths in mm."""

    name: str
    surfaces: tuple[SurfaceSpec, ...]
    source: str = "<mapping>"
    object_index: float = 1.0
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    notes: tuple[str, ...] = ()  # adjustments made while loading (e.g. clipped apertures)
    glass_source: str = "auto"
    glass_catalogs: tuple[str, ...] | None = None
    solver: tuple[str, int] | None = None  # (method, iterations) the lens asks to be traced with
    barrel: tuple[tuple[float, float], ...] = ()  # mechanical stops (z_mm, radius_mm), see README

    @property
    def stop_index(self) -> int:
        return next(i for i, s in enumerate(self.surfaces) if s.stop)
