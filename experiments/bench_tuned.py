"""Tuned per-asphere iteration counts against the fixed defaults: speed and error.

For each shipped aspheric lens: `tune_lens` (a thousandth of a 4 um pixel at the image),
then 512^2 collimated rays at 10 deg traced with the fixed default (FalsePosition(2)
float32 / FalsePosition(4) float64) and with the tuned lens, forward wall time (best of
`repeat` after one compile, same process, interleaved) and the largest image-position
difference from a float64 Bisection(60) reference on rays valid in both.

    python experiments/bench_tuned.py [--grid 512] [--repeat 5] [--out figures]

Writes `bench_tuned.json` and `bench_tuned.md`.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _best(fn, repeat):
    import jax

    jax.block_until_ready(fn())
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        out.append(time.perf_counter() - t)
    return min(out)


def run(grid: int, repeat: int):

    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for path in sorted((ROOT / "configs" / "lenses").glob("*.yaml")):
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
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grid", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "figures"))
    args = ap.parse_args(argv)
    rows = run(args.grid, args.repeat)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_tuned.json").write_text(json.dumps({"grid": args.grid, "rows": rows}, indent=2))
    lines = [
        "# Tuned iteration counts vs fixed defaults",
        "",
        f"{args.grid}^2 collimated rays at 10 deg, forward trace, best of {args.repeat}, one "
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
    (out / "bench_tuned.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
