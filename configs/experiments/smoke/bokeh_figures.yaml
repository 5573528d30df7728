# Smoke run of experiments/bokeh_figures.py (seconds; writes under build/smoke).
lenses: [sony_fe55]
rays: 16
out_dir: build/smoke
