"""Per-ray status codes of a trace (integers, stable: saved in files)."""

OK = 0  #: reached the image plane
MISSED = 1  #: no intersection with a surface (or on the wrong branch, or behind the ray)
VIGNETTED = 2  #: hit outside a surface's semi-diameter (the stop included)
TIR = 3  #: total internal reflection at a surface
NOT_BRACKETED = 4  #: the proxy surfaces did not bracket an aspheric hit
NOT_CONVERGED = 5  #: the fixed-iteration solve left a residual step above tolerance
AMBIGUOUS = 6  #: converged, but the hit may not be the ray's first crossing of the surface

NAMES = {
    OK: "ok",
    MISSED: "missed",
    VIGNETTED: "vignetted",
    TIR: "total internal reflection",
    NOT_BRACKETED: "not bracketed",
    NOT_CONVERGED: "not converged",
    AMBIGUOUS: "ambiguous (maybe not the first crossing)",
}
