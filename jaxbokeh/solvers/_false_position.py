"""Fixed-iteration root finders for ray-surface intersection, behind one interface.

A solver is an equinox Module of hyper-parameters (optimistix style) with a *static*
iteration count (jit- and GPU-friendly, no data-dependent loop). The tracer calls

    solver.solve(fn, a, b, fa, fb, dfn=..., s_vertex=...)

under `stop_gradient`, per ray: `fn(s)` is f = z(s) - sag(r(s)) along the ray, `dfn(s)`
returns (f, df/ds), [a, b] is the proxy bracket with fa = fn(a) <= 0 <= fb = fn(b) where
the ray is bracketed, and `s_vertex` is where the ray meets the vertex tangent plane.
One Newton step at the returned point then carries the derivative (implicit-function
theorem), see `jaxbokeh.trace`. Solvers that need no bracket (`needs_bracket = False`)
leave rays that miss the proxies to their own convergence test.

- False position (regula falsi; Joo et al. 2016, Eq. 5):
  c = a - f(a) (b - a) / (f(b) - f(a)), keep the sub-interval whose ends differ in sign.
- Illinois and Anderson-Bjorck: when the same end survives twice, its function value is
  scaled down (by 1/2, or by 1 - f(c)/f(b) [Anderson & Bjorck 1973]) so the secant point
  moves past the stalled end: superlinear instead of linear convergence.
- Bisection: halve the bracket; a certified error of width / 2^k.
- Newton: s <- s - f/f' from the vertex plane (no bracket: may diverge, pick the wrong
  root, or leave the conic's domain) or from the secant point of the bracket.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp

from jaxbokeh._arrays import safe_div

__all__ = [
    "AbstractBracketSolver",
    "AndersonBjorck",
    "Bisection",
    "FalsePosition",
    "Illinois",
    "Newton",
    "SOLVERS",
    "make_solver",
]


def _secant_point(a, b, fa, fb):
    den = fb - fa
    ok = den != 0
    c = a - fa * (b - a) / jnp.where(ok, den, 1)
    lo, hi = jnp.minimum(a, b), jnp.maximum(a, b)
    return jnp.where(ok, jnp.clip(c, lo, hi), 0.5 * (a + b))


class AbstractBracketSolver(eqx.Module):
    """Interface: a fixed number of iterations; see the module docstring."""

    iterations: eqx.AbstractVar[int]
    needs_bracket: ClassVar[bool] = True

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        raise NotImplementedError

    def with_iterations(self, k: int) -> AbstractBracketSolver:
        """The same method with `k` iterations."""
        return dataclasses.replace(self, iterations=k)


class FalsePosition(AbstractBracketSolver):
    """Regula falsi with a fixed iteration count (optionally the Illinois modification).

    Returns the last point where f was evaluated (the tracer's Newton step at that point
    then reuses the evaluation), or the secant point of the bracket if `iterations = 0`.
    """

    iterations: int = eqx.field(static=True, default=3)
    illinois: bool = eqx.field(static=True, default=False)

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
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


def Illinois(iterations: int = 3) -> FalsePosition:  # noqa: N802 (a solver constructor)
    """False position with the Illinois modification."""
    return FalsePosition(iterations, illinois=True)


class AndersonBjorck(AbstractBracketSolver):
    """False position with the Anderson-Bjorck scaling of a stalled end's value.

    Keeps a sign-changing bracket; when the new point lands on the same side as the last
    one, the value kept at the other end is multiplied by m = 1 - f(c)/f(old) (1/2 if
    m <= 0). Returns the last evaluated point.
    """

    iterations: int = eqx.field(static=True, default=3)

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        c = _secant_point(a, b, fa, fb)
        side = jnp.zeros(jnp.shape(fa), jnp.int8)
        for _ in range(self.iterations):
            c = _secant_point(a, b, fa, fb)
            fc = fn(c)
            left = fc * fa > 0  # c replaces a (f(a) and f(c) have the same sign)
            # scale the value kept at the end that survives a second time in a row
            m_b = 1 - fc / jnp.where(fa != 0, fa, 1)  # c replaced a again: scale f(b)
            m_a = 1 - fc / jnp.where(fb != 0, fb, 1)  # c replaced b again: scale f(a)
            m_b = jnp.where(m_b > 0, m_b, 0.5)
            m_a = jnp.where(m_a > 0, m_a, 0.5)
            fb = jnp.where(left & (side == 1), m_b * fb, fb)
            fa = jnp.where(~left & (side == -1), m_a * fa, fa)
            side = jnp.where(left, 1, -1).astype(jnp.int8)
            a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
            b, fb = jnp.where(left, b, c), jnp.where(left, fb, fc)
        return c


class Bisection(AbstractBracketSolver):
    """Bisection with a fixed iteration count: halves the bracket each step.

    Returns the secant point of the final bracket (one more evaluation for the tracer).
    """

    iterations: int = eqx.field(static=True, default=20)

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        for _ in range(self.iterations):
            c = 0.5 * (a + b)
            fc = fn(c)
            left = fc * fa > 0
            a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
            b, fb = jnp.where(left, b, c), jnp.where(left, fb, fc)
        return _secant_point(a, b, fa, fb)


class Newton(AbstractBracketSolver):
    """Plain Newton iterations s <- s - f / f' (unsafeguarded, as peers use it).

    `start="vertex"`: from the ray's crossing of the vertex tangent plane, no bracket (the
    classic method: can diverge, converge to the far root or step beyond the conic's
    domain); `start="bracket"`: from the secant point of the proxy bracket.
    """

    iterations: int = eqx.field(static=True, default=4)
    start: str = eqx.field(static=True, default="vertex")

    @property
    def needs_bracket(self) -> bool:  # type: ignore[override]
        return self.start == "bracket"

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        if self.start == "vertex":
            s = s_vertex
        elif self.start == "bracket":
            s = _secant_point(a, b, fa, fb)
        else:
            raise ValueError(f"Newton start must be 'vertex' or 'bracket', got {self.start!r}")
        for _ in range(self.iterations):
            f, df = dfn(s)
            s = s - safe_div(f, df)
        return s


SOLVERS = {
    "false_position": lambda k: FalsePosition(k),
    "illinois": lambda k: FalsePosition(k, illinois=True),
    "anderson_bjorck": lambda k: AndersonBjorck(k),
    "bisection": lambda k: Bisection(k),
    "newton_vertex": lambda k: Newton(k, start="vertex"),
    "newton_bracket": lambda k: Newton(k, start="bracket"),
}


def make_solver(name: str, iterations: int) -> AbstractBracketSolver:
    """A solver by name (`SOLVERS`) with `iterations` fixed iterations."""
    if name not in SOLVERS:
        raise ValueError(f"unknown solver {name!r} (known: {', '.join(SOLVERS)})")
    if not (isinstance(iterations, int) and iterations >= 0):
        raise ValueError(f"iterations must be an integer >= 0, got {iterations!r}")
    return SOLVERS[name](iterations)
