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


# (path, relative step of the central difference)
GRAD_PATHS = [
    ("wavelength_nm", 1e-6),
    ("focus.defocus_mm", 1e-5),
    ("light.field_deg", 1e-5),
    ("light.azimuth_deg", 1e-5),
    ("light.distance_mm", 1e-5),
    ("aperture.radius_mm", 1e-6),
    ("aperture.softness_mm", 1e-5),
    ("aperture.rotation_deg", 1e-5),
    ("aperture.blade_curvature", 1e-5),
    ("grinder.ring_amplitude", 1e-5),
    ("grinder.noise_level", 1e-5),
    ("grinder.jitter_amplitude", 1e-5),
    ("frft.alpha", 1e-5),
    ("lens.surfaces[8].conic", 1e-5),
    ("lens.surfaces[8].aspheric[4]", 1e-4),
    ("lens.surfaces[2].curvature", 1e-6),
    ("lens.surfaces[1].thickness", 1e-6),
    ("lens.surfaces[0].nd", 1e-7),
    ("lens.surfaces[0].vd", 1e-5),
]


@pytest.mark.slow  # two compiles in float64 (render, its gradient): 1-3 minutes
def test_gradients_match_central_differences_for_every_kind_of_path(grad_scene):
    weights = _weights(grad_scene.sensor.shape)
    chosen = {p: grad_scene.parameters()[p] for p, _ in GRAD_PATHS}

    def loss(values):
        image, _ = jb.render_scene(grad_scene.with_parameters(values))
        return jnp.sum(image * weights)

    grads = jax.grad(loss)(chosen)
    base = float(loss({}))
    assert base > 0
    for path, rel in GRAD_PATHS:
        v = float(chosen[path])
        h = rel * max(abs(v), 1e-3)
        up, down = (float(loss({path: v + s * h})) for s in (1, -1))
        fd = (up - down) / (2 * h)
        g = float(grads[path])
        assert np.isfinite(g), path
        scale = abs(fd) + 1e-7 * abs(base) / max(abs(v), 1e-3)
        assert abs(g - fd) <= 2e-3 * scale, (path, g, fd)


def test_render_scene_is_what_the_cli_writes(tmp_path):
    cfg = ROOT / "configs" / "bokeh" / "sony_fe55_on_axis_grinder.yaml"
    assert main(["render", str(cfg), "--rays", "32", "--out", str(tmp_path), "--no-progress"]) == 0
    written = read_image(tmp_path / "sony_fe55_on_axis_grinder.exr")[..., 0]
    scene = jb.load_scene(cfg, rays=32)
    image, info = jb.render_scene(scene)
    assert image.dtype == jnp.float32 and image.shape == scene.sensor.shape
    assert np.array_equal(np.maximum(np.asarray(image), 0), written)
    assert info.rays == 32 and float(info.flux) > 0 and info.frft_alpha is None
