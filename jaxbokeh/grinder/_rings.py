"""Onion rings: concentric grinding circles, each swung by a low-frequency angular jitter.

The virtual grinder of the thesis (Joo 2016, Section 4, Fig. 4) draws 50 to 120 circles
whose radii decrease from the rim to the centre, each with low-frequency jitter (the
swinging of the tool), and overlaps them into a ring height map. Here ring i = 0 .. N-1
(i = 0 at the rim) of a surface of clear radius R (mm) has the nominal radius

    r_i = R (1 - (i + 1/2 + q delta_i) / N),   delta_i ~ U(-1/2, 1/2)  (spacing irregularity q),

the amplitude (nm) a_i = A P(r_i / R) (1 + v eps_i), eps_i ~ N(0, 1), with the radial
profile P(u) = sum_k p_k u^k, and the Gaussian cross-section of width sigma = w R / N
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

__all__ = ["ring_geometry", "ring_height"]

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
    u = 1 - (jnp.arange(n, dtype=dtype) + p.spacing_irregularity * (delta - 0.5) + 0.5) / n
    profile = jnp.zeros_like(u)
    for coef in p.ring_profile[::-1]:  # Horner, P(u) = sum_k p_k u^k
        profile = profile * u + coef
    amp = p.ring_amplitude * profile * (1 + p.amplitude_irregularity * eps)
    spec = p.jitter_spectrum
    scale = p.jitter_amplitude * _safe_div(spec, _safe_sqrt(jnp.sum(spec * spec)))
    coeff = _coherent(white, jnp.clip(p.jitter_coherence, 0, 1)) * scale[None, :, None]
    sigma = p.ring_width * radius / n
    return radius * u, amp, coeff, sigma


def ring_height(p, x, y, radius):
    """h_rings (nm) at points (x, y) (mm) for `GrinderParams` p cast to the dtype of x."""
    r0, amp, coeff, sigma = ring_geometry(p, radius)
    r, theta, r2 = _polar(x, y)
    harm = jnp.asarray(p.jitter_harmonics, dtype=x.dtype)
    mt = theta[..., None] * harm
    basis = jnp.stack([jnp.cos(mt), jnp.sin(mt)], axis=-1)  # (..., M, 2)
    fade = 1 - jnp.exp(-_safe_div(r2 * p.rings**2, radius * radius))
    jitter = jnp.einsum("...mk,nmk->...n", basis, coeff) * fade[..., None]
    d = r[..., None] - r0 - jitter
    bump = jnp.exp(-0.5 * _safe_div(d, sigma) ** 2)
    bump = jnp.where(sigma > 0, bump, 0)  # zero width: no rings
    return jnp.sum(amp * bump, axis=-1)
