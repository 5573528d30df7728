# Smoke run of experiments/bench_fit.py (tiny sizes; writes under build/smoke).
config: configs/bokeh/canon_rf50_on_axis_grinder.yaml
pixels: 24
rays: 24
resolution: 32
schedule:
  - {rays: 24, bin: 1, max_steps: 2}   # one stage: each stage compiles its own step
repeat: 1
fit: true
out_dir: build/smoke
