# Pentax D FA* 50 mm F1.4 (US 2019/0250367 ex. 1): a point light at infinity, 20 deg off axis (cat's-eye vignetting by the clear apertures);
# the lens focused at 2 m, so the light is out of focus (the paper's Figures 8-11 layout).
name: pentax_dfa50_oblique
lens: ../lenses/pentax_dfa50_f1.4_US20190250367_ex1.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 20.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: circle}  # the patent's stop at full aperture
sensor: {pixels: 512}            # square, sized around the probed spot
rays: 512                        # 512^2 rays on the entrance plane
