"""Lens drawings with meridional ray fans for the shipped lenses, into figures/lens_*.png.

python experiments/draw_lenses.py [--config configs/draw_lenses.yaml]
"""

from __future__ import annotations

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import yaml  # noqa: E402

import jaxbokeh as jb  # noqa: E402
from jaxbokeh.io._plot import draw_lens  # noqa: E402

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
        fields = item.get("fields_deg", [0.0])
        fig, ax = plt.subplots(figsize=(10, 4.5))
        draw_lens(ax, lens, fields, n_rays=cfg.get("rays", 11))
        px = jb.paraxial(lens)
        ax.set_title(
            f"{lens.name}: EFL {float(px.efl):.2f} mm, F/{float(px.fno):.2f}; "
            f"fields {', '.join(f'{f:g}' for f in fields)} deg (meridional fans, jaxbokeh.trace)",
            fontsize=9,
        )
        path = out / f"lens_{item['name']}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=130)
        plt.close(fig)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
