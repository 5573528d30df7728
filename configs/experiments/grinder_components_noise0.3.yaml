# experiments/grinder_components.py at 0.3 nm polishing noise for every variant: the run
# behind GrinderParams' 0.1 nm default (writes grinder_components_noise0.3.*).
scene: configs/bokeh/canon_rf50_on_axis_grinder.yaml
rays: null          # as configured (1024)
noise_level: 0.3
out_dir: figures
