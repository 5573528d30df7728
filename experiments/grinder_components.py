"""Which grinder component mottles the bokeh: one render per component switched off.

Renders the scene of `configs/bokeh/canon_rf50_on_axis_grinder.yaml` (the config's
`scene`) with the plain lens and with the grinder as configured, then with one change each
(`scene.with_parameters`): no polishing noise, the analytic mode instead of the texture,
no rings, no dust and no noise. For each: the
pixel standard deviation of ground / plain inside the lit disc (mottling) and the L1
change against the plain render. This is the measurement behind the 0.1 nm default of
`GrinderParams.noise_level`: at 0.3 nm the noise alone gave a pixel std of 0.134 against
0.040 for the rings alone (1024^2 rays).

    python experiments/grinder_components.py [configs/experiments/grinder_components.yaml]

Writes `grinder_components.json` and `.md` into `out_dir` (with `noise_level` set:
`grinder_components_noise<level>.*`); about 2.5 min at 1024^2 rays on 2 cores.
"""

from __future__ import annotations

import dataclasses

import common

DEFAULTS = dict(scene="configs/bokeh/canon_rf50_on_axis_grinder.yaml", rays=None,
                noise_level=None)  # fmt: skip
# (name, parameter paths and values, analytic slopes instead of the normal-map texture)
VARIANTS = (
    ("as configured", {}, False),
    ("noise off", {"grinder.noise_level": 0.0}, False),
    ("analytic mode (no texture)", {}, True),
    ("rings off", {"grinder.ring_amplitude": 0.0}, False),
    ("dust and noise off", {"grinder.noise_level": 0.0, "grinder.dust_density": 0.0}, False),
)


def run(config, rays: int | None, noise: float | None) -> dict:
    import jax
    import numpy as np

    import jaxbokeh as jb

    scene = jb.load_scene(common.ROOT / config, rays=rays)
    if noise is not None:
        scene = scene.with_parameters({"grinder.noise_level": noise})
    plain, _, _ = common.render(dataclasses.replace(scene, grinder=None))
    inside = plain > 0.5 * np.median(plain[plain > 0])
    rows = []
    for name, values, analytic in VARIANTS:
        s = scene.with_parameters(values)
        if analytic:
            s = dataclasses.replace(s, grinder=dataclasses.replace(s.grinder, resolution=None))
        img, _, seconds = common.render(s)
        ratio = img[inside] / plain[inside]
        rows.append(dict(variant=name, ratio_pixel_std=float(np.std(ratio)),
                         l1_change=float(np.abs(img - plain).sum() / plain.sum()),
                         seconds=round(seconds, 2)))  # fmt: skip
        common.log(f"{name:28s} pixel std {rows[-1]['ratio_pixel_std']:.4f}"
                   f"  L1 {rows[-1]['l1_change']:.4f}")  # fmt: skip
        jax.clear_caches()
    return dict(config=str(config), rays=scene.rays, grinder=scene.to_config()["grinder"],
                rows=rows)  # fmt: skip


def main(argv=None):
    run_ = common.start("grinder_components", DEFAULTS, argv, __doc__)
    cfg = run_.config
    res = run(cfg["scene"], cfg["rays"], cfg["noise_level"])
    res["meta"] = run_.metadata(config=cfg)
    noise = cfg["noise_level"]
    stem = "grinder_components" if noise is None else f"grinder_components_noise{noise}"
    run_.write_json(f"{stem}.json", res)
    lines = [
        "# Grinder components in a rendered texture (experiments/grinder_components.py)",
        "",
        f"{res['config']}, {res['rays']}^2 rays, grinder params {res['grinder']['params']}; "
        "pixel std of ground / plain inside the lit disc, L1 change vs the plain render.",
        "",
        "| variant | pixel std | L1 change |",
        "|---|---:|---:|",
    ]
    lines += [f"| {r['variant']} | {r['ratio_pixel_std']:.4f} | {r['l1_change']:.4f} |"
              for r in res["rows"]]  # fmt: skip
    run_.write_markdown(f"{stem}.md", lines)


if __name__ == "__main__":
    main()
