# experiments/bench_render.py: the paper's Table 2 (trace and rasterization times).
lenses: [sony_fe55, canon_rf50, pentax_dfa50, canon_rf24]   # configs/bokeh/<lens>_on_axis.yaml
grids: [512, 1024]   # entrance grid sides (N^2 rays)
repeat: 5            # timed runs per cell after one warm-up call (median; at least 3)
out_dir: figures     # bench_render.json, bench_render.md
