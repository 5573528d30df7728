"""Lens data sheets (YAML): reading and eager validation into a `Prescription`.

The format is documented in the README ("Lens prescriptions"). Units are millimetres;
surfaces are listed from the object side to the image side; `thickness` is the axial
distance to the next surface (for the last surface: to the image plane); `material` is
the medium after the surface. Every problem found in a file is collected and reported in
one `PrescriptionError` naming the file, the key path and the offending value. The data
types (`Prescription`, `SurfaceSpec`, `GlassWarning`) live in `jaxbokeh.lens._spec`; they are
named here too, where they were first defined.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from jaxbokeh.io._errors import InputError, show_value
from jaxbokeh.io._yaml import YamlError, read_yaml, yaml_number
from jaxbokeh.lens import GlassWarning, Prescription, SurfaceSpec

__all__ = [
    "GlassWarning",
    "Prescription",
    "PrescriptionError",
    "SurfaceSpec",
    "load_prescription",
    "parse_prescription",
]

_TOP_KEYS = {
    "name", "surfaces", "image_distance", "object_index", "glass_source", "glass_catalogs",
    "solver", "barrel",
}  # fmt: skip
GLASS_SOURCES = ("auto", "catalog", "nd_vd")
_INFO_TOP_KEYS = {
    "id",
    "kind",
    "notes",
    "source",
    "reference",
    "schema",
    "patent",
    "commercial_lens",
    "paraxial_check_by_us",
    "description",
    "units",
}
_SURFACE_KEYS = {"radius", "thickness", "material", "semi_diameter", "conic", "aspheric", "stop"}
_INFO_SURFACE_KEYS = {"id", "kind", "notes", "thickness_variable", "label", "comment"}
_BARREL_KEYS = {"z_mm", "radius_mm"}
_INFO_BARREL_KEYS = {"id", "notes"}
_MATERIAL_KEYS = {"nd", "vd", "glass", "fallback", "not_in_catalogs"}
_INFO_MATERIAL_KEYS = {"nd_vd_origin", "catalog", "notes"}
_MAX_POWER = 30
MAX_MAGNITUDE = 1e18  # |number| in a data sheet: its square stays inside float32 (3.4e38)


_WARNED: set[str] = set()  # GlassWarning texts already given in this process


def _warn_unused_glass(source: str, notes: list[str]) -> None:
    """One GlassWarning per file (and per set of unused names) per process: names that were
    not used, so that the stated nd/vd model stands in for them. A data sheet that knows its
    glass is newer than the catalogs says `not_in_catalogs: true` and gets no warning."""
    unused = [n for n in notes if n.endswith("using the stated nd/vd")]
    if not unused:
        return
    names = ", ".join(n.split(":", 1)[0] for n in unused)
    text = (
        f"{source}: glass name(s) not used at {names}; the stated nd/vd model is used there "
        f"(see Prescription.notes; mark a glass newer than the catalogs with not_in_catalogs: "
        f"true; glass_source: catalog makes this an error)"
    )
    if text in _WARNED:
        return
    _WARNED.add(text)
    warnings.warn(text, GlassWarning, stacklevel=4)


class PrescriptionError(InputError):
    """A lens file or mapping that cannot be turned into a lens; lists every problem."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = list(problems)
        lines = [f"{source}: {p}" for p in self.problems]
        head = f"{len(self.problems)} problem(s) in lens prescription {source}:"
        super().__init__("\n".join([head, *lines]))


def load_prescription(path: str | pathlib.Path) -> Prescription:
    """Read and validate a lens data sheet: YAML (the bounded safe reader `jaxbokeh.io._yaml`:
    size, depth and alias-expansion limits; duplicate keys are errors) or a Zemax sequential
    `.zmx` file (`jaxbokeh.io._zemax`)."""
    path = pathlib.Path(path)
    source = str(path)
    if path.suffix.lower() == ".zmx":
        from jaxbokeh.io._zemax import load_zmx

        return load_zmx(path)
    try:
        doc = read_yaml(path, source)
    except YamlError as e:
        raise PrescriptionError(source, [e.problem]) from None
    duplicates = list(doc.duplicates)
    try:
        pres = parse_prescription(doc.data, source=source)
    except PrescriptionError as e:
        if duplicates:
            raise PrescriptionError(source, duplicates + e.problems) from None
        raise
    if duplicates:
        raise PrescriptionError(source, duplicates)
    return pres


def parse_prescription(data: Any, source: str = "<mapping>") -> Prescription:
    """Validate a mapping in the data-sheet format; raise one error listing every problem."""
    problems: list[str] = []
    if not isinstance(data, Mapping):
        raise PrescriptionError(source, [f"expected a mapping at the top level, got {_show(data)}"])
    for key in data:
        if key not in _TOP_KEYS | _INFO_TOP_KEYS:
            allowed = ", ".join(sorted(_TOP_KEYS))
            shown = key if isinstance(key, str) and len(key) <= 60 else show_value(key, 60)
            problems.append(f"{shown}: unknown top-level key (allowed: {allowed})")
    if "units" in data and data["units"] != "mm":
        problems.append(
            f"units: lengths must be in mm (convert the file), got {_show(data['units'])}"
        )
    object_index = _number(data, "object_index", "object_index", problems, default=1.0)
    glass_source = data.get("glass_source", "auto")
    if glass_source not in GLASS_SOURCES:
        problems.append(
            f"glass_source: expected one of {', '.join(GLASS_SOURCES)}, got {_show(glass_source)}"
        )
    catalogs = _parse_catalogs(data.get("glass_catalogs"), problems)
    solver = _parse_solver(data.get("solver"), problems)
    if object_index is not None and object_index < 1.0:
        problems.append(f"object_index: refractive index must be >= 1, got {object_index!r}")
    raw = data.get("surfaces")
    surfaces: list[SurfaceSpec] = []
    notes: list[str] = []
    if not isinstance(raw, list) or not raw:
        problems.append(f"surfaces: expected a non-empty list of surfaces, got {_show(raw)}")
    else:
        for i, item in enumerate(raw):
            spec = _parse_surface(item, f"surfaces[{i}]", problems)
            if spec is not None:
                surfaces.append(spec)
        if len(surfaces) == len(raw) and glass_source in GLASS_SOURCES:
            _resolve_glasses(surfaces, glass_source, catalogs, problems, notes)
        stops = [i for i, s in enumerate(surfaces) if s.stop]
        if len(surfaces) == len(raw):
            if not stops:
                problems.append(
                    "surfaces: no surface has 'stop: true' (the aperture stop is required)"
                )
            elif len(stops) > 1:
                problems.append(f"surfaces: more than one stop, at indices {stops}")
            if not any(math.isnan(x.nd) for x in surfaces):  # NaN: glass not resolved
                _check_crossings(surfaces, object_index or 1.0, problems, notes)
    image_distance = _number(data, "image_distance", "image_distance", problems, default=None)
    if image_distance is not None and surfaces and not problems:
        last = surfaces[-1]
        if image_distance != last.thickness:
            notes.append(
                f"image_distance {image_distance!r} replaces the last surface's thickness "
                f"{last.thickness!r} (from surfaces[{len(surfaces) - 1}] to the image plane)"
            )
            surfaces[-1] = dataclasses.replace(last, thickness=image_distance)
    parsed = isinstance(raw, list) and len(surfaces) == len(raw)
    barrel = _parse_barrel(data.get("barrel"), surfaces if parsed else [], problems)
    name = data.get("name", pathlib.Path(source).stem)
    if not isinstance(name, str | int | float) or isinstance(name, bool) or not str(name).strip():
        problems.append(f"name: expected a text name, got {_show(name)}")
    elif len(str(name)) > 200:
        problems.append(f"name: at most 200 characters, got {_show(name)}")
    if problems:
        raise PrescriptionError(source, problems)
    _warn_unused_glass(source, notes)
    meta = {k: data[k] for k in data if k in _INFO_TOP_KEYS}
    return Prescription(
        str(name), tuple(surfaces), source, float(object_index), meta, tuple(notes),
        glass_source, catalogs, solver, barrel,
    )  # fmt: skip


def _show(value: Any) -> str:
    """A value in a message: its type and its repr, cut short (`show_value`)."""
    if value is None:
        return "nothing (null/missing)"
    return f"{type(value).__name__} {show_value(value)}"


def _number(
    m: Mapping, key: str, path: str, problems: list[str], default: Any = ..., allow_none=False
):
    if key not in m:
        if default is ...:
            problems.append(f"{path}: missing required key")
            return None
        return default
    v = m[key]
    if v is None and allow_none:
        return None
    x = yaml_number(v)
    if x is None:
        problems.append(f"{path}: expected a number, got {_show(v)}")
        return None
    if not math.isfinite(x):
        problems.append(f"{path}: expected a finite number, got {show_value(v)}")
        return None
    if abs(x) > MAX_MAGNITUDE:
        problems.append(
            f"{path}: expected |value| <= {MAX_MAGNITUDE:.4g} (MAX_MAGNITUDE: beyond it float32 "
            f"traces overflow), got {show_value(v)}"
        )
        return None
    return x


def _parse_surface(item: Any, path: str, problems: list[str]) -> SurfaceSpec | None:
    if not isinstance(item, Mapping):
        problems.append(f"{path}: expected a mapping of surface keys, got {_show(item)}")
        return None
    n0 = len(problems)
    for key in item:
        if key not in _SURFACE_KEYS | _INFO_SURFACE_KEYS:
            allowed = ", ".join(sorted(_SURFACE_KEYS))
            problems.append(f"{path}.{key}: unknown surface key (allowed: {allowed})")
    radius = _number(item, "radius", f"{path}.radius", problems, allow_none=True)
    if radius == 0.0:
        problems.append(f"{path}.radius: radius 0 is not a surface (use null for flat), got 0")
    thickness = _number(item, "thickness", f"{path}.thickness", problems)
    sd = _number(item, "semi_diameter", f"{path}.semi_diameter", problems)
    if sd is not None and sd <= 0:
        problems.append(f"{path}.semi_diameter: must be > 0, got {sd!r}")
    conic = _number(item, "conic", f"{path}.conic", problems, default=0.0)
    nd, vd = _parse_material(item.get("material"), f"{path}.material", problems)
    aspheric = _parse_aspheric(item.get("aspheric"), f"{path}.aspheric", problems)
    stop = item.get("stop", False)
    if not isinstance(stop, bool):
        problems.append(f"{path}.stop: expected true or false, got {_show(stop)}")
    if len(problems) > n0:
        return None
    # 1 - (1+k) c^2 r^2 < 0, written with R = 1/c so that the exact rim (a hemisphere) passes
    if radius is not None and (1.0 + conic) * sd * sd > radius * radius:
        rmax = abs(radius) / math.sqrt(1.0 + conic)
        problems.append(
            f"{path}.semi_diameter: {sd!r} lies beyond the conic's domain "
            f"(1 - (1+k) c^2 r^2 < 0 for r > {rmax:.6g} mm with radius {radius!r}, conic {conic!r})"
        )
        return None
    label = str(item.get("id", ""))
    mat = item.get("material")
    glass = mat.get("glass") if isinstance(mat, Mapping) else None
    glass = None if glass is None else str(glass)
    fallback = bool(mat.get("fallback", False)) if isinstance(mat, Mapping) else False
    uncatalogued = isinstance(mat, Mapping) and mat.get("not_in_catalogs") is True
    return SurfaceSpec(
        radius, thickness, nd, vd, sd, conic, aspheric, stop, label, glass,
        fallback_nd_vd=fallback, not_in_catalogs=uncatalogued,
    )  # fmt: skip


def _parse_material(m: Any, path: str, problems: list[str]) -> tuple[float, float | None]:
    if m is None:
        return 1.0, None
    if not isinstance(m, Mapping):
        problems.append(f"{path}: expected null (air) or a mapping with nd and vd, got {_show(m)}")
        return 1.0, None
    for key in m:
        if key not in _MATERIAL_KEYS | _INFO_MATERIAL_KEYS:
            problems.append(
                f"{path}.{key}: unknown material key "
                f"(allowed: nd, vd, glass, fallback, not_in_catalogs)"
            )
    if "fallback" in m and not isinstance(m["fallback"], bool):
        problems.append(f"{path}.fallback: expected true or false, got {_show(m['fallback'])}")
    _check_not_in_catalogs(m, path, problems)
    if "glass" in m and not isinstance(m["glass"], str):
        problems.append(f"{path}.glass: expected a glass name, got {_show(m['glass'])}")
    if "nd" not in m:
        if m.get("glass") is not None:
            return math.nan, None  # n_d and V_d come from the catalog
        problems.append(f"{path}.nd: missing required key (give nd and vd, or a glass name)")
        return 1.0, None
    nd = _number(m, "nd", f"{path}.nd", problems)
    vd = _number(m, "vd", f"{path}.vd", problems, default=None, allow_none=True)
    if nd is not None and nd < 1.0:
        problems.append(f"{path}.nd: refractive index must be >= 1, got {nd!r}")
    if vd is not None and vd <= 0:
        problems.append(f"{path}.vd: Abbe number must be > 0, got {vd!r}")
    return (nd if nd is not None else 1.0), vd


def _check_not_in_catalogs(m: Mapping, path: str, problems: list[str]) -> None:
    """`not_in_catalogs: true`: the glass name is not in the shipped catalogs and the stated
    nd/vd are the data (README "Glass"); it needs both, and contradicts `fallback: true`."""
    if "not_in_catalogs" not in m:
        return
    flag, key = m["not_in_catalogs"], f"{path}.not_in_catalogs"
    if not isinstance(flag, bool):
        problems.append(f"{key}: expected true or false, got {_show(flag)}")
    elif flag and ("glass" not in m or "nd" not in m):
        problems.append(f"{key}: says the stated nd/vd are the data for a glass name: give both "
                        f"glass and nd, got {_show(dict(m))}")  # fmt: skip
    elif flag and m.get("fallback") is True:
        problems.append(f"{key}: contradicts fallback: true (the nd/vd cannot be both the data "
                        f"and a placeholder); give one of them")  # fmt: skip


def _parse_barrel(v: Any, surfaces: list[SurfaceSpec], problems: list[str]):
    """`barrel: [{z_mm, radius_mm}, ...]`: planar mechanical stops, z from the first vertex.

    Each stop must lie between the first vertex and the image plane (`surfaces` as loaded;
    empty when they did not parse: z is then not range-checked).
    """
    if v is None:
        return ()
    if not isinstance(v, list):
        problems.append(f"barrel: expected a list of {{z_mm, radius_mm}} stops, got {_show(v)}")
        return ()
    image_z = sum(s.thickness for s in surfaces)
    out = []
    for i, item in enumerate(v):
        path = f"barrel[{i}]"
        if not isinstance(item, Mapping):
            problems.append(f"{path}: expected a mapping {{z_mm, radius_mm}}, got {_show(item)}")
            continue
        n0 = len(problems)
        for key in item:
            if key not in _BARREL_KEYS | _INFO_BARREL_KEYS:
                problems.append(f"{path}.{key}: unknown barrel key (allowed: radius_mm, z_mm)")
        z = _number(item, "z_mm", f"{path}.z_mm", problems)
        r = _number(item, "radius_mm", f"{path}.radius_mm", problems)
        if r is not None and r <= 0:
            problems.append(f"{path}.radius_mm: must be > 0, got {r!r}")
        if z is not None and surfaces and not 0.0 <= z <= image_z:
            problems.append(
                f"{path}.z_mm: must lie between the first vertex (0) and the image plane "
                f"({image_z:.6g} mm), got {z!r}"
            )
        if len(problems) == n0:
            out.append((z, r))
    return tuple(out)


def _parse_solver(v: Any, problems: list[str]) -> tuple[str, int] | None:
    """`solver: {method: NAME, iterations: K}` (names: jaxbokeh.solvers.SOLVERS)."""
    if v is None:
        return None
    from jaxbokeh.solvers._false_position import SOLVERS  # (JAX) only for a lens naming one

    if not isinstance(v, Mapping) or set(v) - {"method", "iterations"} or "method" not in v:
        problems.append(f"solver: expected {{method: NAME, iterations: K}}, got {_show(v)}")
        return None
    method, k = v["method"], v.get("iterations", 2)
    bad = False
    if not isinstance(method, str) or method not in SOLVERS:
        problems.append(f"solver.method: unknown solver (known: {', '.join(SOLVERS)}), "
                        f"got {_show(method)}")  # fmt: skip
        bad = True
    if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= 64:
        problems.append(f"solver.iterations: expected an integer in 0..64, got {_show(k)}")
        bad = True
    return None if bad else (str(method), int(k))


def _parse_catalogs(v: Any, problems: list[str]) -> tuple[str, ...] | None:
    from jaxbokeh.io._glass_catalog import VENDORS

    if v is None:
        return None
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        problems.append(f"glass_catalogs: expected a list of catalog names, got {_show(v)}")
        return None
    bad = [x for x in v if x.upper() not in VENDORS]
    if bad:
        problems.append(f"glass_catalogs: unknown catalog(s) {bad} (known: {', '.join(VENDORS)})")
        return None
    return tuple(x.upper() for x in v)


# a catalog glass whose n_d differs this much from the stated n_d is a different glass
ND_MISMATCH = 2e-3


def _resolve_glasses(surfaces, source, catalogs, problems, notes) -> None:
    """Look named glasses up in the catalogs (see README "Glass"); fills n_d/V_d if absent.

    A name not in the listed `catalogs` is looked up in every shipped one (`find_glass`).
    `auto`: the catalog where the name resolves and agrees with a stated n_d, otherwise the
    stated n_d/V_d model, with a note; `catalog`: every named glass must resolve and agree;
    `nd_vd`: names are looked up only where no n_d is stated. Stated numbers marked
    `fallback: true` (Zemax GLAS) are placeholders, never data: the name must resolve
    (unless `nd_vd`). `not_in_catalogs: true` says the stated n_d/V_d are the data.
    """
    from jaxbokeh.glass._numpy_index import coefficient_index_numpy
    from jaxbokeh.io._glass_catalog import GlassError, find_glass, is_plain_match

    for i, s in enumerate(surfaces):
        path = f"surfaces[{i}].material.glass"
        stated = not math.isnan(s.nd)
        if s.glass is None or (source == "nd_vd" and stated):
            continue
        if s.not_in_catalogs:
            _check_not_in_catalogs_glass(s, path, source, catalogs, problems, notes)
            continue
        data = stated and not s.fallback_nd_vd  # placeholders neither win nor break ties
        try:
            g, how = find_glass(s.glass, catalogs, s.nd if data else None, s.vd if data else None)
        except GlassError as e:
            if source == "auto" and data:
                notes.append(f"{path}: {e}; using the stated nd/vd")
            elif data:
                problems.append(f"{path}: {e}, got {show_value(s.glass)}")
            elif stated:  # fallback: true
                problems.append(
                    f"{path}: {e}; the nd {s.nd!r} / vd {s.vd!r} beside it are a placeholder "
                    f"(fallback: true, as in a Zemax GLAS line), not data: give a catalog name, "
                    f"or glass_source: nd_vd to use them, got {show_value(s.glass)}"
                )
            else:
                problems.append(
                    f"{path}: {e} (and no nd/vd to fall back on), got {show_value(s.glass)}"
                )
            continue
        nd_cat = float(coefficient_index_numpy(g.coefficients, 587.5618))  # float64, no JAX
        if data and abs(nd_cat - s.nd) > ND_MISMATCH:
            msg = (
                f"{path}: {how} has n_d {nd_cat:.6f}, but the surface states nd {s.nd!r}: "
                f"a different glass"
            )
            if source == "catalog":
                problems.append(f"{msg} (qualify the name as 'VENDOR:NAME' or set glass_source: "
                                f"nd_vd), got {show_value(s.glass)}")  # fmt: skip
            else:
                notes.append(f"{msg}; using the stated nd/vd")
            continue
        if source == "nd_vd":  # no stated nd: the catalog's n_d and V_d feed the model
            surfaces[i] = dataclasses.replace(s, nd=nd_cat, vd=g.vd)
            continue
        if not is_plain_match(how):  # loose spellings, other catalogs, ties: worth a note
            notes.append(f"{path}: {how}")
        surfaces[i] = dataclasses.replace(
            s, nd=s.nd if data else nd_cat, vd=s.vd if data else g.vd,
            catalog_glass=f"{g.vendor}:{g.name}", dispersion=g.coefficients,
        )  # fmt: skip


def _check_not_in_catalogs_glass(s, path, source, catalogs, problems, notes) -> None:
    """A surface marked `not_in_catalogs: true` keeps its stated n_d/V_d; a name that does
    resolve after all is said in a note (the mark is out of date)."""
    from jaxbokeh.io._glass_catalog import GlassError, find_glass

    if source == "catalog":
        problems.append(
            f"{path}: marked not_in_catalogs (its stated nd/vd are the data), but glass_source: "
            f"catalog takes every glass from a catalog, got {show_value(s.glass)}"
        )
        return
    try:
        _, how = find_glass(s.glass, catalogs, s.nd, s.vd)
    except GlassError:
        return  # as the data sheet says
    notes.append(
        f"{path}: marked not_in_catalogs, but {how}; the stated nd/vd are used (drop "
        f"not_in_catalogs to use the catalog)"
    )


def _parse_aspheric(a: Any, path: str, problems: list[str]) -> dict[int, float]:
    if a is None:
        return {}
    if not isinstance(a, Mapping):
        problems.append(f"{path}: expected a mapping {{power: coefficient}}, got {_show(a)}")
        return {}
    out: dict[int, float] = {}
    keys: dict[int, Any] = {}  # power -> the key that gave it
    for key in a:
        text = str(key)
        name = text if len(text) <= 40 else show_value(key, 40)
        m = None if isinstance(key, bool) else re.fullmatch(r"[Aa]?(\d{1,3})", text.strip())
        power = int(m.group(1)) if m else -1
        if power < 1 or power > _MAX_POWER:
            problems.append(
                f"{path}.{name}: power must be an integer in 1..{_MAX_POWER}, got {show_value(key)}"
            )
            continue
        if power in keys:
            problems.append(
                f"{path}.{name}: power {power} given twice ({show_value(keys[power])} and "
                f"{show_value(key)} name the same coefficient); give it once"
            )
            continue
        keys[power] = key
        v = _number(a, key, f"{path}.{name}", problems)
        if v is not None:
            out[power] = v
    return out


def _marginal_heights(surfaces: list[SurfaceSpec], object_index: float) -> np.ndarray:
    """|y| of the paraxial marginal ray (object at infinity, filling the stop) per surface."""
    y, u, n = 1.0, 0.0, object_index
    ys = []
    for i, s in enumerate(surfaces):
        if i:
            y = y + surfaces[i - 1].thickness * u
        c = s.curvature + 2 * s.aspheric.get(2, 0.0)
        u = (n * u - y * (s.nd - n) * c) / s.nd
        n = s.nd
        ys.append(y)
    ys = np.abs(np.array(ys))
    stop = next((i for i, s in enumerate(surfaces) if s.stop), None)
    if stop is None or ys[stop] == 0:
        return np.zeros(len(surfaces))
    return ys * surfaces[stop].semi_diameter / ys[stop]


def _check_crossings(surfaces: list[SurfaceSpec], object_index: float, problems, notes):
    """Neighbouring surfaces must not cross inside their clear apertures.

    Crossing inside the axial beam (paraxial marginal ray filling the stop) is an error.
    Crossing only between the beam and the stated semi-diameters (data sheets often list
    one diameter for a whole group) clips both semi-diameters to the crossing radius, with
    a note: rays cannot pass there in the real lens either.
    """
    from jaxbokeh.surfaces._numpy_sag import sag_numpy

    beam = _marginal_heights(surfaces, object_index)
    for i in range(len(surfaces) - 1):
        a, b = surfaces[i], surfaces[i + 1]
        rmax = min(a.semi_diameter, b.semi_diameter)
        r = np.linspace(0.0, rmax, 1025)
        gap = a.thickness + sag_numpy(b, r) - sag_numpy(a, r)
        bad = np.nonzero(gap < -1e-9)[0]
        if not bad.size:
            continue
        rx = float(r[max(bad[0] - 1, 0)])
        worst = int(np.argmin(gap))
        if bad[0] == 0 or rx <= max(beam[i], beam[i + 1]):
            problems.append(
                f"surfaces[{i}].thickness: surfaces {i} and {i + 1} cross inside their apertures "
                f"(axial gap {gap[worst]:.6g} mm at r = {r[worst]:.6g} mm "
                f"with thickness {a.thickness!r})"
            )
            continue
        notes.append(
            f"surfaces[{i}] and surfaces[{i + 1}] meet at r = {rx:.4g} mm, inside the stated "
            f"semi-diameters ({a.semi_diameter:g}, {b.semi_diameter:g}) "
            f"but outside the axial beam: "
            f"both clipped to {rx:.4g} mm"
        )
        surfaces[i] = dataclasses.replace(a, semi_diameter=min(a.semi_diameter, rx))
        surfaces[i + 1] = dataclasses.replace(b, semi_diameter=min(b.semi_diameter, rx))


def prescription_to_mapping(p: Prescription) -> dict:
    """A validated prescription as a mapping in the YAML format (for writing files)."""
    surfaces = []
    for s in p.surfaces:
        m: dict[str, Any] = {"id": s.label} if s.label else {}
        m["radius"] = s.radius
        m["thickness"] = s.thickness
        mat = None if s.nd == 1.0 and s.vd is None and s.glass is None else {"nd": s.nd}
        if mat is not None and s.vd is not None:
            mat["vd"] = s.vd
        if mat is not None and s.glass is not None:
            mat["glass"] = s.glass
            if s.fallback_nd_vd:
                mat["fallback"] = True
            if s.not_in_catalogs:
                mat["not_in_catalogs"] = True
        m["material"] = mat
        m["semi_diameter"] = s.semi_diameter
        m["conic"] = s.conic
        m["aspheric"] = {int(k): float(v) for k, v in sorted(s.aspheric.items())}
        m["stop"] = s.stop
        surfaces.append(m)
    out: dict[str, Any] = {"name": p.name, "units": "mm"}
    if p.glass_source != "auto":
        out["glass_source"] = p.glass_source
    if p.glass_catalogs:
        out["glass_catalogs"] = list(p.glass_catalogs)
    if p.solver:
        out["solver"] = {"method": p.solver[0], "iterations": p.solver[1]}
    if p.object_index != 1.0:
        out["object_index"] = p.object_index
    out["surfaces"] = surfaces
    if p.barrel:
        out["barrel"] = [{"z_mm": z, "radius_mm": r} for z, r in p.barrel]
    if p.notes:
        out["notes"] = list(p.notes)
    return out
