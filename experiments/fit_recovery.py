"""Does the fit recover the truth? Synthetic photographs of known scenes, fitted back.

For each lens (a render config with a grinder and a fixed FrFT order, `lenses:`), the truth
is the config's scene with the `free` parameters at their `truth` values. Its clean image
comes from another path than the fitted model (`jaxbokeh.study.reference_image`: float64,
`oversample` x the rays per side, a ray histogram with analytic grinder slopes in place of
the triangle rasterizer through normal maps, then the FrFT ringing). Per seed it is
photographed (`jaxbokeh.study.degrade`: unknown exposure, shot and read noise, ~5% of the
lit pixels saturated, a sub-pixel shift and a 1 degree rotation, 8-bit sRGB), written as
a JPEG of quality `jpeg_quality` and read back (OpenImageIO), and fitted with
`jaxbokeh.fitting.fit` from a start whose scene parameters are the truth times
(1 + u), u uniform in +-`perturbation` (inside the bounds); the nuisance parameters
(exposure, background, shift, rotation) start from the image (the fit's own
initialisation). The model is the config's scene in `dtype` at its own rays.

Per fit: recovered / true of every free parameter, the nuisances against the truth of
the degradation, converged, steps, wall time, final cost, chi2/dof and the Gauss-Newton
rank, condition number and near-null combinations (`FitResult`). The `solvers` are
compared on the first `solver_seeds` seeds of every lens (the same targets and starts):
success rate (converged and every identifiable parameter within 10%), iterations, wall
time, final cost. A parameter is reported as not identifiable when it carries more than
`degenerate_weight` of a near-null combination in most fits of that lens.

    python experiments/fit_recovery.py [configs/experiments/fit_recovery.yaml] [--out DIR]

Writes fit_recovery.json, fit_recovery.md, fit_recovery.png, fit_solvers.md and
fit_solvers.png into `out_dir` (and fit_recovery_partial.json after every fit). With
`merge` (directories of earlier runs, e.g. one per solver run side by side) it fits
nothing and reports their fit_recovery_partial.json together. `time_budget_s` stops
starting new seeds once spent (the report says how many ran); it is per lens, the
reference image included.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time

import common

DEFAULTS = dict(
    lenses=[
        dict(name="canon_rf50_hex", config="configs/fit/recovery/canon_rf50_hex.yaml"),
        dict(name="sony_fe55", config="configs/fit/recovery/sony_fe55.yaml"),
    ],
    free=[
        dict(path="frft.alpha", truth=0.08, bounds=[0.02, 0.3]),
        dict(path="grinder.ring_amplitude", truth=12.0, bounds=[1.0, 50.0]),
    ],
    observation=dict(exposure="fit", background="fit", shift="fit", rotation_deg="fit"),
    seeds=20,
    perturbation=0.3,
    solver="levenberg_marquardt",  # the recovery distributions
    solvers=["levenberg_marquardt", "gauss_newton", "dogleg", "bfgs", "lbfgsb"],
    solver_seeds=3,  # seeds per lens on which every solver runs
    max_steps=40,
    rays=None,  # the fitted model's rays per side (None: the config's)
    pixels=None,  # sensor pixels per side (None: the config's; else re-aimed)
    resolution=None,  # grinder normal maps of the model (None: the config's)
    oversample=4,  # the target's rays per side, x the model's
    dtype="float32",  # the fitted model
    camera=dict(
        peak_electrons=[2000.0, 20000.0],
        background_electrons=20.0,
        read_noise_electrons=5.0,
        saturated_fraction=0.05,
        max_shift_px=0.5,
        rotation_deg=1.0,
    ),  # fmt: skip
    jpeg_quality=85,
    within=[0.05, 0.10],  # the goal: median within 5%, 90% of seeds within 10%
    degenerate_weight=0.3,
    time_budget_s=None,  # per lens (None: every seed)
    note=[],  # lines added to both reports (what the run could not show)
    merge=[],  # directories of earlier runs' fit_recovery_partial.json: report them, fit nothing
    x64=True,  # the reference traces in float64
)

NUISANCE_TRUTH = ("exposure", "background", "shift_x_px", "shift_y_px", "rotation_deg")


def _spec(cfg, inits, solver):
    from jaxbokeh.fitting import FitSpec, FreeParameter, ObservationSpec, Stage

    o = cfg["observation"]
    obs = ObservationSpec(
        exposure=o.get("exposure", "fit"), background=o.get("background", "fit"),
        shift_px=o.get("shift", "fit"), rotation_deg=o.get("rotation_deg", "fit"),
        response="srgb",
    )  # fmt: skip
    free = tuple(
        FreeParameter(f["path"], inits[f["path"]], tuple(f["bounds"])) for f in cfg["free"]
    )
    stage = Stage(rays=int(cfg["rays"]), bin=1, max_steps=int(cfg["max_steps"]))
    return FitSpec(free=free, observation=obs, solver=solver, schedule=(stage,))


def _perturbed(cfg, rng):
    """Start values: truth x (1 + u), u in +-perturbation, kept inside the bounds."""
    out = {}
    for f in cfg["free"]:
        lo, hi = f["bounds"]
        v = f["truth"] * (1 + rng.uniform(-cfg["perturbation"], cfg["perturbation"]))
        pad = 1e-3 * (hi - lo)
        out[f["path"]] = float(min(max(v, lo + pad), hi - pad))
    return out


def _target(clean, rng, camera, quality, tmp):
    """Degrade, JPEG round trip through OpenImageIO; (target in [0, 1], truth)."""
    import numpy as np

    from jaxbokeh.io import read_image, write_jpeg_codes
    from jaxbokeh.study import degrade

    shot = degrade(clean, rng, camera)
    path = f"{tmp}/target.jpg"
    write_jpeg_codes(path, shot.codes, quality=quality)
    target = np.asarray(read_image(path), np.float64)
    return target, shot.truth


def _record(res, truth_free, truth_obs, seconds):
    """One fit as plain numbers."""
    import numpy as np

    rec = dict(
        converged=bool(res.converged), reason=str(res.reason), steps=int(res.steps),
        seconds=float(seconds), cost=float(res.loss[-1]) if res.loss else math.nan,
        chi2_dof=float(res.chi2_dof), ssim=float(res.ssim), rank=int(res.rank),
        condition=float(res.condition), names=list(res.names),
        degenerate=[[float(e), {k: float(w) for k, w in c.items()}] for e, c in res.degenerate],
    )  # fmt: skip
    rec["ratio"] = {p: float(res.values[p] / t) for p, t in truth_free.items()}
    rec["value"] = {p: float(res.values[p]) for p in truth_free}
    rec["stderr"] = {p: float(res.stderr[p]) for p in truth_free}
    rec["nuisance"] = {}
    for name, t in truth_obs.items():
        v = res.values.get(name, res.fixed.get(name))
        if v is not None:
            rec["nuisance"][name] = dict(value=float(v), truth=float(t))
    rec["finite"] = bool(all(np.isfinite(v) for v in rec["value"].values()))
    return rec


def _load(path, dtype, cfg):
    """The render config's scene, with the experiment's `pixels` (the sensor re-aimed
    around the probed spot), `rays` and normal-map `resolution` where given."""
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.io import write_render_config

    scene = jb.load_scene(path, dtype=jnp.dtype(dtype), rays=cfg["rays"])
    if cfg["pixels"] is None and cfg["resolution"] is None:
        return scene
    mapping = scene.to_config()
    if cfg["pixels"] is not None:
        mapping["sensor"] = {"pixels": int(cfg["pixels"])}
        mapping.pop("entrance_window_mm")
    if cfg["resolution"] is not None:
        mapping["grinder"]["resolution"] = int(cfg["resolution"])
    with tempfile.TemporaryDirectory() as tmp:
        return jb.load_scene(write_render_config(mapping, f"{tmp}/scene.yaml"),
                             dtype=jnp.dtype(dtype))  # fmt: skip


def _lens_setup(cfg, lens_cfg):
    """(model scene, clean reference image, truth values of the free paths)."""
    from jaxbokeh.study import reference_image

    path = common.ROOT / lens_cfg["config"]
    truth = {f["path"]: float(f["truth"]) for f in cfg["free"]}
    model = _load(path, cfg["dtype"], cfg).with_parameters(truth)
    t0 = time.perf_counter()  # the same sensor and window, cast to float64 by the reference
    clean, flux = reference_image(model, oversample=int(cfg["oversample"]))
    common.log(f"{lens_cfg['name']}: reference {clean.shape} from "
               f"{cfg['oversample'] * model.rays}^2 rays, flux {flux:.4g}, "
               f"{time.perf_counter() - t0:.1f} s")  # fmt: skip
    return model, clean, truth


def _fit_one(model, target, cfg, inits, solver):
    from jaxbokeh.fitting import fit

    t0 = time.perf_counter()
    res = fit(model, target, _spec(cfg, inits, solver))
    return res, time.perf_counter() - t0


def run(cfg, budget_s=None, partial=None):
    import numpy as np

    from jaxbokeh.study import CameraModel

    cam = dict(cfg["camera"])
    cam["peak_electrons"] = tuple(cam["peak_electrons"])
    camera = CameraModel(**cam)
    out = {}
    for li, lens_cfg in enumerate(cfg["lenses"]):
        t_start = time.perf_counter()
        model, clean, truth = _lens_setup(cfg, lens_cfg)
        if cfg["rays"] is None:
            cfg = {**cfg, "rays": model.rays}
        fits, solver_runs = [], []
        for seed in range(int(cfg["seeds"])):
            if budget_s is not None and time.perf_counter() - t_start > budget_s:
                common.log(f"time budget spent: {seed} seeds of {lens_cfg['name']}")
                break
            rng = np.random.default_rng([li, seed])
            with tempfile.TemporaryDirectory() as tmp:
                target, tt = _target(clean, rng, camera, int(cfg["jpeg_quality"]), tmp)
            inits = _perturbed(cfg, rng)
            truth_obs = {k: getattr(tt, k) for k in NUISANCE_TRUTH}
            solvers = cfg["solvers"] if seed < int(cfg["solver_seeds"]) else [cfg["solver"]]
            for solver in dict.fromkeys([cfg["solver"], *solvers]):
                res, sec = _fit_one(model, target, cfg, inits, solver)
                rec = _record(res, truth, truth_obs, sec)
                rec |= dict(seed=seed, solver=solver, init=inits,
                            saturated_fraction=tt.saturated_fraction,
                            peak_electrons=tt.peak_electrons)  # fmt: skip
                if solver == cfg["solver"]:
                    fits.append(rec)
                if seed < int(cfg["solver_seeds"]):
                    solver_runs.append(rec)
                if partial is not None:  # every fit so far, in case a later one fails
                    done = {**{k: v["fits"] for k, v in out.items()}, lens_cfg["name"]: fits}
                    runs = {**{k: v["solver_runs"] for k, v in out.items()},
                            lens_cfg["name"]: solver_runs}  # fmt: skip
                    common.write_json(partial, dict(fits=done, solver_runs=runs))
                common.log(f"{lens_cfg['name']} seed {seed} {solver}: "
                           + ", ".join(f"{p.split('.')[-1]} {r:.3f}" for p, r in
                                       rec["ratio"].items())
                           + f"; steps {rec['steps']}, {sec:.0f} s, cost {rec['cost']:.4g}, "
                           f"converged {rec['converged']}, rank {rec['rank']}/"
                           f"{len(rec['names'])}")  # fmt: skip
        out[lens_cfg["name"]] = dict(config=lens_cfg["config"], truth=truth, fits=fits,
                                     solver_runs=solver_runs, clean=clean)  # fmt: skip
    return out


def merged(cfg):
    """The fits of earlier runs (`merge`: directories holding fit_recovery_partial.json),
    as `run` returns them: the recovery fits of `solver`, every solver run once per
    (seed, solver); no clean image (the figure leaves that panel empty)."""
    import json

    truth = {f["path"]: float(f["truth"]) for f in cfg["free"]}
    out = {lens["name"]: dict(config=lens["config"], truth=truth, fits=[], solver_runs=[],
                              clean=None) for lens in cfg["lenses"]}  # fmt: skip
    seen = set()
    for d in cfg["merge"]:
        path = common.ROOT / d / "fit_recovery_partial.json"
        if not path.is_file():
            common.log(f"merge: {d}: no fit_recovery_partial.json (that run fitted nothing)")
            continue
        part = json.loads(path.read_text())
        for lens, recs in part["solver_runs"].items():
            for r in recs:
                if lens in out and (lens, r["seed"], r["solver"], "s") not in seen:
                    seen.add((lens, r["seed"], r["solver"], "s"))
                    out[lens]["solver_runs"].append(r)
        for lens, recs in part["fits"].items():
            for r in recs:
                key = (lens, r["seed"], r["solver"], "f")
                if lens in out and r["solver"] == cfg["solver"] and key not in seen:
                    seen.add(key)
                    out[lens]["fits"].append(r)
    for r in out.values():
        r["fits"].sort(key=lambda f: f["seed"])
    return out


# ---- summaries -----------------------------------------------------------------------------


def _not_identifiable(fits, paths, weight):
    """Paths carrying more than `weight` (squared eigenvector component) of a near-null
    combination in more than half of the fits."""
    counts = dict.fromkeys(paths, 0)
    for f in fits:
        hit = set()
        for _, comb in f["degenerate"]:
            for name, w in comb.items():
                if name in counts and w * w > weight:
                    hit.add(name)
        for name in hit:
            counts[name] += 1
    return [p for p, c in counts.items() if fits and c > len(fits) / 2]


def summarise(result, cfg):
    import numpy as np

    lo, hi = cfg["within"]
    summary = {}
    for lens, r in result.items():
        fits = r["fits"]
        paths = list(r["truth"])
        bad = _not_identifiable(fits, paths, cfg["degenerate_weight"])
        per = {}
        for p in paths:
            x = np.array([f["ratio"][p] for f in fits])
            if not x.size:
                continue
            dev = np.abs(x - 1)
            per[p] = dict(
                median=float(np.median(x)), p05=float(np.percentile(x, 5)),
                p95=float(np.percentile(x, 95)), within_hi=float(np.mean(dev <= hi)),
                within_lo=float(np.mean(dev <= lo)), identifiable=p not in bad,
                goal_met=bool(abs(np.median(x) - 1) <= lo and np.mean(dev <= hi) >= 0.9),
            )  # fmt: skip
        nuis = {}
        for name in NUISANCE_TRUTH:
            pairs = [f["nuisance"][name] for f in fits if name in f["nuisance"]]
            if pairs:
                err = np.array([q["value"] - q["truth"] for q in pairs])
                rel = np.array([q["value"] / q["truth"] for q in pairs if q["truth"] != 0])
                ratio = float(np.median(rel)) if rel.size else None
                nuis[name] = dict(median_error=float(np.median(err)),
                                  max_abs_error=float(np.max(np.abs(err))),
                                  median_ratio=ratio)  # fmt: skip
        summary[lens] = dict(
            seeds=len(fits), parameters=per, nuisance=nuis, not_identifiable=bad,
            converged=float(np.mean([f["converged"] for f in fits])) if fits else None,
            rank=[f["rank"] for f in fits], condition=[f["condition"] for f in fits],
            fitted=len(fits[0]["names"]) if fits else 0,
            near_null=[[e, {k: w for k, w in c.items() if w * w > 0.05}]
                       for e, c in fits[0]["degenerate"]] if fits else [],
            median_seconds=float(np.median([f["seconds"] for f in fits])) if fits else None,
        )  # fmt: skip
    return summary


def solver_table(result, cfg, bad_by_lens):
    """Per solver over every lens's solver seeds: success, steps, seconds, cost."""
    import numpy as np

    hi = cfg["within"][1]
    rows = {}
    for lens, r in result.items():
        runs = r["solver_runs"]
        best = {}
        for f in runs:
            best[f["seed"]] = min(best.get(f["seed"], math.inf), f["cost"])
        for f in runs:
            ok_params = all(abs(v - 1) <= hi for p, v in f["ratio"].items()
                            if p not in bad_by_lens[lens])  # fmt: skip
            row = rows.setdefault(f["solver"], dict(n=0, converged=0, success=0, steps=[],
                                                    seconds=[], cost_rel=[]))  # fmt: skip
            row["n"] += 1
            row["converged"] += f["converged"]
            row["success"] += bool(f["converged"] and ok_params)
            row["steps"].append(f["steps"])
            row["seconds"].append(f["seconds"])
            b = best[f["seed"]]
            row["cost_rel"].append(f["cost"] / b if b > 0 else math.nan)
    out = {}
    for s, row in rows.items():
        out[s] = dict(fits=row["n"], converged_rate=row["converged"] / row["n"],
                      success_rate=row["success"] / row["n"],
                      median_steps=statistics.median(row["steps"]),
                      median_seconds=statistics.median(row["seconds"]),
                      median_cost_over_best=float(np.nanmedian(row["cost_rel"])),
                      max_cost_over_best=float(np.nanmax(row["cost_rel"])))  # fmt: skip
    return out


# ---- figures -------------------------------------------------------------------------------


def recovery_figure(result, path):
    from matplotlib.figure import Figure

    lenses = list(result)
    paths = list(next(iter(result.values()))["truth"])
    fig = Figure(figsize=(3.2 + 2.2 * len(paths), 3.4 * len(lenses)))
    axes = fig.subplots(len(lenses), 2, squeeze=False,
                        gridspec_kw=dict(width_ratios=[1.0, 0.6 * len(paths)]))  # fmt: skip
    for row, lens in zip(axes, lenses, strict=True):
        if result[lens]["clean"] is not None:
            row[0].imshow(result[lens]["clean"], cmap="magma")
            row[0].set_title(f"{lens}: clean reference", fontsize=9)
        row[0].axis("off")
        data = [[f["ratio"][p] for f in result[lens]["fits"]] for p in paths]
        ax = row[1]
        ax.axhspan(0.9, 1.1, color="0.92")
        ax.axhspan(0.95, 1.05, color="0.82")
        ax.axhline(1.0, color="k", lw=0.8)
        if all(data):
            ax.boxplot(data, whis=(5, 95), showfliers=True)
        ax.set_xticks(range(1, len(paths) + 1), [p.split(".")[-1] for p in paths], fontsize=8)
        ax.set_ylabel("recovered / true")
        ax.set_title(f"{lens}: {len(result[lens]['fits'])} seeds (bands: 5%, 10%)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def solver_figure(table, path):
    from matplotlib.figure import Figure

    names = list(table)
    fig = Figure(figsize=(11, 3))
    axes = fig.subplots(1, 4)
    for ax, key, label in zip(axes, ["success_rate", "median_steps", "median_seconds",
                                      "median_cost_over_best"],
                              ["success rate", "median steps", "median wall s",
                               "median cost / best"], strict=True):  # fmt: skip
        ax.bar(range(len(names)), [table[n][key] for n in names], color="C0")
        ax.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize=7)
        ax.set_title(label, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _md_recovery(summary, cfg, meta, notes):
    lo, hi = cfg["within"]
    lines = ["# Fit recovery from synthetic photographs", "",
             *notes, ""]  # fmt: skip
    for lens, s in summary.items():
        lines += [
            f"## {lens} ({s['seeds']} seeds of {cfg['seeds']}; converged {s['converged']:.0%})"
            if s["seeds"]
            else f"## {lens}: no fit ran",
            "",
        ]
        if not s["seeds"]:
            continue
        rows = []
        for p, d in s["parameters"].items():
            rows.append((p, f"{d['median']:.4f}", f"{d['p05']:.3f} - {d['p95']:.3f}",
                         f"{d['within_lo']:.0%}", f"{d['within_hi']:.0%}",
                         "yes" if d["identifiable"] else "NO",
                         ("met" if d["goal_met"] else "not met") if d["identifiable"]
                         else "not claimed"))  # fmt: skip
        lines += common.table(
            ["parameter", "median rec/true", "5-95%", f"within {lo:.0%}", f"within {hi:.0%}",
             "identifiable", "goal"], rows, right=5)  # fmt: skip
        lines += ["", "Nuisances (fitted - true):", ""]
        lines += common.table(
            ["name", "median error", "max abs error", "median ratio"],
            [(k, f"{v['median_error']:.4g}", f"{v['max_abs_error']:.4g}",
              "" if v["median_ratio"] is None else f"{v['median_ratio']:.4f}")
             for k, v in s["nuisance"].items()], right=1)  # fmt: skip
        conds = s["condition"]
        lines += ["", f"Gauss-Newton matrix (physical parameters, scale-free): rank "
                  f"{min(s['rank'])}-{max(s['rank'])} of {s['fitted']}; condition number "
                  f"{min(conds):.3g}-{max(conds):.3g}; not identifiable: "
                  f"{', '.join(s['not_identifiable']) or 'none'}. Median fit "
                  f"{s['median_seconds']:.0f} s.", ""]  # fmt: skip
        for e, comb in s["near_null"]:
            terms = " ".join(f"{w:+.2f} {k}" for k, w in comb.items())
            lines.append(f"- near-null combination of the first seed (eigenvalue {e:.2g}): {terms}")
        lines.append("")
    lines += [
        f"Load average at the end {meta['load_avg'][0]:.1f}; {meta['cpu']}, "
        f"{meta['cpu_count']} CPUs; whole run {meta['runtime_s']:.0f} s."
    ]
    return lines


def _md_solvers(table, cfg, meta):
    rows = [(s, str(d["fits"]), f"{d['success_rate']:.0%}", f"{d['converged_rate']:.0%}",
             f"{d['median_steps']:g}", f"{d['median_seconds']:.0f}",
             f"{d['median_cost_over_best']:.4f}", f"{d['max_cost_over_best']:.3g}")
            for s, d in table.items()]  # fmt: skip
    return [
        "# Solvers on the same synthetic photographs", "",
        f"Every solver from the same start on the first {cfg['solver_seeds']} seeds of each "
        "lens (experiments/fit_recovery.py). Success: converged and every identifiable "
        f"parameter within {cfg['within'][1]:.0%} of the truth. Cost: 0.5 sum r^2 at the "
        "end over the lowest any solver reached on that target. At most "
        f"{cfg['max_steps']} steps.", "",
        *common.table(["solver", "fits", "success", "converged", "median steps",
                       "median wall s", "median cost / best", "max cost / best"], rows,
                      right=7),  # fmt: skip
        "", f"Load average at the end {meta['load_avg'][0]:.1f}; {meta['cpu']}, "
        f"{meta['cpu_count']} CPUs (shared: read the wall times as ranges).",
    ]  # fmt: skip


def main(argv=None) -> int:
    run_ = common.start("fit_recovery", DEFAULTS, argv, __doc__, blocks=("camera",))
    cfg = run_.config
    for f in cfg["free"]:
        common.check_block(f, dict(path=common.REQUIRED, truth=common.REQUIRED,
                                   bounds=common.REQUIRED), "free", run_.config_path)  # fmt: skip
    run_.out_dir.mkdir(parents=True, exist_ok=True)
    if cfg["merge"]:
        result = merged(cfg)
    else:
        result = run(cfg, cfg["time_budget_s"], run_.path("fit_recovery_partial.json"))
    summary = summarise(result, cfg)
    bad = {lens: s["not_identifiable"] for lens, s in summary.items()}
    table = solver_table(result, cfg, bad)
    meta = run_.metadata(config=cfg)
    plain = {k: {kk: vv for kk, vv in v.items() if kk != "clean"} for k, v in result.items()}
    run_.write_json("fit_recovery.json", dict(summary=summary, solvers=table, lenses=plain,
                                              meta=meta))  # fmt: skip
    notes = [
        f"Targets: float64 ray histograms of {cfg['oversample']}x the model's rays per side "
        "(analytic grinder slopes, FrFT ringing), warped (sub-pixel shift, 1 degree "
        "rotation, cubic spline), exposed at an unknown peak of "
        f"{cfg['camera']['peak_electrons'][0]:g}-{cfg['camera']['peak_electrons'][1]:g} "
        f"e-, Poisson shot noise, {cfg['camera']['read_noise_electrons']:g} e- read noise, "
        f"{cfg['camera']['saturated_fraction']:.0%} of lit pixels clipped, 8-bit sRGB, "
        f"JPEG quality {cfg['jpeg_quality']} (OpenImageIO round trip). Model: "
        f"{cfg['dtype']}, {cfg['rays']}^2 rays, triangle raster through normal maps. "
        f"Starts: scene parameters perturbed by up to {cfg['perturbation']:.0%}, nuisances "
        f"from the image; solver {cfg['solver']}, at most {cfg['max_steps']} steps.",
        "",
        f"Goal (issue 16): median within {cfg['within'][0]:.0%} and 90% of seeds within "
        f"{cfg['within'][1]:.0%}, for identifiable parameters only.",
    ]
    if cfg["merge"]:
        notes += ["", "Merged from the runs in " + ", ".join(f"`{d}`" for d in cfg["merge"])
                  + " (the same targets and starts: seeded per lens and seed)."]  # fmt: skip
    extra = ["", *cfg["note"]] if cfg["note"] else []
    run_.write_markdown("fit_recovery.md", _md_recovery(summary, cfg, meta, notes) + extra)
    run_.write_markdown("fit_solvers.md", _md_solvers(table, cfg, meta) + extra)
    recovery_figure(result, run_.path("fit_recovery.png"))
    if table:
        solver_figure(table, run_.path("fit_solvers.png"))
    common.log("\n".join(_md_recovery(summary, cfg, meta, notes)))
    common.log("\n".join(_md_solvers(table, cfg, meta)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
