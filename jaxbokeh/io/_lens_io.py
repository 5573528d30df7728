"""Loading lenses and rays from files (the only place numerics meet the file system)."""

from __future__ import annotations

import pathlib

import jax.numpy as jnp
import numpy as np

from jaxbokeh.io._prescription import load_prescription
from jaxbokeh.lens._build import lens_from_prescription
from jaxbokeh.lens._system import LensSystem

__all__ = ["load_lens", "load_rays", "RaysFileError"]


class RaysFileError(ValueError):
    """A rays file that cannot be read; names the file, the key and the value."""


def load_lens(path: str | pathlib.Path, dtype=jnp.float32) -> LensSystem:
    """Read a YAML lens data sheet and build its `LensSystem` (float32 unless asked)."""
    p = load_prescription(path)
    return lens_from_prescription(p, dtype)


def load_rays(path: str | pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    """Read user rays: `.npz` with `origins` (N, 3) and `directions` (N, 3), or `.csv`
    with columns x, y, z, dx, dy, dz (a header row naming them is optional). mm, float64."""
    path = pathlib.Path(path)
    if not path.exists():
        raise RaysFileError(f"{path}: file not found")
    if path.suffix.lower() == ".npz":
        with np.load(path) as f:
            missing = [k for k in ("origins", "directions") if k not in f.files]
            if missing:
                raise RaysFileError(f"{path}: missing array(s) {missing}; found {sorted(f.files)}")
            o, d = np.asarray(f["origins"], np.float64), np.asarray(f["directions"], np.float64)
    elif path.suffix.lower() == ".csv":
        text = path.read_text().strip().splitlines()
        rows = [line for line in text if line.strip()]
        if rows and not rows[0].replace(",", "").replace(".", "").replace("-", "").replace("e", "").replace("+", "").replace(" ", "").isdigit():
            header = [h.strip().lower() for h in rows[0].split(",")]
            if header != ["x", "y", "z", "dx", "dy", "dz"]:
                raise RaysFileError(f"{path}: header must be x,y,z,dx,dy,dz, got {rows[0]!r}")
            rows = rows[1:]
        try:
            a = np.array([[float(v) for v in r.split(",")] for r in rows], np.float64)
        except ValueError as e:
            raise RaysFileError(f"{path}: non-numeric value ({e})") from None
        if a.ndim != 2 or a.shape[1] != 6:
            raise RaysFileError(f"{path}: expected 6 columns x,y,z,dx,dy,dz, got shape {a.shape}")
        o, d = a[:, :3], a[:, 3:]
    else:
        raise RaysFileError(f"{path}: unsupported rays file type {path.suffix!r} (use .npz or .csv)")
    for name, v in (("origins", o), ("directions", d)):
        if v.ndim != 2 or v.shape[1] != 3:
            raise RaysFileError(f"{path}: {name}: expected shape (N, 3), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise RaysFileError(f"{path}: {name}: contains non-finite values")
    if o.shape != d.shape:
        raise RaysFileError(f"{path}: origins {o.shape} and directions {d.shape} differ in shape")
    return o, d


