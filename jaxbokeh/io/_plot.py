"""Lens drawings: surface profiles, element edges and meridional ray fans (matplotlib)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxbokeh.lens._system import LensSystem
from jaxbokeh.surfaces._sag import sag
from jaxbokeh.trace._rays import Rays
from jaxbokeh.trace._trace import trace

__all__ = ["draw_lens", "meridional_fan"]


def _profile(lens: LensSystem, i: int, n: int = 101):
    sd = float(lens.semi_diameter[i])
    y = np.linspace(-sd, sd, n)
    z = np.asarray(
        sag(
            jnp.asarray(y * y, lens.dtype),
            lens.curvature[i],
            lens.conic[i],
            lens.even[i],
            lens.odd[i],
        )
    )
    return z + float(lens.vertices[i]), y


def meridional_fan(lens: LensSystem, field_deg: float, n: int = 11, fill: float = 1.0) -> Rays:
    """n parallel rays in the y-z plane at `field_deg`, across the paraxial entrance pupil."""
    from jaxbokeh.lens._paraxial import paraxial

    px = paraxial(lens)
    th = np.deg2rad(field_deg)
    d = np.array([0.0, np.sin(th), np.cos(th)])
    y_ep = np.linspace(-1, 1, n) * 0.5 * fill * float(px.epd)
    z_ep = float(px.entrance_pupil_z)
    z0 = min(z_ep, float(np.min(_profile(lens, 0)[0]))) - 0.15 * float(lens.image_z)
    back = (z0 - z_ep) / d[2]
    o = np.stack([np.zeros(n), y_ep + back * d[1], np.full(n, z0)], 1)
    return Rays(jnp.asarray(o, lens.dtype), jnp.asarray(np.broadcast_to(d, o.shape), lens.dtype))


def draw_lens(ax, lens: LensSystem, fields_deg=(0.0,), n_rays: int = 11, colors=None):
    """Draw the lens (profiles, element edges, stop) and ray fans at the given fields."""
    colors = colors or ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]
    nd = np.asarray(lens.nd)
    for i in range(lens.num_surfaces):
        z, y = _profile(lens, i)
        if i == lens.stop and float(lens.curvature[i]) == 0.0:
            sd = float(lens.semi_diameter[i])
            for s in (1, -1):
                ax.plot([z[0], z[0]], [s * sd, s * 1.25 * sd], color="k", lw=2)
            continue
        ax.plot(z, y, color="k", lw=0.8)
        if nd[i] > 1.0 and i + 1 < lens.num_surfaces:  # glass after this surface: edges
            z2, y2 = _profile(lens, i + 1)
            for j in (0, -1):
                ya, yb = y[j], y2[j]
                ym = ya if abs(ya) > abs(yb) else yb
                ax.plot([z[j], z[j], z2[j], z2[j]], [ya, ym, ym, yb], color="k", lw=0.8)
    for k, f in enumerate(fields_deg):
        rays = meridional_fan(lens, f, n_rays)
        res = trace(lens, rays, record_path=True)
        o = np.asarray(rays.origins)
        path = np.asarray(res.path)
        img = np.asarray(res.positions)
        st = np.asarray(res.status)
        surf = np.asarray(res.surface)
        for r in range(rays.count):
            last = lens.num_surfaces if st[r] == 0 else surf[r]
            pts = np.concatenate(
                [o[r : r + 1], path[:last, r]] + ([img[r : r + 1]] if st[r] == 0 else [])
            )
            ax.plot(pts[:, 2], pts[:, 1], color=colors[k % len(colors)], lw=0.5, alpha=0.9)
    zi = float(lens.image_z)
    ax.axvline(zi, color="0.5", lw=0.8, ls="--")
    ax.set_aspect("equal")
    ax.set_xlabel("z (mm)")
    ax.set_ylabel("y (mm)")
