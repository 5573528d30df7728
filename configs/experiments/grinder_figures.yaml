# The virtual grinder's Figure 4 sequence (experiments/grinder_figures.py), float32.
resolution: 1536   # height-map pixels per side
radius_mm: 12.0    # clear radius of the asphere
out_dir: figures   # grinder_sequence.png, grinder_sequence.json
