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

Side by side (`optiland_rays: on_axis_valid`, the headline comparison of issue 15): for
every lens of `side_lenses`, an n x n on-axis grid over `side_fill` (0.9) of the pupil,
kept where both jaxbokeh (float64) and Optiland trace the ray to the image (so Optiland's
Newton converges on every ray); the same rays are then traced by jaxbokeh in float32 and
float64, each with the certificate on and off (`certify=False`), the four alternated
call by call, and by Optiland; `ratio` = Optiland's median / jaxbokeh's, against the goal
`side_goal` (30x float32, 10x float64). `x64_off` also times the float32 trace of the same
rays in a subprocess with x64 disabled (float32 speed must not depend on the flag).

    python experiments/bench_trace.py [configs/experiments/bench_trace.yaml] [--out DIR]

Writes bench_trace.json and bench_trace.md into `out_dir` (or DIR);
`configs/experiments/smoke/bench_trace.yaml` is a seconds-long smoke run.
"""

from __future__ import annotations

import functools
import importlib.metadata
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import common

DEFAULTS = dict(
    lenses="all", field_deg=10.0, field_overrides={}, sizes=[512, 1024], dtypes=["float32"],
    sizes_float64=None, modes=["forward", "value_and_grad"], repeats=5, cpu_devices=0,
    optiland=True, optiland_sizes=[512], optiland_repeats=3, optiland_tol=1e-9, x64=False,
    optiland_rays="grid", side_lenses="aspheric", side_size=512, side_fill=0.9,
    side_repeats=5, side_goal={"float32": 30.0, "float64": 10.0}, x64_off=True,
)  # fmt: skip

_X64_OFF = """
import json, sys, time, statistics
import numpy as np
import jaxbokeh as jb
jb.use_cpu_cores({devices})
import jax
import jax.numpy as jnp
assert not jax.config.jax_enable_x64
z = np.load(sys.argv[1])
lens = jb.load_lens(sys.argv[2], jnp.float32)
rays = jb.Rays(z["o"].astype(np.float32), z["d"].astype(np.float32))
jax.block_until_ready(jb.trace(lens, rays))
ts = []
for _ in range({repeats}):
    t0 = time.perf_counter()
    jax.block_until_ready(jb.trace(lens, rays))
    ts.append(time.perf_counter() - t0)
print(json.dumps(dict(median_s=statistics.median(ts), runs_s=ts)))
"""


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
        if peer is None or cfg["optiland_rays"] != "grid":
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
    for r in rows:  # value-and-grad time / forward time, same lens, dtype and rays
        if r["engine"] == "jaxbokeh" and r["mode"] == "value_and_grad":
            fwd = [q for q in rows if q["mode"] == "forward" and q["engine"] == "jaxbokeh"
                   and (q["lens"], q["dtype"], q["rays"]) == (r["lens"], r["dtype"], r["rays"])]
            if fwd:
                r["vg_over_forward"] = r["median_s"] / fwd[0]["median_s"]
    if cfg["optiland_rays"] not in ("grid", "on_axis_valid"):
        raise ValueError(f"optiland_rays: {cfg['optiland_rays']!r}: 'grid' or 'on_axis_valid'")
    side = side_by_side(cfg, peer, log) if peer and cfg["optiland_rays"] == "on_axis_valid" else []
    meta = run.metadata(optiland=opt_version, solver=repr(DEFAULT_SOLVER),
                        load_avg_start=load_start, load_avg_end=list(os.getloadavg()))  # fmt: skip
    out = dict(meta=meta, config=cfg, rows=rows)
    if side:
        out["side_by_side"] = side
    return out


def _alternated(fns: dict, repeats: int) -> dict:
    """`common.Timing` of each of `fns` (no-argument calls): one call each (compiling),
    then `repeats` rounds calling them in turn, so that load on the host hits all alike."""
    import jax

    first, runs, load0 = {}, {k: [] for k in fns}, common.load_average()
    for k, fn in fns.items():
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        first[k] = time.perf_counter() - t0
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            jax.block_until_ready(fn())
            runs[k].append(time.perf_counter() - t0)
    load1 = common.load_average()
    return {k: common.Timing(first[k], tuple(runs[k]), load0, load1) for k in fns}


def _x64_off(path, o, d, repeats, devices):
    """Median (s) of the float32 trace of rays (o, d) in a subprocess with x64 off."""
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        rays = pathlib.Path(tmp) / "rays.npz"
        np.savez(rays, o=o, d=d)
        code = _X64_OFF.format(devices=devices or None, repeats=repeats)
        env = {k: v for k, v in os.environ.items() if k not in ("JAX_ENABLE_X64", "XLA_FLAGS")}
        out = subprocess.run([sys.executable, "-c", code, str(rays), str(path)], env=env,
                             capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def side_by_side(cfg, peer, log=common.log) -> list[dict]:
    """The headline rows (see the module docstring): per lens, jaxbokeh float32/float64 x
    certify on/off alternated, Optiland, and float32 with x64 off (subprocess)."""
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    optiland_lens, optiland_trace = peer
    n, rows = int(cfg["side_size"]), []
    for name in common.lens_names(cfg["side_lenses"]):
        path = common.lens_file(name)
        prescription = jb.load_prescription(path)
        nsurf = len(prescription.surfaces)
        lens64 = jb.load_lens(path, jnp.float64)
        grid = jb.collimated_grid(lens64, n, 0.0, fill=float(cfg["side_fill"]), dtype=jnp.float64)
        o, d = np.asarray(grid.origins), np.asarray(grid.directions)
        op = optiland_lens(prescription, tol=float(cfg["optiland_tol"]))
        ok = np.array(jb.trace(lens64, grid).status == 0)
        ok &= optiland_trace(prescription, o, d, op, record=False)[2]
        o, d = o[ok], d[ok]
        fns = {}
        for dtype in ("float32", "float64"):
            lens = jb.load_lens(path, getattr(jnp, dtype))
            rays = jb.Rays(o, d, dtype=lens.dtype)
            for certify in (True, False):
                fns[dtype, certify] = functools.partial(jb.trace, lens, rays, certify=certify)
        times = _alternated(fns, int(cfg["side_repeats"]))
        sync = lambda x: x  # noqa: E731
        fn = functools.partial(optiland_trace, prescription, o, d, op, record=False)
        tm, (_, _, passed) = common.timed(fn, cfg["optiland_repeats"], sync=sync)
        opt = _row(name, nsurf, len(o), "optiland", "float64", "forward", tm, float(passed.mean()))
        opt["rays_from"] = "on_axis_valid"
        for (dtype, certify), t in times.items():
            r = _row(name, nsurf, len(o), "jaxbokeh", dtype, "forward", t, 1.0)
            r.update(rays_from="on_axis_valid", certify=certify, ratio=tm.median_s / t.median_s,
                     goal=cfg["side_goal"][dtype])  # fmt: skip
            rows.append(r)
            log(_line(r) + f" certify={certify} ratio {r['ratio']:.1f}x")
        if cfg["x64_off"]:
            off = _x64_off(path, o, d, int(cfg["side_repeats"]), cfg["cpu_devices"])
            on = times["float32", True].median_s
            r = dict(rows[-4], median_s=off["median_s"], runs_s=off["runs_s"], x64=False,
                     rays_surfaces_per_s=len(o) * nsurf / off["median_s"],
                     ratio=tm.median_s / off["median_s"], x64_on_over_off=on / off["median_s"])
            r["first_call_s"] = r["compile_s"] = float("nan")  # fmt: skip
            rows.append(r)
            log(_line(r) + f" x64 off (subprocess) ratio {r['ratio']:.1f}x")
        rows.append(opt)
        log(_line(opt))
    return rows


def side_markdown(rows, goal) -> str:
    """The headline table: one line per lens."""
    head = (
        "## Side by side with Optiland (headline)\n\n"
        "Identical on-axis rays that all pass (an n x n grid over 0.9 of the pupil, kept where "
        "jaxbokeh and Optiland both reach the image, so Optiland's Newton converges on every "
        "ray); ratio = Optiland's median time / jaxbokeh's on the same rays (Optiland NumPy "
        f"float64, tol {goal['tol']:g} mm). Goal: >= {goal['float32']:g}x in float32 and >= "
        f"{goal['float64']:g}x in float64, with the certificate on. jaxbokeh's four variants "
        "were alternated call by call; `f32 x64 off` is the float32 trace in a subprocess with "
        "x64 disabled (the main run has x64 on), `x64 on/off` its time ratio (1 = no "
        "dependence).\n\n"
        "| lens | S | rays | Optiland s | f32 s | f32 ratio | f32 no-cert ratio "
        "| f32 cert/no-cert time "
        "| f64 s | f64 ratio | f64 no-cert ratio | f64 cert/no-cert time | f32 x64 off s "
        "| x64 on/off | f32 M ray-surf/s |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    )
    lines = []
    for name in dict.fromkeys(r["lens"] for r in rows):
        mine = [r for r in rows if r["lens"] == name]
        opt = next(r for r in mine if r["engine"] == "optiland")
        jb_rows = {(r["dtype"], r["certify"]): r for r in mine
                   if r["engine"] == "jaxbokeh" and r.get("x64", True)}  # fmt: skip
        off = next((r for r in mine if r.get("x64") is False), None)
        f32, f32n = jb_rows["float32", True], jb_rows["float32", False]
        f64, f64n = jb_rows["float64", True], jb_rows["float64", False]
        cells = [name, opt["surfaces"], opt["rays"], f"{opt['median_s']:.3f}",
                 f"{f32['median_s']:.4f}", f"**{f32['ratio']:.1f}x**", f"{f32n['ratio']:.1f}x",
                 f"{f32['median_s'] / f32n['median_s']:.2f}",
                 f"{f64['median_s']:.4f}", f"**{f64['ratio']:.1f}x**", f"{f64n['ratio']:.1f}x",
                 f"{f64['median_s'] / f64n['median_s']:.2f}",
                 f"{off['median_s']:.4f}" if off else "",
                 f"{off['x64_on_over_off']:.2f}" if off else "",
                 f"{f32['rays_surfaces_per_s'] / 1e6:.1f}"]  # fmt: skip
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return head + "\n".join(lines) + "\n"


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
        "vg/fwd: value-and-grad time over the forward time (goal <= 5).\n\n"
        "| lens | S | rays | engine | dtype | mode | compile s | median s | M ray-surf/s "
        "| valid | vs Optiland | vs surviving | vg/fwd |\n"
        "|---|---:|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n"
    )
    if result.get("side_by_side"):
        goal = dict(result["config"]["side_goal"], tol=result["config"]["optiland_tol"])
        head = head.replace("Rate: rays x", "\n\n" + side_markdown(result["side_by_side"], goal)
                            + "\n## Throughput (a grid over 1.1 of the pupil at a field "
                            "angle)\n\nRate: rays x", 1)
    body = [
        f"| {r['lens']} | {r['surfaces']} | {r['rays']} | {r['engine']} | {r['dtype']} | "
        f"{r['mode']} | {r['compile_s']:.2f} | {r['median_s']:.4f} | "
        f"{r['rays_surfaces_per_s'] / 1e6:.2f} | {r['valid_fraction']:.1%} | "
        + (f"{r['vs_optiland']:.1f}x |" if "vs_optiland" in r else " |")
        + (f" {r['vs_optiland_valid']:.1f}x |" if "vs_optiland_valid" in r else " |")
        + (f" {r['vg_over_forward']:.1f} |" if "vg_over_forward" in r else " |")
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
