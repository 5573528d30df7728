"""Results do not depend on the number of host devices: a trace, `rasterize`, `render_bokeh`
and `render_scene` on 1, 2 and 4 emulated CPU devices agree bitwise.

The device count is fixed when JAX starts (`--xla_force_host_platform_device_count`), so
each count runs in its own process: this file, run as a script, writes its results to an
.npz. Bitwise, not 1 ulp: every ray is traced by the same per-ray code whichever chunk and
shard it lands in, the render's row blocks and their order do not depend on the devices,
and the sums that could (a vectorized reduce over a short axis, a pow) are written out in
order. 96^2 rays: sharded on 2 and 4 devices (chunks of 4096 and 2304 rays); the blocks
of render_scene (1920 rays) are traced on one device.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENE = ROOT / "configs" / "bokeh" / "sony_fe55_on_axis.yaml"  # five aspheres
COUNTS = (1, 2, 4)
N = 96  # rays per side


def _run(devices: int, out: pathlib.Path) -> None:
    """In a fresh process with `devices` host devices: trace, rasterize, render."""
    import jax

    import jaxbokeh as jb
    from jaxbokeh.render import entrance_grid, rasterize

    assert len(jax.devices("cpu")) == devices
    scene = jb.load_scene(SCENE)  # its probe traces 96^2 rays: the same compiled trace
    lens, light = scene.focused_lens(), scene.light.point_light()
    grid = entrance_grid(light, scene.window, N, scene.z_plane, scene.wavelength_nm, lens.dtype)
    res = jb.trace(lens, grid.rays, scene.solver, aperture=scene.aperture)
    ok = res.valid.reshape(N, N)
    w = grid.weights * res.transmission.reshape(N, N)
    image = rasterize(res.positions.reshape(N, N, 3), w, ok, scene.sensor, cell_area=grid.cell_area)
    # render_bokeh in five blocks of 19 cell rows (20 ray rows), summed in order
    blocked, _ = jb.render_scene(scene, N, block_rays=19 * N)
    np.savez(
        out, positions=np.asarray(res.positions), status=np.asarray(res.status),
        transmission=np.asarray(res.transmission), raster=np.asarray(image),
        scene=np.asarray(blocked), sharded=len(res.positions.sharding.device_set),
    )  # fmt: skip


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = {}
    for n in COUNTS:
        path = tmp_path_factory.mktemp("devices") / f"devices{n}.npz"
        flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={n}"
        env = dict(os.environ, XLA_FLAGS=flags.strip(), JAX_PLATFORMS="cpu")
        cmd = [sys.executable, __file__, str(n), str(path)]
        done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
        out[n] = dict(np.load(path))
    return out


def test_the_trace_is_sharded_on_several_devices(results):
    assert [int(results[n]["sharded"]) for n in COUNTS] == [1, 2, 4]


@pytest.mark.parametrize("key", ["positions", "status", "transmission"])
def test_trace_is_bitwise_the_same_on_1_2_4_devices(results, key):
    one = results[1][key]
    assert one.shape[0] == N * N
    for n in COUNTS[1:]:
        np.testing.assert_array_equal(results[n][key], one, err_msg=f"{key}, {n} devices")


@pytest.mark.parametrize("key", ["raster", "scene"])
def test_images_are_bitwise_the_same_on_1_2_4_devices(results, key):
    one = results[1][key]
    assert one.shape == (512, 512) and np.sum(one) > 0
    for n in COUNTS[1:]:
        np.testing.assert_array_equal(results[n][key], one, err_msg=f"{key}, {n} devices")


def test_blocked_render_is_the_whole_raster(results):
    """render_scene's five row blocks sum to the one-piece raster of the same rays (to
    float32 rounding of the block sum)."""
    raster, bokeh = results[1]["raster"], results[1]["scene"]
    assert np.max(np.abs(bokeh - raster)) <= 1e-5 * np.max(raster)
    assert abs(np.sum(bokeh, dtype=np.float64) / np.sum(raster, dtype=np.float64) - 1) < 1e-5


def test_entrance_grid_rows_are_those_rows_of_the_whole_grid():
    """A block of rows (what render_bokeh generates) is bitwise the same rows of the grid."""
    from jaxbokeh.render import PointLight, entrance_grid

    window = (-1.0, 1.2, -0.9, 1.1)
    for light in (PointLight.at_field(3.0), PointLight.at_field(2.0, 500.0)):
        whole = entrance_grid(light, window, 37, -2.0)
        part = entrance_grid(light, window, 37, -2.0, rows=(5, 21))
        assert part.n == 37 and part.weights.shape == (16, 37)
        pairs = [(whole.weights, part.weights), (whole.points, part.points)]
        pairs += [(whole.rays.origins, part.rays.origins)]
        pairs += [(whole.rays.directions, part.rays.directions)]
        for a, b in pairs:
            a = np.asarray(a).reshape((37, 37, -1))[5:21]
            np.testing.assert_array_equal(a, np.asarray(b).reshape(a.shape))
        assert float(part.cell_area) == float(whole.cell_area)
    with pytest.raises(ValueError, match="rows"):
        entrance_grid(light, window, 37, -2.0, rows=(30, 38))


if __name__ == "__main__":
    _run(int(sys.argv[1]), pathlib.Path(sys.argv[2]))
