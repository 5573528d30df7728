"""Dust images from files (`jaxbokeh.io.load_dust_image`, `grinder.params.dust_image` in
render configs): codes to transmission, the image's orientation on the surface, a dust
image dims a render by its mean opacity over the aperture, config errors name the file,
the key and the value, and the shipped example image is what its script draws."""

from __future__ import annotations

import math
import pathlib

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.grinder import GrinderParams, grinder_surface, transmission
from jaxbokeh.io import (
    ImageError,
    RenderConfigError,
    load_dust_image,
    load_render_config,
    load_scene,
    scene_from_config,
    write_exr,
    write_png,
)
from jaxbokeh.render import entrance_grid

ROOT = pathlib.Path(__file__).resolve().parent.parent
SINGLET = ROOT / "configs" / "lenses" / "planoconvex_hyperboloid.yaml"  # flat stop, R 12 mm
R = 12.0
LAMBDA = 587.5618
# only the image: no rings, noise or procedural dust (small static pools: cheap to trace)
CLEAN = dict(rings=1, ring_amplitude=0.0, noise_level=0.0, noise_cells=1, dust_density=0.0,
             fungus_density=0.0, dust_max=0, filaments=0)  # fmt: skip


def _png(path, values):
    """An 8-bit PNG with linear codes: code / 255 is the transmission read back."""
    write_png(path, values, exposure=1.0, transfer="linear")
    return path


def _dark_quadrant(n: int = 16) -> np.ndarray:
    """Clear, but opaque in the top-left quadrant (rows and columns < n / 2)."""
    img = np.ones((n, n), np.float32)
    img[: n // 2, : n // 2] = 0.0
    return img


def test_codes_and_channels_become_one_transmission(tmp_path):
    codes = np.arange(12, dtype=np.float32).reshape(3, 4) * 20 / 255  # exact 8-bit codes
    grey = load_dust_image(_png(tmp_path / "grey.png", codes))
    assert grey.shape == (3, 4) and grey.dtype == np.float32
    np.testing.assert_allclose(grey, codes, atol=1e-7)  # code / 255, no sRGB decoding
    rgb = load_dust_image(_png(tmp_path / "rgb.png", np.stack([codes] * 3, -1)))
    np.testing.assert_allclose(rgb, codes, atol=1e-6)  # grey RGB: luminance = the value
    write_exr(tmp_path / "t.exr", np.full((2, 3), 0.25))
    np.testing.assert_array_equal(load_dust_image(tmp_path / "t.exr"), np.full((2, 3), 0.25))


def test_image_orientation_on_the_surface(tmp_path):
    """Pixel (i, j) of an (n, n) image is centred on x = -R + (j + 1/2) 2R / n,
    y = R - (i + 1/2) 2R / n (`_dust._image`): a dark pixel near the top-left corner of
    the image darkens the surface at -x, +y, and only there."""
    n = 8
    img = np.ones((n, n), np.float32)
    img[1, 1] = 0.0
    p = GrinderParams(**CLEAN, dust_image=load_dust_image(_png(tmp_path / "dot.png", img)))
    c = R - 1.5 * 2 * R / n  # 7.5 mm: the dark pixel's centre is (-c, +c)
    x = jnp.asarray([-c, c, c, -c, -c + 0.5 * 2 * R / n])
    y = jnp.asarray([c, c, -c, -c, c])
    np.testing.assert_allclose(transmission(p, x, y, R), [0, 1, 1, 1, 0.5], atol=1e-12)
    # the same through the tracer: collimated axial rays hit the flat stop at their (x, y),
    # here all on nodes of the 65-node texture (0.375 mm apart), where it is exact
    lens = jb.focus(jb.load_lens(SINGLET, jnp.float64), math.inf, defocus=5.0)
    o = jnp.stack([x, y, jnp.full_like(x, -1.0)], -1)
    d = jnp.tile(jnp.asarray([0.0, 0.0, 1.0]), (x.size, 1))
    res = jb.trace(lens, jb.Rays(o, d, LAMBDA), grinder=[grinder_surface(p, R, 65), None])
    assert bool(jnp.all(res.valid))
    np.testing.assert_allclose(res.transmission, [0, 1, 1, 1, 0.5], atol=1e-12)


def _config(tmp_path, grinder: str = "") -> pathlib.Path:
    path = tmp_path / "r.yaml"
    path.write_text(
        f"lens: {SINGLET}\nfocus: {{object_distance_mm: .inf, defocus_mm: 5.0}}\n"
        f"sensor: {{pixels: 64}}\nrays: 64\n{grinder}"
    )  # fmt: skip
    return path


def _grinder_block(image: str, resolution="64") -> str:
    params = ", ".join(f"{k}: {v}" for k, v in CLEAN.items())
    return (f"grinder: {{surfaces: [0], resolution: {resolution}, "
            f"params: {{{params}, dust_image: {image}}}}}\n")  # fmt: skip


def test_dust_image_dims_the_flux_by_its_mean_opacity(tmp_path):
    """An image opaque in its top-left quadrant over the stop's [-R, R]^2. With the
    bilinear ramps across the quadrant's edges the opacity is A(x) B(y) with
    A(x) + A(-x) = 1 and B(y) + B(-y) = 1 (the ramps are odd about 0; the 64-node texture
    of a config samples it on a symmetric grid and keeps that form), so over any set of
    rays symmetric under x -> -x and y -> -y (the disc, the entrance grid) the four
    reflections of a ray sum to one opacity: the mean opacity is exactly 1/4 and the
    traced flux drops to 3/4. The rendered flux follows to the rasterizer's rim triangles
    (cells are split along one diagonal, not mirror symmetric; rim cells are 2h/R ~ 6% of
    the disc at h = 0.39 mm, R = 12 mm, and only their asymmetric part counts). The light
    taken away is the dark quadrant's: it lands where the plain trace sends those rays."""
    (tmp_path / "dust").mkdir()
    _png(tmp_path / "dust" / "quad.png", _dark_quadrant())
    plain_scene = load_scene(_config(tmp_path), dtype=jnp.float64)
    plain = np.asarray(jb.render_scene(plain_scene)[0])
    dusty_scene = load_scene(_config(tmp_path, _grinder_block("dust/quad.png")), dtype=jnp.float64)
    dusty = np.asarray(jb.render_scene(dusty_scene)[0])
    # traced: the same entrance grid as the renders, weights x transmission of arrived rays
    lens, light = plain_scene.focused_lens(), plain_scene.light.point_light()
    grid = entrance_grid(light, plain_scene.window, 64, plain_scene.z_plane, LAMBDA,
                         jnp.float64)  # fmt: skip
    flux = []
    for grinder in (None, dusty_scene.grinder.surfaces_for(dusty_scene.focused_lens())):
        res = jb.trace(lens, grid.rays, aperture=plain_scene.aperture, grinder=grinder)
        flux.append(
            float(jnp.sum(jnp.where(res.valid, res.transmission, 0) * grid.weights.ravel()))
        )
    np.testing.assert_allclose(flux[1] / flux[0], 0.75, rtol=1e-12)
    assert abs(dusty.sum() / plain.sum() - 0.75) < 5e-3, dusty.sum() / plain.sum()
    # orientation on the sensor: the centroid of the removed light against the image of
    # the dark quadrant's centroid (-4R / 3 pi, +4R / 3 pi) by the plain trace
    sensor = plain_scene.sensor
    h, w = plain.shape
    pitch = float(sensor.pitch)
    xs = float(sensor.centre[0]) + (np.arange(w) + 0.5 - w / 2) * pitch
    ys = float(sensor.centre[1]) - (np.arange(h) + 0.5 - h / 2) * pitch
    gone = plain - dusty
    assert gone.min() > -1e-6 * plain.max()
    cx, cy = (gone.sum(0) @ xs) / gone.sum(), (gone.sum(1) @ ys) / gone.sum()
    q = 4 * R / (3 * math.pi)
    ray = jb.Rays(jnp.asarray([[-q, q, -1.0]]), jnp.asarray([[0.0, 0.0, 1.0]]), LAMBDA)
    hit = np.asarray(jb.trace(lens, ray).positions)[0, :2]
    assert np.sign(cx) == np.sign(hit[0]) and np.sign(cy) == np.sign(hit[1])
    np.testing.assert_allclose([cx, cy], hit, rtol=0.1)  # a centroid of a centroid's image


def test_dust_image_config_errors_name_file_key_and_value(tmp_path):
    def parse(image):
        return load_render_config(_config(tmp_path, _grinder_block(image)))

    def build(image):
        return scene_from_config(parse(image), jnp.float64)

    cfg_file = str(tmp_path / "r.yaml")
    key = "grinder.params.dust_image"
    with pytest.raises(RenderConfigError, match=rf"r\.yaml: {key}: 'nope\.png': file not found"):
        parse("nope.png")
    with pytest.raises(RenderConfigError, match=rf"r\.yaml: {key}: 3: expected a file path"):
        parse("3")
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    with pytest.raises(RenderConfigError, match=rf"{key}: '.*junk\.png': cannot read image"):
        build("junk.png")
    hot = np.full((3, 3), 0.5, np.float32)
    hot[1, 2] = 1.5
    write_exr(tmp_path / "hot.exr", hot)
    with pytest.raises(RenderConfigError, match=r"hot\.exr': dust .*\[0, 1\].*row 1, column 2"):
        build("hot.exr")
    _png(tmp_path / "dot.png", np.ones((1, 1)))
    with pytest.raises(RenderConfigError, match=r"dot\.png': dust .* at least 2 x 2") as e:
        build("dot.png")
    assert str(e.value).startswith(cfg_file)
    with pytest.raises(ImageError, match=r"hot\.exr: dust transmission must lie in \[0, 1\]"):
        load_dust_image(tmp_path / "hot.exr")


def test_shipped_dust_image_and_config():
    """configs/bokeh/dust/specks.png is the script's default image (8-bit codes), mostly
    clear, with opaque specks; the Sony dust config reads it instead of procedural dust."""
    shipped = ROOT / "configs" / "bokeh" / "dust" / "specks.png"
    img = load_dust_image(shipped)
    from jaxbokeh.study import dust_image  # what experiments/make_dust_image.py writes

    drawn = dust_image()
    np.testing.assert_allclose(img, np.rint(drawn * 255) / 255, atol=1e-6)
    assert img.shape == (384, 384) and img.mean() > 0.99 and img.min() < 0.3
    dust, ground = (load_render_config(ROOT / "configs" / "bokeh" / f"sony_fe55_on_axis_{k}.yaml")
                    for k in ("dust", "grinder"))  # fmt: skip
    params = dict(dust.grinder.params)
    assert pathlib.Path(params.pop("dust_image")) == shipped
    assert params.pop("dust_density") == 0.0 and params == ground.grinder.params
    same = ("lens", "wavelength_nm", "focus", "light", "aperture", "sensor", "rays", "png")
    assert all(getattr(dust, k) == getattr(ground, k) for k in same)
