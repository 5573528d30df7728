# Smoke run of experiments/bench_frft.py (seconds; writes under build/smoke).
sizes: [32, 64]
methods: [chirp, matrix]
repeats: 2
torch: false
cpu_devices: 2                  # the sharded chirp path (devices=None) beside the default
out_dir: build/smoke
