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

The file is read by the bounded safe YAML reader (`jaxbokeh.io._yaml`: size, depth and
alias limits; duplicate keys are errors). Unknown keys are errors, and every value is
checked against its range before anything is built: sizes that set memory (rays, sensor
pixels, FrFT pad, grinder resolution and pools) against the limits below, stated in the
message with the memory the value would take. Every error reads
`file: key: value: why`, the value shortened (`show_value`).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import pathlib

from jaxbokeh.io._errors import InputError, show_value
from jaxbokeh.io._lens_io import WAVELENGTH_RANGE_NM
from jaxbokeh.io._yaml import YamlError, read_yaml, yaml_number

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
    "load_render_config",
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
LENGTH_MAX_MM = 1000.0  # aperture radius and softness, sensor size and centre
NAME_MAX_CHARS = 200  # `name`: a plain file stem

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
    "name": (1, NAME_MAX_CHARS),
}

# grinder.params: (low, high, kind, unit); kind: "int", "float", "floats" (a number or a
# list), "ints" (a list); see jaxbokeh.grinder.GrinderParams for what each one means
GRINDER_LIMITS = {
    "rings": (1, 2000, "int", ""),
    "ring_amplitude": (0.0, 1000.0, "float", "nm"),
    "ring_profile": (-100.0, 100.0, "floats", ""),
    "ring_width": (0.0, 100.0, "float", ""),  # a fraction of the ring spacing, > 0
    "spacing_irregularity": (0.0, 10.0, "float", ""),
    "amplitude_irregularity": (0.0, 10.0, "float", ""),
    "jitter_amplitude": (0.0, 10.0, "float", "mm"),
    "jitter_harmonics": (1, 64, "ints", ""),  # cycles per turn
    "jitter_spectrum": (0.0, 1000.0, "floats", ""),
    "jitter_coherence": (0.0, 1.0, "float", ""),
    "noise_level": (0.0, 1000.0, "float", "nm"),
    "noise_cells": (1, 4096, "int", ""),
    "dust_density": (0.0, 10.0, "float", "1/mm^2"),
    "fungus_density": (0.0, 10.0, "float", "1/mm^2"),
    "dust_size": (0.0, 10.0, "float", "mm"),
    "dust_opacity": (0.0, 1.0, "float", ""),
    "dust_height": (0.0, 1000.0, "float", "nm"),
    "dust_max": (0, 1024, "int", ""),
    "filaments": (0, 64, "int", ""),
    "filament_segments": (1, 64, "int", ""),
}
_LIST_MAX = 64  # entries of a list parameter (ring_profile, jitter_*, grinder.surfaces)
_OPEN_BELOW = {"ring_width"}  # > low, not >= low

RENDER_KEYS = {
    "name", "lens", "wavelength_nm", "focus", "light", "aperture", "sensor", "rays", "solver",
    "png", "frft", "grinder", "entrance_window_mm",
}  # fmt: skip
_SUB = {
    "focus": {"object_distance_mm", "defocus_mm", "method"},
    "light": {"field_deg", "distance_mm", "azimuth_deg", "position_mm"},
    "aperture": {
        "shape",
        "blades",
        "rotation_deg",
        "blade_curvature",
        "radius_mm",
        "softness_mm",
        "file",
    },  # fmt: skip
    "sensor": {"pixels", "size_mm", "pitch_mm", "centre_mm"},
    "solver": {"method", "iterations"},
    "png": {"exposure", "percentile"},
    "frft": {"alpha", "pad"},
    "grinder": {"surfaces", "resolution", "seed", "params"},
}
_POLYGON_ONLY = ("blades", "rotation_deg", "blade_curvature")
_GRINDER_PARAMS = set(GRINDER_LIMITS) | {"dust_image"}


class RenderConfigError(InputError):
    """A render config that cannot be used; names the file, the key and the value."""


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


def _err(path, key, value, why):
    return RenderConfigError(f"{path}: {key}: {show_value(value)}: {why}")


def _unknown(path, prefix, key, value, known, see="the README"):
    """An unknown key: the close known names if any, else all of them (when few)."""
    text = str(key)
    name = text if len(text) <= 40 else show_value(text, 40)
    close = difflib.get_close_matches(text, sorted(known), n=3, cutoff=0.6)
    if close:
        hint = f"did you mean {' or '.join(close)}?"
    elif len(known) <= 12:
        hint = f"known: {', '.join(sorted(known))}"
    else:
        hint = f"{len(known)} known: see {see}"
    return _err(path, f"{prefix}{name}", value, f"unknown key ({hint})")


def _fmt(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def _number(path, key, value, *, positive=False, allow_inf=False, integer=False):
    """A finite number (or .inf where allowed); an integer where asked (not 2.5, not 2.0)."""
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "infinity"):
        value = math.inf
    x = yaml_number(value)
    if x is None:
        raise _err(path, key, value, "expected a number")
    if integer and not isinstance(value, int):
        raise _err(path, key, value, "expected an integer")
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        raise _err(path, key, value, "expected a finite number")
    if positive and x <= 0:
        raise _err(path, key, value, "expected a positive number")
    return value if integer else x


def _within(path, key, value, lo, hi, *, integer=False, open_lo=False, open_hi=False,
            unit="", limit=""):  # fmt: skip
    """A number in [lo, hi] (open ends where asked); the range (and its constant) in the
    message."""
    x = _number(path, key, value, integer=integer)
    if (x <= lo if open_lo else x < lo) or (x >= hi if open_hi else x > hi):
        lo_s = f"{_fmt(lo)} {'<' if open_lo else '<='}"
        hi_s = f"{'<' if open_hi else '<='} {_fmt(hi)}"
        what = "an integer" if integer else "a number"
        unit = f" {unit}" if unit else ""
        limit = f" ({limit})" if limit else ""
        raise _err(path, key, value, f"expected {what} {lo_s} {key} {hi_s}{unit}{limit}")
    return x


def _distance(path, key, value):
    """A positive distance in mm, .inf for infinity, finite ones up to DISTANCE_MAX_MM."""
    x = _number(path, key, value, positive=True, allow_inf=True)
    if math.isfinite(x) and x > DISTANCE_MAX_MM:
        raise _err(path, key, value, f"expected at most {DISTANCE_MAX_MM:g} mm "
                                     f"(DISTANCE_MAX_MM) or .inf for infinity")  # fmt: skip
    return x


def _block(path, raw, key):
    block = raw.get(key)
    if block is None:
        block = {}
    if not isinstance(block, dict):
        raise _err(path, key, block, "expected a mapping")
    unknown = sorted(set(block) - _SUB[key], key=str)
    if unknown:
        raise _unknown(path, f"{key}.", unknown[0], block[unknown[0]], _SUB[key])
    return block


def _resolve(path: pathlib.Path, key: str, value) -> pathlib.Path:
    if not isinstance(value, str) or not value or "\0" in value:
        raise _err(path, key, value, "expected a file path")
    for base in (path.parent, pathlib.Path.cwd()):
        candidate = (base / value).resolve()
        if candidate.is_file():
            return candidate
        if candidate.exists():
            raise _err(path, key, value, f"not a file: {show_value(str(candidate))}")
    raise _err(path, key, value, "file not found (relative to the config, then the cwd)")


def _name(path: pathlib.Path, raw) -> str:
    """`name`: the stem of the output files, which must stay inside --out."""
    value = raw.get("name", path.stem)
    if isinstance(value, bool) or not isinstance(value, str | int):
        raise _err(path, "name", value, "expected a file name (text)")
    name = str(value)
    why = None
    if not name or name in (".", ".."):
        why = "expected a non-empty file name"
    elif len(name) > NAME_MAX_CHARS:
        why = f"expected at most {NAME_MAX_CHARS} characters (NAME_MAX_CHARS), got {len(name)}"
    elif any(c in name for c in "/\\") or ".." in name:
        why = "expected a plain file stem (no '/', '\\' or '..': outputs stay in --out)"
    elif any(ord(c) < 32 or ord(c) == 127 for c in name):
        why = "expected a plain file stem (no control characters)"
    elif pathlib.PureWindowsPath(name).drive:
        why = "expected a plain file stem (no drive letter)"
    if why:
        raise _err(path, "name", value, why)
    return name


def _focus(path, raw):
    f = _block(path, raw, "focus")
    method = f.get("method", "paraxial")
    if method not in ("paraxial", "rms"):
        raise _err(path, "focus.method", method, "expected 'paraxial' or 'rms'")
    return FocusConfig(
        object_distance_mm=_distance(
            path, "focus.object_distance_mm", f.get("object_distance_mm", math.inf)
        ),
        defocus_mm=_within(
            path,
            "focus.defocus_mm",
            f.get("defocus_mm", 0.0),
            -DEFOCUS_MAX_MM,
            DEFOCUS_MAX_MM,
            open_lo=True,
            open_hi=True,
            unit="mm",
            limit="DEFOCUS_MAX_MM",
        ),  # fmt: skip
        method=method,
    )


def _point(path, key, value, n, bound, limit):
    if not isinstance(value, list) or len(value) != n:
        raise _err(path, key, value, f"expected [{', '.join('xyz'[:n])}] in mm")
    return tuple(
        _within(path, f"{key}[{i}]", v, -bound, bound, unit="mm", limit=limit)
        for i, v in enumerate(value)
    )


def _light(path, raw):
    li = _block(path, raw, "light")
    if "position_mm" in li:
        other = sorted(set(li) - {"position_mm"})
        if other:
            raise _err(path, f"light.{other[0]}", li[other[0]],
                       "not used with light.position_mm (give one or the other)")  # fmt: skip
        pos = _point(path, "light.position_mm", li["position_mm"], 3, POSITION_MAX_MM,
                     "POSITION_MAX_MM")  # fmt: skip
        if pos[2] >= 0:
            raise _err(path, "light.position_mm", list(pos), "the light must be in front (z < 0)")
        return LightConfig(None, None, None, pos)
    field = _within(path, "light.field_deg", li.get("field_deg", 0.0), -FIELD_MAX_DEG,
                    FIELD_MAX_DEG, open_lo=True, open_hi=True, unit="degrees",
                    limit="FIELD_MAX_DEG")  # fmt: skip
    return LightConfig(
        field_deg=field,
        distance_mm=_distance(path, "light.distance_mm", li.get("distance_mm", math.inf)),
        azimuth_deg=_within(
            path,
            "light.azimuth_deg",
            li.get("azimuth_deg", 90.0),
            -ANGLE_MAX_DEG,
            ANGLE_MAX_DEG,
            unit="degrees",
        ),  # fmt: skip
        position_mm=None,
    )


def _aperture(path, raw):
    a = _block(path, raw, "aperture")
    shape = a.get("shape", "circle")
    if shape not in ("circle", "polygon", "texture"):
        raise _err(path, "aperture.shape", shape, "expected circle, polygon or texture")
    out = dict(shape=shape, radius_mm=None, blades=None, rotation_deg=None,
               blade_curvature=None, file=None)  # fmt: skip
    for key in _POLYGON_ONLY:
        if key in a and shape != "polygon":
            raise _err(path, f"aperture.{key}", a[key], f"only used with shape: polygon "
                                                        f"(shape is {shape})")  # fmt: skip
    if "file" in a and shape != "texture":
        raise _err(path, "aperture.file", a["file"], f"only used with shape: texture "
                                                     f"(shape is {shape})")  # fmt: skip
    if a.get("radius_mm") is not None:
        out["radius_mm"] = _within(path, "aperture.radius_mm", a["radius_mm"], 0.0,
                                   LENGTH_MAX_MM, open_lo=True, unit="mm",
                                   limit="LENGTH_MAX_MM")  # fmt: skip
    out["softness_mm"] = _within(path, "aperture.softness_mm", a.get("softness_mm", 0.0), 0.0,
                                 LENGTH_MAX_MM, unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    if shape == "polygon":
        blades = _within(path, "aperture.blades", a.get("blades", 6), BLADES_MIN, BLADES_MAX,
                         integer=True, limit="BLADES_MIN, BLADES_MAX")  # fmt: skip
        curv = _within(path, "aperture.blade_curvature", a.get("blade_curvature", 0.0), 0.0, 1.0)
        rot = _within(path, "aperture.rotation_deg", a.get("rotation_deg", 0.0),
                      -ANGLE_MAX_DEG, ANGLE_MAX_DEG, unit="degrees")  # fmt: skip
        out |= dict(blades=blades, blade_curvature=curv, rotation_deg=rot)
    if shape == "texture":
        out["file"] = _resolve(path, "aperture.file", a.get("file"))
    return ApertureConfig(**out)


def _rays(path, raw, override):
    key = "rays" if override is None else "rays (--rays)"
    n = _number(path, key, raw.get("rays", 512) if override is None else override,
                integer=True)  # fmt: skip
    if not RAYS_MIN <= n <= RAYS_MAX:
        grid = 7 * 4 * float(n) ** 2  # origins, directions and weights in float32
        raise _err(path, key, n, f"expected an integer {RAYS_MIN} <= rays <= {RAYS_MAX} per "
                                 f"side (RAYS_MIN, RAYS_MAX): {n}^2 = {float(n) ** 2:.3g} rays "
                                 f"take {_gb(grid)} for the entrance grid alone in float32 "
                                 f"({_gb(7 * 4 * RAYS_MAX**2)} at the limit)")  # fmt: skip
    return n


def _sensor(path, raw):
    s = _block(path, raw, "sensor")
    pixels = _number(path, "sensor.pixels", s.get("pixels", 512), integer=True)
    if not 1 <= pixels <= SENSOR_PIXELS_MAX:
        raise _err(path, "sensor.pixels", pixels,
                   f"expected an integer 1 <= sensor.pixels <= {SENSOR_PIXELS_MAX} "
                   f"(SENSOR_PIXELS_MAX): a float32 image of {pixels}^2 pixels takes "
                   f"{_gb(4 * float(pixels) ** 2)}")  # fmt: skip
    size = s.get("size_mm")
    if size is not None:
        size = _within(path, "sensor.size_mm", size, 0.0, LENGTH_MAX_MM, open_lo=True,
                       unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    centre = s.get("centre_mm")
    if centre is not None:
        centre = _point(path, "sensor.centre_mm", centre, 2, LENGTH_MAX_MM, "LENGTH_MAX_MM")
    pitch = s.get("pitch_mm")
    if pitch is not None:
        if size is not None:
            raise _err(path, "sensor.pitch_mm", pitch,
                       "not used with sensor.size_mm (give one or the other)")  # fmt: skip
        pitch = _within(path, "sensor.pitch_mm", pitch, 0.0, LENGTH_MAX_MM, open_lo=True,
                        unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
        if pitch * pixels > LENGTH_MAX_MM:
            raise _err(path, "sensor.pitch_mm", pitch,
                       f"sensor.pixels {pixels} x pitch_mm {pitch:g} = {pitch * pixels:g} mm "
                       f"exceeds the sensor side {LENGTH_MAX_MM:g} mm (LENGTH_MAX_MM)")  # fmt: skip
    return SensorConfig(pixels=pixels, size_mm=size, pitch_mm=pitch, centre_mm=centre)


def _solver(path, raw):
    if raw.get("solver") is None:
        return None
    s = _block(path, raw, "solver")
    from jaxbokeh.solvers import SOLVERS

    method = s.get("method", "false_position")
    if not isinstance(method, str) or method not in SOLVERS:
        raise _err(path, "solver.method", method, f"expected one of {', '.join(SOLVERS)}")
    its = _within(path, "solver.iterations", s.get("iterations", 2), 0,
                  SOLVER_ITERATIONS_MAX, integer=True, limit="SOLVER_ITERATIONS_MAX")  # fmt: skip
    return SolverConfig(method=method, iterations=its)


def _frft(path, raw, pixels):
    if raw.get("frft") is None:
        return None
    b = _block(path, raw, "frft")
    alpha = b.get("alpha", "auto")
    if alpha != "auto":
        alpha = _within(path, "frft.alpha", alpha, -2.0, 2.0, open_lo=True, open_hi=True,
                        limit="or 'auto'")  # fmt: skip
    pad = _within(path, "frft.pad", b.get("pad", 2), 1, FRFT_PAD_MAX, integer=True,
                  limit="FRFT_PAD_MAX")  # fmt: skip
    if pixels * pad > FRFT_SIZE_MAX:
        raise _err(path, "frft.pad", pad,
                   f"sensor.pixels {pixels} x pad {pad} = {pixels * pad} exceeds the FrFT "
                   f"array side {FRFT_SIZE_MAX} (FRFT_SIZE_MAX; complex64 "
                   f"{_gb(8 * float(pixels * pad) ** 2)} per array)")  # fmt: skip
    return FrftConfig(alpha=alpha, pad=pad)


def _grinder_param(path, key, value):
    lo, hi, kind, unit = GRINDER_LIMITS[key]
    where = f"grinder.params.{key}"
    kw = dict(integer=kind in ("int", "ints"), open_lo=key in _OPEN_BELOW, unit=unit)
    if kind in ("floats", "ints"):
        if kind == "floats" and not isinstance(value, list):
            return _within(path, where, value, lo, hi, **kw)
        if not isinstance(value, list) or not 1 <= len(value) <= _LIST_MAX:
            raise _err(path, where, value, f"expected a list of 1 to {_LIST_MAX} numbers")
        return tuple(_within(path, f"{where}[{i}]", v, lo, hi, **kw) for i, v in enumerate(value))
    return _within(path, where, value, lo, hi, **kw)


def _grinder(path, raw):
    if raw.get("grinder") is None:
        return None
    b = _block(path, raw, "grinder")
    surfaces = b.get("surfaces", "aspheric")
    if surfaces != "aspheric":
        if not isinstance(surfaces, list) or not 1 <= len(surfaces) <= _LIST_MAX:
            why = f"expected 'aspheric' or a list of 1 to {_LIST_MAX} surface indices"
            raise _err(path, "grinder.surfaces", surfaces, why)
        surfaces = tuple(_within(path, f"grinder.surfaces[{i}]", v, 0, 10_000, integer=True)
                         for i, v in enumerate(surfaces))  # fmt: skip
    res = b.get("resolution", 1024)
    if res is not None:
        res = _within(path, "grinder.resolution", res, GRINDER_RESOLUTION_MIN,
                      GRINDER_RESOLUTION_MAX, integer=True,
                      limit="GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX; null: "
                      "analytic")  # fmt: skip
    params = b.get("params")
    params = {} if params is None else params
    if not isinstance(params, dict):
        raise _err(path, "grinder.params", params, "expected a mapping")
    params = dict(params)
    for key, value in params.items():
        if key not in _GRINDER_PARAMS:
            raise _unknown(path, "grinder.params.", key, value, _GRINDER_PARAMS,
                           "jaxbokeh.grinder.GrinderParams")  # fmt: skip
        if key == "dust_image":  # read by `build_grinder` (`jaxbokeh.io.load_dust_image`)
            if value is not None:
                params[key] = _resolve(path, "grinder.params.dust_image", value)
            continue
        params[key] = _grinder_param(path, key, value)
    harmonics = params.get("jitter_harmonics", (1, 2, 3, 5))
    spectrum = params.get("jitter_spectrum")
    weights = spectrum if isinstance(spectrum, tuple) else (spectrum,)
    if spectrum is not None and len(weights) != len(harmonics):
        raise _err(path, "grinder.params.jitter_spectrum", list(weights),
                   f"expected one weight per jitter harmonic {list(harmonics)}")  # fmt: skip
    seed = _within(path, "grinder.seed", b.get("seed", 0), 0, 2**32 - 1, integer=True)
    return GrinderConfig(surfaces=surfaces, resolution=res, seed=seed, params=params)


def _png(path, raw):
    png = _block(path, raw, "png")
    exposure = png.get("exposure")
    if exposure is not None:
        exposure = _number(path, "png.exposure", exposure, positive=True)
    percentile = _within(path, "png.percentile", png.get("percentile", 99.9), 0.0, 100.0,
                         open_lo=True)  # fmt: skip
    return PngConfig(exposure=exposure, percentile=percentile)


def _window(path, raw):
    """`entrance_window_mm: [x0, x1, y0, y1]` on the entrance plane (None: probed)."""
    value = raw.get("entrance_window_mm")
    if value is None:
        return None
    key = "entrance_window_mm"
    if not isinstance(value, list) or len(value) != 4:
        raise _err(path, key, value, "expected [x0, x1, y0, y1] in mm")
    w = tuple(_within(path, f"{key}[{i}]", v, -LENGTH_MAX_MM, LENGTH_MAX_MM, unit="mm",
                      limit="LENGTH_MAX_MM") for i, v in enumerate(value))  # fmt: skip
    if not (w[0] < w[1] and w[2] < w[3]):
        raise _err(path, key, value, "expected x0 < x1 and y0 < y1")
    return w


def _read(path: pathlib.Path) -> dict:
    try:
        doc = read_yaml(path)
    except YamlError as e:
        raise RenderConfigError(str(e)) from None
    if doc.duplicates:
        raise RenderConfigError(f"{path}: {doc.duplicates[0]}")
    raw = doc.data
    if not isinstance(raw, dict):
        raise _err(path, "(top level)", raw, "expected a mapping")
    unknown = sorted(set(raw) - RENDER_KEYS, key=str)
    if unknown:
        raise _unknown(path, "", unknown[0], raw[unknown[0]], RENDER_KEYS)
    if "lens" not in raw:
        raise _err(path, "lens", None, "missing: the lens file to render")
    return raw


def load_render_config(path: str | pathlib.Path, rays: int | None = None) -> RenderConfig:
    """Read and check a render config; `rays` (the CLI's --rays) overrides its `rays`."""
    path = pathlib.Path(path)
    raw = _read(path)
    sensor = _sensor(path, raw)
    return RenderConfig(
        path=path,
        name=_name(path, raw),
        lens=_resolve(path, "lens", raw["lens"]),
        wavelength_nm=_within(
            path,
            "wavelength_nm",
            raw.get("wavelength_nm", 587.5618),
            WAVELENGTH_MIN_NM,
            WAVELENGTH_MAX_NM,
            unit="nm",
            limit="WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM",
        ),  # fmt: skip
        focus=_focus(path, raw),
        light=_light(path, raw),
        aperture=_aperture(path, raw),
        sensor=sensor,
        rays=_rays(path, raw, rays),
        solver=_solver(path, raw),
        frft=_frft(path, raw, sensor.pixels),
        grinder=_grinder(path, raw),
        png=_png(path, raw),
        window_mm=_window(path, raw),
    )
