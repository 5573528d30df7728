"""Mechanical vignetting: the prescription's `barrel:` stops, traced on every ray segment.

A barrel stop is a plane z = z_s (from the first vertex) with a circular hole of radius R;
a ray whose straight segment between two consecutive points (start, surface hits, image
plane) crosses the plane farther than R from the axis is VIGNETTED, reported at the
surface the segment leads to.
"""

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import yaml
from conftest import LENS_DIR

import jaxbokeh as jb
from jaxbokeh.io._prescription import prescription_to_mapping
from jaxbokeh.render import PointLight, aim_window, auto_sensor, render_bokeh

VIGNETTED = jb.status.VIGNETTED
N_GLASS = 1.5
SONY = LENS_DIR / "sony_fe55_f1.8_za_US20150092100_ex1.yaml"


def _plate(barrel=None):
    """10 mm of air, a 5 mm flat plate (n 1.5), 10 mm to the image: image plane at z = 25."""
    surfaces = [
        {"radius": None, "thickness": 10.0, "material": None, "semi_diameter": 50.0,
         "stop": True},
        {"radius": None, "thickness": 5.0, "material": {"nd": N_GLASS}, "semi_diameter": 50.0},
        {"radius": None, "thickness": 10.0, "material": None, "semi_diameter": 50.0},
    ]  # fmt: skip
    m = {"name": "plate", "surfaces": surfaces}
    if barrel is not None:
        m["barrel"] = barrel
    return m


def _plate_lens(barrel, dtype=jnp.float64):
    return jb.lens_from_prescription(jb.parse_prescription(_plate(barrel)), dtype)


def _rays(n=600, seed=0):
    rng = np.random.default_rng(seed)
    o = np.c_[rng.uniform(-6.0, 6.0, (n, 2)), np.full(n, -2.0)]
    d = np.c_[rng.uniform(-0.3, 0.3, (n, 2)), np.ones(n)]
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def _radius_at(o, d, z):
    """|(x, y)| at z of each ray through the plate: straight in air, Snell at the faces."""
    p10 = o + ((10.0 - o[:, 2]) / d[:, 2])[:, None] * d
    dg = np.c_[d[:, :2] / N_GLASS, np.zeros(len(d))]
    dg[:, 2] = np.sqrt(1.0 - np.sum(dg[:, :2] ** 2, axis=1))
    p15 = p10 + (5.0 / dg[:, 2])[:, None] * dg
    if z <= 10.0:
        p = o + ((z - o[:, 2]) / d[:, 2])[:, None] * d
    elif z <= 15.0:
        p = p10 + ((z - 10.0) / dg[:, 2])[:, None] * dg
    else:  # a parallel plate gives the ray its direction back
        p = p15 + ((z - 15.0) / d[:, 2])[:, None] * d
    return np.hypot(p[:, 0], p[:, 1])


@pytest.mark.parametrize(
    ("z", "radius", "surface"),
    [(4.0, 3.0, {1}), (12.5, 4.0, {2}), (20.0, 6.0, {3}), (10.0, 4.5, {1, 2}), (25.0, 7.0, {3})],
)  # in air, in the glass, behind the last surface, on a face (either side), on the image
def test_a_barrel_stop_passes_exactly_the_rays_inside_its_circle(z, radius, surface):
    o, d = _rays()
    expected = _radius_at(o, d, z) > radius
    assert 0.2 < expected.mean() < 0.8  # both kinds of rays are tested
    lens = _plate_lens([{"z_mm": z, "radius_mm": radius}])
    res = jb.trace(lens, jb.Rays(o, d, dtype=jnp.float64))
    status, where = np.asarray(res.status), np.asarray(res.surface)
    np.testing.assert_array_equal(status, np.where(expected, VIGNETTED, jb.status.OK))
    assert set(where[expected]) <= surface  # the surface the crossing segment leads to
    free = jb.trace(_plate_lens(None), jb.Rays(o, d, dtype=jnp.float64))
    ok = ~expected  # rays inside the hole arrive exactly as without the stop
    np.testing.assert_array_equal(np.asarray(res.positions)[ok], np.asarray(free.positions)[ok])


def test_several_stops_report_the_first_one_crossed():
    o, d = _rays()
    stops = [(20.0, 5.0), (4.0, 3.0)]  # listed out of order
    lens = _plate_lens([{"z_mm": z, "radius_mm": r} for z, r in stops])
    res = jb.trace(lens, jb.Rays(o, d, dtype=jnp.float64))
    first = _radius_at(o, d, 4.0) > 3.0
    second = ~first & (_radius_at(o, d, 20.0) > 5.0)
    assert first.any() and second.any()
    where = np.asarray(res.surface)
    assert np.all(where[first] == 1) and np.all(where[second] == 3)
    np.testing.assert_array_equal(np.asarray(res.status) == VIGNETTED, first | second)


def test_gradients_through_a_vignetting_barrel_are_finite():
    o, d = _rays(200)
    rays = jb.Rays(o, d, dtype=jnp.float64)
    # stops on a face and on the image plane: segment ends exactly on their planes
    lens = _plate_lens([{"z_mm": 10.0, "radius_mm": 3.0}, {"z_mm": 25.0, "radius_mm": 6.0}])

    def loss(lens):
        res = jb.trace(lens, rays)
        r2 = jnp.sum(res.positions[:, :2] ** 2, axis=-1)
        return jnp.sum(jnp.where(res.status == 0, r2 * res.optical_path, 0.0))

    g = eqx.filter_grad(loss)(lens)
    leaves = jax.tree_util.tree_leaves(eqx.filter(g, eqx.is_inexact_array))
    assert leaves and all(bool(jnp.all(jnp.isfinite(x))) for x in leaves)
    assert float(jnp.abs(g.thickness).sum()) > 0  # the passing rays still carry a gradient
    assert np.all(np.asarray(g.barrel_radius) == 0)  # a stop is a mask: no gradient


def test_barrel_round_trips_through_the_yaml_format(tmp_path):
    p = jb.parse_prescription(_plate([{"z_mm": 4.0, "radius_mm": 3.0, "id": "ring"},
                                      {"z_mm": 20, "radius_mm": 6}]))  # fmt: skip
    assert p.barrel == ((4.0, 3.0), (20.0, 6.0))
    m = prescription_to_mapping(p)
    assert m["barrel"] == [{"z_mm": 4.0, "radius_mm": 3.0}, {"z_mm": 20.0, "radius_mm": 6.0}]
    path = tmp_path / "plate.yaml"
    path.write_text(yaml.safe_dump(m, sort_keys=False))
    q = jb.load_prescription(path)
    assert q.barrel == p.barrel and q.surfaces == p.surfaces
    assert "barrel" not in prescription_to_mapping(jb.parse_prescription(_plate()))
    lens = jb.lens_from_prescription(q, jnp.float64)
    np.testing.assert_array_equal(np.asarray(lens.barrel_z), [4.0, 20.0])
    np.testing.assert_array_equal(np.asarray(lens.barrel_radius), [3.0, 6.0])


@pytest.mark.parametrize(
    ("barrel", "key", "shown"),
    [
        ([{"z_mm": 4.0, "radius_mm": -1.0}], "barrel[0].radius_mm", "-1.0"),
        ([{"z_mm": 4.0, "radius_mm": 0}], "barrel[0].radius_mm", "0"),
        ([{"z_mm": 4.0, "radius_mm": 1.0}, {"z_mm": 30.0, "radius_mm": 1.0}], "barrel[1].z_mm",
         "30.0"),
        ([{"z_mm": -0.5, "radius_mm": 1.0}], "barrel[0].z_mm", "-0.5"),
        ([{"z_mm": "abc", "radius_mm": 1.0}], "barrel[0].z_mm", "'abc'"),
        ([{"z_mm": 4.0, "radius_mm": True}], "barrel[0].radius_mm", "True"),
        ([{"z_mm": 4.0, "radius_mm": ".nan"}], "barrel[0].radius_mm", "nan"),
        ([{"z_mm": 4.0}], "barrel[0].radius_mm", "missing"),
        ([{"z_mm": 4.0, "radius_mm": 1.0, "r_mm": 2}], "barrel[0].r_mm", "unknown"),
        ([3.5], "barrel[0]", "3.5"),
        (5, "barrel", "5"),
    ],
)  # fmt: skip
def test_bad_barrel_values_name_file_key_and_value(tmp_path, barrel, key, shown):
    path = tmp_path / "bad_barrel.yaml"
    text = yaml.safe_dump(_plate(barrel), sort_keys=False).replace("'.nan'", ".nan")
    path.write_text(text)
    with pytest.raises(jb.PrescriptionError) as e:
        jb.load_prescription(path)
    msg = str(e.value)
    assert str(path) in msg and f"{key}:" in msg and shown in msg, msg
    assert len(e.value.problems) == 1, e.value.problems


# The Sony FE 55 (US 2015/0092100 ex. 1) with the barrel stop its data file states (not
# patent data: chosen so that the 18-deg wings go and the axial beam stays; see the file).
SONY_FOCUS_MM = 2000.0  # as the bokeh renders (configs/bokeh/sony_fe55_oblique.yaml)
WING_X_MM = 0.47  # the cat's eye at 18 deg is 0.45 mm wide each side (figures/bokeh_sony_fe55)


def _sony(barrel=True, dtype=jnp.float64):
    p = jb.load_prescription(SONY)
    if not barrel:
        p = dataclasses.replace(p, barrel=())
    return jb.focus(jb.lens_from_prescription(p, dtype), SONY_FOCUS_MM)


def _sony_trace(field_deg, n=256):
    with_, without = _sony(True), _sony(False)
    rays = jb.collimated_grid(without, n, field_deg, fill=1.3)
    return jb.trace(with_, rays), jb.trace(without, rays)


def test_the_sony_data_file_states_its_barrel_stop():
    p = jb.load_prescription(SONY)
    assert p.barrel == ((35.0, 11.7),)
    vertices = np.concatenate([[0.0], np.cumsum([s.thickness for s in p.surfaces])])
    assert vertices[8] < 35.0 < vertices[9]  # in the air gap d9 between surfaces 9 and 10
    assert 11.7 >= p.surfaces[8].semi_diameter  # not inside surface 9's clear aperture


def test_sony_barrel_removes_the_18_deg_wings():
    ours, plain = _sony_trace(18.0)
    ok, ok0 = np.asarray(ours.valid), np.asarray(plain.valid)
    wing = lambda res, ok: np.abs(np.asarray(res.positions)[ok, 0]) > WING_X_MM  # noqa: E731
    assert wing(plain, ok0).mean() > 0.01  # the wings, without the barrel
    assert wing(ours, ok).mean() < 1e-4  # gone
    assert np.all(ok <= ok0) and 0.95 < ok.sum() / ok0.sum()  # the barrel only removes
    lost = ok0 & ~ok
    assert np.all(np.asarray(ours.status)[lost] == VIGNETTED)
    assert np.all(np.asarray(ours.surface)[lost] == 9)  # the gap before surface 10


def test_sony_barrel_leaves_the_axial_beam_alone():
    ours, plain = _sony_trace(0.0)
    np.testing.assert_array_equal(np.asarray(ours.status), np.asarray(plain.status))
    # the same rays, to rounding (the program with the barrel check is compiled differently)
    np.testing.assert_allclose(np.asarray(ours.positions), np.asarray(plain.positions),
                               rtol=0, atol=1e-12)  # fmt: skip
    assert np.asarray(ours.valid).mean() > 0.4


def test_a_lens_with_a_barrel_works_through_the_pipeline():
    lens = _sony(True, jnp.float32)
    assert lens.barrel_z.dtype == jnp.float32
    assert lens.astype(jnp.float64).barrel_radius.dtype == jnp.float64
    tuned, _ = jb.tune_lens(lens, field_deg=18.0, grid=5)
    rebuilt = jb.rebuild_proxies(jb.focus(tuned, 1000.0))
    for other in (tuned, rebuilt):
        np.testing.assert_array_equal(np.asarray(other.barrel_z), np.asarray(lens.barrel_z))
    flat = jb.GrinderParams(rings=2, noise_level=0.0, dust_density=0.0, fungus_density=0.0)
    ground = [jb.grinder_surface(flat, float(lens.semi_diameter[0]), 32)]
    ground += [None] * (lens.num_surfaces - 1)
    rays = jb.collimated_grid(lens, 48, 18.0, fill=1.3)
    for res in (jb.trace(tuned, rays), jb.trace(rebuilt, rays, grinder=ground)):
        assert np.any(np.asarray(res.surface)[np.asarray(res.status) == VIGNETTED] == 9)
        assert np.isfinite(np.asarray(res.positions)).all()
    light = PointLight.at_field(18.0)
    probe = aim_window(lens, light)
    sensor = auto_sensor(probe, 32)
    ours, plain = (
        np.asarray(render_bokeh(l, light, sensor, 32, window=probe.window, progress=False))
        for l in (lens, _sony(False, jnp.float32))
    )
    assert np.isfinite(ours).all() and 0 < ours.sum() < plain.sum()  # less light off axis


def _sagittal_wings(lens, field_deg, n=192):
    """Fraction of the passing rays at `field_deg` that land sagittally outside 1.15 r0 /
    cos^2(field) on the defocused sensor (r0: the on-axis blur radius): for a clean cat's
    eye this is 0, and the Sony's wings are such rays."""

    def land(fd):
        res = jb.trace(lens, jb.collimated_grid(lens, n, fd, fill=1.4))
        return np.asarray(res.positions)[np.asarray(res.valid)]

    r0 = np.hypot(*land(0.0)[:, :2].T).max()
    bound = 1.15 * r0 / math.cos(math.radians(field_deg)) ** 2
    return float(np.mean(np.abs(land(field_deg)[:, 0]) > bound))


@pytest.mark.slow
def test_only_the_sony_needs_barrel_data():
    """README "Mechanical vignetting": every shipped patent at 0.8 of its half field
    (atan(image half-diagonal / EFL), 21.6 mm unless the file states the image circle),
    focused at 40 EFL (the renders' 2 m for a 50 mm lens)."""
    found = {}
    for path in sorted(LENS_DIR.glob("*.yaml")):
        meta = yaml.safe_load(path.read_text())
        if "patent" not in meta:
            continue
        p = jb.load_prescription(path)
        lens = jb.lens_from_prescription(dataclasses.replace(p, barrel=()), jnp.float64)
        efl = abs(float(jb.paraxial(lens).efl))
        h = 0.5 * ((meta.get("reference") or {}).get("image_circle_diameter") or 43.27)
        field = 0.8 * math.degrees(math.atan(h / efl))
        found[path.stem] = _sagittal_wings(jb.focus(lens, 40 * efl), field)
        if p.barrel:
            barrel = jb.focus(jb.lens_from_prescription(p, jnp.float64), 40 * efl)
            found[path.stem + " (barrel)"] = _sagittal_wings(barrel, field)
    need = {k for k, v in found.items() if v > 1e-3}
    assert need == {SONY.stem}, found
