# Smoke run of experiments/bench_design.py (seconds; writes under build/smoke).
lenses: [us8427765_ex1_compact_f2.1]
grid: 8
repeats: 1
cpu_devices: 1
out_dir: build/smoke
