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

from jaxbokeh.io._image import (
    ImageError,
    load_aperture_texture,
    load_dust_image,
    write_exr,
    write_png,
)
from jaxbokeh.io._lens_io import load_lens
from jaxbokeh.io._render_config import RenderConfig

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
    f = cfg.focus
    lens = focus(lens, f["object_distance_mm"], method=f["method"], defocus=f["defocus_mm"],
                 wavelength_nm=cfg.wavelength_nm)  # fmt: skip
    sv = cfg.solver  # {method, iterations}: make_solver(name, iterations)
    solver = None if sv is None else make_solver(sv["method"], sv["iterations"])
    light, aperture = _light(cfg), _aperture(cfg, lens)
    probe = aim_window(lens, light, aperture=aperture, wavelength_nm=cfg.wavelength_nm,
                       solver=solver)  # fmt: skip
    s = cfg.sensor
    sensor = auto_sensor(probe, s["pixels"], s["size_mm"], s["centre_mm"])
    grinder = None if cfg.grinder is None else build_grinder(cfg, lens)
    return RenderSetup(cfg, lens, light, aperture, sensor, probe.window, solver, probe, grinder)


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


def write_render(setup: RenderSetup, image, out_dir, seconds: float | None = None) -> dict:
    """Write `<name>.exr` (linear), `<name>.png` (tone-mapped) and `<name>.json` (what was
    rendered) into `out_dir`; returns the summary."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = setup.config.name
    write_exr(out / f"{name}.exr", image)
    png = setup.config.png
    write_png(out / f"{name}.png", image, exposure=png["exposure"], percentile=png["percentile"])
    sensor = setup.sensor
    summary = dict(
        config=str(setup.config.path),
        lens=str(setup.config.lens),
        rays=setup.config.rays,
        image_distance_mm=float(setup.lens.thickness[-1]),
        sensor_pixels=list(sensor.shape),
        sensor_pitch_mm=float(sensor.pitch),
        sensor_centre_mm=[float(c) for c in sensor.centre],
        entrance_window_mm=list(setup.window),
        probe_rays_passed=f"{setup.probe.passed}/{setup.probe.probed}",
        flux=float(image.sum()),
        max=float(image.max()),
        nonzero_fraction=float(np.mean(image > 0)),
        seconds=None if seconds is None else round(seconds, 3),
        frft=setup.notes.get("frft"),
        exr=str(out / f"{name}.exr"),
        png=str(out / f"{name}.png"),
    )
    summary = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
               for k, v in summary.items()}  # fmt: skip
    (out / f"{name}.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
