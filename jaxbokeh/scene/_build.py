"""`build_scene`: a `Scene` from a parsed render config and its loaded lens and images, on
the host (focus, probe trace, sensor size); no file is read here (`jaxbokeh.io.load_scene`
reads them)."""

from __future__ import annotations

import hashlib
import math
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np

from jaxbokeh.grinder import GrinderParams
from jaxbokeh.lens import LensSystem, paraxial
from jaxbokeh.render import (
    AbstractAperture,
    AnnularAperture,
    CircularAperture,
    PointLight,
    PolygonAperture,
    Sensor,
    TextureAperture,
    aim_window,
    auto_sensor,
    entrance_plane_z,
)
from jaxbokeh.scene._scene import (
    Focus,
    FresnelInputs,
    Frft,
    Grinder,
    Light,
    ProbeSummary,
    Scene,
    SceneSource,
)
from jaxbokeh.solvers import make_solver
from jaxbokeh.trace import focus as focus_lens

if TYPE_CHECKING:  # the config's typed blocks (duck-typed here: the scene reads no file)
    from jaxbokeh.io import RenderConfig

__all__ = ["build_scene", "lens_digest"]


def _light(li, dtype) -> Light:
    if li.position_mm is not None:
        point = PointLight(jnp.asarray(li.position_mm, dtype), False)
        return Light(point, None, None, None, point.position, None)
    point = PointLight.at_field(li.field_deg, li.distance_mm, li.azimuth_deg)
    finite = math.isfinite(li.distance_mm)
    anchor = jnp.asarray([li.field_deg, li.azimuth_deg, li.distance_mm if finite else 1.0],
                         dtype)  # fmt: skip
    return Light(point, anchor[0], anchor[1], anchor[2] if finite else None, None, anchor)


def _aperture(a, lens: LensSystem, texture) -> AbstractAperture:
    radius = a.radius_mm if a.radius_mm is not None else float(lens.semi_diameter[lens.stop])
    if a.shape == "circle":
        return CircularAperture(radius, softness=a.softness_mm)
    if a.shape == "polygon":
        return PolygonAperture(
            radius, blades=a.blades, rotation_deg=a.rotation_deg,
            blade_curvature=a.blade_curvature, softness=a.softness_mm,
        )  # fmt: skip
    if a.shape == "annulus":
        return AnnularAperture(
            radius, obstruction=a.obstruction, vanes=a.vanes, vane_width=a.vane_width_mm,
            rotation_deg=a.rotation_deg, softness=a.softness_mm,
        )  # fmt: skip
    if texture is None:
        raise ValueError("aperture.file: a texture aperture needs its image")
    return TextureAperture(texture, radius)


def _grinder(g, lens: LensSystem, dust_image) -> Grinder:
    n = lens.num_surfaces
    chosen = (
        tuple(i for i in range(n) if bool(lens.aspheric[i]))
        if g.surfaces == "aspheric"
        else tuple(int(i) for i in g.surfaces)
    )
    for i in chosen:
        if not 0 <= i < n:
            raise ValueError(f"grinder.surfaces: {i}: no such surface (0-{n - 1})")
    params = {k: tuple(v) if isinstance(v, list | tuple) else v for k, v in g.params.items()}
    if "dust_image" in params:
        params["dust_image"] = dust_image
    try:
        base = GrinderParams(**params, seed=g.seed)
    except (TypeError, ValueError) as e:
        raise ValueError(f"grinder.params: {e}") from None
    return Grinder(base, chosen, g.resolution, g.seed)


def _fresnel_inputs(lens: LensSystem, wavelength_nm: float, obj: float) -> FresnelInputs:
    px = paraxial(lens, wavelength_nm, object_distance=math.inf)
    defocus = float(lens.thickness[-1]) - float(px.bfl)
    return FresnelInputs(wavelength_nm, float(px.working_fno), float(px.xpd), defocus, obj)


def _check_sensor_sees_spot(cfg, sensor: Sensor, spot) -> None:
    h, w = sensor.shape
    pitch = float(sensor.pitch)
    cx, cy = (float(c) for c in sensor.centre)
    x0, x1, y0, y1 = spot
    hx, hy = 0.5 * w * pitch, 0.5 * h * pitch
    if cx + hx >= x0 and cx - hx <= x1 and cy + hy >= y0 and cy - hy <= y1:
        return
    s = cfg.sensor
    key = "sensor.centre_mm" if s.centre_mm is not None else (
        "sensor.pitch_mm" if s.pitch_mm is not None else "sensor.size_mm")  # fmt: skip
    raise ValueError(
        f"{key}: the sensor ({2 * hx:.4g} x {2 * hy:.4g} mm centred at "
        f"({cx:.4g}, {cy:.4g}) mm) misses the spot (x {x0:.4g}..{x1:.4g}, y {y0:.4g}..{y1:.4g}"
        f" mm): the image would be empty"
    )


def _numbers(cfg) -> tuple[tuple[str, Any], ...]:
    """The config numbers of the leaves that the build also used on the host in float64
    (the light's position, the wavelength of the focus and probe, the defocus)."""
    li = cfg.light
    out = [("wavelength_nm", cfg.wavelength_nm), ("focus.defocus_mm", cfg.focus.defocus_mm)]
    if li.position_mm is not None:
        out.append(("light.position_mm", tuple(li.position_mm)))
    else:
        out += [("light.field_deg", li.field_deg), ("light.azimuth_deg", li.azimuth_deg)]
        if math.isfinite(li.distance_mm):
            out.append(("light.distance_mm", li.distance_mm))
    return tuple(out)


def lens_digest(lens: LensSystem) -> str:
    """A short hash of the lens's leaves (to_config refuses a lens changed since build)."""
    h = hashlib.sha256()
    for leaf in jax.tree.leaves(lens):
        h.update(np.asarray(leaf).tobytes())
    return h.hexdigest()[:16]


def build_scene(cfg: RenderConfig, lens: LensSystem, *, texture=None, dust_image=None) -> Scene:
    """The scene of a parsed render config (`jaxbokeh.io.load_render_config`) with its
    loaded `lens` (dtype of the render), aperture `texture` image and grinder `dust_image`
    (arrays or None). Focuses the lens, probes it for the entrance window (unless the
    config gives `entrance_window_mm` and the sensor's pitch or size and centre) and sizes
    the sensor. Raises ValueError naming the config key (`load_scene` adds the file)."""
    f = cfg.focus
    lam = cfg.wavelength_nm
    lens = focus_lens(lens, f.object_distance_mm, method=f.method, defocus=0.0,
                      wavelength_nm=lam)  # fmt: skip
    focus = Focus(jnp.asarray(f.defocus_mm, lens.dtype), f.object_distance_mm, f.method)
    at_sensor = lens.with_image_distance(lens.thickness[-1] + focus.defocus_mm)
    image_distance = float(at_sensor.thickness[-1])
    if not (math.isfinite(image_distance) and image_distance > 0):
        # afocal (at infinity) or virtual (before the last vertex): no sensor can be there
        raise ValueError(
            f"focus: the {f.method} focus for an object at {f.object_distance_mm:g} mm, "
            f"defocus {f.defocus_mm:g} mm, lies {image_distance:.6g} mm after the last "
            f"vertex: the lens forms no real image there for a sensor"
        )
    solver = None if cfg.solver is None else make_solver(cfg.solver.method, cfg.solver.iterations)
    light, aperture = _light(cfg.light, lens.dtype), _aperture(cfg.aperture, lens, texture)
    s = cfg.sensor
    given = cfg.window_mm is not None and s.centre_mm is not None and (
        s.pitch_mm is not None or s.size_mm is not None)  # fmt: skip
    probe, summary = None, None
    if not given:
        try:
            probe = aim_window(at_sensor, light.point, aperture=aperture, wavelength_nm=lam,
                               solver=solver)  # fmt: skip
        except ValueError as e:  # no ray passes: say what sets the beam
            raise ValueError(
                f"light, aperture: {e} (aperture {cfg.aperture.shape}, focus image distance "
                f"{image_distance:.4g} mm)"
            ) from None
        summary = ProbeSummary(probe.passed, probe.probed, probe.spot)
    window = tuple(float(v) for v in (cfg.window_mm or probe.window))
    z_plane = probe.z_plane if probe is not None else entrance_plane_z(at_sensor)
    if s.pitch_mm is not None:
        centre = s.centre_mm
        if centre is None:  # the probed spot's centre, as `auto_sensor`
            x0, x1, y0, y1 = probe.spot
            centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
        sensor = Sensor((s.pixels, s.pixels), s.pitch_mm, tuple(float(c) for c in centre))
    elif probe is not None:
        sensor = auto_sensor(probe, s.pixels, s.size_mm, s.centre_mm)
    else:
        sensor = Sensor((s.pixels, s.pixels), s.size_mm / s.pixels,
                        tuple(float(c) for c in s.centre_mm))  # fmt: skip
    if probe is not None:
        _check_sensor_sees_spot(cfg, sensor, probe.spot)
    grinder = None if cfg.grinder is None else _grinder(cfg.grinder, lens, dust_image)
    frft = None
    if cfg.frft is not None:
        auto = cfg.frft.alpha == "auto"
        alpha = None if auto else jnp.asarray(cfg.frft.alpha, lens.dtype)
        fresnel = _fresnel_inputs(at_sensor, lam, f.object_distance_mm) if auto else None
        frft = Frft(alpha, cfg.frft.pad, fresnel)
    g = cfg.grinder
    source = SceneSource(
        config=None if cfg.path is None else str(cfg.path),
        lens=str(cfg.lens),
        aperture_file=None if cfg.aperture.file is None else str(cfg.aperture.file),
        dust_image=None if g is None or g.params.get("dust_image") is None
        else str(g.params["dust_image"]),
        name=cfg.name,
        png_exposure=cfg.png.exposure,
        png_percentile=cfg.png.percentile,
        lens_digest=lens_digest(lens),
        solver=None if cfg.solver is None else (cfg.solver.method, cfg.solver.iterations),
        numbers=_numbers(cfg),
    )  # fmt: skip
    return Scene(
        lens=lens, light=light, aperture=aperture, focus=focus, sensor=sensor,
        wavelength_nm=jnp.asarray(lam, lens.dtype), grinder=grinder, frft=frft,
        solver=solver, rays=cfg.rays, window=window, z_plane=float(z_plane), probe=summary,
        source=source,
    )  # fmt: skip
