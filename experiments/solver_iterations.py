"""How many false-position evaluations the shipped aspheres need: the evidence behind the
tracer's default iteration counts (2 in float32, 4 in float64).

For every shipped lens with aspheres, 32 x 32 collimated grids at 0, 15 and 30 deg are
traced with FalsePosition(k), k = 1..5 (the Newton step reuses the k-th evaluation), in
float32 and float64, against FalsePosition(12) of the same dtype: the count of rays whose
final Newton step exceeds the tolerance (status 5: 1e-4 mm in float32, 1e-9 mm in float64)
and the largest difference of any surface hit from the k = 12 trace.

    python experiments/solver_iterations.py [configs/experiments/solver_iterations.yaml]

Writes solver_iterations.json and solver_iterations.md into `out_dir` (or --out DIR).
"""

from __future__ import annotations

import common

DEFAULTS = dict(lenses="aspheric", grid=32, iterations=[1, 2, 3, 4, 5], reference=12,
                fields_deg=[0.0, 15.0, 30.0], x64=True)  # fmt: skip


def study(lenses, grid: int, ks, fields, reference: int):
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for path in map(common.lens_file, common.lens_names(lenses)):
        for dtype in (jnp.float32, jnp.float64):
            lens = jb.load_lens(path, dtype)
            if not bool(jnp.any(lens.aspheric)):
                continue
            for field in fields:
                rays = jb.collimated_grid(lens, grid, field, dtype=dtype)
                ref = jb.trace(lens, rays, jb.FalsePosition(reference), record_path=True)
                for k in ks:
                    res = jb.trace(lens, rays, jb.FalsePosition(k), record_path=True)
                    ok = np.asarray(res.valid & ref.valid)
                    diff = np.asarray(res.path - ref.path)[:, ok]
                    rows.append(
                        {
                            "lens": path.stem,
                            "dtype": jnp.dtype(dtype).name,
                            "field_deg": field,
                            "k": k,
                            "not_converged": int(np.sum(np.asarray(res.status) == 5)),
                            "rays": rays.count,
                            "max_hit_diff_mm": float(np.abs(diff).max()) if ok.any() else None,
                        }
                    )
    return rows


def main(argv=None):
    run = common.start("solver_iterations", DEFAULTS, argv, __doc__)
    cfg = run.config
    ks, fields = cfg["iterations"], cfg["fields_deg"]
    rows = study(cfg["lenses"], cfg["grid"], ks, fields, cfg["reference"])
    run.write_json("solver_iterations.json", rows)
    lines = [
        "# False-position evaluations needed on the shipped aspheres",
        "",
        f"experiments/solver_iterations.py, {cfg['grid']}^2 rays per field. Each cell: rays not "
        "converged (final Newton step > 1e-4 mm float32 / 1e-9 mm float64) summed over fields "
        f"{', '.join(f'{f:g}' for f in fields)} deg, and the largest surface-hit difference "
        f"from FalsePosition({cfg['reference']}) in mm.",
        "",
        "| lens | dtype | " + " | ".join(f"k={k}" for k in ks) + " |",
        "|---|---|" + "---:|" * len(ks),
    ]
    keys = sorted({(r["lens"], r["dtype"]) for r in rows}, key=lambda t: (t[1], t[0]))
    for lens, dtype in keys:
        cells = []
        for k in ks:
            sel = [r for r in rows if r["lens"] == lens and r["dtype"] == dtype and r["k"] == k]
            nc = sum(r["not_converged"] for r in sel)
            diffs = [r["max_hit_diff_mm"] for r in sel if r["max_hit_diff_mm"] is not None]
            cells.append(f"{nc} / {max(diffs):.0e}" if diffs else f"{nc} / -")
        lines.append(f"| {lens} | {dtype} | " + " | ".join(cells) + " |")
    run.write_markdown("solver_iterations.md", lines)
    common.log("\n".join(lines))


if __name__ == "__main__":
    main()
