"""Where the aspheric root finders fail: every method in `SOLVERS` on a stress set.

The stress set (`configs/stress/stress_set.yaml`) has ray families in the local frame of
steep surfaces of two phone lenses of our own (`configs/stress/phone*.yaml`) and of three
synthetic surfaces: grazing incidence (80-89.5 deg), at and just beyond the rim, large
field, near the conic's domain edge, misses, meridional rays crossing a wavy surface
several times, and float32 round-off near the vertex (tiny r, tiny angles, far origins).
The true first hit of every ray comes from the float64 reference
`jaxbokeh.solvers.reference.first_hit` (dense sampling, bisection, Newton polish), on the
ray as rounded to the dtype under test.

Each method (plus false position on plane-slab proxies) runs at a few iteration counts in
float32 and float64, through `jaxbokeh.trace.asphere_hit` (local frame; a hit beyond the
semi-diameter is vignetted as in `trace`) and through whole-lens `jaxbokeh.trace` of the
phone lenses at large field with the beam overfilling the stop. The numerics (rays,
references, runs, labels) are `jaxbokeh.study` (`stress_set`, `run_local`, `classify`, ...).
Counts per ray: `jaxbokeh.study.STRESS_COUNTS`, defined in the docstring of `jaxbokeh/study/_stress.py`
(nan, diverged, wrong_root, outside_tol, ambiguous, not_bracketed, not_converged, lost,
grad_nan).

    python experiments/solver_stress.py [configs/experiments/solver_stress.yaml] [--out DIR]

Writes solver_stress.json and solver_stress.md into `out_dir` (or DIR).
"""

from __future__ import annotations

import time

import common
import numpy as np

DEFAULTS = dict(
    stress_set="configs/stress/stress_set.yaml",
    methods=dict(solvers=common.REQUIRED, plane_proxy=[], iterations=common.REQUIRED,
                 dtypes=common.REQUIRED),
    max_rays_per_family=None,  # fewer rays per family (smoke runs); None: as in the set
    whole_lens_grid=None,  # rays per side of the whole-lens grids; None: as in the set
    x64=True,
)  # fmt: skip


def methods(m):
    """(solver name, plane proxies?, iterations, dtype) of every row of the study."""
    out = [(name, False) for name in m["solvers"]] + [(name, True) for name in m["plane_proxy"]]
    return [(n, p, k, dt) for n, p in out for k in m["iterations"] for dt in m["dtypes"]]


def study(cfg, spec, log=common.log):
    """Every method of `cfg["methods"]` on the stress set `spec`: local and whole-lens rows."""
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.study import (
        STRESS_COUNTS as COUNTS,
        classify,
        classify_lens,
        lens_rays,
        reference_trace,
        references,
        run_lens,
        run_local,
        solver_of,
        stress_set,
        stress_surfaces,
    )

    surfaces = stress_surfaces(spec, common.stress_prescriptions(spec))
    cases = stress_set(spec, surfaces)
    families = np.concatenate([[c["family"]] * len(c["o"]) for c in cases])
    names = np.concatenate([[c["surface"]] * len(c["o"]) for c in cases])
    refs = {dt: references(cases, surfaces, np.dtype(dt)) for dt in cfg["methods"]["dtypes"]}
    wl = spec["whole_lens"]
    lens_refs = {}
    for stem in spec["lenses"]:
        lens64 = jb.load_lens(common.STRESS_DIR / f"{stem}.yaml", jnp.float64)
        rays = lens_rays(lens64, wl["fields_deg"], wl["grid"], wl["fill"])
        for dt in cfg["methods"]["dtypes"]:
            o = np.asarray(rays.origins).astype(dt)
            dd = np.asarray(rays.directions).astype(dt)
            lens_refs[stem, dt] = (
                jb.Rays(o, dd, dtype=np.dtype(dt)),
                reference_trace(lens64, o, dd),
            )
    rows, lens_rows, examples = [], [], {}
    for name, plane, k, dt in methods(cfg["methods"]):
        # hundreds of compiled traces in one process exhaust LLVM's code memory
        # ("Cannot allocate memory"): drop them between configurations
        jax.clear_caches()
        dtype = np.dtype(dt)
        solver, kind = solver_of(name, k, plane)
        label = name + ("+plane" if plane else "")
        t0 = time.perf_counter()
        res = run_local(cases, surfaces, solver, kind, dtype)
        lab = classify(res, *refs[dt], dtype, spec["wrong_root_mm"], spec["diverged_mm"])
        for fam in dict.fromkeys(families):
            sel = families == fam
            row = dict(method=label, iterations=k, dtype=dt, family=fam, rays=int(sel.sum()))
            row |= {c: int(np.sum(lab[c][sel])) for c in COUNTS}
            row["max_err_mm"] = float(lab["err"][sel].max(initial=0))
            rows.append(row)
        for c in ("wrong_root", "nan", "diverged"):  # first reproducer of each failure kind
            idx = np.nonzero(lab[c])[0]
            if idx.size:
                i = int(idx[0])
                examples.setdefault(f"{label}/{k}/{dt}/{c}", dict(
                    family=str(families[i]), surface=str(names[i]),
                    o=res["o"][i].astype(float).tolist(), d=res["d"][i].astype(float).tolist(),
                    t=float(res["t"][i]), t_ref=float(refs[dt][0][i]), code=int(res["code"][i]),
                    ref_code=int(refs[dt][1][i]),
                ))  # fmt: skip
        for stem in spec["lenses"]:
            lens = jb.load_lens(common.STRESS_DIR / f"{stem}.yaml", dtype)
            if plane:
                lens = jb.rebuild_proxies(lens, kind="plane")
            rays, (ref_pos, ref_valid) = lens_refs[stem, dt]
            out = run_lens(lens, rays, solver)
            lr = dict(method=label, iterations=k, dtype=dt, lens=stem, rays=rays.count)
            lens_rows.append(
                lr | classify_lens(out, ref_pos, ref_valid, dtype, spec["wrong_root_mm"])
            )
        log(f"{label:>22} k={k} {dt}: {time.perf_counter() - t0:.1f} s")
    return dict(rows=rows, lens_rows=lens_rows, examples=examples,
                rays_local=int(len(families)))  # fmt: skip


def _table(rows, key_cols, cols):
    body = ([r.get(c, "-") for c in key_cols + cols] for r in rows)
    return common.table(key_cols + cols, body, len(cols))


def _summed(rows, by, counts):
    """Rows summed over the keys `by` (counts and rays added, the largest error kept)."""
    out = {}
    for r in rows:
        key = tuple(r[b] for b in by)
        acc = out.setdefault(key, dict(zip(by, key, strict=True)) | {c: 0 for c in counts} | {
            "rays": 0, "max_err_mm": 0.0})  # fmt: skip
        for c in counts + ("rays",):
            acc[c] += r[c]
        acc["max_err_mm"] = max(acc["max_err_mm"], r["max_err_mm"])
    for acc in out.values():
        acc["max_err_mm"] = f"{acc['max_err_mm']:.2g}"
    return list(out.values())


def markdown(result, spec, meta):
    from jaxbokeh.study import STRESS_COUNTS as COUNTS

    lines = [
        "# Where the root finders fail: the stress set",
        "",
        f"`experiments/solver_stress.py` on `{meta['stress_set']}` "
        f"({result['rays_local']} local rays in {len(spec['families'])} families; whole lenses "
        f"{', '.join(spec['lenses'])} at {spec['whole_lens']['fields_deg']} deg, "
        f"{spec['whole_lens']['grid']}^2 rays per field, fill {spec['whole_lens']['fill']}). "
        f"Runtime {meta['runtime_s']:.0f} s on {meta['cpu']} ({meta['cpu_count']} cores, load "
        f"average {meta['load_avg'][0]:.1f} at the end), commit {meta['git_commit']}.",
        "",
        "Counts of rays (see the script's docstring): nan = non-finite values; diverged = "
        f"hit beyond {spec['diverged_mm']:g} mm or 10 x the semi-diameter; wrong_root = "
        f"status OK but > {spec['wrong_root_mm']:g} mm from the reference first hit (or no "
        "reference hit in the aperture); outside_tol = OK, error above 1e-9 mm (float64) / "
        "1e-6 mm + 1 ulp (float32) but not wrong; not_bracketed = status 4; not_converged "
        "= status 5; lost = other non-OK status where the reference hits; grad_nan = rays "
        "with a non-finite derivative of t. max_err_mm over OK rays with a reference hit.",
        "",
        "## Local frame (asphere_hit), all families",
        "",
    ]
    cols = list(COUNTS) + ["max_err_mm"]
    summ = _summed(result["rows"], ["method", "iterations", "dtype"], COUNTS)
    lines += _table(summ, ["method", "iterations", "dtype"], cols)
    lines += ["", "## Per family, default iteration counts and Newton from the vertex", ""]
    pick = [r for r in result["rows"]
            if (r["method"] == "false_position" and (r["iterations"], r["dtype"]) in
                ((2, "float32"), (4, "float64")))
            or (r["method"] == "newton_vertex" and r["iterations"] in (4, 8))]  # fmt: skip
    lines += _table(pick, ["method", "iterations", "dtype", "family", "rays"], cols)
    lines += ["", "## Whole lenses (jaxbokeh.trace), image positions against the reference", ""]
    lcols = [c for c in COUNTS] + ["ok", "ref_valid", "max_err_mm"]
    lrows = [r | {"max_err_mm": f"{r['max_err_mm']:.2g}"} for r in result["lens_rows"]]
    lines += _table(lrows, ["method", "iterations", "dtype", "lens", "rays"], lcols)
    lines += ["", "grad_nan for whole lenses: non-finite entries of the loss gradient.", ""]
    return "\n".join(lines) + "\n"


def main(argv=None):
    run = common.start("solver_stress", DEFAULTS, argv, __doc__, blocks=("methods",))
    cfg = run.config
    spec = common.load_stress_set(cfg["stress_set"], cfg["max_rays_per_family"])
    if cfg["whole_lens_grid"] is not None:
        spec["whole_lens"]["grid"] = cfg["whole_lens_grid"]
    result = study(cfg, spec)
    meta = run.metadata(stress_set=cfg["stress_set"], config=cfg)
    result["runtime_s"] = meta["runtime_s"]
    result["meta"] = meta
    common.log(f"total {meta['runtime_s']:.0f} s")
    run.write_json("solver_stress.json", result)
    run.write_markdown("solver_stress.md", markdown(result, spec, meta))


if __name__ == "__main__":
    main()
