"""The experiment scripts as entry points: smoke runs (structure of the outputs, not speed).

`python experiments/NAME.py CONFIG --out DIR` at the tiny sizes of
`configs/experiments/smoke/`: bench_trace and solver_pareto in the default run, every
script in the slow set. (That they use the public API only and load nothing by file path
is tests/test_imports.py.)
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "experiments"
SMOKE = ROOT / "configs" / "experiments" / "smoke"
SCRIPTS = sorted(p.stem for p in EXPERIMENTS.glob("*.py") if p.stem != "common")
# the entry points (`python experiments/NAME.py [CONFIG]`): those started by common.start
ENTRY = [s for s in SCRIPTS if "common.start(" in (EXPERIMENTS / f"{s}.py").read_text()]
# entry points without a smoke run, and why
NO_SMOKE = {"compare_renders": "renders every bokeh config at two commits (a git worktree)"}
SMOKED = [s for s in ENTRY if s not in NO_SMOKE]
# smoke runs with their own test below (checking their outputs): not run a second time
OWN_TEST = {"bench_trace", "solver_pareto", "bench_cli", "bench_raster", "bench_scale"}


def _experiment(name: str, config: pathlib.Path, out: pathlib.Path, timeout=600):
    env = dict(os.environ, PYTHONHASHSEED="0")
    cmd = [sys.executable, str(EXPERIMENTS / f"{name}.py"), str(config), "--out", str(out)]
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done


def test_every_script_has_a_config_and_a_smoke_config():
    assert OWN_TEST <= set(SMOKED)
    for name in OWN_TEST:  # each is smoked by a test of its own
        assert f"def test_{name}_smoke(" in pathlib.Path(__file__).read_text(), name
    assert {"bench_trace", "solver_pareto", "solver_stress"} <= set(ENTRY)
    for name in ENTRY:
        assert (ROOT / "configs" / "experiments" / f"{name}.yaml").is_file(), name
    for name in SMOKED:
        assert (SMOKE / f"{name}.yaml").is_file(), name


def test_bench_trace_smoke(tmp_path):
    _experiment("bench_trace", SMOKE / "bench_trace.yaml", tmp_path)
    result = json.loads((tmp_path / "bench_trace.json").read_text())
    rows = result["rows"]
    assert [(r["mode"], r["dtype"], r["rays"]) for r in rows] == [
        ("forward", "float32", 64),
        ("value_and_grad", "float32", 64),
    ]
    for r in rows:
        assert r["surfaces"] == 11 and r["engine"] == "jaxbokeh" and len(r["runs_s"]) == 2
        assert r["median_s"] > 0 and r["first_call_s"] > 0 and r["compile_s"] >= 0
        assert math.isfinite(r["rays_surfaces_per_s"]) and r["rays_surfaces_per_s"] > 0
        assert 0 < r["valid_fraction"] <= 1
    meta = result["meta"]
    assert {"jax", "devices", "date_utc", "x64", "git_commit", "cpu", "load_avg"} <= set(meta)
    assert rows[0]["lens"] == "us8427765_ex1_compact_f2.1"
    assert (tmp_path / "bench_trace.md").read_text().count("| us8427765_ex1_compact_f2.1 |") == 2


def test_solver_pareto_smoke(tmp_path):
    _experiment("solver_pareto", SMOKE / "solver_pareto.yaml", tmp_path)
    result = json.loads((tmp_path / "solver_pareto.json").read_text())
    rows = [r for r in result["rows"] if r["scope"] == "all"]
    assert [(r["method"], r["dtype"], r["iterations"]) for r in rows] == [
        ("false_position", "float32", 1),
        ("false_position", "float32", 2),
    ]
    for r in rows:
        assert r["rays"] > 0 and r["ns_per_ray_surface"] > 0
        assert r["ok"] + r["not_converged"] + r["not_bracketed"] == r["rays"]
        assert r["dz_all_max"] < 1e-5  # float32 false position reaches the hit
    assert result["surfaces"][0]["float32_check"]["max_vs_reference_tracer_mm"] < 1e-9
    assert [h["counts"] for h in result["histogram"]][0].keys() == {"1", "2", "never"}
    assert result["claim"][0]["iterations"] == 2
    assert "| false_position | float32 | 2 |" in (tmp_path / "solver_pareto.md").read_text()
    for name in ("solver_pareto.png", "solver_iterations_hist.png"):  # matplotlib is required
        assert (tmp_path / name).stat().st_size > 0


def test_bench_cli_smoke(tmp_path):
    _experiment("bench_cli", SMOKE / "bench_cli.yaml", tmp_path)
    result = json.loads((tmp_path / "bench_cli.json").read_text())
    rows = result["rows"]
    assert [(r["command"], r["variant"]) for r in rows] == [("help", "cold"), ("info", "cold")]
    for r in rows:
        assert len(r["runs_s"]) == 1 and 0 < r["min_s"] <= r["median_s"] <= r["max_s"]
    assert [r["goal_s"] for r in rows] == [0.5, 2.0]
    assert "| info | cold |" in (tmp_path / "bench_cli.md").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("name", [s for s in SMOKED if s not in OWN_TEST])
def test_every_script_runs_its_smoke_config(name, tmp_path):
    _experiment(name, SMOKE / f"{name}.yaml", tmp_path)
    assert any(tmp_path.iterdir()), f"{name} wrote nothing"


@pytest.mark.slow
def test_bench_raster_smoke(tmp_path):
    _experiment("bench_raster", SMOKE / "bench_raster.yaml", tmp_path)
    result = json.loads((tmp_path / "bench_raster.json").read_text())
    (row,) = result["rows"]
    assert (row["lens"], row["rays"], row["sensor_pixels"]) == ("sony_fe55", 64, [512, 512])
    assert len(row["trace_runs_s"]) == len(row["raster_runs_s"]) == result["repeat"] == 1
    assert row["trace_s"] > 0 and row["raster_s"] > 0 and 0 < row["passed"] <= 64 * 64
    assert row["ratio"] == pytest.approx(row["raster_s"] / row["trace_s"])
    assert row["flux"] > 0 and row["min_pixel"] > -1e-9 * row["flux"]
    assert len(result["meta"]["devices"]) == 2  # the config's cpu_devices
    assert "| sony_fe55 | 64^2 | 512x512 |" in (tmp_path / "bench_raster.md").read_text()


@pytest.mark.slow
def test_bench_scale_smoke(tmp_path):
    _experiment("bench_scale", SMOKE / "bench_scale.yaml", tmp_path)
    result = json.loads((tmp_path / "bench_scale.json").read_text())
    rows = result["rows"]
    assert [r["devices"] for r in rows] == [1, 2] and result["rays"] == 96
    for r in rows:
        assert r["blocks"] == 5 and r["wall_s"] > 0 and r["peak_rss_mib"] > 0
        assert r["bitwise_equal_to_first"] and r["max_ulps_from_first"] == 0
        assert r["flux"] == rows[0]["flux"] > 0
    assert "| 2 | 5 |" in (tmp_path / "bench_scale.md").read_text()
