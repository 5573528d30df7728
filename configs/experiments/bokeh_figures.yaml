# Bokeh textures of the shipped lenses, the paper's Figures 8-11 (experiments/bokeh_figures.py):
# configs/bokeh/<lens>_on_axis.yaml and <lens>_oblique.yaml.
lenses: [sony_fe55, canon_rf50, pentax_dfa50, canon_rf24]
rays: 512          # entrance grid side (rays^2 rays)
out_dir: figures   # bokeh_<lens>.png, bokeh_overview.png, bokeh_figures.json
