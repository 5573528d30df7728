# Smoke run of experiments/grinder_figures.py (seconds; writes under build/smoke).
resolution: 64
out_dir: build/smoke
