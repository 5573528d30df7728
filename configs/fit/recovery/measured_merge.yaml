# The report in figures/fit_recovery.* and figures/fit_solvers.*: the runs of
# measured_canon.yaml (LM, then every solver, from seed 0), measured_canon_<solver>.yaml
# (those solvers on seed 0 beside it) and measured_sony.yaml (LM seeds), merged (no fit).
lenses:
  - {name: canon_rf50_hex, config: configs/fit/recovery/canon_rf50_hex_small.yaml}
  - {name: sony_fe55, config: configs/fit/recovery/sony_fe55_small.yaml}
merge: [figures, figures/fit_recovery_sony_fe55, build/fit_recovery/dogleg,
        build/fit_recovery/bfgs, build/fit_recovery/lbfgsb]
free:
  - {path: frft.alpha, truth: 0.08, bounds: [0.02, 0.3]}
  - {path: grinder.ring_amplitude, truth: 12.0, bounds: [1.0, 50.0]}
  - {path: grinder.ring_width, truth: 0.5, bounds: [0.15, 2.0]}
  - {path: grinder.jitter_amplitude, truth: 0.06, bounds: [0.005, 0.5]}
observation: {exposure: fit, background: fit, shift: fit, rotation_deg: fit}
seeds: 20
perturbation: 0.3
solver: levenberg_marquardt
solvers: [levenberg_marquardt, gauss_newton, dogleg, bfgs, lbfgsb]
solver_seeds: 1
max_steps: 15
rays: 64
oversample: 4
dtype: float64
camera: {peak_electrons: [2000.0, 20000.0], background_electrons: 20.0,
         read_noise_electrons: 5.0, saturated_fraction: 0.05, max_shift_px: 0.5,
         rotation_deg: 1.0}
jpeg_quality: 85
within: [0.05, 0.10]
degenerate_weight: 0.3
time_budget_s: null
out_dir: figures
note:
  - "**Not the study the issue asks for: 1 seed per lens of 20, one solver.** On this shared
    2-core machine (load 12-20) each fit took 32-35 min, nearly all of it XLA compiling the
    fit's step (`fit` builds new jitted closures per call); the side-by-side runs of dogleg,
    bfgs and lbfgsb were stopped before their first fit (memory full). No solver comparison
    was measured."
  - "What the two fits show: the nuisances are recovered (exposure within 1.1%, shift within
    0.015 px on the hexagonal iris, rotation -1.12 vs -1.00 deg; on the circular stop the
    rotation is not determined: 0.03 vs -1.00 deg, yet the scale-free Gauss-Newton matrix
    reports full rank 9/9, condition 4.8), but no grinder parameter nor alpha is: after 15
    steps (max_steps, not converged) the Canon fit sits on the lower bounds of ring
    amplitude, width and jitter (alpha 0.69 x true), chi2/dof 10.6. At 64 px, 64^2 rays
    and 128^2 normal maps with 10 rings the fitted model has ~3 rays per ring period and
    cannot reproduce the target's ring caustics, so the fit turns the rings off; the
    shipped configs/experiments/fit_recovery.yaml (128 px, 256^2 rays, 256^2 maps, 24
    rings, 20 seeds, every solver on 5) is the study to run on a faster or quieter machine."
