lens: ../good/singlet.yaml
wavelength_nm: green
focus:
  object_distance_mm: 2000.0
aperture:
  shape: circle
sensor:
  pixels: 16
rays: 8
