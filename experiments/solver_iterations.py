"""How many false-position evaluations the shipped aspheres need: the evidence behind the
tracer's default iteration counts (2 in float32, 4 in float64).

For every shipped lens with aspheres, 32 x 32 collimated grids at 0, 15 and 30 deg are
traced with FalsePosition(k), k = 1..5 (the Newton step reuses the k-th evaluation), in
float32 and float64, against FalsePosition(12) of the same dtype: the count of rays whose
final Newton step exceeds the tolerance (status 5: 1e-4 mm in float32, 1e-9 mm in float64)
and the largest difference of any surface hit from the k = 12 trace.

    python experiments/solver_iterations.py [--grid 32] [--out figures]
"""

from __future__ import annotations

import argparse
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
KS = (1, 2, 3, 4, 5)
FIELDS = (0.0, 15.0, 30.0)


def study(grid: int):
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for path in sorted((ROOT / "configs" / "lenses").glob("*.yaml")):
        for dtype in (jnp.float32, jnp.float64):
            lens = jb.load_lens(path, dtype)
            if not bool(jnp.any(lens.aspheric)):
                continue
            for field in FIELDS:
                rays = jb.collimated_grid(lens, grid, field, dtype=dtype)
                ref = jb.trace(lens, rays, jb.FalsePosition(12), record_path=True)
                for k in KS:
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
    import jax

    jax.config.update("jax_enable_x64", True)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grid", type=int, default=32)
    ap.add_argument("--out", default=str(ROOT / "figures"))
    args = ap.parse_args(argv)
    rows = study(args.grid)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "solver_iterations.json").write_text(json.dumps(rows, indent=1))
    lines = [
        "# False-position evaluations needed on the shipped aspheres",
        "",
        f"experiments/solver_iterations.py, {args.grid}^2 rays per field. Each cell: rays not "
        "converged (final Newton step > 1e-4 mm float32 / 1e-9 mm float64) summed over fields "
        f"{', '.join(f'{f:g}' for f in FIELDS)} deg, and the largest surface-hit difference "
        "from FalsePosition(12) in mm.",
        "",
        "| lens | dtype | " + " | ".join(f"k={k}" for k in KS) + " |",
        "|---|---|" + "---:|" * len(KS),
    ]
    keys = sorted({(r["lens"], r["dtype"]) for r in rows}, key=lambda t: (t[1], t[0]))
    for lens, dtype in keys:
        cells = []
        for k in KS:
            sel = [r for r in rows if r["lens"] == lens and r["dtype"] == dtype and r["k"] == k]
            nc = sum(r["not_converged"] for r in sel)
            diffs = [r["max_hit_diff_mm"] for r in sel if r["max_hit_diff_mm"] is not None]
            cells.append(f"{nc} / {max(diffs):.0e}" if diffs else f"{nc} / -")
        lines.append(f"| {lens} | {dtype} | " + " | ".join(cells) + " |")
    (out / "solver_iterations.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
