"""The `jaxbokeh` command: `info` (paraxial data as JSON), `trace` (rays to .npz), `draw`.

Run in-process through `jaxbokeh.cli.main` (fast); one test runs the installed console
script. `--x64` flips jax's global x64 flag in-process; tests/conftest.py already enables
x64 for the whole session, so that is harmless here.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import subprocess
import sys
import types

import jax.numpy as jnp
import numpy as np
import pytest
import yaml
from _lenses import write_plate

import jaxbokeh
from jaxbokeh.cli import main

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENSES = ROOT / "configs" / "lenses"
ASPHERIC = LENSES / "us8427765_ex1_compact_f2.1.yaml"  # 11 surfaces, 5 of them aspheric
SPHERICAL = LENSES / "telephoto250_sigler_spherical.yaml"  # 7 spherical surfaces


def _info(capsys, *args) -> dict:
    assert main(["info", *map(str, args), "--json"]) == 0
    out, err = capsys.readouterr()
    return json.loads(out)


def _trace(capsys, lens, out, *args) -> tuple[dict, str]:
    assert main(["trace", str(lens), "--out", str(out), *map(str, args)]) == 0
    stdout, _ = capsys.readouterr()
    assert f"wrote {out}" in stdout
    with np.load(out) as f:
        return {k: f[k] for k in f.files}, stdout


def _check_result(res: dict, n: int, lens_path: pathlib.Path, dtype, z_image=None) -> None:
    assert res["positions"].shape == (n, 3) and res["positions"].dtype == dtype
    assert res["directions"].shape == (n, 3) and res["directions"].dtype == dtype
    assert res["status"].shape == (n,) and np.issubdtype(res["status"].dtype, np.integer)
    assert res["surface"].shape == (n,) and res["optical_path"].shape == (n,)
    assert np.all(np.isfinite(res["positions"])) and np.all(np.isfinite(res["directions"]))
    assert set(np.unique(res["status"])) <= set(jaxbokeh.status.NAMES)
    ok = res["status"] == jaxbokeh.status.OK
    assert ok.any()
    if z_image is None:  # the image plane of the data sheet
        z_image = sum(s.thickness for s in jaxbokeh.load_prescription(lens_path).surfaces)
    rtol = 1e-12 if dtype == np.float64 else 1e-6
    np.testing.assert_allclose(res["positions"][ok, 2], z_image, rtol=rtol)
    np.testing.assert_array_equal(res["surface"][ok], -1)


def _write_rays(lens_path, n_side=16):
    """Parallel rays inside the entrance pupil, as (origins, directions) float64 arrays.

    16 x 16 rays, like `--grid 16`, so that all float32 traces of one lens share one
    compilation."""
    lens = jaxbokeh.load_lens(lens_path, jnp.float64)
    epd = float(jaxbokeh.paraxial(lens).epd)
    u = np.linspace(-0.3, 0.3, n_side) * epd  # corners at 0.42 EPD: inside the pupil
    gx, gy = np.meshgrid(u, u)
    o = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, -5.0)], -1)
    d = np.tile([0.0, 0.0, 1.0], (gx.size, 1))
    return o, d


# ----------------------------------------------------------------------------------------
# info


@pytest.mark.parametrize("lens_path", [ASPHERIC, SPHERICAL], ids=["aspheric", "spherical"])
def test_info_json_matches_paraxial(capsys, lens_path):
    s = _info(capsys, lens_path)
    for key in ("efl", "bfl", "fno"):
        assert isinstance(s[key], float) and np.isfinite(s[key]) and s[key] > 0
    px64 = jaxbokeh.paraxial(jaxbokeh.load_lens(lens_path, jnp.float64))  # always float64
    for key in ("efl", "bfl", "fno", "epd", "entrance_pupil_z", "total_track"):
        assert s[key] == pytest.approx(float(getattr(px64, key)), rel=1e-12, abs=1e-12), key
    p = jaxbokeh.load_prescription(lens_path)
    assert s["name"] == p.name and s["file"] == str(lens_path)
    assert s["surfaces"] == len(p.surfaces) and s["stop_surface"] == p.stop_index
    assert s["aspheric_surfaces"] == [i for i, x in enumerate(p.surfaces) if x.is_aspheric]


def test_info_values_are_millimetres(capsys):
    s = _info(capsys, ASPHERIC)
    # the data sheet's own y-nu check (paraxial_check_by_us): EFL 30.8057, BFL 21.4472 mm
    assert s["efl"] == pytest.approx(30.8057, abs=2e-3)
    assert s["bfl"] == pytest.approx(21.4472, abs=2e-3)
    assert s["fno"] == pytest.approx(s["efl"] / s["epd"])


def test_info_x64(capsys):
    s = _info(capsys, SPHERICAL, "--x64")
    px = jaxbokeh.paraxial(jaxbokeh.load_lens(SPHERICAL, jnp.float64))
    for key in ("efl", "bfl", "fno"):
        assert s[key] == pytest.approx(float(getattr(px, key)), rel=1e-12), key


def test_info_text(capsys, tmp_path):
    data = yaml.safe_load(SPHERICAL.read_text())
    data["image_distance"] = 100.0  # gives a load note
    path = tmp_path / "lens.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{data['name']}  ({path})")
    assert "EFL 249.56" in out and "BFL 105.07" in out and "F/5.42" in out
    assert "image distance 100.0000 mm" in out
    assert "note: image_distance 100.0 replaces the last surface's thickness" in out


FIRST_ORDER = (
    "ffl",
    "front_principal_z",
    "rear_principal_z",
    "exit_pupil_z",
    "exit_pupil_from_last_vertex",
    "xpd",
    "paraxial_image_distance",
    "magnification",
    "working_fno",
)


@pytest.mark.parametrize("distance", [None, 350.0])
def test_info_json_first_order_data(capsys, distance):
    extra = [] if distance is None else ["--object-distance", distance]
    s = _info(capsys, SPHERICAL, "--x64", *extra)
    lens = jaxbokeh.load_lens(SPHERICAL, jnp.float64)
    px = jaxbokeh.paraxial(lens, object_distance=math.inf if distance is None else distance)
    for key in FIRST_ORDER:
        assert s[key] == pytest.approx(float(getattr(px, key)), rel=1e-12, abs=1e-12), key
    assert s["object_distance"] == distance  # null: at infinity
    if distance is None:
        assert s["magnification"] == 0.0 and s["paraxial_image_distance"] == s["bfl"]
        assert s["working_fno"] == pytest.approx(s["fno"], rel=1e-12)
    else:
        assert s["magnification"] < 0 and s["paraxial_image_distance"] > s["bfl"]


def test_info_text_first_order(capsys):
    assert main(["info", str(SPHERICAL), "--x64", "--object-distance", "350"]) == 0
    out = capsys.readouterr().out
    s = _info(capsys, SPHERICAL, "--x64", "--object-distance", 350)
    assert f"front focal point z = {s['ffl']:.4f} mm (FFL)" in out
    assert f"exit pupil: diameter {s['xpd']:.4f} mm at z = {s['exit_pupil_z']:.4f} mm" in out
    assert "object at 350 mm before the first vertex: paraxial image " in out
    assert f"magnification {s['magnification']:.6g}, working F/{s['working_fno']:.3f}" in out


@pytest.mark.parametrize("value", ["0", "-5", "nan"])
def test_info_bad_object_distance(capsys, value):
    assert main(["info", str(SPHERICAL), "--object-distance", value]) == 2
    assert "--object-distance must be > 0 mm" in capsys.readouterr().err


# ----------------------------------------------------------------------------------------
# trace


def test_trace_rays_npz(capsys, tmp_path):
    o, d = _write_rays(ASPHERIC)
    rays = tmp_path / "r.npz"
    np.savez(rays, origins=o, directions=d)
    res, stdout = _trace(capsys, ASPHERIC, tmp_path / "o.npz", "--rays", rays)
    _check_result(res, len(o), ASPHERIC, np.float32)
    assert f"traced {len(o)} rays through 11 surfaces" in stdout
    np.testing.assert_array_equal(res["origins"], o.astype(np.float32))
    assert np.all(res["status"] == jaxbokeh.status.OK)  # all well inside the pupil
    # the same as tracing in Python
    lens = jaxbokeh.load_lens(ASPHERIC)
    ref = jaxbokeh.trace(lens, jaxbokeh.Rays(o, d, dtype=jnp.float32), jaxbokeh.FalsePosition(3))
    np.testing.assert_allclose(res["positions"], np.asarray(ref.positions), rtol=0, atol=1e-5)
    np.testing.assert_array_equal(res["status"], np.asarray(ref.status))


def test_trace_rays_csv(capsys, tmp_path):
    o, d = _write_rays(ASPHERIC)
    rays = tmp_path / "r.csv"
    rows = "\n".join(",".join(repr(float(v)) for v in row) for row in np.hstack([o, d]))
    rays.write_text("x,y,z,dx,dy,dz\n" + rows + "\n")
    out = tmp_path / "sub" / "o.npz"  # the output folder is created
    res, _ = _trace(capsys, ASPHERIC, out, "--rays", rays)
    _check_result(res, len(o), ASPHERIC, np.float32)
    np.savez(tmp_path / "r.npz", origins=o, directions=d)
    res_npz, _ = _trace(capsys, ASPHERIC, tmp_path / "o2.npz", "--rays", tmp_path / "r.npz")
    for key in ("positions", "directions", "status"):
        np.testing.assert_array_equal(res[key], res_npz[key])


def test_trace_grid_field(capsys, tmp_path):
    res, stdout = _trace(capsys, ASPHERIC, tmp_path / "g.npz", "--grid", 16, "--field-deg", 5)
    _check_result(res, 256, ASPHERIC, np.float32)
    th = np.deg2rad(5.0)
    np.testing.assert_allclose(
        res["input_directions"], [[0, np.sin(th), np.cos(th)]] * 256, atol=1e-7
    )
    vignetted = res["status"] == jaxbokeh.status.VIGNETTED
    assert vignetted.any()  # the grid overfills the pupil, so the stop trims it
    assert "traced 256 rays" in stdout


def test_trace_x64(capsys, tmp_path):
    o, d = _write_rays(SPHERICAL, n_side=4)
    rays = tmp_path / "r.npz"
    np.savez(rays, origins=o, directions=d)
    res, _ = _trace(capsys, SPHERICAL, tmp_path / "x.npz", "--rays", rays, "--x64", "--focus")
    # --focus: the image plane moves to the paraxial focus (last thickness = BFL)
    bfl = float(jaxbokeh.paraxial(jaxbokeh.load_lens(SPHERICAL, jnp.float64)).bfl)
    p = jaxbokeh.load_prescription(SPHERICAL)
    z_image = sum(s.thickness for s in p.surfaces[:-1]) + bfl
    _check_result(res, 16, SPHERICAL, np.float64, z_image)
    assert np.all(res["status"] == jaxbokeh.status.OK)
    np.testing.assert_array_equal(res["origins"], o)  # float64 all the way
    # near focus, the paraxial-zone rays converge (spherical aberration is small at 0.3 EPD)
    assert np.max(np.hypot(res["positions"][:, 0], res["positions"][:, 1])) < 0.5


# ----------------------------------------------------------------------------------------
# draw


def test_draw_writes_a_png(capsys, tmp_path):
    out = tmp_path / "sub" / "lens.png"
    lens = LENSES / "planoconvex_hyperboloid.yaml"
    assert main(["draw", str(lens), "-o", str(out), "--fields", "0,3", "--rays", "5"]) == 0
    assert f"wrote {out} (image plane 50.0000 mm after the last vertex)" in capsys.readouterr().out
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000


def test_draw_bad_lens_one_error(capsys, tmp_path):
    out = tmp_path / "lens.png"
    path = _bad_lens(tmp_path)
    assert main(["draw", str(path), "-o", str(out)]) == 1
    _, err = capsys.readouterr()
    assert err.count("jaxbokeh: error:") == 1 and "Traceback" not in err
    assert f"{path}: surfaces[1].conic: expected a number, got str 'abc'" in err
    assert main(["draw", str(tmp_path / "nope.yaml"), "-o", str(out)]) == 1
    assert f"{tmp_path / 'nope.yaml'}: cannot read file" in capsys.readouterr().err
    assert not out.exists()


def test_draw_without_matplotlib_says_so(capsys, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    out = tmp_path / "lens.png"
    assert main(["draw", str(SPHERICAL), "-o", str(out), "--fields", "0"]) == 1
    err = capsys.readouterr().err
    assert "jaxbokeh: error: drawing needs matplotlib, which is not installed" in err
    assert "pip install" in err and not out.exists()


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["-o", "lens.jpg"], "-o must name a .png file"),
        (["-o", "lens.png", "--rays", "0"], "--rays must be >= 1"),
    ],
)
def test_draw_usage_errors(capsys, tmp_path, extra, fragment):
    extra = [str(tmp_path / e) if e.startswith("lens.") else e for e in extra]
    assert main(["draw", str(SPHERICAL), *extra]) == 2
    assert fragment in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_draw_bad_fields_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["draw", str(SPHERICAL), "-o", "x.png", "--fields", "0,ten"])
    assert info.value.code == 2
    assert "expected comma-separated angles in degrees" in capsys.readouterr().err


# ----------------------------------------------------------------------------------------
# errors


def _bad_lens(tmp_path) -> pathlib.Path:
    data = yaml.safe_load(SPHERICAL.read_text())
    data["surfaces"][1]["conic"] = "abc"
    path = tmp_path / "bad_lens.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("command", ["info", "trace"])
def test_bad_lens_exit_1_with_one_message(capsys, tmp_path, command):
    path = _bad_lens(tmp_path)
    args = [command, str(path)] + (
        ["--grid", "4", "--out", str(tmp_path / "o.npz")] if command == "trace" else ["--json"]
    )
    assert main(args) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("jaxbokeh: error:") == 1
    assert f"{path}: surfaces[1].conic: expected a number, got str 'abc'" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o.npz").exists()


def test_missing_lens_file(capsys, tmp_path):
    assert main(["info", str(tmp_path / "nope.yaml")]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'nope.yaml'}: cannot read file" in err


def test_bad_rays_file(capsys, tmp_path):
    rays = tmp_path / "r.csv"
    rays.write_text("0,0,0,0,zero,1\n")
    out = tmp_path / "o.npz"
    assert main(["trace", str(SPHERICAL), "--rays", str(rays), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"jaxbokeh: error: {rays}: line 1, column dy: expected a number, got 'zero'" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        ([], "give exactly one of --rays FILE or --grid N"),
        (["--grid", "4", "--rays", "r.npz"], "give exactly one of --rays FILE or --grid N"),
        (["--grid", "0"], "--grid must lie in 1..4096, got 0"),
    ],
    ids=["neither", "both", "empty-grid"],
)
def test_trace_source_usage_errors(capsys, tmp_path, extra, fragment):
    out = tmp_path / "o.npz"
    assert main(["trace", str(SPHERICAL), "--out", str(out), *extra]) == 2
    assert fragment in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("name", ["o.csv", "o", "o.npy"])
def test_trace_out_must_be_npz(capsys, tmp_path, name):
    out = tmp_path / name
    assert main(["trace", str(SPHERICAL), "--grid", "2", "--out", str(out)]) == 2
    assert "--out must name a .npz file" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # in particular no "o.csv.npz"


def test_usage_errors_from_argparse(capsys):
    with pytest.raises(SystemExit) as info:
        main([])
    assert info.value.code == 2
    with pytest.raises(SystemExit) as info:
        main(["trace", str(SPHERICAL), "--grid", "4"])  # --out is required
    assert info.value.code == 2
    assert "--out" in capsys.readouterr().err


# ----------------------------------------------------------------------------------------
# the installed console script


def test_console_script():
    exe = pathlib.Path(sys.executable).parent / "jaxbokeh"
    if not exe.exists():  # e.g. run from a checkout without `pip install -e .`: nothing to call
        pytest.skip(f"console script not installed next to {sys.executable}")
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    good = subprocess.run(
        [exe, "info", str(ASPHERIC), "--json"], capture_output=True, text=True, env=env, timeout=120
    )
    assert good.returncode == 0, good.stderr
    s = json.loads(good.stdout)
    # a process without x64: first-order data is still float64 (jax.enable_x64 inside)
    px = jaxbokeh.paraxial(jaxbokeh.load_lens(ASPHERIC, jnp.float64))
    for key in ("efl", "bfl", "fno"):
        assert s[key] == pytest.approx(float(getattr(px, key)), rel=1e-12)


# ----------------------------------------------------------------------------------------
# arguments checked up front: limits stated in --help, one line per problem, nothing written


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--grid", "100000"], "got 100000 (1e+10 rays, about 1.6e+03 GB"),
        (["--grid", "4", "--iterations", "65"], "--iterations must lie in 0..64, got 65"),
        (["--grid", "4", "--iterations", "-1"], "--iterations must lie in 0..64, got -1"),
        (["--grid", "4", "--wavelength-nm", "0"], "expected a wavelength in 300..2500 nm, got 0.0"),
        (["--grid", "4", "--wavelength-nm", "nan"], "in 300..2500 nm, got nan"),
        (["--grid", "4", "--wavelength-nm", "-500"], "in 300..2500 nm, got -500.0"),
        (["--grid", "4", "--wavelength-nm", "inf"], "in 300..2500 nm, got inf"),
        (["--grid", "4", "--field-deg", "nan"], "--field-deg must be finite and within (-90, 90)"),
        (["--grid", "4", "--field-deg", "90"], "--field-deg must be finite and within (-90, 90)"),
        (["--grid", "4", "--pixel-pitch-um", "inf"], "--pixel-pitch-um must be a finite"),
        (["--grid", "4", "--pixel-pitch-um", "0"], "--pixel-pitch-um must be a finite number > 0"),
    ],
)
def test_trace_argument_limits(capsys, tmp_path, args, fragment):
    out = tmp_path / "o.npz"
    assert main(["trace", str(SPHERICAL), "--out", str(out), *args]) == 2
    out_text, err = capsys.readouterr()
    assert fragment in err and err.count("\n") == 1 and out_text == ""
    assert list(tmp_path.iterdir()) == []


def test_every_problem_on_its_own_line(capsys, tmp_path):
    args = ["--grid", "5000", "--iterations", "99", "--wavelength-nm", "nan", "--field-deg", "95"]
    assert main(["trace", str(SPHERICAL), "--out", str(tmp_path / "o.txt"), *args]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 5 and all(line.startswith("jaxbokeh trace: error: ") for line in lines)
    assert "the limit is about 2.68 GB" in lines[0]


@pytest.mark.parametrize(
    ("command", "args", "fragment"),
    [
        ("info", ["--wavelength-nm", "nan"], "--wavelength-nm: expected a wavelength in 300..2500"),
        ("info", ["--object-distance=-inf"], "--object-distance must be > 0 mm"),
        ("info", ["--tune", "--pixel-pitch-um", "nan"], "--pixel-pitch-um must be a finite number"),
        ("draw", ["-o", "x.png", "--rays", "1002"], "--rays must be >= 1 and at most 1001"),
        ("draw", ["-o", "x.png", "--dpi", "100000"], "--dpi must lie in 10..1000, got 100000"),
        ("draw", ["-o", "x.png", "--dpi", "5"], "--dpi must lie in 10..1000, got 5"),
        ("render", ["--rays", "100000"], "--rays must lie in 8..4096, got 100000 (1e+10 rays"),
    ],
)
def test_other_argument_limits(capsys, tmp_path, monkeypatch, command, args, fragment):
    monkeypatch.chdir(tmp_path)
    lens = [] if command == "render" else [str(SPHERICAL)]
    assert main([command, *lens, *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh {command}: error: ") and fragment in err
    assert list(tmp_path.iterdir()) == []


def test_limits_are_stated_in_help(capsys):
    from jaxbokeh.io import WAVELENGTH_RANGE_NM

    helps = {}
    for command in ("trace", "draw", "render", "info"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        helps[command] = " ".join(capsys.readouterr().out.split())
    assert "1 <= N <= 4096" in helps["trace"] and "0..64" in helps["trace"]
    assert "(-90, 90)" in helps["trace"] and "4096^2 rows" in helps["trace"]
    lo, hi = WAVELENGTH_RANGE_NM
    assert f"{lo:g}..{hi:g}" in helps["trace"] and f"{lo:g}..{hi:g}" in helps["info"]
    assert "1..1001" in helps["draw"] and "10..1000" in helps["draw"]
    assert "8..4096" in helps["render"]


def test_glass_wavelength_checks(capsys):
    for value in ("inf", "nan", "1e6"):
        assert main(["glass", "N-BK7", "--wavelength-nm", value]) == 1
        err = capsys.readouterr().err
        assert err.startswith("jaxbokeh: error: --wavelength-nm must be") and err.count("\n") == 1


def test_wavelength_giving_an_impossible_index_is_refused():
    from jaxbokeh.io import wavelength_problem

    lens = jaxbokeh.load_lens(LENSES / "pentax_dfa50_f1.4_US20190250367_ex1.yaml", jnp.float64)
    assert wavelength_problem(587.5618, lens) is None
    assert wavelength_problem(299.0) == "expected a wavelength in 300..2500 nm, got 299.0"
    # at 200 nm (outside the range) this lens's catalog formulas give an index under 1
    assert float(jnp.min(lens.indices(200.0))) < 1
    fake = types.SimpleNamespace(indices=lambda w: np.array([1.5, 0.5, np.nan]))
    why = wavelength_problem(500.0, fake)
    assert why == "500 nm gives index 0.5 after surfaces[1] (outside its glass formula's range)"


# ----------------------------------------------------------------------------------------
# first-order data: float64 always, strict JSON, afocal lenses


def test_info_json_is_float64_without_x64(capsys):
    s = _info(capsys, ASPHERIC)
    px64 = jaxbokeh.paraxial(jaxbokeh.load_lens(ASPHERIC, jnp.float64))
    px32 = jaxbokeh.paraxial(jaxbokeh.load_lens(ASPHERIC, jnp.float32))
    for key in ("efl", "bfl", "fno", "epd", "xpd", "exit_pupil_z", "front_principal_z"):
        assert s[key] == pytest.approx(float(getattr(px64, key)), rel=1e-12, abs=1e-12), key
    # the float32 numbers the command used to print are measurably different
    assert abs(float(px32.efl) - s["efl"]) > 1e-9 * s["efl"]


def test_info_afocal_plate_is_strict_json(capsys, tmp_path):
    plate = write_plate(tmp_path)
    assert main(["info", str(plate), "--json"]) == 0
    text = capsys.readouterr().out
    assert "NaN" not in text and "Infinity" not in text
    s = json.loads(text)
    assert s["efl"] is None and s["bfl"] is None and s["fno"] is None
    assert s["epd"] == 20.0 and s["total_track"] == 25.0
    assert main(["info", str(plate)]) == 0
    out = capsys.readouterr().out
    assert "EFL inf   BFL inf   F/inf  (afocal)" in out and "nan" not in out.lower()


def test_focus_on_an_afocal_lens_is_an_error(capsys, tmp_path):
    plate = write_plate(tmp_path)
    out = tmp_path / "o.npz"
    assert main(["trace", str(plate), "--grid", "4", "--focus", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"jaxbokeh: error: {plate}: --focus: the paraxial focus is at infinity" in err
    assert err.count("\n") == 1 and not out.exists()
    for method in ("paraxial", "rms"):
        assert main(["draw", str(plate), "-o", str(tmp_path / "p.png"), "--focus", method]) == 1
        err = capsys.readouterr().err
        assert f"{plate}: --focus {method}: the paraxial focus is at infinity" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plate.yaml"]


def test_trace_focus_is_the_float64_bfl(capsys, tmp_path):
    _, stdout = _trace(capsys, ASPHERIC, tmp_path / "f.npz", "--grid", "4", "--focus")
    p = jaxbokeh.load_prescription(ASPHERIC)
    bfl = float(jaxbokeh.paraxial(jaxbokeh.load_lens(ASPHERIC, jnp.float64)).bfl)
    z = sum(s.thickness for s in p.surfaces[:-1]) + bfl
    assert f"image plane z = {z:.4f} mm" in stdout


# ----------------------------------------------------------------------------------------
# rays files: magnitudes, row counts, text under an .npz name


@pytest.mark.parametrize("bad", [1e300, -2e6])
def test_rays_values_that_overflow_float32_are_refused(capsys, tmp_path, bad):
    o, d = _write_rays(SPHERICAL, n_side=2)
    o[3, 2] = bad
    rays = tmp_path / "r.npz"
    np.savez(rays, origins=o, directions=d)
    out = tmp_path / "o.npz"
    assert main(["trace", str(SPHERICAL), "--rays", str(rays), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{rays}: origins: values beyond +-1e+06 (1 row(s), first: row 3 = " in err
    assert repr(bad) in err and not out.exists()


def test_rays_row_limit_and_text_npz(capsys, tmp_path, monkeypatch):
    o, d = _write_rays(SPHERICAL, n_side=2)
    rays = tmp_path / "r.npz"
    np.savez(rays, origins=o, directions=d)
    monkeypatch.setattr(jaxbokeh.io, "MAX_RAYS", 3)  # the limit the CLI passes to load_rays
    out = tmp_path / "o.npz"
    assert main(["trace", str(SPHERICAL), "--rays", str(rays), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{rays}: 4 rays (about " in err and "the limit is 3 rays" in err
    text = tmp_path / "t.npz"
    text.write_text("x,y,z,dx,dy,dz\n0,0,0,0,0,1\n")
    assert main(["trace", str(SPHERICAL), "--rays", str(text), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"{text}: not an .npz archive (a zip of .npy arrays" in err
    assert "allow_pickle" not in err and not out.exists()


# ----------------------------------------------------------------------------------------
# outputs: writable before any work, atomic


@pytest.mark.parametrize("where", ["file", "proc", "dir"])
def test_trace_unwritable_out_before_loading_the_lens(capsys, tmp_path, where):
    afile = tmp_path / "afile"
    afile.write_text("")
    (tmp_path / "d.npz").mkdir()
    out = {"file": afile / "o.npz", "proc": "/proc/jaxbokeh/o.npz", "dir": tmp_path / "d.npz"}
    bad_lens = tmp_path / "missing.yaml"  # never read: the output is checked first
    assert main(["trace", str(bad_lens), "--grid", "4", "--out", str(out[where])]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh: error: {out[where]}: --out: ") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "d.npz"]


def test_outputs_leave_no_temporaries(capsys, tmp_path):
    _trace(capsys, SPHERICAL, tmp_path / "t.npz", "--grid", "2")
    assert main(["convert", str(SPHERICAL), str(tmp_path / "c.yaml")]) == 0
    assert main(["draw", str(SPHERICAL), "-o", str(tmp_path / "d.png"), "--fields", "0"]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "d.png", "t.npz"]


@pytest.mark.parametrize("where", ["dir", "slash", "proc"])
def test_convert_unwritable(capsys, tmp_path, where):
    (tmp_path / "d.yaml").mkdir()
    out = {"dir": str(tmp_path / "d.yaml"), "slash": f"{tmp_path}/e.yaml/",
           "proc": "/proc/jaxbokeh/c.yaml"}[where]  # fmt: skip
    assert main(["convert", str(SPHERICAL), out]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh: error: {out}: OUT: ") and err.count("\n") == 1
    assert "Traceback" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["d.yaml"]


def test_draw_figure_pixel_cap(capsys, tmp_path, monkeypatch):
    import jaxbokeh.cli as cli

    monkeypatch.setattr(cli, "FIGURE_PIXELS_MAX", 1000)
    out = tmp_path / "d.png"
    assert main(["draw", str(SPHERICAL), "-o", str(out), "--fields", "0", "--rays", "3"]) == 1
    err = capsys.readouterr().err
    assert f"{out}: --dpi 130: the figure would be 1300 x " in err and "megapixels" in err
    assert not out.exists()


# ----------------------------------------------------------------------------------------
# start-up (issue 15): --help and info import no JAX; the lazy top-level names still work

NO_JAX = "[m for m in sys.modules if m.split('.')[0] in ('jax', 'jaxlib', 'equinox')]"


def _fresh(code: str) -> str:
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return done.stdout


def _cli_modules(*argv: str) -> list[str]:
    """The JAX modules loaded by `jaxbokeh ARGV` run in a fresh interpreter."""
    out = _fresh(
        "import contextlib, io, sys\nfrom jaxbokeh.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    try:\n        code = main({list(argv)!r})\n    except SystemExit as e:\n"
        f"        code = e.code\nassert code == 0, code\nprint({NO_JAX})"
    )
    return json.loads(out.strip().replace("'", '"'))


def test_import_starts_no_jax():
    out = _fresh(
        "import sys, jaxbokeh, jaxbokeh.io, jaxbokeh.lens\n"
        "from jaxbokeh.io import RAYS_MAX, MAX_RAYS, SOLVER_ITERATIONS_MAX, InputError\n"
        f"from jaxbokeh.lens import Prescription\nprint({NO_JAX})"
    )
    assert out.strip() == "[]"


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["trace", "--help"],
        ["info", str(ASPHERIC), "--json"],
        ["info", str(LENSES / "sony_fe55_f1.8_za_US20150092100_ex1.yaml")],  # catalog glasses
    ],
    ids=["help", "trace-help", "info-json", "info-catalog"],
)
def test_help_and_info_import_no_jax(argv):
    assert _cli_modules(*argv) == []


def test_info_tune_still_uses_jax():  # the check above can fail: this run loads JAX
    assert "jax" in _cli_modules("info", str(ASPHERIC), "--tune")


def test_lazy_trace_is_the_function():
    # the subpackage jaxbokeh.trace, once imported, does not replace the function jaxbokeh.trace
    out = _fresh(
        "import sys, jaxbokeh, jaxbokeh.trace\nfrom jaxbokeh.trace import status\n"
        "print(jaxbokeh.trace is sys.modules['jaxbokeh.trace'].trace, jaxbokeh.status is status)"
        "\nprint(jaxbokeh.io.__name__, sorted(set(jaxbokeh.__all__) - set(dir(jaxbokeh))))"
    )
    assert out.split() == ["True", "True", "jaxbokeh.io", "[]"]


def test_solver_names_are_the_solvers():
    from jaxbokeh.cli import SOLVER_NAMES
    from jaxbokeh.solvers import SOLVERS

    assert SOLVER_NAMES == tuple(sorted(SOLVERS))


# ----------------------------------------------------------------------------------------
# the tuning cache (issue 15): keyed by the lens file's bytes, read back exactly


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("JAXBOKEH_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("JAXBOKEH_COMPILE_CACHE", raising=False)


def test_cache_dir_precedence(tmp_path, monkeypatch):
    from jaxbokeh.io import cache_dir

    assert cache_dir() == tmp_path / "cache"
    monkeypatch.delenv("JAXBOKEH_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "jaxbokeh"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "home" / ".cache" / "jaxbokeh"


def test_cache_round_trip_and_corrupt_entries(tmp_path):
    from jaxbokeh.io import cache_dir, cache_key, load_cached, save_cached

    lens = tmp_path / "l.yaml"
    lens.write_text(ASPHERIC.read_text())
    key = cache_key("tune", [lens], pixel_pitch_mm=0.004, dtype="float32")
    assert key != cache_key("tune", [lens], pixel_pitch_mm=0.002, dtype="float32")
    assert key != cache_key("tune", [lens], pixel_pitch_mm=0.004, dtype="float64")
    assert load_cached("tune", key) is None
    path = save_cached("tune", key, {"a": [1.5, 2]})
    assert path.parent.parent == cache_dir() and load_cached("tune", key) == {"a": [1.5, 2]}
    lens.write_text(ASPHERIC.read_text() + "\n# edited\n")  # another file: another key
    assert cache_key("tune", [lens], pixel_pitch_mm=0.004, dtype="float32") != key
    for text in ("{not json", '{"key": "other", "value": {}}', "[1, 2]", "\udcff"):
        path.write_text(text, errors="surrogateescape")
        assert load_cached("tune", key) is None, text
    assert save_cached("tune", key, {"b": 1}) == path and load_cached("tune", key) == {"b": 1}


def _report(dtype="float64"):
    from jaxbokeh.trace import SurfaceChoice, TuneReport

    errors = (1e-5, 2e-7, 3e-9, 1e-12, 1e-13, 1e-13, 1e-13, 1e-13)
    choice = SurfaceChoice(3, 2.0, 2e-6, 0.05, False, 2, 2e-7, False, 40, errors, (True,) * 8)
    return TuneReport(4e-6, dtype, (choice,))


def test_tune_report_round_trips_through_json():
    from jaxbokeh.trace import TuneReport

    report = _report()
    back = TuneReport.from_dict(json.loads(json.dumps(report.as_dict())))
    assert back == report
    bad = report.as_dict()
    bad["surfaces"][0]["iterations"] = "2"
    with pytest.raises(TypeError):
        TuneReport.from_dict(bad)
    del bad["surfaces"][0]["iterations"]
    with pytest.raises(ValueError):
        TuneReport.from_dict(bad)


def test_apply_tuning_sets_counts_and_checks_the_lens():
    from jaxbokeh.trace import apply_tuning

    lens = jaxbokeh.load_lens(ASPHERIC, jnp.float64)
    assert [int(i) for i in np.nonzero(np.asarray(lens.aspheric))[0]] == [3]
    tuned = apply_tuning(lens, _report())
    assert tuned.tuned and int(tuned.iterations[3]) == 2 and int(tuned.iterations.sum()) == 2
    assert float(tuned.tolerance[3]) == 2e-6  # above the floor 1e-13
    with pytest.raises(ValueError, match="tuned for float32"):
        apply_tuning(lens, _report("float32"))
    with pytest.raises(ValueError, match="aspheres"):
        apply_tuning(jaxbokeh.load_lens(SPHERICAL, jnp.float64), _report())
