"""How well a glass known only by n_d and V_d is modelled: the evidence behind
`jaxbokeh.glass.ndvd_index` and its documented error.

Every glass of the six shipped catalogs that states n_d and V_d is modelled from those two
numbers by four candidate models, and each model's largest |n_model - n_catalog| over
400-700 nm (10 nm steps, inside the vendor formula's range) is summarised per glass:

- `cauchy2`: n = A + B / lambda^2 through n_d and n_F - n_C;
- `sellmeier1`: n^2 = 1 + B lambda^2 / (lambda^2 - C) through the same two conditions;
- `cauchy3 (SCHOTT line)`: n = A + B / lambda^2 + C / lambda^4, with the third condition
  P_gF = 0.6438 - 0.001682 V_d (SCHOTT's normal line);
- `cauchy3 (fitted line)`: the same with the normal line fitted here to all the catalogs;
  this is the shipped model, and the script checks that the shipped constants are the fit.

    python experiments/glass_models.py [configs/experiments/glass_models.yaml] [--out DIR]

Writes `glass_models.json`, `glass_models.md` and `glass_models.png` (error
distributions and two example glasses) into `out_dir`.
"""

from __future__ import annotations

import common

DEFAULTS = dict(wavelengths_nm=[400, 700, 10], x64=True)  # first, last, step
SCHOTT_LINE = (0.6438, -0.001682)


def _models(nd, vd, lam_um, line):
    import numpy as np

    from jaxbokeh.glass import C_LINE_NM, D_LINE_NM, F_LINE_NM, G_LINE_NM

    d, f, c, g = (w / 1e3 for w in (D_LINE_NM, F_LINE_NM, C_LINE_NM, G_LINE_NM))
    x = lam_um[None] ** -2
    dfc = (nd - 1) / vd
    out = {}
    b = dfc / (f**-2 - c**-2)
    out["cauchy2"] = nd[:, None] + b[:, None] * (x - d**-2)

    # sellmeier1: solve C by bisection so that n_F - n_C matches (n_d fixes B given C)
    def disp(cc):
        bb = (nd**2 - 1) * (d**2 - cc) / d**2
        n = lambda lam: np.sqrt(1 + bb * lam**2 / (lam**2 - cc))  # noqa: E731
        return n(f) - n(c) - dfc, bb

    lo, hi = np.zeros_like(nd), np.full_like(nd, 0.2)
    for _ in range(80):
        mid = (lo + hi) / 2
        r, _ = disp(mid)
        lo, hi = np.where(r < 0, mid, lo), np.where(r < 0, hi, mid)
    cc = (lo + hi) / 2
    _, bb = disp(cc)
    out["sellmeier1"] = np.sqrt(1 + bb[:, None] * lam_um**2 / (lam_um**2 - cc[:, None]))
    for name, (a0, a1) in (("cauchy3 (SCHOTT line)", SCHOTT_LINE), ("cauchy3 (fitted line)", line)):
        m = np.array(
            [
                [1, d**-2, d**-4],
                [0, f**-2 - c**-2, f**-4 - c**-4],
                [0, g**-2 - f**-2, g**-4 - f**-4],
            ]
        )
        rhs = np.stack([nd, dfc, (a0 + a1 * vd) * dfc])
        sol = np.linalg.solve(m, rhs)
        out[name] = sol[0][:, None] + sol[1][:, None] * x + sol[2][:, None] * x * x
    return out


def study(waves):
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.glass import (
        C_LINE_NM,
        F_LINE_NM,
        G_LINE_NM,
        NORMAL_LINE,
        coefficient_index,
        ndvd_index,
    )  # fmt: skip
    from jaxbokeh.io import catalog_glasses

    glasses = catalog_glasses()
    glasses = [g for g in glasses if g.nd is not None and g.vd is not None]
    co = jnp.asarray([g.coefficients for g in glasses])
    lam = np.asarray(waves, float)
    truth = np.asarray(coefficient_index(co[:, None, :], jnp.asarray(lam)))
    nd = np.array([g.nd for g in glasses])
    vd = np.array([g.vd for g in glasses])
    ng, nf, nc = (np.asarray(coefficient_index(co, w)) for w in (G_LINE_NM, F_LINE_NM, C_LINE_NM))
    pgf = (ng - nf) / (nf - nc)
    a1, a0 = np.polyfit(vd, pgf, 1)
    line = (round(float(a0), 5), round(float(a1), 6))
    rng = np.array([g.wavelength_range_nm for g in glasses])
    inside = (lam >= rng[:, :1]) & (lam <= rng[:, 1:])
    models = _models(nd, vd, lam / 1e3, line)
    shipped = np.asarray(ndvd_index(jnp.asarray(nd)[:, None], jnp.asarray(vd)[:, None], lam))
    np.testing.assert_allclose(shipped, models["cauchy3 (fitted line)"], atol=2e-6)
    rows = []
    worst_by = {}
    for name, m in models.items():
        worst = np.where(inside, np.abs(m - truth), 0).max(axis=1)
        worst_by[name] = worst
        i = int(np.argmax(worst))
        rows.append({
            "model": name, "glasses": len(glasses),
            "median": float(np.median(worst)), "p90": float(np.percentile(worst, 90)),
            "p99": float(np.percentile(worst, 99)), "max": float(worst.max()),
            "worst_glass": f"{glasses[i].vendor}:{glasses[i].name}",
        })  # fmt: skip
    result = {
        "wavelengths_nm": list(waves),
        "fitted_normal_line": {"a0": line[0], "a1": line[1],
                               "rms_scatter": float(np.std(pgf - (a0 + a1 * vd)))},
        "shipped_normal_line": list(NORMAL_LINE),
        "shipped_matches_fit": bool(np.allclose(NORMAL_LINE, line, atol=2e-5)),
        "rows": rows,
    }  # fmt: skip
    return result, glasses, truth, models, worst_by, lam


def _plot(path, glasses, truth, models, worst_by, lam):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    bins = np.logspace(-6, -1.5, 50)
    for name, w in worst_by.items():
        a.hist(w, bins=bins, histtype="step", lw=1.5, label=f"{name} (median {np.median(w):.1e})")
    a.set_xscale("log")
    a.set_xlabel("largest |n_model - n_catalog| over 400-700 nm")
    a.set_ylabel("glasses")
    a.set_title(f"n_d/V_d models vs {len(glasses)} catalog glasses")
    a.legend(fontsize=8)
    names = ["SCHOTT:N-BK7", "OHARA:S-LAH66", "SCHOTT:N-SF66", "OHARA:S-FPL51"]
    key = [f"{g.vendor}:{g.name}" for g in glasses]
    for nm, col in zip(names, ["C0", "C1", "C2", "C3"], strict=True):
        if nm not in key:
            continue
        i = key.index(nm)
        for mname, ls in (("cauchy2", ":"), ("cauchy3 (fitted line)", "--")):
            b.plot(lam, 1e4 * (models[mname][i] - truth[i]), ls, color=col,
                   label=f"{nm} {mname}")  # fmt: skip
    b.axhline(0, color="k", lw=0.5)
    b.set_xlabel("wavelength (nm)")
    b.set_ylabel("(n_model - n_catalog) x 1e4")
    b.set_title("model error for four glasses (exact at 587.56 nm)")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    run = common.start("glass_models", DEFAULTS, argv, __doc__)
    first, last, step = run.config["wavelengths_nm"]
    result, glasses, truth, models, worst_by, lam = study(range(first, last + 1, step))
    result["meta"] = run.metadata(config=run.config)
    run.write_json("glass_models.json", result)
    fl = result["fitted_normal_line"]
    lines = [
        "# n_d/V_d dispersion models vs catalog glasses",
        "",
        f"{len(glasses)} glasses (SCHOTT, OHARA, HOYA, HIKARI, CDGM, SUMITA) modelled from their "
        "stated n_d, V_d; per glass the largest |error| over 400-700 nm. Normal line fitted: "
        f"P_gF = {fl['a0']} {fl['a1']:+} V_d (rms scatter {fl['rms_scatter']:.4f}).",
        "",
        "| model | median | p90 | p99 | max | worst glass |",
        "|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['model']} | {r['median']:.2e} | {r['p90']:.2e} | {r['p99']:.2e} | "
            f"{r['max']:.2e} | {r['worst_glass']} |"
        )
    run.write_markdown("glass_models.md", lines)
    common.log("\n".join(lines))
    _plot(run.path("glass_models.png"), glasses, truth, models, worst_by, lam)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
