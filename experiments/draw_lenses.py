"""Lens drawings with meridional ray fans for the shipped lenses, into figures/lens_*.png.

python experiments/draw_lenses.py [configs/experiments/draw_lenses.yaml] [--out DIR]

Each lens is drawn with its image plane at the paraxial focus for an object at infinity
(`focus: false` in the config keeps the data sheet's image distance), at the field angles
the config lists (default: 0, 1/2 and 1 x the paraxial field that reaches the first rim).
"""

from __future__ import annotations

import common

DEFAULTS = dict(lenses=common.REQUIRED, rays=11)
ITEM = dict(name=common.REQUIRED, fields_deg=None, focus=True)  # one entry of `lenses`


def main(argv=None):
    run = common.start("draw_lenses", DEFAULTS, argv, __doc__)
    import jaxbokeh as jb
    from jaxbokeh.io import lens_figure

    items = [common.check_block(x, ITEM, f"lenses[{i}]", run.config_path)
             for i, x in enumerate(run.config["lenses"])]  # fmt: skip
    run.out_dir.mkdir(parents=True, exist_ok=True)
    for item in items:
        lens = jb.load_lens(common.lens_file(item["name"]))
        if item["focus"]:
            lens = jb.focus(lens)
        fig = lens_figure(lens, item["fields_deg"], n_rays=run.config["rays"])
        path = run.path(f"lens_{item['name']}.png")
        fig.savefig(path, dpi=130, bbox_inches="tight")
        common.log(f"wrote {path}")


if __name__ == "__main__":
    main()
