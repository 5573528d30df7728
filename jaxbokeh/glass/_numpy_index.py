"""The dispersion constants and the index formulas, written once for any array module
(`sellmeier_index`, `ndvd_terms`: NumPy or jax.numpy), with their NumPy float64 entry points
for host-side first-order data (`jaxbokeh info`: no JAX start-up). `_dispersion` calls the
same formulas with jax.numpy. No JAX import here.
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
    "inv2",
    "ndvd_index_numpy",
    "ndvd_terms",
    "sellmeier_index",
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


def sellmeier_index(c, x, xp):
    """n from stacked (..., 15) catalog coefficients `c` at x = lambda^2 (um^2), with the
    array module `xp` (numpy or jax.numpy): the one formula behind `coefficient_index` and
    `coefficient_index_numpy`. Inside a formula's range the square root's argument is
    positive; outside it is clamped, so no NaN appears."""
    a, b, cc, d = c[..., 0], c[..., 1:4], c[..., 4:7], c[..., 7:]
    xe = x[..., None]
    den = xe - cc
    den = xp.where(den == 0, 1, den)  # a pole sits outside every formula's range
    sell = xp.sum(b * xe / den, axis=-1)
    ix = 1 / x
    px = xp.stack([x * x, x, ix, ix * ix, ix**3, ix**4, ix**5, ix**6], axis=-1)
    n2 = a + sell + xp.sum(d * px, axis=-1)
    return xp.sqrt(xp.maximum(n2, 1e-6))


def inv2(wavelength_nm):
    return (1e3 / wavelength_nm) ** 2  # 1/um^2


def ndvd_terms(nd, vd, xp):
    """(A, B, C) of the n_d/V_d model n = A + B / lambda^2 + C / lambda^4 with the array
    module `xp`: the one formula behind `ndvd_coefficients` and `ndvd_index_numpy`. 1 / V_d
    is a double `where` (finite value and gradient at V_d = inf: non-dispersive)."""
    finite = xp.isfinite(vd)
    inv_v = xp.where(finite, 1 / xp.where(finite, vd, 1), 0)
    dfc = (nd - 1) * inv_v  # n_F - n_C
    a, b = NORMAL_LINE
    dgf = a * dfc + b * xp.where(finite, nd - 1, 0)  # P_gF (n_F - n_C) = (a + b V_d) (n_F - n_C)
    f2, c2, g2, d2 = (inv2(w) for w in (F_LINE_NM, C_LINE_NM, G_LINE_NM, D_LINE_NM))
    # [f2 - c2, f2^2 - c2^2; g2 - f2, g2^2 - f2^2] [B; C] = [dfc; dgf]
    m11, m12, m21, m22 = f2 - c2, f2 * f2 - c2 * c2, g2 - f2, g2 * g2 - f2 * f2
    det = m11 * m22 - m12 * m21
    bb = (m22 * dfc - m12 * dgf) / det
    cc = (m11 * dgf - m21 * dfc) / det
    return nd - bb * d2 - cc * d2 * d2, bb, cc


def coefficient_index_numpy(coefficients, wavelength_nm) -> np.ndarray:
    """`coefficient_index` in float64: n(lambda) from stacked (..., 15) coefficients."""
    x = (np.asarray(wavelength_nm, np.float64) * 1e-3) ** 2
    return sellmeier_index(np.asarray(coefficients, np.float64), x, np)


def ndvd_index_numpy(nd, vd, wavelength_nm) -> np.ndarray:
    """`ndvd_index` in float64 (vd = inf: non-dispersive)."""
    a0, bb, cc = ndvd_terms(np.asarray(nd, np.float64), np.asarray(vd, np.float64), np)
    w = inv2(np.asarray(wavelength_nm, np.float64))
    return a0 + bb * w + cc * w * w
