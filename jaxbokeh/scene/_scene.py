"""`Scene`: everything one bokeh render needs, as one pytree, and `render_scene`.

A scene is built once (`build_scene`, host side: focus the lens, probe it for the entrance
window, size the sensor) and then rendered any number of times by the pure function
`render_scene`, which only traces, rasterizes and rings: no files, no printing, no
mutation. Its continuous numbers (`jaxbokeh.scene.parameters`) are leaves that
`with_parameters` replaces, so `jax.grad` of a loss of the rendered image works with
respect to any of them. What the build resolved on the host (the entrance window, the
sensor, the entrance plane, the Fresnel inputs of `frft: {alpha: auto}`) is kept fixed
when parameters change: re-build the scene (`jaxbokeh.io.load_scene`) for a new aim.

Floors: the scene composes lens, trace, render, grinder and fourier; it reads no file
(`jaxbokeh.io.load_scene` reads the config, the lens and the images and calls
`build_scene`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from jaxbokeh._arrays import cast_floating
from jaxbokeh.fourier import fresnel_alpha, ringing
from jaxbokeh.grinder import GrinderParams, grinder_surface
from jaxbokeh.lens import LensSystem, paraxial
from jaxbokeh.render import (
    AbstractAperture,
    CircularAperture,
    PointLight,
    PolygonAperture,
    Sensor,
    TextureAperture,
    aim_window,
    auto_sensor,
    entrance_plane_z,
    render_bokeh,
)
from jaxbokeh.solvers import make_solver
from jaxbokeh.trace import focus as focus_lens

if TYPE_CHECKING:  # the config's typed blocks (duck-typed here: the scene reads no file)
    from jaxbokeh.io import RenderConfig

__all__ = [
    "Scene",
    "Light",
    "Focus",
    "Grinder",
    "Frft",
    "SceneSource",
    "ProbeSummary",
    "FresnelInputs",
    "RenderInfo",
    "blur_diameter",
    "build_scene",
    "render_scene",
]


def _direction(field_deg, azimuth_deg):
    """Unit direction of travel of a light at `field_deg` off axis towards `azimuth_deg`
    (traceable; the same formula as `PointLight.at_field`)."""
    th, ph = jnp.deg2rad(field_deg), jnp.deg2rad(azimuth_deg)
    s = jnp.sin(th)
    return jnp.stack([-s * jnp.cos(ph), -s * jnp.sin(ph), jnp.cos(th)], -1)


class Light(eqx.Module):
    """A point light by field angle, azimuth and distance (`light:` of a render config), or
    by `position_mm` (then the others are None).

    `point` is the `PointLight` the build computed on the host (float64 maths, as
    `PointLight.at_field`); `render_scene` uses it plus the change of the traceable
    position since the build (`anchor`: the leaves it was computed from), so a scene
    renders bit for bit as built, and `jax.grad` sees the dependence on each leaf."""

    point: PointLight
    field_deg: Float[Array, ""] | None
    azimuth_deg: Float[Array, ""] | None
    distance_mm: Float[Array, ""] | None  # None: at infinity (or a position light)
    position_mm: Float[Array, " 3"] | None
    anchor: Float[Array, " 3"] | None  # (field_deg, azimuth_deg, distance_mm) at build

    @property
    def at_infinity(self) -> bool:
        return self.point.at_infinity

    def _position(self, values):
        field, azimuth, distance = values[..., 0], values[..., 1], values[..., 2]
        d = _direction(field, azimuth)
        return d if self.at_infinity else -distance[..., None] * d

    def point_light(self) -> PointLight:
        """The `PointLight` for the current leaves."""
        if self.position_mm is not None:
            return PointLight(self.position_mm, False)
        dtype = self.anchor.dtype
        distance = self.anchor[2] if self.distance_mm is None else self.distance_mm
        now = jnp.stack([jnp.asarray(v, dtype) for v in (self.field_deg, self.azimuth_deg,
                                                         distance)])  # fmt: skip
        both = self._position(jnp.stack([now, self.anchor]))  # one kernel: equal inputs,
        change = both[0] - both[1]  # equal outputs (change exactly 0 as built)
        return PointLight(self.point.position + change.astype(self.point.position.dtype),
                          self.at_infinity)  # fmt: skip


class Focus(eqx.Module):
    """Where the sensor sits: the lens is focused for `object_distance_mm` by `method`
    (at build), the sensor `defocus_mm` beyond that focus (a leaf: the image distance is
    the focused last thickness plus it, in the lens's dtype)."""

    defocus_mm: Float[Array, ""]
    object_distance_mm: float = eqx.field(static=True)
    method: str = eqx.field(static=True)


class Grinder(eqx.Module):
    """The virtual grinder on the chosen surfaces: the same `params` on each, with its own
    random pattern (`GrinderParams.for_surface`), normal maps of `resolution` (None:
    analytic slopes), built at render time (so gradients reach the parameters)."""

    params: GrinderParams
    surfaces: tuple[int, ...] = eqx.field(static=True)
    resolution: int | None = eqx.field(static=True)
    seed: int = eqx.field(static=True)

    def surfaces_for(self, lens: LensSystem) -> tuple:
        """The tracer's per-surface grinder tuple (None where not ground)."""
        chosen = set(self.surfaces)
        out = []
        for i in range(lens.num_surfaces):
            if i not in chosen:
                out.append(None)
                continue
            field = cast_floating(self.params.for_surface(i), lens.dtype)
            out.append(grinder_surface(field, lens.semi_diameter[i], self.resolution))
        return tuple(out)


class FresnelInputs(eqx.Module):
    """The fixed inputs of `frft: {alpha: auto}`, from the build: the wavelength, the
    focused lens's paraxial working f-number and exit pupil (infinity focus) and its image
    plane's distance from the paraxial focus (its sign: behind or before focus)."""

    wavelength_nm: float = eqx.field(static=True)
    working_fno: float = eqx.field(static=True)
    exit_pupil_mm: float = eqx.field(static=True)
    defocus_mm: float = eqx.field(static=True)
    focus_object_distance_mm: float = eqx.field(static=True)


class Frft(eqx.Module):
    """Fresnel ringing at the aperture's edge (`jaxbokeh.fourier.ringing`): order `alpha`
    (a leaf), or None for the order from the texture's Fresnel number (`fresnel`)."""

    alpha: Float[Array, ""] | None
    pad: int = eqx.field(static=True)
    fresnel: FresnelInputs | None = None


@dataclasses.dataclass(frozen=True)
class ProbeSummary:
    """What the build's probe trace found (None in a scene whose window was given)."""

    passed: int
    probed: int
    spot: tuple[float, float, float, float]


@dataclasses.dataclass(frozen=True)
class SceneSource:
    """Where a scene came from and how its outputs are named: what `Scene.to_config` needs
    to write a config back (paths as given to the build; PNG tone-mapping settings)."""

    config: str | None = None
    lens: str | None = None
    aperture_file: str | None = None
    dust_image: str | None = None
    name: str = "scene"
    png_exposure: float | None = None
    png_percentile: float = 99.9
    sensor_size_mm: float | None = None  # as configured (None: from the probed spot)
    sensor_centre_mm: tuple[float, float] | None = None
    lens_digest: str = ""  # of the lens leaves at build: to_config refuses a changed lens
    solver: tuple[str, int] | None = None  # (method, iterations) as configured
    numbers: tuple[tuple[str, Any], ...] = ()  # (path, config number) of host-side leaves


class Scene(eqx.Module):
    """One bokeh render: lens, light, aperture, focus, sensor, grinder, FrFT.

    `lens` is focused (last thickness: the focus for `focus.object_distance_mm`, without
    the defocus); `window` (x0, x1, y0, y1) mm on the entrance plane `z_plane` and
    `sensor` were resolved at build. `rays` is the entrance grid side (rays^2 rays).
    Parameter paths: `parameters()`, `with_parameters({path: value})`
    (`jaxbokeh.scene._paths` lists them); `to_config()` the config mapping."""

    lens: LensSystem
    light: Light
    aperture: AbstractAperture
    focus: Focus
    sensor: Sensor
    wavelength_nm: Float[Array, ""]
    grinder: Grinder | None
    frft: Frft | None
    solver: Any
    rays: int = eqx.field(static=True)
    window: tuple[float, float, float, float] = eqx.field(static=True)
    z_plane: float = eqx.field(static=True)
    probe: ProbeSummary | None = eqx.field(static=True, default=None)
    source: SceneSource = eqx.field(static=True, default=SceneSource())

    @property
    def name(self) -> str:
        return self.source.name

    @property
    def dtype(self):
        return self.lens.dtype

    def focused_lens(self) -> LensSystem:
        """The lens with its image plane at the sensor (focus plus `focus.defocus_mm`)."""
        lens = self.lens
        return lens.with_image_distance(lens.thickness[-1] + self.focus.defocus_mm)

    def parameters(self) -> dict[str, Array]:
        """Every continuous leaf by its dotted path (`jaxbokeh.scene.parameter_paths`)."""
        from jaxbokeh.scene._paths import parameters

        return parameters(self)

    def with_parameters(self, values: dict[str, Any]) -> Scene:
        """A new scene with the leaves at the given paths replaced (traceable)."""
        from jaxbokeh.scene._paths import with_parameters

        return with_parameters(self, values)

    def to_config(self) -> dict:
        """The render-config mapping that builds this scene again (`jaxbokeh.io.
        write_render_config` writes it); it renders to the same image bit for bit."""
        from jaxbokeh.scene._paths import to_config

        return to_config(self)


class RenderInfo(eqx.Module):
    """What a render measured: the total `flux` (energy on the sensor before ringing), the
    FrFT order used (`frft_alpha`, None without `frft`) and, for `alpha: auto`, the blur
    diameter it was computed from and its paraxial inputs (`fresnel`)."""

    flux: Float[Array, ""]
    frft_alpha: Float[Array, ""] | None
    blur_diameter_mm: Float[Array, ""] | None
    rays: int = eqx.field(static=True)
    frft_pad: int | None = eqx.field(static=True, default=None)
    fresnel: FresnelInputs | None = eqx.field(static=True, default=None)


# --- build (host side) -----------------------------------------------------------------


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


def _lens_digest(lens: LensSystem) -> str:
    import hashlib

    h = hashlib.sha256()
    for leaf in jax.tree.leaves(lens):
        h.update(np.asarray(leaf).tobytes())
    return h.hexdigest()[:16]


def build_scene(
    cfg: RenderConfig, lens: LensSystem, *, texture=None, dust_image=None
) -> Scene:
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
        x0, x1, y0, y1 = probe.spot if s.centre_mm is None else (0.0,) * 4
        centre = s.centre_mm or (0.5 * (x0 + x1), 0.5 * (y0 + y1))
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
        sensor_size_mm=s.size_mm,
        sensor_centre_mm=None if s.centre_mm is None else tuple(s.centre_mm),
        lens_digest=_lens_digest(lens),
        solver=None if cfg.solver is None else (cfg.solver.method, cfg.solver.iterations),
        numbers=_numbers(cfg),
    )  # fmt: skip
    return Scene(
        lens=lens, light=light, aperture=aperture, focus=focus, sensor=sensor,
        wavelength_nm=jnp.asarray(lam, lens.dtype), grinder=grinder, frft=frft,
        solver=solver, rays=cfg.rays, window=window, z_plane=float(z_plane), probe=summary,
        source=source,
    )  # fmt: skip


# --- render (pure) ---------------------------------------------------------------------


def _blur_diameter_host(image, pitch) -> np.ndarray:
    """Equal-area diameter (mm) of the lit texture: pixels above 10% of its 99th percentile
    (NumPy, float64)."""
    image = np.asarray(image)
    lit = image[image > 0]
    if not lit.size:
        return np.float64(0.0)
    level = 0.1 * np.percentile(lit, 99)
    return np.float64(2 * math.sqrt(np.count_nonzero(image > level) / math.pi) * float(pitch))


def blur_diameter(image, pitch) -> Array:
    """`_blur_diameter_host` as a measurement inside a traced render: a host callback on
    the stopped-gradient image (the order it sets is not differentiated)."""
    out = jax.ShapeDtypeStruct((), jnp.result_type(float))
    return jax.pure_callback(_blur_diameter_host, out, jax.lax.stop_gradient(image), pitch)


def render_scene(
    scene: Scene,
    rays: int | None = None,
    *,
    progress: Callable[[int, int, float], None] | None = None,
    block_rays: int = 1 << 18,
) -> tuple[Array, RenderInfo]:
    """The bokeh image of a scene and what the render measured.

    Args:
        scene: the scene (`jaxbokeh.load_scene`, `Scene.with_parameters`).
        rays: entrance grid side (default `scene.rays`).
        progress: called as `progress(done, total, seconds)` after each block of rays
            (the caller's progress bar; none by default).
        block_rays: rays traced and rasterized together (memory bound).

    Returns:
        (image, info): the (H, W) image in the scene's dtype, energy per pixel (what
        `jaxbokeh render` writes to its EXR), and a `RenderInfo`.
    """
    n = scene.rays if rays is None else int(rays)
    lens = scene.focused_lens()
    grinder = None if scene.grinder is None else scene.grinder.surfaces_for(lens)
    image = render_bokeh(
        lens, scene.light.point_light(), scene.sensor, n, window=scene.window,
        aperture=scene.aperture, solver=scene.solver, grinder=grinder,
        wavelength_nm=scene.wavelength_nm, block_rays=block_rays, progress=progress,
        z_plane=scene.z_plane,
    )  # fmt: skip
    flux = jnp.sum(jnp.maximum(image, 0))
    fr = scene.frft
    if fr is None:
        return image, RenderInfo(flux, None, None, n)
    blur = None
    if fr.alpha is None:
        f = fr.fresnel
        pitch = scene.sensor.pitch
        blur = blur_diameter(image, pitch)
        alpha = fresnel_alpha(
            blur, f.working_fno, f.wavelength_nm, int(scene.sensor.shape[-1]), pitch,
            pupil_diameter_mm=f.exit_pupil_mm, behind_focus=f.defocus_mm > 0,
        )  # fmt: skip
    else:
        alpha = fr.alpha
    image = ringing(image, alpha, pad=fr.pad)
    return image, RenderInfo(flux, jnp.asarray(alpha), blur, n, fr.pad, fr.fresnel)

