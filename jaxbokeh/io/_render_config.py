"""Render configs (YAML): reading and checking what `jaxbokeh render CONFIG.yaml` draws.

The format and its schema (the blocks' dataclasses, their keys, the limits) are in
`jaxbokeh.io._render_config_schema`, the readers of the blocks in `_render_config_blocks`, the
checks of single values in `_render_config_checks`, the writer (`config_mapping`,
`write_render_config`) in `_render_config_write`; the public names of all of them are
importable from here and from `jaxbokeh.io`.

The file is read by the bounded safe YAML reader (`jaxbokeh.io._yaml`: size, depth and
alias limits; duplicate keys are errors). Unknown keys are errors, and every value is
checked against its range before anything is built: sizes that set memory (rays, sensor
pixels, FrFT pad, grinder resolution and pools) against the schema's limits, stated in
the message with the memory the value would take. Every problem in a file is collected into
one `RenderConfigError` (`problems`, one line each, `file: key: value: why`, the value
shortened by `show_value`); a check that combines two values runs when both are valid.
"""

from __future__ import annotations

import pathlib

from jaxbokeh.io._render_config_blocks import (
    _aperture,
    _focus,
    _frft,
    _grinder,
    _light,
    _png,
    _rays,
    _sensor,
    _solver,
    _window,
)
from jaxbokeh.io._render_config_checks import _Check, _name, _read_top, _resolve, _within
from jaxbokeh.io._render_config_schema import (
    _GRINDER_DEFAULTS as _GRINDER_DEFAULTS,  # named here for tests: GrinderParams' defaults
    _GRINDER_PARAMS as _GRINDER_PARAMS,
    ANGLE_MAX_DEG,
    APERTURE_SHAPES,
    BLADES_MAX,
    BLADES_MIN,
    DEFOCUS_MAX_MM,
    DISTANCE_MAX_MM,
    FIELD_MAX_DEG,
    FOCUS_METHODS,
    FRFT_PAD_MAX,
    FRFT_SIZE_MAX,
    GRINDER_LIMITS,
    GRINDER_RESOLUTION_MAX,
    GRINDER_RESOLUTION_MIN,
    LENGTH_MAX_MM,
    MAX_PROBLEMS_SHOWN,
    NAME_MAX_CHARS,
    POSITION_MAX_MM,
    RAYS_MAX,
    RAYS_MIN,
    RENDER_KEYS,
    RENDER_LIMITS,
    SENSOR_PIXELS_MAX,
    SOLVER_ITERATIONS_MAX,
    WAVELENGTH_MAX_NM,
    WAVELENGTH_MIN_NM,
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
)
from jaxbokeh.io._render_config_write import config_mapping, write_render_config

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
    # the limits (`_render_config_schema`), named here too
    "ANGLE_MAX_DEG",
    "BLADES_MAX",
    "BLADES_MIN",
    "DEFOCUS_MAX_MM",
    "DISTANCE_MAX_MM",
    "FIELD_MAX_DEG",
    "FRFT_PAD_MAX",
    "FRFT_SIZE_MAX",
    "GRINDER_RESOLUTION_MAX",
    "GRINDER_RESOLUTION_MIN",
    "LENGTH_MAX_MM",
    "MAX_PROBLEMS_SHOWN",
    "NAME_MAX_CHARS",
    "POSITION_MAX_MM",
    "RAYS_MAX",
    "RAYS_MIN",
    "SENSOR_PIXELS_MAX",
    "SOLVER_ITERATIONS_MAX",
    "WAVELENGTH_MAX_NM",
    "WAVELENGTH_MIN_NM",
]


def _read(c: _Check) -> dict:
    """The top-level mapping; the YAML's own problems and a non-mapping are raised at once
    (nothing else can be checked), duplicate and unknown keys recorded."""
    raw = _read_top(c, RENDER_KEYS, RenderConfigError)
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
