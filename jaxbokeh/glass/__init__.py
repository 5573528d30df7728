"""Glass dispersion: catalog formulas and the n_d/V_d model (pure JAX, differentiable).

Catalog glasses by name come from `jaxbokeh.io.find_glass` (the file layer); this package
only evaluates indices.

May import: jaxbokeh._arrays (and jax, equinox, jaxtyping, numpy).

Names are imported on first use (`jaxbokeh._lazy`): the NumPy parts need no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh.glass._dispersion import (
        C_LINE_NM,
        D_LINE_NM,
        F_LINE_NM,
        G_LINE_NM,
        NORMAL_LINE,
        NUM_COEFFICIENTS,
        coefficient_index,
        constant_coefficients,
        ndvd_coefficients,
        ndvd_index,
    )

__getattr__, __dir__ = attach(__name__, __file__)

__all__ = [
    "C_LINE_NM",
    "D_LINE_NM",
    "F_LINE_NM",
    "G_LINE_NM",
    "NORMAL_LINE",
    "NUM_COEFFICIENTS",
    "coefficient_index",
    "constant_coefficients",
    "ndvd_coefficients",
    "ndvd_index",
]
