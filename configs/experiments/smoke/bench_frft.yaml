# Smoke run of experiments/bench_frft.py (seconds; writes under build/smoke).
sizes: [32, 64]
methods: [chirp, matrix]
repeats: 2
torch: false
out_dir: build/smoke
