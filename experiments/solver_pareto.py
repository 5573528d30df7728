"""Cost vs accuracy of the aspheric root finders: time per ray-surface against hit error.

For every shipped lens with an aspheric surface, collimated grid x grid beams over `fill`
x the entrance pupil at fractions of the lens's usable field (the last angle at which half
of a 21-ray meridional fan passes, the rule of `jaxbokeh.io._plot.default_fields`, here
applied with the float64 reference tracer) go through `jaxbokeh.study.reference_tracer`; the rays
arriving at each aspheric surface (local frame: previous hit minus the vertex, direction
after the previous surface) whose hit lies inside the clear aperture are the test set.

* Solve in isolation: `jaxbokeh.trace.asphere_hit(o, d, surf, solver, tol)`,
  jitted, on those rays cast to the dtype (tol 1e-4 mm float32, 1e-9 mm float64, as the
  tracer), for every solver in `jaxbokeh.solvers.SOLVERS` with 1..8 iterations plus false
  position with plane-slab proxies (`rebuild_proxies(lens, "plane")`). Time: median of
  `repeats` calls, every method and surface interleaved in one process, divided by the rays
  (each surface's rays are cyclically padded to one length: one compilation per method).
  Aspheric coefficient vectors are zero-padded to the longest among the lenses (6 terms).
* Error against the float64 root of the *same* (dtype-cast) ray: `reference_bisections`
  bisection steps in the sphere-proxy bracket, then `reference_newton` Newton steps
  (last step <= 1e-13 mm), cross-checked on every ray against the reference tracer's own
  Newton from the vertex plane. Per ray: |dz| of the hit point (computed in the dtype,
  o + t d, as the tracer does), the distance along the ray and |z - sag(r)| at the returned
  hit (float64 sag of the exact surface). Rays whose status is not OK (not converged /
  not bracketed) are counted and their error reported in separate columns.
* The float32 floor: a float32 coordinate of 8-16 mm is spaced 9.5e-7 mm, so the target is
  1e-6 mm + 1 ulp of the hit's largest coordinate (README "Accuracy").
* Context: the whole-lens `jaxbokeh.trace` with the default solver, per ray-surface.

The numerics are `jaxbokeh.study` (`pareto_cases`, `pareto_compile`, `pareto_evaluate`, ...);
this script times them, writes and draws.

    python experiments/solver_pareto.py [configs/experiments/solver_pareto.yaml] [--out DIR]

Writes solver_pareto.{json,md,png} and solver_iterations_hist.png into `out_dir` (or DIR).
Single host device (no `use_cpu_cores`).
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time

import common
import numpy as np

DEFAULTS = dict(
    lenses="aspheric", grid=64, fill=1.05, field_fractions=[0.0, 0.33, 0.67, 1.0],
    dtypes=["float32", "float64"], methods={"false_position": ["false_position", "sphere"]},
    iterations=[1, 2, 3, 4, 5, 6, 7, 8], repeats=7, trace_repeats=7, reference_bisections=60,
    reference_newton=4, floor_mm=1e-6, tight_float64_mm=1e-12, compile_threads=2, x64=True,
)  # fmt: skip
OUTPUTS = ("solver_pareto.json", "solver_pareto.md", "solver_pareto.png",
           "solver_iterations_hist.png")  # fmt: skip


def setup_of(cfg):
    from jaxbokeh.study import ParetoSetup

    fields = {f.name: cfg[f.name] for f in dataclasses.fields(ParetoSetup)}
    fields["methods"] = {k: tuple(v) for k, v in fields["methods"].items()}
    return ParetoSetup(**{k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()})


def time_all(cfg, cases, compiled, log):
    """Median seconds per (method, surface) over interleaved repeats."""
    import jax

    times = {(key, j): [] for key in compiled for j in range(len(cases))}
    for _ in range(cfg["repeats"]):
        for key, fn in compiled.items():
            kind = cfg["methods"][key[1]][1]
            for j, case in enumerate(cases):
                c = case["by_dtype"][key[0]]
                t0 = time.perf_counter()
                jax.block_until_ready(fn(c["oj"], c["dj"], c["surf"][kind]))
                times[(key, j)].append(time.perf_counter() - t0)
    log(f"timed {len(compiled)} variants x {len(cases)} surfaces x {cfg['repeats']} repeats")
    return times


def time_trace(cfg, fields, log):
    """Whole-lens jaxbokeh.trace, default solver: median s and ns per ray-surface."""
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb

    rows = []
    if not cfg["trace_repeats"]:
        return rows
    for name, fl in fields.items():
        for dt in cfg["dtypes"]:
            lens = jb.load_lens(common.lens_file(name), jnp.dtype(dt))
            grids = [jb.collimated_grid(lens, cfg["grid"], f, fill=cfg["fill"]) for f in fl]
            rays = jb.Rays(
                jnp.concatenate([g.origins for g in grids]),
                jnp.concatenate([g.directions for g in grids]),
                grids[0].wavelength,
            )
            t0 = time.perf_counter()
            res = jax.block_until_ready(jb.trace(lens, rays))
            first = time.perf_counter() - t0
            runs = []
            for _ in range(cfg["trace_repeats"]):
                t0 = time.perf_counter()
                jax.block_until_ready(jb.trace(lens, rays))
                runs.append(time.perf_counter() - t0)
            med = statistics.median(runs)
            rows.append(
                dict(
                    lens=name,
                    dtype=dt,
                    rays=rays.count,
                    surfaces=lens.num_surfaces,
                    aspheric_surfaces=int(jnp.sum(lens.aspheric)),
                    median_s=med,
                    runs_s=runs,
                    first_call_s=first,
                    ns_per_ray_surface=1e9 * med / (rays.count * lens.num_surfaces),
                    valid_fraction=float(jnp.mean(res.status == 0)),
                )
            )
            log(f"trace {name} {dt}: {rows[-1]['ns_per_ray_surface']:.1f} ns per ray-surface")
    return rows


# ---- the study ---------------------------------------------------------------------------


def run_study(run, log=common.log) -> dict:
    import jaxbokeh as jb
    import jaxbokeh.study as st

    cfg = run.config
    setup = setup_of(cfg)
    names = common.lens_names(cfg["lenses"])
    prescriptions = {n: jb.load_prescription(common.lens_file(n)) for n in names}
    cases, fields, n_pad = st.pareto_cases(prescriptions, setup, log)
    t0 = time.perf_counter()
    compiled = st.pareto_compile(setup, cases, cfg["compile_threads"])
    log(f"compiled {len(compiled)} solver variants in {time.perf_counter() - t0:.1f} s")
    rows, flags, worst = st.pareto_evaluate(setup, cases, compiled)
    log(f"evaluated {len(compiled)} variants on {len(cases)} surfaces")
    times = time_all(cfg, cases, compiled, log)
    for r in rows:
        key = (r["dtype"], r["method"], r["iterations"])
        js = [
            j
            for j, c in enumerate(cases)
            if r["scope"] == "all" or (c["lens"] == r["lens"] and c["surface"] == r["surface"])
        ]
        meds = [statistics.median(times[(key, j)]) for j in js]
        r["ns_per_ray_surface"] = 1e9 * sum(meds) / (len(js) * n_pad)
        r["median_s_per_surface"] = meds if r["scope"] == "surface" else None
    trace_rows = time_trace(cfg, fields, log)
    checks = [
        dict(
            lens=c["lens"],
            surface=c["surface"],
            arriving=c["arriving"],
            **{f"{dt}_rays": c["by_dtype"][dt]["n"] for dt in cfg["dtypes"]},
            **{f"{dt}_check": c["by_dtype"][dt]["check"] for dt in cfg["dtypes"]},
        )
        for c in cases
    ]
    ulp = [
        st.ulp32(np.abs(c["by_dtype"][dt]["p_ref"]).max(initial=0))
        for c in cases
        for dt in cfg["dtypes"]
    ]
    meta = run.metadata(
        padded_rays_per_surface=n_pad, tolerance_mm=st.PARETO_TOLERANCE, config=cfg
    )
    return dict(
        meta=meta,
        fields_deg=fields,
        surfaces=checks,
        rows=rows,
        trace=trace_rows,
        histogram=st.iteration_histogram(setup, flags),
        claim=st.paper_claim(setup, cases, rows, flags, worst),
        pareto=st.pareto_fronts(rows),
        ulp32_max=float(max(ulp)),
    )


# ---- outputs -----------------------------------------------------------------------------


def _e(x):
    return "-" if x is None else ("inf" if not math.isfinite(x) else f"{x:.1e}")


def markdown(result) -> str:
    meta, rows = result["meta"], result["rows"]
    floor = meta["config"]["floor_mm"]
    lines = [
        "# Aspheric root finders: cost vs accuracy",
        "",
        f"`python experiments/solver_pareto.py` ({meta['date_utc']}, jax {meta['jax']}, "
        f"{meta['cpu']}, {meta['cpu_count']} cores, one host device; runtime "
        f"{meta['runtime_s']:.0f} s). Every aspheric surface of "
        f"{len(result['fields_deg'])} shipped lenses; "
        f"{meta['config']['grid']}^2 collimated rays per field over "
        f"{meta['config']['fill']} x the entrance pupil at fields (deg) "
        + ", ".join(f"{k.split('_')[0]} {v}" for k, v in result["fields_deg"].items())
        + "; rays hitting each asphere inside its clear aperture (float64 reference). "
        f"Time: `asphere_hit` alone, median of {meta['config']['repeats']} interleaved calls "
        "/ rays. Errors against the float64 root of the same (dtype-cast) ray, polished to "
        "1e-13 mm: |dz| of the hit point, distance along the ray, |z - sag(r)| at the hit. "
        "'ok' columns: rays with status OK; 'not ok': not converged (final Newton step > "
        "1e-4 mm float32 / 1e-9 mm float64) or not bracketed, with their largest |dz|.",
        "",
        "| method | dtype | k | ns / ray-surface | max \\|dz\\| ok | p99 \\|dz\\| ok | median "
        "\\|dz\\| ok | max along-ray ok | max sag residual ok | % ok | not ok (nc/nb) | "
        f"max \\|dz\\| not ok | % <= {floor:g} mm (dz and along) | % <= floor |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in (r for r in rows if r["scope"] == "all"):
        lines.append(
            f"| {r['method']} | {r['dtype']} | {r['iterations']} | {r['ns_per_ray_surface']:.1f}"
            f" | {_e(r['dz_ok']['max'])} | {_e(r['dz_ok']['p99'])} | {_e(r['dz_ok']['median'])}"
            f" | {_e(r['along_ok']['max'])} | {_e(r['sag_ok']['max'])}"
            f" | {100 * r['ok'] / r['rays']:.2f} | {r['not_converged']}/{r['not_bracketed']}"
            f" | {_e(r['dz_not_ok_max'])} | {100 * r['within_both'] / r['rays']:.2f}"
            f" | {100 * r['within_floor'] / r['rays']:.2f} |"
        )
    lines += _md_claim(result, floor) + _md_pareto(result) + _md_trace(result) + _md_checks(result)
    return "\n".join(lines) + "\n"


def _md_claim(result, floor):
    lines = [
        "",
        f"## float32 false position (sphere proxies): rays within {floor:g} mm of the float64 root",
        "",
        "'floor': within 1e-6 mm + 1 float32 ulp of the hit's largest coordinate, in |dz| and "
        "along the ray. Failing rays: surface (rays, largest error in mm, of them within the "
        "ulp floor, still above 1e-6 mm with the most iterations, smallest r / semi-diameter).",
        "",
        f"| lens | k | rays | % \\|dz\\| <= {floor:g} | % along <= {floor:g} | % both | "
        "% <= floor | max \\|dz\\| | max along | rays above 1e-6 mm |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for c in result["claim"]:
        fails = "; ".join(
            f"s{f['surface']}: {f['rays']} ({_e(f['max_err_mm'])}, {f['within_ulp_floor']} "
            f"in floor, {f['still_above_at_kmax']} persist, r/sd >= {f['r_over_sd_min']:.2f})"
            for f in c["fails"]
        )
        n = c["rays"]
        lines.append(
            f"| {c['lens']} | {c['iterations']} | {n} | {100 * c['within_dz'] / n:.2f} | "
            f"{100 * c['within_along'] / n:.2f} | {100 * c['within_both'] / n:.2f} | "
            f"{100 * c['within_floor'] / n:.2f} | {_e(c['max_dz'])} | {_e(c['max_along'])} | "
            f"{fails or '-'} |"
        )
    return lines


def _md_pareto(result):
    lines = ["", "## Pareto fronts (time vs max |dz| over all rays, any status)", ""]
    for dt, front in result["pareto"].items():
        pts = ", ".join(
            f"{p['method']}({p['iterations']}) {p['ns_per_ray_surface']:.0f} ns "
            f"{_e(p['dz_all_max'])} mm"
            for p in front
        )
        lines.append(f"- {dt}: {pts}")
    return lines


def _md_trace(result):
    if not result["trace"]:
        return []
    lines = [
        "",
        "## Context: whole-lens `jaxbokeh.trace`, default solver (FalsePosition(2) float32, "
        "FalsePosition(4) float64), same rays, one host device",
        "",
        "| lens | dtype | rays | surfaces (aspheric) | ns / ray-surface | valid |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in result["trace"]:
        lines.append(
            f"| {r['lens']} | {r['dtype']} | {r['rays']} | {r['surfaces']} "
            f"({r['aspheric_surfaces']}) | {r['ns_per_ray_surface']:.1f} | "
            f"{100 * r['valid_fraction']:.1f}% |"
        )
    return lines


def _md_checks(result):
    worst = max(
        (c[k] for c in result["surfaces"] for k in c if k.endswith("_check")),
        key=lambda c: c["max_vs_reference_tracer_mm"],
    )
    n = sum(c.get("float64_rays", c.get("float32_rays", 0)) for c in result["surfaces"])
    return [
        "",
        f"Reference roots: {len(result['surfaces'])} aspheric surfaces, {n} rays; polished "
        "bisection root vs the reference tracer's Newton: largest difference "
        f"{worst['max_vs_reference_tracer_mm']:.1e} mm.",
    ]


def write_outputs(run, result) -> None:
    out_json, out_md, out_png, out_hist = (run.path(n) for n in OUTPUTS)
    run.write_json(out_json.name, result)
    run.write_markdown(out_md.name, markdown(result))
    plot_pareto(result, out_png)
    plot_histogram(result, out_hist)


# ---- figures -----------------------------------------------------------------------------

CLIP_MM = 10.0  # larger (or non-finite) errors are drawn at this height as triangles


def plot_pareto(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dts = list(result["pareto"])
    fig, axes = plt.subplots(1, len(dts), figsize=(7.5 * len(dts), 6.2), squeeze=False)
    methods = list(dict.fromkeys(r["method"] for r in result["rows"]))
    colors = dict(zip(methods, plt.cm.tab10.colors, strict=False))
    floor = result["meta"]["config"]["floor_mm"]
    for ax, dt in zip(axes[0], dts, strict=True):
        for m in methods:
            sel = [
                r
                for r in result["rows"]
                if r["scope"] == "all" and r["dtype"] == dt and r["method"] == m
            ]
            x = np.array([r["ns_per_ray_surface"] for r in sel])
            y = np.array([r["dz_all_max"] for r in sel], float)
            clipped = ~(y <= CLIP_MM)
            y = np.where(clipped, CLIP_MM, np.maximum(y, 1e-17))
            ax.plot(x, y, "-", color=colors[m], lw=1.3, label=m)
            ax.plot(x[~clipped], y[~clipped], "o", color=colors[m], ms=5)
            ax.plot(x[clipped], y[clipped], "^", color=colors[m], ms=7)
            for xi, yi, r in zip(x, y, sel, strict=True):
                if r["iterations"] not in (1, 2, 3, 8):  # fewer labels where points crowd
                    continue
                ax.annotate(
                    str(r["iterations"]),
                    (xi, yi),
                    xytext=(3, 2),
                    textcoords="offset points",
                    fontsize=7,
                    color=colors[m],
                )
        ax.axhline(floor, color="k", ls=":", lw=1, label=f"{floor:g} mm")
        if dt == "float32":
            f32 = floor + result["ulp32_max"]
            ax.axhline(
                f32,
                color="k",
                ls="--",
                lw=1,
                label=f"float32 floor: 1e-6 mm + 1 ulp ({f32:.2g} mm)",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(top=CLIP_MM * 4)
        ax.set_xlabel("asphere_hit time per ray-surface (ns, one CPU core)")
        ax.set_ylabel("max |dz| of the hit over all rays (mm)")
        ax.set_title(f"{dt}: labels = iterations; triangles: > {CLIP_MM:g} mm or non-finite")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Aspheric root finders on the shipped lenses: cost vs worst hit error")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_histogram(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = list(dict.fromkeys((h["dtype"], h["target_mm"]) for h in result["histogram"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 5.2), squeeze=False)
    for ax, (dt, floor) in zip(axes[0], panels, strict=True):
        hs = [h for h in result["histogram"] if (h["dtype"], h["target_mm"]) == (dt, floor)]
        bins = list(hs[0]["counts"])
        w = 0.8 / len(hs)
        for j, h in enumerate(hs):
            frac = np.array([h["counts"][b] for b in bins]) / h["rays"] * 100
            x = np.arange(len(bins)) + (j - (len(hs) - 1) / 2) * w
            ax.bar(
                x, np.maximum(frac, 1e-4), w, label=h["method"], color=plt.cm.tab10.colors[j % 10]
            )
        ax.set_xticks(np.arange(len(bins)), [b if b != "never" else f"> {bins[-2]}" for b in bins])
        ax.set_yscale("log")
        ax.set_ylim(1e-3, 150)
        ax.set_xlabel("iterations a ray needs (smallest k that reaches the target)")
        ax.set_ylabel("% of rays")
        target = f"{floor:g} mm + 1 ulp" if dt == "float32" else f"{floor:g} mm"
        ax.set_title(f"{dt}: |dz| and along-ray error <= {target}")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle("Iterations each ray needs to reach the target (all valid rays of all aspheres)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    run = common.start("solver_pareto", DEFAULTS, argv, __doc__)
    result = run_study(run)
    write_outputs(run, result)
    common.log(markdown(result))


if __name__ == "__main__":
    main()
