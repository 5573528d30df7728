"""Smoke test of experiments/bench_trace.py's core at a tiny size (structure, not speed)."""

from __future__ import annotations

import importlib.util
import json
import math
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _bench():
    path = ROOT / "experiments" / "bench_trace.py"
    spec = importlib.util.spec_from_file_location("bench_trace", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_bench_core_tiny(tmp_path):
    bench = _bench()
    cfg = bench.load_config()  # the shipped config must parse
    cfg.update(
        lenses=["us8427765_ex1_compact_f2.1"], sizes=[8], dtypes=["float32"], repeats=2,
        optiland=False,
    )  # fmt: skip
    result = bench.run_benchmark(cfg, log=lambda line: None)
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
    assert {"jax", "devices", "date_utc", "x64"} <= set(result["meta"])
    bench.write_outputs(result, tmp_path / "b.json", tmp_path / "b.md")
    assert json.loads((tmp_path / "b.json").read_text())["rows"][0]["lens"] == cfg["lenses"][0]
    assert (tmp_path / "b.md").read_text().count("| us8427765_ex1_compact_f2.1 |") == 2


def _pareto():
    path = ROOT / "experiments" / "solver_pareto.py"
    spec = importlib.util.spec_from_file_location("solver_pareto", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_solver_pareto_tiny(tmp_path):
    pareto = _pareto()
    cfg = pareto.load_config()  # the shipped config must parse
    cfg.update(
        lenses=["us8427765_ex1_compact_f2.1"], grid=6, field_fractions=[0.0, 1.0],
        dtypes=["float32"], methods={"false_position": ["false_position", "sphere"]},
        iterations=[1, 2], repeats=2, trace_repeats=0, reference_bisections=40,
    )  # fmt: skip
    result = pareto.run_study(cfg, log=lambda line: None)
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
    names = ("p.json", "p.md", "p.png", "h.png")  # matplotlib is a dependency
    paths = [tmp_path / n for n in names]
    pareto.write_outputs(result, *paths)
    assert json.loads(paths[0].read_text())["claim"][0]["iterations"] == 2
    assert "| false_position | float32 | 2 |" in paths[1].read_text()
    assert all(p.stat().st_size > 0 for p in paths)
