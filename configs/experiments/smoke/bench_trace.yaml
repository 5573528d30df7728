# Smoke run of experiments/bench_trace.py (seconds; writes under build/smoke).
lenses: [us8427765_ex1_compact_f2.1]
sizes: [8]
dtypes: [float32]
repeats: 2
cpu_devices: 1
optiland: false
out_dir: build/smoke
