"""The experiments' one shared helper: config, x64, timing, run metadata, JSON and markdown.

Every script runs as `python experiments/NAME.py [CONFIG] [--out DIR]` and begins with
`start(NAME, DEFAULTS)`, which

* reads CONFIG (default `configs/experiments/NAME.yaml`) with jaxbokeh's bounded YAML
  reader: every key must be one of the script's `DEFAULTS` (keys named in `blocks` are
  checked one level down too), a key whose default is `REQUIRED` must be given, and every
  problem is reported at once, `file: key: value: why`;
* asks XLA for host devices (`cpu_devices`, where the script has that key) and sets
  `jax_enable_x64` (`x64`) once, before any JAX array exists;
* returns a `Run`: the config, where outputs go (`out_dir`, or `--out DIR`), and the
  metadata, JSON and markdown writers.

Shipped configs live in `configs/experiments/`, tiny ones for smoke runs (seconds; they
write under `build/smoke/`) in `configs/experiments/smoke/`.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import importlib.metadata
import json
import math
import os
import pathlib
import platform
import statistics
import subprocess
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from jaxbokeh.io import InputError, read_yaml, show_value

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIG_DIR = ROOT / "configs" / "experiments"
LENS_DIR = ROOT / "configs" / "lenses"
BOKEH_DIR = ROOT / "configs" / "bokeh"
STRESS_DIR = ROOT / "configs" / "stress"
REQUIRED = object()  # a DEFAULTS value that the config must give


class ConfigError(InputError):
    """An experiment config that cannot be used; lists every problem, one per line."""

    def __init__(self, source: str, problems: Sequence[str]):
        self.source, self.problems = source, list(problems)
        super().__init__("\n".join(f"{source}: {p}" for p in self.problems))


# ---- configs ------------------------------------------------------------------------------


def _check(data: Any, defaults: Mapping, where: str, problems: list[str]) -> dict:
    if not isinstance(data, Mapping):
        problems.append(f"{where or '<top>'}: {show_value(data)}: expected a mapping of keys")
        return dict(defaults)
    for key, value in data.items():
        if key not in defaults:
            known = ", ".join(sorted(map(str, defaults)))
            problems.append(f"{where}{key}: {show_value(value)}: unknown key (known: {known})")
    for key, value in defaults.items():
        if value is REQUIRED and key not in data:
            problems.append(f"{where}{key}: missing (required)")
    return {**defaults, **data}


def load_config(path, defaults: Mapping, blocks: Iterable[str] = ()) -> dict:
    """The config at `path` over `defaults`; raise `ConfigError` listing every problem.

    Keys in `blocks` have a mapping as default whose own keys are checked (and filled) the
    same way; other mapping values (per-lens overrides, method tables) are taken as given.
    """
    source = str(path)
    doc = read_yaml(path, source)
    problems = list(doc.duplicates)
    cfg = _check({} if doc.data is None else doc.data, defaults, "", problems)
    for key in blocks:
        cfg[key] = _check(cfg[key], defaults[key], f"{key}.", problems)
    if problems:
        raise ConfigError(source, problems)
    return cfg


def check_block(data, defaults: Mapping, where: str, source) -> dict:
    """One block of a config (a list entry, a nested mapping) over `defaults`, checked as
    `load_config` checks the top level; raise `ConfigError`."""
    problems: list[str] = []
    out = _check(data, defaults, f"{where}.", problems)
    if problems:
        raise ConfigError(str(source), problems)
    return out


# ---- timing -------------------------------------------------------------------------------


def load_average() -> float:
    """The host's 1-minute load average (other work on the host skews every timing)."""
    return os.getloadavg()[0]


@dataclasses.dataclass(frozen=True)
class Timing:
    """Wall times (s) of one call and `repeats` more, and the load average around them."""

    first_s: float
    runs_s: tuple[float, ...]
    load_start: float
    load_end: float

    @property
    def median_s(self) -> float:
        return statistics.median(self.runs_s)

    @property
    def min_s(self) -> float:
        return min(self.runs_s)

    @property
    def compile_s(self) -> float:
        """First call minus the median of the later ones (tracing and compiling)."""
        return max(self.first_s - self.median_s, 0.0)

    def as_dict(self, scale: float = 1.0, unit: str = "s") -> dict:
        return {
            f"median_{unit}": scale * self.median_s,
            f"min_{unit}": scale * self.min_s,
            f"runs_{unit}": [scale * t for t in self.runs_s],
            "first_call_s": self.first_s,
            "compile_s": self.compile_s,
            "load_avg": [self.load_start, self.load_end],
        }


def _block(out):
    import jax

    return jax.block_until_ready(out)


def timed(fn: Callable[[], Any], repeats: int, sync: Callable[[Any], Any] = _block):
    """Call `fn` once, then `repeats` more times, each waited for with `sync` (default
    `jax.block_until_ready`); returns (`Timing`, the last output)."""
    load0, times, out = load_average(), [], None
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        out = sync(fn())
        times.append(time.perf_counter() - t0)
    return Timing(times[0], tuple(times[1:]), load0, load_average()), out


# ---- metadata -----------------------------------------------------------------------------


def _cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit() -> str | None:
    """HEAD of the checkout the scripts run from (`+dirty` with uncommitted changes)."""
    try:
        run = lambda *a: subprocess.run(  # noqa: E731
            ["git", *a], cwd=ROOT, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        head = run("rev-parse", "HEAD")
        return head + ("+dirty" if run("status", "--porcelain", "--untracked-files=no") else "")
    except (OSError, subprocess.SubprocessError):
        return None


def metadata(**extra) -> dict:
    """Date, git commit, versions, CPU, cores, devices, x64 and load average of this run."""
    import jax
    import numpy as np

    import jaxbokeh

    return dict(
        date_utc=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        git_commit=git_commit(), jaxbokeh=jaxbokeh.__version__, jax=jax.__version__,
        jaxlib=importlib.metadata.version("jaxlib"), numpy=np.__version__,
        python=platform.python_version(), machine=platform.machine(), cpu=_cpu_model(),
        cpu_count=os.cpu_count(), devices=[str(d) for d in jax.devices()],
        platform=jax.default_backend(), x64=bool(jax.config.jax_enable_x64),
        xla_flags=os.environ.get("XLA_FLAGS", ""), load_avg=list(os.getloadavg()),
        **extra,
    )  # fmt: skip


# ---- outputs ------------------------------------------------------------------------------


def _plain(x):
    """JSON-ready: non-finite floats as strings, NumPy scalars and arrays as Python."""
    if isinstance(x, float):
        return x if math.isfinite(x) else str(x)
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, pathlib.PurePath):
        return str(x)
    if hasattr(x, "tolist"):  # numpy scalar or array
        return _plain(x.tolist())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _plain(dataclasses.asdict(x))
    return x


def write_json(path, data) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_plain(data), indent=1) + "\n")
    return path


def write_markdown(path, lines: str | Sequence[str]) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = lines if isinstance(lines, str) else "\n".join(lines)
    path.write_text(text.rstrip("\n") + "\n")
    return path


def table(columns: Sequence[str], rows: Iterable[Sequence[Any]], right: int = 0) -> list[str]:
    """Markdown table lines; the last `right` columns are right-aligned."""
    align = ["---"] * (len(columns) - right) + ["---:"] * right
    out = ["| " + " | ".join(columns) + " |", "|" + "|".join(align) + "|"]
    return out + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]


# ---- the run ------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of an experiment: its config and where its outputs go."""

    name: str
    config_path: pathlib.Path
    config: dict
    out_dir: pathlib.Path
    started: float  # time.perf_counter() at start

    def path(self, filename: str) -> pathlib.Path:
        return self.out_dir / filename

    def seconds(self) -> float:
        return time.perf_counter() - self.started

    def metadata(self, **extra) -> dict:
        return metadata(config_file=_shown(self.config_path), runtime_s=self.seconds(), **extra)

    def write_json(self, filename: str, data) -> pathlib.Path:
        return write_json(self.path(filename), data)

    def write_markdown(self, filename: str, lines) -> pathlib.Path:
        return write_markdown(self.path(filename), lines)


def _shown(path: pathlib.Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _setup_jax(cfg: Mapping) -> None:
    if cfg.get("cpu_devices", 1) != 1:  # before JAX starts its backends
        import jaxbokeh as jb

        jb.use_cpu_cores(cfg["cpu_devices"] or None)
    if cfg.get("x64"):
        import jax

        jax.config.update("jax_enable_x64", True)


def start(name: str, defaults: Mapping, argv=None, doc: str | None = None,
          blocks: Iterable[str] = ()) -> Run:  # fmt: skip
    """Parse `[CONFIG] [--out DIR]`, read the config, set up JAX; see the module docstring."""
    ap = argparse.ArgumentParser(
        prog=f"experiments/{name}.py", description=(doc or "").strip().split("\n")[0]
    )
    default = CONFIG_DIR / f"{name}.yaml"
    ap.add_argument("config", nargs="?", type=pathlib.Path, default=default,
                    help=f"experiment config (default: {_shown(default)})")  # fmt: skip
    ap.add_argument("--out", type=pathlib.Path, default=None,
                    help="directory for the outputs (default: the config's out_dir)")  # fmt: skip
    args = ap.parse_args(argv)
    cfg = load_config(args.config, {"out_dir": "figures", **defaults}, blocks)
    _setup_jax(cfg)
    out = args.out if args.out is not None else ROOT / cfg["out_dir"]
    return Run(name, args.config, cfg, out, time.perf_counter())


def lens_file(name: str) -> pathlib.Path:
    """A shipped prescription by file stem."""
    return LENS_DIR / f"{name}.yaml"


def lens_names(which="all") -> list[str]:
    """File stems in configs/lenses: 'all', 'aspheric' (those with an aspheric surface),
    or the given list."""
    if not isinstance(which, str):
        return list(which)
    stems = sorted(p.stem for p in LENS_DIR.glob("*.yaml"))
    if which == "all":
        return stems
    if which == "aspheric":
        import jaxbokeh as jb

        return [
            s
            for s in stems
            if any(x.is_aspheric for x in jb.load_prescription(lens_file(s)).surfaces)
        ]  # noqa: E501
    raise ValueError(f"lenses: {which!r}: expected 'all', 'aspheric' or a list of file stems")


def load_stress_set(path, max_rays: int | None = None) -> dict:
    """The root finders' stress set (`configs/stress/stress_set.yaml`; its blocks are
    `jaxbokeh.study.STRESS_SET_KEYS`), optionally with at most `max_rays` rays per family
    (and 60 x as many double-crossing candidates)."""
    from jaxbokeh.study import STRESS_SET_KEYS

    spec = load_config(ROOT / path, dict.fromkeys(STRESS_SET_KEYS, REQUIRED))
    if max_rays is not None:
        for fam in spec["families"].values():
            fam["rays"] = min(fam["rays"], max_rays)
            if "candidates" in fam:
                fam["candidates"] = min(fam["candidates"], 60 * max_rays)
    return spec


def stress_prescriptions(spec) -> dict:
    """The stress set's lenses (file stems in configs/stress) as `Prescription`s."""
    import jaxbokeh as jb

    return {n: jb.load_prescription(STRESS_DIR / f"{n}.yaml") for n in spec["lenses"]}


def render(scene, rays: int | None = None):
    """`jaxbokeh.render_scene` timed: (image as a NumPy array, RenderInfo, seconds)."""
    import jax
    import numpy as np

    import jaxbokeh as jb

    t0 = time.perf_counter()
    image, info = jb.render_scene(scene, rays)
    image = np.asarray(jax.block_until_ready(image))
    return image, info, time.perf_counter() - t0


def log(line: str = "") -> None:
    print(line, flush=True)
