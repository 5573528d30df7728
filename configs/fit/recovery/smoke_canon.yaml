# Smoke-run scene of experiments/fit_recovery.py (seconds): the Canon RF 50 recovery scene
# at 24 px, 12^2 rays and 32^2 normal maps.
name: canon_rf50_hex_smoke
lens: ../../lenses/canon_rf50_f1.2L_US20190265441_ex2.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: polygon, blades: 6, rotation_deg: 90.0, blade_curvature: 0.0}
sensor: {pixels: 24}
rays: 12
frft: {alpha: 0.08, pad: 2}
grinder:
  surfaces: aspheric
  resolution: 32
  seed: 0
  params: {rings: 6, ring_amplitude: 2.0, ring_width: 0.8, noise_level: 0.1}
