"""Using every CPU core: XLA:CPU runs one fused kernel at a time on one thread, so the
tracer shards rays across host devices instead. This must be set before JAX starts."""

from __future__ import annotations

import os

__all__ = ["use_cpu_cores"]

_FLAG = "--xla_force_host_platform_device_count"


def use_cpu_cores(n: int | None = None) -> int:
    """Ask XLA for `n` host devices (default: all cores) so traces run on every core.

    Call before anything initialises JAX's backends (first array, `jax.devices()`).
    Returns the number of CPU devices JAX reports afterwards (1 if it was too late).
    """
    n = n or os.cpu_count() or 1
    flags = os.environ.get("XLA_FLAGS", "")
    if _FLAG not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} {_FLAG}={n}".strip()
    import jax

    return len(jax.devices("cpu"))
