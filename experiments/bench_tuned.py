"""Tuned per-asphere iteration counts against the fixed defaults: speed and error.

For each shipped aspheric lens: `tune_lens` (a thousandth of a 4 um pixel at the image),
then 512^2 collimated rays at 10 deg traced with the fixed default (FalsePosition(2)
float32 / FalsePosition(4) float64) and with the tuned lens, forward wall time (best of
`repeat` after one compile, same process, interleaved) and the largest image-position
difference from a float64 Bisection(60) reference on rays valid in both.

    python experiments/bench_tuned.py [configs/experiments/bench_tuned.yaml] [--out DIR]

Writes `bench_tuned.json` and `bench_tuned.md` into `out_dir` (`grid`, `repeat` and the
lenses from the config).
"""

from __future__ import annotations

import time

import common

DEFAULTS = dict(lenses="aspheric", grid=512, repeat=5, x64=True)


def _best(fn, repeat):
    return common.timed(fn, repeat)[0].min_s


def run(lenses, grid: int, repeat: int):
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for path in map(common.lens_file, common.lens_names(lenses)):
        ref_lens = jb.load_lens(path, jnp.float64)
        if not bool(ref_lens.aspheric.any()):
            continue
        rays64 = jb.collimated_grid(ref_lens, grid, 10.0, dtype=jnp.float64)
        ref = jb.trace(ref_lens, rays64, jb.Bisection(60))
        for dtype in (jnp.float32, jnp.float64):
            lens = jb.load_lens(path, dtype)
            t0 = time.perf_counter()
            tuned, report = jb.tune_lens(lens)
            t_tune = time.perf_counter() - t0
            rays = jb.Rays(rays64.origins, rays64.directions, dtype=dtype)
            fwd = lambda l, rays=rays: jb.trace(l, rays).positions  # noqa: E731
            row = {"lens": path.stem, "dtype": jnp.dtype(dtype).name, "tune_s": t_tune,
                   "counts": {c.surface: c.iterations for c in report.surfaces}}  # fmt: skip
            for label, l in (("default", lens), ("tuned", tuned)):
                res = jb.trace(l, rays)
                both = np.asarray(res.valid & ref.valid)
                err = np.abs(np.asarray(res.positions, np.float64) - np.asarray(ref.positions))
                row[f"{label}_s"] = _best(lambda l=l, fwd=fwd: fwd(l), repeat)
                row[f"{label}_max_err_mm"] = float(err[both].max()) if both.any() else None
                row[f"{label}_valid"] = int(np.asarray(res.valid).sum())
            row["reference_valid"] = int(np.asarray(ref.valid).sum())
            rows.append(row)
            print(f"{path.stem:40s} {row['dtype']}: counts {row['counts']}  default "
                  f"{row['default_s'] * 1e3:.1f} ms err {row['default_max_err_mm']:.1e}  tuned "
                  f"{row['tuned_s'] * 1e3:.1f} ms err {row['tuned_max_err_mm']:.1e}")  # fmt: skip
    return rows


def main(argv=None) -> int:
    run_ = common.start("bench_tuned", DEFAULTS, argv, __doc__)
    cfg = run_.config
    rows = run(cfg["lenses"], cfg["grid"], cfg["repeat"])
    run_.write_json("bench_tuned.json", {"grid": cfg["grid"], "rows": rows,
                                         "meta": run_.metadata(config=cfg)})  # fmt: skip
    lines = [
        "# Tuned iteration counts vs fixed defaults",
        "",
        f"{cfg['grid']}^2 collimated rays at 10 deg, forward trace, best of {cfg['repeat']}, one "
        "CPU device; error: max |image position - float64 Bisection(60) reference| (mm) over "
        "rays valid in both; tuned for 4e-6 mm at the image.",
        "",
        "| lens | dtype | tuned counts | default ms | tuned ms | default max err | "
        "tuned max err | valid default / tuned / reference |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        counts = ", ".join(f"s{k}:{v}" for k, v in r["counts"].items())
        lines.append(
            f"| {r['lens']} | {r['dtype']} | {counts} | {r['default_s'] * 1e3:.1f} | "
            f"{r['tuned_s'] * 1e3:.1f} | {r['default_max_err_mm']:.1e} | "
            f"{r['tuned_max_err_mm']:.1e} | {r['default_valid']} / {r['tuned_valid']} / "
            f"{r['reference_valid']} |"
        )
    run_.write_markdown("bench_tuned.md", lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
