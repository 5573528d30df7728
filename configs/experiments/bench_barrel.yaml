# Barrel-stop cost and effect (experiments/bench_barrel.py): the Sony FE 55 with and without
# the flare-cut stop of its data file.
grid: 512        # rays per side, speed runs (float32, 10 deg)
repeat: 8        # alternating timed runs per lens
effect_grid: 256 # rays per side, effect runs (float64)
cpu_devices: 0   # host devices (0: every core)
x64: true        # the effect runs in float64
out_dir: figures # bench_barrel.json, bench_barrel.md
