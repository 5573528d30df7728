"""A float32 trace stays float32 with x64 enabled (the test session runs in x64).

Python scalars (status codes, +-inf, tolerances) become 64-bit arrays under x64 when they
are broadcast by `jnp.where`; XLA then runs the selects on int64/float64 ray arrays, and a
float32 trace got 1.3-1.5x slower with x64 on. The compiled program must hold no float64
value at all and no int64 array (scalar loop counters of `lax.scan` are int64 under x64).
"""

import re

import equinox as eqx
import jax
import jax.numpy as jnp
import pytest
from conftest import LENS_DIR

import jaxbokeh as jb

LENSES = {
    "spherical": "canon_ef50_f1.8_JP1987087922_ex1_spherical",
    "aspheric": "sony_fe55_f1.8_za_US20150092100_ex1",
}


def _loss(lens, rays):
    res = jb.trace(lens, rays)
    xy2 = res.positions[:, 0] ** 2 + res.positions[:, 1] ** 2
    return jnp.sum(jnp.where(res.status == 0, xy2, 0))


def _wide_ops(text):
    """64-bit types in HLO text: every float64 (StableHLO or HLO), and int64 arrays of
    compiled HLO (not scalars; StableHLO's i64 also types attributes such as paddings)."""
    f64 = re.findall(r"\bf64\b|xf64>", text)
    s64 = re.findall(r"\bs64\[\d[^\]]*\]", text)
    return f64, s64


def _program(name, mode, spectral=False):
    assert jax.config.jax_enable_x64  # what this test is about
    lens = jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.float32)
    rays = jb.collimated_grid(lens, 4, 10.0, dtype=jnp.float32)
    if spectral:
        lam = jnp.linspace(450.0, 650.0, rays.count, dtype=jnp.float32)
        rays = jb.Rays(rays.origins, rays.directions, lam)
    if mode == "forward":
        fn = lambda l, r: jb.trace(l, r)  # noqa: E731
    else:
        vg = eqx.filter_value_and_grad(_loss)
        fn = lambda l, r: vg(l, r)  # noqa: E731
    lowered = jax.jit(fn).lower(lens, rays)
    return lowered.as_text(), lowered.compile().as_text()


@pytest.mark.parametrize("mode", ["forward", "value_and_grad"])
@pytest.mark.parametrize("kind", sorted(LENSES))
def test_float32_trace_has_no_64_bit_ops_under_x64(kind, mode):
    lowered, compiled = _program(LENSES[kind], mode)
    assert _wide_ops(lowered)[0] == []
    assert _wide_ops(compiled) == ([], [])


def test_float32_spectral_trace_has_no_64_bit_ops_under_x64():
    # per-ray wavelengths: the dispersion formulas run inside the surface step
    lowered, compiled = _program(LENSES["aspheric"], "forward", spectral=True)
    assert _wide_ops(lowered)[0] == []
    assert _wide_ops(compiled) == ([], [])


def test_wide_ops_sees_64_bit_values():
    # the check itself: a float32 computation that leaks a Python float under x64
    f = jax.jit(lambda x: jnp.where(x > 0, x, jnp.where(x < -1, jnp.inf, 2.0)))
    lowered = f.lower(jnp.zeros(8, jnp.float32))
    assert _wide_ops(lowered.as_text())[0]
    g = jax.jit(lambda x: jnp.where(x > 0, 1, 2))
    assert _wide_ops(g.lower(jnp.zeros(8, jnp.float32)).compile().as_text())[1]
