"""Bokeh textures: the image of a point light through a real lens on a defocused sensor.

Pipeline (Joo et al. 2016, Sec. 5): an N x N entrance grid aimed at the lens for the light
(`aim_window`, host side, from a coarse probe trace), `trace` with the stop aperture, then
the flux-exact triangle rasterizer (`rasterize`). The sensor is the lens's image plane
(focus it first: `jaxbokeh.focus`). Rows of the grid are rendered in blocks that share
their boundary row, each generated, traced and rasterized on its own (the whole grid is
never held), so memory is bounded and the sum over blocks equals the whole image; the
blocks do not depend on the number of devices, and their images are summed in order.
"""

from __future__ import annotations

import math
import time

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from jaxbokeh.lens._system import LensSystem
from jaxbokeh.render._lights import PointLight, entrance_grid, entrance_plane_z
from jaxbokeh.render._raster import Sensor, rasterize
from jaxbokeh.trace._trace import trace

__all__ = ["aim_window", "auto_sensor", "render_bokeh", "BokehProbe"]


class BokehProbe(eqx.Module):
    """What a coarse probe trace found: the entrance `window` (x0, x1, y0, y1) (mm) that
    covers the rays passing the lens, the entrance plane's `z_plane`, and the extent
    (xmin, xmax, ymin, ymax) (mm) of those rays on the sensor."""

    window: tuple[float, float, float, float]
    z_plane: float
    spot: tuple[float, float, float, float]
    passed: int
    probed: int


def _initial_window(lens: LensSystem, light: PointLight, z_plane: float):
    """A square on the entrance plane that holds every ray reaching the first surface."""
    sd = float(lens.semi_diameter[0])
    if light.at_infinity:
        d = np.asarray(light.position, np.float64)
        d = d / np.linalg.norm(d)
        centre = d[:2] / d[2] * z_plane  # where the line through the first vertex crosses
    else:
        p = np.asarray(light.position, np.float64)
        centre = p[:2] * (0.0 - z_plane) / (0.0 - p[2])
        d = -p / np.linalg.norm(p)
    tan = math.hypot(d[0], d[1]) / max(d[2], 1e-9)
    half = 1.05 * sd + tan * (abs(z_plane) + sd)
    return (centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half)


def aim_window(
    lens: LensSystem,
    light: PointLight,
    *,
    aperture=None,
    probe: int = 96,
    pad: float = 1.5,
    wavelength_nm: float = 587.5618,
    solver=None,
) -> BokehProbe:
    """Probe the lens with `probe` x `probe` rays over a window that holds every ray that
    can reach the first surface; return the bounding box of those that pass, widened by
    `pad` probe cells. Host-side NumPy on one trace; raises if no ray passes."""
    dtype = lens.dtype
    z_plane = entrance_plane_z(lens)
    win = _initial_window(lens, light, z_plane)
    for _ in range(4):  # widen the probe window while the passing rays touch its edge
        grid = entrance_grid(light, win, probe, z_plane, wavelength_nm, dtype)
        res = trace(lens, grid.rays, solver, aperture=aperture)
        ok = np.asarray(res.valid).reshape(probe, probe)
        if not ok.any():
            pos = np.round(np.asarray(light.position, np.float64), 6).tolist()
            where = f"in direction {pos}" if light.at_infinity else f"at {pos} mm"
            raise ValueError(f"no ray from the light {where} passes the lens")
        edge = ok[0].any() or ok[-1].any() or ok[:, 0].any() or ok[:, -1].any()
        if not edge:
            break
        cx, cy = 0.5 * (win[0] + win[1]), 0.5 * (win[2] + win[3])
        half = win[1] - win[0]  # twice the half-width
        win = (cx - half, cx + half, cy - half, cy + half)
    pts = np.asarray(grid.points, np.float64)[ok]
    cell = np.array([win[1] - win[0], win[3] - win[2]]) / probe
    lo, hi = pts.min(0) - pad * cell, pts.max(0) + pad * cell
    lo = np.maximum(lo, [win[0], win[2]])
    hi = np.minimum(hi, [win[1], win[3]])
    img = np.asarray(res.positions, np.float64)[ok.reshape(-1)]
    spot = (img[:, 0].min(), img[:, 0].max(), img[:, 1].min(), img[:, 1].max())
    return BokehProbe(
        (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])),
        z_plane,
        tuple(float(v) for v in spot),
        int(ok.sum()),
        probe * probe,
    )


def auto_sensor(
    probe: BokehProbe, pixels: int, size_mm: float | None = None, centre=None, margin=1.15
) -> Sensor:
    """A square sensor of `pixels`^2 around the probed spot: side `size_mm` (default the
    spot's larger extent x `margin`), centred at `centre` (default the spot's centre)."""
    x0, x1, y0, y1 = probe.spot
    if centre is None:
        centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
    if size_mm is None:
        size_mm = margin * max(x1 - x0, y1 - y0, 1e-6)
    return Sensor((pixels, pixels), size_mm / pixels, tuple(float(c) for c in centre))


def _blocks(n: int, rows: int):
    """Row ranges [a, b] (inclusive of the shared boundary row) covering 0..n-1."""
    starts = list(range(0, n - 1, rows))
    return [(a, min(a + rows, n - 1)) for a in starts]


def render_bokeh(
    lens: LensSystem,
    light: PointLight,
    sensor: Sensor,
    n: int,
    *,
    window=None,
    aperture=None,
    solver=None,
    wavelength_nm: float = 587.5618,
    block_rays: int = 1 << 18,
    progress=None,
    grinder=None,
    z_plane: float | None = None,
) -> jnp.ndarray:
    """The (H, W) bokeh texture: energy per pixel from a light of unit intensity (finite)
    or unit irradiance (at infinity) through an N x N entrance grid.

    Args:
        lens: the lens, image plane at the sensor (`jaxbokeh.focus`); sets the dtype.
        light: the `PointLight`.
        sensor: the `Sensor` in the image plane.
        n: rays per side of the entrance grid (N^2 rays).
        window: (x0, x1, y0, y1) on the entrance plane, default from `aim_window`.
        aperture: stop aperture (`CircularAperture`, `PolygonAperture`, ...); default the
            lens's own stop circle.
        solver: aspheric root finder (default as in `trace`).
        block_rays: rays traced and rasterized together (memory bound).
        progress: None (or False), or called as `progress(done, total, seconds)` after each block
            of rays (the caller's progress bar: the numerics print nothing).
        grinder: per-surface fabrication errors (`jaxbokeh.grinder`, see `trace`).
        z_plane: the entrance plane's z (mm; default `entrance_plane_z(lens)`, which needs
            a concrete first surface: pass it when tracing through the lens's leaves).
    """
    if z_plane is None:
        z_plane = entrance_plane_z(lens)
    if window is None:
        window = aim_window(lens, light, aperture=aperture, wavelength_nm=wavelength_nm).window
    blocks = _blocks(n, max(1, block_rays // n))
    image = jnp.zeros(sensor.shape, lens.dtype)
    t0 = time.perf_counter()
    for i, (a, b) in enumerate(blocks):  # in a fixed order, whatever the devices
        grid = entrance_grid(light, window, n, z_plane, wavelength_nm, lens.dtype, rows=(a, b + 1))
        res = trace(lens, grid.rays, solver, aperture=aperture, grinder=grinder)
        pos = res.positions.reshape(b + 1 - a, n, 3)
        w = grid.weights * res.transmission.reshape(b + 1 - a, n)
        ok = res.valid.reshape(b + 1 - a, n)
        image = image + rasterize(pos, w, ok, sensor, cell_area=grid.cell_area)
        if progress:
            progress(i + 1, len(blocks), time.perf_counter() - t0)
    return image

