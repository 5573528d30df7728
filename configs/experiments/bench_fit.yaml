# experiments/bench_fit.py: what a fit costs (issue 16, section 5: <= 8 parameters, a 128 px
# target, 256^2 rays, under 3 minutes on the 2-core CPU).
config: configs/bokeh/canon_rf50_on_axis_grinder.yaml   # hexagonal iris, onion rings
pixels: 128          # target = sensor pixels per side (re-aimed around the probed spot)
rays: 256            # entrance grid side of the residual and the last fit stage
resolution: null     # normal maps: the config's (1024)
alpha: 0.08          # fixed FrFT order, a fitted parameter
pad: 2
dtype: float32
photons: 20000.0     # in the brightest target pixel (Poisson), plus read noise
schedule:            # coarse to fine
  - {rays: 128, bin: 2, max_steps: 8}
  - {rays: 256, bin: 1, max_steps: 12}
solver: levenberg_marquardt
repeat: 2            # alternated timed rounds after one compile call each
fit: true
out_dir: figures     # bench_fit.json, bench_fit.md
