"""Zemax .zmx import: encodings, units, EVENASPH PARM convention, glass fallbacks, rejected
features with line numbers, `jaxbokeh convert`, and traces equal to the YAML lens."""

import math

import jax.numpy as jnp
import numpy as np
import pytest
import yaml

import jaxbokeh as jb
from jaxbokeh.cli import main

SINGLET = """VERS 190513 80 123457 L123457
MODE SEQ
NAME test singlet
UNIT {unit} X W X CM MR CPMM
SURF 0
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  DISZ INFINITY
SURF 1
  STOP
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  DISZ {t0}
  DIAM {sd0} 1 0 0 1 ""
SURF 2
  COMM front asphere
  TYPE EVENASPH
  CURV {c1} 0 0 0 0 ""
  PARM 1 0
  PARM 2 {a4}
  PARM 3 {a6}
  CONI -0.8
  DISZ {t1}
  GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0
  DIAM {sd1} 1 0 0 1 ""
SURF 3
  TYPE STANDARD
  CURV {c2} 0 0 0 0 ""
  DISZ {t2}
  DIAM {sd1} 1 0 0 1 ""
SURF 4
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  DISZ 0
"""


def _singlet(unit="MM", s=1.0):
    """The same lens written in `unit` (s mm per unit)."""
    return SINGLET.format(
        unit=unit, t0=2 / s, sd0=5 / s, c1=0.02 * s, a4=-1.5e-6 * s**3, a6=2e-9 * s**5,
        t1=5 / s, sd1=10 / s, c2=-0.02 * s, t2=47.5 / s,
    )  # fmt: skip


def _write(tmp_path, text, name="lens.zmx", encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.replace("\n", "\r\n").encode(encoding))
    return p


def test_evenasph_parm_convention_and_glass_fallback(tmp_path):
    p = jb.load_prescription(_write(tmp_path, _singlet()))
    assert [s.stop for s in p.surfaces] == [True, False, False]  # object and image dropped
    s = p.surfaces[1]
    assert s.radius == pytest.approx(50.0) and s.conic == -0.8
    assert s.aspheric == pytest.approx({4: -1.5e-6, 6: 2e-9})  # PARM 2 -> r^4, PARM 3 -> r^6
    # the GLAS fallback (1.5168, 64.167) gives way to the SCHOTT catalog's N-BK7
    assert (s.glass, s.catalog_glass, s.fallback_nd_vd) == ("N-BK7", "SCHOTT:N-BK7", True)
    assert s.nd == pytest.approx(1.5168, abs=1e-6) and s.vd == 64.17
    assert p.surfaces[2].thickness == 47.5  # the image distance


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be", "utf-8-sig"])
def test_utf16_with_bom_reads_like_ascii(tmp_path, encoding):
    text = _singlet()
    if encoding == "utf-16-be":
        raw = b"\xfe\xff" + text.encode("utf-16-be")
        (tmp_path / "be.zmx").write_bytes(raw)
        path = tmp_path / "be.zmx"
    else:
        path = _write(tmp_path, text, encoding=encoding)
    assert (
        jb.load_prescription(path).surfaces
        == jb.load_prescription(_write(tmp_path, text, "a.zmx")).surfaces
    )


@pytest.mark.parametrize("unit, s", [("CM", 10.0), ("IN", 25.4), ("M", 1000.0)])
def test_units_scale_every_length_and_coefficient(tmp_path, unit, s):
    mm = jb.load_prescription(_write(tmp_path, _singlet(), "mm.zmx"))
    other = jb.load_prescription(_write(tmp_path, _singlet(unit, s), f"{unit}.zmx"))
    for a, b in zip(mm.surfaces, other.surfaces, strict=True):
        assert b.thickness == pytest.approx(a.thickness, rel=1e-12)
        assert b.semi_diameter == pytest.approx(a.semi_diameter, rel=1e-12)
        assert (b.radius is None) == (a.radius is None)
        if a.radius is not None:
            assert b.radius == pytest.approx(a.radius, rel=1e-12)
        assert b.aspheric == pytest.approx(a.aspheric, rel=1e-12)


def test_zmx_traces_like_the_equivalent_yaml(tmp_path, lens_dir):
    zmx = _write(tmp_path, _singlet())
    assert main(["convert", str(zmx), str(tmp_path / "lens.yaml")]) == 0
    data = yaml.safe_load((tmp_path / "lens.yaml").read_text())
    assert data["surfaces"][1]["material"] == {
        "nd": pytest.approx(1.5168, abs=1e-6),
        "vd": 64.17,
        "glass": "N-BK7",
        "fallback": True,
    }
    a = jb.load_lens(zmx, jnp.float64)
    b = jb.load_lens(tmp_path / "lens.yaml", jnp.float64)
    rays = jb.collimated_grid(a, 9, 2.0, dtype=jnp.float64)
    ra, rb = jb.trace(a, rays), jb.trace(b, rays)
    assert np.asarray(ra.valid).sum() > 20
    np.testing.assert_array_equal(np.asarray(ra.positions), np.asarray(rb.positions))
    # thick-lens check of the imported numbers: EFL from the lensmaker formula
    assert bool(a.catalog[1])  # N-BK7 from the SCHOTT catalog, its own n at the d-line
    n, r1, r2, t = float(a.indices(587.5618)[1]), 50.0, -50.0, 5.0
    assert n == pytest.approx(1.5168, abs=1e-6)
    power = (n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2))
    assert float(jb.paraxial(a).efl) == pytest.approx(1 / power, rel=1e-12)


def test_cli_info_accepts_zmx(tmp_path, capsys):
    zmx = _write(tmp_path, _singlet(), encoding="utf-16")
    assert main(["info", str(zmx), "--json"]) == 0
    assert '"efl"' in capsys.readouterr().out


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            ("TYPE EVENASPH", "TYPE TOROIDAL"),
            "line 17 (surface 2): surface type 'TOROIDAL' is not supported",
        ),
        (
            ("TYPE EVENASPH", "TYPE COORDBRK"),
            "line 17 (surface 2): surface type 'COORDBRK' is not supported",
        ),
        (
            ("  CONI -0.8", "  CONI -0.8\n  SCBD 1 0 0 0 0 5 0 0"),
            "line 23 (surface 2): surface tilt/decenter",
        ),
        (
            ("GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0", "GLAS MIRROR 0 0"),
            "line 24 (surface 2): mirrors are not supported",
        ),
        (("UNIT MM", "UNIT FT"), "line 4: UNIT 'FT' is not supported"),
        (("CURV 0.02 ", "CURV abc "), "line 18 (surface 2): CURV expects a number, got 'abc'"),
    ],
)
def test_unsupported_features_are_rejected_with_line_and_surface(tmp_path, edit, message):
    text = _singlet().replace(*edit, 1)
    path = _write(tmp_path, text)
    with pytest.raises(jb.io.ZemaxError) as e:
        jb.load_prescription(path)
    assert f"{path}: {message}" in str(e.value)


def test_glass_without_fallback_index_comes_from_the_catalog(tmp_path):
    text = _singlet().replace("GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0", "GLAS S-LAH66")
    s = jb.load_prescription(_write(tmp_path, text)).surfaces[1]
    assert s.catalog_glass == "OHARA:S-LAH66" and s.nd == pytest.approx(1.772499, abs=2e-6)
    # an unknown name with no fallback nd/vd is one error naming the glass and its neighbours
    text = text.replace("GLAS S-LAH66", "GLAS S-LAH660")
    with pytest.raises(jb.PrescriptionError, match=r"surfaces\[1\]\.material\.glass: unknown "
                       r"glass 'S-LAH660' .*closest: OHARA:S-LAH66"):  # fmt: skip
        jb.load_prescription(_write(tmp_path, text))


def test_gcat_orders_the_catalogs_a_name_is_looked_up_in(tmp_path):
    # SF11 is in both SCHOTT and HIKARI; with no fallback nd/vd the GCAT order decides
    text = _singlet().replace("GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0", "GLAS SF11")
    for gcat, want in (("GCAT HIKARI SCHOTT", "HIKARI:SF11"), ("GCAT SCHOTT MISC", "SCHOTT:SF11")):
        p = jb.load_prescription(_write(tmp_path, f"{gcat}\n{text}"))
        assert p.glass_catalogs == tuple(
            gcat.split()[1:2] + (["SCHOTT"] if "HIKARI" in gcat else [])
        )
        assert p.surfaces[1].catalog_glass == want


# An OpticStudio-style export (written for this test): header keywords, `MIRR 2 0` and the
# other per-surface display lines real files carry, trailing fields on CURV/DIAM, and a
# GLAS line whose fallback numbers are junk (some exporters write `1.5 40`).
REAL_EXPORT = """VERS 190513 80 123457 L123457
MODE SEQ
NAME doublet test
PFIL 0 0 0
UNIT MM X W X CM MR CPMM
ENPD 2.0E+1
ENVD 2.0E+1 1 0
GFAC 0 0
GCAT SCHOTT OHARA
RAIM 0 0 1 1 0 0 0 0 0 1
FTYP 0 0 3 3 0 0 0
ROPD 2
PICB 1
XFLN 0 0 0 0 0 0 0 0 0 0 0 0
YFLN 0 5 10 0 0 0 0 0 0 0 0 0
WAVM 1 4.861327E-1 1
WAVM 2 5.875618E-1 1
WAVM 3 6.562725E-1 1
PWAV 2
GLRS 1 0
SURF 0
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  HIDE 0 0 0 0 0 0 0 0 0 0
  MIRR 2 0
  SLAB 1
  DISZ INFINITY
  DIAM 0 0 0 0 1 ""
  POPS 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0
SURF 1
  STOP
  TYPE STANDARD
  FIMP
  CURV 1.6129032258064516E-2 0 0 0 0 ""
  HIDE 0 0 0 0 0 0 0 0 0 0
  MIRR 2 0
  SLAB 2
  DISZ 6.0
  GLAS N-BK7 0 0 1.5 40 0 0 0 0 0 0
  DIAM 1.0E+1 1 0 0 1 ""
  MEMA 1.1E+1 1 0 0 1 ""
  POPS 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0
  FLAP 0 1.0E+1 0
SURF 2
  TYPE STANDARD
  CURV -2.2727272727272728E-2 0 0 0 0 ""
  HIDE 0 0 0 0 0 0 0 0 0 0
  MIRR 2 0
  SLAB 3
  DISZ 2.5
  GLAS F2 0 0 1.62004 3.632E+1 0 0 0 0 0 0
  DIAM 1.0E+1 1 0 0 1 ""
  POPS 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0
SURF 3
  TYPE STANDARD
  CURV -5.2631578947368420E-3 0 0 0 0 ""
  HIDE 0 0 0 0 0 0 0 0 0 0
  MIRR 2 0
  SLAB 4
  DISZ 9.0E+1
  DIAM 1.0E+1 1 0 0 1 ""
  POPS 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0
SURF 4
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  HIDE 0 0 0 0 0 0 0 0 0 0
  MIRR 2 0
  DISZ 0
  DIAM 5.0 0 0 0 1 ""
"""


def test_an_opticstudio_style_export_loads(tmp_path):
    path = _write(tmp_path, REAL_EXPORT, encoding="utf-16")
    p = jb.load_prescription(path)
    assert len(p.surfaces) == 3 and p.glass_catalogs == ("SCHOTT", "OHARA")
    s1, s2 = p.surfaces[0], p.surfaces[1]
    assert s1.radius == pytest.approx(62.0) and s1.stop and s1.semi_diameter == 10.0
    # the name wins over junk fallback numbers, as in Zemax
    assert s1.catalog_glass == "SCHOTT:N-BK7" and s1.nd == pytest.approx(1.5168, abs=1e-6)
    assert s2.catalog_glass == "SCHOTT:F2" and p.surfaces[2].thickness == 90.0
    lens = jb.load_lens(path, jnp.float64)
    n1, n2 = (float(v) for v in lens.indices(587.5618)[:2])
    # two thick elements in contact: EFL from the y-nu trace written out here
    c = [1 / 62.0, -1 / 44.0, -1 / 190.0]
    y, nu = 1.0, 0.0
    for ci, (nb, na), t in zip(c, [(1, n1), (n1, n2), (n2, 1)], [6.0, 2.5, 0.0], strict=True):
        nu = nu - y * (na - nb) * ci
        y = y + t * nu / na
    assert float(jb.paraxial(lens).efl) == pytest.approx(-1 / nu, rel=1e-12)


def test_model_glass_is_its_nd_and_vd(tmp_path):
    text = _singlet().replace(
        "GLAS N-BK7 0 0 1.5168 6.4167E+1 0 0 0 0 0 0", "GLAS ___BLANK 1 0 1.6 4.0E+1 0 0 0 0 0 0"
    )
    p = jb.load_prescription(_write(tmp_path, text))
    s = p.surfaces[1]
    assert (s.nd, s.vd, s.glass, s.catalog_glass) == (1.6, 40.0, None, None) and p.notes == ()


# ----------------------------------------------------------------------------------------
# malformed files: one ZemaxError naming file, line, surface and the (shortened) value


def _set_line(text: str, n: int, new: str | None) -> str:
    """`text` with line `n` (1-based) replaced by `new` (None: removed)."""
    lines = text.split("\n")
    assert lines[n - 1].strip(), "the singlet's line numbers moved"
    lines[n - 1 : n] = [] if new is None else [new]
    return "\n".join(lines)


@pytest.mark.parametrize(
    "line, new, message",
    [
        (18, "  CURV", "line 18 (surface 2): CURV needs 1 value(s), got '  CURV'"),
        (23, "  DISZ ", "line 23 (surface 2): DISZ needs 1 value(s), got '  DISZ '"),
        (20, "  PARM 2", "line 20 (surface 2): PARM needs 2 value(s), got '  PARM 2'"),
        (15, "SURF", "line 15 (surface 1): SURF needs a value, got 'SURF'"),
        (24, "  GLAS", "line 24 (surface 2): GLAS needs 1 value(s), got '  GLAS'"),
        (25, "  DIAM", "line 25 (surface 2): DIAM needs 1 value(s), got '  DIAM'"),
        (22, "  CONI", "line 22 (surface 2): CONI needs 1 value(s), got '  CONI'"),
        (4, "UNIT", "line 4: UNIT needs a value, got 'UNIT'"),
        (17, "  TYPE", "line 17 (surface 2): TYPE needs 1 value(s), got '  TYPE'"),
        (20, "  PARM 2 nan", "line 20 (surface 2): PARM 2 expects a number, got 'nan'"),
        (20, "  PARM 2 inf", "line 20 (surface 2): PARM 2 expects a number, got 'inf'"),
        (18, "  CURV 1e400", "line 18 (surface 2): CURV expects a finite number, got '1e400'"),
        (
            20,
            "  PARM 2.7 1e-6",
            "line 20 (surface 2): PARM expects an integer parameter number, got '2.7'",
        ),  # fmt: skip
        (22, "  CO\x00NI -0.8", "line 22 (surface 2): control character '\\x00' at column 5"),
        (22, "  CONI -0.8\x00", "line 22 (surface 2): control character '\\x00' at column 12"),
        (26, "SURF 2", "line 26: SURF 2: surface 2 is given twice (first at line 15)"),
        (26, "SURF 4", "line 26: SURF 4: expected SURF 3: surfaces are numbered 0, 1, 2"),
        (
            19,
            "  CURV 0.03",
            "line 19 (surface 2): CURV is given twice in surface 2 (lines 18 and 19)",
        ),  # fmt: skip
        (21, "  PARM 2 1e-7", "line 21 (surface 2): PARM 2 is given twice"),
        (
            24,
            "  GLAS N-BK7 0 0 1.5",
            "line 24 (surface 2): GLAS expects a name and then at least 4 numbers",
        ),  # fmt: skip
        (25, "  DIAM 0", "line 25 (surface 2): DIAM (the semi-diameter) must be > 0, got 0.0"),
        (
            25,
            None,
            "line 15 (surface 2): no DIAM line: every surface between object and image "
            "needs its semi-diameter",
        ),  # fmt: skip
        (13, None, "line 9 (surface 1): no DISZ line"),
        (21, "  PARM 16 1e-30", "line 21 (surface 2): PARM 16 (r^32) is beyond PARM 15"),
        (8, "  DISZ 10\n  GLAS N-BK7", "line 9 (surface 0): an object in a medium"),
        (
            34,
            "  DISZ 0\n  GLAS N-BK7",
            "line 35 (surface 4): the last surface, the image, has "
            "GLAS 'N-BK7'; an image surface has no glass (the file may be cut short after "
            "surface 4)",
        ),  # fmt: skip
        (34, "  DISZ 3", "line 34 (surface 4): the last surface, the image, has DISZ 3.0"),
        (33, "  CURV 0.01", "line 33 (surface 4): the last surface, the image, is curved"),
        (
            24,
            "  GLAS " + "X" * 5000,
            "line 24 (surface 2): surfaces[1].material.glass: glass "
            "name of 5000 characters is longer than 64",
        ),  # fmt: skip
        (29, "  DISZ 1e300", "line 29 (surface 3): surfaces[2].thickness: expected |value|"),
    ],
)
def test_malformed_lines_are_one_error_naming_line_surface_and_value(tmp_path, line, new, message):
    path = _write(tmp_path, _set_line(_singlet(), line, new))
    with pytest.raises(jb.io.ZemaxError) as e:
        jb.load_prescription(path)
    assert e.value.source == str(path) and len(e.value.problems) == 1
    assert f"{path}: {message}" in str(e.value)
    assert len(str(e.value)) < 600  # values are shown shortened
    assert main(["info", str(path)]) == 1  # the CLI prints it, no traceback


def test_file_level_problems(tmp_path):
    raw = b"\xff\xfe" + _singlet().encode("utf-16-le")
    (tmp_path / "odd.zmx").write_bytes(raw + b"\x00")
    with pytest.raises(jb.io.ZemaxError, match=r"odd.zmx: UTF-16 file with an odd number of "
                       rf"bytes \({len(raw) + 1}\): cut short or damaged"):  # fmt: skip
        jb.load_prescription(tmp_path / "odd.zmx")
    (tmp_path / "sur.zmx").write_bytes(raw[:40] + b"\x00\xd8A\x00" + raw[40:])  # lone surrogate
    with pytest.raises(jb.io.ZemaxError, match=r"sur.zmx: not valid UTF-16 at byte 40"):
        jb.load_prescription(tmp_path / "sur.zmx")
    (tmp_path / "dir.zmx").mkdir()
    with pytest.raises(jb.io.ZemaxError, match=r"dir.zmx: not a regular file"):
        jb.load_prescription(tmp_path / "dir.zmx")
    with pytest.raises(jb.io.ZemaxError, match=r"nope.zmx: cannot read file: No such file"):
        jb.load_prescription(tmp_path / "nope.zmx")
    big, limit = tmp_path / "big.zmx", 16 * 2**20  # MAX_BYTES: 16 MiB (README)
    with open(big, "wb") as f:
        f.truncate(limit + 1)  # sparse: refused by its size, never read
    with pytest.raises(jb.io.ZemaxError, match=rf"big.zmx: file of {limit + 1} bytes "
                       rf"is larger than the {limit} bytes \(MAX_BYTES\)"):  # fmt: skip
        jb.load_prescription(big)


def test_the_number_of_surfaces_is_capped():
    cap = 1000  # MAX_SURFACES (README)
    blocks = "".join(f"SURF {i}\n  DISZ 1\n  DIAM 1\n" for i in range(cap + 1))
    with pytest.raises(jb.io.ZemaxError, match=rf"x.zmx: line {3 * cap + 1}: more than "
                       rf"{cap} surfaces \(MAX_SURFACES"):  # fmt: skip
        jb.io.parse_zmx(blocks, "x.zmx")


@pytest.mark.parametrize("which", ["singlet", "export"])
def test_a_file_cut_at_any_byte_is_the_whole_lens_or_an_error(which):
    """A truncated export never loads as another lens (the issue: a cut file loaded as a
    one-surface lens with EFL -inf): the only cuts that load end inside the image block, and
    they are the complete lens; every other cut is a ZemaxError."""
    from jaxbokeh.io import decode_zmx

    text, enc = (_singlet(), "utf-8") if which == "singlet" else (REAL_EXPORT, "utf-16")
    raw = text.replace("\n", "\r\n").encode(enc)
    full = jb.parse_prescription(jb.io.parse_zmx(decode_zmx(raw)))
    image_block = raw.rindex("SURF 4".encode("utf-16-le" if enc == "utf-16" else enc))
    loaded = []
    for cut in range(len(raw)):
        try:
            mapping = jb.io.parse_zmx(decode_zmx(raw[:cut], "cut.zmx"), "cut.zmx")
        except jb.io.ZemaxError as e:
            where = e.problems[0].split(":")[0]
            assert e.source == "cut.zmx" and ("line" in where or "UTF-16" in where), cut
            continue
        assert jb.parse_prescription(mapping).surfaces == full.surfaces, cut
        loaded.append(cut)
    assert loaded and min(loaded) > image_block and loaded[-1] >= len(raw) - 2


# ----------------------------------------------------------------------------------------
# OpticStudio's glass rule: GLAS nd/vd beside a catalog name are placeholders, never data

# An OpticStudio-style export (written for this test) of an air-spaced doublet: the front
# element is the OHARA moulding glass L-TIM28, written `L-TIM28_MOLD`, while GCAT lists
# SCHOTT, HIKARI, RPO (not shipped) and HOYA; every GLAS line carries the 1.5 / 40
# placeholders OpticStudio writes for a catalog glass.
MOLD_EXPORT = """VERS 190513 80 123457 L123457
MODE SEQ
NAME mould test
UNIT MM X W X CM MR CPMM
ENPD 8.0
GCAT SCHOTT HIKARI RPO HOYA
SURF 0
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  MIRR 2 0
  DISZ INFINITY
SURF 1
  STOP
  TYPE STANDARD
  CURV 5.0E-2 0 0 0 0 ""
  MIRR 2 0
  DISZ 4.0
  GLAS L-TIM28_MOLD 0 0 1.5 4.0E+1 0 0 0 0 0 0
  DIAM 6.0 1 0 0 1 ""
SURF 2
  TYPE STANDARD
  CURV -1.6666666666666666E-2 0 0 0 0 ""
  MIRR 2 0
  DISZ 1.0
  DIAM 6.0 1 0 0 1 ""
SURF 3
  TYPE STANDARD
  CURV 3.3333333333333333E-2 0 0 0 0 ""
  MIRR 2 0
  DISZ 3.0
  GLAS N-BK7 0 0 1.5 4.0E+1 0 0 0 0 0 0
  DIAM 6.0 1 0 0 1 ""
SURF 4
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  MIRR 2 0
  DISZ 2.0E+1
  DIAM 6.0 1 0 0 1 ""
SURF 5
  TYPE STANDARD
  CURV 0.0 0 0 0 0 ""
  DISZ 0
  DIAM 4.0 0 0 0 1 ""
BLNK
TOL TOFF   0   0              0              0   0 0 0
MNUM 1 1
"""


def _catalog_formula(vendor: str, name: str):
    """n(lambda_nm) straight from the refractiveindex.info file (formula 2, Sellmeier):
    n^2 = 1 + C0 + sum B_i l^2 / (l^2 - C_i), l in um; independent of jaxbokeh.glass."""
    import importlib.resources

    root = importlib.resources.files("refractiveindex") / "database" / "data" / "specs"
    entry = yaml.safe_load((root / vendor / "optical" / f"{name}.yml").read_text())["DATA"][0]
    assert entry["type"] == "formula 2"
    c = [float(x) for x in entry["coefficients"].split()]

    def n(lam_nm):
        l2 = (lam_nm / 1e3) ** 2
        return math.sqrt(
            1 + c[0] + sum(b * l2 / (l2 - cc) for b, cc in zip(c[1::2], c[2::2], strict=True))
        )

    return n


def _efl(curvatures, thicknesses, indices):
    """Hand y-nu trace of a collimated ray: EFL = -y0 / nu_final."""
    y, nu, n = 1.0, 0.0, 1.0
    for c, t, n2 in zip(curvatures, thicknesses, indices, strict=True):
        nu = nu - y * (n2 - n) * c
        y, n = y + t * nu / n2, n2
    return -1.0 / nu


def test_a_moulding_glass_from_an_unlisted_catalog_is_found_with_a_note(tmp_path):
    path = _write(tmp_path, MOLD_EXPORT, "mould.zmx", encoding="utf-16")
    p = jb.load_prescription(path)
    assert p.glass_catalogs == ("SCHOTT", "HIKARI", "HOYA")  # RPO is not shipped
    s = p.surfaces
    assert [x.catalog_glass for x in s] == ["OHARA:L-TIM28", None, "SCHOTT:N-BK7", None]
    assert p.notes == (
        "line 18 (surface 1): surfaces[0].material.glass: 'L-TIM28_MOLD' not in SCHOTT, "
        "HIKARI, HOYA; found as OHARA:L-TIM28 (name without its '_' qualifier)",
    )
    # the dispersion is OHARA's formula, not the placeholders 1.5 / 40
    lens = jb.load_lens(path, jnp.float64)
    tim28, bk7 = _catalog_formula("ohara", "L-TIM28"), _catalog_formula("schott", "N-BK7")
    for w in (435.8343, 486.1327, 587.5618, 656.2725, 700.0):
        n = np.asarray(lens.indices(w))
        assert n[0] == pytest.approx(tim28(w), abs=1e-12)
        assert n[2] == pytest.approx(bk7(w), abs=1e-12)
    assert tim28(587.5618) == pytest.approx(1.689479, abs=1e-5)  # OHARA's stated n_d
    assert s[0].nd == pytest.approx(tim28(587.5618), abs=1e-12) and s[0].vd == 31.023399
    # EFL against a hand paraxial trace with the catalog indices
    c, t = [1 / 20, -1 / 60, 1 / 30, 0.0], [4.0, 1.0, 3.0, 20.0]
    want = _efl(c, t, [tim28(587.5618), 1.0, bk7(587.5618), 1.0])
    assert float(jb.paraxial(lens).efl) == pytest.approx(want, rel=1e-12)
    # ... which the placeholders would have missed by several percent
    assert abs(_efl(c, t, [1.5, 1.0, 1.5, 1.0]) / want - 1) > 0.05


def test_a_glass_found_nowhere_is_an_error_unless_nd_vd_is_asked_for(tmp_path):
    text = MOLD_EXPORT.replace("L-TIM28_MOLD", "XQ-NOPE_MOLD")
    path = _write(tmp_path, text, "nope.zmx")
    with pytest.raises(jb.io.ZemaxError) as e:
        jb.load_prescription(path)
    (problem,) = e.value.problems
    assert problem.startswith(
        "line 18 (surface 1): surfaces[0].material.glass: unknown glass 'XQ-NOPE_MOLD' in "
        "catalogs SCHOTT, HIKARI, HOYA, nor in the other shipped catalogs (OHARA, CDGM, SUMITA)"
    )
    assert "the nd 1.5 / vd 40.0 beside it are a placeholder" in problem
    assert str(e.value).startswith(f"1 problem(s) in lens prescription {path}:\n{path}: line 18")
    # glass_source: nd_vd takes the stated numbers, for a made-up and for a real name alike
    for t in (text, MOLD_EXPORT):
        m = jb.io.parse_zmx(t, "x.zmx") | {"glass_source": "nd_vd"}
        s = jb.parse_prescription(m).surfaces[0]
        assert (s.nd, s.vd, s.catalog_glass) == (1.5, 40.0, None)
