"""The scene layer: `load_scene` -> `Scene`, parameter paths, `render_scene` (the same
image as `jaxbokeh render`), gradients with respect to every kind of path against central
finite differences in float64, and `to_config` round trips that render bit for bit."""

from __future__ import annotations

import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.cli import main
from jaxbokeh.io import read_image

ROOT = pathlib.Path(__file__).resolve().parent.parent
# aspheres at surfaces 8 and 9; n_d/V_d-model glass after surfaces 0, 2, 3, 6, 8 and 10
LENS = ROOT / "configs" / "lenses" / "canon_rf50_f1.8_US20210263286_ex1.yaml"

# a small scene with a leaf of every kind: a finite light off axis, a soft curved-blade
# iris (smooth in every parameter), defocus, an analytic grinder and an explicit FrFT order
GRAD_CONFIG = f"""\
name: grad
lens: {LENS}
wavelength_nm: 550.0  # off the d line: the V_d of the glass model matters
focus: {{object_distance_mm: 1000.0, defocus_mm: 0.25}}
light: {{field_deg: 2.0, distance_mm: 3000.0, azimuth_deg: 80.0}}
aperture: {{shape: polygon, blades: 6, rotation_deg: 10.0, blade_curvature: 0.3,
           softness_mm: 0.08}}
sensor: {{pixels: 24}}
rays: 20
frft: {{alpha: 0.05, pad: 2}}
grinder: {{surfaces: aspheric, resolution: null, seed: 1,
          params: {{rings: 6, ring_amplitude: 40.0, noise_level: 2.0, dust_density: 0.0}}}}
"""


def _write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def grad_scene(tmp_path_factory):
    path = _write(tmp_path_factory.mktemp("scene"), GRAD_CONFIG)
    return jb.load_scene(path, dtype=jnp.float64)


def test_parameter_paths_read_like_the_config(grad_scene):
    params = grad_scene.parameters()
    for path in ("wavelength_nm", "focus.defocus_mm", "light.field_deg", "light.azimuth_deg",
                 "light.distance_mm", "aperture.radius_mm", "aperture.softness_mm",
                 "aperture.rotation_deg", "aperture.blade_curvature", "grinder.ring_amplitude",
                 "grinder.ring_profile", "grinder.noise_level", "frft.alpha",
                 "lens.surfaces[8].conic", "lens.surfaces[8].aspheric[4]", "lens.surfaces[0].nd",
                 "lens.surfaces[0].curvature", "lens.surfaces[0].thickness"):  # fmt: skip
        assert path in params, path
    n = grad_scene.lens.num_surfaces
    assert f"lens.surfaces[{n - 1}].thickness" not in params  # the focus, not a lens leaf
    assert "lens.surfaces[1].nd" not in params  # air
    assert "lens.surfaces[0].conic" not in params  # a sphere: the tracer ignores its conic
    assert float(params["focus.defocus_mm"]) == 0.25
    assert float(params["light.field_deg"]) == 2.0
    assert params["grinder.ring_profile"].shape == (2,)

    moved = grad_scene.with_parameters({"lens.surfaces[8].conic": -0.5, "frft.alpha": 0.1})
    assert float(moved.parameters()["lens.surfaces[8].conic"]) == -0.5
    assert float(moved.parameters()["frft.alpha"]) == 0.1
    assert float(grad_scene.parameters()["frft.alpha"]) == 0.05  # a new scene, not a mutation
    other = np.asarray(moved.lens.conic)
    assert np.array_equal(np.delete(other, 8), np.delete(np.asarray(grad_scene.lens.conic), 8))

    with pytest.raises(ValueError, match=r"'grinder.ring_amplitud'.*did you mean "
                                         r"grinder.ring_amplitude.*valid paths: "
                                         r"wavelength_nm, focus.defocus_mm"):  # fmt: skip
        grad_scene.with_parameters({"grinder.ring_amplitud": 1.0})
    with pytest.raises(ValueError, match=r"grinder.ring_profile.*expected shape \(2,\)"):
        grad_scene.with_parameters({"grinder.ring_profile": [1.0, 2.0, 3.0]})


def _weights(shape):
    h, w = shape
    y, x = np.mgrid[0:h, 0:w] / np.array([h, w])[:, None, None]
    return jnp.asarray(1 + 0.6 * np.sin(5.1 * x + 0.3) * np.cos(3.7 * y - 0.2) + 0.4 * x)


# (path, step of the central difference, relative tolerance): the grinder's jitter moves
# the analytic ring pattern across the few rays, and the asphere's r^4 term bends the whole
# beam: their differences are the least linear
GRAD_PATHS = [
    ("wavelength_nm", 5e-4, 1e-3),
    ("focus.defocus_mm", 2.5e-6, 1e-3),
    ("light.field_deg", 2e-5, 1e-3),
    ("light.azimuth_deg", 8e-4, 1e-3),
    ("light.distance_mm", 3e-2, 1e-3),
    ("aperture.radius_mm", 8e-6, 1e-3),
    ("aperture.softness_mm", 8e-7, 1e-3),
    ("aperture.rotation_deg", 1e-4, 1e-3),
    ("aperture.blade_curvature", 3e-6, 1e-3),
    ("grinder.ring_amplitude", 4e-4, 1e-3),
    ("grinder.noise_level", 2e-5, 1e-3),
    ("grinder.jitter_amplitude", 6e-7, 1e-2),
    ("frft.alpha", 5e-7, 1e-3),
    ("lens.surfaces[8].conic", 1e-8, 2e-3),
    ("lens.surfaces[8].aspheric[4]", 1e-10, 1e-2),
    ("lens.surfaces[2].curvature", 5.6e-8, 1e-3),
    ("lens.surfaces[1].thickness", 1.8e-7, 1e-3),
    ("lens.surfaces[0].nd", 1.8e-7, 1e-3),
    ("lens.surfaces[0].vd", 4e-4, 1e-3),
]


@pytest.mark.slow  # two compiles in float64 (render, its gradient): 1-3 minutes
def test_gradients_match_central_differences_for_every_kind_of_path(grad_scene):
    weights = _weights(grad_scene.sensor.shape)
    chosen = {p: grad_scene.parameters()[p] for p, _, _ in GRAD_PATHS}

    def loss(values):
        image, _ = jb.render_scene(grad_scene.with_parameters(values))
        return jnp.sum(image * weights)

    grads = jax.grad(loss)(chosen)
    base = float(loss({}))
    assert base > 0
    for path, h, tol in GRAD_PATHS:
        v = float(chosen[path])
        up, down = (float(loss({path: v + s * h})) for s in (1, -1))
        fd = (up - down) / (2 * h)
        g = float(grads[path])
        assert np.isfinite(g) and fd != 0, (path, g, fd)
        assert abs(g - fd) <= tol * abs(fd), (path, g, fd)


def test_render_scene_is_what_the_cli_writes(tmp_path):
    cfg = ROOT / "configs" / "bokeh" / "canon_rf50_on_axis_frft.yaml"
    assert main(["render", str(cfg), "--rays", "32", "--out", str(tmp_path), "--no-progress"]) == 0
    written = read_image(tmp_path / "canon_rf50_on_axis_frft.exr")
    written = written.reshape(written.shape[:2])
    scene = jb.load_scene(cfg, rays=32)
    image, info = jb.render_scene(scene)
    assert image.dtype == jnp.float32 and image.shape == scene.sensor.shape
    assert np.array_equal(np.maximum(np.asarray(image), 0), written)
    assert info.rays == 32 and float(info.flux) > 0 and float(info.frft_alpha) > 0


ROUND_TRIP = f"""\
name: trip
lens: {LENS}
wavelength_nm: 601.3
focus: {{object_distance_mm: 1234.5, defocus_mm: 0.1}}
light: {{field_deg: 3.3, distance_mm: 2345.6, azimuth_deg: 71.7}}
aperture: {{shape: polygon, blades: 7, rotation_deg: 12.3, blade_curvature: 0.2}}
sensor: {{pixels: 48}}
rays: 24
solver: {{method: illinois, iterations: 3}}
png: {{percentile: 99.5}}
frft: {{alpha: auto, pad: 2}}
grinder: {{surfaces: [8], resolution: 32, seed: 3,
          params: {{rings: 5, ring_amplitude: 30.0, ring_profile: [0.3, 0.7]}}}}
"""


def _round_trip(scene, tmp_path):
    path = jb.io.save_scene(scene, tmp_path / "again.yaml")
    again = jb.load_scene(path)
    image, info = jb.render_scene(scene)
    image2, info2 = jb.render_scene(again)
    return np.asarray(image), np.asarray(image2), info, info2, again


def test_to_config_renders_bit_for_bit(tmp_path):
    scene = jb.load_scene(_write(tmp_path, ROUND_TRIP))
    a, b, info, info2, again = _round_trip(scene, tmp_path)
    assert a.any() and np.array_equal(a, b)
    assert float(info.frft_alpha) == float(info2.frft_alpha) > 0
    assert again.window == scene.window and again.probe is None  # fixed: no probe again
    cfg = jb.io.load_render_config(tmp_path / "again.yaml")
    assert cfg.light.field_deg == 3.3 and cfg.wavelength_nm == 601.3  # the config's numbers

    changed = scene.with_parameters({
        "grinder.ring_amplitude": 12.5, "grinder.ring_profile": jnp.array([0.5, 0.25]),
        "aperture.radius_mm": float(scene.aperture.radius) * 0.8,
        "aperture.rotation_deg": 40.0, "focus.defocus_mm": 0.2, "frft.alpha": 0.07,
    })  # fmt: skip
    a, b, info, _, _ = _round_trip(changed, tmp_path)
    assert float(info.frft_alpha) == np.float32(0.07)
    assert np.array_equal(a, b) and not np.array_equal(a, jb.render_scene(scene)[0])

    with pytest.raises(ValueError, match="lens differs from its lens file"):
        scene.with_parameters({"lens.surfaces[8].conic": -0.9}).to_config()


def test_a_changed_light_round_trips_to_rounding(tmp_path):
    scene = jb.load_scene(_write(tmp_path, ROUND_TRIP.replace("frft: {alpha: auto, pad: 2}\n", "")))
    moved = scene.with_parameters({"light.field_deg": 3.4, "light.distance_mm": 2000.0})
    a, b, *_ = _round_trip(moved, tmp_path)
    assert not np.array_equal(a, np.asarray(jb.render_scene(scene)[0]))
    # float32 rounding of the moved light shifts rays by ~1e-7 relative: a few edge rays
    # change pixels (as a jitted render does), the flux stays
    np.testing.assert_allclose(a, b, rtol=0, atol=3e-3 * a.max())
    np.testing.assert_allclose(a.sum(), b.sum(), rtol=1e-4)


def test_render_scene_under_jit_and_grad_in_float32(tmp_path):
    """The GPU path: float32 scene, the whole render jitted, a gradient through it."""
    scene = jb.load_scene(_write(tmp_path, ROUND_TRIP), rays=16)
    eager, _ = jb.render_scene(scene)
    jitted, info = jax.jit(jb.render_scene)(scene)
    assert jitted.dtype == jnp.float32
    # float32: other fusion, other rounding; a few rays at the edges go the other way
    np.testing.assert_allclose(jitted, eager, rtol=0, atol=3e-3 * float(eager.max()))
    np.testing.assert_allclose(jnp.sum(jitted), jnp.sum(eager), rtol=1e-4)
    weights = _weights(scene.sensor.shape).astype(jnp.float32)

    def loss(v):
        return jnp.sum(jb.render_scene(scene.with_parameters(v))[0] * weights)

    g = jax.grad(loss)({"grinder.ring_amplitude": jnp.float32(30.0), "focus.defocus_mm":
                        jnp.float32(0.1)})  # fmt: skip
    assert all(np.isfinite(float(v)) and float(v) != 0 for v in g.values()), g


# the scene of GRAD_CONFIG with normal maps (the render configs' grinder) instead of the
# analytic slopes: the gradient through a texture lookup
TEXTURE_CONFIG = GRAD_CONFIG.replace("resolution: null", "resolution: 48")
TEXTURE_PATHS = [("grinder.ring_amplitude", 4e-4, 1e-3), ("frft.alpha", 5e-7, 1e-3)]


@pytest.mark.slow  # three float64 compiles (render, sparse and dense gradients)
def test_texture_grinder_gradient_matches_differences_and_the_dense_maps(tmp_path):
    """`Grinder.sparse_gradient` (the default: the maps' derivative from the field at the
    nodes each hit reads) renders the same image bit for bit as differentiating through
    the whole maps, with the same gradient to rounding; both match central differences."""
    import dataclasses

    import equinox as eqx

    scene = jb.load_scene(_write(tmp_path, TEXTURE_CONFIG), dtype=jnp.float64)
    assert scene.grinder.sparse_gradient and scene.grinder.resolution == 48
    dense = eqx.tree_at(lambda s: s.grinder, scene,
                        dataclasses.replace(scene.grinder, sparse_gradient=False))  # fmt: skip
    weights = _weights(scene.sensor.shape)
    chosen = {p: scene.parameters()[p] for p, _, _ in TEXTURE_PATHS}

    def loss(s):
        return lambda v: jnp.sum(jb.render_scene(s.with_parameters(v))[0] * weights)

    a, b = (np.asarray(jb.render_scene(s)[0]) for s in (scene, dense))
    assert np.array_equal(a, b) and a.sum() > 0
    sparse_g, dense_g = (jax.grad(loss(s))(chosen) for s in (scene, dense))
    for path, h, tol in TEXTURE_PATHS:
        g, ref = float(sparse_g[path]), float(dense_g[path])
        assert np.isfinite(g) and g != 0, path
        assert abs(g - ref) <= 1e-9 * abs(ref), (path, g, ref)
        v = float(chosen[path])
        up, down = (float(loss(scene)({path: v + s * h})) for s in (1, -1))
        fd = (up - down) / (2 * h)
        assert abs(g - fd) <= tol * abs(fd), (path, g, fd)
