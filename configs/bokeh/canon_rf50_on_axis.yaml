# Canon RF 50 mm F1.2L (US 2019/0265441 ex. 2): a point light at infinity, on axis;
# the lens focused at 2 m, so the light is out of focus (the paper's Figures 8-11 layout).
name: canon_rf50_on_axis
lens: ../lenses/canon_rf50_f1.2L_US20190265441_ex2.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: polygon, blades: 6, rotation_deg: 90.0, blade_curvature: 0.0}  # a hexagonal iris
sensor: {pixels: 512}            # square, sized around the probed spot
rays: 512                        # 512^2 rays on the entrance plane
