"""The grinder in rendered bokeh: onion rings land on the sensor where the undisturbed
trace maps their radii, and gradients with respect to every continuous leaf of
`GrinderParams` match central differences (float64): of a texture (every component of
every leaf; default run) and of a rendered image (analytic mode; slow). The texture
mode's gradients are also finite at the ends of the parameters' ranges.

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
from jax.flatten_util import ravel_pytree

import jaxbokeh as jb
from jaxbokeh.grinder import AnalyticGrinder, GrinderParams, grid, grinder_surface, transmission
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


# ---- every continuous leaf ------------------------------------------------------------

# the float leaves of GrinderParams by group (one test per group: readable failures);
# `test_groups_cover_every_float_leaf` keeps the list complete
GROUPS = {
    "rings": ("ring_amplitude", "ring_profile", "ring_width", "ring_spacing",
              "spacing_irregularity", "amplitude_irregularity"),
    "zones": ("zone_radii", "zone_amplitudes", "zone_widths"),
    "jitter": ("jitter_amplitude", "jitter_spectrum", "jitter_coherence"),
    "noise": ("noise_level",),
    "dust": ("dust_density", "fungus_density", "dust_size", "dust_opacity", "dust_height"),
    "image": ("dust_image",),
}  # fmt: skip
FD_STEP = 1e-5  # relative: truncation ~1e-9 (1e-3 gives 8e-4 on dust_size), roundoff ~1e-7


def _every_leaf(radius: float) -> GrinderParams:
    """A grinder on a surface of clear radius R (mm) in which every float leaf matters, away
    from the kinks of its clips: 4.5 expected blobs of a pool of 6 and 1.5 filaments of 2
    (the last weight fractional, clip(count - j, 0, 1)), opacity and image in (0, 1), few
    rings and noise cells (cheap to compile), dust wider than the render's ray spacing."""
    area = math.pi * radius * radius
    image = np.random.default_rng(1).uniform(0.3, 0.9, (4, 4))
    return GrinderParams(
        rings=6, ring_amplitude=40.0, ring_profile=(0.4, 0.6), ring_width=0.3, ring_spacing=0.9,
        zone_radii=(0.35, 0.8), zone_amplitudes=(30.0, -20.0), zone_widths=(0.05, 0.08),
        spacing_irregularity=0.6, amplitude_irregularity=0.3, jitter_amplitude=0.3,
        jitter_spectrum=(1.0, 0.5, 0.3, 0.15), jitter_coherence=0.8, noise_cells=8,
        noise_level=20.0, dust_density=4.5 / area, fungus_density=1.5 / area,
        dust_size=radius / 12, dust_opacity=0.85, dust_height=200.0, dust_max=6, filaments=2,
        filament_segments=3, dust_image=jnp.asarray(image),
    )  # fmt: skip


class _Flat:
    """The float leaves of a pytree as one vector theta: names[i] says which component
    theta[i] is ("ring_profile[1]", "dust_image[2, 3]"); rebuild(theta) is the pytree."""

    def __init__(self, tree):
        dynamic, self.static = eqx.partition(tree, eqx.is_inexact_array)
        theta, self.unravel = ravel_pytree(dynamic)
        self.theta = np.asarray(theta)
        names = []
        for path, leaf in jax.tree_util.tree_flatten_with_path(dynamic)[0]:
            name = jax.tree_util.keystr(path).lstrip(".")
            for k in np.ndindex(leaf.shape):
                names.append(name + (f"[{', '.join(map(str, k))}]" if k else ""))
        self.names = tuple(names)

    def rebuild(self, theta):
        return eqx.combine(self.unravel(theta), self.static)

    def group(self, group: str) -> list[int]:
        return [i for i, name in enumerate(self.names) if name.split("[")[0] in GROUPS[group]]

    def at(self, **values) -> np.ndarray:
        """theta with the named leaves (all their components) set to `values`."""
        theta = self.theta.copy()
        for leaf, value in values.items():
            k = [i for i, name in enumerate(self.names) if name.split("[")[0] == leaf]
            assert k, leaf
            theta[k] = value
        return theta


def _check_against_central_differences(scalar, flat, grad, group, rtol, floor):
    """Per component of `group`: autodiff grad[i] against (f(theta + h e_i) - f(theta - h e_i))
    / 2h, h = FD_STEP |theta_i|; and |grad[i] theta_i| > floor (the component matters, so
    the check cannot pass on zeros)."""
    theta = flat.theta
    rows, bad = [], []
    for i in flat.group(group):
        h = FD_STEP * abs(theta[i])
        step = np.zeros_like(theta)
        step[i] = h
        fd = (float(scalar(theta + step)) - float(scalar(theta - step))) / (2 * h)
        rel = abs(grad[i] - fd) / abs(fd) if fd != 0 else math.inf
        rows.append(f"{flat.names[i]:24s} {grad[i]: .9e} {fd: .9e} {rel:.1e}")
        if not (np.isfinite(grad[i]) and abs(grad[i] * theta[i]) > floor and rel <= rtol):
            bad.append(flat.names[i])
    print("\n".join(["component                 autodiff          central diff.   rel", *rows]))
    assert rows and not bad, f"gradients off or vanishing for {bad}"


def test_groups_cover_every_float_leaf():
    flat = _Flat(_every_leaf(12.0))
    leaves = {name.split("[")[0] for name in flat.names}
    assert leaves == {leaf for group in GROUPS.values() for leaf in group}
    assert len(flat.names) == 13 + 2 + 4 + 6 + 16  # scalars, profile, spectrum, zones, image


# The texture mode (default run): grinder_surface(params, R, n), the tracer's default
# hook. Its "autodiff" method is the analytic slope at the nodes, the function the analytic
# mode's hook evaluates at hit points; "central" differences sampled heights.

TEXTURE_RADIUS, TEXTURE_NODES = 12.0, 33  # mm (the singlet's entrance); nodes 0.75 mm apart


def _texture_scalar(flat, method):
    w = jnp.asarray(np.random.default_rng(2).uniform(-1, 1, (TEXTURE_NODES, TEXTURE_NODES, 3)))
    gain = jnp.asarray([1e4, 1e4, 1.0])  # slopes ~1e-4: weighed like the transmission

    @jax.jit
    def scalar(theta):
        nmap = grinder_surface(flat.rebuild(theta), TEXTURE_RADIUS, TEXTURE_NODES, method)
        return jnp.sum(nmap.data * gain * w)

    return scalar


@pytest.fixture(scope="module")
def texture_case():
    flat = _Flat(_every_leaf(TEXTURE_RADIUS))
    scalar = _texture_scalar(flat, "autodiff")
    grad = np.asarray(jax.grad(scalar)(jnp.asarray(flat.theta)))
    return scalar, flat, grad


@pytest.mark.parametrize("group", list(GROUPS))
def test_texture_gradients_match_central_differences(texture_case, group):
    """Every component of every leaf, rtol 1e-6 (seen: <= 4e-8), |grad theta| > 1e-2."""
    scalar, flat, grad = texture_case
    assert np.isfinite(grad).all()
    _check_against_central_differences(scalar, flat, grad, group, rtol=1e-6, floor=1e-2)


def test_jitter_spectrum_gradient_is_scale_free(texture_case):
    """The spectrum enters as s / |s|: its gradient is orthogonal to s (d/dlambda f(lambda s)
    = 0 at lambda = 1), a check that needs no finite differences."""
    _, flat, grad = texture_case
    k = [i for i, name in enumerate(flat.names) if name.startswith("jitter_spectrum")]
    g, s = grad[k], flat.theta[k]
    assert np.all(np.abs(g) > 1e-2) and abs(g @ s) < 1e-9 * np.abs(g).sum()


DEGENERATE = {  # parameter values at the ends of their ranges
    "no rings": dict(ring_amplitude=0.0, ring_width=0.0),
    "zero-width zones": dict(zone_amplitudes=0.0, zone_widths=0.0),
    "no jitter": dict(jitter_amplitude=0.0, jitter_spectrum=0.0),
    "coherence 0": dict(jitter_coherence=0.0),
    "coherence 1": dict(jitter_coherence=1.0),
    "no noise, no irregularity": dict(
        noise_level=0.0, spacing_irregularity=0.0, amplitude_irregularity=0.0
    ),
    "no dust": dict(dust_density=0.0, fungus_density=0.0, dust_height=0.0),
    "zero-size dust": dict(dust_size=0.0),
    "opacity 0": dict(dust_opacity=0.0),
    "opacity 1": dict(dust_opacity=1.0),
    "clear image": dict(dust_image=1.0),
}


@pytest.mark.parametrize("case", list(DEGENERATE))
def test_texture_gradients_finite_at_the_ends_of_the_ranges(texture_case, case):
    scalar, flat, _ = texture_case
    grad = np.asarray(jax.grad(scalar)(jnp.asarray(flat.at(**DEGENERATE[case]))))
    assert np.isfinite(grad).all(), [
        n for n, g in zip(flat.names, grad, strict=True) if not np.isfinite(g)
    ]


def test_zero_size_dust_covers_nothing():
    """dust_size = 0 is no dust (it was a blob covering the whole surface: q = 0 / 0 := 0)."""
    flat = _Flat(_every_leaf(TEXTURE_RADIUS))
    x, y = (a.ravel() for a in grid(TEXTURE_RADIUS, 9))
    t = jax.jit(lambda theta: transmission(flat.rebuild(theta), x, y, TEXTURE_RADIUS))
    no_dust = t(flat.at(dust_density=0.0, fungus_density=0.0))
    np.testing.assert_array_equal(t(flat.at(dust_size=0.0)), no_dust)
    assert float(jnp.min(t(flat.theta) / no_dust)) < 0.5  # the dust is there at size > 0


@pytest.mark.slow
def test_central_texture_gradients_finite_and_nonzero_for_every_leaf():
    """method="central": every component's gradient is finite and nonzero, and the
    directional derivative along a random relative direction matches central differences."""
    flat = _Flat(_every_leaf(TEXTURE_RADIUS))
    scalar = _texture_scalar(flat, "central")
    theta = flat.theta
    grad = np.asarray(jax.grad(scalar)(jnp.asarray(theta)))
    assert np.isfinite(grad).all()
    vanishing = [
        (name, float(g * t)) for name, g, t in zip(flat.names, grad, theta, strict=True)
        if not abs(g * t) > 1e-3  # vanishing is 0 or rounding; ring_amplitude is ~9e-3 here
    ]
    assert not vanishing, vanishing
    v = np.random.default_rng(3).uniform(-1, 1, theta.size) * np.abs(theta)
    fd = (float(scalar(theta + FD_STEP * v)) - float(scalar(theta - FD_STEP * v))) / (2 * FD_STEP)
    np.testing.assert_allclose(grad @ v, fd, rtol=1e-6)


# The rendered image (slow: ~35 s to compile the render's gradient)

RENDER_PIXELS = RENDER_RAYS = 40  # rays per side: 0.63 mm apart, the dust blobs 0.5-1.8 mm


@pytest.fixture(scope="module")
def render_case():
    lens, light, window, sensor = _setup(RENDER_PIXELS, probe=32)
    radius = float(lens.semi_diameter[0])
    flat = _Flat(_every_leaf(radius))
    weight = jnp.asarray(np.random.default_rng(0).uniform(-1, 1, sensor.shape))

    def scalar(theta):  # not jitted: render_bokeh reads the lens on the host
        g = AnalyticGrinder(flat.rebuild(theta), radius)
        img = render_bokeh(
            lens, light, sensor, RENDER_RAYS, window=window, grinder=[g, None], progress=False
        )
        return jnp.sum(img * weight)

    value, grad = jax.value_and_grad(scalar)(jnp.asarray(flat.theta))
    assert np.isfinite(float(value))
    return scalar, flat, np.asarray(grad)


@pytest.mark.slow
@pytest.mark.parametrize("group", list(GROUPS))
def test_render_gradients_of_every_leaf_match_central_differences(render_case, group):
    """Analytic mode, dust and fungus pools non-empty with fractional last weights; rtol
    1e-5 on each component (seen: <= 7e-7), |grad theta| > 1e-3 (seen: >= 1.4e-2, the
    scalar ~5)."""
    scalar, flat, grad = render_case
    _check_against_central_differences(scalar, flat, grad, group, rtol=1e-5, floor=1e-3)
