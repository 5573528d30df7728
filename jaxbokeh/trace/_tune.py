"""No more modelling than the scene needs: per-asphere iteration counts from a tolerance.

Given an image-side tolerance (by default a thousandth of the sensor's pixel pitch),
`tune_lens` works out for every aspheric surface i

1. its **sensitivity** S_i = max |d(x, y)_image / d delta| over sample rays, where delta
   moves surface i alone along the axis (a JVP through the trace), and from it the
   surface's own tolerance on the axial position of a hit, tol_i = tol_image / S_i;
2. its **polynomial departure** from the base conic over the clear aperture,
   max |sum_p A_p r^p|: below tol_i the surface is traced as its conic in closed form;
3. otherwise the smallest false-position count k <= 8 whose hits on the rays that reach
   the surface (from one trace of full-pupil beams every 2 deg of field) lie
   within tol_i of the float64 root (NumPy Newton polish to ~1e-15 mm) — or, where the
   dtype cannot get there (float32: about 1e-6 mm), the count that reaches its floor.

Measured, not certified: rays outside the sample are still checked per ray by the
tracer's convergence test (final Newton step <= `tolerance`, status 5 otherwise).
Host-side (NumPy plus a few jitted kernels): call outside `jit`, once per lens/scene.
"""

from __future__ import annotations

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from jaxbokeh.lens._paraxial import paraxial
from jaxbokeh.lens._system import LensSystem
from jaxbokeh.solvers._false_position import FalsePosition
from jaxbokeh.surfaces._coefficients import powers_from_arrays
from jaxbokeh.surfaces._numpy_sag import sag_slope_numpy
from jaxbokeh.trace._intersect import asphere_hit
from jaxbokeh.trace._rays import Rays
from jaxbokeh.trace._trace import MAX_TUNED_ITERATIONS, trace

__all__ = ["SurfaceChoice", "TuneReport", "apply_tuning", "tune_lens"]


@dataclasses.dataclass(frozen=True)
class SurfaceChoice:
    """What `tune_lens` chose for one aspheric surface (lengths in mm)."""

    surface: int
    sensitivity: float  # max |d image (x, y) / d axial shift of the surface|
    tolerance: float  # allowed axial hit error at this surface
    departure: float  # max |polynomial| over the clear aperture
    as_conic: bool  # traced as its base conic (departure < tolerance)
    iterations: int  # false-position evaluations (0 when as_conic)
    max_error: float  # measured max |z_hit - z_root| with that count
    floor_limited: bool  # the dtype cannot reach `tolerance`; `max_error` is its floor
    rays: int  # rays that reached the surface in the sample
    errors: tuple[float, ...] = ()  # measured max error with 1, 2, ... 8 iterations
    converged: tuple[bool, ...] = ()  # every sample ray passes the convergence test, per count


@dataclasses.dataclass(frozen=True)
class TuneReport:
    """`tune_lens`'s choices: the image tolerance and one `SurfaceChoice` per asphere."""

    image_tolerance: float
    dtype: str
    surfaces: tuple[SurfaceChoice, ...]

    def as_dict(self) -> dict:
        return {
            "image_tolerance_mm": self.image_tolerance,
            "dtype": self.dtype,
            "surfaces": [dataclasses.asdict(s) for s in self.surfaces],
        }

    @classmethod
    def from_dict(cls, data: dict) -> TuneReport:
        """The report of `as_dict` (e.g. read back from JSON); a malformed mapping raises
        KeyError, TypeError or ValueError."""
        fields = [f.name for f in dataclasses.fields(SurfaceChoice)]
        surfaces = []
        for c in data["surfaces"]:
            if set(c) != set(fields):
                raise ValueError(f"surface choice keys {sorted(c)}, expected {sorted(fields)}")
            kw = {f: c[f] for f in fields}
            kw["errors"] = tuple(float(e) for e in kw["errors"])
            kw["converged"] = tuple(bool(e) for e in kw["converged"])
            for f in ("surface", "iterations", "rays"):
                if not isinstance(kw[f], int) or isinstance(kw[f], bool):
                    raise TypeError(f"{f}: expected an integer, got {kw[f]!r}")
            for f in ("sensitivity", "tolerance", "departure", "max_error"):
                kw[f] = float(kw[f])
            for f in ("as_conic", "floor_limited"):
                if not isinstance(kw[f], bool):
                    raise TypeError(f"{f}: expected a bool, got {kw[f]!r}")
            surfaces.append(SurfaceChoice(**kw))
        if not isinstance(data["dtype"], str):
            raise TypeError(f"dtype: expected a string, got {data['dtype']!r}")
        return cls(float(data["image_tolerance_mm"]), data["dtype"], tuple(surfaces))


def _converged_tolerance(c: SurfaceChoice) -> float:
    """The convergence test of a tuned surface: its tolerance, or just above the dtype's
    floor (the smallest measured error) where that lies higher."""
    return max(c.tolerance, min(c.errors) * (1 + 1e-6))


def apply_tuning(lens: LensSystem, report: TuneReport) -> LensSystem:
    """`lens` with the choices of `report` (as `tune_lens` returns them, e.g. read back from
    a cache): per-surface iteration counts and convergence tolerances, aspheres within
    tolerance of their conic traced as the conic. The report must be for this lens's dtype
    and name each of its aspheres once (else ValueError)."""
    dtype = lens.dtype
    asph = np.asarray(lens.aspheric)
    if report.dtype != jnp.dtype(dtype).name:
        raise ValueError(f"tuned for {report.dtype}, the lens is {jnp.dtype(dtype).name}")
    named = sorted(c.surface for c in report.surfaces)
    if named != [int(i) for i in np.nonzero(asph)[0]]:
        raise ValueError(f"tuned surfaces {named}, the lens's aspheres {np.nonzero(asph)[0]}")
    iterations = np.zeros(lens.num_surfaces, np.int32)
    tolerances = np.zeros(lens.num_surfaces)
    as_conic = np.zeros(lens.num_surfaces, bool)
    for c in report.surfaces:
        if c.as_conic:
            as_conic[c.surface] = True
        elif not 1 <= c.iterations <= MAX_TUNED_ITERATIONS or not c.errors:
            raise ValueError(f"surfaces[{c.surface}]: {c.iterations} iterations")
        else:
            iterations[c.surface] = c.iterations
            tolerances[c.surface] = _converged_tolerance(c)
    tuned = eqx.tree_at(
        lambda l: (l.iterations, l.aspheric, l.tolerance),
        lens,
        (jnp.asarray(iterations, jnp.int32), jnp.asarray(asph & ~as_conic),
         jnp.asarray(tolerances, dtype)),
    )  # fmt: skip
    counts = tuple(sorted({int(k) for k in iterations if k > 0})) or (1,)
    # static fields: a new Module
    return dataclasses.replace(tuned, tuned=True, tuned_counts=counts)


def _sample_rays(lens: LensSystem, fields, grid: int, wavelength_nm: float, aim_dtype) -> Rays:
    px = paraxial(lens if aim_dtype is None else lens.astype(aim_dtype), wavelength_nm)
    epd, z_ep = float(px.epd), float(px.entrance_pupil_z)
    h = np.linspace(-0.55 * epd, 0.55 * epd, grid)
    x, y = np.meshgrid(h, h)
    inside = x * x + y * y <= (0.55 * epd) ** 2
    x, y = x[inside], y[inside]
    o, d = [], []
    z0 = -1.0
    for f in fields:
        u = math.radians(f)
        dir_ = np.array([0.0, math.sin(u), math.cos(u)])
        # aim every beam at the paraxial entrance pupil, start just before the lens
        pts = np.stack([x, y + (z0 - z_ep) * math.tan(u), np.full_like(x, z0)], -1)
        o.append(pts)
        d.append(np.broadcast_to(dir_, pts.shape))
    dtype = lens.dtype
    return Rays(np.concatenate(o), np.concatenate(d), wavelength_nm, dtype=dtype)


def _polish(o, d, t, c, k, powers, steps=8):
    """Float64 Newton on f(t) = z(t) - sag(r(t)) from the solver's hit t (a step that is
    not finite, beyond the conic's domain, is not taken)."""
    o, d, t = (np.asarray(a, np.float64) for a in (o, d, t))
    for _ in range(steps):
        p = o + t[:, None] * d
        z, g = sag_slope_numpy(c, k, powers, np.hypot(p[:, 0], p[:, 1]))
        f = p[:, 2] - z
        df = d[:, 2] - g * (p[:, 0] * d[:, 0] + p[:, 1] * d[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            step = f / df
        t = t - np.where(np.isfinite(step), step, 0)
    return t


def _sensitivities(lens: LensSystem, run, base, surfaces, valid) -> dict[int, float]:
    """max |d (x, y)_image / d delta| for an axial shift delta of each surface alone, by
    central differences through the same compiled trace (delta = 1e-3 mm; rays that
    change status are left out)."""
    h = 1e-3
    out = {}
    for i in surfaces:
        tangent = np.zeros(lens.num_surfaces)
        tangent[i] = -1.0  # surfaces after i (and the image plane) move by -delta ...
        if i > 0:
            tangent[i - 1] = 1.0  # ... so surface i moves by +delta relative to the rest
        step = jnp.asarray(h * tangent, lens.dtype)
        up = run(eqx.tree_at(lambda l: l.thickness, lens, lens.thickness + step))
        dn = run(eqx.tree_at(lambda l: l.thickness, lens, lens.thickness - step))
        ok = valid & np.asarray(up.valid) & np.asarray(dn.valid)
        dxy = np.asarray(up.positions, np.float64) - np.asarray(dn.positions, np.float64)
        dxy = dxy[ok, :2] / (2 * h)
        out[int(i)] = float(np.max(np.hypot(dxy[:, 0], dxy[:, 1]))) if dxy.size else 0.0
    return out


def tune_lens(
    lens: LensSystem,
    *,
    pixel_pitch_mm: float = 0.004,
    fraction: float = 1e-3,
    image_tolerance: float | None = None,
    field_deg: float | None = None,
    grid: int = 11,
    wavelength_nm: float = 587.5618,
    aim_dtype=None,
) -> tuple[LensSystem, TuneReport]:
    """Choose each asphere's iteration count (or conic stand-in) for an image tolerance.

    Args:
        lens: the lens, in the dtype it will be traced in (counts differ per dtype).
        pixel_pitch_mm, fraction: image tolerance = fraction x pixel pitch (default a
            thousandth of a 4 um pixel: 4e-6 mm), unless `image_tolerance` is given.
        field_deg: largest field angle of the sample: beams every 2 deg from 0 to it
            (default 60; beams that do not reach the image drop out).
        grid: each beam has about pi/4 grid^2 rays over 1.1 x the entrance pupil.
        aim_dtype: dtype of the paraxial data that aims the beams at the entrance pupil
            (default the lens's; e.g. jnp.float64 for a float32 lens in an x64 session).

    Returns:
        The tuned lens (`tuned`, per-surface `iterations`, aspheres within tolerance of
        their conic switched to the closed form) and a `TuneReport`.
    """
    tol_img = image_tolerance if image_tolerance is not None else pixel_pitch_mm * fraction
    if not tol_img > 0:
        raise ValueError(f"image tolerance must be > 0 mm, got {tol_img!r}")
    asph = np.nonzero(np.asarray(lens.aspheric))[0]
    # one ray set, one compiled trace: beams every 2 deg from 0 to `field_deg` (default 60),
    # of which the beams that reach the image are the sample
    top = 60.0 if field_deg is None else float(field_deg)
    fields = tuple(float(f) for f in np.linspace(0.0, top, int(top // 2) + 1))
    rays = _sample_rays(lens, fields, grid, wavelength_nm, aim_dtype)
    solver = FalsePosition(MAX_TUNED_ITERATIONS)
    run = lambda l: trace(l, rays, solver, record_path=True)  # noqa: E731
    base = run(lens)
    valid = np.asarray(base.valid)
    path = np.asarray(base.path, np.float64)  # (surfaces, rays, 3), global frame
    vert = np.asarray(lens.vertices, np.float64)
    origins = np.asarray(rays.origins, np.float64)
    c_all, k_all = np.asarray(lens.curvature, np.float64), np.asarray(lens.conic, np.float64)
    even_all, odd_all = np.asarray(lens.even, np.float64), np.asarray(lens.odd, np.float64)
    sd_all = np.asarray(lens.semi_diameter, np.float64)
    dtype = lens.dtype
    counts = range(1, MAX_TUNED_ITERATIONS + 1)
    # every count in one pass (the k-th iterate of false position is FalsePosition(k)'s
    # answer; the tracer's Newton step broadcasts over the stacked counts); the tuned
    # trace's convergence test is the surface's own tolerance
    all_counts = jax.jit(
        lambda o, d, surf, tol: asphere_hit(o, d, surf, solver, tol, iterates=True)
    )
    sens_all = _sensitivities(lens, run, base, asph, valid)
    choices = []
    for i in asph:
        c, k = c_all[i], k_all[i]
        powers = powers_from_arrays(even_all[i], odd_all[i])
        r = np.linspace(0.0, sd_all[i], 2049)
        departure = float(np.max(np.abs(sag_slope_numpy(0.0, 0.0, powers, r)[0])))
        sens = sens_all[int(i)]
        tol_i = tol_img / sens if sens > 0 else 1e-3
        tol_i = min(tol_i, 1e-3)
        start = origins if i == 0 else path[i - 1]
        start = start[valid] - np.array([0.0, 0.0, vert[i]])
        end = path[i][valid] - np.array([0.0, 0.0, vert[i]])
        d = end - start
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        if departure < tol_i or not len(d):
            choices.append(SurfaceChoice(int(i), sens, tol_i, departure, True, 0, departure,
                                         False, len(d)))  # fmt: skip
            continue
        o_j, d_j = (tuple(jnp.asarray(a[:, m], dtype) for m in range(3)) for a in (start, d))
        t_all, _, code_all = all_counts(o_j, d_j, lens.surface(i), jnp.asarray(tol_i, dtype))
        ts = {kk: np.asarray(t_all[kk - 1], np.float64) for kk in counts}
        all_ok = {kk: bool(np.all(np.asarray(code_all[kk - 1]) == 0)) for kk in counts}
        o64 = np.stack([np.asarray(a, np.float64) for a in o_j], -1)
        d64 = np.stack([np.asarray(a, np.float64) for a in d_j], -1)
        t_ref = _polish(o64, d64, ts[MAX_TUNED_ITERATIONS], c, k, powers)
        z_ref = o64[:, 2] + t_ref * d64[:, 2]
        errors = {kk: float(np.max(np.abs(o64[:, 2] + t * d64[:, 2] - z_ref)))
                  for kk, t in ts.items()}  # fmt: skip
        floor = min(errors.values())
        target = max(tol_i, floor * (1 + 1e-6))
        # the smallest count within tolerance whose every sample ray passes the tracer's
        # convergence test (else those rays would come back NOT_CONVERGED)
        fits = [kk for kk in sorted(errors) if errors[kk] <= target and all_ok[kk]]
        kk = fits[0] if fits else MAX_TUNED_ITERATIONS
        choices.append(SurfaceChoice(int(i), sens, tol_i, departure, False, kk, errors[kk],
                                     floor > tol_i, len(d), tuple(errors[j] for j in counts),
                                     tuple(all_ok[j] for j in counts)))  # fmt: skip
    report = TuneReport(tol_img, jnp.dtype(dtype).name, tuple(choices))
    return apply_tuning(lens, report), report
