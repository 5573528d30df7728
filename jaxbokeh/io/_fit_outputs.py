"""The files of a fit (`jaxbokeh fit CONFIG --out DIR`), all written at once, atomically.

    DIR/params.json          the fitted values and their Laplace (Gauss-Newton) errors
    DIR/fitted_render.yaml   the fitted scene as a render config (`jaxbokeh render` draws it)
    DIR/model.exr, .png      the model on the target grid (target units; EXR signed float32)
    DIR/residual.exr, .png   (target - model) / sigma, 0 where masked (PNG: blue - / red +)
    DIR/fit.png              target | model | residual | radial profiles about the disc centre
    DIR/loss.png             the loss after each solver step, stage by stage

params.json (strict JSON: never NaN or Infinity):

    {"parameters": {name: {"value": v, "stderr": s}},   # scene paths and nuisance names
     "converged": bool, "chi2_dof": x, "ssim": y,
     "reason": why the solver stopped, "steps": solver steps (all stages),
     "fixed": {nuisance name: value held fixed or taken from the image},
     "init": {fitted name: start value}, "noise": {"background", "read_noise", "gain",
     "gain_estimated"} (the noise model of the weights),
     "correlation": {"names": [...], "matrix": [[...]]},
     "rank": r, "condition": c, "degenerate": [{"eigenvalue": e, "combination": {name: w}}],
     "loss": [...], "history": [{"rays", "bin", "steps", "loss", "seconds"}, ...],
     "seconds": wall time, "config": the fit config, "target": the target file,
     "defocus_sign": 1 | -1, "fitted_render": "fitted_render.yaml" or null,
     "fitted_render_problem": why it is null (a changed lens has no render config) or null}

null stands for a number the fit does not determine: a `stderr` of a parameter the
Gauss-Newton matrix cannot constrain (infinite: it is named in `degenerate`), a correlation
with such a parameter, an infinite condition number, a loss that was not finite (a diverged
step). No other sentinel is used.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib

import numpy as np

from jaxbokeh.io._errors import OutputError
from jaxbokeh.io._image import write_exr, write_png_codes
from jaxbokeh.io._outputs import atomic_paths, check_output_dir, strict_json

__all__ = [
    "FIT_OUTPUTS",
    "disc_centre",
    "fit_figure",
    "fit_output_paths",
    "loss_figure",
    "params_mapping",
    "radial_profile",
    "write_fit_outputs",
]

FIT_OUTPUTS = ("params.json", "fitted_render.yaml", "model.exr", "model.png", "residual.exr",
               "residual.png", "fit.png", "loss.png")  # fmt: skip
DPI = 110


def fit_output_paths(out_dir) -> dict[str, pathlib.Path]:
    """{file name: path} of `FIT_OUTPUTS` in `out_dir`, checked before any work: `out_dir`
    is (or can be made) a writable directory, and no output is a directory."""
    out = check_output_dir(out_dir, "--out")
    paths = {name: out / name for name in FIT_OUTPUTS}
    for path in paths.values():
        if path.is_dir():
            raise OutputError(f"{path}: output file is a directory")
    return paths


def _number(x):
    """A float for JSON, None where it is not finite."""
    x = float(x)
    return x if math.isfinite(x) else None


def _jsonable(value):
    """NumPy / JAX scalars and arrays as Python numbers and lists (inside dicts, lists)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    if hasattr(value, "tolist"):
        return _jsonable(value.tolist())
    return str(value)


def _noise(noise) -> dict | None:
    """The noise model of the weights (`NoiseEstimate`: a dataclass) as a mapping."""
    if noise is None or not dataclasses.is_dataclass(noise):
        return None
    return _jsonable(dataclasses.asdict(noise))


def params_mapping(result, config=None) -> dict:
    """The params.json mapping of a `FitResult` (module docstring), strict JSON."""
    names = list(result.names)
    corr = np.asarray(result.correlation, np.float64).reshape(len(names), len(names))
    out = {
        "parameters": {k: {"value": _number(v), "stderr": _number(result.stderr.get(k, math.inf))}
                       for k, v in result.values.items()},
        "converged": bool(result.converged),
        "chi2_dof": _number(result.chi2_dof),
        "ssim": _number(result.ssim),
        "reason": str(result.reason),
        "steps": int(result.steps),
        "fixed": {k: _number(v) for k, v in result.fixed.items()},
        "init": {k: _number(v) for k, v in getattr(result, "init", {}).items()},
        "noise": _noise(getattr(result, "noise", None)),
        "correlation": {"names": names, "matrix": [[_number(v) for v in row] for row in corr]},
        "rank": int(result.rank),
        "condition": _number(result.condition),
        "degenerate": [{"eigenvalue": _number(e), "combination": {k: _number(w) for k, w in
                        combo.items()}} for e, combo in result.degenerate],
        "loss": [_number(v) for v in result.loss],
        "history": [_jsonable(dict(h)) for h in result.history],
        "seconds": _number(result.seconds),
        "config": None if config is None else str(config.path),
        "target": None if config is None else str(config.target.file),
        "defocus_sign": None if config is None else int(config.defocus_sign),
    }  # fmt: skip
    return strict_json(out)


def radial_profile(image, centre, mask=None) -> tuple[np.ndarray, np.ndarray]:
    """(r, mean): the azimuthal mean of `image` in rings 1 px wide about `centre` (x, y) px
    (pixel centres at integers), over the pixels where `mask` is True; NaN in empty rings."""
    a = np.asarray(image, np.float64)
    y, x = np.indices(a.shape)
    r = np.hypot(x - centre[0], y - centre[1])
    use = np.ones(a.shape, bool) if mask is None else np.asarray(mask, bool)
    k = np.floor(r[use]).astype(int)
    n = int(np.floor(r.max())) + 1
    total = np.bincount(k, a[use], minlength=n)
    count = np.bincount(k, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return np.arange(n) + 0.5, mean


def disc_centre(image) -> tuple[float, float]:
    """The flux-weighted centroid (x, y) px of `image` above its median (the disc's centre
    for a bokeh disc on a flat background); the image centre for an empty image."""
    a = np.asarray(image, np.float64)
    w = np.clip(a - np.median(a), 0, None)
    total = w.sum()
    if not np.isfinite(total) or total <= 0:
        return ((a.shape[1] - 1) / 2, (a.shape[0] - 1) / 2)
    y, x = np.indices(a.shape)
    return (float((w * x).sum() / total), float((w * y).sum() / total))


def _display_range(target) -> tuple[float, float]:
    t = np.asarray(target, np.float64)
    lo, hi = float(np.percentile(t, 0.5)), float(np.percentile(t, 99.9))
    return (lo, hi if hi > lo else lo + 1.0)


def _grey_codes(image, lo: float, hi: float) -> np.ndarray:
    v = np.clip((np.asarray(image, np.float64) - lo) / (hi - lo), 0, 1)
    return np.rint(255 * v).astype(np.uint8)[..., None]


def _residual_limit(residual, mask) -> float:
    r = np.abs(np.asarray(residual, np.float64))
    r = r[mask] if mask is not None and mask.any() else r.ravel()
    level = float(np.percentile(r, 99.5)) if r.size else 0.0
    return level if level > 0 else 1.0


def _residual_codes(residual, mask, limit: float) -> np.ndarray:
    from matplotlib import colormaps

    v = 0.5 + 0.5 * np.clip(np.asarray(residual, np.float64) / limit, -1, 1)
    rgb = colormaps["RdBu_r"](v)[..., :3]
    if mask is not None:
        rgb[~mask] = 0.5  # masked (saturated, NaN): grey
    return np.rint(255 * rgb).astype(np.uint8)


def fit_figure(target, result, title: str = ""):
    """target | model | residual | radial profiles (matplotlib `Figure`)."""
    from jaxbokeh.io._plot import _figure_class

    target = np.asarray(target, np.float64)
    model = np.asarray(result.model, np.float64)
    mask = np.asarray(result.mask, bool)
    lo, hi = _display_range(target)
    fig = _figure_class()(figsize=(16, 4.2))
    axes = fig.subplots(1, 4)
    for ax, img, name in ((axes[0], target, "target"), (axes[1], model, "model")):
        im = ax.imshow(img, cmap="gray", vmin=lo, vmax=hi, interpolation="nearest")
        ax.set_title(name, fontsize=9)
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
    limit = _residual_limit(result.residual, mask)
    res = np.where(mask, np.asarray(result.residual, np.float64), np.nan)
    im = axes[2].imshow(res, cmap="RdBu_r", vmin=-limit, vmax=limit, interpolation="nearest")
    axes[2].set_title("residual (target - model) / sigma (grey: masked)", fontsize=9)
    fig.colorbar(im, ax=axes[2], fraction=0.046, pad=0.03)
    centre = disc_centre(model)
    for img, name, style in ((target, "target", "k-"), (model, "model", "r--")):
        r, prof = radial_profile(img, centre, mask)
        axes[3].plot(r, prof, style, lw=1, label=name)
    axes[3].set_xlabel(f"radius (px) about ({centre[0]:.1f}, {centre[1]:.1f})")
    axes[3].set_ylabel("azimuthal mean (target units)")
    axes[3].set_title("radial profiles", fontsize=9)
    axes[3].legend(fontsize=8)
    for ax in axes[:3]:
        ax.set_xticks([])
        ax.set_yticks([])
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def loss_figure(result, title: str = ""):
    """The loss (0.5 sum r^2) after each solver step, stage boundaries dotted."""
    from jaxbokeh.io._plot import _figure_class

    loss = np.asarray(result.loss, np.float64)
    fig = _figure_class()(figsize=(6, 4))
    ax = fig.add_subplot()
    steps = np.arange(1, loss.size + 1)
    ok = np.isfinite(loss)
    if ok.any():
        ax.plot(steps[ok], loss[ok], "k.-", lw=1, ms=3)
        if np.all(loss[ok] > 0):
            ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no finite loss", ha="center", transform=ax.transAxes)
    done = 0
    for h in result.history[:-1]:
        done += int(h.get("steps", 0))
        ax.axvline(done + 0.5, color="0.5", ls=":", lw=1)
    ax.set_xlabel("solver step (all stages)")
    ax.set_ylabel("loss 0.5 sum r^2")
    ax.set_title(title or "loss", fontsize=9)
    fig.tight_layout()
    return fig


def _summary_title(result, config) -> str:
    where = "" if config is None else f"{pathlib.Path(config.path).name}: "
    state = "converged" if result.converged else f"not converged ({result.reason})"
    return (f"{where}{state}, {result.steps} steps; chi2/dof {result.chi2_dof:.4g}, "
            f"SSIM {result.ssim:.4f}")  # fmt: skip


def write_fit_outputs(out_dir, result, config=None, target=None) -> dict:
    """Write `FIT_OUTPUTS` into `out_dir` (module docstring) for a `FitResult`; `config`: the
    `FitConfig` (named in params.json), `target`: the fitted (H, W) target (default
    `config.target.pixels`). Everything is computed first and the files are renamed into
    place together (`atomic_paths`): an error leaves no file half-written. A fitted scene
    whose lens changed has no render config: fitted_render.yaml is then left out and
    params.json says why. Returns the params.json mapping."""
    from jaxbokeh.io._scene_io import save_scene

    paths = fit_output_paths(out_dir)
    if target is None:
        target = config.target.pixels
    target = np.asarray(target, np.float64)
    mask = np.asarray(result.mask, bool)
    params = params_mapping(result, config)
    try:
        result.scene.to_config()
        yaml_problem = None
    except ValueError as e:
        yaml_problem = str(e)
    params["fitted_render"] = None if yaml_problem else "fitted_render.yaml"
    params["fitted_render_problem"] = yaml_problem
    text = json.dumps(params, indent=2, allow_nan=False) + "\n"
    lo, hi = _display_range(target)
    limit = _residual_limit(result.residual, mask)
    title = _summary_title(result, config)
    figs = (fit_figure(target, result, title), loss_figure(result, title))
    names = [n for n in FIT_OUTPUTS if not (yaml_problem and n == "fitted_render.yaml")]
    with atomic_paths(*(paths[n] for n in names)) as tmps:
        tmp = dict(zip(names, tmps, strict=True))
        tmp["params.json"].write_text(text)
        if not yaml_problem:
            save_scene(result.scene, tmp["fitted_render.yaml"])
        write_exr(tmp["model.exr"], np.asarray(result.model, np.float32), non_negative=False)
        write_png_codes(tmp["model.png"], _grey_codes(result.model, lo, hi))
        write_exr(tmp["residual.exr"], np.asarray(result.residual, np.float32),
                  non_negative=False)  # fmt: skip
        write_png_codes(tmp["residual.png"], _residual_codes(result.residual, mask, limit))
        figs[0].savefig(os.fspath(tmp["fit.png"]), dpi=DPI, format="png")
        figs[1].savefig(os.fspath(tmp["loss.png"]), dpi=DPI, format="png")
    if yaml_problem and paths["fitted_render.yaml"].exists():  # an older fit's: not this one
        paths["fitted_render.yaml"].unlink()
    return params
