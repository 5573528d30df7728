"""What the experiments and the tests share: studies of the numerics, and their oracles.

Pure like the numerics it studies (no files, no printing; the scripts in `experiments/`
read configs and lens files, loop, time, print and write): the root-finder studies
(`solver_pareto_*`, the stress set), the example dust image, an independent float64
reference tracer (`jaxbokeh.study.reference_tracer`) and the adapters that feed a
`Prescription` to the peer tracers (`jaxbokeh.study.optiland_peer`,
`jaxbokeh.study.rayoptics_peer`; each imports its peer inside its functions, so nothing
here needs Optiland or ray-optics until it is called).

May import: jaxbokeh, jaxbokeh.glass, jaxbokeh.surfaces, jaxbokeh.solvers, jaxbokeh.lens,
jaxbokeh.trace, jaxbokeh.grinder, jaxbokeh.render, jaxbokeh.fourier, jaxbokeh.scene,
jaxbokeh.io (and jax, equinox, jaxtyping, numpy, optiland, rayoptics, opticalglass).
Their public API only, never a private module of one; nothing in jaxbokeh imports it.
"""
