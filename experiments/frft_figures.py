"""FrFT figures: the paper's Figure 7 (an aperture as the order goes 0 -> 1) and bokeh with
Fresnel-ringing edges (thesis Sec. 5.2).

(a) A hexagonal aperture (amplitude = sqrt of its 4x4-supersampled coverage, `grid`^2
    grid, `circumradius_px` 48) through `frft2` at alpha = 0, 0.05, 0.1, 0.15, 0.2, 0.5, 1:
    intensity |F^alpha|^2, each normalised to its maximum, with the centre-row profiles.
    No 1/cos rescale here (the pure transform, as in the thesis; at alpha = 1 it would
    diverge).
(b) The Canon RF 50 mm on-axis bokeh texture (the scene of
    `configs/bokeh/canon_rf50_on_axis.yaml`, `rays`^2 rays) through
    `jaxbokeh.fourier.ringing` with the order from `fresnel_alpha` (blur diameter measured
    on the texture, the paraxial working f-number, the exit-pupil correction, the config's
    wavelength) and with the thesis's hand-picked 0.15, side by side with the plain
    texture, plus the centre-row profile and a zoom on the edge.

    python experiments/frft_figures.py [configs/experiments/frft_figures.yaml] [--out DIR]

Writes `frft_aperture_sequence.png`, `frft_bokeh.png` and `frft_figures.json` into
`out_dir`.
"""

from __future__ import annotations

import math
import pathlib
import time

import common

DEFAULTS = dict(scene="configs/bokeh/canon_rf50_on_axis.yaml", rays=256,
                sequence=[0.0, 0.05, 0.1, 0.15, 0.2, 0.5, 1.0], hand_alpha=0.15, grid=512,
                circumradius_px=48.0)  # fmt: skip


def hexagon(n: int, radius: float, supersample: int = 4, rotation_deg: float = 90.0):
    """Coverage (0..1) of a regular hexagon of circumradius `radius` px centred on the grid."""
    import numpy as np

    s = supersample
    c = (np.arange(n * s) + 0.5) / s - n / 2
    y, x = np.meshgrid(c, c, indexing="ij")
    inside = np.ones_like(x, bool)
    apothem = radius * math.cos(math.pi / 6)
    for k in range(6):
        t = math.radians(rotation_deg) + math.pi / 6 + k * math.pi / 3
        inside &= x * math.cos(t) + y * math.sin(t) <= apothem
    return inside.reshape(n, s, n, s).mean(axis=(1, 3))


def aperture_sequence(path: pathlib.Path, sequence, n: int = 512, radius: float = 48.0) -> dict:
    import jax.numpy as jnp
    import numpy as np
    from matplotlib.figure import Figure

    from jaxbokeh.fourier import frft2

    amp = jnp.asarray(np.sqrt(hexagon(n, radius)))
    images = [np.abs(np.asarray(frft2(amp, a))) ** 2 for a in sequence]
    half = min(96, n // 2)
    crop = slice(n // 2 - half, n // 2 + half)
    fig = Figure(figsize=(2.3 * len(sequence), 5.0))
    axes = fig.subplots(2, len(sequence), gridspec_kw=dict(height_ratios=[1.0, 0.55]))
    for k, (a, img) in enumerate(zip(sequence, images, strict=True)):
        img = img / img.max()
        axes[0, k].imshow(np.sqrt(img[crop, crop]), cmap="inferno", vmin=0, vmax=1)
        axes[0, k].set_title(f"$\\alpha$ = {a:g}", fontsize=10)
        axes[0, k].set_axis_off()
        x = np.arange(n)[crop] - n // 2
        axes[1, k].plot(x, img[n // 2, crop], lw=0.8, color="k")
        axes[1, k].set_ylim(0, 1.05)
        axes[1, k].tick_params(labelsize=6)
        axes[1, k].set_xlabel("x (px)", fontsize=7)
    fig.suptitle(
        "Fractional Fourier transform of a hexagonal aperture (thesis Fig. 7): intensity "
        f"$|F^\\alpha|^2$, each normalised; images shown as sqrt, {n}$^2$ grid, "
        f"circumradius {radius:g} px; bottom: centre row (linear)",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=110)
    peaks = [float(img.max() / images[0].max()) for img in images]
    return dict(grid=n, circumradius_px=radius, alphas=list(sequence), peak_over_alpha0=peaks)


def render_texture(config, rays: int):
    import jaxbokeh as jb

    scene = jb.load_scene(common.ROOT / config, rays=rays)
    image, _, seconds = common.render(scene)
    return scene, image, seconds


def order_for(scene, image) -> dict:
    """The Fresnel order of the texture: D measured (`jaxbokeh.scene.blur_diameter`), N#
    and P paraxial (light at infinity)."""
    from jaxbokeh.fourier import fresnel_alpha, fresnel_distance, fresnel_number
    from jaxbokeh.lens import paraxial
    from jaxbokeh.scene import blur_diameter

    lam = float(scene.wavelength_nm)
    lens = scene.focused_lens()
    px = paraxial(lens, lam)
    fno, xpd, bfl = float(px.working_fno), float(px.xpd), float(px.bfl)
    defocus = float(lens.thickness[-1]) - bfl  # sensor behind the infinity focus
    pitch, n = float(scene.sensor.pitch), int(scene.sensor.shape[-1])
    d = float(blur_diameter(image, pitch))
    kw = dict(pupil_diameter_mm=xpd, behind_focus=defocus > 0)
    alpha = float(fresnel_alpha(d, fno, lam, n, pitch, **kw))
    return dict(
        wavelength_nm=lam, working_fno=fno, exit_pupil_diameter_mm=xpd,
        paraxial_defocus_mm=defocus, paraxial_blur_mm=abs(defocus) / fno,
        measured_blur_mm=d, fresnel_distance_mm=float(fresnel_distance(d, fno, **kw)),
        fresnel_number=float(fresnel_number(d, fno, lam, **kw)), grid_pixels=n,
        pitch_mm=pitch, alpha=alpha, alpha_without_pupil_term=float(
            fresnel_alpha(d, fno, lam, n, pitch)),
        fringe_scale_px=math.sqrt(n * math.tan(alpha * math.pi / 2)),
    )  # fmt: skip


def bokeh_figure(path: pathlib.Path, scene, image, orders: dict, hand_alpha: float) -> dict:
    import jax.numpy as jnp
    import numpy as np
    from matplotlib.figure import Figure

    from jaxbokeh.fourier import ringing

    tex = jnp.asarray(image)
    alphas = {"fresnel_alpha": orders["alpha"], "hand-picked": hand_alpha}
    outs, rows = {}, {}
    for name, a in alphas.items():
        t0 = time.perf_counter()
        out = np.asarray(ringing(tex, jnp.float32(a)))
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        np.asarray(ringing(tex, jnp.float32(a)))
        outs[name] = out
        rows[name] = dict(alpha=a, energy_ratio=float(out.sum(dtype=np.float64) / image.sum(
            dtype=np.float64)), seconds_first=first, seconds=time.perf_counter() - t0,
            peak_over_plain=float(out.max() / image.max()))  # fmt: skip

    scale = float(np.percentile(image, 99.5))
    fig = Figure(figsize=(15, 9.2))
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 0.72])
    panels = [("plain texture", image)] + [
        (f"ringing, {k} $\\alpha$ = {v:.3f}", outs[k]) for k, v in alphas.items()
    ]
    ext = scene.sensor.extent()
    h, w = image.shape
    row = h // 2
    for k, (title, img) in enumerate(panels):
        ax = fig.add_subplot(gs[0, k])
        ax.imshow(np.clip(img / scale, 0, 1.4), cmap="inferno", vmin=0, vmax=1.4, extent=ext)
        ax.axhline(0.5 * (ext[2] + ext[3]), color="c", lw=0.5, alpha=0.6)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    x = np.linspace(ext[0], ext[1], w, endpoint=False) + (ext[1] - ext[0]) / (2 * w)
    ax_full = fig.add_subplot(gs[1, :2])
    ax_zoom = fig.add_subplot(gs[1, 2])
    edge = np.nonzero(image[row] > 0.1 * scale)[0]
    lo, hi = x[max(edge[-1] - 70, 0)], x[min(edge[-1] + 25, w - 1)]
    styles = [("plain", image, "0.5", 1.6), *[(f"{k} {v:.3f}", outs[k], c, 1.0) for (k, v), c
              in zip(alphas.items(), ("tab:red", "tab:blue"), strict=True)]]  # fmt: skip
    for label, img, color, lw in styles:
        for ax in (ax_full, ax_zoom):
            ax.plot(x, img[row] / scale, color=color, lw=lw, label=label)
    ax_full.set_title("centre row (cyan line), intensity / 99.5th percentile of the plain "
                      "texture", fontsize=9)  # fmt: skip
    ax_zoom.set_xlim(lo, hi)
    ax_zoom.set_title("zoom on the right edge: fringes inside the geometric edge", fontsize=9)
    for ax in (ax_full, ax_zoom):
        ax.set_xlabel("x (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=7)
    fig.suptitle(
        f"Canon RF 50 mm F1.2L on axis, focused at 2 m, point light at infinity: "
        f"blur {orders['measured_blur_mm']:.3f} mm at N# {orders['working_fno']:.2f}, "
        f"{orders['wavelength_nm']:g} nm, N_F {orders['fresnel_number']:.0f}, "
        f"{w}$^2$ px of {1e3 * orders['pitch_mm']:.2f} $\\mu$m "
        f"(ringing: sqrt-amplitude, 2x padded frft2, |.|$^2$, 1/cos rescale)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=100)
    return rows


def main(argv=None) -> int:
    run = common.start("frft_figures", DEFAULTS, argv, __doc__)
    cfg = run.config
    run.out_dir.mkdir(parents=True, exist_ok=True)
    seq = aperture_sequence(run.path("frft_aperture_sequence.png"), cfg["sequence"],
                            cfg["grid"], cfg["circumradius_px"])  # fmt: skip
    common.log(f"wrote {run.path('frft_aperture_sequence.png')}")
    scene, image, seconds = render_texture(cfg["scene"], cfg["rays"])
    orders = order_for(scene, image)
    common.log(f"render {seconds:.2f} s; blur {orders['measured_blur_mm']:.4f} mm measured, "
               f"{orders['paraxial_blur_mm']:.4f} mm paraxial; N# {orders['working_fno']:.3f}; "
               f"z {orders['fresnel_distance_mm']:.4f} mm; N_F {orders['fresnel_number']:.1f}; "
               f"fresnel_alpha = {orders['alpha']:.4f} "
               f"({orders['alpha_without_pupil_term']:.4f} without the D/P term)")  # fmt: skip
    rows = bokeh_figure(run.path("frft_bokeh.png"), scene, image, orders, cfg["hand_alpha"])
    for name, r in rows.items():
        common.log(f"ringing ({name}, alpha {r['alpha']:.4f}): energy ratio "
                   f"{r['energy_ratio']:.8f}, peak/plain {r['peak_over_plain']:.3f}, "
                   f"{r['seconds'] * 1e3:.0f} ms (first {r['seconds_first']:.2f} s)")  # fmt: skip
    common.log(f"wrote {run.path('frft_bokeh.png')}")
    summary = dict(config=cfg["scene"], rays=cfg["rays"], render_seconds=seconds, order=orders,
                   ringing=rows, aperture_sequence=seq, meta=run.metadata())  # fmt: skip
    run.write_json("frft_figures.json", summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
