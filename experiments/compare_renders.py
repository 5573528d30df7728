"""Do the shipped bokeh configs render to the same EXR as at an earlier commit, bit for bit?

    python experiments/compare_renders.py [configs/experiments/compare_renders.yaml] [--out DIR]

Checks out `base` (a commit; default the one before the scene layer) into a temporary git
worktree, renders every `configs/bokeh/*.yaml` with `jaxbokeh render --rays RAYS` there
and in this tree (each render in its own process, float32, the CLI's defaults), and
compares the EXRs pixel for pixel. Writes `compare_renders.json` and `compare_renders.md`
into `out_dir`; exits 1 if any image differs.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
import tempfile
import time

import common
import numpy as np

DEFAULTS = dict(base="1f7cdf2649b94d1179ba32d99970b8df664d2b72", rays=128, configs="all")
RENDER = "import sys; from jaxbokeh.cli import main; sys.exit(main(sys.argv[1:]))"


def _render(tree: pathlib.Path, config: pathlib.Path, rays: int, out: pathlib.Path) -> float:
    t = time.perf_counter()
    cmd = [sys.executable, "-c", RENDER, "render", str(config), "--rays", str(rays), "--out",
           str(out), "--no-progress"]  # fmt: skip
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "JAX_PLATFORMS": "cpu"}
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"{tree}: render {config.name} failed:\n{done.stderr[-2000:]}")
    return time.perf_counter() - t


def main() -> int:
    run = common.start("compare_renders", DEFAULTS, doc=__doc__)
    cfg = run.config
    from jaxbokeh.io import read_image

    names = cfg["configs"]
    stems = sorted(p.stem for p in common.BOKEH_DIR.glob("*.yaml")) if names == "all" else names
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        base = tmp / "base"
        subprocess.run(["git", "-C", str(common.ROOT), "worktree", "add", "--detach", str(base),
                        cfg["base"]], check=True, capture_output=True)  # fmt: skip
        try:
            for stem in stems:
                times = {}
                for label, tree in (("base", base), ("now", common.ROOT)):
                    config = tree / "configs" / "bokeh" / f"{stem}.yaml"
                    times[label] = _render(tree, config, cfg["rays"], tmp / label)
                a, b = (read_image(tmp / label / f"{stem}.exr") for label in ("base", "now"))
                same = a.shape == b.shape and np.array_equal(a, b)
                diff = None if same or a.shape != b.shape else float(np.abs(a - b).max())
                rows.append(dict(config=stem, identical=bool(same), max_abs_diff=diff,
                                 shape=list(a.shape[:2]), base_s=times["base"],
                                 now_s=times["now"]))  # fmt: skip
                print(f"{stem}: {'identical' if same else f'DIFFERS (max {diff})'}", flush=True)
        finally:
            subprocess.run(["git", "-C", str(common.ROOT), "worktree", "remove", "--force",
                            str(base)], capture_output=True)  # fmt: skip
    same = sum(r["identical"] for r in rows)
    run.write_json("compare_renders.json", dict(meta=run.metadata(), base=cfg["base"],
                                                rays=cfg["rays"], renders=rows))  # fmt: skip
    lines = [
        f"# Renders at {cfg['base'][:10]} and now, {cfg['rays']}^2 rays, float32",
        "",
        f"{same} of {len(rows)} EXRs identical bit for bit.",
        "",
        *common.table(["config", "identical", "max abs diff", "base s", "now s"],
                      [(r["config"], "yes" if r["identical"] else "NO", r["max_abs_diff"] or 0,
                        f"{r['base_s']:.1f}", f"{r['now_s']:.1f}") for r in rows], right=3),
    ]  # fmt: skip
    run.write_markdown("compare_renders.md", lines)
    print(f"{same}/{len(rows)} identical; wrote {run.path('compare_renders.md')}")
    return 0 if same == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
