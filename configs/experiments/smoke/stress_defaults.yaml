# Smoke run of experiments/stress_defaults.py (seconds; writes under build/smoke).
max_rays_per_family: 4
whole_lens_grid: 4
rows: [[false_position, 2, float32]]
phones: [phone4_f1.9]
patents: [us8427765_ex1_compact_f2.1]
certify_grid: 8
certify_repeats: 1
out_dir: build/smoke
