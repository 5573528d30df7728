"""Tolerance-driven iteration counts (`jb.tune_lens`): the tuned trace meets its image
tolerance against a float64 reference, uses no more iterations than needed, switches
negligible aspheres to their conic, and is what the CLI traces with by default."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.cli import main

LENS = "nikon_z14-30_f4_JP2019008031_ex1.yaml"  # the steepest shipped aspheres

pytestmark = pytest.mark.slow  # each tuning traces ~2000 rays several times (5-20 s)


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("JAXBOKEH_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def nikon64(lens_dir):
    lens = jb.load_lens(lens_dir / LENS, jnp.float64)
    rays = jb.collimated_grid(lens, 24, 25.0, dtype=jnp.float64)
    ref = jb.trace(lens, rays, jb.Bisection(60))
    return lens, rays, ref


def test_tuned_float64_trace_meets_the_image_tolerance(nikon64):
    lens, rays, ref = nikon64
    tuned, report = jb.tune_lens(lens, pixel_pitch_mm=0.004)
    assert report.image_tolerance == pytest.approx(4e-6) and tuned.tuned
    counts = {c.surface: c.iterations for c in report.surfaces}
    assert set(counts) == set(np.nonzero(np.asarray(lens.aspheric))[0])
    # fewer evaluations than the float64 default of 4, and each count is within tolerance
    assert all(1 <= k < 4 for k in counts.values()), counts
    assert all(c.max_error <= c.tolerance for c in report.surfaces)
    res = jb.trace(tuned, rays)  # the lens's own per-surface counts and tolerances
    np.testing.assert_array_equal(np.asarray(res.status), np.asarray(ref.status))
    ok = np.asarray(ref.valid)
    assert ok.sum() > 150
    err = np.abs(np.asarray(res.positions - ref.positions))[ok].max()
    assert err <= report.image_tolerance, err


def test_each_count_is_the_smallest_that_meets_the_tolerance(nikon64):
    """Per asphere, one iteration fewer than chosen either misses its tolerance or leaves
    some sample ray failing the convergence test; the reported error at the choice is
    what a trace with those counts gives on the surface (float64, a tight tolerance)."""
    lens, rays, _ = nikon64
    tuned, report = jb.tune_lens(lens, image_tolerance=1e-9)
    for c in report.surfaces:
        k = c.iterations
        assert c.errors[k - 1] <= c.tolerance and c.converged[k - 1]
        if k > 1:
            assert c.errors[k - 2] > c.tolerance or not c.converged[k - 2], c
    assert max(c.iterations for c in report.surfaces) >= 2
    res = jb.trace(tuned, rays, record_path=True)
    ref = jb.trace(lens, rays, jb.Bisection(60), record_path=True)
    ok = np.asarray(ref.valid)
    for c in report.surfaces:
        z_err = np.abs(np.asarray(res.path - ref.path)[c.surface, ok, 2]).max()
        assert z_err <= 10 * c.tolerance, (c.surface, z_err)  # upstream errors add up


def test_tuned_float32_reaches_the_float32_floor(lens_dir, nikon64):
    _, rays64, ref = nikon64
    lens = jb.load_lens(lens_dir / LENS, jnp.float32)
    tuned, report = jb.tune_lens(lens)
    assert all(1 <= c.iterations <= 2 for c in report.surfaces)  # default is 2
    rays = jb.Rays(rays64.origins, rays64.directions, dtype=jnp.float32)
    res = jb.trace(tuned, rays)
    both = np.asarray(res.valid & ref.valid)
    assert both.sum() >= 0.99 * np.asarray(ref.valid).sum()
    err = np.abs(np.asarray(res.positions, np.float64) - np.asarray(ref.positions))[both].max()
    assert err < 1e-4  # float32 end to end (README "Accuracy")


def test_a_negligible_asphere_is_traced_as_its_conic():
    s = [
        {"radius": 40.0, "thickness": 5.0, "semi_diameter": 8.0, "material": {"nd": 1.6},
         "aspheric": {4: 1e-12}, "stop": True},  # departure 4e-9 mm over the aperture
        {"radius": -40.0, "thickness": 30.0, "semi_diameter": 8.0, "material": None,
         "conic": -1.0, "aspheric": {4: -2e-5, 6: 1e-8}},
    ]  # fmt: skip
    lens = jb.lens_from_prescription(jb.parse_prescription({"surfaces": s}), jnp.float64)
    tuned, report = jb.tune_lens(lens, field_deg=4.0)
    first, second = report.surfaces
    assert first.as_conic and first.departure < first.tolerance and first.iterations == 0
    assert not second.as_conic and second.iterations >= 1
    assert not bool(tuned.aspheric[0]) and bool(tuned.aspheric[1])
    rays = jb.collimated_grid(lens, 12, 2.0, dtype=jnp.float64)
    a, b = jb.trace(tuned, rays), jb.trace(lens, rays, jb.Bisection(60))
    ok = np.asarray(b.valid)
    assert np.abs(np.asarray(a.positions - b.positions))[ok].max() <= report.image_tolerance


def test_bad_tolerance_is_an_error(nikon64):
    with pytest.raises(ValueError, match="image tolerance must be > 0 mm, got 0"):
        jb.tune_lens(nikon64[0], image_tolerance=0)


def test_cli_trace_tunes_by_default_and_info_reports_it(lens_dir, tmp_path, capsys):
    lens = lens_dir / "us8427765_ex1_compact_f2.1.yaml"
    out = tmp_path / "t.npz"
    assert main(["trace", str(lens), "--grid", "16", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("tuned for 4.0e-06 mm at the image") and "s3: " in text
    assert main(["trace", str(lens), "--grid", "16", "--out", str(out), "--no-tune"]) == 0
    assert "tuned" not in capsys.readouterr().out
    assert main(["info", str(lens), "--tune", "--pixel-pitch-um", "2", "--json"]) == 0
    t = json.loads(capsys.readouterr().out)["tuning"]
    assert t["image_tolerance_mm"] == pytest.approx(2e-6)
    (c,) = t["surfaces"]
    assert c["surface"] == 3 and c["iterations"] >= 1 and c["max_error"] <= c["tolerance"]
    assert main(["info", str(lens), "--tune", "--pixel-pitch-um", "0"]) == 2


def test_cli_reads_the_tuning_back_from_its_cache(lens_dir, tmp_path, capsys):
    """The second trace reads the counts the first one chose (the same lens bits, the same
    rays written); a corrupt entry is ignored, tuned again and rewritten."""
    from jaxbokeh.io import cache_dir

    lens = lens_dir / "us8427765_ex1_compact_f2.1.yaml"
    outs = [tmp_path / f"t{i}.npz" for i in range(3)]
    lines = []
    for out in outs[:2]:
        assert main(["trace", str(lens), "--grid", "8", "--out", str(out)]) == 0
        lines.append(capsys.readouterr().out.splitlines()[0])
    assert " in " in lines[0].split(":")[0] and "(from the tuning cache)" in lines[1]
    assert lines[0].split(": ", 1)[1] == lines[1].split(": ", 1)[1]  # the same choices
    (entry,) = (cache_dir() / "tune").iterdir()
    entry.write_text('{"key": "', encoding="utf-8")
    assert main(["trace", str(lens), "--grid", "8", "--out", str(outs[2])]) == 0
    assert "(from the tuning cache)" not in capsys.readouterr().out
    assert json.loads(entry.read_text())["value"]["surfaces"][0]["surface"] == 3
    a, b, c = (np.load(o) for o in outs)
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key])
        np.testing.assert_array_equal(a[key], c[key])


def test_apply_tuning_rebuilds_the_tuned_lens(lens_dir):
    import equinox as eqx

    lens = jb.load_lens(lens_dir / "us8427765_ex1_compact_f2.1.yaml", jnp.float32)
    tuned, report = jb.tune_lens(lens)
    from jaxbokeh.trace import TuneReport, apply_tuning

    again = apply_tuning(lens, TuneReport.from_dict(json.loads(json.dumps(report.as_dict()))))
    assert again.tuned and bool(eqx.tree_equal(again, tuned))
