"""jaxbokeh.fourier: the FrFT against closed forms, identities and its own derivatives.

Numbers are checked in x64 (conftest); complex64 cases ask for it explicitly, and one test
runs the float32 path in a subprocess without x64 (the GPU default configuration).
"""

import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads
from scipy.special import erfc, j0, roots_legendre

from jaxbokeh.fourier import (
    candan_basis,
    centred_dft,
    centred_grid,
    centred_idft,
    closed_forms as cf,
    frft,
    frft2,
    frft_matrix,
    parity,
)
from jaxbokeh.fourier._grid import table_dtype

ALPHAS = [0.05, 0.1, 0.15, 0.2, 0.35, 0.5, 0.8, 1.0, 1.3, 1.7, -0.15, -1.3, -1.8, 3.15]
GAUSSIANS = [(1.0, 0.0, 0.0), (0.25, 0.0, 0.0), (0.6 - 0.4j, 1.2, -0.8)]


def rel(a, b):
    a, b = np.asarray(a, np.complex128), np.asarray(b, np.complex128)
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def grid(n):
    return centred_grid(n, jnp.float64)


def random_complex(n, seed=0, shape=()):
    k1, k2 = jax.random.split(jax.random.key(seed))
    shape = (*shape, n)
    return jax.lax.complex(jax.random.normal(k1, shape), jax.random.normal(k2, shape))


# ---- closed forms -------------------------------------------------------------------


@pytest.mark.parametrize("n", [256, 1024])
@pytest.mark.parametrize("g", GAUSSIANS)
def test_generalized_gaussians_complex128(n, g):
    x = grid(n)
    f = cf.gaussian(x, *g)
    errs = [rel(frft(f, a), cf.gaussian_frft(x, a, *g)) for a in ALPHAS]
    assert max(errs) <= 1e-12, errs


@pytest.mark.parametrize("n", [256, 1024])
def test_generalized_gaussians_complex64(n):
    x = grid(n)
    for g in GAUSSIANS:
        f = cf.gaussian(x, *g).astype(jnp.complex64)
        for a in ALPHAS:
            out = frft(f, jnp.float32(a))
            assert out.dtype == jnp.complex64
            assert rel(out, cf.gaussian_frft(x, float(np.float32(a)), *g)) <= 1e-6, (g, a)


def test_complex64_data_keeps_a_float64_order():
    """With x64 on, a float64 order is not rounded to float32 for complex64 data: that
    rounding alone (1.3 -> 1.29999995) turns Hermite-Gauss mode 400's eigenvalue by
    400 pi/2 x 4.8e-8 = 3e-5 rad, three times the complex64 goal."""
    x = grid(1024)
    psi = cf.hermite_gauss(400, x)
    for a in [1.3, 0.15]:
        out = frft(psi.astype(jnp.complex64), a)
        assert out.dtype == jnp.complex64
        assert rel(out, cf.hermite_gauss_frft(400, x, a)) <= 1e-6, a


def test_table_dtype_follows_the_data_and_the_order():
    """No global flag: the tables take the wider of the data's and the order's dtype."""
    assert table_dtype(jnp.complex64, jnp.float32) == np.float32
    assert table_dtype(jnp.float32) == np.float32
    assert table_dtype(jnp.complex64, jnp.float64) == np.float64
    assert table_dtype(jnp.complex128, jnp.float32) == np.float64
    assert table_dtype(jnp.complex64, jnp.int32) == np.float32  # an integer order


@pytest.mark.parametrize("n", [256, 1024])
def test_hermite_gauss_eigenfunctions(n):
    x = grid(n)
    for order in [0, 5, 20, n // 10, (4 * n) // 10]:
        psi = cf.hermite_gauss(order, x)
        assert abs(float(jnp.sum(psi**2)) / np.sqrt(n) - 1) < 1e-12  # unit norm on the grid
        for a in [0.1, 0.15, 0.2, 0.5, 1.3, -0.15]:
            err = rel(frft(psi, a), cf.hermite_gauss_frft(order, x, a))
            assert err <= 1e-12, (order, a, err)
            err32 = rel(frft(psi.astype(jnp.float32), jnp.float32(a)),
                        cf.hermite_gauss_frft(order, x, float(np.float32(a))))  # fmt: skip
            assert err32 <= 1e-6, (order, a, err32)


def soft_disc_frft(n, radius_px, sigma_px, a, nodes=6000):
    """2-D FrFT (same order on both axes) of p(r) = erfc((r - R) / (sqrt2 sigma)) / 2:
    A_phi^2 exp(i pi cot rho^2) 2 pi int_0^inf r J0(2 pi csc rho r) exp(i pi cot r^2) p dr,
    by Gauss-Legendre on [0, R + 14 sigma] (NumPy, float64), at the unique rho^2 of the grid.
    """
    s = np.sqrt(n)
    big_r, sig = radius_px / s, sigma_px / s
    phi = a * np.pi / 2
    cot, csc = 1 / np.tan(phi), 1 / np.sin(phi)
    t, w = roots_legendre(nodes)
    r_max = big_r + 14 * sig
    r, w = (t + 1) * r_max / 2, w * r_max / 2
    prof = 0.5 * erfc((r - big_r) / (np.sqrt(2) * sig)) * r * np.exp(1j * np.pi * cot * r**2) * w
    m = np.arange(n) - n // 2
    rho2 = (m[:, None] ** 2 + m[None, :] ** 2) / n
    uniq, inv = np.unique(rho2, return_inverse=True)
    vals = np.concatenate(
        [j0(2 * np.pi * csc * np.sqrt(c)[:, None] * r[None, :]) @ prof
         for c in np.array_split(uniq, max(1, uniq.size // 256))]
    )  # fmt: skip
    amp2 = 1 - 1j * cot  # A_phi^2
    out = amp2 * np.exp(1j * np.pi * cot * uniq) * 2 * np.pi * vals
    disc = 0.5 * erfc((np.sqrt(rho2 * n) - radius_px) / (np.sqrt(2) * sigma_px))
    return disc, out[inv].reshape(n, n)


@pytest.mark.parametrize("a", [0.15, -0.15, 1.3])
def test_soft_disc_radial_integral(a):
    disc, ref = soft_disc_frft(128, 32.0, 2.0, a)
    assert rel(frft2(jnp.asarray(disc), a), ref) <= 1e-9
    # two float32 passes over a pattern with a wide dynamic range (1.0e-6 seen at a = 1.3)
    assert rel(frft2(jnp.asarray(disc, jnp.float32), jnp.float32(a)), ref) <= 2e-6


@pytest.mark.slow
def test_soft_disc_radial_integral_512():
    disc, ref = soft_disc_frft(512, 128.0, 2.0, 0.15, nodes=12000)
    assert rel(frft2(jnp.asarray(disc), 0.15), ref) <= 1e-9


# ---- identities -----------------------------------------------------------------------


def test_integer_orders_are_exact():
    x = random_complex(256, shape=(3,))
    dft = jnp.fft.fftshift(jnp.fft.fft(jnp.fft.ifftshift(x, -1)), -1) / 16.0
    assert rel(centred_dft(x), dft) < 1e-15
    assert rel(centred_idft(centred_dft(x)), x) < 1e-15
    for method in ["chirp", "matrix"]:
        assert rel(frft(x, 0.0, method=method), x) == 0
        assert rel(frft(x, 1.0, method=method), dft) < 1e-14
        assert rel(frft(x, 2.0, method=method), parity(x)) == 0
        assert rel(frft(x, -1.0, method=method), centred_idft(x)) < 1e-14
        assert rel(frft(x, 4.0, method=method), x) == 0
    assert rel(parity(x)[..., 1:], x[..., :0:-1]) == 0 and rel(parity(x)[..., 0], x[..., 0]) == 0
    assert rel(frft(x, 1.0, method="direct"), dft) < 1e-13


def test_additivity_reversibility_unitarity():
    x = grid(512)
    f = cf.gaussian(x, 0.5, 0.7, -1.1)  # sigma ~ 13 px
    for a, b in [(0.07, 0.08), (0.15, -0.35), (0.9, 0.6), (-1.2, 1.45), (0.2, 1.9)]:
        assert rel(frft(frft(f, a), b), frft(f, a + b)) <= 1e-12, (a, b)
        assert rel(frft(frft(f, a), -a), f) <= 1e-12, a
        assert abs(float(jnp.linalg.norm(frft(f, a)) / jnp.linalg.norm(f)) - 1) <= 1e-13


def test_shift_and_modulation_theorems():
    x = grid(256)
    x0, nu0 = 0.9, -0.6
    u = np.asarray(x)
    for a in [0.15, 0.6, 1.3, -0.15]:
        phi = a * np.pi / 2
        s, c = np.sin(phi), np.cos(phi)
        shifted = frft(cf.gaussian(x, 0.8, x0), a)
        expect = np.exp(1j * np.pi * x0**2 * s * c - 2j * np.pi * u * x0 * s)
        expect = expect * cf.gaussian_frft(x - x0 * c, a, 0.8)
        assert rel(shifted, expect) <= 1e-12
        mod = frft(cf.gaussian(x, 0.8, 0.0, nu0), a)
        expect = np.exp(-1j * np.pi * nu0**2 * s * c + 2j * np.pi * u * nu0 * c)
        expect = expect * cf.gaussian_frft(x - nu0 * s, a, 0.8)
        assert rel(mod, expect) <= 1e-12


def test_real_input_symmetry_and_batching():
    x = grid(128)
    f = cf.hermite_gauss(3, x) + cf.hermite_gauss(8, x - 0.3)
    for a in [0.15, 0.7, -1.6]:
        assert rel(frft(f, -a), jnp.conj(frft(f, a))) <= 1e-13
    batch = jnp.stack([cf.gaussian(x, 1.0, x0) for x0 in (-1.0, 0.0, 1.5)])
    batch = jnp.stack([batch, 2 * batch])  # (2, 3, 128)
    out = frft(batch, 0.15)
    ref = jnp.stack([jnp.stack([frft(b, 0.15) for b in bb]) for bb in batch])
    assert rel(out, ref) <= 1e-14
    assert rel(frft(jnp.moveaxis(batch, -1, 0), 0.15, axis=0), jnp.moveaxis(out, -1, 0)) == 0


def test_frft2_is_frft_along_both_axes():
    x = grid(128)
    img = cf.gaussian(x, 0.7, 0.4)[:, None] * cf.gaussian(x, 1.3, -0.2, 0.5)[None, :]
    img = jnp.stack([img, img.T])
    for ay, ax in [(0.15, 0.15), (0.3, -0.2), (1.0, 0.15), (0.0, 2.0)]:
        sep = frft(frft(img, ax, axis=-1), ay, axis=-2)
        assert rel(frft2(img, (ay, ax)), sep) <= 1e-14
    assert rel(frft2(img, 0.2), frft2(img, (0.2, 0.2))) == 0
    assert rel(frft2(img, 0.2, method="matrix"), frft2(img, 0.2)) <= 1e-12


def test_matrix_backend_is_the_same_operator():
    x = random_complex(64, seed=3)  # even a white-noise input: same linear map
    for a in [0.15, 0.5, 1.3, -0.15]:
        m = frft_matrix(64, a, jnp.complex128)
        assert rel(m @ x, frft(x, a)) <= 1e-13
        assert rel(frft(x, a, method="matrix"), frft(x, a)) <= 1e-13
    m32 = frft_matrix(64, jnp.float32(0.15), jnp.complex64)
    assert m32.dtype == jnp.complex64
    assert rel(frft(x.astype(jnp.complex64), jnp.float32(0.15), method="matrix"),
               frft(x, float(np.float32(0.15)))) <= 1e-6  # fmt: skip


def test_direct_sampling_aliases_at_small_orders():
    """The thesis's same-grid kernel sampling: fine at a = 1.3, fully aliased at 0.15."""
    x = grid(256)
    f = cf.gaussian(x, 0.25)  # sigma = 2 / sqrt(2 pi) in x units: a smooth, centred blob
    ref = cf.gaussian_frft(x, 0.15, 0.25)
    assert rel(frft(f, 0.15, method="direct"), ref) > 1.0
    assert rel(frft(f, 0.15), ref) <= 1e-13
    assert rel(frft(f, 1.3, method="direct"), cf.gaussian_frft(x, 1.3, 0.25)) <= 1e-12
    # 4-fold linear oversampling removes the aliasing but leaves the interpolation error
    err4 = rel(frft(f, 0.15, method="direct", oversample=4), ref)
    assert 1e-6 < err4 < 1e-2


def test_candan_dfrft_unitary_but_not_fresnel():
    n = 128
    v, k = candan_basis(n)
    assert np.abs(v.T @ v - np.eye(n)).max() < 1e-12
    assert sorted(k) == sorted([*range(n - 1), n])
    x = random_complex(n, seed=5)
    dft = centred_dft(x)
    assert rel(frft(x, 1.0, method="dfrft"), dft) < 1e-12
    a, b = 0.15, 0.4
    fa = frft(x, a, method="dfrft")
    assert abs(float(jnp.linalg.norm(fa) / jnp.linalg.norm(x)) - 1) < 1e-13
    assert rel(frft(fa, b, method="dfrft"), frft(x, a + b, method="dfrft")) < 1e-12
    g = grid(n)
    err = rel(frft(cf.gaussian(g, 0.25), 0.15, method="dfrft"), cf.gaussian_frft(g, 0.15, 0.25))
    assert err > 1e-5  # discrete Hermite-Gauss vectors are not the continuous ones


# ---- derivatives --------------------------------------------------------------------


def _order_jvp(fun, a):
    return jax.jvp(fun, (jnp.asarray(a),), (jnp.asarray(1.0),))[1]


@pytest.mark.parametrize("a", [0.0, 0.15, -0.15, 0.5, 1.0, 1.3, 2.0])
def test_order_derivative_matches_closed_form(a):
    x = grid(256)
    g = (0.6 - 0.4j, 1.2, -0.8)
    f = cf.gaussian(x, *g)
    d_num = _order_jvp(lambda s: frft(f, s), a)
    if a % 2 == 0:  # closed form singular at even orders: use the Hermite-Gauss generator
        psi = cf.hermite_gauss(7, x)
        d_num = _order_jvp(lambda s: frft(psi, s), a)
        d_ref = _order_jvp(lambda s: cf.hermite_gauss_frft(7, x, s), a)
    else:
        d_ref = _order_jvp(lambda s: cf.gaussian_frft(x, s, *g), a)
    assert rel(d_num, d_ref) <= 1e-10, a


def test_order_gradient_against_finite_differences():
    x = grid(256)
    f = cf.gaussian(x, 0.6 - 0.4j, 1.2, -0.8)
    weight = jnp.exp(-((x - 0.5) ** 2))

    def loss(a):
        return jnp.sum(weight * jnp.abs(frft2(f[:, None] * f[None, ::-1], a)) ** 2)

    for a in [0.1, 0.15, 1.3, -0.15]:
        h = 1e-5
        fd = (loss(a + h) - loss(a - h)) / (2 * h)
        assert abs(float(jax.grad(loss)(a)) - float(fd)) <= 1e-7 * (1 + abs(float(fd)))
    assert jnp.isfinite(jax.grad(loss)(0.0))


def test_input_vjp_is_the_adjoint():
    """F^a is unitary with adjoint F^-a; JAX's VJP of a linear map is M^T ct."""
    x = grid(256)
    f = cf.gaussian(x, 1.3, -0.4)
    ct = cf.gaussian(x, 0.7, 0.8, 0.3)
    for a in [0.15, 1.3, -0.6]:
        _, vjp = jax.vjp(lambda z, a=a: frft(z, a), f)
        assert rel(vjp(ct)[0], jnp.conj(frft(jnp.conj(ct), -a))) <= 1e-12


def test_check_grads():
    x = grid(16)
    f = cf.gaussian(x, 1.0, 0.3)
    check_grads(lambda z, a: frft(z, a), (f, 0.15), order=1, modes=["fwd", "rev"], eps=1e-6)
    check_grads(lambda a: frft2(f[:, None] * f[None, :], a), (1.3,), order=1, eps=1e-6)


@pytest.mark.slow
def test_check_grads_second_order():
    f = cf.gaussian(grid(16), 1.0, 0.3)
    # eps 1e-6: the default 1e-4 leaves ~3e-5 of finite-difference truncation at order 2
    check_grads(lambda z, a: frft(z, a), (f, 0.15), order=2, modes=["fwd", "rev"], eps=1e-6)


def test_traced_order_jit_and_vmap():
    x = grid(128)
    f = cf.gaussian(x, 0.9, 0.2)
    alphas = jnp.asarray([-1.7, -0.15, 0.0, 0.15, 0.5, 1.0, 1.6, 2.0])
    batched = jax.vmap(lambda a: frft(f, a))(alphas)
    for a, out in zip(alphas, batched, strict=True):
        assert rel(out, frft(f, float(a))) <= 1e-14


def test_float32_without_x64():
    """The GPU default (x64 off): float32 tables with double-word phases keep ~3e-7."""
    code = textwrap.dedent(
        """
        import jax, jax.numpy as jnp, numpy as np
        from jaxbokeh.fourier import frft, centred_grid
        n = 1024
        x = centred_grid(n, jnp.float32)
        f = jnp.exp(-jnp.pi * (x - 1.0) ** 2)
        errs = []
        for a in [0.15, 1.3, -0.15]:
            a = float(np.float32(a))
            u = np.asarray(x, np.float64)
            phi = a * np.pi / 2
            cot, csc = 1 / np.tan(phi), 1 / np.sin(phi)
            den = 1 - 1j * cot
            ref = np.exp(1j * np.pi * cot * u**2 - np.pi + np.pi * (1 - 1j * u * csc) ** 2 / den)
            out = np.asarray(frft(f, jnp.float32(a)), np.complex128)
            errs.append(np.linalg.norm(out - ref) / np.linalg.norm(ref))
        assert jnp.zeros(1).dtype == jnp.float32
        print(max(errs))
        """
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert float(res.stdout.split()[-1]) <= 1e-6


def test_host_devices_do_not_change_the_result():
    """XLA:CPU runs an FFT on one core, so the chirp rows can be shared out over host
    devices (`devices`); the blocks keep their shape, so 1 and 3 devices agree bitwise in
    the values and the gradient in x (d/dalpha, a sum over rows, to rounding), and a vmap
    over per-wavelength orders goes through the sharding."""
    code = textwrap.dedent(
        """
        import os
        os.environ["XLA_FLAGS"] = "--xla_force_host_platform_device_count=3"
        import jax, jax.numpy as jnp, numpy as np
        jax.config.update("jax_enable_x64", True)
        from jaxbokeh.fourier import frft, frft2
        assert jax.local_device_count() == 3
        rng = np.random.default_rng(1)
        x = rng.standard_normal((2, 64, 64)) + 1j * rng.standard_normal((2, 64, 64))
        w = jnp.asarray(rng.uniform(0.5, 1.5, x.shape))
        for dt in (jnp.complex64, jnp.complex128):
            z = jnp.asarray(x, dt)
            runs = []
            for dev in (1, 3):
                def loss(z, a, dev=dev):
                    out = frft2(z, a, block_elems=256, devices=dev)
                    return jnp.sum(w * jnp.abs(out) ** 2)
                g = jax.grad(loss, argnums=(0, 1))(z, 0.15)
                one = frft(z, 1.3, axis=1, block_elems=256, devices=dev)
                runs.append([frft2(z, -0.3, block_elems=256, devices=dev), one, *g])
            for other in runs[1:]:
                for a, b in zip(runs[0][:3], other[:3], strict=True):
                    assert np.array_equal(np.asarray(a), np.asarray(b))
                # d/dalpha sums the rows' contributions: per device, then across devices
                tol = 1e-5 if dt == jnp.complex64 else 1e-12
                np.testing.assert_allclose(other[3], runs[0][3], rtol=tol)
        alphas = jnp.asarray([0.1, 0.15, 0.2])  # a vmap over the orders, through shard_map
        stack = jax.vmap(lambda a: frft2(z, a, block_elems=256, devices=None))(alphas)
        for a, out in zip(alphas, stack, strict=True):
            ref = frft2(z, a, block_elems=256)
            np.testing.assert_allclose(out, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        print("ok")
        """
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split()[-1] == "ok"


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="even"):
        frft(jnp.ones(7), 0.5)
    with pytest.raises(ValueError, match="scalar"):
        frft(jnp.ones(8), jnp.ones(2))
    with pytest.raises(ValueError, match="method"):
        frft(jnp.ones(8), 0.5, method="nope")
    with pytest.raises(ValueError, match="pair"):
        frft2(jnp.ones((8, 8)), jnp.ones(3))
    with pytest.raises(ValueError, match="devices"):
        frft2(jnp.ones((8, 8)), 0.5, devices=0)
