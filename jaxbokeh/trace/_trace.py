"""Sequential ray tracing through a `LensSystem` with `lax.scan` over stacked surfaces.

Per surface: move the ray into the surface's local frame (subtract the previous
thickness), intersect (closed form for plane/sphere/conic; proxy bracket + fixed-iteration
solver + one implicit Newton step for aspheres, chosen per surface with `lax.cond`),
vignette by the semi-diameter and by the barrel stops the segment to the hit crosses,
refract by the vector form of Snell's law

    d' = mu d + (sign(cos_i) sqrt(1 - mu^2 (1 - cos_i^2)) - mu cos_i) n,  mu = n1 / n2,

and record a status. Failed rays are frozen where they failed and never produce NaN or
inf, in values or gradients. Keeping coordinates local keeps z small: float32 aspheric hits
then sit within 1e-6 mm along the ray of the float64 root of the same ray, plus one float32
ulp of the hit's largest coordinate (9.5e-7 mm at 8-16 mm from the axis), which is the
float32 floor (tests/test_reference.py).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, PartitionSpec as P

from jaxbokeh._arrays import safe_div
from jaxbokeh.glass._dispersion import basis_index, ndvd_coefficients, wavelength_basis
from jaxbokeh.lens._system import LensSystem, SurfaceParams
from jaxbokeh.solvers._false_position import AbstractRootSolver, FalsePosition
from jaxbokeh.trace import _status as st
from jaxbokeh.trace._intersect import asphere_hit, conic_normal_slope, quadric_hit, status_code
from jaxbokeh.trace._rays import Rays, TraceResult

__all__ = ["trace", "DEFAULT_SOLVER"]

# Measured on every shipped asphere, fields 0-30 deg (the Newton step reuses the last
# evaluation): float32 converges everywhere with 2 evaluations (final step < 1e-4 mm);
# float64 reaches 1e-14 mm with every ray converged (step < 1e-9 mm) with 4, while 3
# leaves up to 2/3 of the rays on the steep first asphere of the Nikon Z 14-30 at 30 deg.
MAX_TUNED_ITERATIONS = 8  # per-surface counts of a tuned lens run 1..8 false-position steps

DEFAULT_SOLVER = {
    jnp.dtype(jnp.float32): FalsePosition(2),
    jnp.dtype(jnp.float64): FalsePosition(4),
}


def _refract(d, nrm, mu):
    dx, dy, dz = d
    nx, ny, nz = nrm
    cos_i = dx * nx + dy * ny + dz * nz
    k = 1 - mu * mu * (1 - cos_i * cos_i)
    tir = k < 0
    root = jnp.sqrt(jnp.where(tir, 1, k))
    a = jnp.sign(cos_i) * root - mu * cos_i
    return (mu * dx + a * nx, mu * dy + a * ny, mu * dz + a * nz), tir


def _hit(o, d, surf: SurfaceParams, solvers, tol, hit_options, live=None):
    implicit, certify = hit_options
    c, k = surf.curvature, surf.conic
    tol = jnp.where(surf.tolerance > 0, surf.tolerance, jnp.asarray(tol, surf.tolerance.dtype))

    def closed_form(_):
        t, found = quadric_hit(o, d, c, k)
        _, g = conic_normal_slope(o, d, t, c, k)
        return t, g, status_code(found, st.OK, st.MISSED)

    def with_solver(solver):
        return lambda _: asphere_hit(o, d, surf, solver, tol, implicit, certify, live=live)

    if len(solvers) == 1:
        iterative = with_solver(solvers[0])
    else:  # per-surface iteration counts: the branch of the surface's count (ascending
        # counts; a count between two runs the larger)
        branches = [with_solver(s) for s in solvers]
        index = sum((surf.iterations > s.iterations).astype(jnp.int32) for s in solvers[:-1])
        iterative = lambda _: jax.lax.switch(index, branches, None)  # noqa: E731
    return jax.lax.cond(surf.aspheric, iterative, closed_form, None)


def _step(solver, tol, record, hit_options, basis, stop, carry, surf):
    # fail = status + 8 (surface + 1) of the first failure, 0 while the ray is alive
    x, y, z, dx, dy, dz, opl, fail, index, n1, trans = carry
    stop_index, aperture, grinder, barrel = stop
    surf, t_prev, medium, vertex = surf
    sd = surf.semi_diameter
    if basis is None:  # monochromatic: the index after the surface, evaluated once
        n2 = medium
    else:  # per ray: catalog formula or the n_d/V_d model n = a + b / lambda^2 + c / lambda^4
        glass, cat, model = medium
        lam2, inv, powers = basis
        n_model = model[0] + (model[1] + model[2] * inv) * inv
        n2 = jnp.where(cat, basis_index(glass, lam2, powers), n_model)
    z = z - t_prev
    o, d = (x, y, z), (dx, dy, dz)
    t, g, code = _hit(o, d, surf, solver, tol, hit_options, live=fail == 0)
    hx, hy, hz = x + t * dx, y + t * dy, z + t * dz
    r2 = hx * hx + hy * hy
    outside = r2 > sd * sd  # outside the clear aperture wins over a hit behind the ray
    if aperture is not None:  # the aperture replaces the stop's own circle
        at_stop = index == stop_index
        passed = jnp.where(at_stop, aperture.transmission(hx, hy), 1).astype(trans.dtype)
        outside = jnp.where(at_stop, passed <= 0, outside)
    code = jnp.where(((code == st.OK) | (code == st.NOT_BRACKETED)) & outside, st.VIGNETTED, code)
    code = jnp.where((code == st.OK) & (t < -1e-6), st.MISSED, code)
    if barrel is not None:  # a barrel stop between the last point and this hit
        blocked = _barrel_blocks(barrel, vertex, (x, y, z), (hx, hy, hz))
        code = jnp.where((code == st.OK) & blocked, st.VIGNETTED, code)
    sx, sy = g * hx, g * hy  # the surface slope (dz/dx, dz/dy)
    if grinder is not None:  # fabrication errors: slope perturbation and transmission
        dsx, dsy, dust = _grind(grinder, index, hx, hy)
        sx, sy = sx + dsx, sy + dsy
        passed = (passed if aperture is not None else 1) * dust
    inv = jax.lax.rsqrt(1 + sx * sx + sy * sy)
    nrm = (-sx * inv, -sy * inv, inv)
    dnew, tir = _refract(d, nrm, n1 / n2)
    code = jnp.where((code == st.OK) & tir, st.TIR, code)
    alive = (fail == 0) & (code == st.OK)
    keep = lambda new, old: jnp.where(alive, new, old)  # noqa: E731
    out = (
        keep(hx, x),
        keep(hy, y),
        keep(hz, z),
        keep(dnew[0], dx),
        keep(dnew[1], dy),
        keep(dnew[2], dz),
        opl + jnp.where(alive, n1 * t, 0),
        jnp.where((fail == 0) & (code != st.OK), code + 8 * (index + 1), fail),
        index + 1,
        jnp.where(alive, n2, n1),
        trans
        if (aperture is None and grinder is None)
        else jnp.where(alive, trans * passed, trans),
    )
    rec = jnp.stack([out[0], out[1], out[2] + vertex], -1) if record else None
    return out, rec


def _barrel_blocks(barrel, z_frame, p0, p1):
    """Whether the segment p0 -> p1 crosses a barrel stop's plane outside its radius.

    `barrel` is (z (B,), radius^2 (B,)) in the global frame, the points are in a frame whose
    origin lies at global z = `z_frame`. A plane z_s is crossed when lo <= z_s <= hi (lo, hi:
    the segment's z range; closed, since changing frames may round a hit on the plane to
    either side: a point on it is tested by both segments, with the same answer); the crossing
    point p0 + (z_s - z0) / (z1 - z0) (p1 - p0) is compared with the radius multiplied
    through by (z1 - z0)^2, so that nothing is divided (finite for any segment). Boolean:
    no gradient flows through it.
    """
    zs, r2 = barrel
    (x0, y0, z0), (x1, y1, z1) = p0, p1
    lo, hi = jnp.minimum(z0, z1), jnp.maximum(z0, z1)
    zl = zs - z_frame  # the stops' planes in the points' frame

    def test(_):
        dz = z1 - z0
        ex, ey, dz2 = x1 - x0, y1 - y0, dz * dz
        blocked = jnp.zeros(z0.shape, bool)
        for j in range(zs.shape[0]):  # static and few: one fused elementwise test per stop
            f = zl[j] - z0
            u, v = x0 * dz + f * ex, y0 * dz + f * ey
            blocked = blocked | ((lo <= zl[j]) & (zl[j] <= hi) & (u * u + v * v > r2[j] * dz2))
        return blocked

    # most segments cross no stop: skip the test for the whole chunk then
    some = jnp.any((jnp.min(lo) <= zl) & (zl <= jnp.max(hi)))
    return jax.lax.cond(some, test, lambda _: jnp.zeros(z0.shape, bool), None)


def _grind(grinder, index, x, y):
    """(dsx, dsy, transmission) of the grinder surface on surface `index` (none: 0, 0, 1)."""
    surfaces, branch = grinder  # tuple of grinder surfaces; branch per lens surface (0: none)
    zero = jnp.zeros_like(x)

    def none(x, y):
        return zero, zero, jnp.ones_like(x)

    def use(g):
        return lambda x, y: tuple(jnp.broadcast_to(v, x.shape).astype(x.dtype)
                                  for v in g.perturb(x, y))  # fmt: skip

    return jax.lax.switch(branch[index], [none] + [use(g) for g in surfaces], x, y)


def _to_chunks(a, nchunks, chunk, mode="constant"):
    pad = nchunks * chunk - a.shape[0]
    a = jnp.pad(a, [(0, pad)] + [(0, 0)] * (a.ndim - 1), mode=mode)
    return a.reshape((nchunks, chunk) + a.shape[1:])


def _normalized(v):
    n2 = jnp.sum(v * v, axis=-1)
    ok = n2 > 0
    return v * jax.lax.rsqrt(jnp.where(ok, n2, 1))[:, None], ok


def _trace_chunk(
    lens, origins, d, lam, status, solver, tolerance, record_path, options, aperture, grinder
):
    """One chunk of rays; `lam` is a scalar (monochromatic) or one wavelength per ray."""
    dtype = origins.dtype
    # rays without a direction (user zeros, chunk padding) are MISSED from the start; give
    # them the axis direction so that nothing computed for them is inf or NaN (gradients)
    empty = jnp.all(d == 0, axis=-1, keepdims=True)
    d = jnp.where(empty, jnp.asarray([0.0, 0.0, 1.0], dtype), d)
    if lam.ndim == 0:
        basis, medium = None, lens.indices(lam)
    else:
        lam2, powers = wavelength_basis(lam)
        basis = (lam2, 1 / lam2, powers)
        medium = (lens.glass, lens.catalog, jnp.stack(ndvd_coefficients(lens.nd, lens.vd), -1))
    nrays = origins.shape[0]
    # static: a lens without barrel stops compiles no check for them
    barrel = (lens.barrel_z, lens.barrel_radius**2) if lens.num_barrel_stops else None
    carry = (
        origins[:, 0],
        origins[:, 1],
        origins[:, 2],
        d[:, 0],
        d[:, 1],
        d[:, 2],
        jnp.zeros((nrays,), dtype),
        status,
        jnp.int32(0),
        jnp.broadcast_to(lens.object_index, (nrays,)),
        jnp.ones((nrays,), dtype),
    )
    zero = jnp.zeros((1,), dtype)
    t_prev = jnp.concatenate([zero, lens.thickness[:-1]])
    xs = (lens.surface_params(), t_prev, medium, lens.vertices)
    implicit, remat, unroll, certify = options
    step = lambda cr, s: _step(  # noqa: E731
        solver,
        tolerance,
        record_path,
        (implicit, certify),
        basis,
        (lens.stop, aperture, grinder, barrel),
        cr,
        s,
    )
    if remat:  # recompute the step in the backward pass instead of storing its residuals
        step = jax.checkpoint(step)
    carry, path = jax.lax.scan(step, carry, xs, unroll=unroll)
    x, y, z, dx, dy, dz, opl, fail, _, n_last, trans = carry
    # to the image plane (flat, unvignetted)
    z = z - lens.thickness[-1]
    ok = dz > 0
    t = safe_div(-z, dz, ok)
    alive = (fail == 0) & ok
    fail = jnp.where((fail == 0) & ~ok, st.MISSED + 8 * (lens.num_surfaces + 1), fail)
    ix, iy = x + t * dx, y + t * dy  # on the image plane
    if barrel is not None:  # a barrel stop behind the last surface: reported at surface S
        p1 = (ix, iy, jnp.zeros_like(z))  # z on the image plane exactly
        blocked = alive & _barrel_blocks(barrel, lens.image_z, (x, y, z), p1)
        fail = jnp.where(blocked, st.VIGNETTED + 8 * (lens.num_surfaces + 1), fail)
        alive = alive & ~blocked
    status = jnp.where(fail == 0, status, fail % 8)
    where_failed = fail // 8 - 1
    x, y = jnp.where(alive, ix, x), jnp.where(alive, iy, y)
    z = jnp.where(alive, 0 * z, z)
    opl = jnp.where(alive, opl + n_last * t, opl)
    positions = jnp.stack([x, y, z + lens.image_z], -1)
    directions = jnp.stack([dx, dy, dz], -1)
    trans = jnp.where(status == st.OK, trans, 0)
    return positions, directions, status, where_failed, opl, trans, path


def _grinder_table(grinder, num_surfaces):
    """(surfaces with a grinder, branch index per lens surface) for `_grind`."""
    grinder = tuple(grinder)
    if len(grinder) != num_surfaces:
        raise ValueError(
            f"grinder needs one entry per surface ({num_surfaces}), got {len(grinder)}"
        )
    used = tuple(g for g in grinder if g is not None)
    branch, j = [], 0
    for g in grinder:
        j += g is not None
        branch.append(j if g is not None else 0)
    return used, jnp.asarray(branch, jnp.int32)


@eqx.filter_jit
def trace(
    lens: LensSystem,
    rays: Rays,
    solver: AbstractRootSolver | None = None,
    *,
    record_path: bool = False,
    tolerance: float | None = None,
    chunk: int = 4096,
    implicit_gradient: bool = True,
    checkpoint: bool = True,
    unroll: int | bool = 1,
    certify: bool = True,
    aperture=None,
    grinder=None,
) -> TraceResult:
    """Trace rays from object space through every surface to the image plane.

    Args:
        lens: the lens (cast to the rays' dtype).
        rays: origins in mm in the lens frame (z = 0 at the first vertex, before it), any
            non-zero directions, wavelengths in nm.
        solver: fixed-iteration solver for aspheric surfaces (`jaxbokeh.make_solver`); by
            default the lens's own per-surface counts if it was tuned (`tune_lens`),
            otherwise `FalsePosition(2)` in float32 and `FalsePosition(4)` in float64.
        record_path: also return the hit point on every surface.
        tolerance: largest final Newton step (mm) of a converged aspheric hit; default
            1e-4 mm in float32 and 1e-9 mm in float64.
        chunk: rays traced together through all surfaces (their state stays in cache);
            rays are padded to a multiple of it. With several devices (e.g. after
            `jaxbokeh.use_cpu_cores()`), the chunks are sharded across them.
        implicit_gradient: differentiate aspheric hits by one Newton step at the root
            (implicit-function theorem); False differentiates through the iterations.
        checkpoint: rematerialise each surface step in the backward pass.
        unroll: `lax.scan` unrolling over surfaces (True: fully unrolled, as a Python loop
            would be; for benchmarks).
        certify: clip each aspheric bracket to the surface's aperture cylinder and flag a
            hit that the curvature bound cannot prove to be the ray's first crossing as
            `AMBIGUOUS` (`asphere_hit`); False skips both (faster; a grazing ray may then
            come back OK on a later crossing).
        aperture: a stop aperture (`jaxbokeh.render.CircularAperture`, `PolygonAperture`,
            `TextureAperture`) evaluated at the hit on the stop surface in its local frame,
            in place of the stop's circle: rays with transmission 0 are VIGNETTED and
            `TraceResult.transmission` carries the rest (1 without an aperture).
        grinder: fabrication errors (`jaxbokeh.grinder`): a sequence with one entry per
            surface, None or an object whose `perturb(x, y)` gives (dsx, dsy, t) at the
            hit (local frame, mm): (dsx, dsy) is added to the surface slope (dz/dx,
            dz/dy) before the normal is formed and t multiplies the ray's transmission
            (dust). Differentiable in the grinder's parameters.

    Barrel stops (`LensSystem.barrel_z`, `barrel_radius`: mechanical apertures from the
    prescription's `barrel:` list) vignette a ray whose straight segment between two of
    its consecutive points (start, surface hits, image plane) crosses a stop's plane
    farther from the axis than its radius: status VIGNETTED with `surface` the surface the
    segment leads to (a stop between surfaces i and i + 1 reports i + 1; S, the number of
    surfaces, for the segment to the image plane).

    Returns:
        `TraceResult` at the image plane, global frame, with a per-ray status.
    """
    dtype = rays.origins.dtype
    lens = lens.astype(dtype)
    if solver is None and lens.tuned:  # per-surface counts chosen for a tolerance
        counts = lens.tuned_counts or tuple(range(1, MAX_TUNED_ITERATIONS + 1))
        solvers = tuple(FalsePosition(k) for k in counts)  # one branch per count used
    else:
        if solver is None:
            solver = DEFAULT_SOLVER.get(jnp.dtype(dtype), DEFAULT_SOLVER[jnp.dtype(jnp.float32)])
        solvers = (solver,)
    if tolerance is None:
        tolerance = 1e-9 if dtype == jnp.float64 else 1e-4
    d, nonzero = _normalized(rays.directions)
    nrays = rays.count
    status = status_code(nonzero, st.OK, st.MISSED)
    ndev = jax.local_device_count() if nrays >= 2 * chunk else 1
    chunk = max(1, min(chunk, -(-nrays // ndev)))
    nchunks = -(-nrays // (chunk * ndev)) * ndev
    per_ray = (rays.origins, d, status) + (() if rays.monochromatic else (rays.wavelength,))
    # padding rays have zero directions (status MISSED) and a real wavelength (no 1/0)
    args = tuple(
        _to_chunks(a, nchunks, chunk, "edge" if i == 3 else "constant")
        for i, a in enumerate(per_ray)
    )
    if grinder is not None:
        grinder = _grinder_table(grinder, lens.num_surfaces)
    shared = (lens, rays.wavelength if rays.monochromatic else None, aperture, grinder)

    def run(shared, args):
        lens, lam, aperture, grinder = shared
        options = (implicit_gradient, checkpoint, unroll, certify)

        def fn(a):
            o, dd, s0 = a[:3]
            w = lam if lam is not None else a[3]
            return _trace_chunk(
                lens, o, dd, w, s0, solvers, tolerance, record_path, options, aperture, grinder
            )

        return jax.lax.map(fn, args)

    if ndev > 1:  # one shard of chunks per device (XLA:CPU runs a kernel on one core)
        mesh = Mesh(np.array(jax.local_devices()), ("rays",))
        run = jax.shard_map(
            run, mesh=mesh, in_specs=(P(), P("rays")), out_specs=P("rays"), check_vma=False
        )
    outs = run(shared, args)
    positions, directions, status, where_failed, opl, trans = (
        a.reshape((nchunks * chunk,) + a.shape[2:])[:nrays] for a in outs[:6]
    )
    path = None
    if record_path:
        p = jnp.moveaxis(outs[6], 0, 1)  # (surfaces, nchunks, chunk, 3)
        path = p.reshape((p.shape[0], nchunks * chunk, 3))[:, :nrays]
    return TraceResult(positions, directions, status, where_failed, opl, path, trans)
