"""YAML lens prescriptions: the real data sheets load as they are, and every kind of
malformed file is rejected eagerly with ONE `PrescriptionError` whose lines name the file,
the key path and the offending value."""

from __future__ import annotations

import copy
import dataclasses
import math
import pathlib
import pickle
import warnings

import pytest
import yaml

import jaxbokeh
from jaxbokeh import PrescriptionError, load_prescription, parse_prescription

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIG_LENSES = ROOT / "configs" / "lenses"
SHARED_LENSES = ROOT.parent / "shared" / "lenses"  # absent in a bare clone


def _yaml_files(directory: pathlib.Path) -> list[pathlib.Path]:
    return sorted(directory.glob("*.yaml")) if directory.is_dir() else []


def _check_loaded(p: jaxbokeh.Prescription, path: pathlib.Path) -> None:
    assert p.source == str(path)
    assert isinstance(p.name, str) and p.name
    assert len(p.surfaces) >= 2
    assert sum(s.stop for s in p.surfaces) == 1
    assert p.surfaces[p.stop_index].stop
    assert p.object_index >= 1.0
    for s in p.surfaces:
        assert s.radius is None or (math.isfinite(s.radius) and s.radius != 0)
        assert math.isfinite(s.thickness)
        assert 0 < s.semi_diameter < math.inf
        assert s.nd >= 1.0 and (s.vd is None or s.vd > 0)
        assert 1 - (1 + s.conic) * s.curvature**2 * s.semi_diameter**2 >= 0
        assert all(isinstance(k, int) and 1 <= k <= 30 for k in s.aspheric)
    assert any(s.nd > 1 for s in p.surfaces), "a lens with no glass"


# ----------------------------------------------------------------------------------------
# the real lens files


@pytest.mark.parametrize("path", _yaml_files(CONFIG_LENSES), ids=lambda p: p.stem)
def test_config_lens_files_load(path):
    _check_loaded(load_prescription(path), path)


# ../shared lies beside development checkouts and CI's clone; the copies in configs/lenses
# are tested always
@pytest.mark.skipif(
    not SHARED_LENSES.is_dir(),
    reason=f"{SHARED_LENSES} not present: a bare clone without the project's shared data",
)
@pytest.mark.parametrize("path", _yaml_files(SHARED_LENSES), ids=lambda p: p.stem)
def test_shared_lens_files_load(path):
    # the shared originals do not carry our `not_in_catalogs` marks: a file whose glass
    # names are newer than the catalogs must say so once (GlassWarning), the others never
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        pres = load_prescription(path)
    marked = (CONFIG_LENSES / path.name).is_file() and any(
        s.not_in_catalogs for s in load_prescription(CONFIG_LENSES / path.name).surfaces
    )
    glass = [w for w in seen if issubclass(w.category, jaxbokeh.io.GlassWarning)]
    assert len(glass) == (1 if marked else 0), [str(w.message) for w in seen]
    _check_loaded(pres, path)


def test_there_are_lens_files():
    assert len(_yaml_files(CONFIG_LENSES)) >= 10


@pytest.mark.skipif(
    not SHARED_LENSES.is_dir(),
    reason=f"{SHARED_LENSES} not present: a bare clone without the project's shared data",
)
def test_config_copies_match_shared_lenses():
    """configs/lenses (what CI tests) must describe the same lenses as the shared originals."""
    shared = {p.name: p for p in _yaml_files(SHARED_LENSES)}
    for path in _yaml_files(CONFIG_LENSES):
        if path.name in shared:
            a, b = load_prescription(path), load_prescription(shared[path.name])
            # a copy may mark glasses newer than the catalogs `not_in_catalogs` (README
            # "Glass"), exactly where the original notes an unknown name
            marked = [i for i, s in enumerate(a.surfaces) if s.not_in_catalogs]
            unknown = [n for n in b.notes if n.endswith("using the stated nd/vd")]
            assert [f"surfaces[{i}].material.glass: unknown glass" for i in marked] == [
                n.split(" '")[0] for n in unknown
            ], path.name
            plain = [dataclasses.replace(s, not_in_catalogs=False) for s in a.surfaces]
            assert plain == list(b.surfaces), path.name
            notes = tuple(n for n in b.notes if n not in unknown)
            assert (a.name, a.object_index, a.notes) == (b.name, b.object_index, notes)


def test_real_file_metadata_and_clipping_note():
    p = load_prescription(CONFIG_LENSES / "us8427765_ex1_compact_f2.1.yaml")
    assert p.name == "us8427765_ex1_compact_f2.1"
    assert len(p.surfaces) == 11 and p.stop_index == 4
    assert p.metadata["reference"]["fno"] == 2.1
    assert p.surfaces[0].label == "1" and p.surfaces[0].nd == pytest.approx(1.6968)
    # loose glass spellings and name ties are resolved with a note each (README "Glass")
    assert p.notes == (
        "surfaces[2].material.glass: 'L-TIM28_MOLD' -> OHARA:L-TIM28 "
        "(name without its '_' qualifier)",
        "surfaces[5].material.glass: 'SF11' -> SCHOTT:SF11 (exact name), chosen over "
        "HIKARI:SF11 by closest nd/vd",
    )
    assert [s.catalog_glass for s in p.surfaces if s.glass] == [
        "HIKARI:J-LAK14", "OHARA:L-TIM28", "SCHOTT:SF11", "HOYA:TAF3", "HOYA:TAFD30"
    ]  # fmt: skip
    # the Pentax data sheet gives one diameter for a cemented group: clipped with a note
    q = load_prescription(CONFIG_LENSES / "pentax_dfa50_f1.4_US20190250367_ex1.yaml")
    assert len(q.notes) == 1 and "surfaces[19] and surfaces[20]" in q.notes[0]
    assert "clipped" in q.notes[0]
    assert q.surfaces[19].semi_diameter == q.surfaces[20].semi_diameter < 16.48


def test_prescription_types_are_lens_data_named_in_io_too():
    """The data types live in jaxbokeh.lens (lens needs nothing from io); jaxbokeh and
    jaxbokeh.io name the same classes, and a pickle written when they lived in
    jaxbokeh.io._prescription still loads, to an equal prescription."""
    for name in ("Prescription", "SurfaceSpec", "GlassWarning"):
        cls = getattr(jaxbokeh.lens, name)
        assert cls.__module__ == "jaxbokeh.lens._spec"
        assert getattr(jaxbokeh.io, name) is cls
    assert jaxbokeh.Prescription is jaxbokeh.lens.Prescription
    assert jaxbokeh.SurfaceSpec is jaxbokeh.lens.SurfaceSpec
    p = load_prescription(CONFIG_LENSES / "us8427765_ex1_compact_f2.1.yaml")
    text = pickle.dumps(p, protocol=0)  # text opcodes: module and class name on their own lines
    assert text.count(b"jaxbokeh.lens._spec\n") == 2  # Prescription, SurfaceSpec (memoized)
    old = text.replace(b"jaxbokeh.lens._spec\n", b"jaxbokeh.io._prescription\n")
    assert pickle.loads(old) == p == pickle.loads(text)


# ----------------------------------------------------------------------------------------
# a small valid lens and its malformed variants


def _base() -> dict:
    """A biconvex singlet (f ~ 50 mm) with the stop on its rear face."""
    return {
        "name": "singlet",
        "surfaces": [
            {
                "radius": 50.0,
                "thickness": 5.0,
                "material": {"nd": 1.5, "vd": 60.0},
                "semi_diameter": 10.0,
            },
            {
                "radius": -50.0,
                "thickness": 2.0,
                "material": None,
                "semi_diameter": 10.0,
                "stop": True,
            },
            {"radius": None, "thickness": 45.0, "material": None, "semi_diameter": 12.0},
        ],
    }


def _write(tmp_path: pathlib.Path, data, name="lens.yaml") -> pathlib.Path:
    path = tmp_path / name
    if isinstance(data, str | bytes):
        path.write_bytes(data.encode() if isinstance(data, str) else data)
    else:
        path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _error(path: pathlib.Path) -> PrescriptionError:
    with pytest.raises(PrescriptionError) as info:
        load_prescription(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.source == str(path)
    lines = str(e).splitlines()
    assert lines[0] == f"{len(e.problems)} problem(s) in lens prescription {path}:"
    assert lines[1:] == [f"{path}: {p}" for p in e.problems]  # every line names the file
    return e


def test_base_lens_is_valid(tmp_path):
    p = load_prescription(_write(tmp_path, _base()))
    assert [s.radius for s in p.surfaces] == [50.0, -50.0, None]
    assert p.stop_index == 1 and p.surfaces[0].nd == 1.5 and p.surfaces[1].nd == 1.0
    assert p.name == "singlet" and p.notes == ()


def _set(i, **kw):
    def f(d):
        d["surfaces"][i].update(kw)

    return f


def _delete(i, key):
    def f(d):
        del d["surfaces"][i][key]

    return f


def _top(**kw):
    def f(d):
        d.update(kw)

    return f


def _del_top(key):
    def f(d):
        del d[key]

    return f


# (id, mutation of _base(), exact problem line expected, after the "<file>: " prefix)
CASES = [
    ("missing-thickness", _delete(1, "thickness"), "surfaces[1].thickness: missing required key"),
    (
        "missing-semi-diameter",
        _delete(2, "semi_diameter"),
        "surfaces[2].semi_diameter: missing required key",
    ),
    ("missing-radius", _delete(0, "radius"), "surfaces[0].radius: missing required key"),
    (
        "non-numeric-conic",
        _set(1, conic="abc"),
        "surfaces[1].conic: expected a number, got str 'abc'",
    ),
    (
        "non-numeric-thickness-list",
        _set(0, thickness=[1, 2]),
        "surfaces[0].thickness: expected a number, got list [1, 2]",
    ),
    (
        "bool-is-not-a-number",
        _set(0, semi_diameter=True),
        "surfaces[0].semi_diameter: expected a number, got bool True",
    ),
    (
        "null-thickness",
        _set(2, thickness=None),
        "surfaces[2].thickness: expected a number, got nothing (null/missing)",
    ),
    (
        "non-finite-radius",
        _set(0, radius=float("inf")),
        "surfaces[0].radius: expected a finite number, got inf",
    ),
    (
        "unknown-surface-key",
        _set(0, radious=50.0),
        "surfaces[0].radious: unknown surface key (allowed: aspheric, conic, material, radius, "
        "semi_diameter, stop, thickness)",
    ),
    (
        "unknown-top-level-key",
        _top(focal_length=50),
        "focal_length: unknown top-level key (allowed: barrel, glass_catalogs, glass_source, "
        "image_distance, name, object_index, solver, surfaces)",
    ),
    (
        "glass-index-below-1",
        _set(0, material={"nd": 0.9, "vd": 60.0}),
        "surfaces[0].material.nd: refractive index must be >= 1, got 0.9",
    ),
    (
        "object-index-below-1",
        _top(object_index=0.5),
        "object_index: refractive index must be >= 1, got 0.5",
    ),
    (
        "abbe-not-positive",
        _set(0, material={"nd": 1.5, "vd": -3}),
        "surfaces[0].material.vd: Abbe number must be > 0, got -3.0",
    ),
    (
        "no-stop",
        _set(1, stop=False),
        "surfaces: no surface has 'stop: true' (the aperture stop is required)",
    ),
    ("two-stops", _set(2, stop=True), "surfaces: more than one stop, at indices [1, 2]"),
    (
        "stop-not-bool",
        _set(1, stop="yes"),
        "surfaces[1].stop: expected true or false, got str 'yes'",
    ),
    ("stop-int", _set(1, stop=1), "surfaces[1].stop: expected true or false, got int 1"),
    (
        "radius-zero",
        _set(0, radius=0),
        "surfaces[0].radius: radius 0 is not a surface (use null for flat), got 0",
    ),
    (
        "negative-semi-diameter",
        _set(2, semi_diameter=-3.0),
        "surfaces[2].semi_diameter: must be > 0, got -3.0",
    ),
    (
        "zero-semi-diameter",
        _set(2, semi_diameter=0),
        "surfaces[2].semi_diameter: must be > 0, got 0.0",
    ),
    (
        "aspheric-power-letter",
        _set(0, aspheric={"B4": 1e-5}),
        "surfaces[0].aspheric.B4: power must be an integer in 1..30, got 'B4'",
    ),
    (
        "aspheric-power-zero",
        _set(0, aspheric={0: 1e-5}),
        "surfaces[0].aspheric.0: power must be an integer in 1..30, got 0",
    ),
    (
        "aspheric-power-too-high",
        _set(0, aspheric={32: 1e-30}),
        "surfaces[0].aspheric.32: power must be an integer in 1..30, got 32",
    ),
    (
        "aspheric-power-fraction",
        _set(0, aspheric={4.5: 1e-5}),
        "surfaces[0].aspheric.4.5: power must be an integer in 1..30, got 4.5",
    ),
    (
        "aspheric-power-doubled-letter",
        _set(0, aspheric={"AA6": 1e-7}),
        "surfaces[0].aspheric.AA6: power must be an integer in 1..30, got 'AA6'",
    ),
    (
        "aspheric-coefficient-text",
        _set(0, aspheric={4: "1e-5x"}),
        "surfaces[0].aspheric.4: expected a number, got str '1e-5x'",
    ),
    (
        "aspheric-not-mapping",
        _set(0, aspheric=[1e-5, 2e-7]),
        "surfaces[0].aspheric: expected a mapping {power: coefficient}, got list [1e-05, 2e-07]",
    ),
    (
        "material-string",
        _set(0, material="N-BK7"),
        "surfaces[0].material: expected null (air) or a mapping with nd and vd, got str 'N-BK7'",
    ),
    (
        "material-number",
        _set(0, material=1.5),
        "surfaces[0].material: expected null (air) or a mapping with nd and vd, got float 1.5",
    ),
    (
        "material-unknown-glass-only",
        _set(0, material={"glass": "N-BK77X"}),
        "surfaces[0].material.glass: unknown glass 'N-BK77X' in catalogs SCHOTT, OHARA, HOYA, "
        "HIKARI, CDGM, SUMITA; closest: SCHOTT:N-BK7, SCHOTT:N-BK7HT, SCHOTT:N-BK7HTi, "
        "SCHOTT:P-BK7, SCHOTT:N-ZK7, SUMITA:K-BK7 (and no nd/vd to fall back on), got 'N-BK77X'",
    ),
    (
        "material-neither-index-nor-glass",
        _set(0, material={"vd": 60.0}),
        "surfaces[0].material.nd: missing required key (give nd and vd, or a glass name)",
    ),
    (
        "material-unknown-key",
        _set(0, material={"nd": 1.5, "ne": 1.51}),
        "surfaces[0].material.ne: unknown material key "
        "(allowed: nd, vd, glass, fallback, not_in_catalogs)",
    ),
    (
        "empty-surfaces",
        _top(surfaces=[]),
        "surfaces: expected a non-empty list of surfaces, got list []",
    ),
    (
        "surfaces-missing",
        _del_top("surfaces"),
        "surfaces: expected a non-empty list of surfaces, got nothing (null/missing)",
    ),
    (
        "surfaces-mapping",
        _top(surfaces={"radius": 1}),
        "surfaces: expected a non-empty list of surfaces, got dict {'radius': 1}",
    ),
    (
        "surface-not-mapping",
        lambda d: d["surfaces"].append(5),
        "surfaces[3]: expected a mapping of surface keys, got int 5",
    ),
    (
        "image-distance-text",
        _top(image_distance="far"),
        "image_distance: expected a number, got str 'far'",
    ),
    (
        "conic-domain",
        _set(0, radius=10.0, conic=1.0, semi_diameter=8.0, thickness=8.0),
        "surfaces[0].semi_diameter: 8.0 lies beyond the conic's domain (1 - (1+k) c^2 r^2 < 0 "
        "for r > 7.07107 mm with radius 10.0, conic 1.0)",
    ),
]


@pytest.mark.parametrize(("mutate", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed_prescription(tmp_path, mutate, expected):
    data = _base()
    mutate(data)
    path = _write(tmp_path, data, name="bad_lens.yaml")
    e = _error(path)
    assert e.problems == [expected]
    assert f"{path}: {expected}" in str(e)


def test_message_format_names_file_key_and_value(tmp_path):
    data = _base()
    data["surfaces"][1]["conic"] = "abc"
    path = _write(tmp_path, data, name="x.yaml")
    assert f"{path}: surfaces[1].conic: expected a number, got str 'abc'" in str(_error(path))


def test_parse_prescription_names_its_source():
    data = _base()
    data["surfaces"][0]["conic"] = "abc"
    with pytest.raises(PrescriptionError, match=r"configs/x\.yaml: surfaces\[0\]\.conic: "):
        parse_prescription(data, source="configs/x.yaml")
    with pytest.raises(PrescriptionError, match=r"<mapping>: surfaces\[0\]\.conic"):
        parse_prescription(data)
    assert parse_prescription(_base()).source == "<mapping>"


def test_surfaces_crossing_inside_the_axial_beam(tmp_path):
    data = _base()
    data["surfaces"][0]["thickness"] = 1.0  # edge thickness of the singlet goes negative
    path = _write(tmp_path, data)
    e = _error(path)
    assert len(e.problems) == 1
    msg = e.problems[0]
    assert msg.startswith("surfaces[0].thickness: surfaces 0 and 1 cross inside their apertures")
    assert "with thickness 1.0" in msg


def test_negative_axial_thickness_is_a_crossing(tmp_path):
    data = _base()
    data["surfaces"][1]["thickness"] = -1.0
    e = _error(_write(tmp_path, data))
    assert e.problems[0].startswith("surfaces[1].thickness: surfaces 1 and 2 cross")
    assert "thickness -1.0" in e.problems[0]


# ----------------------------------------------------------------------------------------
# problems only visible in the file itself


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "- radius: 1\n- radius: 2\n",
            "expected a mapping at the top level, got list [{'radius': 1}, {'radius': 2}]",
        ),
        ("just a lens\n", "expected a mapping at the top level, got str 'just a lens'"),
        ("", "expected a mapping at the top level, got nothing (null/missing)"),
        ("# only a comment\n", "expected a mapping at the top level, got nothing (null/missing)"),
    ],
    ids=["list", "scalar", "empty", "comment-only"],
)
def test_top_level_not_a_mapping(tmp_path, text, expected):
    e = _error(_write(tmp_path, text))
    assert e.problems == [expected]


def test_yaml_syntax_error(tmp_path):
    path = _write(tmp_path, "name: broken\nsurfaces: [\n  {radius: 1.0, thickness: 2\n")
    e = _error(path)
    assert e.problems == [
        "not valid YAML at line 4, column 1: expected ',' or '}', but got '<stream end>' "
        "(while parsing a flow mapping started at line 3, column 3)"
    ]


def test_tab_indentation_is_a_yaml_error(tmp_path):
    e = _error(_write(tmp_path, "name: t\nsurfaces:\n\t- radius: 1\n"))
    assert e.problems[0].startswith("not valid YAML at line 3, column 1: found character '\\t'")


def test_several_yaml_documents(tmp_path):
    e = _error(_write(tmp_path, "name: a\n---\nname: b\n"))
    assert e.problems[0].startswith(
        "not valid YAML at line 2, column 1: but found another document"
    )


@pytest.mark.parametrize("where", ["top", "value"])
def test_unsafe_yaml_tag_is_rejected_not_executed(tmp_path, where):
    marker = tmp_path / "pwned"
    tag = f"!!python/object/apply:os.system ['touch {marker}']"
    text = (
        f"{tag}\n"
        if where == "top"
        else f"name: t\nsurfaces:\n  - radius: {tag}\n    thickness: 1\n"
    )
    e = _error(_write(tmp_path, text))
    line, column = (1, 1) if where == "top" else (3, 13)
    assert e.problems == [
        f"not valid YAML at line {line}, column {column}: could not determine a constructor "
        "for the tag 'tag:yaml.org,2002:python/object/apply:os.system'"
    ]
    assert not marker.exists()


def test_python_name_tag_is_rejected(tmp_path):
    e = _error(_write(tmp_path, "name: !!python/name:os.getcwd ''\nsurfaces: []\n"))
    assert "python/name:os.getcwd" in e.problems[0]


def test_missing_file():
    path = pathlib.Path("/nonexistent/dir/lens.yaml")
    with pytest.raises(PrescriptionError) as info:
        load_prescription(path)
    assert str(info.value).splitlines()[1].startswith(f"{path}: cannot read file: ")


def test_directory_is_not_a_lens_file(tmp_path):
    e = _error(tmp_path)
    assert e.problems[0].startswith("cannot read file: ")


def test_binary_file(tmp_path):
    e = _error(_write(tmp_path, b"\x89PNG\r\n\x1a\n\xff\xfe\x00"))
    assert e.problems == ["not UTF-8 text (byte 0): invalid start byte"]


def test_duplicate_keys_are_reported_with_path_and_values(tmp_path):
    text = (
        "name: dup\n"
        "surfaces:\n"
        "  - {radius: 50.0, thickness: 5.0, material: {nd: 1.5, nd: 1.6}, semi_diameter: 10}\n"
        "  - radius: -50.0\n"
        "    thickness: 2.0\n"
        "    thickness: 20.0\n"
        "    semi_diameter: 10\n"
        "    stop: true\n"
        "  - {radius: null, thickness: 45.0, semi_diameter: 12}\n"
    )
    e = _error(_write(tmp_path, text))
    assert e.problems == [
        "surfaces[0].material.nd: duplicate key: '1.5' (line 3) and '1.6' (line 3); give it once",
        "surfaces[1].thickness: duplicate key: '2.0' (line 5) and '20.0' (line 6); give it once",
    ]


def test_yaml_merge_keys_are_not_duplicates(tmp_path):
    text = (
        "common: &air {material: null, semi_diameter: 10}\n"
        "surfaces:\n"
        "  - {radius: 50.0, thickness: 5.0, material: {nd: 1.5, vd: 60}, semi_diameter: 10}\n"
        "  - {<<: *air, radius: -50.0, thickness: 2.0, stop: true}\n"
        "  - {<<: *air, radius: null, thickness: 45.0, semi_diameter: 12}\n"
    )
    e = _error(_write(tmp_path, text))  # only the unknown top-level key 'common'
    assert e.problems == [
        "common: unknown top-level key (allowed: barrel, glass_catalogs, glass_source, "
        "image_distance, name, object_index, solver, surfaces)"
    ]


# ----------------------------------------------------------------------------------------
# several problems: all of them, in one error


def test_every_problem_is_reported_in_one_error(tmp_path):
    data = _base()
    data["lens_maker"] = "ACME"
    data["object_index"] = "air"
    data["surfaces"][0]["conic"] = "abc"
    data["surfaces"][0]["material"] = {"nd": 0.5}
    data["surfaces"][1]["semi_diameter"] = -1
    data["surfaces"][1]["aspheric"] = {"X4": 1.0, 6: "big"}
    data["surfaces"][2]["stop"] = "no"
    data["surfaces"][2]["colour"] = "red"
    data["image_distance"] = [1]
    path = _write(tmp_path, data, name="many.yaml")
    e = _error(path)
    expected = [
        "lens_maker: unknown top-level key",
        "object_index: expected a number, got str 'air'",
        "surfaces[0].conic: expected a number, got str 'abc'",
        "surfaces[0].material.nd: refractive index must be >= 1, got 0.5",
        "surfaces[1].semi_diameter: must be > 0, got -1.0",
        "surfaces[1].aspheric.X4: power must be an integer in 1..30, got 'X4'",
        "surfaces[1].aspheric.6: expected a number, got str 'big'",
        "surfaces[2].colour: unknown surface key",
        "surfaces[2].stop: expected true or false, got str 'no'",
        "image_distance: expected a number, got list [1]",
    ]
    assert len(e.problems) == len(expected)
    for want in expected:
        assert sum(p.startswith(want) for p in e.problems) == 1, want
    assert str(e).startswith(f"{len(expected)} problem(s) in lens prescription {path}:")


def test_surface_level_and_file_level_problems_together(tmp_path):
    data = _base()
    data["surfaces"][2]["stop"] = True  # two stops ...
    data["surfaces"][0]["thickness"] = 1.0  # ... and a crossing, both reported
    e = _error(_write(tmp_path, data))
    assert len(e.problems) == 2
    assert e.problems[0] == "surfaces: more than one stop, at indices [1, 2]"
    assert e.problems[1].startswith("surfaces[0].thickness: surfaces 0 and 1 cross")


# ----------------------------------------------------------------------------------------
# accepted forms


def test_accepted_optional_and_informational_keys():
    data = _base()
    data.update(
        id="L1",
        kind="singlet",
        notes=["n"],
        source={"repo": "x"},
        schema={},
        patent="US 1",
        reference={"efl": 50},
        object_index=1.0,
    )
    s0 = data["surfaces"][0]
    s0.update(
        id="1",
        kind="refract",
        notes="front",
        thickness_variable=False,
        conic=-0.5,
        aspheric={"A4": 1e-6, 6: -2e-9, "a3": 1e-7, 5: 0.0},
    )
    s0["material"].update(glass="N-BK7", nd_vd_origin="catalog")
    with pytest.warns(jaxbokeh.io.GlassWarning, match="ok.yaml"):  # N-BK7 is not nd 1.5
        p = parse_prescription(data, "ok.yaml")
    s = p.surfaces[0]
    assert s.aspheric == {4: 1e-6, 6: -2e-9, 3: 1e-7, 5: 0.0}
    assert s.is_aspheric and s.conic == -0.5 and s.label == "1"
    assert s.nd == 1.5 and s.vd == 60.0
    assert p.metadata["patent"] == "US 1" and p.metadata["reference"] == {"efl": 50}
    assert "surfaces" not in p.metadata


def test_flat_radius_vd_optional_and_default_name(tmp_path):
    data = _base()
    del data["name"]
    data["surfaces"][0]["material"] = {"nd": 1.5}
    path = _write(tmp_path, data, name="my_lens.yaml")
    p = load_prescription(path)
    assert p.name == "my_lens"
    assert p.surfaces[0].vd is None and p.surfaces[2].radius is None
    assert p.surfaces[2].curvature == 0.0


def test_image_distance_sets_the_last_thickness():
    data = _base()
    data["image_distance"] = 47.5
    p = parse_prescription(data, "s.yaml")
    assert p.surfaces[-1].thickness == 47.5
    assert len(p.notes) == 1 and "image_distance 47.5 replaces" in p.notes[0]
    data["image_distance"] = 45.0  # equal to the stated thickness: nothing to note
    assert parse_prescription(data).notes == ()


def test_conic_domain_boundary_and_hyperboloid():
    data = _base()
    # a paraboloid / hyperboloid has no domain limit
    data["surfaces"][0].update(radius=10.0, conic=-1.0, semi_diameter=9.0, thickness=12.0)
    assert parse_prescription(data).surfaces[0].conic == -1.0
    data["surfaces"][0].update(conic=-3.0)
    parse_prescription(data)
    # a sphere of radius 10 with semi-diameter 10 is a full hemisphere: allowed
    data["surfaces"][0].update(conic=0.0, semi_diameter=10.0)
    parse_prescription(data)
    data["surfaces"][0].update(semi_diameter=10.001)
    with pytest.raises(PrescriptionError, match=r"surfaces\[0\]\.semi_diameter: 10\.001 lies"):
        parse_prescription(data)


def test_input_mapping_is_not_modified():
    data = _base()
    data["image_distance"] = 40.0
    before = copy.deepcopy(data)
    parse_prescription(data)
    assert data == before


# ----------------------------------------------------------------------------------------
# the clipping rule: crossing only outside the axial beam clips both semi-diameters


def _air_spaced_menisci(stop_semi_diameter: float) -> dict:
    """Stop in front of two menisci whose facing faces (R +30 and -30 mm, 1 mm apart) meet
    at r = sqrt(30^2 - 29.5^2) = 5.454 mm, inside their stated 15 mm semi-diameters."""
    glass = {"nd": 1.5, "vd": 60.0}
    return {
        "name": "menisci",
        "surfaces": [
            {"radius": None, "thickness": 2.0, "semi_diameter": stop_semi_diameter, "stop": True},
            {"radius": 80.0, "thickness": 4.0, "material": glass, "semi_diameter": 15.0},
            {"radius": 30.0, "thickness": 1.0, "semi_diameter": 15.0},
            {"radius": -30.0, "thickness": 4.0, "material": glass, "semi_diameter": 15.0},
            {"radius": -80.0, "thickness": 60.0, "semi_diameter": 15.0},
        ],
    }


def test_crossing_outside_the_axial_beam_clips_both_semi_diameters():
    p = parse_prescription(_air_spaced_menisci(stop_semi_diameter=3.0), "m.yaml")
    r_meet = math.sqrt(30.0**2 - 29.5**2)
    sd = [s.semi_diameter for s in p.surfaces]
    assert sd[0] == 3.0 and sd[1] == 15.0 and sd[4] == 15.0
    assert sd[2] == sd[3]
    assert r_meet - 15.0 / 1024 <= sd[2] <= r_meet  # clipped at (just inside) the contact
    assert len(p.notes) == 1
    note = p.notes[0]
    assert note.startswith("surfaces[2] and surfaces[3] meet at r = 5.44")
    assert "outside the axial beam" in note and "both clipped to" in note
    assert "(15, 15)" in note


def test_same_crossing_inside_the_axial_beam_is_an_error():
    with pytest.raises(PrescriptionError) as info:
        parse_prescription(_air_spaced_menisci(stop_semi_diameter=8.0), "m.yaml")
    (problem,) = info.value.problems
    assert problem.startswith(
        "surfaces[2].thickness: surfaces 2 and 3 cross inside their apertures"
    )
    assert "with thickness 1.0" in problem


# ----------------------------------------------------------------------------------------
# the bounded YAML reader (jaxbokeh.io._yaml): size, depth and alias limits; numbers


_SINGLET = (
    "surfaces:\n"
    "  - {radius: 50.0, thickness: 5.0, material: {nd: 1.5, vd: 60}, semi_diameter: 10,\n"
    "     aspheric: ASPH}\n"
    "  - {radius: -50.0, thickness: 2.0, semi_diameter: 10, stop: true, id: ID}\n"
    "  - {radius: null, thickness: 45.0, semi_diameter: 12}\n"
)


def _singlet(asph="{}", label="rear"):
    return _SINGLET.replace("ASPH", asph).replace("ID", label)


def _bomb() -> str:
    """Anchors that expand to 10^9 strings (a "billion laughs"), kept under `notes`."""
    lines = ["notes:", f"  - &a0 [{', '.join(['lol'] * 10)}]"]
    lines += [f"  - &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("where", ["name", "surface"])
def test_alias_bomb_is_refused_not_expanded(tmp_path, where):
    text = _bomb() + ("name: *a8\n" + _singlet() if where == "name" else _singlet(label="*a8"))
    e = _error(_write(tmp_path, text))
    (problem,) = e.problems
    assert problem.startswith("refused YAML at line ")
    assert problem.endswith("more than 100000 values with aliases expanded (MAX_YAML_NODES; an "
                            "alias bomb?)")  # fmt: skip


def test_aliases_within_the_limit_are_fine(tmp_path):
    text = "notes: &n [note one, note two]\nid: *n\nname: aliased\n" + _singlet()
    assert load_prescription(_write(tmp_path, text)).name == "aliased"


def test_recursive_alias_is_refused(tmp_path):
    e = _error(_write(tmp_path, "notes: &a [1, *a]\n" + _singlet()))
    assert e.problems == [
        "refused YAML at line 1, column 15: alias *a refers to a collection that contains it "
        "(a recursive structure)"
    ]


@pytest.mark.parametrize(
    ("text", "line", "column"),
    [
        ("[" * 20000 + "]" * 20000 + "\n", 1, 65),  # flow sequences
        ("a: " + "{a: " * 900 + "1" + "}" * 900 + "\n", 1, 253),  # flow mappings
        ("".join("  " * i + "a:\n" for i in range(900)) + "  " * 900 + "1\n", 64, 127),  # block
    ],
    ids=["20000-brackets", "900-flow-mappings", "900-block-mappings"],
)
def test_deep_nesting_is_a_clean_error(tmp_path, text, line, column):
    e = _error(_write(tmp_path, text))
    assert e.problems == [
        f"refused YAML at line {line}, column {column}: nested deeper than 64 levels "
        "(MAX_YAML_DEPTH)"
    ]


def test_recursion_in_pyyaml_itself_is_a_clean_error():
    """Beyond the depth limit PyYAML's composer recurses; a RecursionError there (a limit
    set above Python's stack) is still one clean error."""
    from jaxbokeh.io._yaml import YamlError, parse_yaml

    with pytest.raises(YamlError) as info:
        parse_yaml("[" * 20000 + "]" * 20000, "deep.yaml", max_depth=10**6)
    assert str(info.value) == "deep.yaml: refused YAML: nested too deeply to read"


def test_nesting_at_the_limit_is_read_and_shown_short(tmp_path):
    e = _error(_write(tmp_path, "[" * 64 + "]" * 64 + "\n"))
    (problem,) = e.problems
    assert problem.startswith("expected a mapping at the top level, got list [[[[")
    assert problem.endswith("... (128 characters)") or len(problem) < 200


def test_oversized_file_is_not_parsed(tmp_path):
    e = _error(_write(tmp_path, _singlet() + "#" * (4 * 1024 * 1024) + "\n"))
    assert e.problems == ["file larger than 4194304 bytes (MAX_YAML_BYTES): not read as YAML"]


def test_a_text_file_is_not_repeated_whole(tmp_path):
    """A lens path that points at some other text file (a system file, a README) reports it
    shortened, not the whole file."""
    e = _error(_write(tmp_path, "lorem ipsum dolor sit amet " * 2000))
    (problem,) = e.problems
    assert problem.startswith("expected a mapping at the top level, got str 'lorem ipsum")
    assert problem.endswith("characters)") and len(problem) < 200


def test_utf16_and_control_characters(tmp_path):
    e = _error(_write(tmp_path, "name: x\n".encode("utf-16")))
    assert e.problems == [
        "not UTF-8 text (byte 0): invalid start byte (it starts with a UTF-16 byte-order mark: "
        "save it as UTF-8)"
    ]
    e = _error(_write(tmp_path, "name: x\nid: a\x01b\n"))
    assert e.problems == [
        "not valid YAML at line 2, column 6: unacceptable character #x0001 (control "
        "characters are not allowed)"
    ]


def test_huge_integer_is_a_problem_not_an_overflow(tmp_path):
    text = _singlet().replace("radius: 50.0", "radius: 1" + "0" * 400)
    e = _error(_write(tmp_path, text))
    (problem,) = e.problems
    assert problem.startswith("surfaces[0].radius: expected a finite number, got 10000")
    assert problem.endswith("0 (401 characters)") and "..." in problem  # head and tail kept


def test_numbers_beyond_float32_are_refused(tmp_path):
    e = _error(_write(tmp_path, _singlet().replace("thickness: 45.0", "thickness: 1.0e300")))
    assert e.problems == [
        "surfaces[2].thickness: expected |value| <= 1e+18 (MAX_MAGNITUDE: beyond it float32 "
        "traces overflow), got 1e+300"
    ]


def test_exponent_without_a_dot_is_a_number(tmp_path):
    """YAML 1.2 reads `1e-6` as a float (PyYAML's YAML 1.1 as a string)."""
    p = load_prescription(_write(tmp_path, _singlet("{4: 1e-6, A6: -2E-9}")))
    assert p.surfaces[0].aspheric == {4: 1e-6, 6: -2e-9}


@pytest.mark.parametrize(
    ("asph", "expected"),
    [
        ("{4: 1e-6, A4: 2e-6}", "surfaces[0].aspheric.A4: power 4 given twice (4 and 'A4' "
                                "name the same coefficient); give it once"),
        ("{a6: 1.0e-8, A6: 1.0e-8}", "surfaces[0].aspheric.A6: power 6 given twice ('a6' and "
                                     "'A6' name the same coefficient); give it once"),
        ("{4: 1.0e-6, 4.0: 2.0e-6}", "surfaces[0].aspheric.4.0: duplicate key: '1.0e-6' "
                                     "(line 3) and '2.0e-6' (line 3); give it once"),
    ],
    ids=["number-and-letter", "two-letter-cases", "int-and-float"],
)
def test_one_power_given_twice(tmp_path, asph, expected):
    e = _error(_write(tmp_path, _singlet(asph)))
    assert expected in e.problems, e.problems


def test_long_aspheric_key_is_shortened(tmp_path):
    e = _error(_write(tmp_path, _singlet("{A" + "9" * 900 + ": 1.0}")))  # < 1024: a YAML key
    (problem,) = e.problems
    assert problem.startswith("surfaces[0].aspheric.'A9999")
    assert "power must be an integer in 1..30" in problem and len(problem) < 300
