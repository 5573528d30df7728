"""First-order data in NumPy float64 straight from a prescription: no JAX, no XLA.

`jaxbokeh info` needs only the y-nu trace of `_paraxial` (two rays, a handful of surfaces),
which is cheaper on the host than JAX's start-up. The first-order formulas are written once
(`first_order`, for NumPy or jax.numpy; `paraxial` uses them too) and the indices follow
`LensSystem.indices` through the NumPy ports in `jaxbokeh.glass._numpy_index`, so the two
paths agree to float64 rounding (tests/test_first_order.py). No JAX here.
"""

from __future__ import annotations

import math

import numpy as np

from jaxbokeh.glass._numpy_index import D_LINE_NM, coefficient_index_numpy, ndvd_index_numpy
from jaxbokeh.lens._spec import Prescription
from jaxbokeh.solvers._proxy import build_proxy
from jaxbokeh.surfaces._coefficients import coefficient_arrays

__all__ = ["first_order", "indices64", "paraxial64", "proxy_widths64"]


def first_order(ys, nus, n_img, n_obj, thickness, semi_diameter_stop, stop, s, ratio, xp):
    """The first-order data (a dict of `ParaxialData`'s fields) from the y-nu trace of the
    rays a = (1, 0) and b = (0, 1): heights `ys` and n'u' `nus`, (surfaces, 2), the image
    and object indices, the thicknesses, the stop's semi-diameter and index, the object
    distance `s` (mm, inf at infinity), `ratio(num, den)` (num / den, +inf where den = 0)
    and the array module `xp` (numpy or jax.numpy). See `_paraxial` for the formulas."""
    (ya, yb), (wa, wb) = ys[-1], nus[-1]
    ya_s, yb_s = ys[stop]
    power = -wa
    efl = n_img / power
    bfl = -n_img * ya / wa
    ffl = wb / wa
    last_vertex = xp.sum(thickness[:-1])
    epd = 2 * semi_diameter_stop / xp.abs(ya_s)
    z_ep = yb_s / ya_s  # chief ray y_stop = A y1 + B u1 = 0 with y1 = -z_EP u1
    # chief ray (u0 = 1) after the last surface, and where it crosses the axis
    y_c, w_c = -z_ep * ya + yb, -z_ep * wa + wb
    xp_z = ratio(-n_img * y_c, w_c)
    xpd = epd * xp.abs(ya + xp_z * wa / n_img)  # marginal ray from infinity at the exit pupil
    # marginal ray from the axial object point through the rim of the entrance pupil
    r_ep = epd / 2
    u0 = ratio(r_ep, z_ep + s)
    y1 = r_ep - z_ep * u0
    y_m, w_m = y1 * ya + u0 * yb, y1 * wa + u0 * wb
    return dict(
        efl=efl,
        bfl=bfl,
        fno=efl / epd,
        epd=epd,
        total_track=xp.sum(thickness),
        image_distance=thickness[-1],
        entrance_pupil_z=z_ep,
        ffl=ffl,
        front_principal_z=ffl + n_obj / power,
        rear_principal_z=last_vertex + bfl - efl,
        exit_pupil_z=last_vertex + xp_z,
        exit_pupil_from_last_vertex=xp_z,
        xpd=xpd,
        object_distance=s,
        paraxial_image_distance=ratio(-n_img * y_m, w_m),
        magnification=ratio(n_obj * u0, w_m),
        working_fno=ratio(xp.ones_like(w_m), 2 * xp.abs(w_m)),
    )


def _ratio(num, den):
    ok = den != 0
    return np.where(ok, num / np.where(ok, den, 1), np.inf)


def indices64(p: Prescription, wavelength_nm) -> np.ndarray:
    """Index after each surface at `wavelength_nm`, float64: `LensSystem.indices` of
    `lens_from_prescription(p)` (catalog formulas where resolved, else the n_d/V_d model)."""
    s = p.surfaces
    n = np.empty(len(s))
    for i, x in enumerate(s):
        if x.dispersion is not None:
            n[i] = coefficient_index_numpy(x.dispersion, wavelength_nm)
        else:
            n[i] = ndvd_index_numpy(x.nd, math.inf if x.vd is None else x.vd, wavelength_nm)
    return n


def paraxial64(
    p: Prescription, wavelength_nm: float = D_LINE_NM, object_distance: float = math.inf
) -> tuple[dict[str, float], np.ndarray]:
    """(`paraxial` of `lens_from_prescription(p, float64)` as Python floats, the indices
    after each surface) in NumPy float64."""
    s = p.surfaces
    n_after = indices64(p, wavelength_nm)
    n_before = np.concatenate([[p.object_index], n_after[:-1]])
    even, _ = coefficient_arrays([x.aspheric for x in s])
    c = np.array([x.curvature for x in s], np.float64)
    c = c + (2 * even[:, 0] if even.shape[1] else 0)
    thickness = np.array([x.thickness for x in s], np.float64)
    t_before = np.concatenate([[0.0], thickness[:-1]])
    y, u = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    ys, nus = np.empty((len(s), 2)), np.empty((len(s), 2))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for i in range(len(s)):  # the scan of `paraxial_trace`
            y = y + t_before[i] * u
            nu = n_before[i] * u - y * (n_after[i] - n_before[i]) * c[i]
            u = nu / n_after[i]
            ys[i], nus[i] = y, nu
        sd_stop = float(s[p.stop_index].semi_diameter)
        data = first_order(ys, nus, n_after[-1], np.float64(p.object_index), thickness, sd_stop,
                           p.stop_index, np.float64(object_distance), _ratio, np)  # fmt: skip
    return {k: float(v) for k, v in data.items()}, n_after


def proxy_widths64(p: Prescription) -> dict[int, float]:
    """{surface: proxy bracket width hi - lo (mm)} of each asphere, as `lens_from_prescription`
    builds the proxies (float64)."""
    out = {}
    for i, x in enumerate(p.surfaces):
        if x.is_aspheric:
            q = build_proxy(x.curvature, x.conic, dict(x.aspheric), x.semi_diameter)
            out[i] = float(np.float64(q.hi) - np.float64(q.lo))
    return out
