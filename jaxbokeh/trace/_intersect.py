"""Ray-surface intersection in a surface's local frame (vertex at the origin, +z along the axis).

Quadrics (plane, sphere, conic) in closed form: along o + t d the conic
c (x^2 + y^2 + (1+k) z^2) - 2 z = 0 gives A t^2 + 2 B t + C = 0 with

    A = c (dx^2 + dy^2 + (1+k) dz^2),  B = c (o.d)_k - dz,  C = c (o.o)_k - 2 oz,

and the root on the vertex branch is t = C / (-B + sqrt(B^2 - A C)) for B <= 0 (no
cancellation; t = -oz / dz when c = 0) and t = (-B - sqrt(B^2 - A C)) / A otherwise.

Aspheres: the two proxy spheres are hit in closed form, giving a bracket on which
f(s) = z(s) - sag(r(s)) changes sign; a fixed-iteration solver (`jaxbokeh.solvers`)
runs under `stop_gradient` and one Newton step at its root carries the derivative
(implicit-function theorem: ds/dtheta = -(df/dtheta) / (df/ds)).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxbokeh.surfaces._sag import sag_and_slope
from jaxbokeh.trace import _status as st

__all__ = ["quadric_hit", "asphere_hit"]


def _safe_div(num, den):
    ok = den != 0
    return jnp.where(ok, num / jnp.where(ok, den, 1), 0)


def quadric_hit(o, d, c, k):
    """Vertex-branch hit distance t of rays (o, d) on a conic (c, k); returns (t, found)."""
    ox, oy, oz = o
    dx, dy, dz = d
    e = 1 + k
    a = c * (dx * dx + dy * dy + e * dz * dz)
    b = c * (ox * dx + oy * dy + e * oz * dz) - dz
    cc = c * (ox * ox + oy * oy + e * oz * oz) - 2 * oz
    disc = b * b - a * cc
    found = disc >= 0
    sq = jnp.sqrt(jnp.where(found, disc, 0))
    near = b <= 0  # then -b + sq has no cancellation; otherwise (-b - sq) / a has none
    num = jnp.where(near, cc, -b - sq)
    den = jnp.where(near, -b + sq, a)
    linear = ~near & (a == 0)  # b > 0 on a degenerate quadric: the single root -C / 2B
    num = jnp.where(linear, -cc, num)
    den = jnp.where(linear, 2 * b, den)
    found = found & (den != 0)
    t = num / jnp.where(found, den, 1)
    zh = oz + t * dz
    found = found & (e * c * zh <= 1)  # the vertex sheet of the conic
    return jnp.where(found, t, 0), found


def conic_normal_slope(o, d, t, c, k):
    """Hit point and g = (dz/dr)/r of the base conic there."""
    p = tuple(oi + t * di for oi, di in zip(o, d, strict=True))
    r2 = p[0] * p[0] + p[1] * p[1]
    s = 1 - (1 + k) * c * c * r2
    ok = s > 0
    g = jnp.where(ok, c * jax.lax.rsqrt(jnp.where(ok, s, 1)), 0)
    return p, g


def asphere_hit(o, d, surf, solver, tol, implicit=True):
    """Hit distance t, g = (dz/dr)/r at the hit, and a status code, on an asphere.

    `surf` is (c, k, even, odd, proxy_c, proxy_lo, proxy_hi); `tol` (mm) bounds the final
    Newton step for a converged ray. `implicit=False` differentiates through the solver's
    iterations instead of stopping them (for benchmarks of the two gradient treatments).
    """
    stop = jax.lax.stop_gradient if implicit else (lambda x: x)
    c, k, even, odd, pc, plo, phi = surf
    ox, oy, oz = o
    dx, dy, dz = d
    zero = jnp.zeros_like(pc)
    ta, fa_ok = quadric_hit((ox, oy, oz - plo), d, pc, zero)
    tb, fb_ok = quadric_hit((ox, oy, oz - phi), d, pc, zero)
    ta, tb = stop((ta, tb))
    # restart the ray at the front proxy so that z and s stay small (float32 accuracy)
    px, py, pz = ox + ta * dx, oy + ta * dy, oz + ta * dz

    def f(s, px, py, pz, dx, dy, dz, c, k, even, odd):
        x, y = px + s * dx, py + s * dy
        z, g = sag_and_slope(x * x + y * y, c, k, even, odd)
        return pz + s * dz - z, dz - g * (x * dx + y * dy)

    args = (px, py, pz, dx, dy, dz, c, k, even, odd)
    frozen = stop(args)
    fn = lambda s: f(s, *frozen)[0]  # noqa: E731
    dfn = lambda s: f(s, *frozen)  # noqa: E731
    width = tb - ta
    fa, fb = fn(jnp.zeros_like(width)), fn(width)
    bracketed = fa_ok & fb_ok & (fa <= 0) & (fb >= 0)
    s_vertex = stop(-pz / jnp.where(dz != 0, dz, 1))  # crossing of the vertex plane z = 0
    s0 = stop(solver.solve(fn, jnp.zeros_like(width), width, fa, fb, dfn=dfn, s_vertex=s_vertex))
    if not solver.needs_bracket:  # e.g. Newton from the vertex plane: its own test decides
        bracketed = jnp.ones_like(bracketed)
    val, der = f(s0, *args)
    step = _safe_div(val, der)
    inside = (s0 - step >= jnp.minimum(0, width)) & (s0 - step <= jnp.maximum(0, width))
    if not solver.needs_bracket:
        inside = jnp.ones_like(inside)
    # outside the bracket keep s0 but still carry the implicit derivative
    s = jnp.where(inside, s0 - step, s0 - step + jax.lax.stop_gradient(step))
    converged = jnp.abs(jax.lax.stop_gradient(step)) <= tol
    code = jnp.where(bracketed, jnp.where(converged, st.OK, st.NOT_CONVERGED), st.NOT_BRACKETED)
    t = jnp.where(bracketed, ta + s, ta)
    x, y = ox + t * dx, oy + t * dy
    _, g = sag_and_slope(x * x + y * y, c, k, even, odd)
    return t, g, code
