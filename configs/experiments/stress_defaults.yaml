# The shipped defaults on the stress set, and the cost of the first-crossing certificate
# (experiments/stress_defaults.py; about 7 minutes on 2 cores).
stress_set: configs/stress/stress_set.yaml
max_rays_per_family: null          # null: as in the stress set
whole_lens_grid: null              # phone lenses' grids; null: as in the stress set
rows:                              # [solver, iterations, dtype] on every local stress ray
  - [false_position, 2, float32]
  - [false_position, 4, float64]
  - [false_position, 8, float64]
  - [illinois, 8, float64]
phones: [phone4_f1.9, phone5_f1.8] # traced whole, default and tuned (configs/stress)
pixel_pitch_mm: 0.004              # tune_lens target: a thousandth of this at the image
patents:                           # certify on/off timing, float32, at 10 deg
  - nikon_z14-30_f4_JP2019008031_ex1
  - sony_fe55_f1.8_za_US20150092100_ex1
  - canon_rf50_f1.2L_US20190265441_ex2
certify_grid: 256                  # rays per side
certify_repeats: 15                # interleaved timed runs (median)
x64: true
out_dir: figures                   # stress_defaults.json, stress_defaults.md
