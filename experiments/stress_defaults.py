"""The shipped defaults on the stress set, and the cost of the first-crossing certificate.

A quick companion of `solver_stress.py` (which runs every method at every count and takes
over an hour on a shared 2-core machine): the default solvers and the two worst bracketed
rows on all local stress rays, the phone lenses traced whole with tuning, and the float32
trace time of three patents with and without `certify`, interleaved in one process.

    python experiments/stress_defaults.py     # -> figures/stress_defaults.json / .md
"""

from __future__ import annotations

import importlib.util
import json
import pathlib
import platform
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROWS = (("false_position", 2, "float32"), ("false_position", 4, "float64"),
        ("false_position", 8, "float64"), ("illinois", 8, "float64"))  # fmt: skip
PATENTS = ("nikon_z14-30_f4_JP2019008031_ex1", "sony_fe55_f1.8_za_US20150092100_ex1",
           "canon_rf50_f1.2L_US20190265441_ex2")  # fmt: skip


def _stress():
    spec = importlib.util.spec_from_file_location(
        "solver_stress", ROOT / "experiments" / "solver_stress.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def local_rows(exp):
    import jax

    import jaxbokeh as jb

    cfg = exp.load_config()
    surfaces = exp.load_surfaces(cfg)
    cases = exp.stress_set(cfg, surfaces)
    rows = []
    for name, k, dt in ROWS:
        res = exp.run_local(cases, surfaces, jb.make_solver(name, k), "sphere", np.dtype(dt))
        ref_t, ref_code = exp.references(cases, surfaces, np.dtype(dt))
        lab = exp.classify(res, ref_t, ref_code, np.dtype(dt), cfg["wrong_root_mm"], 1e3)
        rows.append(dict(method=name, iterations=k, dtype=dt, rays=len(ref_t),
                         **{c: int(lab[c].sum()) for c in exp.COUNTS}))  # fmt: skip
        print(rows[-1], flush=True)
        jax.clear_caches()
    return rows


def phone_rows(exp):
    import jax.numpy as jnp

    import jaxbokeh as jb

    cfg = exp.load_config()["whole_lens"]
    rows = []
    for stem in ("phone4_f1.9", "phone5_f1.8"):
        path = ROOT / "configs" / "stress" / f"{stem}.yaml"
        lens64 = jb.load_lens(path, jnp.float64)
        rays = exp.lens_rays(lens64, cfg["fields_deg"], cfg["grid"], cfg["fill"])
        ref_pos, ref_ok = exp.reference_trace(lens64, np.asarray(rays.origins),
                                              np.asarray(rays.directions))  # fmt: skip
        for dt in (jnp.float32, jnp.float64):
            tuned, rep = jb.tune_lens(jb.load_lens(path, dt), pixel_pitch_mm=0.004)
            r = jb.Rays(rays.origins.astype(dt), rays.directions.astype(dt), rays.wavelength)
            for label, lens in (("tuned", tuned), ("default", jb.load_lens(path, dt))):
                res = jb.trace(lens, r)
                st = np.asarray(res.status)
                ok = st == 0
                err = np.linalg.norm(
                    (np.asarray(res.positions, np.float64) - ref_pos)[:, :2], axis=1
                )
                rows.append(dict(
                    lens=stem, dtype=np.dtype(dt).name, trace=label,
                    iterations=[c.iterations for c in rep.surfaces] if label == "tuned" else None,
                    ok_and_reference=int(np.sum(ok & ref_ok)), reference_valid=int(ref_ok.sum()),
                    ok_without_reference=int(np.sum(ok & ~ref_ok)),
                    max_err_mm=float(err[ok & ref_ok].max(initial=0.0)),
                    status_of_reference_valid=np.bincount(st[ref_ok], minlength=7).tolist(),
                ))  # fmt: skip
                print(rows[-1], flush=True)
    return rows


def certify_rows(repeat=15):
    import jax.numpy as jnp

    import jaxbokeh as jb

    rows = []
    for stem in PATENTS:
        lens = jb.load_lens(ROOT / "configs" / "lenses" / f"{stem}.yaml", jnp.float32)
        rays = jb.collimated_grid(lens, 256, 10.0, fill=1.0)

        def run(c, lens=lens, rays=rays):
            jb.trace(lens, rays, jb.FalsePosition(2), certify=c).positions.block_until_ready()

        for c in (True, False):
            run(c), run(c)
        ts = {True: [], False: []}
        for _ in range(repeat):
            for c in (True, False):
                t0 = time.perf_counter()
                run(c)
                ts[c].append(time.perf_counter() - t0)
        on, off = (1e3 * float(np.median(ts[c])) for c in (True, False))
        rows.append(dict(lens=stem, rays=256 * 256, certify_ms=on, no_certify_ms=off,
                         ratio=on / off))  # fmt: skip
        print(rows[-1], flush=True)
    return rows


def main():
    import jax

    jax.config.update("jax_enable_x64", True)  # the float64 rows must be float64
    exp = _stress()
    t0 = time.time()
    out = dict(machine=dict(platform=platform.platform(), cpus=__import__("os").cpu_count()),
               local=local_rows(exp), phones=phone_rows(exp), certify=certify_rows())  # fmt: skip
    out["wall_s"] = round(time.time() - t0, 1)
    fig = ROOT / "figures"
    (fig / "stress_defaults.json").write_text(json.dumps(out, indent=2) + "\n")
    cols = list(exp.COUNTS)
    lines = ["# Defaults on the stress set (local rays)", "",
             "| method (k) | dtype | " + " | ".join(cols) + " |",
             "|---|---|" + "---:|" * len(cols)]  # fmt: skip
    for r in out["local"]:
        lines.append(f"| {r['method']} ({r['iterations']}) | {r['dtype']} | "
                     + " | ".join(str(r[c]) for c in cols) + " |")  # fmt: skip
    lines += ["", "# Phone lenses, whole trace", "",
              "| lens | dtype | trace | counts | OK & ref | ref valid | OK without ref "
              "| max err mm |", "|---|---|---|---|---:|---:|---:|---:|"]  # fmt: skip
    for r in out["phones"]:
        lines.append(f"| {r['lens']} | {r['dtype']} | {r['trace']} | {r['iterations']} | "
                     f"{r['ok_and_reference']} | {r['reference_valid']} | "
                     f"{r['ok_without_reference']} | {r['max_err_mm']:.2g} |")  # fmt: skip
    lines += ["", "# First-crossing certificate cost (float32, FalsePosition(2), median, "
              "interleaved)", "", "| lens | rays | certify ms | no certify ms | ratio |",
              "|---|---:|---:|---:|---:|"]  # fmt: skip
    for r in out["certify"]:
        lines.append(f"| {r['lens']} | {r['rays']} | {r['certify_ms']:.1f} | "
                     f"{r['no_certify_ms']:.1f} | {r['ratio']:.2f} |")  # fmt: skip
    lines.append(f"\nMachine: {out['machine']}; wall {out['wall_s']} s.")
    (fig / "stress_defaults.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
