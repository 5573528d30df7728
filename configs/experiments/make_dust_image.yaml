# The example dust image (experiments/make_dust_image.py): configs/bokeh/dust/specks.png.
size: 384          # pixels per side
specks: 24         # dust specks (plus one fibre)
seed: 7
out_dir: configs/bokeh/dust
file: specks.png
