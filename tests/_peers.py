"""The peer tracers (Optiland, ray-optics) in tests: present under CI, optional elsewhere.

Both come with the README's test command (the `test` extra, plus ray-optics and
opticalglass with --no-deps), so under CI (`CI` set, as `.ci/run` runs) a missing peer is a
failure and the validation can never be skipped silently; in a development venv without
them the tests that need one skip, saying which and how to install it. The adapters
themselves are `jaxbokeh.study.optiland_peer` and `jaxbokeh.study.rayoptics_peer` (shared
with the experiments; they import their peer lazily).
"""

from __future__ import annotations

import os

import pytest

RAYOPTICS = "ray-optics is not installed (README test command: pip install --no-deps rayoptics)"
OPTILAND = "Optiland is not installed (the `test` extra brings it)"


def require(module: str, why: str):
    """Import a peer; skip where it is missing, except under CI, where that fails."""
    if os.environ.get("CI"):
        try:
            return __import__(module)
        except ImportError as e:
            pytest.fail(f"{why}: {e}")
    return pytest.importorskip(module, reason=why)


def optiland_peer():
    """The Optiland adapter (`jaxbokeh.study.optiland_peer`), once Optiland imports."""
    require("optiland", OPTILAND)
    from jaxbokeh.study import optiland_peer

    return optiland_peer


def rayoptics_peer():
    """The ray-optics adapter (`jaxbokeh.study.rayoptics_peer`), once ray-optics imports."""
    require("rayoptics", RAYOPTICS)
    from jaxbokeh.study import rayoptics_peer

    return rayoptics_peer
