"""What a fit costs: the residual, its JVP, a full Jacobian, where the forward's time goes,
and the wall time of a whole fit (issue 16, section 5: up to 8 parameters, a 128 x 128
target, 256^2 rays, under 3 minutes on the 2-core CPU).

The scene: a shipped grinder render config (default the Canon RF 50 with its hexagonal
iris and onion rings, `configs/bokeh/canon_rf50_on_axis_grinder.yaml`) re-aimed at
`pixels` x `pixels` px, `rays`^2 rays, Fresnel ringing of a fixed FrFT order `alpha`,
`jaxbokeh.load_scene` of the config `Scene.to_config` writes back with those changes.
The target: the render at moved parameters (`truth`: relative changes), observed with a
known exposure, background and sub-pixel shift, with Poisson-Gaussian noise at `photons`
in the brightest pixel. The fit frees the `free` paths (scene paths and nuisance names).

Timed, each jit-compiled, alternating for `repeat` rounds after a compile call each:

* residual: r(theta) = (target - observe(render(scene(theta)))) / sigma, flattened;
* jvp: `jax.jvp` of r along one direction (what Levenberg-Marquardt's inner solve costs
  per Jacobian column);
* jacobian: `jax.jacfwd` of r (all free parameters at once);
* the forward's parts: maps (the grinder's normal maps, `Grinder.surfaces_for`: the render
  builds them on every call, since they depend on the grinder parameters), trace (entrance
  grid + `jaxbokeh.trace` on maps built beforehand), raster (`jaxbokeh.render.rasterize`
  of that trace), frft (`jaxbokeh.fourier.ringing`), observe (`jaxbokeh.fitting.observe`):
  shares of the residual's time.

Then `jaxbokeh.fitting.fit` from the scene's own values (the `schedule` stages), its wall
time including compilation, steps and final loss.

    python experiments/bench_fit.py [configs/experiments/bench_fit.yaml] [--out DIR]

Writes `bench_fit.json` and `bench_fit.md` into `out_dir`.
"""

from __future__ import annotations

import statistics
import tempfile
import time

import common

DEFAULTS = dict(
    config="configs/bokeh/canon_rf50_on_axis_grinder.yaml",
    pixels=128,
    rays=256,
    resolution=None,  # normal-map resolution: None keeps the config's
    alpha=0.08,
    pad=2,
    dtype="float32",
    free=[
        {"path": "grinder.ring_amplitude", "bounds": [0.0, 20.0]},
        {"path": "grinder.ring_width", "bounds": [0.2, 1.0]},
        {"path": "grinder.jitter_amplitude", "bounds": [0.0, 1.0]},
        {"path": "frft.alpha", "bounds": [0.02, 0.3]},
        {"path": "exposure"},
        {"path": "background"},
        {"path": "shift_x_px"},
        {"path": "shift_y_px"},
    ],  # fmt: skip
    truth={"grinder.ring_amplitude": 1.2, "frft.alpha": 1.1},  # factors on the scene's values
    nuisance={"exposure": 2.0, "background": 0.01, "shift_x_px": 0.3, "shift_y_px": -0.2},
    photons=20000.0,
    schedule=[{"rays": 128, "bin": 2, "max_steps": 8}, {"rays": 256, "bin": 1, "max_steps": 12}],
    solver="levenberg_marquardt",
    repeat=2,
    fit=True,
)


def _scene(cfg):
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.io import write_render_config

    dtype = jnp.dtype(cfg["dtype"])
    base = jb.load_scene(common.ROOT / cfg["config"], dtype=dtype)
    mapping = base.to_config()
    mapping["name"] = f"{mapping['name']}_fit"
    mapping["sensor"] = {"pixels": int(cfg["pixels"])}
    mapping.pop("entrance_window_mm")
    mapping["rays"] = int(cfg["rays"])
    mapping["frft"] = {"alpha": float(cfg["alpha"]), "pad": int(cfg["pad"])}
    if cfg["resolution"] is not None:
        mapping["grinder"]["resolution"] = int(cfg["resolution"])
    with tempfile.TemporaryDirectory() as tmp:
        path = write_render_config(mapping, f"{tmp}/scene.yaml")
        return jb.load_scene(path, dtype=dtype)


def _target(scene, cfg):
    import jax
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.fitting import Observation, observe

    params = scene.parameters()
    moved = {k: params[k] * f for k, f in cfg["truth"].items()}
    image = jax.jit(lambda v: jb.render_scene(scene.with_parameters(v))[0])(moved)
    image = np.asarray(image, np.float64)
    nu = dict(cfg["nuisance"])
    nu["background"] = nu["background"] * float(image.max()) * nu["exposure"]
    clean = np.asarray(observe(jax.numpy.asarray(image), Observation(**nu), sensor=scene.sensor))
    rng = np.random.default_rng(0)
    gain = clean.max() / float(cfg["photons"])
    noisy = rng.poisson(np.maximum(clean, 0) / gain) * gain
    return noisy + rng.normal(0, 2 * gain, clean.shape), moved, nu


def _call(fn, *args):
    import jax

    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    return time.perf_counter() - t0, out


def _pieces(scene, free, target, sigma):
    """The jitted functions to time: name -> (fn, args)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.fitting import NUISANCE, Observation, observe
    from jaxbokeh.fourier import ringing
    from jaxbokeh.render import entrance_grid, entrance_plane_z, rasterize
    from jaxbokeh.trace import trace

    dtype = scene.dtype
    names = [f["path"] for f in free]
    params = scene.parameters()
    x0 = jnp.asarray([float(params[n]) if n in params else (1.0 if n in ("exposure", "scale")
                      else 0.0) for n in names], dtype)  # fmt: skip
    t = jnp.asarray(target, dtype)
    w = jnp.asarray(1 / sigma, dtype)

    def residual(x):
        v = dict(zip(names, x, strict=True))
        s = scene.with_parameters({k: a for k, a in v.items() if k not in NUISANCE})
        obs = Observation(**{k: a for k, a in v.items() if k in NUISANCE})
        image = jb.render_scene(s)[0]
        return ((t - observe(image, obs, sensor=scene.sensor)) * w).reshape(-1)

    direction = jnp.asarray(np.random.default_rng(1).normal(size=len(names)), dtype)
    lens = scene.focused_lens()
    grinder = scene.grinder.surfaces_for(lens) if scene.grinder is not None else None
    n = scene.rays
    z_plane = scene.z_plane if scene.z_plane is not None else entrance_plane_z(lens)

    def traced(_):
        grid = entrance_grid(scene.light.point_light(), scene.window, n, z_plane,
                             scene.wavelength_nm, dtype)  # fmt: skip
        res = trace(lens, grid.rays, scene.solver, aperture=scene.aperture, grinder=grinder)
        pos = res.positions.reshape(n, n, 3)
        return pos, grid.weights * res.transmission.reshape(n, n), res.valid.reshape(n, n), grid

    pos, wts, ok, grid = jax.jit(traced)(0)
    raw = jax.jit(lambda p, q, o: rasterize(p, q, o, scene.sensor, cell_area=grid.cell_area))
    image = raw(pos, wts, ok)
    alpha = scene.frft.alpha
    return (
        names,
        x0,
        {
            "residual": (jax.jit(residual), (x0,)),
            "jvp": (jax.jit(lambda x: jax.jvp(residual, (x,), (direction,))), (x0,)),
            "jacobian": (jax.jit(jax.jacfwd(residual)), (x0,)),
            "maps": (eqx.filter_jit(lambda s: s.grinder.surfaces_for(s.focused_lens())), (scene,)),
            "trace": (jax.jit(lambda: traced(0)[:3]), ()),
            "raster": (raw, (pos, wts, ok)),
            "frft": (jax.jit(lambda im: ringing(im, alpha, pad=scene.frft.pad)), (image,)),
            "observe": (
                jax.jit(
                    lambda im: observe(
                        im, Observation(exposure=2.0, shift_x_px=0.3), sensor=scene.sensor
                    )
                ),
                (image,),
            ),  # fmt: skip
        },
    )


def _fit(scene, target, cfg):
    import jaxbokeh.fitting as jf

    params = scene.parameters()
    free = []
    for f in cfg["free"]:
        p = f["path"]
        init = float(params[p]) if p in params else {"exposure": 1.0, "scale": 1.0}.get(p, 0.0)
        b = f.get("bounds")
        free.append(jf.FreeParameter(p, init, None if b is None else tuple(b)))
    spec = jf.FitSpec(free=tuple(free), observation=jf.ObservationSpec(clip=1e30),
                      solver=cfg["solver"],
                      schedule=tuple(jf.Stage(int(s["rays"]), int(s["bin"]), int(s["max_steps"]))
                                     for s in cfg["schedule"]))  # fmt: skip
    steps = []
    t0 = time.perf_counter()
    res = jf.fit(scene, target, spec, progress=lambda d: steps.append(
        dict(d, t=time.perf_counter() - t0)))  # fmt: skip
    wall = time.perf_counter() - t0
    return res, wall, steps


def run(cfg):
    import numpy as np

    import jaxbokeh.fitting as jf

    scene = _scene(cfg)
    target, moved, nuisance = _target(scene, cfg)
    est = jf.estimate_noise(target)
    sigma = jf.noise_sigma(target, est)
    names, x0, fns = _pieces(scene, cfg["free"], target, sigma)
    first, runs = {}, {k: [] for k in fns}
    for name, (fn, args) in fns.items():
        first[name] = _call(fn, *args)[0]
        common.log(f"{name:9s} first call (compile + run) {first[name]:8.2f} s")
    for r in range(int(cfg["repeat"])):
        for name, (fn, args) in fns.items():
            runs[name].append(_call(fn, *args)[0])
        common.log(f"round {r}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in runs.items()))
    base = statistics.median(runs["residual"])
    rows = []
    for k, v in runs.items():
        med = statistics.median(v)
        rows.append(dict(part=k, median_s=med, runs_s=v, first_call_s=first[k],
                         compile_s=max(first[k] - med, 0.0),
                         share_of_residual=med / base))  # fmt: skip
    info = dict(config=cfg["config"], lens=scene.lens.name, sensor_pixels=list(scene.sensor.shape),
                rays=scene.rays, map_resolution=scene.grinder.resolution, alpha=cfg["alpha"],
                dtype=cfg["dtype"], free=names, truth={k: float(v) for k, v in moved.items()},
                nuisance=nuisance)  # fmt: skip
    return scene, target, info, rows, np.asarray(x0).tolist()


def run_fit(scene, target, cfg):
    """The whole fit's numbers (None when the config says `fit: false`)."""
    fit_out = None
    if cfg["fit"]:
        res, wall, steps = _fit(scene, target, cfg)
        fit_out = dict(wall_s=wall, steps=res.steps, reason=res.reason, converged=res.converged,
                       history=list(res.history), chi2_dof=res.chi2_dof, ssim=res.ssim,
                       values=res.values, stderr=res.stderr, rank=res.rank,
                       condition=res.condition, first_step_s=steps[0]["t"] if steps else None,
                       loss=list(res.loss))  # fmt: skip
        common.log(f"fit: {wall:.1f} s, {res.steps} steps, {res.reason}")
    return fit_out


def _rest(rows) -> float:
    share = {r["part"]: r["share_of_residual"] for r in rows}
    return 1.0 - sum(share.get(k, 0.0) for k in ("maps", "trace", "raster", "frft", "observe"))


def main(argv=None) -> int:
    run_ = common.start("bench_fit", DEFAULTS, argv, __doc__)
    cfg = run_.config
    scene, target, info, rows, x0 = run(cfg)
    # the timings first (a long fit that fails or is stopped still leaves them)
    meta = run_.metadata(config=cfg)
    run_.write_json("bench_fit.json", dict(scene=info, rows=rows, fit=None, x0=x0, meta=meta))
    fit_out = run_fit(scene, target, cfg)
    meta = run_.metadata(config=cfg)
    run_.write_json("bench_fit.json", dict(scene=info, rows=rows, fit=fit_out, x0=x0, meta=meta))
    table = common.table(
        ["part", "median s", "runs s", "compile s", "x residual"],
        [(r["part"], f"{r['median_s']:.3f}", ", ".join(f"{t:.2f}" for t in r["runs_s"]),
          f"{r['compile_s']:.1f}", f"{r['share_of_residual']:.2f}") for r in rows],
        right=4,
    )  # fmt: skip
    lines = [
        "# What a fit costs: residual, JVP, Jacobian, the forward's parts, a whole fit",
        "",
        f"Scene: `{info['config']}` ({info['lens']}), {info['sensor_pixels'][0]} x "
        f"{info['sensor_pixels'][1]} px target, {info['rays']}^2 rays, grinder normal maps "
        f"{info['map_resolution']}^2, FrFT alpha {info['alpha']:g}, {info['dtype']}. "
        f"{len(info['free'])} free parameters: {', '.join(info['free'])}.",
        "",
        f"Machine: {meta['cpu']}, {meta['cpu_count']} CPUs, jax {meta['jax']}; load average "
        f"{meta['load_avg'][0]:.1f} at the end (shared host: read the ratios). Commit "
        f"{meta.get('git_commit')}. {cfg['repeat']} alternated rounds after a compile call each.",
        "",
        *table,
        "",
        f"Parts not listed (residual minus maps, trace, raster, frft, observe): "
        f"{_rest(rows):.2f} x the residual. "
        "maps + trace + raster + frft + observe against the residual: the forward's parts (each "
        "jitted alone; the residual also scatters the image and weighs it). The raster's "
        "compile column is 0: it was compiled while preparing its input image.",
    ]
    if fit_out is not None:
        stages = "; ".join(f"{h['rays']}^2 rays bin {h['bin']}: {h['steps']} steps "
                           f"{h['seconds']:.1f} s ({h['reason']})"
                           for h in fit_out["history"])  # fmt: skip
        lines += [
            "",
            f"Whole fit (`jaxbokeh.fitting.fit`, {cfg['solver']}, compilation included): "
            f"{fit_out['wall_s']:.1f} s, {fit_out['steps']} steps, {fit_out['reason']}; "
            f"stages: {stages}. chi2/dof {fit_out['chi2_dof']:.3g}, SSIM "
            f"{fit_out['ssim']:.3f}, rank {fit_out['rank']}, condition "
            f"{fit_out['condition']:.3g}. Goal (issue 16): under 180 s.",
        ]
    lines += ["", f"Whole run: {meta['runtime_s']:.0f} s."]
    run_.write_markdown("bench_fit.md", lines)
    common.log("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
