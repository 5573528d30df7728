# Fit, without rings, the 256 x 256 DECam stamp DECam_00236392.S4.0003: a telescope defocused star (not a
# camera lens) with visible zonal rings (data/decam_donut/: MIT, LICENSE and SOURCES.md there;
# A. Roodman et al., Proc. SPIE 9145 (2014)). The pupil (obstruction, vane width and angle),
# the defocus, the seeing blur, exposure, background, shift, and the ring model: the grinder's
# rings on the focusing surface (configs/bokeh/decam_donut.yaml: surface index 1).
# decam_236392_S4_0003.yaml is the fit with the ring model; this one has none (ring_amplitude
# set to 0: heights exactly 0), for the likelihood ratio / BIC comparison
# (experiments/fit_decam.py).
render: ../bokeh/decam_donut.yaml
target: {file: data/decam_donut/DECam_00236392.S4.0003.stamp.fits, response: linear}
observation: {exposure: fit, background: fit, shift: fit, blur_px: fit}
free:
  - {path: aperture.obstruction, init: 0.47, bounds: [0.3, 0.65]}
  - {path: aperture.vane_width_mm, init: 0.7, bounds: [0.2, 2.0]}
  - {path: aperture.rotation_deg, init: 45.0, bounds: [30.0, 60.0]}
  - {path: focus.defocus_mm, init: 8.5, bounds: [6.0, 11.0]}
  - {path: blur_px, init: 3.0, bounds: [0.5, 8.0]}       # seeing 1.99" = 7.6 px FWHM
set: {grinder.ring_amplitude: 0.0}     # no rings
defocus_sign: {header: EXTNAME, map: {S4: 1, S25: -1}}
solver: levenberg_marquardt
max_steps: 25
schedule: [{rays: 128, bin: 2}]   # 128 x 128 px, 128^2 rays: one stage (2 loaded CPU cores: the
                                  # compile and the Jacobian columns dominate)
