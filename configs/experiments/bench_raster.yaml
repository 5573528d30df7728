# experiments/bench_raster.py: raster against trace of the same rays (issue 15, goal 2).
lenses: [sony_fe55, canon_rf50]  # configs/bokeh/<lens>_on_axis.yaml, 512^2 px sensors
grids: [512, 1024]               # entrance grid sides (N^2 rays)
repeat: 5                        # alternated timed rounds after one compile call each
cpu_devices: 2                   # host devices the trace shards over
out_dir: figures                 # bench_raster.json, bench_raster.md
