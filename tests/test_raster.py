"""The sensor rasterizer: flux, exact coverage of an ideal lens's disc, convergence to a
brute-force ray histogram, gradients against finite differences, degenerate input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxbokeh.render import Sensor, rasterize

SENSOR = Sensor((64, 64), 0.05)  # 3.2 mm square, centred on the axis


def grid(n, half=1.0):
    """An n x n entrance grid over [-half, half]^2: X, Y (n, n) and the cell area."""
    g = np.linspace(-half, half, n)
    x, y = np.meshgrid(g, g)
    return x, y, (g[1] - g[0]) ** 2


def warp(x, y):
    """A smooth, injective distortion of [-1, 1]^2 (mm), inside SENSOR."""
    r2 = x * x + y * y
    return 1.2 * x * (1 + 0.1 * r2) + 0.15 * np.sin(2 * y), 1.1 * y - 0.1 * x * x + 0.05


def weight(x, y):
    return 1 + 0.5 * np.sin(2 * x + y)


def triangle_energy(w, valid, area):
    """sum over valid triangles of a_T (w0 + w1 + w2) / 3, cells split along (0,0)-(1,1)."""
    c = [w[:-1, :-1], w[:-1, 1:], w[1:, 1:], w[1:, :-1]]
    ok = [valid[:-1, :-1], valid[:-1, 1:], valid[1:, 1:], valid[1:, :-1]]
    total = 0.0
    for a, b, d in ((0, 1, 2), (0, 2, 3)):
        keep = ok[a] & ok[b] & ok[d]
        total += np.sum(np.where(keep, area / 2 * (c[a] + c[b] + c[d]) / 3, 0))
    return total


def supersampled(sensor, inside, s=32):
    """Pixel-area fraction of the region `inside(x, y)` by s x s samples per pixel."""
    h, w = sensor.shape
    p = sensor.pitch
    xs = -w * p / 2 + (np.arange(w * s) + 0.5) * p / s
    ys = h * p / 2 - (np.arange(h * s) + 0.5) * p / s
    return inside(xs[None, :], ys[:, None]).reshape(h, s, w, s).mean(axis=(1, 3))


def render(x, y, w, valid, area, sensor=SENSOR, dtype=jnp.float64, **kw):
    pos = jnp.asarray(np.stack([x, y], -1), dtype)
    w, valid, area = jnp.asarray(w, dtype), jnp.asarray(valid), jnp.asarray(area, dtype)
    return rasterize(pos, w, valid, sensor, cell_area=area, **kw)


def embedded(x, y, w, valid, size=65):
    """An n x n grid in the corner of a size x size one (the rest invalid): one compiled
    rasterizer for every n."""
    n = x.shape[0]
    out = [np.zeros((size, size)) for _ in range(3)] + [np.zeros((size, size), bool)]
    for a, b in zip(out, (x, y, w, valid), strict=True):
        a[:n, :n] = b
    return out


def test_flux_conserved_smooth_warp():
    """A smooth warp inside the sensor, one entrance area per cell: every triangle's energy
    lands in some pixel (measured relative error 1e-15)."""
    x, y, area = grid(65)
    area = area * (1 + 0.2 * np.random.default_rng(0).random((64, 64)))
    px, py = warp(x, y)
    valid = np.ones(x.shape, bool)
    img = render(px, py, weight(x, y), valid, area)
    expected = triangle_energy(weight(x, y), valid, area)
    assert img.shape == (64, 64) and img.dtype == jnp.float64
    assert abs(float(jnp.sum(img)) / expected - 1) < 1e-5
    assert float(jnp.min(img)) >= -1e-15


def test_float32_matches_float64():
    """float32 (the GPU default) keeps the flux and agrees with float64 pixel by pixel."""
    x, y, area = grid(65)
    px, py = warp(x, y)
    valid = np.ones(x.shape, bool)
    img32 = render(px, py, weight(x, y), valid, area, dtype=jnp.float32)
    img64 = render(px, py, weight(x, y), valid, area)
    assert img32.dtype == jnp.float32
    expected = triangle_energy(weight(x, y), valid, area)
    assert abs(float(jnp.sum(img32.astype(jnp.float64))) / expected - 1) < 1e-5
    err = np.max(np.abs(np.asarray(img32, np.float64) - np.asarray(img64)))
    assert err < 1e-5 * float(jnp.max(img64))


def test_off_sensor_part_only_is_lost():
    """A uniform square half off the sensor's right edge keeps exactly its inside part."""
    x, y, area = grid(65, 0.8)
    valid = np.ones(x.shape, bool)
    img = render(x + 1.6, y, np.ones_like(x), valid, area)  # x in [0.8, 2.4], edge at 1.6
    assert abs(float(jnp.sum(img)) - 0.8 * 1.6) < 1e-12
    assert np.allclose(np.asarray(img)[16:48, 48:], 0.05**2)  # density 1 per mm^2


def test_ideal_lens_uniform_disc():
    """An ideal lens maps the pupil disc (valid rays inside the unit circle) uniformly
    onto a disc of radius 1.2 mm (24 px): uniform inside, anti-aliased edge, L1 error
    against the exact pixel-area fraction <= 1% (measured 0.44%: the staircase of whole
    valid triangles inside the circle, which shrinks as 1/N)."""
    x, y, area = grid(513)
    valid = x * x + y * y <= 1
    c, radius = (0.0131, -0.0217), 1.2
    img = np.asarray(render(c[0] + radius * x, c[1] + radius * y, np.ones_like(x), valid, area))
    disc = supersampled(SENSOR, lambda u, v: (u - c[0]) ** 2 + (v - c[1]) ** 2 <= radius**2)
    full = (SENSOR.pitch / radius) ** 2  # energy per pixel: entrance / sensor area ratio
    error = np.sum(np.abs(img - full * disc)) / np.sum(full * disc)
    print(f"disc coverage L1 error {error:.2e}")
    assert error <= 0.01
    interior = supersampled(SENSOR, lambda u, v: (u - c[0]) ** 2 + (v - c[1]) ** 2 <= 1.1**2) == 1
    assert np.ptp(img[interior]) < 1e-12 * full
    edge = (disc > 0.05) & (disc < 0.95)
    assert edge.sum() > 100 and np.all((img[edge] > 0) & (img[edge] < full))
    assert np.max(np.abs(img[edge] - full * disc[edge])) < 0.1 * full


def histogram(sensor, n, seed=0):
    """Brute-force reference: n^2 stratified jittered rays through `warp`, binned."""
    rng = np.random.default_rng(seed)
    h, w = sensor.shape
    p, step = sensor.pitch, 2 / n
    out = np.zeros(h * w)
    for rows in np.array_split(np.arange(n), 8):
        x = -1 + step * (np.arange(n)[None, :] + rng.random((len(rows), n)))
        y = -1 + step * (rows[:, None] + rng.random((len(rows), n)))
        px, py = warp(x, y)
        col = np.floor((px + w * p / 2) / p).astype(int)
        row = np.floor((h * p / 2 - py) / p).astype(int)
        ok = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        energy = weight(x, y) * step * step
        out += np.bincount((row * w + col)[ok], weights=energy[ok], minlength=h * w)
    return out.reshape(h, w)


def test_converges_to_ray_histogram():
    """Against 4096^2 jittered rays (noise floor ~9e-4), the L1 error falls by >= 1.5x per
    doubling of N (measured 0.106, 0.042, 0.016, 0.0045 for N = 5, 9, 17, 33: 2.5x, 2.6x,
    3.6x, order 1.3 to 1.8; triangles of 16 px down to 2.5 px)."""
    ref = histogram(SENSOR, 4096)
    errors = []
    for n in (5, 9, 17, 33):
        x, y, area = grid(n)
        px, py = warp(x, y)
        img = np.asarray(render(*embedded(px, py, weight(x, y), np.ones(x.shape, bool)), area))
        errors.append(np.sum(np.abs(img - ref)) / np.sum(ref))
    ratios = np.asarray(errors[:-1]) / np.asarray(errors[1:])
    print("L1 errors", np.round(errors, 5), "orders", np.round(np.log2(ratios), 2))
    assert np.all(ratios >= 1.5)


SMALL = Sensor((8, 8), 0.1)
TARGET = jnp.asarray(np.random.default_rng(3).normal(size=(8, 8)))


def small_loss(pos, w, valid, area):
    """sum(image x a random target) for a 6 x 6 grid on 8 x 8 pixels, one row per chunk."""
    img = rasterize(pos, w, jnp.asarray(valid), SMALL, cell_area=area, chunk=5)
    return jnp.sum(img * TARGET)


def small_case():
    """The lower rows spread into 2-3 px triangles (subdivided), the rest about 1 px."""
    x, y, area = grid(6, 0.35)
    px = x * (1 + 0.9 * (y + 0.35)) + 0.013
    py = 0.9 * y + 0.2 * x * x - 0.021
    w = 1 + 0.3 * np.random.default_rng(3).random(x.shape)
    return jnp.asarray(np.stack([px, py], -1)), jnp.asarray(w), np.ones(x.shape, bool), area


def test_gradients_match_finite_differences():
    pos, w, valid, area = small_case()
    loss = lambda p, w: small_loss(p, w, valid, jnp.asarray(area))  # noqa: E731
    gp, gw = jax.grad(loss, argnums=(0, 1))(pos, w)
    eps = 1e-6
    for i, j, d in ((2, 3, 0), (2, 3, 1), (5, 1, 0), (0, 4, 1)):
        e = jnp.zeros_like(pos).at[i, j, d].set(eps)
        fd = (loss(pos + e, w) - loss(pos - e, w)) / (2 * eps)
        assert abs(float(gp[i, j, d]) - float(fd)) < 1e-6 * (1 + abs(float(fd)))
    fd_w = np.zeros(w.shape)
    for i in range(6):
        for j in range(6):
            e = jnp.zeros_like(w).at[i, j].set(eps)
            fd_w[i, j] = (loss(pos, w + e) - loss(pos, w - e)) / (2 * eps)
    assert np.max(np.abs(np.asarray(gw) - fd_w)) < 1e-7
    # forward mode (the coverage's custom JVP) agrees with reverse mode
    t = jnp.asarray(np.random.default_rng(4).normal(size=pos.shape))
    _, jvp = jax.jvp(lambda p: loss(p, w), (pos,), (t,))
    assert abs(float(jvp) - float(jnp.sum(gp * t))) < 1e-10 * (1 + abs(float(jvp)))


def test_degenerate_and_invalid_rays_give_no_nan():
    """Rows 0-1 all at one point (in focus), row 2 on a line, rows 3-5 folded back over
    themselves; rays with NaN / inf positions, some of them marked valid."""
    x, y, area = grid(6, 0.35)
    px, py = x.copy(), y.copy()
    px[:2], py[:2] = 0.0234, -0.0567
    py[2] = 0.1
    px[3:] = np.abs(x[3:]) * 0.5
    px[4, 2], py[5, 5], px[0, 0] = np.nan, np.inf, np.inf
    valid = np.ones(x.shape, bool)
    valid[4, 2] = False  # NaN and marked invalid; the infs are marked valid
    pos, w = jnp.asarray(np.stack([px, py], -1)), jnp.ones(x.shape)
    img = rasterize(pos, w, jnp.asarray(valid), SMALL, cell_area=jnp.asarray(area), chunk=5)
    assert np.all(np.isfinite(np.asarray(img)))
    finite = valid & np.isfinite(px) & np.isfinite(py)
    expected = triangle_energy(np.ones(x.shape), finite, area)
    assert abs(float(jnp.sum(img)) - expected) < 1e-12  # folded triangles count too
    assert float(jnp.min(img)) > -1e-12
    loss = lambda p, w: small_loss(p, w, valid, jnp.asarray(area))  # noqa: E731
    gp, gw = jax.grad(loss, argnums=(0, 1))(pos, w)
    assert np.all(np.isfinite(np.asarray(gp))) and np.all(np.isfinite(np.asarray(gw)))
    assert np.any(np.asarray(gp) != 0)


def test_large_triangles_are_exact():
    """A sheared square (affine: its image does not depend on the ray count) drawn by a
    3 x 3 grid, triangles of ~20 px (cut into 10^2), equals the 33 x 33 grid's image and
    the supersampled parallelogram. One cell over the whole sensor (beyond 32 px) still
    keeps its energy."""

    def image(n, half=1.0):
        x, y, area = grid(n, half)
        u, v = x + 0.3 * y + 0.02, y - 0.2 * x - 0.03
        return np.asarray(render(*embedded(u, v, np.ones_like(x), np.ones(x.shape, bool)), area))

    coarse, fine = image(3), image(33)
    assert np.max(np.abs(coarse - fine)) < 1e-13
    det = 1 + 0.3 * 0.2

    def inside(u, v):
        x = (u - 0.02 - 0.3 * (v + 0.03)) / det  # inverse of the shear
        y = (v + 0.03 + 0.2 * (u - 0.02)) / det
        return (np.abs(x) <= 1) & (np.abs(y) <= 1)

    ref = supersampled(SENSOR, inside) * SENSOR.pitch**2 / det
    assert np.sum(np.abs(fine - ref)) / np.sum(ref) < 2e-3
    assert abs(np.sum(image(2, 1.15)) - 4 * 1.15**2) < 1e-12


def test_point_in_focus_is_a_bilinear_splat():
    """All rays at one point: the energy lands in the 2 x 2 pixels around it (a 1-px box)."""
    x, y, area = grid(8)
    px, py = np.full_like(x, 0.0123), np.full_like(y, -0.031)
    img = np.asarray(render(*embedded(px, py, np.ones_like(x), np.ones(x.shape, bool)), area))
    assert np.count_nonzero(img) <= 4 and abs(img.sum() - 4.0) < 1e-12
    u, v = np.asarray(SENSOR.to_pixels(jnp.asarray([0.0123, -0.031])))
    rows, cols = np.nonzero(img)
    centre = np.sum(img[rows, cols] * (cols + 0.5)), np.sum(img[rows, cols] * (rows + 0.5))
    assert np.allclose(np.asarray(centre) / img.sum(), [u, v])


def test_sensor_convention():
    """Row 0 is the top (+y), column 0 the left (-x); pixel_centres and to_pixels agree."""
    s = Sensor((4, 6), 0.5, centre=(1.0, -2.0))
    c = s.pixel_centres(jnp.float64)
    assert np.allclose(c[0, 0], [1.0 - 1.25, -2.0 + 0.75])
    pixels = np.stack(np.meshgrid(np.arange(6), np.arange(4)), -1) + 0.5
    assert np.allclose(s.to_pixels(c), pixels)
    assert s.extent() == (-0.5, 2.5, -3.0, -1.0)
    x, y, area = grid(3, 0.01)  # a 0.02 mm square inside the top-right pixel of SENSOR
    x, y = x + 1.6 - 0.025, y + 1.6 - 0.025
    img = render(*embedded(x, y, np.ones_like(x), np.ones(x.shape, bool)), area)
    assert float(img[0, 63]) == pytest.approx(0.02**2) and float(jnp.sum(img)) == float(img[0, 63])
