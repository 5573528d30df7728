"""Images on disk through OpenImageIO: linear EXR, tone-mapped PNG, reading anything.

Pixel arrays are (H, W) for one channel or (H, W, C), row 0 at the top, float32 in
memory. EXR files hold the linear values bit for bit (32-bit float, lossless zip
compression); PNG files hold `tonemap`ped values quantized to 8 or 16 bits. Reading
returns float32 as OIIO converts it: integer formats scaled to [0, 1] (code value / max),
no transfer-curve decoding. Transmission images (aperture textures, dust) are checked
to lie in [0, 1] (`read_transmission`). Problems with a file raise one `ImageError` naming
the file and OIIO's message.
"""

from __future__ import annotations

import math
import numbers
import os

import numpy as np

from jaxbokeh.io._errors import InputError

__all__ = [
    "ImageError",
    "auto_exposure",
    "load_aperture_texture",
    "load_dust_image",
    "read_image",
    "read_transmission",
    "tonemap",
    "to_grayscale",
    "png_codes",
    "write_exr",
    "write_png",
    "write_png_codes",
]

_CHANNELS = {1: ("Y",), 3: ("R", "G", "B")}
REC709_LUMA = (0.2126, 0.7152, 0.0722)  # linear-light luminance of Rec. 709 / sRGB primaries


class ImageError(InputError):
    """An image file that cannot be read or written; names the file and the reason."""


def _oiio():
    """OpenImageIO, imported on first use (it costs ~0.1 s; `import jaxbokeh` stays light)."""
    try:
        import OpenImageIO
    except ImportError as e:  # a dependency, but say which one if the install lacks it
        raise ImportError(f"image files need OpenImageIO (pip install openimageio): {e}") from e
    return OpenImageIO


def _pixels(image, name: str = "image") -> np.ndarray:
    """(H, W) or (H, W, 1|3) array-like (numpy or JAX) as a (H, W, C) float64 array."""
    a = np.asarray(image, dtype=np.float64)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[2] not in _CHANNELS or min(a.shape[:2]) < 1:
        raise ValueError(f"{name} must have shape (H, W), (H, W, 1) or (H, W, 3), got {a.shape}")
    return a


def _encode(v: np.ndarray, transfer: str | float) -> np.ndarray:
    """Transfer curve on [0, 1]: 'srgb' (IEC 61966-2-1), 'linear', or a gamma g: v^(1/g)."""
    if transfer == "srgb":
        return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    if transfer == "linear":
        return v
    if isinstance(transfer, int | float) and not isinstance(transfer, bool) and transfer > 0:
        return np.power(v, 1 / transfer)
    raise ValueError(f"transfer must be 'srgb', 'linear' or a gamma > 0, got {transfer!r}")


def auto_exposure(image, percentile: float = 99.9) -> float:
    """1 / (the `percentile` of each pixel's largest channel), over finite pixels; the
    maximum when that percentile is 0 (sparse images); 1 for an all-black image."""
    a = _pixels(image)
    peak = np.max(a, axis=2)
    peak = peak[np.isfinite(peak)]
    if peak.size == 0:
        return 1.0
    level = float(np.percentile(peak, percentile))
    if level <= 0:
        level = float(np.max(peak))
    return 1.0 / level if level > 0 else 1.0


def tonemap(
    image, *, exposure: float | None = None, percentile: float = 99.9, transfer="srgb"
) -> np.ndarray:
    """Linear radiance -> display values in [0, 1] (float32, the input's shape).

    v = encode(clip(exposure * image, 0, 1)): `exposure` is a linear multiplier, by default
    `auto_exposure(image, percentile)` (the 99.9th percentile of each pixel's largest
    channel maps to 1, so a few hot pixels clip and colours keep their ratios below 1).
    `transfer`: 'srgb' (the sRGB curve: 12.92 v below 0.0031308, 1.055 v^(1/2.4) - 0.055
    above), 'linear', or a display gamma g (v^(1/g)). NaN and -inf map to 0, +inf to 1.
    Monotone: a brighter input pixel never maps darker.
    """
    shape = np.shape(image)
    a = _pixels(image)
    scale = auto_exposure(a, percentile) if exposure is None else float(exposure)
    a = np.nan_to_num(a, nan=0.0, posinf=np.inf, neginf=0.0)
    with np.errstate(over="ignore", invalid="ignore"):
        v = np.nan_to_num(np.clip(a * scale, 0.0, 1.0), nan=0.0)
    return _encode(v, transfer).astype(np.float32).reshape(shape)


def write_exr(path: str | os.PathLike, image, *, non_negative: bool = True) -> None:
    """Write linear float32 values as an OpenEXR file (channel Y, or R G B; zip), atomically
    (a temporary file beside it, then renamed: never a half-written file).

    `non_negative` (default): values <= 0 are written as +0.0, so the float32 rounding of a
    rasterizer (-2e-10 beside a 5e-3 peak) never reaches a radiance file; NaN stays NaN.
    `non_negative=False` keeps signed values bit for bit.
    """
    a = _pixels(image).astype(np.float32)
    if non_negative:
        a = np.where(a <= 0, np.float32(0), a)
    _write(path, a, "float", {"compression": "zip"})


def png_codes(
    image, *, exposure: float | None = None, percentile: float = 99.9, transfer="srgb",
    bits: int = 8,
) -> np.ndarray:  # fmt: skip
    """The (H, W, C) uint8 / uint16 codes `write_png` writes (checks its arguments)."""
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits!r}")
    if not (isinstance(percentile, numbers.Real) and 0 <= percentile <= 100):
        raise ValueError(f"percentile must lie in [0, 100], got {percentile!r}")
    finite = isinstance(exposure, numbers.Real) and 0 < exposure < math.inf
    if exposure is not None and not finite:
        raise ValueError(f"exposure must be a finite number > 0, got {exposure!r}")
    v = _pixels(tonemap(image, exposure=exposure, percentile=percentile, transfer=transfer))
    top = (1 << bits) - 1
    return np.rint(v * top).astype(np.uint8 if bits == 8 else np.uint16)


def write_png(
    path: str | os.PathLike,
    image,
    *,
    exposure: float | None = None,
    percentile: float = 99.9,
    transfer="srgb",
    bits: int = 8,
) -> None:
    """Write linear values as a PNG: `tonemap` (same keywords), then round to `bits` (8 or
    16) per channel, code = round(v (2^bits - 1)). Grayscale or RGB, as given; atomically
    (as `write_exr`). `png_codes` gives the codes without writing."""
    codes = png_codes(image, exposure=exposure, percentile=percentile, transfer=transfer,
                      bits=bits)  # fmt: skip
    write_png_codes(path, codes)


def write_png_codes(path: str | os.PathLike, codes: np.ndarray) -> None:
    """Write `png_codes` output (uint8 or uint16, (H, W, C)) as a PNG, atomically."""
    _write(path, codes, "uint8" if codes.dtype == np.uint8 else "uint16", {})


def write_jpeg_codes(path: str | os.PathLike, codes: np.ndarray, *, quality: int = 85) -> None:
    """Write uint8 codes ((H, W) or (H, W, C), C = 1 or 3) as a JPEG of `quality` (1-100:
    OpenImageIO's "jpeg:Q" compression), atomically (as `write_exr`). Lossy: read it back
    with `read_image` to see what a camera's JPEG engine leaves."""
    if isinstance(quality, bool) or not isinstance(quality, int) or not 1 <= quality <= 100:
        raise ValueError(f"quality must be an integer in [1, 100], got {quality!r}")
    codes = np.asarray(codes)
    if codes.dtype != np.uint8:
        raise ValueError(f"JPEG codes must be uint8, got {codes.dtype}")
    if codes.ndim == 2:
        codes = codes[..., None]
    if codes.ndim != 3 or codes.shape[2] not in (1, 3):
        raise ValueError(f"JPEG codes must be (H, W), (H, W, 1) or (H, W, 3), got {codes.shape}")
    _write(path, codes, "uint8", {"compression": f"jpeg:{quality}"})


def _write(path, pixels: np.ndarray, fmt: str, attributes: dict) -> None:
    from jaxbokeh.io._outputs import atomic_paths

    name = os.fspath(path)
    oiio = _oiio()
    probe = oiio.ImageOutput.create(name)  # the format, from the extension, before any file
    if probe is None:
        raise ImageError(f"{name}: cannot write image: {oiio.geterror()}")
    if not os.path.isdir(os.path.dirname(name) or "."):
        raise ImageError(f"{name}: cannot write image: no such directory")
    with atomic_paths(name) as tmp:
        _write_oiio(oiio, os.fspath(tmp), pixels, fmt, attributes)


def _write_oiio(oiio, name: str, pixels: np.ndarray, fmt: str, attributes: dict) -> None:
    out = oiio.ImageOutput.create(name)
    if out is None:
        raise ImageError(f"{name}: cannot write image: {oiio.geterror()}")
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    spec.channelnames = _CHANNELS[c]
    for key, value in attributes.items():
        spec.attribute(key, value)
    if not out.open(name, spec):
        raise ImageError(f"{name}: cannot write image: {out.geterror()}")
    try:
        # OIIO wants a contiguous (H, W, C) buffer; a 2-D array would be misread
        ok = out.write_image(np.ascontiguousarray(pixels))
        message = "" if ok else out.geterror()
    finally:
        out.close()
    if not ok:
        raise ImageError(f"{name}: cannot write image: {message}")


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read the first subimage of any file OIIO reads (PNG, EXR, TIFF, JPEG, ...) as
    float32: (H, W) for one channel, else (H, W, C) with every channel (alpha included)."""
    name = os.fspath(path)
    oiio = _oiio()
    inp = oiio.ImageInput.open(name)
    if inp is None:
        raise ImageError(f"{name}: cannot read image: {oiio.geterror() or 'unknown error'}")
    try:
        pixels = inp.read_image(format="float")
        message = inp.geterror() if pixels is None else ""
    finally:
        inp.close()
    if pixels is None:
        raise ImageError(f"{name}: cannot read image: {message or 'unknown error'}")
    a = np.asarray(pixels, dtype=np.float32)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[..., 0]
    return a


def to_grayscale(image) -> np.ndarray:
    """One value per pixel (float32, (H, W)): the channel itself (1), Y * A (2), Rec. 709
    luminance 0.2126 R + 0.7152 G + 0.0722 B (3), luminance * A (4)."""
    a = np.asarray(image, dtype=np.float32)
    if a.ndim == 2:
        return a
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
        raise ValueError(f"image must have shape (H, W) or (H, W, 1..4), got {a.shape}")
    c = a.shape[2]
    gray = a[..., 0] if c < 3 else a[..., :3] @ np.asarray(REC709_LUMA, np.float32)
    return gray * a[..., -1] if c in (2, 4) else gray


def read_transmission(path: str | os.PathLike, what: str = "transmission") -> np.ndarray:
    """A transmission image from a file: (H, W) float32 in [0, 1], row 0 at the top.

    One value per pixel (`to_grayscale`: a grey channel as is, RGB as Rec. 709 luminance,
    alpha multiplying), used as stored: integer formats are code / max (8-bit code 128
    passes 128/255, no sRGB decoding: paint masks linearly), float formats (EXR) as
    written. An image smaller than 2 x 2 pixels or a value outside [0, 1] (or not finite)
    raises `ImageError` naming the file, `what` the image is for, and the first bad pixel.
    """
    name = os.fspath(path)
    gray = to_grayscale(read_image(name))
    if min(gray.shape) < 2:
        raise ImageError(f"{name}: {what} needs at least 2 x 2 pixels, got {gray.shape}")
    bad = ~np.isfinite(gray) | (gray < 0) | (gray > 1)
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise ImageError(
            f"{name}: {what} must lie in [0, 1]; {int(bad.sum())} pixel(s) outside, "
            f"first at row {i}, column {j}: {float(gray[i, j])!r}"
        )
    return gray


def load_aperture_texture(path: str | os.PathLike, radius: float):
    """A `TextureAperture` from an image file: its `read_transmission` values are the
    transmission (paint masks linearly: 8-bit code 128 passes 128/255); the image spans the
    square [-radius, radius]^2 in mm, row 0 at +y."""
    from jaxbokeh.render._aperture import TextureAperture

    return TextureAperture(read_transmission(path, "aperture transmission"), radius)


def load_dust_image(path: str | os.PathLike) -> np.ndarray:
    """A dust / fungus transmission image for `jaxbokeh.grinder.GrinderParams(dust_image=)`.

    Returns the (rows, cols) float32 transmission of `read_transmission`: 1 = clear, 0 =
    opaque; a grey or RGB PNG, EXR, TIFF, ... (8/16-bit codes scale to [0, 1] linearly,
    float values are used as stored and must lie in [0, 1]). On each ground surface the
    image spans the square [-R, R]^2 of that surface's clear radius R (mm) in its local
    frame: row 0 at y = +R, column 0 at x = -R, pixel (i, j) centred on
    x = -R + (j + 1/2) 2R / cols, y = R - (i + 1/2) 2R / rows (as `TextureAperture`),
    bilinear between pixel centres, 1 outside the square. It multiplies the procedural dust
    transmission and adds no height (`jaxbokeh.grinder._dust`). In a render config:
    `grinder: {params: {dust_image: dust/specks.png}}`, relative to the config file.

        params = GrinderParams(dust_image=load_dust_image("specks.png"))
    """
    return read_transmission(path, "dust transmission")
