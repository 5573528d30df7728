"""The one YAML reader of every config and data sheet: safe, bounded, duplicate keys caught.

Lens data sheets, render configs and fit configs are read here, never with a bare
`yaml.safe_load`. The reader is PyYAML's safe loader (no Python tags) with limits checked
before anything large is built:

- the file size (`MAX_YAML_BYTES`), before it is parsed;
- the nesting depth (`MAX_YAML_DEPTH`), as the node graph is composed: 20000 nested `[` is
  a clean error, not a RecursionError in PyYAML's recursive composer;
- the size of the document with every alias expanded (`MAX_YAML_NODES`): an alias bomb
  ("billion laughs") is refused after a few lines instead of expanding to 10^9 values when
  a value is turned into a string; an alias to the collection that contains it is refused;
- keys given twice in one mapping are reported (YAML itself silently keeps the last one).

Numbers follow YAML 1.2 in one place where YAML 1.1 (PyYAML) differs: `1e-6` is a float
(YAML 1.1 wants `1.0e-6` and reads `1e-6` as a string). Problems are one line each, with
line and column; `YamlError` names the file, and the callers turn it into their own error
(`PrescriptionError`, `RenderConfigError`).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import re
from typing import Any

import yaml

from jaxbokeh.io._errors import InputError, show_value

__all__ = [
    "MAX_YAML_BYTES",
    "MAX_YAML_DEPTH",
    "MAX_YAML_NODES",
    "YamlDocument",
    "YamlError",
    "parse_yaml",
    "read_yaml",
    "yaml_number",
]

MAX_YAML_BYTES = 4 * 1024 * 1024  # a lens data sheet is a few kB
MAX_YAML_DEPTH = 64  # nested collections (a lens file nests 4 deep)
MAX_YAML_NODES = 100_000  # values in a document, each alias counted as what it stands for


class YamlError(InputError):
    """A file that cannot be read as one bounded, safe YAML document; names the file."""

    def __init__(self, source: str, problem: str):
        self.source = str(source)
        self.problem = problem
        super().__init__(f"{self.source}: {problem}")


@dataclasses.dataclass(frozen=True)
class YamlDocument:
    """A read document: its plain Python data and the duplicate keys found (one problem per
    key, `key.path: duplicate key: ...`), which the caller reports with its own problems."""

    data: Any
    duplicates: tuple[str, ...] = ()


class _Refused(Exception):
    """A limit reached while composing (turned into one problem with line and column)."""

    def __init__(self, mark, why: str):
        self.mark, self.why = mark, why


# YAML 1.2 floats with an exponent but no dot (`1e-6`), which YAML 1.1 leaves as strings
_EXPONENT_FLOAT = re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader that counts depth and expanded size while composing the node graph."""

    def __init__(self, text: str, max_depth: int, max_nodes: int):
        super().__init__(text)
        self._max_depth, self._max_nodes = max_depth, max_nodes
        self._depth = 0
        self._count = 0  # nodes composed so far, aliases expanded
        self._open: list[str] = []  # anchors of the collections being composed
        self._sizes: dict[int, int] = {}  # expanded size of each anchored node

    def _grow(self, n: int, mark) -> None:
        self._count += n
        if self._count > self._max_nodes:
            raise _Refused(
                mark,
                f"more than {self._max_nodes} values with aliases expanded (MAX_YAML_NODES; "
                f"an alias bomb?)",
            )

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise _Refused(
                    event.start_mark,
                    f"alias *{event.anchor} refers to a collection that contains it "
                    f"(a recursive structure)",
                )
            node = super().compose_node(parent, index)  # an undefined alias is its error
            self._grow(self._sizes.get(id(node), 1), event.start_mark)
            return node
        if self._depth >= self._max_depth:
            raise _Refused(
                event.start_mark, f"nested deeper than {self._max_depth} levels (MAX_YAML_DEPTH)"
            )
        start = self._count
        self._grow(1, event.start_mark)
        anchor = event.anchor
        self._depth += 1
        if anchor is not None:
            self._open.append(anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
            if anchor is not None:
                self._open.pop()
        if anchor is not None:
            self._sizes[id(node)] = self._count - start
        return node


# (a classmethod that copies the table first: yaml.SafeLoader itself is left as it is)
_BoundedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789")
)


def read_yaml(
    path: str | pathlib.Path,
    source: str | None = None,
    *,
    max_bytes: int = MAX_YAML_BYTES,
    max_depth: int = MAX_YAML_DEPTH,
    max_nodes: int = MAX_YAML_NODES,
) -> YamlDocument:
    """Read one YAML document from a UTF-8 file within the limits; raise `YamlError`
    (naming `source`, default the path) for an unreadable, oversized, non-UTF-8 or invalid
    file. Duplicate keys are returned in `YamlDocument.duplicates`, not raised."""
    source = str(path) if source is None else source
    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)  # bounded even where the size is unknown (a device)
    except OSError as e:
        raise YamlError(source, f"cannot read file: {e.strerror or e}") from None
    if len(raw) > max_bytes:
        raise YamlError(
            source, f"file larger than {max_bytes} bytes (MAX_YAML_BYTES): not read as YAML"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        hint = ""
        if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
            hint = " (it starts with a UTF-16 byte-order mark: save it as UTF-8)"
        raise YamlError(source, f"not UTF-8 text (byte {e.start}): {e.reason}{hint}") from None
    return parse_yaml(text, source, max_depth=max_depth, max_nodes=max_nodes)


def parse_yaml(
    text: str,
    source: str = "<text>",
    *,
    max_depth: int = MAX_YAML_DEPTH,
    max_nodes: int = MAX_YAML_NODES,
) -> YamlDocument:
    """`read_yaml` on text already in memory (no size limit beyond the caller's)."""
    loader = None
    try:
        loader = _BoundedLoader(text, max_depth, max_nodes)  # checks the characters
        node = loader.get_single_node()
        duplicates: list[str] = []
        _find_duplicate_keys(loader, node, "", duplicates, set())
        data = None if node is None else loader.construct_document(node)
    except _Refused as e:
        raise YamlError(source, f"refused YAML at {_where(e.mark)}: {e.why}") from None
    except RecursionError:  # a limit above Python's stack; kept as a clean error
        raise YamlError(source, "refused YAML: nested too deeply to read") from None
    except yaml.YAMLError as e:
        raise YamlError(source, _yaml_problem(e, text)) from None
    except (ValueError, OverflowError) as e:  # a scalar its constructor refuses
        raise YamlError(source, f"not valid YAML: a value cannot be read: {e}") from None
    finally:
        if loader is not None:
            loader.dispose()
    return YamlDocument(data, tuple(duplicates))


def yaml_number(value: Any) -> float | None:
    """A read YAML value as a float, or None where it is not a number (`true`/`false` are
    not); an integer too large for a float (hundreds of digits) is inf, which the caller's
    finiteness check then refuses by name."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _where(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _yaml_problem(e: yaml.YAMLError, text: str) -> str:
    """One line: where the YAML reader stopped and why (its own text spans several lines)."""
    if isinstance(e, yaml.reader.ReaderError):
        line = text.count("\n", 0, e.position)
        column = e.position - (text.rfind("\n", 0, e.position) + 1)
        return (
            f"not valid YAML at line {line + 1}, column {column + 1}: unacceptable character "
            f"#x{e.character:04x} (control characters are not allowed)"
            if isinstance(e.character, int)
            else f"not valid YAML at line {line + 1}, column {column + 1}: {e.reason}"
        )
    if not isinstance(e, yaml.MarkedYAMLError) or e.problem_mark is None:
        return f"not valid YAML: {' '.join(str(e).split())}"
    msg = f"not valid YAML at {_where(e.problem_mark)}: {e.problem}"
    if e.context:
        c = e.context_mark
        where = f" started at {_where(c)}" if c is not None else ""
        msg += f" ({e.context}{where})"
    return msg


def _find_duplicate_keys(loader, node, path: str, out: list[str], seen: set[int]) -> None:
    """Report keys given twice in one mapping (YAML itself silently keeps the last one);
    each node once (aliased nodes are reported at their first path)."""
    if node is None or id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _find_duplicate_keys(loader, item, f"{path}[{i}]", out, seen)
    elif isinstance(node, yaml.MappingNode):
        first: dict[Any, yaml.Node] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                continue
            key = loader.construct_object(key_node)
            name = str(key) if len(str(key)) <= 80 else show_value(key)
            where = f"{path}.{name}" if path else name
            try:
                prev = first.setdefault(key, value_node)
            except TypeError:  # unhashable keys are reported by the constructor
                continue
            if prev is not value_node:
                out.append(
                    f"{where}: duplicate key: {_show_node(prev)} (line {prev.start_mark.line + 1})"
                    f" and {_show_node(value_node)} (line {value_node.start_mark.line + 1}); "
                    f"give it once"
                )
            _find_duplicate_keys(loader, value_node, where, out, seen)


def _show_node(n: yaml.Node) -> str:
    return show_value(n.value) if isinstance(n, yaml.ScalarNode) else "a collection"
