"""The shipped defaults on the stress set, and the cost of the first-crossing certificate.

A quick companion of `solver_stress.py` (which runs every method at every count and takes
over an hour on a shared 2-core machine): the default solvers and the two worst bracketed
rows on all local stress rays, the phone lenses traced whole with tuning, and the float32
trace time of three patents with and without `certify`, interleaved in one process. The
stress set and its numerics are shared with solver_stress.py (`jaxbokeh.study`).

    python experiments/stress_defaults.py [configs/experiments/stress_defaults.yaml]

Writes stress_defaults.json and stress_defaults.md into `out_dir` (or --out DIR).
"""

from __future__ import annotations

import time

import common
import numpy as np

DEFAULTS = dict(
    stress_set="configs/stress/stress_set.yaml",
    max_rays_per_family=None,  # None: as in the stress set
    whole_lens_grid=None,  # rays per side of the phone lenses' grids; None: as in the set
    rows=[["false_position", 2, "float32"], ["false_position", 4, "float64"],
          ["false_position", 8, "float64"], ["illinois", 8, "float64"]],
    phones=["phone4_f1.9", "phone5_f1.8"], pixel_pitch_mm=0.004,
    patents=["nikon_z14-30_f4_JP2019008031_ex1", "sony_fe55_f1.8_za_US20150092100_ex1",
             "canon_rf50_f1.2L_US20190265441_ex2"],
    certify_grid=256, certify_repeats=15, x64=True,
)  # fmt: skip


def local_rows(cfg, spec):
    import jax

    import jaxbokeh as jb
    import jaxbokeh.study as st

    surfaces = st.stress_surfaces(spec, common.stress_prescriptions(spec))
    cases = st.stress_set(spec, surfaces)
    rows = []
    for name, k, dt in cfg["rows"]:
        res = st.run_local(cases, surfaces, jb.make_solver(name, k), "sphere", np.dtype(dt))
        ref_t, ref_code = st.references(cases, surfaces, np.dtype(dt))
        lab = st.classify(res, ref_t, ref_code, np.dtype(dt), spec["wrong_root_mm"], 1e3)
        rows.append(dict(method=name, iterations=k, dtype=dt, rays=len(ref_t),
                         **{c: int(lab[c].sum()) for c in st.STRESS_COUNTS}))  # fmt: skip
        common.log(str(rows[-1]))
        jax.clear_caches()
    return rows


def phone_rows(cfg, spec):
    import jax.numpy as jnp

    import jaxbokeh as jb
    import jaxbokeh.study as st

    wl = spec["whole_lens"]
    rows = []
    for stem in cfg["phones"]:
        path = common.STRESS_DIR / f"{stem}.yaml"
        lens64 = jb.load_lens(path, jnp.float64)
        rays = st.lens_rays(lens64, wl["fields_deg"], wl["grid"], wl["fill"])
        ref_pos, ref_ok = st.reference_trace(lens64, np.asarray(rays.origins),
                                             np.asarray(rays.directions))  # fmt: skip
        for dt in (jnp.float32, jnp.float64):
            tuned, rep = jb.tune_lens(jb.load_lens(path, dt), pixel_pitch_mm=cfg["pixel_pitch_mm"])
            r = jb.Rays(rays.origins.astype(dt), rays.directions.astype(dt), rays.wavelength)
            for label, lens in (("tuned", tuned), ("default", jb.load_lens(path, dt))):
                res = jb.trace(lens, r)
                st_ = np.asarray(res.status)
                ok = st_ == 0
                err = np.linalg.norm(
                    (np.asarray(res.positions, np.float64) - ref_pos)[:, :2], axis=1
                )
                rows.append(dict(
                    lens=stem, dtype=np.dtype(dt).name, trace=label,
                    iterations=[c.iterations for c in rep.surfaces] if label == "tuned" else None,
                    ok_and_reference=int(np.sum(ok & ref_ok)), reference_valid=int(ref_ok.sum()),
                    ok_without_reference=int(np.sum(ok & ~ref_ok)),
                    max_err_mm=float(err[ok & ref_ok].max(initial=0.0)),
                    status_of_reference_valid=np.bincount(st_[ref_ok], minlength=7).tolist(),
                ))  # fmt: skip
                common.log(str(rows[-1]))
    return rows


def certify_rows(cfg):
    import jax.numpy as jnp

    import jaxbokeh as jb

    rows, n = [], cfg["certify_grid"]
    for stem in cfg["patents"]:
        lens = jb.load_lens(common.lens_file(stem), jnp.float32)
        rays = jb.collimated_grid(lens, n, 10.0, fill=1.0)

        def run(c, lens=lens, rays=rays):
            jb.trace(lens, rays, jb.FalsePosition(2), certify=c).positions.block_until_ready()

        for c in (True, False):
            run(c), run(c)
        ts = {True: [], False: []}
        for _ in range(cfg["certify_repeats"]):
            for c in (True, False):
                t0 = time.perf_counter()
                run(c)
                ts[c].append(time.perf_counter() - t0)
        on, off = (1e3 * float(np.median(ts[c])) for c in (True, False))
        rows.append(dict(lens=stem, rays=n * n, certify_ms=on, no_certify_ms=off,
                         ratio=on / off, load_avg=common.load_average()))  # fmt: skip
        common.log(str(rows[-1]))
    return rows


def markdown(out) -> list[str]:
    from jaxbokeh.study import STRESS_COUNTS

    cols, m = list(STRESS_COUNTS), out["meta"]
    lines = ["# Defaults on the stress set (local rays)", ""]
    lines += common.table(["method (k)", "dtype", *cols], (
        [f"{r['method']} ({r['iterations']})", r["dtype"], *(r[c] for c in cols)]
        for r in out["local"]), len(cols))  # fmt: skip
    lines += ["", "# Phone lenses, whole trace", ""]
    lines += common.table(
        ["lens", "dtype", "trace", "counts", "OK & ref", "ref valid", "OK without ref",
         "max err mm"],
        ([r["lens"], r["dtype"], r["trace"], r["iterations"], r["ok_and_reference"],
          r["reference_valid"], r["ok_without_reference"], f"{r['max_err_mm']:.2g}"]
         for r in out["phones"]), 4)  # fmt: skip
    lines += ["", "# First-crossing certificate cost (float32, FalsePosition(2), median, "
              "interleaved)", ""]  # fmt: skip
    lines += common.table(["lens", "rays", "certify ms", "no certify ms", "ratio"], (
        [r["lens"], r["rays"], f"{r['certify_ms']:.1f}", f"{r['no_certify_ms']:.1f}",
         f"{r['ratio']:.2f}"] for r in out["certify"]), 4)  # fmt: skip
    lines.append(f"\nMachine: {m['cpu']}, {m['cpu_count']} cores, load average "
                 f"{m['load_avg'][0]:.1f} at the end; commit {m['git_commit']}; "
                 f"wall {m['runtime_s']:.0f} s.")  # fmt: skip
    return lines


def main(argv=None):
    run = common.start("stress_defaults", DEFAULTS, argv, __doc__)
    cfg = run.config
    spec = common.load_stress_set(cfg["stress_set"], cfg["max_rays_per_family"])
    if cfg["whole_lens_grid"] is not None:
        spec["whole_lens"]["grid"] = cfg["whole_lens_grid"]
    out = dict(local=local_rows(cfg, spec), phones=phone_rows(cfg, spec),
               certify=certify_rows(cfg))  # fmt: skip
    out["meta"] = run.metadata(config=cfg)
    run.write_json("stress_defaults.json", out)
    lines = markdown(out)
    run.write_markdown("stress_defaults.md", lines)
    common.log("\n".join(lines))


if __name__ == "__main__":
    main()
