"""`jaxbokeh.fitting.fit`: closed-form weighted least squares, recovery of scene and
nuisance parameters from a target rendered with more rays plus noise, bounds, errors,
stop reasons, and the image-based starting values. float64 (tests/conftest.py)."""

import dataclasses
import pathlib

import jax.numpy as jnp
import numpy as np
import pytest

from jaxbokeh.fitting import (
    FitSpec,
    FreeParameter,
    Observation,
    ObservationSpec,
    Stage,
    fit,
    image_shift,
    laplace,
    measure_disc,
    observe,
)
from jaxbokeh.fitting._fit import _render_image
from jaxbokeh.fitting._solve import make_solver
from jaxbokeh.io import load_render_config, scene_from_config
from jaxbokeh.scene import render_scene, with_parameters

ROOT = pathlib.Path(__file__).resolve().parent.parent
SONY = ROOT / "configs" / "bokeh" / "sony_fe55_on_axis.yaml"
PIXELS, RAYS = 40, 48


@pytest.fixture(scope="module")
def scene():
    cfg = load_render_config(SONY)
    cfg = dataclasses.replace(cfg, sensor=dataclasses.replace(cfg.sensor, pixels=PIXELS),
                              rays=RAYS)  # fmt: skip
    # a soft aperture edge (1 mm, two ray spacings): a hard edge has no derivative in
    # the radius (rays are in or out)
    return with_parameters(scene_from_config(cfg, jnp.float64), {"aperture.softness_mm": 1.0})


@pytest.fixture(scope="module")
def render(scene):
    # the fit's own jitted render of a fixed scene: compiled once for the module
    return np.asarray(_render_image(scene, RAYS))


def test_linear_fit_is_weighted_least_squares(scene, render):
    rng = np.random.default_rng(0)
    sigma = 0.01 + 0.02 * rng.uniform(size=render.shape)
    target = 3.7 * render + 0.05 + sigma * rng.normal(size=render.shape)
    free = (FreeParameter("exposure", 1.0), FreeParameter("background", 0.0))
    spec = FitSpec(free=free, observation=ObservationSpec(clip=1e6),
                   schedule=(Stage(RAYS, 1, 20),))  # fmt: skip
    res = fit(scene, target, spec, sigma=sigma)
    a = np.stack([render.ravel(), np.ones(render.size)], -1) / sigma.ravel()[:, None]
    b = target.ravel() / sigma.ravel()
    coef = np.linalg.lstsq(a, b, rcond=None)[0]
    cov = np.linalg.inv(a.T @ a)
    assert res.converged, res.reason
    assert res.values["exposure"] == pytest.approx(coef[0], rel=1e-9)
    assert res.values["background"] == pytest.approx(coef[1], rel=1e-7, abs=1e-12)
    assert res.stderr["exposure"] == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-6)
    assert res.stderr["background"] == pytest.approx(np.sqrt(cov[1, 1]), rel=1e-6)
    rho = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    assert res.correlation[0, 1] == pytest.approx(rho, rel=1e-6)
    dof = render.size - 2
    chi2 = np.sum((b - a @ coef) ** 2) / dof
    assert res.chi2_dof == pytest.approx(chi2, rel=1e-6)
    assert res.rank == 2 and res.degenerate == ()


def _target(scene, truth, nuisance, rays, seed=0, photons=4000.0):
    """A target from `rays` rays (more than the fit's), Poisson-Gaussian noise."""
    s = with_parameters(scene, truth)
    image = render_scene(s, rays)[0]
    clean = np.asarray(observe(image, Observation(**nuisance), sensor=scene.sensor))
    rng = np.random.default_rng(seed)
    gain = clean.max() / photons
    noisy = rng.poisson(np.maximum(clean, 0) / gain) * gain
    return noisy + rng.normal(0, 0.01 * clean.max(), clean.shape), gain


def _recover(scene, truth, free, stages):
    nuisance = dict(exposure=2.0, background=0.01, shift_x_px=0.6, shift_y_px=-0.4)
    target, _ = _target(scene, truth, nuisance, rays=4 * RAYS)
    fixed = {k: v for k, v in truth.items() if k not in {f.path for f in free}}
    spec = FitSpec(free=free, observation=ObservationSpec(shift_px="fit"), schedule=stages)
    steps = []
    res = fit(with_parameters(scene, fixed), target, spec, progress=steps.append)
    assert res.converged, res.reason
    assert steps and steps[-1]["stage"] == len(stages) - 1
    assert set(steps[0]) >= {"stage", "step", "loss", "step_norm"}
    v = res.values
    # the model's 48^2 rays against the target's 192^2 leave a discretisation bias of the
    # disc's edge (seen: 0.6% in the radius, 0.008 mm in the defocus, 1% in the exposure,
    # 0.005 px in the shift) far above the noise stderr (0.03%): tolerances ~3x the bias
    assert v["exposure"] == pytest.approx(2.0, rel=0.03)
    assert v["shift_x_px"] == pytest.approx(0.6, abs=0.05)
    assert v["shift_y_px"] == pytest.approx(-0.4, abs=0.05)
    assert v["background"] == pytest.approx(0.01, abs=0.003)
    assert all(np.isfinite(res.stderr[n]) and res.stderr[n] > 0 for n in res.names)
    assert 0.8 < res.chi2_dof < 2 and res.ssim > 0.9 and res.rank == len(res.names)
    assert np.isfinite(res.model).all() and np.isfinite(res.residual).all()
    assert not np.isnan(res.correlation).any()
    return v


TRUTH = {"aperture.radius_mm": 12.0, "focus.defocus_mm": 0.05}


def test_fit_recovers_radius_shift_exposure(scene):
    # radius and defocus both set the disc's size: fitted one at a time (together they are
    # nearly degenerate for a uniform disc; the fit then trades one for the other)
    free = (FreeParameter("aperture.radius_mm", 13.0, (8.0, 16.0)),)
    v = _recover(scene, TRUTH, free, (Stage(RAYS, 2, 10), Stage(RAYS, 1, 30)))
    assert v["aperture.radius_mm"] == pytest.approx(12.0, rel=0.02)


def test_fit_recovers_defocus_shift_exposure(scene):
    free = (FreeParameter("focus.defocus_mm", 0.0, (-0.5, 0.5)),)
    v = _recover(scene, TRUTH, free, (Stage(RAYS, 1, 40),))
    assert v["focus.defocus_mm"] == pytest.approx(0.05, abs=0.025)


def test_bounds_are_honoured(scene, render):
    target = 2.0 * render
    spec = FitSpec(free=(FreeParameter("exposure", 1.0, (0.5, 1.5)),),
                   observation=ObservationSpec(background=0.0),
                   schedule=(Stage(RAYS, 1, 30),))  # fmt: skip
    res = fit(scene, target, spec, sigma=np.full(render.shape, 0.01))
    assert 0.5 < res.values["exposure"] < 1.5
    assert res.values["exposure"] == pytest.approx(1.5, abs=1e-3)
    res = fit(scene, target, dataclasses.replace(spec, solver="lbfgsb"),
              sigma=np.full(render.shape, 0.01))  # fmt: skip
    assert 0.5 <= res.values["exposure"] <= 1.5 + 1e-12
    assert res.values["exposure"] == pytest.approx(1.5, abs=1e-6)


@pytest.mark.parametrize("solver", ["gauss_newton", "dogleg", "bfgs"])
def test_solvers_agree_on_the_linear_case(scene, render, solver):
    rng = np.random.default_rng(3)
    target = 1.3 * render + 0.02 + 0.01 * rng.normal(size=render.shape)
    spec = FitSpec(free=(FreeParameter("exposure", 1.0), FreeParameter("background", 0.0)),
                   observation=ObservationSpec(clip=1e6), solver=solver,
                   schedule=(Stage(RAYS, 1, 60),))  # fmt: skip
    ref = fit(scene, target, dataclasses.replace(spec, solver="levenberg_marquardt"),
              sigma=np.full(render.shape, 0.01))  # fmt: skip
    res = fit(scene, target, spec, sigma=np.full(render.shape, 0.01))
    assert res.values["exposure"] == pytest.approx(ref.values["exposure"], rel=1e-5)
    assert res.values["background"] == pytest.approx(ref.values["background"], abs=1e-6)


def test_image_start_and_multi_start(scene, render):
    # exposure and background left "fit" (not in free): started from the flux and the
    # border, then fitted; three starts find the same (linear) minimum
    rng = np.random.default_rng(5)
    target = 2.5 * render + 0.03 + 0.01 * rng.normal(size=render.shape)
    spec = FitSpec(free=(), observation=ObservationSpec(clip=1e6), starts=3, spread=0.5,
                   schedule=(Stage(RAYS, 1, 30),))  # fmt: skip
    res = fit(scene, target, spec, sigma=np.full(render.shape, 0.01))
    assert res.names == ("exposure", "background")
    assert res.init["exposure"] == pytest.approx(2.5, rel=0.05)
    assert res.init["background"] == pytest.approx(0.03, abs=0.005)
    assert res.values["exposure"] == pytest.approx(2.5, rel=0.01)
    assert res.converged and res.fixed["shift_x_px"] == 0.0 and res.fixed["scale"] == 1.0


def test_unknown_and_bad_paths(scene, render):
    for path, words in [("aperture.radius", ["unknown", "aperture.radius_mm", "valid paths"]),
                        ("aperture.blades", ["not a continuous"]),
                        ("focus.defocus_mm[1]", ["scalar leaf"]),
                        ("sensor.pixels", ["not a continuous"])]:  # fmt: skip
        spec = FitSpec(free=(FreeParameter(path, 1.0),))
        with pytest.raises(ValueError) as e:
            fit(scene, render, spec)
        msg = str(e.value)
        assert all(w in msg for w in words), msg
        assert path in msg
    bad = FitSpec(free=(FreeParameter("aperture.radius", 1.0),))
    msg = str(pytest.raises(ValueError, fit, scene, render, bad).value)
    assert msg.index("aperture.radius_mm") < msg.index("valid paths")
    with pytest.raises(ValueError, match="differs from the render's sensor"):
        fit(scene, render[:-1], FitSpec(free=(FreeParameter("exposure", 1.0),)))


def test_max_steps_reason(scene, render):
    # Levenberg-Marquardt's first step only evaluates the start: one step cannot converge
    free = (FreeParameter("exposure", 1.0), FreeParameter("background", 0.0))
    spec = FitSpec(free=free, schedule=(Stage(RAYS, 1, 1),))
    res = fit(scene, 2.0 * render + 0.1, spec, sigma=np.full(render.shape, 1e-3))
    assert res.reason == "max_steps" and not res.converged and res.steps == 1
    assert np.isfinite(list(res.values.values())).all()


def test_diverged_reason_keeps_the_last_finite_state():
    # a residual that turns non-finite beyond y = 2: Gauss-Newton's full step to y = 10
    # (no line search) lands there
    def fn(y, args):
        return jnp.where(y < 2, y - 10.0, jnp.nan)

    solver = make_solver("gauss_newton", fn, 1, jnp.float64, rtol=1e-8, atol=1e-8)
    run = solver.run(jnp.asarray([0.0]), None, 50)
    assert run.reason == "diverged"
    assert np.isfinite(run.y).all() and all(np.isfinite(run.loss))


def test_laplace_of_a_degenerate_jacobian():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 1))
    jac = np.concatenate([a, 2 * a, rng.normal(size=(50, 1)), np.zeros((50, 1))], 1)
    stderr, corr, rank, cond, degenerate = laplace(jac, ("a", "b", "c", "d"))
    assert rank == 2 and cond == np.inf
    assert stderr["a"] == np.inf and stderr["b"] == np.inf and stderr["d"] == np.inf
    assert np.isfinite(stderr["c"])
    # c's variance with a (and its double b) profiled out: the Schur complement
    c = jac[:, 2]
    schur = c @ c - (c @ a[:, 0]) ** 2 / (a[:, 0] @ a[:, 0])
    assert stderr["c"] == pytest.approx(1 / np.sqrt(schur), rel=1e-9)
    combos = [c for _, c in degenerate]
    ab = next(c for c in combos if "a" in c)
    assert ab["b"] / ab["a"] == pytest.approx(-0.5, rel=1e-6)
    assert any(c == {"d": 1.0} for c in combos)
    assert not np.isnan(corr).any()


def test_image_initialisation(render):
    disc = measure_disc(render)
    c = (PIXELS - 1) / 2
    assert disc.x == pytest.approx(c, abs=0.6) and disc.y == pytest.approx(c, abs=0.6)
    lit = np.count_nonzero(render > 0.5 * render.max())
    assert disc.radius == pytest.approx(np.sqrt(lit / np.pi), rel=0.1)
    moved = np.roll(render, (2, -3), axis=(0, 1))
    dx, dy = image_shift(moved, render)
    assert (dx, dy) == pytest.approx((-3.0, 2.0), abs=0.1)
