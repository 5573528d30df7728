"""Fixed-iteration bracketing root finders for ray-surface intersection.

A solver is an equinox Module of hyper-parameters (optimistix style). `solve(fn, a, b,
fa, fb)` takes a bracket [a, b] with fa = fn(a) <= 0 <= fb = fn(b) elementwise over rays
and runs a *fixed* number of iterations (jit- and GPU-friendly, no data-dependent loop).
The tracer calls it under `stop_gradient` and differentiates one Newton step at the
returned root instead (implicit-function theorem), see `jaxbokeh.trace`.

False position (regula falsi; Joo et al. 2016, Eq. 5):

    c = a - f(a) (b - a) / (f(b) - f(a)),   keep the sub-interval whose ends differ in sign.

The Illinois variant halves the function value kept at an end that survives two steps in
a row, which restores superlinear convergence when plain false position stalls at one end.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

__all__ = ["AbstractBracketSolver", "Bisection", "FalsePosition"]


def _secant_point(a, b, fa, fb):
    den = fb - fa
    ok = den != 0
    c = a - fa * (b - a) / jnp.where(ok, den, 1)
    lo, hi = jnp.minimum(a, b), jnp.maximum(a, b)
    return jnp.where(ok, jnp.clip(c, lo, hi), 0.5 * (a + b))


class AbstractBracketSolver(eqx.Module):
    """Interface: a fixed number of iterations inside a sign-changing bracket."""

    iterations: eqx.AbstractVar[int]

    def solve(self, fn, a, b, fa, fb):
        raise NotImplementedError


class FalsePosition(AbstractBracketSolver):
    """Regula falsi with a fixed iteration count (optionally the Illinois modification).

    Returns the last point where f was evaluated (the tracer's Newton step at that point
    then reuses the evaluation), or the secant point of the bracket if `iterations = 0`.
    """

    iterations: int = eqx.field(static=True, default=3)
    illinois: bool = eqx.field(static=True, default=False)

    def solve(self, fn, a, b, fa, fb):
        side = jnp.zeros(jnp.shape(fa), jnp.int8)
        c = _secant_point(a, b, fa, fb)
        for _ in range(self.iterations):
            c = _secant_point(a, b, fa, fb)
            fc = fn(c)
            left = fc * fa > 0  # the root is in [c, b]: replace a
            if self.illinois:
                fb = jnp.where(left & (side == 1), 0.5 * fb, fb)
                fa = jnp.where(~left & (side == -1), 0.5 * fa, fa)
                side = jnp.where(left, 1, -1).astype(jnp.int8)
            a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
            b, fb = jnp.where(left, b, c), jnp.where(left, fb, fc)
        return c


class Bisection(AbstractBracketSolver):
    """Bisection with a fixed iteration count: halves the bracket each step.

    Returns the secant point of the final bracket (one more evaluation for the tracer).
    """

    iterations: int = eqx.field(static=True, default=20)

    def solve(self, fn, a, b, fa, fb):
        for _ in range(self.iterations):
            c = 0.5 * (a + b)
            fc = fn(c)
            left = fc * fa > 0
            a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
            b, fb = jnp.where(left, b, c), jnp.where(left, fb, fc)
        return _secant_point(a, b, fa, fb)
