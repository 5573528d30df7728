"""The example dust image `configs/bokeh/dust/specks.png`: procedural, from a seed.

Not a photograph: a drawn stand-in for the dust on a lens element, to show and test
`grinder.params.dust_image`. A square transmission image (1 = clear, 0 = opaque) that
`jaxbokeh.io.load_dust_image` spreads over [-R, R]^2 of each ground surface (row 0 at +y):

- `--specks` dust specks at uniform positions in the inscribed disc, each a flat-topped
  soft ellipse (coverage exp(-q^2), q = (a / s)^2 + (b / (e s))^2, as the grinder's
  procedural blobs in `jaxbokeh.grinder._dust`), semi-axis s log-uniform in 1 .. 4 px,
  aspect e in [0.5, 1], peak opacity in [0.3, 0.9];
- one fibre: a smooth random curve (heading a random walk, 60 steps of 2.5 px, centred
  within 0.2 of the side from the image centre) of width w = 1.5 px, coverage
  exp(-(d / w)^2) from the distance d to the curve, opacity 0.6.

Transmission is the product over particles of (1 - opacity x coverage): mostly clear (the
default image blocks ~0.3% of the light). Written as an 8-bit grey PNG with linear codes
(code / 255 is the transmission, as the loader reads it: no sRGB curve).

    python experiments/make_dust_image.py [--size 384] [--specks 24] [--seed 7]
        [--out configs/bokeh/dust/specks.png]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _specks(x, y, rng, count, size):
    t = np.ones_like(x)
    for _ in range(count):
        r, phi = 0.95 * math.sqrt(rng.uniform()) * size / 2, rng.uniform(0, 2 * math.pi)
        cx, cy = size / 2 + r * math.cos(phi), size / 2 + r * math.sin(phi)
        s, e = math.exp(rng.uniform(0, math.log(4.0))), rng.uniform(0.5, 1.0)
        angle = rng.uniform(0, math.pi)
        c, sn = math.cos(angle), math.sin(angle)
        a, b = ((x - cx) * c + (y - cy) * sn) / s, (-(x - cx) * sn + (y - cy) * c) / (e * s)
        q = a * a + b * b
        t *= 1 - rng.uniform(0.3, 0.9) * np.exp(-q * q)
    return t


def _fibre(x, y, rng, size, steps=60, step=2.5, width=1.5, opacity=0.6):
    heading = rng.uniform(0, 2 * math.pi) + np.cumsum(rng.normal(0, 0.15, steps))
    px = np.concatenate([[0], np.cumsum(step * np.cos(heading))])
    py = np.concatenate([[0], np.cumsum(step * np.sin(heading))])
    mid = size / 2 + rng.uniform(-0.2, 0.2, 2) * size  # the curve's centroid, well inside
    px, py = px - px.mean() + mid[0], py - py.mean() + mid[1]
    d2 = np.full_like(x, np.inf)
    for ax, ay, bx, by in zip(px[:-1], py[:-1], px[1:], py[1:], strict=True):
        ex, ey = bx - ax, by - ay
        u = np.clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0, 1)
        d2 = np.minimum(d2, (x - ax - u * ex) ** 2 + (y - ay - u * ey) ** 2)
    return 1 - opacity * np.exp(-d2 / width**2)


def dust_image(size: int = 384, specks: int = 24, seed: int = 7) -> np.ndarray:
    """The (size, size) transmission image (float64 in [0, 1]); pixel centres at j + 1/2."""
    rng = np.random.default_rng(seed)
    y, x = np.indices((size, size)) + 0.5
    return _specks(x, y, rng, specks, size) * _fibre(x, y, rng, size)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=384)
    ap.add_argument("--specks", type=int, default=24)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "configs/bokeh/dust/specks.png")
    args = ap.parse_args(argv)
    from jaxbokeh.io import load_dust_image, write_png

    image = dust_image(args.size, args.specks, args.seed)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_png(args.out, image, exposure=1.0, transfer="linear")
    back = load_dust_image(args.out)  # what a config reads: 8-bit codes / 255
    print(json.dumps(dict(path=str(args.out), shape=list(back.shape), seed=args.seed,
                          mean=float(back.mean()), min=float(back.min()))))  # fmt: skip


if __name__ == "__main__":
    main()
