"""Write the corpus of bad inputs in `tests/data/bad_inputs/` and its manifest `cases.json`.

    python tests/data/make_bad_inputs.py        # rewrites the corpus (deterministic)

Each case is one command line of `jaxbokeh` (paths relative to the corpus directory, the
test's working directory; `{tmp}` is an empty output directory) and, where a reader is
responsible for the error, the reader and its argument. `expect` lists what the message must
name (case-insensitive substrings: the file, the key or line, the value shown short);
`forbid` what it must not say. `setup` makes what cannot be stored small (a big file, an
existing directory where an output should go) under `{tmp}` at test time; `slow` (none yet)
marks a case that cannot fail before a long trace. `tests/test_bad_inputs.py` runs them all.

Issue 13 is the source of most cases: the lens YAML, Zemax, rays-file, render-config and
command-line inputs a new user tried, and the causes found there.
"""

from __future__ import annotations

import copy
import io
import json
import pathlib
import random
import shutil
import zipfile

import numpy as np
import yaml

HERE = pathlib.Path(__file__).resolve().parent
CORPUS = HERE / "bad_inputs"
OUT = "{tmp}"
ABSOLUTE_NAME = "/tmp/jaxbokeh_bad_input_absolute"  # a render name outside --out

CASES: list[dict] = []


def case(
    cid: str,
    argv: list[str],
    expect: list[str],
    *,
    loader: str | None = None,
    loader_arg: str | None = None,
    loader_kwargs: dict | None = None,
    forbid: tuple[str, ...] = (),
    setup: dict | None = None,
    slow: bool = False,
    requires: str | None = None,
    note: str = "",
) -> None:
    assert all(c["id"] != cid for c in CASES), cid
    entry = {"id": cid, "argv": argv, "expect": expect}
    if loader:
        entry |= {"loader": loader, "loader_arg": loader_arg or argv[1]}
        if loader_kwargs:
            entry["loader_kwargs"] = loader_kwargs
    if forbid:
        entry["forbid"] = list(forbid)
    if setup:
        entry["setup"] = setup
    if slow:
        entry["slow"] = True
    if requires:
        entry["requires"] = requires
    if note:
        entry["note"] = note
    CASES.append(entry)


def write(rel: str, content: str | bytes) -> str:
    p = CORPUS / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(content, str):
        content = content.encode("utf-8")
    p.write_bytes(content)
    return rel


def dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10**6)


# ---------------------------------------------------------------------------------------
# good inputs the bad ones are made from
# ---------------------------------------------------------------------------------------

SINGLET = {
    "name": "singlet",
    "surfaces": [
        {"id": "stop", "radius": None, "thickness": 2.0, "material": None,
         "semi_diameter": 5.0, "stop": True},
        {"id": "1", "radius": 50.0, "thickness": 5.0, "material": {"nd": 1.5168, "vd": 64.17},
         "semi_diameter": 10.0},
        {"id": "2", "radius": -50.0, "thickness": 47.5362, "material": None,
         "semi_diameter": 10.0},
    ],
}  # fmt: skip
PLATE = {  # no power: an afocal plate (EFL infinite, no paraxial focus)
    "name": "plate",
    "surfaces": [
        {"radius": None, "thickness": 5.0, "material": {"nd": 1.5168, "vd": 64.17},
         "semi_diameter": 10.0, "stop": True},
        {"radius": None, "thickness": 20.0, "material": None, "semi_diameter": 10.0},
    ],
}  # fmt: skip

ZMX_LINES = [
    "VERS 190513 80 123457 L123457",
    "MODE SEQ",
    "NAME test singlet",
    "UNIT MM X W X CM MR CPMM",
    "SURF 0",
    "  TYPE STANDARD",
    '  CURV 0.0 0 0 0 0 ""',
    "  DISZ INFINITY",
    "SURF 1",
    "  STOP",
    "  TYPE STANDARD",
    '  CURV 0.0 0 0 0 0 ""',
    "  DISZ 2",
    '  DIAM 5 1 0 0 1 ""',
    "SURF 2",
    "  COMM front asphere",
    "  TYPE EVENASPH",
    '  CURV 0.02 0 0 0 0 ""',
    "  PARM 1 0",
    "  PARM 2 -1.5E-06",
    "  PARM 3 2E-09",
    "  CONI -0.8",
    "  DISZ 5",
    "  GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0",
    '  DIAM 10 1 0 0 1 ""',
    "SURF 3",
    "  TYPE STANDARD",
    '  CURV -0.02 0 0 0 0 ""',
    "  DISZ 47.5",
    '  DIAM 10 1 0 0 1 ""',
    "SURF 4",
    "  TYPE STANDARD",
    '  CURV 0.0 0 0 0 0 ""',
    "  DISZ 0",
]


def zmx_text(lines: list[str]) -> str:
    return "\r\n".join(lines) + "\r\n"


def line_of(lines: list[str], prefix: str) -> int:
    """0-based index of the first line starting (after indentation) with `prefix`."""
    return next(i for i, s in enumerate(lines) if s.strip().startswith(prefix))


RENDER = {
    "lens": "../good/singlet.yaml",
    "wavelength_nm": 587.5618,
    "focus": {"object_distance_mm": 2000.0},
    "aperture": {"shape": "circle"},
    "sensor": {"pixels": 16},
    "rays": 8,
}


def set_path(data: dict, path: str, value):
    """A deep copy of `data` with `path` ('a.b', 'surfaces[1].radius') set (or deleted
    when value is DELETE)."""
    data = copy.deepcopy(data)
    keys = []
    for part in path.split("."):
        if "[" in part:
            name, idx = part[:-1].split("[")
            keys += [name, int(idx)]
        else:
            keys.append(part)
    node = data
    for k in keys[:-1]:
        if isinstance(node, dict) and k not in node:
            node[k] = {}
        node = node[k]
    if value is DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


DELETE = object()


def npz_bytes(**arrays) -> bytes:
    """An .npz archive with fixed timestamps (the corpus is byte-for-byte reproducible)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, a in arrays.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(a), allow_pickle=False)
            z.writestr(zipfile.ZipInfo(f"{name}.npy", (1980, 1, 1, 0, 0, 0)), member.getvalue())
    return buf.getvalue()


def npy_header_only(shape, dtype="<f8") -> bytes:
    """A .npy whose header promises `shape` with almost no data after it."""
    header = {"descr": dtype, "fortran_order": False, "shape": tuple(shape)}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + b"\0" * 48


def alias_bomb(levels: int = 9) -> str:
    """A flow list of `levels` anchored lists, each holding ten aliases of the one before:
    10^(levels-1) leaves by reference, a few hundred bytes of text."""
    items = ["&a0 [x, x, x, x, x, x, x, x, x, x]"]
    items += [f"&a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels)]
    return f"[{', '.join(items)}]"


def junk(n: int, seed: int) -> bytes:
    return random.Random(seed).randbytes(n)


# ---------------------------------------------------------------------------------------
# lens YAML
# ---------------------------------------------------------------------------------------


def lens_cases() -> None:
    def lens(name, content, expect, note="", cli=None, loader=True, slow=False, forbid=()):
        rel = write(f"lens/{name}", dump(content) if isinstance(content, dict) else content)
        argv = cli(rel) if cli else ["info", rel]
        case(f"lens/{name}", argv, [name, *expect], loader="prescription" if loader else None,
             loader_arg=rel, note=note, slow=slow, forbid=forbid)  # fmt: skip

    def mut(name, path, value, expect, note=""):
        lens(name, set_path(SINGLET, path, value), expect, note)

    # missing, wrong-typed and non-finite fields
    mut("missing_thickness.yaml", "surfaces[1].thickness", DELETE, ["surfaces[1].thickness"])
    mut("missing_semi_diameter.yaml", "surfaces[2].semi_diameter", DELETE,
        ["surfaces[2].semi_diameter"])  # fmt: skip
    mut("missing_radius.yaml", "surfaces[1].radius", DELETE, ["surfaces[1].radius"])
    mut("missing_nd.yaml", "surfaces[1].material", {"vd": 64.17}, ["surfaces[1].material.nd"])
    lens("missing_surfaces.yaml", {"name": "x"}, ["surfaces"])
    lens("empty_surfaces.yaml", {"name": "x", "surfaces": []}, ["surfaces"])
    lens("surfaces_string.yaml", {"name": "x", "surfaces": "three"}, ["surfaces", "three"])
    mut("surface_item_number.yaml", "surfaces[1]", 7, ["surfaces[1]"])
    mut("surface_item_list.yaml", "surfaces[1]", [50.0, 5.0], ["surfaces[1]"])
    mut("radius_text.yaml", "surfaces[1].radius", "abc", ["surfaces[1].radius", "abc"])
    mut("thickness_units.yaml", "surfaces[1].thickness", "5mm", ["surfaces[1].thickness", "5mm"])
    mut("thickness_bool.yaml", "surfaces[1].thickness", True, ["surfaces[1].thickness", "true"])
    mut("thickness_list.yaml", "surfaces[1].thickness", [5.0], ["surfaces[1].thickness"])
    mut("radius_nan.yaml", "surfaces[1].radius", float("nan"), ["surfaces[1].radius", "nan"])
    mut("radius_inf.yaml", "surfaces[1].radius", float("inf"), ["surfaces[1].radius", "inf"])
    mut("thickness_minus_inf.yaml", "surfaces[1].thickness", float("-inf"),
        ["surfaces[1].thickness", "inf"])  # fmt: skip
    mut("semi_diameter_nan.yaml", "surfaces[1].semi_diameter", float("nan"),
        ["surfaces[1].semi_diameter", "nan"])  # fmt: skip
    mut("semi_diameter_zero.yaml", "surfaces[1].semi_diameter", 0.0,
        ["surfaces[1].semi_diameter"])  # fmt: skip
    mut("semi_diameter_negative.yaml", "surfaces[1].semi_diameter", -5.0,
        ["surfaces[1].semi_diameter", "-5"])  # fmt: skip
    mut("conic_nan.yaml", "surfaces[1].conic", float("nan"), ["surfaces[1].conic", "nan"])
    mut("conic_text.yaml", "surfaces[1].conic", "parabola", ["surfaces[1].conic", "parabola"])
    mut("nd_nan.yaml", "surfaces[1].material.nd", float("nan"), ["surfaces[1].material.nd"])
    mut("nd_text.yaml", "surfaces[1].material.nd", "1.5x", ["surfaces[1].material.nd", "1.5x"])
    mut("nd_below_one.yaml", "surfaces[1].material.nd", 0.5, ["surfaces[1].material.nd", "0.5"])
    mut("nd_list.yaml", "surfaces[1].material.nd", [1.5], ["surfaces[1].material.nd"])
    mut("vd_inf.yaml", "surfaces[1].material.vd", float("inf"), ["surfaces[1].material.vd"])
    mut("vd_negative.yaml", "surfaces[1].material.vd", -3.0, ["surfaces[1].material.vd", "-3"])
    mut("radius_zero.yaml", "surfaces[1].radius", 0, ["surfaces[1].radius"])
    mut("radius_binary.yaml", "surfaces[1].radius", b"\x01\x02", ["surfaces[1].radius"])
    lens("thickness_timestamp.yaml",
         dump(SINGLET).replace("thickness: 5.0", "thickness: 2001-12-14"),
         ["surfaces[1].thickness"])  # fmt: skip
    # unknown keys
    lens("unknown_top_key.yaml", {**SINGLET, "focal": 50}, ["focal"])
    mut("unknown_surface_key.yaml", "surfaces[1].thicknes", 5.0, ["surfaces[1].thicknes"])
    mut("unknown_material_key.yaml", "surfaces[1].material.n_d", 1.5,
        ["surfaces[1].material.n_d"])  # fmt: skip
    lens("unknown_key_5000_chars.yaml", {**SINGLET, "k" * 5000: 1}, ["kkkkkkkk", "unknown"],
         note="a long key is shown short")  # fmt: skip
    # stop
    mut("stop_text.yaml", "surfaces[0].stop", "yes", ["surfaces[0].stop", "yes"])
    mut("stop_null.yaml", "surfaces[0].stop", None, ["surfaces[0].stop"])
    mut("no_stop.yaml", "surfaces[0].stop", False, ["stop"])
    mut("two_stops.yaml", "surfaces[2].stop", True, ["stop"])
    # materials
    mut("material_list.yaml", "surfaces[1].material", [1.5, 64], ["surfaces[1].material"])
    mut("material_number.yaml", "surfaces[1].material", 1.5, ["surfaces[1].material"])
    mut("fallback_text.yaml", "surfaces[1].material.fallback", "yes",
        ["surfaces[1].material.fallback"])  # fmt: skip
    mut("glass_number.yaml", "surfaces[1].material", {"glass": 123},
        ["surfaces[1].material.glass"])  # fmt: skip
    mut("glass_unknown.yaml", "surfaces[1].material", {"glass": "NO-SUCH-GLASS"},
        ["surfaces[1].material.glass", "NO-SUCH-GLASS"])  # fmt: skip
    mut("glass_10000_chars.yaml", "surfaces[1].material", {"glass": "G" * 10000},
        ["surfaces[1].material.glass", "GGGGGGGGGG"],
        note="a 10,000-character glass name is shown short")  # fmt: skip
    lens("glass_source_unknown.yaml", {**SINGLET, "glass_source": "zemax"},
         ["glass_source", "zemax"])  # fmt: skip
    lens("glass_catalogs_unknown.yaml", {**SINGLET, "glass_catalogs": ["NOPE"]},
         ["glass_catalogs", "NOPE"])  # fmt: skip
    lens("glass_catalogs_number.yaml", {**SINGLET, "glass_catalogs": 5}, ["glass_catalogs"])
    strict = set_path(SINGLET, "surfaces[1].material.glass", "NO-SUCH-GLASS")
    lens("glass_source_catalog_unknown.yaml", {**strict, "glass_source": "catalog"},
         ["surfaces[1].material.glass", "NO-SUCH-GLASS"])  # fmt: skip
    # top-level values
    lens("object_index_low.yaml", {**SINGLET, "object_index": 0.5}, ["object_index", "0.5"])
    lens("object_index_text.yaml", {**SINGLET, "object_index": "air"}, ["object_index", "air"])
    lens("image_distance_text.yaml", {**SINGLET, "image_distance": "far"},
         ["image_distance", "far"])  # fmt: skip
    lens("image_distance_nan.yaml", {**SINGLET, "image_distance": float("nan")},
         ["image_distance"])  # fmt: skip
    lens("units_inch.yaml", {**SINGLET, "units": "inch"}, ["units", "inch"])
    lens("name_list.yaml", {**SINGLET, "name": [1, 2]}, ["name"],
         note="a name is a string, not a collection turned into one")  # fmt: skip
    lens("solver_unknown.yaml", {**SINGLET, "solver": {"method": "magic"}},
         ["solver.method", "magic"])  # fmt: skip
    lens("solver_iterations_1000.yaml",
         {**SINGLET, "solver": {"method": "false_position", "iterations": 1000}},
         ["solver.iterations", "1000"])  # fmt: skip
    lens("solver_iterations_negative.yaml",
         {**SINGLET, "solver": {"method": "false_position", "iterations": -1}},
         ["solver.iterations", "-1"])  # fmt: skip
    lens("solver_iterations_float.yaml",
         {**SINGLET, "solver": {"method": "false_position", "iterations": 2.5}},
         ["solver.iterations", "2.5"])  # fmt: skip
    lens("solver_string.yaml", {**SINGLET, "solver": "newton"}, ["solver", "newton"])
    # aspheric coefficients
    mut("aspheric_list.yaml", "surfaces[1].aspheric", [1e-6], ["surfaces[1].aspheric"])
    mut("aspheric_power_zero.yaml", "surfaces[1].aspheric", {0: 1e-6}, ["surfaces[1].aspheric"])
    mut("aspheric_power_40.yaml", "surfaces[1].aspheric", {40: 1e-6},
        ["surfaces[1].aspheric", "40"])  # fmt: skip
    mut("aspheric_key_b4.yaml", "surfaces[1].aspheric", {"B4": 1e-6},
        ["surfaces[1].aspheric", "B4"])  # fmt: skip
    mut("aspheric_value_text.yaml", "surfaces[1].aspheric", {4: "x"},
        ["surfaces[1].aspheric.4", "x"])  # fmt: skip
    mut("aspheric_value_nan.yaml", "surfaces[1].aspheric", {4: float("nan")},
        ["surfaces[1].aspheric.4"])  # fmt: skip
    mut("aspheric_4_and_A4.yaml", "surfaces[1].aspheric", {4: 1e-6, "A4": 2e-6},
        ["surfaces[1].aspheric", "A4"], note="one power given twice: 4 and A4")  # fmt: skip
    mut("aspheric_A4_and_a4.yaml", "surfaces[1].aspheric", {"A4": 1e-6, "a4": 2e-6},
        ["surfaces[1].aspheric", "a4"])  # fmt: skip
    # geometry
    mut("surfaces_cross.yaml", "surfaces[1].thickness", 0.5, ["surfaces[1].thickness"])
    mut("beyond_conic_domain.yaml", "surfaces[1].semi_diameter", 60.0,
        ["surfaces[1].semi_diameter", "60"])  # fmt: skip
    # numbers too large for the float64 a reader converts to
    for key in ("radius", "thickness"):
        text = dump(set_path(SINGLET, f"surfaces[1].{key}", 10**400))
        lens(f"{key}_400_digits.yaml", text, [f"surfaces[1].{key}", "1000000"],
             note="a 400-digit integer: no OverflowError, the value shown short")  # fmt: skip
    lens("nd_400_digits.yaml", dump(set_path(SINGLET, "surfaces[1].material.nd", 10**400)),
         ["surfaces[1].material.nd"])  # fmt: skip
    lens("vd_400_digits.yaml", dump(set_path(SINGLET, "surfaces[1].material.vd", -(10**400))),
         ["surfaces[1].material.vd"])  # fmt: skip
    lens("aspheric_400_digits.yaml",
         dump(set_path(SINGLET, "surfaces[1].aspheric", {4: 10**400})),
         ["surfaces[1].aspheric.4"])  # fmt: skip
    lens("object_index_400_digits.yaml", dump({**SINGLET, "object_index": 10**400}),
         ["object_index"])  # fmt: skip
    lens("radius_1e400.yaml", dump(SINGLET).replace("radius: 50.0", "radius: 1.0e+400"),
         ["surfaces[1].radius"])  # fmt: skip
    # thickness and radius finite in float64 but beyond float32: checked or traced in float64
    lens("thickness_1e300.yaml", set_path(SINGLET, "surfaces[0].thickness", 1e300),
         ["surfaces[0].thickness"], loader=False,
         cli=lambda rel: ["trace", rel, "--grid", "3", "--out", f"{OUT}/o.npz"],
         note="1e300 mm overflows float32 into NaN positions reported OK")  # fmt: skip
    # YAML syntax, tags, duplicates
    text = dump(SINGLET)
    lens("duplicate_radius.yaml", text.replace("radius: 50.0", "radius: 50.0\n  radius: 40.0"),
         ["radius", "duplicate"])  # fmt: skip
    lens("duplicate_name.yaml", "name: a\n" + text, ["name", "duplicate"])
    lens("unclosed_quote.yaml", text.replace("name: singlet", 'name: "singlet'), ["line"])
    lens("tab_indent.yaml", text.replace("  radius: 50.0", "\tradius: 50.0"), ["line"])
    lens("python_tag.yaml",
         "name: !!python/object/apply:os.system ['true']\n" + text.split("\n", 1)[1],
         ["line"], note="safe loader: no Python objects")  # fmt: skip
    lens("unhashable_key.yaml", "? {a: 1}\n: 2\n" + text, [])
    lens("top_level_list.yaml", "- 1\n- 2\n", [])
    lens("top_level_string.yaml", "just a sentence\n", [])
    lens("empty.yaml", "", [])
    lens("only_comment.yaml", "# nothing here\n", [])
    lens("binary_junk.yaml", junk(3000, 1), [])
    lens("non_utf8.yaml", text.replace("singlet", "singl\xe9t").encode("latin-1"), ["utf-8"])
    lens("utf16.yaml", b"\xff\xfe" + text.encode("utf-16-le"), [])
    lens("nul_bytes.yaml", text.replace("thickness: 5.0", "thickness: 5\x00.0"), [])
    # resource bombs: alias expansion, depth
    bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"a{i}: &a{i} [*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}, "
        f"*a{i - 1}, *a{i - 1}, *a{i - 1}, *a{i - 1}]\n"
        for i in range(1, 9)
    )
    bomb_notes = "notes:\n" + "".join("  " + line + "\n" for line in bomb.splitlines())
    lens("alias_bomb_name.yaml", bomb_notes + "name: *a8\n" + text.split("\n", 1)[1], [],
         note="10^9 strings by alias: a hang when the name is turned into a string")  # fmt: skip
    item = text.replace("id: '1'", "id: *a8")
    assert item != text
    lens("alias_bomb_surface.yaml", bomb_notes + item.split("\n", 1)[1], [],
         note="an alias bomb inside a surface item")  # fmt: skip
    lens("nested_20000_brackets.yaml", "notes: " + "[" * 20000 + "]" * 20000 + "\n" + text, [])
    lens("nested_20000_brackets_open.yaml", "notes: " + "[" * 20000 + "\n", [])
    lens("nested_900_mappings.yaml", "notes: " + "{a: " * 900 + "1" + "}" * 900 + "\n" + text,
         [])  # fmt: skip
    lens(
        "nested_350_block_mappings.yaml",
        "notes:\n" + "".join(" " * (i + 1) + f"k{i}:\n" for i in range(350)) + text,
        [],
    )
    lens("nested_radius.yaml", text.replace("radius: 50.0", "radius: " + "[" * 5000 + "]" * 5000),
         [])  # fmt: skip
    # a big text file in place of a lens: the message must not repeat it
    words = " ".join(f"service{i} {i}/tcp" for i in range(2500))
    lens("services.txt", words + "\n", [], note="a system text file: shown short")
    case("lens/etc_services", ["info", "/etc/services"], ["/etc/services"],
         loader="prescription", loader_arg="/etc/services", requires="/etc/services",
         note="a lens path pointing at a system file prints that whole file")  # fmt: skip
    case("lens/too_big", ["info", f"{OUT}/big.yaml"], ["big.yaml"],
         loader="prescription", loader_arg=f"{OUT}/big.yaml",
         setup={"big": {f"{OUT}/big.yaml": 40_000_000}},
         note="a 40 MB YAML file: refused by size, not parsed for minutes")  # fmt: skip
    case("lens/missing_file", ["info", "lens/nope.yaml"], ["nope.yaml"],
         loader="prescription")  # fmt: skip
    case("lens/directory", ["info", "lens"], ["lens"], loader="prescription")
    # the same bad lens through the other commands (each must end in the same clean error)
    rel = "lens/radius_text.yaml"
    case("lens/trace_bad_lens", ["trace", rel, "--grid", "3", "--out", f"{OUT}/o.npz"],
         ["radius_text.yaml", "surfaces[1].radius"])  # fmt: skip
    case("lens/draw_bad_lens", ["draw", rel, "-o", f"{OUT}/o.png"],
         ["radius_text.yaml", "surfaces[1].radius"])  # fmt: skip
    case("lens/convert_bad_lens", ["convert", rel, f"{OUT}/o.yaml"],
         ["radius_text.yaml", "surfaces[1].radius"])  # fmt: skip
    case("lens/info_json_bad_lens", ["info", rel, "--json"],
         ["radius_text.yaml", "surfaces[1].radius"])  # fmt: skip
    case("lens/convert_alias_bomb", ["convert", "lens/alias_bomb_name.yaml", f"{OUT}/o.yaml"],
         ["alias_bomb_name.yaml"])  # fmt: skip


# ---------------------------------------------------------------------------------------
# Zemax .zmx
# ---------------------------------------------------------------------------------------


def zmx_cases() -> None:
    def zmx(name, content, expect, note=""):
        rel = write(f"zmx/{name}", content)
        case(f"zmx/{name}", ["info", rel], [name, *expect], loader="prescription",
             note=note)  # fmt: skip

    def replace(name, prefix, new, note="", expect_line=True, extra=()):
        lines = list(ZMX_LINES)
        i = line_of(lines, prefix)
        lines[i] = new
        zmx(name, zmx_text(lines), ([f"line {i + 1}"] if expect_line else []) + list(extra), note)

    # truncated files
    def cut_after(name, prefix, note, keep_line=True):
        lines = list(ZMX_LINES)
        i = line_of(lines, prefix)
        zmx(name, zmx_text(lines[: i + 1] if keep_line else lines[:i]), [], note)

    cut_after("truncated_header.zmx", "UNIT", "no SURF block at all")
    cut_after("truncated_after_object.zmx", "DISZ INFINITY", "only the object surface")
    cut_after("truncated_after_stop.zmx", "DIAM 5", "object and stop only")
    cut_after("truncated_in_surface_2.zmx", "CURV 0.02",
              "loads as a one-surface lens with EFL -inf")  # fmt: skip
    text = zmx_text(ZMX_LINES)
    case("zmx/trace_truncated",
         ["trace", "zmx/truncated_in_surface_2.zmx", "--grid", "3", "--out", f"{OUT}/o.npz"],
         ["truncated_in_surface_2.zmx"],
         note="a truncated file traced with every ray reported OK")  # fmt: skip
    zmx("truncated_mid_glas.zmx", text[: text.index("GLAS N-BK7") + 18], [],
        note="cut inside the GLAS line")  # fmt: skip
    zmx("truncated_mid_parm.zmx", text[: text.index("PARM 2") + 6], [],
        note="cut after 'PARM 2' (a keyword with no value)")  # fmt: skip
    zmx("truncated_half_bytes.zmx", text.encode("utf-16")[: len(text)], [],
        note="UTF-16 cut at half its bytes")  # fmt: skip
    # a keyword with no value
    replace("curv_no_value.zmx", "CURV 0.02", "  CURV")
    replace("disz_no_value.zmx", "DISZ 5", "  DISZ")
    replace("diam_no_value.zmx", "DIAM 10", "  DIAM")
    replace("coni_no_value.zmx", "CONI", "  CONI")
    replace("parm_index_only.zmx", "PARM 2", "  PARM 2")
    replace("parm_no_value.zmx", "PARM 2", "  PARM")
    replace("surf_no_value.zmx", "SURF 2", "SURF")
    replace("glas_no_value.zmx", "GLAS", "  GLAS")
    replace("type_no_value.zmx", "TYPE EVENASPH", "  TYPE")
    replace("unit_no_value.zmx", "UNIT", "UNIT")
    # non-numbers and non-finite numbers
    replace("parm_nan_index.zmx", "PARM 2", "  PARM nan -1.5E-06", extra=["nan"])
    replace("parm_inf_index.zmx", "PARM 2", "  PARM inf -1.5E-06", extra=["inf"])
    replace("parm_fractional_index.zmx", "PARM 2", "  PARM 2.7 -1.5E-06", extra=["2.7"],
            note="PARM 2.7 silently became PARM 2")  # fmt: skip
    replace("parm_negative_index.zmx", "PARM 2", "  PARM -2 -1.5E-06", extra=["-2"])
    replace("parm_huge_index.zmx", "PARM 2", "  PARM 1e400 -1.5E-06")
    replace("parm_value_nan.zmx", "PARM 2", "  PARM 2 nan", extra=["nan"])
    replace("parm_value_text.zmx", "PARM 2", "  PARM 2 abc", extra=["abc"])
    replace("curv_nan.zmx", "CURV 0.02", '  CURV nan 0 0 0 0 ""', extra=["nan"])
    replace("curv_inf.zmx", "CURV 0.02", '  CURV inf 0 0 0 0 ""', extra=["inf"])
    replace("curv_text.zmx", "CURV 0.02", '  CURV abc 0 0 0 0 ""', extra=["abc"])
    replace("disz_nan.zmx", "DISZ 5", "  DISZ nan", extra=["nan"])
    replace("disz_minus_inf.zmx", "DISZ 5", "  DISZ -inf", extra=["inf"])
    replace("disz_infinity_inside.zmx", "DISZ 5", "  DISZ INFINITY", extra=["INFINITY"])
    replace("disz_1e300.zmx", "DISZ 2", "  DISZ 1E+300", extra=["DISZ"],
            note="finite in float64, beyond float32")  # fmt: skip
    replace("diam_nan.zmx", "DIAM 10", '  DIAM nan 1 0 0 1 ""', extra=["nan"])
    replace("diam_negative.zmx", "DIAM 5", '  DIAM -5 1 0 0 1 ""', extra=["-5"])
    replace("coni_nan.zmx", "CONI", "  CONI nan", extra=["nan"])
    replace("coni_text.zmx", "CONI", "  CONI hyperbola", extra=["hyperbola"])
    replace("surf_text.zmx", "SURF 2", "SURF two", extra=["two"])
    replace("surf_nan.zmx", "SURF 2", "SURF nan", extra=["nan"])
    replace("surf_inf.zmx", "SURF 2", "SURF 1e400")
    replace("surf_fractional.zmx", "SURF 2", "SURF 2.5", extra=["2.5"])
    replace("glas_nd_text.zmx", "GLAS", "  GLAS N-BK7 0 0 abc 64.17 0 0 0 0 0 0", extra=["abc"])
    replace("glas_nd_nan.zmx", "GLAS", "  GLAS ___BLANK 1 0 nan 40 0 0 0 0 0 0", extra=["nan"])
    replace("glas_model_nd_below_one.zmx", "GLAS", "  GLAS ___BLANK 1 0 0.5 40 0 0 0 0 0 0",
            expect_line=False, extra=["0.5"])  # fmt: skip
    replace("glas_unknown_no_fallback.zmx", "GLAS", "  GLAS NOSUCHGLASS 0 0 0 0 0 0 0 0 0 0",
            expect_line=False, extra=["NOSUCHGLASS"])  # fmt: skip
    replace(
        "glas_10000_chars.zmx",
        "GLAS",
        "  GLAS " + "G" * 10000 + " 0 0 0 0 0 0 0 0 0 0",
        expect_line=False,
        extra=["GGGGGGGG"],
        note="a long glass name shown short",
    )
    lines = list(ZMX_LINES)
    lines.insert(3, "GCAT SCHOTT HIKARI")
    i = line_of(lines, "GLAS")
    lines[i] = "  GLAS NOSUCH_MOLD 0 0 1.5 4.0E+1 0 0 0 0 0 0"
    zmx("glas_placeholder_unknown.zmx", zmx_text(lines), ["NOSUCH_MOLD"],
        note="nd 1.5 / vd 40 are OpticStudio's placeholders, not data: an unknown name is an "
        "error")  # fmt: skip
    # encodings and stray bytes
    raw16 = text.encode("utf-16")
    zmx("utf16_odd_bytes.zmx", raw16 + b"\x00", [], note="UTF-16 with an odd byte count")
    zmx("utf16_be_odd_bytes.zmx", b"\xfe\xff" + text.encode("utf-16-be") + b"\x41", [])
    zmx("utf16_lone_surrogate.zmx", raw16[:100] + b"\x00\xd8" + raw16[100:], [])
    zmx("utf16_no_bom.zmx", text.encode("utf-16-le"), [])
    i = line_of(ZMX_LINES, "CONI")
    zmx("nul_in_coni_keyword.zmx", text.replace("CONI -0.8", "CO\x00NI -0.8"), [f"line {i + 1}"],
        note="a NUL inside CONI dropped the conic without a word")  # fmt: skip
    zmx("nul_in_coni_value.zmx", text.replace("CONI -0.8", "CONI -0.\x008"), [f"line {i + 1}"])
    zmx("nul_bytes_everywhere.zmx", text.replace("\r\n", "\x00\r\n"), [])
    zmx("binary_junk.zmx", junk(4000, 2), [])
    zmx("empty.zmx", b"", [])
    zmx("only_header.zmx", "VERS 190513\r\nMODE SEQ\r\n", [])
    zmx("yaml_named_zmx.zmx", dump(SINGLET), [])
    # features we do not model: rejected with line and surface
    for kind in ("TOROIDAL", "COORDBRK", "PARAXIAL", "GRID_SAG", "XASPHERE", "BINARY_2"):
        replace(f"type_{kind.lower()}.zmx", "TYPE EVENASPH", f"  TYPE {kind}", extra=[kind])
    replace("glas_mirror.zmx", "GLAS", "  GLAS MIRROR 0 0 0 0 0 0 0 0 0 0", extra=["MIRROR"])
    for key, line in (("TILT", "  TILT 0 5"), ("DECX", "  DECX 1"), ("SCBD", "  SCBD 1 0 0")):
        lines = list(ZMX_LINES)
        i = line_of(lines, "CONI")
        lines.insert(i, line)
        zmx(f"{key.lower()}.zmx", zmx_text(lines), [f"line {i + 1}", key])
    replace("unit_feet.zmx", "UNIT", "UNIT FT X W X CM MR CPMM", extra=["FT"])
    # stops
    lines = [s for s in ZMX_LINES if s.strip() != "STOP"]
    zmx("no_stop.zmx", zmx_text(lines), ["stop"])
    lines = list(ZMX_LINES)
    lines.insert(line_of(lines, "COMM"), "  STOP")
    zmx("two_stops.zmx", zmx_text(lines), ["stop"])
    lines = list(ZMX_LINES)
    i = line_of(lines, "DISZ 5")
    lines[i] = "  DISZ 0.1"
    zmx("surfaces_cross.zmx", zmx_text(lines), [])


# ---------------------------------------------------------------------------------------
# rays files
# ---------------------------------------------------------------------------------------


def rays_cases() -> None:
    o = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 2.0, -1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.1, 1.0]])

    def rays(name, content, expect, note="", loader=True, forbid=()):
        rel = write(f"rays/{name}", content)
        case(f"rays/{name}",
             ["trace", "good/singlet.yaml", "--rays", rel, "--out", f"{OUT}/o.npz"],
             [name, *expect], loader="rays" if loader else None, loader_arg=rel, note=note,
             forbid=forbid)  # fmt: skip

    def csv(rows):
        return "x,y,z,dx,dy,dz\n" + "".join(",".join(map(str, r)) + "\n" for r in rows)

    good = np.hstack([o, d]).tolist()
    # .npz
    rays("origins_2_columns.npz", npz_bytes(origins=o[:, :2], directions=d), ["origins"])
    rays("directions_4_columns.npz", npz_bytes(origins=o, directions=np.ones((3, 4))),
         ["directions"])  # fmt: skip
    rays("origins_1d.npz", npz_bytes(origins=o.ravel(), directions=d), ["origins"])
    rays("origins_3d.npz", npz_bytes(origins=o[None], directions=d), ["origins"])
    rays("rows_differ.npz", npz_bytes(origins=o, directions=d[:2]), ["origins", "directions"])
    rays("no_rays.npz", npz_bytes(origins=np.zeros((0, 3)), directions=np.zeros((0, 3))), [])
    rays("origins_nan.npz", npz_bytes(origins=np.where(o == 1.0, np.nan, o), directions=d),
         ["origins", "nan"])  # fmt: skip
    rays("directions_inf.npz", npz_bytes(origins=o, directions=np.where(d == 0.1, np.inf, d)),
         ["directions", "inf"])  # fmt: skip
    rays("direction_zero.npz", npz_bytes(origins=o, directions=d * [[1], [0], [1]]),
         ["directions"])  # fmt: skip
    rays(
        "origins_1e300.npz",
        npz_bytes(origins=o * 1e300, directions=d),
        ["origins"],
        loader=False,
        note="finite in float64, NaN positions with status OK in float32",
    )
    rays("directions_1e300.npz", npz_bytes(origins=o, directions=d * 1e300), ["directions"],
         loader=False)  # fmt: skip
    rays("missing_directions.npz", npz_bytes(origins=o), ["directions"])
    rays("complex.npz", npz_bytes(origins=o + 1j, directions=d), ["origins", "complex"])
    rays("strings.npz", npz_bytes(origins=np.array([["a", "b", "c"]] * 3), directions=d),
         ["origins"])  # fmt: skip
    rays("bool.npz", npz_bytes(origins=np.ones((3, 3), bool), directions=d), ["origins"])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr(zipfile.ZipInfo("origins.npy", (1980, 1, 1, 0, 0, 0)),
                   npy_header_only((10**12, 3)))  # fmt: skip
        z.writestr(zipfile.ZipInfo("directions.npy", (1980, 1, 1, 0, 0, 0)),
                   npy_header_only((10**12, 3)))  # fmt: skip
    rays("header_claims_1e12_rows.npz", buf.getvalue(), [],
         note="an .npy header promising 24 TB: no MemoryError traceback")  # fmt: skip
    member = io.BytesIO()
    np.lib.format.write_array(member, np.array([None, 1], dtype=object), allow_pickle=True)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr(zipfile.ZipInfo("origins.npy", (1980, 1, 1, 0, 0, 0)), member.getvalue())
        z.writestr(zipfile.ZipInfo("directions.npy", (1980, 1, 1, 0, 0, 0)), member.getvalue())
    rays("object_arrays.npz", buf.getvalue(), ["origins"])
    rays("text_named_npz.npz", csv(good), [], forbid=("allow_pickle",),
         note="a text file named .npz: no misleading allow_pickle hint")  # fmt: skip
    member = io.BytesIO()
    np.save(member, o)
    rays("single_npy.npz", member.getvalue(), [])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr(zipfile.ZipInfo("readme.txt", (1980, 1, 1, 0, 0, 0)), "hello")
    rays("zip_of_text.npz", buf.getvalue(), [])
    full = npz_bytes(origins=o, directions=d)
    rays("truncated.npz", full[: len(full) // 2], [])
    rays("empty.npz", b"", [])
    rays("binary_junk.npz", junk(2000, 3), [])
    write("rays/directory.npz/placeholder", "a directory named like a rays file\n")
    case("rays/directory.npz",
         ["trace", "good/singlet.yaml", "--rays", "rays/directory.npz", "--out", f"{OUT}/o.npz"],
         ["directory.npz"], loader="rays", loader_arg="rays/directory.npz")  # fmt: skip
    # .csv
    rays("five_columns.csv", "x,y,z,dx,dy\n0,0,-1,0,0\n", ["line"])
    rays("seven_columns.csv", csv([r + [1] for r in good]), ["line 2"])
    rays("cell_text.csv", csv(good).replace("0.1", "abc"), ["line 4", "dy", "abc"])
    rays("cell_nan.csv", csv(good).replace("0.1", "nan"), ["directions", "nan"])
    rays("cell_inf.csv", csv(good).replace("0.1", "inf"), ["directions", "inf"])
    rays("cell_1e400.csv", csv(good).replace("0.1", "1e400"), ["directions"])
    rays("direction_zero.csv", csv(good).replace("0.0,0.1,1.0", "0,0,0"), ["directions"])
    rays("origins_1e300.csv", csv(good).replace("-1.0", "-1e300"), ["origins"], loader=False)
    rays("empty.csv", "", [])
    rays("header_only.csv", "x,y,z,dx,dy,dz\n", [])
    rays("bad_header.csv", "a,b,c,d,e,f\n" + csv(good).split("\n", 1)[1], ["line 1"])
    rays("semicolons.csv", csv(good).replace(",", ";"), ["line"])
    rays("non_utf8.csv", csv(good).encode() + b"\xff\xfe\n", ["utf-8"])
    rays("binary_junk.csv", junk(2000, 4), [])
    rays("line_20000_chars.csv", csv(good) + "1," * 10000 + "1\n", ["line 5"],
         note="a long line is shown short")  # fmt: skip
    rays("wrong_suffix.txt", csv(good), ["txt"])
    case("rays/missing_file",
         ["trace", "good/singlet.yaml", "--rays", "rays/nope.npz", "--out", f"{OUT}/o.npz"],
         ["nope.npz"], loader="rays", loader_arg="rays/nope.npz")  # fmt: skip


# ---------------------------------------------------------------------------------------
# render configs
# ---------------------------------------------------------------------------------------


def render_cases() -> None:
    def cfg(name, content, expect, note="", loader=True, slow=False, named=True):
        """named: the message names this config (False: a file it refers to, whose own
        error names that file)."""
        text = dump(content) if isinstance(content, dict) else content
        rel = write(f"render/{name}", text)
        argv = ["render", rel, "--out", f"{OUT}/r", "--no-progress"]
        case(f"render/{name}", argv, [name, *expect] if named else expect,
             loader="render_config" if loader else None, loader_arg=rel, note=note,
             slow=slow)  # fmt: skip

    def mut(name, path, value, expect, note="", loader=True, slow=False, base=RENDER, named=True):
        cfg(name, set_path(base, path, value), expect, note, loader, slow, named)

    grind = {**RENDER, "grinder": {"surfaces": [1], "resolution": None}}
    polygon = set_path(RENDER, "aperture", {"shape": "polygon", "blades": 6})
    # sizes asked for that cannot be allocated: refused up front, naming the limit
    mut("rays_100000.yaml", "rays", 100000, ["rays", "100000"])
    mut("sensor_pixels_100000.yaml", "sensor.pixels", 100000, ["sensor.pixels", "100000"])
    mut("grinder_resolution_100000.yaml", "grinder.resolution", 100000,
        ["grinder.resolution", "100000"], base=grind)  # fmt: skip
    mut("blades_1000000.yaml", "aperture.blades", 1000000, ["aperture.blades", "1000000"],
        base=polygon)  # fmt: skip
    mut("frft_pad_1000.yaml", "frft", {"alpha": 0.5, "pad": 1000}, ["frft.pad", "1000"])
    mut("rings_1e9.yaml", "grinder.params", {"rings": 1000000000},
        ["grinder.params.rings", "1000000000"], base=grind)  # fmt: skip
    mut("noise_cells_1e6.yaml", "grinder.params", {"noise_cells": 1000000},
        ["grinder.params.noise_cells", "1000000"], base=grind)  # fmt: skip
    mut("dust_max_1e9.yaml", "grinder.params", {"dust_max": 1000000000},
        ["grinder.params.dust_max"], base=grind)  # fmt: skip
    mut("filaments_1e9.yaml", "grinder.params", {"filaments": 1000000000},
        ["grinder.params.filaments"], base=grind)  # fmt: skip
    mut("jitter_harmonics_1e9.yaml", "grinder.params",
        {"jitter_harmonics": [1000000000], "jitter_spectrum": [1.0]},
        ["grinder.params.jitter_harmonics"], base=grind)  # fmt: skip
    mut("rays_400_digits.yaml", "rays", 10**400, ["rays"])
    mut("pixels_400_digits.yaml", "sensor.pixels", 10**400, ["sensor.pixels"])
    mut("seed_400_digits.yaml", "grinder.seed", 10**400, ["grinder.seed"], base=grind)
    # values out of range
    mut("softness_negative.yaml", "aperture.softness_mm", -1.0, ["aperture.softness_mm", "-1"])
    mut("dust_density_negative.yaml", "grinder.params", {"dust_density": -1.0},
        ["grinder.params.dust_density", "-1"], base=grind)  # fmt: skip
    mut("dust_opacity_5.yaml", "grinder.params", {"dust_opacity": 5.0},
        ["grinder.params.dust_opacity", "5"], base=grind)  # fmt: skip
    mut("ring_amplitude_minus_1e9.yaml", "grinder.params", {"ring_amplitude": -1e9},
        ["grinder.params.ring_amplitude"], note="a black image", base=grind)  # fmt: skip
    mut("dust_size_negative.yaml", "grinder.params", {"dust_size": -0.1},
        ["grinder.params.dust_size"], base=grind)  # fmt: skip
    mut("noise_level_nan.yaml", "grinder.params", {"noise_level": float("nan")},
        ["grinder.params.noise_level"], base=grind)  # fmt: skip
    mut("rings_text.yaml", "grinder.params", {"rings": "many"}, ["grinder.params.rings", "many"],
        base=grind)  # fmt: skip
    mut("rings_zero.yaml", "grinder.params", {"rings": 0}, ["grinder.params.rings"], base=grind)
    mut("grinder_params_unknown.yaml", "grinder.params", {"ringz": 80},
        ["grinder.params.ringz"], base=grind)  # fmt: skip
    mut("grinder_params_list.yaml", "grinder.params", [1, 2], ["grinder.params"], base=grind)
    mut("grinder_resolution_8.yaml", "grinder.resolution", 8, ["grinder.resolution"],
        base=grind)  # fmt: skip
    mut("grinder_surfaces_text.yaml", "grinder.surfaces", "all", ["grinder.surfaces", "all"],
        base=grind)  # fmt: skip
    mut("grinder_surfaces_99.yaml", "grinder.surfaces", [99], ["grinder.surfaces", "99"],
        base=grind, loader=False)  # fmt: skip
    mut("dust_image_missing.yaml", "grinder.params", {"dust_image": "nope.png"},
        ["grinder.params.dust_image", "nope.png"], base=grind)  # fmt: skip
    mut("dust_image_not_an_image.yaml", "grinder.params", {"dust_image": "../good/singlet.yaml"},
        ["singlet.yaml"], base=grind, loader=False, named=False)  # fmt: skip
    mut("defocus_1e30.yaml", "focus.defocus_mm", 1e30, ["focus.defocus_mm"])
    mut("defocus_text.yaml", "focus.defocus_mm", "a bit", ["focus.defocus_mm", "a bit"])
    mut("field_180.yaml", "light.field_deg", 180.0, ["light.field_deg", "180"])
    mut("field_nan.yaml", "light.field_deg", float("nan"), ["light.field_deg", "nan"])
    mut("azimuth_inf.yaml", "light.azimuth_deg", float("inf"), ["light.azimuth_deg", "inf"])
    mut("light_distance_negative.yaml", "light.distance_mm", -5.0, ["light.distance_mm", "-5"])
    mut("light_behind.yaml", "light", {"position_mm": [0.0, 0.0, 5.0]}, ["light.position_mm"])
    mut("light_position_2d.yaml", "light", {"position_mm": [0.0, 1.0]}, ["light.position_mm"])
    mut("light_position_nan.yaml", "light", {"position_mm": [float("nan"), 0.0, -100.0]},
        ["light.position_mm"])  # fmt: skip
    mut("percentile_150.yaml", "png", {"percentile": 150.0}, ["png.percentile", "150"],
        note="wrote the EXR, then failed naming neither file nor key")  # fmt: skip
    mut("percentile_zero.yaml", "png", {"percentile": 0.0}, ["png.percentile"])
    mut("percentile_nan.yaml", "png", {"percentile": float("nan")}, ["png.percentile", "nan"])
    mut("exposure_negative.yaml", "png", {"exposure": -1.0}, ["png.exposure", "-1"])
    mut("wavelength_zero.yaml", "wavelength_nm", 0, ["wavelength_nm"])
    mut("wavelength_negative.yaml", "wavelength_nm", -500.0, ["wavelength_nm", "-500"])
    mut("wavelength_nan.yaml", "wavelength_nm", float("nan"), ["wavelength_nm", "nan"])
    mut("wavelength_text.yaml", "wavelength_nm", "green", ["wavelength_nm", "green"])
    mut("object_distance_zero.yaml", "focus.object_distance_mm", 0, ["focus.object_distance_mm"])
    mut("object_distance_negative.yaml", "focus.object_distance_mm", -5.0,
        ["focus.object_distance_mm", "-5"])  # fmt: skip
    mut("focus_method_unknown.yaml", "focus.method", "magic", ["focus.method", "magic"])
    mut("aperture_shape_unknown.yaml", "aperture.shape", "star", ["aperture.shape", "star"])
    mut("blades_two.yaml", "aperture.blades", 2, ["aperture.blades", "2"], base=polygon)
    mut("blades_float.yaml", "aperture.blades", 6.5, ["aperture.blades", "6.5"], base=polygon)
    mut("blade_curvature_2.yaml", "aperture.blade_curvature", 2.0,
        ["aperture.blade_curvature", "2"], base=polygon)  # fmt: skip
    mut("aperture_radius_negative.yaml", "aperture.radius_mm", -1.0, ["aperture.radius_mm", "-1"])
    mut("texture_missing.yaml", "aperture", {"shape": "texture", "file": "nope.png"},
        ["aperture.file", "nope.png"])  # fmt: skip
    mut("texture_not_an_image.yaml", "aperture", {"shape": "texture",
        "file": "../good/singlet.yaml"}, ["singlet.yaml"], loader=False,
        named=False)  # fmt: skip
    mut("sensor_pixels_zero.yaml", "sensor.pixels", 0, ["sensor.pixels", "0"])
    mut("sensor_pixels_float.yaml", "sensor.pixels", 16.5, ["sensor.pixels", "16.5"])
    mut("sensor_size_negative.yaml", "sensor.size_mm", -1.0, ["sensor.size_mm", "-1"])
    mut("sensor_centre_text.yaml", "sensor.centre_mm", "middle", ["sensor.centre_mm", "middle"])
    mut("sensor_centre_nan.yaml", "sensor.centre_mm", [float("nan"), 0.0], ["sensor.centre_mm"])
    mut("sensor_off_the_spot.yaml", "sensor", {"pixels": 16, "size_mm": 0.1,
        "centre_mm": [1000.0, 1000.0]}, ["sensor"], loader=False,
        note="an empty image written without a word")  # fmt: skip
    mut(
        "no_ray_passes.yaml",
        "light",
        {"position_mm": [5000.0, 0.0, -1.0]},
        [],
        loader=False,
        note="'no ray passes the lens' must name the config",
    )
    mut("solver_unknown.yaml", "solver", {"method": "magic"}, ["solver.method", "magic"])
    mut("solver_iterations_negative.yaml", "solver", {"method": "false_position",
        "iterations": -1}, ["solver.iterations", "-1"])  # fmt: skip
    mut("solver_iterations_1000000.yaml", "solver", {"method": "false_position",
        "iterations": 1000000}, ["solver.iterations", "1000000"],
        note="a lens file caps iterations at 64; a render config must too")  # fmt: skip
    mut("solver_unknown_key.yaml", "solver", {"method": "false_position", "tol": 1e-9},
        ["solver.tol"])  # fmt: skip
    mut("frft_alpha_5.yaml", "frft", {"alpha": 5.0}, ["frft.alpha", "5"])
    mut("frft_pad_zero.yaml", "frft", {"alpha": 0.5, "pad": 0}, ["frft.pad", "0"])
    mut("frft_pad_float.yaml", "frft", {"alpha": 0.5, "pad": 2.5}, ["frft.pad", "2.5"])
    mut("rays_text.yaml", "rays", "many", ["rays", "many"])
    mut("rays_float.yaml", "rays", 8.5, ["rays", "8.5"])
    mut("rays_bool.yaml", "rays", True, ["rays"])
    mut("rays_too_few.yaml", "rays", 2, ["rays", "2"])
    # the keys added for a scene written back (Scene.to_config)
    mut("window_inverted.yaml", "entrance_window_mm", [1.0, 0.0, -1.0, 1.0],
        ["entrance_window_mm", "x0 < x1"])  # fmt: skip
    mut("window_nan.yaml", "entrance_window_mm", [0.0, 1.0, float("nan"), 1.0],
        ["entrance_window_mm[2]", "nan"])  # fmt: skip
    mut("window_three.yaml", "entrance_window_mm", [0.0, 1.0, 2.0], ["entrance_window_mm"])
    mut("pitch_and_size.yaml", "sensor", {"pixels": 16, "size_mm": 1.0, "pitch_mm": 0.01},
        ["sensor.pitch_mm", "one or the other"])  # fmt: skip
    mut("pitch_too_big.yaml", "sensor", {"pixels": 16, "pitch_mm": 100.0},
        ["sensor.pitch_mm", "LENGTH_MAX_MM"])  # fmt: skip
    # every problem of a config in one error, each naming its key and value
    many = set_path(set_path(set_path(RENDER, "rays", 2), "sensor.pixels", 0), "focus.method",
                    "magic")  # fmt: skip
    cfg("many_problems.yaml", {**many, "colour": "red", "grinder": {"params": {"rings": 0}}},
        ["rays: 2", "sensor.pixels: 0", "focus.method: 'magic'", "colour: 'red'",
         "grinder.params.rings: 0"], note="only the first problem was reported")  # fmt: skip
    # names that would write outside --out
    mut("name_dotdot.yaml", "name", "../../escaped", ["name", "../../escaped"],
        note="the name wrote outside --out")  # fmt: skip
    mut("name_absolute.yaml", "name", ABSOLUTE_NAME, ["name", ABSOLUTE_NAME])
    CASES[-1]["must_not_exist"] = [f"{ABSOLUTE_NAME}{ext}" for ext in (".exr", ".png", ".json")]
    mut("name_nul.yaml", "name", "bad\x00name", ["name"])
    mut("name_empty.yaml", "name", "", ["name"])
    mut("name_list.yaml", "name", [1, 2], ["name"])
    mut("name_subdir.yaml", "name", "sub/dir/x", ["name", "sub/dir/x"])
    # the lens
    cfg("lens_missing_key.yaml", {k: v for k, v in RENDER.items() if k != "lens"}, ["lens"])
    mut("lens_not_found.yaml", "lens", "../good/nope.yaml", ["lens", "nope.yaml"])
    mut("lens_number.yaml", "lens", 5, ["lens"])
    mut("lens_bad_file.yaml", "lens", "../lens/radius_text.yaml",
        ["radius_text.yaml", "surfaces[1].radius"], loader=False, named=False)  # fmt: skip
    mut("lens_bad_zmx.yaml", "lens", "../zmx/curv_no_value.zmx", ["curv_no_value.zmx", "line"],
        loader=False, named=False)  # fmt: skip
    mut("lens_directory.yaml", "lens", "../lens", ["lens"], loader=False)
    # keys and YAML
    cfg("unknown_key.yaml", {**RENDER, "exposure": 2.0}, ["exposure"])
    mut("unknown_sub_key.yaml", "sensor.pixel", 16, ["sensor.pixel"])
    mut("block_not_mapping.yaml", "focus", "paraxial", ["focus", "paraxial"])
    text = dump(RENDER)
    cfg("duplicate_key.yaml", text + "rays: 16\n", ["rays", "duplicate"])
    cfg("duplicate_sub_key.yaml", text.replace("  pixels: 16", "  pixels: 16\n  pixels: 32"),
        ["sensor.pixels", "duplicate"])  # fmt: skip
    cfg("non_utf8.yaml", ("# caf\xe9\n" + text).encode("latin-1"), ["utf-8"],
        note="a non-UTF-8 config named no file")  # fmt: skip
    cfg("binary_junk.yaml", junk(3000, 5), [])
    cfg("empty.yaml", "", [])
    cfg("top_level_list.yaml", "- lens\n- rays\n", [])
    cfg("unclosed_bracket.yaml", text.replace("pixels: 16", "pixels: [16"), ["line"])
    cfg("python_tag.yaml", text + "extra: !!python/name:os.system\n", [])
    cfg("alias_bomb_name.yaml", text + f"name: {alias_bomb()}\n", [],
        note="10^9 strings by alias in the name")  # fmt: skip
    cfg("nested_20000_brackets.yaml", text + "name: " + "[" * 20000 + "]" * 20000 + "\n", [])
    cfg("nested_900_mappings.yaml", text + "name: " + "{a: " * 900 + "1" + "}" * 900 + "\n", [])
    case("render/too_big", ["render", f"{OUT}/big.yaml", "--out", f"{OUT}/r", "--no-progress"],
         ["big.yaml"], loader="render_config", loader_arg=f"{OUT}/big.yaml",
         setup={"big": {f"{OUT}/big.yaml": 40_000_000}})  # fmt: skip
    case("render/missing_file", ["render", "render/nope.yaml", "--out", f"{OUT}/r"],
         ["nope.yaml"], loader="render_config")  # fmt: skip
    case("render/directory", ["render", "render", "--out", f"{OUT}/r"], ["render"],
         loader="render_config")  # fmt: skip
    case("render/cli_rays_100000",
         ["render", "good/render_tiny.yaml", "--rays", "100000", "--out", f"{OUT}/r"],
         ["rays", "100000"], loader="render_config", loader_arg="good/render_tiny.yaml",
         loader_kwargs={"rays": 100000}, note="--rays N asks for N^2 rays")  # fmt: skip


# ---------------------------------------------------------------------------------------
# command-line arguments and outputs
# ---------------------------------------------------------------------------------------


def cli_cases() -> None:
    lens, plate = "good/singlet.yaml", "good/plate.yaml"
    tiny = "good/render_tiny.yaml"

    def cli(cid, argv, expect, note="", setup=None, slow=False):
        case(f"cli/{cid}", argv, expect, note=note, setup=setup, slow=slow)

    trace = ["trace", lens, "--out", f"{OUT}/o.npz"]
    # sizes
    cli("trace_grid_100000", [*trace, "--grid", "100000"], ["--grid", "100000"])
    cli("trace_grid_0", [*trace, "--grid", "0"], ["--grid", "0"])
    cli("trace_grid_negative", [*trace, "--grid", "-5"], ["--grid", "-5"])
    cli("trace_grid_text", [*trace, "--grid", "ten"], ["--grid", "ten"])
    cli("trace_iterations_1000000", [*trace, "--grid", "3", "--iterations", "1000000"],
        ["--iterations", "1000000"], note="the lens file caps iterations at 64")  # fmt: skip
    cli("trace_iterations_65", [*trace, "--grid", "3", "--iterations", "65"],
        ["--iterations", "65"])  # fmt: skip
    cli("trace_iterations_negative", [*trace, "--grid", "3", "--iterations", "-1"],
        ["--iterations", "-1"])  # fmt: skip
    cli("draw_rays_1000000", ["draw", lens, "-o", f"{OUT}/d.png", "--rays", "1000000"],
        ["--rays", "1000000"])  # fmt: skip
    cli("draw_rays_0", ["draw", lens, "-o", f"{OUT}/d.png", "--rays", "0"], ["--rays", "0"])
    cli("draw_dpi_100000", ["draw", lens, "-o", f"{OUT}/d.png", "--dpi", "100000"],
        ["--dpi", "100000"])  # fmt: skip
    cli("draw_dpi_0", ["draw", lens, "-o", f"{OUT}/d.png", "--dpi", "0"], ["--dpi", "0"])
    cli("draw_dpi_negative", ["draw", lens, "-o", f"{OUT}/d.png", "--dpi", "-5"], ["--dpi", "-5"])
    cli("render_rays_100000", ["render", tiny, "--rays", "100000", "--out", f"{OUT}/r"],
        ["rays", "100000"])  # fmt: skip
    cli("render_rays_0", ["render", tiny, "--rays", "0", "--out", f"{OUT}/r"], ["rays", "0"])
    cli("render_rays_negative", ["render", tiny, "--rays", "-3", "--out", f"{OUT}/r"],
        ["rays", "-3"])  # fmt: skip
    # wavelengths and angles
    for value in ("0", "nan", "-500", "inf", "-inf", "1e-300"):
        cli(f"info_wavelength_{value}", ["info", lens, f"--wavelength-nm={value}"],
            ["--wavelength-nm", value])  # fmt: skip
    for value in ("0", "nan", "-500"):
        cli(f"trace_wavelength_{value}", [*trace, "--grid", "3", "--wavelength-nm", value],
            ["--wavelength-nm", value])  # fmt: skip
    for value in ("0", "nan", "-500"):
        cli(f"glass_wavelength_{value}", ["glass", "N-BK7", "--wavelength-nm", value],
            ["--wavelength-nm", value])  # fmt: skip
    for value in ("nan", "inf", "95", "-90"):
        cli(f"trace_field_{value}", [*trace, "--grid", "3", "--field-deg", value],
            ["--field-deg", value])  # fmt: skip
    cli("draw_fields_95", ["draw", lens, "-o", f"{OUT}/d.png", "--fields", "0,95"], ["95"])
    cli("draw_fields_nan", ["draw", lens, "-o", f"{OUT}/d.png", "--fields", "nan"], ["nan"])
    for value in ("nan", "0", "-5"):
        cli(f"info_object_distance_{value}", ["info", lens, "--object-distance", value],
            ["--object-distance", value])  # fmt: skip
    cli("info_pixel_pitch_zero", ["info", "good/asphere.yaml", "--tune", "--pixel-pitch-um", "0"],
        ["--pixel-pitch-um", "0"])  # fmt: skip
    cli("trace_pixel_pitch_nan",
        ["trace", "good/asphere.yaml", "--out", f"{OUT}/o.npz", "--grid", "3",
         "--pixel-pitch-um", "nan"], ["--pixel-pitch-um", "nan"])  # fmt: skip
    # lenses without a focus
    cli("trace_focus_plate", ["trace", plate, "--out", f"{OUT}/o.npz", "--grid", "3", "--focus"],
        ["plate.yaml", "focus"], note="the image at -inf, a NaN centroid, exit 0")  # fmt: skip
    cli("draw_plate_paraxial_focus", ["draw", plate, "-o", f"{OUT}/d.png"],
        ["plate.yaml", "focus"])  # fmt: skip
    # the rays source
    cli("trace_no_source", trace, ["--grid"])
    cli("trace_both_sources", [*trace, "--grid", "3", "--rays", "rays/cell_nan.csv"], ["--grid"])
    cli("trace_solver_unknown", [*trace, "--grid", "3", "--solver", "magic"], ["magic"])
    # outputs
    cli("trace_out_txt", ["trace", lens, "--grid", "3", "--out", f"{OUT}/o.txt"], ["o.txt"])
    cli("trace_out_directory", ["trace", lens, "--grid", "3", "--out", f"{OUT}/d.npz"],
        ["d.npz"], setup={"dirs": [f"{OUT}/d.npz"]})  # fmt: skip
    cli("trace_out_under_file", ["trace", lens, "--grid", "3", "--out", f"{OUT}/afile/o.npz"],
        ["afile"], setup={"files": {f"{OUT}/afile": "x\n"}})  # fmt: skip
    cli("trace_out_proc", ["trace", lens, "--grid", "3", "--out", "/proc/jaxbokeh/o.npz"],
        ["/proc/jaxbokeh"])  # fmt: skip
    cli("trace_out_proc_top", ["trace", lens, "--grid", "3", "--out", "/proc/o.npz"],
        ["/proc"])  # fmt: skip
    cli("draw_out_proc", ["draw", lens, "-o", "/proc/jaxbokeh/d.png"], ["/proc/jaxbokeh"])
    cli("draw_out_jpg", ["draw", lens, "-o", f"{OUT}/d.jpg"], ["d.jpg"])
    cli("draw_out_directory", ["draw", lens, "-o", f"{OUT}/d.png"], ["d.png"],
        setup={"dirs": [f"{OUT}/d.png"]})  # fmt: skip
    render = ["render", tiny, "--no-progress", "--out"]
    cli("render_out_is_file", [*render, f"{OUT}/afile"], ["afile"],
        setup={"files": {f"{OUT}/afile": "x\n"}},
        note="--out that is a file failed after the whole render")  # fmt: skip
    cli("render_out_proc", [*render, "/proc/jaxbokeh"], ["/proc/jaxbokeh"])
    cli("render_out_dev_full", [*render, "/dev/full"], ["/dev/full"])
    cli("render_out_under_file", [*render, f"{OUT}/afile/r"], ["afile"],
        setup={"files": {f"{OUT}/afile": "x\n"}})  # fmt: skip
    cli("convert_into_directory", ["convert", lens, f"{OUT}/d.yaml"], ["d.yaml"],
        setup={"dirs": [f"{OUT}/d.yaml"]})  # fmt: skip
    cli("convert_to_directory_name", ["convert", lens, OUT], ["{tmp}"])
    cli("convert_proc", ["convert", lens, "/proc/jaxbokeh/x.yaml"], ["/proc/jaxbokeh"])
    cli("convert_proc_top", ["convert", lens, "/proc/x.yaml"], ["/proc"])
    cli("convert_dev_full", ["convert", lens, "/dev/full/x.yaml"], ["/dev/full"])
    cli("convert_under_file", ["convert", lens, f"{OUT}/afile/x.yaml"], ["afile"],
        setup={"files": {f"{OUT}/afile": "x\n"}})  # fmt: skip
    cli("convert_out_txt", ["convert", lens, f"{OUT}/x.txt"], ["x.txt"])
    cli("convert_missing_lens", ["convert", "good/nope.yaml", f"{OUT}/x.yaml"], ["nope.yaml"])
    # glass names
    cli("glass_unknown", ["glass", "NO-SUCH-GLASS"], ["NO-SUCH-GLASS"])
    cli("glass_10000_chars", ["glass", "G" * 10000], ["GGGGGGGG"],
        note="a 10,000-character name is shown short")  # fmt: skip
    cli("glass_empty", ["glass", ""], ["glass"])
    cli("glass_catalogs_unknown", ["glass", "N-BK7", "--catalogs", "NOPE"], ["NOPE"])
    # commands and files
    cli("no_command", [], ["command"])
    cli("unknown_command", ["explode"], ["explode"])
    cli("info_missing_lens", ["info", "good/nope.yaml"], ["nope.yaml"])
    cli("render_missing_config", ["render", "good/nope.yaml", "--out", f"{OUT}/r"], ["nope.yaml"])


def good_files() -> None:
    write("good/singlet.yaml", dump(SINGLET))
    write("good/plate.yaml", dump(PLATE))
    asphere = set_path(SINGLET, "surfaces[1].aspheric", {4: -1.5e-6, 6: 2e-9})
    write("good/asphere.yaml", dump(asphere))
    write("good/singlet.zmx", zmx_text(ZMX_LINES))
    write("good/render_tiny.yaml", dump(RENDER))
    # the README's documented solver block: a good input (tests/test_bad_inputs.py renders it)
    write("good/render_solver.yaml", dump({**RENDER, "lens": "../good/asphere.yaml",
                                           "solver": {"method": "false_position",
                                                      "iterations": 2}}))  # fmt: skip


def main() -> None:
    if CORPUS.exists():
        shutil.rmtree(CORPUS)
    CORPUS.mkdir(parents=True)
    good_files()
    lens_cases()
    zmx_cases()
    rays_cases()
    render_cases()
    cli_cases()
    manifest = {
        "about": "bad inputs for `jaxbokeh` (tests/data/make_bad_inputs.py writes this file; "
        "tests/test_bad_inputs.py runs it): argv relative to this directory, {tmp} an empty "
        "output directory; expect: case-insensitive substrings the error must contain",
        "cases": CASES,
    }
    (CORPUS / "cases.json").write_text(json.dumps(manifest, indent=1, ensure_ascii=True) + "\n")
    size = sum(p.stat().st_size for p in CORPUS.rglob("*") if p.is_file())
    print(f"wrote {len(CASES)} cases, {size / 1e6:.2f} MB in {CORPUS}")


if __name__ == "__main__":
    main()
