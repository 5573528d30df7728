"""Scenes from files and renders to files: `load_scene` (a render config, its lens file and
images -> `jaxbokeh.scene.Scene`) and `write_render` (the EXR, PNG and JSON of a render).

The scene layer computes; this module only reads and writes: the config
(`load_render_config`), the lens (`load_lens`), the aperture texture and dust image
(`read_transmission`, `load_dust_image`), then `jaxbokeh.scene.build_scene`, whose
ValueErrors come back as one `RenderConfigError` naming the config file.
"""

from __future__ import annotations

import json
import pathlib

import jax.numpy as jnp
import numpy as np

from jaxbokeh.io._errors import OutputError
from jaxbokeh.io._image import (
    ImageError,
    load_dust_image,
    png_codes,
    read_transmission,
    write_exr,
    write_png_codes,
)
from jaxbokeh.io._lens_io import load_lens, wavelength_problem
from jaxbokeh.io._outputs import atomic_paths, check_output_dir, strict_json
from jaxbokeh.io._render_config import (
    RenderConfig,
    RenderConfigError,
    load_render_config,
    write_render_config,
)

__all__ = ["load_scene", "scene_from_config", "output_paths", "write_render", "save_scene"]


def scene_from_config(cfg: RenderConfig, dtype=jnp.float32):
    """The `Scene` of a parsed render config: reads its lens file (in `dtype`), aperture
    texture and dust image, and builds the scene (`jaxbokeh.scene.build_scene`)."""
    from jaxbokeh.scene import build_scene

    lens = load_lens(cfg.lens, dtype)
    why = wavelength_problem(cfg.wavelength_nm, lens)
    if why:
        raise RenderConfigError(f"{cfg.path}: wavelength_nm: {why}")
    texture = None
    if cfg.aperture.file is not None:
        texture = read_transmission(cfg.aperture.file, "aperture transmission")
    dust = None
    image = None if cfg.grinder is None else cfg.grinder.params.get("dust_image")
    if image is not None:
        try:
            dust = load_dust_image(image)
        except ImageError as e:
            why = str(e).removeprefix(f"{image}: ")  # the value already names the file
            msg = f"{cfg.path}: grinder.params.dust_image: {str(image)!r}: {why}"
            raise RenderConfigError(msg) from None
    try:
        return build_scene(cfg, lens, texture=texture, dust_image=dust)
    except ValueError as e:  # a check of the build: one line, naming the config
        raise RenderConfigError(f"{cfg.path}: {e}") from None


def load_scene(path: str | pathlib.Path, *, dtype=jnp.float32, rays: int | None = None):
    """The `Scene` of a render config file (`rays` overrides its `rays`)."""
    return scene_from_config(load_render_config(path, rays=rays), dtype)


def save_scene(scene, path: str | pathlib.Path) -> pathlib.Path:
    """Write `scene.to_config()` as a render config YAML at `path` (atomically)."""
    return write_render_config(scene.to_config(), path)


def output_paths(scene_or_config, out_dir) -> tuple[pathlib.Path, pathlib.Path, pathlib.Path]:
    """(`<name>.exr`, `.png`, `.json`) in `out_dir`, checked before any work: `out_dir` is
    (or can be made) a writable directory and each file lies directly inside it (a `name`
    reaching out through `..`, a separator or an absolute path is an `OutputError`)."""
    name, where = _name_and_source(scene_or_config)
    out = check_output_dir(out_dir, "--out")
    paths = tuple(out / f"{name}{ext}" for ext in (".exr", ".png", ".json"))
    inside = out.resolve()
    for path in paths:
        if path.resolve().parent != inside or path.name != f"{name}{path.suffix}":
            raise OutputError(f"{where}: name: {name!r}: the output {path} would lie outside {out}")
        if path.is_dir():
            raise OutputError(f"{path}: output file is a directory")
    return paths  # type: ignore[return-value]


def _name_and_source(obj) -> tuple[str, str]:
    if isinstance(obj, RenderConfig):
        return obj.name, str(obj.path)
    return obj.source.name, str(obj.source.config or obj.source.name)


def write_render(scene, image, info, out_dir, seconds: float | None = None) -> dict:
    """Write `<name>.exr` (linear, negatives written as 0), `<name>.png` (tone-mapped) and
    `<name>.json` (what was rendered) into `out_dir`; returns the summary.

    All three or none: everything is computed and checked first, the files are written to
    temporary names beside them and renamed at the end (`atomic_paths`), so an error leaves
    no file behind (and no older file replaced)."""
    src = scene.source
    exr, png, meta = output_paths(scene, out_dir)
    image = np.asarray(image, np.float32)
    try:
        codes = png_codes(image, exposure=src.png_exposure, percentile=src.png_percentile)
    except ValueError as e:
        raise RenderConfigError(f"{src.config}: png: {e}") from None
    sensor = scene.sensor
    frft = None
    if info.frft_alpha is not None:
        frft = {"alpha": float(info.frft_alpha), "pad": info.frft_pad}
        if info.fresnel is not None:
            f = info.fresnel
            frft |= dict(blur_diameter_mm=float(info.blur_diameter_mm),
                         working_fno=f.working_fno, exit_pupil_mm=f.exit_pupil_mm,
                         defocus_mm=f.defocus_mm,
                         focus_object_distance_mm=f.focus_object_distance_mm)  # fmt: skip
    probe = scene.probe
    summary = dict(
        config=src.config,
        lens=src.lens,
        rays=info.rays,
        image_distance_mm=float(scene.focused_lens().thickness[-1]),
        sensor_pixels=list(sensor.shape),
        sensor_pitch_mm=float(sensor.pitch),
        sensor_centre_mm=[float(c) for c in sensor.centre],
        entrance_window_mm=list(scene.window),
        probe_rays_passed=None if probe is None else f"{probe.passed}/{probe.probed}",
        flux=float(np.maximum(image, 0).sum()),
        max=float(image.max()),
        nonzero_fraction=float(np.mean(image > 0)),
        seconds=None if seconds is None else round(seconds, 3),
        frft=frft,
        exr=str(exr),
        png=str(png),
    )
    summary = strict_json(summary)  # strict JSON: a non-finite value is null
    text = json.dumps(summary, indent=2, allow_nan=False) + "\n"
    with atomic_paths(exr, png, meta) as (exr_tmp, png_tmp, meta_tmp):
        write_exr(exr_tmp, image)
        write_png_codes(png_tmp, codes)
        meta_tmp.write_text(text)
    return summary
