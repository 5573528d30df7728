"""A small user cache of computed results (tuned iteration counts): JSON files keyed by
a hash of everything they depend on; safe to delete at any time.

Where: `$JAXBOKEH_CACHE_DIR`, else `$XDG_CACHE_HOME/jaxbokeh`, else `~/.cache/jaxbokeh`.
An entry that cannot be read, is not JSON or was written for another key is ignored (the
caller computes the result again and the entry is rewritten); a cache that cannot be
written is skipped silently: the cache only saves time, it never changes a result.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import pathlib

from jaxbokeh.io._outputs import atomic_paths

__all__ = ["cache_dir", "cache_key", "load_cached", "save_cached"]

FORMAT = 1  # bump when an entry's layout changes


def cache_dir() -> pathlib.Path:
    """The cache's folder (not created here)."""
    if os.environ.get("JAXBOKEH_CACHE_DIR"):
        return pathlib.Path(os.environ["JAXBOKEH_CACHE_DIR"]).expanduser()
    if os.environ.get("XDG_CACHE_HOME"):
        return pathlib.Path(os.environ["XDG_CACHE_HOME"]).expanduser() / "jaxbokeh"
    return pathlib.Path.home() / ".cache" / "jaxbokeh"


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def cache_key(kind: str, files: list[str | pathlib.Path], **params) -> str:
    """A hex digest of `kind`, the bytes of `files`, `params` (JSON values) and the versions
    of jaxbokeh, jax, jaxlib and refractiveindex (its glass data feed the indices)."""
    h = hashlib.sha256()
    versions = {p: _version(p) for p in ("jaxbokeh", "jax", "jaxlib", "refractiveindex")}
    head = {"format": FORMAT, "kind": kind, **versions, "params": params}
    h.update(json.dumps(head, sort_keys=True).encode())
    for f in files:
        data = pathlib.Path(f).read_bytes()
        h.update(len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def _path(kind: str, key: str) -> pathlib.Path:
    return cache_dir() / kind / f"{key[:32]}.json"


def load_cached(kind: str, key: str) -> dict | None:
    """The value saved under `key`, or None (no entry, or one that is corrupt or stale)."""
    try:
        entry = json.loads(_path(kind, key).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(entry, dict) or entry.get("key") != key or "value" not in entry:
        return None
    return entry["value"]


def save_cached(kind: str, key: str, value: dict) -> pathlib.Path | None:
    """Write `value` (JSON) under `key`, atomically; the path, or None where the cache
    cannot be written."""
    path = _path(kind, key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"key": key, "value": value}, indent=1)
        with atomic_paths(path) as tmp:
            tmp.write_text(text, encoding="utf-8")
    except (OSError, ValueError):
        return None
    return path
