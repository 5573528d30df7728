"""Measure the tracer's design choices on the same lens and rays, in one run.

* scan over stacked surfaces (`unroll=1`) vs a fully unrolled loop (`unroll=True`, what a
  Python loop over surfaces compiles to): compile time and forward time;
* value-and-grad with the implicit-function gradient (stop-gradient solve + one Newton
  step) vs differentiating through the solver iterations, each with and without
  `jax.checkpoint` on the surface step; and how far the two gradients differ.

    python experiments/bench_design.py [--config configs/bench_design.yaml]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import time

import yaml

import jaxbokeh as jb

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _time(fn, repeats):
    import jax

    t0 = time.perf_counter()
    out = jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        ts.append(time.perf_counter() - t0)
    med = statistics.median(ts)
    return out, med, max(first - med, 0.0)


def bench_lens(name, grid, field_deg, repeats):
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    lens = jb.load_lens(ROOT / "configs" / "lenses" / f"{name}.yaml")
    rays = jb.collimated_grid(lens, grid, field_deg)
    work = rays.count * lens.num_surfaces
    rows = []

    def row(variant, mode, med, comp, extra=None):
        rows.append(
            {
                "lens": name,
                "variant": variant,
                "mode": mode,
                "median_s": med,
                "compile_s": comp,
                "mrays_surf_per_s": work / med / 1e6,
                **(extra or {}),
            }
        )

    for unroll in (1, True):
        f = eqx.filter_jit(lambda l, r, u=unroll: jb.trace(l, r, unroll=u).positions)
        _, med, comp = _time(lambda f=f: f(lens, rays), repeats)
        row("unrolled" if unroll is True else "scan", "forward", med, comp)
    grads = {}
    for implicit in (True, False):
        for remat in (True, False):

            def loss(l, implicit=implicit, remat=remat):
                res = jb.trace(l, rays, implicit_gradient=implicit, checkpoint=remat)
                xy = res.positions[:, :2]
                return jnp.sum(jnp.where(res.valid[:, None], xy * xy, jnp.float32(0)))

            vg = eqx.filter_jit(eqx.filter_value_and_grad(loss))
            (_, g), med, comp = _time(lambda vg=vg: vg(lens), repeats)
            grads[(implicit, remat)] = g
            label = "implicit" if implicit else "through iterations"
            label += ", checkpoint" if remat else ", no checkpoint"
            row(label, "value_and_grad", med, comp)
    a, b = grads[(True, True)], grads[(False, True)]
    asph = np.asarray(lens.aspheric)
    rel = float(
        np.max(np.abs(np.asarray(a.even - b.even)[asph])) / np.max(np.abs(np.asarray(a.even)[asph]))
    )
    rows[-1]["grad_rel_diff_vs_implicit"] = rel
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "bench_design.yaml"))
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    ndev = jb.use_cpu_cores(cfg.get("cpu_devices") or None)
    rows = []
    for name in cfg["lenses"]:
        for r in bench_lens(name, cfg["grid"], cfg["field_deg"], cfg["repeats"]):
            rows.append(r)
            print(
                f"{r['lens'][:28]:28s} {r['variant']:36s} {r['mode']:15s} "
                f"compile {r['compile_s']:6.2f} s  median {r['median_s'] * 1e3:8.1f} ms  "
                f"{r['mrays_surf_per_s']:7.1f} M/s"
            )
    meta = {
        "devices": ndev,
        "grid": cfg["grid"],
        "field_deg": cfg["field_deg"],
        "dtype": "float32",
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    (ROOT / cfg["out_json"]).write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    lines = [
        "# jaxbokeh design-choice benchmark",
        "",
        f"{meta['date']}, {ndev} host device(s), float32, {cfg['grid']}^2 rays at "
        f"{cfg['field_deg']} deg (experiments/bench_design.py). Median of repeated runs after "
        "compilation; grad rel. diff: max |dL/dA_i| difference from the implicit gradient.",
        "",
        "| lens | variant | mode | compile s | median ms | M ray-surf/s | grad rel. diff |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        d = r.get("grad_rel_diff_vs_implicit")
        lines.append(
            f"| {r['lens']} | {r['variant']} | {r['mode']} | {r['compile_s']:.2f} | "
            f"{r['median_s'] * 1e3:.1f} | {r['mrays_surf_per_s']:.1f} | "
            f"{'' if d is None else f'{d:.1e}'} |"
        )
    (ROOT / cfg["out_md"]).write_text("\n".join(lines) + "\n")
    print(f"wrote {cfg['out_json']} and {cfg['out_md']}")


if __name__ == "__main__":
    main()
