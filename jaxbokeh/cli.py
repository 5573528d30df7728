"""The `jaxbokeh` command: lens summaries and ray traces from the shell.

jaxbokeh info LENS [--json] [--object-distance MM]
jaxbokeh glass NAME [--wavelength-nm W ...] [--json]
jaxbokeh trace LENS (--rays RAYS | --grid N [--field-deg F]) --out OUT.npz [--x64]
               [--wavelength-nm 587.56] [--focus] [--solver NAME] [--iterations K]
jaxbokeh draw LENS -o FILE.png [--fields 0,10,20] [--rays N] [--x64] [--focus paraxial]
jaxbokeh render [CONFIG.yaml] [--out DIR] [--rays N] [--x64]
jaxbokeh fit CONFIG.yaml [--out DIR] [--target FILE] [--max-steps N] [--x64]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time

from jaxbokeh.io import (
    RAYS_MAX,
    SOLVER_ITERATIONS_MAX,
    WAVELENGTH_RANGE_NM,
    InputError,
    show_value,
    wavelength_problem,
)

DEFAULT_LENS = (
    pathlib.Path(__file__).resolve().parent.parent
    / "configs"
    / "lenses"
    / "us8427765_ex1_compact_f2.1.yaml"
)


# Limits of the command-line arguments (stated in --help, refused up front); those shared
# with render configs and lens files come from the readers
GRID_MAX = RAYS_MAX  # trace --grid N: N^2 rays (16.8 M: about 2.7 GB in float32)
ITERATIONS_MAX = SOLVER_ITERATIONS_MAX  # false-position evaluations per asphere
DRAW_RAYS_MAX = 1001  # rays per meridional fan in draw
DPI_RANGE = (10, 1000)  # draw --dpi
FIGURE_PIXELS_MAX = 100_000_000  # draw: width x height of the PNG
BYTES_PER_RAY = {False: 160, True: 256}
# `jaxbokeh.solvers.SOLVERS`, named here so that --help imports no JAX (tests/test_cli.py
# checks that the two agree)
SOLVER_NAMES = (
    "anderson_bjorck", "bisection", "false_position", "illinois", "newton_bracket",
    "newton_vertex",
)  # fmt: skip  # measured peak of trace + .npz (float32, float64)
WAVELENGTH_HELP = (
    f"wavelength in nm, {WAVELENGTH_RANGE_NM[0]:g}..{WAVELENGTH_RANGE_NM[1]:g} "
    "(the glass formulas' range; default 587.5618)"
)


def _finite(x) -> float | None:
    """A float for JSON; None for an infinite value (e.g. an image or a pupil at infinity)."""
    x = float(x) + 0.0  # no -0.0
    return x if math.isfinite(x) else None


def _gb(n_bytes: float) -> str:
    return f"{n_bytes / 1e9:.3g} GB"


def _usage(command: str, problems: list[str]) -> int:
    """Print each problem on its own line, as argparse does; exit status 2 (a usage error)."""
    for problem in problems:
        print(f"jaxbokeh {command}: error: {problem}", file=sys.stderr)
    return 2


def _problem(ok: bool, text: str, value, note: str = "") -> list[str]:
    """No problem when `ok`; else one: `text`, the value shown shortened, then `(note)`."""
    if ok:
        return []
    return [f"{text}, got {show_value(value)}" + (f" ({note})" if note else "")]


def _in_range(name: str, value, lo, hi, note: str = "") -> list[str]:
    """`value` (None: not given) in lo..hi, else a problem naming the range."""
    return _problem(value is None or lo <= value <= hi, f"{name} must lie in {lo:g}..{hi:g}",
                    value, note)  # fmt: skip


def _wavelength(value) -> list[str]:
    why = wavelength_problem(value)
    return [f"--wavelength-nm: {why}"] if why else []


def _field(value) -> list[str]:
    return _problem(math.isfinite(value) and abs(value) < 90,
                    "--field-deg must be finite and within (-90, 90) deg", value)  # fmt: skip


def _pitch(value) -> list[str]:
    return _problem(math.isfinite(value) and value > 0,
                    "--pixel-pitch-um must be a finite number > 0", value)  # fmt: skip


def _object_distance(value) -> list[str]:
    return _problem(value > 0,  # nan fails, inf passes
                    "--object-distance must be > 0 mm (finite, or inf)", value)  # fmt: skip


def _check_indices(lens_path, pres, wavelength_nm) -> None:
    """The indices of the prescription at the wavelength, finite and >= 1 (NumPy float64:
    no XLA program to compile for the check)."""
    from jaxbokeh.io import index_problem
    from jaxbokeh.lens import indices64

    why = index_problem(wavelength_nm, indices64(pres, wavelength_nm))
    if why:
        raise InputError(
            f"{lens_path}: --wavelength-nm: {why} (outside its glass formula's range)"
        )


def _first_order64(pres, wavelength_nm: float, object_distance: float = math.inf):
    """(paraxial data as Python floats, indices after each surface) in NumPy float64 from
    the prescription, whatever dtype the trace uses: no JAX (`info` starts no XLA)."""
    from jaxbokeh.lens import paraxial64

    return paraxial64(pres, wavelength_nm, object_distance)


def _lens_summary(
    path: str,
    x64: bool,
    wavelength_nm: float,
    object_distance: float = math.inf,
    tune_pitch_um: float | None = None,
    compile_cache: bool = False,
) -> dict:
    import numpy as np

    from jaxbokeh.io import index_problem, load_prescription
    from jaxbokeh.lens import proxy_widths64

    pres = load_prescription(path)  # read and validated once
    asph = np.array([sp.is_aspheric for sp in pres.surfaces], bool)
    lens = None  # built in the trace dtype only to tune it (the only use of JAX here)
    if tune_pitch_um is not None and asph.any():
        import jax

        _compile_cache(compile_cache)
        if x64:
            jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp

        from jaxbokeh.lens import lens_from_prescription

        lens = lens_from_prescription(pres, jnp.float64 if x64 else jnp.float32)
    px, n_at = _first_order64(pres, wavelength_nm, object_distance)
    width = proxy_widths64(pres)
    why = index_problem(wavelength_nm, n_at)
    if why:
        raise InputError(f"{path}: --wavelength-nm: {why}")
    # undefined for an afocal lens (principal points: inf - inf) is null like infinity;
    # a NaN focal length or pupil is a broken lens, never printed
    nan = [k for k in ("efl", "bfl", "epd", "total_track") if math.isnan(px[k])]
    if nan:
        raise InputError(f"{path}: first-order data not a number: {', '.join(nan)}")
    media = []
    for i, sp in enumerate(pres.surfaces):
        if sp.nd == 1.0 and sp.glass is None and sp.vd is None:
            continue  # air
        media.append({
            "surface": i, "glass": sp.glass, "catalog_glass": sp.catalog_glass,
            "model": "catalog" if sp.catalog_glass else "nd_vd",
            "nd": sp.nd, "vd": sp.vd, "n": float(n_at[i]),
        })  # fmt: skip
    first_order = (
        "efl", "bfl", "fno", "epd", "entrance_pupil_z", "total_track", "image_distance",
        "ffl", "front_principal_z", "rear_principal_z", "exit_pupil_z",
        "exit_pupil_from_last_vertex", "xpd", "object_distance", "paraxial_image_distance",
        "magnification", "working_fno",
    )  # fmt: skip
    return {
        "name": pres.name,
        "file": str(path),
        "surfaces": len(pres.surfaces),
        "aspheric_surfaces": [int(i) for i in np.nonzero(asph)[0]],
        "stop_surface": pres.stop_index,
        "surface_ids": [x.label or str(i + 1) for i, x in enumerate(pres.surfaces)],
        "wavelength_nm": wavelength_nm,
        **{k: _finite(px[k]) for k in first_order},
        "proxy_bracket_width_mm": {str(i): w for i, w in width.items()},
        "tuning": None if lens is None else _tuning(path, lens, tune_pitch_um),
        "glass_source": pres.glass_source,
        "media": media,
        "load_notes": list(pres.notes),
        "reference": pres.metadata.get("reference"),
    }


def _tuning(lens_path, lens, pitch_um):
    return _tuned_lens(lens_path, lens, pitch_um)[1].as_dict()


def _cmd_info(args) -> int:
    problems = _object_distance(args.object_distance) + _wavelength(args.wavelength_nm)
    if args.tune:
        problems += _pitch(args.pixel_pitch_um)
    if problems:
        return _usage("info", problems)
    pitch = args.pixel_pitch_um if args.tune else None
    s = _lens_summary(args.lens, args.x64, args.wavelength_nm, args.object_distance, pitch,
                      args.compile_cache)  # fmt: skip
    if args.json:
        from jaxbokeh.io import strict_json

        # strict JSON: an infinite value (afocal EFL, pupil at infinity) is null, never NaN
        print(json.dumps(strict_json(s), indent=2, default=str, allow_nan=False))
        return 0
    print(f"{s['name']}  ({s['file']})")
    print(
        f"  surfaces {s['surfaces']}, stop at surfaces[{s['stop_surface']}], "
        f"aspheric surfaces{s['aspheric_surfaces']} (0-based indices)"
    )
    print(
        f"  at {s['wavelength_nm']} nm:  EFL {_mm(s['efl'])}   BFL {_mm(s['bfl'])}   "
        f"F/{_num(s['fno'], '.3f')}{'  (afocal)' if s['efl'] is None else ''}"
    )
    print(f"  entrance pupil: diameter {_mm(s['epd'])} at z = {_mm(s['entrance_pupil_z'])}")
    print(f"  total track {_mm(s['total_track'])}, image distance {_mm(s['image_distance'])}")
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


def _num(x, spec: str) -> str:
    return "inf" if x is None else format(x, spec)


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


def _tune_line(report, how: str) -> str:
    parts = [
        f"s{c.surface}: {'conic' if c.as_conic else c.iterations} "
        f"(tol {c.tolerance:.1e}, err {c.max_error:.1e}{', floor' if c.floor_limited else ''})"
        for c in report.surfaces
    ]
    return (
        f"tuned for {report.image_tolerance:.1e} mm at the image {how}: "
        f"false-position iterations per asphere {'; '.join(parts)}"
    )


def _compile_cache(enabled: bool) -> None:
    """The opt-in persistent XLA compilation cache (--compile-cache, or the environment
    variable JAXBOKEH_COMPILE_CACHE=1) in `<cache dir>/xla`: a later run of the same
    command reuses the compiled programs. Call before the first compilation."""
    import os

    if not enabled and os.environ.get("JAXBOKEH_COMPILE_CACHE", "0") in ("", "0"):
        return
    import jax

    from jaxbokeh.io import cache_dir

    jax.config.update("jax_compilation_cache_dir", str(cache_dir() / "xla"))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)  # small ones too
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def _tuned_lens(lens_path, lens, pixel_pitch_um: float, use_cache: bool = True):
    """(`tune_lens` of the lens for 1/1000 of the pixel pitch, the report, how it was
    found); the choice is cached per lens file, pitch, dtype and versions (`jaxbokeh.io.
    cache_key`): a later run reads it back instead of tuning again (tuning compiles and
    traces a few thousand rays: 10-40 s on 2 cores)."""
    import jax

    from jaxbokeh.io import cache_key, load_cached, save_cached
    from jaxbokeh.trace import TuneReport, apply_tuning, tune_lens

    pitch_mm = pixel_pitch_um * 1e-3
    key = cache_key("tune", [lens_path], pixel_pitch_mm=pitch_mm, dtype=str(lens.dtype),
                    x64=bool(jax.config.jax_enable_x64))  # fmt: skip
    cached = load_cached("tune", key) if use_cache else None
    if cached is not None:
        try:
            report = TuneReport.from_dict(cached)
            return apply_tuning(lens, report), report, "(from the tuning cache)"
        except (KeyError, TypeError, ValueError):
            pass  # a corrupt or stale entry: tuned again and rewritten
    t0 = time.perf_counter()
    tuned, report = tune_lens(lens, pixel_pitch_mm=pitch_mm)
    how = f"in {time.perf_counter() - t0:.1f} s"
    if use_cache:
        save_cached("tune", key, report.as_dict())
    return tuned, report, how


def _trace_problems(args) -> list[str]:
    problems = []
    if (args.rays is None) == (args.grid is None):
        problems.append("give exactly one of --rays FILE or --grid N")
    big = ""  # the memory a too large grid would need
    if args.grid is not None and args.grid > GRID_MAX:
        need, top = (n**2 * BYTES_PER_RAY[args.x64] for n in (args.grid, GRID_MAX))
        big = f"{args.grid**2:.3g} rays, about {_gb(need)}; the limit is about {_gb(top)}"
    problems += _in_range("--grid", args.grid, 1, GRID_MAX, big)
    problems += _in_range("--iterations", args.iterations, 0, ITERATIONS_MAX)
    problems += _wavelength(args.wavelength_nm) + _field(args.field_deg)
    problems += _pitch(args.pixel_pitch_um)
    # np.savez would silently append '.npz' to any other name
    problems += _problem(pathlib.Path(args.out).suffix.lower() == ".npz",
                         "--out must name a .npz file", args.out)  # fmt: skip
    return problems


def _cmd_trace(args) -> int:
    problems = _trace_problems(args)
    if problems:
        return _usage("trace", problems)
    from jaxbokeh.io import atomic_paths, check_output_file

    out = check_output_file(args.out, "--out")  # before any work
    from jaxbokeh import use_cpu_cores

    use_cpu_cores()  # one host device per core (no effect once JAX has started)
    import jax

    _compile_cache(args.compile_cache)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.io import MAX_RAYS, load_prescription, load_rays
    from jaxbokeh.lens import lens_from_prescription
    from jaxbokeh.solvers import make_solver
    from jaxbokeh.trace import Rays, collimated_grid, status, trace

    dtype = jnp.float64 if args.x64 else jnp.float32
    pres = load_prescription(args.lens)
    if args.rays is not None:
        o, d = load_rays(args.rays, max_rays=MAX_RAYS)
    _check_indices(args.lens, pres, args.wavelength_nm)
    lens = lens_from_prescription(pres, dtype)
    image_z = sum(sp.thickness for sp in pres.surfaces)  # float64 (the data sheet's values)
    if args.focus:
        px, _ = _first_order64(pres, args.wavelength_nm)
        if not math.isfinite(px["bfl"]):
            raise InputError(
                f"{args.lens}: --focus: the paraxial focus is at infinity (EFL "
                f"{px['efl']:g} mm, an afocal lens): there is no image plane to move to"
            )
        lens = lens.with_image_distance(jnp.asarray(px["bfl"], dtype))
        image_z += px["bfl"] - pres.surfaces[-1].thickness
    if args.rays is not None:
        rays = Rays(o, d, args.wavelength_nm, dtype=dtype)
    else:
        # one compiled program instead of ~100 eager ones (each compiled on first use: 8 s
        # of a loaded 2-core machine's start-up); origins within a few ulps of the eager grid
        grid = eqx.filter_jit(collimated_grid)
        rays = grid(lens, args.grid, args.field_deg, args.wavelength_nm, dtype=dtype)
    solver = None  # the tracer's per-dtype default
    name = "illinois" if args.illinois else args.solver
    if args.iterations is not None or name is not None:
        iterations = args.iterations if args.iterations is not None else (4 if args.x64 else 2)
        solver = make_solver(name or "false_position", iterations)
    elif pres.solver is not None:  # the lens file names its solver
        solver = make_solver(*pres.solver)
        print(f"solver from the lens file: {pres.solver[0]}, {pres.solver[1]} iterations")
    elif not args.no_tune and bool(np.any(np.asarray(lens.aspheric))):
        lens, report, how = _tuned_lens(args.lens, lens, args.pixel_pitch_um, not args.no_cache)
        print(_tune_line(report, how))
    t0 = time.perf_counter()
    res = trace(lens, rays, solver)
    res.positions.block_until_ready()
    elapsed = time.perf_counter() - t0
    code = np.asarray(res.status)
    positions = np.asarray(res.positions)
    ok = code == 0
    lost = ok & ~np.all(np.isfinite(positions), axis=1)
    if lost.any():  # an overflow in the trace dtype: never written as a result
        first = int(np.nonzero(lost)[0][0])
        raise InputError(
            f"{args.lens}: {int(lost.sum())} ray(s) reach the image with non-finite positions "
            f"in {np.dtype(dtype).name} (first: ray {first}); the lens or ray values overflow "
            f"it (try --x64)"
        )
    with atomic_paths(out) as tmp:
        np.savez(
            tmp,
            positions=positions,
            directions=np.asarray(res.directions),
            status=code,
            surface=np.asarray(res.surface),
            optical_path=np.asarray(res.optical_path),
            origins=np.asarray(rays.origins),
            input_directions=np.asarray(rays.directions),
        )
    counts = np.bincount(code, minlength=len(status.NAMES))
    summary = ", ".join(f"{status.NAMES[i]} {int(c)}" for i, c in enumerate(counts) if c)
    print(
        f"traced {rays.count} rays through {lens.num_surfaces} surfaces in {elapsed:.3f} s "
        f"(incl. compilation): {summary}; wrote {out}"
    )
    if ok.any():
        xy = positions.astype(np.float64)[ok, :2]
        centroid = xy.mean(0)
        rms = np.sqrt(np.mean(np.sum((xy - centroid) ** 2, 1)))
        print(
            f"  image plane z = {image_z:.4f} mm: centroid ({centroid[0]:.5f}, "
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
    problems = _problem(pathlib.Path(args.out).suffix.lower() == ".png",
                        "-o must name a .png file", args.out)  # fmt: skip
    problems += _problem(1 <= args.rays <= DRAW_RAYS_MAX,
                         f"--rays must be >= 1 and at most {DRAW_RAYS_MAX}", args.rays)  # fmt: skip
    problems += _in_range("--dpi", args.dpi, *DPI_RANGE)
    if problems:
        return _usage("draw", problems)
    from jaxbokeh.io import atomic_paths, check_output_file

    out = check_output_file(args.out, "-o")  # before any work
    import jax

    _compile_cache(args.compile_cache)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxbokeh.io import MatplotlibMissing, lens_figure, load_prescription
    from jaxbokeh.lens import lens_from_prescription
    from jaxbokeh.trace import focus

    dtype = jnp.float64 if args.x64 else jnp.float32
    pres = load_prescription(args.lens)
    lens = lens_from_prescription(pres, dtype)
    image_distance = pres.surfaces[-1].thickness
    if args.focus != "none":
        px, _ = _first_order64(pres, 587.5618)
        if not math.isfinite(px["bfl"]):
            raise InputError(
                f"{args.lens}: --focus {args.focus}: the paraxial focus is at infinity (EFL "
                f"{px['efl']:g} mm, an afocal lens); use --focus none"
            )
        if args.focus == "paraxial":  # the float64 BFL
            image_distance = px["bfl"]
            lens = lens.with_image_distance(jnp.asarray(image_distance, dtype))
        else:
            lens = focus(lens, method=args.focus)
            image_distance = float(lens.thickness[-1])
            if not math.isfinite(image_distance):
                raise InputError(f"{args.lens}: --focus rms: no finite best focus found")
    try:
        fig = lens_figure(lens, args.fields, n_rays=args.rays)
    except MatplotlibMissing as e:
        print(f"jaxbokeh: error: {e}", file=sys.stderr)
        return 1
    width, height = (float(v) * args.dpi for v in fig.get_size_inches())
    if width * height > FIGURE_PIXELS_MAX:
        raise InputError(
            f"{out}: --dpi {args.dpi}: the figure would be {width:.0f} x {height:.0f} pixels; "
            f"the limit is {FIGURE_PIXELS_MAX / 1e6:g} megapixels"
        )
    with atomic_paths(out) as tmp:
        fig.savefig(tmp, dpi=args.dpi, bbox_inches="tight", format="png")
    print(f"wrote {out} (image plane {image_distance:.4f} mm after the last vertex)")
    return 0


def _cmd_convert(args) -> int:
    import yaml

    from jaxbokeh.io import (
        atomic_paths,
        check_output_file,
        load_prescription,
        prescription_to_mapping,
    )

    problems = _problem(pathlib.Path(args.out).suffix.lower() in (".yaml", ".yml"),
                        "OUT must be a .yaml file", args.out)  # fmt: skip
    if problems:
        return _usage("convert", problems)
    out = check_output_file(args.out, "OUT")  # before reading the lens
    pres = load_prescription(args.lens)
    data = prescription_to_mapping(pres)
    data["source"] = {"converted_from": str(args.lens)}
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    with atomic_paths(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    print(f"wrote {out} ({len(pres.surfaces)} surfaces)")
    return 0


def _add_compile_cache(parser) -> None:
    parser.add_argument(
        "--compile-cache", action="store_true",
        help="keep XLA's compiled programs in <cache dir>/xla for later runs (also: "
        "JAXBOKEH_COMPILE_CACHE=1)",
    )  # fmt: skip


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jaxbokeh", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="lens summary and paraxial first-order data")
    info.add_argument(
        "lens", nargs="?", default=str(DEFAULT_LENS), help="lens file: YAML or Zemax .zmx"
    )
    info.add_argument(
        "--json", action="store_true",
        help="print strict JSON (keys efl, bfl, fno, ... in mm; an infinite value is null)",
    )  # fmt: skip
    info.add_argument(
        "--x64", action="store_true",
        help="tune (--tune) for float64 traces; first-order data is always float64",
    )  # fmt: skip
    info.add_argument("--wavelength-nm", type=float, default=587.5618, help=WAVELENGTH_HELP)
    info.add_argument(
        "--object-distance",
        type=float,
        default=math.inf,
        metavar="MM",
        help="object distance before the first vertex in mm: > 0, or inf (default)",
    )
    info.add_argument(
        "--tune",
        action="store_true",
        help="also choose each asphere's iteration count for 1/1000 of the pixel pitch",
    )
    info.add_argument(
        "--pixel-pitch-um", type=float, default=4.0, help="sensor pixel pitch, > 0 (default 4.0)"
    )
    _add_compile_cache(info)
    info.set_defaults(func=_cmd_info)
    tr = sub.add_parser("trace", help="trace rays to the image plane and save them (.npz)")
    tr.add_argument("lens", help="lens file: YAML or Zemax .zmx")
    tr.add_argument(
        "--rays",
        help=".npz (origins, directions) or .csv (x,y,z,dx,dy,dz) in mm: at most "
        f"{GRID_MAX}^2 rows, every |value| <= 1e6",
    )
    tr.add_argument(
        "--grid", type=int,
        help=f"N: an N x N collimated beam filling the entrance pupil, 1 <= N <= {GRID_MAX} "
        "(about 160 bytes a ray in float32, 256 with --x64)",
    )  # fmt: skip
    tr.add_argument(
        "--field-deg", type=float, default=0.0,
        help="field angle of --grid in degrees, within (-90, 90) (default 0)",
    )  # fmt: skip
    tr.add_argument(
        "--out", required=True,
        help="output .npz: positions, directions, status, ... (checked writable first, "
        "written atomically)",
    )  # fmt: skip
    tr.add_argument("--x64", action="store_true", help="trace in float64 (default float32)")
    tr.add_argument("--wavelength-nm", type=float, default=587.5618, help=WAVELENGTH_HELP)
    tr.add_argument(
        "--focus", action="store_true",
        help="move the image plane to the paraxial focus (float64; an afocal lens is an error)",
    )  # fmt: skip
    tr.add_argument(
        "--iterations",
        type=int,
        default=None,
        help=f"false-position evaluations per asphere, 0..{ITERATIONS_MAX} (default 2 in "
        "float32, 4 with --x64)",
    )
    tr.add_argument(
        "--solver",
        choices=SOLVER_NAMES,
        default=None,
        help="aspheric root finder (default false_position; newton_vertex needs no bracket)",
    )
    tr.add_argument("--illinois", action="store_true", help="same as --solver illinois")
    tr.add_argument(
        "--pixel-pitch-um",
        type=float,
        default=4.0,
        help="sensor pixel pitch, > 0; without --solver/--iterations each asphere's iteration "
        "count is chosen for 1/1000 of it at the image (default 4.0)",
    )
    tr.add_argument(
        "--no-tune", action="store_true", help="use the default iteration counts (2 / 4)"
    )
    tr.add_argument(
        "--no-cache", action="store_true",
        help="tune again instead of reading the counts chosen before from the tuning cache "
        "($JAXBOKEH_CACHE_DIR, else $XDG_CACHE_HOME/jaxbokeh or ~/.cache/jaxbokeh; safe to "
        "delete)",
    )  # fmt: skip
    _add_compile_cache(tr)
    tr.set_defaults(func=_cmd_trace)
    dr = sub.add_parser("draw", help="lens cross-section with meridional ray fans (.png)")
    dr.add_argument("lens", help="lens file: YAML or Zemax .zmx")
    dr.add_argument("-o", "--out", required=True, help="output .png (written atomically)")
    dr.add_argument(
        "--fields",
        type=_parse_fields,
        default=None,
        help="field angles in degrees, e.g. 0,10,20 (default: 0, 1/2 and 1 x a paraxial "
        "estimate of the half field from the clear apertures)",
    )
    dr.add_argument(
        "--rays", type=int, default=11,
        help=f"rays per meridional fan, 1..{DRAW_RAYS_MAX} (default 11)",
    )  # fmt: skip
    dr.add_argument("--x64", action="store_true", help="trace in float64 (default float32)")
    dr.add_argument(
        "--focus",
        choices=("paraxial", "rms", "none"),
        default="paraxial",
        help="image plane at the paraxial or best-RMS focus (object at infinity), or none: "
        "the data sheet's image distance (default paraxial)",
    )
    dr.add_argument(
        "--dpi", type=int, default=130,
        help=f"{DPI_RANGE[0]}..{DPI_RANGE[1]}, and at most {FIGURE_PIXELS_MAX // 10**6} "
        "megapixels in all (default 130)",
    )  # fmt: skip
    _add_compile_cache(dr)
    dr.set_defaults(func=_cmd_draw)
    cv = sub.add_parser("convert", help="write a lens (.zmx or .yaml) as our YAML data sheet")
    cv.add_argument("lens", help="input lens: Zemax .zmx (UTF-16 or UTF-8) or YAML")
    cv.add_argument("out", help="output .yaml (checked writable first, written atomically)")
    cv.set_defaults(func=_cmd_convert)
    from jaxbokeh._cli_glass import add_glass_parser

    add_glass_parser(sub)
    from jaxbokeh._cli_render import add_render_parser

    add_render_parser(sub)
    from jaxbokeh._cli_fit import add_fit_parser

    add_fit_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as e:
        print(f"jaxbokeh: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
