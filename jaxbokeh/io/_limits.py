"""Limits the readers and the command line share (sizes, wavelength range), and the
checks on them: importable without JAX or NumPy (`jaxbokeh --help`)."""

from __future__ import annotations

from jaxbokeh.io._errors import show_value

__all__ = [
    "MAX_ABS_MM",
    "MAX_RAYS",
    "RAYS_MAX",
    "RAYS_MIN",
    "SOLVER_ITERATIONS_MAX",
    "WAVELENGTH_RANGE_NM",
    "index_problem",
    "wavelength_problem",
]

MAX_RAYS = 4096**2  # rows of a rays file (as `trace --grid 4096`)
MAX_ABS_MM = 1e6  # |value| in a rays file: float32 products (1e12) stay finite
WAVELENGTH_RANGE_NM = (300.0, 2500.0)  # where the glass formulas and the nd/vd model hold
RAYS_MIN, RAYS_MAX = 8, 4096  # render entrance grid side: RAYS_MAX^2 = 16.8 M rays
SOLVER_ITERATIONS_MAX = 64  # as in lens files


def wavelength_problem(wavelength_nm, lens=None) -> str | None:
    """Why `wavelength_nm` cannot be traced (not finite, outside `WAVELENGTH_RANGE_NM`, or
    giving `lens` (a `LensSystem`) a non-finite index or one below 1), or None."""
    lo, hi = WAVELENGTH_RANGE_NM
    w = float(wavelength_nm)
    if not lo <= w <= hi:
        return f"expected a wavelength in {lo:g}..{hi:g} nm, got {show_value(w)}"
    why = None if lens is None else index_problem(w, lens.indices(w))
    return None if why is None else f"{why} (outside its glass formula's range)"


def index_problem(wavelength_nm, indices) -> str | None:
    """Why `indices` (the index after each surface at `wavelength_nm`) cannot be traced: the
    first that is not finite or below 1; or None."""
    import numpy as np

    n = np.asarray(indices, np.float64)
    bad = np.nonzero(~np.isfinite(n) | (n < 1))[0]
    if not bad.size:
        return None
    i = int(bad[0])
    return f"{float(wavelength_nm):g} nm gives index {float(n[i])!r} after surfaces[{i}]"
