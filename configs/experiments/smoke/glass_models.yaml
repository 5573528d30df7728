# Smoke run of experiments/glass_models.py (seconds; writes under build/smoke).
wavelengths_nm: [450, 650, 100]
out_dir: build/smoke
