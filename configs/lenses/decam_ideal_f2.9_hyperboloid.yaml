# An ideal focusing element for the Blanco 4 m / DECam "donut" stamps (a telescope, not a camera
# lens): the scene needs only the focal ratio, so the five-element corrector and the paraboloidal
# primary are replaced by one plano-convex N-BK7 singlet whose exit surface is a hyperboloid with
# k = -n_d^2 (eccentricity n): a collimated axial beam entering the flat side is focused without
# spherical aberration, at |R| / (n_d - 1) = 100 mm behind the exit vertex (Descartes' aplanatic
# refracting surface; e.g. Hecht, Optics, 5th ed., Sec. 5.2.1), at the d line (587.5618 nm).
#   focal length f = 100 mm (chosen: a convenient scale; only f/D sets a defocused star's image);
#   R = -(n_d - 1) f = -51.68 mm, k = -1.5168^2 = -2.30068224.
# The f/2.9 pupil (D = f / 2.9 = 34.483 mm, radius 17.2414 mm) is the stop (the flat entrance;
# a render config's aperture replaces its circle: configs/bokeh/decam_donut.yaml, an annulus
# with four vanes); the exit surface's 18 mm semi-diameter leaves room for the aperture's soft
# edge, so a grinder radius u on it (a fraction of 18 mm) is u x 18 / 17.2414 of the pupil. With DECam's 15 um pixels (0.263"/px), a sensor defocus dz (mm) gives
# a donut of diameter about dz / 2.9 (the focus CCDs sit about 1.5 mm from focus: ~34 px).
# Facts (public DECam/Blanco numbers, ../../shared/photos/decam_donut/SOURCES.md): primary 4.0 m,
# prime focus with a five-element corrector, focal ratio about f/2.9, pixel 15 um, focus CCDs
# displaced about 1.5 mm from focus, central obstruction about 0.4-0.5 of the pupil diameter.
# Reference: A. Roodman et al., "Wavefront sensing and the active optics system of the Dark
# Energy Camera", Proc. SPIE 9145 (2014).
name: decam_ideal_f2.9_hyperboloid
description: ideal f/2.9 focusing singlet for DECam donuts (flat stop, hyperboloidal exit k = -nd^2, f = 100 mm)
units: mm
surfaces:
  - id: '1'
    radius: null
    thickness: 8.0
    material: {nd: 1.5168, vd: 64.17, glass: N-BK7}
    semi_diameter: 17.2414     # the f/2.9 pupil: f / (2 x 2.9)
    stop: true
  - id: '2'
    radius: -51.68
    conic: -2.30068224
    thickness: 100.0
    material: null
    semi_diameter: 18.0
