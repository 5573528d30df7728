# Sony FE 55 mm F1.8 ZA (US 2015/0092100 ex. 1): a point light at infinity, 18 deg off axis (cat's-eye vignetting by the clear apertures);
# the lens focused at 2 m, so the light is out of focus (the paper's Figures 8-11 layout).
name: sony_fe55_oblique
lens: ../lenses/sony_fe55_f1.8_za_US20150092100_ex1.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 18.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: circle}  # the patent's stop at full aperture
sensor: {pixels: 512}            # square, sized around the probed spot
rays: 512                        # 512^2 rays on the entrance plane
