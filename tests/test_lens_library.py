"""Every shipped lens loads, traces without NaN, and matches the focal length its source
states (0.5%), where the source states a real one. Nominal values (`efl_nominal`, a file
comment's `efl_stated`) are printed, not tested (pytest -s)."""

import jax.numpy as jnp
import numpy as np
import pytest
from conftest import LENS_DIR

import jaxbokeh as jb

LENSES = sorted(p.stem for p in LENS_DIR.glob("*.yaml"))
STATED_KEYS = ("efl", "efl_in_specsheet")  # values the source states for this example
NOMINAL_KEYS = ("efl_nominal", "efl_stated")  # marketing / header-comment values


@pytest.mark.parametrize("name", LENSES)
def test_shipped_lens_traces_and_matches_its_stated_focal_length(name):
    p = jb.load_prescription(LENS_DIR / f"{name}.yaml")
    lens = jb.lens_from_prescription(p, jnp.float64)
    px = jb.paraxial(lens)
    res = jb.trace(lens, jb.collimated_grid(lens, 16, 0.0, dtype=jnp.float64))
    assert np.all(np.isfinite(np.asarray(res.positions)))
    assert float(np.mean(np.asarray(res.valid))) > 0.4  # the stop, not the grid, cuts the beam
    ref = p.metadata.get("reference") or {}
    for key in STATED_KEYS:
        if isinstance(ref.get(key), int | float):
            assert float(px.efl) == pytest.approx(ref[key], rel=5e-3), key
    for key in NOMINAL_KEYS:
        if isinstance(ref.get(key), int | float):
            print(f"\n{name}: {key} {ref[key]} vs paraxial EFL {float(px.efl):.4f} mm (not tested)")


def test_some_sources_state_a_focal_length():
    stated = [
        n
        for n in LENSES
        if any(
            isinstance(
                (jb.load_prescription(LENS_DIR / f"{n}.yaml").metadata.get("reference") or {}).get(
                    k
                ),
                int | float,
            )
            for k in STATED_KEYS
        )
    ]
    assert len(stated) >= 5, stated
