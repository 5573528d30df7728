"""The render-config schema: the typed blocks, their keys and the limits on their values.

A render config (YAML) is what `jaxbokeh render CONFIG.yaml` draws:

    name: sony_fe55_on_axis          # output file stem (default: the config's stem)
    lens: ../lenses/sony_fe55.yaml   # relative to this file, else to the working directory
    wavelength_nm: 587.5618
    focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
    light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}   # or position_mm: [x, y, z]
    aperture: {shape: polygon, blades: 6, rotation_deg: 0.0, blade_curvature: 0.0,
               radius_mm: null, softness_mm: 0.0}   # circle | polygon | annulus | texture
                                      # (file: ...); annulus: a telescope pupil,
                                      # {shape: annulus, obstruction: 0.4, vanes: 4,
                                      #  vane_width_mm: 0.5, rotation_deg: 0.0}
    sensor: {pixels: 512, size_mm: null, centre_mm: null}   # null: around the probed spot
                                      # (or pitch_mm: the pixel pitch, not with size_mm)
    rays: 512                         # entrance grid side (rays^2 rays)
    solver: {method: false_position, iterations: 2}         # optional (default: trace's)
    png: {exposure: null, percentile: 99.9}
    frft: {alpha: auto, pad: 2}       # optional: Fresnel ringing at the aperture's edge;
                                      # alpha: a number or auto (from the Fresnel number)
    grinder: {surfaces: aspheric, resolution: 1024, seed: 0,   # optional: onion rings, dust
              params: {rings: 80, ring_amplitude: 2.0, noise_level: 0.3, ...}}
                                      # params: jaxbokeh.grinder.GrinderParams keywords
                                      # (heights nm, lengths mm); resolution null: analytic;
                                      # dust_image: an image file (relative to this file)
                                      # of dust transmission over [-R, R]^2 of each surface
    entrance_window_mm: [x0, x1, y0, y1]   # optional: the ray grid on the entrance plane
                                      # (mm; null: probed from the lens)

One schema: each block is a frozen dataclass (`FocusConfig`, ...) whose fields are the
block's keys; the grinder's keys and ranges are `jaxbokeh.grinder.PARAM_LIMITS` (every
`GrinderParams` keyword), the solver methods `jaxbokeh.solvers.SOLVERS`. The sizes that set
memory and time, and the physical ranges, are the constants below (`RENDER_LIMITS`); the
reader is `jaxbokeh.io._render_config`, the writer `jaxbokeh.io._render_config_write`.
"""

from __future__ import annotations

import dataclasses
import inspect
import pathlib
from collections.abc import Sequence

from jaxbokeh.grinder import PARAM_LIMITS, GrinderParams
from jaxbokeh.io._errors import InputError
from jaxbokeh.io._limits import RAYS_MAX, RAYS_MIN, SOLVER_ITERATIONS_MAX, WAVELENGTH_RANGE_NM

__all__ = [
    "ApertureConfig",
    "FocusConfig",
    "FrftConfig",
    "GrinderConfig",
    "LightConfig",
    "PngConfig",
    "RenderConfig",
    "SensorConfig",
    "SolverConfig",
    "RenderConfigError",
    "APERTURE_SHAPES",
    "FOCUS_METHODS",
    "RENDER_KEYS",
    "RENDER_LIMITS",
    "GRINDER_LIMITS",
]

# sizes (they set memory and time)
SENSOR_PIXELS_MAX = 8192  # sensor side in pixels
BLADES_MIN, BLADES_MAX = 3, 64  # polygon iris blades
VANES_MAX = 64  # spider vanes of an annulus (0 to this)
FRFT_PAD_MAX = 8  # FrFT zero padding factor
FRFT_SIZE_MAX = 8192  # FrFT array side: sensor pixels x pad
GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX = 16, 4096  # normal-map side per surface
# physical ranges
# where the glass formulas and the nd/vd model hold: one range for the CLI and configs
WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM = WAVELENGTH_RANGE_NM
FIELD_MAX_DEG = 89.0  # |light.field_deg| < this
ANGLE_MAX_DEG = 360.0  # |azimuth_deg|, |rotation_deg|
DISTANCE_MAX_MM = 1e9  # finite object and light distances (1000 km; beyond: .inf)
POSITION_MAX_MM = 1e6  # |light.position_mm| components
DEFOCUS_MAX_MM = 1000.0  # |focus.defocus_mm|
LENGTH_MAX_MM = 1000.0  # aperture radius and softness, sensor size, centre, entrance window
NAME_MAX_CHARS = 200  # `name`: a plain file stem
MAX_PROBLEMS_SHOWN = 50  # lines of one error message (`problems` holds them all)

RENDER_LIMITS = {
    "rays": (RAYS_MIN, RAYS_MAX),
    "sensor.pixels": (1, SENSOR_PIXELS_MAX),
    "aperture.blades": (BLADES_MIN, BLADES_MAX),
    "aperture.vanes": (0, VANES_MAX),
    "frft.pad": (1, FRFT_PAD_MAX),
    "sensor.pixels x frft.pad": (1, FRFT_SIZE_MAX),
    "grinder.resolution": (GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX),
    "solver.iterations": (0, SOLVER_ITERATIONS_MAX),
    "wavelength_nm": (WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM),
    "light.field_deg": (-FIELD_MAX_DEG, FIELD_MAX_DEG),
    "focus.defocus_mm": (-DEFOCUS_MAX_MM, DEFOCUS_MAX_MM),
    "entrance_window_mm": (-LENGTH_MAX_MM, LENGTH_MAX_MM),
    "name": (1, NAME_MAX_CHARS),
}

# grinder.params: one entry per jaxbokeh.grinder.GrinderParams keyword (but seed, key),
# declared next to the class: (low, high, kind, unit, open_low)
GRINDER_LIMITS = PARAM_LIMITS
_LIST_MAX = 64  # entries of a list parameter (ring_profile, jitter_*, grinder.surfaces)

APERTURE_SHAPES = ("circle", "polygon", "annulus", "texture")
FOCUS_METHODS = ("paraxial", "rms")  # jaxbokeh.trace.focus(method=...)
# the aperture keys that only some shapes use (None in the config of the others)
_SHAPE_KEYS = {
    "blades": ("polygon",),
    "rotation_deg": ("polygon", "annulus"),
    "blade_curvature": ("polygon",),
    "obstruction": ("annulus",),
    "vanes": ("annulus",),
    "vane_width_mm": ("annulus",),
    "file": ("texture",),
}
_POLYGON_ONLY = ("blades", "rotation_deg", "blade_curvature")
_PATH_KEYS = (("lens",), ("aperture", "file"), ("grinder", "params", "dust_image"))


class RenderConfigError(InputError):
    """A render config that cannot be used: every problem found in it (`problems`, each
    `file: key: value: why`), one per line in the message (the first problem first)."""

    def __init__(self, problems: str | Sequence[str]):
        if isinstance(problems, str):  # a message (one problem a line) made again from text
            problems = problems.splitlines() or [problems]
        self.problems = tuple(problems)
        lines = list(self.problems[:MAX_PROBLEMS_SHOWN])
        if len(self.problems) > MAX_PROBLEMS_SHOWN:
            lines.append(f"({len(self.problems) - MAX_PROBLEMS_SHOWN} more problems not shown)")
        super().__init__("\n".join(lines))


@dataclasses.dataclass(frozen=True)
class FocusConfig:
    """`focus:`: the object distance focused on (mm, inf: at infinity), the sensor's shift
    from that focus (mm, + away from the lens) and the focus method ("paraxial" | "rms")."""

    object_distance_mm: float
    defocus_mm: float
    method: str


@dataclasses.dataclass(frozen=True)
class LightConfig:
    """`light:`: a point light at a field angle (degrees), a distance (mm, inf: collimated)
    and an azimuth (degrees), or at `position_mm` (x, y, z) mm (then the first three are
    None, and the other way round)."""

    field_deg: float | None
    distance_mm: float | None
    azimuth_deg: float | None
    position_mm: tuple[float, float, float] | None


@dataclasses.dataclass(frozen=True)
class ApertureConfig:
    """`aperture:`: shape "circle" | "polygon" | "annulus" | "texture"; radius (mm, None: the
    lens stop's semi-diameter), edge softness (mm); blades, rotation (degrees) and blade
    curvature for a polygon; the texture's image file (resolved); for an annulus (a
    telescope pupil, `jaxbokeh.render.AnnularAperture`) the obstruction ratio (inner /
    outer radius, in [0, 1)), the number of spider vanes, their width (mm) and rotation
    (degrees). Keys another shape does not use are None."""

    shape: str
    radius_mm: float | None
    softness_mm: float
    blades: int | None
    rotation_deg: float | None
    blade_curvature: float | None
    file: pathlib.Path | None
    obstruction: float | None = None
    vanes: int | None = None
    vane_width_mm: float | None = None


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """`sensor:`: side in pixels; side in mm or pixel pitch in mm (at most one: size =
    pitch x pixels; both None: sized around the probed spot); centre (x, y) mm (None: the
    probed spot's centre)."""

    pixels: int
    size_mm: float | None
    pitch_mm: float | None
    centre_mm: tuple[float, float] | None


@dataclasses.dataclass(frozen=True)
class SolverConfig:
    """`solver:`: a `jaxbokeh.solvers.SOLVERS` name and its iteration count."""

    method: str
    iterations: int


@dataclasses.dataclass(frozen=True)
class PngConfig:
    """`png:`: the PNG's exposure (None: from `percentile`, the percentile mapped to white)."""

    exposure: float | None
    percentile: float


@dataclasses.dataclass(frozen=True)
class FrftConfig:
    """`frft:`: the FrFT order (a number in (-2, 2) or "auto": from the Fresnel number) and
    the zero padding factor."""

    alpha: float | str
    pad: int


@dataclasses.dataclass(frozen=True)
class GrinderConfig:
    """`grinder:`: the ground surfaces ("aspheric" or surface indices), the normal-map side
    (None: analytic), the seed, and `jaxbokeh.grinder.GrinderParams` keywords (lists as
    tuples; `dust_image` a resolved path)."""

    surfaces: str | tuple[int, ...]
    resolution: int | None
    seed: int
    params: dict


@dataclasses.dataclass(frozen=True)
class RenderConfig:
    """A parsed render config: plain, checked values (`jaxbokeh.io.load_scene` builds the
    objects). `window_mm` is `entrance_window_mm` (x0, x1, y0, y1) mm, None: probed."""

    path: pathlib.Path
    name: str
    lens: pathlib.Path
    wavelength_nm: float
    focus: FocusConfig
    light: LightConfig
    aperture: ApertureConfig
    sensor: SensorConfig
    rays: int
    solver: SolverConfig | None
    png: PngConfig
    frft: FrftConfig | None = None
    grinder: GrinderConfig | None = None
    window_mm: tuple[float, float, float, float] | None = None


_BLOCKS = {
    "focus": FocusConfig,
    "light": LightConfig,
    "aperture": ApertureConfig,
    "sensor": SensorConfig,
    "solver": SolverConfig,
    "png": PngConfig,
    "frft": FrftConfig,
    "grinder": GrinderConfig,
}
# the keys of each block: its dataclass's fields
_SUB = {k: {f.name for f in dataclasses.fields(c)} for k, c in _BLOCKS.items()}
# the top-level keys: RenderConfig's fields (window_mm written entrance_window_mm)
_FIELDS = {f.name for f in dataclasses.fields(RenderConfig)}
RENDER_KEYS = (_FIELDS - {"path", "window_mm"}) | {"entrance_window_mm"}
# grinder.params: GrinderParams' keywords (seed and key are not params: `grinder.seed`)
_GRINDER_DEFAULTS = {
    k: p.default
    for k, p in inspect.signature(GrinderParams.__init__).parameters.items()
    if k not in ("self", "seed", "key")
}
_GRINDER_PARAMS = set(_GRINDER_DEFAULTS)
