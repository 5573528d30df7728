"""Lens drawings: a designer's cross-section with meridional ray fans (matplotlib).

Glass elements are filled and outlined, their faces joined by flat edges at the larger
semi-diameter; aspheric faces (conic or polynomial terms) are drawn in red, spherical and
flat ones in blue (as in
Joo et al. 2016, Figs. 9-10); the aperture stop is marked by bars beyond its clear
aperture and the image plane by a line. Rays are traced by `jaxbokeh.trace`; a failed ray
stops at the surface where it failed. matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxbokeh.lens._paraxial import paraxial
from jaxbokeh.lens._system import D_LINE_NM, LensSystem
from jaxbokeh.surfaces._sag import sag
from jaxbokeh.trace._rays import Rays
from jaxbokeh.trace._trace import trace

__all__ = [
    "MatplotlibMissing",
    "default_fields",
    "draw_lens",
    "element_outlines",
    "lens_figure",
    "meridional_fan",
]

ASPHERE_COLOR = "tab:red"
SPHERE_COLOR = "tab:blue"
GLASS_FILL = "#e4edf5"
RAY_COLORS = ("tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")


class MatplotlibMissing(ImportError):
    """Drawing needs matplotlib (a dependency: this says so if an install lacks it)."""


def _figure_class():
    try:
        from matplotlib.figure import Figure
    except ImportError as e:
        raise MatplotlibMissing(
            "drawing needs matplotlib, which is not installed: pip install matplotlib "
            "(a dependency of jaxbokeh: reinstall with pip install -e .)"
        ) from e
    return Figure


def _sag(lens: LensSystem, i: int, y):
    y = np.asarray(y, np.float64)
    z = sag(jnp.asarray(y * y, lens.dtype), lens.curvature[i], lens.conic[i], lens.even[i],
            lens.odd[i])  # fmt: skip
    return np.asarray(z, np.float64) + float(lens.vertices[i])


def _profile(lens: LensSystem, i: int, n: int = 101):
    """(z, y) of surface i across its clear aperture, from -semi_diameter to +."""
    sd = float(lens.semi_diameter[i])
    y = np.linspace(-sd, sd, n)
    return _sag(lens, i, y), y


def element_outlines(lens: LensSystem) -> list[tuple[int, np.ndarray]]:
    """Closed outlines (first surface index, (K, 2) points as (z, y)) of the glass elements.

    An element is the medium between surfaces i and i+1 with index above 1 (a cemented
    group gives one element per glass). The smaller face gets a flat annular shoulder out
    to the larger semi-diameter, and the edge joins the two at that height.
    """
    nd = np.asarray(lens.nd)
    out = []
    for i in range(lens.num_surfaces - 1):
        if nd[i] <= 1.0:
            continue
        (za, ya), (zb, yb) = _profile(lens, i), _profile(lens, i + 1)
        top = max(ya[-1], yb[-1])
        front = np.stack([za, ya], 1)
        back = np.stack([zb, yb], 1)[::-1]
        pts = [
            [[za[0], -top]],
            front,
            [[za[-1], top], [zb[-1], top]],
            back,
            [[zb[0], -top], [za[0], -top]],
        ]
        out.append((i, np.concatenate(pts)))
    return out


def meridional_fan(
    lens: LensSystem, field_deg: float, n: int = 11, fill: float = 0.98, wavelength_nm=D_LINE_NM
) -> Rays:
    """n parallel rays in the y-z plane at `field_deg`, across the paraxial entrance pupil."""
    px = paraxial(lens, wavelength_nm)
    th = np.deg2rad(field_deg)
    d = np.array([0.0, np.sin(th), np.cos(th)])
    y_ep = np.linspace(-1, 1, n) * 0.5 * fill * float(px.epd)
    z_ep = float(px.entrance_pupil_z)
    z0 = min(z_ep, float(np.min(_profile(lens, 0)[0]))) - 0.15 * float(lens.image_z)
    back = (z0 - z_ep) / d[2]
    o = np.stack([np.zeros(n), y_ep + back * d[1], np.full(n, z0)], 1)
    d = np.broadcast_to(d, o.shape)
    return Rays(jnp.asarray(o, lens.dtype), jnp.asarray(d, lens.dtype), wavelength_nm)


def default_fields(lens: LensSystem, wavelength_nm=D_LINE_NM) -> tuple[float, ...]:
    """0, 1/2 and 1 x the largest field angle (deg) at which half of a meridional fan passes.

    Real rays: fans of 21 rays across the paraxial entrance pupil at 0, 1, ..., 60 deg are
    traced at once; the field is the last one before the first that loses more than half
    of its rays (a rough half field of view, for drawings only).
    """
    angles = np.arange(0.0, 61.0)
    fans = [meridional_fan(lens, float(a), 21, wavelength_nm=wavelength_nm) for a in angles]
    rays = Rays(
        jnp.concatenate([f.origins for f in fans]),
        jnp.concatenate([f.directions for f in fans]),
        wavelength_nm,
    )
    passed = np.asarray(trace(lens, rays).status == 0).reshape(len(angles), 21).mean(1)
    lost = np.nonzero(passed < 0.5)[0]
    full = float(angles[max(lost[0] - 1, 1)] if lost.size else angles[-1])
    return (0.0, float(round(full / 2)), full)


def _ray_paths(lens: LensSystem, field_deg: float, n_rays: int, wavelength_nm):
    """Polylines (K, 2) of (z, y) per ray; a failed ray ends at the surface it failed on."""
    rays = meridional_fan(lens, field_deg, n_rays, wavelength_nm=wavelength_nm)
    res = trace(lens, rays, record_path=True)
    o, path = np.asarray(rays.origins), np.asarray(res.path)
    img, dirs = np.asarray(res.positions), np.asarray(res.directions)
    st, surf = np.asarray(res.status), np.asarray(res.surface)
    lines = []
    for r in range(rays.count):
        last = lens.num_surfaces if st[r] == 0 else surf[r]
        pts = [o[r : r + 1], path[:last, r]]
        if st[r] == 0:
            pts.append(img[r : r + 1])
        elif 0 <= surf[r] < lens.num_surfaces:  # run on to the rim plane of that surface
            p, d = pts[-1][-1] if len(pts[-1]) else o[r], dirs[r]
            z_rim = _sag(lens, surf[r], [float(lens.semi_diameter[surf[r]])])[0]
            if d[2] > 0 and z_rim > p[2]:
                pts.append((p + (z_rim - p[2]) / d[2] * d)[None])
        lines.append((np.concatenate(pts)[:, [2, 1]], st[r] == 0))
    return lines


def _aspheric_faces(lens: LensSystem) -> np.ndarray:
    """Faces that are not spheres or planes: a conic or any polynomial term."""
    poly = np.any(np.asarray(lens.even) != 0, 1) | np.any(np.asarray(lens.odd) != 0, 1)
    return np.asarray(lens.aspheric) | (np.asarray(lens.conic) != 0) | poly


def draw_lens(
    ax, lens: LensSystem, fields_deg=(0.0,), n_rays: int = 11, colors=None,
    wavelength_nm=D_LINE_NM,
):  # fmt: skip
    """Draw the lens cross-section, its stop and image plane, and ray fans at `fields_deg`."""
    colors = colors or RAY_COLORS
    for _, pts in element_outlines(lens):
        ax.fill(pts[:, 0], pts[:, 1], color=GLASS_FILL, zorder=1)
        ax.plot(pts[:, 0], pts[:, 1], color="0.25", lw=0.7, zorder=2)
    asph = _aspheric_faces(lens)
    nd = np.concatenate([[float(lens.object_index)], np.asarray(lens.nd)])
    for i in range(lens.num_surfaces):
        if nd[i] <= 1.0 and nd[i + 1] <= 1.0 and float(lens.curvature[i]) == 0.0:
            continue  # a flat surface in air (e.g. the stop plane): no glass to draw
        z, y = _profile(lens, i)
        ax.plot(z, y, color=ASPHERE_COLOR if asph[i] else SPHERE_COLOR, lw=1.3, zorder=3)
    sd_max = float(np.max(np.asarray(lens.semi_diameter)))
    sd = float(lens.semi_diameter[lens.stop])
    z_stop = _sag(lens, lens.stop, [sd])[0]
    for s in (1, -1):
        ax.plot([z_stop, z_stop], [s * sd, s * (sd + 0.18 * sd_max)], color="k", lw=2.5, zorder=4)
    ax.annotate("stop", (z_stop, sd + 0.2 * sd_max), ha="center", va="bottom", fontsize=7)
    heights = [0.0]
    for k, f in enumerate(fields_deg):
        for line, ok in _ray_paths(lens, f, n_rays, wavelength_nm):
            ax.plot(line[:, 0], line[:, 1], color=colors[k % len(colors)], lw=0.6, zorder=5)
            if ok:
                heights.append(abs(line[-1, 1]))
    zi = float(lens.image_z)
    h = max(1.1 * max(heights), 0.1 * sd_max)
    ax.plot([zi, zi], [-h, h], color="k", lw=1.5, zorder=4)
    ax.annotate("image", (zi, h), ha="center", va="bottom", fontsize=7)
    ax.axhline(0.0, color="0.6", lw=0.5, ls="-.", zorder=0)
    ax.set_aspect("equal")
    ax.set_xlabel("z (mm)")
    ax.set_ylabel("y (mm)")


def lens_figure(
    lens: LensSystem, fields_deg=None, n_rays: int = 11, title=None, wavelength_nm=D_LINE_NM
):
    """A matplotlib `Figure` with `draw_lens` and a title of first-order data.

    fields_deg: field angles in degrees (default `default_fields(lens)`).
    Raises `MatplotlibMissing` if matplotlib is not installed.
    """
    figure = _figure_class()
    fields = default_fields(lens, wavelength_nm) if fields_deg is None else tuple(fields_deg)
    zmin = float(np.min(_profile(lens, 0)[0])) - 0.15 * float(lens.image_z)
    span = float(lens.image_z) - zmin
    height = 2.6 * float(np.max(np.asarray(lens.semi_diameter)))
    fig = figure(figsize=(10, float(np.clip(10 * height / span + 1.0, 3.0, 8.0))))
    ax = fig.add_subplot()
    draw_lens(ax, lens, fields, n_rays, wavelength_nm=wavelength_nm)
    if title is None:
        px = paraxial(lens, wavelength_nm)
        title = (
            f"{lens.name}: EFL {float(px.efl):.2f} mm, F/{float(px.fno):.2f}; fields "
            f"{', '.join(f'{f:g}' for f in fields)} deg (meridional fans, jaxbokeh.trace); "
            f"red: aspheric, blue: spherical"
        )
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig
