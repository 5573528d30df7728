"""The free parameters of a fit: resolving names (scene paths, `path[k]` elements of
vector leaves, nuisance names) with clear errors, and the smooth map between the
solver's unbounded internal variables and the physical values.

Bounded (lo, hi): x = lo + (hi - lo) sigmoid(u) (never leaves the open interval);
unbounded: x = x0 + s u with s = |x0| (or a per-name typical size when x0 = 0), so each
internal variable is O(1) and the solver's damping and tolerances see comparable units.
"""

from __future__ import annotations

import dataclasses
import difflib
import re

import jax
import jax.numpy as jnp
import numpy as np

from jaxbokeh.fitting._spec import NUISANCE, FreeParameter
from jaxbokeh.grinder import GrinderParams
from jaxbokeh.scene import parameter_paths, parameters

__all__ = ["Free", "non_continuous_paths", "resolve"]

# config keys that name a number the build fixes (shapes, counts, choices, the aim)
_FIXED_AT_BUILD = (
    "rays", "name", "lens", "aperture.shape", "aperture.blades", "aperture.file",
    "sensor.pixels", "sensor.size_mm", "sensor.pitch_mm", "sensor.centre_mm",
    "focus.object_distance_mm", "focus.method", "solver.method", "solver.iterations",
    "frft.pad", "grinder.surfaces", "grinder.resolution", "grinder.seed", "grinder.key",
    "grinder.dust_image", "entrance_window_mm", "png.exposure", "png.percentile",
)  # fmt: skip
# a typical size of each nuisance parameter, for the internal scaling when its start is 0
_TYPICAL = {"shift_x_px": 1.0, "shift_y_px": 1.0, "rotation_deg": 1.0, "blur_px": 1.0,
            "scale": 1.0, "exposure": 1.0}  # fmt: skip


def non_continuous_paths() -> tuple[str, ...]:
    """Config keys that are not fittable (integers, choices, what the build fixed)."""
    static = tuple(
        f"grinder.{f.name}"
        for f in dataclasses.fields(GrinderParams)
        if f.metadata.get("static", False)
    )
    return _FIXED_AT_BUILD + static


@dataclasses.dataclass(frozen=True)
class Free:
    """One resolved free parameter: `name` as given, `base` the scene path (None for a
    nuisance name), `index` the element of a vector leaf (or None), the start `init`,
    `bounds` and the internal `scale` of an unbounded one."""

    name: str
    base: str | None
    index: int | None
    init: float
    bounds: tuple[float, float] | None
    scale: float

    def to_physical(self, u):
        if self.bounds is None:
            return self.init + self.scale * u
        lo, hi = self.bounds
        return lo + (hi - lo) * jax.nn.sigmoid(u)

    def to_internal(self, x: float) -> float:
        if self.bounds is None:
            return (x - self.init) / self.scale
        lo, hi = self.bounds
        p = min(max((x - lo) / (hi - lo), 1e-12), 1 - 1e-12)
        return float(np.log(p) - np.log1p(-p))

    def with_init(self, x: float) -> Free:
        s = self.scale if self.bounds is not None or x == 0 else abs(x)
        return dataclasses.replace(self, init=float(x), scale=s)


def _unknown(path: str, valid) -> ValueError:
    names = list(valid) + list(NUISANCE)
    close = difflib.get_close_matches(path, names, n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
    return ValueError(
        f"free: unknown parameter path {path!r}; {hint}valid paths: "
        f"{', '.join(names)} (a vector leaf element as path[k])"
    )


def resolve(scene, path: str) -> tuple[str | None, int | None]:
    """(scene path, element) of a free parameter name; (None, None) for a nuisance name.
    Errors (ValueError) name the path: unknown (with close matches first, then every
    valid path), not continuous, a vector leaf without its element, an element out of
    range."""
    if path in NUISANCE:
        return None, None
    valid = parameter_paths(scene)
    values = parameters(scene)
    m = re.fullmatch(r"(.+)\[(\d+)\]", path)
    if path in valid:
        leaf = values.get(path)
        n = 1 if leaf is None else int(np.size(leaf))
        if leaf is not None and np.ndim(leaf) > 0:
            raise ValueError(
                f"free: {path!r} is a vector leaf of {n} elements: fit it element by "
                f"element as {path}[k], k = 0..{n - 1}"
            )
        return path, None
    if m and m.group(1) in valid:
        base, k = m.group(1), int(m.group(2))
        leaf = values.get(base)
        n = 0 if leaf is None or np.ndim(leaf) == 0 else int(np.size(leaf))
        if n == 0:
            raise ValueError(f"free: {path!r}: {base!r} is a scalar leaf (no element [{k}])")
        if k >= n:
            raise ValueError(f"free: {path!r}: element {k} is out of range (0..{n - 1})")
        return base, k
    fixed = non_continuous_paths()
    root = m.group(1) if m else path
    if path in fixed or root in fixed:
        raise ValueError(
            f"free: {path!r} is not a continuous parameter (an integer, a choice or a value "
            f"the scene build fixes): it cannot be fitted; continuous paths: "
            f"{', '.join(valid)}"
        )
    raise _unknown(path, valid)


def build_free(scene, p: FreeParameter, typical: dict[str, float]) -> Free:
    """`Free` of one `FreeParameter` (the path resolved, the internal scale chosen)."""
    base, index = resolve(scene, p.path)
    scale = abs(p.init) if p.init != 0 else typical.get(p.path, _TYPICAL.get(p.path, 1.0))
    return Free(p.path, base, index, p.init, p.bounds, float(scale))


def scene_values(scene, free: tuple[Free, ...], physical: dict) -> dict:
    """The `with_parameters` mapping of the free scene parameters' physical values (vector
    leaves updated element by element from their current value)."""
    out = {}
    current = parameters(scene)
    for f in free:
        if f.base is None:
            continue
        v = physical[f.name]
        if f.index is None:
            out[f.base] = v
        else:
            leaf = out.get(f.base, jnp.asarray(current[f.base]))
            out[f.base] = leaf.at[f.index].set(jnp.asarray(v, leaf.dtype))
    return out
