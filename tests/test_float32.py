"""The float32 (GPU) path against float64 on every shipped lens, end to end."""

import jax.numpy as jnp
import numpy as np
import pytest
from conftest import LENS_DIR

import jaxbokeh as jb

LENSES = sorted(p.stem for p in LENS_DIR.glob("*.yaml"))


@pytest.mark.parametrize("name", LENSES)
def test_float32_trace_agrees_with_float64(name):
    """Image positions within 1e-4 mm (2.5% of a 4 um pixel) after every surface's
    float32 rounding; directions within 1e-5; the same rays survive; no NaN."""
    l64 = jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.float64)
    l32 = jb.load_lens(LENS_DIR / f"{name}.yaml", jnp.float32)
    r64 = jb.collimated_grid(l64, 40, 6.0, dtype=jnp.float64)
    r32 = jb.Rays(r64.origins.astype(jnp.float32), r64.directions.astype(jnp.float32))
    a, b = jb.trace(l64, r64), jb.trace(l32, r32)
    assert b.positions.dtype == jnp.float32
    assert np.all(np.isfinite(np.asarray(b.positions))) and np.all(
        np.isfinite(np.asarray(b.directions))
    )
    ok = np.asarray(a.valid)
    assert ok.sum() > 500
    assert np.mean(ok != np.asarray(b.valid)) < 2e-3  # only rays grazing an aperture edge
    both = ok & np.asarray(b.valid)
    p64, p32 = np.asarray(a.positions)[both], np.asarray(b.positions).astype(np.float64)[both]
    assert np.max(np.abs(p64[:, :2] - p32[:, :2])) < 1e-4
    d64, d32 = np.asarray(a.directions)[both], np.asarray(b.directions).astype(np.float64)[both]
    assert np.max(np.abs(d64 - d32)) < 1e-5
