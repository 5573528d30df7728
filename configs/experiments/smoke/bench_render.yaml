# Smoke run of experiments/bench_render.py (seconds; writes under build/smoke).
lenses: [sony_fe55]
grids: [16]
repeat: 3
out_dir: build/smoke
