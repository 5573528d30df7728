# FrFT figures (experiments/frft_figures.py): the paper's Figure 7 and bokeh with Fresnel
# ringing on the Canon RF 50 mm on-axis texture.
scene: configs/bokeh/canon_rf50_on_axis.yaml
rays: 256                                  # entrance grid side of the texture
sequence: [0.0, 0.05, 0.1, 0.15, 0.2, 0.5, 1.0]   # orders of the aperture sequence
hand_alpha: 0.15                           # the thesis's hand-picked order
grid: 512                                  # aperture sequence grid (px per side)
circumradius_px: 48.0                      # of the hexagonal aperture
out_dir: figures                           # frft_aperture_sequence.png, frft_bokeh.png, frft_figures.json
