"""Fitting a scene to a photograph: the observation model (exposure, background, shift,
rotation, scale, blur, camera response, saturation), the noise model, initialisation from
the image (scikit-image), least-squares fits with optimistix, and the fit's spec and result.

May import: jaxbokeh._arrays, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier,
jaxbokeh.scene (and jax, equinox, jaxtyping, numpy, optimistix, lineax, jaxopt, skimage).
"""

from jaxbokeh.fitting._fit import DEGENERATE_RTOL, RANK_RTOL, fit, laplace
from jaxbokeh.fitting._init import Disc, flux_ratio, image_shift, measure_disc
from jaxbokeh.fitting._noise import (
    DEFAULT_GAIN,
    NoiseEstimate,
    decode_target,
    estimate_noise,
    noise_sigma,
    saturation_mask,
)
from jaxbokeh.fitting._observation import (
    Observation,
    bin_image,
    decode_response,
    encode_response,
    gaussian_blur,
    observe,
    resample,
    srgb_decode,
    srgb_encode,
)
from jaxbokeh.fitting._params import non_continuous_paths, resolve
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
    "DEFAULT_GAIN",
    "DEGENERATE_RTOL",
    "Disc",
    "FIT",
    "NUISANCE",
    "RESPONSES",
    "SOLVERS",
    "FitResult",
    "FitSpec",
    "FreeParameter",
    "ObservationSpec",
    "NoiseEstimate",
    "Observation",
    "RANK_RTOL",
    "Stage",
    "bin_image",
    "decode_response",
    "decode_target",
    "encode_response",
    "estimate_noise",
    "fit",
    "flux_ratio",
    "image_shift",
    "laplace",
    "measure_disc",
    "non_continuous_paths",
    "gaussian_blur",
    "noise_sigma",
    "observe",
    "resample",
    "resolve",
    "saturation_mask",
    "srgb_decode",
    "srgb_encode",
]
