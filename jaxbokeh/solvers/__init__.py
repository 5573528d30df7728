"""Fixed-iteration root finders and the proxy surfaces that bracket them.

May import: jaxbokeh._arrays, jaxbokeh.surfaces (and jax, equinox, jaxtyping, numpy).
"""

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
