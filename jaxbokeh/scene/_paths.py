"""Parameter paths: every continuous number of a `Scene` by a dotted name that reads like
the render config, and the config mapping a scene writes back.

    wavelength_nm                      focus.defocus_mm
    light.field_deg, light.azimuth_deg, light.distance_mm (finite), or light.position_mm
    aperture.radius_mm, aperture.softness_mm, aperture.rotation_deg, aperture.blade_curvature
        (polygon), aperture.obstruction, aperture.vane_width_mm (annulus, with rotation_deg)
    grinder.ring_amplitude, grinder.ring_profile, ... (the float leaves of GrinderParams)
    frft.alpha
    lens.surfaces[i].curvature, .thickness (not the last: that is the focus), .conic and
        .aspheric[p] (aspheric surfaces; p the power of r), .nd and .vd (glass by the
        n_d/V_d model, not catalog glass)

`i` indexes the lens's surfaces from 0 (the order of the lens file's `surfaces:` list).
Values are arrays of the leaf's shape (scalars, or vectors for `grinder.ring_profile`,
`grinder.jitter_spectrum`, `light.position_mm`); `with_parameters` casts a value to the
leaf's dtype and is traceable, so `jax.grad` of a function of the rendered image with
respect to a dict of paths works. Lens paths move the surfaces but not their precomputed
proxy bracket (`jaxbokeh.rebuild_proxies`): fine for gradients and small steps.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from jaxbokeh.grinder import GrinderParams
from jaxbokeh.render import AnnularAperture, CircularAperture, PolygonAperture, TextureAperture

if TYPE_CHECKING:
    from jaxbokeh.scene._scene import Scene

__all__ = ["parameters", "with_parameters", "parameter_paths", "to_config"]


@dataclasses.dataclass(frozen=True)
class _Entry:
    path: str
    where: Callable  # scene -> the array leaf holding the value
    index: tuple | None = None  # element of that leaf, or the whole leaf


_APERTURE = {"radius_mm": "radius", "softness_mm": "softness", "rotation_deg": "rotation_deg",
             "blade_curvature": "blade_curvature", "obstruction": "obstruction",
             "vane_width_mm": "vane_width"}  # fmt: skip


def grinder_leaves() -> tuple[str, ...]:
    """The continuous `GrinderParams` fields (its dynamic float leaves; not the PRNG key
    nor the dust image)."""
    return tuple(
        f.name
        for f in dataclasses.fields(GrinderParams)
        if not f.metadata.get("static", False) and f.name not in ("key", "dust_image")
    )


def _entries(scene: Scene) -> list[_Entry]:
    out = [
        _Entry("wavelength_nm", lambda s: s.wavelength_nm),
        _Entry("focus.defocus_mm", lambda s: s.focus.defocus_mm),
    ]
    light = scene.light
    if light.position_mm is not None:
        out.append(_Entry("light.position_mm", lambda s: s.light.position_mm))
    else:
        out += [
            _Entry("light.field_deg", lambda s: s.light.field_deg),
            _Entry("light.azimuth_deg", lambda s: s.light.azimuth_deg),
        ]
        if light.distance_mm is not None:
            out.append(_Entry("light.distance_mm", lambda s: s.light.distance_mm))
    ap = scene.aperture
    keys = ["radius_mm"]
    if isinstance(ap, CircularAperture | PolygonAperture | AnnularAperture):
        keys.append("softness_mm")
    if isinstance(ap, PolygonAperture):
        keys += ["rotation_deg", "blade_curvature"]
    if isinstance(ap, AnnularAperture):
        keys += ["obstruction", "vane_width_mm", "rotation_deg"]
    for key in keys:
        out.append(_Entry(f"aperture.{key}", lambda s, a=_APERTURE[key]: getattr(s.aperture, a)))
    if scene.grinder is not None:
        for name in grinder_leaves():
            out.append(_Entry(f"grinder.{name}", lambda s, n=name: getattr(s.grinder.params, n)))
    if scene.frft is not None:
        out.append(_Entry("frft.alpha", lambda s: s.frft.alpha))
    out += _lens_entries(scene)
    return out


def _lens_entries(scene: Scene) -> list[_Entry]:
    lens = scene.lens
    n = lens.num_surfaces
    aspheric = np.asarray(lens.aspheric)
    catalog = np.asarray(lens.catalog)
    nd = np.asarray(lens.nd)
    out = []
    for i in range(n):
        pre = f"lens.surfaces[{i}]"
        out.append(_Entry(f"{pre}.curvature", lambda s: s.lens.curvature, (i,)))
        if i < n - 1:
            out.append(_Entry(f"{pre}.thickness", lambda s: s.lens.thickness, (i,)))
        if aspheric[i]:
            out.append(_Entry(f"{pre}.conic", lambda s: s.lens.conic, (i,)))
            for j in range(lens.even.shape[1]):
                out.append(_Entry(f"{pre}.aspheric[{2 * (j + 1)}]", lambda s: s.lens.even, (i, j)))
            for j in range(lens.odd.shape[1]):
                out.append(_Entry(f"{pre}.aspheric[{2 * j + 1}]", lambda s: s.lens.odd, (i, j)))
        if not catalog[i] and nd[i] > 1:
            out.append(_Entry(f"{pre}.nd", lambda s: s.lens.nd, (i,)))
            out.append(_Entry(f"{pre}.vd", lambda s: s.lens.vd, (i,)))
    return out


def _get(scene: Scene, e: _Entry):
    leaf = e.where(scene)
    return leaf if e.index is None else leaf[e.index]


def parameter_paths(scene: Scene) -> tuple[str, ...]:
    """The valid paths of `scene` (those of `parameters`), in order."""
    return tuple(e.path for e in _entries(scene))


def parameters(scene: Scene) -> dict[str, Any]:
    """{path: value} for every continuous leaf (`frft.alpha` only when it is a number:
    with `alpha: auto` it is measured; setting it makes it a number)."""
    return {e.path: v for e in _entries(scene) if (v := _get(scene, e)) is not None}


def _unknown(path, entries) -> ValueError:
    valid = [e.path for e in entries]
    close = difflib.get_close_matches(str(path), valid, n=3, cutoff=0.6)
    hint = f" (did you mean {' or '.join(close)}?)" if close else ""
    return ValueError(f"unknown scene parameter path {path!r}{hint}; valid paths: "
                      f"{', '.join(valid)}")  # fmt: skip


def with_parameters(scene: Scene, values: dict[str, Any]) -> Scene:
    """A new scene with each path's leaf (or element) replaced by its value, cast to the
    leaf's dtype; traceable (values may be tracers). An unknown path, or a value of the
    wrong shape, is a ValueError naming it (and listing the valid paths)."""
    entries = {e.path: e for e in _entries(scene)}
    for path, value in values.items():
        e = entries.get(path)
        if e is None:
            raise _unknown(path, entries.values())
        old = _get(scene, e)
        dtype = scene.dtype if old is None else old.dtype
        shape = () if old is None else old.shape
        new = jnp.asarray(value)
        if new.shape != shape:
            raise ValueError(f"scene parameter {path!r}: expected shape {shape}, got "
                             f"{new.shape}")  # fmt: skip
        new = new.astype(dtype)
        if e.index is not None:
            new = e.where(scene).at[e.index].set(new)
        scene = eqx.tree_at(e.where, scene, new, is_leaf=lambda x: x is None)
    return scene


# --- the config mapping ----------------------------------------------------------------


def _num(x) -> float:
    return float(np.asarray(x))


def _nums(x) -> list[float]:
    return [float(v) for v in np.asarray(x).reshape(-1)]


def _value(scene: Scene, path: str, leaf):
    """A leaf as a config number: the build's own number while the leaf still holds it
    (cast to the leaf's dtype: the light's host position was computed from the number),
    else the leaf's value."""
    v = np.asarray(leaf)
    built = dict(scene.source.numbers).get(path)
    if built is not None and np.array_equal(np.asarray(built, v.dtype), v):
        return list(built) if isinstance(built, tuple) else built
    return float(v) if v.ndim == 0 else _nums(v)


def _light(scene: Scene) -> dict:
    li = scene.light
    if li.position_mm is not None:
        return {"position_mm": _value(scene, "light.position_mm", li.position_mm)}
    distance = math.inf if li.distance_mm is None else _value(
        scene, "light.distance_mm", li.distance_mm)  # fmt: skip
    return {"field_deg": _value(scene, "light.field_deg", li.field_deg),
            "azimuth_deg": _value(scene, "light.azimuth_deg", li.azimuth_deg),
            "distance_mm": distance}  # fmt: skip


def _aperture(scene: Scene) -> dict:
    ap = scene.aperture
    if isinstance(ap, TextureAperture):
        return {"shape": "texture", "file": scene.source.aperture_file,
                "radius_mm": _num(ap.radius)}  # fmt: skip
    shape = {CircularAperture: "circle", PolygonAperture: "polygon",
             AnnularAperture: "annulus"}[type(ap)]  # fmt: skip
    out = {"shape": shape, "radius_mm": _num(ap.radius), "softness_mm": _num(ap.softness)}
    if isinstance(ap, PolygonAperture):
        out |= {"blades": ap.blades, "rotation_deg": _num(ap.rotation_deg),
                "blade_curvature": _num(ap.blade_curvature)}  # fmt: skip
    if isinstance(ap, AnnularAperture):
        out |= {"obstruction": _num(ap.obstruction), "vanes": ap.vanes,
                "vane_width_mm": _num(ap.vane_width),
                "rotation_deg": _num(ap.rotation_deg)}  # fmt: skip
    return out


def _grinder(scene: Scene) -> dict:
    g = scene.grinder
    p = g.params
    params: dict[str, Any] = {}
    for f in dataclasses.fields(GrinderParams):
        if f.name in ("key", "dust_image"):
            continue
        value = getattr(p, f.name)
        if f.metadata.get("static", False):
            params[f.name] = list(value) if isinstance(value, tuple) else value
        else:
            v = np.asarray(value)
            params[f.name] = float(v) if v.ndim == 0 else _nums(v)
    if scene.source.dust_image is not None:
        params["dust_image"] = scene.source.dust_image
    return {"surfaces": list(g.surfaces), "resolution": g.resolution, "seed": g.seed,
            "params": params}  # fmt: skip


def to_config(scene: Scene) -> dict:
    """The render-config mapping of a scene (plain Python values; `jaxbokeh.io.
    write_render_config` writes it as YAML). It fixes what the build resolved (sensor
    pitch and centre, entrance window), so loading it renders the same image bit for bit;
    a changed light renders the same to rounding (its host position is recomputed from
    the new numbers). A scene whose lens leaves changed has no config (the config names
    a lens file): ValueError."""
    from jaxbokeh.scene._build import lens_digest

    src = scene.source
    if src.lens is None or lens_digest(scene.lens) != src.lens_digest:
        raise ValueError(
            "to_config: the scene's lens differs from its lens file "
            f"{src.lens!r} (a lens parameter changed): a render config names a lens file, "
            "so write the changed prescription first"
        )
    f = scene.focus
    out = {
        "name": src.name,
        "lens": src.lens,
        "wavelength_nm": _value(scene, "wavelength_nm", scene.wavelength_nm),
        "focus": {"object_distance_mm": f.object_distance_mm,
                  "defocus_mm": _value(scene, "focus.defocus_mm", f.defocus_mm),
                  "method": f.method},
        "light": _light(scene),
        "aperture": _aperture(scene),
        "sensor": {"pixels": scene.sensor.shape[0], "pitch_mm": _num(scene.sensor.pitch),
                   "centre_mm": [float(c) for c in scene.sensor.centre]},
        "rays": scene.rays,
        "entrance_window_mm": list(scene.window),
        "png": {"exposure": src.png_exposure, "percentile": src.png_percentile},
    }  # fmt: skip
    if src.solver is not None:
        out["solver"] = {"method": src.solver[0], "iterations": src.solver[1]}
    if scene.frft is not None:
        a = scene.frft.alpha
        out["frft"] = {"alpha": "auto" if a is None else _num(a), "pad": scene.frft.pad}
    if scene.grinder is not None:
        out["grinder"] = _grinder(scene)
    return out
