"""What a fit is asked to do (`FitSpec`: free parameters, observation model, solver,
schedule) and what it returns (`FitResult`): plain frozen dataclasses, validated on
construction with errors that name the key and the value (the fit config reader adds the
file). Host-side only: nothing here is traced."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

import numpy as np

__all__ = [
    "FIT",
    "NUISANCE",
    "RESPONSES",
    "SOLVERS",
    "FitResult",
    "FitSpec",
    "FreeParameter",
    "ObservationSpec",
    "Stage",
]

FIT = "fit"  # an observation value given as "fit" is a free nuisance parameter
# the nuisance parameters under their own names (params.json, FitResult.values)
NUISANCE = ("exposure", "background", "shift_x_px", "shift_y_px", "rotation_deg", "scale",
            "blur_px")  # fmt: skip
RESPONSES = ("linear", "srgb", "gamma")
SOLVERS = ("levenberg_marquardt", "gauss_newton", "dogleg", "bfgs", "lbfgsb")


def _finite(key: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{key}: expected a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{key}: expected a finite number, got {v!r}")
    return f


@dataclasses.dataclass(frozen=True)
class FreeParameter:
    """One free parameter: a scene path (`jaxbokeh.scene.parameter_paths`) or a nuisance
    name (`NUISANCE`), its initial value, optional bounds (low < high; the fit maps an
    unbounded internal variable onto them smoothly) and an optional prior (for the
    posteriors of issue 5: a mapping such as {"normal": [mu, sigma]}; unused by `fit`).
    Scalars only: a vector leaf is fitted element by element (`path[k]`)."""

    path: str
    init: float
    bounds: tuple[float, float] | None = None
    prior: dict[str, Any] | None = None

    def __post_init__(self):
        key = f"free[{self.path}]"
        object.__setattr__(self, "init", _finite(f"{key}.init", self.init))
        if self.bounds is not None:
            b = self.bounds
            if not isinstance(b, list | tuple) or len(b) != 2:
                raise ValueError(f"{key}.bounds: expected [low, high], got {b!r}")
            lo, hi = _finite(f"{key}.bounds", b[0]), _finite(f"{key}.bounds", b[1])
            if not lo < hi:
                raise ValueError(f"{key}.bounds: low must be below high, got [{lo:g}, {hi:g}]")
            if not lo < self.init < hi:
                raise ValueError(
                    f"{key}.init: {self.init:g} is outside its bounds ({lo:g}, {hi:g})"
                )
            object.__setattr__(self, "bounds", (lo, hi))


@dataclasses.dataclass(frozen=True)
class ObservationSpec:
    """The camera between the render and the target. Each of `exposure` (gain on the
    render's energy per pixel), `background` (additive level, target units before the
    response), `shift_px` (dx, dy: target px, +x right, +y down), `rotation_deg`
    (counter-clockwise about the target centre), `scale` (target px per render px beyond
    the pitch ratio) and `blur_px` (Gaussian sigma, target px) is a fixed number or "fit"
    (`FIT`). `response`: how the target encodes linear light ("linear", "srgb", or
    "gamma" with `gamma`). `clip`: target values at or above it are saturated and masked
    out of the fit (None: `max(target)` if that value is reached by at least 0.1% of the
    pixels, else no mask). `gain`, `read_noise`: the Poisson-Gaussian noise model in
    target units (variance = gain * signal + read_noise^2); None: estimated from the
    target's background."""

    exposure: float | str = FIT
    background: float | str = FIT
    shift_px: tuple[float, float] | str = (0.0, 0.0)
    rotation_deg: float | str = 0.0
    scale: float | str = 1.0
    blur_px: float | str = 0.0
    response: Literal["linear", "srgb", "gamma"] = "linear"
    gamma: float = 2.2
    clip: float | None = None
    gain: float | None = None
    read_noise: float | None = None

    def __post_init__(self):
        for name in ("exposure", "background", "rotation_deg", "scale", "blur_px"):
            v = getattr(self, name)
            if v != FIT:
                object.__setattr__(self, name, _finite(f"observation.{name}", v))
        s = self.shift_px
        if s != FIT:
            if not isinstance(s, list | tuple) or len(s) != 2:
                raise ValueError(f"observation.shift: expected 'fit' or [dx, dy], got {s!r}")
            object.__setattr__(self, "shift_px", tuple(_finite("observation.shift", v) for v in s))
        if self.response not in RESPONSES:
            raise ValueError(
                f"target.response: expected one of {', '.join(RESPONSES)}, got {self.response!r}"
            )
        g = _finite("target.gamma", self.gamma)
        if g <= 0:
            raise ValueError(f"target.gamma: must be > 0, got {self.gamma!r}")
        object.__setattr__(self, "gamma", g)
        for name in ("clip", "gain", "read_noise"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, _finite(f"observation.{name}", v))

    def free_names(self) -> tuple[str, ...]:
        """The nuisance names (`NUISANCE`) this spec leaves free, in `NUISANCE` order."""
        out = []
        for name in ("exposure", "background"):
            if getattr(self, name) == FIT:
                out.append(name)
        if self.shift_px == FIT:
            out += ["shift_x_px", "shift_y_px"]
        for name in ("rotation_deg", "scale", "blur_px"):
            if getattr(self, name) == FIT:
                out.append(name)
        return tuple(out)


@dataclasses.dataclass(frozen=True)
class Stage:
    """One step of the coarse-to-fine schedule: the render's entrance grid side `rays`,
    the target binned by `bin` (an integer factor; 1 = full resolution) and at most
    `max_steps` solver steps."""

    rays: int
    bin: int = 1
    max_steps: int = 50


@dataclasses.dataclass(frozen=True)
class FitSpec:
    """A whole fit: `free` parameters (scene paths and nuisance names), the `observation`
    model, the `solver` (`SOLVERS`), its tolerances, the coarse-to-fine `schedule`
    (default: one stage at the scene's rays), `starts` (multi-start: the best of this many
    starts, the first at the given inits, the others drawn within +-`spread` (relative)
    of them, inside the bounds), and `seed` for those draws. Nuisance parameters left
    "fit" in `observation` but not listed in `free` are initialised from the image."""

    free: tuple[FreeParameter, ...]
    observation: ObservationSpec = ObservationSpec()
    solver: str = "levenberg_marquardt"
    rtol: float = 1e-6
    atol: float = 1e-8
    schedule: tuple[Stage, ...] = ()
    starts: int = 1
    spread: float = 0.3
    seed: int = 0

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver: expected one of {', '.join(SOLVERS)}, got {self.solver!r}")
        seen = set()
        for p in self.free:
            if p.path in seen:
                raise ValueError(f"free: {p.path!r} is listed twice")
            seen.add(p.path)
        if isinstance(self.starts, bool) or not isinstance(self.starts, int) or self.starts < 1:
            raise ValueError(f"starts: expected an integer >= 1, got {self.starts!r}")


@dataclasses.dataclass(frozen=True)
class FitResult:
    """The outcome of a fit (host NumPy values, never NaN: a parameter whose error the
    Gauss-Newton matrix cannot give has stderr inf and is named in `degenerate`).

    values / stderr: every fitted name (scene paths and nuisance names) -> float;
    fixed: the nuisance values that were held fixed (fitted ones start from `init`);
    names, correlation: the order of the fitted names and their correlation matrix;
    converged, reason: whether the solver met its tolerance, and why it stopped;
    steps: solver steps over all stages; loss: the loss (0.5 sum r^2) after each step;
    chi2_dof, ssim: sum r^2 / (unmasked pixels - free parameters), SSIM of model vs
    target (scikit-image); rank, condition, degenerate: of the Gauss-Newton matrix J^T J
    at the solution, with the near-null combinations as (eigenvalue, {name: weight});
    model, residual, mask: images on the target grid (target units; residual =
    (target - model) / sigma, 0 where masked); scene: the fitted `Scene`;
    seconds: wall time; history: per stage, {"rays", "bin", "steps", "loss", "seconds",
    "reason"}; init: the start value of every fitted name (given, or from the image);
    noise: the noise model used for the weights (`NoiseEstimate`)."""

    values: dict[str, float]
    stderr: dict[str, float]
    fixed: dict[str, float]
    names: tuple[str, ...]
    correlation: np.ndarray
    converged: bool
    reason: str
    steps: int
    loss: tuple[float, ...]
    chi2_dof: float
    ssim: float
    rank: int
    condition: float
    degenerate: tuple[tuple[float, dict[str, float]], ...]
    model: np.ndarray
    residual: np.ndarray
    mask: np.ndarray
    scene: Any
    seconds: float
    history: tuple[dict[str, Any], ...] = ()
    init: dict[str, float] = dataclasses.field(default_factory=dict)
    noise: Any = None
