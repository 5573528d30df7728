# DECam donuts, a telescope defocused star (experiments/fit_decam.py): the two large stamps of
# exposure 236392 with and without rings, then 64 x 64 stamps of both focus CCDs (S4, S25).
# Paths relative to the repository root. About an hour on 2 loaded CPU cores (each distinct
# fit compiles for minutes).
# rings: the two zonal rings (*_zones.yaml: radii with standard errors); the seed-drawn
# grinder rings (decam_236392_S4_000?.yaml: amplitude and width only) are another ring model.
large:
  - {name: S4.0003, rings: configs/fit/decam_236392_S4_0003_zones.yaml,
     no_rings: configs/fit/decam_236392_S4_0003_norings.yaml}
  - {name: S4.0001, rings: configs/fit/decam_236392_S4_0001_zones.yaml,
     no_rings: configs/fit/decam_236392_S4_0001_norings.yaml}
small_config: configs/fit/decam_64px.yaml
small_stamps:
  - configs/fit/data/decam_donut/DECam_00284696.S4.0007.stamp.fits
  - configs/fit/data/decam_donut/DECam_00284696.S25.0001.stamp.fits
  - configs/fit/data/decam_donut/DECam_00487890.S4.0054.stamp.fits
  - configs/fit/data/decam_donut/DECam_00487890.S25.0083.stamp.fits
  - configs/fit/data/decam_donut/DECam_00804541.S4.0097.stamp.fits
  - configs/fit/data/decam_donut/DECam_00804541.S25.0126.stamp.fits
max_steps: null     # solver steps per stage (null: each fit config's)
agree_sigma: 2.0    # ring radii agree within this many combined standard errors
baseline: null      # an earlier run's JSON for no-rings fits left out here
stem: fit_decam     # figures/fit_decam.json, .md, .png
out_dir: figures
