"""From a render config to a bokeh texture: build the lens, light, aperture and sensor,
render, and write the EXR and PNG (used by `jaxbokeh render` and the experiments)."""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from jaxbokeh.io._errors import OutputError
from jaxbokeh.io._image import (
    ImageError,
    load_aperture_texture,
    load_dust_image,
    png_codes,
    write_exr,
    write_png_codes,
)
from jaxbokeh.io._lens_io import load_lens, wavelength_problem
from jaxbokeh.io._outputs import atomic_paths, check_output_dir, strict_json
from jaxbokeh.io._render_config import RenderConfig, RenderConfigError

__all__ = ["RenderSetup", "setup_render", "render_config", "write_render", "fresnel_order"]


@dataclasses.dataclass(frozen=True)
class RenderSetup:
    """Everything `render_bokeh` needs, built from a `RenderConfig`."""

    config: RenderConfig
    lens: object
    light: object
    aperture: object
    sensor: object
    window: tuple
    solver: object
    probe: object
    grinder: object = None
    notes: dict = dataclasses.field(default_factory=dict)  # filled by render (FrFT order)


def _aperture(cfg: RenderConfig, lens):
    from jaxbokeh.render import CircularAperture, PolygonAperture

    a = cfg.aperture
    radius = a.get("radius_mm", float(lens.semi_diameter[lens.stop]))
    if a["shape"] == "circle":
        return CircularAperture(radius, softness=a["softness_mm"])
    if a["shape"] == "polygon":
        return PolygonAperture(
            radius, blades=a["blades"], rotation_deg=a["rotation_deg"],
            blade_curvature=a["blade_curvature"], softness=a["softness_mm"],
        )  # fmt: skip
    return load_aperture_texture(a["file"], radius)


def _light(cfg: RenderConfig):
    from jaxbokeh.render import PointLight

    li = cfg.light
    if "position_mm" in li:
        return PointLight(jnp.asarray(li["position_mm"]), False)
    return PointLight.at_field(li["field_deg"], li["distance_mm"], li["azimuth_deg"])


def build_grinder(cfg: RenderConfig, lens):
    """One grinder surface per lens surface (None where not ground) from `grinder:`: the
    same parameters on each chosen surface over its own clear aperture, with its own
    random pattern (`GrinderParams.for_surface`); a `dust_image` file is read here
    (`load_dust_image`) and the same image spans each chosen surface's [-R, R]^2."""
    from jaxbokeh.grinder import GrinderParams, grinder_surface
    from jaxbokeh.io._render_config import RenderConfigError

    g = cfg.grinder
    n = lens.num_surfaces
    chosen = (
        [i for i in range(n) if bool(lens.aspheric[i])]
        if g["surfaces"] == "aspheric"
        else g["surfaces"]
    )
    for i in chosen:
        if not 0 <= i < n:
            raise RenderConfigError(
                f"{cfg.path}: grinder.surfaces: {i}: no such surface (0-{n - 1})"
            )
    params = {k: tuple(v) if isinstance(v, list) else v for k, v in g["params"].items()}
    image = params.get("dust_image")
    if image is not None:
        try:
            params["dust_image"] = load_dust_image(image)
        except ImageError as e:
            why = str(e).removeprefix(f"{image}: ")  # the value already names the file
            msg = f"{cfg.path}: grinder.params.dust_image: {image!r}: {why}"
            raise RenderConfigError(msg) from None
    try:
        base = GrinderParams(**params, seed=g["seed"])
        fields = {i: base.for_surface(i) for i in chosen}
    except (TypeError, ValueError) as e:
        raise RenderConfigError(f"{cfg.path}: grinder.params: {e}") from None
    dtype = lens.dtype
    return tuple(
        grinder_surface(
            jax.tree.map(lambda a: a.astype(dtype) if eqx.is_inexact_array(a) else a, fields[i]),
            lens.semi_diameter[i], g["resolution"],
        )
        if i in fields
        else None
        for i in range(n)
    )  # fmt: skip


def setup_render(cfg: RenderConfig, dtype=jnp.float32) -> RenderSetup:
    """Load and focus the lens, build the light and aperture, probe the lens for the
    entrance window and size the sensor around the spot."""
    from jaxbokeh.render import aim_window, auto_sensor
    from jaxbokeh.solvers import make_solver
    from jaxbokeh.trace import focus

    lens = load_lens(cfg.lens, dtype)
    why = wavelength_problem(cfg.wavelength_nm, lens)
    if why:
        raise RenderConfigError(f"{cfg.path}: wavelength_nm: {why}")
    f = cfg.focus
    lens = focus(lens, f["object_distance_mm"], method=f["method"], defocus=f["defocus_mm"],
                 wavelength_nm=cfg.wavelength_nm)  # fmt: skip
    image_distance = float(lens.thickness[-1])
    if not (math.isfinite(image_distance) and image_distance > 0):
        # afocal (at infinity) or virtual (before the last vertex): no sensor can be there
        raise RenderConfigError(
            f"{cfg.path}: focus: the {f['method']} focus for an object at "
            f"{f['object_distance_mm']:g} mm, defocus {f['defocus_mm']:g} mm, lies "
            f"{image_distance:.6g} mm after the last vertex: the lens forms no real image "
            f"there for a sensor"
        )
    sv = cfg.solver  # {method, iterations}: make_solver(name, iterations)
    solver = None if sv is None else make_solver(sv["method"], sv["iterations"])
    light, aperture = _light(cfg), _aperture(cfg, lens)
    try:
        probe = aim_window(lens, light, aperture=aperture, wavelength_nm=cfg.wavelength_nm,
                           solver=solver)  # fmt: skip
    except ValueError as e:  # no ray passes: name the config and what sets the beam
        raise RenderConfigError(
            f"{cfg.path}: light, aperture: {e} (lens {cfg.lens}, aperture "
            f"{cfg.aperture['shape']}, focus image distance {image_distance:.4g} mm)"
        ) from None
    s = cfg.sensor
    sensor = auto_sensor(probe, s["pixels"], s["size_mm"], s["centre_mm"])
    _check_sensor_sees_spot(cfg, sensor, probe.spot)
    grinder = None if cfg.grinder is None else build_grinder(cfg, lens)
    return RenderSetup(cfg, lens, light, aperture, sensor, probe.window, solver, probe, grinder)


def _check_sensor_sees_spot(cfg: RenderConfig, sensor, spot) -> None:
    """An error naming sensor.centre_mm (or size_mm) when the sensor and the probed spot do
    not overlap: the image would be empty, which is never a useful bokeh texture."""
    h, w = sensor.shape
    pitch = float(sensor.pitch)
    cx, cy = (float(c) for c in sensor.centre)
    x0, x1, y0, y1 = spot
    hx, hy = 0.5 * w * pitch, 0.5 * h * pitch
    if cx + hx >= x0 and cx - hx <= x1 and cy + hy >= y0 and cy - hy <= y1:
        return
    key = "sensor.centre_mm" if cfg.sensor.get("centre_mm") is not None else "sensor.size_mm"
    raise RenderConfigError(
        f"{cfg.path}: {key}: the sensor ({2 * hx:.4g} x {2 * hy:.4g} mm centred at "
        f"({cx:.4g}, {cy:.4g}) mm) misses the spot (x {x0:.4g}..{x1:.4g}, y {y0:.4g}..{y1:.4g}"
        f" mm): the image would be empty"
    )


def _blur_diameter(image, pitch: float) -> float:
    """Equal-area diameter (mm) of the lit texture: pixels above 10% of its 99th percentile."""
    lit = image[image > 0]
    if not lit.size:
        return 0.0
    level = 0.1 * np.percentile(lit, 99)
    return 2 * math.sqrt(np.count_nonzero(image > level) / math.pi) * pitch


def fresnel_order(setup: RenderSetup, image) -> dict:
    """The FrFT order of a texture's edge ringing from its Fresnel number: the blur
    diameter measured on the texture, the paraxial working f-number and exit pupil, the
    sign of the defocus from the paraxial focus (`jaxbokeh.fourier.fresnel_alpha`)."""
    from jaxbokeh.fourier import fresnel_alpha
    from jaxbokeh.lens import paraxial

    lam = setup.config.wavelength_nm
    obj = setup.config.focus["object_distance_mm"]
    px = paraxial(setup.lens, lam, object_distance=math.inf)
    fno, xpd = float(px.working_fno), float(px.xpd)
    defocus = float(setup.lens.thickness[-1]) - float(px.bfl)
    pitch, n = float(setup.sensor.pitch), int(setup.sensor.shape[-1])
    d = _blur_diameter(np.asarray(image), pitch)
    kw = dict(pupil_diameter_mm=xpd, behind_focus=defocus > 0)
    alpha = float(fresnel_alpha(d, fno, lam, n, pitch, **kw))
    return dict(alpha=alpha, blur_diameter_mm=d, working_fno=fno, exit_pupil_mm=xpd,
                defocus_mm=defocus, focus_object_distance_mm=obj)  # fmt: skip


def render_config(setup: RenderSetup, rays: int | None = None, progress=None):
    """The bokeh texture of a set-up render, with the config's `frft:` ringing if any;
    returns (image as NumPy float32, seconds). The FrFT order used (and, for `alpha: auto`,
    its inputs) is left in `setup.notes["frft"]`."""
    from jaxbokeh.render import render_bokeh

    n = setup.config.rays if rays is None else rays
    t0 = time.perf_counter()
    image = render_bokeh(
        setup.lens, setup.light, setup.sensor, n, window=setup.window,
        aperture=setup.aperture, solver=setup.solver, grinder=setup.grinder,
        wavelength_nm=setup.config.wavelength_nm, progress=progress,
    )  # fmt: skip
    frft = setup.config.frft
    if frft is not None:
        from jaxbokeh.fourier import ringing

        order = fresnel_order(setup, image) if frft["alpha"] == "auto" else {}
        alpha = order.get("alpha", frft["alpha"])
        image = ringing(jnp.asarray(image), alpha, pad=frft["pad"])
        setup.notes["frft"] = dict(order, alpha=float(alpha), pad=frft["pad"])
    image = np.asarray(image, np.float32)
    return image, time.perf_counter() - t0


def output_paths(cfg: RenderConfig, out_dir) -> tuple[pathlib.Path, pathlib.Path, pathlib.Path]:
    """(`<name>.exr`, `.png`, `.json`) in `out_dir`, checked before any work: `out_dir` is
    (or can be made) a writable directory and each file lies directly inside it (a `name`
    reaching out through `..`, a separator or an absolute path is an `OutputError`)."""
    out = check_output_dir(out_dir, "--out")
    paths = tuple(out / f"{cfg.name}{ext}" for ext in (".exr", ".png", ".json"))
    inside = out.resolve()
    for path in paths:
        if path.resolve().parent != inside or path.name != f"{cfg.name}{path.suffix}":
            raise OutputError(
                f"{cfg.path}: name: {cfg.name!r}: the output {path} would lie outside {out}"
            )
        if path.is_dir():
            raise OutputError(f"{path}: output file is a directory")
    return paths  # type: ignore[return-value]


def write_render(setup: RenderSetup, image, out_dir, seconds: float | None = None) -> dict:
    """Write `<name>.exr` (linear, negatives written as 0), `<name>.png` (tone-mapped) and
    `<name>.json` (what was rendered) into `out_dir`; returns the summary.

    All three or none: everything is computed and checked first, the files are written to
    temporary names beside them and renamed at the end (`atomic_paths`), so an error leaves
    no file behind (and no older file replaced)."""
    cfg = setup.config
    exr, png, meta = output_paths(cfg, out_dir)
    try:
        codes = png_codes(image, exposure=cfg.png["exposure"], percentile=cfg.png["percentile"])
    except ValueError as e:
        raise RenderConfigError(f"{cfg.path}: png: {e}") from None
    sensor = setup.sensor
    image = np.asarray(image, np.float32)
    summary = dict(
        config=str(cfg.path),
        lens=str(cfg.lens),
        rays=cfg.rays,
        image_distance_mm=float(setup.lens.thickness[-1]),
        sensor_pixels=list(sensor.shape),
        sensor_pitch_mm=float(sensor.pitch),
        sensor_centre_mm=[float(c) for c in sensor.centre],
        entrance_window_mm=list(setup.window),
        probe_rays_passed=f"{setup.probe.passed}/{setup.probe.probed}",
        flux=float(np.maximum(image, 0).sum()),
        max=float(image.max()),
        nonzero_fraction=float(np.mean(image > 0)),
        seconds=None if seconds is None else round(seconds, 3),
        frft=setup.notes.get("frft"),
        exr=str(exr),
        png=str(png),
    )
    summary = strict_json(summary)  # strict JSON: a non-finite value is null
    text = json.dumps(summary, indent=2, allow_nan=False) + "\n"
    with atomic_paths(exr, png, meta) as (exr_tmp, png_tmp, meta_tmp):
        write_exr(exr_tmp, image)
        write_png_codes(png_tmp, codes)
        meta_tmp.write_text(text)
    return summary
