"""Output files: writability checked before any work, every file written atomically.

`check_output_dir` / `check_output_file` raise `OutputError` naming the path before a
render or trace starts (a path through a file, a place where no file can be created such
as /proc, a directory where a file is wanted, a device). `atomic_paths` hands out
temporary names beside the outputs (same directory, same extension, a leading dot) and
renames them onto the outputs (`os.replace`) only when every file has been written; on
any error the temporaries are removed and no output is left half-written or missing its
partner. `strict_json` turns non-finite floats into null for `json.dumps(allow_nan=False)`.
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import secrets

from jaxbokeh.io._errors import InputError, OutputError

__all__ = ["atomic_paths", "check_output_dir", "check_output_file", "strict_json"]


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def _existing_ancestor(path: pathlib.Path) -> pathlib.Path:
    p = path
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def _unwritable(directory: pathlib.Path) -> str | None:
    """Why no file can be written in `directory` (or in the directories that would be
    created for it), or None. Probes with a temporary file that it removes at once."""
    base = _existing_ancestor(directory.absolute())
    if not base.is_dir():
        return f"{base} is not a directory"
    probe = base / f".jaxbokeh-write-test-{secrets.token_hex(4)}"
    try:
        with open(probe, "xb"):
            pass
        os.unlink(probe)
    except OSError as e:
        return f"cannot create a file in {base}: {_reason(e)}"
    return None


def check_output_dir(path, what: str = "output directory") -> pathlib.Path:
    """`path` as a Path if it is, or can be created as, a directory a file can be written
    in; else `OutputError` naming it. Creates nothing that stays."""
    p = pathlib.Path(path)
    why = _unwritable(p)
    if why:
        raise OutputError(f"{p}: {what}: {why}")
    return p


def check_output_file(path, what: str = "output file") -> pathlib.Path:
    """`path` as a Path if a regular file can be written there (its directory as in
    `check_output_dir`); an existing directory or device is an `OutputError`."""
    p = pathlib.Path(path)
    if p.is_dir() or os.fspath(path).endswith(("/", os.sep)):
        raise OutputError(f"{os.fspath(path)}: {what}: is a directory (give a file name)")
    if os.path.lexists(p) and not p.is_file():
        raise OutputError(f"{p}: {what}: exists and is not a regular file")
    why = _unwritable(p.parent)
    if why:
        raise OutputError(f"{p}: {what}: {why}")
    return p


@contextlib.contextmanager
def atomic_paths(*paths):
    """Temporary paths beside `paths` (same directory and extension), renamed onto them when
    the block ends without error; removed, with nothing written to `paths`, on an error.

        with atomic_paths(out / "a.exr", out / "a.png") as (exr, png):
            write_exr(exr, image); write_png(png, image)

    The directories are created if missing; an `OSError` becomes an `OutputError` naming the
    output. A temporary is created empty (the umask's permissions) for the writer to fill.
    """
    finals = [pathlib.Path(p) for p in paths]
    temps: list[pathlib.Path] = []

    def final_name(text: str) -> str:  # a message about a temporary names its output
        for tmp, final in zip(temps, finals, strict=False):
            text = text.replace(str(tmp), str(final))
        return text

    try:
        for final in finals:
            final.parent.mkdir(parents=True, exist_ok=True)
            tmp = final.with_name(f".{final.stem}.{secrets.token_hex(4)}.partial{final.suffix}")
            temps.append(tmp)
            with open(tmp, "xb"):
                pass
        yield temps[0] if len(temps) == 1 else tuple(temps)
        for tmp, final in zip(temps, finals, strict=True):
            os.replace(tmp, final)
    except OSError as e:
        name = final_name(str(e.filename)) if e.filename else str(finals[max(len(temps) - 1, 0)])
        raise OutputError(f"{name}: cannot write: {_reason(e)}") from None
    except InputError as e:
        raise type(e)(final_name(str(e))) from None
    finally:
        for tmp in temps:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def strict_json(value):
    """`value` with every non-finite float (also inside dicts, lists and tuples) as None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    return value
