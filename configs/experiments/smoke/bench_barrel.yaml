# Smoke run of experiments/bench_barrel.py (seconds; writes under build/smoke).
grid: 8
repeat: 1
effect_grid: 8
cpu_devices: 1
out_dir: build/smoke
