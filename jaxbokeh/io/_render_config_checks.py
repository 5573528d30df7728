"""The checks of single render-config values: each records its problem (`file: key: value:
why`, the value shortened by `show_value`) in a `_Check` and returns None for a bad value, so
that every problem in a file is found before `RenderConfigError` is raised."""

from __future__ import annotations

import difflib
import math
import pathlib

from jaxbokeh.io._errors import show_value
from jaxbokeh.io._render_config_schema import _SUB, DISTANCE_MAX_MM, NAME_MAX_CHARS
from jaxbokeh.io._yaml import YamlError, read_yaml, yaml_number


class _Check:
    """The problems found in one config so far, each `file: key: value: why`."""

    def __init__(self, path: pathlib.Path):
        self.path = path
        self.problems: list[str] = []

    def bad(self, key, value, why) -> None:
        """Record one problem (and return None: the checked value is unusable)."""
        self.problems.append(f"{self.path}: {key}: {show_value(value)}: {why}")


def _read_top(c: _Check, known, error) -> dict:
    """The top-level mapping of the YAML at `c.path` (render and fit configs): the YAML's
    own problems and a non-mapping are raised at once as `error` (nothing else can be
    checked); duplicate keys and keys not in `known` are recorded in `c`."""
    try:
        doc = read_yaml(c.path)
    except YamlError as e:
        raise error(str(e)) from None
    c.problems += [f"{c.path}: {d}" for d in doc.duplicates]
    raw = doc.data
    if not isinstance(raw, dict):
        c.bad("(top level)", raw, "expected a mapping")
        raise error(c.problems)
    for k in sorted(set(raw) - known, key=str):
        _unknown(c, "", k, raw[k], known)
    return raw


def _unknown(c: _Check, prefix, key, value, known, see="the README"):
    """An unknown key: the close known names if any, else all of them (when few)."""
    text = str(key)
    name = text if len(text) <= 40 else show_value(text, 40)
    close = difflib.get_close_matches(text, sorted(known), n=3, cutoff=0.6)
    if close:
        hint = f"did you mean {' or '.join(close)}?"
    elif len(known) <= 14:
        hint = f"known: {', '.join(sorted(known))}"
    else:
        hint = f"{len(known)} known: see {see}"
    c.bad(f"{prefix}{name}", value, f"unknown key ({hint})")


def _fmt(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def _number(c: _Check, key, value, *, positive=False, allow_inf=False, integer=False):
    """A finite number (or .inf where allowed); an integer where asked (not 2.5, not 2.0);
    None (a problem recorded) otherwise."""
    if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "infinity"):
        value = math.inf
    x = yaml_number(value)
    if x is None:
        return c.bad(key, value, "expected a number")
    if integer and not isinstance(value, int):
        return c.bad(key, value, "expected an integer")
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        return c.bad(key, value, "expected a finite number")
    if positive and x <= 0:
        return c.bad(key, value, "expected a positive number")
    return value if integer else x


def _within(c: _Check, key, value, lo, hi, *, integer=False, open_lo=False, open_hi=False,
            unit="", limit=""):  # fmt: skip
    """A number in [lo, hi] (open ends where asked), else None with the range (and its
    constant) in the problem."""
    x = _number(c, key, value, integer=integer)
    if x is None:
        return None
    if (x <= lo if open_lo else x < lo) or (x >= hi if open_hi else x > hi):
        lo_s = f"{_fmt(lo)} {'<' if open_lo else '<='}"
        hi_s = f"{'<' if open_hi else '<='} {_fmt(hi)}"
        what = "an integer" if integer else "a number"
        unit = f" {unit}" if unit else ""
        limit = f" ({limit})" if limit else ""
        return c.bad(key, value, f"expected {what} {lo_s} {key} {hi_s}{unit}{limit}")
    return x


def _distance(c: _Check, key, value):
    """A positive distance in mm, .inf for infinity, finite ones up to DISTANCE_MAX_MM."""
    x = _number(c, key, value, positive=True, allow_inf=True)
    if x is not None and math.isfinite(x) and x > DISTANCE_MAX_MM:
        return c.bad(key, value, f"expected at most {DISTANCE_MAX_MM:g} mm (DISTANCE_MAX_MM) "
                                 f"or .inf for infinity")  # fmt: skip
    return x


def _point(c: _Check, key, value, n, bound, limit, names="xyz"):
    """A list of `n` numbers within +-bound mm, as a tuple (None if any is bad)."""
    if not isinstance(value, list) or len(value) != n:
        return c.bad(key, value, f"expected [{', '.join(names[:n])}] in mm")
    items = [
        _within(c, f"{key}[{i}]", v, -bound, bound, unit="mm", limit=limit)
        for i, v in enumerate(value)
    ]
    return None if None in items else tuple(items)


def _block(c: _Check, raw, key):
    """The mapping under `key` ({} if absent or null; None, a problem, if not a mapping);
    each unknown key in it is a problem."""
    block = raw.get(key)
    if block is None:
        return {}
    if not isinstance(block, dict):
        return c.bad(key, block, "expected a mapping")
    for k in sorted(set(block) - _SUB[key], key=str):
        _unknown(c, f"{key}.", k, block[k], _SUB[key])
    return block


def _resolve(c: _Check, key: str, value) -> pathlib.Path | None:
    if not isinstance(value, str) or not value or "\0" in value:
        return c.bad(key, value, "expected a file path")
    for base in (c.path.parent, pathlib.Path.cwd()):
        candidate = (base / value).resolve()
        if candidate.is_file():
            return candidate
        if candidate.exists():
            return c.bad(key, value, f"not a file: {show_value(str(candidate))}")
    return c.bad(key, value, "file not found (relative to the config, then the cwd)")


def _name_problem(name: str) -> str | None:
    if not name or name in (".", ".."):
        return "expected a non-empty file name"
    if len(name) > NAME_MAX_CHARS:
        return f"expected at most {NAME_MAX_CHARS} characters (NAME_MAX_CHARS), got {len(name)}"
    if any(ch in name for ch in "/\\") or ".." in name:
        return "expected a plain file stem (no '/', '\\' or '..': outputs stay in --out)"
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        return "expected a plain file stem (no control characters)"
    if pathlib.PureWindowsPath(name).drive:
        return "expected a plain file stem (no drive letter)"
    return None


def _name(c: _Check, raw) -> str | None:
    """`name`: the stem of the output files, which must stay inside --out."""
    value = raw.get("name", c.path.stem)
    if isinstance(value, bool) or not isinstance(value, str | int):
        return c.bad("name", value, "expected a file name (text)")
    why = _name_problem(str(value))
    return c.bad("name", value, why) if why else str(value)


def _choice(c: _Check, key, value, choices, why):
    if isinstance(value, str) and value in choices:
        return value
    return c.bad(key, value, why)
