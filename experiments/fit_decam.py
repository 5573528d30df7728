"""Real photographs: DECam "donuts", a telescope defocused star (not a camera lens), fitted
with the differentiable render (issue 16, section 4).

The scene is no more than the donuts need (configs/bokeh/decam_donut*.yaml): an ideal f/2.9
focusing element, the annular pupil with four spider vanes, the defocus, the grinder's rings
on the focusing surface, then the observation model (seeing blur, exposure, background,
shift). For each large stamp of exposure 236392 it fits the config with rings and the one
without (`*_norings.yaml`) and reports chi2/dof and SSIM of both, the likelihood-ratio
statistic 2 ln L_rings / L_none = chi2_none - chi2_rings (the Gaussian likelihood of the
weighted residual: chi2 = 2 x the final loss) and the BIC difference (k ln n + chi2), the ring
radii in normalised pupil coordinates (zonal rings `grinder.zone_radii[k]`, where the config
frees them) and whether the two stamps agree within their errors; then fits the 64 x 64 stamps
for obstruction, defocus and seeing and says what their scale cannot resolve.

    python experiments/fit_decam.py [configs/experiments/fit_decam.yaml] [--out DIR]

Writes STEM.json (`stem`, default fit_decam; every fit: values, standard errors, chi2/dof,
SSIM, steps, seconds, the comparisons), STEM.md (the tables) and STEM.png (per large stamp: target |
model | residual | radial profiles; a row of 64 px stamps) into `out_dir`.
"""

from __future__ import annotations

import math
import pathlib
import re

import common

DEFAULTS = dict(
    large=common.REQUIRED,  # [{name, rings: fit config, no_rings: fit config}, ...]
    small_config="configs/fit/decam_64px.yaml",
    small_stamps=[],
    max_steps=None,  # solver steps per stage for every fit (null: each config's)
    agree_sigma=2.0,  # ring radii agree when |r1 - r2| <= this x the combined stderr
    stem="fit_decam",  # output names: STEM.json, STEM.md, STEM.png
    baseline=None,  # an earlier STEM.json whose no-rings fits serve where no_rings is omitted
)
ZONE = re.compile(r"^grinder\.zone_radii\[(\d+)\]$")
LABEL = "telescope defocused star"


def _path(p) -> pathlib.Path:
    p = pathlib.Path(p)
    return p if p.is_absolute() else common.ROOT / p


def fit_one(config_path, target=None, max_steps=None) -> dict:
    """Read a fit config (public `jaxbokeh.io`), fit it (`jaxbokeh.fitting.fit`) and return
    the numbers and images of the result."""
    import time

    import numpy as np

    import jaxbokeh.io as jio
    from jaxbokeh.fitting import fit

    cfg = jio.load_fit_config(_path(config_path), target=target, max_steps=max_steps)
    scene = jio.load_fit_scene(cfg)
    t = cfg.target
    t0 = time.perf_counter()

    def progress(info):  # one line per step: the fits take minutes each on 2 CPU cores
        common.log(f"  step {info.get('step')}: loss {float(info.get('loss', math.nan)):.6g}, "
                   f"{time.perf_counter() - t0:.0f} s")  # fmt: skip

    res = fit(scene, t.pixels, cfg.spec, mask=t.mask, target_pitch_mm=t.pitch_mm,
              target_centre_px=t.centre_px, progress=progress)  # fmt: skip
    seconds = time.perf_counter() - t0
    mask = np.asarray(res.mask, bool)
    n = int(mask.sum())
    k = len(res.names)
    chi2 = float(np.sum(np.asarray(res.residual, np.float64)[mask] ** 2))
    meta = {key.upper(): v for key, v in t.metadata.items()}
    return dict(
        config=str(pathlib.Path(config_path)), target=t.file.name,
        extname=str(meta.get("EXTNAME", "")), defocus_sign=cfg.defocus_sign,
        values={name: float(v) for name, v in res.values.items()},
        stderr={name: float(res.stderr.get(name, math.inf)) for name in res.names},
        names=list(res.names), converged=bool(res.converged), reason=str(res.reason),
        steps=int(res.steps), chi2=chi2, pixels=n, free=k, chi2_dof=float(res.chi2_dof),
        ssim=float(res.ssim), bic=chi2 + k * math.log(max(n, 1)), seconds=seconds,
        rank=int(res.rank), degenerate=[list(map(str, d[1])) for d in res.degenerate],
        _target=_target_on_grid(t.pixels, res.model),
        _model=np.asarray(res.model), _residual=np.asarray(res.residual), _mask=mask,
        _scene=res.scene,
    )  # fmt: skip


def _target_on_grid(pixels, model):
    """The target binned to the model's grid (the last stage's bin)."""
    import numpy as np

    from jaxbokeh.fitting import bin_image

    b = pixels.shape[0] // np.asarray(model).shape[0]
    return np.asarray(bin_image(np.asarray(pixels, np.float64), max(b, 1)))


def pupil_scale(scene) -> float:
    """Normalised pupil radius per unit of a grinder radius: the grinder's radii are
    fractions of the ground surface's clear radius, the pupil is the aperture's radius."""
    import numpy as np

    surface = scene.grinder.surfaces[0]
    return float(np.asarray(scene.lens.semi_diameter[surface])) / float(
        np.asarray(scene.aperture.radius))  # fmt: skip


def ring_radii(fit: dict) -> list[dict]:
    """The fitted zonal ring radii in normalised pupil coordinates, with stderr."""
    scene = fit["_scene"]
    if scene.grinder is None:
        return []
    s = pupil_scale(scene)
    out = []
    for name in fit["names"]:
        m = ZONE.match(name)
        if m:
            out.append(dict(ring=int(m.group(1)), radius=fit["values"][name] * s,
                            stderr=fit["stderr"][name] * s))  # fmt: skip
    return sorted(out, key=lambda r: r["ring"])


def compare(rings: dict, none: dict) -> dict:
    """Likelihood ratio and BIC of the fit with rings against the one without."""
    return dict(
        lr_statistic=none["chi2"] - rings["chi2"],
        extra_parameters=rings["free"] - none["free"],
        delta_bic=rings["bic"] - none["bic"],  # < 0: the rings earn their parameters
        chi2_dof=(rings["chi2_dof"], none["chi2_dof"]),
        ssim=(rings["ssim"], none["ssim"]),
    )


def agreement(a: list[dict], b: list[dict], sigmas: float) -> list[dict]:
    out = []
    for ra, rb in zip(a, b, strict=False):
        err = math.hypot(ra["stderr"], rb["stderr"])
        z = abs(ra["radius"] - rb["radius"]) / err if err > 0 else math.inf
        out.append(dict(ring=ra["ring"], a=ra["radius"], b=rb["radius"], z=z,
                        agree=bool(z <= sigmas)))  # fmt: skip
    return out


def resolution_note(fit: dict) -> dict:
    """What a 64 px stamp resolves: the donut's size, the seeing, a vane and a ring in px."""
    scene = fit["_scene"]
    ap = scene.aperture
    defocus = abs(fit["values"].get("focus.defocus_mm", float(scene.focus.defocus_mm)))
    pitch = float(scene.sensor.pitch)
    radius = float(ap.radius)
    donut_px = defocus / 2.9 / pitch  # the donut's diameter, px
    per_mm = donut_px / (2 * radius)  # sensor px per mm of the pupil
    blur = fit["values"].get("blur_px", 0.0)
    return dict(
        donut_diameter_px=donut_px,
        seeing_sigma_px=blur,
        vane_width_px=float(ap.vane_width) * per_mm,
        ring_spacing_px_at_2pct_pupil=0.02 * radius * per_mm,
    )


def _profile(image, mask):
    import numpy as np

    h, w = image.shape
    y, x = np.indices(image.shape)
    wgt = np.clip(np.where(mask, image, 0), 0, None)
    cx, cy = (wgt * x).sum() / wgt.sum(), (wgt * y).sum() / wgt.sum()
    k = np.hypot(x - cx, y - cy).astype(int)
    cnt = np.bincount(k[mask])
    keep = cnt > 0
    return np.nonzero(keep)[0], (np.bincount(k[mask], image[mask]) / np.maximum(cnt, 1))[keep]


def figure(path, large, small) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = max(len(large) + (1 if small else 0), 1)
    fig, axes = plt.subplots(rows, 4, figsize=(16, 4 * rows), squeeze=False)
    for row, (name, pair) in zip(axes, large.items(), strict=False):
        f, g = pair["rings"], pair["none"]
        lo, hi = f["_target"][f["_mask"]].min(), f["_target"][f["_mask"]].max()
        row[0].imshow(f["_target"], cmap="gray", vmin=lo, vmax=hi)
        row[0].set_title(f"{LABEL}: {f['target']}")
        row[1].imshow(f["_model"], cmap="gray", vmin=lo, vmax=hi)
        row[1].set_title(f"model with rings (SSIM {f['ssim']:.3f})")
        row[2].imshow(f["_residual"], cmap="RdBu_r", vmin=-5, vmax=5)
        row[2].set_title(f"residual / sigma (chi2/dof {f['chi2_dof']:.3g})")
        curves = [(f["_target"], "target"), (f["_model"], "model, rings")]
        if g is not None:
            curves.append((g["_model"], "model, no rings"))
        for img, lab in curves:
            r, p = _profile(img, f["_mask"])
            row[3].plot(r, p, label=lab)
        row[3].set_xlabel("radius (px of the fitted grid)")
        row[3].set_title(f"radial profile, {name}")
        row[3].legend()
    if small:  # target and model of the first two 64 px stamps
        row = axes[-1]
        for j, f in enumerate(small[:2]):
            v = f["values"]
            lo, hi = f["_target"].min(), f["_target"].max()
            row[2 * j].imshow(f["_target"], cmap="gray", vmin=lo, vmax=hi)
            row[2 * j].set_title(f"{LABEL}, 64 px, {f['extname']}", fontsize=9)
            row[2 * j + 1].imshow(f["_model"], cmap="gray", vmin=lo, vmax=hi)
            row[2 * j + 1].set_title(
                f"model: eps {v.get('aperture.obstruction', 0):.3f}, dz "
                f"{v.get('focus.defocus_mm', 0):.2f} mm, seeing {v.get('blur_px', 0):.2f} px",
                fontsize=9,
            )
    for ax in axes.flat:
        ax.set_xticks([])
        ax.set_yticks([])
    for row in axes[: len(large)]:
        row[3].set_xticks([0, 25, 50, 75, 100])
    fig.suptitle(f"DECam donuts: {LABEL} (Blanco 4 m), fits with jaxbokeh")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _baseline(path, name):
    """The no-rings fit of stamp `name` from an earlier run's JSON (None if absent)."""
    import json

    if path is None or not _path(path).is_file():
        return None
    large = json.loads(_path(path).read_text()).get("large", {})
    return large.get(name, {}).get("none")


def _public(fit: dict | None) -> dict | None:
    if fit is None:
        return None
    return {k: v for k, v in fit.items() if not k.startswith("_")}


def _markdown(large, comps, radii, agree, small, notes) -> list[str]:
    lines = [f"# DECam donuts: {LABEL} (not a camera lens)", "",
             "Fits of real Blanco/DECam stamps (MIT, aaronroodman/Donut; Roodman et al., "
             "SPIE 9145, 2014) with experiments/fit_decam.py.", "",
             "## Large stamps of exposure 236392: rings against no rings", ""]  # fmt: skip
    rows = []
    for name, c in comps.items():
        rows.append([name, f"{c['chi2_dof'][0]:.4g}", f"{c['chi2_dof'][1]:.4g}",
                     f"{c['ssim'][0]:.4f}", f"{c['ssim'][1]:.4f}", f"{c['lr_statistic']:.4g}",
                     str(c["extra_parameters"]), f"{c['delta_bic']:.4g}"])  # fmt: skip
    lines += common.table(["stamp", "chi2/dof rings", "chi2/dof none", "SSIM rings",
                           "SSIM none", "2 ln LR", "extra k", "dBIC"], rows, right=7)  # fmt: skip
    lines += ["", "dBIC = BIC(rings) - BIC(none): negative means the rings earn their "
              "parameters.", ""]  # fmt: skip
    for name, pair in large.items():
        f = pair["rings"]
        lines += [f"### {name} ({f['target']}): converged {f['converged']} ({f['reason']}), "
                  f"{f['steps']} steps, {f['seconds']:.0f} s", ""]  # fmt: skip
        lines += common.table(["parameter", "value", "stderr"],
                              [[k, f"{f['values'][k]:.6g}", f"{f['stderr'][k]:.3g}"]
                               for k in f["names"]], right=2)  # fmt: skip
        lines.append("")
    lines += ["## Ring radii (normalised pupil coordinates)", ""]
    if any(radii.values()):
        for name, rr in radii.items():
            lines.append(f"- {name}: " + ", ".join(f"{r['radius']:.4f} +- {r['stderr']:.4f}"
                                                  for r in rr))  # fmt: skip
        lines += [""] + [f"- ring {a['ring']}: {a['a']:.4f} vs {a['b']:.4f}, z = {a['z']:.2f}: "
                         f"{'agree' if a['agree'] else 'DISAGREE'}" for a in agree]  # fmt: skip
    else:
        lines.append("The fit configs free no zonal ring radii (`grinder.zone_radii[k]`): the "
                     "ring model is the grinder's seed-drawn rings (amplitude and width only), "
                     "so no ring radius is measured here.")  # fmt: skip
    lines += ["", "## 64 x 64 stamps: obstruction, defocus, seeing", ""]
    lines += common.table(
        ["stamp", "CCD", "obstruction", "defocus mm", "seeing sigma px", "chi2/dof", "SSIM"],
        [[f["target"], f["extname"],
          f"{f['values'].get('aperture.obstruction', math.nan):.4f} +- "
          f"{f['stderr'].get('aperture.obstruction', math.nan):.2g}",
          f"{f['values'].get('focus.defocus_mm', math.nan):.4f} +- "
          f"{f['stderr'].get('focus.defocus_mm', math.nan):.2g}",
          f"{f['values'].get('blur_px', math.nan):.3f} +- "
          f"{f['stderr'].get('blur_px', math.nan):.2g}",
          f"{f['chi2_dof']:.4g}", f"{f['ssim']:.4f}"] for f in small], right=5)  # fmt: skip
    if notes:
        n = notes
        lines += ["", f"At 64 px the donut is {n['donut_diameter_px']:.0f} px across and the "
                  f"seeing sigma {n['seeing_sigma_px']:.2f} px; a 0.7 mm vane is "
                  f"{n['vane_width_px']:.2f} px and a ring spaced 2% of the pupil radius "
                  f"{n['ring_spacing_px_at_2pct_pupil']:.2f} px: the vanes and the zonal "
                  "rings are below the pixel and the seeing, so vane width, vane angle and "
                  "every ring parameter are not determined by these stamps (only the "
                  "obstruction, the defocus and the seeing are fitted)."]  # fmt: skip
    return lines


def _write(run, large, radii, small) -> None:
    """Every output from the fits so far (rewritten after each fit: a run cut short keeps
    what it finished)."""
    cfg = run.config
    comps = {}
    for name, pair in large.items():
        none = pair["none"] or _baseline(cfg["baseline"], name)
        if none is not None:
            comps[name] = compare(pair["rings"], none)
    names = list(radii)
    agree = (agreement(radii[names[0]], radii[names[1]], cfg["agree_sigma"])
             if len(names) >= 2 else [])  # fmt: skip
    notes = resolution_note(small[0]) if small else {}
    stem = cfg["stem"]
    figure(run.path(f"{stem}.png"), large, small)
    run.write_json(f"{stem}.json", dict(
        label=LABEL, metadata=run.metadata(),
        large={k: {"rings": _public(v["rings"]), "none": _public(v["none"])}
               for k, v in large.items()},
        comparison=comps, ring_radii=radii, ring_agreement=agree,
        small=[_public(f) for f in small], resolution_64px=notes,
    ))  # fmt: skip
    run.write_markdown(f"{stem}.md", _markdown(large, comps, radii, agree, small, notes))
    common.log(f"wrote {run.path(stem + '.json')}, .md, .png")


def main(argv=None) -> None:
    run = common.start("fit_decam", DEFAULTS, argv, __doc__)
    cfg = run.config
    run.out_dir.mkdir(parents=True, exist_ok=True)
    large, radii, small = {}, {}, []
    for item in cfg["large"]:
        name = item["name"]
        common.log(f"{name}: with rings")
        large[name] = dict(rings=fit_one(item["rings"], max_steps=cfg["max_steps"]), none=None)
        radii[name] = ring_radii(large[name]["rings"])
        _write(run, large, radii, small)
        if item.get("no_rings"):
            common.log(f"{name}: without rings")
            large[name]["none"] = fit_one(item["no_rings"], max_steps=cfg["max_steps"])
            _write(run, large, radii, small)
    for stamp in cfg["small_stamps"]:
        common.log(f"64 px: {pathlib.Path(stamp).name}")
        small.append(fit_one(cfg["small_config"], target=_path(stamp),
                             max_steps=cfg["max_steps"]))  # fmt: skip
        _write(run, large, radii, small)


if __name__ == "__main__":
    main()
