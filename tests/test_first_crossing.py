"""The first-crossing certificate and the aperture-cylinder clip of the aspheric bracket:
a ray the solver cannot prove to be at its first crossing is AMBIGUOUS, never OK at a later
root and never VIGNETTED when it does cross inside the clear aperture."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.lens import surface_params
from jaxbokeh.solvers._proxy import BEND_KNOTS, RIM_EXTENSION, curvature_envelope
from jaxbokeh.solvers.reference import first_hit
from jaxbokeh.trace import asphere_hit, status
from tests.conftest import LENS_DIR

WAVY = dict(c=0.05, k=0.0, coeffs={4: -0.05, 6: 0.009}, sd=2.4)  # W-shaped profile


def test_envelope_of_a_sphere_is_its_closed_form_curvature():
    c, sd = 1 / 6.0, 4.0
    env = curvature_envelope(c, 0.0, {}, sd)
    knots = sd * RIM_EXTENSION * np.arange(1, BEND_KNOTS + 1) / BEND_KNOTS
    exact = c / (1 - c * c * knots**2) ** 1.5  # z'' >= z'/r on a sphere; both grow with r
    assert np.all(env >= exact)
    assert np.all(env <= 1.06 * exact + 1e-3)


def test_envelope_is_infinite_beyond_the_conic_domain():
    c, k, sd = 0.5, 0.0, 1.99  # domain radius 2 < 1.02 sd
    env = curvature_envelope(c, k, {}, sd)
    assert np.isinf(env[-1]) and np.isfinite(env[0])


def _local(surface, o, d, dtype, iterations=8):
    c, k, coeffs, sd = surface["c"], surface["k"], surface["coeffs"], surface["sd"]
    surf = surface_params(c, k, coeffs, sd, dtype)
    arr = lambda v: jnp.asarray(v, dtype)  # noqa: E731
    t, _, code = asphere_hit(
        tuple(arr(o[:, i]) for i in range(3)), tuple(arr(d[:, i]) for i in range(3)), surf,
        jb.FalsePosition(iterations), arr(1e-9 if dtype == jnp.float64 else 1e-4),
    )  # fmt: skip
    t, code = np.asarray(t, np.float64), np.asarray(code)
    hit = o + t[:, None] * d
    code = np.where((code == status.OK) & (np.hypot(hit[:, 0], hit[:, 1]) > sd), 2, code)
    return t, code


def _skimming_rays(n, seed):
    """Meridional and skew rays nearly tangent to the wavy surface: 1 to 3 crossings."""
    rng = np.random.default_rng(seed)
    o = np.stack([rng.uniform(-0.3, 0.3, n), np.full(n, -3.0), rng.uniform(-0.2, 0.25, n)], 1)
    d = np.stack([rng.normal(0, 0.05, n), np.ones(n), rng.uniform(-0.12, 0.12, n)], 1)
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32], ids=["float64", "float32"])
def test_skimming_rays_are_first_hits_or_flagged(dtype):
    o, d = _skimming_rays(600, 11)
    s = WAVY
    ref = first_hit(o, d, s["c"], s["k"], s["coeffs"], s["sd"], samples=16385)
    t, code = _local(s, o, d, dtype)
    ok = code == status.OK
    tol = 1e-9 if dtype == jnp.float64 else 2e-5
    assert np.all(ref.hit[ok]), "OK where the reference has no hit in the aperture"
    np.testing.assert_array_less(np.abs(t - ref.t)[ok], tol)
    # a ray that does cross inside the aperture is never called vignetted or missed
    assert not np.any(ref.hit & np.isin(code, (status.MISSED, status.VIGNETTED)))


@pytest.mark.parametrize("dtype", [jnp.float64, jnp.float32], ids=["float64", "float32"])
def test_rays_within_40_degrees_of_the_axis_are_all_certified(dtype):
    """Inside the rim; at it the envelope grows fast and a few float32 rays are flagged."""
    rng = np.random.default_rng(5)
    n = 400
    s = WAVY
    ra, pa = 2.0 * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)
    aim = np.stack([ra * np.cos(pa), ra * np.sin(pa), np.zeros(n)], 1)
    theta, phi = np.radians(rng.uniform(0, 40, n)), rng.uniform(0, 2 * np.pi, n)
    d = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    o = aim - 2.0 * d
    ref = first_hit(o, d, s["c"], s["k"], s["coeffs"], s["sd"])
    t, code = _local(s, o, d, dtype, iterations=4)
    assert ref.hit.sum() > 250
    # plain false position may leave a few NOT_CONVERGED at 4 iterations; none is flagged
    flagged = (status.AMBIGUOUS, status.NOT_BRACKETED, status.VIGNETTED, status.MISSED)
    assert not np.any(np.isin(code[ref.hit], flagged)), np.bincount(code[ref.hit])
    ok = ref.hit & (code == status.OK)
    assert ok.sum() > 0.8 * ref.hit.sum()
    tol = 1e-9 if dtype == jnp.float64 else 2e-5
    np.testing.assert_array_less(np.abs(t - ref.t)[ok], tol)


def test_three_crossings_in_the_bracket_are_not_ok_on_a_later_root():
    s = WAVY
    o = np.array([[0.0, -3.0, 0.02]])
    d = np.array([[0.0, 1.0, 0.001]])
    d = d / np.linalg.norm(d)
    ref = first_hit(o, d, s["c"], s["k"], s["coeffs"], s["sd"])
    t, code = _local(s, o, d, jnp.float64)
    assert code[0] != status.OK or abs(t[0] - ref.t[0]) < 1e-9


@pytest.mark.parametrize("stem", ["nikon_z14-30_f4_JP2019008031", "sony_fe55_f1.8_za_US20150092"])
def test_patent_lenses_have_no_ambiguous_rays(stem):
    path = next(LENS_DIR.glob(stem + "*.yaml"))
    for dt in (jnp.float32, jnp.float64):
        lens = jb.load_lens(path, dt)
        for field in (0.0, 20.0):
            res = jb.trace(lens, jb.collimated_grid(lens, 24, field, fill=1.2))
            assert not np.any(np.asarray(res.status) == status.AMBIGUOUS)


def test_surface_params_are_the_lens_rows():
    """`LensSystem.surface(i)` is row i of every per-surface array the tracer scans, and a
    hit on it agrees with the same surface built from its numbers (`surface_params`)."""
    path = next(LENS_DIR.glob("nikon_z14-30*.yaml"))
    lens = jb.load_lens(path, jnp.float64)
    stacked = lens.surface_params()
    i = int(np.nonzero(np.asarray(lens.aspheric))[0][0])
    one = lens.surface(i)
    for name in type(one).__dataclass_fields__:
        np.testing.assert_array_equal(getattr(one, name), getattr(lens, name)[i])
        assert getattr(stacked, name).shape[0] == lens.num_surfaces
    powers = {2 * (j + 1): float(a) for j, a in enumerate(np.asarray(one.even)) if a}
    built = surface_params(float(one.curvature), float(one.conic), powers,
                           float(one.semi_diameter), jnp.float64)  # fmt: skip
    np.testing.assert_allclose(built.proxy_lo, one.proxy_lo, rtol=1e-12)
    o = tuple(jnp.asarray(v) for v in ([0.0, 1.0, 2.0], [0.0, 0.5, -1.0], [-5.0, -5.0, -5.0]))
    d = tuple(jnp.asarray(v) for v in ([0.0, 0.0, 0.1], [0.0, 0.1, 0.0], [1.0, 1.0, 1.0]))
    t1, _, c1 = asphere_hit(o, d, one, jb.FalsePosition(6), 1e-9)
    t2, _, c2 = asphere_hit(o, d, built, jb.FalsePosition(6), 1e-9)
    np.testing.assert_array_equal(c1, c2)
    np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-12)
