"""The grinder in rendered bokeh: onion rings land on the sensor where the undisturbed
trace maps their radii, and a rendered scalar's gradients with respect to the ring
amplitude, jitter amplitude and noise level match central differences (float64).

(Removing the grinder changes a render and a zero-amplitude one changes nothing:
`tests/test_render.py::test_grinder_block_changes_the_texture_and_zero_amplitude_does_not`.)
"""

from __future__ import annotations

import math
import pathlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.grinder import AnalyticGrinder, GrinderParams, grinder_surface
from jaxbokeh.render import PointLight, aim_window, auto_sensor, render_bokeh

ROOT = pathlib.Path(__file__).resolve().parent.parent
# a singlet with a flat entrance (the stop) and f = 50 mm
SINGLET = ROOT / "configs" / "lenses" / "planoconvex_hyperboloid.yaml"
DEFOCUS = 5.0  # mm behind the focus: a blur disc of ~1.1 mm radius
LAMBDA = 587.5618


def _setup(pixels: int, probe: int = 96):
    lens = jb.focus(jb.load_lens(SINGLET, jnp.float64), math.inf, defocus=DEFOCUS)
    light = PointLight.at_field(0.0)
    found = aim_window(lens, light, probe=probe)
    return lens, light, found.window, auto_sensor(found, pixels)


def _sensor_radius_map(lens, radius):
    """Sensor radius (mm) of an axial ray entering at r (mm), from the plain trace."""
    r = np.linspace(0.0, 0.995 * radius, 400)
    o = np.stack([r, np.zeros_like(r), np.full_like(r, -1.0)], -1)
    d = np.tile([0.0, 0.0, 1.0], (r.size, 1))
    res = jb.trace(lens, jb.Rays(jnp.asarray(o), jnp.asarray(d), LAMBDA))
    assert bool(np.asarray(res.valid).all())
    rho = np.hypot(*np.asarray(res.positions)[:, :2].T)
    assert np.all(np.diff(rho) > 0)  # monotonic: invertible, no caustic inside the disc
    return r, rho


def _radial_profile(image, sensor, mask):
    """Azimuthal mean of `image` over `mask` in 1-pixel radial bins about the sensor centre;
    returns (bin centre radius in pixels, mean) for the bins that hold masked pixels."""
    h, w = image.shape
    yy, xx = np.indices((h, w)) + 0.5
    cx = w / 2 + float(sensor.centre[0]) / float(sensor.pitch)
    cy = h / 2 + float(sensor.centre[1]) / float(sensor.pitch)
    rr = np.hypot(xx - cx, yy - cy)
    k = np.floor(rr).astype(int)
    num = np.bincount(k[mask], image[mask], minlength=k.max() + 1)
    cnt = np.bincount(k[mask], minlength=k.max() + 1)
    keep = cnt > 0
    return (np.arange(cnt.size) + 0.5)[keep], num[keep] / cnt[keep]


def test_onion_rings_land_where_the_plain_trace_maps_them():
    lens, light, window, sensor = _setup(160)
    radius = float(lens.semi_diameter[0])
    n_rings, amp = 4, 60.0
    field = GrinderParams(
        rings=n_rings, ring_amplitude=amp, ring_profile=(1.0,), ring_width=0.2,
        spacing_irregularity=0.0, amplitude_irregularity=0.0, jitter_amplitude=0.0,
        noise_level=0.0, dust_density=0.0, fungus_density=0.0,
    )  # fmt: skip
    ground = [grinder_surface(field, radius, 256), None]  # on the flat front surface
    n = 256  # rays per side: ~4 per ring sigma (0.6 mm) on the 24 mm entrance
    plain = np.asarray(render_bokeh(lens, light, sensor, n, window=window, progress=False))
    rung = np.asarray(
        render_bokeh(lens, light, sensor, n, window=window, grinder=ground, progress=False)
    )
    assert np.isfinite(rung).all()
    assert abs(rung.sum() / plain.sum() - 1) < 1e-6  # slopes move light, they don't absorb it

    # where the rings should land: ring i at r_i = R (1 - (i + 1/2) / N) on the entrance
    # (no spacing irregularity), mapped through the undisturbed trace
    r_rings = radius * (1 - (np.arange(n_rings) + 0.5) / n_rings)
    r, rho = _sensor_radius_map(lens, radius)
    predicted = np.interp(r_rings, r, rho) / float(sensor.pitch)  # pixels
    spacing = np.min(np.abs(np.diff(predicted)))
    assert spacing > 12  # the rings are resolved (~17.5 px apart)

    inside = plain > 0.5 * np.median(plain[plain > 0])  # the disc, less its soft rim
    ratio = np.where(inside, rung / np.where(inside, plain, 1.0), 0.0)
    rc, prof = _radial_profile(ratio, sensor, inside)
    dev = prof - np.median(prof)
    found = []
    for p in predicted:
        near = np.abs(rc - p) < 0.5 * spacing
        k = np.flatnonzero(near)[np.argmax(dev[near])]  # a bump ring brightens its centre
        y0, y1, y2 = dev[k - 1], dev[k], dev[k + 1]
        found.append(rc[k] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2))  # parabolic refinement
        far = np.abs(dev[near & (np.abs(rc - p) > 0.35 * spacing)]).max()
        print(f"ring at {p:.2f} px: peak {rc[k]:.1f} px, {dev[k]:.4f} vs {far:.4f} between rings")
        assert dev[k] > 0.03  # a clear modulation (~7% at 60 nm) ...
        assert dev[k] > 1.5 * far  # ... and a peak, not the rise to a neighbour
    found = np.array(found)
    np.testing.assert_allclose(found, predicted, atol=1.0)  # within a pixel
    # the check is discriminating: rings on a 10%-larger radius would be off by > 3 px
    assert np.abs(1.1 * predicted[0] - found[0]) > 3 and np.abs(0.9 * predicted[0] - found[0]) > 3


@pytest.mark.slow
def test_render_gradients_match_central_differences():
    """Analytic mode (the texture path shares the tracer hook; tests/test_grinder.py
    checks its gradients against the analytic field)."""
    pixels = n = 48
    lens, light, window, sensor = _setup(pixels, probe=32)
    radius = float(lens.semi_diameter[0])
    base = GrinderParams(
        rings=6, ring_amplitude=40.0, ring_width=0.3, jitter_amplitude=0.3, noise_cells=8,
        noise_level=20.0, dust_density=0.0, fungus_density=0.0, dust_max=0, filaments=0,
    )  # fmt: skip
    weight = jnp.asarray(np.random.default_rng(0).uniform(-1, 1, (pixels, pixels)))

    def scalar(theta):  # not jitted: render_bokeh reads the lens on the host
        p = eqx.tree_at(
            lambda p: (p.ring_amplitude, p.jitter_amplitude, p.noise_level), base,
            (theta[0], theta[1], theta[2]),
        )  # fmt: skip
        g = AnalyticGrinder(p, radius)
        img = render_bokeh(lens, light, sensor, n, window=window, grinder=[g, None], progress=False)
        return jnp.sum(img * weight)

    theta = jnp.array([40.0, 0.3, 20.0])
    value, grad = jax.value_and_grad(scalar)(theta)
    grad = np.asarray(grad)
    assert np.isfinite(float(value)) and np.isfinite(grad).all()
    assert np.all(np.abs(grad * np.asarray(theta)) > 1e-4)  # each parameter matters
    fd = []
    for i in range(3):
        step = jnp.zeros(3).at[i].set(1e-3 * theta[i])
        fd.append(float(scalar(theta + step) - scalar(theta - step)) / float(2 * step[i]))
    np.testing.assert_allclose(grad, fd, rtol=1e-5)
