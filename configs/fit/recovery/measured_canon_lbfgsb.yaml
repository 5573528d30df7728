# measured_canon.yaml with the lbfgsb solver alone on seed 0 (the same target and start), run
# beside it on this 2-core machine; figures/fit_solvers.md merges the runs.
lenses:
  - {name: canon_rf50_hex, config: configs/fit/recovery/canon_rf50_hex_small.yaml}
free:
  - {path: frft.alpha, truth: 0.08, bounds: [0.02, 0.3]}
  - {path: grinder.ring_amplitude, truth: 12.0, bounds: [1.0, 50.0]}
  - {path: grinder.ring_width, truth: 0.5, bounds: [0.15, 2.0]}
  - {path: grinder.jitter_amplitude, truth: 0.06, bounds: [0.005, 0.5]}
observation: {exposure: fit, background: fit, shift: fit, rotation_deg: fit}
seeds: 1
perturbation: 0.3
solver: lbfgsb
solvers: [lbfgsb]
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
out_dir: build/fit_recovery/lbfgsb
