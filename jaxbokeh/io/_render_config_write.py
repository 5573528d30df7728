"""Writing render configs: `config_mapping(cfg)` is the plain mapping that reads back to
`cfg`, and `write_render_config(mapping, path)` writes one as YAML (floats as `repr`, so they
read back to the same float64; `.inf`; paths relative to the file where they share a
directory), checked by reading it back before it replaces `path`."""

from __future__ import annotations

import dataclasses
import numbers
import os
import pathlib

import yaml

from jaxbokeh.io._errors import show_value
from jaxbokeh.io._outputs import atomic_paths, check_output_file
from jaxbokeh.io._render_config_schema import _SHAPE_KEYS, _SUB, RenderConfig

__all__ = ["config_mapping", "write_render_config"]

_PATH_KEYS = (("lens",), ("aperture", "file"), ("grinder", "params", "dust_image"))


def _block_mapping(block, drop_none=()) -> dict:
    return {f.name: getattr(block, f.name) for f in dataclasses.fields(block)
            if not (f.name in drop_none and getattr(block, f.name) is None)}  # fmt: skip


def config_mapping(cfg: RenderConfig) -> dict:
    """The plain mapping that `load_render_config` reads back to `cfg` (but `path`): every
    key written, the defaults too; keys that do not apply (a polygon's blades for a circle,
    an annulus's vanes for a polygon,
    the field of a positioned light) left out; paths absolute, lists for tuples."""
    out = {
        "name": cfg.name,
        "lens": cfg.lens,
        "wavelength_nm": cfg.wavelength_nm,
        "focus": _block_mapping(cfg.focus),
        "light": _block_mapping(cfg.light, _SUB["light"]),
        "aperture": _block_mapping(cfg.aperture, tuple(_SHAPE_KEYS)),
        "sensor": _block_mapping(cfg.sensor),
        "rays": cfg.rays,
        "png": _block_mapping(cfg.png),
    }
    for key in ("solver", "frft", "grinder"):
        block = getattr(cfg, key)
        if block is not None:
            out[key] = _block_mapping(block)
    if cfg.window_mm is not None:
        out["entrance_window_mm"] = cfg.window_mm
    return _plain(out)


def _plain(value, key="(top level)"):
    """`value` as YAML's plain types: str, int, float, None, lists and str-keyed dicts
    (tuples, NumPy and JAX scalars and arrays, paths converted); TypeError otherwise."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _plain(v, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if hasattr(value, "tolist"):  # NumPy / JAX arrays
        return _plain(value.tolist(), key)
    raise TypeError(f"{key}: {show_value(value)}: not a YAML value of a render config")


def _relative(value, directory: pathlib.Path):
    """An absolute path relative to `directory` where the two share a directory below the
    root (a config beside its lenses), else as it is (a config in /tmp for a lens in /work)."""
    if not isinstance(value, str) or not os.path.isabs(value):
        return value
    try:
        common = pathlib.Path(os.path.commonpath([value, directory]))
    except ValueError:  # another drive
        return value
    return value if common == common.parent else os.path.relpath(value, directory)


# the top-level keys in RenderConfig's order
_ORDER = {
    "entrance_window_mm" if f.name == "window_mm" else f.name: i
    for i, f in enumerate(dataclasses.fields(RenderConfig))
}


def write_render_config(mapping: dict, path: str | pathlib.Path) -> pathlib.Path:
    """Write a render config (a mapping as `config_mapping` makes) as YAML at `path`,
    atomically, after checking that it reads back (`RenderConfigError` otherwise, nothing
    written). Floats are written as their `repr` (read back to the same float64),
    infinity as `.inf`; `lens`, `aperture.file` and `grinder.params.dust_image` relative to
    the file's directory where they share one. Returns the path."""
    from jaxbokeh.io._render_config import load_render_config  # the reader imports this module

    path = check_output_file(path, "render config")
    data = _plain(mapping)
    if isinstance(data, dict):  # the schema's order (as config_mapping writes it)
        data = dict(sorted(data.items(), key=lambda kv: _ORDER.get(kv[0], len(_ORDER))))
    directory = path.parent.resolve()
    for keys in _PATH_KEYS:
        parent = data
        for k in keys[:-1]:
            parent = parent.get(k) if isinstance(parent, dict) else None
        if isinstance(parent, dict) and keys[-1] in parent:
            parent[keys[-1]] = _relative(parent[keys[-1]], directory)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, default_flow_style=None,
                          width=100)  # fmt: skip
    with atomic_paths(path) as tmp:  # a problem names `path` (atomic_paths renames it)
        tmp.write_text(text, encoding="utf-8")
        load_render_config(tmp)
    return path
