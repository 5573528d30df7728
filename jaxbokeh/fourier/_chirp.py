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
  convolutions. Their length-2N FFTs are split once more, in even and odd frequency bins
  (the zero-padded half of the input and the dropped half of the output are never
  transformed), so every FFT has length N: per row two inverse FFTs for the half-sample
  interpolation (one batched call at the bokeh orders k = 0), four forward and two
  inverse for the convolution (one batched call each), instead of two length-N and three
  length-2N FFTs (experiments/bench_frft.py, `baseline`). The sign modulations of the
  centred DFT, the chirps, the bin twiddles and the output factor are folded into O(N)
  tables;
* on XLA:CPU an FFT or a fused loop runs on one core: with `devices` the rows are shared
  out over host devices (`jaxbokeh.use_cpu_cores`), in blocks of the same shape as on one
  device, so the result does not depend on the number of devices (bitwise). Opt-in: on
  the loaded 2-core machine two devices were slower than one (experiments/bench_frft.py);
  the output then lives on every device;
* at integer orders (beta == 0) the exact result F^k x is returned; the derivatives (in x
  and in the order) still come from the chirp pipeline, so d/da is continuous through 0.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, PartitionSpec as P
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

__all__ = ["chirp_frft", "chirp_frft2", "reduce_order"]

BLOCK_ELEMS = 8192  # samples per row block (see `_per_block`)
ROW_PAD = 16  # samples added to the rows between the passes of `chirp_frft2`


def reduce_order(alpha) -> tuple[Array, Array]:
    """Split a into (k, beta) with F^a = F^(1 + beta) F^(k - 1), k in {0, 1, 2, 3}.

    beta = a - K for the nearest integer K (so beta in [-0.5, 0.5) is exact, no rounding
    of a + 1), k = K mod 4; k carries no derivative and d beta / da = 1.
    """
    big = jnp.floor(alpha + 0.5)
    return jnp.mod(big, 4).astype(jnp.int32), alpha - big


def _start(k: Array, x: Complex[Array, "... n"], tabs) -> tuple[Array, Array]:
    """(r, Y): Y = F^k x, and r (2, ..., n) with r[0] = ifft(sgn y) for y = F^(k-1) x and
    r[1] the same for the half-sample shift of y (`_half_shift_table`); y = s0 sgn r[0]
    with sgn = (-1)^i and s0 = (-1)^(N/2) sqrt(N) (`centred_idft` without its outer
    factors, which live in the chirp table). One batched inverse FFT at k = 0."""
    sgn, shift = tabs

    def from_y(y, spectrum):
        n = y.shape[-1]
        raw = y * (sgn / ((-1) ** (n // 2) * math.sqrt(n)))
        return jnp.stack([raw, jnp.fft.ifft(spectrum * shift)]), spectrum

    branches = (
        lambda x: (jnp.fft.ifft(jnp.stack([x * sgn, x * shift])), x),
        lambda x: from_y(x, centred_dft(x)),
        lambda x: from_y(centred_dft(x), parity(x)),
        lambda x: from_y(parity(x), centred_idft(x)),
    )
    return jax.lax.switch(k, branches, x)


def _half_shift_table(n: int) -> np.ndarray:
    """sgn w: the centred spectrum's weights w = exp(i pi k / N) of the samples at n + 1/2
    (Nyquist bin: cos(pi (n + 1/2)) = 0), times the (-1)^i of `centred_idft`."""
    k = np.arange(n) - n // 2
    w = np.where(k == -n // 2, 0.0, np.exp(1j * np.pi * k / n))
    return w * (1 - 2 * (np.arange(n) % 2))


def _phase(theta: Float[Array, " m"], r=1.0) -> Array:
    """r exp(i theta), real inputs of one dtype (no mixed-dtype promotion)."""
    return jax.lax.complex(r * jnp.cos(theta), r * jnp.sin(theta))


def _tables(n: int, beta: Array, cdtype) -> tuple[Array, ...]:
    """Tables of the core at order 1 + beta, computed in `table_dtype`, stored in `cdtype`.

    Phases are 2 pi coef j^2 / (8N) on half-sample indices j (`_phases.turns`): input
    chirp coef = -tan(phi/2) at j = 2m (even phase p = 0) and 2m + 1 (odd, p = 1), kernel
    coef = csc(phi) at the lags 2d and 2d - 1 of the two polyphase convolutions. A
    length-2N FFT of a zero-padded length-N input a is, in even bins q = 0, fft(a) and in
    odd bins q = 1, fft(a t) with t = exp(-i pi i / N); the first N samples of a length-2N
    inverse FFT of S are (ifft(S_even) + conj(t) ifft(S_odd)) / 2. Returned:
    `cin` (q, p, N) = s0 sgn chirp_p t^q, `ker` (q, p, N) the kernels' bins, `cout` (q, N)
    = A_phi / (2 sqrt N) chirp_0 conj(t)^q / 2, and the `_start` tables (sgn, sgn w).
    """
    beta = jnp.asarray(beta)
    co = coefficients(beta.astype(table_dtype(cdtype, beta.dtype)))
    m = np.arange(n) - n // 2
    d = np.arange(2 * n)
    d = np.where(d < n, d, d - 2 * n)  # lag (in output samples) of each circular slot
    sgn = 1 - 2 * (np.arange(n) % 2)
    twiddle = np.exp(-1j * np.pi * np.arange(n) / n)

    def chirp(j, sign, coef):
        return _phase(sign * 2 * np.pi * turns(coef, j, n))

    chi_e = chirp(2 * m, -1, co.tan_half)
    cdt = chi_e.dtype
    chi = jnp.stack([chi_e, chirp(2 * m + 1, -1, co.tan_half)])
    chi = chi * jnp.asarray((-1) ** (n // 2) * math.sqrt(n) * sgn, cdt)
    cin = jnp.stack([chi, chi * jnp.asarray(twiddle, cdt)])
    ker = jnp.fft.fft(jnp.stack([chirp(2 * d, 1, co.csc), chirp(2 * d - 1, 1, co.csc)]))
    ker = jnp.stack([ker[:, 0::2], ker[:, 1::2]])
    # A_phi times the half-sample spacing 1 / (2 sqrt N) of the Riemann sum
    amp = _phase(co.amp_phase, co.amp_abs / (4 * math.sqrt(n)))
    chi_out = amp * chi_e
    cout = jnp.stack([chi_out, chi_out * jnp.asarray(np.conj(twiddle), cdt)])
    tabs = (cin, ker, cout, jnp.asarray(sgn, cdt), jnp.asarray(_half_shift_table(n), cdt))
    return tuple(t.astype(cdtype) for t in tabs)


def _core(tables: tuple[Array, ...], r: Array) -> Array:
    """F^(1 + beta) from the `_start` pair r (2, ..., n), |beta| <= 1/2."""
    cin, ker, cout = (t[..., None, :] for t in tables[:3])
    spec = jnp.sum(jnp.fft.fft(r * cin) * ker, axis=1)  # (q, p, ..., n) -> (q, ..., n)
    return jnp.sum(jnp.fft.ifft(spec) * cout, axis=0)


def _rows(shared: tuple, x: Complex[Array, "rows n"]) -> Array:
    """The transform of a block of rows (`shared` = (k, beta, tables))."""
    k, beta, tables = shared
    r, spectrum = _start(k, x, tables[3:])
    out = _core(tables, r)
    # integer orders: exact value F^k x, derivatives (in x and a) still the pipeline's, so
    # they stay continuous in the order
    snap = jax.lax.stop_gradient(spectrum - out)
    return out + jnp.where(beta == 0, snap, jnp.zeros_like(snap))


def _shared(n: int, alpha, dtype) -> tuple:
    k, beta = reduce_order(jnp.asarray(alpha))
    return k, beta, _tables(n, beta, dtype)


def _check_complex(x: Array) -> None:
    if x.dtype != complex_dtype(x.dtype):
        raise TypeError(f"chirp_frft expects complex input, got {x.dtype}")


def chirp_frft(
    x: Complex[Array, "... n"],
    alpha,
    block_elems: int | None = None,
    devices: int | None = 1,
) -> Complex[Array, "... n"]:
    """F^alpha along the last axis of complex `x` (Ozaktas 1996; see the module docstring),
    in blocks of rows of about `block_elems` samples (default `BLOCK_ELEMS`), shared out
    over `devices` host devices (None: every local device; CPU only)."""
    check_length(x.shape[-1])
    _check_complex(x)
    n = x.shape[-1]
    shared = _shared(n, alpha, x.dtype)
    if jax.default_backend() != "cpu":  # one batched pass: a loop of small steps idles a GPU
        return _rows(shared, x.reshape(-1, n)).reshape(x.shape)
    return _by_row_blocks(_rows, shared, x, block_elems, devices)


def chirp_frft2(
    x: Complex[Array, "... ny nx"],
    alpha_y,
    alpha_x,
    block_elems: int | None = None,
    devices: int | None = 1,
) -> Complex[Array, "... ny nx"]:
    """F^alpha_x along the last axis, then F^alpha_y along the one before (`chirp_frft`
    along -1, then along -2).

    On XLA:CPU each pass writes its rows ROW_PAD samples longer than they are: a transpose
    that reads rows 2^k samples apart maps them all to the same cache sets (1024^2
    complex64: 8-9 ms a transpose, 2.5-3 ms from rows 1040 apart; the two transposes were
    a quarter of the transform)."""
    ny, nx = x.shape[-2:]
    check_length(ny)
    check_length(nx)
    _check_complex(x)
    sx, sy = _shared(nx, alpha_x, x.dtype), _shared(ny, alpha_y, x.dtype)
    if jax.default_backend() != "cpu":
        out = jnp.swapaxes(_rows(sx, x.reshape(-1, nx)).reshape(x.shape), -1, -2)
        return jnp.swapaxes(_rows(sy, out.reshape(-1, ny)).reshape(out.shape), -1, -2)
    out = _by_row_blocks(_rows, sx, x, block_elems, devices, ROW_PAD)
    out = jnp.swapaxes(out[..., :nx], -1, -2)
    out = _by_row_blocks(_rows, sy, out, block_elems, devices, ROW_PAD)
    return jnp.swapaxes(out[..., :ny], -1, -2)


def _per_block(n: int, block_elems: int | None) -> int:
    """Rows of length n per block: about `block_elems` samples (default: the module's
    `BLOCK_ELEMS`, read at trace time).

    The pipeline makes ~10 temporaries of four times the block's size. Row blocks that fit
    in cache, with buffers reused from one loop step to the next, run 2-3x faster on
    XLA:CPU than the whole array at once, where page faults and memory traffic of fresh
    16-64 MB buffers dominate the FFTs.
    `python experiments/bench_frft.py configs/experiments/bench_frft_blocks.yaml`
    (1 to 64 rows per block; `frft(..., block_elems=)`): 4096-8192 samples were the best
    at N = 512 to 2048 (one run, sequential, on the loaded 2-core machine).
    """
    return max(1, (BLOCK_ELEMS if block_elems is None else block_elems) // n)


def _by_row_blocks(fn, shared, x: Array, block_elems=None, devices=1, pad=0) -> Array:
    """fn(shared, block) over blocks of `_per_block` rows of x (zero rows pad the last);
    `pad` zeros appended to every output row."""
    n = x.shape[-1]
    flat = x.reshape(-1, n)
    nrows = flat.shape[0]
    per = _per_block(n, block_elems)
    if nrows <= per:
        items = flat[None]
    else:
        items = _pad(flat, -(-nrows // per) * per).reshape(-1, per, n)
    if pad:
        inner = fn

        def fn(shared, block):
            return jnp.pad(inner(shared, block), ((0, 0), (0, pad)))

    out = _map_items(fn, shared, items, devices)
    return out.reshape(-1, n + pad)[:nrows].reshape(*x.shape[:-1], n + pad)


def _map_items(fn, shared, items: Array, devices=1) -> Array:
    """fn(shared, item) for every item along axis 0 (a `lax.map`), the items shared out
    over `devices` host devices (None: all local ones) when there are enough.

    Every item keeps its shape whatever the number of devices (zero items pad the count
    to a multiple of it), so each row is computed by the same code, bitwise."""
    count = items.shape[0]
    ndev = jax.local_device_count()
    ndev = ndev if devices is None else min(devices, ndev)
    if ndev > 1 and count >= ndev:
        mesh = Mesh(np.array(jax.local_devices()[:ndev]), ("items",))
        run = jax.shard_map(
            lambda s, its: _each(fn, s, its),
            mesh=mesh, in_specs=(P(), P("items")), out_specs=P("items"), check_vma=False,
        )  # fmt: skip
        return run(shared, _pad(items, -(-count // ndev) * ndev))[:count]
    return _each(fn, shared, items)


def _each(fn, shared, items: Array) -> Array:
    if items.shape[0] == 1:
        return fn(shared, items[0])[None]
    return jax.lax.map(lambda it: fn(shared, it), items)


def _pad(items: Array, total: int) -> Array:
    """items with zero items appended along axis 0 up to `total`."""
    pad = total - items.shape[0]
    if not pad:
        return items
    return jnp.concatenate([items, jnp.zeros((pad,) + items.shape[1:], items.dtype)])
