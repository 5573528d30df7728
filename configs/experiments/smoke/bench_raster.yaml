# Smoke run of experiments/bench_raster.py (seconds; writes under build/smoke).
lenses: [sony_fe55]
grids: [64]
repeat: 1
cpu_devices: 2
out_dir: build/smoke
