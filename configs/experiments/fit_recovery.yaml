# experiments/fit_recovery.py: does the fit recover the truth from camera-like photographs?
# (issue 16, section 3). Targets: float64 ray histograms of 4x the rays per side, degraded
# (exposure, shot + read noise, 5% saturated, shift, 1 degree rotation, sRGB, JPEG 85).
lenses:
  - {name: canon_rf50_hex, config: configs/fit/recovery/canon_rf50_hex.yaml}   # hexagonal iris
  - {name: sony_fe55, config: configs/fit/recovery/sony_fe55.yaml}             # circular stop
free:                                  # truth values (the scene is set to them) and bounds
  - {path: frft.alpha, truth: 0.08, bounds: [0.02, 0.3]}
  - {path: grinder.ring_amplitude, truth: 12.0, bounds: [1.0, 50.0]}     # nm
  - {path: grinder.ring_width, truth: 0.5, bounds: [0.15, 2.0]}         # of the spacing
  - {path: grinder.jitter_amplitude, truth: 0.06, bounds: [0.005, 0.5]}  # mm
observation: {exposure: fit, background: fit, shift: fit, rotation_deg: fit}
seeds: 20                  # per lens
perturbation: 0.3          # starts: truth x (1 + U(-0.3, 0.3))
solver: levenberg_marquardt
solvers: [levenberg_marquardt, gauss_newton, dogleg, bfgs, lbfgsb]
solver_seeds: 5            # seeds per lens fitted by every solver
max_steps: 40
rays: 256                  # the fitted model (256^2 rays, 128 px, 256^2 normal maps)
oversample: 4              # the target: 1024^2 rays
dtype: float64            # float32 with x64 on: fit LM fails (lineax: float32 residuals, float64 vector)
camera: {peak_electrons: [2000.0, 20000.0], background_electrons: 20.0,
         read_noise_electrons: 5.0, saturated_fraction: 0.05, max_shift_px: 0.5,
         rotation_deg: 1.0}
jpeg_quality: 85
within: [0.05, 0.10]
degenerate_weight: 0.3
time_budget_s: null
out_dir: figures
