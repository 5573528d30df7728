"""Bokeh render timings in the layout of the paper's Table 2: trace and rasterization.

For each shipped lens (its on-axis render config, `configs/bokeh/<lens>_on_axis.yaml`, as a
`jaxbokeh.load_scene` scene): the entrance grid of N^2 rays (N = 512, 1024) aimed by the
scene's probe, then

* trace: `jaxbokeh.trace` of the grid's rays with the scene's stop aperture and solver
  (jit-compiled, one warm-up call), and
* raster: `rasterize` of the traced sensor positions on the scene's sensor (warm),

each the median of `repeat` (>= 3) timed runs with `jax.block_until_ready`, lens after
lens for each grid size. Peak resident memory (`ru_maxrss`) is read after the 1024^2 runs.
The paper's numbers (Joo et al. 2016, Table 2, GTX 980 Ti) are for different lenses on
different hardware and are listed only for reference.

    python experiments/bench_render.py [configs/experiments/bench_render.yaml] [--out DIR]

Writes `bench_render.json` and `bench_render.md` into `out_dir`.
"""

from __future__ import annotations

import functools
import resource
import sys

import common

DEFAULTS = dict(
    lenses=["sony_fe55", "canon_rf50", "pentax_dfa50", "canon_rf24"],
    grids=[512, 1024],
    repeat=5,
)
# Joo et al. 2016, Table 2 (ms, GTX 980 Ti): trace 512^2, 1024^2; raster 512^2, 1024^2
PAPER = {
    "system 1": (0.77, 2.43, 0.26, 0.59),
    "system 2": (1.14, 3.97, 0.43, 0.79),
    "system 3": (0.87, 2.76, 0.24, 0.59),
    "system 4": (0.65, 2.10, 0.29, 0.62),
}


def _maxrss_mib() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 2**20 if sys.platform == "darwin" else r / 1024  # bytes on macOS, KiB else


def _median(fn, repeat: int) -> tuple[float, list[float]]:
    tm, _ = common.timed(fn, repeat)  # one warm-up (compile) call, then `repeat`
    return tm.median_s, list(tm.runs_s)


def run(lenses, grids, repeat):

    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.render import entrance_grid, rasterize

    @eqx.filter_jit
    def traced(lens, rays, solver, aperture):
        res = jb.trace(lens, rays, solver, aperture=aperture)
        return res.positions, res.valid, res.transmission

    scenes = {name: jb.load_scene(common.BOKEH_DIR / f"{name}_on_axis.yaml") for name in lenses}
    rows = {name: dict(lens=name, config=f"configs/bokeh/{name}_on_axis.yaml",
                       lens_name=scenes[name].lens.name) for name in lenses}  # fmt: skip
    for n in grids:
        for name in lenses:
            s = scenes[name]
            lens = s.focused_lens()
            grid = entrance_grid(s.light.point_light(), s.window, n, s.z_plane,
                                 s.wavelength_nm, lens.dtype)  # fmt: skip
            rays = jax.block_until_ready(grid.rays)
            trace_fn = functools.partial(traced, lens, rays, s.solver, s.aperture)
            t_trace, all_trace = _median(trace_fn, repeat)
            pos, ok, tr = traced(lens, rays, s.solver, s.aperture)
            pos, ok = pos.reshape(n, n, 3), ok.reshape(n, n)
            w = grid.weights * tr.reshape(n, n)
            cell = grid.cell_area
            raster_fn = functools.partial(rasterize, pos, w, ok, s.sensor, cell_area=cell)
            t_raster, all_raster = _median(raster_fn, repeat)
            image = rasterize(pos, w, ok, s.sensor, cell_area=cell)
            r = rows[name]
            r[f"trace_{n}_s"], r[f"trace_{n}_all_s"] = t_trace, all_trace
            r[f"raster_{n}_s"], r[f"raster_{n}_all_s"] = t_raster, all_raster
            r[f"passed_{n}"] = int(jnp.sum(ok))
            r[f"flux_{n}"] = float(jnp.sum(image))
            r["sensor_pixels"] = list(s.sensor.shape)
            common.log(f"{name:13s} {n:5d}^2: trace {t_trace * 1e3:9.1f} ms, raster "
                  f"{t_raster * 1e3:9.1f} ms, passed {r[f'passed_{n}']}/{n * n}, "
                  f"maxrss {_maxrss_mib():.0f} MiB")  # fmt: skip
            del trace_fn, raster_fn, pos, ok, tr, w, image, grid, rays
    return list(rows.values()), _maxrss_mib()


def _fmt(v):
    return "-" if v is None else f"{v * 1e3:.1f}"


def main(argv=None) -> int:
    run_ = common.start("bench_render", DEFAULTS, argv, __doc__)
    cfg = run_.config
    grids, repeat = list(cfg["grids"]), max(3, int(cfg["repeat"]))
    rows, maxrss = run(cfg["lenses"], grids, repeat)
    meta = run_.metadata(config=cfg)
    wall = meta["runtime_s"]
    machine = dict(platform=meta["cpu"], python=meta["python"], cpus=meta["cpu_count"],
                   jax=meta["jax"], device=meta["devices"][0], dtype="float32",
                   load_avg=meta["load_avg"])  # fmt: skip
    spread = max(max(v) / min(v) for r in rows for k, v in r.items() if k.endswith("_all_s"))
    result = dict(grids=grids, repeat=repeat, machine=machine, wall_s=wall,
                  peak_rss_mib=maxrss, rows=rows, meta=meta,
                  paper_table2_ms={k: dict(zip(("trace_512", "trace_1024", "raster_512",
                                                "raster_1024"), v, strict=True))
                                   for k, v in PAPER.items()})  # fmt: skip
    run_.write_json("bench_render.json", result)
    lines = [
        "# Bokeh render timings (the paper's Table 2 layout)",
        "",
        f"Machine: {machine['platform']}, {machine['cpus']} CPUs, jax {machine['jax']}, "
        f"device {machine['device']}, float32. Median of {repeat} timed runs after one "
        "warm-up (compile) call, `jax.block_until_ready`; the machine was shared with other "
        f"jobs (load average {machine['load_avg'][0]:.1f} at the end), so timings are noisy.",
        "",
        "Trace: `jaxbokeh.trace` (jit) of the on-axis scene's entrance grid (N^2 rays, aimed "
        "by the scene's probe) with its stop aperture. Raster: `rasterize` of the traced "
        "positions on the config's sensor (512^2 px). Times in ms.",
        "",
        "| system | trace 512^2 | trace 1024^2 | raster 512^2 | raster 1024^2 |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['lens']} (jaxbokeh, CPU) | {_fmt(r.get('trace_512_s'))} | "
            f"{_fmt(r.get('trace_1024_s'))} | {_fmt(r.get('raster_512_s'))} | "
            f"{_fmt(r.get('raster_1024_s'))} |"
        )
    for k, v in PAPER.items():
        lines.append(f"| paper {k} (GTX 980 Ti) | " + " | ".join(f"{x:.2f}" for x in v) + " |")
    lines += [
        "",
        "The paper's rows (Joo et al. 2016, Table 2) are other lenses (its systems 1-4) on a "
        "GTX 980 Ti GPU: for reference only, not a like-for-like comparison (different "
        "lenses, different hardware).",
        "",
        f"Largest spread of one cell's timed runs (max / min): {spread:.2f}x.",
        "",
        f"Peak resident memory (ru_maxrss) after the {max(grids)}^2 runs: {maxrss:.0f} MiB. "
        f"Whole run: {wall:.0f} s.",
        "",
        "| lens | " + " | ".join(f"rays passed {n}^2" for n in grids) + " |",
        "|---|" + "---|" * len(grids),
    ]
    for r in rows:
        cells = [f"{r[f'passed_{n}']} ({r[f'passed_{n}'] / n**2:.1%})" for n in grids]
        lines.append(f"| {r['lens']} | " + " | ".join(cells) + " |")
    run_.write_markdown("bench_render.md", lines)
    common.log("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
