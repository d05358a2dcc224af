"""YAML read with the line of every key, so that a message can point into the cell file.

PyYAML forgets positions once it has built Python objects; composing the node tree first keeps
them. Duplicate keys, which PyYAML would silently resolve to the last one, are findings here, and
so are files too large for a cell or a stimulus and aliases that expand a small file into
millions of values (a "billion laughs" file would otherwise take gigabytes).
"""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import Any

import yaml

from krlgen.model.diagnostics import Finding, InputError

try:
    Loader = yaml.CSafeLoader
except AttributeError:  # PyYAML built without libyaml
    Loader = yaml.SafeLoader

Path = tuple[str | int, ...]

# A cell file is a few kB and a stimulus of 10,000 events about 400 kB: what is larger is not one.
MAX_BYTES = 1_000_000
# Values (mappings, lists, scalars) the file may stand for once its aliases are expanded.
MAX_VALUES = 100_000


def _expanded_size(node: yaml.Node, sizes: dict[int, int], file: str) -> int:
    """How many values `node` stands for with every alias expanded (each shared node counted
    once per use; memoised, so the count itself costs one pass over the distinct nodes)."""
    key = id(node)
    size = sizes.get(key)
    if size is not None:
        if size < 0:
            where = (node.start_mark.line + 1, node.start_mark.column + 1)
            raise InputError([Finding(file, *where, "an alias refers to the value it is in")])
        return size
    sizes[key] = -1  # being counted: meeting it again is a cycle
    size = 1
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            size += _expanded_size(key_node, sizes, file) + _expanded_size(value_node, sizes, file)
    elif isinstance(node, yaml.SequenceNode):
        for item in node.value:
            size += _expanded_size(item, sizes, file)
    sizes[key] = size
    return size


def _walk(
    node: yaml.Node,
    path: Path,
    lines: dict[Path, tuple[int, int]],
    file: str,
    findings: list[Finding],
) -> None:
    lines[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            where = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            dotted = ".".join(str(p) for p in (*path, key))
            if key is None or key_node.tag != "tag:yaml.org,2002:str":
                findings.append(Finding(file, *where, "keys must be plain names", dotted))
                continue
            if key in seen:
                findings.append(Finding(file, *where, "is given twice", dotted))
            seen.add(key)
            _walk(value_node, (*path, key), lines, file, findings)
            lines[(*path, key)] = where
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _walk(item, (*path, index), lines, file, findings)


def load_yaml(text: str, file: str) -> tuple[Any, dict[Path, tuple[int, int]]]:
    """Parse `text`; return the data and a map from key path to (line, column)."""
    if len(text) > MAX_BYTES:
        raise InputError(
            [
                Finding(
                    file,
                    1,
                    1,
                    f"is {len(text):,} characters long; more than "
                    f"{MAX_BYTES:,} is not a cell or stimulus file",
                )
            ]
        )
    try:
        node = yaml.compose(text, Loader=Loader)
        if node is not None:
            size = _expanded_size(node, {}, file)
            if size > MAX_VALUES:
                raise InputError(
                    [
                        Finding(
                            file,
                            1,
                            1,
                            f"its aliases (*name) expand to {size:,} values, more "
                            f"than the {MAX_VALUES:,} a cell or stimulus file may have",
                        )
                    ]
                )
        data = yaml.load(text, Loader=Loader)
    except RecursionError:
        raise InputError([Finding(file, 1, 1, "nested too deeply to be read")]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "cannot be read"
        raise InputError([Finding(file, line, col, f"not valid YAML: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise InputError([Finding(file, 1, 1, f"not valid YAML: {exc}")]) from None
    lines: dict[Path, tuple[int, int]] = {}
    findings: list[Finding] = []
    if node is not None:
        _walk(node, (), lines, file, findings)
    if findings:
        raise InputError(findings)
    return data, lines


def line_of(lines: dict[Path, tuple[int, int]], path: Path) -> tuple[int, int]:
    """The position of `path`, or of its nearest parent that the file has (for missing keys)."""
    while path and path not in lines:
        path = path[:-1]
    return lines.get(path, (1, 1))


def load_yaml_file(path: FilePath | str) -> tuple[Any, dict[Path, tuple[int, int]]]:
    """The YAML file at `path` read as UTF-8 (a BOM allowed) and parsed: (data, key path to
    (line, column)); InputError naming the file for one that cannot be read or is no text."""
    name = str(path)
    try:
        raw = FilePath(path).read_bytes()
    except OSError as exc:
        raise InputError([Finding(name, 1, 1, f"cannot be read: {exc.strerror}")]) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError([Finding(name, line, 1, "is not UTF-8 text")]) from None
    return load_yaml(text, name)
