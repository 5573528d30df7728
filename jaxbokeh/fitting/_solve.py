"""One solver run on a residual function, step by step: optimistix least squares
(Levenberg-Marquardt, Gauss-Newton, Dogleg) or minimisation (BFGS on 0.5 sum r^2), and
jaxopt L-BFGS-B for direct box constraints.

The solvers' own `init` / `step` / `terminate` are called from a host loop (each jitted
once per problem and reused over starts) rather than `optimistix.least_squares`, so each
step can be reported (progress), its loss recorded, and the last finite state kept when
the loss or the iterate stops being finite ("diverged") or the step budget is spent
("max_steps"); "converged" is the solver's own termination test with a successful
result."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
import jaxopt
import numpy as np
import optimistix as optx

__all__ = ["Run", "Solver", "make_solver"]

_LEAST_SQUARES = {
    "levenberg_marquardt": optx.LevenbergMarquardt,
    "gauss_newton": optx.GaussNewton,
    "dogleg": optx.Dogleg,
}


@dataclasses.dataclass(frozen=True)
class Run:
    """The outcome of one run: the last finite iterate `y`, the loss after each step,
    why it stopped ("converged", "max_steps", "diverged") and the wall time."""

    y: np.ndarray
    loss: tuple[float, ...]
    reason: str
    seconds: float

    @property
    def converged(self) -> bool:
        return self.reason == "converged"

    @property
    def final_loss(self) -> float:
        return self.loss[-1] if self.loss else math.inf


def _loss_of(state):
    info = state.f_info
    if hasattr(info, "residual"):
        return 0.5 * jnp.sum(info.residual**2)
    return info.f


class Solver:
    """A solver bound to one residual function `fn(y, args) -> (m,)` (y: (n,) internal
    variables); `bounds` (lower, upper) arrays are used by "lbfgsb" only."""

    def __init__(self, name, fn, n_residuals, dtype, *, rtol, atol, bounds=None):
        self.name = name
        self.bounds = bounds
        tags = frozenset()
        if name == "lbfgsb":
            # optimistix has no box-constrained solver: its bounded problems go through a
            # smooth reparameterisation (as the other solvers here do), which can never
            # put a parameter exactly on a bound nor treat the bound as active; L-BFGS-B
            # projects onto the box and keeps active bounds, which is the point when a
            # parameter is expected at its physical limit (a ring amplitude at 0).
            loss = lambda y, a: 0.5 * jnp.sum(fn(y, a) ** 2)  # noqa: E731
            self._opt = jaxopt.LBFGSB(fun=loss, maxiter=1 << 30, tol=atol)
            self._init = jax.jit(self._opt.init_state)
            self._update = jax.jit(self._opt.update)
            return
        if name == "bfgs":
            solver = optx.BFGS(rtol=rtol, atol=atol)
            f = lambda y, a: (0.5 * jnp.sum(fn(y, a) ** 2), None)  # noqa: E731
            f_struct = jax.ShapeDtypeStruct((), dtype)
        else:
            solver = _LEAST_SQUARES[name](rtol=rtol, atol=atol)
            f = lambda y, a: (fn(y, a), None)  # noqa: E731
            f_struct = jax.ShapeDtypeStruct((n_residuals,), dtype)

        @eqx.filter_jit
        def init(y, args):
            return solver.init(f, y, args, {}, f_struct, None, tags)

        @eqx.filter_jit
        def step(y, state, args):
            y2, state2, _ = solver.step(f, y, args, {}, state, tags)
            done, result = solver.terminate(f, y2, args, {}, state2, tags)
            ok = result == optx.RESULTS.successful
            return y2, state2, done, ok, _loss_of(state2)

        self._init, self._step = init, step

    def run(self, y0, args, max_steps: int, progress: Callable | None = None, **info) -> Run:
        """Up to `max_steps` steps from `y0`; `progress(dict(**info, step, loss,
        step_norm))` after each."""
        t0 = time.perf_counter()
        y = jnp.asarray(y0)
        losses: list[float] = []
        reason = "max_steps"
        if self.name == "lbfgsb":
            state = self._init(y, self.bounds, args)
        else:
            state = self._init(y, args)
        for k in range(int(max_steps)):
            if self.name == "lbfgsb":
                y2, state = self._update(y, state, self.bounds, args)
                loss, done, ok = state.value, state.error <= self._opt.tol, True
            else:
                y2, state, done, ok, loss = self._step(y, state, args)
            loss = float(loss)
            if not (math.isfinite(loss) and bool(jnp.all(jnp.isfinite(y2)))):
                reason = "diverged"
                break
            norm = float(jnp.linalg.norm(y2 - y))
            y = y2
            losses.append(loss)
            if progress is not None:
                progress(dict(info, step=k + 1, loss=loss, step_norm=norm))
            if bool(done):
                reason = "converged" if bool(ok) else "diverged"
                break
        return Run(np.asarray(y), tuple(losses), reason, time.perf_counter() - t0)


def make_solver(name, fn, n_residuals, dtype, *, rtol, atol, bounds=None) -> Solver:
    """A `Solver` for `name` (`jaxbokeh.fitting.SOLVERS`)."""
    return Solver(name, fn, n_residuals, dtype, rtol=rtol, atol=atol, bounds=bounds)
