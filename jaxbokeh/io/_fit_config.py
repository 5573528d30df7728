"""Fit configs (YAML): what `jaxbokeh fit CONFIG.yaml` fits, read and checked.

    render: ../bokeh/canon_rf50_on_axis_grinder.yaml  # a render config, relative to this file,
                                        # or an inline render-config mapping (its relative
                                        # paths resolve against this file's folder)
    target:
      file: target.png                  # any OpenImageIO format; relative to this file, then
                                        # the cwd (`--target FILE` replaces it, cwd-relative)
      response: srgb                    # linear (default) | srgb | gamma (with gamma: 2.2)
      channel: luminance                # an index, or luminance (Rec. 709, RGB/RGBA);
                                        # required for a multi-channel image
      crop: [x0, y0, width, height]     # px of the file, inside the image (default: all)
      pixel_pitch_um: 15.0              # the target's pixel pitch (default: the sensor grid)
      center_px: [x, y]                 # where the sensor centre lands, px of the file
                                        # (before the crop; needs pixel_pitch_um)
      clip: 1.0                         # saturation level, target units (default: auto)
      nan: error                        # error (default) | mask: NaN/inf pixels left out
    observation: {exposure: fit, background: fit, shift: fit, rotation_deg: 0.0, scale: 1.0,
                  blur_px: 0.0, gain: null, read_noise: null}
                                        # each "fit" or a number; shift "fit" or [dx, dy]
                                        # (px); gain, read_noise: numbers or null (estimated)
    free:                               # scene paths (jaxbokeh.scene.parameter_paths; a
      - {path: frft.alpha, init: 0.12, bounds: [0.05, 0.3]}   # vector leaf as path[k]) or
      - {path: grinder.ring_amplitude, init: 1.5, bounds: [0.0, 10.0],   # nuisance names
         prior: {normal: [1.5, 0.5]}}   # prior: {normal: [mu, sigma]} | {uniform: [lo, hi]}
                                        # | {lognormal: [mu, sigma]} (issue 5; optional)
    solver: levenberg_marquardt         # jaxbokeh.fitting.SOLVERS
    rtol: 1.0e-6
    atol: 1.0e-8
    max_steps: 50                       # solver steps per stage (`--max-steps` overrides)
    schedule: [{rays: 64, bin: 2, max_steps: 20}, {rays: 128}]   # coarse to fine (default:
                                        # one stage at the render's rays, bin 1)
    starts: 1                           # multi-start: the best of this many
    spread: 0.3                         # relative spread of the other starts
    seed: 0
    set: {aperture.radius_mm: 10.0}     # scene paths set before the fit
    defocus_sign: 1                     # 1 | -1 | {header: EXTNAME, map: {S4: 1, S25: -1}}

A path with brackets inside a flow mapping is quoted (`{path: "lens.surfaces[3].conic"}`:
YAML reads an unquoted `[` there as a list); block style needs no quotes.

`defocus_sign` multiplies the scene's `focus.defocus_mm` (after `set:`) and the init and
bounds of a free `focus.defocus_mm` ([lo, hi] -> [-hi, -lo]); `header` is a key of the
target's metadata as OpenImageIO reads it (FITS header cards; matched without regard to
case), `map` its values (compared as text) -> signs. So one config serves both focus CCDs.

Every problem in the file is collected into one `FitConfigError` (`file: key: value: why`),
the target image's too (missing or unreadable, wrong channel count, a crop outside it, NaN
pixels). Unknown keys are errors naming the known ones. The scene is built by
`load_fit_scene`, which also checks the `set:` and `free:` paths against the scene.
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
import re
from typing import Any

import numpy as np

from jaxbokeh.fitting import (
    FIT,
    NUISANCE,
    RESPONSES,
    SOLVERS,
    FitSpec,
    FreeParameter,
    ObservationSpec,
    Stage,
)
from jaxbokeh.io._errors import InputError, show_value
from jaxbokeh.io._image import REC709_LUMA, ImageError, _oiio, read_image
from jaxbokeh.io._render_config import load_render_config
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
from jaxbokeh.io._render_config_checks import (
    _Check,
    _name,
    _number,
    _read_top,
    _resolve,
    _unknown,
    _within,
)
from jaxbokeh.io._render_config_schema import (
    _SUB,
    MAX_PROBLEMS_SHOWN,
    RAYS_MAX,
    RAYS_MIN,
    RENDER_KEYS,
    WAVELENGTH_MAX_NM,
    WAVELENGTH_MIN_NM,
    RenderConfig,
    RenderConfigError,
)

__all__ = [
    "FIT_KEYS",
    "MAX_STEPS_MAX",
    "FitConfig",
    "FitConfigError",
    "FitTarget",
    "load_fit_config",
    "load_fit_scene",
    "read_image_metadata",
]

FIT_KEYS = frozenset({"render", "target", "observation", "free", "solver", "rtol", "atol",
                      "max_steps", "schedule", "starts", "spread", "seed", "set",
                      "defocus_sign"})  # fmt: skip
TARGET_KEYS = frozenset({"file", "response", "gamma", "channel", "crop", "pixel_pitch_um",
                         "center_px", "clip", "nan"})  # fmt: skip
OBSERVATION_KEYS = frozenset({"exposure", "background", "shift", "rotation_deg", "scale",
                              "blur_px", "gain", "read_noise"})  # fmt: skip
FREE_KEYS = frozenset({"path", "init", "bounds", "prior"})
STAGE_KEYS = frozenset({"rays", "bin", "max_steps"})
SIGN_KEYS = frozenset({"header", "map"})
PRIORS = ("normal", "lognormal", "uniform")  # {name: [a, b]}: (mu, sigma) or (lo, hi)
MAX_STEPS_MAX = 100_000  # solver steps of one stage
STARTS_MAX = 1000
BIN_MAX = 64
FREE_MAX = 256  # free parameters
# the nuisance names -> the observation key that fixes them
_NUISANCE_KEY = {"exposure": "exposure", "background": "background", "shift_x_px": "shift",
                 "shift_y_px": "shift", "rotation_deg": "rotation_deg", "scale": "scale",
                 "blur_px": "blur_px"}  # fmt: skip


class FitConfigError(InputError):
    """A fit config that cannot be used: every problem found (`problems`, each `file: key:
    value: why`), one per line (the first problem first)."""

    def __init__(self, problems):
        if isinstance(problems, str):
            problems = problems.splitlines() or [problems]
        self.problems = tuple(problems)
        lines = list(self.problems[:MAX_PROBLEMS_SHOWN])
        if len(self.problems) > MAX_PROBLEMS_SHOWN:
            lines.append(f"({len(self.problems) - MAX_PROBLEMS_SHOWN} more problems not shown)")
        super().__init__("\n".join(lines))


@dataclasses.dataclass(frozen=True)
class FitTarget:
    """The target image as the fit sees it: `pixels` (H, W) float64 in the file's units
    (cropped, one channel; NaN/inf pixels as 0 and False in `mask`), `mask` (None: every
    pixel used), the file, the channel used, the crop (x0, y0, width, height; None: the whole
    image), the file's (height, width), the pixel pitch in mm and the sensor centre's pixel
    (x, y) in the cropped grid (None: the target grid is the render's sensor grid), the
    count of NaN/inf pixels masked, and the file's metadata (OpenImageIO attributes)."""

    file: pathlib.Path
    pixels: np.ndarray
    mask: np.ndarray | None
    channel: int | str | None
    crop: tuple[int, int, int, int] | None
    image_shape: tuple[int, int]
    pitch_mm: float | None
    centre_px: tuple[float, float] | None
    nan_pixels: int
    metadata: dict[str, Any]


@dataclasses.dataclass(frozen=True)
class FitConfig:
    """A read fit config: its `path`, the render config (`render`; `render_file` None when
    inline), the checked `target`, the `spec` (`jaxbokeh.fitting.FitSpec`, defocus sign
    applied), the `set:` values, the `defocus_sign` used (+1 / -1) and `max_steps`."""

    path: pathlib.Path
    render: RenderConfig
    render_file: pathlib.Path | None
    target: FitTarget
    spec: FitSpec
    set_values: dict[str, Any]
    defocus_sign: int
    max_steps: int


class _Prefixed(_Check):
    """A `_Check` whose keys are prefixed (an inline render config: `render.sensor.pixels`),
    recording into the fit config's problems."""

    def __init__(self, parent: _Check, prefix: str):
        super().__init__(parent.path)
        self.problems = parent.problems
        self._prefix = prefix

    def bad(self, key, value, why) -> None:
        super().bad(f"{self._prefix}{key}", value, why)


def load_fit_config(
    path: str | os.PathLike, *, target: str | os.PathLike | None = None,
    max_steps: int | None = None,
) -> FitConfig:  # fmt: skip
    """Read and check a fit config (module docstring); `target` (the CLI's --target, relative
    to the cwd) replaces `target.file`, `max_steps` (--max-steps) every stage's step limit.
    The target image is read and checked here. Every problem found is raised at the end in
    one `FitConfigError`."""
    c = _Check(pathlib.Path(path))
    raw = _read(c)
    render, render_file = _render(c, raw.get("render"))
    tgt = _target(c, _mapping(c, raw, "target", TARGET_KEYS), target)
    observation = _observation(c, raw)
    steps = _steps(c, "max_steps", raw.get("max_steps", 50)) if max_steps is None else (
        _steps(c, "max_steps (--max-steps)", max_steps))  # fmt: skip
    schedule = _schedule(c, raw.get("schedule"), render, steps, max_steps is not None)
    sign = _defocus_sign(c, raw.get("defocus_sign", 1), tgt)
    free = _free(c, raw.get("free"), sign)
    _free_against_observation(c, free, observation)
    set_values = _set_values(c, raw.get("set"))
    options = _options(c, raw)
    spec = None
    if not c.problems:
        try:
            spec = FitSpec(free=free, observation=observation, schedule=schedule, **options)
        except ValueError as e:
            c.problems.append(f"{c.path}: {e}")
    if c.problems:
        raise FitConfigError(c.problems)
    return FitConfig(path=c.path, render=render, render_file=render_file, target=tgt,
                     spec=spec, set_values=set_values, defocus_sign=sign,
                     max_steps=steps)  # fmt: skip


def _read(c: _Check) -> dict:
    raw = _read_top(c, FIT_KEYS, FitConfigError)
    for k in ("render", "free"):
        if raw.get(k) is None:
            c.bad(
                k,
                None,
                "missing: "
                + (
                    "the render config (a file or a mapping)"
                    if k == "render"
                    else "the list of free parameters"
                ),
            )
    return raw


def _mapping(c: _Check, raw, key, known) -> dict | None:
    """The mapping under `key` ({} if absent; None, a problem, if not a mapping), unknown
    keys recorded."""
    block = raw.get(key)
    if block is None:
        return {}
    if not isinstance(block, dict):
        return c.bad(key, block, "expected a mapping")
    for k in sorted(set(block) - known, key=str):
        _unknown(c, f"{key}.", k, block[k], known)
    return block


# --- render -----------------------------------------------------------------------------


def _render(c: _Check, value) -> tuple[RenderConfig | None, pathlib.Path | None]:
    if value is None:
        return None, None
    if isinstance(value, dict):
        return _inline_render(_Prefixed(c, "render."), value), None
    file = _resolve(c, "render", value)
    if file is None:
        return None, None
    try:
        return load_render_config(file), file
    except RenderConfigError as e:  # its problems name the render file
        n = len(e.problems)
        c.problems += [f"{c.path}: render: {show_value(value)}: the render config has {n} "
                       f"problem(s):", *e.problems]  # fmt: skip
        return None, file


def _inline_render(c: _Prefixed, raw: dict) -> RenderConfig | None:
    """An inline render config, read as `load_render_config` reads a file (relative paths
    against the fit file's folder); problems keyed `render.<key>`."""
    before = len(c.problems)
    for k in sorted(set(raw) - RENDER_KEYS, key=str):
        _unknown(c, "", k, raw[k], RENDER_KEYS)
    if "lens" not in raw:
        c.bad("lens", None, "missing: the lens file to render")
    sensor = _sensor(c, raw)
    wavelength = _within(c, "wavelength_nm", raw.get("wavelength_nm", 587.5618),
                         WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM, unit="nm",
                         limit="WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM")  # fmt: skip
    cfg = RenderConfig(
        path=c.path, name=_name(c, raw),
        lens=_resolve(c, "lens", raw["lens"]) if "lens" in raw else None,
        wavelength_nm=wavelength, focus=_focus(c, raw), light=_light(c, raw),
        aperture=_aperture(c, raw), sensor=sensor, rays=_rays(c, raw, None),
        solver=_solver(c, raw), png=_png(c, raw),
        frft=_frft(c, raw, None if sensor is None else sensor.pixels),
        grinder=_grinder(c, raw), window_mm=_window(c, raw),
    )  # fmt: skip
    return cfg if len(c.problems) == before else None


# --- target -----------------------------------------------------------------------------


def read_image_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The metadata of an image file's first subimage as OpenImageIO reads it ({attribute
    name: value}; FITS header cards such as EXTNAME and EXPTIME among them, names as OIIO
    spells them). `ImageError` for a file OIIO cannot open."""
    name = os.fspath(path)
    oiio = _oiio()
    inp = oiio.ImageInput.open(name)
    if inp is None:
        raise ImageError(f"{name}: cannot read image: {oiio.geterror() or 'unknown error'}")
    try:
        return {a.name: a.value for a in inp.spec().extra_attribs}
    finally:
        inp.close()


def _target(c: _Check, t: dict | None, override) -> FitTarget | None:
    if t is None:
        return None
    if override is not None:
        key, value = "--target", os.fspath(override)
        file = pathlib.Path(value).resolve()
        if not file.is_file():
            return c.bad(key, value, "file not found" if not file.exists() else "not a file")
    else:
        key, value = "target.file", t.get("file")
        if value is None:
            return c.bad(key, None, "missing: the image to fit (or give --target FILE)")
        file = _resolve(c, key, value)
        if file is None:
            return None
    before = len(c.problems)
    _target_options(c, t)  # recorded even when the image cannot be read
    try:
        image = np.asarray(read_image(file), np.float64)
        metadata = read_image_metadata(file)
    except ImageError as e:
        return c.bad(key, value, str(e).removeprefix(f"{file}: "))
    pixels = _channel(c, t.get("channel"), image, key, value)
    crop = _crop(c, t.get("crop"), image.shape[:2], file)
    if pixels is None or len(c.problems) > before:
        return None
    if crop is not None:
        x0, y0, w, h = crop
        pixels = pixels[y0 : y0 + h, x0 : x0 + w]
    bad = ~np.isfinite(pixels)
    mask = None
    if bad.any():
        if t.get("nan", "error") != "mask":
            i, j = np.argwhere(bad)[0]
            why = (f"{int(bad.sum())} pixel(s) of {file} are NaN or infinite (first at row "
                   f"{i}, column {j} of the fitted region); set target.nan: mask to leave "
                   f"them out of the fit")  # fmt: skip
            return c.bad(key, value, why)
        mask = ~bad
        pixels = np.where(bad, 0.0, pixels)
    pitch = t.get("pixel_pitch_um")
    centre = t.get("center_px")
    if centre is not None and crop is not None:
        centre = (centre[0] - crop[0], centre[1] - crop[1])
    return FitTarget(file=file, pixels=pixels, mask=mask, channel=t.get("channel"), crop=crop,
                     image_shape=tuple(image.shape[:2]),
                     pitch_mm=None if pitch is None else float(pitch) * 1e-3,
                     centre_px=None if centre is None else tuple(float(v) for v in centre),
                     nan_pixels=int(bad.sum()), metadata=metadata)  # fmt: skip


def _target_options(c: _Check, t: dict) -> None:
    """The target's keys that need no image (the values are used as given once valid)."""
    if t.get("pixel_pitch_um") is not None:
        _number(c, "target.pixel_pitch_um", t["pixel_pitch_um"], positive=True)
    centre = t.get("center_px")
    if centre is not None:
        if not isinstance(centre, list) or len(centre) != 2:
            c.bad("target.center_px", centre, "expected [x, y] in px of the image")
        else:
            for i, v in enumerate(centre):
                _number(c, f"target.center_px[{i}]", v)
            if t.get("pixel_pitch_um") is None:
                why = "needs target.pixel_pitch_um (without it the target grid is the sensor grid)"
                c.bad("target.center_px", centre, why)
    nan = t.get("nan", "error")
    if nan not in ("error", "mask"):
        c.bad("target.nan", nan, "expected error or mask")


def _channel(c: _Check, channel, image: np.ndarray, key, value) -> np.ndarray | None:
    n = 1 if image.ndim == 2 else image.shape[2]
    if channel is None:
        if n == 1:
            return image
        return c.bad("target.channel", None, f"missing: {value} has {n} channels: give an "
                                             f"index 0..{n - 1}, or luminance")  # fmt: skip
    if channel == "luminance":
        if n not in (3, 4):
            return c.bad("target.channel", channel, f"luminance needs an RGB or RGBA image; "
                                                    f"{value} has {n} channel(s)")  # fmt: skip
        return image[..., :3] @ np.asarray(REC709_LUMA, np.float64)
    if isinstance(channel, bool) or not isinstance(channel, int):
        return c.bad("target.channel", channel, "expected a channel index or luminance")
    if not 0 <= channel < n:
        return c.bad("target.channel", channel, f"{value} has {n} channel(s): expected an "
                                                f"index 0..{n - 1}")  # fmt: skip
    return image if n == 1 else image[..., channel]


def _crop(c: _Check, crop, shape, file) -> tuple[int, int, int, int] | None:
    if crop is None:
        return None
    key = "target.crop"
    if not isinstance(crop, list) or len(crop) != 4:
        return c.bad(key, crop, "expected [x0, y0, width, height] in px")
    if any(isinstance(v, bool) or not isinstance(v, int) for v in crop):
        return c.bad(key, crop, "expected four integers [x0, y0, width, height] in px")
    x0, y0, w, h = crop
    height, width = shape
    if x0 < 0 or y0 < 0 or w < 2 or h < 2 or x0 + w > width or y0 + h > height:
        return c.bad(key, crop, f"outside the image {file} ({width} x {height} px): need x0, "
                                f"y0 >= 0, width, height >= 2, x0 + width <= {width}, "
                                f"y0 + height <= {height}")  # fmt: skip
    return (x0, y0, w, h)


# --- observation, solver, schedule --------------------------------------------------------


_OBS_RANGE = {"exposure": "positive", "scale": "positive", "blur_px": "non-negative"}


def _fit_or_number(c: _Check, key, value):
    """`fit`, or a finite number (positive for exposure and scale, >= 0 for blur_px)."""
    if value == FIT:
        return FIT
    x = _number(c, key, value)
    need = _OBS_RANGE.get(key.rsplit(".", 1)[-1])
    if x is not None and ((need == "positive" and x <= 0) or (need and x < 0)):
        return c.bad(key, value, f"expected fit or a {need} number")
    return x


def _observation(c: _Check, raw) -> ObservationSpec | None:
    o = _mapping(c, raw, "observation", OBSERVATION_KEYS)
    t = raw.get("target") if isinstance(raw.get("target"), dict) else {}
    if o is None:
        return None
    before = len(c.problems)
    kw: dict[str, Any] = {}
    for name in ("exposure", "background", "rotation_deg", "scale", "blur_px"):
        if name in o:
            kw[name] = _fit_or_number(c, f"observation.{name}", o[name])
    if "shift" in o:
        s = o["shift"]
        if s == FIT:
            kw["shift_px"] = FIT
        elif not isinstance(s, list) or len(s) != 2:
            c.bad("observation.shift", s, "expected fit or [dx, dy] in px")
        else:
            kw["shift_px"] = tuple(_number(c, f"observation.shift[{i}]", v)
                                   for i, v in enumerate(s))  # fmt: skip
    for name, positive in (("gain", True), ("read_noise", False)):
        if o.get(name) is not None:
            x = _number(c, f"observation.{name}", o[name], positive=positive)
            if x is not None and x < 0:
                c.bad(f"observation.{name}", o[name], "expected a number >= 0")
            kw[name] = x
    response = t.get("response", "linear")
    if response not in RESPONSES:
        c.bad("target.response", response, f"expected one of {', '.join(RESPONSES)}")
    kw["response"] = response
    if "gamma" in t:
        kw["gamma"] = _number(c, "target.gamma", t["gamma"], positive=True)
    if t.get("clip") is not None:
        kw["clip"] = _number(c, "target.clip", t["clip"])
    if len(c.problems) > before:
        return None
    try:
        return ObservationSpec(**kw)
    except ValueError as e:
        c.problems.append(f"{c.path}: {e}")
        return None


def _steps(c: _Check, key, value):
    return _within(c, key, value, 1, MAX_STEPS_MAX, integer=True, limit="MAX_STEPS_MAX")


def _schedule(c: _Check, value, render, steps, override) -> tuple[Stage, ...]:
    """The stages; each stage's `max_steps` defaults to `steps` (with `override`, the CLI's
    --max-steps, it replaces every stage's)."""
    if value is None:
        rays = None if render is None else render.rays
        return () if rays is None or steps is None else (Stage(rays=rays, max_steps=steps),)
    if not isinstance(value, list) or not value:
        c.bad("schedule", value, "expected a list of stages {rays, bin, max_steps}")
        return ()
    stages = []
    for i, s in enumerate(value):
        key = f"schedule[{i}]"
        if not isinstance(s, dict):
            c.bad(key, s, "expected a mapping {rays, bin, max_steps}")
            continue
        for k in sorted(set(s) - STAGE_KEYS, key=str):
            _unknown(c, f"{key}.", k, s[k], STAGE_KEYS)
        if "rays" not in s:
            c.bad(f"{key}.rays", None, "missing: the entrance grid side of this stage")
            continue
        rays = _within(c, f"{key}.rays", s["rays"], RAYS_MIN, RAYS_MAX, integer=True,
                       limit="RAYS_MIN, RAYS_MAX")  # fmt: skip
        b = _within(c, f"{key}.bin", s.get("bin", 1), 1, BIN_MAX, integer=True, limit="BIN_MAX")
        n = steps if override or "max_steps" not in s else _steps(c, f"{key}.max_steps",
                                                                  s["max_steps"])  # fmt: skip
        if None not in (rays, b, n):
            stages.append(Stage(rays=rays, bin=b, max_steps=n))
    return tuple(stages)


def _options(c: _Check, raw) -> dict:
    out: dict[str, Any] = {}
    solver = raw.get("solver", "levenberg_marquardt")
    if solver not in SOLVERS:
        c.bad("solver", solver, f"expected one of {', '.join(SOLVERS)}")
    out["solver"] = solver
    for key in ("rtol", "atol"):
        if key in raw:
            out[key] = _number(c, key, raw[key], positive=True)
    if "starts" in raw:
        out["starts"] = _within(c, "starts", raw["starts"], 1, STARTS_MAX, integer=True,
                                limit="STARTS_MAX")  # fmt: skip
    if "spread" in raw:
        out["spread"] = _within(c, "spread", raw["spread"], 0.0, 10.0, open_lo=True)
    if "seed" in raw:
        out["seed"] = _within(c, "seed", raw["seed"], 0, 2**32 - 1, integer=True)
    return out


# --- free parameters, set:, defocus sign ----------------------------------------------------


def _free(c: _Check, value, sign: int | None) -> tuple[FreeParameter, ...]:
    if value is None:
        return ()
    if not isinstance(value, list) or not value or len(value) > FREE_MAX:
        c.bad("free", value, f"expected a list of 1..{FREE_MAX} {{path, init, bounds, prior}}")
        return ()
    out = []
    for i, p in enumerate(value):
        key = f"free[{i}]"
        if not isinstance(p, dict):
            c.bad(key, p, "expected a mapping {path, init, bounds, prior}")
            continue
        for k in sorted(set(p) - FREE_KEYS, key=str):
            _unknown(c, f"{key}.", k, p[k], FREE_KEYS)
        param = _free_one(c, key, p)
        if param is not None and sign == -1 and param.path == "focus.defocus_mm":
            param = _flipped(param)
        if param is not None:
            out.append(param)
    return tuple(out)


def _flipped(p: FreeParameter) -> FreeParameter:
    """`p` for the opposite defocus sign: init, bounds and a normal or uniform prior
    mirrored (a lognormal prior, for a positive quantity, is kept)."""
    bounds = None if p.bounds is None else (-p.bounds[1], -p.bounds[0])
    prior = p.prior
    if prior and "normal" in prior:
        prior = {"normal": [-prior["normal"][0], prior["normal"][1]]}
    elif prior and "uniform" in prior:
        prior = {"uniform": [-prior["uniform"][1], -prior["uniform"][0]]}
    return dataclasses.replace(p, init=-p.init, bounds=bounds, prior=prior)


def _free_one(c: _Check, key, p) -> FreeParameter | None:
    before = len(c.problems)
    path = p.get("path")
    if not isinstance(path, str) or not path.strip():
        c.bad(f"{key}.path", path, "expected a scene parameter path or a nuisance name")
    if "init" not in p:
        c.bad(f"{key}.init", None, "missing: the initial value")
    else:
        _number(c, f"{key}.init", p["init"])
    bounds = p.get("bounds")
    if bounds is not None:
        if not isinstance(bounds, list) or len(bounds) != 2:
            c.bad(f"{key}.bounds", bounds, "expected [low, high]")
        else:
            for j, v in enumerate(bounds):
                _number(c, f"{key}.bounds[{j}]", v)
    prior = _prior(c, f"{key}.prior", p.get("prior"))
    if len(c.problems) > before:
        return None
    try:
        return FreeParameter(
            path=path, init=p["init"], bounds=None if bounds is None else tuple(bounds), prior=prior
        )
    except ValueError as e:  # inverted bounds, an init outside them: named by path
        c.problems.append(f"{c.path}: {e}")
        return None


def _prior(c: _Check, key, prior) -> dict | None:
    if prior is None:
        return None
    if not isinstance(prior, dict) or len(prior) != 1 or next(iter(prior)) not in PRIORS:
        return c.bad(
            key,
            prior,
            "expected one of {normal: [mu, sigma]}, "
            "{lognormal: [mu, sigma]}, {uniform: [low, high]}",
        )
    ((name, args),) = prior.items()
    if not isinstance(args, list) or len(args) != 2:
        return c.bad(f"{key}.{name}", args, "expected two numbers")
    a, b = (_number(c, f"{key}.{name}[{j}]", v) for j, v in enumerate(args))
    if a is None or b is None:
        return None
    if (name == "uniform" and not a < b) or (name != "uniform" and not b > 0):
        why = "expected low < high" if name == "uniform" else "expected sigma > 0"
        return c.bad(f"{key}.{name}", args, why)
    return {name: [a, b]}


def _free_against_observation(c: _Check, free, observation) -> None:
    """A nuisance name in `free:` that `observation:` fixes to a number is a contradiction."""
    if observation is None:
        return
    fixed = {"shift": observation.shift_px, **{k: getattr(observation, k) for k in
             ("exposure", "background", "rotation_deg", "scale", "blur_px")}}  # fmt: skip
    for i, p in enumerate(free):
        obs_key = _NUISANCE_KEY.get(p.path)
        if obs_key is not None and fixed[obs_key] != FIT:
            c.bad(f"free[{i}].path", p.path, f"observation.{obs_key} fixes it at "
                                             f"{fixed[obs_key]}: give observation.{obs_key}: "
                                             f"fit, or leave it out of free")  # fmt: skip


def _set_values(c: _Check, value) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        return c.bad("set", value, "expected a mapping {scene path: value}") or {}
    out = {}
    for path, v in value.items():
        key = f"set.{path}"
        if isinstance(v, list):
            items = [_number(c, f"{key}[{j}]", x) for j, x in enumerate(v)]
            if v and None not in items:
                out[str(path)] = items
            elif not v:
                c.bad(key, v, "expected a number or a list of numbers")
        elif (x := _number(c, key, v)) is not None:
            out[str(path)] = x
    return out


def _defocus_sign(c: _Check, value, tgt: FitTarget | None) -> int | None:
    key = "defocus_sign"
    if isinstance(value, int) and not isinstance(value, bool) and value in (1, -1):
        return value
    if not isinstance(value, dict):
        return c.bad(key, value, "expected 1, -1 or {header: KEY, map: {VALUE: 1 or -1}}")
    for k in sorted(set(value) - SIGN_KEYS, key=str):
        _unknown(c, f"{key}.", k, value[k], SIGN_KEYS)
    header, table = value.get("header"), value.get("map")
    if not isinstance(header, str) or not header:
        return c.bad(f"{key}.header", header, "expected a metadata key of the target (EXTNAME)")
    if not isinstance(table, dict) or not table:
        return c.bad(f"{key}.map", table, "expected a mapping {header value: 1 or -1}")
    signs = {}
    for k, s in table.items():
        if isinstance(s, bool) or s not in (1, -1):
            c.bad(f"{key}.map.{k}", s, "expected 1 or -1")
        signs[str(k).strip()] = s
    if tgt is None or len(signs) != len(table):
        return None
    found = {name.lower(): v for name, v in tgt.metadata.items()}
    if header.lower() not in found:
        names = ", ".join(sorted(tgt.metadata)[:20])
        return c.bad(f"{key}.header", header, f"not in the metadata of {tgt.file} (it has: "
                                              f"{names or 'none'})")  # fmt: skip
    got = str(found[header.lower()]).strip()
    if got not in signs:
        return c.bad(f"{key}.map", table, f"{header} of {tgt.file} is {got!r}, not in the map "
                                          f"({', '.join(signs)})")  # fmt: skip
    return signs[got]


# --- the scene ----------------------------------------------------------------------------

_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<k>\d+)\]$")


def load_fit_scene(config: FitConfig, dtype=None):
    """The `Scene` a fit starts from: the render config's scene (`scene_from_config`, in
    `dtype`, default float32) with `set:` applied, then `focus.defocus_mm` times the defocus
    sign. The `set:` and `free:` paths are checked against the scene
    (`jaxbokeh.scene.parameter_paths`; a vector leaf's element as `path[k]`): an unknown
    path, or one to a number the render config fixes (blades, pixels, rings), is a
    `FitConfigError` naming the file, the key and the path, listing the valid ones."""
    import jax.numpy as jnp

    from jaxbokeh.io._scene_io import scene_from_config
    from jaxbokeh.scene import parameters, with_parameters

    scene = scene_from_config(config.render, jnp.float32 if dtype is None else dtype)
    c = _Check(config.path)
    leaves = parameters(scene)
    from jaxbokeh.scene import parameter_paths

    valid = parameter_paths(scene)
    for path, v in config.set_values.items():
        if _path_problem(c, f"set.{path}", path, valid, leaves, element=False) is None:
            try:
                scene = with_parameters(scene, {path: jnp.asarray(v)})
            except ValueError as e:
                c.bad(f"set.{path}", v, str(e))
    for i, p in enumerate(config.spec.free):
        if p.path not in NUISANCE:
            _path_problem(c, f"free[{i}].path", p.path, valid, leaves, element=True)
    t = config.target
    if t.pitch_mm is None and tuple(t.pixels.shape) != tuple(scene.sensor.shape):
        h, w = t.pixels.shape
        c.bad("target.file", str(t.file), f"{w} x {h} px (after the crop) but the render's "
              f"sensor is {scene.sensor.shape[1]} x {scene.sensor.shape[0]} px: without "
              f"target.pixel_pitch_um the target grid is the sensor grid (crop the target, "
              f"or give pixel_pitch_um and center_px)")  # fmt: skip
    if c.problems:
        raise FitConfigError(c.problems)
    if config.defocus_sign == -1:
        d = scene.focus.defocus_mm
        scene = with_parameters(scene, {"focus.defocus_mm": -d})
    return scene


def _path_problem(c: _Check, key, path, valid, leaves, element: bool):
    """None if `path` is a valid scene path (or, with `element`, a valid `path[k]` of a
    vector leaf); else records the problem (and returns True)."""
    if path in valid:
        shape = np.shape(leaves.get(path, 0.0))
        if element and shape != ():
            c.bad(key, path, f"a vector of {shape[0]} values: fit its elements as "
                             f"{path}[0] .. {path}[{shape[0] - 1}]")  # fmt: skip
            return True
        return None
    m = _ELEMENT.match(path)
    if element and m and m["base"] in valid:
        n = int(np.size(leaves.get(m["base"], 0.0)))
        if np.ndim(leaves.get(m["base"], 0.0)) == 1 and int(m["k"]) < n:
            return None
        c.bad(
            key,
            path,
            f"{m['base']} has {n} value(s): index 0..{n - 1}"
            if np.ndim(leaves.get(m["base"], 0.0)) == 1
            else f"{m['base']} is a scalar",
        )
        return True
    if path in _fixed_keys():
        c.bad(key, path, f"not a continuous scene parameter (an integer, a choice or a "
                         f"setting the render config fixes); {_valid_text(valid)}")  # fmt: skip
        return True
    import difflib

    close = difflib.get_close_matches(path, valid, n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    c.bad(key, path, f"unknown scene parameter path ({hint}{_valid_text(valid)})")
    return True


def _fixed_keys() -> set[str]:
    """Render-config keys that are not continuous scene parameters."""
    import dataclasses as dc

    from jaxbokeh.grinder import GrinderParams

    keys = set(RENDER_KEYS) | {f"{b}.{k}" for b, ks in _SUB.items() for k in ks}
    keys |= {f"grinder.{f.name}" for f in dc.fields(GrinderParams)
             if f.metadata.get("static", False) or f.name in ("key", "dust_image")}  # fmt: skip
    keys |= {"grinder.seed", "sensor.pixels", "frft.pad", "aperture.blades"}
    return keys


def _valid_text(valid) -> str:
    """The valid paths, the lens surfaces' collapsed to one pattern each."""
    plain = [p for p in valid if not p.startswith("lens.surfaces[")]
    lens: dict[str, list[int]] = {}
    for p in valid:
        m = re.match(r"^lens\.surfaces\[(\d+)\]\.(.+)$", p)
        if m:
            lens.setdefault(m[2], []).append(int(m[1]))
    pats = [f"lens.surfaces[i].{k} (i in {_ranges(v)})" for k, v in lens.items()]
    return f"valid paths: {', '.join(plain + pats)}; nuisance names: {', '.join(NUISANCE)}"


def _ranges(ix: list[int]) -> str:
    out, start = [], None
    for j, i in enumerate(ix):
        if start is None:
            start = i
        if j + 1 == len(ix) or ix[j + 1] != i + 1:
            out.append(str(start) if start == i else f"{start}..{i}")
            start = None
    return ", ".join(out)
