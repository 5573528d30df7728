"""Fuzzed readers: the prescription, Zemax and render-config readers on random input end in
a result or an `InputError`, never another exception, and never after a long time.

Random mappings and random YAML text for `parse_prescription` / `load_prescription`, random
keyword lines and mutated real `.zmx` text (and bytes) for `read_zmx` / `parse_zmx`, random
mutations of a good render config written to a file for `load_render_config`. Every test has
a derandomized profile (`derandomize=True`), so CI sees the same examples on every run.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import pathlib

import pytest
import yaml
from _time_limit import time_limit
from hypothesis import HealthCheck, given, settings, strategies as st

from jaxbokeh.io import InputError, load_prescription, parse_prescription, parse_zmx, read_zmx
from jaxbokeh.io._render_config import (
    RenderConfig,
    config_mapping,
    load_render_config,
    write_render_config,
)

CORPUS = pathlib.Path(__file__).resolve().parent / "data" / "bad_inputs"
SECONDS = 10  # one example: a reader that takes longer on a few kB of input hangs

FUZZ = settings(
    derandomize=True,
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def only_input_errors(read, *args, **kwargs):
    """Call a reader; an `InputError` is a fine answer (its message must not be huge)."""
    with time_limit(SECONDS):
        try:
            return read(*args, **kwargs)
        except InputError as e:
            text = str(e)
            if isinstance(args[0], pathlib.Path):  # the scratch path's length is not the reader's
                text = text.replace(str(args[0]), "<file>")
            assert all(len(line) <= 400 for line in text.splitlines()), text[:2000]
            return e


# ---------------------------------------------------------------------------------------
# values
# ---------------------------------------------------------------------------------------

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**6), 10**6),
    st.sampled_from([0, -1, 1e-300, 1e300, -1e300, 10**400, -(10**400), 2**63, 0.5, 1.5]),
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    NUMBERS,
    st.text(max_size=12),
    st.sampled_from(["abc", "", "nan", "inf", "1e-6", "G" * 5000, "N-BK7", "auto", "null"]),
    st.binary(max_size=6),
)
KEYS = st.one_of(st.text(max_size=8), st.integers(-3, 40), st.booleans(), st.none())
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
    max_leaves=12,
)

SINGLET = {
    "name": "singlet",
    "surfaces": [
        {"id": "stop", "radius": None, "thickness": 2.0, "material": None,
         "semi_diameter": 5.0, "stop": True},
        {"id": "1", "radius": 50.0, "thickness": 5.0, "material": {"nd": 1.5168, "vd": 64.17},
         "semi_diameter": 10.0, "aspheric": {4: -1.5e-6}},
        {"id": "2", "radius": -50.0, "thickness": 47.5, "material": None, "semi_diameter": 10.0},
    ],
}  # fmt: skip
LENS_PATHS = [
    ("name",), ("surfaces",), ("image_distance",), ("object_index",), ("glass_source",),
    ("glass_catalogs",), ("solver",), ("solver", "method"), ("solver", "iterations"), ("units",),
    ("barrel",), ("notes",), ("unknown_key",),
    *[("surfaces", i, k) for i in range(3) for k in (
        "radius", "thickness", "semi_diameter", "conic", "stop", "material", "aspheric", "id",
        "mechanical_semi_diameter", "unknown")],
    *[("surfaces", 1, "material", k) for k in ("nd", "vd", "glass", "fallback", "x")],
    *[("surfaces", 1, "aspheric", k) for k in (4, 6, "A4", "a6", 0, 40, "B4")],
    ("surfaces", 0), ("surfaces", 1), ("surfaces", 2),
]  # fmt: skip
DELETE = object()


def _set(data, path, value):
    node = data
    for k in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(k, {})
        elif isinstance(node, list) and isinstance(k, int) and k < len(node):
            node = node[k]
        else:
            return
        if not isinstance(node, dict | list):
            return
    last = path[-1]
    if isinstance(node, dict):
        if value is DELETE:
            node.pop(last, None)
        else:
            node[last] = value
    elif isinstance(node, list) and isinstance(last, int) and last < len(node):
        if value is not DELETE:
            node[last] = value


def mutated(base, paths):
    """`base` with a few of `paths` set to random values or deleted."""
    edit = st.tuples(st.sampled_from(paths), st.one_of(VALUES, st.just(DELETE)))
    return st.lists(edit, min_size=1, max_size=4).map(
        lambda edits: _apply(copy.deepcopy(base), edits)
    )


def _apply(data, edits):
    for path, value in edits:
        _set(data, path, value)
    return data


# ---------------------------------------------------------------------------------------
# prescriptions
# ---------------------------------------------------------------------------------------


@FUZZ
@given(mutated(SINGLET, LENS_PATHS))
def test_parse_prescription_mutated_mapping(data):
    only_input_errors(parse_prescription, data, source="fuzz.yaml")


@FUZZ
@given(st.one_of(VALUES, st.dictionaries(st.sampled_from(
    ["name", "surfaces", "glass_source", "solver", "object_index", "image_distance", "x"]),
    VALUES, max_size=5)))  # fmt: skip
def test_parse_prescription_random_value(data):
    only_input_errors(parse_prescription, data, source="fuzz.yaml")


YAML_PIECES = st.sampled_from([
    "name: x\n", "surfaces:\n", "  - radius: 50\n", "    thickness: 5\n", "  - {radius: 1e400}\n",
    "    semi_diameter: 10\n", "    stop: true\n", "    material: {nd: 1.5, vd: 60}\n",
    "    aspheric: {4: 1e-6, A4: 2e-6}\n", "a: &a [x, x, x, x, x, x, x, x]\n",
    "b: &b [*a, *a, *a, *a, *a, *a, *a, *a]\n", "c: &c [*b, *b, *b, *b, *b, *b, *b, *b]\n",
    "d: [*c, *c, *c, *c, *c, *c, *c, *c]\n", "name: *c\n", "[" * 200, "]" * 200, "{a: " * 100,
    "}" * 100, "- ", ": ", "? ", "&x ", "*x ", "!!python/object:os.system ", "!!binary AAAA\n",
    "\t", "'", '"', "#", "\n", "  ", "%YAML 1.1\n", "---\n", "...\n", "<<: *a\n",
    "radius: " + "9" * 400 + "\n", "\x00", "\xe9", "\ufeff",
])  # fmt: skip


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


@pytest.mark.parametrize("read", [load_prescription, load_render_config], ids=lambda f: f.__name__)
@FUZZ
@given(st.lists(st.one_of(YAML_PIECES, st.text(max_size=6)), max_size=30).map("".join))
def test_yaml_readers_on_random_yaml_text(scratch, read, text):
    path = scratch / f"{read.__name__}.yaml"
    path.write_text(text, encoding="utf-8")
    only_input_errors(read, path)


@FUZZ
@given(st.binary(max_size=300))
def test_load_prescription_random_bytes(scratch, raw):
    path = scratch / "bytes.yaml"
    path.write_bytes(raw)
    only_input_errors(load_prescription, path)


# ---------------------------------------------------------------------------------------
# Zemax
# ---------------------------------------------------------------------------------------

ZMX = (CORPUS / "good" / "singlet.zmx").read_text().splitlines()
ZMX_KEYWORDS = [
    "SURF", "TYPE", "CURV", "DISZ", "DIAM", "CONI", "PARM", "GLAS", "STOP", "COMM", "UNIT",
    "GCAT", "MIRR", "TILT", "DECX", "DECY", "SCBD", "XDAT", "NAME", "VERS", "MODE", "FLAP",
]  # fmt: skip
ZMX_TOKENS = st.one_of(
    st.sampled_from([
        "0", "1", "2", "3", "-1", "nan", "NaN", "inf", "-inf", "INFINITY", "1e400", "2.7",
        "1E+300", "-1.5E-06", "STANDARD", "EVENASPH", "COORDBRK", "TOROIDAL", "MIRROR", "N-BK7",
        "L-TIM28_MOLD", "___BLANK", "MM", "IN", "FT", '""', "\x00", "SCHOTT", "OHARA", "G" * 3000,
    ]),
    st.text(max_size=6),
    st.floats().map(repr),
    st.integers().map(str),
)  # fmt: skip
ZMX_LINE = st.tuples(
    st.sampled_from(["", "  "]), st.sampled_from(ZMX_KEYWORDS), st.lists(ZMX_TOKENS, max_size=6)
).map(lambda t: t[0] + " ".join([t[1], *t[2]]))


def _read_zmx_lens(text: str):
    m = parse_zmx(text, "fuzz.zmx")
    return parse_prescription(m, source="fuzz.zmx")


@FUZZ
@given(st.lists(ZMX_LINE, max_size=40))
def test_parse_zmx_random_lines(lines):
    only_input_errors(_read_zmx_lens, "\r\n".join(lines))


def _mutate_lines(ops):
    lines = list(ZMX)
    for op, i, token, k in ops:
        i %= len(lines) if lines else 1
        if not lines:
            lines.append(token)
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "insert":
            lines.insert(i, token)
        elif op == "replace":
            words = lines[i].split() or [""]
            words[k % len(words)] = token
            lines[i] = "  " + " ".join(words)
        elif op == "drop_value":
            lines[i] = " ".join(lines[i].split()[:1])
    return "\r\n".join(lines) + "\r\n"


ZMX_OPS = st.lists(
    st.tuples(
        st.sampled_from(["delete", "duplicate", "insert", "replace", "drop_value"]),
        st.integers(0, 200), st.one_of(ZMX_TOKENS, ZMX_LINE), st.integers(0, 10),
    ),
    min_size=1, max_size=5,
)  # fmt: skip


@FUZZ
@given(ZMX_OPS)
def test_parse_zmx_mutated_real_text(ops):
    only_input_errors(_read_zmx_lens, _mutate_lines(ops))


@FUZZ
@given(st.integers(0, 10_000))
def test_parse_zmx_truncated(cut):
    text = "\r\n".join(ZMX) + "\r\n"
    only_input_errors(_read_zmx_lens, text[: cut % (len(text) + 1)])


@FUZZ
@given(
    ZMX_OPS,
    st.sampled_from(["utf-16", "utf-16-le", "utf-16-be", "utf-8", "utf-8-sig", "latin-1"]),
    st.integers(0, 5000), st.binary(max_size=3),
)  # fmt: skip
def test_read_zmx_mutated_bytes(scratch, ops, encoding, cut, tail):
    text = _mutate_lines(ops)
    try:
        raw = text.encode(encoding)
    except UnicodeEncodeError:
        raw = text.encode("utf-8", "replace")
    raw = raw[: cut % (len(raw) + 1)] + tail  # odd byte counts, cut surrogates
    path = scratch / "fuzz.zmx"
    path.write_bytes(raw)
    only_input_errors(load_prescription, path)
    with time_limit(SECONDS):
        try:
            parse_zmx(read_zmx(path), str(path))
        except InputError:
            pass


# ---------------------------------------------------------------------------------------
# render configs
# ---------------------------------------------------------------------------------------

RENDER = {
    "lens": str(CORPUS / "good" / "singlet.yaml"),
    "wavelength_nm": 587.5618,
    "focus": {"object_distance_mm": 2000.0, "defocus_mm": 0.0, "method": "paraxial"},
    "light": {"field_deg": 0.0, "distance_mm": math.inf, "azimuth_deg": 90.0},
    "aperture": {"shape": "polygon", "blades": 6},
    "sensor": {"pixels": 16},
    "rays": 8,
    "solver": {"method": "false_position", "iterations": 2},
    "png": {"percentile": 99.9},
    "frft": {"alpha": 0.5, "pad": 2},
    "grinder": {"surfaces": [1], "resolution": None, "params": {"rings": 80}},
}
RENDER_PATHS = [
    *[(k,) for k in RENDER], ("name",), ("unknown",), ("entrance_window_mm",),
    *[("focus", k) for k in ("object_distance_mm", "defocus_mm", "method", "x")],
    *[("light", k) for k in ("field_deg", "distance_mm", "azimuth_deg", "position_mm")],
    *[("aperture", k) for k in ("shape", "blades", "rotation_deg", "blade_curvature",
                                "radius_mm", "softness_mm", "file")],
    *[("sensor", k) for k in ("pixels", "size_mm", "pitch_mm", "centre_mm")],
    *[("solver", k) for k in ("method", "iterations")],
    *[("png", k) for k in ("exposure", "percentile")],
    *[("frft", k) for k in ("alpha", "pad")],
    *[("grinder", k) for k in ("surfaces", "resolution", "seed", "params")],
    *[("grinder", "params", k) for k in (
        "rings", "ring_amplitude", "noise_level", "noise_cells", "dust_density", "dust_opacity",
        "dust_max", "filaments", "jitter_harmonics", "dust_image", "bogus")],
]  # fmt: skip


@FUZZ
@given(mutated(RENDER, RENDER_PATHS))
def test_load_render_config_mutated(scratch, data):
    """A mutated config reads or is an InputError; one that reads is written back by
    `write_render_config(config_mapping(cfg))` and reads back to the same config."""
    path = scratch / "render.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True), encoding="utf-8")
    cfg = only_input_errors(load_render_config, path)
    if isinstance(cfg, RenderConfig):
        again = write_render_config(config_mapping(cfg), scratch / "again.yaml")
        assert dataclasses.replace(load_render_config(again), path=cfg.path) == cfg
