"""The root finders' stress set: the numerics of `experiments/solver_stress.py`.

A stress set (`configs/stress/stress_set.yaml`) has ray families in the local frame of
steep surfaces of two phone lenses and of synthetic surfaces: grazing incidence (80-89.5
deg), at and just beyond the rim, large field, near the conic's domain edge, misses,
meridional rays crossing a wavy surface several times, and float32 round-off near the
vertex (tiny r, tiny angles, far origins). The true first hit of every ray comes from the
float64 reference `jaxbokeh.solvers.reference.first_hit` (dense sampling, bisection,
Newton polish), on the ray as rounded to the dtype under test.

`run_local` runs one solver through `jaxbokeh.trace.asphere_hit` (a hit beyond the
semi-diameter is vignetted as in `trace`), `run_lens` through whole-lens `jaxbokeh.trace`;
`classify` / `classify_lens` count per ray (`COUNTS`):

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
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from jaxbokeh.solvers.reference import (
    HIT,
    OUTSIDE,
    crossings,
    first_hit,
    sag_slope_reference,
)

__all__ = [
    "COUNTS",
    "STRESS_SET_KEYS",
    "classify",
    "classify_lens",
    "family_rays",
    "lens_rays",
    "reference_trace",
    "references",
    "run_lens",
    "run_local",
    "solver_of",
    "stress_set",
    "stress_surfaces",
    "tolerance",
]

# the blocks of a stress set (configs/stress/stress_set.yaml)
STRESS_SET_KEYS = (
    "lenses", "seed", "surfaces", "families", "whole_lens", "wrong_root_mm", "diverged_mm",
)  # fmt: skip
COUNTS = (
    "nan", "diverged", "wrong_root", "outside_tol", "not_bracketed", "not_converged",
    "ambiguous", "lost", "grad_nan",
)  # fmt: skip


def stress_surfaces(spec: Mapping, prescriptions: Mapping) -> dict:
    """name -> dict(c, k, powers, sd) in float64, from a stress set's `surfaces` block:
    a surface of one of `prescriptions` (file stem -> `Prescription`) by index, or given
    inline (c in 1/mm, k, aspheric {power: coefficient}, semi_diameter)."""
    out = {}
    for name, s in spec["surfaces"].items():
        if "lens" in s:
            x = prescriptions[s["lens"]].surfaces[s["surface"]]
            out[name] = dict(c=x.curvature, k=x.conic, powers=dict(x.aspheric), sd=x.semi_diameter)
        else:
            powers = {int(p): float(a) for p, a in s.get("aspheric", {}).items()}
            out[name] = dict(c=float(s["c"]), k=float(s["k"]), powers=powers, sd=s["semi_diameter"])
    return out


def _sag(surf, r):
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


def stress_set(spec: Mapping, surfaces: Mapping) -> list[dict]:
    """The stress set's rays: a list of dict(family, surface, o, d) (float64, local frames),
    from its `seed` and `families` blocks and `stress_surfaces`."""
    rng = np.random.default_rng(spec["seed"])
    cases = []
    for kind, fam in spec["families"].items():
        for name in fam["surfaces"]:
            o, d = family_rays(kind, fam, surfaces[name], rng)
            cases.append(dict(family=kind, surface=name, o=o, d=d))
    return cases


# ------------------------------------------------------------------ running a method


def solver_of(name, k, plane=False):
    import jaxbokeh as jb

    return jb.make_solver(name, k), ("plane" if plane else "sphere")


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

    from jaxbokeh.lens import SurfaceParams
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
        surf = SurfaceParams(
            curvature=c, conic=k, even=even, odd=odd, semi_diameter=sd, proxy_curvature=pc,
            proxy_lo=plo, proxy_hi=phi, proxy_bend=pb, aspheric=jnp.asarray(True),
            iterations=jnp.asarray(0, jnp.int32), tolerance=jnp.zeros_like(c),
        )  # fmt: skip
        t, g, code = asphere_hit((o[0], o[1], o[2] + oz), (d[0], d[1], d[2]), surf, solver, tol)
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
