"""Safe YAML loading that remembers where every value came from.

Only YAML's plain data types are built (no tag constructs a Python object); mappings and
lists keep the file:line:column of each key and item so that errors can point at them.
"""

from __future__ import annotations

import os
import re
import reprlib
import stat
from pathlib import Path
from typing import Any

import yaml

from mazebot.errors import Mark, MazebotError


class Map(dict[str, Any]):
    """A YAML mapping with the marks of its keys and values."""

    mark: Mark
    key_marks: dict[str, Mark]
    value_marks: dict[str, Mark]

    def key_mark(self, key: str) -> Mark:
        return self.key_marks.get(key, self.mark)

    def value_mark(self, key: str) -> Mark:
        return self.value_marks.get(key, self.mark)


class Seq(list[Any]):
    """A YAML sequence with the mark of each item."""

    mark: Mark
    item_marks: list[Mark]

    def item_mark(self, index: int) -> Mark:
        return self.item_marks[index] if index < len(self.item_marks) else self.mark


class _ShortRepr(reprlib.Repr):
    """reprlib for Map and Seq too: never expands what YAML aliases share."""

    def repr_Map(self, x: Map, level: int) -> str:
        return self.repr_dict(x, level)

    def repr_Seq(self, x: Seq, level: int) -> str:
        return self.repr_list(x, level)


_short = _ShortRepr()
_short.maxlevel, _short.maxlist, _short.maxdict, _short.maxstring = 2, 5, 5, 60


def short_repr(value: Any) -> str:
    """A value as a message shows it: bounded, however large (or alias-shared) it is."""
    return _short.repr(value)


def mark_of(node: yaml.Node, file: str) -> Mark:
    return Mark(file, node.start_mark.line + 1, node.start_mark.column + 1)


_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml, where PyYAML has it


def _compose(text: str) -> yaml.Node | None:
    """The document's node graph: libyaml's speed, the pure-Python parser's error messages."""
    try:
        return yaml.compose(text, Loader=_FAST_LOADER)
    except yaml.YAMLError:
        return yaml.compose(text, Loader=yaml.SafeLoader)


def load_text(text: str, file: str) -> Any:
    """Parse one YAML document; `file` names it in errors. Empty text gives None."""
    try:
        node = _compose(text)
        return None if node is None else _Builder(file).build(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = Mark(file, mark.line + 1, mark.column + 1) if mark else Mark(file, 1, 1)
        message = f"YAML syntax error: {exc.problem or exc.context}"
        if mark is not None:
            message += _layout_hint(text, exc.problem or "", mark.line, mark.column)
        raise MazebotError.at(where, message) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow, at an offset
        where = _offset_mark(text, exc.position, file)
        raise MazebotError.at(
            where, f"YAML error: character #x{exc.character:04x} is not allowed"
        ) from None
    except yaml.YAMLError as exc:
        raise MazebotError.at(Mark(file, 1, 1), f"YAML error: {exc}") from None
    except RecursionError:
        raise MazebotError.at(Mark(file, 1, 1), "YAML nested too deeply") from None


def _offset_mark(text: str, offset: int, file: str) -> Mark:
    """The mark of a character offset, counting line breaks as YAML does."""
    lines = text[:offset].replace("\r\n", "\n").translate(_BREAKS).split("\n")
    return Mark(file, len(lines), len(lines[-1]) + 1)


_BREAKS = str.maketrans({"\r": "\n", "\x85": "\n", "\u2028": "\n", "\u2029": "\n"})

_INDENTATION = (
    "expected <block end>",  # PyYAML: a key or list item at an indentation no block has
    "did not find expected key",  # libyaml's words for the same
    "did not find expected '-' indicator",
    "mapping values are not allowed here",  # a key indented under a plain value
)
_MAPPING_INDICATOR = re.compile(r":(\s|$)")
_TWO_KEYS = re.compile(r"^[\s-]*(\w+):\s+(\w+):\s+([\w.$-]+)\s*$")  # a: b: c, plain words


def _layout_hint(text: str, problem: str, line: int, column: int) -> str:
    """What to look at when the YAML error is one of layout: '' when it is not.

    `line` and `column` count from 0, as PyYAML's marks do."""
    lines = text.replace("\r\n", "\n").translate(_BREAKS).split("\n")
    if line >= len(lines):
        return ""
    if "'\\t'" in problem or "tab character" in problem:  # PyYAML writes the tab as \t
        return "; indent with spaces: YAML does not allow tabs"
    if not problem.startswith(_INDENTATION):
        return ""
    if problem.startswith("mapping values") and _MAPPING_INDICATOR.search(lines[line][:column]):
        # `- DriveUntil: sensor: front`: a second ': ' on one line, not a layout of lines
        two = _TWO_KEYS.match(lines[line])
        example = f"{two[1]}: {{{two[2]}: {two[3]}}}" if two else "Node: {port: value}"
        return (
            f"; line {line + 1} has a second ': ': write a node's ports in braces "
            f"({example}) or quote a value that holds ': '"
        )
    above = next(
        (i for i in range(line - 1, -1, -1) if lines[i].strip()[:1] not in ("", "#")), None
    )
    if above is None:
        return f"; check the indentation of line {line + 1}"
    against = "the line above" if above == line - 1 else f"line {above + 1} above it"
    return f"; check the indentation of line {line + 1} against {against}"


MAX_FILE_BYTES = 1024 * 1024
"""The largest input file mazebot reads (1 MiB): tree, maze, robot and scenario files alike.

The shipped files are a few kB (the largest, robots/ev3_paper.yaml, under 5 kB; a 32 x 32
contest maze is about 8.5 kB), so this leaves room for anything written by hand or
generated, and keeps a mistaken input (a log, an image, /dev/zero) from filling memory."""

_NOT_REGULAR = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _not_regular(mode: int) -> str:
    kind = next((what for test, what in _NOT_REGULAR if test(mode)), "")
    return f"it is {kind}, not a regular file" if kind else "it is not a regular file"


def read_source(path: str | Path, what: str = "file") -> str:
    """The text of an input file: the one way every loader reads a file.

    Only a regular file of at most `MAX_FILE_BYTES` in UTF-8 is read. Whether it is regular
    is checked before it is opened, so a FIFO without a writer never blocks and a device
    (/dev/zero) is never read; the file is then opened without blocking and checked again,
    in case it was swapped in between. Line breaks are read as Python's text mode reads
    them (CR LF and CR become LF). Every failure is a MazebotError that names the file."""
    path = Path(path)
    too_large = (
        f"{path}: cannot read {what}: it is larger than {MAX_FILE_BYTES / 2**20:g} MiB "
        f"({MAX_FILE_BYTES} bytes), the most mazebot reads from a file"
    )
    try:
        status = os.stat(path)
        mode = status.st_mode
    except FileNotFoundError:
        raise MazebotError(f"{path}: no such {what}") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the name
        raise MazebotError(f"{path}: cannot read {what}: {_reason(exc)}") from None
    if not stat.S_ISREG(mode):
        raise MazebotError(f"{path}: cannot read {what}: {_not_regular(mode)}")
    if status.st_size > MAX_FILE_BYTES:
        raise MazebotError(too_large)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except (OSError, ValueError) as exc:
        raise MazebotError(f"{path}: cannot read {what}: {_reason(exc)}") from None
    try:
        with os.fdopen(fd, "rb") as file:
            mode = os.fstat(file.fileno()).st_mode
            if not stat.S_ISREG(mode):
                raise MazebotError(f"{path}: cannot read {what}: {_not_regular(mode)}")
            data = file.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise MazebotError(f"{path}: cannot read {what}: {_reason(exc)}") from None
    if len(data) > MAX_FILE_BYTES:  # grown since, or a file whose size says nothing (/proc)
        raise MazebotError(too_large)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        where = _byte_mark(data, exc.start, str(path))
        raise MazebotError.at(
            where, f"not UTF-8 text: byte 0x{data[exc.start]:02x} cannot be read ({exc.reason})"
        ) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _reason(exc: BaseException) -> str:
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)


def _byte_mark(data: bytes, offset: int, file: str) -> Mark:
    """The line and column (in characters) of a byte offset of UTF-8 text."""
    before = data[:offset].replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    line_start = before.rfind(b"\n") + 1
    column = len(before[line_start:].decode("utf-8", errors="replace"))
    return Mark(file, before.count(b"\n") + 1, column + 1)


def load_file(path: str | Path, what: str = "file") -> Any:
    """Read (with `read_source`) and parse a YAML file; errors name the file."""
    return load_text(read_source(path, what), str(path))


_PLAIN_TAGS = {"tag:yaml.org,2002:seq", "tag:yaml.org,2002:map"}


class _Builder:
    """Turns composed YAML nodes into Map, Seq and plain scalars, refusing recursion."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.constructor = yaml.SafeLoader("")
        self.active: set[int] = set()
        self.built: dict[int, Any] = {}

    def build(self, node: yaml.Node) -> Any:
        mark = mark_of(node, self.file)
        if isinstance(node, yaml.ScalarNode):
            try:
                return self.constructor.construct_object(node, deep=True)
            except yaml.MarkedYAMLError as exc:
                raise MazebotError.at(
                    mark, f"bad value {short_repr(node.value)}: {exc.problem}"
                ) from None
            except RecursionError:
                raise
            except Exception as exc:  # a tagged scalar fails in many ways: !!bool x, !!int ''
                raise MazebotError.at(mark, f"bad value {short_repr(node.value)}: {exc}") from None
        if node.tag not in _PLAIN_TAGS:
            raise MazebotError.at(mark, f"YAML tag '{node.tag}' is not supported here")
        if id(node) in self.built:  # an alias: share what was built, never expand twice
            return self.built[id(node)]
        if id(node) in self.active:
            raise MazebotError.at(mark, "a YAML alias refers to itself")
        self.active.add(id(node))
        try:
            value = (
                self._seq(node, mark)
                if isinstance(node, yaml.SequenceNode)
                else self._map(node, mark)
            )
        finally:
            self.active.discard(id(node))
        self.built[id(node)] = value
        return value

    def _seq(self, node: yaml.Node, mark: Mark) -> Seq:
        seq = Seq(self.build(item) for item in node.value)
        seq.mark = mark
        seq.item_marks = [mark_of(item, self.file) for item in node.value]
        return seq

    def _map(self, node: yaml.Node, mark: Mark) -> Map:
        result = Map()
        result.mark = mark
        result.key_marks = {}
        result.value_marks = {}
        for key_node, value_node in node.value:
            key_mark = mark_of(key_node, self.file)
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise MazebotError.at(key_mark, "YAML merge keys (<<) are not supported")
            key = self.build(key_node)
            if not isinstance(key, str):
                raise MazebotError.at(key_mark, f"a key must be a name, not {short_repr(key)}")
            if key in result:
                raise MazebotError.at(key_mark, f"duplicate key '{key}'")
            result[key] = self.build(value_node)
            result.key_marks[key] = key_mark
            result.value_marks[key] = mark_of(value_node, self.file)
        return result
