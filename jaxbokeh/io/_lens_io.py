"""Loading lenses and rays from files (the only place numerics meet the file system)."""

from __future__ import annotations

import pathlib
import zipfile

import jax.numpy as jnp
import numpy as np

from jaxbokeh.io._errors import InputError, show_value
from jaxbokeh.io._limits import (  # noqa: F401 (names of this module, as before)
    MAX_ABS_MM,
    MAX_RAYS,
    WAVELENGTH_RANGE_NM,
    index_problem,
    wavelength_problem,
)
from jaxbokeh.io._prescription import load_prescription
from jaxbokeh.lens._build import lens_from_prescription
from jaxbokeh.lens._system import LensSystem

__all__ = ["load_lens", "load_rays", "RaysFileError", "MAX_RAYS", "WAVELENGTH_RANGE_NM"]


class RaysFileError(InputError):
    """A rays file that cannot be read; names the file, the key and the value."""


def load_lens(
    path: str | pathlib.Path, dtype=jnp.float32, catalog_glass: bool = True
) -> LensSystem:
    """Read a lens data sheet (YAML or `.zmx`) and build its `LensSystem` (float32 unless
    asked). `catalog_glass=False`: the n_d/V_d model on every surface (stated n_d exactly
    at the d-line), ignoring resolved catalog glasses."""
    p = load_prescription(path)
    return lens_from_prescription(p, dtype, catalog_glass)


def load_rays(
    path: str | pathlib.Path, max_rays: int | None = MAX_RAYS
) -> tuple[np.ndarray, np.ndarray]:
    """Read user rays: `.npz` with `origins` (N, 3) and `directions` (N, 3), or `.csv`
    with columns x, y, z, dx, dy, dz (a header row naming them is optional). mm, float64.

    Directions need not be unit length but must be non-zero; every value must be finite
    and at most `MAX_ABS_MM` (1e6) in magnitude, so that a float32 trace stays finite. At
    most `max_rays` rows (default `MAX_RAYS`, 4096^2; None: no limit), checked before the
    arrays are read.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise RaysFileError(f"{path}: file not found")
    if not path.is_file():
        raise RaysFileError(f"{path}: not a file (a directory?)")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        o, d = _read_npz(path, max_rays)
    elif suffix == ".csv":
        a = _read_csv(path, max_rays)
        o, d = a[:, :3], a[:, 3:]
    else:
        raise RaysFileError(
            f"{path}: unsupported rays file type {show_value(path.suffix)} (use .npz or .csv)"
        )
    for name, v in (("origins", o), ("directions", d)):
        if v.ndim != 2 or v.shape[1] != 3:
            raise RaysFileError(f"{path}: {name}: expected shape (N, 3), got {v.shape}")
        bad = np.nonzero(~np.all(np.isfinite(v), axis=1))[0]
        if bad.size:
            raise RaysFileError(
                f"{path}: {name}: contains non-finite values ({bad.size} row(s), first: row "
                f"{int(bad[0])} = {v[bad[0]].tolist()})"
            )
        big = np.nonzero(np.any(np.abs(v) > MAX_ABS_MM, axis=1))[0]
        if big.size:
            raise RaysFileError(
                f"{path}: {name}: values beyond +-{MAX_ABS_MM:g} ({big.size} row(s), first: "
                f"row {int(big[0])} = {v[big[0]].tolist()}); such magnitudes overflow a "
                f"float32 trace"
            )
    if o.shape != d.shape:
        raise RaysFileError(f"{path}: origins {o.shape} and directions {d.shape} differ in shape")
    if o.shape[0] == 0:
        raise RaysFileError(f"{path}: no rays (origins and directions have 0 rows)")
    short = np.nonzero(np.max(np.abs(d), axis=1) < 1 / MAX_ABS_MM)[0]
    if short.size:
        raise RaysFileError(
            f"{path}: directions: zero-length direction in {short.size} row(s), "
            f"first: row {int(short[0])} = {d[short[0]].tolist()} (every direction needs a "
            f"component of magnitude >= {1 / MAX_ABS_MM:g})"
        )
    return o, d


def _too_many(path, rows: int, max_rays: int | None) -> None:
    if max_rays is not None and rows > max_rays:
        gb = rows * 6 * 8 / 1e9
        raise RaysFileError(
            f"{path}: {rows} rays (about {gb:.3g} GB as float64 before tracing); the limit is "
            f"{max_rays} rays"
        )


def _npz_header(zf: zipfile.ZipFile, key: str):
    """(shape, dtype) of the array `key` in an .npz, read from its header only."""
    fmt = np.lib.format
    with zf.open(f"{key}.npy") as fh:
        version = fmt.read_magic(fh)
        read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read(fh)
    return shape, dtype


def _read_npz(path: pathlib.Path, max_rays: int | None) -> tuple[np.ndarray, np.ndarray]:
    with open(path, "rb") as fh:
        head = fh.read(8)
    if head.startswith(b"\x93NUMPY"):
        raise RaysFileError(f"{path}: not an .npz archive (a single np.save array?)")
    if not zipfile.is_zipfile(path):
        raise RaysFileError(
            f"{path}: not an .npz archive (a zip of .npy arrays, as np.savez writes); "
            f"it starts with {show_value(head)}"
        )
    try:
        with zipfile.ZipFile(path) as zf:
            names = {n.removesuffix(".npy") for n in zf.namelist()}
            missing = [k for k in ("origins", "directions") if k not in names]
            if missing:
                raise RaysFileError(f"{path}: missing array(s) {missing}; found {sorted(names)}")
            for key in ("origins", "directions"):
                shape, dtype = _npz_header(zf, key)
                if dtype.hasobject:  # never unpickled
                    raise RaysFileError(
                        f"{path}: {key}: expected real numbers, got dtype {dtype} (objects)"
                    )
                _too_many(path, int(np.prod(shape[:1] or (1,))), max_rays)
        with np.load(path, allow_pickle=False) as f:
            arrays = [f["origins"], f["directions"]]
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        if isinstance(e, RaysFileError):
            raise
        why = show_value(str(e), 200)[1:-1]
        raise RaysFileError(f"{path}: not a readable .npz archive of arrays ({why})") from None
    out = []
    for name, v in zip(("origins", "directions"), arrays, strict=True):
        if not (np.issubdtype(v.dtype, np.integer) or np.issubdtype(v.dtype, np.floating)):
            raise RaysFileError(f"{path}: {name}: expected real numbers, got dtype {v.dtype}")
        out.append(np.asarray(v, np.float64))
    return out[0], out[1]


_CSV_HEADER = ["x", "y", "z", "dx", "dy", "dz"]


def _csv_lines(path: pathlib.Path):
    """(line number, text) of the non-blank lines of a UTF-8 file."""
    try:
        with open(path, encoding="utf-8-sig") as fh:
            for n, line in enumerate(fh, 1):
                if line.strip():
                    yield n, line.rstrip("\r\n")
    except UnicodeDecodeError as e:
        raise RaysFileError(f"{path}: not UTF-8 text (byte {e.start}): {e.reason}") from None


def _read_csv(path: pathlib.Path, max_rays: int | None) -> np.ndarray:
    values = []
    header_seen = False
    for n, line in _csv_lines(path):
        cells = [c.strip() for c in line.split(",")]
        if not values and not header_seen and not any(_is_float(c) for c in cells):
            if [c.lower() for c in cells] != _CSV_HEADER:
                raise RaysFileError(
                    f"{path}: line {n}: header must be x,y,z,dx,dy,dz, got {show_value(line)}"
                )
            header_seen = True
            continue
        if len(cells) != 6:
            raise RaysFileError(
                f"{path}: line {n}: expected 6 columns x,y,z,dx,dy,dz, got {len(cells)}: "
                f"{show_value(line)}"
            )
        for col, c in zip(_CSV_HEADER, cells, strict=True):
            if not _is_float(c):
                raise RaysFileError(
                    f"{path}: line {n}, column {col}: expected a number, got {show_value(c)}"
                )
        values.append([float(c) for c in cells])
        if max_rays is not None and len(values) > max_rays:
            raise RaysFileError(
                f"{path}: more than {max_rays} rays (line {n}); the limit is {max_rays} rays"
            )
    if not values:
        raise RaysFileError(f"{path}: no rays (expected rows of 6 columns x,y,z,dx,dy,dz)")
    return np.array(values, np.float64)


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True
