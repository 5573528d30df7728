# Smoke run of experiments/table2.py (seconds; writes under build/smoke).
lenses: [sony_fe55]
grids: [16]
frft_sizes: [32]
wavelengths_nm: [500.0, 600.0]
spectral_rays: 16
repeat: 3
spectral_repeat: 1
optiland: true
optiland_grid: 16
out_dir: build/smoke
