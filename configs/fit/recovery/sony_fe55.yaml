# Fit-recovery truth scene (experiments/fit_recovery.py): the Sony FE 55 mm F1.8 ZA
# (US 2015/0092100 ex. 1) at full aperture (a circular stop), a point light at
# infinity on axis, the lens focused at 2 m, 24 worn onion rings (12 nm, 0.5 of their
# spacing wide) from the virtual grinder on every asphere (resolvable at this size: several
# rays and pixels per ring) and Fresnel ringing of a fixed FrFT order. Small for fitting:
# 128 px, 256^2 rays (the experiment's `rays` overrides it), 256^2 normal maps.
name: sony_fe55_recovery
lens: ../../lenses/sony_fe55_f1.8_za_US20150092100_ex1.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: circle}
sensor: {pixels: 128}
rays: 256
frft: {alpha: 0.08, pad: 2}
grinder:
  surfaces: aspheric
  resolution: 256
  seed: 0
  params: {rings: 24, ring_amplitude: 12.0, ring_width: 0.5, noise_level: 0.1}
