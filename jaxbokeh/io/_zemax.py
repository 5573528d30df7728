"""Zemax OpticStudio sequential `.zmx` files -> our prescription mapping.

Supported: `UNIT` (MM, CM, IN, M/METER), `SURF n` blocks with `TYPE STANDARD` or
`TYPE EVENASPH`, `CURV`, `DISZ` (a number or `INFINITY`), `DIAM` (a semi-diameter),
`CONI`, `PARM n v` (EVENASPH: `PARM 1` is the r^2 coefficient, `PARM 2` r^4, ...),
`GLAS name ... nd vd ...` (the catalog name and its fallback index and Abbe number),
`STOP`, `COMM`, and `GCAT` (the catalogs to look glass names up in, in order; catalogs
we do not ship are skipped). Surface 0 is the object (its distance is a conjugate, not part of the
lens), the last surface is the image plane (the thickness before it is the image
distance). Files may be UTF-16 with a byte-order mark, UTF-8 or ASCII. Anything else that
changes the geometry (coordinate breaks, tilts and decenters, mirrors, other surface
types) is rejected with the line number and the surface.
"""

from __future__ import annotations

import pathlib

from jaxbokeh.io._prescription import PrescriptionError

__all__ = ["ZemaxError", "read_zmx", "parse_zmx"]

_UNITS = {"MM": 1.0, "CM": 10.0, "IN": 25.4, "M": 1000.0, "METER": 1000.0, "METERS": 1000.0}
_TYPES = {"STANDARD", "EVENASPH"}
# geometry-changing keywords we do not model: reject rather than ignore
# (`MIRR 2 0`, on every surface of real OpticStudio files, is mirror-substrate drawing
# metadata, not a mirror: mirrors are `GLAS MIRROR`)
_REJECT = {
    "SCBD": "surface tilt/decenter (SCBD)",
    "TILT": "tilt",
    "DECX": "decenter",
    "DECY": "decenter",
    "XDAT": "extra data (non-standard surface)",
}


class ZemaxError(PrescriptionError):
    """A `.zmx` file that cannot be imported; names the file, line and surface."""

    def __init__(self, message: str):
        source, _, problem = message.partition(": ")
        super().__init__(source, [problem])


def read_zmx(path: str | pathlib.Path) -> str:
    """The text of a `.zmx` file: UTF-16 (with BOM), UTF-8 (with or without BOM) or ASCII."""
    path = pathlib.Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ZemaxError(f"{path}: cannot read file: {e.strerror}") from None
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        return raw.decode("utf-16")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def _number(tok: str, where: str) -> float:
    try:
        return float(tok)
    except ValueError:
        raise ZemaxError(f"{where}: expected a number, got {tok!r}") from None


def parse_zmx(text: str, source: str = "<zmx>") -> dict:
    """Turn `.zmx` text into a mapping in the YAML prescription format (mm)."""
    scale = 1.0
    catalogs: list[str] = []
    surfs: list[dict] = []
    cur = None
    for lineno, line in enumerate(text.splitlines(), 1):
        tok = line.split()
        if not tok:
            continue
        key = tok[0].upper()
        where = f"{source}: line {lineno}"
        if key == "UNIT" and len(tok) > 1:
            unit = tok[1].upper()
            if unit not in _UNITS:
                raise ZemaxError(f"{where}: UNIT {tok[1]!r} is not supported (MM, CM, IN, M)")
            scale = _UNITS[unit]
        elif key == "GCAT":
            from jaxbokeh.io._glass_catalog import VENDORS

            catalogs = [t.upper() for t in tok[1:] if t.upper() in VENDORS]
        elif key == "SURF":
            cur = {"index": int(_number(tok[1], where)), "line": lineno, "type": "STANDARD",
                   "curv": 0.0, "disz": 0.0, "diam": 0.0, "coni": 0.0, "parm": {}, "glas": None,
                   "stop": False, "comment": ""}  # fmt: skip
            surfs.append(cur)
        elif cur is None:
            continue  # header lines before the first surface
        else:
            _surface_line(cur, key, tok, line, f"{where} (surface {cur['index']})")
    if len(surfs) < 3:
        raise ZemaxError(f"{source}: expected an object, at least one lens surface and an image "
                         f"surface, found {len(surfs)} SURF block(s)")  # fmt: skip
    out = _to_mapping(surfs, scale, source)
    if catalogs:
        out["glass_catalogs"] = catalogs
    return out


def _surface_line(cur: dict, key: str, tok: list[str], line: str, where: str) -> None:
    if key == "TYPE":
        kind = tok[1].upper() if len(tok) > 1 else ""
        if kind not in _TYPES:
            raise ZemaxError(f"{where}: surface type {kind or '?'} is not supported "
                             f"(only STANDARD and EVENASPH)")  # fmt: skip
        cur["type"] = kind
    elif key == "CURV":
        cur["curv"] = _number(tok[1], where)
    elif key == "DISZ":
        cur["disz"] = float("inf") if tok[1].upper().startswith("INF") else _number(tok[1], where)
    elif key == "DIAM":
        cur["diam"] = _number(tok[1], where)
    elif key == "CONI":
        cur["coni"] = _number(tok[1], where)
    elif key == "PARM":
        cur["parm"][int(_number(tok[1], where))] = _number(tok[2], where)
    elif key == "GLAS":
        name = tok[1]
        if name.upper() == "MIRROR":
            raise ZemaxError(f"{where}: mirrors are not supported (GLAS MIRROR)")
        nums = [_number(t, where) for t in tok[2:6]] if len(tok) >= 6 else []
        nd, vd = (nums[2], nums[3]) if nums else (0.0, 0.0)
        cur["glas"] = (name, nd, vd)
    elif key == "STOP":
        cur["stop"] = True
    elif key == "COMM":
        cur["comment"] = line.strip()[4:].strip()
    elif key in _REJECT:
        raise ZemaxError(f"{where}: {_REJECT[key]} is not supported ({key})")


def _to_mapping(surfs: list[dict], s: float, source: str) -> dict:
    lens = surfs[1:-1]  # drop object and image surfaces
    out = []
    for z in lens:
        where = f"{source}: line {z['line']} (surface {z['index']})"
        if z["disz"] == float("inf"):
            raise ZemaxError(f"{where}: DISZ INFINITY inside the lens")
        surf = {
            "id": str(z["index"]),
            "radius": None if z["curv"] == 0 else s / z["curv"],
            "thickness": z["disz"] * s,
            "semi_diameter": z["diam"] * s,
            "conic": z["coni"],
            "material": None,
            "stop": z["stop"],
        }
        if z["type"] == "EVENASPH":
            # PARM n multiplies r^(2n); lengths scale as s, so A_p scales as s^(1 - p)
            surf["aspheric"] = {
                2 * n: a * s ** (1 - 2 * n) for n, a in z["parm"].items() if n >= 1 and a
            }
        if z["glas"] is not None:
            name, nd, vd = z["glas"]
            if name.upper().startswith("___BLANK"):  # a model glass: nd/vd are the glass
                surf["material"] = {"nd": nd} | ({"vd": vd} if vd else {})
            else:  # Zemax semantics: the catalog name wins, nd/vd are its fallback
                surf["material"] = (
                    {"glass": name} | ({"nd": nd} if nd else {}) | ({"vd": vd} if vd else {})
                )
                if nd:
                    surf["material"]["fallback"] = True
        if z["comment"]:
            surf["comment"] = z["comment"]
        out.append(surf)
    return {"name": pathlib.Path(source).stem, "surfaces": out}
