"""The dispersion constants, and the index formulas of `_dispersion` in NumPy float64.

For host-side first-order data (`jaxbokeh info`: no JAX start-up): the same operations in
the same order as `coefficient_index` and `ndvd_index` (tests/test_first_order.py checks
that the two agree to float64 rounding). No JAX here.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "C_LINE_NM",
    "D_LINE_NM",
    "F_LINE_NM",
    "G_LINE_NM",
    "NORMAL_LINE",
    "NUM_COEFFICIENTS",
    "POWERS",
    "coefficient_index_numpy",
    "ndvd_index_numpy",
]

D_LINE_NM = 587.5618  # helium d
F_LINE_NM = 486.1327  # hydrogen F
C_LINE_NM = 656.2725  # hydrogen C
G_LINE_NM = 435.8343  # mercury g

POWERS = (2, 1, -1, -2, -3, -4, -5, -6)  # powers of x = lambda^2 in the D terms
NUM_COEFFICIENTS = 1 + 3 + 3 + len(POWERS)

# Normal line of the relative partial dispersion P_gF = (n_g - n_F) / (n_F - n_C) against
# V_d, least-squares over the 1609 catalog glasses (SCHOTT, OHARA, HOYA, HIKARI, CDGM,
# SUMITA) that state n_d and V_d; rms scatter 0.011. Re-derived and checked by
# experiments/glass_models.py (SCHOTT's published line, 0.6438 - 0.001682 V_d, is close).
NORMAL_LINE = (0.64797, -0.001714)


def coefficient_index_numpy(coefficients, wavelength_nm) -> np.ndarray:
    """`coefficient_index` in float64: n(lambda) from stacked (..., 15) coefficients."""
    c = np.asarray(coefficients, np.float64)
    x = (np.asarray(wavelength_nm, np.float64) * 1e-3) ** 2
    a, b, cc, d = c[..., 0], c[..., 1:4], c[..., 4:7], c[..., 7:]
    xe = x[..., None]
    den = xe - cc
    den = np.where(den == 0, 1, den)
    sell = np.sum(b * xe / den, axis=-1)
    ix = 1 / x
    px = np.stack([x * x, x, ix, ix * ix, ix**3, ix**4, ix**5, ix**6], axis=-1)
    n2 = a + sell + np.sum(d * px, axis=-1)
    return np.sqrt(np.maximum(n2, 1e-6))


def _inv2(wavelength_nm):
    return (1e3 / wavelength_nm) ** 2  # 1/um^2


def ndvd_index_numpy(nd, vd, wavelength_nm) -> np.ndarray:
    """`ndvd_index` in float64 (vd = inf: non-dispersive)."""
    nd = np.asarray(nd, np.float64)
    vd = np.asarray(vd, np.float64)
    finite = np.isfinite(vd)
    inv_v = np.where(finite, 1 / np.where(finite, vd, 1), 0)
    dfc = (nd - 1) * inv_v
    a, b = NORMAL_LINE
    dgf = a * dfc + b * np.where(finite, nd - 1, 0)
    f2, c2, g2, d2 = (_inv2(w) for w in (F_LINE_NM, C_LINE_NM, G_LINE_NM, D_LINE_NM))
    m11, m12, m21, m22 = f2 - c2, f2 * f2 - c2 * c2, g2 - f2, g2 * g2 - f2 * f2
    det = m11 * m22 - m12 * m21
    bb = (m22 * dfc - m12 * dgf) / det
    cc = (m11 * dgf - m21 * dfc) / det
    a0 = nd - bb * d2 - cc * d2 * d2
    w = _inv2(np.asarray(wavelength_nm, np.float64))
    return a0 + bb * w + cc * w * w
