# Smoke run of experiments/bench_wavelengths.py (seconds; writes under build/smoke).
lenses: [sony_fe55_f1.8_za_US20150092100_ex1]
grid: 8
repeat: 1
cpu_devices: 1
out_dir: build/smoke
