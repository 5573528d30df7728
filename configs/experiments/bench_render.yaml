# experiments/bench_render.py: render-plus-gradient cost for fitting (issue 15, goal 3).
config: configs/bokeh/sony_fe55_on_axis_grinder.yaml  # a grinder on the five aspheres
pixels: 128          # sensor pixels per side (re-aimed around the probed spot)
rays: 256            # entrance grid side (256^2 rays)
resolution: null     # normal maps: the config's (1024)
alpha: 0.08          # fixed FrFT order (alpha: auto of this scene gives 0.083)
pad: 2
dtype: float32
repeat: 2            # alternated timed rounds after one compile call each
dense_vjp: false     # the derivative through the whole maps: out of memory at this size
out_dir: figures     # bench_render.json, bench_render.md
