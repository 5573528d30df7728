# A telescope defocused star (not a camera lens) at the resolution of the 64 x 64 DECam stamps
# (../../shared/photos/decam_donut/SOURCES.md; A. Roodman et al., Proc. SPIE 9145 (2014)):
# donuts about 40 px across, seeing-dominated, rings barely resolved, so no ring model.
# The ideal f/2.9 focusing element (../lenses/decam_ideal_f2.9_hyperboloid.yaml, f = 100 mm),
# the annular pupil with four spider vanes, DECam's 15 um pixels; defocus ~1.6 mm (the focus
# CCDs sit about 1.5 mm from focus): a geometric donut ~1.6 / 2.9 mm = 37 px across.
name: decam_donut_64px
lens: ../lenses/decam_ideal_f2.9_hyperboloid.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: .inf, defocus_mm: 1.6, method: paraxial}   # + : behind focus
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: annulus, obstruction: 0.45, vanes: 4, vane_width_mm: 0.7, rotation_deg: 45.0,
           softness_mm: 0.6}     # ~2 ray spacings: a smooth image in obstruction and radius
sensor: {pixels: 64, pitch_mm: 0.015, centre_mm: [0.0, 0.0]}
rays: 128
