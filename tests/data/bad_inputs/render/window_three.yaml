lens: ../good/singlet.yaml
wavelength_nm: 587.5618
focus:
  object_distance_mm: 2000.0
aperture:
  shape: circle
sensor:
  pixels: 16
rays: 8
entrance_window_mm:
- 0.0
- 1.0
- 2.0
