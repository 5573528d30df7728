"""Where the aspheric root finders fail: every method in `SOLVERS` on a stress set.

The stress set (`configs/stress/solver_stress.yaml`) has ray families in the local frame of
steep surfaces of two phone lenses of our own (`configs/stress/phone*.yaml`) and of three
synthetic surfaces: grazing incidence (80-89.5 deg), at and just beyond the rim, large
field, near the conic's domain edge, misses, meridional rays crossing a wavy surface
several times, and float32 round-off near the vertex (tiny r, tiny angles, far origins).
The true first hit of every ray comes from the float64 reference
`jaxbokeh.solvers.reference.first_hit` (dense sampling, bisection, Newton polish), on the
ray as rounded to the dtype under test.

Each method (plus false position on plane-slab proxies) runs at a few iteration counts in
float32 and float64, through `jaxbokeh.trace.asphere_hit` (local frame; a hit beyond the
semi-diameter is vignetted as in `trace`) and through whole-lens `jaxbokeh.trace` of the
phone lenses at large field with the beam overfilling the stop. Counts per ray:

- nan: non-finite t or slope (values);
- diverged: status OK or 5 with the hit beyond `diverged_mm` or 10 x the semi-diameter;
- wrong_root: status OK but > `wrong_root_mm` from the reference's first hit, or OK where
  the reference has no hit inside the clear aperture (false OK);
- outside_tol: status OK, error along the ray above the tolerance (1e-9 mm float64;
  1e-6 mm float32 plus one float32 ulp of the largest of the hit's coordinates and |t|,
  plus the float32 floor of evaluating the sag there, `_float32_floor`) but below
  `wrong_root_mm`;
- ambiguous (status 6): converged, but not certified as the first crossing;
- not_bracketed (status 4), not_converged (status 5), lost (any other non-OK status where
  the reference has a valid hit: vignetted by a wrong root beyond the rim, ...);
- grad_nan: rays with a non-finite derivative of t (local) w.r.t. c, k, the aspheric
  coefficients and the axial position of the surface; for whole lenses, the number of
  non-finite entries of the gradient of a loss over the image positions w.r.t. every
  curvature, conic, coefficient and thickness.

    python experiments/solver_stress.py [--config configs/stress/solver_stress.yaml] [--quick]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import time

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
STRESS_DIR = ROOT / "configs" / "stress"
DEFAULT_CONFIG = STRESS_DIR / "solver_stress.yaml"
COUNTS = (
    "nan", "diverged", "wrong_root", "outside_tol", "not_bracketed", "not_converged",
    "ambiguous", "lost", "grad_nan",
)  # fmt: skip


def load_config(path=DEFAULT_CONFIG) -> dict:
    with open(path, encoding="utf-8") as f:
        return yaml.safe_load(f)


# ------------------------------------------------------------------ surfaces and rays


def load_surfaces(cfg) -> dict:
    """name -> dict(c, k, powers, sd) in float64."""
    import jaxbokeh as jb

    pres = {n: jb.load_prescription(STRESS_DIR / f"{n}.yaml") for n in cfg["lenses"]}
    out = {}
    for name, s in cfg["surfaces"].items():
        if "lens" in s:
            spec = pres[s["lens"]].surfaces[s["surface"]]
            out[name] = dict(
                c=spec.curvature, k=spec.conic, powers=dict(spec.aspheric), sd=spec.semi_diameter
            )
        else:
            powers = {int(p): float(a) for p, a in s.get("aspheric", {}).items()}
            out[name] = dict(c=float(s["c"]), k=float(s["k"]), powers=powers, sd=s["semi_diameter"])
    return out


def _sag(surf, r):
    from jaxbokeh.solvers.reference import sag_slope_reference

    rdom = _domain(surf)
    r = np.minimum(np.abs(r), rdom * (1 - 1e-12))
    return sag_slope_reference(surf["c"], surf["k"], surf["powers"], r * r)


def _domain(surf) -> float:
    e = (1 + surf["k"]) * surf["c"] ** 2
    return np.inf if e <= 0 else 1 / np.sqrt(e)


def _zmin(surf) -> float:
    r = np.linspace(0, min(1.06 * surf["sd"], _domain(surf)), 2049)
    return float(np.nanmin(_sag(surf, r)[0]))


def _aim(surf, r, phi):
    z, g = _sag(surf, r)
    p = np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)
    n = np.stack([-g * p[:, 0], -g * p[:, 1], np.ones_like(r)], -1)
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def _back(surf, p, d, cap=200.0):
    """Origins before the surface: back along d from p to 0.5 mm below its lowest sag."""
    length = np.minimum((p[:, 2] - _zmin(surf) + 0.5) / np.maximum(d[:, 2], 1e-12), cap)
    return p - length[:, None] * d


def _angled(rng, n, lo_deg, hi_deg):
    a = np.deg2rad(rng.uniform(lo_deg, hi_deg, n))
    psi = rng.uniform(0, 2 * np.pi, n)
    return np.stack([np.sin(a) * np.cos(psi), np.sin(a) * np.sin(psi), np.cos(a)], -1)


def family_rays(kind, fam, surf, rng):
    """(o, d) float64 in the surface's local frame for one family on one surface."""
    n, sd = fam["rays"], surf["sd"]
    phi = rng.uniform(0, 2 * np.pi, n)
    if kind == "grazing":
        r = rng.uniform(*fam["target_r"], n) * sd
        p, nrm = _aim(surf, r, phi)
        t = np.cross(nrm, rng.normal(size=(n, 3)))
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        t = np.where(t[:, 2:3] < 0, -t, t)  # the tangent that climbs toward +z
        th = np.deg2rad(rng.uniform(*fam["incidence_deg"], n))
        d = np.cos(th)[:, None] * nrm + np.sin(th)[:, None] * t
        return _back(surf, p, d), d
    if kind in ("rim", "large_field", "miss", "domain_edge"):
        tr = np.asarray(fam["target_r"], float)
        scale = _domain(surf) if kind == "domain_edge" else sd
        r = (rng.choice(tr, n) if kind == "rim" else rng.uniform(tr[0], tr[-1], n)) * scale
        p, _ = _aim(surf, r, phi)
        d = _angled(rng, n, *fam["angle_deg"])
        return _back(surf, p, d), d
    if kind == "double_crossing":
        return _double_crossing(fam, surf, rng)
    if kind == "vertex_roundoff":
        r = np.exp(rng.uniform(*np.log(fam["target_r_mm"]), n))
        p, _ = _aim(surf, r, phi)
        a = np.exp(rng.uniform(*np.log(fam["angle_rad"]), n))
        psi = rng.uniform(0, 2 * np.pi, n)
        d = np.stack([np.sin(a) * np.cos(psi), np.sin(a) * np.sin(psi), np.cos(a)], -1)
        off = rng.choice(np.asarray(fam["offsets_mm"], float), n)
        return p - off[:, None] * d, d
    raise ValueError(f"unknown family {kind!r}")


def _double_crossing(fam, surf, rng):
    """Meridional rays through a point just off the surface; kept with >= 2 crossings."""
    from jaxbokeh.solvers.reference import crossings

    m, sd = fam["candidates"], surf["sd"]
    y0 = rng.uniform(-sd, sd, m)
    z0 = _sag(surf, y0)[0] + rng.normal(0, 0.003, m)
    beta = np.deg2rad(rng.uniform(*fam["slope_deg"], m))
    side = rng.choice([-1.0, 1.0], m)
    d = np.stack([np.zeros(m), side * np.cos(beta), np.abs(np.sin(beta))], -1)
    d[:, 2] = np.maximum(d[:, 2], np.sin(np.deg2rad(0.3)))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = _back(surf, np.stack([np.zeros(m), y0, z0], -1), d)
    cnt = crossings(o, d, surf["c"], surf["k"], surf["powers"], sd)
    keep = np.nonzero(cnt >= 2)[0][: fam["rays"]]
    return o[keep], d[keep]


def stress_set(cfg, surfaces=None):
    """List of cases: dict(family, surface, o, d) (float64, local frames)."""
    surfaces = surfaces or load_surfaces(cfg)
    rng = np.random.default_rng(cfg["seed"])
    cases = []
    for kind, fam in cfg["families"].items():
        for name in fam["surfaces"]:
            o, d = family_rays(kind, fam, surfaces[name], rng)
            cases.append(dict(family=kind, surface=name, o=o, d=d))
    return cases


# ------------------------------------------------------------------ running a method


def solver_of(name, k, plane=False):
    from jaxbokeh.solvers import make_solver

    return make_solver(name, k), ("plane" if plane else "sphere")


def _proxy(surf, kind):
    from jaxbokeh.solvers import build_proxy

    q = build_proxy(surf["c"], surf["k"], surf["powers"], surf["sd"], kind)
    return q.curvature, q.lo, q.hi, np.asarray(q.bend)


def _per_ray_params(cases, surfaces, kind):
    """Per-ray surface arrays (c, k, even, odd, pc, plo, phi, bend, sd), float64."""
    ne = max((p for s in surfaces.values() for p in s["powers"] if p % 2 == 0), default=2) // 2
    no = (max((p for s in surfaces.values() for p in s["powers"] if p % 2), default=-1) + 1) // 2
    proxies = {n: _proxy(s, kind) for n, s in surfaces.items()}
    cols = [[] for _ in range(9)]
    for case in cases:
        s, q, m = surfaces[case["surface"]], proxies[case["surface"]], len(case["o"])
        even, odd = np.zeros(ne), np.zeros(no)
        for p, a in s["powers"].items():
            if p % 2 == 0:
                even[p // 2 - 1] = a
            else:
                odd[(p - 1) // 2] = a
        for col, v in zip(cols, (s["c"], s["k"], even, odd, *q, s["sd"]), strict=True):
            col.append(np.broadcast_to(v, (m,) + np.shape(v)))
    return [np.concatenate(c) for c in cols]


def run_local(cases, surfaces, solver, proxy_kind, dtype):
    """asphere_hit on every case's rays at once; per-ray t, code (vignetted as in trace), g,
    and whether the gradient of t w.r.t. the surface's parameters is finite."""
    import jax
    import jax.numpy as jnp

    from jaxbokeh.solvers._proxy import RIM_EXTENSION
    from jaxbokeh.trace import asphere_hit, status

    o = np.concatenate([c["o"] for c in cases]).astype(dtype)
    d = np.concatenate([c["d"] for c in cases]).astype(dtype)
    c, k, even, odd, pc, plo, phi, pb, sd = (
        jnp.asarray(a, dtype) for a in _per_ray_params(cases, surfaces, proxy_kind)
    )
    tol = 1e-9 if dtype == np.float64 else 1e-4

    def one(theta, o, d, rest):
        c, k, even, oz = theta
        pc, plo, phi, pb, sd, odd = rest
        bend = (pb, sd * RIM_EXTENSION)
        t, g, code = asphere_hit(
            (o[0], o[1], o[2] + oz), (d[0], d[1], d[2]), (c, k, even, odd, pc, plo, phi, bend),
            solver, tol,
        )  # fmt: skip
        return t, (t, g, code)

    @jax.jit
    def run(o, d, c, k, even, odd, pc, plo, phi, pb, sd):
        theta = (c, k, even, jnp.zeros_like(c))
        grad = jax.vmap(jax.grad(one, has_aux=True))
        gr, (t, g, code) = grad(theta, o, d, (pc, plo, phi, pb, sd, odd))
        gfin = jnp.all(jnp.stack([jnp.all(jnp.isfinite(jnp.reshape(x, (x.shape[0], -1))), 1)
                                  for x in gr]), 0)  # fmt: skip
        return t, g, code, gfin

    t, g, code, gfin = (np.asarray(x) for x in run(o, d, c, k, even, odd, pc, plo, phi, pb, sd))
    hit = o.astype(np.float64) + t.astype(np.float64)[:, None] * d.astype(np.float64)
    outside = hit[:, 0] ** 2 + hit[:, 1] ** 2 > np.asarray(sd, np.float64) ** 2
    code = np.where(((code == status.OK) | (code == status.NOT_BRACKETED)) & outside,
                    status.VIGNETTED, code)  # fmt: skip
    code = np.where((code == status.OK) & (t < -1e-6), status.MISSED, code)
    surf64 = (np.asarray(a, np.float64) for a in (c, k, even, odd))
    floor = _float32_floor(hit, d.astype(np.float64), *surf64)
    return dict(t=t, g=g, code=code, grad_finite=gfin, o=o, d=d, sd=np.asarray(sd, np.float64),
                floor=floor)  # fmt: skip


def _float32_floor(hit, d, c, k, even, odd):
    """Root error (mm along the ray) that rounding the sag's terms in float32 alone causes.

    f = z - sag(r) evaluated in float32 carries an error of about u (|z| + sum of |terms|)
    (u = 2^-24, each term rounded once), and a root moves by that over |df/ds|. Steep
    phone-lens polynomials cancel terms of ~30 mm to a sag of ~1 mm at the rim, so their
    floor is several 1e-6 mm: no float32 solver can be closer there.
    """
    r2 = hit[:, 0] ** 2 + hit[:, 1] ** 2
    q = np.sqrt(np.maximum(1 - (1 + k) * c * c * r2, 0))
    terms = np.abs(c * r2 / (1 + q)) + np.abs(hit[:, 2])
    slope = np.where(q > 0, c / np.where(q > 0, q, 1), 0)
    for j in range(even.shape[1]):
        terms = terms + np.abs(even[:, j]) * r2 ** (j + 1)
        slope = slope + 2 * (j + 1) * even[:, j] * r2**j
    rr = np.sqrt(r2)
    for j in range(odd.shape[1]):
        terms = terms + np.abs(odd[:, j]) * rr ** (2 * j + 1)
        slope = slope + (2 * j + 1) * odd[:, j] * np.maximum(rr, 1e-300) ** (2 * j - 1)
    dfds = np.abs(d[:, 2] - slope * (hit[:, 0] * d[:, 0] + hit[:, 1] * d[:, 1]))
    dn = np.linalg.norm(d, axis=1)
    return 2.0**-24 * terms / np.maximum(dfds, 1e-12) * dn


def references(cases, surfaces, dtype):
    """The reference first hit of every ray, as rounded to `dtype`."""
    from jaxbokeh.solvers.reference import first_hit

    ts, codes = [], []
    for case in cases:
        s = surfaces[case["surface"]]
        o = case["o"].astype(dtype).astype(np.float64)
        d = case["d"].astype(dtype).astype(np.float64)
        ref = first_hit(o, d, s["c"], s["k"], s["powers"], s["sd"], samples=16385)
        ts.append(ref.t)
        codes.append(ref.code)
    return np.concatenate(ts), np.concatenate(codes)


def tolerance(dtype, hit, t, dn, floor=0.0):
    """1e-9 mm (float64); float32: 1e-6 mm plus one ulp of the largest of the hit's
    coordinates and |t|, plus the float32 floor of evaluating the sag (`_float32_floor`)."""
    if dtype == np.float64:
        return np.full(len(t), 1e-9)
    big = np.maximum(np.max(np.abs(hit), axis=1), np.abs(t) * dn)
    return 1e-6 + np.spacing(big.astype(np.float32)).astype(np.float64) + floor


def classify(res, ref_t, ref_code, dtype, wrong_mm, diverged_mm):
    """Per-ray failure labels (boolean arrays keyed by COUNTS) of one local run."""
    from jaxbokeh.solvers.reference import HIT, OUTSIDE
    from jaxbokeh.trace import status

    o, d = res["o"].astype(np.float64), res["d"].astype(np.float64)
    t = res["t"].astype(np.float64)
    dn = np.linalg.norm(d, axis=1)
    finite = np.isfinite(t) & np.isfinite(res["g"])
    hit = o + np.where(finite, t, 0)[:, None] * d
    r = np.hypot(hit[:, 0], hit[:, 1])
    code = res["code"]
    ok = finite & (code == status.OK)
    err = np.abs(t - ref_t) * dn
    tol = tolerance(dtype, hit, t, dn, res.get("floor", 0.0))
    ref_ok = ref_code == HIT
    claimed = finite & np.isin(code, (status.OK, status.NOT_CONVERGED, status.AMBIGUOUS))
    # a first hit within round-off of the rim may fall on either side of it
    ref_hit = o + ref_t[:, None] * d
    rim = (ref_code == OUTSIDE) & (np.hypot(ref_hit[:, 0], ref_hit[:, 1]) - res["sd"] <= 10 * tol)
    lab = dict(
        nan=~finite,
        diverged=claimed & ((np.max(np.abs(hit), 1) > diverged_mm) | (r > 10 * res["sd"])),
        wrong_root=ok & ((~ref_ok & ~rim) | (ref_ok & (err > wrong_mm))),
        outside_tol=ok & ref_ok & (err > tol) & (err <= wrong_mm),
        not_bracketed=code == status.NOT_BRACKETED,
        not_converged=code == status.NOT_CONVERGED,
        ambiguous=code == status.AMBIGUOUS,
        grad_nan=~res["grad_finite"],
    )
    flagged = lab["not_bracketed"] | lab["not_converged"] | lab["ambiguous"]
    lab["lost"] = ref_ok & ~ok & ~flagged & finite
    lab["err"] = np.where(ok & ref_ok, err, 0.0)
    return lab


# ------------------------------------------------------------------ whole lenses


def lens_rays(lens, fields, grid, fill):
    import jax.numpy as jnp

    import jaxbokeh as jb

    rs = [jb.collimated_grid(lens, grid, f, fill=fill) for f in fields]
    o = jnp.concatenate([r.origins for r in rs])
    d = jnp.concatenate([r.directions for r in rs])
    return jb.Rays(o, d, rs[0].wavelength)


def reference_trace(lens, o, d):
    """Float64 sequential trace with `first_hit` on every surface; (positions, valid)."""
    from jaxbokeh.solvers.reference import HIT, first_hit

    a = {n: np.asarray(getattr(lens, n), np.float64) for n in (
        "curvature", "conic", "even", "odd", "thickness", "semi_diameter", "nd")}  # fmt: skip
    o = np.array(o, np.float64)
    d = np.array(d, np.float64)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    valid = np.ones(len(o), bool)
    n1 = float(lens.object_index)
    for i in range(len(a["curvature"])):
        if i:
            o[:, 2] -= a["thickness"][i - 1]
        ref = first_hit(o, d, a["curvature"][i], a["conic"][i], None, a["semi_diameter"][i],
                        even=a["even"][i], odd=a["odd"][i], samples=4097)  # fmt: skip
        valid &= ref.code == HIT
        p = ref.point
        powers = {2 * (j + 1): v for j, v in enumerate(a["even"][i]) if v}
        powers |= {2 * j + 1: v for j, v in enumerate(a["odd"][i]) if v}
        from jaxbokeh.solvers.reference import sag_slope_reference

        _, g = sag_slope_reference(a["curvature"][i], a["conic"][i], powers, ref.r**2)
        nrm = np.stack([-g * p[:, 0], -g * p[:, 1], np.ones(len(p))], -1)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        mu = n1 / a["nd"][i]
        ci = np.sum(d * nrm, 1)
        kk = 1 - mu * mu * (1 - ci * ci)
        valid &= kk >= 0
        root = np.sqrt(np.maximum(kk, 0))
        dnew = mu * d + (np.sign(ci) * root - mu * ci)[:, None] * nrm
        o = np.where(valid[:, None], p, o)
        d = np.where(valid[:, None], dnew, d)
        n1 = a["nd"][i]
    o[:, 2] -= a["thickness"][-1]
    t = -o[:, 2] / d[:, 2]
    valid &= d[:, 2] > 0
    return o + t[:, None] * d, valid


def run_lens(lens, rays, solver, want_grad=True):
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb

    res = jb.trace(lens, rays, solver)
    out = dict(positions=np.asarray(res.positions), status=np.asarray(res.status))
    if want_grad:
        mask = res.status == 0
        w = jnp.asarray(np.random.default_rng(0).normal(size=(rays.count, 2)), lens.dtype)

        def loss(params):
            l = eqx.tree_at(lambda l: (l.curvature, l.conic, l.even, l.thickness), lens, params)
            r = jb.trace(l, rays, solver)
            return jnp.sum(jnp.where(mask[:, None], w * r.positions[:, :2], 0))

        params = (lens.curvature, lens.conic, lens.even, lens.thickness)
        g = jax.grad(loss)(params)
        out["grad_nonfinite"] = int(sum(int(jnp.sum(~jnp.isfinite(x))) for x in g))
    return out


def classify_lens(out, ref_pos, ref_valid, dtype, wrong_mm):
    pos, code = out["positions"].astype(np.float64), out["status"]
    finite = np.all(np.isfinite(pos), 1)
    ok = finite & (code == 0)
    err = np.linalg.norm((pos - ref_pos)[:, :2], axis=1)
    tol = 1e-4 if dtype == np.float32 else 1e-9
    return dict(
        nan=int(np.sum(~finite)),
        wrong_root=int(np.sum(ok & (~ref_valid | (err > wrong_mm)))),
        outside_tol=int(np.sum(ok & ref_valid & (err > tol) & (err <= wrong_mm))),
        not_bracketed=int(np.sum(code == 4)),
        not_converged=int(np.sum(code == 5)),
        ambiguous=int(np.sum(code == 6)),
        lost=int(np.sum(ref_valid & ~ok & ~np.isin(code, (4, 5, 6)))),
        grad_nan=out.get("grad_nonfinite", 0),
        ok=int(np.sum(ok)),
        ref_valid=int(np.sum(ref_valid)),
        max_err_mm=float(np.max(np.where(ok & ref_valid, err, 0), initial=0)),
    )


# ------------------------------------------------------------------ the study


def methods(cfg):
    m = cfg["methods"]
    out = [(name, False) for name in m["solvers"]] + [(name, True) for name in m["plane_proxy"]]
    return [(n, p, k, dt) for n, p in out for k in m["iterations"] for dt in m["dtypes"]]


def study(cfg, log=print):
    import jax
    import jax.numpy as jnp

    import jaxbokeh as jb

    surfaces = load_surfaces(cfg)
    cases = stress_set(cfg, surfaces)
    families = np.concatenate([[c["family"]] * len(c["o"]) for c in cases])
    names = np.concatenate([[c["surface"]] * len(c["o"]) for c in cases])
    refs = {dt: references(cases, surfaces, np.dtype(dt)) for dt in cfg["methods"]["dtypes"]}
    wl = cfg["whole_lens"]
    lens_refs = {}
    for stem in cfg["lenses"]:
        lens64 = jb.load_lens(STRESS_DIR / f"{stem}.yaml", jnp.float64)
        rays = lens_rays(lens64, wl["fields_deg"], wl["grid"], wl["fill"])
        for dt in cfg["methods"]["dtypes"]:
            o = np.asarray(rays.origins).astype(dt)
            dd = np.asarray(rays.directions).astype(dt)
            lens_refs[stem, dt] = (
                jb.Rays(o, dd, dtype=np.dtype(dt)),
                reference_trace(lens64, o, dd),
            )
    rows, lens_rows, examples = [], [], {}
    for name, plane, k, dt in methods(cfg):
        # hundreds of compiled traces in one process exhaust LLVM's code memory
        # ("Cannot allocate memory"): drop them between configurations
        jax.clear_caches()
        dtype = np.dtype(dt)
        solver, kind = solver_of(name, k, plane)
        label = name + ("+plane" if plane else "")
        t0 = time.perf_counter()
        res = run_local(cases, surfaces, solver, kind, dtype)
        lab = classify(res, *refs[dt], dtype, cfg["wrong_root_mm"], cfg["diverged_mm"])
        for fam in dict.fromkeys(families):
            sel = families == fam
            row = dict(method=label, iterations=k, dtype=dt, family=fam, rays=int(sel.sum()))
            row |= {c: int(np.sum(lab[c][sel])) for c in COUNTS}
            row["max_err_mm"] = float(lab["err"][sel].max(initial=0))
            rows.append(row)
        for c in ("wrong_root", "nan", "diverged"):  # first reproducer of each failure kind
            idx = np.nonzero(lab[c])[0]
            if idx.size:
                i = int(idx[0])
                examples.setdefault(f"{label}/{k}/{dt}/{c}", dict(
                    family=str(families[i]), surface=str(names[i]),
                    o=res["o"][i].astype(float).tolist(), d=res["d"][i].astype(float).tolist(),
                    t=float(res["t"][i]), t_ref=float(refs[dt][0][i]), code=int(res["code"][i]),
                    ref_code=int(refs[dt][1][i]),
                ))  # fmt: skip
        for stem in cfg["lenses"]:
            lens = jb.load_lens(STRESS_DIR / f"{stem}.yaml", dtype)
            if plane:
                lens = jb.rebuild_proxies(lens, kind="plane")
            rays, (ref_pos, ref_valid) = lens_refs[stem, dt]
            out = run_lens(lens, rays, solver)
            lr = dict(method=label, iterations=k, dtype=dt, lens=stem, rays=rays.count)
            lens_rows.append(
                lr | classify_lens(out, ref_pos, ref_valid, dtype, cfg["wrong_root_mm"])
            )
        log(f"{label:>22} k={k} {dt}: {time.perf_counter() - t0:.1f} s")
    return dict(rows=rows, lens_rows=lens_rows, examples=examples,
                rays_local=int(len(families)))  # fmt: skip


def _table(rows, key_cols, cols):
    head = "| " + " | ".join(key_cols + cols) + " |"
    sep = "|" + "---|" * len(key_cols) + "---:|" * len(cols)
    body = ["| " + " | ".join(str(r.get(c, "-")) for c in key_cols + cols) + " |" for r in rows]
    return [head, sep] + body


def _summed(rows, by):
    out = {}
    for r in rows:
        key = tuple(r[b] for b in by)
        acc = out.setdefault(key, dict(zip(by, key, strict=True)) | {c: 0 for c in COUNTS} | {
            "rays": 0, "max_err_mm": 0.0})  # fmt: skip
        for c in COUNTS + ("rays",):
            acc[c] += r[c]
        acc["max_err_mm"] = max(acc["max_err_mm"], r["max_err_mm"])
    for acc in out.values():
        acc["max_err_mm"] = f"{acc['max_err_mm']:.2g}"
    return list(out.values())


def markdown(result, cfg, runtime_s):
    lines = [
        "# Where the root finders fail: the stress set",
        "",
        f"`experiments/solver_stress.py` on `configs/stress/solver_stress.yaml` "
        f"({result['rays_local']} local rays in {len(cfg['families'])} families; whole lenses "
        f"{', '.join(cfg['lenses'])} at {cfg['whole_lens']['fields_deg']} deg, "
        f"{cfg['whole_lens']['grid']}^2 rays per field, fill {cfg['whole_lens']['fill']}). "
        f"Runtime {runtime_s:.0f} s on {platform.processor() or platform.machine()}.",
        "",
        "Counts of rays (see the script's docstring): nan = non-finite values; diverged = "
        f"hit beyond {cfg['diverged_mm']:g} mm or 10 x the semi-diameter; wrong_root = "
        f"status OK but > {cfg['wrong_root_mm']:g} mm from the reference first hit (or no "
        "reference hit in the aperture); outside_tol = OK, error above 1e-9 mm (float64) / "
        "1e-6 mm + 1 ulp (float32) but not wrong; not_bracketed = status 4; not_converged "
        "= status 5; lost = other non-OK status where the reference hits; grad_nan = rays "
        "with a non-finite derivative of t. max_err_mm over OK rays with a reference hit.",
        "",
        "## Local frame (asphere_hit), all families",
        "",
    ]
    cols = list(COUNTS) + ["max_err_mm"]
    summ = _summed(result["rows"], ["method", "iterations", "dtype"])
    lines += _table(summ, ["method", "iterations", "dtype"], cols)
    lines += ["", "## Per family, default iteration counts and Newton from the vertex", ""]
    pick = [r for r in result["rows"]
            if (r["method"] == "false_position" and (r["iterations"], r["dtype"]) in
                ((2, "float32"), (4, "float64")))
            or (r["method"] == "newton_vertex" and r["iterations"] in (4, 8))]  # fmt: skip
    lines += _table(pick, ["method", "iterations", "dtype", "family", "rays"], cols)
    lines += ["", "## Whole lenses (jaxbokeh.trace), image positions against the reference", ""]
    lcols = [c for c in COUNTS] + ["ok", "ref_valid", "max_err_mm"]
    lrows = [r | {"max_err_mm": f"{r['max_err_mm']:.2g}"} for r in result["lens_rows"]]
    lines += _table(lrows, ["method", "iterations", "dtype", "lens", "rays"], lcols)
    lines += ["", "grad_nan for whole lenses: non-finite entries of the loss gradient.", ""]
    return "\n".join(lines) + "\n"


def main(argv=None):
    import jax

    jax.config.update("jax_enable_x64", True)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(DEFAULT_CONFIG))
    ap.add_argument("--quick", action="store_true", help="iterations [2, 4] only, no output")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    if args.quick:
        cfg["methods"]["iterations"] = [2, 4]
    t0 = time.perf_counter()
    result = study(cfg)
    runtime = time.perf_counter() - t0
    result["runtime_s"] = runtime
    print(f"total {runtime:.0f} s")
    if args.quick:
        return
    (ROOT / cfg["out_json"]).write_text(json.dumps(result, indent=1))
    (ROOT / cfg["out_md"]).write_text(markdown(result, cfg, runtime))


if __name__ == "__main__":
    main()
