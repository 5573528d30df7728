# Smoke run of experiments/solver_iterations.py (seconds; writes under build/smoke).
lenses: [us8427765_ex1_compact_f2.1]
grid: 4
iterations: [1, 2]
fields_deg: [0.0]
out_dir: build/smoke
