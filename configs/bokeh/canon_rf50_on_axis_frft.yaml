# Canon RF 50 mm F1.2L (US 2019/0265441 ex. 2), on axis, hexagonal iris, focused at 2 m, with
# the Fresnel ringing of the aperture's edge: a fractional Fourier transform of the texture's
# amplitude whose order follows from the Fresnel number of the blur disc (alpha: auto).
name: canon_rf50_on_axis_frft
lens: ../lenses/canon_rf50_f1.2L_US20190265441_ex2.yaml
wavelength_nm: 587.5618
focus: {object_distance_mm: 2000.0, defocus_mm: 0.0, method: paraxial}
light: {field_deg: 0.0, distance_mm: .inf, azimuth_deg: 90.0}
aperture: {shape: polygon, blades: 6, rotation_deg: 90.0, blade_curvature: 0.0}  # a hexagonal iris
sensor: {pixels: 512}
rays: 512
frft: {alpha: auto, pad: 2}
