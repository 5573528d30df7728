# The small variant of canon_rf50_hex.yaml (what this 2-core machine could fit within a session):
# 64 px, 64^2 rays, 128^2 normal maps and 10 rings (about 3 px per ring period).
name: canon_rf50_hex_recovery_small
lens: ../../lenses/canon_rf50_f1.2L_US20190265441_ex2.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: polygon, blades: 6, rotation_deg: 90.0, blade_curvature: 0.0}
sensor: {pixels: 64}
rays: 64
frft: {alpha: 0.08, pad: 2}
grinder:
  surfaces: aspheric
  resolution: 128
  seed: 0
  params: {rings: 10, ring_amplitude: 12.0, ring_width: 0.5, noise_level: 0.1}
