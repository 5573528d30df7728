"""Synthetic photographs of the fit-recovery study (`jaxbokeh.study.reference_image`,
`degrade`): the ray histogram conserves the traced flux and agrees with the triangle
rasterizer of `render_scene` (another path, close results); the camera's noise has the
Poisson-Gaussian variance it states, saturates the stated fraction and moves the image by
the stated shift and rotation."""

import math
import pathlib
import re

import jax.numpy as jnp
import numpy as np
import pytest
from scipy import ndimage

import jaxbokeh as jb
from jaxbokeh.render import Sensor, entrance_grid
from jaxbokeh.scene import render_scene
from jaxbokeh.study import (
    CameraModel,
    degrade,
    ray_histogram,
    reference_image,
    srgb_codes,
    warp,
)
from jaxbokeh.trace import trace

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs" / "fit" / "recovery" / "canon_rf50_hex.yaml"


@pytest.fixture(scope="module")
def small_scene(tmp_path_factory):
    """The Canon RF 50 recovery scene (hexagonal iris, grinder) at 32 px, 24^2 rays, 64^2
    normal maps, without the FrFT (the histogram's flux is checked before ringing)."""
    text = CONFIG.read_text()
    lens = (CONFIG.parent / re.search(r"^lens: (.*)$", text, re.M)[1]).resolve()
    text = re.sub(r"^lens: .*$", f"lens: {lens}", text, flags=re.M)
    text = re.sub(r"^sensor: .*$", "sensor: {pixels: 32}", text, flags=re.M)
    text = re.sub(r"^rays: .*$", "rays: 24", text, flags=re.M)
    text = re.sub(r"^frft: .*\n", "", text, flags=re.M)
    text = re.sub(r"resolution: \d+", "resolution: 64", text)
    path = tmp_path_factory.mktemp("scene") / "small.yaml"
    path.write_text(text)
    scene = jb.load_scene(path, dtype=jnp.float64)
    assert scene.frft is None and scene.sensor.shape == (32, 32) and scene.rays == 24
    return scene


def test_histogram_against_numpy():
    """The histogram equals NumPy's histogram2d of the same rays over the pixel edges."""
    rng = np.random.default_rng(1)
    sensor = Sensor((12, 20), 0.05, (0.1, -0.2))
    xy = rng.uniform([-0.7, -0.6], [0.9, 0.3], (5000, 2))  # some off the sensor
    energy = rng.uniform(0.5, 2.0, 5000)
    valid = rng.uniform(size=5000) < 0.8
    got = np.asarray(ray_histogram(jnp.asarray(xy), jnp.asarray(energy), valid, sensor))
    left, right, bottom, top = sensor.extent()
    ok = valid & (xy[:, 0] >= left) & (xy[:, 0] < right) & (xy[:, 1] > bottom)
    ok &= xy[:, 1] <= top
    edges = [(-top, -bottom), (left, right)]
    want, _, _ = np.histogram2d(-xy[ok, 1], xy[ok, 0], bins=(12, 20), range=edges,
                                weights=energy[ok])  # fmt: skip
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert got.sum() == pytest.approx(energy[ok].sum(), rel=1e-12)


def test_reference_conserves_traced_flux(small_scene):
    """Without FrFT the histogram sums to the energy of the valid rays that land on the
    sensor, each w T A_cell, traced here in one piece (the reference traces in blocks)."""
    s = small_scene
    image, flux = reference_image(s, oversample=2, grinder_resolution="scene", jitter_seed=None,
                                  block_rays=768)  # fmt: skip
    lens = s.focused_lens()
    n = 2 * s.rays
    grid = entrance_grid(s.light.point_light(), s.window, n, s.z_plane, s.wavelength_nm,
                         jnp.float64)  # fmt: skip
    res = trace(lens, grid.rays, s.solver, aperture=s.aperture,
                grinder=s.grinder.surfaces_for(lens))  # fmt: skip
    energy = np.asarray(grid.weights).reshape(-1) * np.asarray(res.transmission)
    energy = energy * float(grid.cell_area)
    left, right, bottom, top = s.sensor.extent()
    x, y = np.asarray(res.positions[:, 0]), np.asarray(res.positions[:, 1])
    on = np.asarray(res.valid) & (x >= left) & (x < right) & (y > bottom) & (y <= top)
    assert on.sum() > 0.5 * n * n
    assert flux == pytest.approx(energy[on].sum(), rel=1e-9)
    assert image.sum() == pytest.approx(flux, rel=1e-12)
    assert image.dtype == np.float64


def test_reference_agrees_with_raster(small_scene):
    """Histogram of 4 x 24 rays per side with analytic grinder slopes against the triangle
    raster of as many rays through the normal maps: total flux within 3% (the raster drops
    the triangles that straddle the aperture edge: 2.5% at 96, 6% at 24 rays per side) and
    the images, blurred by 1.5 px, within 10% in L1 (the histogram's sampling noise, the
    maps' interpolation)."""
    ref, flux = reference_image(small_scene, oversample=4)
    ras = np.asarray(render_scene(small_scene, rays=4 * small_scene.rays)[0])
    assert flux == pytest.approx(ras.sum(), rel=0.03)
    a, b = ndimage.gaussian_filter(ref, 1.5), ndimage.gaussian_filter(ras, 1.5)
    assert np.abs(a - b).sum() / b.sum() < 0.10
    # and not trivially: a shifted raster is far off in the same measure
    c = ndimage.gaussian_filter(np.roll(ras, 3, axis=1), 1.5)
    assert np.abs(a - c).sum() / b.sum() > 0.2


def test_noise_is_poisson_gaussian():
    """Flat patches at 16 levels: var(v) = gain mean(v) + read_noise^2 in linear units
    (gain = 1 / clip_e), the slope to 3% and the intercept's root to 15%."""
    levels = np.linspace(0.0, 1.0, 16)
    clean = np.repeat(levels, 128)[:, None] * np.ones((1, 128))  # (2048, 128) stripes
    camera = CameraModel(peak_electrons=(3000.0, 3000.0), background_electrons=30.0,
                         read_noise_electrons=8.0, saturated_fraction=0.0, max_shift_px=0.0,
                         rotation_deg=0.0)  # fmt: skip
    out = degrade(clean, np.random.default_rng(3), camera)
    t = out.truth
    assert t.gain == pytest.approx(1 / t.clip_electrons)
    v = out.linear.reshape(16, 128, 128)[:, 2:-2]  # rows away from the stripe edges
    means, variances = [], []
    for patch in v:
        patch = patch[patch < 1.0]
        means.append(patch.mean())
        variances.append(patch.var())
    slope, intercept = np.polyfit(means, variances, 1)
    assert slope == pytest.approx(t.gain, rel=0.03)
    assert math.sqrt(max(intercept, 0.0)) == pytest.approx(t.read_noise, rel=0.15)
    assert np.mean(v[0]) == pytest.approx(t.background, rel=0.02)


def _disc(n=96, radius=30.0):
    y, x = np.mgrid[:n, :n] - (n - 1) / 2
    r = np.hypot(x, y)
    return np.clip(radius + 0.5 - r, 0, 1) * (1 + 0.3 * np.cos(r / 2.0))


def test_saturated_fraction_and_codes():
    """About 5% of the lit pixels clip (linear 1, code 255; a few more round to 255);
    codes are the sRGB curve."""
    clean = _disc()
    out = degrade(clean, np.random.default_rng(7))
    lit = out.warped > 0.05 * out.warped.max()
    frac = np.mean(out.linear[lit] >= 1.0)
    assert frac == pytest.approx(0.05, abs=0.01)
    assert out.truth.saturated_fraction == pytest.approx(frac)
    assert np.all(out.codes[out.linear >= 1.0] == 255)
    # rounding also takes the pixels within half a code of the clip to 255
    assert frac <= np.mean(out.codes[lit] == 255) < frac + 0.03
    assert out.codes.dtype == np.uint8
    codes = srgb_codes(np.array([0.0, 0.0031308, 0.5, 1.0, 2.0]))
    np.testing.assert_array_equal(codes, [0, 10, 188, 255, 255])
    again = degrade(clean, np.random.default_rng(7))
    np.testing.assert_array_equal(again.codes, out.codes)
    assert 2000.0 <= out.truth.peak_electrons <= 20000.0
    lin = out.truth.exposure * out.warped + out.truth.background  # the truth explains it
    sel = lit & (out.linear < 1.0)
    assert np.median(out.linear[sel] / lin[sel]) == pytest.approx(1.0, abs=0.01)


def _centroid(img):
    y, x = np.mgrid[: img.shape[0], : img.shape[1]]
    return np.array([(x * img).sum(), (y * img).sum()]) / img.sum()


def test_warp_shift_and_rotation():
    """A blob's centroid moves by the shift; off the centre it turns by the rotation,
    counter-clockwise as displayed (rows down): x' = c + cos t dx + sin t dy,
    y' = c - sin t dx + cos t dy."""
    n = 64
    y, x = np.mgrid[:n, :n]
    blob = np.exp(-((x - 44.0) ** 2 + (y - 25.0) ** 2) / (2 * 3.0**2))
    c0 = _centroid(blob)
    moved = _centroid(warp(blob, (0.3, -0.2)))
    np.testing.assert_allclose(moved - c0, [0.3, -0.2], atol=2e-3)
    t = math.radians(20.0)
    d = c0 - (n - 1) / 2
    want = (n - 1) / 2 + np.array([math.cos(t) * d[0] + math.sin(t) * d[1],
                                   -math.sin(t) * d[0] + math.cos(t) * d[1]])  # fmt: skip
    np.testing.assert_allclose(_centroid(warp(blob, (0.0, 0.0), 20.0)), want, atol=2e-2)
    soft = ndimage.gaussian_filter(_disc(), 1.5)  # no spline overshoot clipped at a hard edge
    out = degrade(soft, np.random.default_rng(2))
    assert abs(out.truth.rotation_deg) == 1.0
    assert max(abs(out.truth.shift_x_px), abs(out.truth.shift_y_px)) <= 0.5
    np.testing.assert_allclose(
        _centroid(out.warped) - _centroid(soft),
        [out.truth.shift_x_px, out.truth.shift_y_px], atol=5e-3,
    )  # fmt: skip
