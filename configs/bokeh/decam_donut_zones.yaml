# A telescope defocused star (not a camera lens): the Blanco 4 m / DECam "donut" of the stamp
# DECam_00236392.S4.0003 (256 x 256 px, i band; ../../shared/photos/decam_donut/SOURCES.md,
# A. Roodman et al., Proc. SPIE 9145 (2014)), as the scene needs it and no more:
# - an ideal f/2.9 focusing element (../lenses/decam_ideal_f2.9_hyperboloid.yaml, f = 100 mm,
#   a hyperboloidal singlet that focuses a star at infinity perfectly);
# - the pupil: an annulus (central obstruction ~0.47 of the diameter, as the stamp shows) crossed
#   by four spider vanes at about 45 deg, at the stop;
# - the sensor defocus (mm): DECam's 15 um pixels, so the donut's diameter is about
#   defocus / 2.9 (this stamp's ~190 px = 2.85 mm: defocus ~8.5 mm; the focus CCDs' ~1.5 mm
#   gives the ~40 px donuts of the 64 px stamps);
# - zonal rings: two explicit zones of the grinder (zone_radii, zone_amplitudes, zone_widths)
#   on the focusing surface (index 1, the hyperboloid; it is
#   a conic, not "aspheric", so it is named by index). Its radii are fractions of that
#   surface's 18 mm clear radius, i.e. u x 18 / 17.2414 of the pupil radius.
name: decam_donut_zones
lens: ../lenses/decam_ideal_f2.9_hyperboloid.yaml
wavelength_nm: 587.5618          # the singlet's design line (geometric rays: the band's centre
                                 # would only move the focus by the glass's dispersion)
focus: {object_distance_mm: .inf, defocus_mm: 8.5, method: paraxial}   # + : behind focus
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}          # a star on axis
aperture: {shape: annulus, obstruction: 0.47, vanes: 4, vane_width_mm: 0.7, rotation_deg: 45.0,
           softness_mm: 0.3}     # radius: the stop's 17.2414 mm (f/2.9); soft edge: gradients
sensor: {pixels: 256, pitch_mm: 0.015, centre_mm: [0.0, 0.0]}          # DECam's 15 um pixels
rays: 512                        # 512^2 rays: ~2.7 per px across the 190 px donut
grinder:
  surfaces: [1]
  resolution: 512
  seed: 0
  params: {rings: 1, ring_amplitude: 0.0,   # no seed-drawn rings: two zonal rings instead
           zone_radii: [0.662, 0.806],      # of the 18 mm clear radius = 0.69, 0.84 of the
           zone_amplitudes: [5.0, 5.0],     # pupil (the stamps' radial-profile dips); nm
           zone_widths: [0.015, 0.015],     # Gaussian sigma, of the clear radius
           noise_level: 0.0, dust_density: 0.0, jitter_amplitude: 0.0}
