# Our own design (not from any patent or product): 5-element plastic phone-style lens,
# EFL 4.30 mm, F/1.81, stop at the front surface, nd 1.544 and 1.640. Conic -50 on surfaces 6
# and 9, -4.5 / -6 on the rear surfaces of L4 and L5; L5 has even terms up to r^16 with
# inflections near the rim. Other surfaces spherical; image_distance at the best axial RMS
# focus (RMS 15.9 um on axis, float64). Stress set only.
name: phone5_f1.8
units: mm
surfaces:
- radius: 2.0046353028930683
  thickness: 0.7102136501678299
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 1.19
  conic: 0.0
  aspheric: {}
  stop: true
- radius: 9.16404709893974
  thickness: 0.05727529436837338
  material: null
  semi_diameter: 1.374607064840961
  conic: 0.0
  aspheric: {}
  stop: false
- radius: 5.498428259363844
  thickness: 0.2863764718418669
  material:
    nd: 1.64
    vd: 23.5
  semi_diameter: 1.3516969470936115
  conic: 0.0
  aspheric: {}
  stop: false
- radius: 2.405562363471682
  thickness: 0.4009270605786136
  material: null
  semi_diameter: 1.374607064840961
  conic: 0.0
  aspheric: {}
  stop: false
- radius: 10.309552986307207
  thickness: 0.458202354946987
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 1.5464329479460812
  conic: 0.0
  aspheric: {}
  stop: false
- radius: -13.74607064840961
  thickness: 0.4009270605786136
  material: null
  semi_diameter: 1.7755341254195747
  conic: -50.0
  aspheric: {}
  stop: false
- radius: -2.9783153071554156
  thickness: 0.7102136501678299
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 1.9473600085246947
  conic: 0.0
  aspheric: {}
  stop: false
- radius: -1.202781181735841
  thickness: 0.11455058873674676
  material: null
  semi_diameter: 2.291011774734935
  conic: -4.5
  aspheric: {}
  stop: false
- radius: 2.9783153071554156
  thickness: 0.4811124726943363
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 2.9783153071554156
  conic: -50.0
  aspheric:
    4: -0.09
    6: 0.018
    8: -0.0012
    10: 8.0e-05
    12: 6.0e-06
    14: -8.0e-07
    16: 2.5e-08
  stop: false
- radius: 1.1455058873674675
  thickness: 0.916404709893974
  material: null
  semi_diameter: 3.3219670733656557
  conic: -6.0
  aspheric:
    4: -0.06
    6: 0.018
    8: -0.0035
    10: 0.0004
    12: -2.5e-05
    14: 6.0e-07
    16: 2.0e-09
  stop: false
image_distance: 2.40592
