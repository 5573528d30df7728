"""Fitting a scene to a photograph: the observation model (exposure, background, shift,
rotation, scale, blur, camera response, saturation), the noise model, initialisation from
the image (scikit-image), least-squares fits with optimistix, and the fit's spec and result.

May import: jaxbokeh._arrays, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier,
jaxbokeh.scene (and jax, equinox, jaxtyping, numpy, optimistix, lineax, jaxopt, skimage).
"""

from jaxbokeh.fitting._spec import (
    FIT,
    NUISANCE,
    RESPONSES,
    SOLVERS,
    FitResult,
    FitSpec,
    FreeParameter,
    ObservationSpec,
    Stage,
)

__all__ = [
    "FIT",
    "NUISANCE",
    "RESPONSES",
    "SOLVERS",
    "FitResult",
    "FitSpec",
    "FreeParameter",
    "ObservationSpec",
    "Stage",
]
