"""Chirp phases accurate to the last bit in float32: double-word coefficients, exact reduction.

The Ozaktas chirps are exp(2 pi i coef j^2 / (8N)) on half-sample indices |j| <= 2N, up to
~coef N / 2 turns (~1000 rad at N = 1024). In plain float32 three errors of ~1e-7 relative
each become ~1e-4 rad at the grid edge, ~1e-5 relative error on grid-filling inputs:
the rounding of each phase, the rounding of the order b = a + 1 of the reduction, and
tan(phi/2), csc(phi) rounded independently, which breaks cot = csc - tan(phi/2).

Here (T. J. Dekker, Numer. Math. 18, 224 (1971), double-word arithmetic):
* the core order enters as beta = b - 1 in [-0.5, 0.5), exact (`reduce_order`);
* w = phi - pi/2 = beta pi / 2, sin w and cos w are evaluated as hi + lo words (Taylor
  series), then csc phi = 1 / cos w and tan(phi/2) = (1 + sin w) / cos w, so every
  chirp belongs to the same rotation, to ~1e-14;
* coef * k for the integer k = j^2 // 8N is formed exactly from 12-bit pieces (split by
  masking mantissa bits, which no FMA contraction can spoil) and reduced mod 1 before the
  trig call; only the O(1) remainder is rounded.

The same code runs in float64, where it is exact to ~1e-16 turns. Values come from the
double-word path, derivatives from the plain formulas through custom JVPs, so d/dalpha is
the ordinary derivative of the phase.
"""

from __future__ import annotations

import math
from decimal import Decimal, getcontext
from fractions import Fraction
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

__all__ = ["Coefficients", "coefficients", "turns"]

getcontext().prec = 60
_PI = Fraction(Decimal("3.14159265358979323846264338327950288419716939937510582097494459"))


def _words(q: Fraction, dtype) -> tuple[float, float]:
    """A rational as hi + lo words of `dtype` (numpy scalars, so they stay static)."""
    hi = np.asarray(float(q), dtype)
    return hi, np.asarray(float(q - Fraction(float(hi))), dtype)


def _split(a: Array) -> tuple[Array, Array]:
    """a = hi + lo exactly, hi with the top 12 significant bits (by masking the mantissa)."""
    itype = {4: jnp.int32, 8: jnp.int64}[a.dtype.itemsize]
    drop = jnp.finfo(a.dtype).nmant - 11
    mask = jnp.asarray(~((1 << drop) - 1), itype)
    hi = jax.lax.bitcast_convert_type(jax.lax.bitcast_convert_type(a, itype) & mask, a.dtype)
    return hi, a - hi


def _two_sum(a, b):
    """s + e = a + b exactly (Knuth).

    The barriers keep XLA's algebraic simplifier from rewriting (a + b) - a as b, which it
    does (and which makes e = 0).
    """
    s = jax.lax.optimization_barrier(a + b)
    bb = jax.lax.optimization_barrier(s - a)
    return s, (a - (s - bb)) + (b - bb)


def _two_prod(a, b):
    """p + e = a * b (Dekker's split; in float32 exact).

    Summed from partial products that are all exact, so a compiler contracting a
    multiply and an add into an FMA (XLA:CPU does, inside fusions) cannot change them;
    the textbook form, which reuses fl(a * b), breaks under such contraction.
    """
    ah, al = _split(a)
    bh, bl = _split(b)
    s, e1 = _two_sum(ah * bh, ah * bl)
    s, e2 = _two_sum(s, al * bh)
    return _two_sum(s, e1 + e2 + al * bl)


def _dw_add(x, y):
    s, e = _two_sum(x[0], y[0])
    return _two_sum(s, e + x[1] + y[1])


def _dw_mul(x, y):
    p, e = _two_prod(x[0], y[0])
    return _two_sum(p, e + x[0] * y[1] + x[1] * y[0])


def _dw_div(x, y):
    q = x[0] / y[0]
    r = _dw_add(x, _dw_mul((-q, jnp.zeros_like(q)), y))
    return _two_sum(q, (r[0] + r[1]) / y[0])


def _sin_cos(w):
    """sin w, cos w as double words, |w| <= pi/4 (Taylor to w^19 / 19!; next term < 2e-22)."""
    dt = w[0].dtype
    w2 = _dw_mul(w, w)
    s = c = (jnp.zeros_like(w[0]), jnp.zeros_like(w[0]))
    for k in range(9, -1, -1):  # Horner in w^2
        cs = tuple(
            jnp.asarray(v) for v in _words(Fraction((-1) ** k, math.factorial(2 * k + 1)), dt)
        )
        cc = tuple(jnp.asarray(v) for v in _words(Fraction((-1) ** k, math.factorial(2 * k)), dt))
        s = _dw_add(_dw_mul(s, w2), cs)
        c = _dw_add(_dw_mul(c, w2), cc)
    return _dw_mul(s, w), c


class Coefficients(NamedTuple):
    """tan(phi/2) and csc(phi) as (hi, lo) words, and A_phi = amp_abs exp(i amp_phase)."""

    tan_half: tuple[Array, Array]
    csc: tuple[Array, Array]
    amp_phase: Array
    amp_abs: Array


@jax.custom_jvp
def coefficients(beta: Float[Array, ""]) -> Coefficients:
    """Core coefficients at order b = 1 + beta, beta in [-0.5, 0.5) (exact input).

    With w = phi - pi/2 = beta pi / 2: csc phi = 1 / cos w, tan(phi/2) = (1 + sin w) / cos w,
    A_phi = exp(i (phi/2 - pi/4)) / sqrt(sin phi) = exp(i w / 2) / sqrt(cos w).
    The value is the double-word one; the derivative is the plain one (`_coefficients_jvp`):
    a custom JVP, since a value + stop_gradient(exact - value) form is not bit-stable
    under XLA (it may recompute the plain value differently in two fusions).
    """
    dt = beta.dtype
    half_pi = tuple(jnp.asarray(v) for v in _words(_PI / 2, dt))
    w = _dw_mul(half_pi, (beta, jnp.zeros_like(beta)))
    s, c = _sin_cos(w)
    one = (jnp.ones_like(beta), jnp.zeros_like(beta))
    csc = _dw_div(one, c)
    tan_half = _dw_div(_dw_add(one, s), c)
    return Coefficients(tan_half, csc, beta * (np.pi / 4), jnp.sqrt(csc[0]))


@coefficients.defjvp
def _coefficients_jvp(primals, tangents):
    (beta,), (dbeta,) = primals, tangents
    out = coefficients(beta)
    w = beta * (np.pi / 2)
    dw = dbeta * (np.pi / 2)
    t, c = out.tan_half[0], out.csc[0]
    zero = jnp.zeros_like(t)
    dc = c * c * jnp.sin(w) * dw  # d(1/cos w)
    dt = t * c * dw  # d((1 + sin w) / cos w) = (1 + sin w) / cos^2 w
    tangent = Coefficients((dt, zero), (dc, zero), dbeta * (np.pi / 4), dc / (2 * out.amp_abs))
    return out, tangent


def turns(coef: tuple[Array, Array], j: np.ndarray, n: int) -> Array:
    """frac(coef * j^2 / (8 n)) in [-1/2, 1/2] for a static integer array j.

    coef = hi + lo; the derivative is that of coef * j^2 / (8 n).
    """
    jj = np.asarray(j, dtype=np.int64) ** 2
    k, r = np.divmod(jj, 8 * n)
    k1, k0 = np.divmod(k, 4096)  # 12-bit pieces: their products with 12-bit words are exact

    @jax.custom_jvp
    def reduced(hi, lo):
        dt = hi.dtype
        ah, al = _split(hi)
        whole = jnp.zeros(jj.shape, dt)
        for kk in (k0, k1 * 4096):
            kk = jnp.asarray(kk, dt)
            whole = _frac(whole + _frac(ah * kk)) + _frac(al * kk)
        rest = hi * jnp.asarray(r / (8 * n), dt) + lo * jnp.asarray(jj / (8 * n), dt)
        return _frac(_frac(whole) + rest)

    @reduced.defjvp
    def _jvp(primals, tangents):
        return reduced(*primals), tangents[0] * jnp.asarray(jj / (8 * n), primals[0].dtype)

    return reduced(*coef)


def _frac(x):
    return x - jnp.round(x)
