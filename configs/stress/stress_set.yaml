# Stress set for the aspheric root finders (experiments/solver_stress.py and
# stress_defaults.py, tests/test_solver_stress.py; read by jaxbokeh.study: stress_surfaces,
# stress_set). Lengths in mm, angles in degrees. Which methods run: configs/experiments/.
#
# Surfaces are taken from the two phone lenses here (lens: file stem, surface: 0-based
# index) or written inline (c in 1/mm, k, aspheric {power: coefficient}, semi_diameter).
# Each family makes rays in the surface's local frame; the robust float64 reference
# (jaxbokeh.solvers.reference.first_hit) decides the true first hit of every ray.
lenses: [phone4_f1.9, phone5_f1.8]   # file stems in configs/stress
seed: 20240611

surfaces:
  phone4_s4_rear_l2: {lens: phone4_f1.9, surface: 3}
  phone4_s7_l4_front: {lens: phone4_f1.9, surface: 6}
  phone4_s8_l4_rear: {lens: phone4_f1.9, surface: 7}
  phone5_s8_l4_rear: {lens: phone5_f1.8, surface: 7}
  phone5_s9_l5_front: {lens: phone5_f1.8, surface: 8}
  phone5_s10_l5_rear: {lens: phone5_f1.8, surface: 9}
  oblate_domain_edge:           # k > -1: domain r < 1 / (|c| sqrt(1+k)) = 1.0206 mm
    c: 0.4
    k: 5.0
    aspheric: {4: 0.002}
    semi_diameter: 1.0195       # 0.999 of the domain radius
  prolate_domain_edge:          # ellipse: domain r < 1 / (|c| sqrt(1+k)) = 1.9764 mm
    c: 0.8
    k: -0.6
    aspheric: {4: -0.001}
    semi_diameter: 1.9744       # 0.999 of the domain radius
  wavy:                         # W-shaped profile: two inflections inside the aperture
    c: 0.05
    k: 0.0
    aspheric: {4: -0.05, 6: 0.009}
    semi_diameter: 2.4

families:
  grazing:            # incidence 80-89.5 deg on the asphere, in and across the meridian
    surfaces: [phone4_s7_l4_front, phone4_s8_l4_rear, phone5_s9_l5_front, phone5_s10_l5_rear, wavy]
    target_r: [0.2, 1.0]        # aim points, fraction of the semi-diameter
    incidence_deg: [80.0, 89.5]
    rays: 256
  rim:                # aimed at and just beyond the rim, at field angles up to 40 deg
    surfaces: [phone4_s8_l4_rear, phone5_s10_l5_rear, phone4_s4_rear_l2]
    target_r: [0.98, 1.0, 1.005, 1.01, 1.019, 1.021, 1.03, 1.06]
    angle_deg: [0.0, 40.0]
    rays: 256
  large_field:        # 30-50 deg to the axis over the whole aperture, steep r^16 surfaces
    surfaces: [phone4_s7_l4_front, phone4_s8_l4_rear, phone5_s8_l4_rear, phone5_s9_l5_front, phone5_s10_l5_rear]
    target_r: [0.0, 1.0]
    angle_deg: [30.0, 50.0]
    rays: 256
  domain_edge:        # aimed at 0.95-1.003 of the conic's domain radius
    surfaces: [oblate_domain_edge, prolate_domain_edge]
    target_r: [0.95, 1.003]     # fraction of the domain radius
    angle_deg: [0.0, 35.0]
    rays: 256
  miss:               # pass outside the extended aperture or run away from the surface
    surfaces: [phone4_s8_l4_rear, phone5_s9_l5_front, oblate_domain_edge]
    target_r: [1.1, 2.0]
    angle_deg: [0.0, 60.0]
    rays: 128
  double_crossing:    # meridional rays skimming the wavy surface: 3 roots in the bracket
    surfaces: [wavy, phone4_s8_l4_rear, phone5_s10_l5_rear]
    slope_deg: [-25.0, 25.0]    # ray angle to the x-y plane... kept only with >= 3 roots
    rays: 128
    candidates: 20000
  vertex_roundoff:    # tiny r, tiny incidence, and origins far away along the ray
    surfaces: [phone4_s7_l4_front, phone5_s9_l5_front, wavy]
    target_r_mm: [1.0e-7, 1.0e-3]
    angle_rad: [1.0e-7, 1.0e-3]
    offsets_mm: [1.0, 100.0, 1000.0]   # distance of the origin before the hit, along the ray
    rays: 192

whole_lens:           # jaxbokeh.trace of the phone lenses, collimated grids
  grid: 24
  fields_deg: [0.0, 30.0, 38.0, 45.0]
  fill: 1.3                     # x the paraxial entrance pupil: part beyond the stop rim

wrong_root_mm: 1.0e-3            # status OK this far (mm) from the reference first hit: wrong root
diverged_mm: 1000.0               # |t| beyond this, or far outside the bracket: diverged
