"""The example dust image `configs/bokeh/dust/specks.png`: procedural, from a seed.

`jaxbokeh.study.dust_image` (size, specks, seed from the config) written as an 8-bit grey
PNG with linear codes (code / 255 is the transmission, as `jaxbokeh.io.load_dust_image`
reads it: no sRGB curve), then read back as a config would.

    python experiments/make_dust_image.py [configs/experiments/make_dust_image.yaml]
"""

from __future__ import annotations

import common

DEFAULTS = dict(size=384, specks=24, seed=7, out_dir="configs/bokeh/dust", file="specks.png")


def main(argv=None):
    run = common.start("make_dust_image", DEFAULTS, argv, __doc__)
    cfg = run.config
    from jaxbokeh.io import load_dust_image, write_png
    from jaxbokeh.study import dust_image

    image = dust_image(cfg["size"], cfg["specks"], cfg["seed"])
    path = run.path(cfg["file"])
    path.parent.mkdir(parents=True, exist_ok=True)
    write_png(path, image, exposure=1.0, transfer="linear")
    back = load_dust_image(path)  # what a config reads: 8-bit codes / 255
    common.log(f"wrote {path}: shape {list(back.shape)}, seed {cfg['seed']}, "
               f"mean {float(back.mean()):.5f}, min {float(back.min()):.4f}")  # fmt: skip


if __name__ == "__main__":
    main()
