"""Bokeh textures of the four shipped lenses in the layout of the paper's Figures 8-11.

For each lens: the lens drawing with meridional ray fans at the on-axis and the oblique
field (focused as in the render config), the on-axis bokeh texture and the oblique one
(grayscale, each normalised to its 99.9th percentile, axes in mm on the sensor), rendered
from `configs/bokeh/<lens>_{on_axis,oblique}.yaml` (`jaxbokeh.load_scene`,
`jaxbokeh.render_scene`) at `rays`^2 rays.

    python experiments/bokeh_figures.py [configs/experiments/bokeh_figures.yaml] [--out DIR]

Writes `bokeh_<lens>.png` per lens, `bokeh_overview.png` (2 rows x 4: on axis, oblique)
and `bokeh_figures.json` (per render: rays passed, flux, seconds, sensor) into `out_dir`.
"""

from __future__ import annotations

import pathlib
import time

import common

DEFAULTS = dict(lenses=["sony_fe55", "canon_rf50", "pentax_dfa50", "canon_rf24"], rays=512)
KINDS = ("on_axis", "oblique")


def _pretty_name(path: pathlib.Path, fallback: str) -> str:
    """The lens name from the config's first comment line ('# Canon RF 50 mm ... (...):')."""
    first = path.read_text(encoding="utf-8").splitlines()[0]
    if first.startswith("#") and ":" in first:
        return first.lstrip("# ").split(":")[0].strip()
    return fallback


def _passed(scene, n: int) -> int:
    """Rays of the n x n entrance grid that pass the lens and the stop aperture."""
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.render import entrance_grid

    lens = scene.focused_lens()
    grid = entrance_grid(scene.light.point_light(), scene.window, n, scene.z_plane,
                         scene.wavelength_nm, lens.dtype)  # fmt: skip
    total = 0
    rows = max(1, (1 << 18) // n)
    o = grid.rays.origins.reshape(n, n, 3)
    d = grid.rays.directions.reshape(n, n, 3)
    for a in range(0, n, rows):
        rays = type(grid.rays)(o[a : a + rows].reshape(-1, 3), d[a : a + rows].reshape(-1, 3),
                               grid.rays.wavelength)  # fmt: skip
        res = jb.trace(lens, rays, scene.solver, aperture=scene.aperture)
        total += int(np.asarray(jnp.sum(res.valid)))
    return total


def render_all(lenses, rays: int):
    import numpy as np

    import jaxbokeh as jb

    out = {}
    for lens_key in lenses:
        for kind in KINDS:
            path = common.BOKEH_DIR / f"{lens_key}_{kind}.yaml"
            t0 = time.perf_counter()
            scene = jb.load_scene(path, rays=rays)
            t_setup = time.perf_counter() - t0
            image, _, seconds = common.render(scene)
            passed = _passed(scene, rays)
            flux = float(np.sum(image, dtype=np.float64))
            ap = scene.to_config()["aperture"]
            row = dict(
                config=str(path.relative_to(common.ROOT)),
                name=_pretty_name(path, scene.lens.name),
                field_deg=None if scene.light.field_deg is None else float(scene.light.field_deg),
                aperture=ap["shape"] + (f" {ap['blades']} blades" if "blades" in ap else ""),
                rays=rays * rays,
                passed=passed,
                flux=flux,
                setup_s=t_setup,
                render_s=seconds,
                sensor_pixels=list(scene.sensor.shape),
                sensor_extent_mm=list(scene.sensor.extent()),
                image_distance_mm=float(scene.focused_lens().thickness[-1]),
            )
            common.log(f"{lens_key:13s} {kind:8s} field {row['field_deg']:4.1f} deg: passed "
                       f"{passed:8d}/{rays * rays} ({passed / rays**2:6.1%}), flux {flux:.4e}, "
                       f"render {seconds:6.2f} s (setup {t_setup:.2f} s)")  # fmt: skip
            out[(lens_key, kind)] = (scene, image, row)
    return out


def _show(ax, image, sensor, title):
    import numpy as np

    scale = float(np.percentile(image, 99.9))
    if not scale > 0:
        scale = float(image.max()) or 1.0
    ax.imshow(np.clip(image / scale, 0, 1), cmap="gray", vmin=0, vmax=1,
              extent=sensor.extent(), origin="upper", interpolation="antialiased")  # fmt: skip
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def _title(row, kind):
    where = "on axis" if kind == "on_axis" else f"{row['field_deg']:g} deg off axis"
    return f"{where} ({row['aperture']})\n{row['passed'] / row['rays']:.1%} of rays pass"


def lens_png(renders, lens_key, path):
    from matplotlib.figure import Figure

    from jaxbokeh.io import draw_lens

    scene, _, row0 = renders[(lens_key, "on_axis")]
    row1 = renders[(lens_key, "oblique")][2]
    fig = Figure(figsize=(15, 4.6))
    gs = fig.add_gridspec(1, 3, width_ratios=[1.9, 1, 1])
    ax = fig.add_subplot(gs[0])
    fields = (0.0, float(row1["field_deg"]))
    draw_lens(ax, scene.focused_lens(), fields, n_rays=11,
              wavelength_nm=float(scene.wavelength_nm))  # fmt: skip
    focus_mm = scene.focus.object_distance_mm
    ax.set_title(f"focused at {focus_mm:g} mm; fans at {fields[0]:g} and {fields[1]:g} deg "
                 "(light at infinity)", fontsize=9)  # fmt: skip
    ax.tick_params(labelsize=7)
    for k, kind in enumerate(KINDS):
        _, image, row = renders[(lens_key, kind)]
        _show(fig.add_subplot(gs[k + 1]), image, renders[(lens_key, kind)][0].sensor,
              _title(row, kind))  # fmt: skip
    fig.suptitle(f"{row0['name']}: bokeh of a point light at infinity, "
                 f"{int(row0['rays'] ** 0.5)}$^2$ rays", fontsize=11)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def overview_png(renders, lenses, path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4 * len(lenses), 8.4))
    for j, lens_key in enumerate(lenses):
        for i, kind in enumerate(KINDS):
            scene, image, row = renders[(lens_key, kind)]
            ax = fig.add_subplot(2, len(lenses), i * len(lenses) + j + 1)
            name = row["name"].split(" (")[0]
            _show(ax, image, scene.sensor, f"{name}\n{_title(row, kind).splitlines()[0]}")
    fig.suptitle("Bokeh textures (grayscale, each normalised to its 99.9th percentile)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    run = common.start("bokeh_figures", DEFAULTS, argv, __doc__)
    cfg = run.config
    renders = render_all(cfg["lenses"], cfg["rays"])
    run.out_dir.mkdir(parents=True, exist_ok=True)
    for lens_key in cfg["lenses"]:
        path = run.path(f"bokeh_{lens_key}.png")
        lens_png(renders, lens_key, path)
        common.log(f"wrote {path}")
    overview_png(renders, cfg["lenses"], run.path("bokeh_overview.png"))
    common.log(f"wrote {run.path('bokeh_overview.png')}")
    rows = [dict(lens=k, kind=kind, **renders[(k, kind)][2]) for (k, kind) in renders]
    run.write_json("bokeh_figures.json", {"rays": cfg["rays"], "meta": run.metadata(),
                                          "renders": rows})  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
