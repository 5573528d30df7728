"""What per-ray wavelengths cost: monochromatic rays (one scalar wavelength, each medium's
index evaluated once per trace) against spectral rays (one wavelength per ray, catalog
formula or n_d/V_d model evaluated per ray and surface), same rays, same lens.

    python experiments/bench_wavelengths.py [--grid 512] [--repeat 5] [--out figures]

For each lens: forward and value-and-grad (loss: sum of image y of valid rays) wall times,
best of `repeat` after one compile, float32, on this machine's CPU devices. Writes
`bench_wavelengths.json` and `bench_wavelengths.md`.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENSES = (
    "sony_fe55_f1.8_za_US20150092100_ex1",  # 8 catalog glasses (HOYA)
    "canon_rf50_f1.2L_US20190265441_ex2",  # OHARA catalog + two nd/vd-model glasses
    "nikon_z14-30_f4_JP2019008031_ex1",  # nd/vd model only
)


def _best(fn, repeat):
    import jax

    jax.block_until_ready(fn())
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return min(times)


def run(grid: int, repeat: int):

    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for name in LENSES:
        lens = jb.load_lens(ROOT / "configs" / "lenses" / f"{name}.yaml")
        base = jb.collimated_grid(lens, grid, 10.0)
        waves = jnp.asarray(np.resize([450.0, 550.0, 650.0], base.count), jnp.float32)
        cases = {
            "monochromatic (550 nm)": jb.Rays(base.origins, base.directions, 550.0),
            "per-ray (450/550/650 nm)": jb.Rays(base.origins, base.directions, waves),
        }
        for label, rays in cases.items():
            fwd = jax.jit(lambda l, r: jb.trace(l, r).positions)  # noqa: E731

            def loss(l, r):
                res = jb.trace(l, r)
                return jnp.sum(jnp.where(res.valid, res.positions[:, 1], 0.0))

            vg = eqx.filter_jit(eqx.filter_value_and_grad(loss))
            t_f = _best(lambda: fwd(lens, rays), repeat)  # noqa: B023
            t_g = _best(lambda: vg(lens, rays), repeat)  # noqa: B023
            surf = rays.count * lens.num_surfaces
            rows.append({
                "lens": name, "rays": label, "count": rays.count,
                "catalog_media": int(lens.catalog.sum()),
                "forward_s": t_f, "value_and_grad_s": t_g,
                "forward_M_ray_surfaces_per_s": surf / t_f / 1e6,
            })  # fmt: skip
            print(f"{name:40s} {label:26s} forward {t_f * 1e3:7.1f} ms  "
                  f"value+grad {t_g * 1e3:7.1f} ms")  # fmt: skip
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grid", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "figures"))
    args = ap.parse_args(argv)
    import jaxbokeh as jb

    jb.use_cpu_cores()
    import jax

    rows = run(args.grid, args.repeat)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"grid": args.grid, "devices": [str(d) for d in jax.devices()],
            "machine": platform.processor() or platform.machine(), "rows": rows}  # fmt: skip
    (out / "bench_wavelengths.json").write_text(json.dumps(meta, indent=2))
    lines = [
        "# Monochromatic vs per-ray wavelengths (float32)",
        "",
        f"{args.grid}^2 collimated rays at 10 deg, best of {args.repeat}, "
        f"{len(meta['devices'])} CPU device(s).",
        "",
        "| lens | rays | catalog media | forward ms | M ray-surf/s | value-and-grad ms |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['lens']} | {r['rays']} | {r['catalog_media']} | {r['forward_s'] * 1e3:.1f} | "
            f"{r['forward_M_ray_surfaces_per_s']:.1f} | {r['value_and_grad_s'] * 1e3:.1f} |"
        )
    (out / "bench_wavelengths.md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
