"""Lazy package namespaces (PEP 562): a public name is imported on first use.

A package lists its public names once, as ordinary imports under `if TYPE_CHECKING:` (read
by type checkers, by tests/test_imports.py's layering checks, and here, from the package's
own source, at import time); `attach` turns them into a module `__getattr__` and `__dir__`.
`import jaxbokeh` then costs no JAX start-up: `jaxbokeh --help` needs only argparse.
No third-party import here.
"""

from __future__ import annotations

import ast
import importlib
import pathlib
import sys
import types

__all__ = ["attach", "lazy_names"]


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def lazy_names(source: str) -> dict[str, tuple[str, str]]:
    """{public name: (module, attribute)} from the `from M import a as b` statements of the
    top-level `if TYPE_CHECKING:` blocks of a module's source."""
    names: dict[str, tuple[str, str]] = {}
    for node in ast.parse(source).body:
        if not (isinstance(node, ast.If) and _is_type_checking(node.test)):
            continue
        for stmt in node.body:
            if not isinstance(stmt, ast.ImportFrom) or stmt.level or stmt.module is None:
                raise ValueError("a lazy namespace holds only absolute `from M import x`")
            for alias in stmt.names:
                names[alias.asname or alias.name] = (stmt.module, alias.name)
    return names


class _Shadowing(types.ModuleType):
    """A package where a public name is also a subpackage's (`jaxbokeh.trace`, the function,
    and `jaxbokeh.trace`, the package): importing the subpackage must not rebind the name
    (an eager `from jaxbokeh.trace import trace` left the function there)."""

    _shadowed: frozenset[str] = frozenset()

    def __setattr__(self, name: str, value) -> None:
        if name in self._shadowed and isinstance(value, types.ModuleType):
            return  # the import system's `setattr(parent, child, module)`
        super().__setattr__(name, value)


def attach(package: str, file: str):
    """`(__getattr__, __dir__)` for the package `package` whose `__init__.py` is `file`:
    each name of its `if TYPE_CHECKING:` imports is imported on first access (and cached in
    the package's namespace); a subpackage or submodule name imports it, as an eager
    package would have."""
    names = lazy_names(pathlib.Path(file).read_text(encoding="utf-8"))
    here = pathlib.Path(file).parent
    shadowed = frozenset(n for n in names if (here / n).is_dir() or (here / f"{n}.py").is_file())
    if shadowed:
        module = sys.modules[package]
        module.__class__ = type("_Shadowing", (_Shadowing,), {"_shadowed": shadowed})

    def __getattr__(name: str):
        module = importlib.import_module(package)
        if name in names:
            source, attr = names[name]
            owner = importlib.import_module(source)
            try:
                value = getattr(owner, attr)
            except AttributeError:  # `from pkg import submodule`
                value = importlib.import_module(f"{source}.{attr}")
        elif not name.startswith("__"):
            try:
                value = importlib.import_module(f"{package}.{name}")
            except ModuleNotFoundError as e:
                if e.name != f"{package}.{name}":
                    raise
                raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        setattr(module, name, value)
        return value

    def __dir__() -> list[str]:
        module = importlib.import_module(package)
        return sorted(set(vars(module)) | set(names))

    return __getattr__, __dir__
