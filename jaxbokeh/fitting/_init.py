"""Starting values from the image (host side, scikit-image): the disc's centre and radius
(`measure_disc`), the shift between target and model (phase correlation) and the
exposure (the flux ratio)."""

from __future__ import annotations

import dataclasses

import numpy as np
from skimage import feature, filters, measure, registration

__all__ = ["Disc", "flux_ratio", "image_shift", "measure_disc"]


@dataclasses.dataclass(frozen=True)
class Disc:
    """A bokeh disc: centre (x, y) in index coordinates (pixel (row i, column j) centred
    at (j, i)), equal-area `radius` (px), and `method`: "ransac" (a RANSAC circle through
    the Canny edges of the lit region) or "regionprops" (the thresholded region's
    centroid and equal-area radius)."""

    x: float
    y: float
    radius: float
    method: str


def measure_disc(image: np.ndarray, *, seed: int = 0) -> Disc:
    """The centre and radius of the brightest connected region of `image`.

    The image (NaN as 0) is thresholded by Otsu's method; the largest connected region
    gives the centroid and the equal-area radius (`skimage.measure.regionprops`). A
    RANSAC circle (`skimage.measure.CircleModel`) is then fitted to the Canny edges
    (sigma 1 px) of that region's mask; it is used when at least half of the edge
    points are within 1.5 px of it and its radius is within 30% of the region's (a
    ring pattern or a polygonal iris can pull a circle off: the region stays the
    answer then). ValueError if the image has no lit region."""
    img = np.nan_to_num(np.asarray(image, np.float64), nan=0.0)
    if not np.isfinite(img).all() or img.max() <= img.min():
        raise ValueError("measure_disc: the image is flat (no lit region)")
    lit = img > filters.threshold_otsu(img)
    labels = measure.label(lit)
    regions = measure.regionprops(labels)
    if not regions:
        raise ValueError("measure_disc: no lit region above the Otsu threshold")
    region = max(regions, key=lambda r: r.area)
    cy, cx = region.centroid
    radius = float(np.sqrt(region.area / np.pi))
    best = Disc(float(cx), float(cy), radius, "regionprops")
    edges = feature.canny((labels == region.label).astype(float), sigma=1.0)
    rows, cols = np.nonzero(edges)
    if rows.size < 8:
        return best
    points = np.stack([cols, rows], -1).astype(float)
    model, inliers = measure.ransac(points, measure.CircleModel, min_samples=3,
                                    residual_threshold=1.5, max_trials=200,
                                    rng=seed)  # fmt: skip
    if model is None or inliers is None or np.count_nonzero(inliers) < 0.5 * len(points):
        return best
    (x, y), r = (float(c) for c in model.center), float(model.radius)
    if not (np.isfinite([x, y, r]).all() and abs(r - radius) < 0.3 * radius):
        return best
    return Disc(x, y, r, "ransac")


def image_shift(target: np.ndarray, model: np.ndarray, *, upsample: int = 20) -> tuple:
    """(dx, dy) in px that moves `model` onto `target` (+x right, +y down), by
    `skimage.registration.phase_cross_correlation` (upsampled to 1 / `upsample` px)."""
    t = np.nan_to_num(np.asarray(target, np.float64))
    m = np.nan_to_num(np.asarray(model, np.float64))
    shift, _, _ = registration.phase_cross_correlation(
        t, m, upsample_factor=upsample, normalization=None
    )
    return float(shift[1]), float(shift[0])


def flux_ratio(target: np.ndarray, model: np.ndarray, mask: np.ndarray) -> float:
    """sum(target) / sum(model) over the used pixels (1 if the model is dark there)."""
    t = np.where(mask, np.nan_to_num(np.asarray(target, np.float64)), 0.0)
    m = np.where(mask, np.asarray(model, np.float64), 0.0)
    total = float(np.sum(m))
    ratio = float(np.sum(t)) / total if total > 0 else 1.0
    return ratio if np.isfinite(ratio) and ratio > 0 else 1.0
