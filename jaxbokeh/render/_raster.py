"""Flux-exact, differentiable rasterization of a traced ray grid onto the sensor.

Following Hullin et al. 2011 and Joo et al. 2016, the rays of an N x M entrance grid
(pupil or entrance plane) are joined into triangles, two per grid cell (split along the
(i, j)-(i+1, j+1) diagonal), and each triangle whose three rays are valid carries

    E = a (w0 + w1 + w2) / 3,

a = its area on the entrance grid (half the cell area), w_k = energy per unit entrance area
at its rays (radiance x transmission). E is spread uniformly over the triangle's image on
the sensor, so the irradiance follows the ray density: high where rays bunch into
caustics, low where they spread out. Folded (flipped) triangles carry their energy too.

Coverage is exact (a box filter: anti-aliased, no sampling noise). By Green's theorem the
area of a triangle inside pixel (r, c) is, over its directed edges e (pixel units, x =
column, y = row coordinate),

    area = - sum_e int_{x in [c, c + 1]} clamp(y_e(x) - r, 0, 1) dx,

in closed form per edge and pixel. Its derivative is Reynolds' transport theorem (a custom
JVP): moving edge a -> b changes the area in a pixel by the normal velocity integrated over
the part of the edge inside it. Each triangle is evaluated on a K x K footprint of pixels
(K = `footprint`) and scatter-added (one windowed scatter per chunk of grid rows).

A chunk whose triangles do not all fit their footprints is drawn with every triangle cut
into s^2 congruent sub-triangles on a barycentric lattice, each carrying E / s^2 (the same
image: the map is affine on a triangle), s = ceil(size / (K - 1)) <= `max_subdivision`,
chosen per chunk with `lax.switch`: chunks of small triangles pay nothing for it.
Sub-triangles still too large deposit their energy as 1-px boxes at their centroids
(energy kept, image approximate).

Degenerate triangles: below a signed area tau = sqrt(eps) px^2 (3.5e-4 px^2 in float32,
1.5e-8 in float64) the exact coverage is rounding noise over a vanishing area (a point in
focus), so the fraction 1 - |S| / tau of the energy goes, continuously in S, to a box over
the triangle's bounding box widened to at least 1 px (the bilinear splat of its centre).
Each triangle's energy is thus kept exactly: the image sums to the energy of the valid
triangles to rounding, and a triangle partly off the sensor loses only its off-sensor part.
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float

from jaxbokeh._arrays import safe_div

__all__ = ["Sensor", "rasterize"]

_BOX = 1.0  # px: smallest box splat (a 1-px box is the bilinear splat of its centre)
_SMALL = 2  # px: the footprint of chunks whose triangles are all up to 1 px


class Sensor(eqx.Module):
    """A flat sensor of `shape = (height, width)` square pixels of side `pitch` (mm),
    centred at `centre = (x0, y0)` (mm) in the image-plane frame.

    Pixel (i, j) (row i, column j) covers

        x in [x0 - W p / 2 + j p, x0 - W p / 2 + (j + 1) p],
        y in [y0 + H p / 2 - (i + 1) p, y0 + H p / 2 - i p]:

    columns run towards +x and row 0 is the top edge (largest y), so `imshow(image)` shows
    +x to the right and +y up (the sensor seen from behind, looking back at the lens).
    """

    shape: tuple[int, int] = eqx.field(static=True)
    pitch: Float[ArrayLike, ""]
    centre: Float[ArrayLike, " 2"]

    def __init__(self, shape, pitch, centre=(0.0, 0.0)):
        h, w = (int(n) for n in shape)
        if h < 1 or w < 1:
            raise ValueError(f"sensor shape must be positive, got {shape}")
        self.shape = (h, w)
        self.pitch = pitch
        self.centre = centre

    def corner(self, dtype) -> Float[Array, " 2"]:
        """(x, y) in mm of the top-left corner of pixel (0, 0)."""
        p = jnp.asarray(self.pitch, dtype)
        x0, y0 = (jnp.asarray(c, dtype) for c in self.centre)
        h, w = self.shape
        return jnp.stack([x0 - w * p / 2, y0 + h * p / 2])

    def to_pixels(self, xy: Float[Array, "... 2"]) -> Float[Array, "... 2"]:
        """Continuous pixel coordinates (column, row) of points (x, y) in mm: pixel (i, j)
        is the unit square [j, j + 1] x [i, i + 1]."""
        corner = self.corner(xy.dtype)
        p = jnp.asarray(self.pitch, xy.dtype)
        return jnp.stack([(xy[..., 0] - corner[0]) / p, (corner[1] - xy[..., 1]) / p], -1)

    def pixel_centres(self, dtype=float) -> Float[Array, "height width 2"]:
        """(x, y) in mm of every pixel's centre."""
        corner, p = self.corner(dtype), jnp.asarray(self.pitch, dtype)
        h, w = self.shape
        x = corner[0] + (jnp.arange(w, dtype=dtype) + 0.5) * p
        y = corner[1] - (jnp.arange(h, dtype=dtype) + 0.5) * p
        return jnp.stack(jnp.broadcast_arrays(x[None, :], y[:, None]), -1)

    def extent(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) in mm, for matplotlib's `imshow(extent=...)`."""
        h, w = self.shape
        x0, y0 = (float(c) for c in self.centre)
        p = float(self.pitch)
        return (x0 - w * p / 2, x0 + w * p / 2, y0 - h * p / 2, y0 + h * p / 2)


# Layout: the per-pixel work runs on flat (T,) arrays, one per vertex, edge, row and
# column (Python lists unrolled at trace time), so that XLA:CPU fuses it into loops over
# the triangles that it vectorizes; on arrays with the small axes (3 edges, k rows, k
# columns) last it ran one scalar lane at a time. Triangles are (3 vertices, 2, T) arrays
# between the steps. Reductions over their leading axes are written out (_over): jaxlib
# 0.10.2's XLA:CPU miscompiled a fused jnp.sum over the major axis of (3, k, k, T) terms.


def _over(op, x):
    """op folded over the leading axis of x, one slice at a time."""
    return functools.reduce(op, [x[i] for i in range(x.shape[0])])


def _vertices(tri):
    """Column and row coordinates of the three vertices: two tuples of (T,) arrays."""
    return tuple(tri[i, 0] for i in range(3)), tuple(tri[i, 1] for i in range(3))


@functools.partial(jax.custom_jvp, nondiff_argnums=(2, 3))
def _coverage(u, v, k, delta):
    """Signed exact coverage of triangles, vertices u (columns) and v (rows) as tuples of 3
    (T,) arrays in local pixel coordinates (all in [0, k]), on the k x k footprint:
    cov[row][column], each (T,)."""
    dtype = u[0].dtype
    terms = [[[] for _ in range(k)] for _ in range(k)]
    for e in range(3):
        ua, va, ub, vb = u[e], v[e], u[(e + 1) % 3], v[(e + 1) % 3]
        du, dv = ub - ua, vb - va
        slope = dv * safe_div(1, du)  # per edge, once per triangle
        sgn = jnp.where(du > 0, 1, -1).astype(dtype)
        umin, umax = jnp.minimum(ua, ub), jnp.maximum(ua, ub)
        for c in range(k):
            xl, xr = jnp.clip(umin, c, c + 1), jnp.clip(umax, c, c + 1)
            yl, yr = va + (xl - ua) * slope, va + (xr - ua) * slope
            ylo, yhi = jnp.minimum(yl, yr), jnp.maximum(yl, yr)
            span = yhi - ylo
            # mean of clamp(t, 0, 1) for t uniform on [lo, hi]; well conditioned (lo, hi
            # and their clamps differ from span by exact subtractions), except for 0 / 0
            # when span -> 0: below delta the midpoint (error <= span / 8, exact sums)
            flat = span <= delta
            inv = safe_div(1, span, ~flat)
            width = sgn * (xr - xl)
            for r in range(k):
                lo, hi = ylo - r, yhi - r
                a, b = jnp.clip(lo, 0, 1), jnp.clip(hi, 0, 1)
                above = jnp.maximum(hi, 1) - jnp.maximum(lo, 1)
                mean = ((b - a) * (a + b) / 2 + above) * inv
                mean = jnp.where(flat, jnp.clip((lo + hi) / 2, 0, 1), mean)
                terms[r][c].append(width * mean)
    return tuple(tuple(-(t[0] + t[1] + t[2]) for t in row) for row in terms)


def _slab(a, e, j):
    """Parameter interval [t0, t1] of a + t e inside the unit slab [j, j + 1]."""
    ok = jnp.abs(e) > jnp.sqrt(jnp.finfo(a.dtype).tiny)
    inv = safe_div(1, e, ok)
    ta, tb = (j - a) * inv, (j + 1 - a) * inv
    inside = (a >= j) & (a <= j + 1)
    t0 = jnp.where(ok, jnp.minimum(ta, tb), jnp.where(inside, 0, 1))
    t1 = jnp.where(ok, jnp.maximum(ta, tb), jnp.where(inside, 1, 0))
    return t0, t1


@_coverage.defjvp
def _coverage_jvp(k, delta, primals, tangents):
    """Reynolds transport: moving the boundary changes the area inside a pixel by the
    normal velocity integrated over the part of the boundary inside it. On edge a -> b
    (a + t e) the velocity is (1 - t) da + t db and n = (e_v, -e_u), so

        d cov = sum_e (da . n) int (1 - t) dt + (db . n) int t dt,  t in the pixel."""
    u, v = primals
    du, dv = tangents
    cov = _coverage(u, v, k, delta)
    terms = [[[] for _ in range(k)] for _ in range(k)]
    for e in range(3):
        f = (e + 1) % 3
        eu, ev = u[f] - u[e], v[f] - v[e]
        tx = [_slab(u[e], eu, c) for c in range(k)]  # columns
        ty = [_slab(v[e], ev, r) for r in range(k)]  # rows
        va = du[e] * ev - dv[e] * eu
        vb = du[f] * ev - dv[f] * eu
        for r in range(k):
            for c in range(k):
                t0 = jnp.maximum(jnp.maximum(tx[c][0], ty[r][0]), 0)
                t1 = jnp.maximum(jnp.minimum(jnp.minimum(tx[c][1], ty[r][1]), 1), t0)
                first = (t1 - t0) * (t0 + t1) / 2  # int t dt; int (1 - t) dt = (t1 - t0) - first
                rest = (t1 - t0) - first
                terms[r][c].append(va * rest + vb * first)
    dcov = tuple(tuple(t[0] + t[1] + t[2] for t in row) for row in terms)
    return cov, dcov


def _interval_fraction(lo, hi, k):
    """Fraction of [lo, hi] (hi - lo > 0) in each unit cell [j, j + 1], j < k: k (T,)."""
    return [(jnp.clip(hi, j, j + 1) - jnp.clip(lo, j, j + 1)) / (hi - lo) for j in range(k)]


def _box(tri):
    """The triangle's bounding box widened to at least _BOX px: (lo, hi), each (2, T)."""
    lo, hi = _over(jnp.minimum, tri), _over(jnp.maximum, tri)
    centre, half = (lo + hi) / 2, jnp.maximum(hi - lo, _BOX) / 2
    return centre - half, centre + half


def _fits(tri, k):
    """Whether each triangle and its box lie inside the k x k footprint at floor(box lo)."""
    lo, hi = _box(tri)
    return _over(jnp.logical_and, hi - jnp.floor(lo) <= k)


def _footprint(tri, energy, k, limits):
    """Pixel values of triangles (3, 2, T) (pixel coordinates) with energies (T,) on their
    k x k footprints: (origin (T, 2) as (row, column), values[row][column], each (T,))."""
    dtype = tri.dtype
    eps = jnp.finfo(dtype).eps
    lo, hi = _box(tri)
    fits = _over(jnp.logical_and, hi - jnp.floor(lo) <= k)
    centroid = _over(jnp.add, tri) / 3  # fallback: a 1-px box at the centroid
    lo = jnp.where(fits, lo, centroid - _BOX / 2)
    hi = jnp.where(fits, hi, centroid + _BOX / 2)
    origin = jax.lax.stop_gradient(jnp.clip(jnp.floor(lo), -k, limits[:, None]))
    u, v = _vertices(tri - origin)
    cov = _coverage(u, v, k, float(np.sqrt(np.finfo(dtype).eps)))
    # one copy of cov for its sum and the pixels: recomputed in two fusions it can differ
    # by rounding, which 1 / tau would amplify into a flux error for degenerate triangles
    cov = jax.lax.optimization_barrier(cov)
    area = functools.reduce(jnp.add, [x for row in cov for x in row])  # signed
    tau = jnp.sqrt(eps)
    denom = jnp.where(area >= 0, 1, -1).astype(dtype) * jnp.maximum(jnp.abs(area), tau)
    exact = jnp.where(fits, energy / denom, 0)
    share = jnp.where(fits, jnp.abs(area) / jnp.maximum(jnp.abs(area), tau), 0)
    fx = _interval_fraction(lo[0] - origin[0], hi[0] - origin[0], k)
    fy = _interval_fraction(lo[1] - origin[1], hi[1] - origin[1], k)
    rest = energy * (1 - share)
    values = [[exact * cov[r][c] + rest * fy[r] * fx[c] for c in range(k)] for r in range(k)]
    return jnp.stack([origin[1], origin[0]], -1).astype(jnp.int32), values


def _scatter(image, origin, values, pad):
    """Add values[r][c] (T,) at pixels origin + (r, c) (origin (T, 2) as (row, column)) of
    an image padded by pad: one scatter of T scalars per footprint pixel, each fed by its
    own (T,) array (a stacked (T, k, k) input would be fused and recomputed per element)."""
    dims = jax.lax.ScatterDimensionNumbers(
        update_window_dims=(), inserted_window_dims=(0, 1), scatter_dims_to_operand_dims=(0, 1)
    )
    base = origin + pad
    for r, row in enumerate(values):
        for c, x in enumerate(row):
            at = base + jnp.asarray([r, c], base.dtype)
            image = jax.lax.scatter_add(
                image, at, x, dims, mode=jax.lax.GatherScatterMode.PROMISE_IN_BOUNDS
            )
    return image


def _sub_triangle(tri, index, s):
    """Sub-triangle `index` (< s^2) of the s x s barycentric lattice: strip t = floor(sqrt
    index) holds t + 1 upright and t inverted triangles, lattice row j = s - 1 - t."""
    dtype = tri.dtype
    t = jnp.floor(jnp.sqrt(index.astype(dtype) + 0.5)).astype(index.dtype)
    m = index - t * t
    i, j, up = m // 2, s - 1 - t, m % 2 == 0
    lattice = lambda *a: jnp.asarray(a, index.dtype)  # noqa: E731
    di = jnp.where(up, lattice(0, 1, 0), lattice(1, 1, 0))
    dj = jnp.where(up, lattice(0, 0, 1), lattice(0, 1, 1))
    a = ((i + di).astype(dtype) / s.astype(dtype))[:, None, None]  # (3, 1, 1)
    b = ((j + dj).astype(dtype) / s.astype(dtype))[:, None, None]
    v0, e1, e2 = tri[:1], tri[1:2] - tri[:1], tri[2:] - tri[:1]
    return v0 + a * e1 + b * e2  # (3, 2, T); shared lattice points are bitwise equal


def _direct(k, pad, shape, tri, energy):
    """Image (padded by pad >= k on each side) of triangles that fit k x k footprints."""
    h, w = shape
    image = jnp.zeros((h + 2 * pad, w + 2 * pad), tri.dtype)
    return _scatter(image, *_footprint(tri, energy, k, jnp.asarray([w, h], tri.dtype)), pad)


def _subdivided(k, shape, s_max, tri, energy, s):
    """Image of triangles cut into s^2 sub-triangles (2 <= s <= s_max, traced), one
    sub-triangle of every triangle per step of a fixed-length scan."""
    h, w = shape
    limits = jnp.asarray([w, h], tri.dtype)

    @jax.checkpoint
    def values(index):
        sub = _sub_triangle(tri, index, s)
        return _footprint(sub, energy / (s * s).astype(tri.dtype), k, limits)

    def step(image, index):
        add = lambda im: _scatter(im, *values(index), k)  # noqa: E731
        return jax.lax.cond(index < s * s, add, lambda im: im, image), None

    image = jnp.zeros((h + 2 * k, w + 2 * k), tri.dtype)
    return jax.lax.scan(step, image, jnp.arange(s_max * s_max, dtype=jnp.int32))[0]


def _subdivision(tri, active, k, s_max):
    """Sub-triangles per edge for a chunk: 0 if it has no active triangle, 1 if all fit
    their footprints, else the s <= s_max that brings them to k - 1 px."""
    size = _over(jnp.maximum, _over(jnp.maximum, tri) - _over(jnp.minimum, tri))
    s = jnp.clip(jnp.ceil(size / (k - 1)), 2, s_max).astype(jnp.int32)
    s = jnp.where(_fits(tri, k) | ~active, 1, s)
    return jnp.where(jnp.any(active), jnp.max(s), 0)


def _triangles(pix, weights, valid, area, shape):
    """The chunk's triangles (3, 2, T), energies (T,) and active flags (T,) from rays
    (pix (2, R + 1, M), weights and valid (R + 1, M)) and cell areas (R, M - 1); cells
    split along the (0,0)-(1,1) diagonal."""
    h, w = shape
    corners = [(slice(None, -1), slice(None, -1)), (slice(None, -1), slice(1, None))]
    corners += [(slice(1, None), slice(1, None)), (slice(1, None), slice(None, -1))]
    p = [pix[(slice(None), *c)] for c in corners]  # (2, R, M - 1) each
    wt, ok = ([a[c] for c in corners] for a in (weights, valid))
    tris = [(0, 1, 2), (0, 2, 3)]
    tri = jnp.stack([jnp.stack([p[t[i]] for t in tris], 1) for i in range(3)])
    energy = jnp.stack([area / 2 * (wt[a] + wt[b] + wt[c]) / 3 for a, b, c in tris])
    good = jnp.stack([ok[a] & ok[b] & ok[c] for a, b, c in tris])  # (2, R, M - 1)
    lo, hi = _over(jnp.minimum, tri), _over(jnp.maximum, tri)  # (2 coordinates, 2, R, M - 1)
    size = jnp.asarray([w, h], pix.dtype)[:, None, None, None]
    on_sensor = _over(jnp.logical_and, (hi >= 0) & (lo <= size))
    active = good & on_sensor
    tri = jnp.where(active, tri, 0)  # nothing of a dead ray is used
    energy = jnp.where(active, energy, 0)
    return tri.reshape(3, 2, -1), energy.reshape(-1), active.reshape(-1)


def rasterize(
    positions: Float[Array, "n m 2"],
    weights: Float[Array, "n m"],
    valid: Bool[Array, "n m"],
    sensor: Sensor,
    *,
    cell_area: Float[ArrayLike, ""] | Float[ArrayLike, "n-1 m-1"] = 1.0,
    footprint: int = 3,
    max_subdivision: int = 16,
    chunk: int = 16384,
) -> Float[Array, "height width"]:
    """Energy per pixel of the triangles of a traced ray grid, exactly box-filtered.

    Args:
        positions: sensor-plane (x, y) in mm of the rays of an N x M entrance grid (a
            trailing z, as in `TraceResult.positions`, is ignored). Sets the dtype.
        weights: energy per unit entrance area at each ray (radiance x transmission).
        valid: rays that reached the sensor; a triangle counts only if its three rays do.
            Non-finite positions or weights count as invalid.
        sensor: the `Sensor` (pixel grid, pitch, centre; row 0 is +y).
        cell_area: entrance-grid cell area (scalar, or one per cell, (N - 1, M - 1)), in the
            units the result should carry (e.g. mm^2 on the entrance pupil).
        footprint: K, the side in pixels of each triangle's exact footprint; triangles
            with a bounding box up to K - 1 px are drawn directly.
        max_subdivision: most sub-triangles per edge for larger triangles: exact up to
            `(K - 1) * max_subdivision` px (32 by default); larger ones are approximated.
        chunk: grid cells per block of rows: the unit of memory and of subdivision.

    Returns:
        (height, width) energy per pixel (a flux, not a density: divide by pitch^2 for
        irradiance), summing to the energy of the valid triangles inside the sensor,
        sum_T a_T (w0 + w1 + w2) / 3, to rounding.
    """
    # as an array, not a static Python float: no recompilation for every new grid
    cell_area = jnp.asarray(cell_area)
    positions, weights, valid = (_on_one_device(a) for a in (positions, weights, valid))
    return _rasterize(
        positions, weights, valid, sensor, cell_area, footprint, max_subdivision, chunk
    )


def _on_one_device(x):
    """A concrete array sharded over several devices (a trace's output), gathered onto the
    first of them: the raster is one program, and partitioned by sharding propagation it
    ran 2x slower (and the same program gives the same bits whatever the device count)."""
    if not isinstance(x, jax.Array) or isinstance(x, jax.core.Tracer):
        return x
    devices = x.sharding.device_set
    return jax.device_put(x, min(devices, key=lambda d: d.id)) if len(devices) > 1 else x


def _pad_rows(pix, weights, valid, area, rows):
    """Pad the grid to a whole number of chunks of `rows` cell rows (invalid rays)."""
    pad = -(-area.shape[0] // rows) * rows - area.shape[0]
    rows_of = lambda a, mode="constant": jnp.pad(  # noqa: E731
        a, [(0, pad)] + [(0, 0)] * (a.ndim - 1), mode=mode
    )
    return rows_of(pix, "edge"), rows_of(weights), rows_of(valid), rows_of(area)


def _chunk_image(grid, i, rows, shape, k, s_max):
    """Padded image of cell rows [i rows, (i + 1) rows) of the grid."""
    pix, weights, valid, area = grid
    cut = lambda a, size: jax.lax.dynamic_slice_in_dim(a, i * rows, size)  # noqa: E731
    rays = (jnp.moveaxis(cut(pix, rows + 1), -1, 0), cut(weights, rows + 1), cut(valid, rows + 1))
    tri, energy, active = _triangles(*rays, cut(area, rows), shape)
    s = _subdivision(tri, active, k, s_max)
    # a chunk of triangles that all fit 2 x 2 footprints (up to 1 px) is drawn on those:
    # the same exact coverage on 4 pixels instead of k^2 (the others are zero)
    small = jnp.all(_fits(tri, _SMALL) | ~active) if k > _SMALL else False
    # each branch keeps only its inputs for the backward pass (recomputed there)
    branches = [
        lambda t, e, s: jnp.zeros((shape[0] + 2 * k, shape[1] + 2 * k), t.dtype),
        jax.checkpoint(lambda t, e, s: _direct(_SMALL, k, shape, t, e)),
        jax.checkpoint(lambda t, e, s: _direct(k, k, shape, t, e)),
        jax.checkpoint(lambda t, e, s: _subdivided(k, shape, s_max, t, e, s)),
    ]
    which = jnp.where(s == 0, 0, jnp.where(s == 1, jnp.where(small, 1, 2), 3))
    return jax.lax.switch(which, branches, tri, energy, s)


@eqx.filter_jit
def _rasterize(positions, weights, valid, sensor, cell_area, footprint, max_subdivision, chunk):
    xy = positions[..., :2]
    dtype = xy.dtype
    n, m = xy.shape[:2]
    if n < 2 or m < 2 or weights.shape != (n, m) or valid.shape != (n, m):
        raise ValueError(f"need an N x M grid (N, M >= 2) of rays, got {positions.shape}")
    if footprint < 2 or max_subdivision < 1:
        raise ValueError(f"need footprint >= 2, max_subdivision >= 1: {footprint, max_subdivision}")
    weights = weights.astype(dtype)
    valid = valid & jnp.all(jnp.isfinite(xy), axis=-1) & jnp.isfinite(weights)
    pix = sensor.to_pixels(jnp.where(valid[..., None], xy, 0))
    weights = jnp.where(valid, weights, 0)
    area = jnp.broadcast_to(cell_area.astype(dtype), (n - 1, m - 1))
    rows = max(1, min(chunk // (m - 1), n - 1))
    grid = _pad_rows(pix, weights, valid, area, rows)
    k, (h, w) = footprint, sensor.shape

    def body(image, i):
        return image + _chunk_image(grid, i, rows, (h, w), k, max_subdivision), None

    image = jnp.zeros((h + 2 * k, w + 2 * k), dtype)
    steps = jnp.arange(grid[3].shape[0] // rows, dtype=jnp.int32)
    image = jax.lax.scan(body, image, steps)[0]
    return image[k : k + h, k : k + w]
