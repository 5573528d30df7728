# Smoke run of experiments/solver_stress.py (seconds; writes under build/smoke).
stress_set: configs/stress/stress_set.yaml
methods:
  solvers: [false_position]
  iterations: [2]
  dtypes: [float32]
max_rays_per_family: 8
whole_lens_grid: 4
out_dir: build/smoke
