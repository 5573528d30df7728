# Our own design (not from any patent or product): 4-element plastic phone-style lens,
# EFL 4.00 mm, F/1.90, stop at the front surface, nd 1.544 (COC/COP-like) and 1.640
# (polycarbonate-like). Rear element: a 'seagull' field flattener with conics -50 / -6 and
# even terms up to r^16 that put inflection points near the rim. Front surfaces spherical;
# image_distance at the best axial RMS focus (RMS 12.8 um on axis, float64).
# Written for the root-finding stress set (configs/stress/stress_set.yaml).
name: phone4_f1.9
units: mm
surfaces:
- radius: 1.8188535538693271
  thickness: 0.7389092562594141
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 1.05
  conic: 0.0
  aspheric: {}
  stop: true
- radius: -22.735669423366588
  thickness: 0.06820700827009976
  material: null
  semi_diameter: 1.2504618182851623
  conic: 0.0
  aspheric: {}
  stop: false
- radius: 9.094267769346635
  thickness: 0.31829937192713226
  material:
    nd: 1.64
    vd: 23.5
  semi_diameter: 1.273197487708529
  conic: 0.0
  aspheric: {}
  stop: false
- radius: 2.5009236365703247
  thickness: 0.5115525620257482
  material: null
  semi_diameter: 1.3641401654019951
  conic: 0.0
  aspheric: {}
  stop: false
- radius: -3.6377071077386542
  thickness: 0.7957484298178304
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 1.6483360331940775
  conic: 0.0
  aspheric: {}
  stop: false
- radius: -1.2504618182851623
  thickness: 0.11367834711683295
  material: null
  semi_diameter: 1.9893710745445763
  conic: -4.0
  aspheric: {}
  stop: false
- radius: 3.410350413504988
  thickness: 0.5115525620257482
  material:
    nd: 1.544
    vd: 56.0
  semi_diameter: 2.6146019836871575
  conic: -50.0
  aspheric:
    4: -0.1
    6: 0.02
    8: -0.0015
    10: 0.0001
    12: 1.0e-05
    14: -1.5e-06
    16: 5.0e-08
  stop: false
- radius: 1.193622644726746
  thickness: 1.0231051240514963
  material: null
  semi_diameter: 2.9556370250376562
  conic: -6.0
  aspheric:
    4: -0.07
    6: 0.022
    8: -0.0045
    10: 0.00055
    12: -3.5e-05
    14: 8.0e-07
    16: 5.0e-09
  stop: false
image_distance: 1.67740
