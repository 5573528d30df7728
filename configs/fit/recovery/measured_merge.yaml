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
