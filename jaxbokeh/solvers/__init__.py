"""Fixed-iteration root finders and the proxy surfaces that bracket them."""

from jaxbokeh.solvers._false_position import AbstractBracketSolver, Bisection, FalsePosition
from jaxbokeh.solvers._proxy import Proxy, build_proxy

__all__ = ["AbstractBracketSolver", "Bisection", "FalsePosition", "Proxy", "build_proxy"]
