"""Image files (jaxbokeh.io._image, OpenImageIO): EXR bit-exact round trips, PNG within
quantization, tone mapping, aperture textures, and one clear error for bad files."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh.io as jbio
from jaxbokeh.io._image import (
    ImageError,
    auto_exposure,
    load_aperture_texture,
    read_image,
    to_grayscale,
    tonemap,
    write_exr,
    write_png,
)
from jaxbokeh.render._aperture import CircularAperture, TextureAperture


def _radiance(shape, seed=0):
    """Positive float32 values over many decades, with the bit patterns EXR must keep."""
    rng = np.random.default_rng(seed)
    a = np.exp(rng.normal(0.0, 4.0, shape)).astype(np.float32)
    a.flat[:3] = [0.0, np.finfo(np.float32).tiny, np.nextafter(np.float32(1), np.float32(2))]
    return a


@pytest.mark.parametrize("shape", [(17, 23), (17, 23, 3)])
def test_exr_round_trip_is_bit_exact(tmp_path, shape):
    a = _radiance(shape)
    path = tmp_path / "linear.exr"
    write_exr(path, jnp.asarray(a))  # JAX arrays are accepted
    b = read_image(path)
    assert b.dtype == np.float32 and b.shape == shape
    np.testing.assert_array_equal(b.view(np.uint32), a.view(np.uint32))


def test_exr_single_channel_from_hw1(tmp_path):
    a = _radiance((5, 4, 1))
    write_exr(tmp_path / "y.exr", a)
    np.testing.assert_array_equal(read_image(tmp_path / "y.exr"), a[..., 0])


@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize("shape", [(12, 9), (12, 9, 3)])
def test_png_round_trip_within_quantization(tmp_path, bits, shape):
    v = np.random.default_rng(1).random(shape).astype(np.float32)
    path = tmp_path / "display.png"
    write_png(path, v, exposure=1.0, transfer="linear", bits=bits)
    back = read_image(path)
    assert back.shape == shape and back.dtype == np.float32
    step = 1 / ((1 << bits) - 1)
    assert np.max(np.abs(back - v)) <= 0.5 * step * (1 + 1e-4)


def test_png_srgb_curve(tmp_path):
    lin = np.array([[0.0, 0.0031308, 0.18, 0.5, 1.0]], np.float32)
    write_png(tmp_path / "srgb.png", lin, exposure=1.0, bits=16)
    expected = [0.0, 0.04045, 0.461356, 0.735357, 1.0]  # sRGB encoded values
    np.testing.assert_allclose(read_image(tmp_path / "srgb.png")[0], expected, atol=1e-4)


def test_tonemap_is_monotone_and_in_range():
    x = np.sort(_radiance(4000, seed=2))
    x = np.concatenate([[-1.0, np.nan, -np.inf], x, [np.inf]]).astype(np.float64)
    for kw in [{}, {"exposure": 0.3}, {"transfer": "linear"}, {"transfer": 2.2}]:
        v = tonemap(x[3:][None, :], **kw)[0]
        assert v.dtype == np.float32 and np.all((v >= 0) & (v <= 1))
        assert np.all(np.diff(v) >= 0)
    v = tonemap(x[None, :])[0]
    assert v[0] == v[1] == v[2] == 0 and v[-1] == 1  # -1, nan, -inf clip to 0; inf to 1


def test_auto_exposure_maps_the_percentile_to_one():
    x = np.linspace(0.0, 10.0, 100001)[None, :]
    scale = auto_exposure(x, 99.0)
    assert scale == pytest.approx(1 / 9.9, rel=1e-9)
    v = tonemap(x, transfer="linear", percentile=99.0)
    assert np.mean(v >= 1.0) == pytest.approx(0.01, abs=1e-4)
    rgb = np.zeros((100, 100, 3))
    rgb[1, 1] = [2.0, 1.0, 0.5]
    assert auto_exposure(rgb) == pytest.approx(0.5)  # sparse: the max of the largest channel
    np.testing.assert_allclose(tonemap(rgb, transfer="linear")[1, 1], [1.0, 0.5, 0.25])
    assert auto_exposure(np.zeros((3, 3))) == 1.0


def test_missing_and_unreadable_files_give_one_clear_error(tmp_path):
    missing = tmp_path / "nope.exr"
    with pytest.raises(ImageError, match=r"nope\.exr: cannot read image: .*nope\.exr"):
        read_image(missing)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png at all")
    with pytest.raises(ImageError, match=r"junk\.png: cannot read image: .+"):
        read_image(junk)
    with pytest.raises(ImageError, match=r"no_dir.*out\.exr: cannot write image: .+"):
        write_exr(tmp_path / "no_dir" / "out.exr", np.zeros((2, 2)))
    with pytest.raises(ImageError, match=r"out\.nosuchformat: cannot write image: .+"):
        write_png(tmp_path / "out.nosuchformat", np.zeros((2, 2)))


def test_bad_arguments():
    with pytest.raises(ValueError, match="shape"):
        write_exr("unused.exr", np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="bits"):
        write_png("unused.png", np.zeros((2, 2)), bits=12)
    with pytest.raises(ValueError, match="transfer"):
        tonemap(np.zeros((2, 2)), transfer="log")


def test_grayscale():
    rgba = np.zeros((2, 2, 4), np.float32)
    rgba[0, 0] = [1, 1, 1, 1]
    rgba[0, 1] = [1, 0, 0, 0.5]
    g = to_grayscale(rgba)
    np.testing.assert_allclose(g, [[1.0, 0.2126 * 0.5], [0, 0]], rtol=1e-6)
    np.testing.assert_allclose(to_grayscale(rgba[..., :3])[0, 1], 0.2126, rtol=1e-6)
    assert to_grayscale(g) is g or np.array_equal(to_grayscale(g), g)


def test_aperture_texture_from_a_png_disc(tmp_path):
    n, half, r = 128, 3.0, 2.5
    f = (np.arange(n) + 0.5) / n * 2 * half - half
    x, y = np.meshgrid(f, -f)
    disc = (x * x + y * y <= r * r).astype(np.float32)
    write_png(tmp_path / "disc.png", np.stack([disc] * 3, axis=-1), exposure=1.0)
    ap = load_aperture_texture(tmp_path / "disc.png", half)
    assert isinstance(ap, TextureAperture) and ap.image.shape == (n, n)
    np.testing.assert_array_equal(np.asarray(ap.image), disc)  # pixel centres recovered
    t = eqx.filter_jit(lambda ap: ap.transmission(x, y))
    np.testing.assert_array_equal(t(ap), t(CircularAperture(r)))


def test_aperture_texture_out_of_range(tmp_path):
    a = np.full((3, 3), 0.5, np.float32)
    a[1, 2] = 1.5
    write_exr(tmp_path / "hot.exr", a)
    with pytest.raises(ImageError, match=r"hot\.exr: .*\[0, 1\].*row 1, column 2: 1\.5"):
        load_aperture_texture(tmp_path / "hot.exr", 1.0)


def test_jpeg_codes_round_trip_is_lossy_but_close_and_quality_is_checked(tmp_path):
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[:64, :64]
    codes = np.clip(128 + 60 * np.sin(xx / 5.0) + rng.normal(0, 3, (64, 64)), 0, 255)
    codes = codes.astype(np.uint8)
    jbio.write_jpeg_codes(tmp_path / "q85.jpg", codes, quality=85)
    jbio.write_jpeg_codes(tmp_path / "q20.jpg", codes, quality=20)
    back85 = jbio.read_image(tmp_path / "q85.jpg") * 255
    back20 = jbio.read_image(tmp_path / "q20.jpg") * 255
    err85, err20 = np.abs(back85 - codes).mean(), np.abs(back20 - codes).mean()
    assert back85.shape == codes.shape
    assert 0 < err85 < 0.8 * err20  # lossy, and quality sets how much
    assert err85 < 3
    with pytest.raises(ValueError, match="quality"):
        jbio.write_jpeg_codes(tmp_path / "bad.jpg", codes, quality=0)
    with pytest.raises(ValueError, match="uint8"):
        jbio.write_jpeg_codes(tmp_path / "bad.jpg", codes.astype(np.float32))
