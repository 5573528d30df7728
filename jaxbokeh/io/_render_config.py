"""Render configs (YAML): what `jaxbokeh render CONFIG.yaml` draws.

    name: sony_fe55_on_axis          # output file stem (default: the config's stem)
    lens: ../lenses/sony_fe55.yaml   # relative to this file, else to the working directory
    wavelength_nm: 587.5618
    focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
    light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}   # or position_mm: [x, y, z]
    aperture: {shape: polygon, blades: 6, rotation_deg: 0.0, blade_curvature: 0.0,
               radius_mm: null, softness_mm: 0.0}   # circle | polygon | texture (file: ...)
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
`GrinderParams` keyword), the solver methods `jaxbokeh.solvers.SOLVERS`.

The file is read by the bounded safe YAML reader (`jaxbokeh.io._yaml`: size, depth and
alias limits; duplicate keys are errors). Unknown keys are errors, and every value is
checked against its range before anything is built: sizes that set memory (rays, sensor
pixels, FrFT pad, grinder resolution and pools) against the limits below, stated in the
message with the memory the value would take. Every problem in a file is collected into
one `RenderConfigError` (`problems`, one line each, `file: key: value: why`, the value
shortened by `show_value`); a check that combines two values runs when both are valid.

`config_mapping(cfg)` is the plain mapping that reads back to `cfg`, and
`write_render_config(mapping, path)` writes one as YAML (floats as `repr`, so they read
back to the same float64; `.inf`; paths relative to the file where they share a directory).
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
import numbers
import os
import pathlib
from collections.abc import Sequence

import yaml

from jaxbokeh.grinder import PARAM_LIMITS, GrinderParams
from jaxbokeh.io._errors import InputError, show_value
from jaxbokeh.io._lens_io import WAVELENGTH_RANGE_NM
from jaxbokeh.io._outputs import atomic_paths, check_output_file
from jaxbokeh.io._yaml import YamlError, read_yaml, yaml_number
from jaxbokeh.solvers import SOLVERS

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
    "config_mapping",
    "load_render_config",
    "write_render_config",
    "APERTURE_SHAPES",
    "FOCUS_METHODS",
    "RENDER_KEYS",
    "RENDER_LIMITS",
    "GRINDER_LIMITS",
]

# sizes (they set memory and time)
RAYS_MIN, RAYS_MAX = 8, 4096  # entrance grid side: RAYS_MAX^2 = 16.8 M rays
SENSOR_PIXELS_MAX = 8192  # sensor side in pixels
BLADES_MIN, BLADES_MAX = 3, 64  # polygon iris blades
FRFT_PAD_MAX = 8  # FrFT zero padding factor
FRFT_SIZE_MAX = 8192  # FrFT array side: sensor pixels x pad
GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX = 16, 4096  # normal-map side per surface
SOLVER_ITERATIONS_MAX = 64  # as in lens files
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

APERTURE_SHAPES = ("circle", "polygon", "texture")
FOCUS_METHODS = ("paraxial", "rms")  # jaxbokeh.trace.focus(method=...)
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
    """`aperture:`: shape "circle" | "polygon" | "texture"; radius (mm, None: the lens stop's
    semi-diameter), edge softness (mm); blades, rotation (degrees) and blade curvature for a
    polygon (None otherwise); the texture's image file (resolved; None otherwise)."""

    shape: str
    radius_mm: float | None
    softness_mm: float
    blades: int | None
    rotation_deg: float | None
    blade_curvature: float | None
    file: pathlib.Path | None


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


class _Check:
    """The problems found in one config so far, each `file: key: value: why`."""

    def __init__(self, path: pathlib.Path):
        self.path = path
        self.problems: list[str] = []

    def bad(self, key, value, why) -> None:
        """Record one problem (and return None: the checked value is unusable)."""
        self.problems.append(f"{self.path}: {key}: {show_value(value)}: {why}")


def _unknown(c: _Check, prefix, key, value, known, see="the README"):
    """An unknown key: the close known names if any, else all of them (when few)."""
    text = str(key)
    name = text if len(text) <= 40 else show_value(text, 40)
    close = difflib.get_close_matches(text, sorted(known), n=3, cutoff=0.6)
    if close:
        hint = f"did you mean {' or '.join(close)}?"
    elif len(known) <= 14:
        hint = f"known: {', '.join(sorted(known))}"
    else:
        hint = f"{len(known)} known: see {see}"
    c.bad(f"{prefix}{name}", value, f"unknown key ({hint})")


def _fmt(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def _number(c: _Check, key, value, *, positive=False, allow_inf=False, integer=False):
    """A finite number (or .inf where allowed); an integer where asked (not 2.5, not 2.0);
    None (a problem recorded) otherwise."""
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "infinity"):
        value = math.inf
    x = yaml_number(value)
    if x is None:
        return c.bad(key, value, "expected a number")
    if integer and not isinstance(value, int):
        return c.bad(key, value, "expected an integer")
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        return c.bad(key, value, "expected a finite number")
    if positive and x <= 0:
        return c.bad(key, value, "expected a positive number")
    return value if integer else x


def _within(c: _Check, key, value, lo, hi, *, integer=False, open_lo=False, open_hi=False,
            unit="", limit=""):  # fmt: skip
    """A number in [lo, hi] (open ends where asked), else None with the range (and its
    constant) in the problem."""
    x = _number(c, key, value, integer=integer)
    if x is None:
        return None
    if (x <= lo if open_lo else x < lo) or (x >= hi if open_hi else x > hi):
        lo_s = f"{_fmt(lo)} {'<' if open_lo else '<='}"
        hi_s = f"{'<' if open_hi else '<='} {_fmt(hi)}"
        what = "an integer" if integer else "a number"
        unit = f" {unit}" if unit else ""
        limit = f" ({limit})" if limit else ""
        return c.bad(key, value, f"expected {what} {lo_s} {key} {hi_s}{unit}{limit}")
    return x


def _distance(c: _Check, key, value):
    """A positive distance in mm, .inf for infinity, finite ones up to DISTANCE_MAX_MM."""
    x = _number(c, key, value, positive=True, allow_inf=True)
    if x is not None and math.isfinite(x) and x > DISTANCE_MAX_MM:
        return c.bad(key, value, f"expected at most {DISTANCE_MAX_MM:g} mm (DISTANCE_MAX_MM) "
                                 f"or .inf for infinity")  # fmt: skip
    return x


def _point(c: _Check, key, value, n, bound, limit, names="xyz"):
    """A list of `n` numbers within +-bound mm, as a tuple (None if any is bad)."""
    if not isinstance(value, list) or len(value) != n:
        return c.bad(key, value, f"expected [{', '.join(names[:n])}] in mm")
    items = [
        _within(c, f"{key}[{i}]", v, -bound, bound, unit="mm", limit=limit)
        for i, v in enumerate(value)
    ]
    return None if None in items else tuple(items)


def _block(c: _Check, raw, key):
    """The mapping under `key` ({} if absent or null; None, a problem, if not a mapping);
    each unknown key in it is a problem."""
    block = raw.get(key)
    if block is None:
        return {}
    if not isinstance(block, dict):
        return c.bad(key, block, "expected a mapping")
    for k in sorted(set(block) - _SUB[key], key=str):
        _unknown(c, f"{key}.", k, block[k], _SUB[key])
    return block


def _resolve(c: _Check, key: str, value) -> pathlib.Path | None:
    if not isinstance(value, str) or not value or "\0" in value:
        return c.bad(key, value, "expected a file path")
    for base in (c.path.parent, pathlib.Path.cwd()):
        candidate = (base / value).resolve()
        if candidate.is_file():
            return candidate
        if candidate.exists():
            return c.bad(key, value, f"not a file: {show_value(str(candidate))}")
    return c.bad(key, value, "file not found (relative to the config, then the cwd)")


def _name_problem(name: str) -> str | None:
    if not name or name in (".", ".."):
        return "expected a non-empty file name"
    if len(name) > NAME_MAX_CHARS:
        return f"expected at most {NAME_MAX_CHARS} characters (NAME_MAX_CHARS), got {len(name)}"
    if any(ch in name for ch in "/\\") or ".." in name:
        return "expected a plain file stem (no '/', '\\' or '..': outputs stay in --out)"
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        return "expected a plain file stem (no control characters)"
    if pathlib.PureWindowsPath(name).drive:
        return "expected a plain file stem (no drive letter)"
    return None


def _name(c: _Check, raw) -> str | None:
    """`name`: the stem of the output files, which must stay inside --out."""
    value = raw.get("name", c.path.stem)
    if isinstance(value, bool) or not isinstance(value, str | int):
        return c.bad("name", value, "expected a file name (text)")
    why = _name_problem(str(value))
    return c.bad("name", value, why) if why else str(value)


def _choice(c: _Check, key, value, choices, why):
    if isinstance(value, str) and value in choices:
        return value
    return c.bad(key, value, why)


def _focus(c: _Check, raw):
    f = _block(c, raw, "focus")
    if f is None:
        return None
    return FocusConfig(
        object_distance_mm=_distance(
            c, "focus.object_distance_mm", f.get("object_distance_mm", math.inf)
        ),
        defocus_mm=_within(
            c,
            "focus.defocus_mm",
            f.get("defocus_mm", 0.0),
            -DEFOCUS_MAX_MM,
            DEFOCUS_MAX_MM,
            open_lo=True,
            open_hi=True,
            unit="mm",
            limit="DEFOCUS_MAX_MM",
        ),  # fmt: skip
        method=_choice(
            c,
            "focus.method",
            f.get("method", "paraxial"),
            FOCUS_METHODS,
            "expected 'paraxial' or 'rms'",
        ),  # fmt: skip
    )


def _light(c: _Check, raw):
    li = _block(c, raw, "light")
    if li is None:
        return None
    if "position_mm" in li:
        for k in sorted((set(li) & _SUB["light"]) - {"position_mm"}):
            c.bad(f"light.{k}", li[k], "not used with light.position_mm (give one or the other)")
        pos = _point(c, "light.position_mm", li["position_mm"], 3, POSITION_MAX_MM,
                     "POSITION_MAX_MM")  # fmt: skip
        if pos is not None and pos[2] >= 0:
            pos = c.bad("light.position_mm", list(pos), "the light must be in front (z < 0)")
        return LightConfig(None, None, None, pos)
    return LightConfig(
        field_deg=_within(
            c,
            "light.field_deg",
            li.get("field_deg", 0.0),
            -FIELD_MAX_DEG,
            FIELD_MAX_DEG,
            open_lo=True,
            open_hi=True,
            unit="degrees",
            limit="FIELD_MAX_DEG",
        ),  # fmt: skip
        distance_mm=_distance(c, "light.distance_mm", li.get("distance_mm", math.inf)),
        azimuth_deg=_within(
            c,
            "light.azimuth_deg",
            li.get("azimuth_deg", 90.0),
            -ANGLE_MAX_DEG,
            ANGLE_MAX_DEG,
            unit="degrees",
        ),  # fmt: skip
        position_mm=None,
    )


def _polygon(c: _Check, a):
    blades = _within(c, "aperture.blades", a.get("blades", 6), BLADES_MIN, BLADES_MAX,
                     integer=True, limit="BLADES_MIN, BLADES_MAX")  # fmt: skip
    rotation = _within(c, "aperture.rotation_deg", a.get("rotation_deg", 0.0), -ANGLE_MAX_DEG,
                       ANGLE_MAX_DEG, unit="degrees")  # fmt: skip
    curvature = _within(c, "aperture.blade_curvature", a.get("blade_curvature", 0.0), 0.0, 1.0)
    return dict(blades=blades, rotation_deg=rotation, blade_curvature=curvature)


def _aperture(c: _Check, raw):
    a = _block(c, raw, "aperture")
    if a is None:
        return None
    shape = _choice(
        c,
        "aperture.shape",
        a.get("shape", "circle"),
        APERTURE_SHAPES,
        f"expected {', '.join(APERTURE_SHAPES[:-1])} or {APERTURE_SHAPES[-1]}",
    )
    if shape is not None:  # keys of another shape: only when the shape is known
        for key in (*_POLYGON_ONLY, "file"):
            wants = "texture" if key == "file" else "polygon"
            if key in a and shape != wants:
                c.bad(f"aperture.{key}", a[key], f"only used with shape: {wants} "
                                                 f"(shape is {shape})")  # fmt: skip
    radius = a.get("radius_mm")
    if radius is not None:
        radius = _within(c, "aperture.radius_mm", radius, 0.0, LENGTH_MAX_MM, open_lo=True,
                         unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    softness = _within(c, "aperture.softness_mm", a.get("softness_mm", 0.0), 0.0,
                       LENGTH_MAX_MM, unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    polygon = _polygon(c, a) if shape == "polygon" else dict.fromkeys(_POLYGON_ONLY)
    file = _resolve(c, "aperture.file", a.get("file")) if shape == "texture" else None
    return ApertureConfig(shape=shape, radius_mm=radius, softness_mm=softness, file=file,
                          **polygon)  # fmt: skip


def _rays(c: _Check, raw, override):
    key = "rays" if override is None else "rays (--rays)"
    n = _number(c, key, raw.get("rays", 512) if override is None else override, integer=True)
    if n is not None and not RAYS_MIN <= n <= RAYS_MAX:
        grid = 7 * 4 * float(n) ** 2  # origins, directions and weights in float32
        return c.bad(key, n, f"expected an integer {RAYS_MIN} <= rays <= {RAYS_MAX} per side "
                             f"(RAYS_MIN, RAYS_MAX): {n}^2 = {float(n) ** 2:.3g} rays take "
                             f"{_gb(grid)} for the entrance grid alone in float32 "
                             f"({_gb(7 * 4 * RAYS_MAX**2)} at the limit)")  # fmt: skip
    return n


def _pixels(c: _Check, s):
    pixels = _number(c, "sensor.pixels", s.get("pixels", 512), integer=True)
    if pixels is not None and not 1 <= pixels <= SENSOR_PIXELS_MAX:
        return c.bad("sensor.pixels", pixels,
                     f"expected an integer 1 <= sensor.pixels <= {SENSOR_PIXELS_MAX} "
                     f"(SENSOR_PIXELS_MAX): a float32 image of {pixels}^2 pixels takes "
                     f"{_gb(4 * float(pixels) ** 2)}")  # fmt: skip
    return pixels


def _pitch(c: _Check, s, pixels):
    """`sensor.pitch_mm`: a pixel pitch, not with `size_mm`; pitch x pixels within the
    sensor sizes allowed."""
    pitch = s.get("pitch_mm")
    if pitch is None:
        return None
    if s.get("size_mm") is not None:
        c.bad("sensor.pitch_mm", pitch, "not used with sensor.size_mm (give one or the other)")
    pitch = _within(c, "sensor.pitch_mm", pitch, 0.0, LENGTH_MAX_MM, open_lo=True, unit="mm",
                    limit="LENGTH_MAX_MM")  # fmt: skip
    if pitch is not None and pixels is not None and pitch * pixels > LENGTH_MAX_MM:
        return c.bad("sensor.pitch_mm", pitch,
                     f"sensor.pixels {pixels} x pitch_mm {pitch:g} = {pitch * pixels:g} mm "
                     f"exceeds the sensor side {LENGTH_MAX_MM:g} mm (LENGTH_MAX_MM)")  # fmt: skip
    return pitch


def _sensor(c: _Check, raw):
    s = _block(c, raw, "sensor")
    if s is None:
        return None
    pixels = _pixels(c, s)
    size = s.get("size_mm")
    if size is not None:
        size = _within(c, "sensor.size_mm", size, 0.0, LENGTH_MAX_MM, open_lo=True,
                       unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    centre = s.get("centre_mm")
    if centre is not None:
        centre = _point(c, "sensor.centre_mm", centre, 2, LENGTH_MAX_MM, "LENGTH_MAX_MM")
    return SensorConfig(pixels=pixels, size_mm=size, pitch_mm=_pitch(c, s, pixels),
                        centre_mm=centre)  # fmt: skip


def _solver(c: _Check, raw):
    if raw.get("solver") is None:
        return None
    s = _block(c, raw, "solver")
    if s is None:
        return None
    method = _choice(c, "solver.method", s.get("method", "false_position"), SOLVERS,
                     f"expected one of {', '.join(SOLVERS)}")  # fmt: skip
    its = _within(c, "solver.iterations", s.get("iterations", 2), 0, SOLVER_ITERATIONS_MAX,
                  integer=True, limit="SOLVER_ITERATIONS_MAX")  # fmt: skip
    return SolverConfig(method=method, iterations=its)


def _frft(c: _Check, raw, pixels):
    if raw.get("frft") is None:
        return None
    b = _block(c, raw, "frft")
    if b is None:
        return None
    alpha = b.get("alpha", "auto")
    if alpha != "auto":
        alpha = _within(c, "frft.alpha", alpha, -2.0, 2.0, open_lo=True, open_hi=True,
                        limit="or 'auto'")  # fmt: skip
    pad = _within(c, "frft.pad", b.get("pad", 2), 1, FRFT_PAD_MAX, integer=True,
                  limit="FRFT_PAD_MAX")  # fmt: skip
    if pad is not None and pixels is not None and pixels * pad > FRFT_SIZE_MAX:
        pad = c.bad("frft.pad", pad,
                    f"sensor.pixels {pixels} x pad {pad} = {pixels * pad} exceeds the FrFT "
                    f"array side {FRFT_SIZE_MAX} (FRFT_SIZE_MAX; complex64 "
                    f"{_gb(8 * float(pixels * pad) ** 2)} per array)")  # fmt: skip
    return FrftConfig(alpha=alpha, pad=pad)


def _grinder_param(c: _Check, key, value):
    """One `grinder.params` value against `PARAM_LIMITS[key]`; lists as tuples."""
    where = f"grinder.params.{key}"
    lim = PARAM_LIMITS[key]
    if lim.kind == "image":  # read by `load_scene` (`jaxbokeh.io.load_dust_image`)
        return None if value is None else _resolve(c, where, value)
    kw = dict(integer=lim.kind in ("int", "ints"), open_lo=lim.open_low, unit=lim.unit)
    if lim.kind == "ints" or (lim.kind == "floats" and isinstance(value, list)):
        if not isinstance(value, list) or not 1 <= len(value) <= _LIST_MAX:
            return c.bad(where, value, f"expected a list of 1 to {_LIST_MAX} numbers")
        items = [_within(c, f"{where}[{i}]", v, lim.low, lim.high, **kw)
                 for i, v in enumerate(value)]  # fmt: skip
        return None if None in items else tuple(items)
    return _within(c, where, value, lim.low, lim.high, **kw)


def _grinder_params(c: _Check, params):
    if params is None:
        return {}
    if not isinstance(params, dict):
        return c.bad("grinder.params", params, "expected a mapping")
    out = {}
    for key, value in params.items():
        if key not in _GRINDER_PARAMS:
            _unknown(c, "grinder.params.", key, value, _GRINDER_PARAMS,
                     "jaxbokeh.grinder.GrinderParams")  # fmt: skip
            continue
        out[key] = _grinder_param(c, key, value)
    harmonics = out.get("jitter_harmonics", _GRINDER_DEFAULTS["jitter_harmonics"])
    spectrum = out.get("jitter_spectrum")
    weights = spectrum if isinstance(spectrum, tuple) else (spectrum,)
    if spectrum is not None and harmonics is not None and len(weights) != len(harmonics):
        c.bad("grinder.params.jitter_spectrum", list(weights),
              f"expected one weight per jitter harmonic {list(harmonics)}")  # fmt: skip
    return out


def _surfaces(c: _Check, surfaces):
    if surfaces == "aspheric":
        return surfaces
    if not isinstance(surfaces, list) or not 1 <= len(surfaces) <= _LIST_MAX:
        why = f"expected 'aspheric' or a list of 1 to {_LIST_MAX} surface indices"
        return c.bad("grinder.surfaces", surfaces, why)
    items = [_within(c, f"grinder.surfaces[{i}]", v, 0, 10_000, integer=True)
             for i, v in enumerate(surfaces)]  # fmt: skip
    return None if None in items else tuple(items)


def _grinder(c: _Check, raw):
    if raw.get("grinder") is None:
        return None
    b = _block(c, raw, "grinder")
    if b is None:
        return None
    res = b.get("resolution", 1024)
    if res is not None:
        res = _within(c, "grinder.resolution", res, GRINDER_RESOLUTION_MIN,
                      GRINDER_RESOLUTION_MAX, integer=True,
                      limit="GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX; null: "
                      "analytic")  # fmt: skip
    return GrinderConfig(
        surfaces=_surfaces(c, b.get("surfaces", "aspheric")),
        resolution=res,
        seed=_within(c, "grinder.seed", b.get("seed", 0), 0, 2**32 - 1, integer=True),
        params=_grinder_params(c, b.get("params")),
    )


def _png(c: _Check, raw):
    png = _block(c, raw, "png")
    if png is None:
        return None
    exposure = png.get("exposure")
    if exposure is not None:
        exposure = _number(c, "png.exposure", exposure, positive=True)
    percentile = _within(c, "png.percentile", png.get("percentile", 99.9), 0.0, 100.0,
                         open_lo=True)  # fmt: skip
    return PngConfig(exposure=exposure, percentile=percentile)


def _window(c: _Check, raw):
    """`entrance_window_mm: [x0, x1, y0, y1]` on the entrance plane (None: probed)."""
    value = raw.get("entrance_window_mm")
    if value is None:
        return None
    key = "entrance_window_mm"
    w = _point(c, key, value, 4, LENGTH_MAX_MM, "LENGTH_MAX_MM", ("x0", "x1", "y0", "y1"))
    if w is not None and not (w[0] < w[1] and w[2] < w[3]):
        return c.bad(key, value, "expected x0 < x1 and y0 < y1")
    return w


def _read(c: _Check) -> dict:
    """The top-level mapping; the YAML's own problems and a non-mapping are raised at once
    (nothing else can be checked), duplicate and unknown keys recorded."""
    try:
        doc = read_yaml(c.path)
    except YamlError as e:
        raise RenderConfigError(str(e)) from None
    c.problems += [f"{c.path}: {d}" for d in doc.duplicates]
    raw = doc.data
    if not isinstance(raw, dict):
        c.bad("(top level)", raw, "expected a mapping")
        raise RenderConfigError(c.problems)
    for k in sorted(set(raw) - RENDER_KEYS, key=str):
        _unknown(c, "", k, raw[k], RENDER_KEYS)
    if "lens" not in raw:
        c.bad("lens", None, "missing: the lens file to render")
    return raw


def load_render_config(path: str | pathlib.Path, rays: int | None = None) -> RenderConfig:
    """Read and check a render config; `rays` (the CLI's --rays) overrides its `rays`.
    Every problem found is raised at the end in one `RenderConfigError`."""
    c = _Check(pathlib.Path(path))
    raw = _read(c)
    sensor = _sensor(c, raw)
    cfg = RenderConfig(
        path=c.path,
        name=_name(c, raw),
        lens=_resolve(c, "lens", raw["lens"]) if "lens" in raw else None,
        wavelength_nm=_within(
            c,
            "wavelength_nm",
            raw.get("wavelength_nm", 587.5618),
            WAVELENGTH_MIN_NM,
            WAVELENGTH_MAX_NM,
            unit="nm",
            limit="WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM",
        ),  # fmt: skip
        focus=_focus(c, raw),
        light=_light(c, raw),
        aperture=_aperture(c, raw),
        sensor=sensor,
        rays=_rays(c, raw, rays),
        solver=_solver(c, raw),
        png=_png(c, raw),
        frft=_frft(c, raw, None if sensor is None else sensor.pixels),
        grinder=_grinder(c, raw),
        window_mm=_window(c, raw),
    )
    if c.problems:
        raise RenderConfigError(c.problems)
    return cfg


# ---------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------


def _block_mapping(block, drop_none=()) -> dict:
    return {f.name: getattr(block, f.name) for f in dataclasses.fields(block)
            if not (f.name in drop_none and getattr(block, f.name) is None)}  # fmt: skip


def config_mapping(cfg: RenderConfig) -> dict:
    """The plain mapping that `load_render_config` reads back to `cfg` (but `path`): every
    key written, the defaults too; keys that do not apply (a polygon's blades for a circle,
    the field of a positioned light) left out; paths absolute, lists for tuples."""
    out = {
        "name": cfg.name,
        "lens": cfg.lens,
        "wavelength_nm": cfg.wavelength_nm,
        "focus": _block_mapping(cfg.focus),
        "light": _block_mapping(cfg.light, _SUB["light"]),
        "aperture": _block_mapping(cfg.aperture, (*_POLYGON_ONLY, "file")),
        "sensor": _block_mapping(cfg.sensor),
        "rays": cfg.rays,
        "png": _block_mapping(cfg.png),
    }
    for key in ("solver", "frft", "grinder"):
        block = getattr(cfg, key)
        if block is not None:
            out[key] = _block_mapping(block)
    if cfg.window_mm is not None:
        out["entrance_window_mm"] = cfg.window_mm
    return _plain(out)


def _plain(value, key="(top level)"):
    """`value` as YAML's plain types: str, int, float, None, lists and str-keyed dicts
    (tuples, NumPy and JAX scalars and arrays, paths converted); TypeError otherwise."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _plain(v, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if hasattr(value, "tolist"):  # NumPy / JAX arrays
        return _plain(value.tolist(), key)
    raise TypeError(f"{key}: {show_value(value)}: not a YAML value of a render config")


def _relative(value, directory: pathlib.Path):
    """An absolute path relative to `directory` where the two share a directory below the
    root (a config beside its lenses), else as it is (a config in /tmp for a lens in /work)."""
    if not isinstance(value, str) or not os.path.isabs(value):
        return value
    try:
        common = pathlib.Path(os.path.commonpath([value, directory]))
    except ValueError:  # another drive
        return value
    return value if common == common.parent else os.path.relpath(value, directory)


# the top-level keys in RenderConfig's order
_ORDER = {
    "entrance_window_mm" if f.name == "window_mm" else f.name: i
    for i, f in enumerate(dataclasses.fields(RenderConfig))
}


def write_render_config(mapping: dict, path: str | pathlib.Path) -> pathlib.Path:
    """Write a render config (a mapping as `config_mapping` makes) as YAML at `path`,
    atomically, after checking that it reads back (`RenderConfigError` otherwise, nothing
    written). Floats are written as their `repr` (read back to the same float64),
    infinity as `.inf`; `lens`, `aperture.file` and `grinder.params.dust_image` relative to
    the file's directory where they share one. Returns the path."""
    path = check_output_file(path, "render config")
    data = _plain(mapping)
    if isinstance(data, dict):  # the schema's order (as config_mapping writes it)
        data = dict(sorted(data.items(), key=lambda kv: _ORDER.get(kv[0], len(_ORDER))))
    directory = path.parent.resolve()
    for keys in _PATH_KEYS:
        parent = data
        for k in keys[:-1]:
            parent = parent.get(k) if isinstance(parent, dict) else None
        if isinstance(parent, dict) and keys[-1] in parent:
            parent[keys[-1]] = _relative(parent[keys[-1]], directory)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, default_flow_style=None,
                          width=100)  # fmt: skip
    with atomic_paths(path) as tmp:  # a problem names `path` (atomic_paths renames it)
        tmp.write_text(text, encoding="utf-8")
        load_render_config(tmp)
    return path
