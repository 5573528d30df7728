# Smoke run of experiments/grinder_components.py (seconds; writes under build/smoke).
rays: 16
out_dir: build/smoke
