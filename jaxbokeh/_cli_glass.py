"""`jaxbokeh glass NAME --wavelength-nm W [--json]`: a catalog glass's index."""

from __future__ import annotations

import json
import math
import sys

WAVELENGTH_MAX_NM = 20000.0  # well beyond the infrared end of the catalog formulas


def add_glass_parser(sub) -> None:
    g = sub.add_parser("glass", help="refractive index of a catalog glass at a wavelength")
    g.add_argument("name", help="glass name, e.g. N-BK7, S-LAH66, LAH66, TAC8 or OHARA:S-LAH66")
    g.add_argument(
        "--wavelength-nm",
        type=float,
        action="append",
        default=None,
        help=f"wavelength in nm, > 0 and at most {WAVELENGTH_MAX_NM:g} (repeat for several; "
        "default 587.5618, the d-line); outside the formula's own range: a warning",
    )
    g.add_argument("--catalogs", help="comma-separated catalogs to search, in order")
    g.add_argument("--json", action="store_true", help="print JSON (key n)")
    g.set_defaults(func=_cmd_glass)


def _cmd_glass(args) -> int:
    import jax

    jax.config.update("jax_enable_x64", True)
    from jaxbokeh.io import GlassError, find_glass, show_value

    catalogs = tuple(args.catalogs.split(",")) if args.catalogs else None
    try:
        g, how = find_glass(args.name, catalogs)
    except GlassError as e:
        print(f"jaxbokeh: error: {e}", file=sys.stderr)
        return 1
    waves = args.wavelength_nm or [587.5618]
    problems = [
        f"--wavelength-nm must be > 0, got {show_value(w)}"
        if not w > 0
        else f"--wavelength-nm must be finite and at most {WAVELENGTH_MAX_NM:g} nm, got {w!r}"
        for w in waves
        if not 0 < w <= WAVELENGTH_MAX_NM
    ]
    for problem in problems:
        print(f"jaxbokeh: error: {problem}", file=sys.stderr)
    if problems:
        return 1
    ns = [float(g.index(w)) for w in waves]
    for w, n in zip(waves, ns, strict=True):
        if not (math.isfinite(n) and n > 0):
            print(f"jaxbokeh: error: {g.vendor}:{g.name} at {w:g} nm: the {g.formula} formula "
                  f"gives {n!r} (its range is {g.wavelength_range_nm[0]:g}-"
                  f"{g.wavelength_range_nm[1]:g} nm)", file=sys.stderr)  # fmt: skip
            return 1
    outside = [w for w in waves if not g.in_range(w)]
    lo, hi = g.wavelength_range_nm
    if outside:
        print(
            f"jaxbokeh: warning: {outside} nm outside the {g.vendor} formula's range "
            f"{lo:g}-{hi:g} nm (extrapolated)",
            file=sys.stderr,
        )
    if args.json:
        out = {
            "name": g.name, "vendor": g.vendor, "matched": how, "formula": g.formula,
            "range_nm": [lo, hi], "nd_catalog": g.nd, "vd_catalog": g.vd,
            "wavelength_nm": waves[0] if len(waves) == 1 else waves,
            "n": ns[0] if len(ns) == 1 else ns,
        }  # fmt: skip
        print(json.dumps(out, indent=2))
        return 0
    print(f"{g.vendor}:{g.name}  ({how}; refractiveindex.info {g.formula}, {lo:g}-{hi:g} nm)")
    if g.nd is not None:
        print(f"  catalog nd {g.nd:.6f}  vd {g.vd:.3f}")
    for w, n in zip(waves, ns, strict=True):
        print(f"  n({w:g} nm) = {n:.6f}")
    return 0
