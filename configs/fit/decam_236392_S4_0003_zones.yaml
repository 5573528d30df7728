# Fit the 256 x 256 DECam stamp DECam_00236392.S4.0003: a telescope defocused star (not a
# camera lens) with visible zonal rings (data/decam_donut/: MIT, LICENSE and SOURCES.md there;
# A. Roodman et al., Proc. SPIE 9145 (2014)). The pupil (obstruction, vane width and angle),
# the defocus, the seeing blur, exposure, background, shift, and the ring model: two zonal
# rings of the grinder on the focusing surface (configs/bokeh/decam_donut_zones.yaml: surface 1).
# decam_236392_S4_0003_norings.yaml is the same fit without rings (heights 0), for the
# likelihood ratio / BIC comparison (experiments/fit_decam.py).
render: ../bokeh/decam_donut_zones.yaml
target: {file: data/decam_donut/DECam_00236392.S4.0003.stamp.fits, response: linear}
observation: {exposure: fit, background: fit, shift: fit, blur_px: fit}
free:
  - {path: aperture.obstruction, init: 0.47, bounds: [0.3, 0.65]}
  - {path: aperture.vane_width_mm, init: 0.7, bounds: [0.2, 2.0]}
  - {path: aperture.rotation_deg, init: 45.0, bounds: [30.0, 60.0]}
  - {path: focus.defocus_mm, init: 8.5, bounds: [6.0, 11.0]}
  - {path: blur_px, init: 3.0, bounds: [0.5, 8.0]}       # seeing 1.99" = 7.6 px FWHM
  - {path: "grinder.zone_radii[0]", init: 0.662, bounds: [0.6, 0.74]}    # of the clear radius
  - {path: "grinder.zone_radii[1]", init: 0.806, bounds: [0.75, 0.88]}
  - {path: "grinder.zone_amplitudes[0]", init: 5.0, bounds: [-60.0, 60.0]}
  - {path: "grinder.zone_amplitudes[1]", init: 5.0, bounds: [-60.0, 60.0]}
  - {path: "grinder.zone_widths[0]", init: 0.015, bounds: [0.004, 0.05]}
  - {path: "grinder.zone_widths[1]", init: 0.015, bounds: [0.004, 0.05]}
defocus_sign: {header: EXTNAME, map: {S4: 1, S25: -1}}
solver: levenberg_marquardt
max_steps: 25
schedule: [{rays: 256, bin: 2}]   # 128 x 128 px, 256^2 rays (a zone ~1 ray spacing at 128): one stage (2 loaded CPU cores: the
                                  # compile and the Jacobian columns dominate)
