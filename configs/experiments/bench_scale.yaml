# experiments/bench_scale.py: a 4096^2-ray render in bounded memory, the same on 1, 2 and 4
# host devices (issue 15, goal 5).
scene: sony_fe55_on_axis   # configs/bokeh/<scene>.yaml (512^2 px)
rays: 4096                 # entrance grid side: 16.8 M rays
block_rays: 262144         # rays traced and rasterized together (64 grid rows)
devices: [1, 2, 4]         # one process each (its own peak RSS)
timeout_s: 900
out_dir: figures           # bench_scale.json, bench_scale.md
