"""Ozaktas et al. (1996) fractional Fourier transform: chirp multiply, convolve, multiply.

H. M. Ozaktas, O. Arikan, M. A. Kutay, G. Bozdagi, "Digital computation of the fractional
Fourier transform", IEEE Trans. Signal Process. 44(9), 2141-2150 (1996).

With phi = a pi / 2 and cot phi = csc phi - tan(phi/2), the kernel of

    F^a f(u) = A_phi int exp(i pi (cot phi (x^2 + u^2) - 2 csc phi x u)) f(x) dx,
    A_phi = sqrt(1 - i cot phi) = exp(i (phi/2 - pi/4)) / sqrt(sin phi)    (0 < phi < pi)

factors into exp(-i pi tan(phi/2) u^2) [exp(i pi csc phi (.)^2) * (exp(-i pi tan(phi/2) x^2) f)].
Sampled at spacing 1/(2 sqrt N), the product inside the convolution is band limited below
the sampling rate for 0.5 <= a <= 1.5 (|csc phi| <= sqrt 2) whenever f lies in the
Wigner circle of diameter sqrt N, so the Riemann sum is exact up to that confinement.

Implementation (per row, length N):

* every order is reduced to the core range with exact index additivity,
  F^a = F^(1 + beta) F^(k - 1), k in {0, 1, 2, 3}, |beta| <= 1/2 (`reduce_order`). The bokeh orders
  |a| < 0.5 use k = 0: F^a = F^(a+1) F^(-1), so their large chirps are never sampled;
* the 2x band-limited interpolation needs the spectrum of y = F^(k-1) x, which is F^k x:
  for k = 0 it is x itself, so the reduction is free. Even half-samples are y, odd ones
  the half-sample shift of y (one length-N IFFT; the Nyquist bin, split in two halves,
  vanishes there);
* the convolution is split in its even and odd input phases (polyphase), so only the
  output samples that survive the 2x decimation are computed: two length-2N linear
  convolutions, i.e. three length-2N FFTs, instead of one length-4N FFT pair;
* at integer orders (beta == 0) the exact result F^k x is returned; the derivatives (in x
  and in the order) still come from the chirp pipeline, so d/da is continuous through 0.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex, Float

from jaxbokeh.fourier._grid import (
    centred_dft,
    centred_idft,
    check_length,
    complex_dtype,
    parity,
    table_dtype,
)
from jaxbokeh.fourier._phases import coefficients, turns

__all__ = ["chirp_frft", "reduce_order"]

BLOCK_ELEMS = 8192  # samples per row block (see `_by_row_blocks`)


def reduce_order(alpha) -> tuple[Array, Array]:
    """Split a into (k, beta) with F^a = F^(1 + beta) F^(k - 1), k in {0, 1, 2, 3}.

    beta = a - K for the nearest integer K (so beta in [-0.5, 0.5) is exact, no rounding
    of a + 1), k = K mod 4; k carries no derivative and d beta / da = 1.
    """
    big = jnp.floor(alpha + 0.5)
    return jnp.mod(big, 4).astype(jnp.int32), alpha - big


def _start(k: Array, x: Complex[Array, "... n"]) -> tuple[Array, Array]:
    """(y, Y) = (F^(k-1) x, F^k x), one length-N FFT whichever the branch."""
    branches = (
        lambda x: (centred_idft(x), x),
        lambda x: (x, centred_dft(x)),
        lambda x: (centred_dft(x), parity(x)),
        lambda x: (parity(x), centred_idft(x)),
    )
    return jax.lax.switch(k, branches, x)


def _half_shift(spectrum: Complex[Array, "... n"]) -> Array:
    """Band-limited samples at n + 1/2 of the signal whose centred spectrum is given."""
    n = spectrum.shape[-1]
    k = np.arange(n) - n // 2
    w = np.where(k == -n // 2, 0.0, np.exp(1j * np.pi * k / n))  # Nyquist: cos(pi (n+1/2)) = 0
    return centred_idft(spectrum * jnp.asarray(w, spectrum.dtype))


def _phase(theta: Float[Array, " m"], r=1.0) -> Array:
    """r exp(i theta), real inputs of one dtype (no mixed-dtype promotion)."""
    return jax.lax.complex(r * jnp.cos(theta), r * jnp.sin(theta))


def _tables(n: int, beta: Array, cdtype) -> tuple[Array, ...]:
    """Chirps and kernel spectra of the core at order 1 + beta, in `table_dtype`.

    Phases are 2 pi coef j^2 / (8N) on half-sample indices j (`_phases.turns`): input
    chirp coef = -tan(phi/2) at j = 2m (even) and 2m + 1 (odd), kernel coef = csc(phi)
    at the lags 2d and 2d - 1 of the two polyphase convolutions.
    """
    beta = jnp.asarray(beta)
    co = coefficients(beta.astype(table_dtype(cdtype, beta.dtype)))
    m = np.arange(n) - n // 2
    d = np.arange(2 * n)
    d = np.where(d < n, d, d - 2 * n)  # lag (in output samples) of each circular slot

    def chirp(j, sign, coef):
        return _phase(sign * 2 * np.pi * turns(coef, j, n))

    chi_e = chirp(2 * m, -1, co.tan_half)
    chi_o = chirp(2 * m + 1, -1, co.tan_half)
    ker_e = jnp.fft.fft(chirp(2 * d, 1, co.csc))
    ker_o = jnp.fft.fft(chirp(2 * d - 1, 1, co.csc))
    # A_phi times the half-sample spacing 1 / (2 sqrt N) of the Riemann sum
    chi_out = _phase(co.amp_phase, co.amp_abs / (2 * math.sqrt(n))) * chi_e
    return tuple(t.astype(cdtype) for t in (chi_out, chi_e, chi_o, ker_e, ker_o))


def _core(tables: tuple[Array, ...], y: Array, y_odd: Array) -> Array:
    """F^(1 + beta) from the even (y) and odd (y_odd) half-samples, |beta| <= 1/2."""
    n = y.shape[-1]
    chi_out, chi_e, chi_o, ker_e, ker_o = tables
    spec = jnp.fft.fft(y * chi_e, n=2 * n) * ker_e + jnp.fft.fft(y_odd * chi_o, n=2 * n) * ker_o
    return chi_out * jnp.fft.ifft(spec)[..., :n]


def chirp_frft(
    x: Complex[Array, "... n"], alpha, block_elems: int | None = None
) -> Complex[Array, "... n"]:
    """F^alpha along the last axis of complex `x` (Ozaktas 1996; see the module docstring),
    in blocks of rows of about `block_elems` samples (default `BLOCK_ELEMS`)."""
    check_length(x.shape[-1])
    if x.dtype != complex_dtype(x.dtype):
        raise TypeError(f"chirp_frft expects complex input, got {x.dtype}")
    n = x.shape[-1]
    k, beta = reduce_order(jnp.asarray(alpha))
    tables = _tables(n, beta, x.dtype)

    def rows(xb):
        y, spectrum = _start(k, xb)
        out = _core(tables, y, _half_shift(spectrum))
        # integer orders: exact value F^k x, derivatives (in x and a) still the pipeline's,
        # so they stay continuous in the order
        snap = jax.lax.stop_gradient(spectrum - out)
        return out + jnp.where(beta == 0, snap, jnp.zeros_like(snap))

    if jax.default_backend() != "cpu":  # one batched pass: a loop of small steps idles a GPU
        return rows(x)
    return _by_row_blocks(rows, x, block_elems)


def _by_row_blocks(fn, x: Array, block_elems: int | None = None) -> Array:
    """fn over blocks of rows of x (a `lax.map`), each about `block_elems` samples
    (default: the module's `BLOCK_ELEMS`, read at trace time).

    The pipeline makes ~10 temporaries of twice the input's size. Row blocks that fit in
    cache, with buffers reused from one loop step to the next, run 2-3x faster on XLA:CPU
    than the whole array at once (1024^2 complex64: 88 -> 29 ms per axis; 2048^2: 381 ->
    151-216 ms), where page faults and memory traffic of fresh 16-64 MB buffers dominate
    the FFTs. `python experiments/bench_frft.py configs/experiments/bench_frft_blocks.yaml`
    (1 to 64 rows per block; `frft(..., block_elems=)`):
    8192 samples was best at N = 1024, within noise of the best at 512 and 2048.
    """
    n = x.shape[-1]
    lead = x.shape[:-1]
    flat = x.reshape(-1, n)
    nrows = flat.shape[0]
    per = max(1, (BLOCK_ELEMS if block_elems is None else block_elems) // n)
    if nrows <= per:
        return fn(flat).reshape(x.shape)
    nblocks = -(-nrows // per)
    pad = nblocks * per - nrows
    if pad:
        flat = jnp.concatenate([flat, jnp.zeros((pad, n), flat.dtype)])
    out = jax.lax.map(fn, flat.reshape(nblocks, per, n)).reshape(-1, n)
    return out[:nrows].reshape(*lead, n)
