"""Bokeh render timings in the layout of the paper's Table 2: trace and rasterization.

For each shipped lens (its on-axis render config, `configs/bokeh/<lens>_on_axis.yaml`):
the entrance grid of N^2 rays (N = 512, 1024) aimed by the config's probe, then

* trace: `jaxbokeh.trace` of the grid's rays with the config's stop aperture and solver
  (jit-compiled, one warm-up call), and
* raster: `rasterize` of the traced sensor positions on the config's sensor (warm),

each the median of `--repeat` (>= 3) timed runs with `jax.block_until_ready`, lens after
lens for each grid size. Peak resident memory (`ru_maxrss`) is read after the 1024^2 runs.
The paper's numbers (Joo et al. 2016, Table 2, GTX 980 Ti) are for different lenses on
different hardware and are listed only for reference.

    python experiments/bench_render.py [--config configs/bench_render.yaml] [--quick]
                                       [--repeat 5] [--out figures]

Writes `bench_render.json` and `bench_render.md`.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import pathlib
import platform
import resource
import statistics
import sys
import time

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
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
    import jax

    jax.block_until_ready(fn())  # warm-up (compile)
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        out.append(time.perf_counter() - t)
    return statistics.median(out), out


def run(lenses, grids, repeat):

    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.io._render_config import load_render_config
    from jaxbokeh.io._render_run import setup_render
    from jaxbokeh.render import entrance_grid, rasterize


    @eqx.filter_jit
    def traced(lens, rays, solver, aperture):
        res = jb.trace(lens, rays, solver, aperture=aperture)
        return res.positions, res.valid, res.transmission

    setups = {}
    for name in lenses:
        cfg = load_render_config(ROOT / "configs" / "bokeh" / f"{name}_on_axis.yaml")
        setups[name] = setup_render(cfg)
    rows = {name: dict(lens=name, config=f"configs/bokeh/{name}_on_axis.yaml",
                       lens_name=setups[name].lens.name) for name in lenses}  # fmt: skip
    for n in grids:
        for name in lenses:
            s = setups[name]
            grid = entrance_grid(s.light, s.window, n, s.probe.z_plane,
                                 s.config.wavelength_nm, s.lens.dtype)  # fmt: skip
            rays = jax.block_until_ready(grid.rays)
            trace_fn = functools.partial(traced, s.lens, rays, s.solver, s.aperture)
            t_trace, all_trace = _median(trace_fn, repeat)
            pos, ok, tr = traced(s.lens, rays, s.solver, s.aperture)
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
            print(f"{name:13s} {n:5d}^2: trace {t_trace * 1e3:9.1f} ms, raster "
                  f"{t_raster * 1e3:9.1f} ms, passed {r[f'passed_{n}']}/{n * n}, "
                  f"maxrss {_maxrss_mib():.0f} MiB", flush=True)  # fmt: skip
            del trace_fn, raster_fn, pos, ok, tr, w, image, grid, rays
    return list(rows.values()), _maxrss_mib()


def _fmt(v):
    return "-" if v is None else f"{v * 1e3:.1f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "bench_render.yaml"))
    ap.add_argument("--quick", action="store_true", help="512^2 rays only")
    ap.add_argument("--repeat", type=int, default=None, help="timed runs per cell (>= 3)")
    ap.add_argument("--out", default=str(ROOT / "figures"))
    args = ap.parse_args(argv)
    cfg = dict(DEFAULTS)
    path = pathlib.Path(args.config)
    if path.exists():
        cfg |= yaml.safe_load(path.read_text()) or {}
    grids = [g for g in cfg["grids"] if g <= 512] if args.quick else list(cfg["grids"])
    repeat = max(3, args.repeat if args.repeat is not None else int(cfg["repeat"]))

    import jax

    t0 = time.perf_counter()
    rows, maxrss = run(cfg["lenses"], grids, repeat)
    wall = time.perf_counter() - t0
    machine = dict(platform=platform.platform(), python=platform.python_version(),
                   cpus=os.cpu_count(), jax=jax.__version__,
                   device=str(jax.devices()[0]), dtype="float32")  # fmt: skip
    spread = max(max(v) / min(v) for r in rows for k, v in r.items() if k.endswith("_all_s"))
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = dict(grids=grids, repeat=repeat, machine=machine, wall_s=wall,
                  peak_rss_mib=maxrss, rows=rows,
                  paper_table2_ms={k: dict(zip(("trace_512", "trace_1024", "raster_512",
                                                "raster_1024"), v, strict=True))
                                   for k, v in PAPER.items()})  # fmt: skip
    (out / "bench_render.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        "# Bokeh render timings (the paper's Table 2 layout)",
        "",
        f"Machine: {machine['platform']}, {machine['cpus']} CPUs, jax {machine['jax']}, "
        f"device {machine['device']}, float32. Median of {repeat} timed runs after one "
        "warm-up (compile) call, `jax.block_until_ready`; the machine was shared with other "
        "jobs, so timings are noisy.",
        "",
        "Trace: `jaxbokeh.trace` (jit) of the on-axis config's entrance grid (N^2 rays, aimed "
        "by the config's probe) with its stop aperture. Raster: `rasterize` of the traced "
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
    (out / "bench_render.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
