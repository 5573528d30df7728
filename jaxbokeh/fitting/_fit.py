"""`fit`: a scene and its observation model fitted to a target image by weighted least
squares, with Laplace (Gauss-Newton) errors and an honest account of what the image does
not determine.

    r = mask * (target - observe(render(scene(theta)), nuisance)) / sigma      (flattened)

sigma from the noise model (`jaxbokeh.fitting.noise_sigma`, computed once from the target:
no gradient flows through the weights); mask: the caller's, the saturation mask and the
NaN pixels. Solved by the spec's solver on the internal variables of `_params.Free`,
stage by stage (`FitSpec.schedule`: fewer rays and binned pixels first), from each of
`FitSpec.starts` starts; the start with the lowest final loss wins.

After the fit, J = d r / d theta with respect to the PHYSICAL parameters (jax.jacfwd, at
full resolution and the last stage's rays) gives H = J^T J. Identifiability is judged on
the scale-free matrix Hn = D^-1/2 H D^-1/2 (D = diag H, so Hn is the parameters'
correlation structure): its rank counts eigenvalues above `RANK_RTOL` of the largest, its
condition number is the ratio of the extreme eigenvalues, and each eigenvector with
eigenvalue below `DEGENERATE_RTOL` of the largest is reported as a near-null combination
(FitResult.degenerate). The covariance is H^+ restricted to the determined subspace; a
parameter with more than 1% of its weight in the undetermined subspace (or no effect at
all) has stderr inf. The covariance is not rescaled by chi2_dof (the noise model is
taken at its word: compare chi2_dof with 1).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from skimage.metrics import structural_similarity

from jaxbokeh.fitting._init import flux_ratio, image_shift, measure_disc
from jaxbokeh.fitting._noise import (
    NoiseEstimate,
    decode_target,
    estimate_noise,
    noise_sigma,
    saturation_mask,
)
from jaxbokeh.fitting._observation import Observation, bin_image, observe
from jaxbokeh.fitting._params import Free, build_free, scene_values
from jaxbokeh.fitting._solve import make_solver
from jaxbokeh.fitting._spec import FIT, NUISANCE, FitResult, FitSpec, FreeParameter, Stage
from jaxbokeh.scene import render_scene, with_parameters

__all__ = ["DEGENERATE_RTOL", "RANK_RTOL", "fit", "laplace"]

RANK_RTOL = 1e-10  # eigenvalue of Hn / largest below which a direction is undetermined
DEGENERATE_RTOL = 1e-6  # ... below which it is reported as a near-degenerate combination
_BLUR_START = 0.7  # px: a fitted blur starts here (the sampled kernel is flat in sigma at 0)


@eqx.filter_jit
def _render_image(scene, rays):
    """The render alone, jitted once per scene structure and ray count (shared by fits)."""
    return render_scene(scene, rays)[0]


def _nuisance_values(spec_obs) -> dict[str, float | str]:
    o = spec_obs
    shift = (FIT, FIT) if o.shift_px == FIT else o.shift_px
    return {"exposure": o.exposure, "background": o.background, "shift_x_px": shift[0],
            "shift_y_px": shift[1], "rotation_deg": o.rotation_deg, "scale": o.scale,
            "blur_px": o.blur_px}  # fmt: skip


def _grid(scene, shape, pitch, centre):
    if pitch is None and tuple(shape) != tuple(scene.sensor.shape):
        raise ValueError(
            f"target: shape {tuple(shape)} differs from the render's sensor "
            f"{tuple(scene.sensor.shape)}: give the target's pixel pitch (target_pitch_mm) "
            "or render at the target's size"
        )
    if pitch is not None and not (math.isfinite(float(pitch)) and float(pitch) > 0):
        raise ValueError(f"target_pitch_mm: expected a positive number, got {pitch!r}")
    if centre is not None:
        centre = tuple(float(c) for c in centre)
        if len(centre) != 2 or not all(map(math.isfinite, centre)):
            raise ValueError(f"target_centre_px: expected finite (x, y), got {centre!r}")
    return None if pitch is None else float(pitch), centre


class _Problem:
    """The fixed parts of a fit: scene, target grid, weights, free and fixed values."""

    def __init__(self, scene, target, spec: FitSpec, used, sigma, pitch, centre):
        self.scene, self.spec, self.target, self.used = scene, spec, target, used
        self.sigma, self.pitch, self.centre = sigma, pitch, centre
        self.dtype = scene.dtype
        self.free: tuple[Free, ...] = ()
        self.fixed: dict[str, float] = {}
        self._fixed_render: dict[int, np.ndarray] = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.free)

    def render(self, physical: dict, rays: int):
        """The render for physical values; with no free scene parameter, the render of
        the scene as given, computed once per ray count (a constant of the fit)."""
        values = scene_values(self.scene, self.free, physical)
        if values:
            return render_scene(with_parameters(self.scene, values), rays)[0]
        if rays not in self._fixed_render:
            self._fixed_render[rays] = np.asarray(_render_image(self.scene, rays))
        return jnp.asarray(self._fixed_render[rays])

    def model(self, physical: dict, rays: int, b: int):
        """The model image (target units, binned by b) for physical values by name."""
        o = self.spec.observation
        image = self.render(physical, rays)
        obs = Observation(**{n: physical[n] if n in physical else self.fixed[n]
                             for n in NUISANCE})  # fmt: skip
        return observe(image, obs, sensor=self.scene.sensor, target_shape=self.target.shape,
                       target_pitch_mm=self.pitch, target_centre_px=self.centre,
                       response=o.response, gamma=o.gamma, bin=b)  # fmt: skip

    def arrays(self, b: int):
        """(target, weight) binned by b, as the residual's args (weight 0 where masked)."""
        t = np.where(self.used, self.target, 0.0)
        tb = np.asarray(bin_image(jnp.asarray(t), b))
        var = np.asarray(bin_image(jnp.asarray(np.where(self.used, self.sigma**2, 0.0)), b))
        ub = np.asarray(bin_image(jnp.asarray(self.used.astype(np.float64)), b)) == 1
        w = np.where(ub, 1 / np.sqrt(np.maximum(var, 1e-300) / (b * b)), 0.0)
        return jnp.asarray(tb, self.dtype), jnp.asarray(w, self.dtype)

    def residual_fn(self, rays: int, b: int, affine: bool = False):
        out = jnp.result_type(float)  # the solver's dtype (float64 under x64)

        def fn(u, args):
            t, w = args
            # the render runs in the scene's dtype; the solver's vectors stay in the default
            # float dtype (lineax wants one dtype in y, the residual and the operator)
            u = u.astype(self.dtype)
            x = {f.name: (f.init + f.scale * u[i]) if affine else f.to_physical(u[i])
                 for i, f in enumerate(self.free)}  # fmt: skip
            return ((t - self.model(x, rays, b)) * w).reshape(-1).astype(out)

        return fn


def _initial_nuisance(p: _Problem, given: dict, noise: NoiseEstimate, rays: int, lin_target):
    """Start values of the nuisance parameters left "fit" and not in `free`, from the
    image: scale from the disc radii (`measure_disc`), shift by phase correlation,
    exposure from the flux, background from the border; the rest at their neutral value."""
    values = {n: (v if v != FIT else None) for n, v in given.items()}
    auto = [n for n, v in values.items() if v is None]
    start = {"exposure": 1.0, "background": 0.0, "shift_x_px": 0.0, "shift_y_px": 0.0,
             "rotation_deg": 0.0, "scale": 1.0, "blur_px": _BLUR_START}  # fmt: skip
    for n in auto:
        values[n] = start[n]
    scene_free = {f.name: f.init for f in p.free if f.base is not None}
    if not auto:
        return values
    if scene_free:
        image = _render_image(with_parameters(p.scene, scene_values(p.scene, p.free, scene_free)),
                              rays)  # fmt: skip
    else:
        image = p.render({}, rays)

    def linear(**change):
        v = dict(values, exposure=1.0, background=0.0, **change)
        obs = Observation(**{n: v[n] for n in NUISANCE})
        return np.asarray(observe(image, obs, sensor=p.scene.sensor, target_shape=p.target.shape,
                                  target_pitch_mm=p.pitch, target_centre_px=p.centre))  # fmt: skip

    signal = np.where(p.used, lin_target - noise.background, 0.0)
    if "scale" in auto:
        try:
            rt, rm = measure_disc(signal).radius, measure_disc(linear()).radius
            values["scale"] = values["scale"] * rt / rm if rm > 0 else values["scale"]
        except ValueError:
            pass
    if "shift_x_px" in auto or "shift_y_px" in auto:
        model = linear()
        if model.max() > 0:
            dx, dy = image_shift(signal, model)
            if "shift_x_px" in auto:
                values["shift_x_px"] += dx
            if "shift_y_px" in auto:
                values["shift_y_px"] += dy
    if "exposure" in auto:
        values["exposure"] = flux_ratio(signal, linear(), p.used)
    if "background" in auto:
        values["background"] = noise.background
    return values


def _starts(free: tuple[Free, ...], spec: FitSpec) -> list[np.ndarray]:
    rng = np.random.default_rng(spec.seed)
    out = []
    for k in range(spec.starts):
        xs = []
        for f in free:
            x = f.init
            if k > 0:
                e = rng.uniform(-1, 1)
                x = x * (1 + spec.spread * e) if x != 0 else x + spec.spread * f.scale * e
                if f.bounds is not None:
                    lo, hi = f.bounds
                    x = min(max(x, lo + 1e-3 * (hi - lo)), hi - 1e-3 * (hi - lo))
            xs.append(x)
        out.append(np.asarray(xs))
    return out


def laplace(jac: np.ndarray, names: tuple[str, ...]):
    """(stderr, correlation, rank, condition, degenerate) from the Jacobian of the
    weighted residual with respect to the physical parameters (see the module
    docstring). Never NaN: undetermined parameters get stderr inf and a correlation row
    of 0 (1 on the diagonal)."""
    j = np.asarray(jac, np.float64)
    n = j.shape[1]
    h = j.T @ j
    d = np.sqrt(np.clip(np.diag(h), 0, None))
    live = d > 0
    dd = np.where(live, d, 1.0)
    hn = np.where(np.outer(live, live), h / np.outer(dd, dd), 0.0)
    lam, vec = np.linalg.eigh(hn)
    top = max(float(lam.max()), 0.0) if n else 0.0
    good = lam > RANK_RTOL * top if top > 0 else np.zeros(n, bool)
    rank = int(np.count_nonzero(good))
    low = float(lam.min()) if n else 0.0
    condition = float(top / low) if low > 0 and top > 0 else math.inf
    inv = np.where(good, 1 / np.where(good, lam, 1.0), 0.0)
    cov_n = (vec * inv) @ vec.T
    lost = np.sum(vec[:, ~good] ** 2, axis=1) if n else np.zeros(0)
    undetermined = (~live) | (lost > 0.01)
    var = np.diag(cov_n) / dd**2
    stderr = {nm: (math.inf if undetermined[i] else float(np.sqrt(max(var[i], 0.0))))
              for i, nm in enumerate(names)}  # fmt: skip
    s = np.sqrt(np.clip(np.diag(cov_n), 1e-300, None))
    corr = cov_n / np.outer(s, s)
    corr[undetermined, :] = 0.0
    corr[:, undetermined] = 0.0
    np.fill_diagonal(corr, 1.0)
    corr = np.clip(np.nan_to_num(corr), -1.0, 1.0)
    degenerate = []
    for i in np.argsort(lam):
        if top > 0 and lam[i] >= DEGENERATE_RTOL * top:
            break
        w = vec[:, i] / np.where(live, dd, 1.0)  # back to physical units
        w = w / max(float(np.max(np.abs(w))), 1e-300)
        combo = {nm: float(w[k]) for k, nm in enumerate(names) if abs(w[k]) > 0.05}
        degenerate.append((float(max(lam[i], 0.0)), combo))
    for k, nm in enumerate(names):  # parameters without any effect on the image
        if not live[k] and not any(nm in c for _, c in degenerate):
            degenerate.append((0.0, {nm: 1.0}))
    return stderr, corr, rank, condition, tuple(degenerate)


def _ssim(target, model, used) -> float:
    t = np.where(used, target, model)
    rng = float(np.ptp(t[np.isfinite(t)])) if np.isfinite(t).any() else 0.0
    side = min(t.shape)
    if rng <= 0 or side < 3:
        return 0.0
    win = min(7, side if side % 2 else side - 1)
    v = float(structural_similarity(t, np.asarray(model, np.float64), win_size=win,
                                    data_range=rng))  # fmt: skip
    return v if math.isfinite(v) else 0.0


def _free_list(p: _Problem, spec: FitSpec, background_scale: float) -> tuple[Free, ...]:
    typical = {"background": background_scale}
    free = [build_free(p.scene, fp, typical) for fp in spec.free]
    listed = {f.name for f in free}
    for n in spec.observation.free_names():
        if n not in listed:
            # initialised from the image later (with_init)
            free.append(build_free(p.scene, FreeParameter(n, 0.0), typical))
    return tuple(free)


def fit(
    scene,
    target: np.ndarray,
    spec: FitSpec,
    *,
    mask: np.ndarray | None = None,
    target_pitch_mm: float | None = None,
    target_centre_px: tuple[float, float] | None = None,
    progress: Callable[[dict], None] | None = None,
    sigma: np.ndarray | None = None,
) -> FitResult:
    """Fit `spec.free` (scene paths and nuisance names) to `target`.

    Args:
        scene: the `jaxbokeh.scene.Scene` to fit (its dtype sets the fit's).
        target: (H, W) image in its own units (encoded values in [0, 1] for srgb/gamma).
        spec: the `FitSpec` (free parameters, observation model, solver, schedule, starts).
        mask: optional bool (H, W), True = used (saturated and NaN pixels are dropped too).
        target_pitch_mm: the target's pixel pitch (None: the target grid is the sensor's,
            same shape required).
        target_centre_px: (x, y) index coordinates where the sensor centre lands (None:
            the target's middle).
        progress: called after every solver step with dict(stage, step, loss, step_norm,
            start).
        sigma: optional per-pixel noise sigma in target units (None: the noise model).

    Returns:
        A `FitResult` (host values, never NaN).
    """
    t_start = time.perf_counter()
    target = np.asarray(target, np.float64)
    if target.ndim != 2:
        raise ValueError(f"target: expected a (H, W) image, got shape {target.shape}")
    pitch, centre = _grid(scene, target.shape, target_pitch_mm, target_centre_px)
    o = spec.observation
    used = saturation_mask(target, o.clip)
    if mask is not None:
        mask = np.asarray(mask, bool)
        if mask.shape != target.shape:
            raise ValueError(f"mask: shape {mask.shape} differs from the target's {target.shape}")
        used &= mask
    if not used.any():
        raise ValueError("target: no usable pixel (all masked, saturated or NaN)")
    lin = decode_target(np.where(np.isfinite(target), target, 0.0), o.response, o.gamma)
    est = estimate_noise(np.where(used, lin, np.nan), used)
    noise = NoiseEstimate(est.background, est.read_noise if o.read_noise is None else o.read_noise,
                          est.gain if o.gain is None else o.gain,
                          est.gain_estimated and o.gain is None)  # fmt: skip
    if sigma is None:
        sigma = noise_sigma(target, noise, response=o.response, gamma=o.gamma)
    else:
        sigma = np.asarray(sigma, np.float64)
        if sigma.shape != target.shape or not np.all(sigma[used] > 0):
            raise ValueError("sigma: expected positive values of the target's shape")
    p = _Problem(scene, np.where(np.isfinite(target), target, 0.0), spec, used, sigma, pitch,
                 centre)  # fmt: skip
    schedule = spec.schedule or (Stage(scene.rays),)
    p.free = _free_list(p, spec, max(noise.read_noise, 1e-3 * float(np.ptp(lin[used])), 1e-12))
    given = _nuisance_values(o)
    given.update({fp.path: fp.init for fp in spec.free if fp.path in NUISANCE})
    start_values = _initial_nuisance(p, given, noise, schedule[0].rays, lin)
    listed = {fp.path: fp.init for fp in spec.free}
    p.free = tuple(f if f.name in listed else f.with_init(start_values[f.name]) for f in p.free)
    p.fixed = {n: float(v) for n, v in start_values.items() if n in NUISANCE}
    fixed_out = {n: p.fixed[n] for n in NUISANCE if n not in p.names}
    init_out = {f.name: f.init for f in p.free}

    if not any(f.base for f in p.free):  # the render is a constant: made once, outside jit
        for st in schedule:
            p.render({}, st.rays)
    affine = spec.solver == "lbfgsb"
    solve_dtype = jnp.result_type(float)  # y and the residual (cast to the scene's inside)
    solvers = []
    for st in schedule:
        args = p.arrays(st.bin)
        bounds = None
        if affine:
            lo = [(-1e12 if f.bounds is None else (f.bounds[0] - f.init) / f.scale) for f in p.free]
            hi = [(1e12 if f.bounds is None else (f.bounds[1] - f.init) / f.scale) for f in p.free]
            bounds = (jnp.asarray(lo, solve_dtype), jnp.asarray(hi, solve_dtype))
        fn = p.residual_fn(st.rays, st.bin, affine)
        solvers.append((st, args, make_solver(spec.solver, fn, int(args[0].size), solve_dtype,
                                              rtol=spec.rtol, atol=spec.atol,
                                              bounds=bounds)))  # fmt: skip

    def internal(x):
        if affine:
            return np.asarray([(xi - f.init) / f.scale for xi, f in zip(x, p.free, strict=True)])
        return np.asarray([f.to_internal(xi) for xi, f in zip(x, p.free, strict=True)])

    def physical(u):
        if affine:
            return np.asarray([f.init + f.scale * ui for ui, f in zip(u, p.free, strict=True)])
        return np.asarray([float(f.to_physical(ui)) for ui, f in zip(u, p.free, strict=True)])

    best = None
    for k, x0 in enumerate(_starts(p.free, spec)):
        u = jnp.asarray(internal(x0), solve_dtype)
        losses, history, reason = [], [], "max_steps"
        for i, (st, args, solver) in enumerate(solvers):
            run = solver.run(u, args, st.max_steps, progress, stage=i, start=k)
            u = jnp.asarray(run.y, solve_dtype)
            losses += run.loss
            reason = run.reason
            history.append({"rays": st.rays, "bin": st.bin, "steps": len(run.loss),
                            "loss": run.final_loss, "seconds": run.seconds,
                            "reason": run.reason})  # fmt: skip
            if run.reason == "diverged":
                break
        final = losses[-1] if losses else math.inf
        rank = (reason == "diverged", final)
        if best is None or rank < best[0]:
            best = (rank, np.asarray(u), losses, history, reason)
    _, u, losses, history, reason = best

    x = physical(u)
    names = p.names
    rays = schedule[-1].rays
    values = {n: float(v) for n, v in zip(names, x, strict=True)}
    t_full, w_full = p.arrays(1)

    @eqx.filter_jit
    def jacobian(xv):
        def weighted(xv):
            m = p.model(dict(zip(names, xv, strict=True)), rays, 1)
            return ((t_full - m) * w_full).ravel(), m

        return jax.jacfwd(weighted, has_aux=True)(xv)

    jac, model = (np.asarray(a) for a in jacobian(jnp.asarray(x, p.dtype)))
    jac = np.nan_to_num(jac, nan=0.0, posinf=0.0, neginf=0.0)
    stderr, corr, rank, condition, degenerate = laplace(jac, names)
    residual = np.where(used, (p.target - model) / sigma, 0.0)
    residual = np.nan_to_num(residual)
    n_used = int(np.count_nonzero(used))
    chi2 = float(np.sum(residual**2)) / max(n_used - len(names), 1)
    fitted = with_parameters(scene, scene_values(scene, p.free, values))
    return FitResult(
        values=values, stderr=stderr, fixed=fixed_out, names=names, correlation=corr,
        converged=reason == "converged", reason=reason, steps=len(losses),
        loss=tuple(losses), chi2_dof=chi2 if math.isfinite(chi2) else math.inf,
        ssim=_ssim(target, model, used), rank=rank, condition=condition,
        degenerate=degenerate, model=model, residual=residual, mask=used, scene=fitted,
        seconds=time.perf_counter() - t_start, history=tuple(history), init=init_out,
        noise=noise,
    )  # fmt: skip
