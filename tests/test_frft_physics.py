"""jaxbokeh.fourier._physics: Fresnel diffraction as an FrFT, the ringing step, its order.

The reference is an independent Fresnel propagation in float64 NumPy: the angular spectrum
(transfer function exp(-i pi lambda z nu^2), exact for band-limited samples) on a 4x
zero-padded grid, evaluated at arbitrary output points by a direct non-uniform inverse DFT,
so it can be read both on the FrFT's output grid (k dx / cos phi) and on the pixel grid.
"""

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.special import erfc

from jaxbokeh.fourier import (
    ApertureFillWarning,
    aperture_fill,
    fresnel_alpha,
    fresnel_number,
    frft,
    frft2,
    regrid_alpha,
    ringing,
)

LAMBDA_MM = 550e-6
PITCH_MM = 2.5e-3


def soft_slit(n, half_width, sigma):
    x = np.arange(n) - n // 2
    return 0.5 * erfc((np.abs(x) - half_width) / (math.sqrt(2) * sigma))


def soft_disc(n, radius, sigma, centre=(0.0, 0.0)):
    y, x = np.mgrid[:n, :n] - n // 2
    r = np.hypot(x - centre[1], y - centre[0])
    return 0.5 * erfc((r - radius) / (math.sqrt(2) * sigma))


def fresnel_matrix(n, dx, lam, z, points, pad=4):
    """(len(points), n) operator: samples f_j at (j - n/2) dx -> Fresnel field at points (mm).

    Angular spectrum on `pad` n samples: DFT, transfer function, then the inverse DFT
    evaluated directly at the (non-uniform) output points.
    """
    m = pad * n
    nu = np.fft.fftfreq(m, dx)
    transfer = np.exp(-1j * np.pi * lam * z * nu**2)
    x0 = -(m // 2) * dx  # position of padded sample 0; the n samples sit in the middle
    dft = np.exp(-2j * np.pi * np.outer(nu, (np.arange(n) - n // 2) * dx - x0))
    idft = np.exp(2j * np.pi * np.outer(np.asarray(points) - x0, nu)) / m
    return (idft * transfer) @ dft


def z_for(alpha, n, dx=PITCH_MM, lam=LAMBDA_MM):
    return math.tan(alpha * math.pi / 2) * n * dx**2 / lam


def rel(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


# ---- Fresnel diffraction = FrFT (Eqs. (1), (2) of the module) ---------------------------


@pytest.mark.parametrize("alpha", [0.05, 0.15, 0.3])
def test_frft_is_fresnel_1d_slit(alpha):
    n = 512
    f = soft_slit(n, n / 6, 2.0)
    z = z_for(alpha, n)
    c = math.cos(alpha * math.pi / 2)
    k = np.arange(n) - n // 2
    u = fresnel_matrix(n, PITCH_MM, LAMBDA_MM, z, k * PITCH_MM / c) @ f
    ours = c * np.abs(np.asarray(frft(jnp.asarray(f), alpha))) ** 2
    ref = np.abs(u) ** 2
    assert np.max(np.abs(ours - ref)) <= 1e-10 * ref.max()
    assert rel(ours, ref) <= 1e-10
    assert ref.max() > 1.03  # the edge fringes overshoot: there is ringing to match


def test_frft2_is_fresnel_2d_disc():
    n, alpha = 128, 0.15
    f = soft_disc(n, n / 5, 2.0, centre=(3.0, -5.0))
    z = z_for(alpha, n)
    c = math.cos(alpha * math.pi / 2)
    k = np.arange(n) - n // 2
    m = fresnel_matrix(n, PITCH_MM, LAMBDA_MM, z, k * PITCH_MM / c)
    ref = np.abs(m @ f @ m.T) ** 2  # separable kernel: rows then columns
    ours = c**2 * np.abs(np.asarray(frft2(jnp.asarray(f), alpha))) ** 2
    assert rel(ours, ref) <= 1e-9


def test_ringing_matches_fresnel_on_the_pixel_grid():
    """ringing() = Fresnel intensity at the pixel centres, up to bilinear resampling."""
    n, alpha = 64, 0.15
    tex = soft_disc(n, 14.0, 2.0, centre=(2.0, -3.0))
    z = z_for(alpha, n)
    m = fresnel_matrix(n, PITCH_MM, LAMBDA_MM, z, (np.arange(n) - n // 2) * PITCH_MM)
    ref = np.abs(m @ np.sqrt(tex) @ m.T) ** 2
    out = np.asarray(ringing(jnp.asarray(tex), alpha))
    err, geometric = rel(out, ref), rel(tex, ref)
    print(f"ringing vs Fresnel {err:.2e}, geometric texture vs Fresnel {geometric:.2e}")
    assert err <= 5e-3  # bilinear interpolation of the fringes
    assert err < 0.3 * geometric  # far closer than the geometric texture


# ---- the order ----------------------------------------------------------------------


def test_alpha_formula_and_limits():
    d, fno, lam, n = 1.0, 1.4, 550.0, 512
    a = float(fresnel_alpha(d, fno, lam, n, PITCH_MM))
    assert math.isclose(
        math.tan(a * math.pi / 2), lam * 1e-6 * d * fno / (n * PITCH_MM**2), rel_tol=1e-12
    )
    nf = float(fresnel_number(d, fno, lam))
    rho = d / 2 / PITCH_MM
    assert math.isclose(nf, d / (4 * lam * 1e-6 * fno), rel_tol=1e-12)
    assert math.isclose(math.tan(a * math.pi / 2), rho**2 / (n * nf), rel_tol=1e-12)
    assert 0.05 < a < 0.3  # a thesis-sized blur lands in the thesis's range
    behind = float(fresnel_alpha(d, fno, lam, n, PITCH_MM, pupil_diameter_mm=30.0))
    front = float(fresnel_alpha(d, fno, lam, n, PITCH_MM, pupil_diameter_mm=30.0,
                                behind_focus=False))  # fmt: skip
    assert front < a < behind


def test_alpha_monotone_in_defocus_and_wavelength():
    blur = jnp.linspace(0.05, 3.0, 40)
    a_blur = np.asarray(fresnel_alpha(blur, 2.0, 550.0, 512, PITCH_MM))
    assert np.all(np.diff(a_blur) > 0)
    lam = jnp.linspace(380.0, 780.0, 41)
    a_lam = np.asarray(fresnel_alpha(1.0, 2.0, lam, 512, PITCH_MM))
    assert np.all(np.diff(a_lam) > 0)
    assert 1.3 < a_lam[-1] / a_lam[0] < 2.1  # ~ lambda for small orders
    tiny = np.asarray(fresnel_alpha(1.0, 2.0, jnp.asarray([1e-2, 1e-4, 1e-6]), 512, PITCH_MM))
    assert np.all(np.diff(tiny) < 0) and tiny[-1] < 1e-8
    assert np.all((a_blur >= 0) & (a_blur < 1))
    g = jax.grad(lambda b: fresnel_alpha(b, 2.0, 550.0, 512, PITCH_MM))(1.0)
    assert np.isfinite(g) and g > 0


def test_regrid_alpha():
    a = regrid_alpha(0.15, 512, 1024)
    assert math.isclose(math.tan(float(a) * math.pi / 2), math.tan(0.15 * math.pi / 2) / 2)
    assert float(regrid_alpha(0.15, 512, 512)) == pytest.approx(0.15, abs=1e-15)


# ---- ringing ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def disc():
    return jnp.asarray(soft_disc(64, 14.0, 1.0, centre=(1.5, -2.0)))


@pytest.mark.parametrize("alpha", [0.05, 0.15, 0.25])
def test_ringing_conserves_energy(disc, alpha):
    e = float(jnp.sum(disc))
    amp = jnp.pad(jnp.sqrt(disc), 32)  # what ringing() transforms (pad=2)
    parseval = float(jnp.sum(jnp.abs(frft2(amp, float(regrid_alpha(alpha, 64, 128)))) ** 2))
    assert abs(parseval / e - 1) <= 1e-10  # the FrFT is unitary
    raw = ringing(disc, alpha, conserve=False, crop=False)
    assert raw.shape == (128, 128)
    assert abs(float(jnp.sum(raw)) / e - 1) <= 2e-3  # the bilinear resampling alone
    out = ringing(disc, alpha)
    assert abs(float(jnp.sum(out)) / e - 1) <= 1e-6  # after conserve, cropped to 64 x 64
    assert float(jnp.min(out)) >= 0
    assert float(jnp.max(out)) > 1.005 * float(jnp.max(disc))  # edge fringes overshoot


def test_ringing_alpha_zero_is_identity(disc):
    for pad in (1, 2):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ApertureFillWarning)  # pad=1: 52 % full
            out = ringing(disc, 0.0, pad=pad)
        np.testing.assert_allclose(out, disc, rtol=0, atol=1e-14)


def test_ringing_per_wavelength_stack(disc):
    alphas = jnp.asarray([0.1, 0.15, 0.2])
    scale = jnp.asarray([1.0, 0.5, 2.0])
    out = ringing(disc * scale[:, None, None], alphas)  # (L, H, W) with (L,)
    assert out.shape == (3, 64, 64)
    np.testing.assert_allclose(out[1], 0.5 * ringing(disc, 0.15), rtol=1e-12, atol=1e-14)
    one = jax.jit(ringing)(disc, alphas)  # one texture, one order per wavelength, jitted
    np.testing.assert_allclose(one * scale[:, None, None], out, rtol=1e-12, atol=1e-14)
    assert rel(one[0], one[2]) > 1e-2  # the orders differ, so do the fringes


def test_ringing_float32(disc):
    out = ringing(disc.astype(jnp.float32), jnp.float32(0.15))
    assert out.dtype == jnp.float32
    ref = ringing(disc, 0.15)
    assert rel(out, ref) <= 1e-5


def test_ringing_gradients_match_finite_differences(disc):
    w = jnp.asarray(np.random.default_rng(0).normal(size=disc.shape))

    def loss_a(a):
        return jnp.sum(w * ringing(disc, a))

    for a0 in (0.12, 0.0):
        g = float(jax.grad(loss_a)(a0))
        h = 1e-6
        fd = float(loss_a(a0 + h) - loss_a(a0 - h)) / (2 * h)
        assert np.isfinite(g) and abs(g - fd) <= 1e-5 * max(abs(fd), 1.0), (a0, g, fd)

    tex = disc + 0.01  # strictly positive: sqrt is differentiable everywhere
    v = jnp.asarray(np.random.default_rng(1).normal(size=disc.shape))

    def loss_t(s):
        return jnp.sum(w * ringing(tex + s * v, 0.15))

    gt = jax.grad(lambda t: jnp.sum(w * ringing(t, 0.15)))(tex)
    jvp = float(jnp.sum(gt * v))
    fd = float(loss_t(1e-6) - loss_t(-1e-6)) / 2e-6
    assert abs(jvp - fd) <= 1e-6 * abs(fd)
    g0 = jax.grad(lambda t: jnp.sum(w * ringing(t, 0.15)))(jnp.where(disc > 1e-3, disc, 0.0))
    assert np.all(np.isfinite(g0))  # zero-intensity pixels: finite (zero) gradient


def test_fill_warning():
    n = 64
    full = jnp.asarray(soft_disc(n, 0.35 * n, 1.0))
    assert float(aperture_fill(full)) > 0.5
    with pytest.warns(ApertureFillWarning, match="zero-pad"):
        ringing(full, 0.15, pad=None)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ApertureFillWarning)
        ringing(full, 0.15)  # padded 2x: spans < half the FrFT grid
        ringing(jnp.asarray(soft_disc(n, 0.15 * n, 1.0)), 0.15, pad=1)  # small enough
    assert float(aperture_fill(full, (2 * n, 2 * n))) <= 0.5
