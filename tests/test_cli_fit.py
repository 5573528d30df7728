"""`jaxbokeh fit`: the command line, its exit statuses and its outputs (params.json schema,
never NaN; fitted_render.yaml that `jaxbokeh render` draws), end to end on a tiny scene."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest

from jaxbokeh.cli import main
from jaxbokeh.fitting import FitResult
from jaxbokeh.io import (
    FIT_OUTPUTS,
    MAX_STEPS_MAX,
    load_fit_config,
    load_render_config,
    load_scene,
    read_image,
    write_exr,
    write_fit_outputs,
)
from jaxbokeh.scene import render_scene

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENS = ROOT / "configs" / "lenses" / "sony_fe55_f1.8_za_US20150092100_ex1.yaml"
PIXELS, RAYS = 32, 48
EXPOSURE, BACKGROUND = 2.0, 0.05


def _no_nan(text: str):
    """json.loads that refuses NaN and Infinity (strict JSON)."""

    def refuse(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


RADIUS, INIT, BOUNDS = 10.5, 9.0, (5.0, 13.3)  # aperture radius (mm; the stop's is 13.37)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A render config of a tiny out-of-focus disc (32 px, 48^2 rays), a fit config of its
    aperture radius, exposure and background, and a placeholder target (see `truth`)."""
    d = tmp_path_factory.mktemp("fit")
    (d / "r.yaml").write_text(
        f"name: tiny\nlens: {LENS}\nfocus: {{object_distance_mm: 2000.0}}\n"
        # a soft edge: the radius moves the ray weights smoothly (a hard edge has no gradient)
        f"aperture: {{shape: circle, softness_mm: 1.0}}\n"
        f"sensor: {{pixels: {PIXELS}}}\nrays: {RAYS}\n"
    )
    write_exr(d / "t.exr", np.zeros((PIXELS, PIXELS)))
    (d / "fit.yaml").write_text(
        "render: r.yaml\ntarget: {file: t.exr}\n"
        "observation: {exposure: fit, background: fit, shift: [0, 0]}\n"
        f"free:\n  - {{path: aperture.radius_mm, init: {INIT}, bounds: {list(BOUNDS)}}}\n"
        "max_steps: 30\n"
    )
    return d


@pytest.fixture(scope="module")
def scene(files):
    return load_scene(files / "r.yaml")


@pytest.fixture(scope="module")
def truth(files, scene):
    """The target: 2 x the render of the scene with aperture radius 10.5 mm, + 0.05, + a
    little Gaussian noise (sigma 0.002: the noise model estimates it from the border)."""
    image = render_scene(scene.with_parameters({"aperture.radius_mm": RADIUS}))[0]
    image = np.asarray(image, np.float64)
    noise = 0.002 * np.random.default_rng(0).standard_normal(image.shape)
    write_exr(files / "t.exr", EXPOSURE * image + BACKGROUND + noise, non_negative=False)
    return image


def test_help_states_the_exit_statuses_and_limits(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fit", "--help"])
    assert info.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "exit status: 0 converged; 1 bad input" in out
    assert "3 stopped at its iteration limit; 4 diverged or failed" in out
    assert f"solver steps per stage, 1..{MAX_STEPS_MAX}" in out  # the reader's limit


@pytest.mark.parametrize("value", ["0", str(MAX_STEPS_MAX + 1)])
def test_bad_max_steps_is_a_usage_error(tmp_path, capsys, value):
    assert main(["fit", str(tmp_path / "none.yaml"), "--max-steps", value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh fit: error: --max-steps must lie in 1..{MAX_STEPS_MAX}")


def test_bad_config_is_one_error_before_any_work(tmp_path, capsys):
    path = tmp_path / "fit.yaml"
    path.write_text("render: nope.yaml\ntarget: {file: gone.png}\nfree: [{path: a, init: 1}]\n")
    assert main(["fit", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh: error: {path}: render: 'nope.yaml': file not found")
    assert f"{path}: target.file: 'gone.png': file not found" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_unwritable_out_refused_before_the_fit(files, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main(["fit", str(files / "fit.yaml"), "--out", str(blocker / "sub")])
    assert code == 1
    assert f"{blocker / 'sub'}: --out: " in capsys.readouterr().err


def _result(scene, shape, **kw) -> FitResult:
    model = np.full(shape, 0.5)
    base = dict(
        values={"aperture.radius_mm": 9.0, "exposure": 2.0, "background": 0.1},
        stderr={"aperture.radius_mm": 0.01, "exposure": math.inf, "background": 0.002},
        fixed={"shift_x_px": 0.0, "shift_y_px": 0.0}, names=("aperture.radius_mm", "exposure",
        "background"), correlation=np.array([[1, np.nan, 0.5], [np.nan, 1, np.nan],
                                             [0.5, np.nan, 1]]),
        converged=False, reason="max_steps", steps=3, loss=(4.0, np.nan, 1.0), chi2_dof=1.25,
        ssim=0.75, rank=2, condition=math.inf, degenerate=((1e-9, {"exposure": 1.0}),),
        model=model, residual=np.linspace(-3, 3, model.size).reshape(shape),
        mask=np.ones(shape, bool), scene=scene, seconds=1.5,
        history=({"rays": np.int64(48), "bin": 1, "steps": 3, "loss": np.float32(1.0),
                  "seconds": 1.5, "reason": "max_steps"},),
    )  # fmt: skip
    return FitResult(**(base | kw))


def test_outputs_of_a_result(files, scene, tmp_path):
    """params.json holds the contract's keys, with null for what is not determined (inf
    stderr and condition, NaN loss and correlations); every output is written."""
    cfg = load_fit_config(files / "fit.yaml")
    fitted = scene.with_parameters({"aperture.radius_mm": 9.0})
    out = tmp_path / "out"
    params = write_fit_outputs(out, _result(fitted, (PIXELS, PIXELS)), cfg)
    assert sorted(p.name for p in out.iterdir()) == sorted(FIT_OUTPUTS)  # no temporaries left
    data = _no_nan((out / "params.json").read_text())
    assert data == params
    assert data["parameters"] == {
        "aperture.radius_mm": {"value": 9.0, "stderr": 0.01},
        "exposure": {"value": 2.0, "stderr": None},
        "background": {"value": 0.1, "stderr": 0.002},
    }
    assert (data["converged"], data["chi2_dof"], data["ssim"]) == (False, 1.25, 0.75)
    assert (data["reason"], data["steps"]) == ("max_steps", 3)
    assert (data["rank"], data["condition"]) == (2, None)
    assert data["correlation"]["names"] == ["aperture.radius_mm", "exposure", "background"]
    assert data["correlation"]["matrix"][0] == [1.0, None, 0.5]
    assert data["degenerate"] == [{"eigenvalue": 1e-9, "combination": {"exposure": 1.0}}]
    assert data["loss"] == [4.0, None, 1.0] and data["history"][0]["rays"] == 48
    assert data["config"] == str(cfg.path) and data["target"] == str(cfg.target.file)
    assert data["fitted_render"] == "fitted_render.yaml" and data["fitted_render_problem"] is None
    fitted = load_render_config(out / "fitted_render.yaml")
    assert fitted.aperture.radius_mm == pytest.approx(9.0) and fitted.rays == RAYS
    assert np.array_equal(read_image(out / "model.exr"), np.full((PIXELS, PIXELS), 0.5))
    residual = read_image(out / "residual.exr")
    assert residual.min() == pytest.approx(-3.0) and residual.max() == pytest.approx(3.0)
    rgb = read_image(out / "residual.png")
    assert rgb.shape == (PIXELS, PIXELS, 3)
    assert rgb[0, 0, 2] > rgb[0, 0, 0] and rgb[-1, -1, 0] > rgb[-1, -1, 2]  # - blue, + red
    for name in ("fit.png", "loss.png"):
        assert read_image(out / name).shape[0] > 100


def test_a_changed_lens_has_no_render_config(files, scene, tmp_path):
    cfg = load_fit_config(files / "fit.yaml")
    changed = scene.with_parameters({"lens.surfaces[0].curvature": 0.01})
    out = tmp_path / "out"
    out.mkdir()
    (out / "fitted_render.yaml").write_text("an older fit's\n")
    data = write_fit_outputs(out, _result(changed, (PIXELS, PIXELS)), cfg)
    assert data["fitted_render"] is None and "lens differs" in data["fitted_render_problem"]
    assert not (out / "fitted_render.yaml").exists()
    assert _no_nan((out / "params.json").read_text())["fitted_render"] is None


def test_fit_converges_and_render_reproduces_it(files, truth, tmp_path, capsys):
    d = files
    out = tmp_path / "out"
    argv = ["fit", str(d / "fit.yaml"), "--out", str(out), "--no-progress", "--x64"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "converged" in text and "aperture.radius_mm = " in text
    data = _no_nan((out / "params.json").read_text())
    assert data["converged"] is True and data["reason"] == "converged"
    p = data["parameters"]
    assert set(p) == {"aperture.radius_mm", "exposure", "background"}
    assert p["aperture.radius_mm"]["value"] == pytest.approx(RADIUS, rel=2e-3)
    assert p["exposure"]["value"] == pytest.approx(EXPOSURE, rel=2e-2)
    assert p["background"]["value"] == pytest.approx(BACKGROUND, abs=5e-3)
    assert all(v["stderr"] is not None and v["stderr"] > 0 for v in p.values())
    assert sorted(x.name for x in out.iterdir()) == sorted(FIT_OUTPUTS)
    # `jaxbokeh render` of the fitted config draws the truth, and the model is its observation
    assert main(["render", str(out / "fitted_render.yaml"), "--out", str(tmp_path / "r"),
                 "--no-progress"]) == 0  # fmt: skip
    drawn = np.asarray(read_image(tmp_path / "r" / "tiny.exr"), np.float64)
    assert np.abs(drawn - truth).max() < 0.02 * truth.max()
    model = np.asarray(read_image(out / "model.exr"), np.float64)
    expect = p["exposure"]["value"] * drawn + p["background"]["value"]
    assert np.abs(model - expect).max() < 1e-3 * expect.max()


def test_step_limit_exits_3_and_still_writes(files, truth, tmp_path, capsys):
    d = files
    out = tmp_path / "out"
    code = main(["fit", str(d / "fit.yaml"), "--out", str(out), "--max-steps", "1",
                 "--target", str(d / "t.exr"), "--x64"])  # fmt: skip
    assert code == 3
    captured = capsys.readouterr()
    assert "NOT converged: max_steps" in captured.out
    assert "stage 1/1  step" in captured.err  # the progress bar
    data = _no_nan((out / "params.json").read_text())
    assert data["converged"] is False and data["reason"] == "max_steps"
    assert 1 <= data["steps"] == len(data["loss"])
    assert sorted(x.name for x in out.iterdir()) == sorted(FIT_OUTPUTS)


def test_diverged_fit_exits_4_and_writes_its_last_state(files, scene, tmp_path, monkeypatch,
                                                        capsys):  # fmt: skip
    """The CLI's handling of a fit that diverges (a stand-in for `jaxbokeh.fitting.fit`,
    which has its own tests): the progress bar, exit status 4, every output written."""
    import jaxbokeh.fitting

    seen = {}

    def diverging(scene_, target, spec, **kw):
        seen.update(kw, shape=target.shape, free=[p.path for p in spec.free])
        for step in (1, 2):
            kw["progress"](dict(stage=0, step=step, loss=10.0 / step, step_norm=0.5, start=0))
        return _result(scene_, target.shape, reason="diverged", loss=(10.0, 5.0, math.inf))

    monkeypatch.setattr(jaxbokeh.fitting, "fit", diverging)
    out = tmp_path / "out"
    assert main(["fit", str(files / "fit.yaml"), "--out", str(out)]) == 4
    captured = capsys.readouterr()
    assert "  stage 1/1  step 2/30  loss 5  step norm 0.5" in captured.err
    assert captured.err.endswith("\n")
    assert "NOT converged: diverged" in captured.out
    assert "exposure = 2 (not determined)" in captured.out
    assert seen["shape"] == (PIXELS, PIXELS) and seen["free"] == ["aperture.radius_mm"]
    assert seen["mask"] is None and seen["target_pitch_mm"] is None
    data = _no_nan((out / "params.json").read_text())
    assert data["reason"] == "diverged" and data["loss"] == [10.0, 5.0, None]
    assert sorted(x.name for x in out.iterdir()) == sorted(FIT_OUTPUTS)


def test_a_fit_that_refuses_its_input_is_one_error(files, tmp_path, monkeypatch, capsys):
    import jaxbokeh.fitting

    def refusing(*args, **kw):
        raise ValueError("target: shape (3, 3) differs from the render's sensor")

    monkeypatch.setattr(jaxbokeh.fitting, "fit", refusing)
    out = tmp_path / "out"
    assert main(["fit", str(files / "fit.yaml"), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err == f"jaxbokeh: error: {files / 'fit.yaml'}: target: shape (3, 3) differs from " \
                  "the render's sensor\n"  # fmt: skip
    assert not out.exists()
