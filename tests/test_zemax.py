"""Zemax .zmx import: encodings, units, EVENASPH PARM convention, glass fallbacks, rejected
features with line numbers, `jaxbokeh convert`, and traces equal to the YAML lens."""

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
            "line 17 (surface 2): surface type TOROIDAL is not supported",
        ),
        (
            ("TYPE EVENASPH", "TYPE COORDBRK"),
            "line 17 (surface 2): surface type COORDBRK is not supported",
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
        (("CURV 0.02 ", "CURV abc "), "line 18 (surface 2): expected a number, got 'abc'"),
    ],
)
def test_unsupported_features_are_rejected_with_line_and_surface(tmp_path, edit, message):
    text = _singlet().replace(*edit, 1)
    path = _write(tmp_path, text)
    with pytest.raises(jb.PrescriptionError) as e:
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
