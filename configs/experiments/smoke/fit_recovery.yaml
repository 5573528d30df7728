# Smoke run of experiments/fit_recovery.py (seconds; writes under build/smoke).
lenses:
  - {name: canon_smoke, config: configs/fit/recovery/smoke_canon.yaml}
free:
  - {path: frft.alpha, truth: 0.08, bounds: [0.02, 0.3]}
  - {path: grinder.ring_amplitude, truth: 2.0, bounds: [0.1, 10.0]}
seeds: 1
solvers: [levenberg_marquardt, bfgs]
solver_seeds: 1
max_steps: 2
rays: 12
oversample: 2
out_dir: build/smoke
dtype: float64      # float32 with x64 on: fit core's LM mixes float32 residuals with a float64 vector (lineax structure error)
