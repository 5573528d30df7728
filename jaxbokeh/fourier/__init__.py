"""Fractional Fourier transforms (the ringing step of the bokeh pipeline, thesis Sec. 5.2).

`frft(x, alpha, axis)` and `frft2(x, alpha)` on the centred grid x_n = n / sqrt(N)
(Ozaktas normalization). Default method: Ozaktas et al. (1996) chirp multiply / convolve /
multiply with exact index-additive reduction of every order to [0.5, 1.5); alternatives:
the same operator as a dense matrix, the thesis's directly sampled kernel (baseline), and
Candan's eigenvector DFrFT. Closed forms for testing live in `closed_forms`.

May import: jaxbokeh._arrays (and jax, equinox, jaxtyping, numpy).
"""

from jaxbokeh.fourier import closed_forms
from jaxbokeh.fourier._api import METHODS, frft, frft2
from jaxbokeh.fourier._candan import candan_basis
from jaxbokeh.fourier._dense import apply_matrix, direct_matrix, frft_matrix
from jaxbokeh.fourier._grid import centred_dft, centred_grid, centred_idft, parity
from jaxbokeh.fourier._physics import (
    ApertureFillWarning,
    aperture_fill,
    fresnel_alpha,
    fresnel_distance,
    fresnel_number,
    regrid_alpha,
    ringing,
)

__all__ = [
    "METHODS",
    "ApertureFillWarning",
    "aperture_fill",
    "apply_matrix",
    "candan_basis",
    "centred_dft",
    "centred_grid",
    "centred_idft",
    "closed_forms",
    "direct_matrix",
    "frft",
    "frft2",
    "frft_matrix",
    "fresnel_alpha",
    "fresnel_distance",
    "fresnel_number",
    "parity",
    "regrid_alpha",
    "ringing",
]
