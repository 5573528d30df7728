"""Zemax OpticStudio sequential `.zmx` files -> our prescription mapping.

Supported: `UNIT` (MM, CM, IN, M/METER), `SURF n` blocks with `TYPE STANDARD` or
`TYPE EVENASPH`, `CURV`, `DISZ` (a number or `INFINITY`), `DIAM` (a semi-diameter),
`CONI`, `PARM n v` (EVENASPH: `PARM 1` is the r^2 coefficient, `PARM 2` r^4, ...),
`GLAS name ... nd vd ...` (the catalog name; its nd/vd are OpticStudio's placeholders,
used only with `glass_source: nd_vd`), `STOP`, `COMM`, and `GCAT` (the catalogs to look glass
names up in first; catalogs we do not ship are skipped). Surface 0 is the object (its
distance is a conjugate, not part of the lens), the last surface is the image plane (the
thickness before it is the image distance). Files may be UTF-16 with a byte-order mark,
UTF-8 or ASCII. Anything else that changes the geometry (coordinate breaks, tilts and
decenters, mirrors, other surface types) is rejected with the line number and the surface.

The reader is strict about structure, so that a damaged or truncated file is an error
rather than a different lens: surfaces are numbered 0, 1, 2, ... without gaps; every
surface between object and image states its thickness (`DISZ`) and semi-diameter
(`DIAM`); the image surface is flat, has no glass and no thickness after it; a keyword
that needs a value has one; numbers are finite; a line holds no control characters. A
file cut short therefore either ends on a complete image block (and is the shorter lens
it spells) or fails, naming the line.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import re
import stat

from jaxbokeh.io._errors import show_value
from jaxbokeh.io._prescription import PrescriptionError

__all__ = [
    "ZemaxError",
    "read_zmx",
    "decode_zmx",
    "parse_zmx",
    "load_zmx",
    "MAX_BYTES",
    "MAX_SURFACES",
]

MAX_BYTES = 16 * 2**20  # a real export is tens of kB
MAX_SURFACES = 1000
MAX_PARM = 15  # EVENASPH PARM n multiplies r^(2n); our aspheric powers stop at 30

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
# keywords that need a value, and how many tokens after the keyword
_NEEDS = {"CURV": 1, "DISZ": 1, "DIAM": 1, "CONI": 1, "PARM": 2, "GLAS": 1, "TYPE": 1}
_ONCE = {*_NEEDS, "COMM"}  # keywords a surface may state only once (PARM: once per number)
_FIELDS = {"CURV": "curv", "DIAM": "diam", "CONI": "coni"}  # a plain number into a _Surf field
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")
# which keyword a prescription key comes from (to name the line of a later problem)
_KEY_OF = {
    "radius": "CURV",
    "thickness": "DISZ",
    "semi_diameter": "DIAM",
    "conic": "CONI",
    "aspheric": "PARM",
    "material": "GLAS",
    "stop": "STOP",
}


class ZemaxError(PrescriptionError):
    """A `.zmx` file that cannot be imported; names the file, line, surface and value."""

    def __init__(self, source: str, problems: list[str] | str | None = None):
        if problems is None:  # one message, 'source: problem'
            source, _, problems = source.partition(": ")
        super().__init__(source, [problems] if isinstance(problems, str) else problems)


def read_zmx(path: str | pathlib.Path) -> str:
    """The text of a `.zmx` file: UTF-16 (with BOM), UTF-8 (with or without BOM) or ASCII
    (anything else that is not UTF-8 is read as Latin-1). At most `MAX_BYTES`."""
    path = pathlib.Path(path)
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise ZemaxError(str(path), "not a regular file")
        if info.st_size > MAX_BYTES:
            raise ZemaxError(str(path), _too_big(info.st_size))
        with open(path, "rb") as f:
            raw = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise ZemaxError(str(path), f"cannot read file: {e.strerror}") from None
    if len(raw) > MAX_BYTES:  # grew while being read
        raise ZemaxError(str(path), _too_big(len(raw)))
    return decode_zmx(raw, str(path))


def _too_big(n: int) -> str:
    return (
        f"file of {n} bytes is larger than the {MAX_BYTES} bytes (MAX_BYTES) a .zmx lens may have"
    )


def decode_zmx(raw: bytes, source: str = "<zmx>") -> str:
    """Bytes of a `.zmx` file as text (see `read_zmx`); damaged UTF-16 is an error."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        if len(raw) % 2:
            raise ZemaxError(
                source,
                f"UTF-16 file with an odd number of bytes ({len(raw)}): cut short or damaged",
            )
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError as e:
            raise ZemaxError(
                source,
                f"not valid UTF-16 at byte {e.start}: {e.reason} "
                f"(got {show_value(raw[e.start : e.end])})",
            ) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


@dataclasses.dataclass
class _Surf:
    """One `SURF n` block as read; `lines` maps each keyword to the line it was on."""

    index: int
    line: int
    type: str = "STANDARD"
    curv: float = 0.0
    disz: float | None = None
    diam: float | None = None
    coni: float = 0.0
    parm: dict[int, float] = dataclasses.field(default_factory=dict)
    glas: tuple[str, float, float] | None = None
    stop: bool = False
    comment: str = ""
    lines: dict[str, int] = dataclasses.field(default_factory=dict)

    def where(self, key: str | None = None) -> str:
        line = self.lines.get(key, self.line) if key else self.line
        return f"line {line} (surface {self.index})"


def parse_zmx(text: str, source: str = "<zmx>") -> dict:
    """Turn `.zmx` text into a mapping in the YAML prescription format (mm).

    Raises `ZemaxError` naming the file, line, surface and value of the first problem.
    """
    return _parse(text, source)[0]


def load_zmx(path: str | pathlib.Path):
    """Read, parse and validate a `.zmx` file into a `Prescription`; later problems (glass,
    crossing surfaces, ...) name the line and the Zemax surface too."""
    from jaxbokeh.io._prescription import parse_prescription

    source = str(path)
    mapping, surfs = _parse(read_zmx(path), source)
    try:
        pres = parse_prescription(mapping, source=source)
    except PrescriptionError as e:
        raise ZemaxError(source, [_locate(p, surfs) for p in e.problems]) from None
    if not pres.notes:
        return pres
    return dataclasses.replace(pres, notes=tuple(_locate(n, surfs) for n in pres.notes))


def _locate(problem: str, lens: list[_Surf]) -> str:
    """Prefix a prescription problem `surfaces[i].key: ...` with its Zemax line and surface."""
    m = re.match(r"surfaces\[(\d+)\](?:\.(\w+))?", problem)
    if not m or int(m.group(1)) >= len(lens):
        return problem
    return f"{lens[int(m.group(1))].where(_KEY_OF.get(m.group(2) or ''))}: {problem}"


def _parse(text: str, source: str) -> tuple[dict, list[_Surf]]:
    scale = 1.0
    catalogs: list[str] = []
    surfs: list[_Surf] = []
    lines = re.split(r"\r\n|\r|\n", text)
    if lines and lines[-1] == "\x1a":  # a DOS end-of-file mark
        lines.pop()
    for lineno, line in enumerate(lines, 1):
        cur = surfs[-1] if surfs else None
        where = f"line {lineno}" + (f" (surface {cur.index})" if cur else "")
        bad = _CONTROL.search(line)
        if bad:
            raise ZemaxError(
                source,
                f"{where}: control character {bad.group()!r} at column "
                f"{bad.start() + 1} (a damaged file?), got "
                f"{show_value(line)}",
            )
        tok = line.split()
        if not tok:
            continue
        key = tok[0].upper()
        if key in ("UNIT", "SURF") and len(tok) < 2:
            raise ZemaxError(source, f"{where}: {key} needs a value, got {show_value(line)}")
        if key == "UNIT":
            unit = tok[1].upper()
            if unit not in _UNITS:
                raise ZemaxError(
                    source, f"{where}: UNIT {show_value(tok[1])} is not supported (MM, CM, IN, M)"
                )
            scale = _UNITS[unit]
        elif key == "GCAT":
            from jaxbokeh.io._glass_catalog import VENDORS

            catalogs = [t.upper() for t in tok[1:] if t.upper() in VENDORS]
        elif key == "SURF":
            surfs.append(_new_surface(tok[1], surfs, lineno, source))
        elif cur is not None:  # header lines before the first surface are not ours
            _surface_line(cur, key, tok, line, lineno, (source, where))
    _check_structure(surfs, source, len(lines))
    out = _to_mapping(surfs, scale, source)
    if catalogs:
        out["glass_catalogs"] = catalogs
    return out, surfs[1:-1]


def _new_surface(tok: str, surfs: list[_Surf], lineno: int, source: str) -> _Surf:
    want = len(surfs)
    if not re.fullmatch(r"\d{1,9}", tok):
        raise ZemaxError(
            source, f"line {lineno}: SURF expects a surface number, got {show_value(tok)}"
        )
    n = int(tok)
    if n != want:
        seen = next((s for s in surfs if s.index == n), None)
        why = (
            f"surface {n} is given twice (first at line {seen.line})"
            if seen
            else f"expected SURF {want}: surfaces are numbered 0, 1, 2, ... in order"
        )
        raise ZemaxError(source, f"line {lineno}: SURF {n}: {why}")
    if want >= MAX_SURFACES:
        raise ZemaxError(
            source,
            f"line {lineno}: more than {MAX_SURFACES} surfaces "
            f"(MAX_SURFACES, the limit a lens may have)",
        )
    return _Surf(n, lineno)


def _fail(at: tuple[str, str], problem: str) -> ZemaxError:
    """The error for `problem` at `at` = (file, 'line N (surface S)')."""
    return ZemaxError(at[0], f"{at[1]}: {problem}")


def _number(tok: str, key: str, at: tuple[str, str]) -> float:
    if not _NUMBER.fullmatch(tok):
        raise _fail(at, f"{key} expects a number, got {show_value(tok)}")
    x = float(tok)
    if not math.isfinite(x):
        raise _fail(at, f"{key} expects a finite number, got {show_value(tok)}")
    return x


def _surface_line(cur: _Surf, key: str, tok: list[str], line: str, lineno: int, at) -> None:
    if len(tok) <= _NEEDS.get(key, 0):
        raise _fail(at, f"{key} needs {_NEEDS[key]} value(s), got {show_value(line)}")
    slot = f"PARM {tok[1]}" if key == "PARM" else key
    if slot in cur.lines and key in _ONCE:
        raise _fail(
            at,
            f"{slot} is given twice in surface {cur.index} (lines "
            f"{cur.lines[slot]} and {lineno}), got {show_value(line)}",
        )
    cur.lines.setdefault(slot, lineno)
    cur.lines.setdefault(key, lineno)
    if key == "TYPE":
        kind = tok[1].upper()
        if kind not in _TYPES:
            raise _fail(
                at,
                f"surface type {show_value(tok[1])} is not supported (only STANDARD and EVENASPH)",
            )
        cur.type = kind
    elif key in _FIELDS:
        setattr(cur, _FIELDS[key], _number(tok[1], key, at))
    elif key == "DISZ":
        inf = tok[1].upper() in ("INFINITY", "INF")
        cur.disz = math.inf if inf else _number(tok[1], key, at)
    elif key == "PARM":
        if not re.fullmatch(r"\d{1,3}", tok[1]):
            raise _fail(at, f"PARM expects an integer parameter number, got {show_value(tok[1])}")
        cur.parm[int(tok[1])] = _number(tok[2], f"PARM {tok[1]}", at)
    elif key == "GLAS":
        _glas(cur, tok, line, at)
    elif key == "STOP":
        cur.stop = True
    elif key == "COMM":
        cur.comment = line.strip()[4:].strip()
    elif key in _REJECT:
        raise _fail(at, f"{_REJECT[key]} is not supported ({key})")


def _glas(cur: _Surf, tok: list[str], line: str, at: tuple[str, str]) -> None:
    name = tok[1]
    if name.upper() == "MIRROR":
        raise _fail(at, "mirrors are not supported (GLAS MIRROR)")
    if 2 < len(tok) < 6:
        raise _fail(
            at,
            f"GLAS expects a name and then at least 4 numbers (the 3rd "
            f"and 4th are nd and vd), got {show_value(line.strip())}",
        )
    nums = [_number(t, "GLAS", at) for t in tok[2:6]]
    nd, vd = (nums[2], nums[3]) if nums else (0.0, 0.0)
    cur.glas = (name, nd, vd)


def _check_structure(surfs: list[_Surf], source: str, nlines: int) -> None:
    """What a complete sequential file has: object, lens surfaces, a flat image."""
    if len(surfs) < 3:
        raise ZemaxError(
            source,
            f"line {nlines} (end of file): expected an object, at least "
            f"one lens surface and an image surface, found {len(surfs)} "
            f"SURF block(s) (a file cut short?)",
        )
    obj, lens, image = surfs[0], surfs[1:-1], surfs[-1]
    cut = f"(the file may be cut short after surface {image.index})"
    if obj.glas is not None:
        raise ZemaxError(
            source,
            f"{obj.where('GLAS')}: an object in a medium (GLAS on the "
            f"object surface) is not supported",
        )
    if image.glas is not None:
        raise ZemaxError(
            source,
            f"{image.where('GLAS')}: the last surface, the image, has GLAS "
            f"{show_value(image.glas[0])}; an image surface has no glass "
            f"{cut}",
        )
    if image.disz not in (None, 0.0):
        raise ZemaxError(
            source,
            f"{image.where('DISZ')}: the last surface, the image, has DISZ "
            f"{image.disz!r}; an image surface has thickness 0 {cut}",
        )
    if image.curv != 0.0 or (image.type == "EVENASPH" and any(image.parm.values())):
        raise ZemaxError(
            source,
            f"{image.where('CURV')}: the last surface, the image, is "
            f"curved (CURV {image.curv!r}); only a flat image plane is "
            f"supported {cut}",
        )
    for z in lens:
        end = f" {cut}" if z is lens[-1] else ""
        if z.disz is None:
            raise ZemaxError(
                source,
                f"{z.where()}: no DISZ line: every surface between object and image needs its "
                f"thickness{end}",
            )
        if z.disz == math.inf:
            raise ZemaxError(source, f"{z.where('DISZ')}: DISZ INFINITY inside the lens")
        if z.diam is None:
            raise ZemaxError(
                source,
                f"{z.where()}: no DIAM line: every surface between object and image needs its "
                f"semi-diameter{end}",
            )
        if not z.diam > 0:
            raise ZemaxError(
                source, f"{z.where('DIAM')}: DIAM (the semi-diameter) must be > 0, got {z.diam!r}"
            )
    glass = [z for z in lens if z.glas is not None]
    if not glass:
        raise ZemaxError(
            source,
            f"{image.where()}: no surface between object and image has a "
            f"GLAS: nothing refracts {cut}",
        )
    if lens[-1].glas is not None:
        raise ZemaxError(
            source,
            f"{image.where()}: the image lies inside GLAS "
            f"{show_value(lens[-1].glas[0])} of surface {lens[-1].index}; "
            f"an image in glass is not supported {cut}",
        )


def _to_mapping(surfs: list[_Surf], s: float, source: str) -> dict:
    out = []
    for z in surfs[1:-1]:  # drop object and image surfaces
        surf = {
            "id": str(z.index),
            "radius": None if z.curv == 0 else s / z.curv,
            "thickness": z.disz * s,
            "semi_diameter": z.diam * s,
            "conic": z.coni,
            "material": None,
            "stop": z.stop,
        }
        if z.type == "EVENASPH":
            big = [n for n, a in z.parm.items() if n > MAX_PARM and a]
            if big:
                raise ZemaxError(
                    source,
                    f"{z.where(f'PARM {big[0]}')}: PARM {big[0]} (r^"
                    f"{2 * big[0]}) is beyond PARM {MAX_PARM} (r^"
                    f"{2 * MAX_PARM}), the highest power supported",
                )
            # PARM n multiplies r^(2n); lengths scale as s, so A_p scales as s^(1 - p)
            surf["aspheric"] = {
                2 * n: a * s ** (1 - 2 * n) for n, a in z.parm.items() if n >= 1 and a
            }
        if z.glas is not None:
            surf["material"] = _material(*z.glas)
        if z.comment:
            surf["comment"] = z.comment
        out.append(surf)
    return {"name": pathlib.Path(source).stem, "surfaces": out}


def _material(name: str, nd: float, vd: float) -> dict:
    if name.upper().startswith("___BLANK"):  # a model glass: nd/vd are the glass
        return {"nd": nd} | ({"vd": vd} if vd else {})
    # a catalog glass: the name is the data; OpticStudio's nd/vd beside it are placeholders
    # (`fallback: true`: used only with glass_source: nd_vd, see README "Glass")
    mat = {"glass": name} | ({"nd": nd} if nd else {}) | ({"vd": vd} if vd else {})
    if nd:
        mat["fallback"] = True
    return mat
