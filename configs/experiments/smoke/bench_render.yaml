# Smoke run of experiments/bench_render.py (seconds; writes under build/smoke).
config: configs/bokeh/sony_fe55_on_axis_grinder.yaml
pixels: 16
rays: 12
resolution: 32
repeat: 2
dense_vjp: false
out_dir: build/smoke
