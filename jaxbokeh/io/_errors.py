"""The one error type every reader and writer raises, and how values are shown in it.

Every bad file, config or command-line value ends in a subclass of `InputError` (a
`ValueError`) whose message names the file, the key (or line) and the value; `jaxbokeh`
prints it as one line per problem and exits with status 1, never a traceback. Values are
shown shortened (`show_value`): a message never repeats a whole file or a 10,000-character
name.
"""

from __future__ import annotations

__all__ = ["InputError", "OutputError", "show_value", "MAX_SHOWN"]

MAX_SHOWN = 80  # characters of a value shown in a message


class InputError(ValueError):
    """A file, config or argument that cannot be used; the message names where and what."""


class OutputError(InputError):
    """An output that cannot be written (unwritable place, not a directory, a full disk);
    raised before any work where it can be checked up front."""


def show_value(value, limit: int = MAX_SHOWN) -> str:
    """`repr(value)` cut to `limit` characters (with the full length said when cut): the
    head and the tail are kept, so a long path still shows its file name."""
    try:
        text = repr(value)
    except Exception:  # a value whose repr fails is still reported
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    tail = max(0, (limit - 3) // 3)
    return f"{text[: limit - 3 - tail]}...{text[len(text) - tail:]} ({len(text)} characters)"
