"""Test configuration: float64 enabled with strict dtype promotion (numbers are checked in
x64; float32 tests ask for float32 explicitly), and a derandomized hypothesis profile."""

import os
import pathlib

import jax
import pytest
from hypothesis import HealthCheck, settings

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")

settings.register_profile(
    "ci",
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=200, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

ROOT = pathlib.Path(__file__).resolve().parent.parent
LENS_DIR = ROOT / "configs" / "lenses"


@pytest.fixture(scope="session")
def lens_dir():
    return LENS_DIR


@pytest.fixture(autouse=True, scope="module")
def _free_compiled_code():
    """Drop JAX's compiled executables after each test module.

    XLA:CPU keeps the machine code of every program compiled in the process; the full
    suite compiles thousands, and late in the run an LLVM compile segfaulted (code memory
    exhausted, as `experiments/solver_stress.py` hit before it cleared caches between
    configurations). Modules rarely share compiled shapes, so little is recompiled.
    """
    yield
    jax.clear_caches()


@pytest.fixture(autouse=True, scope="session")
def _cache_in_tmp(tmp_path_factory):
    """Point jaxbokeh's user cache (tuned iteration counts) at a session temp folder, for this
    process and the subprocesses the tests start: the suite never writes ~/.cache."""
    old = os.environ.get("JAXBOKEH_CACHE_DIR")
    os.environ["JAXBOKEH_CACHE_DIR"] = str(tmp_path_factory.mktemp("jaxbokeh_cache"))
    yield
    if old is None:
        os.environ.pop("JAXBOKEH_CACHE_DIR", None)
    else:
        os.environ["JAXBOKEH_CACHE_DIR"] = old


SLOW_LIST = pathlib.Path(__file__).with_name("slow_tests.txt")


def _slow_ids() -> set[str]:
    lines = SLOW_LIST.read_text().splitlines()
    return {line.split("#")[0].strip() for line in lines if line.split("#")[0].strip()}


def pytest_collection_modifyitems(config, items):
    """Mark the tests listed in slow_tests.txt slow (by node id, or by function for all its
    parameters); with the whole suite collected, every entry must match a test."""
    slow = _slow_ids()
    matched = set()
    for item in items:
        for key in (item.nodeid, item.nodeid.split("[")[0]):
            if key in slow:
                item.add_marker(pytest.mark.slow)
                matched.add(key)
    whole = {str(pathlib.Path(a).resolve()) for a in config.args} <= {
        str(ROOT / "tests"),
        str(ROOT),
    }
    if whole and not config.option.keyword and slow - matched:
        raise pytest.UsageError(
            f"{SLOW_LIST}: entries that match no test: {', '.join(sorted(slow - matched))}"
        )
