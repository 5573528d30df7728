"""Outputs: checked writable before any work, written atomically (nothing left behind on an
error), non-negative images, render names kept inside --out, strict JSON; render set-up
errors (afocal focus, a sensor off the spot, no ray through the lens) name the config."""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib

import numpy as np
import pytest
from _lenses import write_plate

import jaxbokeh.io
from jaxbokeh.cli import main
from jaxbokeh.io import (
    InputError,
    OutputError,
    RenderConfigError,
    atomic_paths,
    check_output_dir,
    check_output_file,
    load_render_config,
    load_scene,
    output_paths,
    read_image,
    strict_json,
    write_exr,
    write_png,
    write_render,
)

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANO = ROOT / "configs" / "lenses" / "planoconvex_hyperboloid.yaml"


def _files(directory: pathlib.Path) -> list[str]:
    return sorted(p.name for p in directory.rglob("*"))


def _strict_loads(text: str):
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


# ----------------------------------------------------------------------------------------
# checks before any work


def test_check_output_dir_and_file(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert _files(tmp_path) == ["afile"]  # nothing created by the check
    with pytest.raises(OutputError, match=rf"^{afile}: --out: {afile} is not a directory"):
        check_output_dir(afile, "--out")
    with pytest.raises(OutputError, match=rf"^{afile / 'x.npz'}: --out: .*not a directory"):
        check_output_file(afile / "x.npz", "--out")
    with pytest.raises(OutputError, match=r"is a directory \(give a file name\)"):
        check_output_file(tmp_path, "-o")
    with pytest.raises(OutputError, match=r"^/proc/jaxbokeh/x\.png: -o: cannot create a file"):
        check_output_file("/proc/jaxbokeh/x.png", "-o")
    with pytest.raises(OutputError, match=r"^/dev/full: --out: /dev/full is not a directory"):
        check_output_dir("/dev/full", "--out")
    with pytest.raises(OutputError, match=r"^/dev/null: OUT: exists and is not a regular file"):
        check_output_file("/dev/null", "OUT")
    assert _files(tmp_path) == ["afile"]


@pytest.mark.skipif(
    os.geteuid() == 0,
    reason="as root a mode-0o500 directory stays writable, so no read-only directory can be "
    "made here; test_bad_inputs' /proc and /dev/full cases cover unwritable places for root",
)
def test_read_only_directory(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    with pytest.raises(OutputError, match=rf"^{ro / 'x.npz'}: --out: cannot create a file"):
        check_output_file(ro / "x.npz", "--out")


# ----------------------------------------------------------------------------------------
# atomic writes


def test_atomic_paths_rename_at_the_end_and_clean_up_on_error(tmp_path):
    a, b = tmp_path / "sub" / "a.txt", tmp_path / "sub" / "b.txt"
    with atomic_paths(a, b) as (ta, tb):
        assert ta.parent == a.parent and ta.suffix == ".txt" and ta.name.startswith(".a.")
        ta.write_text("A")
        tb.write_text("B")
        assert not a.exists()  # nothing visible before the block ends
    assert a.read_text() == "A" and b.read_text() == "B"
    assert _files(tmp_path / "sub") == ["a.txt", "b.txt"]
    with pytest.raises(RuntimeError), atomic_paths(a, b) as (ta, tb):
        ta.write_text("new A")
        raise RuntimeError("the second writer failed")
    assert a.read_text() == "A"  # the old file kept, no temporary left
    assert _files(tmp_path / "sub") == ["a.txt", "b.txt"]


def test_image_writes_are_atomic_and_non_negative(tmp_path):
    a = np.full((4, 5), 4.5e-3, np.float32)
    a[1, 2], a[2, 3], a[3, 4] = -2.2e-10, -0.0, np.nan
    write_exr(tmp_path / "img.exr", a)
    b = read_image(tmp_path / "img.exr")
    assert b[1, 2] == 0 and not np.signbit(b[1, 2]) and not np.signbit(b[2, 3])
    assert np.isnan(b[3, 4])  # NaN is not hidden
    keep = np.isfinite(a) & (a > 0)
    np.testing.assert_array_equal(b[keep], a[keep])
    write_exr(tmp_path / "signed.exr", a, non_negative=False)
    assert read_image(tmp_path / "signed.exr")[1, 2] == np.float32(-2.2e-10)
    write_png(tmp_path / "img.png", np.abs(np.nan_to_num(a)))
    assert _files(tmp_path) == ["img.exr", "img.png", "signed.exr"]  # no temporaries


def test_strict_json():
    value = {"a": float("nan"), "b": [1.0, float("-inf"), (2, float("inf"))], "c": "x"}
    assert strict_json(value) == {"a": None, "b": [1.0, None, [2, None]], "c": "x"}
    json.dumps(strict_json(value), allow_nan=False)


# ----------------------------------------------------------------------------------------
# render outputs (a real scene of 8^2 rays on a 6 x 6 sensor: its probe is all that is traced)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """(scene, info): the scene of a tiny config in a directory of its own (named `r.yaml`,
    as messages show it, so each test's tmp_path holds only what the test wrote) and the
    `RenderInfo` of a render of it; the tests write `_image()` as its image."""
    where = tmp_path_factory.mktemp("config")
    scene = load_scene(_config(where, sensor="{pixels: 6}", rays="8"))
    _, info = jaxbokeh.render_scene(scene)
    return scene, info


def _scene(scene, name="bokeh", percentile=None):
    """`scene` with another output name or PNG percentile (past the config reader's checks)."""
    source = dataclasses.replace(scene.source, name=name)
    if percentile is not None:
        source = dataclasses.replace(source, png_percentile=percentile)
    return dataclasses.replace(scene, source=source)


def _image():
    a = np.zeros((6, 6), np.float32)
    a[2:4, 2:4] = 4.5e-3
    a[0, 0] = -2.2e-10  # float32 rounding of the rasterizer
    return a


def test_write_render_all_three_non_negative_strict_json(tmp_path, small):
    out = tmp_path / "out"
    s = write_render(_scene(small[0]), _image(), small[1], out, 1.0)
    assert _files(out) == ["bokeh.exr", "bokeh.json", "bokeh.png"]
    exr = read_image(out / "bokeh.exr")
    assert exr.min() == 0 and exr[0, 0] == 0 and exr.max() == np.float32(4.5e-3)
    meta = _strict_loads((out / "bokeh.json").read_text())
    assert meta == s and meta["exr"] == str(out / "bokeh.exr") and meta["seconds"] == 1.0
    assert meta["sensor_pixels"] == [6, 6] and meta["rays"] == 8 and meta["frft"] is None


def test_write_render_png_failure_leaves_nothing(tmp_path, monkeypatch, small):
    """The disk fills while the PNG is put in place (after the EXR was written)."""
    out = tmp_path / "out"
    replace = os.replace

    def full(src, dst):
        if os.fspath(dst).endswith(".png"):
            raise OSError(28, "No space left on device", os.fspath(dst))
        replace(src, dst)

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OutputError, match=rf"^{out / 'bokeh.png'}: cannot write: No space left"):
        write_render(_scene(small[0]), _image(), small[1], out)
    assert _files(out) == []  # the EXR written before is not left behind


def test_write_render_bad_png_settings_before_any_file(tmp_path, small):
    out = tmp_path / "out"
    bad = _scene(small[0], percentile=150)
    with pytest.raises(RenderConfigError, match=r"r\.yaml: png: percentile must lie in \[0, 100\]"):
        write_render(bad, _image(), small[1], out)
    assert not out.exists()


@pytest.mark.parametrize("name", ["../escape", "/tmp/abs", "sub/x"])
def test_render_name_stays_inside_out(tmp_path, name, small):
    out = tmp_path / "out"
    with pytest.raises(OutputError, match=r"r\.yaml: name: .* would lie outside"):
        write_render(_scene(small[0], name=name), _image(), small[1], out)
    assert _files(tmp_path) == []


# ----------------------------------------------------------------------------------------
# render set-up and the command


def _config(tmp_path, lens=PLANO, **extra) -> pathlib.Path:
    text = (
        f"name: pc\nlens: {lens}\nfocus: {{object_distance_mm: 2000.0}}\n"
        "light: {field_deg: 0.0, distance_mm: .inf}\naperture: {shape: circle}\n"
        "sensor: {pixels: 16}\nrays: 16\n"
    )
    for key, value in extra.items():
        text = "\n".join(line for line in text.splitlines() if not line.startswith(key))
        text += f"\n{key}: {value}\n"
    path = tmp_path / "r.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("distance", [".inf", "2000.0"])
def test_render_afocal_lens_is_a_focus_error(tmp_path, distance):
    plate = write_plate(tmp_path)
    path = _config(tmp_path, plate, focus=f"{{object_distance_mm: {distance}}}")
    with pytest.raises(RenderConfigError, match=r"r\.yaml: focus: the paraxial focus .* no real"):
        load_scene(path)


def test_render_errors_name_the_config(tmp_path, capsys):
    off = _config(tmp_path, sensor="{pixels: 16, centre_mm: [50.0, 0.0]}")
    out = tmp_path / "out"
    assert main(["render", str(off), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{off}: sensor.centre_mm: the sensor" in err and "misses the spot" in err
    tiny = _config(tmp_path, aperture="{shape: circle, radius_mm: 0.00001}")
    assert main(["render", str(tiny), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"jaxbokeh: error: {tiny}: light, aperture: no ray from the light")
    assert not out.exists()


def test_render_unwritable_out_before_any_work(tmp_path, capsys, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("set-up ran before the output check")

    # the command reads these names from jaxbokeh.io when it runs
    monkeypatch.setattr(jaxbokeh.io, "scene_from_config", never)
    monkeypatch.setattr(jaxbokeh.io, "load_scene", never)
    afile = tmp_path / "afile"
    afile.write_text("")
    config = _config(tmp_path)
    for out in (afile, "/dev/full", "/proc/jaxbokeh-renders"):
        assert main(["render", str(config), "--out", str(out)]) == 1
        err = capsys.readouterr().err
        assert err.startswith(f"jaxbokeh: error: {out}: --out: ") and err.count("\n") == 1
    assert _files(tmp_path) == ["afile", "r.yaml"]


def test_output_paths_resolve_inside_out(tmp_path):
    cfg = load_render_config(_config(tmp_path))
    exr, png, meta = output_paths(cfg, tmp_path / "o")
    assert (exr.name, png.name, meta.name) == ("pc.exr", "pc.png", "pc.json")
    sneaky = dataclasses.replace(cfg, name="../pc")  # past the config reader's own check
    with pytest.raises(OutputError, match=r"would lie outside"):
        output_paths(sneaky, tmp_path / "o")
    (tmp_path / "o" / "pc.png").mkdir(parents=True)
    with pytest.raises(OutputError, match=r"pc\.png: output file is a directory"):
        output_paths(cfg, tmp_path / "o")


def test_inputerror_is_the_base():
    assert issubclass(OutputError, InputError) and issubclass(RenderConfigError, InputError)
