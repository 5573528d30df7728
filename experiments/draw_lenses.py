"""Lens drawings with meridional ray fans for the shipped lenses, into figures/lens_*.png.

python experiments/draw_lenses.py [--config configs/draw_lenses.yaml]

Each lens is drawn with its image plane at the paraxial focus for an object at infinity
(`focus: false` in the config keeps the data sheet's image distance), at the field angles
the config lists (default: `jaxbokeh.io._plot.default_fields`).
"""

from __future__ import annotations

import argparse
import pathlib

import yaml

import jaxbokeh as jb
from jaxbokeh.io._plot import lens_figure

ROOT = pathlib.Path(__file__).resolve().parent.parent


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "draw_lenses.yaml"))
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(pathlib.Path(args.config).read_text())
    out = ROOT / cfg.get("out_dir", "figures")
    out.mkdir(parents=True, exist_ok=True)
    for item in cfg["lenses"]:
        lens = jb.load_lens(ROOT / "configs" / "lenses" / f"{item['name']}.yaml")
        if item.get("focus", True):
            lens = jb.focus(lens)
        fig = lens_figure(lens, item.get("fields_deg"), n_rays=cfg.get("rays", 11))
        path = out / f"lens_{item['name']}.png"
        fig.savefig(path, dpi=130, bbox_inches="tight")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
