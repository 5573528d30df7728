# Onion-ring bokeh of the shipped lenses (experiments/grinder_bokeh.py):
# configs/bokeh/<lens>_on_axis_grinder.yaml with and without its grinder. About 2 minutes.
lenses: [sony_fe55, canon_rf50, pentax_dfa50, canon_rf24]
rays: null         # rays per side; null: as configured (1024)
out_dir: figures   # grinder_bokeh_<lens>.png, grinder_bokeh_overview.png, grinder_bokeh.json
