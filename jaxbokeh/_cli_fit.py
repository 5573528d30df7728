"""`jaxbokeh fit CONFIG.yaml [--out DIR] [--target FILE] [--max-steps N]`: fit a scene and its
observation model to a photograph; writes params.json, the fitted render config, the model
and residual images and the figures (`jaxbokeh.io.write_fit_outputs`)."""

from __future__ import annotations

import pathlib
import sys
import time

# exit statuses of `jaxbokeh fit` (stated in --help)
EXIT_CONVERGED = 0
EXIT_INPUT = 1  # a bad config, target or output place (one error message), as every command
EXIT_USAGE = 2  # a bad command line (argparse, --max-steps out of range)
EXIT_STEP_LIMIT = 3  # stopped at its iteration limit: outputs written, last state
EXIT_DIVERGED = 4  # diverged or failed otherwise: outputs written, last state

# `jaxbokeh.io.MAX_STEPS_MAX`, named here so that --help imports no JAX (tests/test_cli_fit.py
# checks that the two agree)
STEPS_MAX = 100_000
OUTPUTS = "params.json, fitted_render.yaml, model.exr/.png, residual.exr/.png, fit.png, loss.png"

EXIT_HELP = (
    f"exit status: {EXIT_CONVERGED} converged; {EXIT_INPUT} bad input (config, target, --out: "
    f"one error naming the file, key and value); {EXIT_USAGE} bad command line; "
    f"{EXIT_STEP_LIMIT} stopped at its iteration limit; {EXIT_DIVERGED} diverged or failed. "
    f"With {EXIT_STEP_LIMIT} and {EXIT_DIVERGED} the outputs still hold the last state."
)


def add_fit_parser(sub) -> None:
    f = sub.add_parser(
        "fit", help="fit a scene to a photograph (least squares on the differentiable render)",
        description="Fit the free parameters of a fit config (YAML: render, target, "
        "observation, free, solver, schedule; see jaxbokeh.io.load_fit_config) to its "
        f"target image, and write {OUTPUTS} into --out.",
        epilog=EXIT_HELP,
    )  # fmt: skip
    f.add_argument("config", help="fit config (YAML)")
    f.add_argument(
        "--out", default=None,
        help="output directory (default ./fits/<config stem>), checked writable before the "
        "fit; every file is written atomically, all together",
    )  # fmt: skip
    f.add_argument(
        "--target", default=None, metavar="FILE",
        help="the image to fit instead of the config's target.file (relative to the cwd)",
    )  # fmt: skip
    f.add_argument(
        "--max-steps", type=int, default=None, metavar="N",
        help=f"solver steps per stage, 1..{STEPS_MAX} (default: the config's max_steps)",
    )  # fmt: skip
    f.add_argument("--x64", action="store_true", help="render and fit in float64 (default float32)")
    f.add_argument("--no-progress", action="store_true", help="no progress bar")
    from jaxbokeh.cli import _add_compile_cache

    _add_compile_cache(f)
    f.set_defaults(func=_cmd_fit)


def _cmd_fit(args) -> int:
    from jaxbokeh.cli import _compile_cache, _in_range, _usage

    problems = _in_range("--max-steps", args.max_steps, 1, STEPS_MAX)
    if problems:
        return _usage("fit", problems)
    import jax

    _compile_cache(args.compile_cache)
    if args.x64:
        jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from jaxbokeh.io import fit_output_paths, load_fit_config, load_fit_scene, write_fit_outputs

    config = load_fit_config(args.config, target=args.target, max_steps=args.max_steps)
    out = args.out or pathlib.Path("fits") / pathlib.Path(args.config).stem
    fit_output_paths(out)  # a writable place, before any work
    scene = load_fit_scene(config, jnp.float64 if args.x64 else jnp.float32)
    t0 = time.perf_counter()
    bar = None if args.no_progress else _ProgressBar(config.spec)
    try:
        result = _run(config, scene, bar)
    except ValueError as e:  # a check of the fit (a shape, a path): one line, naming the config
        print(f"jaxbokeh: error: {config.path}: {e}", file=sys.stderr)
        return EXIT_INPUT
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    write_fit_outputs(out, result, config)
    _print_summary(config, result, seconds, out)
    return exit_status(result)


def _run(config, scene, progress):
    from jaxbokeh.fitting import fit

    t = config.target
    return fit(scene, t.pixels, config.spec, mask=t.mask, target_pitch_mm=t.pitch_mm,
               target_centre_px=t.centre_px, progress=progress)  # fmt: skip


def exit_status(result) -> int:
    """0 converged; 3 stopped at the iteration limit (reason "max_steps"); 4 otherwise
    (reason "diverged", or any other failure)."""
    if result.converged:
        return EXIT_CONVERGED
    return EXIT_STEP_LIMIT if str(result.reason) == "max_steps" else EXIT_DIVERGED


def _print_summary(config, result, seconds: float, out) -> None:
    state = "converged" if result.converged else f"NOT converged: {result.reason}"
    print(f"fit {config.path.name} to {config.target.file.name}: {state}; {result.steps} "
          f"steps, {seconds:.1f} s; chi2/dof {result.chi2_dof:.4g}, SSIM "
          f"{result.ssim:.4f}")  # fmt: skip
    for name in result.names:
        v, s = result.values[name], result.stderr.get(name, float("inf"))
        err = f"+- {s:.3g}" if s == s and s != float("inf") else "(not determined)"
        print(f"  {name} = {v:.6g} {err}")
    if result.degenerate:
        print(f"  rank {result.rank} of {len(result.names)}: {len(result.degenerate)} "
              f"combination(s) not determined by the data (params.json: degenerate)")  # fmt: skip
    print(f"wrote {out}/params.json and the images and figures beside it")


class _ProgressBar:
    """A progress callback for `fit`: one updating line on stderr per stage (the start of a
    multi-start fit, the stage, the step of the stage's limit, loss, step norm, time)."""

    def __init__(self, spec):
        self.stages, self.starts = spec.schedule, spec.starts
        self.where = None
        self.t0 = time.perf_counter()

    def __call__(self, info: dict) -> None:
        stage, start = int(info.get("stage", 0)), int(info.get("start", 0))
        if self.where is not None and (start, stage) != self.where:
            sys.stderr.write("\n")
        self.where = (start, stage)
        n = len(self.stages)
        limit = self.stages[stage].max_steps if 0 <= stage < n else "?"
        head = f"start {start + 1}/{self.starts}  " if self.starts > 1 else ""
        sys.stderr.write(
            f"\r  {head}stage {stage + 1}/{n or 1}  step {int(info.get('step', 0))}/{limit}"
            f"  loss {float(info.get('loss', float('nan'))):.6g}"
            f"  step norm {float(info.get('step_norm', float('nan'))):.3g}"
            f"  {time.perf_counter() - self.t0:.1f} s   "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.where is not None:
            sys.stderr.write("\n")
            sys.stderr.flush()
