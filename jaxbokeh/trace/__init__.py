"""Rays, intersection, refraction and the sequential trace with per-ray status.

May import: jaxbokeh._arrays, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers,
jaxbokeh.lens (and jax, equinox, jaxtyping, numpy). Never jaxbokeh.grinder: a grinder
surface comes in as an argument of `trace` and is called through its hook.
"""

from jaxbokeh.trace import _status as status
from jaxbokeh.trace._focus import (
    BestFocus,
    best_focus,
    focus,
    point_source_grid,
    pupil_rays,
    spot_moments,
)
from jaxbokeh.trace._intersect import asphere_hit, quadric_hit
from jaxbokeh.trace._rays import Rays, TraceResult
from jaxbokeh.trace._sources import collimated_grid
from jaxbokeh.trace._trace import DEFAULT_SOLVER, MAX_TUNED_ITERATIONS, trace
from jaxbokeh.trace._tune import SurfaceChoice, TuneReport, apply_tuning, tune_lens

__all__ = [
    "BestFocus",
    "DEFAULT_SOLVER",
    "MAX_TUNED_ITERATIONS",
    "SurfaceChoice",
    "TuneReport",
    "Rays",
    "TraceResult",
    "apply_tuning",
    "asphere_hit",
    "best_focus",
    "collimated_grid",
    "focus",
    "point_source_grid",
    "pupil_rays",
    "quadric_hit",
    "spot_moments",
    "status",
    "trace",
    "tune_lens",
]
