# Smoke run of experiments/frft_figures.py (seconds; writes under build/smoke).
rays: 32
sequence: [0.0, 0.15]
grid: 64
circumradius_px: 8.0
out_dir: build/smoke
