"""The scene layer: one differentiable `Scene` (lens, light, aperture, focus, sensor,
grinder, FrFT) built from a render config, `render_scene`, and parameter paths.

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers,
jaxbokeh.lens, jaxbokeh.trace, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier (and jax,
equinox, jaxtyping, numpy). Never jaxbokeh.io: no files here.
"""

from jaxbokeh.scene._build import build_scene
from jaxbokeh.scene._paths import parameter_paths, parameters, to_config, with_parameters
from jaxbokeh.scene._render import blur_diameter, render_scene
from jaxbokeh.scene._scene import (
    Focus,
    FresnelInputs,
    Frft,
    Grinder,
    Light,
    ProbeSummary,
    RenderInfo,
    Scene,
    SceneSource,
)

__all__ = [
    "Focus",
    "FresnelInputs",
    "Frft",
    "Grinder",
    "Light",
    "ProbeSummary",
    "RenderInfo",
    "Scene",
    "SceneSource",
    "blur_diameter",
    "build_scene",
    "parameter_paths",
    "parameters",
    "render_scene",
    "to_config",
    "with_parameters",
]
