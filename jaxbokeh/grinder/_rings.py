"""Onion rings: concentric grinding circles, each swung by a low-frequency angular jitter.

The virtual grinder of the thesis (Joo 2016, Section 4, Fig. 4) draws 50 to 120 circles
whose radii decrease from the rim to the centre, each with low-frequency jitter (the
swinging of the tool), and overlaps them into a ring height map. Here ring i = 0 .. N-1
(i = 0 at the rim) of a surface of clear radius R (mm) has the nominal radius

    r_i = R (1 - s (i + 1/2 + q delta_i) / N),   delta_i ~ U(-1/2, 1/2)

(spacing irregularity q, mean spacing s R / N with `ring_spacing` s; a ring whose r_i falls
below 0 stays the Gaussian of r below: only its tail reaches r >= 0, fading continuously),

the amplitude (nm) a_i = A P(r_i / R) (1 + v eps_i), eps_i ~ N(0, 1), with the radial
profile P(u) = sum_k p_k u^k, and the Gaussian cross-section of width sigma = w s R / N
(w: `ring_width`, a fraction of the mean spacing). Jitter displaces ring i radially by

    j_i(theta) = J F(r) sum_m (alpha_im cos(m theta) + beta_im sin(m theta)) s_m / |s|,

with integer harmonics m (cycles per turn: integers keep the field continuous across
theta = +-pi), spectrum weights s_m, RMS displacement J (mm) and coefficients that are
unit normal draws correlated from ring to ring by `jitter_coherence` c (an AR(1) chain in
i: neighbouring rings swing together, as one tool pass does). F(r) = 1 - exp(-(r N / R)^2)
fades the jitter out within one ring spacing of the centre, where the angle is undefined
(it keeps the field smooth at r = 0). The ring field is

    h_rings(x, y) = sum_i a_i exp(-(r - r_i - j_i(theta))^2 / (2 sigma^2)).

All random draws are made in float32 from the fixed key and then cast (`_field._draws`),
so the pattern is the same in every precision and every continuous parameter is
differentiable.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxbokeh._arrays import safe_div as _safe_div, safe_sqrt as _safe_sqrt
from jaxbokeh.grinder._field import _draws, _polar

__all__ = ["ring_geometry", "ring_height", "ring_height_and_slope"]

_KEY_RINGS = 1  # fold_in tags: each component draws from its own stream of the one key


def _coherent(white, c):
    """AR(1) chain along axis 0 with unit stationary variance: z_0 = w_0,
    z_i = c z_{i-1} + sqrt(1 - c^2) w_i (c in [0, 1])."""
    s = _safe_sqrt(1 - c * c)

    def step(prev, w):
        nxt = c * prev + s * w
        return nxt, nxt

    _, rest = jax.lax.scan(step, white[0], white[1:])
    return jnp.concatenate([white[:1], rest])


def ring_geometry(p, radius):
    """Per-ring data of `GrinderParams` p (already cast) on a surface of clear radius (mm):
    nominal radii r_i (N,) mm, amplitudes a_i (N,) nm, jitter coefficients (N, M, 2) mm
    (cos, sin parts, already scaled by J s_m / |s|) and the Gaussian width sigma (mm)."""
    dtype = radius.dtype
    n, m = p.rings, len(p.jitter_harmonics)
    delta, eps, white = _draws(p.key, _KEY_RINGS, [(n,)], [(n,), (n, m, 2)], dtype)
    i = jnp.arange(n, dtype=dtype)
    u = 1 - p.ring_spacing * (i + p.spacing_irregularity * (delta - 0.5) + 0.5) / n
    profile = jnp.zeros_like(u)
    for coef in p.ring_profile[::-1]:  # Horner, P(u) = sum_k p_k u^k
        profile = profile * u + coef
    amp = p.ring_amplitude * profile * (1 + p.amplitude_irregularity * eps)
    spec = p.jitter_spectrum
    scale = p.jitter_amplitude * _safe_div(spec, _safe_sqrt(jnp.sum(spec * spec)))
    coeff = _coherent(white, jnp.clip(p.jitter_coherence, 0, 1)) * scale[None, :, None]
    sigma = p.ring_width * p.ring_spacing * radius / n
    return radius * u, amp, coeff, sigma


def _ring_terms(p, x, y, radius):
    """What h_rings and its slope share: (r, theta, r^2) of the points, the basis
    (cos m theta, sin m theta) (..., M, 2), the per-ring jitter J_i(theta) (..., N) before the
    fade, the fade F and exp(-u) (u = (r N / R)^2, F = 1 - exp(-u)), the ring geometry."""
    r0, amp, coeff, sigma = ring_geometry(p, radius)
    r, theta, r2 = _polar(x, y)
    harm = jnp.asarray(p.jitter_harmonics, dtype=x.dtype)
    mt = theta[..., None] * harm
    basis = jnp.stack([jnp.cos(mt), jnp.sin(mt)], axis=-1)  # (..., M, 2)
    e = jnp.exp(-_safe_div(r2 * p.rings**2, radius * radius))
    jit = jnp.einsum("...mk,nmk->...n", basis, coeff)
    return (r, theta, r2), basis, jit, 1 - e, e, (r0, amp, coeff, sigma)


def ring_height(p, x, y, radius):
    """h_rings (nm) at points (x, y) (mm) for `GrinderParams` p cast to the dtype of x."""
    (r, _, _), _, jit, fade, _, (r0, amp, _, sigma) = _ring_terms(p, x, y, radius)
    d = r[..., None] - r0 - jit * fade[..., None]
    bump = jnp.exp(-0.5 * _safe_div(d, sigma) ** 2)
    bump = jnp.where(sigma > 0, bump, 0)  # zero width: no rings
    return jnp.sum(amp * bump, axis=-1)


def ring_height_and_slope(p, x, y, radius):
    """(h_rings, dh/dx, dh/dy) (nm, nm/mm) by the closed form of the derivative.

    With d_i = r - r_i - J_i(theta) F(r), g_i = -a_i exp(-d_i^2 / 2 sigma^2) d_i / sigma^2,
    S = sum g_i, S_J = sum g_i J_i, S_J' = sum g_i J_i'(theta), G = dF/d(r^2) = exp(-u) N^2/R^2:

        dh/dx = S x / r + S_J' F y / r^2 - 2 G x S_J,
        dh/dy = S y / r - S_J' F x / r^2 - 2 G y S_J

    (dtheta/dx = -y / r^2, dtheta/dy = x / r^2). At r = 0 the slope is 0, as autodiff of
    `ring_height` gives there (the polar coordinates have zero derivatives at the origin).
    One Gaussian per ring and point, instead of the value and two tangents of `jax.jvp`."""
    (r, _, r2), basis, jit, fade, e, (r0, amp, coeff, sigma) = _ring_terms(p, x, y, radius)
    harm = jnp.asarray(p.jitter_harmonics, dtype=x.dtype)
    # d/dtheta (a cos m theta + b sin m theta) = m (b cos m theta - a sin m theta)
    dbasis = jnp.stack([-basis[..., 1], basis[..., 0]], axis=-1) * harm[:, None]
    djit = jnp.einsum("...mk,nmk->...n", dbasis, coeff)
    d = r[..., None] - r0 - jit * fade[..., None]
    z = _safe_div(d, sigma)
    bump = jnp.where(sigma > 0, jnp.exp(-0.5 * z * z), 0)
    h = jnp.sum(amp * bump, axis=-1)
    g = -_safe_div(amp * bump * z, sigma)
    s0, sj, sdj = jnp.sum(g, -1), jnp.sum(g * jit, -1), jnp.sum(g * djit, -1)
    big_g = e * _safe_div(jnp.asarray(p.rings**2, x.dtype), radius * radius)
    radial = _safe_div(s0, r)
    angular = _safe_div(sdj * fade, r2)
    hx = radial * x + angular * y - 2 * big_g * x * sj
    hy = radial * y - angular * x - 2 * big_g * y * sj
    return h, hx, hy
