"""The observation model (resampling, blur, response, binning) and the noise model against
closed forms, NumPy and central differences, in float64."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbokeh.fitting import (
    Observation,
    bin_image,
    encode_response,
    estimate_noise,
    gaussian_blur,
    noise_sigma,
    observe,
    resample,
    saturation_mask,
    srgb_decode,
    srgb_encode,
)
from jaxbokeh.render import Sensor


def _blob(n=32, seed=0):
    """A smooth asymmetric image, zero near its border."""
    y, x = np.mgrid[0:n, 0:n].astype(float)
    c = (n - 1) / 2
    img = np.exp(-((x - c - 3) ** 2 + (y - c + 2) ** 2) / 18.0)
    img += 0.5 * np.exp(-((x - c + 4) ** 2 + (y - c - 1) ** 2) / 8.0)
    img[np.hypot(x - c, y - c) > n / 2 - 3] = 0
    return img


def test_integer_shift_is_roll():
    img = _blob()
    out = resample(jnp.asarray(img), Observation(shift_x_px=3.0, shift_y_px=-2.0), img.shape)
    np.testing.assert_array_equal(np.asarray(out), np.roll(img, (-2, 3), axis=(0, 1)))


def test_rotation_90_is_rot90():
    img = _blob()
    out = resample(jnp.asarray(img), Observation(rotation_deg=90.0), img.shape)
    np.testing.assert_allclose(np.asarray(out), np.rot90(img), atol=1e-12)


@pytest.mark.parametrize("scale", [0.8, 1.25])
def test_resample_conserves_flux_under_scale(scale):
    n = 48
    y, x = np.mgrid[0:n, 0:n].astype(float)
    img = np.exp(-((x - 23.5) ** 2 + (y - 23.0) ** 2) / (2 * 4.0**2))
    out = resample(jnp.asarray(img), Observation(scale=scale, shift_x_px=0.3), (n, n))
    assert float(jnp.sum(out)) == pytest.approx(img.sum(), rel=2e-4)


def test_blur_of_a_delta_is_the_sampled_gaussian():
    n, sigma = 41, 2.3
    img = np.zeros((n, n))
    img[20, 20] = 1.0
    out = np.asarray(gaussian_blur(jnp.asarray(img), sigma))
    k = np.arange(-20, 21)
    g = np.exp(-(k**2) / (2 * sigma**2))
    g /= g.sum()
    np.testing.assert_allclose(out, np.outer(g, g), rtol=1e-12, atol=1e-15)
    assert out.sum() == pytest.approx(1.0, abs=1e-12)


def test_blur_zero_is_the_identity_and_differentiable():
    img = jnp.asarray(_blob())
    np.testing.assert_array_equal(np.asarray(gaussian_blur(img, 0.0)), np.asarray(img))
    grad = jax.grad(lambda s: jnp.sum(gaussian_blur(img, s) * img))(0.0)
    assert np.isfinite(grad) and grad == 0.0


def test_srgb_encode_matches_the_iec_formula():
    x = np.array([0.0, 0.001, 0.0031308, 0.01, 0.18, 0.5, 1.0])
    ref = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(np.asarray(srgb_encode(jnp.asarray(x))), ref, rtol=1e-14)
    assert float(srgb_encode(jnp.asarray(0.18))) == pytest.approx(0.46135612950044164, rel=1e-12)
    np.testing.assert_allclose(np.asarray(srgb_decode(srgb_encode(jnp.asarray(x)))), x,
                               rtol=1e-12, atol=1e-15)  # fmt: skip
    for response in ("srgb", "gamma"):
        grad = jax.grad(lambda v, r=response: encode_response(v, r, 2.2))
        assert np.isfinite(float(grad(0.0))) and np.isfinite(float(grad(1e-12)))


def test_bin_averages_blocks():
    img = np.arange(36.0).reshape(6, 6)
    ref = img.reshape(3, 2, 3, 2).mean(axis=(1, 3))
    np.testing.assert_array_equal(np.asarray(bin_image(jnp.asarray(img), 2)), ref)


_NAMES = ("exposure", "background", "shift_x_px", "shift_y_px", "rotation_deg", "scale",
          "blur_px")  # fmt: skip
_AT = dict(exposure=1.7, background=0.02, shift_x_px=0.37, shift_y_px=-0.61, rotation_deg=7.0,
           scale=1.08, blur_px=1.3)  # fmt: skip


@pytest.mark.parametrize("response", ["linear", "srgb", "gamma"])
def test_observe_gradients_match_central_differences(response):
    img = jnp.asarray(_blob(24) * 0.3)
    sensor = Sensor((24, 24), 0.01)

    @jax.jit
    def f(values):
        return observe(img, Observation(**values), sensor=sensor, target_shape=(20, 22),
                       target_pitch_mm=0.011, response=response)  # fmt: skip

    g = jax.jacfwd(f)(dict(_AT))
    for name in _NAMES:
        h = 1e-6
        up, dn = dict(_AT), dict(_AT)
        up[name] += h
        dn[name] -= h
        fd = (np.asarray(f(up)) - np.asarray(f(dn))) / (2 * h)
        np.testing.assert_allclose(np.asarray(g[name]), fd, rtol=1e-5, atol=1e-7, err_msg=name)


def test_observe_default_grid_is_the_render():
    img = jnp.asarray(_blob())
    out = observe(img, Observation(exposure=2.0, background=0.1), sensor=Sensor((32, 32), 0.01))
    np.testing.assert_array_equal(np.asarray(out), 2.0 * np.asarray(img) + 0.1)


def _poisson_gaussian(gain, read, bg, seed=0, n=160):
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:n, 0:n].astype(float)
    c = (n - 1) / 2
    signal = 4000.0 * np.exp(-((x - c) ** 2 + (y - c) ** 2) / (2 * 30.0**2))
    signal[np.hypot(x - c, y - c) > 55] = 0
    counts = rng.poisson(signal / gain) * gain
    return counts + bg + rng.normal(0, read, signal.shape), signal


def test_noise_estimate_recovers_gain_and_read_noise():
    target, _ = _poisson_gaussian(gain=2.5, read=6.0, bg=100.0)
    est = estimate_noise(target)
    assert est.gain_estimated
    assert est.background == pytest.approx(100.0, abs=0.5)
    assert est.read_noise == pytest.approx(6.0, rel=0.06)
    assert est.gain == pytest.approx(2.5, rel=0.1)


def test_noise_gain_falls_back_when_flat():
    rng = np.random.default_rng(1)
    est = estimate_noise(10.0 + rng.normal(0, 2.0, (64, 64)))
    assert not est.gain_estimated and est.gain == 0.0
    assert est.read_noise == pytest.approx(2.0, rel=0.1)


def test_noise_sigma_encoded_propagates_and_quantises():
    lin = np.full((8, 8), 0.2)
    target = np.round(np.asarray(srgb_encode(jnp.asarray(lin))) * 255) / 255
    from jaxbokeh.fitting import NoiseEstimate

    est = NoiseEstimate(background=0.0, read_noise=0.01, gain=0.0, gain_estimated=False)
    s = noise_sigma(target, est, response="srgb")
    v = float(srgb_decode(jnp.asarray(target[0, 0])))
    slope = float(jax.grad(srgb_encode)(v))
    expect = np.sqrt((slope * 0.01) ** 2 + 1 / (12 * 255**2))
    np.testing.assert_allclose(s, expect, rtol=2e-3)


def test_saturation_mask():
    t = np.zeros((10, 10))
    t[:2, :] = 1.0
    t[5, 5] = np.nan
    m = saturation_mask(t, None)
    assert not m[:2].any() and not m[5, 5] and m.sum() == 79
    m = saturation_mask(t, 2.0)
    assert m[:2].all() and not m[5, 5]
