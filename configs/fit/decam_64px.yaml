# Fit a 64 x 64 DECam stamp: a telescope defocused star (not a camera lens), for the pupil's
# central obstruction, the defocus and the seeing blur (plus exposure, background and shift).
# Data: data/decam_donut/ (MIT, see LICENSE and SOURCES.md there; A. Roodman et al., Proc. SPIE
# 9145 (2014)). Any 64 x 64 stamp runs with nothing else changed:
#   jaxbokeh fit configs/fit/decam_64px.yaml --target configs/fit/data/decam_donut/DECam_00284696.S25.0001.stamp.fits
# The defocus sign comes from the stamp's EXTNAME (the FITS header): S4 and S25 are taken as
# the two sides of focus (SOURCES.md), S4 behind (+), S25 in front (-). For this model the
# sign only mirrors the pupil (180 deg: the four vanes look the same), so it is a convention
# here, not something these stamps measure.
render: ../bokeh/decam_donut_64px.yaml
target: {file: data/decam_donut/DECam_00284696.S4.0007.stamp.fits, response: linear}
observation: {exposure: fit, background: fit, shift: fit, blur_px: fit}
free:
  - {path: aperture.obstruction, init: 0.45, bounds: [0.2, 0.7]}
  - {path: focus.defocus_mm, init: 1.6, bounds: [0.8, 3.0]}
  - {path: blur_px, init: 1.5, bounds: [0.2, 6.0]}       # seeing, Gaussian sigma in px
defocus_sign: {header: EXTNAME, map: {S4: 1, S25: -1}}
solver: levenberg_marquardt
max_steps: 40
schedule: [{rays: 128}]     # one stage: on 2 CPU cores the compile of a stage dominates
