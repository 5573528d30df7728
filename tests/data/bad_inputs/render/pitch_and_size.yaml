lens: ../good/singlet.yaml
wavelength_nm: 587.5618
focus:
  object_distance_mm: 2000.0
aperture:
  shape: circle
sensor:
  pixels: 16
  size_mm: 1.0
  pitch_mm: 0.01
rays: 8
