"""First-order data against closed-form Gaussian optics (float64).

Thick lens in air (Hecht, Optics, Sec. 6.2): power
Phi = (n-1) [1/R1 - 1/R2 + (n-1) t / (n R1 R2)], f = 1/Phi, principal points
h1 = -f (n-1) t / (n R2) after the first vertex and h2 = -f (n-1) t / (n R1) after the
second. Imaging from the principal planes: 1/s' - 1/s = 1/f with s = z_object - z_H and
s' = z_image - z_H' (signed along +z), magnification m = s'/s; Newton: x x' = -f^2.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _lenses import make_lens, surface

import jaxbokeh as jb

N_BK7 = 1.5168
SINGLETS = [(50.0, -50.0, 5.0, N_BK7), (20.0, 60.0, 3.0, 1.8), (-40.0, -15.0, 8.0, 1.6)]


class ThickLens:
    """Cardinal points of a thick singlet in air whose first vertex is at z = z1."""

    def __init__(self, r1, r2, t, n, z1=0.0):
        self.power = (n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2))
        self.f = 1 / self.power
        self.z_h = z1 - self.f * (n - 1) * t / (n * r2)
        self.z_h2 = z1 + t - self.f * (n - 1) * t / (n * r1)
        self.z_f = self.z_h - self.f
        self.z_f2 = self.z_h2 + self.f

    def image(self, z_object):
        """(z_image, magnification) of an object point at z_object (Gaussian formula)."""
        s = z_object - self.z_h
        s2 = 1 / (1 / self.f + 1 / s)
        return self.z_h2 + s2, s2 / s

    def object_of(self, z_image):
        """The object-space conjugate (z, magnification image/object) of z_image."""
        s2 = z_image - self.z_h2
        s = 1 / (1 / s2 - 1 / self.f)
        return self.z_h + s, s2 / s


def _singlet(r1, r2, t, n, sd=5.0):
    return make_lens([surface(r1, t, n, sd=sd, stop=True), surface(r2, 40.0, sd=sd)])


@pytest.mark.parametrize("r1, r2, t, n", SINGLETS)
def test_thick_singlet_cardinal_points(r1, r2, t, n):
    px = jb.paraxial(_singlet(r1, r2, t, n))
    ref = ThickLens(r1, r2, t, n)
    np.testing.assert_allclose(float(px.efl), ref.f, rtol=1e-13)
    np.testing.assert_allclose(float(px.ffl), ref.z_f, rtol=1e-13)
    np.testing.assert_allclose(float(px.bfl), ref.z_f2 - t, rtol=1e-13)
    np.testing.assert_allclose(float(px.front_principal_z), ref.z_h, rtol=0, atol=1e-12)
    np.testing.assert_allclose(float(px.rear_principal_z), ref.z_h2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(float(px.total_track), t + 40.0, rtol=1e-15)
    # the stop is the first face: it is its own entrance pupil
    assert float(px.entrance_pupil_z) == 0.0 and float(px.epd) == pytest.approx(10.0, rel=1e-15)


# a weak singlet (f ~ 97 mm, t = 2 mm) with a 2 mm stop in air before or behind it
R1, R2, T, N = 100.0, -100.0, 2.0, N_BK7
STOP_SD = 2.0


@pytest.mark.parametrize("gap", [20.0, 150.0])  # a virtual and a real entrance pupil
def test_entrance_pupil_of_a_stop_behind_the_lens(gap):
    lens = make_lens(
        [surface(R1, T, N), surface(R2, gap), surface(None, 30.0, sd=STOP_SD, stop=True)]
    )
    px = jb.paraxial(lens)
    ref = ThickLens(R1, R2, T, N)
    # the entrance pupil is the object whose image through the lens is the stop
    z_ep, m = ref.object_of(T + gap)
    np.testing.assert_allclose(float(px.entrance_pupil_z), z_ep, rtol=1e-12)
    np.testing.assert_allclose(float(px.epd), 2 * STOP_SD / abs(m), rtol=1e-12)
    # nothing after the stop: the exit pupil is the stop itself
    np.testing.assert_allclose(float(px.exit_pupil_z), T + gap, rtol=1e-14)
    np.testing.assert_allclose(float(px.exit_pupil_from_last_vertex), 0.0, atol=1e-12)
    np.testing.assert_allclose(float(px.xpd), 2 * STOP_SD, rtol=1e-13)
    np.testing.assert_allclose(float(px.fno), ref.f / (2 * STOP_SD / abs(m)), rtol=1e-12)


@pytest.mark.parametrize("gap", [20.0, 150.0])  # a virtual and a real exit pupil
def test_exit_pupil_of_a_stop_before_the_lens(gap):
    lens = make_lens(
        [surface(None, gap, sd=STOP_SD, stop=True), surface(R1, T, N), surface(R2, 60.0)]
    )
    px = jb.paraxial(lens)
    ref = ThickLens(R1, R2, T, N, z1=gap)
    z_xp, m = ref.image(0.0)  # the exit pupil is the image of the stop (at z = 0)
    np.testing.assert_allclose(float(px.exit_pupil_z), z_xp, rtol=1e-12)
    np.testing.assert_allclose(float(px.exit_pupil_from_last_vertex), z_xp - gap - T, rtol=1e-12)
    np.testing.assert_allclose(float(px.xpd), 2 * STOP_SD * abs(m), rtol=1e-12)
    assert float(px.entrance_pupil_z) == 0.0
    np.testing.assert_allclose(float(px.epd), 2 * STOP_SD, rtol=1e-14)


@pytest.mark.parametrize("distance", [1000.0, 300.0, 150.0, 60.0])
def test_finite_object_image_distance_and_magnification(distance):
    gap = 20.0
    lens = make_lens(
        [surface(None, gap, sd=STOP_SD, stop=True), surface(R1, T, N), surface(R2, 60.0)]
    )
    px = jb.paraxial(lens, object_distance=distance)
    ref = ThickLens(R1, R2, T, N, z1=gap)
    z_img, m = ref.image(-distance)
    assert float(px.object_distance) == distance
    np.testing.assert_allclose(float(px.paraxial_image_distance), z_img - gap - T, rtol=1e-12)
    np.testing.assert_allclose(float(px.magnification), m, rtol=1e-12)
    # Newton's form from the focal points: x x' = -f^2
    x, x2 = -distance - ref.z_f, z_img - ref.z_f2
    np.testing.assert_allclose(x * x2, -(ref.f**2), rtol=1e-12)
    # working F-number 1 / (2 |u'|), u' = exit-pupil radius / (image - exit pupil)
    z_xp, m_p = ref.image(0.0)
    np.testing.assert_allclose(
        float(px.working_fno), abs(z_img - z_xp) / (2 * STOP_SD * abs(m_p)), rtol=1e-12
    )
    # image height / object height: two paraxial rays from an object point of height h
    # (slopes 0 and 0.01; at the first vertex y = h + distance u) land at m h
    h, s2 = 1e-3, float(px.paraxial_image_distance)
    for u in (0.0, 0.01):
        ys, nus, n_after = jb.lens.paraxial_trace(lens, jnp.asarray(h + distance * u), u)
        y_img = float(ys[-1] + s2 * nus[-1] / n_after[-1])
        np.testing.assert_allclose(y_img, m * h, rtol=1e-10)


def test_working_fno_tends_to_the_infinity_fno():
    lens = jb.load_lens(_library("dgauss50_US2673491_tronnier_spherical"), jnp.float64)
    px = jb.paraxial(lens)
    assert float(jb.paraxial(lens, object_distance=math.inf).working_fno) == pytest.approx(
        float(px.fno), rel=1e-13
    )
    assert float(jb.paraxial(lens, object_distance=math.inf).magnification) == 0.0
    np.testing.assert_allclose(
        float(jb.paraxial(lens, object_distance=math.inf).paraxial_image_distance),
        float(px.bfl),
        rtol=1e-14,
    )
    errors = [
        abs(float(jb.paraxial(lens, object_distance=d).working_fno) / float(px.fno) - 1)
        for d in (1e3, 1e4, 1e5, 1e6)
    ]
    # N_w = (1 - m / m_p) N and m ~ -f / s: the excess falls as 1 / s
    assert np.all(np.diff(np.log10(errors)) < -0.95) and errors[-1] < 1e-4


def _library(name):
    from conftest import LENS_DIR

    return LENS_DIR / f"{name}.yaml"


@pytest.mark.parametrize(
    "name", ["sony_fe55_f1.8_za_US20150092100_ex1", "dgauss50_US2673491_tronnier_spherical"]
)
def test_real_chief_ray_through_the_entrance_pupil_centre_meets_the_stop_centre(name):
    lens = jb.load_lens(_library(name), jnp.float64)
    px = jb.paraxial(lens)
    z_ep = float(px.entrance_pupil_z)
    heights = []
    for theta in (1e-5, 1e-4):
        z0 = min(z_ep, 0.0) - 20.0
        d = np.array([0.0, np.sin(theta), np.cos(theta)])
        o = np.array([0.0, 0.0, z_ep]) + (z0 - z_ep) / d[2] * d  # aimed at the pupil centre
        res = jb.trace(lens, jb.Rays(o[None], d[None]), record_path=True)
        assert int(res.status[0]) == 0
        y_stop = float(res.path[lens.stop, 0, 1])
        assert abs(y_stop) < 1e-7 * theta
        heights.append(y_stop)
    # zero to first order: what is left is third-order pupil aberration, ~ theta^3 (a pupil
    # misplaced by dz would leave ~ theta dz)
    np.testing.assert_allclose(heights[1] / heights[0], 1e3, rtol=1e-2)


def test_paraxial_is_jittable_and_differentiable():
    lens = _singlet(50.0, -50.0, 5.0, N_BK7)
    eager = jb.paraxial(lens, object_distance=300.0)
    jitted = eqx.filter_jit(jb.paraxial)(lens, jb.lens.D_LINE_NM, jnp.asarray(300.0))
    for a, b in zip(jax.tree.leaves(eager), jax.tree.leaves(jitted), strict=True):
        np.testing.assert_allclose(float(b), float(a), rtol=1e-14)

    def image_distance(c1):
        l2 = eqx.tree_at(lambda l: l.curvature, lens, lens.curvature.at[0].set(c1))
        return jb.paraxial(l2, object_distance=300.0).paraxial_image_distance

    c1 = 1 / 50.0
    g = jax.grad(image_distance)(jnp.asarray(c1))
    eps = 1e-7
    fd = (image_distance(jnp.asarray(c1 + eps)) - image_distance(jnp.asarray(c1 - eps))) / (2 * eps)
    np.testing.assert_allclose(float(g), float(fd), rtol=1e-6)


def test_float32_keeps_its_dtype():
    lens = _singlet(50.0, -50.0, 5.0, N_BK7).astype(jnp.float32)
    px = jb.paraxial(lens, object_distance=300.0)
    assert all(x.dtype == jnp.float32 for x in jax.tree.leaves(px))
    ref = ThickLens(50.0, -50.0, 5.0, N_BK7)
    np.testing.assert_allclose(
        float(px.paraxial_image_distance), ref.image(-300.0)[0] - 5.0, rtol=1e-5
    )
