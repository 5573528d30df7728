lens: ../good/singlet.yaml
wavelength_nm: 587.5618
focus:
  object_distance_mm: 2000.0
aperture:
  shape: circle
sensor:
  pixels: 16
  pitch_mm: 100.0
rays: 8
