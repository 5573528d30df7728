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

First crossing. A bracket [0, w] with f(0) <= 0 <= f(w) holds an odd number of roots; a
grazing ray can cross a wavy surface three times inside it and the solver may converge on
any of them. With the proxy's bound `bend` on the surface curvature, |f''| <= M =
bend (dx^2 + dy^2) along the ray, so f(s) <= f(0) (1 - s/s0) + M s (s0 - s) / 2 on [0, s0]
and f < 0 before the root s0 whenever M s0^2 / 2 < -f(0): then s0 is the first crossing.
M comes from the proxy's curvature envelope at the largest radius the segment reaches.
A converged ray that fails this test is `AMBIGUOUS` (a status, not a possibly wrong hit).

With the envelope the bracket is also clipped to the cylinder r <= r_out over which the
envelope holds (steep rays otherwise meet the back proxy far beyond the rim, where the
polynomial is meaningless). A ray that leaves the cylinder with f < 0 at both ends either
never crosses inside (then it is vignetted) or crosses twice; the same bound decides which
is possible, and a possible double crossing is `AMBIGUOUS`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxbokeh._arrays import safe_div
from jaxbokeh.lens._system import SurfaceParams
from jaxbokeh.solvers._proxy import RIM_EXTENSION
from jaxbokeh.surfaces._sag import sag_and_slope
from jaxbokeh.trace import _status as st

__all__ = ["quadric_hit", "asphere_hit", "status_code"]


def status_code(cond, yes: int, no: int):
    """`yes` where `cond`, else `no`, as int32 (Python ints would make int64 under x64)."""
    return jnp.where(cond, jnp.int32(yes), jnp.int32(no))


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


def _bend_along(bend, ray, length):
    """Bound on |f''| along the ray's segment [0, length] from (px, py): the curvature
    envelope at the segment's largest radius (at an end: r is convex along a line) x
    (dx^2 + dy^2). The envelope's knot j covers radii up to (j + 1) r_out / knots: a chain
    of selects from the outermost knot in (XLA:CPU does not vectorize gathers)."""
    table, r_out = bend
    px, py, dx, dy = ray
    r2 = jnp.maximum(px * px + py * py, (px + length * dx) ** 2 + (py + length * dy) ** 2)
    knots = table.shape[-1]
    pos = jnp.sqrt(r2) * (knots / jnp.where(r_out > 0, r_out, 1))
    m = jnp.where(pos < knots, table[knots - 1], jnp.asarray(jnp.inf, table.dtype))
    for j in range(knots - 2, -1, -1):
        m = jnp.where(pos < j + 1, table[j], m)
    return m * (dx * dx + dy * dy)


def _cylinder(px, py, dx, dy, radius):
    """Interval (s_in, s_out) of s where |(px, py) + s (dx, dy)| <= radius (empty: in > out)."""
    a = dx * dx + dy * dy
    b = px * dx + py * dy
    c = px * px + py * py - radius * radius
    disc = b * b - a * c
    meets = (a > 0) & (disc >= 0)
    sq = jnp.sqrt(jnp.where(meets, disc, 0))
    aa = jnp.where(meets, a, 1)
    # no cancellation: the root with |b| + sq, then the other from the product c / a
    q = -(b + jnp.where(b >= 0, sq, -sq))
    r1, r2 = q / aa, safe_div(c, q)  # q = 0: double 0
    s_in, s_out = jnp.minimum(r1, r2), jnp.maximum(r1, r2)
    axial_inside = (a == 0) & (c <= 0)
    inf = jnp.asarray(jnp.inf, s_in.dtype)  # not a Python float: f64 under x64
    s_in = jnp.where(meets, s_in, jnp.where(axial_inside, -inf, inf))
    s_out = jnp.where(meets, s_out, jnp.where(axial_inside, inf, -inf))
    return s_in, s_out


def asphere_hit(
    o, d, surf: SurfaceParams, solver, tol, implicit=True, certify=True, *, iterates=False,
    live=None,
):
    """Hit distance t, g = (dz/dr)/r at the hit, and a status code, on an asphere.

    `o`, `d`: tuples (x, y, z) of ray origins and directions in the surface's local frame
    (mm); `surf`: the surface (`LensSystem.surface(i)`, `jaxbokeh.lens.surface_params`);
    `tol` (mm) bounds the final Newton step for a converged ray. With `certify` the bracket
    is clipped to the cylinder r <= r_out = semi-diameter x
    `jaxbokeh.solvers._proxy.RIM_EXTENSION`, over which the curvature envelope
    `proxy_bend` holds, and (with a bracketing solver) a converged hit that cannot be
    certified as the ray's first crossing is `AMBIGUOUS`. `implicit=False` differentiates
    through the solver's iterations instead of stopping them (for benchmarks of the two
    gradient treatments). `iterates=True` returns the hit after each of the solver's
    iterations, stacked along a new first axis (`AbstractRootSolver.iterates`: one pass
    measures every count, `jaxbokeh.tune_lens`). `live` (optional, per ray): rays whose
    result the caller uses; the others may skip the double-crossing test.
    """
    stop = jax.lax.stop_gradient if implicit else (lambda x: x)
    c, k, even, odd = surf.curvature, surf.conic, surf.even, surf.odd
    pc, plo, phi = surf.proxy_curvature, surf.proxy_lo, surf.proxy_hi
    # (curvature envelope, its outer radius)
    bend = (surf.proxy_bend, surf.semi_diameter * RIM_EXTENSION) if certify else None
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
    lo, hi = jnp.zeros_like(ta), tb - ta
    ends = fa_ok & fb_ok
    cut = jnp.zeros_like(ends)
    if bend is not None:  # keep the bracket inside the cylinder r <= r_out (the envelope's)
        s_in, s_out = stop(_cylinder(px, py, dx, dy, bend[1]))
        hi_c = jnp.where(fb_ok, jnp.minimum(hi, s_out), s_out)
        cut = hi_c < jnp.where(fb_ok, hi, jnp.asarray(jnp.inf, hi.dtype))
        lo = jnp.maximum(lo, s_in)
        ends = fa_ok & (lo < hi_c) & jnp.isfinite(hi_c)
        lo, hi = jnp.where(ends, lo, 0), jnp.where(ends, hi_c, hi)
    fa, fb = fn(lo), fn(hi)
    bracketed = ends & (fa <= 0) & (fb >= 0)
    s_vertex = stop(-pz / jnp.where(dz != 0, dz, 1))  # crossing of the vertex plane z = 0
    run = solver.iterates if iterates else solver.solve
    s0 = stop(run(fn, lo, hi, fa, fb, dfn=dfn, s_vertex=s_vertex))
    if not solver.needs_bracket:  # e.g. Newton from the vertex plane: its own test decides
        bracketed = jnp.ones_like(bracketed)
    val, der = f(s0, *args)
    step = safe_div(val, der)
    inside = (s0 - step >= jnp.minimum(lo, hi)) & (s0 - step <= jnp.maximum(lo, hi))
    if not solver.needs_bracket:
        inside = jnp.ones_like(inside)
    # outside the bracket keep s0 but still carry the implicit derivative
    s = jnp.where(inside, s0 - step, s0 - step + jax.lax.stop_gradient(step))
    converged = jnp.abs(jax.lax.stop_gradient(step)) <= tol
    code = status_code(converged, st.OK, st.NOT_CONVERGED)
    start = (px + lo * dx, py + lo * dy, dx, dy)
    if bend is not None and solver.needs_bracket:
        length = jnp.maximum(s0, jax.lax.stop_gradient(s0 - step)) - lo
        m = stop(_bend_along(bend, start, length))  # up to the root: a tighter bound
        first = m * length * length <= -2 * fa
        code = jnp.where(converged & ~first, st.AMBIGUOUS, code)
    code = jnp.where(bracketed, code, st.NOT_BRACKETED)
    t = jnp.where(bracketed, ta + s, ta)
    if bend is not None:
        # the ray leaves the envelope's cylinder with f < 0 at both ends: either it never
        # crosses inside (report the exit; the tracer calls it vignetted) or it crosses
        # twice, which the bound cannot rule out (AMBIGUOUS)
        leaves = ends & cut & (fa <= 0) & (fb < 0)

        def crossing_test(args):
            bend, start, lo, hi, fa, fb = args
            mw = _bend_along(bend, start, hi - lo) * (hi - lo) ** 2
            u = jnp.clip(0.5 + safe_div(fb - fa, mw), 0, 1)
            return fa * (1 - u) + fb * u + 0.5 * mw * u * (1 - u) >= 0

        # rare: a chunk where no live ray leaves the cylinder skips the bound (the rays
        # that `live` marks dead are ignored by the caller)
        need = leaves if live is None else leaves & live
        crossing = jax.lax.cond(
            jnp.any(need),
            crossing_test,
            lambda _: jnp.zeros_like(leaves),
            jax.lax.stop_gradient((bend, start, lo, hi, fa, fb)),
        )
        code = jnp.where(leaves & crossing, st.AMBIGUOUS, code)
        t = jnp.where(leaves & ~crossing, ta + hi, t)
    x, y = ox + t * dx, oy + t * dy
    _, g = sag_and_slope(x * x + y * y, c, k, even, odd)
    return t, g, code
