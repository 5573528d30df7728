"""Every bad input is a clean error: the corpus in `tests/data/bad_inputs/` (issue 13).

`tests/data/make_bad_inputs.py` writes the corpus and its manifest `cases.json`: malformed
lens YAML, Zemax files, rays files, render configs and command-line arguments. Each case runs
`jaxbokeh.cli.main(argv)` in-process, in the corpus directory, under a time limit (a hang
fails) and an address-space limit (a case that tries to allocate tens of GB fails instead of
taking the machine). It must return 1 (or 2, argparse's usage error) with `jaxbokeh: error:`
(or argparse's `error:`) on stderr naming what the manifest says (file, key or line, value),
no traceback, short lines (long values are cut), and no file written anywhere. Cases whose
error belongs to a reader also call that reader directly: only an `InputError` may come out.

The README's `solver:` block in a render config is a good input: `test_readme_solver_block`
renders it (it crashed with a TypeError).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import pathlib
import resource
import sys
import traceback

import pytest
from _time_limit import Hang, time_limit

from jaxbokeh.cli import main
from jaxbokeh.io import InputError

CORPUS = pathlib.Path(__file__).resolve().parent / "data" / "bad_inputs"
CASES = json.loads((CORPUS / "cases.json").read_text())["cases"]
TIME_LIMIT_S = 30  # per case: any bad input must be refused well within this
MEMORY_HEADROOM = 6 << 30  # bytes of address space a case may add (refusals need none)
MAX_LINE = 400  # characters per message line: values are shown short
MAX_MESSAGE = 20_000  # characters of stderr in all


def _address_space() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


@contextlib.contextmanager
def memory_limit(headroom: int = MEMORY_HEADROOM):
    """A soft RLIMIT_AS of the current size plus `headroom` while the case runs."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    used = _address_space() if sys.platform.startswith("linux") else 0
    if not used:
        yield
        return
    limit = used + headroom if hard == resource.RLIM_INFINITY else min(used + headroom, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _files(root: pathlib.Path) -> set[tuple[str, int]]:
    return {(str(p.relative_to(root)), p.stat().st_size) for p in root.rglob("*") if p.is_file()}


def _subst(value: str, out: pathlib.Path) -> str:
    return value.replace("{tmp}", str(out))


def _prepare(case: dict, tmp_root: pathlib.Path) -> pathlib.Path:
    """Make `{tmp}` (`tmp_root/a/b`) and what the case's `setup` asks for in it."""
    out = tmp_root / "a" / "b"
    out.mkdir(parents=True)
    setup = case.get("setup", {})
    for d in setup.get("dirs", []):
        pathlib.Path(_subst(d, out)).mkdir(parents=True)
    for name, text in setup.get("files", {}).items():
        pathlib.Path(_subst(name, out)).write_text(text)
    for name, size in setup.get("big", {}).items():  # a big file is made, not stored
        line = "# " + "x" * 77 + "\n"
        with open(_subst(name, out), "w") as f:
            f.write("name: big\n")
            f.write(line * (size // len(line)))
    return out


def _message_problems(case: dict, text: str, out: pathlib.Path) -> list[str]:
    problems = []
    low = text.lower()
    for want in case["expect"]:
        if _subst(want, out).lower() not in low:
            problems.append(f"message does not name {want!r}")
    for bad in case.get("forbid", []):
        if bad.lower() in low:
            problems.append(f"message says {bad!r}")
    if "Traceback (most recent call last)" in text:
        problems.append("a traceback")
    # paths are counted as written in the manifest: a deeper checkout makes no line longer
    short = text.replace(str(CORPUS), "").replace(str(out), "{tmp}")
    long = [line for line in short.splitlines() if len(line) > MAX_LINE]
    if long:
        problems.append(f"{len(long)} line(s) over {MAX_LINE} characters (first {len(long[0])})")
    if len(text) > MAX_MESSAGE:
        problems.append(f"{len(text)} characters of message")
    return problems


def run_cli(argv: list[str]) -> tuple[object, str, str, str | None]:
    """(exit code, stdout, stderr, uncaught exception with its traceback or None)."""
    out, err = io.StringIO(), io.StringIO()
    crash = None
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            with memory_limit(), time_limit(TIME_LIMIT_S):
                code = main(argv)
        except SystemExit as e:
            code = e.code
        except Hang as e:
            code, crash = None, f"timeout: {e}"
        except BaseException as e:  # noqa: BLE001 - any escape is the finding
            code = None
            tb = traceback.format_exception(e)
            crash = f"uncaught {type(e).__name__}: {str(e)[:300]}\n{''.join(tb)[-3000:]}"
    return code, out.getvalue(), err.getvalue(), crash


def check_cli_case(case: dict, tmp_root: pathlib.Path) -> tuple[list[str], str]:
    """Problems with one case through `jaxbokeh.cli.main` (empty: it passes), and what it
    printed. Runs in the corpus directory; `{tmp}` is `tmp_root/a/b` (so that `../../` in
    a name stays inside `tmp_root`, whose every file is checked)."""
    out = _prepare(case, tmp_root)
    before_tmp, before_corpus = _files(tmp_root), _files(CORPUS)
    argv = [_subst(a, out) for a in case["argv"]]
    with contextlib.chdir(CORPUS):
        code, stdout, stderr, crash = run_cli(argv)
    problems = []
    if crash:
        problems.append(crash)
    elif code not in (1, 2):
        problems.append(f"exit status {code!r} (expected 1, or 2 for a usage error)")
    if "jaxbokeh: error:" not in stderr and not (code == 2 and "error:" in stderr):
        problems.append("no 'jaxbokeh: error:' on stderr")
    problems += _message_problems(case, stderr, out)
    written = sorted(_files(tmp_root) - before_tmp) + sorted(_files(CORPUS) - before_corpus)
    for name in case.get("must_not_exist", []):
        if os.path.exists(name):
            written.append((name, os.path.getsize(name)))
            os.remove(name)
    if written:
        problems.append(f"wrote {[w[0] for w in written]}")
    shown = f"exit {code!r}\n--- stderr\n{stderr[-2000:]}\n--- stdout\n{stdout[-600:]}"
    return problems, shown


def _load(case: dict):
    from jaxbokeh.io import load_prescription, load_rays, load_render_config, parse_zmx, read_zmx

    kind, arg = case["loader"], case["loader_arg"]
    if kind == "prescription":
        if arg.lower().endswith(".zmx"):
            try:  # the reader and the parser alone: a mapping or an InputError
                parse_zmx(read_zmx(arg), arg)
            except InputError:
                pass
        return load_prescription(arg)
    if kind == "rays":
        return load_rays(arg)
    if kind == "render_config":
        return load_render_config(arg, **case.get("loader_kwargs", {}))
    raise AssertionError(f"unknown loader {kind!r}")


def check_loader_case(case: dict, tmp_root: pathlib.Path) -> tuple[list[str], str]:
    """Problems with one case's reader called directly (it must raise an InputError)."""
    out = _prepare(case, tmp_root)
    case = dict(case, loader_arg=_subst(case["loader_arg"], out))
    problems, message = [], ""
    try:
        with contextlib.chdir(CORPUS), memory_limit(), time_limit(TIME_LIMIT_S):
            result = _load(case)
        problems.append(f"{case['loader']} returned {type(result).__name__}: no error")
    except InputError as e:
        message = str(e)
        problems += _message_problems(case, message, out)
    except Hang as e:
        problems.append(f"timeout: {e}")
    except BaseException as e:  # noqa: BLE001
        tb = "".join(traceback.format_exception(e))[-3000:]
        problems.append(f"uncaught {type(e).__name__} (not an InputError): {str(e)[:300]}\n{tb}")
    return problems, message[-2000:]


def _params(cases):
    for c in cases:
        marks = [pytest.mark.slow] if c.get("slow") else []
        yield pytest.param(c, id=c["id"], marks=marks)


def _skip_unless_present(case):
    if case.get("requires") and not os.path.exists(case["requires"]):
        pytest.skip(f"{case['requires']} not on this system")


def test_corpus_is_complete():
    """At least 200 cases, ids unique, the corpus small, every referenced file stored."""
    assert len(CASES) >= 200
    assert len({c["id"] for c in CASES}) == len(CASES)
    size = sum(p.stat().st_size for p in CORPUS.rglob("*") if p.is_file())
    assert size < 2_000_000
    groups = {c["id"].split("/")[0] for c in CASES}
    assert groups == {"lens", "zmx", "rays", "render", "cli"}
    for c in CASES:
        for a in c["argv"]:
            if "/" in a and not a.startswith(("{tmp}", "/")) and "nope" not in a:
                stored = (CORPUS / a).exists() or c["id"].endswith("missing_file")
                assert stored, (c["id"], a)


@pytest.mark.parametrize("case", list(_params(CASES)))
def test_cli(case, tmp_path):
    _skip_unless_present(case)
    problems, shown = check_cli_case(case, tmp_path)
    assert not problems, f"{case['id']}: {'; '.join(problems)}\n{shown}"


@pytest.mark.parametrize("case", list(_params([c for c in CASES if c.get("loader")])))
def test_loader(case, tmp_path):
    _skip_unless_present(case)
    problems, message = check_loader_case(case, tmp_path)
    assert not problems, f"{case['id']}: {'; '.join(problems)}\n{message}"


def test_info_json_is_strict_json(capsys):
    """An afocal plate has no focal length: `info --json` says null (as the README states for
    infinite values), never `Infinity` or `NaN`, which strict JSON parsers reject."""
    assert main(["info", str(CORPUS / "good" / "plate.yaml"), "--json"]) == 0

    def reject(constant):
        raise AssertionError(f"not JSON: {constant}")

    data = json.loads(capsys.readouterr().out, parse_constant=reject)
    assert data["efl"] is None


def test_readme_solver_block(tmp_path, capsys):
    """`solver: {method: false_position, iterations: 2}` in a render config, as the README
    documents it, renders (it crashed with `make_solver() got an unexpected keyword`)."""
    config = CORPUS / "good" / "render_solver.yaml"
    from jaxbokeh.io import SolverConfig, load_render_config

    assert load_render_config(config).solver == SolverConfig(method="false_position", iterations=2)
    with time_limit(300):
        code = main(["render", str(config), "--out", str(tmp_path), "--no-progress"])
    assert code == 0, capsys.readouterr().err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["render_solver.exr", "render_solver.json", "render_solver.png"]
    summary = json.loads((tmp_path / "render_solver.json").read_text())
    assert summary["flux"] > 0 and summary["nonzero_fraction"] > 0
