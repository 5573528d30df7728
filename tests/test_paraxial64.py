"""First-order data in NumPy float64 (`paraxial64`, what `jaxbokeh info` prints without
JAX) against `paraxial` of the float64 `LensSystem`: equal to float64 rounding."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest
from _lenses import write_plate
from conftest import LENS_DIR

import jaxbokeh as jb
from jaxbokeh.glass import coefficient_index, ndvd_index
from jaxbokeh.glass._numpy_index import coefficient_index_numpy, ndvd_index_numpy
from jaxbokeh.lens import indices64, paraxial64, proxy_widths64

LENSES = sorted(LENS_DIR.glob("*.yaml"))


@pytest.mark.parametrize("path", LENSES, ids=lambda p: p.stem)
def test_paraxial64_is_paraxial_in_float64(path):
    p = jb.load_prescription(path)
    lens = jb.lens_from_prescription(p, jnp.float64)
    for w in (435.8343, 1014.0):
        np.testing.assert_allclose(indices64(p, w), np.asarray(lens.indices(w)), rtol=2e-16)
        for distance in (math.inf, 350.0):
            data, n = paraxial64(p, w, distance)
            px = jb.paraxial(lens, w, distance)
            assert set(data) == set(vars(px))
            for key, value in data.items():
                # cancellation (principal points near a vertex): rounding of the 50 mm terms
                expected = float(getattr(px, key))
                assert value == pytest.approx(expected, rel=1e-12, abs=1e-12), (key, w)
    widths = np.asarray(lens.proxy_hi - lens.proxy_lo)
    assert proxy_widths64(p) == {int(i): float(widths[i]) for i in np.nonzero(lens.aspheric)[0]}


def test_afocal_values_match(tmp_path):
    # a plane-parallel plate: EFL infinite, principal points NaN in both paths
    p = jb.load_prescription(write_plate(tmp_path))
    data, _ = paraxial64(p)
    px = jb.paraxial(jb.lens_from_prescription(p, jnp.float64))
    for key, value in data.items():
        expected = float(getattr(px, key))
        assert (math.isnan(value) and math.isnan(expected)) or value == pytest.approx(
            expected, rel=1e-12, abs=1e-12
        ), key


def test_index_ports_match_the_jax_formulas():
    rng = np.random.default_rng(0)
    w = np.linspace(300.0, 2500.0, 57)
    nd, vd = rng.uniform(1.4, 2.0, 40), np.append(rng.uniform(18, 95, 39), np.inf)
    got = ndvd_index_numpy(nd[:, None], vd[:, None], w)
    want = np.asarray(ndvd_index(jnp.asarray(nd[:, None]), jnp.asarray(vd[:, None]), w))
    np.testing.assert_allclose(got, want, rtol=4e-16)
    from jaxbokeh.io import catalog_glasses

    coefficients = np.array([g.coefficients for g in catalog_glasses("SCHOTT")], np.float64)
    got = coefficient_index_numpy(coefficients[:, None, :], w[None, :])
    want = np.asarray(coefficient_index(jnp.asarray(coefficients[:, None, :]), w[None, :]))
    np.testing.assert_allclose(got, want, rtol=4e-16)
