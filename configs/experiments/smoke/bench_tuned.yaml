# Smoke run of experiments/bench_tuned.py (seconds; writes under build/smoke).
lenses: [us8427765_ex1_compact_f2.1]
grid: 8
repeat: 1
out_dir: build/smoke
