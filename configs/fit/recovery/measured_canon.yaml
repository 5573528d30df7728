# The runs of experiments/fit_recovery.py whose numbers are in figures/ (this one: the
# Canon RF 50 with its hexagonal iris, every solver on seed 0, then Levenberg-Marquardt on
# more seeds while the time budget lasts; measured_sony.yaml: the Sony FE 55, LM only).
# configs/experiments/fit_recovery.yaml at the size this shared 2-core machine allowed
# within one session (64 px, 64^2 rays, 10 rings); the shipped config is the full study.
lenses:
  - {name: canon_rf50_hex, config: configs/fit/recovery/canon_rf50_hex_small.yaml}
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
time_budget_s: 2100          # per lens
out_dir: figures
