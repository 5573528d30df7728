# Smoke run of experiments/bench_scale.py (seconds; writes under build/smoke).
scene: sony_fe55_on_axis
rays: 96
block_rays: 1920           # five blocks of 20 ray rows (one compile: equal shapes)
devices: [1, 2]
timeout_s: 300
out_dir: build/smoke
