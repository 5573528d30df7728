# Smoke run of experiments/solver_pareto.py (seconds; writes under build/smoke).
lenses: [us8427765_ex1_compact_f2.1]
grid: 6
field_fractions: [0.0, 1.0]
dtypes: [float32]
methods:
  false_position: [false_position, sphere]
iterations: [1, 2]
repeats: 2
trace_repeats: 0
reference_bisections: 40
out_dir: build/smoke
