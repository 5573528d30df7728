"""A tuned lens compiles one solver branch per distinct iteration count it uses
(`LensSystem.tuned_counts`), with exactly the results of the branch-per-count table 1..8
(`tuned_counts=()`), and a count between two listed ones runs the larger."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

import jaxbokeh as jb
from jaxbokeh.trace import SurfaceChoice, TuneReport, apply_tuning

SONY = "sony_fe55_f1.8_za_US20150092100_ex1.yaml"  # five aspheres


def _report(counts, dtype="float32"):
    errors = (1e-3,) * 8
    choices = tuple(
        SurfaceChoice(s, 1.0, 1e-4, 0.05, False, k, 1e-5, False, 40, errors, (True,) * 8)
        for s, k in counts.items()
    )
    return TuneReport(1e-4, dtype, choices)


@pytest.fixture(scope="module")
def sony(lens_dir):
    lens = jb.load_lens(lens_dir / SONY, jnp.float32)
    rays = jb.collimated_grid(lens, 24, 12.0, fill=1.05, dtype=jnp.float32)
    aspheres = [int(i) for i in np.nonzero(np.asarray(lens.aspheric))[0]]
    assert len(aspheres) == 5
    return lens, rays, aspheres


def _same(a, b):
    for name in ("positions", "directions", "status", "surface", "optical_path"):
        np.testing.assert_array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))


def test_branches_of_the_counts_used_trace_as_the_full_table(sony):
    lens, rays, aspheres = sony
    tuned = apply_tuning(lens, _report(dict(zip(aspheres, (1, 3, 3, 6, 1), strict=True))))
    assert tuned.tuned and tuned.tuned_counts == (1, 3, 6)
    full = dataclasses.replace(tuned, tuned_counts=())  # every count 1..8 compiled
    res = jb.trace(tuned, rays)
    _same(res, jb.trace(full, rays))
    assert np.asarray(res.valid).sum() > 100
    # and not what one count everywhere gives
    one = apply_tuning(lens, _report(dict.fromkeys(aspheres, 1)))
    assert one.tuned_counts == (1,)
    assert not np.array_equal(np.asarray(jb.trace(one, rays).positions),
                              np.asarray(res.positions))  # fmt: skip


def test_a_count_between_listed_counts_runs_the_larger(sony):
    lens, rays, aspheres = sony
    tuned = apply_tuning(lens, _report(dict(zip(aspheres, (1, 4, 4, 4, 1), strict=True))))
    assert tuned.tuned_counts == (1, 4)
    s = aspheres[1]
    edited = dataclasses.replace(tuned, iterations=tuned.iterations.at[s].set(2))
    expect = dataclasses.replace(tuned, tuned_counts=())  # the table: surface s runs 4
    _same(jb.trace(edited, rays), jb.trace(expect, rays))
