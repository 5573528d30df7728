# Smoke run of experiments/fit_decam.py: one 64 px stamp, two solver steps, no large stamps.
large: []
small_config: configs/fit/decam_64px.yaml
small_stamps: [configs/fit/data/decam_donut/DECam_00284696.S25.0001.stamp.fits]
max_steps: 2
out_dir: build/smoke
