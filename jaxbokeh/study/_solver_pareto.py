"""Cost vs accuracy of the aspheric root finders: the numerics of `experiments/solver_pareto.py`.

For every aspheric surface of the given lenses, the rays that arrive at it from collimated
grid x grid beams over `fill` x the entrance pupil at fractions of the lens's usable field
(`usable_field`: the last angle at which half of a 21-ray meridional fan passes, found
with the float64 reference tracer, `jaxbokeh.study.reference_tracer`) and hit it inside
the clear aperture are the test set (`build_cases`, local frame: previous hit minus the
vertex, direction after the previous surface).

* Every solver and iteration count is `jaxbokeh.trace.asphere_hit(o, d, surf, solver,
  tol, certify=False)`, jitted (`compile_all`; tol 1e-4 mm float32, 1e-9 mm float64, as
  the tracer; the root finder alone, without the first-crossing certificate), on those
  rays cast to the dtype; each surface's rays are cyclically padded to one length
  (one compilation per method), aspheric coefficient vectors zero-padded to the longest.
* Errors (`ray_errors`, `evaluate`) are against the float64 root of the *same*
  (dtype-cast) ray: `reference_bisections` bisection steps in the sphere-proxy bracket,
  then `reference_newton` Newton steps (last step <= 1e-13 mm), cross-checked on every ray
  against the reference tracer's own Newton from the vertex plane. Per ray: |dz| of the
  hit point (computed in the dtype, o + t d, as the tracer does), the distance along the
  ray and |z - sag(r)| at the returned hit (float64 sag of the exact surface).
* The float32 floor: a float32 coordinate of 8-16 mm is spaced 9.5e-7 mm, so the target is
  `floor_mm` + 1 ulp of the hit's largest coordinate.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from jaxbokeh.study import reference_tracer as ref

__all__ = [
    "TOLERANCE",
    "ParetoSetup",
    "arriving_rays",
    "build_cases",
    "compile_all",
    "evaluate",
    "iteration_histogram",
    "method_list",
    "paper_claim",
    "pareto_fronts",
    "ray_errors",
    "reference_fn",
    "reference_roots",
    "summary",
    "ulp32",
    "usable_field",
]

TOLERANCE = {"float32": 1e-4, "float64": 1e-9}  # the tracer's defaults (mm)


@dataclasses.dataclass(frozen=True)
class ParetoSetup:
    """What the study varies and where it aims (see the module docstring; lengths in mm)."""

    grid: int  # rays per side of each collimated grid
    fill: float  # grid width / entrance-pupil diameter
    field_fractions: tuple[float, ...]  # of the lens's usable field
    dtypes: tuple[str, ...]  # "float32", "float64"
    methods: Mapping[str, tuple[str, str]]  # label -> (solver name in SOLVERS, proxy kind)
    iterations: tuple[int, ...]
    reference_bisections: int
    reference_newton: int
    floor_mm: float
    tight_float64_mm: float


def _quiet(line: str) -> None:
    pass


def usable_field(presc, lens64) -> float:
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


def arriving_rays(presc, lens64, fields, cfg: ParetoSetup):
    """Per aspheric surface i: local origins, directions and field index of arriving rays."""
    import jax.numpy as jnp

    import jaxbokeh as jb

    per = {i: ([], [], []) for i, s in enumerate(presc.surfaces) if s.is_aspheric}
    for f_idx, field in enumerate(fields):
        rays = jb.collimated_grid(lens64, cfg.grid, field, fill=cfg.fill, dtype=jnp.float64)
        tr = ref.trace_reference(presc, np.asarray(rays.origins), np.asarray(rays.directions))
        for i, (os_, ds, fs) in per.items():
            sel = tr.reached[i]
            os_.append(tr.origins_in[i][sel] - [0.0, 0.0, tr.vertices[i]])
            ds.append(tr.directions_in[i][sel])
            fs.append(np.full(int(sel.sum()), f_idx))
    return {i: tuple(np.concatenate(a) for a in v) for i, v in per.items()}


def surface_tuple(lens, i, ne, no, dtype=None):
    """Surface i's `SurfaceParams`, coefficient rows zero-padded to ne even / no odd terms
    (one compilation for every lens), cast to `dtype` (default: the lens's)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    s = lens.surface(i)
    pad = lambda a, n: jnp.pad(a, (0, n - a.shape[0]))  # noqa: E731
    s = eqx.tree_at(lambda s: (s.even, s.odd), s, (pad(s.even, ne), pad(s.odd, no)))
    if dtype is None:
        return s
    cast = lambda a: a.astype(dtype) if jnp.issubdtype(a.dtype, jnp.floating) else a  # noqa: E731
    return jax.tree_util.tree_map(cast, s)


def reference_fn(cfg: ParetoSetup):
    """The float64 reference root, jitted: `reference_bisections` bisection steps in the
    sphere-proxy bracket, then `reference_newton` Newton steps; (t, status, last step mm)."""
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb
    from jaxbokeh.surfaces import sag_and_slope
    from jaxbokeh.trace import asphere_hit

    solver = jb.Bisection(cfg.reference_bisections)  # rolled in a lax.scan: compiles fast

    def fn(o, d, surf):
        t, _, code = asphere_hit(o, d, surf, solver, 1e-9, certify=False)
        c, k, even, odd = surf.curvature, surf.conic, surf.even, surf.odd
        step = jnp.zeros_like(t)
        for _ in range(cfg.reference_newton):
            x, y = o[0] + t * d[0], o[1] + t * d[1]
            z, g = sag_and_slope(x * x + y * y, c, k, even, odd)
            f, df = o[2] + t * d[2] - z, d[2] - g * (x * d[0] + y * d[1])
            ok = df != 0
            step = jnp.where(ok, f / jnp.where(ok, df, 1), 0)
            t = t - step
        return t, code, jnp.abs(step) * jnp.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)

    return jax.jit(fn)


def padded_columns(a, n_pad):
    import jax.numpy as jnp

    idx = np.arange(n_pad) % len(a)
    return tuple(jnp.asarray(np.ascontiguousarray(a[idx, j])) for j in range(3))


def reference_roots(o, d, spec, surf64, ref_fn, n_pad):
    """Polished float64 hits (n, 3), parameter t, validity, and the reference-tracer check."""
    n = len(o)
    out = ref_fn(padded_columns(o, n_pad), padded_columns(d, n_pad), surf64)
    t, code, last = (np.asarray(a)[:n] for a in out)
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


def build_cases(prescriptions, cfg: ParetoSetup, log=_quiet):
    """Per lens and aspheric surface: rays, surfaces per proxy kind and references per dtype.

    `prescriptions`: lens name -> `Prescription`. Returns (cases, fields in deg per lens,
    the padded number of rays per surface)."""
    import jax.numpy as jnp

    import jaxbokeh as jb

    lenses = {n: jb.lens_from_prescription(p, jnp.float64) for n, p in prescriptions.items()}
    ne = max(x.even.shape[1] for x in lenses.values())
    no = max(x.odd.shape[1] for x in lenses.values())
    raw, fields = [], {}
    for name, presc in prescriptions.items():
        lens64 = lenses[name]
        full = usable_field(presc, lens64)
        fields[name] = [round(f * full, 1) for f in cfg.field_fractions]
        log(f"{name}: usable field {full:g} deg, fields {fields[name]}")
        arr = arriving_rays(presc, lens64, fields[name], cfg)
        plane = jb.rebuild_proxies(lens64, "plane")
        for i, (o, d, f) in arr.items():
            raw.append((name, i, presc.surfaces[i], lens64, plane, o, d, f))
    n_pad = max(len(r[5]) for r in raw)
    n_pad = -(-n_pad // 256) * 256
    ref_fn = reference_fn(cfg)
    cases = []
    for name, i, spec, lens64, plane, o, d, f in raw:
        surf64 = surface_tuple(lens64, i, ne, no)
        _, _, valid64, _ = reference_roots(o, d, spec, surf64, ref_fn, n_pad)
        case = dict(lens=name, surface=i, spec=spec, arriving=len(o), by_dtype={})
        for dt in cfg.dtypes:
            o_dt, d_dt = o.astype(dt), d.astype(dt)
            o_up, d_up = o_dt.astype(np.float64), d_dt.astype(np.float64)
            p_ref, _, valid, check = reference_roots(o_up, d_up, spec, surf64, ref_fn, n_pad)
            sel = valid & valid64
            o_dt, d_dt = o_dt[sel], d_dt[sel]
            surfs = {
                kind: surface_tuple(src, i, ne, no, jnp.dtype(dt))
                for kind, src in (("sphere", lens64), ("plane", plane))
            }
            case["by_dtype"][dt] = dict(
                o=o_dt,
                d=d_dt,
                p_ref=p_ref[sel],
                field=f[sel],
                n=int(sel.sum()),
                check=check,
                oj=padded_columns(o_dt, n_pad),
                dj=padded_columns(d_dt, n_pad),
                surf=surfs,
                r_over_sd=np.hypot(p_ref[sel, 0], p_ref[sel, 1]) / spec.semi_diameter,
            )
        log(f"  surface {i}: {len(o)} rays arrive, {int(valid64.sum())} hit inside the aperture")
        cases.append(case)
    return cases, fields, n_pad


def method_list(cfg: ParetoSetup):
    return [(dt, label, k) for dt in cfg.dtypes for label in cfg.methods for k in cfg.iterations]


def compile_all(cfg: ParetoSetup, cases, threads: int = 2) -> dict:
    """`asphere_hit` jitted and compiled for every (dtype, method label, iterations), on
    `threads` threads; the keys of `method_list`."""
    import jax

    import jaxbokeh as jb
    from jaxbokeh.trace import asphere_hit

    def one(key):
        dt, label, k = key
        name, kind = cfg.methods[label]
        solver, tol = jb.make_solver(name, k), TOLERANCE[dt]
        fn = jax.jit(lambda o, d, surf: asphere_hit(o, d, surf, solver, tol, certify=False))
        c = next(c["by_dtype"][dt] for c in cases)
        return fn.lower(c["oj"], c["dj"], c["surf"][kind]).compile()

    keys = method_list(cfg)
    with concurrent.futures.ThreadPoolExecutor(threads) as pool:
        return dict(zip(keys, pool.map(one, keys), strict=True))


def ulp32(x):
    return np.spacing(np.abs(x).astype(np.float32)).astype(np.float64)


def ray_errors(c, t, code, spec):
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
    ulp = ulp32(np.abs(c["p_ref"]).max(1))
    return dict(dz=fix(np.abs(err[:, 2])), along=fix(along), sag=fix(sag_res), code=code, ulp=ulp)


def _stat(a):
    if a.size == 0:
        return dict(max=None, p99=None, median=None)
    return dict(max=float(a.max()), p99=float(np.quantile(a, 0.99)), median=float(np.median(a)))


def summary(e, floor, dt):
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


def evaluate(cfg: ParetoSetup, cases, compiled):
    """One call per method and surface: error summaries, per-ray 'at the floor' flags."""
    rows, flags, worst = [], {}, {}
    for key, fn in compiled.items():
        dt, label, k = key
        kind = cfg.methods[label][1]
        per = []
        for case in cases:
            c = case["by_dtype"][dt]
            t, _, code = fn(c["oj"], c["dj"], c["surf"][kind])
            e = ray_errors(c, t, code, case["spec"])
            per.append(e)
            s = summary(e, cfg.floor_mm, dt)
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
                **summary(cat, cfg.floor_mm, dt),
            )
        )
        both = np.maximum(cat["dz"], cat["along"])
        target = cfg.floor_mm + (cat["ulp"] if dt == "float32" else 0.0)
        flags[key] = both <= target
        if dt == "float64":
            flags[key + ("tight",)] = both <= cfg.tight_float64_mm
        worst[key] = both
    return rows, flags, worst


def iteration_histogram(cfg: ParetoSetup, flags):
    """Per method and dtype: rays needing k = 1..K iterations to reach the floor (0: never)."""
    out = []
    ks = sorted(cfg.iterations)
    targets = [(dt, ()) for dt in cfg.dtypes]
    if "float64" in cfg.dtypes:
        targets.append(("float64", ("tight",)))
    for dt, extra in targets:
        target = cfg.tight_float64_mm if extra else cfg.floor_mm
        for label in cfg.methods:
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


def paper_claim(cfg: ParetoSetup, cases, rows, flags, worst):
    """float32 false position (sphere proxies), 2 and 3 iterations: rays at <= floor_mm."""
    dt, label = "float32", "false_position"
    if dt not in cfg.dtypes or label not in cfg.methods:
        return []
    out = []
    offsets = np.cumsum([0] + [c["by_dtype"][dt]["n"] for c in cases])
    kmax = max(cfg.iterations)
    for k in (2, 3):
        if k not in cfg.iterations:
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
                bad = worst[(dt, label, k)][sl] > cfg.floor_mm
                if not bad.any():
                    continue
                b = c["by_dtype"][dt]
                later = worst[(dt, label, kmax)][sl][bad] > cfg.floor_mm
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
