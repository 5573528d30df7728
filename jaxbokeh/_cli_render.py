"""`jaxbokeh render CONFIG.yaml [--out DIR] [--rays N] [--x64]`: a bokeh texture (EXR + PNG)."""

from __future__ import annotations

import pathlib
import sys
import time

from jaxbokeh.io import RAYS_MAX, RAYS_MIN

DEFAULT_RENDER = (
    pathlib.Path(__file__).resolve().parent.parent / "configs" / "bokeh" / "sony_fe55_on_axis.yaml"
)


def add_render_parser(sub) -> None:
    r = sub.add_parser("render", help="render a bokeh texture from a YAML config (EXR + PNG)")
    r.add_argument(
        "config", nargs="?", default=str(DEFAULT_RENDER),
        help="render config (default: configs/bokeh/sony_fe55_on_axis.yaml)",
    )  # fmt: skip
    r.add_argument(
        "--out", default="renders",
        help="output directory (default ./renders), checked writable before rendering; "
        "<name>.exr, .png and .json are written atomically, all three or none",
    )  # fmt: skip
    r.add_argument(
        "--rays", type=int, default=None,
        help=f"entrance grid side N (N^2 rays), {RAYS_MIN}..{RAYS_MAX} (default: the config's)",
    )  # fmt: skip
    r.add_argument("--x64", action="store_true", help="render in float64 (default float32)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    from jaxbokeh.cli import _add_compile_cache

    _add_compile_cache(r)
    r.set_defaults(func=_cmd_render)


def _cmd_render(args) -> int:
    from jaxbokeh.cli import _compile_cache, _in_range, _usage

    if args.rays is not None:
        total = f"{float(args.rays) ** 2:.3g} rays; the limit is {RAYS_MAX**2:.3g}"
        problems = _in_range("--rays", args.rays, RAYS_MIN, RAYS_MAX, total)
        if problems:
            return _usage("render", problems)
    import jax

    _compile_cache(args.compile_cache)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np

    from jaxbokeh.io import (
        InputError,
        load_render_config,
        output_paths,
        scene_from_config,
        write_render,
    )
    from jaxbokeh.scene import render_scene

    cfg = load_render_config(args.config, rays=args.rays)
    output_paths(cfg, args.out)  # a writable place inside --out, before any work
    try:
        scene = scene_from_config(cfg, jnp.float64 if args.x64 else jnp.float32)
        t0 = time.perf_counter()
        bar = None if args.no_progress else _progress_bar()
        image, info = render_scene(scene, progress=bar)
        image = np.asarray(image, np.float32)
        seconds = time.perf_counter() - t0
    except InputError:
        raise
    except ValueError as e:  # a check deeper down: still one line, naming the config
        print(f"jaxbokeh: error: {cfg.path}: {e}", file=sys.stderr)
        return 1
    summary = write_render(scene, image, info, args.out, seconds)
    s = summary
    print(
        f"rendered {cfg.name}: {cfg.rays}^2 rays, {s['sensor_pixels'][0]}x{s['sensor_pixels'][1]}"
        f" px of {1e3 * s['sensor_pitch_mm']:.3g} um, flux {s['flux']:.6g}, "
        f"{100 * s['nonzero_fraction']:.1f}% of pixels lit, {s['seconds']:.2f} s"
    )
    print(f"wrote {s['exr']}, {s['png']}")
    return 0


def _progress_bar(min_blocks: int = 5):
    """A progress callback for `render_scene`: a bar on stderr once there are at least
    `min_blocks` blocks of rays (short renders print nothing)."""

    def show(done: int, total: int, elapsed: float) -> None:
        if total < min_blocks:
            return
        width = 30
        filled = int(width * done / total)
        eta = elapsed / done * (total - done)
        bar = "#" * filled + "-" * (width - filled)
        sys.stderr.write(f"\r  [{bar}] {done}/{total} blocks, {elapsed:.1f} s, eta {eta:.1f} s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show
