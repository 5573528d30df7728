"""Building a `LensSystem` pytree from a validated `Prescription`."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from jaxbokeh.glass._dispersion import constant_coefficients
from jaxbokeh.lens._spec import Prescription
from jaxbokeh.lens._system import LensSystem, SurfaceParams
from jaxbokeh.solvers._proxy import BEND_KNOTS, build_proxy
from jaxbokeh.surfaces._coefficients import coefficient_arrays, powers_from_arrays

__all__ = ["lens_from_prescription", "rebuild_proxies", "surface_params"]


def surface_params(
    c: float, k: float, powers: dict[int, float], semi_diameter: float, dtype=jnp.float32,
    kind: str = "sphere",
) -> SurfaceParams:  # fmt: skip
    """One surface's `SurfaceParams` (curvature c 1/mm, conic k, {power: A_p}, semi-diameter
    mm) with its proxy bracket built in float64 (`build_proxy`, `kind`), for `asphere_hit`
    on a surface outside a lens (solver studies, tests)."""
    even, odd = (a[0] for a in coefficient_arrays([powers]))
    q = build_proxy(c, k, powers, semi_diameter, kind)
    arr = lambda v: jnp.asarray(np.asarray(v, np.float64), dtype)  # noqa: E731
    return SurfaceParams(
        curvature=arr(c), conic=arr(k), even=arr(even), odd=arr(odd),
        semi_diameter=arr(semi_diameter), proxy_curvature=arr(q.curvature), proxy_lo=arr(q.lo),
        proxy_hi=arr(q.hi), proxy_bend=arr(q.bend), aspheric=jnp.asarray(bool(powers)),
        iterations=jnp.asarray(0, jnp.int32), tolerance=arr(0.0),
    )  # fmt: skip


def lens_from_prescription(
    p: Prescription, dtype=jnp.float32, catalog_glass: bool = True
) -> LensSystem:
    """Stack a prescription's surfaces into arrays; proxies for aspheres in float64.

    Surfaces whose glass was resolved in a catalog use its dispersion formula;
    `catalog_glass=False` uses the n_d/V_d model everywhere instead (the stated n_d at the
    d-line, e.g. to compare with tracers given constant indices).
    """
    s = p.surfaces
    use = [catalog_glass and x.dispersion is not None for x in s]
    glass = [
        x.dispersion if u else constant_coefficients(x.nd) for x, u in zip(s, use, strict=True)
    ]
    even, odd = coefficient_arrays([x.aspheric for x in s])
    proxies = [
        build_proxy(x.curvature, x.conic, dict(x.aspheric), x.semi_diameter)
        if x.is_aspheric
        else None
        for x in s
    ]
    pc = np.array([0.0 if q is None else q.curvature for q in proxies])
    plo = np.array([0.0 if q is None else q.lo for q in proxies])
    phi = np.array([0.0 if q is None else q.hi for q in proxies])
    pb = np.array([np.zeros(BEND_KNOTS) if q is None else q.bend for q in proxies])
    arr = lambda v: jnp.asarray(np.asarray(v, np.float64), dtype)  # noqa: E731
    return LensSystem(
        curvature=arr([x.curvature for x in s]),
        conic=arr([x.conic for x in s]),
        even=arr(even),
        odd=arr(odd),
        thickness=arr([x.thickness for x in s]),
        semi_diameter=arr([x.semi_diameter for x in s]),
        nd=arr([x.nd for x in s]),
        vd=arr([math.inf if x.vd is None else x.vd for x in s]),
        object_index=arr(p.object_index),
        glass=arr(glass),
        catalog=jnp.asarray(use, bool),
        proxy_curvature=arr(pc),
        proxy_lo=arr(plo),
        proxy_hi=arr(phi),
        proxy_bend=arr(pb),
        aspheric=jnp.asarray([x.is_aspheric for x in s]),
        iterations=jnp.zeros((len(s),), jnp.int32),
        tolerance=arr(np.zeros(len(s))),
        stop=p.stop_index,
        barrel_z=arr(np.reshape([z for z, _ in p.barrel], (-1,))),
        barrel_radius=arr(np.reshape([r for _, r in p.barrel], (-1,))),
        name=p.name,
        labels=tuple(x.label or str(i + 1) for i, x in enumerate(s)),
    )


def rebuild_proxies(lens: LensSystem, kind: str = "sphere") -> LensSystem:
    """The lens with its aspheres' proxy surfaces rebuilt from its current numbers.

    Proxies are made once, offline, in float64; after editing curvatures, conics,
    coefficients or semi-diameters (e.g. between steps of a fit) rays may come back
    `NOT_BRACKETED` until this is called. Host-side NumPy: call it outside `jit`.
    `kind="plane"` brackets with plane slabs (min/max sag) instead of shifted spheres.
    """
    import equinox as eqx

    c, k = np.asarray(lens.curvature, np.float64), np.asarray(lens.conic, np.float64)
    even, odd = np.asarray(lens.even, np.float64), np.asarray(lens.odd, np.float64)
    sd = np.asarray(lens.semi_diameter, np.float64)
    pc, plo, phi = (np.zeros(lens.num_surfaces) for _ in range(3))
    pb = np.zeros((lens.num_surfaces, BEND_KNOTS))
    flags = np.array([bool(np.any(even[i]) or np.any(odd[i])) for i in range(lens.num_surfaces)])
    for i in np.nonzero(flags)[0]:
        q = build_proxy(c[i], k[i], powers_from_arrays(even[i], odd[i]), sd[i], kind)
        pc[i], plo[i], phi[i], pb[i] = q.curvature, q.lo, q.hi, q.bend
    dt = lens.dtype
    new = tuple(jnp.asarray(a, dt) for a in (pc, plo, phi, pb)) + (jnp.asarray(flags),)
    where = lambda l: (  # noqa: E731
        l.proxy_curvature,
        l.proxy_lo,
        l.proxy_hi,
        l.proxy_bend,
        l.aspheric,
    )
    return eqx.tree_at(where, lens, new)
