"""`Scene` and its parts: everything one bokeh render needs, as one pytree (built by
`_build.build_scene`, rendered by `_render.render_scene`).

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
from typing import Any

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from jaxbokeh._arrays import cast_floating
from jaxbokeh.grinder import GrinderParams, grinder_surface
from jaxbokeh.lens import LensSystem
from jaxbokeh.render import (
    AbstractAperture,
    PointLight,
    Sensor,
)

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
    analytic slopes), built at render time (so gradients reach the parameters).

    `sparse_gradient` (default): the maps are sampled with stopped gradients and a
    lookup's derivative with respect to the parameters comes from the field at the four
    nodes around each hit (`jaxbokeh.grinder.FieldNormalMap`): the same image bit for bit
    and the same gradient to rounding, at a cost set by the rays instead of the maps'
    resolution^2 nodes (whose reverse-mode residuals do not fit in memory at 1024^2).
    False: differentiate through the whole maps (the reference)."""

    params: GrinderParams
    surfaces: tuple[int, ...] = eqx.field(static=True)
    resolution: int | None = eqx.field(static=True)
    seed: int = eqx.field(static=True)
    sparse_gradient: bool = eqx.field(static=True, default=True)

    def surfaces_for(self, lens: LensSystem) -> tuple:
        """The tracer's per-surface grinder tuple (None where not ground)."""
        chosen = set(self.surfaces)
        out = []
        for i in range(lens.num_surfaces):
            if i not in chosen:
                out.append(None)
                continue
            field = cast_floating(self.params.for_surface(i), lens.dtype)
            out.append(grinder_surface(field, lens.semi_diameter[i], self.resolution,
                                       sparse_gradient=self.sparse_gradient))  # fmt: skip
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
