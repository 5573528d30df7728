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

Structure (optimistix `_solver/bisection.py`): every solver is a final subclass of
`AbstractRootSolver` with three small pieces, `init` (the state from the bracket),
`step` (one iteration, one evaluation of f) and `point` (the answer the state holds);
`solve` runs `iterations` steps. A few steps are unrolled as Python code (as fast as it
gets, and the numbers the tracer has always given); more run in a `lax.scan`, `unroll`
steps per trip, so compile time no longer grows with the count (`unroll` below).
"""

from __future__ import annotations

import abc
import dataclasses
from typing import Any, ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from jaxbokeh._arrays import safe_div

__all__ = [
    "UNROLL_MAX",
    "AbstractBracketSolver",
    "AbstractRootSolver",
    "AndersonBjorck",
    "Bisection",
    "FalsePosition",
    "Illinois",
    "Newton",
    "SOLVERS",
    "make_solver",
]

UNROLL_MAX = 8  # `unroll=None`: counts up to this are unrolled as Python code, more rolled


def _secant_point(a, b, fa, fb):
    den = fb - fa
    ok = den != 0
    c = a - fa * (b - a) / jnp.where(ok, den, 1)
    lo, hi = jnp.minimum(a, b), jnp.maximum(a, b)
    return jnp.where(ok, jnp.clip(c, lo, hi), 0.5 * (a + b))


def _keep_sign(state_a, state_b, c, fc, left):
    """The sub-bracket whose ends differ in sign: c replaces a where `left`, else b."""
    (a, fa), (b, fb) = state_a, state_b
    a, fa = jnp.where(left, c, a), jnp.where(left, fc, fa)
    b, fb = jnp.where(left, b, c), jnp.where(left, fb, fc)
    return a, b, fa, fb


def _sided_init(a, b, fa, fb):
    """Bracket, the side (-1: b, 1: a, 0: none yet) the last point replaced, secant point."""
    return a, b, fa, fb, jnp.zeros(jnp.shape(fa), jnp.int8), _secant_point(a, b, fa, fb)


def _scaled_step(fn, state, scales):
    """A false-position step that multiplies the value kept at the end that survives a
    second time in a row by `scales(fa, fb, fc)` = (m_b, m_a) (Illinois, Anderson-Bjorck)."""
    a, b, fa, fb, side, _ = state
    c = _secant_point(a, b, fa, fb)
    fc = fn(c)
    left = fc * fa > 0  # c replaces a (f(a) and f(c) have the same sign)
    m_b, m_a = scales(fa, fb, fc)
    fb = jnp.where(left & (side == 1), m_b * fb, fb)  # c replaced a again: scale f(b)
    fa = jnp.where(~left & (side == -1), m_a * fa, fa)  # c replaced b again: scale f(a)
    side = jnp.where(left, 1, -1).astype(jnp.int8)
    return (*_keep_sign((a, fa), (b, fb), c, fc, left), side, c)


def _anderson_bjorck_scales(fa, fb, fc):
    m_b = 1 - fc / jnp.where(fa != 0, fa, 1)
    m_a = 1 - fc / jnp.where(fb != 0, fb, 1)
    return jnp.where(m_b > 0, m_b, 0.5), jnp.where(m_a > 0, m_a, 0.5)


class AbstractRootSolver(eqx.Module):
    """A fixed-iteration root finder of f on [a, b] (see the module docstring).

    Subclasses (final) give `iterations` and `unroll` fields and `needs_bracket`, and
    implement `init`, `step` and `point`. `unroll`: None (default) runs up to `UNROLL_MAX`
    iterations as straight-line code and more in a `lax.scan` of one step per trip; True
    always unrolls fully; False or 1 always rolls; an integer k > 1 runs k steps per trip.
    """

    iterations: eqx.AbstractVar[int]
    unroll: eqx.AbstractVar[int | bool | None]

    @property
    @abc.abstractmethod
    def needs_bracket(self) -> bool:
        """Whether f(a) <= 0 <= f(b) is needed (False: rays that miss the proxies are left
        to the tracer's convergence test)."""

    @abc.abstractmethod
    def init(self, fn, a, b, fa, fb, dfn, s_vertex) -> Any:
        """The state before the first iteration."""

    @abc.abstractmethod
    def step(self, fn, dfn, state) -> Any:
        """One iteration (one evaluation of `fn` or `dfn`)."""

    @abc.abstractmethod
    def point(self, state):
        """The root estimate `state` holds (what `solve` returns)."""

    def _unrolled(self) -> bool:
        if self.unroll is None:
            return self.iterations <= UNROLL_MAX
        return self.unroll is True

    def _run(self, state, fn, dfn, record: bool):
        """`iterations` steps from `state`; with `record`, also every step's point, stacked."""
        n = self.iterations
        if self._unrolled():
            seen = []
            for _ in range(n):
                state = self.step(fn, dfn, state)
                if record:
                    seen.append(self.point(state))
            return state, (jnp.stack(seen) if record else None)

        def body(state, _):
            state = self.step(fn, dfn, state)
            return state, (self.point(state) if record else None)

        unroll = 1 if self.unroll in (None, False) else int(self.unroll)
        return jax.lax.scan(body, state, None, length=n, unroll=unroll)

    def solve(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        """The root estimate after `iterations` steps; `fn(s)` is f, `dfn(s)` is
        (f, df/ds), fa = fn(a), fb = fn(b), `s_vertex` a bracket-free start."""
        state = self.init(fn, a, b, fa, fb, dfn, s_vertex)
        return self.point(self._run(state, fn, dfn, record=False)[0])

    def iterates(self, fn, a, b, fa, fb, *, dfn=None, s_vertex=None):
        """Every iterate, stacked (iterations, ...): entry k - 1 is what
        `with_iterations(k).solve` returns, computed in one pass (`jaxbokeh.tune_lens`)."""
        if self.iterations < 1:
            raise ValueError(f"iterates needs iterations >= 1, got {self.iterations}")
        state = self.init(fn, a, b, fa, fb, dfn, s_vertex)
        return self._run(state, fn, dfn, record=True)[1]

    def with_iterations(self, k: int) -> AbstractRootSolver:
        """The same method with `k` iterations."""
        return dataclasses.replace(self, iterations=k)


AbstractBracketSolver = AbstractRootSolver  # the earlier name


class FalsePosition(AbstractRootSolver):
    """Regula falsi with a fixed iteration count.

    Returns the last point where f was evaluated (the tracer's Newton step at that point
    then reuses the evaluation), or the secant point of the bracket if `iterations = 0`.
    """

    iterations: int = eqx.field(static=True, default=3)
    unroll: int | bool | None = eqx.field(static=True, default=None)
    needs_bracket: ClassVar[bool] = True

    def init(self, fn, a, b, fa, fb, dfn, s_vertex):
        return a, b, fa, fb, _secant_point(a, b, fa, fb)

    def step(self, fn, dfn, state):
        a, b, fa, fb, _ = state
        c = _secant_point(a, b, fa, fb)
        fc = fn(c)
        left = fc * fa > 0  # the root is in [c, b]: replace a
        return (*_keep_sign((a, fa), (b, fb), c, fc, left), c)

    def point(self, state):
        return state[-1]


class Illinois(AbstractRootSolver):
    """False position with the Illinois modification: when the same end survives twice in
    a row, the function value kept at the other end is halved. Returns the last evaluated
    point (the bracket's secant point if `iterations = 0`)."""

    iterations: int = eqx.field(static=True, default=3)
    unroll: int | bool | None = eqx.field(static=True, default=None)
    needs_bracket: ClassVar[bool] = True

    def init(self, fn, a, b, fa, fb, dfn, s_vertex):
        return _sided_init(a, b, fa, fb)

    def step(self, fn, dfn, state):
        return _scaled_step(fn, state, lambda fa, fb, fc: (0.5, 0.5))

    def point(self, state):
        return state[-1]


class AndersonBjorck(AbstractRootSolver):
    """False position with the Anderson-Bjorck scaling of a stalled end's value.

    Keeps a sign-changing bracket; when the new point lands on the same side as the last
    one, the value kept at the other end is multiplied by m = 1 - f(c)/f(old) (1/2 if
    m <= 0). Returns the last evaluated point.
    """

    iterations: int = eqx.field(static=True, default=3)
    unroll: int | bool | None = eqx.field(static=True, default=None)
    needs_bracket: ClassVar[bool] = True

    def init(self, fn, a, b, fa, fb, dfn, s_vertex):
        return _sided_init(a, b, fa, fb)

    def step(self, fn, dfn, state):
        return _scaled_step(fn, state, _anderson_bjorck_scales)

    def point(self, state):
        return state[-1]


class Bisection(AbstractRootSolver):
    """Bisection with a fixed iteration count: halves the bracket each step.

    Returns the secant point of the final bracket (one more evaluation for the tracer).
    """

    iterations: int = eqx.field(static=True, default=20)
    unroll: int | bool | None = eqx.field(static=True, default=None)
    needs_bracket: ClassVar[bool] = True

    def init(self, fn, a, b, fa, fb, dfn, s_vertex):
        return a, b, fa, fb

    def step(self, fn, dfn, state):
        a, b, fa, fb = state
        c = 0.5 * (a + b)
        fc = fn(c)
        return _keep_sign((a, fa), (b, fb), c, fc, fc * fa > 0)

    def point(self, state):
        return _secant_point(*state)


NEWTON_STARTS = ("vertex", "bracket")


class Newton(AbstractRootSolver):
    """Plain Newton iterations s <- s - f / f' (unsafeguarded, as peers use it).

    `start="vertex"`: from the ray's crossing of the vertex tangent plane, no bracket (the
    classic method: can diverge, converge to the far root or step beyond the conic's
    domain); `start="bracket"`: from the secant point of the proxy bracket.
    """

    iterations: int = eqx.field(static=True, default=4)
    start: str = eqx.field(static=True, default="vertex")
    unroll: int | bool | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        if self.start not in NEWTON_STARTS:
            raise ValueError(f"Newton start must be 'vertex' or 'bracket', got {self.start!r}")

    @property
    def needs_bracket(self) -> bool:
        return self.start == "bracket"

    def init(self, fn, a, b, fa, fb, dfn, s_vertex):
        return s_vertex if self.start == "vertex" else _secant_point(a, b, fa, fb)

    def step(self, fn, dfn, s):
        f, df = dfn(s)
        return s - safe_div(f, df)

    def point(self, s):
        return s


SOLVERS = {
    "false_position": lambda k: FalsePosition(k),
    "illinois": lambda k: Illinois(k),
    "anderson_bjorck": lambda k: AndersonBjorck(k),
    "bisection": lambda k: Bisection(k),
    "newton_vertex": lambda k: Newton(k, start="vertex"),
    "newton_bracket": lambda k: Newton(k, start="bracket"),
}


def make_solver(name: str, iterations: int) -> AbstractRootSolver:
    """A solver by name (`SOLVERS`) with `iterations` fixed iterations."""
    if name not in SOLVERS:
        raise ValueError(f"unknown solver {name!r} (known: {', '.join(SOLVERS)})")
    if not (isinstance(iterations, int) and iterations >= 0):
        raise ValueError(f"iterations must be an integer >= 0, got {iterations!r}")
    return SOLVERS[name](iterations)
