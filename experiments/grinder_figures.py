"""The virtual grinder's Figure 4 sequence (thesis Sec. 4) for a 12 mm-radius asphere.

One row of five panels: the grinding rings alone (concentric circles, radii decreasing
from the rim, irregular spacing and amplitudes), + the tool's angular jitter, + polishing
noise, + dust and fungus (the height map the thesis converts), and the normal map of that
height map (RGB-encoded normals (n + 1) / 2, slopes exaggerated). Heights in nm over the
clear aperture in mm; outside the clear aperture the panels are blank. The grinder is
`FIGURE_PARAMS`: 20 nm rings, 2 nm noise, dust and fungus, heavier than the defaults.

    python experiments/grinder_figures.py [configs/experiments/grinder_figures.yaml]

Writes `grinder_sequence.png` and `grinder_sequence.json` into `out_dir` (per stage: RMS and
peak-to-valley height, RMS and max slope, seconds).
"""

from __future__ import annotations

import pathlib
import time

import common

DEFAULTS = dict(resolution=1536, radius_mm=12.0)
# heavier than the clean GrinderParams defaults (2 nm blended rings, 0.1 nm noise, sparse
# dust, no fungus), so that each stage of the sequence shows, as in the thesis's figure
FIGURE_PARAMS = dict(ring_amplitude=20.0, ring_width=0.35, noise_level=2.0,
                     dust_density=0.03, fungus_density=0.004)  # fmt: skip


def stages(base):
    """The cumulative stages of the sequence: (title, params)."""
    import equinox as eqx

    rings = eqx.tree_at(
        lambda p: (p.jitter_amplitude, p.noise_level, p.dust_density, p.fungus_density),
        base,
        (0.0 * base.jitter_amplitude, 0.0 * base.noise_level, 0.0 * base.dust_density,
         0.0 * base.fungus_density),
    )  # fmt: skip
    jitter = eqx.tree_at(lambda p: p.jitter_amplitude, rings, base.jitter_amplitude)
    noise = eqx.tree_at(lambda p: p.noise_level, jitter, base.noise_level)
    return [("rings", rings), ("+ jitter", jitter), ("+ noise", noise), ("+ dust", base)]


def stage_maps(resolution: int, radius: float):
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.grinder import GrinderParams, height_map, normal_map, normal_rgb

    base = GrinderParams(**FIGURE_PARAMS)
    r = jnp.asarray(radius, jnp.float32)
    maps, rows = [], []
    for title, p in stages(base):
        t0 = time.perf_counter()
        hm = height_map(p, r, resolution)
        h = np.asarray(hm.heights)
        seconds = time.perf_counter() - t0
        maps.append((title, h, np.asarray(hm.transmission)))
        rows.append(dict(stage=title, seconds=seconds))
    t0 = time.perf_counter()
    nm = normal_map(base, r, resolution)
    s = np.asarray(nm.data[..., :2])
    seconds = time.perf_counter() - t0
    mag = np.hypot(s[..., 0], s[..., 1])
    gain = 0.3 / float(np.sqrt(np.mean(mag**2)))
    rgb = np.asarray(normal_rgb(nm, gain))
    rows.append(dict(stage="normal map", seconds=seconds, exaggeration=gain))
    return maps, (rgb, mag, gain), rows


def _disc(resolution: int):
    import numpy as np

    s = np.linspace(-1, 1, resolution)
    return np.hypot(*np.meshgrid(s, s)) <= 1


ZOOM = (4.0, 6.5, 3.0)  # inset window: lower-left corner (x, y) and side, in mm


def _zoom(ax, image, kw, radius: float):
    """An inset of the window ZOOM (drawn as a box on the panel), at the same grey scale."""
    from matplotlib.patches import Rectangle

    x0, y0, side = ZOOM
    inset = ax.inset_axes((0.0, 0.0, 0.4, 0.4))
    inset.imshow(image, **kw)
    inset.set_xlim(x0, x0 + side)
    inset.set_ylim(y0, y0 + side)
    inset.set_xticks([])
    inset.set_yticks([])
    for spine in inset.spines.values():
        spine.set_edgecolor("tab:red")
    ax.add_patch(Rectangle(
        (x0, y0), side, side, fill=False, edgecolor="tab:red", linewidth=1))  # fmt: skip


def plot(maps, normals, radius: float, path: pathlib.Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rgb, mag, gain = normals
    inside = _disc(rgb.shape[0])
    fig, axes = plt.subplots(1, 5, figsize=(24, 5.4), constrained_layout=True)
    ext = (-radius, radius, -radius, radius)
    for ax, (title, h, _) in zip(axes, maps, strict=False):
        shown = np.where(inside, h - np.mean(h[inside]), np.nan)
        lo, hi = np.nanpercentile(shown, [0.5, 99.5])
        kw = dict(extent=ext, cmap="gray", vmin=lo, vmax=hi, interpolation="lanczos")
        im = ax.imshow(shown, **kw)
        _zoom(ax, shown, kw, radius)
        fig.colorbar(im, ax=ax, shrink=0.8, label="height (nm)")
        ax.set_title(title)
    img = np.where(inside[..., None], rgb, 1.0)
    kw = dict(extent=ext, interpolation="lanczos")
    axes[4].imshow(img, **kw)
    _zoom(axes[4], img, kw, radius)
    axes[4].set_title(f"normal map (slopes x {gain:.0f})")
    for ax in axes:
        ax.set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    fig.suptitle("Virtual grinder (Fig. 4 sequence): 80 rings, 12 mm clear radius")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    run = common.start("grinder_figures", DEFAULTS, argv, __doc__)
    cfg = run.config
    import numpy as np

    resolution, radius = cfg["resolution"], cfg["radius_mm"]
    maps, normals, rows = stage_maps(resolution, radius)
    inside = _disc(resolution)
    for row, (_, h, t) in zip(rows, maps, strict=False):
        hin = h[inside] - np.mean(h[inside])
        row.update(rms_nm=float(np.std(hin)), pv_nm=float(np.ptp(hin)),
                   min_transmission=float(np.min(t[inside])))  # fmt: skip
    mag = normals[1][inside]
    rows[-1].update(rms_slope=float(np.sqrt(np.mean(mag**2))), max_slope=float(np.max(mag)))
    run.out_dir.mkdir(parents=True, exist_ok=True)
    plot(maps, normals, radius, run.path("grinder_sequence.png"))
    meta = dict(radius_mm=radius, resolution=resolution, dtype="float32", stages=rows,
                meta=run.metadata())  # fmt: skip
    run.write_json("grinder_sequence.json", meta)
    common.log(f"wrote {run.path('grinder_sequence.png')}; stages {rows}")


if __name__ == "__main__":
    main()
