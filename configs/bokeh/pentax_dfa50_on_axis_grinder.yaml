# With onion rings from the virtual grinder on every asphere (the jaxbokeh.grinder defaults,
# a clean molded asphere, 80 rings of 2 nm, 0.8 of their spacing wide, jitter, 0.1 nm noise,
# sparse dust at 0.003 per mm^2 and no fungus).
# Pentax D FA* 50 mm F1.4 (US 2019/0250367 ex. 1): a point light at infinity, on axis;
# the lens focused at 2 m, so the light is out of focus (the paper's Figures 8-11 layout).
name: pentax_dfa50_on_axis_grinder
lens: ../lenses/pentax_dfa50_f1.4_US20190250367_ex1.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: circle}  # the patent's stop at full aperture
sensor: {pixels: 512}            # square, sized around the probed spot
rays: 1024                       # 1024^2 rays: several per ring period on the entrance plane
grinder:
  surfaces: aspheric
  resolution: 1024
  seed: 0
  params: {rings: 80, ring_amplitude: 2.0, ring_width: 0.8, noise_level: 0.1}
