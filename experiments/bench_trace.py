"""Throughput of `jaxbokeh.trace`: rays x surfaces per second, forward and value-and-grad.

For every lens in the config: an n x n collimated grid (`jaxbokeh.collimated_grid`, fill
1.1 of the paraxial entrance pupil, so part of the grid is vignetted -- those rays are
still traced and counted) at a moderate field angle, traced

* forward: `jaxbokeh.trace(lens, rays)`;
* value_and_grad: `eqx.filter_value_and_grad` of sum |xy|^2 of the valid rays' image
  positions with respect to the `LensSystem` (every floating leaf);

rate = rays * surfaces / median wall time of `repeats` calls after the first; `compile_s`
is the first call minus that median. When Optiland is importable in the same Python, the
same lens (nd-only media) and the same float64 rays go through its NumPy trace
(`record=False`, aspheric Newton tolerance `optiland_tol` on |z - sag|, default 1e-9 mm
like jaxbokeh's float64 tolerance), and jaxbokeh's forward rows at that size get
`vs_optiland` = Optiland's median / jaxbokeh's median.

Optiland keeps tracing the rays it has vignetted (at zero intensity); on the aspheres after
the first aperture they never converge, so each costs Optiland its full `max_iter` (100)
Newton steps, which dominates its time on aspheric lenses. An `optiland-valid` row
therefore also times Optiland on only the rays that survive, and `vs_optiland_valid` is
jaxbokeh's rate over that row's rate (rays x surfaces per second, both).

    python experiments/bench_trace.py [configs/experiments/bench_trace.yaml] [--out DIR]

Writes bench_trace.json and bench_trace.md into `out_dir` (or DIR);
`configs/experiments/smoke/bench_trace.yaml` is a seconds-long smoke run.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os

import common

DEFAULTS = dict(
    lenses="all", field_deg=10.0, field_overrides={}, sizes=[512, 1024], dtypes=["float32"],
    sizes_float64=None, modes=["forward", "value_and_grad"], repeats=5, cpu_devices=0,
    optiland=True, optiland_sizes=[512], optiland_repeats=3, optiland_tol=1e-9, x64=False,
)  # fmt: skip


def _loss(lens, rays):
    import jax.numpy as jnp

    import jaxbokeh as jb

    res = jb.trace(lens, rays)
    xy2 = res.positions[:, 0] ** 2 + res.positions[:, 1] ** 2
    return jnp.sum(jnp.where(res.status == 0, xy2, 0))


def _optiland_peer():
    try:
        import optiland  # noqa: F401
    except ImportError:
        return None, None
    from jaxbokeh.study.optiland_peer import optiland_lens, optiland_trace

    return importlib.metadata.version("optiland"), (optiland_lens, optiland_trace)


def _row(name, nsurf, nrays, engine, dtype, mode, tm, valid):
    med = tm.median_s
    return dict(
        lens=name, surfaces=nsurf, rays=nrays, engine=engine, dtype=dtype, mode=mode,
        first_call_s=tm.first_s, compile_s=tm.compile_s, median_s=med, runs_s=list(tm.runs_s),
        rays_surfaces_per_s=nrays * nsurf / med, valid_fraction=valid, load_avg=tm.load_end,
    )  # fmt: skip


def run_benchmark(run, log=common.log) -> dict:
    """Run the benchmark described by the run's config (see `DEFAULTS`): meta and rows."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.trace import DEFAULT_SOLVER

    cfg = run.config

    x64 = bool(jax.config.jax_enable_x64)
    load_start = list(os.getloadavg())  # other work on the host skews the timings
    if "float64" in cfg["dtypes"] and not x64:
        raise RuntimeError("float64 requested but jax_enable_x64 is off")
    opt_version, peer = _optiland_peer() if cfg["optiland"] else (None, None)
    value_and_grad = eqx.filter_jit(eqx.filter_value_and_grad(_loss))
    rows = []
    for name in common.lens_names(cfg["lenses"]):
        path = common.lens_file(name)
        prescription = jb.load_prescription(path)
        nsurf = len(prescription.surfaces)
        field = float(cfg["field_overrides"].get(name, cfg["field_deg"]))
        for dtype in cfg["dtypes"]:
            lens = jb.load_lens(path, getattr(jnp, dtype))
            sizes = cfg["sizes"]
            if dtype == "float64" and cfg["sizes_float64"] is not None:
                sizes = [n for n in sizes if n in cfg["sizes_float64"]]
            for n in sizes:
                rays = jb.collimated_grid(lens, n, field, dtype=lens.dtype)
                new, valid = [], None
                for mode in cfg["modes"]:
                    if mode not in ("forward", "value_and_grad"):
                        raise ValueError(f"unknown mode {mode!r}")
                    fn = jb.trace if mode == "forward" else value_and_grad
                    tm, out = common.timed(functools.partial(fn, lens, rays), cfg["repeats"])
                    if mode == "forward":  # the first call compiled it: nothing traced before
                        valid = float(jnp.mean(out.status == 0))
                    new.append(_row(name, nsurf, n * n, "jaxbokeh", dtype, mode, tm, None))
                if valid is None:
                    valid = float(jnp.mean(jb.trace(lens, rays).status == 0))
                for r in new:
                    r["valid_fraction"] = valid
                    log(_line(r))
                rows += new
        if peer is None:
            continue
        optiland_lens, optiland_trace = peer
        op = optiland_lens(prescription, tol=float(cfg["optiland_tol"]))
        lens = jb.load_lens(path, jnp.float64 if x64 else jnp.float32)
        for n in cfg["optiland_sizes"]:
            rays = jb.collimated_grid(lens, n, field, dtype=lens.dtype)
            o = np.asarray(rays.origins, np.float64)
            d = np.asarray(rays.directions, np.float64)
            fn = functools.partial(optiland_trace, prescription, o, d, op, record=False)
            tm, (_, _, ok) = common.timed(fn, cfg["optiland_repeats"], sync=lambda x: x)
            valid = float(np.mean(ok))
            row = _row(name, nsurf, n * n, "optiland", "float64", "forward", tm, valid)
            rows.append(row)
            log(_line(rows[-1]))
            # the same minus the rays it lost (see the module docstring)
            if not ok.any():
                continue
            fn = functools.partial(optiland_trace, prescription, o[ok], d[ok], op, record=False)
            tm, _ = common.timed(fn, cfg["optiland_repeats"], sync=lambda x: x)
            rows.append(_row(name, nsurf, int(ok.sum()), "optiland-valid", "float64", "forward",
                             tm, 1.0))  # fmt: skip
            log(_line(rows[-1]))
    for r in rows:  # forward, same lens and grid: Optiland's time / jaxbokeh's
        if r["engine"] != "jaxbokeh" or r["mode"] != "forward":
            continue
        same = [q for q in rows if q["lens"] == r["lens"] and q["engine"].startswith("optiland")]
        full = [q for q in same if q["engine"] == "optiland" and q["rays"] == r["rays"]]
        if full:
            r["vs_optiland"] = full[0]["median_s"] / r["median_s"]
            i = same.index(full[0])  # its surviving-rays row follows it: ratio of rates
            r["vs_optiland_valid"] = r["rays_surfaces_per_s"] / same[i + 1]["rays_surfaces_per_s"]
    meta = run.metadata(optiland=opt_version, solver=repr(DEFAULT_SOLVER),
                        load_avg_start=load_start, load_avg_end=list(os.getloadavg()))  # fmt: skip
    return dict(meta=meta, config=cfg, rows=rows)


def _line(r):
    vs = f"{r['vs_optiland']:7.1f}x" if "vs_optiland" in r else ""
    vs += f" {r['vs_optiland_valid']:7.1f}x" if "vs_optiland_valid" in r else ""
    return (
        f"{r['lens'][:36]:36s} {r['surfaces']:3d} {r['rays']:8d} {r['engine']:8s} {r['dtype']:7s} "
        f"{r['mode']:14s} {r['compile_s']:7.2f} {r['median_s']:8.4f} "
        f"{r['rays_surfaces_per_s'] / 1e6:9.2f} {r['valid_fraction']:6.1%} {vs}"
    )


def markdown(result: dict) -> str:
    m = result["meta"]
    head = (
        f"# jaxbokeh trace throughput\n\n{m['date_utc']}; jax {m['jax']}, devices "
        f"{len(m['devices'])} x {m['platform']} "
        f"({m['cpu_count']} CPU cores, {m['machine']}, load average {m['load_avg_start'][0]:.1f}"
        f" at start, {m['load_avg_end'][0]:.1f} at end), Optiland {m['optiland']}; solver "
        f"{m['solver']}. "
        "Rate: rays x surfaces / median time after compilation (M/s); compile: first call "
        "minus median; vs Optiland: Optiland's median / jaxbokeh's (forward, same rays); "
        "vs surviving: jaxbokeh's rate / the rate of Optiland traced on only the rays that "
        "survive (`optiland-valid`: Optiland keeps tracing vignetted rays, which never "
        "converge on later aspheres and cost it 100 Newton steps each).\n\n"
        "| lens | S | rays | engine | dtype | mode | compile s | median s | M ray-surf/s "
        "| valid | vs Optiland | vs surviving |\n"
        "|---|---:|---:|---|---|---|---:|---:|---:|---:|---:|---:|\n"
    )
    body = [
        f"| {r['lens']} | {r['surfaces']} | {r['rays']} | {r['engine']} | {r['dtype']} | "
        f"{r['mode']} | {r['compile_s']:.2f} | {r['median_s']:.4f} | "
        f"{r['rays_surfaces_per_s'] / 1e6:.2f} | {r['valid_fraction']:.1%} | "
        + (f"{r['vs_optiland']:.1f}x |" if "vs_optiland" in r else " |")
        + (f" {r['vs_optiland_valid']:.1f}x |" if "vs_optiland_valid" in r else " |")
        for r in result["rows"]
    ]
    return head + "\n".join(body) + "\n"


def main(argv=None) -> int:
    run = common.start("bench_trace", DEFAULTS, argv, __doc__)
    import jax

    common.log(f"{len(jax.devices())} host device(s); lens, S, rays, engine, dtype, mode, "
               "compile s, median s, M ray-surf/s, valid, vs Optiland, vs surviving")  # fmt: skip
    result = run_benchmark(run)
    md = markdown(result)
    common.log(md)
    js = run.write_json("bench_trace.json", result)
    run.write_markdown("bench_trace.md", md)
    common.log(f"wrote {js} and bench_trace.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
