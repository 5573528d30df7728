"""Bokeh rendering end to end: render configs (errors name file, key and value), the stop
aperture in the tracer, flux through the lens, cat's-eye vignetting off axis, and a render
from a shipped config written as EXR and PNG."""

from __future__ import annotations

import pathlib

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.io import (
    RenderConfigError,
    load_render_config,
    load_scene,
    read_image,
    write_render,
)
from jaxbokeh.render import (
    CircularAperture,
    PointLight,
    PolygonAperture,
    aim_window,
    auto_sensor,
    entrance_grid,
    render_bokeh,
)

ROOT = pathlib.Path(__file__).resolve().parent.parent
BOKEH = ROOT / "configs" / "bokeh"
RF50 = ROOT / "configs" / "lenses" / "canon_rf50_f1.2L_US20190265441_ex2.yaml"


def _write(tmp_path, text):
    p = tmp_path / "r.yaml"
    p.write_text(text)
    return p


def test_config_errors_name_file_key_and_value(tmp_path):
    lens = f"lens: {RF50}\n"
    cases = {
        lens + "colour: red\n": ("colour", "'red'"),
        lens + "aperture: {shape: polygon, blades: 2}\n": ("aperture.blades", "2"),
        lens + "light: {field_deg: 95}\n": ("light.field_deg", "95"),
        lens + "sensor: {pixels: many}\n": ("sensor.pixels", "'many'"),
        "lens: nowhere.yaml\n": ("lens", "'nowhere.yaml'"),
        lens + "focus: {method: sharp}\n": ("focus.method", "'sharp'"),
    }
    for text, (key, value) in cases.items():
        path = _write(tmp_path, text)
        with pytest.raises(RenderConfigError) as e:
            load_render_config(path)
        msg = str(e.value)
        assert str(path) in msg and f"{key}: {value}" in msg, msg


def test_every_shipped_bokeh_config_loads():
    paths = sorted(BOKEH.glob("*.yaml"))
    assert len(paths) >= 8
    for p in paths:
        cfg = load_render_config(p)
        assert cfg.lens.exists() and cfg.rays >= min(256, 2 * cfg.sensor.pixels)


def test_stop_aperture_passes_rays_in_proportion_to_its_area():
    lens = jb.load_lens(RF50, jnp.float64)
    stop_r = float(lens.semi_diameter[lens.stop])
    rays = jb.collimated_grid(lens, 96, 0.0, fill=1.1)
    full = int(jb.trace(lens, rays, aperture=CircularAperture(stop_r)).valid.sum())
    half = int(jb.trace(lens, rays, aperture=CircularAperture(0.5 * stop_r)).valid.sum())
    hexa = jb.trace(lens, rays, aperture=PolygonAperture(stop_r, blades=6))
    assert abs(half / full - 0.25) < 0.02
    hex_area = 3 * np.sqrt(3) / 2 / np.pi  # regular hexagon / circumscribed circle
    assert abs(int(hexa.valid.sum()) / full - hex_area) < 0.02
    t = np.asarray(hexa.transmission)
    assert set(np.unique(t)) <= {0.0, 1.0} and np.all(t[~np.asarray(hexa.valid)] == 0)


def _render(field, n=128, pixels=96, aperture=None, dtype=jnp.float32):
    lens = jb.focus(jb.load_lens(RF50, dtype), 2000.0)
    light = PointLight.at_field(field)
    probe = aim_window(lens, light, aperture=aperture)
    sensor = auto_sensor(probe, pixels)
    img = render_bokeh(lens, light, sensor, n, window=probe.window, aperture=aperture)
    return lens, light, probe, sensor, np.asarray(img, np.float64)


def test_flux_on_the_sensor_is_the_flux_through_the_lens():
    lens, light, probe, sensor, img = _render(0.0, n=128, dtype=jnp.float64)
    grid = entrance_grid(light, probe.window, 128, probe.z_plane, dtype=jnp.float64)
    res = jb.trace(lens, grid.rays)
    ok = np.asarray(res.valid).reshape(128, 128)
    # triangles with three passing rays, each carrying (cell / 2) x mean weight (= 1 here)
    tri = (ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:]).sum() + (
        ok[1:, 1:] & ok[1:, :-1] & ok[:-1, 1:]
    ).sum()
    expected = 0.5 * float(grid.cell_area) * tri
    assert abs(img.sum() / expected - 1) < 1e-6
    # and to the accuracy of the grid, the entrance area of the passing bundle
    assert abs(img.sum() / (float(grid.cell_area) * ok.sum()) - 1) < 0.03


def _extent(img, frac=0.05):
    lit = img > frac * img.max()
    rows, cols = np.nonzero(lit.any(1))[0], np.nonzero(lit.any(0))[0]
    return rows.max() - rows.min() + 1, cols.max() - cols.min() + 1


def test_cats_eye_off_axis_from_the_lens_clear_apertures():
    _, _, _, _, on = _render(0.0, aperture=None)
    _, _, _, _, off = _render(20.0, aperture=None)
    h0, w0 = _extent(on)
    h1, w1 = _extent(off)
    assert abs(h0 / w0 - 1) < 0.05  # a round disc on axis
    assert h1 / w1 < 0.8  # squeezed along the field direction (y) off axis


def test_render_from_a_shipped_config_writes_exr_and_png(tmp_path):
    scene = load_scene(BOKEH / "canon_rf50_on_axis.yaml", rays=64)
    image, info = jb.render_scene(scene)
    image = np.asarray(image, np.float32)
    summary = write_render(scene, image, info, tmp_path)
    assert np.isfinite(image).all() and image.max() > 0
    assert image.min() >= -1e-6 * image.max()  # float32 rounding of exact coverage only
    assert summary["nonzero_fraction"] > 0.2
    exr = read_image(tmp_path / f"{scene.name}.exr")
    # written non-negative: the float32 rounding below 0 is stored as +0, the rest bit for bit
    np.testing.assert_array_equal(exr.reshape(image.shape), np.where(image <= 0, 0, image))
    assert exr.min() == 0
    png = read_image(tmp_path / f"{scene.name}.png")
    assert png.shape[:2] == image.shape and png.max() > 0.9


def test_render_cli(tmp_path):
    from jaxbokeh.cli import main

    rc = main(["render", str(BOKEH / "sony_fe55_on_axis.yaml"), "--out", str(tmp_path),
               "--rays", "48", "--no-progress"])  # fmt: skip
    assert rc == 0
    assert (tmp_path / "sony_fe55_on_axis.exr").exists()
    assert (tmp_path / "sony_fe55_on_axis.png").exists()


def test_finite_light_delivers_its_solid_angle():
    """A unit-intensity light at 1 m: flux = the solid angle the passing bundle subtends."""
    lens = jb.focus(jb.load_lens(RF50, jnp.float64), 500.0)
    light = PointLight.at_field(0.0, 1000.0)
    probe = aim_window(lens, light)
    sensor = auto_sensor(probe, 64)
    n = 96
    img = np.asarray(render_bokeh(lens, light, sensor, n, window=probe.window))
    grid = entrance_grid(light, probe.window, n, probe.z_plane, dtype=jnp.float64)
    ok = np.asarray(jb.trace(lens, grid.rays).valid).reshape(n, n)
    omega = float(grid.cell_area) * np.asarray(grid.weights)[ok].sum()  # sum of cos / r^2 dA
    assert abs(img.sum() / omega - 1) < 0.03
    # on axis: the disc is centred on the axis
    cy, cx = (np.array(np.nonzero(img > 0.05 * img.max())).mean(1) + 0.5) - 32
    assert abs(cx) < 1.0 and abs(cy) < 1.0


def test_frft_block_rings_the_edge_and_keeps_the_flux(tmp_path):
    path = _write(tmp_path, f"lens: {RF50}\nfocus: {{object_distance_mm: 2000.0}}\n"
                            "sensor: {pixels: 128}\nrays: 64\nfrft: {alpha: auto}\n")  # fmt: skip
    rung, info = jb.render_scene(load_scene(path))
    assert 0.01 < float(info.frft_alpha) < 0.5 and float(info.blur_diameter_mm) > 0  # 0.04
    plain, _ = jb.render_scene(load_scene(_write(tmp_path, path.read_text().replace(
        "frft: {alpha: auto}\n", ""))))  # fmt: skip
    rung, plain = np.asarray(rung, np.float64), np.asarray(plain, np.float64)
    assert abs(rung.sum() / plain.sum() - 1) < 1e-4  # energy kept (Parseval + rescale)
    assert np.abs(rung - plain).sum() > 1e-3 * plain.sum()  # it does something
    assert np.isfinite(rung).all() and rung.min() >= -1e-6 * rung.max()
    with pytest.raises(RenderConfigError, match="frft.alpha"):
        load_render_config(_write(tmp_path, f"lens: {RF50}\nfrft: {{alpha: 2.5}}\n"))


def test_grinder_block_changes_the_texture_and_zero_amplitude_does_not(tmp_path):
    sony = ROOT / "configs" / "lenses" / "sony_fe55_f1.8_za_US20150092100_ex1.yaml"
    base = (
        f"lens: {sony}\nfocus: {{object_distance_mm: 2000.0}}\nsensor: {{pixels: 96}}\nrays: 96\n"
    )
    zero = ("grinder: {resolution: 64, params: {ring_amplitude: 0.0, noise_level: 0.0, "
            "dust_density: 0.0, fungus_density: 0.0}}\n")  # fmt: skip
    rings = "grinder: {resolution: 256, params: {rings: 20, ring_amplitude: 5.0}}\n"
    images = {}
    for key, extra in (("plain", ""), ("zero", zero), ("rings", rings)):
        image, _ = jb.render_scene(load_scene(_write(tmp_path, base + extra)))
        images[key] = np.asarray(image)
    plain = images["plain"]
    np.testing.assert_array_equal(images["zero"], plain)
    assert np.abs(images["rings"] - plain).sum() > 1e-3 * plain.sum()
    assert np.isfinite(images["rings"]).all()
    with pytest.raises(RenderConfigError, match="grinder.params.ring_colour"):
        load_render_config(_write(tmp_path, base + "grinder: {params: {ring_colour: 1}}\n"))
    path = _write(tmp_path, base + "grinder: {surfaces: [99]}\n")
    with pytest.raises(RenderConfigError, match=rf"^{path}: grinder\.surfaces: 99: no such"):
        load_scene(path)
