"""Table 2 of Joo et al. 2016 side by side: trace, rasterization and FrFT frame times.

The thesis times its online stage on a GTX 980 Ti (OpenGL), one wavelength, for four
patented lens systems with aspheric surfaces (its systems 1-4; their patent numbers are
only in its figures, which the text copy does not carry), at entrance grids of 512^2 and
1024^2 rays, and quotes about 1.5 s for seven wavelengths at 1024^2. This script times the
same stages for four of our aspheric patents, each from its on-axis render config
(`configs/bokeh/<lens>_on_axis.yaml`, loaded with `jaxbokeh.load_scene`, float32):

* trace: `jaxbokeh.trace` (jit) of the scene's N^2 entrance grid (aimed by its probe) with
  its stop aperture and solver;
* raster: `jaxbokeh.render.rasterize` of those rays on the scene's sensor (512^2 px);
* FrFT: `jaxbokeh.fourier.frft2` of an N x N complex64 field (order `frft_alpha`; the cost
  does not depend on the lens, so it is timed once per size);
* seven wavelengths: `jaxbokeh.render_scene` at 1024^2 rays for each of `wavelengths_nm`
  (every wavelength refocuses nothing: the scene's focus is kept), then
  `jaxbokeh.fourier.ringing` of each image (the thesis repeats trace, raster and FrFT per
  wavelength), summed over the wavelengths;
* Optiland 0.6.3 (NumPy, float64, nd-only media; when importable) traces the same 512^2
  entrance rays of the same lens in the same run (all rays, and only the rays that
  jaxbokeh passes: Optiland keeps tracing vignetted rays, which cost it its full Newton
  budget on later aspheres).

Each time is the median of `repeat` timed runs after one warm-up (compile) call. The GPU
column is read from `gpu_json` (a table2.json written by this script on a GPU machine) when
given, and otherwise left empty.

    python experiments/table2.py [configs/experiments/table2.yaml] [--out DIR]

Writes `table2.json` and `table2.md` into `out_dir`.
"""

from __future__ import annotations

import functools
import json
import resource
import sys

import common

DEFAULTS = dict(
    lenses=["sony_fe55", "canon_rf50", "pentax_dfa50", "canon_rf24"],
    grids=[512, 1024],
    frft_sizes=[512, 1024],
    frft_alpha=0.5,
    wavelengths_nm=[400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0],
    spectral_rays=1024,
    spectral_alpha=0.1,
    repeat=5,
    spectral_repeat=2,
    optiland=True,
    optiland_grid=512,
    optiland_repeat=1,
    gpu_json=None,
)
# Joo et al. 2016, Table 2 (ms, GTX 980 Ti, one wavelength)
THESIS = {
    "system 1": dict(trace_512=0.77, trace_1024=2.43, raster_512=0.26, raster_1024=0.59,
                     frft_512=26.93, frft_1024=199.14),
    "system 2": dict(trace_512=1.14, trace_1024=3.97, raster_512=0.43, raster_1024=0.79,
                     frft_512=28.04, frft_1024=202.30),
    "system 3": dict(trace_512=0.87, trace_1024=2.76, raster_512=0.24, raster_1024=0.59,
                     frft_512=27.18, frft_1024=202.11),
    "system 4": dict(trace_512=0.65, trace_1024=2.10, raster_512=0.29, raster_1024=0.62,
                     frft_512=27.17, frft_1024=201.18),
}  # fmt: skip
THESIS_SPECTRAL_1024_S = 1.5  # "about 1.5 s" for seven wavelengths at 1024^2


def _maxrss_mib() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 2**20 if sys.platform == "darwin" else r / 1024  # bytes on macOS, KiB else


def _median(fn, repeat: int, sync=None):
    tm, out = common.timed(fn, repeat) if sync is None else common.timed(fn, repeat, sync)
    return dict(median_s=tm.median_s, runs_s=list(tm.runs_s), first_s=tm.first_s), out


def _optiland():
    try:
        import importlib.metadata

        import optiland  # noqa: F401
    except ImportError:
        return None, None
    from jaxbokeh.study.optiland_peer import optiland_lens, optiland_trace

    return importlib.metadata.version("optiland"), (optiland_lens, optiland_trace)


def run(cfg) -> dict:
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxbokeh as jb
    from jaxbokeh.fourier import frft2, ringing
    from jaxbokeh.render import entrance_grid, rasterize

    repeat = max(3, int(cfg["repeat"]))

    @eqx.filter_jit
    def traced(lens, rays, solver, aperture):
        res = jb.trace(lens, rays, solver, aperture=aperture)
        return res.positions, res.valid, res.transmission

    opt_version, peer = _optiland() if cfg["optiland"] else (None, None)
    rows = []
    for name in cfg["lenses"]:
        config = common.BOKEH_DIR / f"{name}_on_axis.yaml"
        scene = jb.load_scene(config)
        lens = scene.focused_lens()
        row = dict(lens=name, config=f"configs/bokeh/{name}_on_axis.yaml",
                   lens_name=scene.lens.name, surfaces=lens.num_surfaces,
                   aspheres=int(np.sum(np.asarray(lens.aspheric))),
                   sensor_pixels=list(scene.sensor.shape))  # fmt: skip
        for n in cfg["grids"]:
            grid = entrance_grid(scene.light.point_light(), scene.window, n, scene.z_plane,
                                 scene.wavelength_nm, lens.dtype)  # fmt: skip
            rays = jax.block_until_ready(grid.rays)
            fn = functools.partial(traced, lens, rays, scene.solver, scene.aperture)
            row[f"trace_{n}"], (pos, ok, tr) = _median(fn, repeat)
            pos, ok = pos.reshape(n, n, 3), ok.reshape(n, n)
            w = grid.weights * tr.reshape(n, n)
            fn = functools.partial(rasterize, pos, w, ok, scene.sensor, cell_area=grid.cell_area)
            row[f"raster_{n}"], image = _median(fn, repeat)
            row[f"passed_{n}"] = int(jnp.sum(ok))
            row[f"flux_{n}"] = float(jnp.sum(image))
            common.log(f"{name:13s} {n:5d}^2: trace {row[f'trace_{n}']['median_s'] * 1e3:8.1f} ms"
                       f", raster {row[f'raster_{n}']['median_s'] * 1e3:8.1f} ms, passed "
                       f"{row[f'passed_{n}']}/{n * n}")  # fmt: skip
            if peer is not None and n == cfg["optiland_grid"]:
                optiland_lens, optiland_trace = peer
                prescription = jb.load_prescription(scene.source.lens)
                op = optiland_lens(prescription, tol=1e-9)
                o = np.asarray(rays.origins, np.float64)
                d = np.asarray(rays.directions, np.float64)
                # Optiland's frame: first vertex at z = 0, as ours; the last thickness is
                # the focused one in both (the image plane is not timed separately)
                fn = functools.partial(optiland_trace, prescription, o, d, op, record=False)
                row[f"optiland_{n}"], (_, _, o_ok) = _median(
                    fn, int(cfg["optiland_repeat"]), sync=lambda x: x
                )
                row[f"optiland_{n}"]["valid_fraction"] = float(np.mean(o_ok))
                passed = np.asarray(ok).reshape(-1)
                fn = functools.partial(optiland_trace, prescription, o[passed], d[passed], op,
                                       record=False)  # fmt: skip
                row[f"optiland_passed_{n}"], _ = _median(
                    fn, int(cfg["optiland_repeat"]), sync=lambda x: x
                )
                row[f"optiland_passed_{n}"]["rays"] = int(passed.sum())
                common.log(f"{name:13s} {n:5d}^2: optiland "
                           f"{row[f'optiland_{n}']['median_s'] * 1e3:9.1f} ms (all), "
                           f"{row[f'optiland_passed_{n}']['median_s'] * 1e3:9.1f} ms (passed)")
            del fn, pos, ok, tr, w, image, grid, rays
        # seven wavelengths: trace + raster (render_scene) + ringing per wavelength
        m = int(cfg["spectral_rays"])
        scenes = [scene.with_parameters({"wavelength_nm": w}) for w in cfg["wavelengths_nm"]]
        alpha = float(cfg["spectral_alpha"])

        def spectral(scenes=scenes, m=m, alpha=alpha):
            total = 0.0
            for s in scenes:
                image, _ = jb.render_scene(s, m)
                total = total + ringing(image, alpha)
            return total

        row["spectral"], img = _median(spectral, max(1, int(cfg["spectral_repeat"])))
        row["spectral"]["rays"], row["spectral"]["wavelengths"] = m, len(scenes)
        row["spectral"]["flux"] = float(jnp.sum(img))
        common.log(f"{name:13s} {len(scenes)} wavelengths at {m}^2: "
                   f"{row['spectral']['median_s']:.2f} s")  # fmt: skip
        rows.append(row)
    frft = {}
    for n in cfg["frft_sizes"]:
        key = jax.random.PRNGKey(n)
        field = jax.random.normal(key, (n, n), jnp.float32).astype(jnp.complex64)
        fn = jax.jit(functools.partial(frft2, alpha=float(cfg["frft_alpha"])))
        frft[n], _ = _median(lambda fn=fn, field=field: fn(field), repeat)
        common.log(f"FrFT {n}^2 complex64: {frft[n]['median_s'] * 1e3:.1f} ms")
    return dict(rows=rows, frft=frft, optiland=opt_version, peak_rss_mib=_maxrss_mib())


def _ms(cell) -> str:
    return "" if cell is None else f"{cell['median_s'] * 1e3:.1f}"


def _range_ms(cell) -> str:
    if cell is None:
        return ""
    return f"{min(cell['runs_s']) * 1e3:.1f}-{max(cell['runs_s']) * 1e3:.1f}"


def _thesis(values, key) -> str:
    return f"{values[key]:.2f}" if key in values else ""


def main(argv=None) -> int:
    run_ = common.start("table2", DEFAULTS, argv, __doc__)
    cfg = run_.config
    out = run(cfg)
    meta = run_.metadata(config=cfg)
    import jax

    backend = jax.default_backend()
    gpu = None
    if cfg["gpu_json"] is not None:
        gpu = json.loads((common.ROOT / cfg["gpu_json"]).read_text())
    elif backend == "gpu":
        gpu = out
    result = dict(backend=backend, devices=meta["devices"], thesis_ms=THESIS,
                  thesis_spectral_1024_s=THESIS_SPECTRAL_1024_S, gpu_from=cfg["gpu_json"],
                  meta=meta, **out)  # fmt: skip
    run_.write_json("table2.json", result)

    g, f = cfg["grids"], out["frft"]
    cols = ([f"trace {n}^2" for n in g] + [f"raster {n}^2" for n in g]
            + [f"FrFT {n}^2" for n in cfg["frft_sizes"]]
            + [f"{len(cfg['wavelengths_nm'])} wavelengths {cfg['spectral_rays']}^2"])  # fmt: skip
    lines = [
        "# Table 2 of Joo et al. 2016, side by side (frame times in ms)",
        "",
        f"{meta['cpu']}, {meta['cpu_count']} CPUs, jax {meta['jax']}, backend {backend} "
        f"({len(meta['devices'])} device(s)), float32; load average "
        f"{meta['load_avg'][0]:.1f} at the end (the machine is shared: read ratios). Median "
        f"of {max(3, int(cfg['repeat']))} timed runs after one warm-up call (seven "
        f"wavelengths: {max(1, int(cfg['spectral_repeat']))} runs). Thesis: Intel Core i7 + "
        "GTX 980 Ti, OpenGL, one wavelength, its systems 1-4 (other lenses than ours).",
        "",
        "| system | device | " + " | ".join(cols) + " |",
        "|---|---|" + "---:|" * len(cols),
    ]

    def cells(row, frft_cells, device):
        c = [_ms(row.get(f"trace_{n}")) for n in g] + [_ms(row.get(f"raster_{n}")) for n in g]
        c += [_ms(frft_cells.get(n, frft_cells.get(str(n)))) for n in cfg["frft_sizes"]]
        sp = row.get("spectral")
        c += ["" if sp is None else f"{sp['median_s'] * 1e3:.0f}"]
        return f"| {row['lens']} | {device} | " + " | ".join(c) + " |"

    for r in out["rows"]:
        lines.append(cells(r, f, f"CPU ({meta['cpu_count']} cores)"))
    gpu_rows = {r["lens"]: r for r in gpu["rows"]} if gpu else {}
    for r in out["rows"]:
        if r["lens"] in gpu_rows:
            lines.append(cells(gpu_rows[r["lens"]], gpu["frft"], "GPU"))
        else:
            lines.append(f"| {r['lens']} | GPU | " + " | ".join([""] * len(cols)) + " |")
    for k, v in THESIS.items():
        c = [_thesis(v, f"trace_{n}") for n in g] + [_thesis(v, f"raster_{n}") for n in g]
        c += [_thesis(v, f"frft_{n}") for n in cfg["frft_sizes"]]
        c += [f"~{THESIS_SPECTRAL_1024_S * 1e3:.0f} (any)" if k == "system 1" else ""]
        lines.append(f"| thesis {k} | GTX 980 Ti | " + " | ".join(c) + " |")
    lines += [
        "",
        "GPU rows: " + (f"from {cfg['gpu_json']}." if gpu else
                        "empty: no GPU machine was lent to this run (`gpu_json` names a "
                        "table2.json written by this script on a GPU)."),
        "",
        "Ranges of the timed runs (ms, min-max):",
        "",
        "| system | " + " | ".join([f"trace {n}^2" for n in g] + [f"raster {n}^2" for n in g])
        + " |",
        "|---|" + "---:|" * (2 * len(g)),
    ]  # fmt: skip
    for r in out["rows"]:
        c = [_range_ms(r.get(f"trace_{n}")) for n in g] + [_range_ms(r.get(f"raster_{n}"))
                                                           for n in g]  # fmt: skip
        lines.append(f"| {r['lens']} | " + " | ".join(c) + " |")
    sizes = ", ".join(f"{n}^2 {_range_ms(f[n])} ms" for n in cfg["frft_sizes"])
    lines += ["", f"FrFT (`frft2`, complex64, order {cfg['frft_alpha']}): {sizes}.", ""]
    if out["optiland"] is not None:
        n = cfg["optiland_grid"]
        lines += [
            f"Trace beside Optiland {out['optiland']} (NumPy, float64, nd-only media) on the "
            f"same {n}^2 entrance rays, same run (jaxbokeh: float32, catalog glass):",
            "",
            "| system | rays passed | jaxbokeh ms | Optiland ms (all rays) | ratio | "
            "Optiland ms (rays jaxbokeh passes) | ratio per ray |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in out["rows"]:
            o, p, j = r.get(f"optiland_{n}"), r.get(f"optiland_passed_{n}"), r.get(f"trace_{n}")
            if o is None or j is None:
                continue
            per_ray = (p["median_s"] / p["rays"]) / (j["median_s"] / n**2) if p["rays"] else 0
            lines.append(
                f"| {r['lens']} | {r[f'passed_{n}'] / n**2:.1%} | {_ms(j)} | {_ms(o)} | "
                f"{o['median_s'] / j['median_s']:.1f}x | {_ms(p)} | {per_ray:.1f}x |"
            )
        lines.append("")
    else:
        lines += ["Optiland is not installed in this Python: no peer column.", ""]
    lines += [
        "Rays passed (of N^2) and flux of the raster:",
        "",
        "| system | " + " | ".join(f"passed {n}^2" for n in g) + " |",
        "|---|" + "---:|" * len(g),
    ]
    for r in out["rows"]:
        lines.append(f"| {r['lens']} | "
                     + " | ".join(f"{r[f'passed_{n}'] / n**2:.1%}" for n in g) + " |")
    lines += ["", f"Peak resident memory: {out['peak_rss_mib']:.0f} MiB. Whole run: "
              f"{meta['runtime_s']:.0f} s."]  # fmt: skip
    run_.write_markdown("table2.md", lines)
    common.log("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
