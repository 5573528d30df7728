"""Layering, checked on the source with `ast`: nothing is imported, so lazy imports count too.

1. Pure numerics (NUMERICS, and LATER where it exists) do no file I/O and no printing: no yaml,
   pathlib, matplotlib, jaxbokeh.io or jaxbokeh.cli, no open(), Path.read_text(), np.load(),
   print(), sys.stdout. Imports under `if TYPE_CHECKING:` are not executed and are allowed here.
2. Floors: each package's docstring holds one paragraph
   `May import: jaxbokeh.a, jaxbokeh.b (and jax, numpy).`; the package imports no other jaxbokeh
   package and no other third-party module, and it may name only packages on floors below its
   own (FLOORS, bottom -> top). Type-only imports count here: they are dependencies too.
3. Public API (issue 14, item 4): experiments/, the CLI and the tests that run the CLI import no
   underscore module or name of jaxbokeh; no test or experiment loads a module by file path,
   and no experiment changes sys.path (it would put tests/ on it).
"""

from __future__ import annotations

import ast
import pathlib
import re
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "jaxbokeh"
NUMERICS = ("surfaces", "solvers", "lens", "trace", "glass", "grinder", "render", "fourier")
# pure packages of issue 14 (scene; study: what experiments and tests share) and the style
# guide (shared/docs/STYLE.md): checked once they exist
LATER = ("scene", "study", "spectral", "effects", "fitting")
# bottom -> top: a package may import only from floors below its own
FLOORS = (
    "_arrays",
    "glass",
    "surfaces",
    "solvers",
    "lens",
    "trace",
    "grinder",
    "render",
    "fourier",
    "scene",
    "fitting",
    "io",
    "cli",
    "study",  # imported by experiments/ and tests/ only
)

# stdlib-only infrastructure any package may import (the lazy namespaces of `__init__.py`)
EVERYWHERE = ("_lazy",)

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
PATH_LOADERS = {"spec_from_file_location", "SourceFileLoader", "run_path", "load_source"}

KNOWN: set[tuple[str, str]] = set()  # file I/O in numerics: none
# imports against the floors, each to be removed by issue 14 (a stale entry fails)
KNOWN_LAYERING: set[tuple[str, str]] = {
    # RenderConfig, for typing only: the config blocks scene is built from live in io
    ("jaxbokeh/scene/_build.py", "imports jaxbokeh.io"),
}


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
    """What `node` imports: the module first, then module.name for each `from` name."""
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
        name = _call_name(node)
        if name in {"import_module", "__import__"} and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                return [arg.value]
    return []


def _call_name(node: ast.Call) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")


def _parse(path: pathlib.Path, root: pathlib.Path):
    rel = path.relative_to(root).as_posix()
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=rel)
    return rel, tree, _module_name(path, root), path.name == "__init__.py"


def _prints(node: ast.AST) -> str | None:
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
        return "calls print()"
    if (
        isinstance(node, ast.Attribute)
        and node.attr in {"stdout", "stderr"}
        and isinstance(node.value, ast.Name)
        and node.value.id == "sys"
    ):
        return f"uses sys.{node.attr}"
    return None


def _file_call(node: ast.AST) -> str | None:
    if not isinstance(node, ast.Call):
        return None
    f = node.func
    if isinstance(f, ast.Name) and f.id == "open":
        return "calls open()"
    if isinstance(f, ast.Attribute) and f.attr in FILE_METHODS:
        return f"calls .{f.attr}()"
    if (
        isinstance(f, ast.Attribute)
        and f.attr in NUMPY_FILE_FUNCTIONS
        and isinstance(f.value, ast.Name)
        and f.value.id in {"np", "numpy", "jnp"}
    ):
        return f"calls {f.value.id}.{f.attr}()"
    return None


def _violations(path: pathlib.Path, root: pathlib.Path = ROOT) -> set[tuple[str, str]]:
    rel, tree, module, is_package = _parse(path, root)
    found = set()
    for node in _walk(tree):
        for name in _imported(node, module, is_package):
            for bad in FORBIDDEN_MODULES:
                if name == bad or name.startswith(bad + "."):
                    found.add((rel, f"imports {name}" if "." in bad else f"imports {bad}"))
        for what in (_file_call(node), _prints(node)):
            if what:
                found.add((rel, what))
    # `from jaxbokeh.io._prescription import X` is reported once, as the module
    return {
        v
        for v in found
        if not any(v[0] == w[0] and v[1].startswith(w[1] + ".") for w in found if w != v)
    }


PURE = [p for pkg in NUMERICS + LATER if (PACKAGE / pkg).is_dir() for p in _modules(pkg)]


def test_numerics_modules_exist():
    assert {p.parent.name for p in PURE} >= set(NUMERICS)
    assert len(PURE) >= 30


@pytest.mark.parametrize("path", PURE, ids=lambda p: p.relative_to(PACKAGE).as_posix())
def test_numerics_module_does_no_file_io(path):
    new = _violations(path) - KNOWN
    assert not new, f"file I/O or printing in a pure numerics module: {sorted(new)}"


# ----------------------------------------------------------------------------------------
# floors: the "May import:" line of each package's docstring

MAY_IMPORT = re.compile(r"May import: (?P<own>[^()]+?)(?: \(and (?P<third>[^()]+)\))?\.(\s|$)")
NOTHING = "no jaxbokeh module"


def _may_import(doc: str | None) -> tuple[set[str], set[str]]:
    """(jaxbokeh floors, third-party top-level modules) of the one `May import:` paragraph.

    The paragraph runs from `May import:` to the next blank line, lines joined: `May import:
    jaxbokeh.a, jaxbokeh.b (and jax, numpy).` or `May import: no jaxbokeh module (and jax).`,
    then free text.
    """
    paragraphs = [" ".join(p.split()) for p in re.split(r"\n\s*\n", doc or "")]
    lines = [p for p in paragraphs if p.startswith("May import:")]
    if len(lines) != 1:
        raise ValueError(f"{len(lines)} paragraphs start with 'May import:', expected 1")
    m = MAY_IMPORT.match(lines[0])
    if not m:
        raise ValueError(f"not 'May import: jaxbokeh.a, jaxbokeh.b (and x, y).': {lines[0]!r}")
    third = {t.strip() for t in (m["third"] or "").split(",") if t.strip()}
    if m["own"] == NOTHING:
        return set(), third
    own = [t.strip() for t in m["own"].split(",")]
    bad = [t for t in own if not re.fullmatch(r"jaxbokeh(\.\w+)?", t)]
    if bad:
        raise ValueError(f"not a jaxbokeh package: {bad} in {lines[0]!r}")
    # bare `jaxbokeh`: the top-level public API (floor "", above every package)
    return {t.removeprefix("jaxbokeh").removeprefix(".") for t in own}, third


def _top_imports(node: ast.AST, module: str, is_package: bool) -> list[str]:
    """The modules or names `node` imports: `from jaxbokeh import x` imports jaxbokeh.x."""
    names = _imported(node, module, is_package)
    if isinstance(node, ast.ImportFrom):
        return names[1:] if names[0] == "jaxbokeh" else names[:1]
    return names


def _layer_violations(
    path: pathlib.Path, allowed: set[str], third: set[str], root: pathlib.Path = ROOT
) -> set[tuple[str, str]]:
    """Imports of `path` (type-only ones too) outside its package, `allowed` and `third`."""
    rel, tree, module, is_package = _parse(path, root)
    own = module.split(".")[1] if "." in module else ""
    found = set()
    for node in ast.walk(tree):
        for name in _top_imports(node, module, is_package):
            parts = name.split(".")
            if parts[0] == "jaxbokeh":
                floor = parts[1] if len(parts) > 1 else ""
                if "" in allowed and floor not in FLOORS:  # a name of the top-level API
                    floor = ""
                if floor not in allowed | {own} | set(EVERYWHERE):
                    found.add((rel, "imports " + ".".join(parts[:2])))
            elif parts[0] not in sys.stdlib_module_names | third | {"__future__", ""}:
                found.add((rel, f"imports {parts[0]}"))
    return found


PACKAGES = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))


def _docstring(package: str) -> str | None:
    return ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text()))


def test_packages_exist():
    assert set(PACKAGES) >= set(NUMERICS) | {"io"}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_states_its_floor(package):
    assert package in FLOORS, f"jaxbokeh.{package}: add it to FLOORS ({FLOORS})"
    allowed, _ = _may_import(_docstring(package))
    below = set(FLOORS[: FLOORS.index(package)]) | ({""} if package == FLOORS[-1] else set())
    assert allowed <= below, f"jaxbokeh.{package} may import {sorted(allowed - below)}: not below"


@pytest.mark.parametrize("package", PACKAGES)
def test_package_imports_what_its_docstring_says(package):
    allowed, third = _may_import(_docstring(package))
    found = set().union(*(_layer_violations(p, allowed, third) for p in _modules(package)))
    new = found - KNOWN_LAYERING
    assert not new, f"jaxbokeh.{package} imports beyond its 'May import:' line: {sorted(new)}"


def test_known_layering_exceptions_are_still_real():
    found = set()
    for package in PACKAGES:
        allowed, third = _may_import(_docstring(package))
        found |= set().union(*(_layer_violations(p, allowed, third) for p in _modules(package)))
    stale = KNOWN_LAYERING - found
    assert not stale, f"fixed: remove from KNOWN_LAYERING: {sorted(stale)}"


def test_bottom_floor_imports_no_jaxbokeh():
    third = {"jax", "equinox", "jaxtyping", "numpy"}
    assert not _layer_violations(PACKAGE / "_arrays.py", set(), third)


@pytest.mark.parametrize("name", EVERYWHERE)
def test_infrastructure_imports_only_the_standard_library(name):
    found = _layer_violations(PACKAGE / f"{name}.py", set(), set())
    assert not found, f"jaxbokeh.{name} is imported everywhere: stdlib only, got {sorted(found)}"


# ----------------------------------------------------------------------------------------
# the public API is all that experiments/, the CLI and the tests that run it use

EXPERIMENTS = sorted((ROOT / "experiments").glob("*.py"))
TESTS = sorted((ROOT / "tests").glob("*.py"))
CLI = [PACKAGE / "cli.py", *sorted(PACKAGE.glob("_cli_*.py"))]
CLI_FAMILY = ("jaxbokeh.cli", "jaxbokeh._cli_")  # the CLI's own modules, split across files


def _private(name: str) -> str | None:
    """`name` up to its first underscore part below jaxbokeh (dunders are public), or None."""
    parts = name.split(".")
    if parts[0] != "jaxbokeh":
        return None
    for i, part in enumerate(parts[1:], 1):
        if part.startswith("_") and not (part.startswith("__") and part.endswith("__")):
            return ".".join(parts[: i + 1])
    return None


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return base and f"{base}.{node.attr}"
    return None


def _aliases(tree: ast.AST) -> dict[str, str]:
    """Local names bound to jaxbokeh modules: `import jaxbokeh as jb`, `from jaxbokeh import io`."""
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "jaxbokeh":
                    bound[a.asname or "jaxbokeh"] = a.name if a.asname else "jaxbokeh"
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "jaxbokeh":
            for a in node.names:
                bound[a.asname or a.name] = f"{node.module}.{a.name}"
    return bound


def _private_uses(
    path: pathlib.Path, root: pathlib.Path = ROOT, own: tuple[str, ...] = ()
) -> set[str]:
    """Underscore modules or names of jaxbokeh that `path` imports or reaches as attributes."""
    _, tree, module, is_package = _parse(path, root)
    names = [n for node in ast.walk(tree) for n in _imported(node, module, is_package)]
    bound = _aliases(tree)
    for node in ast.walk(tree):
        dotted = _dotted(node) if isinstance(node, ast.Attribute) else None
        head = dotted.split(".")[0] if dotted else None
        if head in bound:
            names.append(bound[head] + dotted[len(head) :])
    private = {_private(n) for n in names} - {None}
    return {p for p in private if not p.startswith(own)}


def _runs_cli(path: pathlib.Path, root: pathlib.Path = ROOT) -> bool:
    """A test that runs the CLI: imports jaxbokeh.cli, or subprocess and the name `jaxbokeh`."""
    _, tree, module, is_package = _parse(path, root)
    names = {n for node in ast.walk(tree) for n in _top_imports(node, module, is_package)}
    if any(n.startswith(CLI_FAMILY) for n in names):
        return True
    command = any(
        isinstance(node, ast.Constant) and node.value == "jaxbokeh" for node in ast.walk(tree)
    )
    return command and any(n.split(".")[0] == "subprocess" for n in names)


def _path_loading(path: pathlib.Path, root: pathlib.Path = ROOT) -> set[str]:
    """Modules loaded by file path, and changes to sys.path."""
    _, tree, _, _ = _parse(path, root)
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and _call_name(node) in PATH_LOADERS:
            found.add(f"calls {_call_name(node)}()")
        if isinstance(node, ast.Attribute) and _dotted(node.value) == "sys.path":
            if node.attr in {"insert", "append", "extend"}:
                found.add(f"calls sys.path.{node.attr}()")
        if isinstance(node, ast.Assign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(_dotted(t) == "sys.path" for t in targets):
                found.add("assigns sys.path")
    return found


CLI_TESTS = [p for p in TESTS if p.name.startswith("test_") and _runs_cli(p)]


def test_cli_tests_found():
    names = {p.name for p in CLI_TESTS}
    assert names >= {"test_cli.py", "test_bad_inputs.py", "test_outputs.py", "test_render.py"}


STUDY = _modules("study") if (PACKAGE / "study").is_dir() else []


def _rel(path: pathlib.Path) -> str:
    return path.relative_to(ROOT).as_posix()


@pytest.mark.parametrize("path", EXPERIMENTS + CLI_TESTS + STUDY, ids=_rel)
def test_uses_public_api_only(path):
    private = _private_uses(path, own=("jaxbokeh.study",))
    assert not private, f"{path.name} uses private jaxbokeh modules or names: {sorted(private)}"


@pytest.mark.parametrize("path", CLI, ids=lambda p: p.name)
def test_cli_uses_public_api_only(path):
    private = _private_uses(path, own=CLI_FAMILY)
    assert not private, f"{path.name} uses private jaxbokeh modules or names: {sorted(private)}"


@pytest.mark.parametrize("path", EXPERIMENTS + TESTS, ids=_rel)
def test_loads_no_module_by_file_path(path):
    found = _path_loading(path)
    assert not found, f"{path.name}: {sorted(found)} (import a module; run a script)"


# ----------------------------------------------------------------------------------------
# the checkers themselves


def _fake(tmp_path, source, module="jaxbokeh/lens/m.py"):
    fake = tmp_path / module
    fake.parent.mkdir(parents=True, exist_ok=True)
    fake.write_text(source)
    return fake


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
        ("print('done')", {"calls print()"}),
        ("import sys\nsys.stderr.write('50%')", {"uses sys.stderr"}),
        ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import yaml\n", set()),
        (
            "import typing\nif typing.TYPE_CHECKING:\n    import yaml\nelse:\n    import pathlib",
            {"imports pathlib"},
        ),
        ("from jaxbokeh.surfaces import sag\nfrom . import _sag\nimport jax.numpy as jnp", set()),
        ("from jaxbokeh.iox import thing\nimport yamlish", set()),
        ("def f(x):\n    return x.pprint()", set()),
    ],
)
def test_checker(tmp_path, source, expected):
    fake = _fake(tmp_path, source)  # module jaxbokeh.lens.m
    assert {what for _, what in _violations(fake, root=tmp_path)} == expected


@pytest.mark.parametrize(
    ("doc", "expected"),
    [
        (
            "Lenses.\n\nMay import: jaxbokeh.glass, jaxbokeh.solvers (and jax, numpy).\n",
            ({"glass", "solvers"}, {"jax", "numpy"}),
        ),
        (
            "May import: jaxbokeh._arrays, jaxbokeh.glass,\n    jaxbokeh.trace (and jax).",
            ({"_arrays", "glass", "trace"}, {"jax"}),
        ),
        ("May import: jaxbokeh.glass.", ({"glass"}, set())),
        ("May import: no jaxbokeh module (and jax).", (set(), {"jax"})),
        ("May import: jaxbokeh, jaxbokeh.trace.", ({"", "trace"}, set())),
        ("May import: jaxbokeh.io (and numpy). Public API only.\nNever _x.", ({"io"}, {"numpy"})),
    ],
)
def test_may_import_parser(doc, expected):
    assert _may_import(doc) == expected


@pytest.mark.parametrize(
    ("doc", "fragment"),
    [
        (None, "0 paragraphs"),
        ("Lenses.", "0 paragraphs"),
        ("May import: jaxbokeh.glass.\n\nMay import: jaxbokeh.trace.", "2 paragraphs"),
        ("May import: glass, jaxbokeh.trace (and jax).", "not a jaxbokeh package"),
        ("May import: jaxbokeh.glass (and jax)", "not 'May import:"),
        ("May import: jaxbokeh.glass, jaxbokeh.lens", "not 'May import:"),
        ("May import: jaxbokeh.glass and numpy.", "not a jaxbokeh package"),
    ],
)
def test_may_import_parser_rejects(doc, fragment):
    with pytest.raises(ValueError, match=re.escape(fragment)):
        _may_import(doc)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from jaxbokeh.render import Sensor", {"imports jaxbokeh.render"}),
        ("from .. import io", {"imports jaxbokeh.io"}),
        ("from ..scene._scene import Scene", {"imports jaxbokeh.scene"}),
        ("from jaxbokeh import load_lens", {"imports jaxbokeh.load_lens"}),
        ("import jaxbokeh", {"imports jaxbokeh"}),
        ("import jaxbokeh.trace.status", {"imports jaxbokeh.trace"}),
        ("import importlib\nimportlib.import_module('jaxbokeh.io')", {"imports jaxbokeh.io"}),
        (
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from jaxbokeh.io import X",
            {"imports jaxbokeh.io"},
        ),
        ("import yaml\nimport equinox as eqx", {"imports yaml", "imports equinox"}),
        ("import OpenImageIO", {"imports OpenImageIO"}),
        ("from jaxbokeh.glass import ndvd_index\nfrom jaxbokeh import solvers", set()),
        ("from . import _system\nfrom ._build import x\nfrom jaxbokeh.lens import _sag", set()),
        ("import os, math\nimport jax.numpy as jnp\nfrom __future__ import annotations", set()),
        ("from jaxbokeh._lazy import attach", set()),
        ("from jaxbokeh._arrays import safe_div", {"imports jaxbokeh._arrays"}),
    ],
)
def test_layer_checker(tmp_path, source, expected):
    fake = _fake(tmp_path, source)  # module jaxbokeh.lens.m, allowed glass and solvers
    found = _layer_violations(fake, {"glass", "solvers"}, {"jax"}, root=tmp_path)
    assert {what for _, what in found} == expected


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from jaxbokeh.io._render_run import setup", {"jaxbokeh.io._render_run"}),
        ("from jaxbokeh.io import _plot", {"jaxbokeh.io._plot"}),
        ("import jaxbokeh._arrays as a", {"jaxbokeh._arrays"}),
        ("from jaxbokeh import _parallel", {"jaxbokeh._parallel"}),
        ("from jaxbokeh.cli import _usage", {"jaxbokeh.cli._usage"}),
        ("import jaxbokeh as jb\nx = jb.io._zemax.parse", {"jaxbokeh.io._zemax"}),
        ("import jaxbokeh.trace\njaxbokeh.trace._tune.f()", {"jaxbokeh.trace._tune"}),
        ("from jaxbokeh import io\nio._image.tonemap", {"jaxbokeh.io._image"}),
        ("import importlib\nimportlib.import_module('jaxbokeh.io._yaml')", {"jaxbokeh.io._yaml"}),
        ("import jaxbokeh as jb\nfrom jaxbokeh.io import load_lens\njb.trace.trace", set()),
        ("from jaxbokeh import __version__\nimport jaxbokeh.trace.status", set()),
        ("import _pytest\nfrom tests._lenses import x\nfrom ._helpers import y", set()),
    ],
)
def test_private_checker(tmp_path, source, expected):
    fake = _fake(tmp_path, source, "experiments/e.py")
    assert _private_uses(fake, root=tmp_path) == expected


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from jaxbokeh.cli import main", True),
        ("def test():\n    from jaxbokeh import cli", True),
        ("import subprocess\nsubprocess.run(['jaxbokeh', 'info', 'x.yaml'])", True),
        ("import subprocess\nsubprocess.run(['python', '-c', 'import jax'])", False),
        ("assert {'engine': 'jaxbokeh'}['engine'] == 'jaxbokeh'", False),
    ],
)
def test_cli_test_detection(tmp_path, source, expected):
    assert _runs_cli(_fake(tmp_path, source, "tests/test_x.py"), root=tmp_path) is expected


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("import jaxbokeh as jb\nfrom jaxbokeh import load_lens, trace", set()),
        ("from jaxbokeh import _arrays", {"imports jaxbokeh._arrays"}),
        ("from jaxbokeh import io", {"imports jaxbokeh.io"}),
    ],
)
def test_layer_checker_top_level_api(tmp_path, source, expected):
    fake = _fake(tmp_path, source, "jaxbokeh/study/m.py")
    found = _layer_violations(fake, {"", "trace"}, set(), root=tmp_path)
    assert {what for _, what in found} == expected


def test_private_checker_allows_own_modules(tmp_path):
    fake = _fake(tmp_path, "from jaxbokeh.cli import _usage\nimport jaxbokeh._cli_glass\n")
    fake2 = _fake(tmp_path, "from jaxbokeh.io._yaml import y", "jaxbokeh/_cli_x.py")
    assert _private_uses(fake, root=tmp_path, own=CLI_FAMILY) == set()
    assert _private_uses(fake2, root=tmp_path, own=CLI_FAMILY) == {"jaxbokeh.io._yaml"}


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        (
            "import importlib.util\ns = importlib.util.spec_from_file_location('m', 'e/m.py')",
            {"calls spec_from_file_location()"},
        ),
        ("import runpy\nrunpy.run_path('experiments/x.py')", {"calls run_path()"}),
        ("import sys\nsys.path.insert(0, 'tests')", {"calls sys.path.insert()"}),
        ("import sys\nsys.path.append(str(ROOT))", {"calls sys.path.append()"}),
        ("import sys\nsys.path = ['tests'] + sys.path", {"assigns sys.path"}),
        ("import sys\nsys.path += ['tests']", {"assigns sys.path"}),
        ("import subprocess, sys\nsubprocess.run([sys.executable, 'experiments/x.py'])", set()),
        ("import sys\nprint(sys.path)", set()),
    ],
)
def test_path_loading_checker(tmp_path, source, expected):
    fake = _fake(tmp_path, source, "experiments/e.py")
    assert _path_loading(fake, root=tmp_path) == expected


# ----------------------------------------------------------------------------------------
# lazy namespaces (issue 15, goal 4): `import jaxbokeh` starts no JAX, every name still works

LAZY = sorted(
    p for p in PACKAGE.rglob("__init__.py") if "attach(__name__, __file__)" in p.read_text()
)


def test_lazy_packages_found():
    names = {_module_name(p, ROOT) for p in LAZY}
    assert names >= {PACKAGE.name, "jaxbokeh.io", "jaxbokeh.lens"}


@pytest.mark.parametrize("path", LAZY, ids=lambda p: _module_name(p, ROOT))
def test_lazy_names_are_the_public_names(path):
    import importlib

    from jaxbokeh._lazy import lazy_names

    names = lazy_names(path.read_text(encoding="utf-8"))
    module = importlib.import_module(_module_name(path, ROOT))
    eager = {n for n in module.__all__ if n in vars(module) and n not in names}
    assert set(module.__all__) == set(names) | eager, "__all__ and the TYPE_CHECKING imports"
    assert set(names) <= set(dir(module))
    for name, (source, attr) in names.items():
        owner = importlib.import_module(source)
        expected = getattr(owner, attr, None) or importlib.import_module(f"{source}.{attr}")
        assert getattr(module, name) is expected, name

