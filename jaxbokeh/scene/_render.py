"""`render_scene`: the image of a `Scene` (pure: trace, rasterize, ring; no files, no
printing, no mutation) and the measurement it makes for `frft: {alpha: auto}`."""

from __future__ import annotations

import math
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array

from jaxbokeh.fourier import fresnel_alpha, ringing
from jaxbokeh.render import render_bokeh
from jaxbokeh.scene._scene import RenderInfo, Scene

__all__ = ["blur_diameter", "render_scene"]


def _blur_diameter_host(image, pitch) -> np.ndarray:
    """Equal-area diameter (mm) of the lit texture: pixels above 10% of its 99th percentile
    (NumPy, float64)."""
    image = np.asarray(image)
    lit = image[image > 0]
    if not lit.size:
        return np.float64(0.0)
    level = 0.1 * np.percentile(lit, 99)
    return np.float64(2 * math.sqrt(np.count_nonzero(image > level) / math.pi) * float(pitch))


def blur_diameter(image, pitch) -> Array:
    """`_blur_diameter_host` as a measurement inside a traced render: a host callback on
    the stopped-gradient image (the order it sets is not differentiated)."""
    out = jax.ShapeDtypeStruct((), jnp.result_type(float))
    return jax.pure_callback(_blur_diameter_host, out, jax.lax.stop_gradient(image), pitch)


def render_scene(
    scene: Scene,
    rays: int | None = None,
    *,
    progress: Callable[[int, int, float], None] | None = None,
    block_rays: int = 1 << 18,
) -> tuple[Array, RenderInfo]:
    """The bokeh image of a scene and what the render measured.

    Args:
        scene: the scene (`jaxbokeh.load_scene`, `Scene.with_parameters`).
        rays: entrance grid side (default `scene.rays`).
        progress: called as `progress(done, total, seconds)` after each block of rays
            (the caller's progress bar; none by default).
        block_rays: rays traced and rasterized together (memory bound).

    Returns:
        (image, info): the (H, W) image in the scene's dtype, energy per pixel (what
        `jaxbokeh render` writes to its EXR), and a `RenderInfo`.
    """
    n = scene.rays if rays is None else int(rays)
    lens = scene.focused_lens()
    grinder = None if scene.grinder is None else scene.grinder.surfaces_for(lens)
    image = render_bokeh(
        lens, scene.light.point_light(), scene.sensor, n, window=scene.window,
        aperture=scene.aperture, solver=scene.solver, grinder=grinder,
        wavelength_nm=scene.wavelength_nm, block_rays=block_rays, progress=progress,
        z_plane=scene.z_plane,
    )  # fmt: skip
    flux = jnp.sum(jnp.maximum(image, 0))
    fr = scene.frft
    if fr is None:
        return image, RenderInfo(flux, None, None, n)
    blur = None
    if fr.alpha is None:
        f = fr.fresnel
        pitch = scene.sensor.pitch
        blur = blur_diameter(image, pitch)
        alpha = fresnel_alpha(
            blur, f.working_fno, f.wavelength_nm, int(scene.sensor.shape[-1]), pitch,
            pupil_diameter_mm=f.exit_pupil_mm, behind_focus=f.defocus_mm > 0,
        )  # fmt: skip
    else:
        alpha = fr.alpha
    image = ringing(image, alpha, pad=fr.pad)
    return image, RenderInfo(flux, jnp.asarray(alpha), blur, n, fr.pad, fr.fresnel)
