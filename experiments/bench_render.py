"""Render-plus-gradient cost for fitting: forward, value-and-grad (VJP) and a Jacobian.

The scene: a shipped render config with a grinder on an aspheric lens (default the Sony
FE 55 with onion rings on its five aspheres, `configs/bokeh/sony_fe55_on_axis_grinder.yaml`,
normal maps of the config's resolution) with `pixels` x `pixels` px on the sensor (re-aimed
by the probe), `rays`^2 rays and Fresnel ringing of a fixed FrFT order `alpha`, loaded with
`jaxbokeh.load_scene` from the config `Scene.to_config` writes back with those changes.
Parameters: every `grinder.<float leaf>` path and `frft.alpha` (`scene.parameters()`).
The loss is what a fit would use: the sum of squared differences to a fixed target image
(the render at ring_amplitude x 1.2 and alpha + 0.01). Timed, each jit-compiled:

* forward: `render_scene(scene.with_parameters(v))`, the image;
* vjp: `jax.value_and_grad` of the loss with respect to all the selected parameters;
* jacfwd: `jax.jacfwd` of the image with respect to the `jacobian` paths (8 scalars):
  the (H, W, 8) Jacobian a Gauss-Newton step wants (`jacrev` of the same would take one
  VJP per pixel, H W of them: not run);
* dense_vjp (optional, small sizes): the vjp with `Grinder.sparse_gradient=False`, the
  derivative through the whole normal maps (the plain path), and its gradient's largest
  relative difference from the default's.

Compile time = first call minus the median of the timed calls; the timed calls alternate
(forward, vjp, jacfwd, ...) for `repeat` rounds, so load changes hit all alike; ratios
to the forward are per round (range) and of the medians. Checks: J^T dL/dimage from the
Jacobian equals the VJP's gradient on the Jacobian's paths (relative difference).

    python experiments/bench_render.py [configs/experiments/bench_render.yaml] [--out DIR]

Writes `bench_render.json` and `bench_render.md` into `out_dir`.
"""

from __future__ import annotations

import statistics
import tempfile
import time

import common

DEFAULTS = dict(
    config="configs/bokeh/sony_fe55_on_axis_grinder.yaml",
    pixels=128,
    rays=256,
    resolution=None,  # normal-map resolution: None keeps the config's
    alpha=0.08,  # the FrFT order (near `alpha: auto` of this scene at 128 px: 0.083)
    pad=2,
    dtype="float32",
    jacobian=[
        "grinder.ring_amplitude", "grinder.ring_width", "grinder.spacing_irregularity",
        "grinder.amplitude_irregularity", "grinder.jitter_amplitude",
        "grinder.jitter_coherence", "grinder.noise_level", "frft.alpha",
    ],  # fmt: skip
    repeat=3,
    dense_vjp=False,
)


def _scene(cfg):
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.io import write_render_config

    dtype = jnp.dtype(cfg["dtype"])
    base = jb.load_scene(common.ROOT / cfg["config"], dtype=dtype)
    mapping = base.to_config()
    mapping["name"] = f"{mapping['name']}_grad"
    mapping["sensor"] = {"pixels": int(cfg["pixels"])}  # re-sized around the probed spot
    mapping.pop("entrance_window_mm")
    mapping["rays"] = int(cfg["rays"])
    mapping["frft"] = {"alpha": float(cfg["alpha"]), "pad": int(cfg["pad"])}
    if cfg["resolution"] is not None:
        mapping["grinder"]["resolution"] = int(cfg["resolution"])
    with tempfile.TemporaryDirectory() as tmp:
        path = write_render_config(mapping, f"{tmp}/scene.yaml")
        return jb.load_scene(path, dtype=dtype)


def _call(fn, arg):
    import jax

    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(arg))
    return time.perf_counter() - t0, out


def run(cfg):
    import dataclasses

    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    scene = _scene(cfg)
    params = scene.parameters()
    chosen = {k: v for k, v in params.items() if k.startswith("grinder.") or k == "frft.alpha"}
    jac_paths = list(cfg["jacobian"])
    for p in jac_paths:
        if p not in chosen or chosen[p].shape != ():
            raise ValueError(f"jacobian: {p!r}: not a scalar grinder or frft path")

    def image(s, v):
        return jb.render_scene(s.with_parameters(v))[0]

    moved = {"grinder.ring_amplitude": 1.2 * chosen["grinder.ring_amplitude"],
             "frft.alpha": chosen["frft.alpha"] + 0.01}  # fmt: skip
    target = jax.block_until_ready(jax.jit(lambda v: image(scene, v))(moved))

    def loss_of(s):
        return lambda v: jnp.sum((image(s, v) - target) ** 2)

    def of_vector(u):
        return image(scene, {p: u[k] for k, p in enumerate(jac_paths)})

    u0 = jnp.stack([chosen[p] for p in jac_paths])
    fns = {
        "forward": (jax.jit(lambda v: image(scene, v)), chosen),
        "vjp": (jax.jit(jax.value_and_grad(loss_of(scene))), chosen),
        "jacfwd": (jax.jit(jax.jacfwd(of_vector)), u0),
    }
    if cfg["dense_vjp"]:
        plain = dataclasses.replace(scene.grinder, sparse_gradient=False)
        dense = eqx.tree_at(lambda s: s.grinder, scene, plain)
        fns["dense_vjp"] = (jax.jit(jax.value_and_grad(loss_of(dense))), chosen)
    first, outs = {}, {}
    for name, (fn, arg) in fns.items():
        first[name], outs[name] = _call(fn, arg)
        common.log(f"{name:9s} first call (compile + run) {first[name]:8.2f} s")
    runs = {name: [] for name in fns}
    for r in range(int(cfg["repeat"])):
        for name, (fn, arg) in fns.items():
            runs[name].append(_call(fn, arg)[0])
        common.log(f"round {r}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in runs.items()))
    rows = []
    fwd = runs["forward"]
    for name in fns:
        med = statistics.median(runs[name])
        per_round = [a / b for a, b in zip(runs[name], fwd, strict=True)]
        rows.append(dict(mode=name, median_s=med, runs_s=runs[name], first_call_s=first[name],
                         compile_s=max(first[name] - med, 0.0),
                         ratio_to_forward=med / statistics.median(fwd),
                         ratio_per_round=[min(per_round), max(per_round)]))  # fmt: skip
    img = np.asarray(outs["forward"])
    value, grad = outs["vjp"]
    jac = np.asarray(outs["jacfwd"])  # (H, W, 8)
    resid = 2 * (img.astype(np.float64) - np.asarray(target, np.float64))
    from_jac = np.einsum("hwk,hw->k", jac.astype(np.float64), resid)
    from_vjp = np.asarray([float(grad[p]) for p in jac_paths])
    scale = np.maximum(np.abs(from_vjp), 1e-30)
    checks = dict(
        loss=float(value),
        flux=float(img.sum()),
        grad=dict(zip(jac_paths, from_vjp.tolist(), strict=True)),
        jacobian_vs_vjp_rel=dict(zip(jac_paths, (np.abs(from_jac - from_vjp) / scale).tolist(),
                                     strict=True)),  # fmt: skip
        grad_finite=bool(all(np.all(np.isfinite(np.asarray(g))) for g in grad.values())),
    )
    if "dense_vjp" in outs:
        dval, dgrad = outs["dense_vjp"]
        rel = {p: float(np.max(np.abs(np.asarray(grad[p]) - np.asarray(dgrad[p])))
                        / max(float(np.max(np.abs(np.asarray(dgrad[p])))), 1e-30))
               for p in chosen}  # fmt: skip
        checks["dense_vs_sparse_grad_rel"] = rel
        checks["dense_loss_equal"] = bool(float(dval) == float(value))
    info = dict(
        config=cfg["config"], lens=scene.lens.name, sensor_pixels=list(scene.sensor.shape),
        rays=scene.rays, ground_surfaces=list(scene.grinder.surfaces),
        map_resolution=scene.grinder.resolution, alpha=float(chosen["frft.alpha"]),
        parameters=sorted(chosen), parameter_count=int(sum(v.size for v in chosen.values())),
        jacobian_paths=jac_paths, dtype=cfg["dtype"],
    )  # fmt: skip
    return info, rows, checks


def main(argv=None) -> int:
    run_ = common.start("bench_render", DEFAULTS, argv, __doc__)
    cfg = run_.config
    info, rows, checks = run(cfg)
    meta = run_.metadata(config=cfg)
    run_.write_json("bench_render.json", dict(scene=info, rows=rows, checks=checks, meta=meta))
    table = common.table(
        ["mode", "median s", "runs s", "compile s", "x forward (medians)", "x forward per round"],
        [(r["mode"], f"{r['median_s']:.3f}", ", ".join(f"{t:.2f}" for t in r["runs_s"]),
          f"{r['compile_s']:.1f}", f"{r['ratio_to_forward']:.2f}",
          "{:.2f}-{:.2f}".format(*r["ratio_per_round"])) for r in rows],
        right=4,
    )  # fmt: skip
    worst = max(checks["jacobian_vs_vjp_rel"].values())
    lines = [
        "# Render gradient for fitting: forward, value-and-grad, Jacobian",
        "",
        f"Scene: `{info['config']}` ({info['lens']}), {info['sensor_pixels'][0]} x "
        f"{info['sensor_pixels'][1]} px, {info['rays']}^2 rays, grinder normal maps "
        f"{info['map_resolution']}^2 on surfaces {info['ground_surfaces']}, FrFT alpha "
        f"{info['alpha']:g} (pad {cfg['pad']}), {info['dtype']}. Loss: sum of squared "
        "differences to a fixed target render. vjp: `jax.value_and_grad` w.r.t. "
        f"{len(info['parameters'])} paths ({info['parameter_count']} numbers: every "
        "grinder float leaf and frft.alpha); jacfwd: `jax.jacfwd` of the image w.r.t. "
        f"{len(info['jacobian_paths'])} scalars ({', '.join(info['jacobian_paths'])}).",
        "",
        f"Machine: {meta['cpu']}, {meta['cpu_count']} CPUs, jax {meta['jax']}, device "
        f"{meta['devices'][0]}; load average {meta['load_avg'][0]:.1f} at the end (shared: "
        f"read the ratios). {cfg['repeat']} alternated rounds after one compile call each.",
        "",
        *table,
        "",
        f"Checks: J^T dL/dimage from the Jacobian vs the VJP's gradient, largest relative "
        f"difference {worst:.1e}; gradient finite: {checks['grad_finite']}.",
    ]
    if "dense_vs_sparse_grad_rel" in checks:
        d = max(checks["dense_vs_sparse_grad_rel"].values())
        lines.append(f"Dense maps (plain path) vs sparse gradient: largest relative "
                     f"difference {d:.1e}; same loss: {checks['dense_loss_equal']}.")  # fmt: skip
    lines += [
        "",
        "`jacrev` of the image would be one VJP per pixel "
        f"({info['sensor_pixels'][0] * info['sensor_pixels'][1]}): not run. Whole run: "
        f"{meta['runtime_s']:.0f} s.",
    ]
    run_.write_markdown("bench_render.md", lines)
    common.log("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
