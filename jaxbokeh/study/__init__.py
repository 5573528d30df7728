"""What the experiments and the tests share: studies of the numerics, and their oracles.

Pure like the numerics it studies (no files, no printing; the scripts in `experiments/`
read configs and lens files, loop, time, print and write): the root-finder studies
(`pareto_*`, the stress set), the example dust image, an independent float64
reference tracer (`jaxbokeh.study.reference_tracer`) and the adapters that feed a
`Prescription` to the peer tracers (`jaxbokeh.study.optiland_peer`,
`jaxbokeh.study.rayoptics_peer`; each imports its peer inside its functions, so nothing
here needs Optiland or ray-optics until it is called), and the synthetic photographs of the
fit-recovery study (`reference_image`: a float64 ray histogram, another path than the
fitted render; `degrade`: a camera's exposure, noise, saturation, warp and 8-bit codes).

May import: jaxbokeh, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers, jaxbokeh.lens,
jaxbokeh.trace, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier, jaxbokeh.scene,
jaxbokeh.io (and jax, equinox, jaxtyping, numpy, scipy, optiland, rayoptics, opticalglass).
Their public API only, never a private module of one; nothing in jaxbokeh imports it.
"""

from jaxbokeh.study import optiland_peer, rayoptics_peer, reference_tracer
from jaxbokeh.study._dust_image import dust_image
from jaxbokeh.study._solver_pareto import (
    TOLERANCE as PARETO_TOLERANCE,
    ParetoSetup,
    build_cases as pareto_cases,
    compile_all as pareto_compile,
    evaluate as pareto_evaluate,
    iteration_histogram,
    paper_claim,
    pareto_fronts,
    ulp32,
)
from jaxbokeh.study._stress import (
    COUNTS as STRESS_COUNTS,
    STRESS_SET_KEYS,
    classify,
    classify_lens,
    lens_rays,
    reference_trace,
    references,
    run_lens,
    run_local,
    solver_of,
    stress_set,
    stress_surfaces,
)
from jaxbokeh.study._targets import (
    CameraModel,
    DegradedTarget,
    TargetTruth,
    degrade,
    ray_histogram,
    reference_image,
    srgb_codes,
    warp,
)

__all__ = [
    "CameraModel",
    "DegradedTarget",
    "PARETO_TOLERANCE",
    "STRESS_COUNTS",
    "STRESS_SET_KEYS",
    "ParetoSetup",
    "TargetTruth",
    "classify",
    "classify_lens",
    "degrade",
    "dust_image",
    "iteration_histogram",
    "lens_rays",
    "optiland_peer",
    "paper_claim",
    "pareto_cases",
    "pareto_compile",
    "pareto_evaluate",
    "pareto_fronts",
    "ray_histogram",
    "rayoptics_peer",
    "reference_image",
    "reference_trace",
    "reference_tracer",
    "references",
    "run_lens",
    "run_local",
    "solver_of",
    "srgb_codes",
    "stress_set",
    "stress_surfaces",
    "ulp32",
    "warp",
]
