"""Glass: catalog indices against the vendors' data, name matching, the n_d/V_d model, and
dispersion carried through paraxial optics and real rays."""

import math
import pathlib
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import yaml

import jaxbokeh as jb
from jaxbokeh.cli import main
from jaxbokeh.glass import C_LINE_NM, D_LINE_NM, F_LINE_NM, coefficient_index, ndvd_index
from jaxbokeh.io import VENDORS, GlassError, catalog_glasses, find_glass

DATA = pathlib.Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def catalog():
    """Every glass of the six vendors that states n_d and V_d, with stacked coefficients."""
    glasses = catalog_glasses()
    glasses = [g for g in glasses if g.nd is not None and g.vd is not None]
    return glasses, np.array([g.coefficients for g in glasses])


def test_n_bk7_at_the_d_f_and_c_lines():
    g, how = find_glass("N-BK7")
    assert (g.vendor, g.name) == ("SCHOTT", "N-BK7") and "exact" in how
    for w, n in ((587.56, 1.51680), (486.13, 1.52238), (656.27, 1.51432)):
        assert float(g.index(jnp.float64(w))) == pytest.approx(n, abs=1e-5)


def test_schott_glasses_match_independent_sellmeier_data():
    # 34 SCHOTT glasses transcribed separately (tests/data, from ../shared/glass)
    data = yaml.safe_load((DATA / "schott_sellmeier_common.yaml").read_text())["glasses"]
    assert len(data) == 34
    for name, e in data.items():
        g, _ = find_glass(f"SCHOTT:{name}")
        lo, hi = e["wavelength_range_um"]
        lam = np.linspace(max(lo, 0.36), min(hi, 1.0), 25)
        b = np.array([e["B1"], e["B2"], e["B3"]])
        c = np.array([e["C1"], e["C2"], e["C3"]])
        l2 = lam[:, None] ** 2
        want = np.sqrt(1 + np.sum(b * l2 / (l2 - c), axis=1))
        got = np.asarray(g.index(jnp.asarray(lam * 1e3)))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13, err_msg=name)
        assert float(g.index(jnp.float64(D_LINE_NM))) == pytest.approx(e["nd"], abs=1e-5)


def test_every_catalog_glass_reproduces_its_stated_nd(catalog):
    glasses, coeffs = catalog
    vendors = np.array([g.vendor for g in glasses])
    assert set(vendors) == set(VENDORS) and len(glasses) > 1500
    err = np.abs(
        np.asarray(coefficient_index(coeffs, jnp.float64(D_LINE_NM))) - [g.nd for g in glasses]
    )
    for v in VENDORS:
        e = err[vendors == v]
        if v == "SUMITA":  # 17 of its 176 formulas disagree with its own stated n_d by 1e-5..4e-5
            assert np.mean(e <= 1e-5) > 0.85 and e.max() < 5e-5, v
        else:
            assert e.max() <= 1e-5, (v, e.max())
    # the catalogs' Abbe numbers follow from their formulas (stated values are rounded)
    nf, nc = (np.asarray(coefficient_index(coeffs, jnp.float64(w))) for w in (F_LINE_NM, C_LINE_NM))
    nd = np.asarray(coefficient_index(coeffs, jnp.float64(D_LINE_NM)))
    vd = (nd - 1) / (nf - nc)
    assert np.median(np.abs(vd - [g.vd for g in glasses])) < 5e-3


def test_ndvd_model_error_against_the_catalogs(catalog):
    """The documented accuracy of the n_d/V_d model (README "Glass")."""
    glasses, coeffs = catalog
    w = np.arange(400.0, 701.0, 10.0)
    truth = np.asarray(coefficient_index(coeffs[:, None, :], jnp.asarray(w)))
    nd = np.array([g.nd for g in glasses])[:, None]
    vd = np.array([g.vd for g in glasses])[:, None]
    model = np.asarray(ndvd_index(jnp.asarray(nd), jnp.asarray(vd), jnp.asarray(w)))
    rng = np.array([g.wavelength_range_nm for g in glasses])
    inside = (w >= rng[:, :1]) & (w <= rng[:, 1:])
    worst = np.where(inside, np.abs(model - truth), 0).max(axis=1)
    assert np.median(worst) < 3e-4 and np.percentile(worst, 90) < 1.2e-3 and worst.max() < 1.5e-2
    # better than the two-term Cauchy fit of the same two numbers
    x, xd, xf, xc = ((1e3 / v) ** 2 for v in (w, D_LINE_NM, F_LINE_NM, C_LINE_NM))
    cauchy = nd + (nd - 1) / vd / (xf - xc) * (x - xd)
    worst_cauchy = np.where(inside, np.abs(cauchy - truth), 0).max(axis=1)
    assert np.median(worst_cauchy) > 2.5 * np.median(worst)


def test_index_is_differentiable_in_wavelength():
    g, _ = find_glass("S-LAH66")
    f = lambda w: coefficient_index(jnp.asarray(g.coefficients), w)  # noqa: E731
    for w in (420.0, 550.0, 680.0):
        h = 1e-3
        fd = (f(jnp.float64(w + h)) - f(jnp.float64(w - h))) / (2 * h)
        ad = jax.grad(f)(jnp.float64(w))
        assert float(ad) < 0 and float(ad) == pytest.approx(float(fd), rel=1e-7)
    dm = jax.grad(ndvd_index, 2)(jnp.float64(1.7725), jnp.float64(49.5), jnp.float64(550.0))
    assert float(dm) < 0 and math.isfinite(float(dm))


@pytest.mark.parametrize(
    "query, want, rule",
    [
        ("N-BK7", "SCHOTT:N-BK7", "exact name"),
        ("n bk 7", "SCHOTT:N-BK7", "exact name"),
        ("S-LAH66", "OHARA:S-LAH66", "exact name"),
        ("LAH66", "OHARA:LAH66", "exact name"),  # OHARA's older glass of that name
        ("TAC8", "HOYA:TAC8", "exact name"),
        ("L-TIM28_MOLD", "OHARA:L-TIM28", "name without its '_' qualifier"),
        ("S-NSL33", "OHARA:NSL33", "name without vendor prefixes"),
        ("OHARA:lah66", "OHARA:LAH66", "exact name"),
        ("hoya:TAF1", "HOYA:TAF1", "exact name"),
    ],
)
def test_name_matching_rule(query, want, rule):
    g, how = find_glass(query)
    assert f"{g.vendor}:{g.name}" == want and f"({rule})" in how


def test_ties_are_broken_by_stated_nd_vd_or_catalog_order():
    assert find_glass("SF11")[0].vendor == "SCHOTT"  # in SCHOTT and HIKARI: catalog order
    assert find_glass("SF11", catalogs=("HIKARI", "SCHOTT"))[0].vendor == "HIKARI"
    g, how = find_glass("BK7", nd=1.5168, vd=64.17)  # N-, P-, E-, J-, K-BK7: closest wins
    assert (g.vendor, g.name) == ("SCHOTT", "N-BK7") and "closest nd/vd" in how
    with pytest.raises(GlassError, match=r"'BK7' is ambiguous \(SCHOTT:N-BK7, SCHOTT:P-BK7\)"):
        find_glass("BK7")


def test_unknown_names_list_the_closest_catalog_names():
    with pytest.raises(GlassError) as e:
        find_glass("S-LAH99")  # newer than the 2017 catalogs
    msg = str(e.value)
    assert msg.startswith("unknown glass 'S-LAH99' in catalogs SCHOTT, OHARA")
    assert "closest: OHARA:S-LAH97" in msg
    with pytest.raises(GlassError, match=r"unknown catalog 'ACME'"):
        find_glass("ACME:X1")
    with pytest.raises(GlassError, match=r"unknown glass catalog\(s\) \['NOPE'\]"):
        find_glass("N-BK7", catalogs=("NOPE",))


# ----------------------------------------------------------------------------------------
# glass in lens files


def _singlet(material, **top):
    s = [
        {"radius": 50.0, "thickness": 5.0, "semi_diameter": 10.0, "material": material,
         "stop": True},
        {"radius": -50.0, "thickness": 47.0, "semi_diameter": 10.0, "material": None},
    ]  # fmt: skip
    return {"name": "singlet", "surfaces": s, **top}


def _thick_lens_efl(n, r1=50.0, r2=-50.0, t=5.0):
    return 1 / ((n - 1) * (1 / r1 - 1 / r2 + (n - 1) * t / (n * r1 * r2)))


def test_catalog_dispersion_reaches_paraxial_data_and_real_rays():
    p = jb.parse_prescription(_singlet({"glass": "N-BK7", "nd": 1.5168, "vd": 64.17}))
    lens = jb.lens_from_prescription(p, jnp.float64)
    g, _ = find_glass("N-BK7")
    for w in (450.0, D_LINE_NM, 650.0):
        n = float(g.index(jnp.float64(w)))
        assert float(jb.paraxial(lens, w).efl) == pytest.approx(_thick_lens_efl(n), rel=1e-12)
        # a near-axis ray crosses the axis at the paraxial focus of its own wavelength
        px = jb.paraxial(lens, w)
        o = jnp.asarray([[0.0, 1e-3, -1.0]])
        d = jnp.asarray([[0.0, 0.0, 1.0]])
        res = jb.trace(lens, jb.Rays(o, d, w, dtype=jnp.float64))
        y, dy, dz = (
            float(res.positions[0, 1]),
            float(res.directions[0, 1]),
            float(res.directions[0, 2]),
        )
        z_cross = float(res.positions[0, 2]) - y * dz / dy
        assert z_cross == pytest.approx(float(lens.vertices[-1] + px.bfl), abs=1e-5)
    # blue focuses shorter than red (normal dispersion)
    assert float(jb.paraxial(lens, 450.0).bfl) < float(jb.paraxial(lens, 650.0).bfl)


def test_image_position_gradient_with_respect_to_wavelength():
    lens = jb.lens_from_prescription(
        jb.parse_prescription(_singlet({"glass": "S-LAH66"})), jnp.float64
    )
    o = jnp.asarray([[0.0, 6.0, -1.0]])
    d = jnp.asarray([[0.0, 0.0, 1.0]])
    y = lambda w: jb.trace(lens, jb.Rays(o, d, w, dtype=jnp.float64)).positions[0, 1]  # noqa: E731
    h = 1e-2
    fd = (y(jnp.float64(550.0 + h)) - y(jnp.float64(550.0 - h))) / (2 * h)
    assert float(jax.grad(y)(jnp.float64(550.0))) == pytest.approx(float(fd), rel=1e-6)


def test_glass_source_is_a_per_lens_choice():
    mat = {"glass": "S-LAH66", "nd": 1.7725, "vd": 49.5}
    auto = jb.parse_prescription(_singlet(mat)).surfaces[0]
    assert auto.catalog_glass == "OHARA:S-LAH66" and auto.dispersion is not None
    model = jb.parse_prescription(_singlet(mat, glass_source="nd_vd")).surfaces[0]
    assert model.catalog_glass is None and (model.nd, model.vd) == (1.7725, 49.5)
    la = jb.lens_from_prescription(jb.parse_prescription(_singlet(mat)), jnp.float64)
    lm = jb.lens_from_prescription(
        jb.parse_prescription(_singlet(mat, glass_source="nd_vd")), jnp.float64
    )
    assert bool(la.catalog[0]) and not bool(lm.catalog[0])
    assert float(lm.indices(D_LINE_NM)[0]) == 1.7725
    assert float(la.indices(D_LINE_NM)[0]) == pytest.approx(1.772499, abs=2e-6)
    # the builder can force the model (constant-index comparisons)
    forced = jb.lens_from_prescription(jb.parse_prescription(_singlet(mat)), jnp.float64, False)
    assert float(forced.indices(450.0)[0]) == float(lm.indices(450.0)[0])


def test_unknown_glass_falls_back_with_a_note_or_errors_when_strict():
    mat = {"glass": "S-LAH99", "nd": 2.001, "vd": 29.13}
    with pytest.warns(jb.io.GlassWarning, match=r"fallback.yaml: glass name\(s\) not used at "
                      r"surfaces\[0\]\.material\.glass; .*not_in_catalogs: true"):  # fmt: skip
        p = jb.parse_prescription(_singlet(mat), source="fallback.yaml")
    assert p.surfaces[0].catalog_glass is None and p.surfaces[0].nd == 2.001
    assert "unknown glass 'S-LAH99'" in p.notes[0] and p.notes[0].endswith("using the stated nd/vd")
    # once per file and process: loading it again says nothing more (the note stays)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = jb.parse_prescription(_singlet(mat), source="fallback.yaml")
    assert again.notes == p.notes
    with pytest.warns(jb.io.GlassWarning, match="other.yaml"):  # another file warns again
        jb.parse_prescription(_singlet(mat), source="other.yaml")
    with pytest.raises(jb.PrescriptionError) as e:
        jb.parse_prescription(_singlet(mat, glass_source="catalog"), source="x.yaml")
    assert e.value.problems == [
        "surfaces[0].material.glass: unknown glass 'S-LAH99' in catalogs SCHOTT, OHARA, HOYA, "
        "HIKARI, CDGM, SUMITA; closest: OHARA:S-LAH97, OHARA:S-LAH96, OHARA:S-LAH95, "
        "OHARA:S-LAH93, OHARA:S-LAH92, OHARA:S-LAH89, got 'S-LAH99'"
    ]


def test_a_name_that_contradicts_the_stated_nd_is_caught():
    mat = {"glass": "N-BK7", "nd": 1.6, "vd": 60.0}  # a transcription slip
    with pytest.warns(jb.io.GlassWarning, match=r"slip.yaml: glass name\(s\) not used"):
        p = jb.parse_prescription(_singlet(mat), source="slip.yaml")
    assert p.surfaces[0].catalog_glass is None and "a different glass" in p.notes[0]
    with pytest.raises(jb.PrescriptionError, match=r"SCHOTT:N-BK7 \(exact name\) has n_d 1.516800"):
        jb.parse_prescription(_singlet(mat, glass_source="catalog"))


def test_bad_glass_keys_name_the_key_and_value():
    with pytest.raises(jb.PrescriptionError) as e:
        jb.parse_prescription(_singlet(None, glass_source="vendor", glass_catalogs=["ACME"]))
    assert e.value.problems == [
        "glass_source: expected one of auto, catalog, nd_vd, got str 'vendor'",
        "glass_catalogs: unknown catalog(s) ['ACME'] (known: SCHOTT, OHARA, HOYA, HIKARI, "
        "CDGM, SUMITA)",
    ]


def test_glass_catalogs_order_the_lookup_and_other_catalogs_follow():
    p = jb.parse_prescription(_singlet({"glass": "SF11"}, glass_catalogs=["HIKARI"]))
    assert p.surfaces[0].catalog_glass == "HIKARI:SF11" and p.notes == ()
    # a name in none of the listed catalogs is looked up in every shipped one, with a note
    p = jb.parse_prescription(_singlet({"glass": "TAC8"}, glass_catalogs=["SCHOTT"]))
    assert p.surfaces[0].catalog_glass == "HOYA:TAC8"
    assert p.notes == (
        "surfaces[0].material.glass: 'TAC8' not in SCHOTT; found as HOYA:TAC8 (exact name)",
    )
    # rule before catalog: an exact name elsewhere beats a loose spelling in a listed catalog
    g, how = find_glass("K-BK7", catalogs=("SCHOTT",))
    assert (g.vendor, g.name) == ("SUMITA", "K-BK7") and "not in SCHOTT" in how
    g, how = find_glass("L-TIM28_MOLD", catalogs=("SCHOTT", "HIKARI", "HOYA"))
    assert (g.vendor, g.name) == ("OHARA", "L-TIM28")
    assert how == (
        "'L-TIM28_MOLD' not in SCHOTT, HIKARI, HOYA; found as OHARA:L-TIM28 "
        "(name without its '_' qualifier)"
    )
    with pytest.raises(GlassError, match=r"unknown glass 'TAC9' in catalogs SCHOTT, nor in the "
                       r"other shipped catalogs \(OHARA, HOYA, HIKARI, CDGM, SUMITA\); closest: "
                       r"HOYA:TAC8"):  # fmt: skip
        find_glass("TAC9", catalogs=("SCHOTT",))
    with pytest.raises(GlassError, match=r"unknown glass 'SCHOTT:S-LAH66' in catalogs SCHOTT;"):
        find_glass("SCHOTT:S-LAH66")  # an explicit vendor is not widened


def test_convert_keeps_the_glass_choice(tmp_path):
    path = tmp_path / "in.yaml"
    path.write_text(yaml.safe_dump(_singlet({"glass": "TAC8"}, glass_source="catalog")))
    assert main(["convert", str(path), str(tmp_path / "out.yaml")]) == 0
    out = yaml.safe_load((tmp_path / "out.yaml").read_text())
    assert out["glass_source"] == "catalog" and out["surfaces"][0]["material"]["glass"] == "TAC8"
    again = jb.load_prescription(tmp_path / "out.yaml")
    assert again.surfaces[0].catalog_glass == "HOYA:TAC8"


# ----------------------------------------------------------------------------------------
# the command


def test_cli_glass_json(capsys):
    import json

    assert main(["glass", "N-BK7", "--wavelength-nm", "486.13", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["vendor"] == "SCHOTT" and out["n"] == pytest.approx(1.52238, abs=1e-5)
    assert main(["glass", "TAC8", "--wavelength-nm", "587.56", "--wavelength-nm", "656.27"]) == 0
    text = capsys.readouterr().out
    assert "HOYA:TAC8" in text and "n(587.56 nm) = 1.72916" in text


def test_cli_glass_errors(capsys):
    assert main(["glass", "TAC9"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("jaxbokeh: error: unknown glass 'TAC9'") and "closest: HOYA:TAC8" in err
    assert main(["glass", "N-BK7", "--wavelength-nm", "-5"]) == 1
    assert "--wavelength-nm must be > 0, got -5.0" in capsys.readouterr().err
    assert main(["glass", "N-BK7", "--wavelength-nm", "3000", "--json"]) == 0
    assert "outside the SCHOTT formula's range 300-2500 nm" in capsys.readouterr().err


def test_per_ray_wavelengths_equal_monochromatic_traces(lens_dir):
    """Spectral rays (one wavelength per ray, evaluated per ray and surface) against one
    monochromatic trace per wavelength (indices evaluated once), catalog glasses."""
    lens = jb.load_lens(lens_dir / "sony_fe55_f1.8_za_US20150092100_ex1.yaml", jnp.float64)
    assert int(lens.catalog.sum()) == 8
    mono = jb.collimated_grid(lens, 9, 8.0, dtype=jnp.float64)
    waves = np.array([450.0, 550.0, 650.0])
    w = jnp.asarray(np.resize(waves, mono.count))  # 81 rays: pads inside the tracer's chunk
    spectral = jb.Rays(mono.origins, mono.directions, w)
    assert not spectral.monochromatic and mono.monochromatic
    res = jb.trace(lens, spectral, chunk=32)
    for lam in waves:
        sel = np.asarray(w) == lam
        ref = jb.trace(lens, jb.Rays(mono.origins, mono.directions, lam))
        np.testing.assert_array_equal(np.asarray(res.status)[sel], np.asarray(ref.status)[sel])
        np.testing.assert_allclose(
            np.asarray(res.positions)[sel], np.asarray(ref.positions)[sel], rtol=0, atol=1e-12
        )
    ok = np.asarray(res.valid)
    assert ok.sum() > 30
    # lateral colour: the same pupil ray lands at different heights for blue and red
    y = np.asarray(res.positions[:, 1])

    def loss(w):
        r = jb.trace(lens, jb.Rays(mono.origins, mono.directions, w), chunk=32)
        return jnp.sum(jnp.where(r.valid, r.positions[:, 1], 0.0))

    g = np.asarray(jax.grad(loss)(w))
    assert np.all(np.isfinite(g)) and np.any(g[ok] != 0)
    assert np.ptp(y[ok]) > 0


def test_fallback_numbers_are_placeholders_never_data():
    # Zemax GLAS semantics (`fallback: true`, written by the .zmx importer)
    p = jb.parse_prescription(_singlet({"glass": "N-BK7", "nd": 1.5, "vd": 40.0, "fallback": True}))
    s = p.surfaces[0]
    assert s.catalog_glass == "SCHOTT:N-BK7" and s.nd == pytest.approx(1.5168, abs=1e-6)
    assert p.notes == ()
    # placeholders do not break ties either: 'BK7' by the stated 1.5168 would be N-BK7, as a
    # placeholder it is the ambiguous name it is
    with pytest.raises(jb.PrescriptionError, match=r"glass 'BK7' is ambiguous"):
        jb.parse_prescription(_singlet({"glass": "BK7", "nd": 1.5168, "fallback": True}))
    # a name found nowhere is an error, not the placeholder numbers
    nope = {"glass": "NOPE-1", "nd": 1.5, "vd": 40.0, "fallback": True}
    with pytest.raises(jb.PrescriptionError) as e:
        jb.parse_prescription(_singlet(nope), source="f.yaml")
    (problem,) = e.value.problems
    assert problem.startswith("surfaces[0].material.glass: unknown glass 'NOPE-1' in catalogs")
    assert "the nd 1.5 / vd 40.0 beside it are a placeholder" in problem
    assert problem.endswith("glass_source: nd_vd to use them, got 'NOPE-1'")
    q = jb.parse_prescription(_singlet(nope, glass_source="nd_vd"))
    assert q.surfaces[0].catalog_glass is None and (q.surfaces[0].nd, q.surfaces[0].vd) == (
        1.5,
        40.0,
    )
    with pytest.raises(jb.PrescriptionError, match=r"fallback: expected true or false, got str"):
        jb.parse_prescription(_singlet({"glass": "N-BK7", "nd": 1.5, "fallback": "yes"}))


def test_cli_info_lists_each_medium_and_its_source(lens_dir, capsys):
    import json

    path = lens_dir / "canon_rf50_f1.2L_US20190265441_ex2.yaml"
    assert main(["info", str(path), "--json", "--x64", "--wavelength-nm", "486.1327"]) == 0
    media = {m["surface"]: m for m in json.loads(capsys.readouterr().out)["media"]}
    assert media[0]["catalog_glass"] == "OHARA:S-LAH65V" and media[0]["model"] == "catalog"
    g, _ = find_glass("OHARA:S-LAH65V")
    assert media[0]["n"] == pytest.approx(float(g.index(jnp.float64(486.1327))), abs=1e-12)
    assert media[3]["glass"] == "S-LAH99" and media[3]["model"] == "nd_vd"  # not in 2017 data
    assert media[3]["n"] == pytest.approx(float(ndvd_index(2.001, 29.13, 486.1327)), abs=1e-12)
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "after surfaces[0]: 'S-LAH65V' -> OHARA:S-LAH65V, n = 1.80" in text
    assert "after surfaces[3]: 'S-LAH99' -> nd/vd model (nd 2.001, vd 29.13)" in text


# ----------------------------------------------------------------------------------------
# not_in_catalogs: a data sheet that knows its glass is newer than the shipped catalogs


def test_not_in_catalogs_keeps_the_stated_nd_vd_without_a_warning():
    mat = {"glass": "S-LAH99", "nd": 2.001, "vd": 29.13, "not_in_catalogs": True}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = jb.parse_prescription(_singlet(mat), source="marked.yaml")
    s = p.surfaces[0]
    assert (s.nd, s.vd, s.catalog_glass, s.not_in_catalogs, p.notes) == (
        2.001, 29.13, None, True, ()
    )  # fmt: skip
    lens = jb.lens_from_prescription(p, jnp.float64)
    assert not bool(lens.catalog[0])
    assert float(lens.indices(486.1327)[0]) == pytest.approx(
        float(ndvd_index(2.001, 29.13, 486.1327)), abs=1e-12
    )
    # a mark that is out of date (the name does resolve) is said in a note; nd/vd still win
    stale = {"glass": "S-LAH66", "nd": 1.7725, "vd": 49.5, "not_in_catalogs": True}
    q = jb.parse_prescription(_singlet(stale))
    assert q.surfaces[0].catalog_glass is None and q.surfaces[0].nd == 1.7725
    assert q.notes == (
        "surfaces[0].material.glass: marked not_in_catalogs, but 'S-LAH66' -> OHARA:S-LAH66 "
        "(exact name); the stated nd/vd are used (drop not_in_catalogs to use the catalog)",
    )
    with pytest.raises(jb.PrescriptionError, match=r"surfaces\[0\]\.material\.glass: marked "
                       r"not_in_catalogs .* glass_source: catalog takes every glass from a "
                       r"catalog, got 'S-LAH99'"):  # fmt: skip
        jb.parse_prescription(_singlet(mat, glass_source="catalog"))


@pytest.mark.parametrize(
    "mat, problem",
    [
        ({"glass": "S-LAH99", "nd": 2.0, "not_in_catalogs": "yes"},
         "surfaces[0].material.not_in_catalogs: expected true or false, got str 'yes'"),
        ({"glass": "S-LAH99", "not_in_catalogs": True},
         "surfaces[0].material.not_in_catalogs: says the stated nd/vd are the data for a glass "
         "name: give both glass and nd, got dict {'glass': 'S-LAH99', 'not_in_catalogs': True}"),
        ({"glass": "S-LAH99", "nd": 2.0, "fallback": True, "not_in_catalogs": True},
         "surfaces[0].material.not_in_catalogs: contradicts fallback: true (the nd/vd cannot be "
         "both the data and a placeholder); give one of them"),
    ],
)  # fmt: skip
def test_not_in_catalogs_is_validated(mat, problem):
    with pytest.raises(jb.PrescriptionError) as e:
        jb.parse_prescription(_singlet(mat))
    assert problem in e.value.problems


def test_convert_keeps_not_in_catalogs(tmp_path, lens_dir):
    out = tmp_path / "rf50.yaml"
    assert (
        main(["convert", str(lens_dir / "canon_rf50_f1.2L_US20190265441_ex2.yaml"), str(out)]) == 0
    )
    mats = [s["material"] for s in yaml.safe_load(out.read_text())["surfaces"] if s["material"]]
    assert [m["glass"] for m in mats if m.get("not_in_catalogs")] == ["S-LAH99", "S-LAH98"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        jb.load_prescription(out)


def _shipped_lens_files():
    root = pathlib.Path(__file__).parents[1] / "configs"
    files = sorted((root / "lenses").glob("*.yaml")) + sorted((root / "stress").glob("*.yaml"))
    return [f for f in files if isinstance(yaml.safe_load(f.read_text()).get("surfaces"), list)]


@pytest.mark.parametrize("path", _shipped_lens_files(), ids=lambda p: p.stem)
def test_shipped_lens_files_load_without_any_warning(path):
    """Every shipped lens loads silently (no GlassWarning filter in pyproject.toml): glasses
    newer than the 2017 catalogs are marked not_in_catalogs in the data sheet. A GlassWarning
    is given once per process, so the notes it is given for are checked too."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = jb.load_prescription(path)
        jb.lens_from_prescription(p, jnp.float64)
    assert not [n for n in p.notes if n.endswith("using the stated nd/vd")]
