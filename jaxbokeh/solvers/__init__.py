"""Fixed-iteration root finders and the proxy surfaces that bracket them.

May import: jaxbokeh._arrays, jaxbokeh.surfaces (and jax, equinox, jaxtyping, numpy).

Names are imported on first use (`jaxbokeh._lazy`): the NumPy parts need no JAX.
"""

from typing import TYPE_CHECKING

from jaxbokeh._lazy import attach

if TYPE_CHECKING:
    from jaxbokeh.solvers._false_position import (
        SOLVERS,
        UNROLL_MAX,
        AbstractBracketSolver,
        AbstractRootSolver,
        AndersonBjorck,
        Bisection,
        FalsePosition,
        Illinois,
        Newton,
        make_solver,
    )
    from jaxbokeh.solvers._proxy import Proxy, build_proxy

__getattr__, __dir__ = attach(__name__, __file__)

__all__ = [
    "SOLVERS",
    "UNROLL_MAX",
    "AbstractBracketSolver",
    "AbstractRootSolver",
    "AndersonBjorck",
    "Bisection",
    "FalsePosition",
    "Illinois",
    "Newton",
    "Proxy",
    "build_proxy",
    "make_solver",
]
