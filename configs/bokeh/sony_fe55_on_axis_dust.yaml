# With onion rings from the virtual grinder on every asphere (as in sony_fe55_on_axis_grinder)
# and the dust image dust/specks.png (specks and a fibre, drawn by experiments/make_dust_image.py)
# over each ground surface's clear aperture, in place of the default procedural dust.
# Sony FE 55 mm F1.8 ZA (US 2015/0092100 ex. 1): a point light at infinity, on axis;
# the lens focused at 2 m, so the light is out of focus (the paper's Figures 8-11 layout).
name: sony_fe55_on_axis_dust
lens: ../lenses/sony_fe55_f1.8_za_US20150092100_ex1.yaml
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
  params: {rings: 80, ring_amplitude: 2.0, ring_width: 0.8, noise_level: 0.1,
           dust_density: 0.0,              # no procedural dust, the image instead
           dust_image: dust/specks.png}    # relative to this file; 1 = clear
