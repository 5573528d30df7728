"""Layering: the pure numerics packages (surfaces, solvers, lens, trace) do no file I/O.

They must not import yaml, pathlib, matplotlib, jaxbokeh.io or jaxbokeh.cli, nor read or
write files (open(), Path.read_text(), np.load(), ...). Checked on the source with `ast`,
without importing anything, so lazy imports inside functions are caught too. Imports under
`if TYPE_CHECKING:` are not executed and are allowed.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "jaxbokeh"
NUMERICS = ("surfaces", "solvers", "lens", "trace")
# numerics packages planned by the style guide (shared/docs/STYLE.md): checked once they exist
LATER = ("glass", "grinder", "render", "fourier", "spectral", "effects", "fitting")

FORBIDDEN_MODULES = ("yaml", "pathlib", "matplotlib", "jaxbokeh.io", "jaxbokeh.cli")
FILE_METHODS = {"read_text", "read_bytes", "write_text", "write_bytes", "tofile"}
NUMPY_FILE_FUNCTIONS = {
    "load",
    "loadtxt",
    "genfromtxt",
    "fromfile",
    "save",
    "savez",
    "savez_compressed",
    "savetxt",
}

KNOWN: set[tuple[str, str]] = set()  # none: lens/_build.py imports Prescription only for typing


def _modules(package: str) -> list[pathlib.Path]:
    return sorted((PACKAGE / package).rglob("*.py"))


def _module_name(path: pathlib.Path, root: pathlib.Path) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _walk(node: ast.AST):
    """ast.walk, minus the bodies of `if TYPE_CHECKING:` blocks."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and _is_type_checking(child.test):
            for sub in child.orelse:
                yield sub
                yield from _walk(sub)
            continue
        yield child
        yield from _walk(child)


def _imported(node: ast.AST, module: str, is_package: bool) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom):
        if node.level:  # relative: resolve against this module's package
            base = module.split(".")
            base = base[: len(base) - node.level + (1 if is_package else 0)]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module or ""
        return [target] + [f"{target}.{a.name}" for a in node.names]
    if isinstance(node, ast.Call):  # importlib.import_module("yaml"), __import__("yaml")
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
        if name in {"import_module", "__import__"} and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                return [arg.value]
    return []


def _violations(path: pathlib.Path, root: pathlib.Path = ROOT) -> set[tuple[str, str]]:
    rel = path.relative_to(root).as_posix()
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=rel)
    module, is_package = _module_name(path, root), path.name == "__init__.py"
    found = set()
    for node in _walk(tree):
        for name in _imported(node, module, is_package):
            for bad in FORBIDDEN_MODULES:
                if name == bad or name.startswith(bad + "."):
                    found.add((rel, f"imports {name}" if "." in bad else f"imports {bad}"))
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id == "open":
                found.add((rel, "calls open()"))
            elif isinstance(f, ast.Attribute) and f.attr in FILE_METHODS:
                found.add((rel, f"calls .{f.attr}()"))
            elif (
                isinstance(f, ast.Attribute)
                and f.attr in NUMPY_FILE_FUNCTIONS
                and isinstance(f.value, ast.Name)
                and f.value.id in {"np", "numpy", "jnp"}
            ):
                found.add((rel, f"calls {f.value.id}.{f.attr}()"))
    # `from jaxbokeh.io._prescription import X` is reported once, as the module
    return {
        v
        for v in found
        if not any(v[0] == w[0] and v[1].startswith(w[1] + ".") for w in found if w != v)
    }


ALL = [p for pkg in NUMERICS + LATER if (PACKAGE / pkg).is_dir() for p in _modules(pkg)]


def test_numerics_modules_exist():
    assert {p.parent.name for p in ALL} >= set(NUMERICS)
    assert len(ALL) >= 12


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_numerics_module_does_no_file_io(path):
    new = _violations(path) - KNOWN
    assert not new, f"file I/O in a pure numerics module: {sorted(new)}"


# the checker itself


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("import yaml", {"imports yaml"}),
        ("def f():\n    import yaml.constructor", {"imports yaml"}),
        ("from pathlib import Path", {"imports pathlib"}),
        ("import matplotlib.pyplot as plt", {"imports matplotlib"}),
        ("from jaxbokeh.io import load_lens", {"imports jaxbokeh.io"}),
        ("from jaxbokeh import io", {"imports jaxbokeh.io"}),
        ("from jaxbokeh.cli import main", {"imports jaxbokeh.cli"}),
        ("from ..io._prescription import Prescription", {"imports jaxbokeh.io._prescription"}),
        ("from .. import cli", {"imports jaxbokeh.cli"}),
        ("import importlib\nm = importlib.import_module('yaml')", {"imports yaml"}),
        ("text = open('f').read()", {"calls open()"}),
        ("def f(p):\n    return p.read_text()", {"calls .read_text()"}),
        ("import numpy as np\nx = np.loadtxt('a.csv')", {"calls np.loadtxt()"}),
        ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import yaml\n", set()),
        (
            "import typing\nif typing.TYPE_CHECKING:\n    import yaml\nelse:\n    import pathlib",
            {"imports pathlib"},
        ),
        ("from jaxbokeh.surfaces import sag\nfrom . import _sag\nimport jax.numpy as jnp", set()),
        ("from jaxbokeh.iox import thing\nimport yamlish", set()),
    ],
)
def test_checker(tmp_path, source, expected):
    fake = tmp_path / "jaxbokeh" / "lens" / "m.py"  # module jaxbokeh.lens.m
    fake.parent.mkdir(parents=True)
    fake.write_text(source)
    assert {what for _, what in _violations(fake, root=tmp_path)} == expected
