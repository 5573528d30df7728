# Our own test lens: an equi-biconvex N-BK7 singlet (not a patent). Lensmaker:
# 1/f = (n-1) [1/R1 - 1/R2 + (n-1) t / (n R1 R2)] = 1 / 49.2130 mm; BFL 47.5362 mm.
name: singlet_biconvex_spherical
description: equi-biconvex spherical singlet, N-BK7 (nd 1.5168, vd 64.17), f = 49.21 mm, F/4.9
units: mm
surfaces:
  - id: stop
    radius: null
    thickness: 2.0
    material: null
    semi_diameter: 5.0
    stop: true
  - id: '1'
    radius: 50.0
    thickness: 5.0
    material: {nd: 1.5168, vd: 64.17, glass: N-BK7}
    semi_diameter: 10.0
  - id: '2'
    radius: -50.0
    thickness: 47.53622699676448
    material: null
    semi_diameter: 10.0
