"""Render configs (YAML): what `jaxbokeh render CONFIG.yaml` draws.

    name: sony_fe55_on_axis          # output file stem (default: the config's stem)
    lens: ../lenses/sony_fe55.yaml   # relative to this file, else to the working directory
    wavelength_nm: 587.5618
    focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
    light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}   # or position_mm: [x, y, z]
    aperture: {shape: polygon, blades: 6, rotation_deg: 0.0, blade_curvature: 0.0,
               radius_mm: null, softness_mm: 0.0}   # circle | polygon | texture (file: ...)
    sensor: {pixels: 512, size_mm: null, centre_mm: null}   # null: around the probed spot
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

Later issues add top-level blocks (`grinder:`, `frft:`). Unknown keys are errors. Every
error names the file, the key and the value.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib

import yaml

from jaxbokeh.io._errors import InputError

__all__ = ["RenderConfig", "RenderConfigError", "load_render_config", "RENDER_KEYS"]

RENDER_KEYS = {
    "name", "lens", "wavelength_nm", "focus", "light", "aperture", "sensor", "rays", "solver",
    "png", "frft", "grinder",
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
    "sensor": {"pixels", "size_mm", "centre_mm"},
    "solver": {"method", "iterations"},
    "png": {"exposure", "percentile"},
    "frft": {"alpha", "pad"},
    "grinder": {"surfaces", "resolution", "seed", "params"},
}
_GRINDER_PARAMS = {
    "rings", "ring_amplitude", "ring_profile", "ring_width", "spacing_irregularity",
    "amplitude_irregularity", "jitter_amplitude", "jitter_harmonics", "jitter_spectrum",
    "jitter_coherence", "noise_level", "noise_cells", "dust_density", "fungus_density",
    "dust_size", "dust_opacity", "dust_height", "dust_max", "filaments", "filament_segments",
    "dust_image",
}  # fmt: skip


class RenderConfigError(InputError):
    """A render config that cannot be used; names the file, the key and the value."""


@dataclasses.dataclass(frozen=True)
class RenderConfig:
    """A parsed render config (plain values; `jaxbokeh.cli` builds the objects)."""

    path: pathlib.Path
    name: str
    lens: pathlib.Path
    wavelength_nm: float
    focus: dict
    light: dict
    aperture: dict
    sensor: dict
    rays: int
    solver: dict | None
    png: dict
    frft: dict | None = None
    grinder: dict | None = None


def _err(path, key, value, why):
    return RenderConfigError(f"{path}: {key}: {value!r}: {why}")


def _number(path, key, value, *, positive=False, allow_inf=False, integer=False):
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "infinity"):
        value = math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(path, key, value, "expected a number")
    if integer and (not float(value).is_integer() or isinstance(value, float)):
        raise _err(path, key, value, "expected an integer")
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise _err(path, key, value, "expected a finite number")
    if positive and value <= 0:
        raise _err(path, key, value, "expected a positive number")
    return int(value) if integer else float(value)


def _block(path, raw, key):
    block = raw.get(key, {}) or {}
    if not isinstance(block, dict):
        raise _err(path, key, block, "expected a mapping")
    unknown = sorted(set(block) - _SUB[key])
    if unknown:
        raise _err(path, f"{key}.{unknown[0]}", block[unknown[0]],
                   f"unknown key (known: {', '.join(sorted(_SUB[key]))})")  # fmt: skip
    return block


def _resolve(path: pathlib.Path, key: str, value) -> pathlib.Path:
    if not isinstance(value, str) or not value:
        raise _err(path, key, value, "expected a file path")
    for base in (path.parent, pathlib.Path.cwd()):
        candidate = (base / value).resolve()
        if candidate.exists():
            return candidate
    raise _err(path, key, value, "file not found (relative to the config, then the cwd)")


def _focus(path, raw):
    f = _block(path, raw, "focus")
    method = f.get("method", "paraxial")
    if method not in ("paraxial", "rms"):
        raise _err(path, "focus.method", method, "expected 'paraxial' or 'rms'")
    return dict(
        object_distance_mm=_number(
            path,
            "focus.object_distance_mm",
            f.get("object_distance_mm", math.inf),
            positive=True,
            allow_inf=True,
        ),  # fmt: skip
        defocus_mm=_number(path, "focus.defocus_mm", f.get("defocus_mm", 0.0)),
        method=method,
    )


def _light(path, raw):
    li = _block(path, raw, "light")
    if "position_mm" in li:
        pos = li["position_mm"]
        if not isinstance(pos, list) or len(pos) != 3:
            raise _err(path, "light.position_mm", pos, "expected [x, y, z] in mm")
        pos = [_number(path, "light.position_mm", v) for v in pos]
        if pos[2] >= 0:
            raise _err(path, "light.position_mm", pos, "the light must be in front (z < 0)")
        return dict(position_mm=pos)
    field = _number(path, "light.field_deg", li.get("field_deg", 0.0))
    if not -89.0 < field < 89.0:
        raise _err(path, "light.field_deg", field, "expected -89 < field < 89 degrees")
    return dict(
        field_deg=field,
        distance_mm=_number(
            path,
            "light.distance_mm",
            li.get("distance_mm", math.inf),
            positive=True,
            allow_inf=True,
        ),  # fmt: skip
        azimuth_deg=_number(path, "light.azimuth_deg", li.get("azimuth_deg", 90.0)),
    )


def _aperture(path, raw):
    a = _block(path, raw, "aperture")
    shape = a.get("shape", "circle")
    if shape not in ("circle", "polygon", "texture"):
        raise _err(path, "aperture.shape", shape, "expected circle, polygon or texture")
    out = dict(shape=shape)
    if a.get("radius_mm") is not None:
        out["radius_mm"] = _number(path, "aperture.radius_mm", a["radius_mm"], positive=True)
    out["softness_mm"] = _number(path, "aperture.softness_mm", a.get("softness_mm", 0.0))
    if shape == "polygon":
        blades = _number(path, "aperture.blades", a.get("blades", 6), integer=True)
        if blades < 3:
            raise _err(path, "aperture.blades", blades, "expected at least 3 blades")
        curv = _number(path, "aperture.blade_curvature", a.get("blade_curvature", 0.0))
        if not 0.0 <= curv <= 1.0:
            raise _err(path, "aperture.blade_curvature", curv, "expected 0 <= curvature <= 1")
        rot = _number(path, "aperture.rotation_deg", a.get("rotation_deg", 0.0))
        out |= dict(blades=blades, blade_curvature=curv, rotation_deg=rot)
    if shape == "texture":
        out["file"] = _resolve(path, "aperture.file", a.get("file"))
    return out


def _sensor(path, raw):
    s = _block(path, raw, "sensor")
    out = dict(pixels=_number(path, "sensor.pixels", s.get("pixels", 512), integer=True,
                              positive=True))  # fmt: skip
    size = s.get("size_mm")
    out["size_mm"] = None if size is None else _number(path, "sensor.size_mm", size,
                                                       positive=True)  # fmt: skip
    centre = s.get("centre_mm")
    if centre is not None:
        if not isinstance(centre, list) or len(centre) != 2:
            raise _err(path, "sensor.centre_mm", centre, "expected [x, y] in mm or null")
        centre = [_number(path, "sensor.centre_mm", v) for v in centre]
    out["centre_mm"] = centre
    return out


def _solver(path, raw):
    if raw.get("solver") is None:
        return None
    s = _block(path, raw, "solver")
    from jaxbokeh.solvers import SOLVERS

    method = s.get("method", "false_position")
    if method not in SOLVERS:
        raise _err(path, "solver.method", method, f"expected one of {', '.join(SOLVERS)}")
    its = _number(path, "solver.iterations", s.get("iterations", 2), integer=True)
    if its < 0:
        raise _err(path, "solver.iterations", its, "expected >= 0")
    return dict(method=method, iterations=its)


def _frft(path, raw):
    if raw.get("frft") is None:
        return None
    b = _block(path, raw, "frft")
    alpha = b.get("alpha", "auto")
    if alpha != "auto":
        alpha = _number(path, "frft.alpha", alpha)
        if not -2.0 < alpha < 2.0:
            raise _err(path, "frft.alpha", alpha, "expected -2 < alpha < 2 or 'auto'")
    pad = _number(path, "frft.pad", b.get("pad", 2), integer=True, positive=True)
    return dict(alpha=alpha, pad=pad)


def _grinder(path, raw):
    if raw.get("grinder") is None:
        return None
    b = _block(path, raw, "grinder")
    surfaces = b.get("surfaces", "aspheric")
    if surfaces != "aspheric":
        if not isinstance(surfaces, list) or not surfaces:
            raise _err(path, "grinder.surfaces", surfaces, "expected 'aspheric' or a list")
        surfaces = [_number(path, "grinder.surfaces", v, integer=True) for v in surfaces]
    res = b.get("resolution", 1024)
    if res is not None:
        res = _number(path, "grinder.resolution", res, integer=True, positive=True)
        if res < 16:
            raise _err(path, "grinder.resolution", res, "expected >= 16 (or null: analytic)")
    params = b.get("params", {}) or {}
    if not isinstance(params, dict):
        raise _err(path, "grinder.params", params, "expected a mapping")
    params = dict(params)
    for key, value in params.items():
        if key not in _GRINDER_PARAMS:
            raise _err(path, f"grinder.params.{key}", value,
                       f"unknown key (known: {', '.join(sorted(_GRINDER_PARAMS))})")  # fmt: skip
        if key == "dust_image":  # read by `build_grinder` (`jaxbokeh.io.load_dust_image`)
            if value is not None:
                params[key] = str(_resolve(path, "grinder.params.dust_image", value))
            continue
        values = value if isinstance(value, list) else [value]
        for v in values:
            _number(path, f"grinder.params.{key}", v)
    seed = _number(path, "grinder.seed", b.get("seed", 0), integer=True)
    return dict(surfaces=surfaces, resolution=res, seed=seed, params=params)


def load_render_config(path: str | pathlib.Path, rays: int | None = None) -> RenderConfig:
    """Read and check a render config; `rays` overrides its `rays`."""
    path = pathlib.Path(path)
    try:
        with open(path, encoding="utf-8") as f:
            raw = yaml.safe_load(f)
    except OSError as e:
        raise RenderConfigError(f"{path}: cannot read: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise RenderConfigError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(raw, dict):
        raise _err(path, "(top level)", raw, "expected a mapping")
    unknown = sorted(set(raw) - RENDER_KEYS)
    if unknown:
        raise _err(path, unknown[0], raw[unknown[0]],
                   f"unknown key (known: {', '.join(sorted(RENDER_KEYS))})")  # fmt: skip
    if "lens" not in raw:
        raise _err(path, "lens", None, "missing: the lens file to render")
    n = raw.get("rays", 512) if rays is None else rays
    n = _number(path, "rays", n, integer=True, positive=True)
    if n < 8:
        raise _err(path, "rays", n, "expected at least 8 rays per side")
    png = _block(path, raw, "png")
    exposure = png.get("exposure")
    return RenderConfig(
        path=path,
        name=str(raw.get("name", path.stem)),
        lens=_resolve(path, "lens", raw["lens"]),
        wavelength_nm=_number(
            path, "wavelength_nm", raw.get("wavelength_nm", 587.5618), positive=True
        ),  # fmt: skip
        focus=_focus(path, raw),
        light=_light(path, raw),
        aperture=_aperture(path, raw),
        sensor=_sensor(path, raw),
        rays=n,
        solver=_solver(path, raw),
        frft=_frft(path, raw),
        grinder=_grinder(path, raw),
        png=dict(
            exposure=None
            if exposure is None
            else _number(path, "png.exposure", exposure, positive=True),  # fmt: skip
            percentile=_number(
                path, "png.percentile", png.get("percentile", 99.9), positive=True
            ),  # fmt: skip
        ),
    )
