"""Onion-ring bokeh: the four shipped lenses with the virtual grinder on their aspheres,
each next to the plain texture and with the radial profile of their ratio.

Renders the scene of `configs/bokeh/<lens>_on_axis_grinder.yaml` and the same scene without
its grinder (`dataclasses.replace(scene, grinder=None)`: same lens, focus, light, aperture,
sensor and entrance window) at `rays`^2 rays (null: as configured, 1024).

    python experiments/grinder_bokeh.py [configs/experiments/grinder_bokeh.yaml] [--out DIR]

Writes `grinder_bokeh_<lens>.png` per lens (plain, ground, ratio image, radial profile of
the ratio), `grinder_bokeh_overview.png` (plain and ground rows x 4 lenses) and
`grinder_bokeh.json` (per lens: ground surfaces, L1 change |ground - plain| / plain flux,
both fluxes, ratio profile modulation, seconds per render, sensor) into `out_dir`.
"""

from __future__ import annotations

import dataclasses
import pathlib

import common

DEFAULTS = dict(lenses=["sony_fe55", "canon_rf50", "pentax_dfa50", "canon_rf24"], rays=None)


def _pretty_name(path: pathlib.Path, fallback: str) -> str:
    """The lens name from the config's first non-grinder comment line."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#") and "grinder" not in line and ":" in line:
            return line.lstrip("# ").split(":")[0].strip()
    return fallback


def radial_profile(image, sensor, mask):
    """Azimuthal mean of `image` over `mask` in 1-pixel radial bins about the sensor
    centre: (bin centre radius in mm, mean) for the bins that hold masked pixels."""
    import numpy as np

    h, w = image.shape
    yy, xx = np.indices((h, w)) + 0.5
    pitch = float(sensor.pitch)
    rr = np.hypot(xx - w / 2 - float(sensor.centre[0]) / pitch,
                  yy - h / 2 - float(sensor.centre[1]) / pitch)  # fmt: skip
    k = np.floor(rr).astype(int)
    num = np.bincount(k[mask], image[mask], minlength=k.max() + 1)
    cnt = np.bincount(k[mask], minlength=k.max() + 1)
    keep = cnt > 0
    return (np.arange(cnt.size) + 0.5)[keep] * pitch, num[keep] / cnt[keep]


def render_lens(key: str, rays: int | None):
    import numpy as np

    import jaxbokeh as jb

    path = common.BOKEH_DIR / f"{key}_on_axis_grinder.yaml"
    scene = jb.load_scene(path, rays=rays)
    ground, _, t_ground = common.render(scene)
    plain, _, t_plain = common.render(dataclasses.replace(scene, grinder=None))
    inside = plain > 0.5 * np.median(plain[plain > 0])
    ratio = np.where(inside, ground / np.where(inside, plain, 1.0), np.nan)
    r_mm, prof = radial_profile(np.nan_to_num(ratio, nan=0.0), scene.sensor, inside)
    grinder = dict(scene.to_config()["grinder"], surfaces=list(scene.grinder.surfaces))
    row = dict(
        lens=key,
        name=_pretty_name(path, key),
        config=str(path.relative_to(common.ROOT)),
        rays=scene.rays,
        grinder=grinder,
        flux_plain=float(plain.sum()),
        flux_ground=float(ground.sum()),
        l1_change=float(np.abs(ground - plain).sum() / plain.sum()),
        ratio_pixel_std=float(np.nanstd(ratio)),
        ratio_profile_std=float(np.std(prof)),
        ratio_profile_range=[float(prof.min()), float(prof.max())],
        seconds_ground=round(t_ground, 2),
        seconds_plain=round(t_plain, 2),
        sensor_pixels=list(scene.sensor.shape),
        sensor_pitch_mm=float(scene.sensor.pitch),
    )
    return dict(scene=scene, plain=plain, ground=ground, ratio=ratio, profile=(r_mm, prof),
                row=row)  # fmt: skip


def _show(ax, image, sensor, title, scale=None, cmap="gray", vmin=0.0, vmax=1.0):
    import numpy as np

    if scale is None:
        scale = float(np.percentile(image, 99.9)) or float(image.max()) or 1.0
    ax.imshow(image / scale, cmap=cmap, vmin=vmin, vmax=vmax, extent=sensor.extent(),
              origin="upper", interpolation="antialiased")  # fmt: skip
    ax.set_xlabel("x (mm)", fontsize=8)
    ax.set_ylabel("y (mm)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def lens_png(res, path):
    import numpy as np
    from matplotlib.figure import Figure

    scene, row = res["scene"], res["row"]
    fig = Figure(figsize=(17, 4.4))
    axes = fig.subplots(1, 4, gridspec_kw=dict(width_ratios=[1, 1, 1, 1.3]))
    scale = float(np.percentile(res["plain"], 99.9))  # one exposure for both textures
    _show(axes[0], res["plain"], scene.sensor, "plain", scale)
    _show(axes[1], res["ground"], scene.sensor,
          f"ground (surfaces {row['grinder']['surfaces']}), L1 change "
          f"{row['l1_change']:.1%}", scale)  # fmt: skip
    dev = max(float(np.nanpercentile(np.abs(res["ratio"] - 1), 99.5)), 1e-6)
    _show(axes[2], np.nan_to_num(res["ratio"], nan=1.0) - 1, scene.sensor,
          "ground / plain - 1", 1.0, "RdBu_r", -dev, dev)  # fmt: skip
    r_mm, prof = res["profile"]
    axes[3].plot(r_mm, prof, lw=1)
    axes[3].axhline(1.0, color="0.6", lw=0.6)
    axes[3].set_xlabel("radius on the sensor (mm)", fontsize=8)
    axes[3].set_ylabel("azimuthal mean of ground / plain", fontsize=8)
    axes[3].set_title("radial profile of the ratio", fontsize=9)
    axes[3].tick_params(labelsize=7)
    fig.suptitle(f"{row['name']}: onion-ring bokeh, point light at infinity on axis, "
                 f"{row['rays']}$^2$ rays", fontsize=11)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def overview_png(results, path):
    import numpy as np
    from matplotlib.figure import Figure

    n = len(results)
    fig = Figure(figsize=(4 * n, 8.4))
    for j, res in enumerate(results):
        scale = float(np.percentile(res["plain"], 99.9))
        name = res["row"]["name"].split(" (")[0]
        for i, kind in enumerate(("plain", "ground")):
            ax = fig.add_subplot(2, n, i * n + j + 1)
            _show(ax, res[kind], res["scene"].sensor, f"{name}\n{kind}", scale)
    fig.suptitle("Onion-ring bokeh (top: plain, bottom: virtual grinder on the aspheres; "
                 "same exposure per lens)")  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    run = common.start("grinder_bokeh", DEFAULTS, argv, __doc__)
    cfg = run.config
    run.out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    for key in cfg["lenses"]:
        res = render_lens(key, cfg["rays"])
        row = res["row"]
        common.log(f"{key}: L1 {row['l1_change']:.4f}, flux {row['flux_plain']:.4g} -> "
                   f"{row['flux_ground']:.4g}, {row['seconds_ground']} s + "
                   f"{row['seconds_plain']} s")  # fmt: skip
        lens_png(res, run.path(f"grinder_bokeh_{key}.png"))
        results.append(res)
    overview_png(results, run.path("grinder_bokeh_overview.png"))
    run.write_json("grinder_bokeh.json", {"rays": results[0]["row"]["rays"],
                                          "meta": run.metadata(config=cfg),
                                          "renders": [r["row"] for r in results]})  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
