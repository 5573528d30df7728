"""Render configs: every value is checked against its range before anything is built (each
problem one line, `file: key: value: why`, with the limit and the shortened value, and every
problem of a file in one error), the YAML is read with the bounded reader, the grinder's keys
are GrinderParams' keywords, `config_mapping` + `write_render_config` read back to the same
config, and the documented `solver:` block renders."""

from __future__ import annotations

import dataclasses
import inspect
import math
import pathlib

import numpy as np
import pytest

from jaxbokeh.io import _render_config as rc
from jaxbokeh.io._render_config import RenderConfigError, load_render_config

ROOT = pathlib.Path(__file__).resolve().parent.parent
RF50 = ROOT / "configs" / "lenses" / "canon_rf50_f1.2L_US20190265441_ex2.yaml"
COMPACT = ROOT / "configs" / "lenses" / "us8427765_ex1_compact_f2.1.yaml"


def _write(tmp_path, text, name="r.yaml"):
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def _error(path, **kw) -> str:
    with pytest.raises(RenderConfigError) as e:
        load_render_config(path, **kw)
    msg = str(e.value)
    assert "\n" not in msg and len(msg) < 700, msg
    assert msg.startswith(f"{path}: "), msg
    return msg


# (extra YAML after `lens:`, key, shown value, a fragment of why)
BAD = [
    ("rays: 100000", "rays", "100000", "RAYS_MAX"),
    ("rays: 4", "rays", "4", "8 <= rays <= 4096"),
    ("rays: 64.0", "rays", "64.0", "expected an integer"),
    ("rays: true", "rays", "True", "expected a number"),
    ("sensor: {pixels: 100000}", "sensor.pixels", "100000", "SENSOR_PIXELS_MAX"),
    ("sensor: {pixels: 0}", "sensor.pixels", "0", "1 <= sensor.pixels <= 8192"),
    ("sensor: {size_mm: 0}", "sensor.size_mm", "0", "0 < sensor.size_mm"),
    ("sensor: {centre_mm: [.inf, 0]}", "sensor.centre_mm[0]", "inf", "finite"),
    ("sensor: {centre_mm: [1, 2, 3]}", "sensor.centre_mm", "[1, 2, 3]", "[x, y]"),
    ("aperture: {shape: polygon, blades: 1000000}", "aperture.blades", "1000000", "<= 64"),
    ("aperture: {shape: polygon, blades: 2}", "aperture.blades", "2", "3 <= aperture.blades"),
    ("aperture: {shape: polygon, blades: 6.5}", "aperture.blades", "6.5", "an integer"),
    ("aperture: {shape: polygon, blade_curvature: 1.5}", "aperture.blade_curvature", "1.5", "<= 1"),
    (
        "aperture: {shape: polygon, rotation_deg: 1e9}",
        "aperture.rotation_deg",
        "1000000000.0",
        "<= 360",
    ),
    ("aperture: {shape: circle, blades: 6}", "aperture.blades", "6", "only used with shape"),
    ("aperture: {softness_mm: -1}", "aperture.softness_mm", "-1", "0 <= aperture.softness_mm"),
    ("aperture: {radius_mm: 0}", "aperture.radius_mm", "0", "0 < aperture.radius_mm"),
    ("aperture: {radius_mm: .nan}", "aperture.radius_mm", "nan", "finite"),
    ("aperture: {radius_mm: .inf}", "aperture.radius_mm", "inf", "finite"),
    ("aperture: {shape: star}", "aperture.shape", "'star'", "circle, polygon or texture"),
    ("aperture: 0", "aperture", "0", "expected a mapping"),
    ("frft: {pad: 1000}", "frft.pad", "1000", "FRFT_PAD_MAX"),
    ("frft: {pad: 0}", "frft.pad", "0", "1 <= frft.pad"),
    ("sensor: {pixels: 4096}\nfrft: {pad: 4}", "frft.pad", "4", "FRFT_SIZE_MAX"),
    ("frft: {alpha: 2.5}", "frft.alpha", "2.5", "-2 < frft.alpha < 2"),
    ("grinder: {resolution: 100000}", "grinder.resolution", "100000", "GRINDER_RESOLUTION_MAX"),
    ("grinder: {resolution: 8}", "grinder.resolution", "8", "16 <= grinder.resolution"),
    ("grinder: {seed: -1}", "grinder.seed", "-1", "0 <= grinder.seed"),
    ("grinder: {surfaces: [-1]}", "grinder.surfaces[0]", "-1", "0 <= grinder.surfaces[0]"),
    ("grinder: {surfaces: all}", "grinder.surfaces", "'all'", "'aspheric' or a list"),
    ("grinder: {params: {rings: 1000000000}}", "grinder.params.rings", "1000000000", "<= 2000"),
    ("grinder: {params: {rings: 2.5}}", "grinder.params.rings", "2.5", "an integer"),
    ("grinder: {params: {rings: 0}}", "grinder.params.rings", "0", "1 <= grinder.params.rings"),
    (
        "grinder: {params: {ring_amplitude: -1e9}}",
        "grinder.params.ring_amplitude",
        "-1000000000.0",
        "0 <= grinder.params.ring_amplitude <= 1000 nm",
    ),
    (
        "grinder: {params: {noise_level: -1}}",
        "grinder.params.noise_level",
        "-1",
        "0 <= grinder.params.noise_level",
    ),
    ("grinder: {params: {dust_height: 5000}}", "grinder.params.dust_height", "5000", "<= 1000 nm"),
    ("grinder: {params: {dust_density: -1}}", "grinder.params.dust_density", "-1", "1/mm^2"),
    ("grinder: {params: {dust_density: 100}}", "grinder.params.dust_density", "100", "<= 10"),
    ("grinder: {params: {fungus_density: -1}}", "grinder.params.fungus_density", "-1", "0 <="),
    ("grinder: {params: {dust_opacity: 5}}", "grinder.params.dust_opacity", "5", "<= 1"),
    ("grinder: {params: {dust_size: -1}}", "grinder.params.dust_size", "-1", "<= 10 mm"),
    (
        "grinder: {params: {jitter_coherence: 1.5}}",
        "grinder.params.jitter_coherence",
        "1.5",
        "<= 1",
    ),
    (
        "grinder: {params: {ring_width: 0}}",
        "grinder.params.ring_width",
        "0",
        "0 < grinder.params.ring_width",
    ),
    (
        "grinder: {params: {ring_profile: [1, .nan]}}",
        "grinder.params.ring_profile[1]",
        "nan",
        "finite",
    ),
    (
        "grinder: {params: {jitter_harmonics: [1, 2.5]}}",
        "grinder.params.jitter_harmonics[1]",
        "2.5",
        "an integer",
    ),
    ("grinder: {params: {jitter_harmonics: 3}}", "grinder.params.jitter_harmonics", "3", "a list"),
    (
        "grinder: {params: {jitter_spectrum: [1, 0.5]}}",
        "grinder.params.jitter_spectrum",
        "[1.0, 0.5]",
        "one weight per jitter harmonic",
    ),
    ("grinder: {params: {dust_max: 100000}}", "grinder.params.dust_max", "100000", "<= 1024"),
    ("grinder: {params: {filaments: 1000}}", "grinder.params.filaments", "1000", "<= 64"),
    ("grinder: {params: {noise_cells: 0}}", "grinder.params.noise_cells", "0", "1 <="),
    ("grinder: {params: {ring_colour: 1}}", "grinder.params.ring_colour", "1", "unknown key"),
    ("focus: {defocus_mm: 1e30}", "focus.defocus_mm", "1e+30", "DEFOCUS_MAX_MM"),
    ("focus: {defocus_mm: .nan}", "focus.defocus_mm", "nan", "finite"),
    ("focus: {object_distance_mm: -5}", "focus.object_distance_mm", "-5", "positive"),
    ("focus: {object_distance_mm: 1e30}", "focus.object_distance_mm", "1e+30", "DISTANCE_MAX_MM"),
    ("focus: {method: sharp}", "focus.method", "'sharp'", "'paraxial' or 'rms'"),
    ("light: {field_deg: 180}", "light.field_deg", "180", "-89 < light.field_deg < 89"),
    ("light: {field_deg: .nan}", "light.field_deg", "nan", "finite"),
    ("light: {azimuth_deg: 1e9}", "light.azimuth_deg", "1000000000.0", "<= 360"),
    ("light: {distance_mm: -.inf}", "light.distance_mm", "-inf", "finite"),
    ("light: {position_mm: [0, 0, -1e300]}", "light.position_mm[2]", "-1e+300", "POSITION_MAX_MM"),
    ("light: {position_mm: [.nan, 0, -10]}", "light.position_mm[0]", "nan", "finite"),
    ("light: {position_mm: [0, 0, 10]}", "light.position_mm", "[0.0, 0.0, 10.0]", "z < 0"),
    ("light: {position_mm: [0, 0, -10], field_deg: 3}", "light.field_deg", "3", "not used"),
    ("wavelength_nm: 0", "wavelength_nm", "0", "300 <= wavelength_nm <= 2500 nm"),
    ("wavelength_nm: .nan", "wavelength_nm", "nan", "finite"),
    ("wavelength_nm: -500", "wavelength_nm", "-500", "WAVELENGTH_MIN_NM"),
    ("wavelength_nm: 1e6", "wavelength_nm", "1000000.0", "<= 2500"),
    ("png: {percentile: 150}", "png.percentile", "150", "0 < png.percentile <= 100"),
    ("png: {percentile: 0}", "png.percentile", "0", "0 < png.percentile"),
    ("png: {exposure: 0}", "png.exposure", "0", "positive"),
    ("png: {exposure: .inf}", "png.exposure", "inf", "finite"),
    ("solver: {method: magic}", "solver.method", "'magic'", "false_position"),
    ("solver: {method: illinois, iterations: 1000}", "solver.iterations", "1000", "<= 64"),
    ("solver: {method: illinois, iterations: -1}", "solver.iterations", "-1", "0 <="),
    ("solver: {method: illinois, steps: 3}", "solver.steps", "3", "unknown key"),
    ("name: ../../escape", "name", "'../../escape'", "outputs stay in --out"),
    ("name: /tmp/abs", "name", "'/tmp/abs'", "plain file stem"),
    ("name: 'a\\b'", "name", "'a\\\\b'", "plain file stem"),
    ("name: '..'", "name", "'..'", "non-empty file name"),
    ("name: ''", "name", "''", "non-empty file name"),
    ('name: "a\\0b"', "name", "'a\\x00b'", "control characters"),
    ("name: 'C:x'", "name", "'C:x'", "drive"),
    ("name: [a]", "name", "['a']", "file name"),
    ("name: " + "x" * 300, "name", "'xxxxx", "NAME_MAX_CHARS"),
    ("colour: red", "colour", "'red'", "unknown key"),
    ("1: red", "1", "'red'", "unknown key"),
]


@pytest.mark.parametrize(("extra", "key", "value", "why"), BAD, ids=[b[0][:40] for b in BAD])
def test_bad_value_names_file_key_value_and_limit(tmp_path, extra, key, value, why):
    path = _write(tmp_path, f"lens: {RF50}\n{extra}\n")
    msg = _error(path)
    assert msg.startswith(f"{path}: {key}: {value}"), msg
    assert why in msg, msg


def test_long_values_are_shortened(tmp_path):
    msg = _error(_write(tmp_path, f"lens: {RF50}\nname: {'x' * 5000}\n"))
    assert "(5002 characters)" in msg and "x" * 100 not in msg
    msg = _error(_write(tmp_path, f"lens: {RF50}\naperture: {{shape: {'y' * 5000}}}\n"))
    assert "y" * 100 not in msg


def test_rays_override_is_checked_and_named(tmp_path):
    path = _write(tmp_path, f"lens: {RF50}\n")
    msg = _error(path, rays=100000)
    assert msg.startswith(f"{path}: rays (--rays): 100000: expected an integer 8 <= rays")
    assert "1e+10 rays take 280 GB" in msg  # 7 float32 values per ray in the entrance grid
    assert load_render_config(path, rays=16).rays == 16


def test_limits_are_module_constants():
    assert (rc.RAYS_MIN, rc.RAYS_MAX, rc.SENSOR_PIXELS_MAX) == (8, 4096, 8192)
    assert rc.RENDER_LIMITS["frft.pad"] == (1, rc.FRFT_PAD_MAX)
    assert rc.GRINDER_LIMITS["dust_opacity"][:2] == (0.0, 1.0)


def test_grinder_keys_are_grinder_params_keywords():
    """The config's grinder.params keys are GrinderParams' keywords (but seed and key), and
    each has exactly one limit declared next to the class: a keyword added to GrinderParams
    without a limit, or a limit left for a removed keyword, fails here."""
    from jaxbokeh.grinder import PARAM_LIMITS, GrinderParams

    keywords = set(inspect.signature(GrinderParams.__init__).parameters) - {"self", "seed", "key"}
    assert keywords == set(PARAM_LIMITS) == rc._GRINDER_PARAMS
    assert rc.GRINDER_LIMITS is PARAM_LIMITS


def _at(limit, bound):
    value = int(bound) if limit.kind in ("int", "ints") else float(bound)
    return [value] if limit.kind in ("ints", "floats") else value


@pytest.mark.parametrize("end", ["low", "high"])
def test_grinder_limits_are_accepted_by_grinder_params(tmp_path, end):
    """Every grinder.params value at the end of its range reads from a config and builds a
    GrinderParams (the limits are no wider than what the class accepts); the defaults of
    GrinderParams lie inside the limits."""
    from jaxbokeh.grinder import PARAM_LIMITS, GrinderParams

    numeric = {k: lim for k, lim in PARAM_LIMITS.items() if lim.kind != "image"}
    for key, lim in numeric.items():
        bound = getattr(lim, end)
        if end == "low" and lim.open_low:
            bound = lim.low + 1e-3
        params = {key: _at(lim, bound)}
        if key == "jitter_harmonics":
            params["jitter_spectrum"] = [1.0]
        if key == "jitter_spectrum":  # one weight per default harmonic
            params[key] = params[key] * len(rc._GRINDER_DEFAULTS["jitter_harmonics"])
        zones = ("zone_radii", "zone_amplitudes", "zone_widths")
        if key in zones:  # the zonal rings come as vectors of one length
            for z in zones:
                if z != key:  # the others at their low ends, as vectors of the same length
                    lz = PARAM_LIMITS[z]
                    params[z] = _at(lz, lz.low + 1e-3 if lz.open_low else lz.low) * len(params[key])
        text = f"lens: {RF50}\ngrinder: {{params: {params}}}\n".replace("'", "")
        read = load_render_config(_write(tmp_path, text)).grinder.params
        assert read[key] == (tuple(params[key]) if isinstance(params[key], list) else params[key])
        GrinderParams(**read)
    defaults = rc._GRINDER_DEFAULTS
    for key, lim in numeric.items():
        for v in np.atleast_1d(defaults[key]):
            assert (lim.low < v if lim.open_low else lim.low <= v) and v <= lim.high, key


def test_every_problem_is_collected(tmp_path):
    """Five bad values in five blocks: one error listing all five, one per line, each
    naming the file, the key and the value (the first problem first)."""
    text = (f"lens: {RF50}\nrays: 4\nsensor: {{pixels: 0, pitch_mm: -1}}\n"
            "focus: {method: sharp}\ngrinder: {params: {rings: 0, ringz: 3}}\ncolour: red\n")
    path = _write(tmp_path, text)
    with pytest.raises(RenderConfigError) as e:
        load_render_config(path)
    problems = e.value.problems
    keys = [p.removeprefix(f"{path}: ").split(":")[0] for p in problems]
    assert sorted(keys) == sorted(["colour", "rays", "sensor.pixels", "sensor.pitch_mm",
                                   "focus.method", "grinder.params.rings",
                                   "grinder.params.ringz"])  # fmt: skip
    assert str(e.value).splitlines() == list(problems)
    assert all(p.startswith(f"{path}: ") for p in problems)
    assert f"{path}: rays: 4: expected an integer 8 <= rays" in str(e.value)
    assert "grinder.params.ringz: 3: unknown key (did you mean rings?)" in str(e.value)


@pytest.mark.parametrize(("extra", "key"), [
    ("sensor: {pixels: 0}\nfrft: {pad: 4}", "sensor.pixels"),  # no pad x pixels check
    ("sensor: {pixels: 4096}\nfrft: {pad: 100}", "frft.pad"),  # the range, not the product
    ("sensor: {pixels: 1e9, pitch_mm: 1}", "sensor.pixels"),
    ("light: {position_mm: [0, .nan, 5]}", "light.position_mm[1]"),  # no z < 0 check
    ("entrance_window_mm: [2, 1, .nan, 0]", "entrance_window_mm[2]"),  # no order check
    ("aperture: {shape: star, blades: 3}", "aperture.shape"),  # no "only with polygon"
    ("grinder: {params: {jitter_harmonics: [0], jitter_spectrum: [1, 2]}}",
     "grinder.params.jitter_harmonics[0]"),
    ("sensor: 3\nfrft: {pad: 8}", "sensor"),
])  # fmt: skip
def test_checks_on_two_values_wait_for_both(tmp_path, extra, key):
    path = _write(tmp_path, f"lens: {RF50}\n{extra}\n")
    with pytest.raises(RenderConfigError) as e:
        load_render_config(path)
    assert len(e.value.problems) == 1, e.value.problems
    assert e.value.problems[0].startswith(f"{path}: {key}: "), e.value.problems


def test_many_problems_are_shown_short(tmp_path):
    keys = "".join(f"k{i}: {i}\n" for i in range(300))
    with pytest.raises(RenderConfigError) as e:
        load_render_config(_write(tmp_path, f"lens: {RF50}\n{keys}"))
    assert len(e.value.problems) == 300
    lines = str(e.value).splitlines()
    assert len(lines) == rc.MAX_PROBLEMS_SHOWN + 1 and lines[-1] == "(250 more problems not shown)"
    again = RenderConfigError(str(RenderConfigError(e.value.problems[:3])))
    assert again.problems == e.value.problems[:3]


def test_limits_themselves_are_accepted(tmp_path):
    text = (
        f"lens: {RF50}\nname: {'n' * rc.NAME_MAX_CHARS}\nrays: {rc.RAYS_MAX}\n"
        f"wavelength_nm: {rc.WAVELENGTH_MIN_NM}\n"
        f"sensor: {{pixels: {rc.FRFT_SIZE_MAX // rc.FRFT_PAD_MAX}}}\n"
        f"frft: {{pad: {rc.FRFT_PAD_MAX}, alpha: auto}}\n"
        "aperture: {shape: polygon, blades: 64, blade_curvature: 1, softness_mm: 0}\n"
        "focus: {defocus_mm: 999.9}\npng: {percentile: 100, exposure: 2.5}\n"
        "solver: {method: illinois, iterations: 64}\n"
        "grinder: {resolution: 4096, seed: 4294967295, surfaces: [0, 3],\n"
        "  params: {rings: 2000, ring_amplitude: 1000, dust_opacity: 1, dust_density: 1e-3,\n"
        "           jitter_harmonics: [1, 2], jitter_spectrum: [1, 0.5], ring_profile: 1}}\n"
    )
    cfg = load_render_config(_write(tmp_path, text))
    assert cfg.rays == 4096 and cfg.frft == rc.FrftConfig(alpha="auto", pad=8)
    assert cfg.solver == rc.SolverConfig(method="illinois", iterations=64)
    assert cfg.grinder.params["dust_density"] == 1e-3  # YAML 1.2 float (no dot)
    assert cfg.grinder.params["ring_profile"] == 1.0 and cfg.grinder.seed == 2**32 - 1
    assert cfg.grinder.params["jitter_harmonics"] == (1, 2) and cfg.grinder.surfaces == (0, 3)


def test_typed_blocks_and_their_defaults(tmp_path):
    """A config with only `lens:` reads to typed blocks holding the documented defaults;
    keys that do not apply (polygon keys of a circle, the field of a positioned light) are
    None."""
    cfg = load_render_config(_write(tmp_path, f"lens: {RF50}\n"))
    assert cfg.name == "r" and cfg.lens == RF50.resolve() and cfg.wavelength_nm == 587.5618
    assert cfg.focus == rc.FocusConfig(object_distance_mm=math.inf, defocus_mm=0.0,
                                       method="paraxial")  # fmt: skip
    assert cfg.light == rc.LightConfig(0.0, math.inf, 90.0, None)
    assert cfg.aperture == rc.ApertureConfig("circle", None, 0.0, None, None, None, None)
    assert cfg.sensor == rc.SensorConfig(pixels=512, size_mm=None, pitch_mm=None, centre_mm=None)
    assert cfg.png == rc.PngConfig(exposure=None, percentile=99.9)
    assert (cfg.rays, cfg.solver, cfg.frft, cfg.grinder, cfg.window_mm) == (512, None, None,
                                                                            None, None)
    text = (f"lens: {RF50}\nlight: {{position_mm: [1, 2, -300]}}\n"
            "aperture: {shape: polygon}\nsensor: {pixels: 64, pitch_mm: 0.004, "
            "centre_mm: [0.5, -1]}\nentrance_window_mm: [-20, 20.5, -1e-3, 3]\n"
            "grinder: {}\n")  # fmt: skip
    cfg = load_render_config(_write(tmp_path, text))
    assert cfg.light == rc.LightConfig(None, None, None, (1.0, 2.0, -300.0))
    assert cfg.aperture == rc.ApertureConfig("polygon", None, 0.0, 6, 0.0, 0.0, None)
    assert cfg.sensor == rc.SensorConfig(64, None, 0.004, (0.5, -1.0))
    assert cfg.window_mm == (-20.0, 20.5, -1e-3, 3.0)
    assert all(type(v) is float for v in cfg.window_mm + cfg.light.position_mm)
    assert cfg.grinder == rc.GrinderConfig("aspheric", 1024, 0, {})


WINDOW_AND_PITCH = [
    ("entrance_window_mm: [0, 1, 2]", "entrance_window_mm", "[0, 1, 2]", "[x0, x1, y0, y1]"),
    ("entrance_window_mm: 3", "entrance_window_mm", "3", "[x0, x1, y0, y1]"),
    ("entrance_window_mm: [1, 0, 0, 1]", "entrance_window_mm", "[1, 0, 0, 1]", "x0 < x1"),
    ("entrance_window_mm: [0, 1, 1, 1]", "entrance_window_mm", "[0, 1, 1, 1]", "y0 < y1"),
    ("entrance_window_mm: [0, .inf, 0, 1]", "entrance_window_mm[1]", "inf", "finite"),
    ("entrance_window_mm: [0, 1, 0, 1e4]", "entrance_window_mm[3]", "10000", "LENGTH_MAX_MM"),
    ("entrance_window_mm: [0, a, 0, 1]", "entrance_window_mm[1]", "'a'", "a number"),
    ("sensor: {pitch_mm: 0}", "sensor.pitch_mm", "0", "0 < sensor.pitch_mm"),
    ("sensor: {pitch_mm: .nan}", "sensor.pitch_mm", "nan", "finite"),
    ("sensor: {pitch_mm: 0.01, size_mm: 5}", "sensor.pitch_mm", "0.01", "one or the other"),
    ("sensor: {pitch_mm: 3, pixels: 512}", "sensor.pitch_mm", "3", "1536 mm exceeds"),
]


@pytest.mark.parametrize(("extra", "key", "value", "why"), WINDOW_AND_PITCH,
                         ids=[b[0][:40] for b in WINDOW_AND_PITCH])  # fmt: skip
def test_bad_window_and_pitch(tmp_path, extra, key, value, why):
    path = _write(tmp_path, f"lens: {RF50}\n{extra}\n")
    msg = _error(path)
    assert msg.startswith(f"{path}: {key}: {value}"), msg
    assert why in msg, msg


def test_yaml_reader_limits_and_duplicates(tmp_path):
    lens = f"lens: {RF50}\n"
    msg = _error(_write(tmp_path, lens + "rays: 16\nrays: 32\n"))
    assert "rays: duplicate key: '16' (line 2) and '32' (line 3); give it once" in msg
    msg = _error(_write(tmp_path, lens + "sensor: {pixels: 32, pixels: 64}\n"))
    assert "sensor.pixels: duplicate key" in msg
    bomb = lens + 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for i in range(1, 9):  # 10^9 strings once expanded
        bomb += f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n"
    msg = _error(_write(tmp_path, bomb + "name: *a8\n"))
    assert "more than 100000 values with aliases expanded (MAX_YAML_NODES" in msg
    msg = _error(_write(tmp_path, lens + "name: " + "[" * 20000 + "]" * 20000 + "\n"))
    assert "nested deeper than 64 levels (MAX_YAML_DEPTH)" in msg
    msg = _error(_write(tmp_path, lens + "sensor: {pixels: 32\n"))
    assert "not valid YAML at line 3, column 1: expected ',' or '}'" in msg
    msg = _error(_write(tmp_path, lens.encode() + b"name: caf\xe9\n"))
    assert msg.endswith(f"not UTF-8 text (byte {len(lens) + 9}): invalid continuation byte")
    big = _write(tmp_path, lens + "#" * (4 * 1024 * 1024) + "\n")
    assert "larger than 4194304 bytes (MAX_YAML_BYTES)" in _error(big)
    assert "cannot read file" in _error(tmp_path / "none.yaml")


def test_lens_and_file_paths(tmp_path):
    msg = _error(_write(tmp_path, "lens: nowhere.yaml\n"))
    assert ": lens: 'nowhere.yaml': file not found" in msg
    msg = _error(_write(tmp_path, f"lens: {tmp_path}\n"))
    assert ": lens: " in msg and "not a file" in msg
    msg = _error(_write(tmp_path, "rays: 16\n"))
    assert msg.endswith(": lens: None: missing: the lens file to render")


def test_a_solver_block_renders(tmp_path):
    """The documented `solver: {method: false_position, iterations: 2}` block (it crashed with
    `make_solver() got an unexpected keyword argument 'method'`): it is the solver used, and
    it renders the texture the default solver does (tiny: 16^2 rays, 32^2 pixels)."""
    import jaxbokeh
    from jaxbokeh.solvers import FalsePosition

    base = (
        f"lens: {COMPACT}\nrays: 16\nsensor: {{pixels: 32}}\nfocus: {{object_distance_mm: 1e3}}\n"
    )
    block = "solver: {method: false_position, iterations: 2}\n"
    scene = jaxbokeh.load_scene(_write(tmp_path, base + block))
    assert scene.solver == FalsePosition(2)
    image, _ = jaxbokeh.render_scene(scene)
    plain, _ = jaxbokeh.render_scene(jaxbokeh.load_scene(_write(tmp_path, base, "p.yaml")))
    image, plain = np.asarray(image), np.asarray(plain)
    assert np.isfinite(image).all() and image.sum() > 0
    np.testing.assert_allclose(image.sum(), plain.sum(), rtol=1e-4)


# ---------------------------------------------------------------------------------------
# writing: config_mapping and write_render_config read back to the same RenderConfig
# ---------------------------------------------------------------------------------------


def _round_trip(cfg, path):
    written = rc.write_render_config(rc.config_mapping(cfg), path)
    assert written == path
    back = load_render_config(path)
    assert dataclasses.replace(back, path=cfg.path) == cfg
    return path.read_text()


SHIPPED = sorted(p.name for p in (ROOT / "configs" / "bokeh").glob("*.yaml"))


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_configs_round_trip(tmp_path, name):
    cfg = load_render_config(ROOT / "configs" / "bokeh" / name)
    text = _round_trip(cfg, tmp_path / name)
    (line,) = [t for t in text.splitlines() if t.startswith("lens: ")]
    written = pathlib.Path(line.removeprefix("lens: "))  # relative or absolute: the same file
    assert (tmp_path / written).resolve() == cfg.lens.resolve()


def _every_key(tmp_path):
    """Two configs that together use every key (a polygon, a field angle and a pixel pitch;
    a texture, a positioned light and a sensor size), with their files beside them."""
    import shutil

    from jaxbokeh.grinder import PARAM_LIMITS

    (tmp_path / "lenses").mkdir()
    shutil.copy(RF50, tmp_path / "lenses" / "rf50.yaml")
    shutil.copy(ROOT / "configs" / "bokeh" / "dust" / "specks.png", tmp_path / "specks.png")
    params = {k: _at(lim, lim.high) for k, lim in PARAM_LIMITS.items() if lim.kind != "image"}
    params |= {"jitter_harmonics": [1, 2, 7], "jitter_spectrum": [1.0, 1 / 3, 0.1 + 0.2],
               "ring_width": 0.35, "dust_image": "specks.png"}  # fmt: skip
    common = {
        "lens": "lenses/rf50.yaml", "wavelength_nm": 550.123456789012,
        "focus": {"object_distance_mm": 2000.0 / 3, "defocus_mm": -1e-7, "method": "rms"},
        "rays": 64, "solver": {"method": "illinois", "iterations": 5},
        "png": {"exposure": 2.5e-300, "percentile": 99.99},
        "frft": {"alpha": -0.7, "pad": 3},
        "grinder": {"surfaces": [0, 3], "resolution": None, "seed": 7, "params": params},
        "entrance_window_mm": [-1 / 3, 2.0, -1e-9, 12.75],
    }  # fmt: skip
    a = {**common, "name": "polygon",
         "light": {"field_deg": 12.5, "distance_mm": float("inf"), "azimuth_deg": -30.0},
         "aperture": {"shape": "polygon", "radius_mm": 7.1, "softness_mm": 0.01, "blades": 9,
                      "rotation_deg": 17.0, "blade_curvature": 0.25},
         "sensor": {"pixels": 96, "pitch_mm": 0.0041, "centre_mm": [0.5, -0.25]}}  # fmt: skip
    b = {**common, "name": "texture", "frft": {"alpha": "auto", "pad": 1},
         "light": {"position_mm": [1.0, -2.0, -5000.0]},
         "aperture": {"shape": "texture", "file": "specks.png"},
         "sensor": {"pixels": 64, "size_mm": 1.5}}  # fmt: skip
    return a, b


def test_every_key_round_trips(tmp_path):
    """Configs using every key read back equal after config_mapping + write_render_config,
    with every float the same float64, .inf as .inf, and the lens and image paths written
    relative to the config's directory."""
    import yaml

    for mapping in _every_key(tmp_path):
        cfg = load_render_config(rc.write_render_config(mapping, tmp_path / "first.yaml"))
        assert set(rc.config_mapping(cfg)) == rc.RENDER_KEYS
        text = _round_trip(cfg, tmp_path / "out" / "again.yaml")
        data = yaml.safe_load(text)
        assert data["lens"] == "../lenses/rf50.yaml", text
        assert data["grinder"]["params"]["dust_image"] == "../specks.png"
        if cfg.aperture.file is not None:
            assert data["aperture"]["file"] == "../specks.png"
        if cfg.light.position_mm is None:
            assert "distance_mm: .inf" in text
        assert cfg.focus.object_distance_mm == 2000.0 / 3 and cfg.png.exposure == 2.5e-300
        assert cfg.grinder.params["jitter_spectrum"] == (1.0, 1 / 3, 0.1 + 0.2)
        assert cfg.window_mm == (-1 / 3, 2.0, -1e-9, 12.75)


def test_writer_takes_numpy_values_and_refuses_a_bad_config(tmp_path):
    """NumPy scalars and arrays are written as plain numbers and lists; a mapping that would
    not read back is a RenderConfigError naming the file and key, and nothing is written."""
    mapping = {"lens": str(RF50), "wavelength_nm": np.float32(550.0),
               "sensor": {"pixels": np.int64(32), "centre_mm": np.array([0.25, -1.0])}}
    cfg = load_render_config(rc.write_render_config(mapping, tmp_path / "np.yaml"))
    assert cfg.sensor.pixels == 32 and cfg.sensor.centre_mm == (0.25, -1.0)
    assert cfg.wavelength_nm == 550.0 and cfg.name == "np"
    bad = tmp_path / "bad.yaml"
    with pytest.raises(RenderConfigError) as e:
        rc.write_render_config({**mapping, "rays": 3, "colour": 1}, bad)
    assert len(e.value.problems) == 2
    assert all(p.startswith(f"{bad}: ") for p in e.value.problems), e.value.problems
    assert sorted(p.name for p in tmp_path.iterdir()) == ["np.yaml"]
    with pytest.raises(TypeError, match="sensor.pixels"):
        rc.write_render_config({**mapping, "sensor": {"pixels": object()}}, bad)
