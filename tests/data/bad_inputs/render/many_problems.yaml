lens: ../good/singlet.yaml
wavelength_nm: 587.5618
focus:
  object_distance_mm: 2000.0
  method: magic
aperture:
  shape: circle
sensor:
  pixels: 0
rays: 2
colour: red
grinder:
  params:
    rings: 0
