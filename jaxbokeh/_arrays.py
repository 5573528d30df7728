"""Small array helpers shared by the pure-numerics packages: the one home of the double-where
square root and division (NaN-safe values and gradients, equinox `docs/api/debug.md`), of the
floating-leaf cast of a pytree, and of parameter and coordinate coercion."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, PyTree

__all__ = ["as_leaf", "cast_floating", "coords", "safe_div", "safe_sqrt"]


def as_leaf(value) -> Array:
    """A parameter as an array; integers become floats (they must be differentiable)."""
    a = jnp.asarray(value)
    return a if jnp.issubdtype(a.dtype, jnp.floating) else a.astype(float)


def coords(x, y):
    """(x, y) as one floating dtype, broadcast together; that dtype is the computation's."""
    x, y = jnp.asarray(x), jnp.asarray(y)
    dtype = jnp.result_type(x, y)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    x, y = jnp.broadcast_arrays(x.astype(dtype), y.astype(dtype))
    return x, y, dtype


def cast_floating(tree: PyTree, dtype) -> PyTree:
    """`tree` with every real floating array leaf cast to `dtype`; integer, boolean and
    complex leaves, keys and non-array leaves are left as they are."""

    def cast(x):
        if eqx.is_array(x) and jnp.issubdtype(x.dtype, jnp.floating):
            return x.astype(dtype)
        return x

    return jax.tree_util.tree_map(cast, tree)


def safe_sqrt(a):
    """sqrt(a) for a > 0, 0 elsewhere, with a zero (not infinite or NaN) derivative there."""
    ok = a > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, a, 1)), 0)


def safe_div(num, den, ok=None, fill=0):
    """num / den where `ok` (default: den != 0), `fill` elsewhere; finite gradients there.

    The double where: den is replaced by 1 before the division where it is not `ok`, so
    neither the value nor its derivative is ever inf or NaN.
    """
    if ok is None:
        ok = den != 0
    return jnp.where(ok, num / jnp.where(ok, den, 1), fill)
