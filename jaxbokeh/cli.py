"""The `jaxbokeh` command: lens summaries and ray traces from the shell.

jaxbokeh info LENS [--json] [--object-distance MM]
jaxbokeh glass NAME [--wavelength-nm W ...] [--json]
jaxbokeh trace LENS (--rays RAYS | --grid N [--field-deg F]) --out OUT.npz [--x64]
               [--wavelength-nm 587.56] [--focus] [--solver NAME] [--iterations K]
jaxbokeh draw LENS -o FILE.png [--fields 0,10,20] [--rays N] [--x64] [--focus paraxial]
jaxbokeh render [CONFIG.yaml] [--out DIR] [--rays N] [--x64]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time

DEFAULT_LENS = (
    pathlib.Path(__file__).resolve().parent.parent
    / "configs"
    / "lenses"
    / "us8427765_ex1_compact_f2.1.yaml"
)


def _finite(x) -> float | None:
    """A float for JSON; None for an infinite value (e.g. an image or a pupil at infinity)."""
    x = float(x) + 0.0  # no -0.0
    return x if math.isfinite(x) else None


def _lens_summary(
    path: str,
    x64: bool,
    wavelength_nm: float,
    object_distance: float = math.inf,
    tune_pitch_um: float | None = None,
) -> dict:
    import jax

    if x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.io import load_prescription
    from jaxbokeh.lens import lens_from_prescription, paraxial

    pres = load_prescription(path)  # read and validated once
    lens = lens_from_prescription(pres, jnp.float64 if x64 else jnp.float32)
    px = paraxial(lens, wavelength_nm, object_distance)
    asph = np.asarray(lens.aspheric)
    width = np.asarray(lens.proxy_hi - lens.proxy_lo)
    n_at = np.asarray(lens.indices(wavelength_nm))
    media = []
    for i, sp in enumerate(pres.surfaces):
        if sp.nd == 1.0 and sp.glass is None and sp.vd is None:
            continue  # air
        media.append({
            "surface": i, "glass": sp.glass, "catalog_glass": sp.catalog_glass,
            "model": "catalog" if sp.catalog_glass else "nd_vd",
            "nd": sp.nd, "vd": sp.vd, "n": float(n_at[i]),
        })  # fmt: skip
    return {
        "name": pres.name,
        "file": str(path),
        "surfaces": lens.num_surfaces,
        "aspheric_surfaces": [int(i) for i in np.nonzero(asph)[0]],
        "stop_surface": lens.stop,
        "surface_ids": list(lens.labels),
        "wavelength_nm": wavelength_nm,
        "efl": float(px.efl),
        "bfl": float(px.bfl),
        "fno": float(px.fno),
        "epd": float(px.epd),
        "entrance_pupil_z": float(px.entrance_pupil_z),
        "total_track": float(px.total_track),
        "image_distance": float(px.image_distance),
        "ffl": _finite(px.ffl),
        "front_principal_z": _finite(px.front_principal_z),
        "rear_principal_z": _finite(px.rear_principal_z),
        "exit_pupil_z": _finite(px.exit_pupil_z),
        "exit_pupil_from_last_vertex": _finite(px.exit_pupil_from_last_vertex),
        "xpd": _finite(px.xpd),
        "object_distance": _finite(px.object_distance),
        "paraxial_image_distance": _finite(px.paraxial_image_distance),
        "magnification": _finite(px.magnification),
        "working_fno": _finite(px.working_fno),
        "proxy_bracket_width_mm": {str(int(i)): float(width[i]) for i in np.nonzero(asph)[0]},
        "tuning": _tuning(lens, tune_pitch_um),
        "glass_source": pres.glass_source,
        "media": media,
        "load_notes": list(pres.notes),
        "reference": pres.metadata.get("reference"),
    }


def _tuning(lens, pitch_um):
    import numpy as np

    if pitch_um is None or not bool(np.any(np.asarray(lens.aspheric))):
        return None
    from jaxbokeh.trace import tune_lens

    return tune_lens(lens, pixel_pitch_mm=pitch_um * 1e-3)[1].as_dict()


def _cmd_info(args) -> int:
    if not args.object_distance > 0:
        print(
            f"jaxbokeh info: --object-distance must be > 0 mm (or inf), got {args.object_distance}",
            file=sys.stderr,
        )
        return 2
    if args.tune and not args.pixel_pitch_um > 0:
        print(f"jaxbokeh info: --pixel-pitch-um must be > 0, got {args.pixel_pitch_um}",
              file=sys.stderr)  # fmt: skip
        return 2
    pitch = args.pixel_pitch_um if args.tune else None
    s = _lens_summary(args.lens, args.x64, args.wavelength_nm, args.object_distance, pitch)
    if args.json:
        print(json.dumps(s, indent=2, default=str))
        return 0
    print(f"{s['name']}  ({s['file']})")
    print(
        f"  surfaces {s['surfaces']}, stop at surfaces[{s['stop_surface']}], "
        f"aspheric surfaces{s['aspheric_surfaces']} (0-based indices)"
    )
    print(
        f"  at {s['wavelength_nm']} nm:  EFL {s['efl']:.4f} mm   BFL {s['bfl']:.4f} mm   "
        f"F/{s['fno']:.3f}"
    )
    print(f"  entrance pupil: diameter {s['epd']:.4f} mm at z = {s['entrance_pupil_z']:.4f} mm")
    print(f"  total track {s['total_track']:.4f} mm, image distance {s['image_distance']:.4f} mm")
    _print_first_order(s)
    ref = s["reference"] if isinstance(s["reference"], dict) else {}
    stated = []
    if isinstance(ref.get("efl"), int | float):
        stated.append(f"EFL {ref['efl']} mm")
    if isinstance(ref.get("fno"), int | float):
        stated.append(f"F/{ref['fno']}")
    if stated:
        print(f"  stated by the source: {', '.join(stated)}")
    for i, w in s["proxy_bracket_width_mm"].items():
        label = s["surface_ids"][int(i)]
        print(f"  surfaces[{i}] (id {label!r}): asphere, proxy bracket width {w:.4g} mm")
    print(f"  media (glass_source: {s['glass_source']}), index at {s['wavelength_nm']} nm:")
    for m in s["media"]:
        given = f"{m['glass']!r} " if m["glass"] else ""
        vd = "inf" if m["vd"] is None else f"{m['vd']:g}"
        how = m["catalog_glass"] or f"nd/vd model (nd {m['nd']:g}, vd {vd})"
        print(f"    after surfaces[{m['surface']}]: {given}-> {how}, n = {m['n']:.6f}")
    if s["tuning"]:
        t = s["tuning"]
        print(f"  tuned ({t['dtype']}) for {t['image_tolerance_mm']:.1e} mm at the image:")
        for c in t["surfaces"]:
            how = (
                "traced as its conic"
                if c["as_conic"]
                else (f"{c['iterations']} false-position iteration(s)")
            )
            floor = " (the dtype's floor)" if c["floor_limited"] else ""
            print(
                f"    surfaces[{c['surface']}]: {how}; sensitivity {c['sensitivity']:.3g}, "
                f"tolerance {c['tolerance']:.2e} mm, measured max error {c['max_error']:.2e} mm"
                f"{floor} over {c['rays']} rays, polynomial departure {c['departure']:.3g} mm"
            )
    for n in s["load_notes"]:
        print(f"  note: {n}")
    return 0


def _mm(x) -> str:
    return "inf" if x is None else f"{x:.4f} mm"


def _print_first_order(s: dict) -> None:
    print(
        f"  front focal point z = {_mm(s['ffl'])} (FFL), principal points z = "
        f"{_mm(s['front_principal_z'])} and {_mm(s['rear_principal_z'])}"
    )
    xpd = "inf" if s["xpd"] is None else f"{s['xpd']:.4f} mm"
    print(
        f"  exit pupil: diameter {xpd} at z = {_mm(s['exit_pupil_z'])} "
        f"({_mm(s['exit_pupil_from_last_vertex'])} from the last vertex)"
    )
    obj = (
        "infinity"
        if s["object_distance"] is None
        else f"{s['object_distance']:g} mm before the first vertex"
    )
    m = "inf" if s["magnification"] is None else f"{s['magnification']:.6g}"
    wf = "inf" if s["working_fno"] is None else f"{s['working_fno']:.3f}"
    print(
        f"  object at {obj}: paraxial image "
        f"{_mm(s['paraxial_image_distance'])} after the last vertex, magnification {m}, "
        f"working F/{wf}"
    )


def _tune_line(report, seconds: float) -> str:
    parts = [
        f"s{c.surface}: {'conic' if c.as_conic else c.iterations} "
        f"(tol {c.tolerance:.1e}, err {c.max_error:.1e}{', floor' if c.floor_limited else ''})"
        for c in report.surfaces
    ]
    return (
        f"tuned for {report.image_tolerance:.1e} mm at the image in {seconds:.1f} s: "
        f"false-position iterations per asphere {'; '.join(parts)}"
    )


def _cmd_trace(args) -> int:
    if (args.rays is None) == (args.grid is None):
        print("jaxbokeh trace: give exactly one of --rays FILE or --grid N", file=sys.stderr)
        return 2
    if args.grid is not None and args.grid < 1:
        print(f"jaxbokeh trace: --grid must be >= 1, got {args.grid}", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    if out.suffix.lower() != ".npz":
        # np.savez would silently append '.npz' to any other name
        print(f"jaxbokeh trace: --out must name a .npz file, got {args.out!r}", file=sys.stderr)
        return 2
    from jaxbokeh._parallel import use_cpu_cores

    use_cpu_cores()  # one host device per core (no effect once JAX has started)
    import jax

    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.io import load_prescription, load_rays
    from jaxbokeh.lens import focus_at_infinity, lens_from_prescription
    from jaxbokeh.solvers import make_solver
    from jaxbokeh.trace import Rays, collimated_grid, status, trace

    dtype = jnp.float64 if args.x64 else jnp.float32
    pres = load_prescription(args.lens)
    lens = lens_from_prescription(pres, dtype)
    if args.focus:
        lens = focus_at_infinity(lens, args.wavelength_nm)
    if args.rays is not None:
        o, d = load_rays(args.rays)
        rays = Rays(o, d, args.wavelength_nm, dtype=dtype)
    else:
        rays = collimated_grid(lens, args.grid, args.field_deg, args.wavelength_nm, dtype=dtype)
    solver = None  # the tracer's per-dtype default
    if args.iterations is not None and args.iterations < 0:
        print(f"jaxbokeh trace: --iterations must be >= 0, got {args.iterations}", file=sys.stderr)
        return 2
    name = "illinois" if args.illinois else args.solver
    if args.iterations is not None or name is not None:
        iterations = args.iterations if args.iterations is not None else (4 if args.x64 else 2)
        solver = make_solver(name or "false_position", iterations)
    elif pres.solver is not None:  # the lens file names its solver
        solver = make_solver(*pres.solver)
        print(f"solver from the lens file: {pres.solver[0]}, {pres.solver[1]} iterations")
    elif not args.no_tune and bool(np.any(np.asarray(lens.aspheric))):
        from jaxbokeh.trace import tune_lens

        if not args.pixel_pitch_um > 0:
            print(f"jaxbokeh trace: --pixel-pitch-um must be > 0, got {args.pixel_pitch_um}",
                  file=sys.stderr)  # fmt: skip
            return 2
        t_tune = time.perf_counter()
        lens, report = tune_lens(lens, pixel_pitch_mm=args.pixel_pitch_um * 1e-3)
        print(_tune_line(report, time.perf_counter() - t_tune))
    t0 = time.perf_counter()
    res = trace(lens, rays, solver)
    res.positions.block_until_ready()
    elapsed = time.perf_counter() - t0
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        np.savez(
            out,
            positions=np.asarray(res.positions),
            directions=np.asarray(res.directions),
            status=np.asarray(res.status),
            surface=np.asarray(res.surface),
            optical_path=np.asarray(res.optical_path),
            origins=np.asarray(rays.origins),
            input_directions=np.asarray(rays.directions),
        )
    except OSError as e:
        print(f"jaxbokeh: error: cannot write {out}: {e.strerror or e}", file=sys.stderr)
        return 1
    counts = np.bincount(np.asarray(res.status), minlength=len(status.NAMES))
    summary = ", ".join(f"{status.NAMES[i]} {int(c)}" for i, c in enumerate(counts) if c)
    print(
        f"traced {rays.count} rays through {lens.num_surfaces} surfaces in {elapsed:.3f} s "
        f"(incl. compilation): {summary}; wrote {out}"
    )
    ok = np.asarray(res.status) == 0
    if ok.any():
        xy = np.asarray(res.positions, np.float64)[ok, :2]
        centroid = xy.mean(0)
        rms = np.sqrt(np.mean(np.sum((xy - centroid) ** 2, 1)))
        print(
            f"  image plane z = {float(lens.image_z):.4f} mm: centroid ({centroid[0]:.5f}, "
            f"{centroid[1]:.5f}) mm, RMS spot radius {rms * 1e3:.3f} um over {int(ok.sum())} rays"
        )
    return 0


def _parse_fields(text: str) -> tuple[float, ...]:
    try:
        fields = tuple(float(f) for f in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated angles in degrees, e.g. 0,10,20; got {text!r}"
        ) from None
    if not all(math.isfinite(f) and abs(f) < 90 for f in fields):
        raise argparse.ArgumentTypeError(f"field angles must lie within (-90, 90) deg: {text!r}")
    return fields


def _cmd_draw(args) -> int:
    out = pathlib.Path(args.out)
    if out.suffix.lower() != ".png":
        print(f"jaxbokeh draw: -o must name a .png file, got {args.out!r}", file=sys.stderr)
        return 2
    if args.rays < 1:
        print(f"jaxbokeh draw: --rays must be >= 1, got {args.rays}", file=sys.stderr)
        return 2
    import jax

    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxbokeh.io import load_lens
    from jaxbokeh.io._plot import MatplotlibMissing, lens_figure
    from jaxbokeh.trace import focus

    lens = load_lens(args.lens, jnp.float64 if args.x64 else jnp.float32)
    if args.focus != "none":
        lens = focus(lens, method=args.focus)
    try:
        fig = lens_figure(lens, args.fields, n_rays=args.rays)
    except MatplotlibMissing as e:
        print(f"jaxbokeh: error: {e}", file=sys.stderr)
        return 1
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=args.dpi, bbox_inches="tight")
    except OSError as e:
        print(f"jaxbokeh: error: cannot write {out}: {e.strerror or e}", file=sys.stderr)
        return 1
    print(f"wrote {out} (image plane {float(lens.thickness[-1]):.4f} mm after the last vertex)")
    return 0


def _cmd_convert(args) -> int:
    import yaml

    from jaxbokeh.io import load_prescription, prescription_to_mapping

    out = pathlib.Path(args.out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        print(f"jaxbokeh convert: OUT must be a .yaml file, got {args.out!r}", file=sys.stderr)
        return 2
    pres = load_prescription(args.lens)
    data = prescription_to_mapping(pres)
    data["source"] = {"converted_from": str(args.lens)}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    print(f"wrote {out} ({len(pres.surfaces)} surfaces)")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jaxbokeh", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="lens summary and paraxial first-order data")
    info.add_argument(
        "lens", nargs="?", default=str(DEFAULT_LENS), help="lens file: YAML or Zemax .zmx"
    )
    info.add_argument(
        "--json", action="store_true", help="print JSON (keys efl, bfl, fno, ... in mm)"
    )
    info.add_argument("--x64", action="store_true", help="compute in float64")
    info.add_argument("--wavelength-nm", type=float, default=587.5618)
    info.add_argument(
        "--object-distance",
        type=float,
        default=math.inf,
        metavar="MM",
        help="object distance before the first vertex in mm (default inf)",
    )
    info.add_argument(
        "--tune",
        action="store_true",
        help="also choose each asphere's iteration count for 1/1000 of the pixel pitch",
    )
    info.add_argument("--pixel-pitch-um", type=float, default=4.0)
    info.set_defaults(func=_cmd_info)
    tr = sub.add_parser("trace", help="trace rays to the image plane and save them (.npz)")
    tr.add_argument("lens", help="lens file: YAML or Zemax .zmx")
    tr.add_argument("--rays", help=".npz (origins, directions) or .csv (x,y,z,dx,dy,dz) in mm")
    tr.add_argument(
        "--grid", type=int, help="N: an N x N collimated beam filling the entrance pupil"
    )
    tr.add_argument("--field-deg", type=float, default=0.0, help="field angle of --grid (degrees)")
    tr.add_argument("--out", required=True, help="output .npz: positions, directions, status, ...")
    tr.add_argument("--x64", action="store_true", help="trace in float64 (default float32)")
    tr.add_argument("--wavelength-nm", type=float, default=587.5618)
    tr.add_argument(
        "--focus", action="store_true", help="move the image plane to the paraxial focus"
    )
    tr.add_argument(
        "--iterations",
        type=int,
        default=None,
        help="false-position evaluations per asphere (default 2 in float32, 4 with --x64)",
    )
    from jaxbokeh.solvers import SOLVERS

    tr.add_argument(
        "--solver",
        choices=sorted(SOLVERS),
        default=None,
        help="aspheric root finder (default false_position; newton_vertex needs no bracket)",
    )
    tr.add_argument("--illinois", action="store_true", help="same as --solver illinois")
    tr.add_argument(
        "--pixel-pitch-um",
        type=float,
        default=4.0,
        help="sensor pixel pitch; without --solver/--iterations each asphere's iteration "
        "count is chosen for 1/1000 of it at the image (default 4.0)",
    )
    tr.add_argument(
        "--no-tune", action="store_true", help="use the default iteration counts (2 / 4)"
    )
    tr.set_defaults(func=_cmd_trace)
    dr = sub.add_parser("draw", help="lens cross-section with meridional ray fans (.png)")
    dr.add_argument("lens", help="lens file: YAML or Zemax .zmx")
    dr.add_argument("-o", "--out", required=True, help="output .png")
    dr.add_argument(
        "--fields",
        type=_parse_fields,
        default=None,
        help="field angles in degrees, e.g. 0,10,20 (default: 0, 1/2 and 1 x a paraxial "
        "estimate of the half field from the clear apertures)",
    )
    dr.add_argument("--rays", type=int, default=11, help="rays per meridional fan")
    dr.add_argument("--x64", action="store_true", help="trace in float64 (default float32)")
    dr.add_argument(
        "--focus",
        choices=("paraxial", "rms", "none"),
        default="paraxial",
        help="image plane at the paraxial or best-RMS focus (object at infinity), or none: "
        "the data sheet's image distance (default paraxial)",
    )
    dr.add_argument("--dpi", type=int, default=130)
    dr.set_defaults(func=_cmd_draw)
    cv = sub.add_parser("convert", help="write a lens (.zmx or .yaml) as our YAML data sheet")
    cv.add_argument("lens", help="input lens: Zemax .zmx (UTF-16 or UTF-8) or YAML")
    cv.add_argument("out", help="output .yaml")
    cv.set_defaults(func=_cmd_convert)
    from jaxbokeh._cli_glass import add_glass_parser

    add_glass_parser(sub)
    from jaxbokeh._cli_render import add_render_parser

    add_render_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from jaxbokeh.io import InputError

    try:
        return args.func(args)
    except InputError as e:
        print(f"jaxbokeh: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
