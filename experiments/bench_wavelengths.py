"""What per-ray wavelengths cost: monochromatic rays (one scalar wavelength, each medium's
index evaluated once per trace) against spectral rays (one wavelength per ray, catalog
formula or n_d/V_d model evaluated per ray and surface), same rays, same lens.

    python experiments/bench_wavelengths.py [configs/experiments/bench_wavelengths.yaml]

For each lens: forward and value-and-grad (loss: sum of image y of valid rays) wall times,
best of `repeat` after one compile, float32, on this machine's CPU devices. Writes
`bench_wavelengths.json` and `bench_wavelengths.md` into `out_dir` (or --out DIR).
"""

from __future__ import annotations

import common

DEFAULTS = dict(lenses=common.REQUIRED, grid=512, repeat=5, cpu_devices=0)


def _best(fn, repeat):
    return common.timed(fn, repeat)[0].min_s


def run(lenses, grid: int, repeat: int):

    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    rows = []
    for name in lenses:
        lens = jb.load_lens(common.lens_file(name))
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
    run_ = common.start("bench_wavelengths", DEFAULTS, argv, __doc__)
    cfg = run_.config
    rows = run(cfg["lenses"], cfg["grid"], cfg["repeat"])
    meta = run_.metadata(config=cfg)
    run_.write_json("bench_wavelengths.json", {"grid": cfg["grid"], "devices": meta["devices"],
                                               "machine": meta["cpu"], "rows": rows,
                                               "meta": meta})  # fmt: skip
    lines = [
        "# Monochromatic vs per-ray wavelengths (float32)",
        "",
        f"{cfg['grid']}^2 collimated rays at 10 deg, best of {cfg['repeat']}, "
        f"{len(meta['devices'])} CPU device(s), load average {meta['load_avg'][0]:.1f}.",
        "",
        "| lens | rays | catalog media | forward ms | M ray-surf/s | value-and-grad ms |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['lens']} | {r['rays']} | {r['catalog_media']} | {r['forward_s'] * 1e3:.1f} | "
            f"{r['forward_M_ray_surfaces_per_s']:.1f} | {r['value_and_grad_s'] * 1e3:.1f} |"
        )
    run_.write_markdown("bench_wavelengths.md", lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
