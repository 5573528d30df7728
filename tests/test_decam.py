"""The telescope model of the DECam donuts (a telescope defocused star, not a camera lens): the
ideal f/2.9 hyperboloid singlet focuses a star at infinity perfectly, a render's donut
diameter is the defocus over the focal ratio, and the fit configs read the defocus sign of
each focus CCD from the stamp's header."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
import jaxbokeh.io as jio
from jaxbokeh.scene import render_scene

N_BK7 = 1.5168
FNO = 2.9
LENS = "decam_ideal_f2.9_hyperboloid.yaml"
ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
FIT = ROOT / "configs" / "fit"
STAMPS = FIT / "data" / "decam_donut"


def test_lens_is_f2_9_and_focuses_a_star_at_infinity_perfectly(lens_dir):
    lens = jb.load_lens(lens_dir / LENS, jnp.float64, catalog_glass=False)
    assert float(lens.conic[1]) == pytest.approx(-(N_BK7**2), abs=1e-12)
    px = jb.paraxial(lens, 587.5618, object_distance=math.inf)
    assert float(px.efl) == pytest.approx(100.0, abs=1e-9)
    assert float(px.fno) == pytest.approx(FNO, abs=1e-4)
    # every ray of the full f/2.9 pupil meets the axis at the paraxial focus
    rays = jb.collimated_grid(lens, 41, 0.0, dtype=jnp.float64)
    res = jb.trace(lens, rays)
    ok = np.asarray(res.valid)
    assert ok.sum() > 1000
    p = np.asarray(res.positions)[ok]
    assert float(np.sqrt(np.mean(np.sum(p[:, :2] ** 2, 1)))) < 1e-9
    np.testing.assert_allclose(p[:, 2], 8.0 + float(px.bfl), atol=1e-9)


def _sag(h):
    c, k = 1 / -51.68, -(N_BK7**2)
    return c * h * h / (1 + math.sqrt(1 - (1 + k) * c * c * h * h))


def _outer_radius_px(image):
    """The radius (px) where the azimuthal mean of the lit annulus falls to half its plateau."""
    h, w = image.shape
    y, x = np.indices(image.shape)
    r = np.hypot(x - (w - 1) / 2, y - (h - 1) / 2)
    k = (r / 0.25).astype(int).ravel()
    count = np.bincount(k)
    used = count > 0
    prof = (np.bincount(k, image.ravel()) / np.maximum(count, 1))[used]
    edges = 0.25 * np.nonzero(used)[0]
    plateau = np.median(prof[prof > 0.2 * prof.max()])
    out = np.nonzero(prof > plateau / 2)[0][-1]
    a, b = prof[out], prof[out + 1]
    return edges[out] + 0.125 + (edges[out + 1] - edges[out]) * (a - plateau / 2) / (a - b)


@pytest.mark.parametrize("defocus", [1.5, -1.5])
def test_donut_diameter_is_the_defocus_over_the_focal_ratio(tmp_path, lens_dir, defocus):
    path = tmp_path / "donut.yaml"
    path.write_text(
        f"lens: {lens_dir / LENS}\n"
        f"focus: {{object_distance_mm: .inf, defocus_mm: {defocus}}}\n"
        "aperture: {shape: annulus, obstruction: 0.45, vanes: 4, vane_width_mm: 0.7, "
        "rotation_deg: 45.0}\n"
        "sensor: {pixels: 48, pitch_mm: 0.015, centre_mm: [0.0, 0.0]}\nrays: 160\n"
    )
    image, info = render_scene(jio.load_scene(path, dtype=jnp.float64))
    image = np.asarray(image)
    radius_px = _outer_radius_px(image)
    # the rim ray (h = 17.2414 mm) leaves the hyperboloid sag(h) before its vertex and meets
    # the axis at the focus: at the sensor |defocus| beyond, it is h |defocus| / (f - sag) off
    h = 100 / (2 * FNO)
    exact = h * abs(defocus) / (100 - _sag(h)) / 0.015
    assert radius_px == pytest.approx(exact, abs=0.3)
    assert 2 * radius_px * 0.015 == pytest.approx(abs(defocus) / FNO, rel=0.04)
    assert float(info.flux) > 0


def test_defocus_sign_from_the_stamp_header():
    cfg = FIT / "decam_64px.yaml"
    s4 = jio.load_fit_config(cfg, target=STAMPS / "DECam_00284696.S4.0007.stamp.fits")
    s25 = jio.load_fit_config(cfg, target=STAMPS / "DECam_00284696.S25.0001.stamp.fits")
    assert (s4.defocus_sign, s25.defocus_sign) == (1, -1)
    (d4,) = [p for p in s4.spec.free if p.path == "focus.defocus_mm"]
    (d25,) = [p for p in s25.spec.free if p.path == "focus.defocus_mm"]
    assert d25.init == -d4.init and d25.bounds == (-d4.bounds[1], -d4.bounds[0])
    meta = {k.upper(): v for k, v in jio.read_image_metadata(s25.target.file).items()}
    assert meta["EXTNAME"] == "S25"
    scene4, scene25 = jio.load_fit_scene(s4), jio.load_fit_scene(s25)
    assert float(scene25.focus.defocus_mm) == -float(scene4.focus.defocus_mm) < 0


@pytest.mark.parametrize("name", ["decam_64px.yaml"])
def test_shipped_fit_configs_read_with_every_copied_stamp(name):
    for stamp in sorted(STAMPS.glob("*.stamp.fits")):
        if "236392" in stamp.name:
            continue
        cfg = jio.load_fit_config(FIT / name, target=stamp)
        assert cfg.target.pixels.shape == (64, 64)
        assert cfg.defocus_sign == (1 if ".S4." in stamp.name else -1)
