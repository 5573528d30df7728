lens: ../good/singlet.yaml
wavelength_nm: 587.5618
focus: paraxial
aperture:
  shape: circle
sensor:
  pixels: 16
rays: 8
