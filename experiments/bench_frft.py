"""Speed and accuracy of `jaxbokeh.fourier.frft2`, every method, vs torch-frft when installed.

Input: an N x N separable generalized Gaussian (c = 0.6 - 0.4i, shifted and modulated on
each axis, so it has a closed-form FrFT), complex64; order alpha (default 0.15, the bokeh
range). For each size and method:

* forward: `frft2(x, alpha, method=m)`;
* grad: `jax.grad` of sum(w |frft2(x, a)|^2) with respect to x and a (one backward pass);

time = median (and min) of `repeats` calls after the first (the first, minus the median,
is reported as compile time). Error = relative L2 of the forward output against the
closed form (float64 reference). The dense methods ("matrix", "direct", "dfrft") are
O(N^3) and run only up to `dense_max`.

The process has `cpu_devices` host devices (XLA:CPU runs an FFT on one core; the chirp
method can share its rows out over them, `devices=None`). The chirp forward (one device,
the default) is timed in alternation, call by call, against the same on every device
and, with `baseline` (a commit), against that commit's `jaxbokeh/fourier/_chirp.py`
(read with `git show`, run as it was), so that load on the machine hits every variant
alike; their CPU time per call is recorded too.

When `torch` and `torch-frft` are importable (optional, never a dependency), the same
complex64 input goes through `torch_frft.frft_module.frft` along dim -1 then -2 in the same
process, with its time and error; otherwise that row is skipped and the markdown says so.

    python experiments/bench_frft.py [configs/experiments/bench_frft.yaml] [--out DIR]
    python experiments/bench_frft.py configs/experiments/bench_frft_blocks.yaml  # row blocks

Writes bench_frft.json and bench_frft.md (the block sweep: bench_frft_blocks.json) into
`out_dir` (or DIR).

Each size runs in a fresh process (the state the dense and torch runs leave in the
allocator slowed the next size's chirp by 1.6x); torch-frft shares the process of its size.
On the 2-core CI CPU the shipped config (torch-frft up to 1024) took 10 minutes with the
machine loaded (load average 7-8), 6 of them in torch-frft; torch-frft at 2048 adds about
3 minutes on a quiet machine.
"""

from __future__ import annotations

import importlib.metadata
import json
import pathlib
import statistics
import time

import common
import numpy as np

DEFAULTS = dict(
    sizes=[512, 1024, 2048], methods=["chirp", "matrix", "direct", "dfrft"], dense_max=1024,
    alpha=0.15, repeats=10, torch=True, torch_max=4096, block_sweep=False, isolate=True,
    rows_only=False, x64=True, cpu_devices=2, baseline=None,
)  # fmt: skip
GAUSS = ((0.6 - 0.4j, 0.8, -0.5), (1.0, -0.4, 0.3))  # (c, x0, nu0) along y and x


def _timed(fn, repeats, sync):
    times = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        out = sync(fn())
        times.append(time.perf_counter() - t0)
    return _stats(times), out


def _stats(times, cpu=None):
    med = statistics.median(times[1:])
    out = dict(median_ms=1e3 * med, min_ms=1e3 * min(times[1:]),
               compile_s=max(times[0] - med, 0.0),
               runs_ms=[1e3 * t for t in times[1:]])  # fmt: skip
    if cpu is not None:
        out["cpu_median_ms"] = 1e3 * statistics.median(cpu[1:])
    return out


def _alternated(fns, repeats, sync):
    """{name: (stats, last output)}: every fn once (compile), then `repeats` rounds of one
    call of each in turn, so that load on the machine falls on every variant alike. Also
    the process's CPU time per call (all its threads): on a loaded machine the wall time
    of a one-core variant is its CPU time plus waiting."""
    times = {k: [] for k in fns}
    cpu = {k: [] for k in fns}
    outs = {}
    for _ in range(repeats + 1):
        for k, fn in fns.items():
            t0, c0 = time.perf_counter(), time.process_time()
            outs[k] = sync(fn())
            times[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return {k: (_stats(times[k], cpu[k]), outs[k]) for k in fns}


def _baseline_frft2(commit):
    """frft2 (chirp, scalar order) of `commit`'s jaxbokeh/fourier/_chirp.py, or None."""
    import subprocess
    import types

    import jax.numpy as jnp

    path = "jaxbokeh/fourier/_chirp.py"
    got = subprocess.run(["git", "-C", str(common.ROOT), "show", f"{commit}:{path}"],
                         capture_output=True, text=True)  # fmt: skip
    if got.returncode != 0:
        common.log(f"baseline {commit}: {got.stderr.strip()} (skipped)")
        return None
    mod = types.ModuleType(f"baseline_chirp_{commit}")
    exec(compile(got.stdout, f"{commit}:{path}", "exec"), mod.__dict__)

    def frft2(x, a):
        a = jnp.asarray(a)  # tables in the wider of the data's real dtype and the order's
        real = jnp.real(jnp.zeros((), x.dtype)).dtype
        floating = jnp.issubdtype(a.dtype, jnp.floating)
        a = a.astype(max(real, a.dtype, key=lambda d: d.itemsize) if floating else real)
        out = jnp.swapaxes(mod.chirp_frft(x, a), -1, -2)
        return jnp.swapaxes(mod.chirp_frft(out, a), -1, -2)

    return frft2


def _problem(n, alpha):
    import jax.numpy as jnp

    from jaxbokeh.fourier import centred_grid, closed_forms as cf

    x = centred_grid(n, jnp.float64)
    fy, fx = (cf.gaussian(x, *g) for g in GAUSS)
    ry, rx = (cf.gaussian_frft(x, alpha, *g) for g in GAUSS)
    img = np.asarray(fy)[:, None] * np.asarray(fx)[None, :]
    ref = np.asarray(ry)[:, None] * np.asarray(rx)[None, :]
    return img.astype(np.complex64), ref


def _rel(a, ref):
    a = np.asarray(a, np.complex128)
    return float(np.linalg.norm(a - ref) / np.linalg.norm(ref))


def _chirp_variants(x, a, baseline):
    """The chirp forward (one device, the default), on every host device, and the
    baseline commit's (one device)."""
    import jax

    from jaxbokeh.fourier import frft2

    ndev = jax.local_device_count()
    fns = {"chirp": jax.jit(lambda x, a: frft2(x, a))}
    if ndev > 1:
        fns[f"chirp, devices={ndev}"] = jax.jit(lambda x, a: frft2(x, a, devices=None))
    old = _baseline_frft2(baseline) if baseline else None
    if old is not None:
        fns[f"chirp @ {baseline}"] = jax.jit(old)
    return {k: (lambda f=f: f(x, a)) for k, f in fns.items()}


def bench_jax(n, alpha, methods, dense_max, repeats, log, baseline=None):
    import jax
    import jax.numpy as jnp

    from jaxbokeh.fourier import frft2

    img, ref = _problem(n, alpha)
    x = jnp.asarray(img)
    a = jnp.float32(alpha)
    w = jnp.asarray(np.linspace(0.5, 1.5, n * n).reshape(n, n), jnp.float32)
    ndev = jax.local_device_count()
    rows = []
    for m in methods:
        if m != "chirp" and n > dense_max:
            continue
        fwd = jax.jit(lambda x, a, m=m: frft2(x, a, method=m))
        loss = lambda x, a, m=m: jnp.sum(w * jnp.abs(frft2(x, a, method=m)) ** 2)  # noqa: E731
        grad = jax.jit(jax.grad(loss, argnums=(0, 1)))
        if m == "chirp":
            timed = _alternated(_chirp_variants(x, a, baseline), repeats, jax.block_until_ready)
            for k, (t, out) in timed.items():
                dev = ndev if k.startswith("chirp, devices") else 1
                rows.append(dict(engine="jaxbokeh", method=k, n=n, mode="forward",
                                 devices=dev, rel_l2=_rel(out, ref), **t))  # fmt: skip
                log(f"{n:5d} {k:18s} fwd {t['median_ms']:9.2f} ms (min {t['min_ms']:.2f},"
                    f" CPU {t['cpu_median_ms']:.2f})  rel L2 {rows[-1]['rel_l2']:.2e}")  # fmt: skip
            t_f = timed["chirp"][0]
        else:
            t_f, out = _timed(lambda f=fwd: f(x, a), repeats, jax.block_until_ready)
            rows.append(dict(engine="jaxbokeh", method=m, n=n, mode="forward", devices=1,
                             rel_l2=_rel(out, ref), **t_f))  # fmt: skip
        t_g, _ = _timed(lambda g=grad: g(x, a), max(repeats // 2, 2), jax.block_until_ready)
        rows.append(dict(engine="jaxbokeh", method=m, n=n, mode="grad", devices=1,
                         rel_l2=None, **t_g))  # fmt: skip
        log(f"{n:5d} {m:7s} fwd {t_f['median_ms']:9.2f} ms  grad {t_g['median_ms']:9.2f} ms")
    return rows


def _torch_frft():
    try:
        import torch
        from torch_frft.frft_module import frft
    except ImportError:
        return None
    return torch, frft


def bench_torch(n, alpha, repeats, log):
    found = _torch_frft()
    if found is None:
        return []
    torch, frft = found
    img, ref = _problem(n, alpha)
    x = torch.from_numpy(img)
    with torch.no_grad():
        t_f, out = _timed(lambda: frft(frft(x, alpha, dim=-1), alpha, dim=-2), repeats, lambda o: o)
    threads = torch.get_num_threads()
    rows = [dict(engine="torch-frft", method="frft dim -1, -2", n=n, mode="forward",
                 devices=threads, rel_l2=_rel(out.numpy(), ref), **t_f)]  # fmt: skip
    xg = x.clone().requires_grad_(True)
    ag = torch.tensor(alpha, requires_grad=True)
    wt = torch.from_numpy(np.linspace(0.5, 1.5, n * n).reshape(n, n).astype(np.float32))

    def step():
        loss = torch.sum(wt * torch.abs(frft(frft(xg, ag, dim=-1), ag, dim=-2)) ** 2)
        return torch.autograd.grad(loss, (xg, ag))

    t_g, _ = _timed(step, max(repeats // 2, 2), lambda o: o)
    rows.append(dict(engine="torch-frft", method="frft dim -1, -2", n=n, mode="grad",
                     devices=threads, rel_l2=None, **t_g))  # fmt: skip
    log(f"{n:5d} torch   fwd {t_f['median_ms']:9.2f} ms  grad {t_g['median_ms']:9.2f} ms"
        f"  rel L2 {rows[0]['rel_l2']:.2e}")  # fmt: skip
    return rows


def _meta(run, have_torch):
    cfg = run.config
    meta = run.metadata(
        load_average=common.load_average(), alpha=cfg["alpha"], dtype="complex64",
        repeats=cfg["repeats"], input="separable generalized Gaussian " + repr(GAUSS),
        cpu_devices=cfg["cpu_devices"], baseline=cfg["baseline"],
    )  # fmt: skip
    meta["date"] = meta["date_utc"]
    if have_torch:
        meta["torch"] = importlib.metadata.version("torch")
        meta["torch_frft"] = importlib.metadata.version("torch-frft")
        import torch

        meta["torch_threads"] = torch.get_num_threads()
    return meta


def _markdown(res) -> str:
    m = res["meta"]
    torch_note = (
        f"torch {m['torch']} ({m['torch_threads']} threads), torch-frft {m['torch_frft']} "
        "(same input, same process)"
        if "torch" in m
        else "torch-frft not installed: its rows are skipped"
    )
    base = (
        f"; `chirp @ {m['baseline']}`: that commit's chirp FrFT, timed in alternation with "
        "the current one" if m.get("baseline") else ""
    )  # fmt: skip
    lines = [
        "# jaxbokeh FrFT benchmark (experiments/bench_frft.py)",
        "",
        f"{m['date']}; jax {m['jax']} on {len(m['devices'])} host devices "
        f"({m['cpu_count']} CPU cores, load average {m['load_average']:.1f} at start, "
        f"{m['load_average_end']:.1f} at end); {torch_note}. frft2 of an N x N complex64 "
        f"{m['input']} at alpha = {m['alpha']}; median and min of {m['repeats']} warm runs "
        "(grad: half as many), compile = first call minus median. grad: d/dx and d/dalpha of "
        "sum(w |F^a x|^2). rel L2: forward output vs the closed form. devices: host devices "
        f"used (torch: threads){base}. CPU ms: median CPU time of the process per call (the "
        "chirp variants; on one device about the wall time of an idle machine). The machine "
        "is shared: compare rows of one N (the chirp variants ran call by call in turn), "
        "not runs.",
        "",
        "| N | engine | method | devices | mode | median ms | min ms | CPU ms | compile s "
        "| rel L2 |",
        "|---:|---|---|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in res["rows"]:
        err = "" if r["rel_l2"] is None else f"{r['rel_l2']:.2e}"
        cpu = f"{r['cpu_median_ms']:.2f}" if "cpu_median_ms" in r else ""
        lines.append(f"| {r['n']} | {r['engine']} | {r['method']} | {r.get('devices', '')} | "
                     f"{r['mode']} | {r['median_ms']:.2f} | {r.get('min_ms', float('nan')):.2f} | "
                     f"{cpu} | {r['compile_s']:.2f} | {err} |")  # fmt: skip
    sizes = sorted({r["n"] for r in res["rows"]})
    speed = [s for s in (_ratio(res["rows"], n) for n in sizes) if s]
    if speed:
        lines += ["", "torch-frft median / jaxbokeh chirp median (forward): " + ", ".join(speed)]
    gain = [s for s in (_gain(res["rows"], n) for n in sizes) if s]
    if gain:
        lines += [
            "",
            "chirp forward, median (min; CPU) ms, and median / chirp's: " + "; ".join(gain),
        ]
    return "\n".join(lines) + "\n"


def _gain(rows, n):
    fwd = {r["method"]: r for r in rows if r["n"] == n and r["mode"] == "forward"
           and r["method"].startswith("chirp")}  # fmt: skip
    if len(fwd) < 2:
        return None
    now = fwd["chirp"]
    parts = [f"{k} {r['median_ms']:.1f} ({r['min_ms']:.1f}; CPU {r['cpu_median_ms']:.1f}), "
             f"{r['median_ms'] / now['median_ms']:.2f}x"
             for k, r in fwd.items() if k != "chirp"]  # fmt: skip
    return (f"N={n}: chirp {now['median_ms']:.1f} ({now['min_ms']:.1f}; CPU "
            f"{now['cpu_median_ms']:.1f}) against " + ", ".join(parts))  # fmt: skip


def _ratio(rows, n):
    pick = {(r["engine"], r["mode"]): r for r in rows if r["n"] == n and r["method"] in
            ("chirp", "frft dim -1, -2")}  # fmt: skip
    if ("torch-frft", "forward") not in pick or ("jaxbokeh", "forward") not in pick:
        return None
    t, j = pick[("torch-frft", "forward")], pick[("jaxbokeh", "forward")]
    return f"N={n}: {t['median_ms'] / j['median_ms']:.1f}x"


def block_sweep(n, repeats, log) -> list[dict]:
    """`frft` along the last axis of an n x n complex64 array at alpha 0.15 for several
    row-block sizes (`frft(..., block_elems=)`; n x n: the whole array at once)."""
    import jax
    import jax.numpy as jnp

    from jaxbokeh.fourier import frft

    x = jnp.asarray(_problem(n, 0.15)[0])
    rows = []
    for elems in (n, 4096, 8192, 16384, 65536, n * n):
        t, _ = _timed(lambda e=elems: frft(x, 0.15, block_elems=e), repeats,
                      jax.block_until_ready)  # fmt: skip
        rows.append(dict(n=n, block_elems=elems, **t))
        log(f"{n:5d} block {elems:8d} samples  {t['median_ms']:8.2f} ms (one axis)")
    return rows


def _isolated(run) -> list[dict]:
    """Each size in a fresh process (same config otherwise). In one process the 1024^2
    chirp timings after the 512^2 dense and torch runs were 1.6x slower (87-137 ms against
    59-83 ms alone): that measured the allocator state those runs leave, not the FrFT."""
    import subprocess
    import sys
    import tempfile

    import yaml

    rows = []
    for n in run.config["sizes"]:
        with tempfile.TemporaryDirectory() as tmp:
            child = dict(run.config, sizes=[n], rows_only=True, out_dir=tmp)
            path = pathlib.Path(tmp) / "child.yaml"
            path.write_text(yaml.safe_dump(child))
            subprocess.run([sys.executable, __file__, str(path)], check=True)
            rows += json.loads((pathlib.Path(tmp) / "rows.json").read_text())
    return rows


def main(argv=None):
    run = common.start("bench_frft", DEFAULTS, argv, __doc__)
    cfg = run.config
    have_torch = cfg["torch"] and _torch_frft() is not None
    if cfg["block_sweep"]:
        sweep = [r for n in cfg["sizes"] for r in block_sweep(n, cfg["repeats"], common.log)]
        run.write_json("bench_frft_blocks.json", dict(rows=sweep, meta=run.metadata()))
        return sweep
    res = dict(meta=_meta(run, have_torch), rows=[])
    if cfg["rows_only"] or not cfg["isolate"] or len(cfg["sizes"]) == 1:
        for n in cfg["sizes"]:
            res["rows"] += bench_jax(n, cfg["alpha"], cfg["methods"], cfg["dense_max"],
                                     cfg["repeats"], common.log, cfg["baseline"])  # fmt: skip
            if have_torch and n <= cfg["torch_max"]:
                res["rows"] += bench_torch(n, cfg["alpha"], cfg["repeats"], common.log)
        if cfg["rows_only"]:  # a child of the run below: rows only
            run.write_json("rows.json", res["rows"])
            return res
    else:
        res["rows"] = _isolated(run)
    res["meta"]["load_average_end"] = common.load_average()
    run.write_json("bench_frft.json", res)
    run.write_markdown("bench_frft.md", _markdown(res))
    common.log(_markdown(res))
    return res


if __name__ == "__main__":
    main()
