# Smoke run of experiments/make_dust_image.py (seconds; writes under build/smoke).
size: 32
specks: 3
seed: 7
out_dir: build/smoke
file: specks.png
