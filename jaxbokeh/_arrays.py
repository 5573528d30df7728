"""Small array helpers shared by the pure-numerics packages (apertures, grinder)."""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array

__all__ = ["as_leaf", "coords", "safe_sqrt"]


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


def safe_sqrt(a):
    """sqrt(a) for a >= 0 with a zero (not infinite) derivative at a = 0."""
    ok = a > 0
    return jnp.where(ok, jnp.sqrt(jnp.where(ok, a, 1)), 0)
