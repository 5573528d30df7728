"""Fit configs (`jaxbokeh.io.load_fit_config`, `load_fit_scene`): the YAML contract of issue 16
and every bad input, each one error naming the file, the key and the value."""

from __future__ import annotations

import os
import pathlib

import numpy as np
import pytest

from jaxbokeh.io import (
    FitConfigError,
    InputError,
    load_fit_config,
    load_fit_scene,
    read_image_metadata,
    write_exr,
    write_png,
)

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENS = ROOT / "configs" / "lenses" / "sony_fe55_f1.8_za_US20150092100_ex1.yaml"
RENDER = ROOT / "configs" / "bokeh" / "sony_fe55_on_axis.yaml"


def _write(tmp_path, text: str, name: str = "fit.yaml") -> pathlib.Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _grey(tmp_path, name="t.exr", shape=(32, 32), value=0.5) -> pathlib.Path:
    path = tmp_path / name
    write_exr(path, np.full(shape, value, np.float32), non_negative=False)
    return path


def _fits(path: pathlib.Path, extname: str, shape=(16, 16)) -> pathlib.Path:
    """A one-channel FITS file with an EXTNAME card, written through OpenImageIO."""
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(str(path))
    spec = oiio.ImageSpec(shape[1], shape[0], 1, "float")
    spec.attribute("EXTNAME", extname)
    assert out.open(str(path), spec)
    assert out.write_image(np.ones((*shape, 1), np.float32))
    out.close()
    return path


def _error(path, **kw) -> str:
    with pytest.raises(FitConfigError) as info:
        load_fit_config(path, **kw)
    assert isinstance(info.value, InputError)
    return str(info.value)


def _line(message: str, key: str) -> str:
    """The one problem line of `message` about `key`."""
    lines = [x for x in message.splitlines() if f": {key}: " in x]
    assert len(lines) == 1, message
    return lines[0]


GOOD = f"""
render: {RENDER}
target: {{file: t.exr, response: gamma, gamma: 2.0, clip: 0.9}}
observation: {{exposure: fit, background: 0.01, shift: [0.5, -0.25], blur_px: fit,
               gain: 2.0, read_noise: 0.1}}
free:
  - {{path: aperture.radius_mm, init: 10.0, bounds: [5.0, 20.0]}}
  - {{path: focus.defocus_mm, init: 0.5, bounds: [0.1, 2.0], prior: {{normal: [0.5, 0.2]}}}}
  - {{path: blur_px, init: 1.0, bounds: [0.0, 5.0]}}
solver: dogleg
rtol: 1e-5
max_steps: 7
schedule: [{{rays: 64, bin: 2, max_steps: 3}}, {{rays: 128}}]
starts: 3
spread: 0.2
seed: 4
set: {{aperture.softness_mm: 0.01}}
"""


def test_good_config_builds_the_spec(tmp_path):
    _grey(tmp_path)
    cfg = load_fit_config(_write(tmp_path, GOOD))
    spec = cfg.spec
    assert cfg.target.file == (tmp_path / "t.exr").resolve()  # relative to the fit file
    assert cfg.target.pixels.shape == (32, 32) and cfg.target.pixels.dtype == np.float64
    assert cfg.target.mask is None and cfg.target.pitch_mm is None
    assert cfg.render_file == RENDER and cfg.render.rays == 512
    assert [p.path for p in spec.free] == ["aperture.radius_mm", "focus.defocus_mm", "blur_px"]
    assert spec.free[1].bounds == (0.1, 2.0) and spec.free[1].prior == {"normal": [0.5, 0.2]}
    o = spec.observation
    assert (o.exposure, o.background, o.shift_px, o.blur_px) == ("fit", 0.01, (0.5, -0.25), "fit")
    assert (o.response, o.gamma, o.clip, o.gain, o.read_noise) == ("gamma", 2.0, 0.9, 2.0, 0.1)
    assert (spec.solver, spec.rtol, spec.starts, spec.spread, spec.seed) == ("dogleg", 1e-5, 3,
                                                                              0.2, 4)  # fmt: skip
    assert [(s.rays, s.bin, s.max_steps) for s in spec.schedule] == [(64, 2, 3), (128, 1, 7)]
    assert cfg.set_values == {"aperture.softness_mm": 0.01} and cfg.defocus_sign == 1
    # --max-steps replaces every stage's limit
    cfg = load_fit_config(tmp_path / "fit.yaml", max_steps=2)
    assert [s.max_steps for s in cfg.spec.schedule] == [2, 2] and cfg.max_steps == 2


def test_defaults_one_stage_at_the_render_rays(tmp_path):
    _grey(tmp_path)
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "r.yaml").write_text(f"lens: {LENS}\nsensor: {{pixels: 32}}\nrays: 48\n")
    text = "render: sub/r.yaml\ntarget: {file: t.exr}\nfree: [{path: frft.alpha, init: 0.1}]\n"
    cfg = load_fit_config(_write(tmp_path, text))
    assert cfg.render_file == (sub / "r.yaml").resolve()
    assert [(s.rays, s.bin, s.max_steps) for s in cfg.spec.schedule] == [(48, 1, 50)]
    o = cfg.spec.observation
    assert (o.exposure, o.background, o.shift_px, o.response) == ("fit", "fit", (0, 0), "linear")


def test_inline_render_resolves_against_the_fit_file(tmp_path, monkeypatch):
    _grey(tmp_path)
    lens = os.path.relpath(LENS, tmp_path)
    text = (f"render: {{lens: {lens}, sensor: {{pixels: 32}}, rays: 32}}\ntarget: {{file: t.exr}}"
            f"\nfree: [{{path: aperture.radius_mm, init: 10}}]\n")  # fmt: skip
    monkeypatch.chdir(ROOT / "tests")  # not the fit file's folder
    cfg = load_fit_config(_write(tmp_path, text))
    assert cfg.render_file is None and cfg.render.lens == LENS and cfg.render.rays == 32
    assert cfg.render.name == "fit"  # the fit file's stem
    bad = text.replace("pixels: 32", "pixels: 0, blades: 6")
    msg = _error(_write(tmp_path, bad, "bad.yaml"))
    assert f"{tmp_path / 'bad.yaml'}: render.sensor.pixels: 0: expected an integer" in msg
    assert f"{tmp_path / 'bad.yaml'}: render.sensor.blades: 6: unknown key" in msg


def test_unknown_keys_name_the_valid_ones(tmp_path):
    _grey(tmp_path)
    text = ("render: " + str(RENDER) + "\ntarget: {file: t.exr, chanel: 0}\nfree: "
            "[{path: frft.alpha, init: 0.1, bound: [0, 1]}]\nsolvr: dogleg\n"
            "observation: {exposure: fit, shfit: fit}\n")  # fmt: skip
    path = _write(tmp_path, text)
    msg = _error(path)
    assert _line(msg, "solvr").startswith(f"{path}: solvr: 'dogleg': unknown key (did you "
                                          "mean solver?)")  # fmt: skip
    assert "did you mean channel?" in _line(msg, "target.chanel")
    assert "did you mean bounds?" in _line(msg, "free[0].bound")
    assert "did you mean shift?" in _line(msg, "observation.shfit")
    msg = _error(_write(tmp_path, text.replace("solvr", "zzz_qq"), "b.yaml"))
    line = _line(msg, "zzz_qq")
    assert "unknown key (known: atol, defocus_sign, free, max_steps" in line


@pytest.mark.parametrize(
    ("target", "key", "fragment"),
    [
        ("{file: missing.png}", "target.file: 'missing.png'", "file not found"),
        ("{file: junk.png}", "target.file: 'junk.png'", "cannot read image"),
        ("{}", "target.file: None", "missing: the image to fit"),
        ("{file: rgb.png}", "target.channel: None", "rgb.png has 3 channels: give an index 0..2"),
        ("{file: rgb.png, channel: 3}", "target.channel: 3", "rgb.png has 3 channel(s)"),
        ("{file: t.exr, channel: luminance}", "target.channel: 'luminance'",
         "luminance needs an RGB or RGBA image; t.exr has 1 channel(s)"),
        ("{file: t.exr, crop: [20, 0, 16, 8]}", "target.crop: [20, 0, 16, 8]",
         "outside the image"),
        ("{file: t.exr, crop: [0, 0, 8]}", "target.crop: [0, 0, 8]", "expected [x0, y0,"),
        ("{file: nan.exr}", "target.file: 'nan.exr'", "2 pixel(s) of"),
        ("{file: t.exr, response: log}", "target.response: 'log'", "expected one of linear"),
        ("{file: t.exr, center_px: [3, 4]}", "target.center_px: [3, 4]",
         "needs target.pixel_pitch_um"),
        ("{file: t.exr, nan: zero}", "target.nan: 'zero'", "expected error or mask"),
    ],
)  # fmt: skip
def test_bad_targets(tmp_path, target, key, fragment):
    _grey(tmp_path)
    write_png(tmp_path / "rgb.png", np.random.default_rng(0).random((8, 8, 3)))
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    nan = np.zeros((32, 32), np.float32)
    nan[3, 4] = np.nan
    nan[5, 6] = np.inf
    write_exr(tmp_path / "nan.exr", nan, non_negative=False)
    text = f"render: {RENDER}\ntarget: {target}\nfree: [{{path: frft.alpha, init: 0.1}}]\n"
    path = _write(tmp_path, text)
    line = _line(_error(path), key.split(":")[0])
    assert line.startswith(f"{path}: {key}: "), line
    assert fragment in line
    if "outside" in fragment:
        assert f"{tmp_path / 't.exr'} (32 x 32 px)" in line
    if "pixel(s) of" in fragment:
        assert str(tmp_path / "nan.exr") in line and "row 3, column 4" in line


def test_nan_pixels_masked_when_asked(tmp_path):
    nan = np.ones((32, 32), np.float32)
    nan[3, 4] = np.nan
    write_exr(tmp_path / "nan.exr", nan, non_negative=False)
    text = (f"render: {RENDER}\ntarget: {{file: nan.exr, nan: mask, crop: [2, 2, 10, 12]}}\n"
            "free: [{path: frft.alpha, init: 0.1}]\n")  # fmt: skip
    t = load_fit_config(_write(tmp_path, text)).target
    assert t.pixels.shape == (12, 10) and t.crop == (2, 2, 10, 12) and t.image_shape == (32, 32)
    assert t.nan_pixels == 1 and not t.mask[1, 2] and t.mask.sum() == 119
    assert np.all(np.isfinite(t.pixels)) and t.pixels[1, 2] == 0


def test_rgb_channel_and_luminance_and_pitch(tmp_path):
    rgb = np.zeros((8, 8, 3))
    rgb[..., 1] = 1.0
    write_png(tmp_path / "rgb.png", rgb, exposure=1.0, transfer="linear")
    base = f"render: {RENDER}\nfree: [{{path: frft.alpha, init: 0.1}}]\n"
    one = load_fit_config(_write(tmp_path, base + "target: {file: rgb.png, channel: 1}\n"))
    assert np.all(one.target.pixels == 1.0)
    lum = load_fit_config(
        _write(
            tmp_path,
            base + "target: {file: rgb.png, channel: luminance,"
            " pixel_pitch_um: 15, center_px: [5, 4], crop: [1, 2, 6, 6]}\n",
        )
    )
    assert np.allclose(lum.target.pixels, 0.7152)  # Rec. 709 green weight
    assert lum.target.pitch_mm == pytest.approx(0.015)
    assert lum.target.centre_px == (4.0, 2.0)  # the file's pixel (5, 4) in the crop


@pytest.mark.parametrize(
    ("free", "line"),
    [
        ("{path: frft.alpha, init: 0.1, bounds: [0.3, 0.05]}",
         "free[frft.alpha].bounds: low must be below high, got [0.3, 0.05]"),
        ("{path: frft.alpha, init: 0.5, bounds: [0.05, 0.3]}",
         "free[frft.alpha].init: 0.5 is outside its bounds (0.05, 0.3)"),
        ("{path: frft.alpha, init: abc}", "free[0].init: 'abc': expected a number"),
        ("{path: frft.alpha}", "free[0].init: None: missing: the initial value"),
        ("{path: frft.alpha, init: 0.1, bounds: [0.0]}", "free[0].bounds: [0.0]: expected [low"),
        ("{path: frft.alpha, init: 0.1, prior: {cauchy: [0, 1]}}",
         "free[0].prior: {'cauchy': [0, 1]}: expected one of"),
        ("{path: frft.alpha, init: 0.1, prior: {normal: [0, -1]}}",
         "free[0].prior.normal: [0, -1]: expected sigma > 0"),
        ("{path: exposure, init: 1.0}",
         "free[0].path: 'exposure': observation.exposure fixes it at 2.0"),
    ],
)  # fmt: skip
def test_bad_free_parameters(tmp_path, free, line):
    _grey(tmp_path)
    text = (f"render: {RENDER}\ntarget: {{file: t.exr}}\nobservation: {{exposure: 2.0}}\n"
            f"free:\n  - {free}\n")  # fmt: skip
    path = _write(tmp_path, text)
    msg = _error(path)
    assert f"{path}: {line}" in msg, msg


@pytest.mark.parametrize(
    ("extra", "line"),
    [
        ("solver: newton", "solver: 'newton': expected one of levenberg_marquardt"),
        ("max_steps: 0", "max_steps: 0: expected an integer 1 <= max_steps <= 100000"),
        ("schedule: [{bin: 2}]", "schedule[0].rays: None: missing"),
        ("schedule: [{rays: 64, bin: 1.5}]", "schedule[0].bin: 1.5: expected an integer"),
        ("starts: 0", "starts: 0: expected an integer 1 <= starts"),
        ("observation: {exposure: lots}", "observation.exposure: 'lots': expected a number"),
        ("observation: {scale: 0}", "observation.scale: 0: expected fit or a positive number"),
        ("observation: {blur_px: -1}", "observation.blur_px: -1: expected fit or a non-negative"),
        ("observation: {shift: [1, 2, 3]}", "observation.shift: [1, 2, 3]: expected fit or"),
        ("observation: {gain: -1}", "observation.gain: -1: expected a positive number"),
        ("set: {aperture.radius_mm: big}", "set.aperture.radius_mm: 'big': expected a number"),
        ("defocus_sign: 2", "defocus_sign: 2: expected 1, -1 or {header"),
        ("free: []", "free: []: expected a list of 1..256"),
    ],
)  # fmt: skip
def test_bad_options(tmp_path, extra, line):
    _grey(tmp_path)
    text = f"render: {RENDER}\ntarget: {{file: t.exr}}\n{extra}\n"
    if not extra.startswith("free"):
        text += "free: [{path: frft.alpha, init: 0.1}]\n"
    path = _write(tmp_path, text)
    assert f"{path}: {line}" in _error(path)


def test_every_problem_in_one_error(tmp_path):
    text = (f"render: {tmp_path / 'nope.yaml'}\ntarget: {{file: gone.png}}\nsolver: x\n"
            "free: [{path: a, init: 1, bounds: [2, 1]}]\n")  # fmt: skip
    path = _write(tmp_path, text)
    msg = _error(path)
    keys = [line.split(": ")[1] for line in msg.splitlines()]
    assert keys == ["render", "target.file", "free[a].bounds", "solver"], msg
    assert all(line.startswith(f"{path}: ") for line in msg.splitlines())


def test_target_override_relative_to_the_cwd(tmp_path, monkeypatch):
    _grey(tmp_path)
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    _grey(elsewhere, "b.exr", value=2.0)
    path = _write(tmp_path, f"render: {RENDER}\ntarget: {{file: t.exr}}\n"
                            "free: [{path: frft.alpha, init: 0.1}]\n")  # fmt: skip
    monkeypatch.chdir(elsewhere)
    cfg = load_fit_config(path, target="b.exr")
    assert cfg.target.file == elsewhere / "b.exr" and np.all(cfg.target.pixels == 2.0)
    assert _line(_error(path, target="t.exr"), "--target").startswith(
        f"{path}: --target: 't.exr': file not found")  # fmt: skip
    # the config need not name a target when --target gives one
    bare = _write(
        tmp_path, f"render: {RENDER}\nfree: [{{path: frft.alpha, init: 0.1}}]\n", "b.yaml"
    )
    assert load_fit_config(bare, target="b.exr").target.file == elsewhere / "b.exr"


SIGNED = f"""
render: {RENDER}
target: {{file: s.fits}}
free:
  - {{path: focus.defocus_mm, init: 1.5, bounds: [0.5, 3.0], prior: {{uniform: [0.5, 3.0]}}}}
  - {{path: frft.alpha, init: 0.1, bounds: [0.0, 0.5]}}
defocus_sign: {{header: EXTNAME, map: {{S4: 1, S25: -1}}}}
"""


def test_defocus_sign_from_a_fits_header(tmp_path):
    _fits(tmp_path / "s.fits", "S25")
    _fits(tmp_path / "s4.fits", "S4")
    assert read_image_metadata(tmp_path / "s.fits")["Extname"] == "S25"  # OIIO's spelling
    path = _write(tmp_path, SIGNED)
    cfg = load_fit_config(path)
    assert cfg.defocus_sign == -1
    d, a = cfg.spec.free
    assert (d.init, d.bounds, d.prior) == (-1.5, (-3.0, -0.5), {"uniform": [-3.0, -0.5]})
    assert (a.init, a.bounds) == (0.1, (0.0, 0.5))  # other parameters as given
    same = load_fit_config(path, target=tmp_path / "s4.fits")  # the other CCD: nothing else
    assert same.defocus_sign == 1 and same.spec.free[0].init == 1.5
    assert (
        load_fit_config(
            _write(
                tmp_path, SIGNED.replace("{header: EXTNAME, map: {S4: 1, S25: -1}}", "-1"), "m.yaml"
            )
        )
        .spec.free[0]
        .init
        == -1.5
    )


def test_defocus_sign_problems_name_the_header(tmp_path):
    _fits(tmp_path / "s.fits", "S5")
    path = _write(tmp_path, SIGNED)
    line = _line(_error(path), "defocus_sign.map")
    assert line.startswith(f"{path}: defocus_sign.map: ") and "EXTNAME of " in line
    assert f"{tmp_path / 's.fits'} is 'S5', not in the map (S4, S25)" in line
    path = _write(tmp_path, SIGNED.replace("header: EXTNAME", "header: CCDNAME"), "h.yaml")
    line = _line(_error(path), "defocus_sign.header")
    assert f"'CCDNAME': not in the metadata of {tmp_path / 's.fits'} (it has: Extname" in line


def test_scene_paths_checked_against_the_scene(tmp_path):
    """One scene build: unknown paths (with the valid ones), non-continuous leaves, a vector
    leaf given whole, a bad `set:` path, and a target that does not match the sensor."""
    _grey(tmp_path, shape=(20, 16))
    lens = os.path.relpath(LENS, tmp_path)
    text = f"""
render: {{lens: {lens}, sensor: {{pixels: 16}}, rays: 16,
          grinder: {{resolution: null, params: {{rings: 8}}}}}}
target: {{file: t.exr}}
free:
  - {{path: aperture.radius_mn, init: 10}}
  - {{path: aperture.blades, init: 6}}
  - {{path: grinder.rings, init: 6}}
  - {{path: grinder.ring_profile, init: 1}}
  - {{path: "light.field_deg[1]", init: 1}}
  - {{path: exposure, init: 1}}
  - {{path: grinder.ring_amplitude, init: 1}}
  - {{path: "grinder.ring_profile[0]", init: 1}}
set: {{frft.alpah: 0.1}}
"""
    path = _write(tmp_path, text)
    with pytest.raises(FitConfigError) as info:
        load_fit_scene(load_fit_config(path))
    msg = str(info.value)
    line = _line(msg, "free[0].path")
    assert line.startswith(f"{path}: free[0].path: 'aperture.radius_mn': unknown scene "
                           f"parameter path (did you mean aperture.radius_mm")  # fmt: skip
    assert "valid paths: wavelength_nm, focus.defocus_mm" in line
    assert "grinder.ring_amplitude" in line and "lens.surfaces[i].curvature (i in 0..14)" in line
    for i, value in ((1, "aperture.blades"), (2, "grinder.rings")):
        assert f"free[{i}].path: {value!r}: not a continuous scene parameter" in msg
    assert "free[3].path: 'grinder.ring_profile': a vector of" in msg
    assert "free[4].path: 'light.field_deg[1]': light.field_deg is a scalar" in msg
    assert "set.frft.alpah: 'frft.alpah': unknown scene parameter path" in msg
    assert f"target.file: '{tmp_path / 't.exr'}': 16 x 20 px (after the crop) but the " in msg
    assert len(msg.splitlines()) == 7  # exposure, ring_amplitude, ring_profile[0] are fine


def test_scene_gets_set_values_and_the_defocus_sign(tmp_path):
    _fits(tmp_path / "s.fits", "S25", shape=(16, 16))
    lens = os.path.relpath(LENS, tmp_path)
    text = f"""
render: {{lens: {lens}, sensor: {{pixels: 16}}, rays: 16}}
target: {{file: s.fits}}
free: [{{path: aperture.softness_mm, init: 0.01}}]
set: {{focus.defocus_mm: 0.25, aperture.radius_mm: 9.5}}
defocus_sign: {{header: extname, map: {{S25: -1}}}}
"""
    scene = load_fit_scene(load_fit_config(_write(tmp_path, text)))
    p = scene.parameters()
    assert float(p["focus.defocus_mm"]) == -0.25 and float(p["aperture.radius_mm"]) == 9.5
