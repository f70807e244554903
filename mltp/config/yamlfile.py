"""Reading YAML with the line of every key, so that errors can point into the file.

The loader is PyYAML's SafeLoader with two changes: floats written without a dot (`1e-8`) are
floats, as in YAML 1.2 (PyYAML reads them as strings), and duplicate keys are an error rather
than silently keeping the last one. Before any work a file must be a regular file of at most
MAX_BYTES; a document may nest at most MAX_DEPTH levels and, its aliases expanded, hold at most
MAX_NODES values (a few aliases can otherwise stand for billions of values).
"""
from __future__ import annotations

import re
import stat
from collections.abc import Hashable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mltp.config.errors import InputError, Problem, show_value

#: the most of a file's content an error message quotes [characters]
EXCERPT_CHARS = 40

KeyPath = tuple[str | int, ...]

#: the largest input file read [bytes]: a 1 m track of 100 km in CSV-like YAML is a few MB
MAX_BYTES = 64 * 2**20
#: the deepest nesting of mappings and lists (a car file nests 4 levels)
MAX_DEPTH = 32
#: the most values a document may hold with its aliases expanded (a track of 1e5 samples x 6)
MAX_NODES = 2_000_000


class Loader(yaml.SafeLoader):
    """SafeLoader that also reads `1e-8`, `-2E+3`, `1.0e6`, `.5e2` as floats (YAML 1.2 numbers)."""


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def dotted(path: KeyPath) -> str:
    """`("centerline", "x_m", 3)` -> `centerline.x_m[3]`."""
    text = ""
    for segment in path:
        if isinstance(segment, int):
            text += f"[{segment}]"
        else:
            text += f".{segment}" if text else str(segment)
    return text


@dataclass(frozen=True)
class YamlDocument:
    """A parsed YAML file: its data and the 1-based line of each key path."""

    label: str  # the file's name as the user would write it
    path: Path | None  # where it was read from (None for text that came from elsewhere)
    data: Any
    lines: dict[KeyPath, int] = field(default_factory=dict)

    def line_of(self, path: KeyPath) -> int | None:
        """Line of the key path, or of its nearest ancestor that is in the file."""
        for end in range(len(path), -1, -1):
            line = self.lines.get(path[:end])
            if line is not None:
                return line
        return None


def read_yaml(path: str | Path, *, label: str | None = None) -> YamlDocument:
    """Read and parse a YAML file whose top level is a mapping; InputError on any problem."""
    path = Path(path)
    label = label if label is not None else str(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise InputError([Problem(label, "", "a regular file (not a folder, pipe or device)")])
        if info.st_size > MAX_BYTES:
            raise InputError([Problem(label, "", f"a file of at most {MAX_BYTES // 2**20} MiB "
                                                 f"(this one has {info.st_size / 2**20:.0f} MiB)")])
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError([Problem(label, "", "an existing file (not found)")]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError([Problem(label, "", f"a readable UTF-8 text file ({exc})")]) from None
    document = parse_yaml(text, label=label, path=path)
    if not isinstance(document.data, dict):
        raise InputError(
            [
                Problem(
                    label,
                    "",
                    f"a mapping of keys at the top level (found {_kind(document.data)})",
                    line=document.line_of(()),
                )
            ]
        )
    return document


def parse_yaml(text: str, *, label: str, path: Path | None = None) -> YamlDocument:
    """Parse YAML text, recording the line of every mapping key and sequence item."""
    loader = None
    try:
        loader = Loader(text)
        node = loader.get_single_node()
        lines: dict[KeyPath, int] = {}
        problems: list[Problem] = []
        if node is not None:
            lines[()] = node.start_mark.line + 1
            _record(loader, node, (), lines, problems, label, set(), [0])
        if problems:
            raise InputError(problems)
        data = loader.construct_document(node) if node is not None else None
    except RecursionError:
        raise InputError([Problem(label, "", f"YAML nested at most {MAX_DEPTH} levels deep")]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        reason = " ".join(str(part) for part in (exc.context, exc.problem) if part)
        raise InputError(
            [
                Problem(
                    label,
                    "",
                    f"valid YAML ({reason})",
                    line=mark.line + 1 if mark else None,
                    column=mark.column + 1 if mark else None,
                )
            ]
        ) from None
    except yaml.YAMLError as exc:
        raise InputError([Problem(label, "", f"valid YAML ({exc})")]) from None
    finally:
        if loader is not None:
            loader.dispose()
    return YamlDocument(label=label, path=path, data=data, lines=lines)


def parse_value(text: str) -> Any:
    """A single YAML value (as in `--set KEY=VALUE`); yaml.YAMLError when it is not valid YAML."""
    return yaml.load(text, Loader=Loader)


def _record(
    loader: Loader,
    node: yaml.Node,
    path: KeyPath,
    lines: dict[KeyPath, int],
    problems: list[Problem],
    label: str,
    active: set[int],
    count: list[int],
) -> None:
    if id(node) in active:  # a recursive alias: its keys are already recorded
        return
    count[0] += 1
    if count[0] > MAX_NODES:
        raise InputError([Problem(label, dotted(path), f"at most {MAX_NODES:,} values with the aliases expanded",
                                  line=node.start_mark.line + 1)])
    if len(path) > MAX_DEPTH:
        raise InputError([Problem(label, dotted(path[:MAX_DEPTH]), f"YAML nested at most {MAX_DEPTH} levels deep",
                                  line=node.start_mark.line + 1)])
    active.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first_line: dict[Hashable, int] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` merges keys into this level
                merged = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                for source in merged:
                    _record(loader, source, path, lines, problems, label, active, count)
                continue
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, Hashable):
                continue  # the constructor reports unhashable keys
            line = key_node.start_mark.line + 1
            if key in first_line:
                problems.append(
                    Problem(
                        label,
                        dotted((*path, str(key))),
                        f"each key once in a mapping (first given at line {first_line[key]})",
                        line=line,
                    )
                )
                continue
            first_line[key] = line
            child = (*path, key if isinstance(key, (str, int)) else str(key))
            lines[child] = line
            _record(loader, value_node, child, lines, problems, label, active, count)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            child = (*path, index)
            lines[child] = item.start_mark.line + 1
            _record(loader, item, child, lines, problems, label, active, count)
    active.discard(id(node))


def _kind(value: Any) -> str:
    if value is None:
        return "an empty document"
    if isinstance(value, list):
        return "a list"
    return f"a single value, {show_value(value, EXCERPT_CHARS)}"
