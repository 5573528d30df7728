"""Latency of the `jaxbokeh` command as a new user meets it: wall clock of a fresh process,
Python and JAX start-up included (issue 15, goal 4).

Commands (each `python -m jaxbokeh.cli ...` in a subprocess, its output discarded):

* `help`: `jaxbokeh --help`;
* `info`: `jaxbokeh info LENS` (first-order data);
* `trace_10`: `jaxbokeh trace LENS --rays R.npz` with 10 rays (an on-axis fan), tuning on;
* `trace_512`: `jaxbokeh trace LENS --grid 512` (262144 rays), tuning on;
* `render`: `jaxbokeh render` of the default bokeh config (optional).

Variants, by the state of the user cache (`JAXBOKEH_CACHE_DIR`, a temporary folder):

* `cold`: an empty cache for every run (the trace tunes its iteration counts);
* `tune cache`: the tuned counts already cached (one untimed run before);
* `tune + XLA cache`: also `--compile-cache`, its compiled programs already cached;
* `baseline`: the commit `baseline` (its `jaxbokeh/` from `git archive`, first on
  PYTHONPATH) with an empty cache, for the commands in `baseline_commands`.

Every (command, variant) runs once per round, `repeats` rounds in alternation, so that
load on the shared machine falls on all alike; the table gives the median and the range.

    python experiments/bench_cli.py [configs/experiments/bench_cli.yaml] [--out DIR]

Writes bench_cli.json and bench_cli.md into `out_dir` (or DIR).
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import common
import numpy as np

DEFAULTS = dict(
    lens="sony_fe55_f1.8_za_US20150092100_ex1", commands=["help", "info", "trace_10",
    "trace_512"], variants=["cold", "tune cache", "tune + XLA cache"], repeats=3,
    baseline=None, baseline_commands=["help", "info"], timeout_s=300,
)  # fmt: skip
GOALS_S = {"help": 0.5, "info": 2.0, "trace_10": 5.0, "trace_512": 10.0}
COMPILING = {"trace_10", "trace_512", "render"}  # the commands with --compile-cache
TUNING = {"trace_10", "trace_512"}


def _argv(command: str, lens: str, work: str) -> list[str]:
    out = os.path.join(work, "out.npz")
    return {
        "help": ["--help"],
        "info": ["info", lens],
        "trace_10": ["trace", lens, "--rays", os.path.join(work, "rays10.npz"), "--out", out],
        "trace_512": ["trace", lens, "--grid", "512", "--out", out],
        "render": ["render", "--out", os.path.join(work, "renders"), "--no-progress"],
    }[command]


def _fan(path: str, n: int = 10) -> None:
    """n rays parallel to the axis, across 80% of a 6 mm radius, starting at z = -5 mm."""
    y = np.linspace(-0.8, 0.8, n) * 6.0
    o = np.stack([np.zeros(n), y, np.full(n, -5.0)], -1)
    d = np.broadcast_to([0.0, 0.0, 1.0], o.shape)
    np.savez(path, origins=o, directions=d)


def _run(argv, cache: str, timeout: float, pythonpath: str | None = None) -> float:
    """Wall seconds of `python -m jaxbokeh.cli ARGV`, run in the cache's parent folder (a
    checkout as the working directory would shadow PYTHONPATH)."""
    env = dict(os.environ, JAXBOKEH_CACHE_DIR=cache)
    env.pop("JAXBOKEH_COMPILE_CACHE", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "jaxbokeh.cli", *argv], env=env,
                          cwd=os.path.dirname(cache), capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"jaxbokeh {' '.join(argv)}: exit {done.returncode}: "
                           f"{done.stderr[-2000:]}")  # fmt: skip
    return seconds


def _baseline_tree(commit: str, into: str) -> str | None:
    """`commit`'s jaxbokeh/ unpacked under `into`, or None (not found)."""
    archive = subprocess.run(["git", "-C", str(common.ROOT), "archive", commit, "jaxbokeh"],
                             capture_output=True)  # fmt: skip
    if archive.returncode != 0:
        common.log(f"baseline {commit}: {archive.stderr.decode().strip()} (skipped)")
        return None
    os.makedirs(into, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", into], input=archive.stdout, check=True)
    return into


def _cases(cfg, work):
    """[(command, variant, argv, cache dir or None for a fresh one, PYTHONPATH)]."""
    lens = str(common.lens_file(cfg["lens"]))
    cases = []
    for command in cfg["commands"]:
        argv = _argv(command, lens, work)
        for variant in cfg["variants"]:
            if variant != "cold" and command not in COMPILING | TUNING:
                continue  # nothing cached: the same as cold
            if variant == "tune + XLA cache" and command not in COMPILING:
                continue
            extra = ["--compile-cache"] if variant == "tune + XLA cache" else []
            cache = None if variant == "cold" else os.path.join(work, variant.replace(" ", "_"))
            cases.append((command, variant, argv + extra, cache, None))
    if cfg["baseline"]:
        tree = _baseline_tree(cfg["baseline"], os.path.join(work, "baseline"))
        for command in cfg["baseline_commands"] if tree else ():
            cases.append((command, f"baseline {cfg['baseline']}", _argv(command, lens, work),
                          None, tree))  # fmt: skip
    return cases


def main() -> None:
    run = common.start("bench_cli", DEFAULTS, doc=__doc__)
    cfg = run.config
    work = tempfile.mkdtemp(prefix="bench_cli_")
    try:
        _fan(os.path.join(work, "rays10.npz"))
        cases = _cases(cfg, work)
        for command, variant, argv, cache, path in cases:
            if cache is not None:  # warm it, untimed
                common.log(f"warming {command} ({variant})")
                _run(argv, cache, cfg["timeout_s"], path)
        times = {(c, v): [] for c, v, *_ in cases}
        loads = []
        for r in range(cfg["repeats"]):
            for command, variant, argv, cache, path in cases:
                fresh = tempfile.mkdtemp(dir=work) if cache is None else cache
                loads.append(common.load_average())
                seconds = _run(argv, fresh, cfg["timeout_s"], path)
                times[command, variant].append(seconds)
                common.log(f"round {r + 1}: {command:10s} {variant:18s} {seconds:7.2f} s")
                if cache is None:
                    shutil.rmtree(fresh, ignore_errors=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    rows = [
        dict(command=c, variant=v, runs_s=t, median_s=statistics.median(t), min_s=min(t),
             max_s=max(t), goal_s=GOALS_S.get(c))
        for (c, v), t in times.items()
    ]  # fmt: skip
    run.write_json("bench_cli.json", dict(meta=run.metadata(load_avg_runs=loads), config=cfg,
                                          rows=rows))  # fmt: skip
    lines = [
        "# `jaxbokeh` command latency (experiments/bench_cli.py)",
        "",
        f"Lens {cfg['lens']}; wall clock of a fresh `python -m jaxbokeh.cli` process "
        f"(start-up included), {cfg['repeats']} rounds in alternation; load average "
        f"{min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} cores during the runs.",
        "",
        *common.table(
            ["command", "variant", "median s", "range s", "goal s"],
            [(r["command"], r["variant"], f"{r['median_s']:.2f}",
              f"{r['min_s']:.2f}-{r['max_s']:.2f}",
              "" if r["goal_s"] is None else f"< {r['goal_s']:g}") for r in rows],
            right=3,
        ),  # fmt: skip
        "",
        "cold: an empty user cache every run (trace tunes its counts); tune cache: the counts "
        "read back from the cache; tune + XLA cache: also `--compile-cache` with the compiled "
        "programs cached; baseline: that commit's package, an empty cache.",
    ]
    run.write_markdown("bench_cli.md", lines)
    common.log(f"wrote {run.path('bench_cli.json')} and bench_cli.md in {run.seconds():.0f} s")


if __name__ == "__main__":
    main()
