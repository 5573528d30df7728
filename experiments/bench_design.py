"""Measure the tracer's design choices on the same lens and rays, in one run.

* scan over stacked surfaces (`unroll=1`) vs a fully unrolled loop (`unroll=True`, what a
  Python loop over surfaces compiles to): compile time and forward time;
* value-and-grad with the implicit-function gradient (stop-gradient solve + one Newton
  step) vs differentiating through the solver iterations, each with and without
  `jax.checkpoint` on the surface step; and how far the two gradients differ.

    python experiments/bench_design.py [configs/experiments/bench_design.yaml] [--out DIR]

Writes bench_design.json and bench_design.md into `out_dir` (or DIR).
"""

from __future__ import annotations

import common

DEFAULTS = dict(lenses=common.REQUIRED, grid=512, field_deg=10.0, repeats=5, cpu_devices=0)


def _time(fn, repeats):
    tm, out = common.timed(fn, repeats)
    return out, tm.median_s, tm.compile_s


def bench_lens(name, grid, field_deg, repeats):
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    lens = jb.load_lens(common.lens_file(name))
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
    run = common.start("bench_design", DEFAULTS, argv, __doc__)
    cfg = run.config
    import jax

    ndev = len(jax.devices())
    rows = []
    for name in cfg["lenses"]:
        for r in bench_lens(name, cfg["grid"], cfg["field_deg"], cfg["repeats"]):
            rows.append(r)
            common.log(
                f"{r['lens'][:28]:28s} {r['variant']:36s} {r['mode']:15s} "
                f"compile {r['compile_s']:6.2f} s  median {r['median_s'] * 1e3:8.1f} ms  "
                f"{r['mrays_surf_per_s']:7.1f} M/s"
            )
    meta = run.metadata(grid=cfg["grid"], field_deg=cfg["field_deg"], dtype="float32")
    meta["date"] = meta["date_utc"]
    run.write_json("bench_design.json", {"meta": meta, "rows": rows})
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
    md = run.write_markdown("bench_design.md", lines)
    common.log(f"wrote {md} and bench_design.json")


if __name__ == "__main__":
    main()
