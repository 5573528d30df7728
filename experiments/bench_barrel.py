"""What a barrel stop costs and what it removes: the Sony FE 55 with and without the
flare-cut stop its data file states (not patent data; README "Mechanical vignetting").

    python experiments/bench_barrel.py [configs/experiments/bench_barrel.yaml] [--out DIR]

Speed: `jb.trace` forward, float32, `grid`^2 collimated rays at 10 deg, the two lenses
(same prescription, `barrel` emptied for the plain one) timed in alternation (`repeat`
times) in one process after one compile each, so both see the same machine load; min,
median and max. Effect (float64, `effect_grid`^2 rays filling 1.3 x the pupil, focused at
2 m as the bokeh renders): per field, the share of passing rays the stop removes, and the
share of passing rays landing sideways beyond 0.47 mm (the 18-deg cat's eye is 0.45 mm
wide each side: the wings); on axis, the number of rays whose status changes. Writes
`bench_barrel.json` and `bench_barrel.md` into `out_dir`.
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import common

SONY = common.lens_file("sony_fe55_f1.8_za_US20150092100_ex1")
DEFAULTS = dict(grid=512, repeat=8, effect_grid=256, cpu_devices=0, x64=True)
FOCUS_MM = 2000.0
WING_X_MM = 0.47
FIELDS_DEG = (0.0, 10.0, 14.0, 18.0)


def _lenses(dtype):
    import jaxbokeh as jb

    p = jb.load_prescription(SONY)
    plain = dataclasses.replace(p, barrel=())
    return {k: jb.lens_from_prescription(q, dtype) for k, q in (("barrel", p), ("plain", plain))}


def speed(grid: int, repeat: int) -> dict:
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb

    lenses = _lenses(jnp.float32)
    rays = jb.collimated_grid(lenses["plain"], grid, 10.0)
    for lens in lenses.values():
        jax.block_until_ready(jb.trace(lens, rays).positions)  # compile
    times = {k: [] for k in lenses}
    for _ in range(repeat):
        for k, lens in lenses.items():
            t = time.perf_counter()
            jax.block_until_ready(jb.trace(lens, rays).positions)
            times[k].append(time.perf_counter() - t)
    out = {k: dict(min=min(v), median=statistics.median(v), max=max(v)) for k, v in times.items()}
    out["load_avg"] = common.load_average()
    out["median_ratio"] = out["barrel"]["median"] / out["plain"]["median"]
    return out


def effect(grid: int) -> list[dict]:
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    lenses = {k: jb.focus(v, FOCUS_MM) for k, v in _lenses(jnp.float64).items()}
    rows = []
    for field in FIELDS_DEG:
        rays = jb.collimated_grid(lenses["plain"], grid, field, fill=1.3)
        res = {k: jb.trace(lens, rays) for k, lens in lenses.items()}
        ok = {k: np.asarray(r.valid) for k, r in res.items()}
        wing = {
            k: float(np.mean(np.abs(np.asarray(r.positions)[ok[k], 0]) > WING_X_MM))
            for k, r in res.items()
        }
        changed = int(np.sum(np.asarray(res["barrel"].status) != np.asarray(res["plain"].status)))
        rows.append(dict(
            field_deg=field, passing_plain=int(ok["plain"].sum()),
            passing_barrel=int(ok["barrel"].sum()),
            removed_fraction=1 - ok["barrel"].sum() / max(ok["plain"].sum(), 1),
            wings_plain=wing["plain"], wings_barrel=wing["barrel"], status_changed=changed,
        ))  # fmt: skip
    return rows


def _markdown(result: dict) -> str:
    s = result["speed"]
    lines = [
        f"Sony FE 55, trace forward, float32, {result['grid']}^2 rays at 10 deg, "
        f"{result['repeat']} alternating runs ({result['machine']}):",
        "",
        "| lens | min (s) | median (s) | max (s) |",
        "|---|---|---|---|",
    ]
    for k in ("plain", "barrel"):
        lines.append(f"| {k} | {s[k]['min']:.4f} | {s[k]['median']:.4f} | {s[k]['max']:.4f} |")
    lines += [
        "",
        f"median ratio barrel / plain: {s['median_ratio']:.3f}",
        "",
        f"Effect (float64, {result['effect_grid']}^2 rays, 1.3 x pupil, focused at 2 m):",
        "",
        "| field (deg) | passing plain | passing barrel | removed | wings plain | wings barrel "
        "| status changed |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["effect"]:
        lines.append(
            f"| {r['field_deg']:g} | {r['passing_plain']} | {r['passing_barrel']} | "
            f"{100 * r['removed_fraction']:.2f}% | {100 * r['wings_plain']:.2f}% | "
            f"{100 * r['wings_barrel']:.2f}% | {r['status_changed']} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    run = common.start("bench_barrel", DEFAULTS, argv, __doc__)
    cfg = run.config
    import jax

    sp = speed(cfg["grid"], cfg["repeat"])
    result = dict(
        grid=cfg["grid"], repeat=cfg["repeat"], effect_grid=cfg["effect_grid"],
        machine=f"{common.metadata()['cpu']}, {len(jax.devices())} {jax.default_backend()} "
        "device(s)",
        speed=sp, effect=effect(cfg["effect_grid"]),
    )  # fmt: skip
    result["meta"] = run.metadata(config=cfg)
    run.write_json("bench_barrel.json", result)
    md = _markdown(result)
    run.write_markdown("bench_barrel.md", md)
    print(md, end="")


if __name__ == "__main__":
    main()
