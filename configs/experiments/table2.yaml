# experiments/table2.py: Table 2 of Joo et al. 2016 side by side (trace, raster, FrFT, seven
# wavelengths), four of our aspheric patents (configs/bokeh/<lens>_on_axis.yaml).
lenses: [sony_fe55, canon_rf50, pentax_dfa50, canon_rf24]
grids: [512, 1024]          # entrance grid sides (N^2 rays): trace and raster
frft_sizes: [512, 1024]     # frft2 of an N x N complex64 field
frft_alpha: 0.5             # its order
wavelengths_nm: [400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0]
spectral_rays: 1024         # render_scene + ringing per wavelength at this grid side
spectral_alpha: 0.1         # ringing order of the spectral renders
repeat: 5                   # timed runs per cell after one warm-up call (median; at least 3)
spectral_repeat: 2          # timed runs of the seven-wavelength render
optiland: true              # Optiland's trace of the same rays, when importable
optiland_grid: 512
optiland_repeat: 1
gpu_json: null              # a table2.json written by this script on a GPU: its GPU rows
out_dir: figures            # table2.json, table2.md
