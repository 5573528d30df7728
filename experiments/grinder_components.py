"""Which grinder component mottles the bokeh: one render per component switched off.

Renders `configs/bokeh/canon_rf50_on_axis_grinder.yaml` (or `--config`) with the plain
lens and with the grinder as configured, then with one change each: no polishing noise,
the analytic mode instead of the texture, no rings, no dust and no noise. For each: the
pixel standard deviation of ground / plain inside the lit disc (mottling) and the L1
change against the plain render. This is the measurement behind the 0.1 nm default of
`GrinderParams.noise_level`: at 0.3 nm the noise alone gave a pixel std of 0.134 against
0.040 for the rings alone (1024^2 rays).

    python experiments/grinder_components.py [--rays 1024] [--config PATH] [--out figures]

Writes `grinder_components.json` and `.md`; about 2.5 min at 1024^2 rays on 2 cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
VARIANTS = (
    ("as configured", {}, {}),
    ("noise off", {"noise_level": 0.0}, {}),
    ("analytic mode (no texture)", {}, {"resolution": None}),
    ("rings off", {"ring_amplitude": 0.0}, {}),
    ("dust and noise off", {"noise_level": 0.0, "dust_density": 0.0}, {}),
)


def run(config: pathlib.Path, rays: int | None, noise: float | None) -> dict:
    import jax
    import numpy as np

    from jaxbokeh.io._render_config import load_render_config
    from jaxbokeh.io._render_run import build_grinder, render_config, setup_render

    cfg = load_render_config(config, rays=rays)
    if noise is not None:
        cfg = dataclasses.replace(
            cfg, grinder=dict(cfg.grinder, params=dict(cfg.grinder["params"], noise_level=noise))
        )
    setup = setup_render(cfg)
    plain_cfg = dataclasses.replace(cfg, grinder=None)
    plain, _ = render_config(dataclasses.replace(setup, config=plain_cfg, grinder=None),
                             progress=False)  # fmt: skip
    inside = plain > 0.5 * np.median(plain[plain > 0])
    rows = []
    for name, params, block in VARIANTS:
        g = dict(cfg.grinder, **block, params=dict(cfg.grinder["params"], **params))
        c = dataclasses.replace(cfg, grinder=g)
        img, seconds = render_config(
            dataclasses.replace(setup, config=c, grinder=build_grinder(c, setup.lens)),
            progress=False,
        )
        ratio = img[inside] / plain[inside]
        rows.append(dict(variant=name, ratio_pixel_std=float(np.std(ratio)),
                         l1_change=float(np.abs(img - plain).sum() / plain.sum()),
                         seconds=round(seconds, 2)))  # fmt: skip
        print(f"{name:28s} pixel std {rows[-1]['ratio_pixel_std']:.4f}"
              f"  L1 {rows[-1]['l1_change']:.4f}", flush=True)  # fmt: skip
        jax.clear_caches()
    return dict(config=str(config), rays=cfg.rays, grinder=cfg.grinder, rows=rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rf50 = ROOT / "configs" / "bokeh" / "canon_rf50_on_axis_grinder.yaml"
    p.add_argument("--config", type=pathlib.Path, default=rf50)
    p.add_argument("--rays", type=int, default=None)
    p.add_argument("--noise", type=float, default=None, help="override noise_level (nm)")
    p.add_argument("--out", type=pathlib.Path, default=ROOT / "figures")
    args = p.parse_args(argv)
    res = run(args.config, args.rays, args.noise)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = "grinder_components" if args.noise is None else f"grinder_components_noise{args.noise}"
    (args.out / f"{stem}.json").write_text(json.dumps(res, indent=1) + "\n")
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
    (args.out / f"{stem}.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
