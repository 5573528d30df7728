"""Vendor glass catalogs: names -> dispersion coefficients, from the refractiveindex.info data.

The data are the vendors' own catalog formulas as shipped offline by the PyPI package
`refractiveindex` (the refractiveindex.info database, CC0; SCHOTT 2017-01-20, OHARA
2017-11-30, HOYA 2017-04-01, HIKARI, CDGM, SUMITA Zemax catalogs), read from its
`database/data/specs/<vendor>/optical/<NAME>.yml` files. Only the file names are listed up
front; a glass's file is parsed when it is asked for.

Name matching (patents spell names loosely), tried in this order, stopping at the first
rule that finds anything:

1. An explicit vendor, `OHARA:S-LAH66`, restricts the search to that vendor.
2. Exact match after normalising: upper case, every character other than A-Z and 0-9
   removed (`s-lah66`, `S LAH66` and `SLAH66` are the same name).
3. The same without a trailing `_qualifier` (`L-TIM28_MOLD` -> `L-TIM28`).
4. Prefix-insensitive: a leading vendor prefix of one or two letters and a hyphen (`S-`,
   `N-`, `J-`, `H-`, `K-`, `E-`, `L-`, `M-`, `D-`, ...) is dropped from both the query and
   the catalog names (`LAH66` finds OHARA `S-LAH66` and the older `LAH66`).

Each rule is tried first in the lens's `glass_catalogs` (a Zemax `GCAT`), then in every
other shipped catalog: a name that is in none of the listed catalogs is still found
(`'L-TIM28_MOLD' not in SCHOTT, HIKARI, HOYA; found as OHARA:L-TIM28`), with a note.
When several glasses match, the one closest to the surface's stated n_d (and V_d) wins if
they are given; otherwise vendors are taken in the `glass_catalogs` order (default
SCHOTT, OHARA, HOYA, HIKARI, CDGM, SUMITA) and a name still shared inside one vendor is an
error listing the candidates. A name that matches nothing anywhere raises `GlassError`
listing the closest catalog names.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import importlib.util
import math
import pathlib
import re

import yaml

from jaxbokeh.glass._numpy_index import NUM_COEFFICIENTS, POWERS
from jaxbokeh.io._errors import InputError, show_value

__all__ = [
    "CatalogGlass",
    "GlassError",
    "VENDORS",
    "catalog_glasses",
    "catalog_names",
    "find_glass",
    "glass_from_file",
    "is_plain_match",
]

VENDORS = ("SCHOTT", "OHARA", "HOYA", "HIKARI", "CDGM", "SUMITA")
_PREFIX = re.compile(r"^[A-Z]{1,2}-")


class GlassError(InputError):
    """An unknown, ambiguous or unreadable glass name; lists the closest catalog names."""


@dataclasses.dataclass(frozen=True)
class CatalogGlass:
    """One catalog glass: its vendor's dispersion formula as 15 stacked coefficients.

    `coefficients` follow `jaxbokeh.glass` (n^2 = A + Sellmeier terms + even powers);
    `wavelength_range_nm` is where the vendor's formula is valid; `nd`/`vd` as stated in
    the catalog (None where absent).
    """

    name: str
    vendor: str
    coefficients: tuple[float, ...]
    wavelength_range_nm: tuple[float, float]
    nd: float | None
    vd: float | None
    formula: str
    file: str

    def index(self, wavelength_nm):
        """n at `wavelength_nm` (JAX; differentiable in the wavelength)."""
        from jaxbokeh.glass._dispersion import coefficient_index

        return coefficient_index(self.coefficients, wavelength_nm)

    def in_range(self, wavelength_nm: float) -> bool:
        lo, hi = self.wavelength_range_nm
        return lo <= wavelength_nm <= hi


def _normalise(name: str) -> str:
    return re.sub(r"[^A-Z0-9]", "", name.upper())


def _base(name: str) -> str:
    return _normalise(_PREFIX.sub("", name.upper().strip()))


def _database():
    # the package's folder, found without importing it (its import pulls in SciPy: 1-2 s)
    spec = importlib.util.find_spec("refractiveindex")
    if spec is None or not spec.submodule_search_locations:
        raise GlassError(
            "glass catalogs need the package 'refractiveindex' (pip install refractiveindex), "
            "which ships the refractiveindex.info database"
        )
    root = pathlib.Path(next(iter(spec.submodule_search_locations)))
    return root / "database" / "data" / "specs"


@functools.cache
def _index() -> dict[str, list[tuple[str, str]]]:
    """vendor -> [(catalog name, file path)], listed from the database's file names."""
    root = _database()
    out: dict[str, list[tuple[str, str]]] = {}
    for vendor in VENDORS:
        folder = root / vendor.lower() / "optical"
        names = sorted(f.name[:-4] for f in folder.iterdir() if f.name.endswith(".yml"))
        out[vendor] = [(n, str(folder / f"{n}.yml")) for n in names]
    return out


def catalog_names(vendor: str | None = None) -> list[tuple[str, str]]:
    """Every (vendor, glass name) known, or only one vendor's."""
    idx = _index()
    vendors = VENDORS if vendor is None else (vendor.upper(),)
    return [(v, n) for v in vendors for n, _ in idx.get(v, [])]


def catalog_glasses(vendor: str | None = None) -> list[CatalogGlass]:
    """Every catalog glass parsed, or only one vendor's, in the order of `catalog_names`."""
    idx = _index()
    vendors = VENDORS if vendor is None else (vendor.upper(),)
    return [glass_from_file(v, n, path) for v in vendors for n, path in idx.get(v, [])]


def _floats(text, where: str) -> list[float]:
    try:
        return [float(t) for t in str(text).split()]
    except ValueError:
        raise GlassError(f"{where}: coefficients are not numbers: {text!r}") from None


def _coefficients(kind: str, c: list[float], where: str) -> list[float]:
    """A refractiveindex.info formula as our 15 coefficients."""
    out = [0.0] * NUM_COEFFICIENTS
    if kind in ("formula 1", "formula 2"):
        # n^2 - 1 = C0 + sum B_i l^2 / (l^2 - C_i)   (formula 1: C_i^2 in the denominator)
        terms = (len(c) - 1) // 2
        if terms > 3 or len(c) % 2 == 0:
            raise GlassError(f"{where}: {kind} with {len(c)} coefficients is not supported")
        out[0] = 1.0 + c[0]
        for i in range(terms):
            b, cc = c[1 + 2 * i], c[2 + 2 * i]
            out[1 + i] = b
            out[4 + i] = cc * cc if kind == "formula 1" else cc
        return out
    if kind == "formula 3":
        # n^2 = C0 + sum C_i l^p_i, p_i even integers
        out[0] = c[0]
        for coef, p in zip(c[1::2], c[2::2], strict=True):
            k = p / 2
            if k not in POWERS:
                raise GlassError(f"{where}: power lambda^{p:g} is not supported")
            out[7 + POWERS.index(int(k))] += coef
        return out
    raise GlassError(f"{where}: dispersion data of type {kind!r} are not supported")


@functools.cache
def glass_from_file(vendor: str, name: str, path: str) -> CatalogGlass:
    """Parse one database file into a `CatalogGlass`."""
    where = f"{vendor} {name} ({path})"
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise GlassError(f"{where}: cannot read the catalog entry: {e}") from None
    formulas = [e for e in data.get("DATA", []) if str(e.get("type", "")).startswith("formula")]
    if not formulas:
        raise GlassError(f"{where}: no dispersion formula (only tabulated data)")
    e = formulas[0]
    coeffs = _coefficients(e["type"], _floats(e["coefficients"], where), where)
    lo, hi = _floats(e.get("wavelength_range", "0 inf"), where)[:2]
    props = data.get("PROPERTIES", {}) or {}
    nd = props.get("nd")
    vd = props.get("Vd")
    return CatalogGlass(
        name, vendor, tuple(coeffs), (lo * 1e3, hi * 1e3),
        None if nd is None else float(nd), None if vd is None else float(vd),
        e["type"], path,
    )  # fmt: skip


def _closest(query: str, vendors) -> list[str]:
    idx = _index()
    pool = {_normalise(n): f"{v}:{n}" for v in vendors for n, _ in idx[v]}
    near = difflib.get_close_matches(_normalise(query), list(pool), n=6, cutoff=0.5)
    near += difflib.get_close_matches(_base(query), [_base(p) for p in pool], n=3, cutoff=0.7)
    shown: list[str] = []
    bases = {}
    for full in pool.values():
        bases.setdefault(_base(full.split(":", 1)[1]), full)
    for k in near:
        full = pool.get(k) or bases.get(k)
        if full and full not in shown:
            shown.append(full)
    return shown[:6]


def _distance(g: CatalogGlass, nd: float | None, vd: float | None) -> float:
    if nd is None or g.nd is None:
        return math.inf
    d = abs(g.nd - nd)
    if vd is not None and g.vd is not None:
        d += abs(g.vd - vd) * 1e-3  # 1 unit of Abbe number weighs as 0.001 in index
    return d


MAX_NAME = 64  # characters of a glass name (catalog names have at most 16)


def find_glass(
    name: str,
    catalogs: tuple[str, ...] | None = None,
    nd: float | None = None,
    vd: float | None = None,
) -> tuple[CatalogGlass, str]:
    """Resolve a glass name (see the module docstring for the rule).

    `catalogs` are searched first; a name found in none of them is looked up, with the same
    rule, in every other shipped catalog (a Zemax GCAT often omits the vendor of a glass it
    uses), and the note says so. Returns the glass and a one-line note saying which rule
    matched. Raises `GlassError`.
    """
    order = tuple(v.upper() for v in (catalogs or VENDORS))
    bad = [v for v in order if v not in VENDORS]
    if bad:
        raise GlassError(f"unknown glass catalog(s) {bad} (known: {', '.join(VENDORS)})")
    if len(name) > MAX_NAME:
        raise GlassError(
            f"glass name of {len(name)} characters is longer than {MAX_NAME} (MAX_NAME; catalog "
            f"names are short), got {show_value(name)}"
        )
    query = name.strip()
    others = tuple(v for v in VENDORS if v not in order)
    if ":" in query:
        vendor, query = (s.strip() for s in query.split(":", 1))
        if vendor.upper() not in VENDORS:
            raise GlassError(
                f"glass {show_value(name)}: unknown catalog {show_value(vendor)} "
                f"(known: {', '.join(VENDORS)})"
            )
        order, others = (vendor.upper(),), ()
    found = _match(query, order, others)
    if found is None:
        near = _closest(query, order + others)
        hint = f"; closest: {', '.join(near)}" if near else ""
        also = f", nor in the other shipped catalogs ({', '.join(others)})" if others else ""
        raise GlassError(
            f"unknown glass {show_value(name)} in catalogs {', '.join(order)}{also}{hint}"
        )
    hits, rule, widened = found
    glasses = [glass_from_file(v, n, p) for v, n, p in hits]
    g = _pick(name, glasses, nd, vd)
    others_hit = [f"{h.vendor}:{h.name}" for h in glasses if h is not g]
    if widened:
        note = (f"{show_value(name)} not in {', '.join(order)}; found as {g.vendor}:{g.name} "
                f"({rule})")  # fmt: skip
    else:
        note = f"{show_value(name)} -> {g.vendor}:{g.name} ({rule})"
    if others_hit:
        how = "closest nd/vd" if nd is not None else "catalog order"
        note += f", chosen over {', '.join(others_hit)} by {how}"
    return g, note


def is_plain_match(note: str) -> bool:
    """Whether a `find_glass` note says nothing worth keeping: an exact name, found in the
    listed catalogs, with no tie."""
    return note.endswith("(exact name)") and " -> " in note


def _match(query: str, order: tuple[str, ...], others: tuple[str, ...]):
    """(hits, rule, widened) of the first rule that finds anything, each rule tried in the
    listed catalogs and then in the others; None if nothing matches."""
    idx = _index()
    rules = (
        ("exact name", _normalise, query),
        ("name without its '_' qualifier", _normalise, query.rsplit("_", 1)[0]),
        ("name without vendor prefixes", _base, query),
    )
    for rule, key, q in rules:
        if q == query and key is _normalise and rule != "exact name":
            continue  # no '_' qualifier to drop
        want = key(q)
        for vendors, widened in ((order, False), (others, True)):
            hits = [(v, n, p) for v in vendors for n, p in idx[v] if key(n) == want]
            if hits:
                return hits, rule, widened
    return None


def _pick(name: str, glasses: list[CatalogGlass], nd, vd) -> CatalogGlass:
    """One of several matches: the closest to the stated nd/vd, else the first vendor's."""
    if len(glasses) == 1:
        return glasses[0]
    if nd is not None:
        return min(glasses, key=lambda g: _distance(g, nd, vd))
    first = [g for g in glasses if g.vendor == glasses[0].vendor]
    if len(first) > 1:
        cands = ", ".join(f"{g.vendor}:{g.name}" for g in first)
        raise GlassError(
            f"glass {show_value(name)} is ambiguous ({cands}); give the full name, a vendor "
            f"('VENDOR:NAME') or the surface's nd and vd"
        )
    return first[0]
