"""Cost vs accuracy of the aspheric root finders: time per ray-surface against hit error.

For every shipped lens with an aspheric surface, collimated grid x grid beams over `fill`
x the entrance pupil at fractions of the lens's usable field (the last angle at which half
of a 21-ray meridional fan passes, the rule of `jaxbokeh.io._plot.default_fields`, here
applied with the float64 reference tracer) go through `tests/reference_tracer.py`; the rays
arriving at each aspheric surface (local frame: previous hit minus the vertex, direction
after the previous surface) whose hit lies inside the clear aperture are the test set.

* Solve in isolation: `jaxbokeh.trace._intersect.asphere_hit(o, d, surf, solver, tol)`,
  jitted, on those rays cast to the dtype (tol 1e-4 mm float32, 1e-9 mm float64, as the
  tracer), for every solver in `jaxbokeh.solvers.SOLVERS` with 1..8 iterations plus false
  position with plane-slab proxies (`rebuild_proxies(lens, "plane")`). Time: median of
  `repeats` calls, every method and surface interleaved in one process, divided by the rays
  (each surface's rays are cyclically padded to one length: one compilation per method).
  Aspheric coefficient vectors are zero-padded to the longest among the lenses (6 terms).
* Error against the float64 root of the *same* (dtype-cast) ray: `reference_bisections`
  bisection steps in the sphere-proxy bracket, then `reference_newton` Newton steps
  (last step <= 1e-13 mm), cross-checked on every ray against the reference tracer's own
  Newton from the vertex plane. Per ray: |dz| of the hit point (computed in the dtype,
  o + t d, as the tracer does), the distance along the ray and |z - sag(r)| at the returned
  hit (float64 sag of the exact surface). Rays whose status is not OK (not converged /
  not bracketed) are counted and their error reported in separate columns.
* The float32 floor: a float32 coordinate of 8-16 mm is spaced 9.5e-7 mm, so the target is
  1e-6 mm + 1 ulp of the hit's largest coordinate (README "Accuracy").
* Context: the whole-lens `jaxbokeh.trace` with the default solver, per ray-surface.

    python experiments/solver_pareto.py [--config configs/solver_pareto.yaml] [--out DIR]

Writes figures/solver_pareto.{json,md,png} and figures/solver_iterations_hist.png (paths
from the config; with --out, into DIR). Single host device (no `use_cpu_cores`).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import importlib.metadata
import json
import math
import os
import pathlib
import platform
import statistics
import sys
import time

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENS_DIR = ROOT / "configs" / "lenses"
DEFAULT_CONFIG = ROOT / "configs" / "solver_pareto.yaml"
DEFAULTS = dict(
    lenses="aspheric", grid=64, fill=1.05, field_fractions=[0.0, 0.33, 0.67, 1.0],
    dtypes=["float32", "float64"], methods={"false_position": ["false_position", "sphere"]},
    iterations=[1, 2, 3, 4, 5, 6, 7, 8], repeats=7, trace_repeats=7, reference_bisections=60,
    reference_newton=4, floor_mm=1e-6, tight_float64_mm=1e-12, compile_threads=2,
    out_json="figures/solver_pareto.json", out_md="figures/solver_pareto.md",
    out_png="figures/solver_pareto.png", out_hist_png="figures/solver_iterations_hist.png",
)  # fmt: skip
TOLERANCE = {"float32": 1e-4, "float64": 1e-9}  # the tracer's defaults (mm)
KEYS = ("curvature", "conic", "even", "odd", "proxy_curvature", "proxy_lo", "proxy_hi")


def load_config(path=DEFAULT_CONFIG) -> dict:
    cfg = dict(DEFAULTS)
    cfg.update(yaml.safe_load(pathlib.Path(path).read_text()) or {})
    unknown = set(cfg) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}")
    return cfg


def _reference_tracer():
    sys.path.insert(0, str(ROOT / "tests"))
    import reference_tracer

    return reference_tracer


def _lens_paths(cfg):
    import jaxbokeh as jb

    if cfg["lenses"] == "aspheric":
        paths = sorted(LENS_DIR.glob("*.yaml"))
        return [p for p in paths if any(s.is_aspheric for s in jb.load_prescription(p).surfaces)]
    return [LENS_DIR / f"{name}.yaml" for name in cfg["lenses"]]


# ---- rays ------------------------------------------------------------------------------


def usable_field(presc, lens64, ref) -> float:
    """Last field angle (deg, 0..60) before the first that loses over half of a 21-ray fan."""
    import jaxbokeh as jb

    px = jb.paraxial(lens64)
    epd, z_ep = float(px.epd), float(px.entrance_pupil_z)
    s0 = presc.surfaces[0]
    r = np.linspace(0.0, s0.semi_diameter, 65)
    z0 = min(z_ep, float(np.nanmin(ref.sag_slope(s0, r * r)[0]))) - 0.15 * float(lens64.image_z)
    angles = np.arange(0.0, 61.0)
    th = np.deg2rad(np.repeat(angles, 21))
    y_ep = np.tile(np.linspace(-1.0, 1.0, 21), len(angles)) * 0.5 * 0.98 * epd
    d = np.stack([np.zeros_like(th), np.sin(th), np.cos(th)], 1)
    back = (z0 - z_ep) / d[:, 2]
    o = np.stack([np.zeros_like(th), y_ep + back * d[:, 1], np.full_like(th, z0)], 1)
    passed = ref.trace_reference(presc, o, d).valid.reshape(len(angles), 21).mean(1)
    lost = np.nonzero(passed < 0.5)[0]
    return float(angles[max(lost[0] - 1, 1)] if lost.size else angles[-1])


def arriving_rays(presc, lens64, fields, cfg, ref):
    """Per aspheric surface i: local origins, directions and field index of arriving rays."""
    import jax.numpy as jnp

    import jaxbokeh as jb

    per = {i: ([], [], []) for i, s in enumerate(presc.surfaces) if s.is_aspheric}
    for f_idx, field in enumerate(fields):
        rays = jb.collimated_grid(lens64, cfg["grid"], field, fill=cfg["fill"], dtype=jnp.float64)
        tr = ref.trace_reference(presc, np.asarray(rays.origins), np.asarray(rays.directions))
        for i, (os_, ds, fs) in per.items():
            sel = tr.reached[i]
            os_.append(tr.origins_in[i][sel] - [0.0, 0.0, tr.vertices[i]])
            ds.append(tr.directions_in[i][sel])
            fs.append(np.full(int(sel.sum()), f_idx))
    return {i: tuple(np.concatenate(a) for a in v) for i, v in per.items()}


# ---- reference roots -------------------------------------------------------------------


def _surface(lens, i, ne, no):
    import jax.numpy as jnp

    vals = [getattr(lens, k)[i] for k in KEYS]
    vals[2] = jnp.pad(vals[2], (0, ne - vals[2].shape[0]))
    vals[3] = jnp.pad(vals[3], (0, no - vals[3].shape[0]))
    return tuple(vals)


class _LoopBisection:
    """`jaxbokeh.Bisection`'s steps in a `fori_loop` (60 unrolled steps take ~25 s to
    compile); the solver interface that `asphere_hit` uses (`solve`, `needs_bracket`)."""

    needs_bracket = True

    def __init__(self, iterations: int):
        self.iterations = iterations

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        import jax
        import jax.numpy as jnp

        def body(_, state):
            a, b, fa, fb = state
            c = 0.5 * (a + b)
            fc = fn(c)
            left = fc * fa > 0
            a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
            return a, jnp.where(left, b, c), fa, jnp.where(left, fb, fc)

        a, b, fa, fb = jax.lax.fori_loop(0, self.iterations, body, (a, b, fa, fb))
        den = jnp.where(fb != fa, fb - fa, 1)
        return jnp.where(fb != fa, a - fa * (b - a) / den, 0.5 * (a + b))


def _reference_fn(cfg):
    import jax
    import jax.numpy as jnp

    from jaxbokeh.surfaces._sag import sag_and_slope
    from jaxbokeh.trace._intersect import asphere_hit

    solver = _LoopBisection(cfg["reference_bisections"])

    def fn(o, d, surf):
        t, _, code = asphere_hit(o, d, surf, solver, 1e-9)
        c, k, even, odd = surf[:4]
        step = jnp.zeros_like(t)
        for _ in range(cfg["reference_newton"]):
            x, y = o[0] + t * d[0], o[1] + t * d[1]
            z, g = sag_and_slope(x * x + y * y, c, k, even, odd)
            f, df = o[2] + t * d[2] - z, d[2] - g * (x * d[0] + y * d[1])
            ok = df != 0
            step = jnp.where(ok, f / jnp.where(ok, df, 1), 0)
            t = t - step
        return t, code, jnp.abs(step) * jnp.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)

    return jax.jit(fn)


def _cols(a, n_pad):
    import jax.numpy as jnp

    idx = np.arange(n_pad) % len(a)
    return tuple(jnp.asarray(np.ascontiguousarray(a[idx, j])) for j in range(3))


def reference_roots(o, d, spec, surf64, ref_fn, n_pad, ref):
    """Polished float64 hits (n, 3), parameter t, validity, and the reference-tracer check."""
    n = len(o)
    t, code, last = (np.asarray(a)[:n] for a in ref_fn(_cols(o, n_pad), _cols(d, n_pad), surf64))
    p = o + t[:, None] * d
    inside = np.hypot(p[:, 0], p[:, 1]) <= spec.semi_diameter
    valid = (code == 0) & inside & np.isfinite(t)
    t_newton, conv = ref.intersect(spec, o, d)
    both = valid & conv
    check = float(np.max(np.abs(t - t_newton)[both] * np.linalg.norm(d[both], axis=1), initial=0))
    polished = valid & (last <= 1e-13)
    return (
        p,
        t,
        valid,
        dict(
            max_vs_reference_tracer_mm=check,
            reference_tracer_not_converged=int(np.sum(valid & ~conv)),
            not_polished_1e13=int(np.sum(valid & ~polished)),
        ),
    )


# ---- cases -----------------------------------------------------------------------------


def build_cases(cfg, log):
    """Per lens and aspheric surface: rays, surfaces per proxy kind and references per dtype."""
    import jax.numpy as jnp

    import jaxbokeh as jb

    ref = _reference_tracer()
    paths = _lens_paths(cfg)
    lenses = {p.stem: jb.load_lens(p, jnp.float64) for p in paths}
    ne = max(x.even.shape[1] for x in lenses.values())
    no = max(x.odd.shape[1] for x in lenses.values())
    raw, fields = [], {}
    for path in paths:
        presc, lens64 = jb.load_prescription(path), lenses[path.stem]
        full = usable_field(presc, lens64, ref)
        fields[path.stem] = [round(f * full, 1) for f in cfg["field_fractions"]]
        log(f"{path.stem}: usable field {full:g} deg, fields {fields[path.stem]}")
        arr = arriving_rays(presc, lens64, fields[path.stem], cfg, ref)
        plane = jb.rebuild_proxies(lens64, "plane")
        for i, (o, d, f) in arr.items():
            raw.append((path.stem, i, presc.surfaces[i], lens64, plane, o, d, f))
    n_pad = max(len(r[5]) for r in raw)
    n_pad = -(-n_pad // 256) * 256
    ref_fn = _reference_fn(cfg)
    cases = []
    for name, i, spec, lens64, plane, o, d, f in raw:
        surf64 = _surface(lens64, i, ne, no)
        _, _, valid64, _ = reference_roots(o, d, spec, surf64, ref_fn, n_pad, ref)
        case = dict(lens=name, surface=i, spec=spec, arriving=len(o), by_dtype={})
        for dt in cfg["dtypes"]:
            o_dt, d_dt = o.astype(dt), d.astype(dt)
            o_up, d_up = o_dt.astype(np.float64), d_dt.astype(np.float64)
            p_ref, _, valid, check = reference_roots(o_up, d_up, spec, surf64, ref_fn, n_pad, ref)
            sel = valid & valid64
            o_dt, d_dt = o_dt[sel], d_dt[sel]
            surfs = {
                kind: tuple(jnp.asarray(v, dt) for v in _surface(src, i, ne, no))
                for kind, src in (("sphere", lens64), ("plane", plane))
            }
            case["by_dtype"][dt] = dict(
                o=o_dt,
                d=d_dt,
                p_ref=p_ref[sel],
                field=f[sel],
                n=int(sel.sum()),
                check=check,
                oj=_cols(o_dt, n_pad),
                dj=_cols(d_dt, n_pad),
                surf=surfs,
                r_over_sd=np.hypot(p_ref[sel, 0], p_ref[sel, 1]) / spec.semi_diameter,
            )
        log(f"  surface {i}: {len(o)} rays arrive, {int(valid64.sum())} hit inside the aperture")
        cases.append(case)
    return cases, fields, n_pad


# ---- solving, errors, timing -------------------------------------------------------------


def _method_list(cfg):
    return [
        (dt, label, k)
        for dt in cfg["dtypes"]
        for label in cfg["methods"]
        for k in cfg["iterations"]
    ]


def compile_all(cfg, cases, log):
    import jax

    import jaxbokeh as jb
    from jaxbokeh.trace._intersect import asphere_hit

    def one(key):
        dt, label, k = key
        name, kind = cfg["methods"][label]
        solver, tol = jb.make_solver(name, k), TOLERANCE[dt]
        fn = jax.jit(lambda o, d, surf: asphere_hit(o, d, surf, solver, tol))
        c = next(c["by_dtype"][dt] for c in cases)
        return fn.lower(c["oj"], c["dj"], c["surf"][kind]).compile()

    keys = _method_list(cfg)
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(cfg["compile_threads"]) as pool:
        compiled = dict(zip(keys, pool.map(one, keys), strict=True))
    log(f"compiled {len(keys)} solver variants in {time.perf_counter() - t0:.1f} s")
    return compiled


def _ulp32(x):
    return np.spacing(np.abs(x).astype(np.float32)).astype(np.float64)


def ray_errors(c, t, code, spec, ref):
    """Per-ray |dz|, along-ray distance, sag residual (mm), status and the float32 ulp."""
    o, d = c["o"], c["d"]
    n = c["n"]
    t, code = np.asarray(t)[:n], np.asarray(code)[:n]
    p = (o + t[:, None] * d).astype(np.float64)  # in the dtype's arithmetic, as the tracer
    err = p - c["p_ref"]
    d64 = d.astype(np.float64)
    along = np.abs(np.sum(err * d64, 1)) / np.linalg.norm(d64, axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        z, _ = ref.sag_slope(spec, p[:, 0] ** 2 + p[:, 1] ** 2)
        sag_res = np.abs(p[:, 2] - z)
    fix = lambda a: np.where(np.isfinite(a), a, np.inf)  # noqa: E731
    ulp = _ulp32(np.abs(c["p_ref"]).max(1))
    return dict(dz=fix(np.abs(err[:, 2])), along=fix(along), sag=fix(sag_res), code=code, ulp=ulp)


def _stat(a):
    if a.size == 0:
        return dict(max=None, p99=None, median=None)
    return dict(max=float(a.max()), p99=float(np.quantile(a, 0.99)), median=float(np.median(a)))


def _summary(e, floor, dt):
    """Counts and error statistics of one set of rays (arrays from `ray_errors`)."""
    ok = e["code"] == 0
    both = np.maximum(e["dz"], e["along"])
    target = floor + (e["ulp"] if dt == "float32" else 0.0)
    return dict(
        rays=int(ok.size),
        ok=int(ok.sum()),
        not_converged=int(np.sum(e["code"] == 5)),
        not_bracketed=int(np.sum(e["code"] == 4)),
        dz_ok=_stat(e["dz"][ok]),
        along_ok=_stat(e["along"][ok]),
        sag_ok=_stat(e["sag"][ok]),
        dz_not_ok_max=float(e["dz"][~ok].max()) if (~ok).any() else None,
        dz_all_max=float(e["dz"].max()) if ok.size else None,
        along_all_max=float(e["along"].max()) if ok.size else None,
        within_dz=int(np.sum(e["dz"] <= floor)),
        within_along=int(np.sum(e["along"] <= floor)),
        within_both=int(np.sum(both <= floor)),
        within_floor=int(np.sum(both <= target)),
    )


def evaluate(cfg, cases, compiled, log):
    """One call per method and surface: error summaries, per-ray 'at the floor' flags."""
    ref = _reference_tracer()
    rows, flags, worst = [], {}, {}
    for key, fn in compiled.items():
        dt, label, k = key
        kind = cfg["methods"][label][1]
        per = []
        for case in cases:
            c = case["by_dtype"][dt]
            t, _, code = fn(c["oj"], c["dj"], c["surf"][kind])
            e = ray_errors(c, t, code, case["spec"], ref)
            per.append(e)
            s = _summary(e, cfg["floor_mm"], dt)
            rows.append(
                dict(
                    scope="surface",
                    lens=case["lens"],
                    surface=case["surface"],
                    dtype=dt,
                    method=label,
                    iterations=k,
                    **s,
                )
            )
        cat = {f: np.concatenate([e[f] for e in per]) for f in per[0]}
        rows.append(
            dict(
                scope="all",
                dtype=dt,
                method=label,
                iterations=k,
                **_summary(cat, cfg["floor_mm"], dt),
            )
        )
        both = np.maximum(cat["dz"], cat["along"])
        target = cfg["floor_mm"] + (cat["ulp"] if dt == "float32" else 0.0)
        flags[key] = both <= target
        if dt == "float64":
            flags[key + ("tight",)] = both <= cfg["tight_float64_mm"]
        worst[key] = both
    log(f"evaluated {len(compiled)} variants on {len(cases)} surfaces")
    return rows, flags, worst


def time_all(cfg, cases, compiled, log):
    """Median seconds per (method, surface) over interleaved repeats."""
    import jax

    times = {(key, j): [] for key in compiled for j in range(len(cases))}
    for _ in range(cfg["repeats"]):
        for key, fn in compiled.items():
            kind = cfg["methods"][key[1]][1]
            for j, case in enumerate(cases):
                c = case["by_dtype"][key[0]]
                t0 = time.perf_counter()
                jax.block_until_ready(fn(c["oj"], c["dj"], c["surf"][kind]))
                times[(key, j)].append(time.perf_counter() - t0)
    log(f"timed {len(compiled)} variants x {len(cases)} surfaces x {cfg['repeats']} repeats")
    return times


def time_trace(cfg, fields, log):
    """Whole-lens jaxbokeh.trace, default solver: median s and ns per ray-surface."""
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb

    rows = []
    if not cfg["trace_repeats"]:
        return rows
    for name, fl in fields.items():
        for dt in cfg["dtypes"]:
            lens = jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.dtype(dt))
            grids = [jb.collimated_grid(lens, cfg["grid"], f, fill=cfg["fill"]) for f in fl]
            rays = jb.Rays(
                jnp.concatenate([g.origins for g in grids]),
                jnp.concatenate([g.directions for g in grids]),
                grids[0].wavelength,
            )
            t0 = time.perf_counter()
            res = jax.block_until_ready(jb.trace(lens, rays))
            first = time.perf_counter() - t0
            runs = []
            for _ in range(cfg["trace_repeats"]):
                t0 = time.perf_counter()
                jax.block_until_ready(jb.trace(lens, rays))
                runs.append(time.perf_counter() - t0)
            med = statistics.median(runs)
            rows.append(
                dict(
                    lens=name,
                    dtype=dt,
                    rays=rays.count,
                    surfaces=lens.num_surfaces,
                    aspheric_surfaces=int(jnp.sum(lens.aspheric)),
                    median_s=med,
                    runs_s=runs,
                    first_call_s=first,
                    ns_per_ray_surface=1e9 * med / (rays.count * lens.num_surfaces),
                    valid_fraction=float(jnp.mean(res.status == 0)),
                )
            )
            log(f"trace {name} {dt}: {rows[-1]['ns_per_ray_surface']:.1f} ns per ray-surface")
    return rows


# ---- the study ---------------------------------------------------------------------------


def _meta(cfg, n_pad):
    import jax

    cpu = platform.processor()
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return dict(
        date_utc=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        jax=jax.__version__,
        jaxlib=importlib.metadata.version("jaxlib"),
        numpy=np.__version__,
        python=platform.python_version(),
        machine=platform.machine(),
        cpu=cpu,
        cpu_count=os.cpu_count(),
        devices=[str(x) for x in jax.devices()],
        xla_flags=os.environ.get("XLA_FLAGS", ""),
        padded_rays_per_surface=n_pad,
        tolerance_mm=TOLERANCE,
        config=cfg,
    )


def run_study(cfg, log=print) -> dict:
    import jax

    jax.config.update("jax_enable_x64", True)
    t_start = time.perf_counter()
    cases, fields, n_pad = build_cases(cfg, log)
    compiled = compile_all(cfg, cases, log)
    rows, flags, worst = evaluate(cfg, cases, compiled, log)
    times = time_all(cfg, cases, compiled, log)
    for r in rows:
        key = (r["dtype"], r["method"], r["iterations"])
        js = [
            j
            for j, c in enumerate(cases)
            if r["scope"] == "all" or (c["lens"] == r["lens"] and c["surface"] == r["surface"])
        ]
        meds = [statistics.median(times[(key, j)]) for j in js]
        r["ns_per_ray_surface"] = 1e9 * sum(meds) / (len(js) * n_pad)
        r["median_s_per_surface"] = meds if r["scope"] == "surface" else None
    trace_rows = time_trace(cfg, fields, log)
    hist = iteration_histogram(cfg, flags)
    claim = paper_claim(cfg, cases, rows, flags, worst)
    checks = [
        dict(
            lens=c["lens"],
            surface=c["surface"],
            arriving=c["arriving"],
            **{f"{dt}_rays": c["by_dtype"][dt]["n"] for dt in cfg["dtypes"]},
            **{f"{dt}_check": c["by_dtype"][dt]["check"] for dt in cfg["dtypes"]},
        )
        for c in cases
    ]
    ulp32 = [
        _ulp32(np.abs(c["by_dtype"][dt]["p_ref"]).max(initial=0))
        for c in cases
        for dt in cfg["dtypes"]
    ]
    meta = _meta(cfg, n_pad)
    meta["runtime_s"] = time.perf_counter() - t_start
    return dict(
        meta=meta,
        fields_deg=fields,
        surfaces=checks,
        rows=rows,
        trace=trace_rows,
        histogram=hist,
        claim=claim,
        pareto=pareto_fronts(rows),
        ulp32_max=float(max(ulp32)),
    )


def iteration_histogram(cfg, flags):
    """Per method and dtype: rays needing k = 1..K iterations to reach the floor (0: never)."""
    out = []
    ks = sorted(cfg["iterations"])
    targets = [(dt, ()) for dt in cfg["dtypes"]]
    if "float64" in cfg["dtypes"]:
        targets.append(("float64", ("tight",)))
    for dt, extra in targets:
        target = cfg["tight_float64_mm"] if extra else cfg["floor_mm"]
        for label in cfg["methods"]:
            first = np.zeros(flags[(dt, label, ks[0]) + extra].size, int)
            for k in reversed(ks):
                first = np.where(flags[(dt, label, k) + extra], k, first)
            counts = {str(k): int(np.sum(first == k)) for k in ks}
            counts["never"] = int(np.sum(first == 0))
            out.append(
                dict(
                    dtype=dt,
                    target_mm=target,
                    ulp=dt == "float32",
                    method=label,
                    counts=counts,
                    rays=int(first.size),
                )
            )
    return out


def paper_claim(cfg, cases, rows, flags, worst):
    """float32 false position (sphere proxies), 2 and 3 iterations: rays at <= floor_mm."""
    dt, label = "float32", "false_position"
    if dt not in cfg["dtypes"] or label not in cfg["methods"]:
        return []
    out = []
    offsets = np.cumsum([0] + [c["by_dtype"][dt]["n"] for c in cases])
    kmax = max(cfg["iterations"])
    for k in (2, 3):
        if k not in cfg["iterations"]:
            continue
        for lens in dict.fromkeys(c["lens"] for c in cases):
            sel = [
                r
                for r in rows
                if r["scope"] == "surface"
                and r["lens"] == lens
                and r["dtype"] == dt
                and r["method"] == label
                and r["iterations"] == k
            ]
            tot = lambda f, sel=sel: sum(r[f] for r in sel)  # noqa: E731
            fails = []
            for j, c in enumerate(cases):
                if c["lens"] != lens:
                    continue
                sl = slice(offsets[j], offsets[j + 1])
                bad = worst[(dt, label, k)][sl] > cfg["floor_mm"]
                if not bad.any():
                    continue
                b = c["by_dtype"][dt]
                later = worst[(dt, label, kmax)][sl][bad] > cfg["floor_mm"]
                fails.append(
                    dict(
                        surface=c["surface"],
                        rays=int(bad.sum()),
                        max_err_mm=float(worst[(dt, label, k)][sl][bad].max()),
                        within_ulp_floor=int(np.sum(flags[(dt, label, k)][sl][bad])),
                        still_above_at_kmax=int(later.sum()),
                        r_over_sd_min=float(b["r_over_sd"][bad].min()),
                        fields=sorted({int(f) for f in b["field"][bad]}),
                    )
                )
            out.append(
                dict(
                    lens=lens,
                    iterations=k,
                    rays=tot("rays"),
                    ok=tot("ok"),
                    within_dz=tot("within_dz"),
                    within_along=tot("within_along"),
                    within_both=tot("within_both"),
                    within_floor=tot("within_floor"),
                    max_dz=max(r["dz_all_max"] for r in sel),
                    max_along=max(r["along_all_max"] for r in sel),
                    fails=fails,
                )
            )
    return out


def pareto_fronts(rows):
    """Per dtype: methods/iterations not beaten in both time and max |dz| (all rays)."""
    out = {}
    for dt in dict.fromkeys(r["dtype"] for r in rows):
        pts = sorted(
            (r["ns_per_ray_surface"], r["dz_all_max"], r["method"], r["iterations"])
            for r in rows
            if r["scope"] == "all" and r["dtype"] == dt
        )
        front, best = [], math.inf
        for ns, err, m, k in pts:
            if err < best:
                front.append(dict(method=m, iterations=k, ns_per_ray_surface=ns, dz_all_max=err))
                best = err
        out[dt] = front
    return out


# ---- outputs -----------------------------------------------------------------------------


def _clean(x):
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _e(x):
    return "-" if x is None else ("inf" if not math.isfinite(x) else f"{x:.1e}")


def markdown(result) -> str:
    meta, rows = result["meta"], result["rows"]
    floor = meta["config"]["floor_mm"]
    lines = [
        "# Aspheric root finders: cost vs accuracy",
        "",
        f"`python experiments/solver_pareto.py` ({meta['date_utc']}, jax {meta['jax']}, "
        f"{meta['cpu']}, {meta['cpu_count']} cores, one host device; runtime "
        f"{meta['runtime_s']:.0f} s). Every aspheric surface of "
        f"{len(result['fields_deg'])} shipped lenses; "
        f"{meta['config']['grid']}^2 collimated rays per field over "
        f"{meta['config']['fill']} x the entrance pupil at fields (deg) "
        + ", ".join(f"{k.split('_')[0]} {v}" for k, v in result["fields_deg"].items())
        + "; rays hitting each asphere inside its clear aperture (float64 reference). "
        f"Time: `asphere_hit` alone, median of {meta['config']['repeats']} interleaved calls "
        "/ rays. Errors against the float64 root of the same (dtype-cast) ray, polished to "
        "1e-13 mm: |dz| of the hit point, distance along the ray, |z - sag(r)| at the hit. "
        "'ok' columns: rays with status OK; 'not ok': not converged (final Newton step > "
        "1e-4 mm float32 / 1e-9 mm float64) or not bracketed, with their largest |dz|.",
        "",
        "| method | dtype | k | ns / ray-surface | max \\|dz\\| ok | p99 \\|dz\\| ok | median "
        "\\|dz\\| ok | max along-ray ok | max sag residual ok | % ok | not ok (nc/nb) | "
        f"max \\|dz\\| not ok | % <= {floor:g} mm (dz and along) | % <= floor |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in (r for r in rows if r["scope"] == "all"):
        lines.append(
            f"| {r['method']} | {r['dtype']} | {r['iterations']} | {r['ns_per_ray_surface']:.1f}"
            f" | {_e(r['dz_ok']['max'])} | {_e(r['dz_ok']['p99'])} | {_e(r['dz_ok']['median'])}"
            f" | {_e(r['along_ok']['max'])} | {_e(r['sag_ok']['max'])}"
            f" | {100 * r['ok'] / r['rays']:.2f} | {r['not_converged']}/{r['not_bracketed']}"
            f" | {_e(r['dz_not_ok_max'])} | {100 * r['within_both'] / r['rays']:.2f}"
            f" | {100 * r['within_floor'] / r['rays']:.2f} |"
        )
    lines += _md_claim(result, floor) + _md_pareto(result) + _md_trace(result) + _md_checks(result)
    return "\n".join(lines) + "\n"


def _md_claim(result, floor):
    lines = [
        "",
        f"## float32 false position (sphere proxies): rays within {floor:g} mm of the float64 root",
        "",
        "'floor': within 1e-6 mm + 1 float32 ulp of the hit's largest coordinate, in |dz| and "
        "along the ray. Failing rays: surface (rays, largest error in mm, of them within the "
        "ulp floor, still above 1e-6 mm with the most iterations, smallest r / semi-diameter).",
        "",
        f"| lens | k | rays | % \\|dz\\| <= {floor:g} | % along <= {floor:g} | % both | "
        "% <= floor | max \\|dz\\| | max along | rays above 1e-6 mm |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for c in result["claim"]:
        fails = "; ".join(
            f"s{f['surface']}: {f['rays']} ({_e(f['max_err_mm'])}, {f['within_ulp_floor']} "
            f"in floor, {f['still_above_at_kmax']} persist, r/sd >= {f['r_over_sd_min']:.2f})"
            for f in c["fails"]
        )
        n = c["rays"]
        lines.append(
            f"| {c['lens']} | {c['iterations']} | {n} | {100 * c['within_dz'] / n:.2f} | "
            f"{100 * c['within_along'] / n:.2f} | {100 * c['within_both'] / n:.2f} | "
            f"{100 * c['within_floor'] / n:.2f} | {_e(c['max_dz'])} | {_e(c['max_along'])} | "
            f"{fails or '-'} |"
        )
    return lines


def _md_pareto(result):
    lines = ["", "## Pareto fronts (time vs max |dz| over all rays, any status)", ""]
    for dt, front in result["pareto"].items():
        pts = ", ".join(
            f"{p['method']}({p['iterations']}) {p['ns_per_ray_surface']:.0f} ns "
            f"{_e(p['dz_all_max'])} mm"
            for p in front
        )
        lines.append(f"- {dt}: {pts}")
    return lines


def _md_trace(result):
    if not result["trace"]:
        return []
    lines = [
        "",
        "## Context: whole-lens `jaxbokeh.trace`, default solver (FalsePosition(2) float32, "
        "FalsePosition(4) float64), same rays, one host device",
        "",
        "| lens | dtype | rays | surfaces (aspheric) | ns / ray-surface | valid |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in result["trace"]:
        lines.append(
            f"| {r['lens']} | {r['dtype']} | {r['rays']} | {r['surfaces']} "
            f"({r['aspheric_surfaces']}) | {r['ns_per_ray_surface']:.1f} | "
            f"{100 * r['valid_fraction']:.1f}% |"
        )
    return lines


def _md_checks(result):
    worst = max(
        (c[k] for c in result["surfaces"] for k in c if k.endswith("_check")),
        key=lambda c: c["max_vs_reference_tracer_mm"],
    )
    n = sum(c.get("float64_rays", c.get("float32_rays", 0)) for c in result["surfaces"])
    return [
        "",
        f"Reference roots: {len(result['surfaces'])} aspheric surfaces, {n} rays; polished "
        "bisection root vs the reference tracer's Newton: largest difference "
        f"{worst['max_vs_reference_tracer_mm']:.1e} mm.",
    ]


def write_outputs(result, out_json, out_md, out_png=None, out_hist=None):
    for p in (out_json, out_md, out_png, out_hist):
        if p is not None:
            pathlib.Path(p).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(out_json).write_text(json.dumps(_clean(result), indent=1))
    pathlib.Path(out_md).write_text(markdown(result))
    if out_png is not None:
        plot_pareto(result, out_png)
    if out_hist is not None:
        plot_histogram(result, out_hist)


# ---- figures -----------------------------------------------------------------------------

CLIP_MM = 10.0  # larger (or non-finite) errors are drawn at this height as triangles


def plot_pareto(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dts = list(result["pareto"])
    fig, axes = plt.subplots(1, len(dts), figsize=(7.5 * len(dts), 6.2), squeeze=False)
    methods = list(dict.fromkeys(r["method"] for r in result["rows"]))
    colors = dict(zip(methods, plt.cm.tab10.colors, strict=False))
    floor = result["meta"]["config"]["floor_mm"]
    for ax, dt in zip(axes[0], dts, strict=True):
        for m in methods:
            sel = [
                r
                for r in result["rows"]
                if r["scope"] == "all" and r["dtype"] == dt and r["method"] == m
            ]
            x = np.array([r["ns_per_ray_surface"] for r in sel])
            y = np.array([r["dz_all_max"] for r in sel], float)
            clipped = ~(y <= CLIP_MM)
            y = np.where(clipped, CLIP_MM, np.maximum(y, 1e-17))
            ax.plot(x, y, "-", color=colors[m], lw=1.3, label=m)
            ax.plot(x[~clipped], y[~clipped], "o", color=colors[m], ms=5)
            ax.plot(x[clipped], y[clipped], "^", color=colors[m], ms=7)
            for xi, yi, r in zip(x, y, sel, strict=True):
                if r["iterations"] not in (1, 2, 3, 8):  # fewer labels where points crowd
                    continue
                ax.annotate(
                    str(r["iterations"]),
                    (xi, yi),
                    xytext=(3, 2),
                    textcoords="offset points",
                    fontsize=7,
                    color=colors[m],
                )
        ax.axhline(floor, color="k", ls=":", lw=1, label=f"{floor:g} mm")
        if dt == "float32":
            f32 = floor + result["ulp32_max"]
            ax.axhline(
                f32,
                color="k",
                ls="--",
                lw=1,
                label=f"float32 floor: 1e-6 mm + 1 ulp ({f32:.2g} mm)",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(top=CLIP_MM * 4)
        ax.set_xlabel("asphere_hit time per ray-surface (ns, one CPU core)")
        ax.set_ylabel("max |dz| of the hit over all rays (mm)")
        ax.set_title(f"{dt}: labels = iterations; triangles: > {CLIP_MM:g} mm or non-finite")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("Aspheric root finders on the shipped lenses: cost vs worst hit error")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_histogram(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = list(dict.fromkeys((h["dtype"], h["target_mm"]) for h in result["histogram"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 5.2), squeeze=False)
    for ax, (dt, floor) in zip(axes[0], panels, strict=True):
        hs = [h for h in result["histogram"] if (h["dtype"], h["target_mm"]) == (dt, floor)]
        bins = list(hs[0]["counts"])
        w = 0.8 / len(hs)
        for j, h in enumerate(hs):
            frac = np.array([h["counts"][b] for b in bins]) / h["rays"] * 100
            x = np.arange(len(bins)) + (j - (len(hs) - 1) / 2) * w
            ax.bar(
                x, np.maximum(frac, 1e-4), w, label=h["method"], color=plt.cm.tab10.colors[j % 10]
            )
        ax.set_xticks(np.arange(len(bins)), [b if b != "never" else f"> {bins[-2]}" for b in bins])
        ax.set_yscale("log")
        ax.set_ylim(1e-3, 150)
        ax.set_xlabel("iterations a ray needs (smallest k that reaches the target)")
        ax.set_ylabel("% of rays")
        target = f"{floor:g} mm + 1 ulp" if dt == "float32" else f"{floor:g} mm"
        ax.set_title(f"{dt}: |dz| and along-ray error <= {target}")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle("Iterations each ray needs to reach the target (all valid rays of all aspheres)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(DEFAULT_CONFIG))
    ap.add_argument("--out", default=None, help="directory for the outputs (default: config)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    paths = [cfg[k] for k in ("out_json", "out_md", "out_png", "out_hist_png")]
    if args.out is not None:
        paths = [pathlib.Path(args.out) / pathlib.Path(p).name for p in paths]
    else:
        paths = [ROOT / p for p in paths]
    result = run_study(cfg, log=lambda line: print(line, flush=True))
    write_outputs(result, *paths)
    print(markdown(result))


if __name__ == "__main__":
    main()
