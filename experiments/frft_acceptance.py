"""Acceptance check of `jaxbokeh.frft` / `frft2` on closed forms not used by the tests.

The tests (`tests/test_frft.py`) use three fixed generalized Gaussians, Hermite-Gauss
n <= 40 one at a time and a soft disc. Here every case is drawn fresh from a seeded
generator, so the check is held out from what the implementation was tuned on:

* `gauss`: 16 generalized Gaussians exp(-pi c (x - x0)^2 + 2 pi i nu0 x), c = c_r + i c_i
  with c_r in [0.35, 2.5] (log-uniform), c_i in [-0.8, 0.8], x0, nu0 in [-1.2, 1.2];
* `gauss_sum`: 4 superpositions of 3 such Gaussians with random complex weights
  (linearity, the closed form being the weighted sum);
* `hg_mix`: 4 random complex combinations of 6 Hermite-Gauss functions of orders drawn in
  [0, 0.3 N] (F^a psi_n = exp(-i n a pi / 2) psi_n, Namias 1980);
* `gauss_2d`: `frft2` of a product of two generalized Gaussians, at (a, a) and (a, 0.37).

For each N, dtype and order the worst relative L2 error over the cases is compared with
the issue's goals (<= 1e-5 complex64, <= 1e-10 complex128). Also: order 1 against the
centred unitary DFT, frft2 against frft along both axes, and d/da of a real loss against a
central difference (complex128, step 1e-5) and the closed form's d/da at every order.

    python experiments/frft_acceptance.py [configs/experiments/frft_acceptance.yaml]

Writes `frft_acceptance.json` and `frft_acceptance.md` into `out_dir` (or --out DIR); exit
status 1 when a goal fails.
Takes about a minute on the 2-core CPU.
"""

from __future__ import annotations

import sys

import common
import numpy as np

DEFAULTS = dict(sizes=[256, 1024], alphas=[0.1, 0.15, 0.2, 0.5, 1.3, -0.15], seed=2026,
                x64=True)  # fmt: skip
GOALS = {"complex64": 1e-5, "complex128": 1e-10}


def _rel(a, b) -> float:
    a, b = np.asarray(a, np.complex128), np.asarray(b, np.complex128)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _gauss_params(rng, count):
    c = np.exp(rng.uniform(np.log(0.35), np.log(2.5), count)) + 1j * rng.uniform(-0.8, 0.8, count)
    x0, nu0 = rng.uniform(-1.2, 1.2, count), rng.uniform(-1.2, 1.2, count)
    return [(complex(c[i]), float(x0[i]), float(nu0[i])) for i in range(count)]


def draw_cases(n: int, seed: int) -> dict:
    """The random closed-form families for grid size n (all parameters as plain Python)."""
    rng = np.random.default_rng([seed, n])
    gauss = _gauss_params(rng, 16)
    sums = []
    for _ in range(4):
        w = rng.normal(size=3) + 1j * rng.normal(size=3)
        sums.append(list(zip([complex(v) for v in w], _gauss_params(rng, 3), strict=True)))
    mixes = []
    for _ in range(4):
        orders = sorted(int(k) for k in rng.choice(int(0.3 * n) + 1, 6, replace=False))
        w = rng.normal(size=6) + 1j * rng.normal(size=6)
        mixes.append(list(zip(orders, [complex(v) for v in w], strict=True)))
    two_d = [tuple(_gauss_params(rng, 2)) for _ in range(3)]
    return dict(gauss=gauss, gauss_sum=sums, hg_mix=mixes, gauss_2d=two_d)


def _signals(cases, n, alpha):
    """(family, input, exact F^alpha) in complex128, 1-D cases stacked per family."""
    import jax.numpy as jnp

    from jaxbokeh.fourier import centred_grid, closed_forms as cf

    x = centred_grid(n, jnp.float64)
    out = {}
    out["gauss"] = (
        jnp.stack([cf.gaussian(x, *g) for g in cases["gauss"]]),
        jnp.stack([cf.gaussian_frft(x, alpha, *g) for g in cases["gauss"]]),
    )
    out["gauss_sum"] = (
        jnp.stack([sum(w * cf.gaussian(x, *g) for w, g in s) for s in cases["gauss_sum"]]),
        jnp.stack([sum(w * cf.gaussian_frft(x, alpha, *g) for w, g in s)
                   for s in cases["gauss_sum"]]),
    )  # fmt: skip
    hg = {k: cf.hermite_gauss(k, x) for m in cases["hg_mix"] for k, _ in m}
    out["hg_mix"] = (
        jnp.stack([sum(w * hg[k] for k, w in m) for m in cases["hg_mix"]]),
        jnp.stack([sum(w * hg[k] * np.exp(-0.5j * np.pi * k * alpha) for k, w in m)
                   for m in cases["hg_mix"]]),
    )  # fmt: skip
    return x, out


def check(sizes, alphas, seed) -> tuple[list[dict], list[dict]]:
    import jax
    import jax.numpy as jnp

    from jaxbokeh.fourier import centred_dft, closed_forms as cf, frft, frft2

    rows, extras = [], []
    for n in sizes:
        cases = draw_cases(n, seed)
        for alpha in alphas:
            x, fams = _signals(cases, n, alpha)
            for cdt, goal in GOALS.items():
                errs = {}
                for fam, (inp, exact) in fams.items():
                    got = frft(inp.astype(cdt), alpha)
                    errs[fam] = max(_rel(g, e) for g, e in zip(got, exact, strict=True))
                e2 = []
                for gy, gx in cases["gauss_2d"]:
                    inp = cf.gaussian(x, *gy)[:, None] * cf.gaussian(x, *gx)[None, :]
                    for ay, ax in ((alpha, alpha), (alpha, 0.37)):
                        exact = (cf.gaussian_frft(x, ay, *gy)[:, None]
                                 * cf.gaussian_frft(x, ax, *gx)[None, :])  # fmt: skip
                        e2.append(_rel(frft2(inp.astype(cdt), jnp.array([ay, ax])), exact))
                errs["gauss_2d"] = max(e2)
                worst = max(errs, key=errs.get)
                rows.append(dict(n=n, dtype=cdt, alpha=alpha, errors=errs, worst_family=worst,
                                 worst=errs[worst], goal=goal, ok=errs[worst] <= goal))  # fmt: skip
                print(f"N={n:5d} {cdt:10s} a={alpha:+.2f}  worst {errs[worst]:.2e} ({worst})"
                      f"  goal {goal:.0e}  {'ok' if errs[worst] <= goal else 'FAIL'}")  # fmt: skip
        # identities and derivatives (random complex input)
        key = jax.random.split(jax.random.key(seed + n), 2)
        z = jax.lax.complex(jax.random.normal(key[0], (n,)), jax.random.normal(key[1], (n,)))
        zz = jax.lax.complex(jax.random.normal(key[1], (8, n)), jax.random.normal(key[0], (8, n)))
        for cdt, goal in GOALS.items():
            e1 = _rel(frft(z.astype(cdt), 1.0), centred_dft(z.astype(cdt)))
            sep = frft(frft(zz.astype(cdt), 0.15, axis=-1), 0.15, axis=-2)
            e_sep = _rel(frft2(zz.astype(cdt), 0.15), sep)
            extras.append(dict(n=n, dtype=cdt, check="order 1 vs centred unitary DFT",
                               value=e1, ok=e1 <= goal))  # fmt: skip
            extras.append(dict(n=n, dtype=cdt, check="frft2 vs frft along both axes",
                               value=e_sep, ok=e_sep <= goal))  # fmt: skip
        # d/da of a real loss of a band-limited input (a Gaussian superposition; random
        # noise fills the whole time-frequency square, where no discretization is exact)
        w = jnp.asarray(np.random.default_rng(seed).uniform(0.5, 1.5, n))
        mix = cases["gauss_sum"][0]
        g0 = sum(wt * cf.gaussian(x, *g) for wt, g in mix)

        def loss(a, w=w, g0=g0):
            return jnp.sum(w * jnp.abs(frft(g0, a)) ** 2)

        def loss_exact(a, w=w, x=x, mix=mix):
            exact = sum(wt * cf.gaussian_frft(x, a, *g) for wt, g in mix)
            return jnp.sum(w * jnp.abs(exact) ** 2)

        for alpha in alphas:
            h = 1e-5
            fd = float(loss(alpha + h) - loss(alpha - h)) / (2 * h)
            ad = float(jax.grad(loss)(jnp.float64(alpha)))
            ref = float(jax.grad(loss_exact)(jnp.float64(alpha)))
            scale = abs(ref) + 1e-6 * float(loss(alpha))  # d/da can pass through 0
            err = max(abs(ad - fd), abs(ad - ref)) / scale
            extras.append(dict(n=n, dtype="complex128",
                               check=f"d/da vs central difference and closed form, a={alpha}",
                               value=err, ok=err <= 1e-6))  # fmt: skip
        for e in extras[-(4 + len(alphas)) :]:
            print(f"N={n:5d} {e['dtype']:10s} {e['check']:40s} {e['value']:.2e}"
                  f"  {'ok' if e['ok'] else 'FAIL'}")  # fmt: skip
        jax.clear_caches()
    return rows, extras


def write(rows, extras, meta, run):
    run.write_json("frft_acceptance.json", dict(meta=meta, rows=rows, extras=extras))
    fams = list(rows[0]["errors"])
    lines = [
        "# jaxbokeh FrFT acceptance on held-out closed forms (experiments/frft_acceptance.py)",
        "",
        f"{meta['date_utc']}; jax {meta['jax']} on {meta['devices'][0]}; seed {meta['seed']}; "
        f"commit {meta['git_commit']}. Worst "
        "relative L2 error over the random cases of each family (method `chirp`, the "
        "default); goals 1e-5 (complex64), 1e-10 (complex128).",
        "",
        "| N | dtype | alpha | " + " | ".join(fams) + " | goal | ok |",
        "|---:|---|---:|" + "---:|" * len(fams) + "---:|---|",
    ]
    for r in rows:
        lines.append(f"| {r['n']} | {r['dtype']} | {r['alpha']:+.2f} | "
                     + " | ".join(f"{r['errors'][f]:.2e}" for f in fams)
                     + f" | {r['goal']:.0e} | {'yes' if r['ok'] else '**no**'} |")  # fmt: skip
    lines += ["", "| N | dtype | check | value | ok |", "|---:|---|---|---:|---|"]
    for e in extras:
        lines.append(f"| {e['n']} | {e['dtype']} | {e['check']} | {e['value']:.2e} | "
                     f"{'yes' if e['ok'] else '**no**'} |")  # fmt: skip
    return run.write_markdown("frft_acceptance.md", lines)


def main(argv=None) -> int:
    run = common.start("frft_acceptance", DEFAULTS, argv, __doc__)
    cfg = run.config
    rows, extras = check(cfg["sizes"], cfg["alphas"], cfg["seed"])
    meta = run.metadata(seed=cfg["seed"], sizes=cfg["sizes"], alphas=cfg["alphas"])
    md = write(rows, extras, meta, run)
    failed = [r for r in rows if not r["ok"]] + [e for e in extras if not e["ok"]]
    common.log(f"{len(rows) + len(extras) - len(failed)} of {len(rows) + len(extras)} checks "
               f"pass; wrote {md}")  # fmt: skip
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
