"""What a barrel stop costs and what it removes: the Sony FE 55 with and without the
flare-cut stop its data file states (not patent data; README "Mechanical vignetting").

    python experiments/bench_barrel.py [--grid 512] [--repeat 8] [--out figures]

Speed: `jb.trace` forward, float32, `--grid`^2 collimated rays at 10 deg, the two lenses
(same prescription, `barrel` emptied for the plain one) timed in alternation in one
process after one compile each, so both see the same machine load; min, median and max.
Effect (float64, 256^2 rays filling 1.3 x the pupil, focused at 2 m as the bokeh renders):
per field, the share of passing rays the stop removes, and the share of passing rays
landing sideways beyond 0.47 mm (the 18-deg cat's eye is 0.45 mm wide each side: the
wings); on axis, the number of rays whose status changes. Writes `bench_barrel.json`
and `bench_barrel.md`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import platform
import statistics
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
SONY = ROOT / "configs" / "lenses" / "sony_fe55_f1.8_za_US20150092100_ex1.yaml"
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
    out["median_ratio"] = out["barrel"]["median"] / out["plain"]["median"]
    return out


def effect() -> list[dict]:
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb

    lenses = {k: jb.focus(v, FOCUS_MM) for k, v in _lenses(jnp.float64).items()}
    rows = []
    for field in FIELDS_DEG:
        rays = jb.collimated_grid(lenses["plain"], 256, field, fill=1.3)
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
        "Effect (float64, 256^2 rays, 1.3 x pupil, focused at 2 m):",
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grid", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=8)
    ap.add_argument("--out", default=str(ROOT / "figures"))
    args = ap.parse_args()
    import jaxbokeh as jb

    jb.use_cpu_cores()
    import jax

    sp = speed(args.grid, args.repeat)
    jax.config.update("jax_enable_x64", True)
    result = dict(
        grid=args.grid, repeat=args.repeat, machine=f"{platform.machine()}, "
        f"{len(jax.devices())} {jax.default_backend()} device(s)",
        speed=sp, effect=effect(),
    )  # fmt: skip
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_barrel.json").write_text(json.dumps(result, indent=2) + "\n")
    md = _markdown(result)
    (out / "bench_barrel.md").write_text(md)
    print(md, end="")


if __name__ == "__main__":
    main()
