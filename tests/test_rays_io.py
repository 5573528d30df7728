"""User ray files (`jaxbokeh.load_rays`): .npz and .csv, and errors that name the file."""

from __future__ import annotations

import numpy as np
import pytest

import jaxbokeh
from jaxbokeh import RaysFileError, load_rays

ORIGINS = np.array([[0.0, 1.5, -5.0], [0.25, -2.0, -5.0], [1e-3, 0.0, -4.5]])
DIRECTIONS = np.array([[0.0, 0.0, 1.0], [0.0, 0.1, 0.995], [-0.02, 0.0, 2.0]])


def _csv(tmp_path, text, name="rays.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _rows(a: np.ndarray) -> str:
    return "".join(",".join(repr(float(v)) for v in row) + "\n" for row in a)


def _error(path, *fragments) -> str:
    with pytest.raises(RaysFileError) as info:
        load_rays(path)
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert msg.startswith(f"{path}: "), msg  # every error names the file first
    for f in fragments:
        assert f in msg, (f, msg)
    return msg


# ----------------------------------------------------------------------------------------
# reading


@pytest.mark.parametrize("dtype", [np.float64, np.float32, np.int32])
def test_npz(tmp_path, dtype):
    path = tmp_path / "rays.npz"
    o, d = (ORIGINS * 4).astype(dtype), (DIRECTIONS * 4).astype(dtype)
    np.savez(path, origins=o, directions=d, extra=np.arange(3))  # extra arrays are ignored
    lo, ld = load_rays(path)
    assert lo.dtype == ld.dtype == np.float64
    np.testing.assert_array_equal(lo, o.astype(np.float64))
    np.testing.assert_array_equal(ld, d.astype(np.float64))


def test_npz_uppercase_extension_and_str_path(tmp_path):
    path = tmp_path / "RAYS.NPZ"
    with open(path, "wb") as f:  # a file object: numpy would append ".npz" to the name
        np.savez_compressed(f, origins=ORIGINS, directions=DIRECTIONS)
    o, d = load_rays(str(path))
    np.testing.assert_array_equal(o, ORIGINS)
    np.testing.assert_array_equal(d, DIRECTIONS)


def test_csv_without_header(tmp_path):
    path = _csv(tmp_path, _rows(np.hstack([ORIGINS, DIRECTIONS])))
    o, d = load_rays(path)
    assert o.dtype == d.dtype == np.float64
    np.testing.assert_array_equal(o, ORIGINS)
    np.testing.assert_array_equal(d, DIRECTIONS)


@pytest.mark.parametrize(
    "header",
    ["x,y,z,dx,dy,dz", "X, Y, Z, DX, DY, DZ", "\ufeffx,y,z,dx,dy,dz"],
    ids=["plain", "spaced-upper", "excel-bom"],
)
def test_csv_with_header(tmp_path, header):
    path = tmp_path / "rays.csv"
    path.write_text(header + "\n" + _rows(np.hstack([ORIGINS, DIRECTIONS])), encoding="utf-8")
    o, d = load_rays(path)
    np.testing.assert_array_equal(o, ORIGINS)
    np.testing.assert_array_equal(d, DIRECTIONS)


def test_csv_number_forms_and_blank_lines(tmp_path):
    text = "\n x , y , z , dx , dy , dz \n\n1E-3, -2.5e+1 ,0,0,0,1\r\n\n+4,.5,-0.,1e0,0,3\n\n"
    o, d = load_rays(_csv(tmp_path, text))
    np.testing.assert_array_equal(o, [[1e-3, -25.0, 0.0], [4.0, 0.5, 0.0]])
    np.testing.assert_array_equal(d, [[0.0, 0.0, 1.0], [1.0, 0.0, 3.0]])


def test_csv_single_ray(tmp_path):
    o, d = load_rays(_csv(tmp_path, "0,0,-1,0,0,1"))
    assert o.shape == d.shape == (1, 3)


def test_rays_from_file_trace_shapes(tmp_path):
    path = tmp_path / "rays.npz"
    np.savez(path, origins=ORIGINS, directions=DIRECTIONS)
    rays = jaxbokeh.Rays(*load_rays(path))
    assert rays.count == 3 and rays.origins.shape == (3, 3)


# ----------------------------------------------------------------------------------------
# errors: each names the file (and the array, line, column or value at fault)


def test_missing_file(tmp_path):
    _error(tmp_path / "nope.npz", "file not found")


@pytest.mark.parametrize("missing", ["origins", "directions"])
def test_npz_missing_array(tmp_path, missing):
    path = tmp_path / "rays.npz"
    arrays = {"origins": ORIGINS, "directions": DIRECTIONS, "wavelength": np.ones(3)}
    del arrays[missing]
    np.savez(path, **arrays)
    present = sorted(arrays)
    _error(path, f"missing array(s) ['{missing}']", f"found {present}")


@pytest.mark.parametrize(
    ("origins", "directions", "fragment"),
    [
        (ORIGINS[:, :2], DIRECTIONS[:, :2], "origins: expected shape (N, 3), got (3, 2)"),
        (ORIGINS, DIRECTIONS[:, 1:], "directions: expected shape (N, 3), got (3, 2)"),
        (ORIGINS.ravel(), DIRECTIONS, "origins: expected shape (N, 3), got (9,)"),
        (ORIGINS[None], DIRECTIONS, "origins: expected shape (N, 3), got (1, 3, 3)"),
        (ORIGINS, DIRECTIONS[:2], "origins (3, 3) and directions (2, 3) differ in shape"),
    ],
    ids=["two-columns", "directions-columns", "flat", "3d", "different-n"],
)
def test_npz_wrong_shape(tmp_path, origins, directions, fragment):
    path = tmp_path / "rays.npz"
    np.savez(path, origins=origins, directions=directions)
    _error(path, fragment)


@pytest.mark.parametrize(
    ("values", "fragment"),
    [
        (np.array([["a", "b", "c"]] * 3), "origins: expected real numbers, got dtype <U1"),
        (ORIGINS + 1j, "origins: expected real numbers, got dtype complex128"),
        (ORIGINS > 0, "origins: expected real numbers, got dtype bool"),
    ],
    ids=["text", "complex", "bool"],
)
def test_npz_non_numeric(tmp_path, values, fragment):
    path = tmp_path / "rays.npz"
    np.savez(path, origins=values, directions=DIRECTIONS)
    _error(path, fragment)


def test_npz_object_array_is_not_unpickled(tmp_path):
    path = tmp_path / "rays.npz"
    np.savez(path, origins=np.array([object()] * 3, dtype=object), directions=DIRECTIONS)
    _error(path, "origins: expected real numbers, got dtype object (objects)")


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        (b"not a zip archive", "not an .npz archive (a zip of .npy arrays, as np.savez writes)"),
        (b"PK\x03\x04truncated", "not an .npz archive"),
    ],
    ids=["text", "truncated-zip"],
)
def test_npz_corrupt(tmp_path, content, fragment):
    path = tmp_path / "rays.npz"
    path.write_bytes(content)
    msg = _error(path, fragment)
    assert "allow_pickle" not in msg  # a text file is not a pickle question


def test_npz_single_array_file(tmp_path):
    path = tmp_path / "rays.npz"
    with open(path, "wb") as f:
        np.save(f, ORIGINS)  # a .npy written under an .npz name
    _error(path, "not an .npz archive")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x,y,z,dx,dy,dz\n0,0,0,0,abc,1\n", "line 2, column dy: expected a number, got 'abc'"),
        ("0,0,0,0,0,1\n0,0,0,0,0,1\n1,2,3,4,5,six\n", "line 3, column dz: expected a number"),
        ("0,0,,0,0,1\n", "line 1, column z: expected a number, got ''"),
        ("0;0;0;0;0;1\n", "line 1: header must be x,y,z,dx,dy,dz, got '0;0;0;0;0;1'"),
    ],
    ids=["word", "late-row", "empty-cell", "semicolons"],
)
def test_csv_non_numeric(tmp_path, text, fragment):
    _error(_csv(tmp_path, text), fragment)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("x,y,z,dx,dy,dz\n1,2\n0,0,0,0,0,1\n", "line 2: expected 6 columns x,y,z,dx,dy,dz, got 2"),
        ("0,0,0,0,0,1,7\n", "line 1: expected 6 columns x,y,z,dx,dy,dz, got 7"),
        ("x,y,z,u,v,w\n0,0,0,0,0,1\n", "line 1: header must be x,y,z,dx,dy,dz, got 'x,y,z,u,v,w'"),
        ("", "no rays"),
        ("x,y,z,dx,dy,dz\n\n", "no rays"),
    ],
    ids=["short-row", "long-row", "bad-header", "empty", "header-only"],
)
def test_csv_wrong_shape(tmp_path, text, fragment):
    _error(_csv(tmp_path, text), fragment)


def test_csv_not_text(tmp_path):
    path = tmp_path / "rays.csv"
    path.write_bytes(b"\xff\xfe\x00\x01\x02")
    _error(path, "not UTF-8 text")


@pytest.mark.parametrize("name", ["rays.txt", "rays.npy", "rays", "rays.csv.gz"])
def test_unsupported_extension(tmp_path, name):
    path = tmp_path / name
    path.write_text("0,0,0,0,0,1\n")
    _error(path, "unsupported rays file type", "(use .npz or .csv)")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_npz(tmp_path, bad):
    path = tmp_path / "rays.npz"
    d = DIRECTIONS.copy()
    d[2, 1] = bad
    np.savez(path, origins=ORIGINS, directions=d)
    _error(path, "directions: contains non-finite values (1 row(s), first: row 2 = ")


@pytest.mark.parametrize("bad", ["nan", "inf", "-Infinity"])
def test_non_finite_csv(tmp_path, bad):
    text = f"0,0,0,0,0,1\n{bad},0,0,0,0,1\n"
    _error(_csv(tmp_path, text), "origins: contains non-finite values (1 row(s), first: row 1 = ")


def test_non_finite_first_csv_row_is_not_taken_for_a_header(tmp_path):
    _error(_csv(tmp_path, "nan,0,0,0,0,1\n"), "origins: contains non-finite values")


def test_zero_direction(tmp_path):
    path = tmp_path / "rays.npz"
    d = DIRECTIONS.copy()
    d[1] = 0.0
    np.savez(path, origins=ORIGINS, directions=d)
    _error(path, "directions: zero-length direction in 1 row(s), first: row 1")
