"""The example dust image `configs/bokeh/dust/specks.png`: procedural, from a seed.

Not a photograph: a drawn stand-in for the dust on a lens element, to show and test
`grinder.params.dust_image`. A square transmission image (1 = clear, 0 = opaque) that
`jaxbokeh.io.load_dust_image` spreads over [-R, R]^2 of each ground surface (row 0 at +y):

- `specks` dust specks at uniform positions in the inscribed disc, each a flat-topped
  soft ellipse (coverage exp(-q^2), q = (a / s)^2 + (b / (e s))^2, as the grinder's
  procedural blobs), semi-axis s log-uniform in 1 .. 4 px, aspect e in [0.5, 1], peak
  opacity in [0.3, 0.9];
- one fibre: a smooth random curve (heading a random walk, 60 steps of 2.5 px, centred
  within 0.2 of the side from the image centre) of width w = 1.5 px, coverage
  exp(-(d / w)^2) from the distance d to the curve, opacity 0.6.

Transmission is the product over particles of (1 - opacity x coverage): mostly clear (the
default image blocks ~0.3% of the light). `experiments/make_dust_image.py` writes it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dust_image"]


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
