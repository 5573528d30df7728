"""The blocks of a render config, one reader each (`_focus`, `_light`, `_aperture`, `_sensor`,
`_rays`, `_solver`, `_frft`, `_grinder`, `_png`, `_window`): the raw mapping's block checked
key by key into its typed dataclass (`jaxbokeh.io._render_config_schema`), every problem
recorded in the `_Check` (a key left None); a check that combines two values runs when both
are valid."""

from __future__ import annotations

import math

from jaxbokeh.grinder import PARAM_LIMITS
from jaxbokeh.io._render_config_checks import (
    _block,
    _Check,
    _choice,
    _distance,
    _gb,
    _number,
    _point,
    _resolve,
    _unknown,
    _within,
)
from jaxbokeh.io._render_config_schema import (
    _GRINDER_DEFAULTS,
    _GRINDER_PARAMS,
    _LIST_MAX,
    _SHAPE_KEYS,
    _SUB,
    ANGLE_MAX_DEG,
    APERTURE_SHAPES,
    BLADES_MAX,
    BLADES_MIN,
    DEFOCUS_MAX_MM,
    FIELD_MAX_DEG,
    FOCUS_METHODS,
    FRFT_PAD_MAX,
    FRFT_SIZE_MAX,
    GRINDER_RESOLUTION_MAX,
    GRINDER_RESOLUTION_MIN,
    LENGTH_MAX_MM,
    POSITION_MAX_MM,
    RAYS_MAX,
    RAYS_MIN,
    SENSOR_PIXELS_MAX,
    SOLVER_ITERATIONS_MAX,
    VANES_MAX,
    ApertureConfig,
    FocusConfig,
    FrftConfig,
    GrinderConfig,
    LightConfig,
    PngConfig,
    SensorConfig,
    SolverConfig,
)
from jaxbokeh.solvers import SOLVERS


def _focus(c: _Check, raw):
    f = _block(c, raw, "focus")
    if f is None:
        return None
    return FocusConfig(
        object_distance_mm=_distance(
            c, "focus.object_distance_mm", f.get("object_distance_mm", math.inf)
        ),
        defocus_mm=_within(
            c,
            "focus.defocus_mm",
            f.get("defocus_mm", 0.0),
            -DEFOCUS_MAX_MM,
            DEFOCUS_MAX_MM,
            open_lo=True,
            open_hi=True,
            unit="mm",
            limit="DEFOCUS_MAX_MM",
        ),  # fmt: skip
        method=_choice(
            c,
            "focus.method",
            f.get("method", "paraxial"),
            FOCUS_METHODS,
            "expected 'paraxial' or 'rms'",
        ),  # fmt: skip
    )


def _light(c: _Check, raw):
    li = _block(c, raw, "light")
    if li is None:
        return None
    if "position_mm" in li:
        for k in sorted((set(li) & _SUB["light"]) - {"position_mm"}):
            c.bad(f"light.{k}", li[k], "not used with light.position_mm (give one or the other)")
        pos = _point(c, "light.position_mm", li["position_mm"], 3, POSITION_MAX_MM,
                     "POSITION_MAX_MM")  # fmt: skip
        if pos is not None and pos[2] >= 0:
            pos = c.bad("light.position_mm", list(pos), "the light must be in front (z < 0)")
        return LightConfig(None, None, None, pos)
    return LightConfig(
        field_deg=_within(
            c,
            "light.field_deg",
            li.get("field_deg", 0.0),
            -FIELD_MAX_DEG,
            FIELD_MAX_DEG,
            open_lo=True,
            open_hi=True,
            unit="degrees",
            limit="FIELD_MAX_DEG",
        ),  # fmt: skip
        distance_mm=_distance(c, "light.distance_mm", li.get("distance_mm", math.inf)),
        azimuth_deg=_within(
            c,
            "light.azimuth_deg",
            li.get("azimuth_deg", 90.0),
            -ANGLE_MAX_DEG,
            ANGLE_MAX_DEG,
            unit="degrees",
        ),  # fmt: skip
        position_mm=None,
    )


def _polygon(c: _Check, a):
    blades = _within(c, "aperture.blades", a.get("blades", 6), BLADES_MIN, BLADES_MAX,
                     integer=True, limit="BLADES_MIN, BLADES_MAX")  # fmt: skip
    rotation = _within(c, "aperture.rotation_deg", a.get("rotation_deg", 0.0), -ANGLE_MAX_DEG,
                       ANGLE_MAX_DEG, unit="degrees")  # fmt: skip
    curvature = _within(c, "aperture.blade_curvature", a.get("blade_curvature", 0.0), 0.0, 1.0)
    return dict(blades=blades, rotation_deg=rotation, blade_curvature=curvature)


def _annulus(c: _Check, a, radius):
    """The annulus keys: obstruction in [0, 1), vanes 0..VANES_MAX, vane width in mm
    (narrower than the pupil's diameter where the radius is given), rotation."""
    eps = _within(c, "aperture.obstruction", a.get("obstruction", 0.0), 0.0, 1.0, open_hi=True,
                  limit="inner / outer radius")  # fmt: skip
    vanes = _within(c, "aperture.vanes", a.get("vanes", 0), 0, VANES_MAX, integer=True,
                    limit="VANES_MAX")  # fmt: skip
    width = _within(c, "aperture.vane_width_mm", a.get("vane_width_mm", 0.0), 0.0,
                    LENGTH_MAX_MM, unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    if width is not None and radius is not None and width >= 2 * radius:
        width = c.bad("aperture.vane_width_mm", width,
                      f"the vanes would cover the pupil (aperture.radius_mm {radius:g}: "
                      f"expected vane_width_mm < {2 * radius:g})")  # fmt: skip
    rotation = _within(c, "aperture.rotation_deg", a.get("rotation_deg", 0.0), -ANGLE_MAX_DEG,
                       ANGLE_MAX_DEG, unit="degrees")  # fmt: skip
    return dict(obstruction=eps, vanes=vanes, vane_width_mm=width, rotation_deg=rotation)


def _aperture(c: _Check, raw):
    a = _block(c, raw, "aperture")
    if a is None:
        return None
    shape = _choice(
        c,
        "aperture.shape",
        a.get("shape", "circle"),
        APERTURE_SHAPES,
        "expected circle, polygon or texture (or annulus: a telescope pupil)",
    )
    if shape is not None:  # keys of another shape: only when the shape is known
        for key, wants in _SHAPE_KEYS.items():
            if key in a and shape not in wants:
                c.bad(f"aperture.{key}", a[key], f"only used with shape: {' or '.join(wants)} "
                                                 f"(shape is {shape})")  # fmt: skip
    radius = a.get("radius_mm")
    if radius is not None:
        radius = _within(c, "aperture.radius_mm", radius, 0.0, LENGTH_MAX_MM, open_lo=True,
                         unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    softness = _within(c, "aperture.softness_mm", a.get("softness_mm", 0.0), 0.0,
                       LENGTH_MAX_MM, unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    keys = dict.fromkeys(k for k in _SHAPE_KEYS if k != "file")
    if shape == "polygon":
        keys |= _polygon(c, a)
    elif shape == "annulus":
        keys |= _annulus(c, a, radius)
    file = _resolve(c, "aperture.file", a.get("file")) if shape == "texture" else None
    return ApertureConfig(shape=shape, radius_mm=radius, softness_mm=softness, file=file,
                          **keys)  # fmt: skip


def _rays(c: _Check, raw, override):
    key = "rays" if override is None else "rays (--rays)"
    n = _number(c, key, raw.get("rays", 512) if override is None else override, integer=True)
    if n is not None and not RAYS_MIN <= n <= RAYS_MAX:
        grid = 7 * 4 * float(n) ** 2  # origins, directions and weights in float32
        return c.bad(key, n, f"expected an integer {RAYS_MIN} <= rays <= {RAYS_MAX} per side "
                             f"(RAYS_MIN, RAYS_MAX): {n}^2 = {float(n) ** 2:.3g} rays take "
                             f"{_gb(grid)} for the entrance grid alone in float32 "
                             f"({_gb(7 * 4 * RAYS_MAX**2)} at the limit)")  # fmt: skip
    return n


def _pixels(c: _Check, s):
    pixels = _number(c, "sensor.pixels", s.get("pixels", 512), integer=True)
    if pixels is not None and not 1 <= pixels <= SENSOR_PIXELS_MAX:
        return c.bad("sensor.pixels", pixels,
                     f"expected an integer 1 <= sensor.pixels <= {SENSOR_PIXELS_MAX} "
                     f"(SENSOR_PIXELS_MAX): a float32 image of {pixels}^2 pixels takes "
                     f"{_gb(4 * float(pixels) ** 2)}")  # fmt: skip
    return pixels


def _pitch(c: _Check, s, pixels):
    """`sensor.pitch_mm`: a pixel pitch, not with `size_mm`; pitch x pixels within the
    sensor sizes allowed."""
    pitch = s.get("pitch_mm")
    if pitch is None:
        return None
    if s.get("size_mm") is not None:
        c.bad("sensor.pitch_mm", pitch, "not used with sensor.size_mm (give one or the other)")
    pitch = _within(c, "sensor.pitch_mm", pitch, 0.0, LENGTH_MAX_MM, open_lo=True, unit="mm",
                    limit="LENGTH_MAX_MM")  # fmt: skip
    if pitch is not None and pixels is not None and pitch * pixels > LENGTH_MAX_MM:
        return c.bad("sensor.pitch_mm", pitch,
                     f"sensor.pixels {pixels} x pitch_mm {pitch:g} = {pitch * pixels:g} mm "
                     f"exceeds the sensor side {LENGTH_MAX_MM:g} mm (LENGTH_MAX_MM)")  # fmt: skip
    return pitch


def _sensor(c: _Check, raw):
    s = _block(c, raw, "sensor")
    if s is None:
        return None
    pixels = _pixels(c, s)
    size = s.get("size_mm")
    if size is not None:
        size = _within(c, "sensor.size_mm", size, 0.0, LENGTH_MAX_MM, open_lo=True,
                       unit="mm", limit="LENGTH_MAX_MM")  # fmt: skip
    centre = s.get("centre_mm")
    if centre is not None:
        centre = _point(c, "sensor.centre_mm", centre, 2, LENGTH_MAX_MM, "LENGTH_MAX_MM")
    return SensorConfig(pixels=pixels, size_mm=size, pitch_mm=_pitch(c, s, pixels),
                        centre_mm=centre)  # fmt: skip


def _solver(c: _Check, raw):
    if raw.get("solver") is None:
        return None
    s = _block(c, raw, "solver")
    if s is None:
        return None
    method = _choice(c, "solver.method", s.get("method", "false_position"), SOLVERS,
                     f"expected one of {', '.join(SOLVERS)}")  # fmt: skip
    its = _within(c, "solver.iterations", s.get("iterations", 2), 0, SOLVER_ITERATIONS_MAX,
                  integer=True, limit="SOLVER_ITERATIONS_MAX")  # fmt: skip
    return SolverConfig(method=method, iterations=its)


def _frft(c: _Check, raw, pixels):
    if raw.get("frft") is None:
        return None
    b = _block(c, raw, "frft")
    if b is None:
        return None
    alpha = b.get("alpha", "auto")
    if alpha != "auto":
        alpha = _within(c, "frft.alpha", alpha, -2.0, 2.0, open_lo=True, open_hi=True,
                        limit="or 'auto'")  # fmt: skip
    pad = _within(c, "frft.pad", b.get("pad", 2), 1, FRFT_PAD_MAX, integer=True,
                  limit="FRFT_PAD_MAX")  # fmt: skip
    if pad is not None and pixels is not None and pixels * pad > FRFT_SIZE_MAX:
        pad = c.bad("frft.pad", pad,
                    f"sensor.pixels {pixels} x pad {pad} = {pixels * pad} exceeds the FrFT "
                    f"array side {FRFT_SIZE_MAX} (FRFT_SIZE_MAX; complex64 "
                    f"{_gb(8 * float(pixels * pad) ** 2)} per array)")  # fmt: skip
    return FrftConfig(alpha=alpha, pad=pad)


def _grinder_param(c: _Check, key, value):
    """One `grinder.params` value against `PARAM_LIMITS[key]`; lists as tuples."""
    where = f"grinder.params.{key}"
    lim = PARAM_LIMITS[key]
    if lim.kind == "image":  # read by `load_scene` (`jaxbokeh.io.load_dust_image`)
        return None if value is None else _resolve(c, where, value)
    kw = dict(integer=lim.kind in ("int", "ints"), open_lo=lim.open_low, unit=lim.unit)
    if lim.kind == "ints" or (lim.kind == "floats" and isinstance(value, list)):
        fewest = 0 if _GRINDER_DEFAULTS.get(key) == () else 1  # empty by default: [] is none
        if not isinstance(value, list) or not fewest <= len(value) <= _LIST_MAX:
            return c.bad(where, value, f"expected a list of {fewest} to {_LIST_MAX} numbers")
        items = [_within(c, f"{where}[{i}]", v, lim.low, lim.high, **kw)
                 for i, v in enumerate(value)]  # fmt: skip
        return None if None in items else tuple(items)
    return _within(c, where, value, lim.low, lim.high, **kw)


def _same_lengths(c: _Check, out, keys) -> None:
    """Vectors that go together (the zonal rings' radii, amplitudes and widths): one length."""
    given = {k: out[k] for k in sorted(keys) if isinstance(out.get(k), tuple)}
    if len({len(v) for v in given.values()}) > 1:
        lengths = ", ".join(f"{k} {len(v)}" for k, v in given.items())
        first = next(iter(given))
        c.bad(f"grinder.params.{first}", list(given[first]),
              f"expected {', '.join(given)} of one length, got {lengths}")  # fmt: skip


def _grinder_params(c: _Check, params):
    if params is None:
        return {}
    if not isinstance(params, dict):
        return c.bad("grinder.params", params, "expected a mapping")
    out = {}
    for key, value in params.items():
        if key not in _GRINDER_PARAMS:
            _unknown(c, "grinder.params.", key, value, _GRINDER_PARAMS,
                     "jaxbokeh.grinder.GrinderParams")  # fmt: skip
            continue
        out[key] = _grinder_param(c, key, value)
    _same_lengths(c, out, [k for k in _GRINDER_PARAMS if k.startswith("zone_")])
    harmonics = out.get("jitter_harmonics", _GRINDER_DEFAULTS["jitter_harmonics"])
    spectrum = out.get("jitter_spectrum")
    weights = spectrum if isinstance(spectrum, tuple) else (spectrum,)
    if spectrum is not None and harmonics is not None and len(weights) != len(harmonics):
        c.bad("grinder.params.jitter_spectrum", list(weights),
              f"expected one weight per jitter harmonic {list(harmonics)}")  # fmt: skip
    return out


def _surfaces(c: _Check, surfaces):
    if surfaces == "aspheric":
        return surfaces
    if not isinstance(surfaces, list) or not 1 <= len(surfaces) <= _LIST_MAX:
        why = f"expected 'aspheric' or a list of 1 to {_LIST_MAX} surface indices"
        return c.bad("grinder.surfaces", surfaces, why)
    items = [_within(c, f"grinder.surfaces[{i}]", v, 0, 10_000, integer=True)
             for i, v in enumerate(surfaces)]  # fmt: skip
    return None if None in items else tuple(items)


def _grinder(c: _Check, raw):
    if raw.get("grinder") is None:
        return None
    b = _block(c, raw, "grinder")
    if b is None:
        return None
    res = b.get("resolution", 1024)
    if res is not None:
        res = _within(c, "grinder.resolution", res, GRINDER_RESOLUTION_MIN,
                      GRINDER_RESOLUTION_MAX, integer=True,
                      limit="GRINDER_RESOLUTION_MIN, GRINDER_RESOLUTION_MAX; null: "
                      "analytic")  # fmt: skip
    return GrinderConfig(
        surfaces=_surfaces(c, b.get("surfaces", "aspheric")),
        resolution=res,
        seed=_within(c, "grinder.seed", b.get("seed", 0), 0, 2**32 - 1, integer=True),
        params=_grinder_params(c, b.get("params")),
    )


def _png(c: _Check, raw):
    png = _block(c, raw, "png")
    if png is None:
        return None
    exposure = png.get("exposure")
    if exposure is not None:
        exposure = _number(c, "png.exposure", exposure, positive=True)
    percentile = _within(c, "png.percentile", png.get("percentile", 99.9), 0.0, 100.0,
                         open_lo=True)  # fmt: skip
    return PngConfig(exposure=exposure, percentile=percentile)


def _window(c: _Check, raw):
    """`entrance_window_mm: [x0, x1, y0, y1]` on the entrance plane (None: probed)."""
    value = raw.get("entrance_window_mm")
    if value is None:
        return None
    key = "entrance_window_mm"
    w = _point(c, key, value, 4, LENGTH_MAX_MM, "LENGTH_MAX_MM", ("x0", "x1", "y0", "y1"))
    if w is not None and not (w[0] < w[1] and w[2] < w[3]):
        return c.bad(key, value, "expected x0 < x1 and y0 < y1")
    return w
