"""Raster against trace: `rasterize` of the same traced rays, side by side (issue 15, goal 2).

For each lens (a shipped on-axis bokeh scene, `configs/bokeh/<lens>_on_axis.yaml`, loaded
with `jaxbokeh.load_scene`: focused, aimed, its sensor of 512^2 px) and each grid side N:
the scene's N x N entrance grid is traced (`jaxbokeh.trace` under `eqx.filter_jit`, the
stop aperture, the scene's solver; sharded over `cpu_devices` host devices) and the
traced positions, weights and valid flags are rasterized (`rasterize`, default footprint
and chunk) onto the scene's sensor. After one compile call each, the timed calls alternate
trace, raster, trace, raster, ... for `repeat` rounds, so load changes hit both alike; the
ratio raster / trace is per round (range) and of the medians. The goal: raster <= trace
at 1024^2 rays into 512^2 px.

    python experiments/bench_raster.py [configs/experiments/bench_raster.yaml] [--out DIR]

Writes `bench_raster.json` and `bench_raster.md` into `out_dir`.
"""

from __future__ import annotations

import statistics

import common

DEFAULTS = dict(
    lenses=["sony_fe55", "canon_rf50"],  # configs/bokeh/<lens>_on_axis.yaml
    grids=[512, 1024],  # entrance grid sides (N^2 rays)
    repeat=5,  # alternated timed rounds after one compile call each
    cpu_devices=2,  # host devices the trace shards over (the raster runs on one)
)


def measure(name: str, n: int, repeat: int) -> dict:
    import equinox as eqx
    import jax
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.render import entrance_grid, rasterize

    @eqx.filter_jit
    def traced(lens, rays, solver, aperture):
        res = jb.trace(lens, rays, solver, aperture=aperture)
        return res.positions, res.valid, res.transmission

    scene = jb.load_scene(common.BOKEH_DIR / f"{name}_on_axis.yaml")
    lens = scene.focused_lens()
    grid = entrance_grid(scene.light.point_light(), scene.window, n, scene.z_plane,
                         scene.wavelength_nm, lens.dtype)  # fmt: skip
    rays = jax.block_until_ready(grid.rays)

    def trace():
        return traced(lens, rays, scene.solver, scene.aperture)

    pos, ok, tr = trace()
    pos, ok = pos.reshape(n, n, 3), ok.reshape(n, n)
    w = grid.weights * tr.reshape(n, n)

    def raster():
        return rasterize(pos, w, ok, scene.sensor, cell_area=grid.cell_area)

    fns = dict(trace=trace, raster=raster)
    first = {k: common.timed(f, 0)[0].first_s for k, f in fns.items()}
    runs = {k: [] for k in fns}
    for _ in range(repeat):
        for k, f in fns.items():
            runs[k].append(common.timed(f, 0)[0].first_s)
    image = np.asarray(raster(), np.float64)
    med = {k: statistics.median(v) for k, v in runs.items()}
    ratios = [r / t for r, t in zip(runs["raster"], runs["trace"], strict=True)]
    return dict(
        lens=name, lens_name=scene.lens.name, rays=n, sensor_pixels=list(scene.sensor.shape),
        surfaces=int(lens.num_surfaces), passed=int(np.sum(np.asarray(ok))),
        trace_s=med["trace"], raster_s=med["raster"], trace_runs_s=runs["trace"],
        raster_runs_s=runs["raster"], trace_first_s=first["trace"],
        raster_first_s=first["raster"], ratio=med["raster"] / med["trace"],
        ratio_range=[min(ratios), max(ratios)], flux=float(image.sum()),
        min_pixel=float(image.min()),
    )  # fmt: skip


def markdown(result: dict) -> list[str]:
    meta, rows = result["meta"], result["rows"]
    lines = [
        "# Raster against trace of the same rays (issue 15, goal 2)",
        "",
        f"Machine: {meta['cpu']}, {meta['cpu_count']} CPUs, jax {meta['jax']}, "
        f"{len(meta['devices'])} host device(s) for the trace, float32; load average "
        f"{meta['load_avg'][0]:.1f} at the end (a shared machine: read the ratios). "
        f"Median of {result['repeat']} rounds alternating trace and raster after one compile "
        "call each; ratio = raster / trace, per round (range) and of the medians.",
        "",
        "Trace: `jaxbokeh.trace` (jit) of the on-axis scene's N^2 entrance grid with its stop "
        "aperture. Raster: `rasterize` of those rays onto the scene's sensor (defaults).",
        "",
    ]
    cols = ["lens", "rays", "sensor px", "passed", "trace ms", "raster ms", "raster/trace",
            "ratio range"]  # fmt: skip
    body = [
        (r["lens"], f"{r['rays']}^2", "x".join(map(str, r["sensor_pixels"])), r["passed"],
         f"{r['trace_s'] * 1e3:.0f}", f"{r['raster_s'] * 1e3:.0f}", f"{r['ratio']:.2f}",
         f"{r['ratio_range'][0]:.2f}-{r['ratio_range'][1]:.2f}")  # fmt: skip
        for r in rows
    ]
    return lines + common.table(cols, body, right=5)


def main(argv=None) -> int:
    run = common.start("bench_raster", DEFAULTS, argv, __doc__)
    cfg = run.config
    rows = []
    for n in cfg["grids"]:
        for name in cfg["lenses"]:
            r = measure(name, int(n), int(cfg["repeat"]))
            common.log(f"{name:12s} {n:5d}^2: trace {r['trace_s'] * 1e3:8.1f} ms, raster "
                       f"{r['raster_s'] * 1e3:8.1f} ms, ratio {r['ratio']:.2f}")  # fmt: skip
            rows.append(r)
    result = dict(repeat=int(cfg["repeat"]), rows=rows, meta=run.metadata(config=cfg))
    run.write_json("bench_raster.json", result)
    run.write_markdown("bench_raster.md", markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
