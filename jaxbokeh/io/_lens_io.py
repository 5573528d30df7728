"""Loading lenses and rays from files (the only place numerics meet the file system)."""

from __future__ import annotations

import pathlib
import zipfile

import jax.numpy as jnp
import numpy as np

from jaxbokeh.io._errors import InputError
from jaxbokeh.io._prescription import load_prescription
from jaxbokeh.lens._build import lens_from_prescription
from jaxbokeh.lens._system import LensSystem

__all__ = ["load_lens", "load_rays", "RaysFileError"]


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


def load_rays(path: str | pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    """Read user rays: `.npz` with `origins` (N, 3) and `directions` (N, 3), or `.csv`
    with columns x, y, z, dx, dy, dz (a header row naming them is optional). mm, float64.

    Directions need not be unit length but must be non-zero; every value must be finite.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise RaysFileError(f"{path}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        o, d = _read_npz(path)
    elif suffix == ".csv":
        a = _read_csv(path)
        o, d = a[:, :3], a[:, 3:]
    else:
        raise RaysFileError(
            f"{path}: unsupported rays file type {path.suffix!r} (use .npz or .csv)"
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
    if o.shape != d.shape:
        raise RaysFileError(f"{path}: origins {o.shape} and directions {d.shape} differ in shape")
    zero = np.nonzero(~np.any(d != 0, axis=1))[0]
    if zero.size:
        raise RaysFileError(
            f"{path}: directions: zero-length direction in {zero.size} row(s), "
            f"first: row {int(zero[0])}"
        )
    return o, d


def _read_npz(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        f = np.load(path, allow_pickle=False)
        if not isinstance(f, np.lib.npyio.NpzFile):
            raise RaysFileError(f"{path}: not an .npz archive (a single np.save array?)")
        with f:
            missing = [k for k in ("origins", "directions") if k not in f.files]
            if missing:
                raise RaysFileError(f"{path}: missing array(s) {missing}; found {sorted(f.files)}")
            arrays = [f["origins"], f["directions"]]
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise RaysFileError(f"{path}: not a readable .npz archive of arrays ({e})") from None
    out = []
    for name, v in zip(("origins", "directions"), arrays, strict=True):
        if not (np.issubdtype(v.dtype, np.integer) or np.issubdtype(v.dtype, np.floating)):
            raise RaysFileError(f"{path}: {name}: expected real numbers, got dtype {v.dtype}")
        out.append(np.asarray(v, np.float64))
    return out[0], out[1]


_CSV_HEADER = ["x", "y", "z", "dx", "dy", "dz"]


def _read_csv(path: pathlib.Path) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as e:
        raise RaysFileError(f"{path}: not UTF-8 text (byte {e.start}): {e.reason}") from None
    rows = [(n, line) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
    if rows:
        first = [c.strip() for c in rows[0][1].split(",")]
        if not any(_is_float(c) for c in first):
            if [c.lower() for c in first] != _CSV_HEADER:
                raise RaysFileError(
                    f"{path}: line {rows[0][0]}: header must be x,y,z,dx,dy,dz, got {rows[0][1]!r}"
                )
            rows = rows[1:]
    if not rows:
        raise RaysFileError(f"{path}: no rays (expected rows of 6 columns x,y,z,dx,dy,dz)")
    values = []
    for n, line in rows:
        cells = [c.strip() for c in line.split(",")]
        if len(cells) != 6:
            raise RaysFileError(
                f"{path}: line {n}: expected 6 columns x,y,z,dx,dy,dz, got {len(cells)}: {line!r}"
            )
        for col, c in zip(_CSV_HEADER, cells, strict=True):
            if not _is_float(c):
                raise RaysFileError(f"{path}: line {n}, column {col}: expected a number, got {c!r}")
        values.append([float(c) for c in cells])
    return np.array(values, np.float64)


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True
