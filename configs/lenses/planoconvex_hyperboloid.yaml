# Our own test lens: plano-convex N-BK7 singlet whose exit surface is a hyperboloid with
# k = -n^2 (eccentricity n). A collimated axial beam entering the flat side is focused
# without spherical aberration at |R| / (n - 1) = 50 mm behind the exit vertex
# (Descartes' aplanatic refracting surface; e.g. Hecht, Optics, 5th ed., Sec. 5.2.1).
name: planoconvex_hyperboloid
description: plano-convex singlet, flat entrance (stop), hyperboloidal exit k = -nd^2, f = 50 mm
units: mm
surfaces:
  - id: '1'
    radius: null
    thickness: 6.0
    material: {nd: 1.5168, vd: 64.17, glass: N-BK7}
    semi_diameter: 12.0
    stop: true
  - id: '2'
    radius: -25.84
    conic: -2.30068224
    thickness: 50.0
    material: null
    semi_diameter: 12.0
