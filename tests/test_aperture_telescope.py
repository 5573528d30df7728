"""The telescope pupil `AnnularAperture` (annulus crossed by spider vanes): its closed-form
area against a fine grid count, its transmission and signed distance against geometry, its
gradients against float64 central differences, and its render-config keys (round trip,
scene paths, one clear error per bad value)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

import jaxbokeh.io as jio
from jaxbokeh.render import AnnularAperture, CircularAperture
from jaxbokeh.scene import parameter_paths, parameters, with_parameters

CASES = [  # (radius, obstruction, vanes, vane_width, rotation_deg)
    (10.0, 0.45, 4, 0.8, 12.0),
    (10.0, 0.3, 3, 1.5, 0.0),
    (5.0, 0.0, 0, 0.0, 0.0),
    (8.0, 0.6, 6, 0.4, 37.0),
    (10.0, 0.5, 1, 2.0, 200.0),
]


def _grid(half, n):
    g = (np.arange(n) + 0.5) / n * 2 * half - half
    return np.meshgrid(g, g)


@pytest.mark.parametrize("case", CASES)
def test_area_closed_form_matches_a_fine_grid_count(case):
    ap = AnnularAperture(*case)
    r = case[0]
    n = 1200
    x, y = _grid(r * 1.01, n)
    count = float(np.sum(np.asarray(ap.transmission(x, y)))) * (2 * r * 1.01 / n) ** 2
    # the count's error is the edge's pixels: perimeter x pixel / ~4, far below 1e-3 relative
    assert count == pytest.approx(float(ap.area()), rel=1e-3)


def test_area_first_order_in_the_vane_width():
    r, eps, n = 10.0, 0.4, 4
    w = 1e-3
    ap = AnnularAperture(r, eps, n, w)
    ring = math.pi * r * r * (1 - eps * eps)
    lost = ring - float(ap.area())
    assert lost == pytest.approx(n * w * r * (1 - eps), rel=1e-6)


def test_soft_edge_keeps_the_area_to_second_order():
    ap = AnnularAperture(10.0, 0.45, 4, 0.8, 12.0, softness=0.2)
    x, y = _grid(10.2, 1200)
    count = float(np.sum(np.asarray(ap.transmission(x, y)))) * (20.4 / 1200) ** 2
    assert count == pytest.approx(float(ap.area()), rel=2e-3)


def test_transmission_at_known_points():
    ap = AnnularAperture(10.0, 0.4, 4, 1.0, 0.0)
    # centre (obstructed), open annulus between vanes, on a vane, beyond the rim, inside hole
    pts = {(0.0, 0.0): 0, (5.0, 5.0): 1, (7.0, 0.2): 0, (0.3, -6.0): 0, (10.5, 0.5): 0,
           (3.0, 1.0): 0, (9.0, 1.0): 1, (-7.0, 0.6): 1}  # fmt: skip
    for (x, y), want in pts.items():
        assert float(ap.transmission(x, y)) == want, (x, y)
    rotated = AnnularAperture(10.0, 0.4, 4, 1.0, 45.0)
    assert float(rotated.transmission(7.0, 0.2)) == 1
    assert float(rotated.transmission(5.0, 5.0)) == 0


def test_signed_distance_is_euclidean_inside():
    ap = AnnularAperture(10.0, 0.4, 4, 1.0, 0.0)
    # (6, 3): 4 from the rim, 1.29 from the hole, 2.5 from the vane on +x, 5.5 from the one on +y
    d = float(ap.signed_distance(6.0, 3.0))
    assert d == pytest.approx(-min(10 - math.hypot(6, 3), math.hypot(6, 3) - 4, 2.5, 5.5))
    assert float(ap.signed_distance(6.0, 0.3)) == pytest.approx(0.2)  # inside the +x vane


def test_no_obstruction_no_vanes_is_the_circle():
    x, y = _grid(6.0, 101)
    for w in (0.0, 0.3):
        a = AnnularAperture(5.0, 0.0, 0, softness=w).transmission(x, y)
        b = CircularAperture(5.0, softness=w).transmission(x, y)
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


def test_bounding_radius_contains_every_lit_point():
    ap = AnnularAperture(10.0, 0.45, 4, 0.8, 12.0, softness=0.5)
    assert float(ap.bounding_radius) == pytest.approx(10.25)
    x, y = _grid(11.0, 801)
    t = np.asarray(ap.transmission(x, y))
    assert np.all(t[np.hypot(x, y) > 10.25] == 0)


def _params_transmission(p, x, y):
    r, eps, w, rot, soft = p
    return AnnularAperture(r, eps, 4, w, rot, softness=soft).transmission(x, y)


def test_gradients_match_central_differences_in_every_leaf():
    # points inside the soft ramps: the rim, the hole's edge and a vane's edge
    x = jnp.asarray([9.95, 4.05 * math.cos(0.5), 6.0, 0.0])
    y = jnp.asarray([0.6, 4.05 * math.sin(0.5), 0.45, 0.0])
    p = (jnp.asarray(10.0), jnp.asarray(0.4), jnp.asarray(0.8), jnp.asarray(1.0),
         jnp.asarray(0.3))  # fmt: skip
    f = jax.jit(lambda *p: _params_transmission(p, x, y))
    t = np.asarray(f(*p))
    assert np.all((t[:3] > 0) & (t[:3] < 1)) and t[3] == 0
    check_grads(f, p, order=1, modes=("fwd", "rev"), eps=1e-6, atol=1e-6, rtol=1e-5)
    g = jax.jacfwd(f, argnums=(0, 1, 2, 3, 4))(*p)
    assert all(np.all(np.isfinite(np.asarray(v))) for v in g)


def test_gradient_finite_at_the_centre_and_area_gradient_by_differences():
    gx = jax.grad(lambda x: AnnularAperture(10.0, 0.4, 4, 0.8, softness=0.3).transmission(
        x, 0.0))(0.0)  # fmt: skip
    assert np.isfinite(float(gx))
    check_grads(jax.jit(lambda e, w: AnnularAperture(10.0, e, 4, w).area()), (0.4, 0.8), order=1,
                modes=("fwd", "rev"), eps=1e-6)  # fmt: skip


# --- render config ---------------------------------------------------------------------


def _write(tmp_path, lens_dir, aperture):
    path = tmp_path / "r.yaml"
    path.write_text(
        f"lens: {lens_dir / 'decam_ideal_f2.9_hyperboloid.yaml'}\n"
        "focus: {object_distance_mm: .inf, defocus_mm: 1.5}\n"
        f"aperture: {aperture}\n"
        "sensor: {pixels: 32, pitch_mm: 0.03, centre_mm: [0.0, 0.0]}\nrays: 32\n"
    )
    return path


def test_annulus_config_reads_and_writes_back(tmp_path, lens_dir):
    path = _write(
        tmp_path,
        lens_dir,
        "{shape: annulus, obstruction: 0.4, vanes: 4, "
        "vane_width_mm: 0.5, rotation_deg: 30.0, softness_mm: 0.2}",
    )
    cfg = jio.load_render_config(path)
    a = cfg.aperture
    assert (a.shape, a.obstruction, a.vanes, a.vane_width_mm, a.rotation_deg) == (
        "annulus", 0.4, 4, 0.5, 30.0)  # fmt: skip
    assert a.blades is None and a.blade_curvature is None
    out = jio.write_render_config(jio.config_mapping(cfg), tmp_path / "back.yaml")
    again = jio.load_render_config(out)
    assert again.aperture == cfg.aperture


BAD = [
    ("{shape: annulus, obstruction: 1.0}", "aperture.obstruction", "1.0"),
    ("{shape: annulus, obstruction: -0.1}", "aperture.obstruction", "-0.1"),
    ("{shape: annulus, vanes: 2.5}", "aperture.vanes", "2.5"),
    ("{shape: annulus, vanes: 65}", "aperture.vanes", "65"),
    ("{shape: annulus, vane_width_mm: -1}", "aperture.vane_width_mm", "-1"),
    ("{shape: annulus, radius_mm: 2.0, vane_width_mm: 4.0}", "aperture.vane_width_mm", "4.0"),
    ("{shape: annulus, blades: 6}", "aperture.blades", "6"),
    ("{shape: circle, obstruction: 0.4}", "aperture.obstruction", "0.4"),
    ("{shape: polygon, vanes: 4}", "aperture.vanes", "4"),
]


@pytest.mark.parametrize(("aperture", "key", "value"), BAD, ids=[b[0] for b in BAD])
def test_bad_annulus_values_name_file_key_and_value(tmp_path, lens_dir, aperture, key, value):
    path = _write(tmp_path, lens_dir, aperture)
    with pytest.raises(jio.RenderConfigError) as e:
        jio.load_render_config(path)
    assert len(e.value.problems) == 1, e.value.problems
    assert e.value.problems[0].startswith(f"{path}: {key}: {value}: "), e.value.problems


def test_scene_paths_round_trip_through_to_config(tmp_path, lens_dir):
    path = _write(
        tmp_path,
        lens_dir,
        "{shape: annulus, obstruction: 0.4, vanes: 4, "
        "vane_width_mm: 0.5, rotation_deg: 30.0, softness_mm: 0.2}",
    )
    scene = jio.load_scene(path, dtype=jnp.float64)
    paths = parameter_paths(scene)
    for p in ("aperture.radius_mm", "aperture.softness_mm", "aperture.obstruction",
              "aperture.vane_width_mm", "aperture.rotation_deg"):  # fmt: skip
        assert p in paths
    assert "aperture.blade_curvature" not in paths
    new = {"aperture.obstruction": 0.47, "aperture.vane_width_mm": 0.61,
           "aperture.rotation_deg": 44.5, "aperture.radius_mm": 17.0}  # fmt: skip
    changed = with_parameters(scene, new)
    assert {k: float(parameters(changed)[k]) for k in new} == new
    out = jio.write_render_config(changed.to_config(), tmp_path / "fitted.yaml")
    cfg = jio.load_render_config(out)
    assert (cfg.aperture.obstruction, cfg.aperture.vane_width_mm, cfg.aperture.rotation_deg,
            cfg.aperture.radius_mm, cfg.aperture.vanes) == (0.47, 0.61, 44.5, 17.0, 4)  # fmt: skip
    again = jio.load_scene(out, dtype=jnp.float64)
    assert {k: float(parameters(again)[k]) for k in new} == new
