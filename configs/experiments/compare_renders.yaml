# Bit-for-bit check of the bokeh renders against the commit before the scene layer
# (experiments/compare_renders.py): every configs/bokeh/*.yaml at 128^2 rays.
base: 1f7cdf2649b94d1179ba32d99970b8df664d2b72
rays: 128
configs: all
