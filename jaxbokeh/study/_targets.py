"""Synthetic photographs for fit-recovery studies: a reference image made by another path
than the fitted model, then degraded as a real camera would.

Reference (`reference_image`): the scene's lens, light, aperture and grinder traced in
float64 with `oversample` x the scene's rays per side over the same entrance window (each
ray at a random point of its cell: stratified sampling), and the rays binned on the sensor
as a histogram (each valid ray deposits its energy w T A_cell in the pixel its image-plane
hit falls in: `ray_histogram`), in place of the flux-exact triangle rasterizer of
`render_scene`. The grinder is evaluated with its analytic slopes at each hit (no
normal-map texture) unless a resolution is given. With an
`frft` block the histogram is rung by `jaxbokeh.fourier.ringing` at the scene's order, as
`render_scene` does. Both paths estimate the same irradiance: the histogram with sampling
noise (it converges as 1 / rays per pixel), the raster exactly for its triangles.

Camera (`degrade`, with a seeded `numpy.random.Generator`), in this order:

1. warp: the clean image moved by a sub-pixel shift (dx, dy) (px, +x right, +y down) and
   rotated by `rotation_deg` counter-clockwise (as displayed, row 0 on top) about the
   image centre ((W - 1) / 2, (H - 1) / 2) in pixel-index coordinates: the content at
   p goes to c + R(theta) (p - c) + d; resampled by `scipy.ndimage.affine_transform`
   (cubic spline, zero outside), negatives clipped to 0;
2. exposure: electrons e = peak_e x image / max(image) + background_e, with peak_e drawn
   uniformly in `peak_electrons` (the unknown exposure);
3. noise: Poisson shot noise on e, plus Gaussian read noise of `read_noise_e`;
4. saturation: the clip level clip_e is the (1 - `saturated_fraction`) quantile of the
   noisy electrons over the lit pixels (clean image above `lit_level` of its maximum),
   so that fraction of lit pixels saturates; linear value v = clip(e / clip_e, 0, 1);
5. 8-bit sRGB codes round(255 sRGB(v)) (IEC 61966-2-1).

The JPEG round trip is file I/O and belongs to the caller (`jaxbokeh.io.write_jpeg_codes`
then `read_image`). The truth, in the units of a fit of an sRGB target whose linear value
is exposure x render + background (`jaxbokeh.fitting.ObservationSpec`): exposure =
peak_e / max(image) / clip_e, background = background_e / clip_e, clip = 1 (linear),
gain = 1 / clip_e (linear units per electron), read noise = read_noise_e / clip_e.
"""

from __future__ import annotations

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.random as jr
import numpy as np
from scipy import ndimage

from jaxbokeh.fourier import ringing
from jaxbokeh.grinder import grinder_surface
from jaxbokeh.render import Sensor, entrance_grid
from jaxbokeh.trace import Rays, trace

__all__ = [
    "CameraModel",
    "DegradedTarget",
    "TargetTruth",
    "degrade",
    "ray_histogram",
    "reference_image",
    "srgb_codes",
    "warp",
]


def ray_histogram(xy, energy, valid, sensor: Sensor):
    """Energy per pixel (H, W) of rays hitting the sensor at `xy` (..., 2) mm, each carrying
    `energy` (...) where `valid` (...): a brute-force histogram (a ray at a pixel's edge
    goes to the pixel on its +column / +row side; rays off the sensor are dropped).
    Traceable; the sum is the energy of the valid rays that land on the sensor."""
    xy = jnp.asarray(xy).reshape(-1, 2)
    energy = jnp.asarray(energy).reshape(-1)
    valid = jnp.asarray(valid).reshape(-1)
    h, w = sensor.shape
    pix = sensor.to_pixels(xy)
    col, row = jnp.floor(pix[:, 0]), jnp.floor(pix[:, 1])
    on = valid & (col >= 0) & (col < w) & (row >= 0) & (row < h)
    flat = jnp.where(on, row * w + col, 0).astype(jnp.int32)
    image = jnp.zeros(h * w, energy.dtype).at[flat].add(jnp.where(on, energy, 0))
    return image.reshape(h, w)


def _float64(scene):
    """The scene with every floating leaf in float64 (needs `jax_enable_x64`)."""
    out = jax.tree.map(lambda x: x.astype(jnp.float64) if eqx.is_inexact_array(x) else x, scene)
    if out.dtype != jnp.float64:
        raise ValueError("reference_image traces in float64: enable jax_enable_x64 first")
    return out


def _grinder(scene, lens, resolution):
    """The tracer's per-surface grinder tuple: analytic slopes, or maps of `resolution`."""
    g = scene.grinder
    if g is None:
        return None
    if resolution == "scene":
        return g.surfaces_for(lens)
    chosen = set(g.surfaces)
    return tuple(
        grinder_surface(g.params.for_surface(i), lens.semi_diameter[i], resolution)
        if i in chosen
        else None
        for i in range(lens.num_surfaces)
    )


def _jittered(grid, light, window, n, key):
    """The grid's rays moved to a uniform random point of their cells (stratified
    sampling: the histogram of a regular grid beats with the pixel lattice into moire),
    with the direction and energy density of `entrance_grid` for the new origins."""
    x0, x1, y0, y1 = window
    cell = jnp.asarray([(x1 - x0) / n, (y1 - y0) / n], grid.points.dtype)
    u = jr.uniform(key, grid.points.shape, grid.points.dtype, -0.5, 0.5)
    xy = (grid.points + u * cell).reshape(-1, 2)
    z = grid.rays.origins[:, 2:]
    pts = jnp.concatenate([xy, z], -1)
    if light.at_infinity:
        return Rays(pts, grid.rays.directions, grid.rays.wavelength), grid.weights.reshape(-1)
    d = pts - jnp.asarray(light.position, pts.dtype)
    r2 = jnp.sum(d * d, -1)
    return Rays(pts, d, grid.rays.wavelength), d[:, 2] / (r2 * jnp.sqrt(r2))


@eqx.filter_jit
def _block_image(lens, light, sensor, aperture, solver, grinder, window, z_plane, wl, n, rows,
                 key):  # fmt: skip
    grid = entrance_grid(light, window, n, z_plane, wl, lens.dtype, rows=rows)
    if key is None:
        rays, weights = grid.rays, grid.weights.reshape(-1)
    else:
        rays, weights = _jittered(grid, light, window, n, key)
    res = trace(lens, rays, solver, aperture=aperture, grinder=grinder)
    energy = weights * res.transmission * grid.cell_area
    return ray_histogram(res.positions[:, :2], energy, res.valid, sensor)


def reference_image(
    scene, *, oversample: int = 4, grinder_resolution: int | str | None = None,
    jitter_seed: int | None = 0, block_rays: int = 1 << 17,
) -> tuple[np.ndarray, float]:  # fmt: skip
    """The scene's image by a ray histogram in float64, and its flux before ringing.

    Args:
        scene: a `jaxbokeh.scene.Scene` (parameters set with `with_parameters`); cast to
            float64 (x64 must be enabled).
        oversample: rays per side = oversample x `scene.rays`, over the scene's window.
        grinder_resolution: None (default) evaluates the grinder's exact slope at each hit;
            an integer uses normal maps of that resolution; "scene" the scene's own maps.
        jitter_seed: each ray starts at a uniform random point of its grid cell (stratified
            sampling, `jax.random` key of this seed per block); None: at the cell centres
            (the regular grid, whose histogram shows moire against the pixels).
        block_rays: rays traced together (memory bound).

    Returns:
        (image, flux): the (H, W) float64 energy per pixel on `scene.sensor` (rung by the
        scene's FrFT order when it has an `frft` block with a number), and the sum of the
        energies of the rays that landed on the sensor (the image's sum before ringing).
    """
    if isinstance(oversample, bool) or not isinstance(oversample, int) or oversample < 1:
        raise ValueError(f"oversample must be an integer >= 1, got {oversample!r}")
    scene = _float64(scene)
    lens = scene.focused_lens()
    grinder = _grinder(scene, lens, grinder_resolution)
    light = scene.light.point_light()
    n = oversample * scene.rays
    rows = max(1, block_rays // n)
    image = jnp.zeros(scene.sensor.shape, jnp.float64)
    for a in range(0, n, rows):
        key = None if jitter_seed is None else jr.fold_in(jr.key(jitter_seed), a)
        image = image + _block_image(
            lens, light, scene.sensor, scene.aperture, scene.solver, grinder, scene.window,
            scene.z_plane, scene.wavelength_nm, n, (a, min(a + rows, n)), key,
        )  # fmt: skip
    flux = float(jnp.sum(image))
    fr = scene.frft
    if fr is not None:
        if fr.alpha is None:
            raise ValueError("reference_image: frft alpha 'auto' is measured; give a number")
        image = ringing(image, fr.alpha, pad=fr.pad)
    return np.asarray(image, np.float64), flux


def warp(image, shift_px=(0.0, 0.0), rotation_deg: float = 0.0, order: int = 3) -> np.ndarray:
    """The image's content moved by `shift_px` = (dx, dy) px (+x right, +y down) after a
    rotation by `rotation_deg` counter-clockwise as displayed, about the centre
    ((W - 1) / 2, (H - 1) / 2): content at p lands at c + R (p - c) + d. Spline of `order`
    (scipy.ndimage), zero outside; negative overshoot clipped to 0. NumPy, float64."""
    image = np.asarray(image, np.float64)
    h, w = image.shape
    t = math.radians(rotation_deg)
    c, s = math.cos(t), math.sin(t)
    # output (row, col) -> input (row, col): the inverse map p = c + R^-1 (p' - c - d)
    m = np.array([[c, s], [-s, c]])
    centre = np.array([(h - 1) / 2, (w - 1) / 2])
    moved = centre + np.array([shift_px[1], shift_px[0]], np.float64)
    offset = centre - m @ moved
    out = ndimage.affine_transform(image, m, offset, order=order, mode="constant", cval=0.0)
    return np.maximum(out, 0.0)


def srgb_codes(linear, bits: int = 8) -> np.ndarray:
    """Integer codes round((2^bits - 1) sRGB(v)) of linear values clipped to [0, 1]
    (uint8 for 8 bits, else uint16)."""
    v = np.clip(np.asarray(linear, np.float64), 0.0, 1.0)
    enc = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    top = (1 << bits) - 1
    return np.round(enc * top).astype(np.uint8 if bits <= 8 else np.uint16)


@dataclasses.dataclass(frozen=True)
class CameraModel:
    """How `degrade` photographs a clean image (see the module docstring): the range of
    the unknown peak signal (electrons), background and read noise (electrons), the
    saturated fraction of lit pixels, the largest |shift| per axis (px; drawn uniformly),
    the rotation (degrees; the sign drawn at random), the lit level (of the clean
    maximum) and the bits of the codes."""

    peak_electrons: tuple[float, float] = (2000.0, 20000.0)
    background_electrons: float = 20.0
    read_noise_electrons: float = 5.0
    saturated_fraction: float = 0.05
    max_shift_px: float = 0.5
    rotation_deg: float = 1.0
    lit_level: float = 0.05
    bits: int = 8


@dataclasses.dataclass(frozen=True)
class TargetTruth:
    """What `degrade` did, in the linear units of the fit (module docstring)."""

    exposure: float
    background: float
    shift_x_px: float
    shift_y_px: float
    rotation_deg: float
    clip: float
    peak_electrons: float
    clip_electrons: float
    gain: float
    read_noise: float
    saturated_fraction: float

    def nuisance(self) -> dict[str, float]:
        """The fit's nuisance names (`jaxbokeh.fitting.NUISANCE`) -> true values."""
        return dict(exposure=self.exposure, background=self.background,
                    shift_x_px=self.shift_x_px, shift_y_px=self.shift_y_px,
                    rotation_deg=self.rotation_deg)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class DegradedTarget:
    """A degraded photograph: the integer `codes` (H, W), the clean image after the warp
    (`warped`, energy per pixel), the noisy linear values before quantisation (`linear`)
    and the `truth`."""

    codes: np.ndarray
    warped: np.ndarray
    linear: np.ndarray
    truth: TargetTruth


def degrade(clean, rng: np.random.Generator, camera: CameraModel = CameraModel()):
    """Photograph `clean` (energy per pixel, (H, W)) with `camera` and the generator `rng`:
    returns a `DegradedTarget` (steps and units in the module docstring)."""
    clean = np.asarray(clean, np.float64)
    shift = rng.uniform(-camera.max_shift_px, camera.max_shift_px, 2)
    rotation = camera.rotation_deg * rng.choice([-1.0, 1.0])
    warped = warp(clean, shift, rotation)
    peak = float(rng.uniform(*camera.peak_electrons))
    scale = peak / float(warped.max())
    mean_e = scale * warped + camera.background_electrons
    electrons = rng.poisson(mean_e) + rng.normal(0.0, camera.read_noise_electrons, mean_e.shape)
    lit = warped > camera.lit_level * warped.max()
    clip_e = float(np.quantile(electrons[lit], 1.0 - camera.saturated_fraction))
    linear = np.clip(electrons / clip_e, 0.0, 1.0)
    truth = TargetTruth(
        exposure=scale / clip_e, background=camera.background_electrons / clip_e,
        shift_x_px=float(shift[0]), shift_y_px=float(shift[1]), rotation_deg=float(rotation),
        clip=1.0, peak_electrons=peak, clip_electrons=clip_e, gain=1.0 / clip_e,
        read_noise=camera.read_noise_electrons / clip_e,
        saturated_fraction=float(np.mean(electrons[lit] >= clip_e)),
    )  # fmt: skip
    return DegradedTarget(srgb_codes(linear, camera.bits), warped, linear, truth)
