"""Scale: a 4096^2-ray render in bounded memory, the same on 1, 2 and 4 devices (issue 15, goal 5).

The scene (default the Sony FE 55 on axis, `configs/bokeh/sony_fe55_on_axis.yaml`, 512^2
px) is rendered with `jaxbokeh.render_scene(scene, rays, block_rays=...)` at `rays`^2 rays,
once per host device count in `devices`, each in its own process (the count is fixed when
JAX starts: `XLA_FLAGS=--xla_force_host_platform_device_count=N`), so that its peak
resident memory (`ru_maxrss`) is its own. Per count: the wall time of the render
(including compilation: the first block), the time of the later blocks scaled to all of
them (the warm estimate), the peak RSS, and the image compared with the 1-device one
(bitwise; else the largest difference in ulps). The goal: peak RSS < 2 GB, identical
images.

    python experiments/bench_scale.py [configs/experiments/bench_scale.yaml] [--out DIR]

Writes `bench_scale.json` and `bench_scale.md` into `out_dir`.
"""

from __future__ import annotations

import json
import os
import pathlib
import resource
import subprocess
import sys
import tempfile
import time

import common

DEFAULTS = dict(
    scene="sony_fe55_on_axis",  # configs/bokeh/<scene>.yaml
    rays=4096,  # entrance grid side (rays^2 rays)
    block_rays=1 << 18,  # rays traced and rasterized together
    devices=[1, 2, 4],  # host device counts, one process each
    timeout_s=900,  # per process
)
WORKER = "JAXBOKEH_BENCH_SCALE_WORKER"  # set in a worker process: its device count and .npz


def _maxrss_mib() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 2**20 if sys.platform == "darwin" else r / 1024  # bytes on macOS, KiB else


def worker(cfg: dict, devices: int, out: pathlib.Path) -> None:
    """Render once in this process (with `devices` host devices); write image and stats."""
    import jax
    import numpy as np

    import jaxbokeh as jb

    assert len(jax.devices("cpu")) == devices, jax.devices()
    rss0 = _maxrss_mib()
    scene = jb.load_scene(common.BOKEH_DIR / f"{cfg['scene']}.yaml")
    blocks = []

    def progress(done, total, seconds):
        blocks.append((done, total, seconds))

    t0 = time.perf_counter()
    image, _ = jb.render_scene(scene, cfg["rays"], block_rays=cfg["block_rays"],
                               progress=progress)  # fmt: skip
    image = np.asarray(jax.block_until_ready(image))
    wall = time.perf_counter() - t0
    total = blocks[-1][1]
    warm = None
    if total > 2:  # blocks after the first (compiled) one, and the last (other shape)
        done = [s for d, _, s in blocks]
        warm = (done[-2] - done[0]) / (total - 2) * total
    np.save(out.with_suffix(".npy"), image)
    stats = dict(devices=devices, wall_s=wall, warm_estimate_s=warm, blocks=total,
                 peak_rss_mib=_maxrss_mib(), rss_after_import_mib=rss0,
                 flux=float(image.astype(np.float64).sum()),
                 sensor_pixels=list(scene.sensor.shape), lens_name=scene.lens.name)  # fmt: skip
    out.write_text(json.dumps(stats))


def _ulps(a, b) -> int:
    """Largest difference in units in the last place between two float32 arrays."""
    import numpy as np

    ia = a.astype(np.float32).view(np.int32).astype(np.int64)
    ib = b.astype(np.float32).view(np.int32).astype(np.int64)
    ia = np.where(ia < 0, -(2**31) - ia, ia)  # ordered as the floats are
    ib = np.where(ib < 0, -(2**31) - ib, ib)
    return int(np.max(np.abs(ia - ib)))


def main(argv=None) -> int:
    run = common.start("bench_scale", DEFAULTS, argv, __doc__)
    cfg = run.config
    if os.environ.get(WORKER):
        devices, out = os.environ[WORKER].split(":", 1)
        worker(cfg, int(devices), pathlib.Path(out))
        return 0
    import numpy as np

    rows, images = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in cfg["devices"]:
            out = pathlib.Path(tmp) / f"devices{n}.json"
            flags = f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count={n}"
            env = dict(os.environ, XLA_FLAGS=flags.strip(), **{WORKER: f"{n}:{out}"})
            cmd = [sys.executable, __file__, str(run.config_path)]
            done = subprocess.run(cmd, env=env, capture_output=True, text=True,
                                  timeout=cfg["timeout_s"])  # fmt: skip
            if done.returncode:
                raise SystemExit(done.stdout[-2000:] + done.stderr[-3000:])
            row = json.loads(out.read_text())
            images[n] = np.load(out.with_suffix(".npy"))
            one = images[cfg["devices"][0]]
            row["bitwise_equal_to_first"] = bool(np.array_equal(images[n], one))
            row["max_ulps_from_first"] = _ulps(images[n], one)
            common.log(f"{n} device(s): {row['wall_s']:.1f} s, peak RSS "
                       f"{row['peak_rss_mib']:.0f} MiB, bitwise {row['bitwise_equal_to_first']}")
            rows.append(row)
    result = dict(scene=cfg["scene"], rays=cfg["rays"], block_rays=cfg["block_rays"], rows=rows,
                  meta=run.metadata(config=cfg))  # fmt: skip
    run.write_json("bench_scale.json", result)
    run.write_markdown("bench_scale.md", markdown(result))
    return 0


def markdown(result: dict) -> list[str]:
    meta, rows = result["meta"], result["rows"]
    first = rows[0]["devices"]
    lines = [
        f"# A {result['rays']}^2-ray render: memory, time, device count (issue 15, goal 5)",
        "",
        f"`render_scene` of `configs/bokeh/{result['scene']}.yaml` ({rows[0]['lens_name']}, "
        f"{'x'.join(map(str, rows[0]['sensor_pixels']))} px) at {result['rays']}^2 rays in "
        f"blocks of {result['block_rays']} rays, float32, one process per device count. "
        f"Machine: {meta['cpu']}, {meta['cpu_count']} CPUs, jax {meta['jax']}; load average "
        f"{meta['load_avg'][0]:.1f} at the end (shared: times are noisy). Wall: the whole "
        "render including compilation; warm: the blocks after the first scaled to all. Peak "
        f"RSS: the process's ru_maxrss. Same image: compared with the {first}-device one.",
        "",
    ]
    cols = ["devices", "blocks", "wall s", "warm s", "peak RSS MiB", "same image", "max ulps"]
    body = [
        (r["devices"], r["blocks"], f"{r['wall_s']:.1f}",
         "-" if r["warm_estimate_s"] is None else f"{r['warm_estimate_s']:.1f}",
         f"{r['peak_rss_mib']:.0f}", "bitwise" if r["bitwise_equal_to_first"] else "no",
         r["max_ulps_from_first"])  # fmt: skip
        for r in rows
    ]
    return lines + common.table(cols, body, right=6)


if __name__ == "__main__":
    raise SystemExit(main())
