"""Reading tree files: YAML to a checked syntax tree, with includes and parameters.

A tree file has `params` (load-time values, overridable with --set), `trees` (named
trees), `main` (the tree to run), and may `include` other tree files (subtree libraries).
`ends_own_run: true` says the tree's success ends its run: reaching the goal does not.
A node is `Type` or `Type: body`; docs/tree-language.md describes the syntax.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mazebot.errors import Mark, MazebotError, Problems, unknown
from mazebot.node_type import NodeType
from mazebot.ports import KeyRef
from mazebot.registry import Registry
from mazebot.schema import Fields
from mazebot.source import Map, Seq, load_file, short_repr

_PARAM = re.compile(r"^(-?)\$([A-Za-z_][A-Za-z0-9_]*)$")
_KEY = re.compile(r"^\{([A-Za-z_][A-Za-z0-9_]*)\}$")
_KEY_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NAME_RULE = "letters, digits and _, not starting with a digit"

MAX_NODES = 10_000
"""The most nodes a tree file and its includes may hold, counted as written (a YAML alias
counts each time it is used). The shipped trees have fewer than 30."""


@dataclass(frozen=True)
class ParamRef:
    """`$name` (or `-$name`) in a port: a parameter of the file."""

    name: str
    negate: bool = False


@dataclass
class Node:
    """One node as written: its type, ports (literal, ParamRef or KeyRef) and children."""

    type: str
    mark: Mark
    path: str
    name: str = ""
    ports: dict[str, Any] = field(default_factory=dict)
    port_marks: dict[str, Mark] = field(default_factory=dict)  # where each port's name is
    value_marks: dict[str, Mark] = field(default_factory=dict)  # where each port's value is
    children: list[Node] = field(default_factory=list)
    written_children: int = 0  # as written, those with mistakes too

    @property
    def label(self) -> str:
        return self.name or self.type


@dataclass(frozen=True)
class Param:
    name: str
    value: Any
    mark: Mark


@dataclass
class TreeFile:
    """A tree file with everything it includes."""

    file: str
    main: str
    params: dict[str, Param]
    trees: dict[str, Node]
    blackboard: dict[str, Any]
    blackboard_marks: dict[str, Mark]
    description: str = ""
    ends_own_run: bool = False  # the tree's success ends the run, not the goal's first arrival


def read_tree_file(path: str | Path, registry: Registry, problems: Problems) -> TreeFile:
    """Parse a tree file and its includes. Mistakes go to `problems`, so that checks of
    the parts that did parse can add theirs and the file is rejected with all of them."""
    tree_file = _Reader(registry, problems).read(Path(path), None)
    assert tree_file is not None
    return tree_file


_UNREAD = object()
"""What `_Reader._load` gives for an include that cannot be read."""


class _Reader:
    def __init__(self, registry: Registry, problems: Problems) -> None:
        self.registry = registry
        self.problems = problems
        self.loaded: set[Path] = set()
        self.nodes = 0  # read so far, in every file

    def read(self, path: Path, included_at: Mark | None) -> TreeFile | None:
        """One file and, first, its includes; None if it cannot be read (reported)."""
        data = self._load(path, included_at)
        if data is _UNREAD:
            return None
        self.loaded.add(path.resolve())  # after reading: a path that cannot be read may not resolve
        file = str(path)
        top = Fields(data, self.problems, "", Mark(file, 1, 1))
        if data is None:
            self.problems.add(Mark(file, 1, 1), "the tree file is empty; it needs 'trees'")
        result = TreeFile(file, "", {}, {}, {}, {}, top.text("description", ""))
        result.ends_own_run = top.flag("ends_own_run", False)  # the file's own, not an include's
        self._includes(top, path, result)
        self._params(top, result)
        self._blackboard(top, result)
        own_trees = self._trees(top, result)
        if "trees" not in top.data and isinstance(data, Map):  # else already reported
            self.problems.add(top.mark, "missing 'trees': a tree file defines at least one tree")
        result.main = top.text("main", own_trees[0] if own_trees else "")
        if "main" in top.data and result.main not in result.trees:
            self.problems.add(top.where("main"), unknown("tree", result.main, result.trees))
        if not result.main and "trees" in top.data and top.data["trees"] in (None, {}):
            self.problems.add(top.where("trees"), "'trees' is empty: define at least one tree")
        top.done()
        return result

    def _load(self, path: Path, included_at: Mark | None) -> Any:
        """The file's YAML; `_UNREAD` for an include that cannot be read (reported where it
        is included). The main file's own errors are raised."""
        try:
            return load_file(path, "tree file")
        except MazebotError as error:
            if included_at is None:
                raise
            problem = error.problems[0]
            if problem.mark is not None:  # a YAML mistake: shown where it is, in the library
                self.problems.add(
                    problem.mark, f"{problem.message} (in a file included at {included_at})"
                )
            else:  # a file that cannot be read: "lib.yaml: cannot read tree file: ..."
                reason = problem.message.removeprefix(f"{path}: ")
                self.problems.add(included_at, f"cannot include {path}: {reason}")
            return _UNREAD

    def _includes(self, top: Fields, path: Path, result: TreeFile) -> None:
        """Read each included file once, relative to this one, and merge it in."""
        for inc, mark in top.sequence("include"):
            if not isinstance(inc, str):
                self.problems.add(mark, f"an include is a file name, got {short_repr(inc)}")
                continue
            inc_path = path.parent / inc
            try:
                seen, exists = inc_path.resolve() in self.loaded, inc_path.exists()
            except (OSError, ValueError) as exc:  # a NUL in the name, a name too long
                self.problems.add(mark, f"cannot include '{inc}': {exc}")
                continue
            if seen:
                continue
            if not exists:
                self.problems.add(mark, f"included file '{inc}' not found (looked for {inc_path})")
                continue
            included = self.read(inc_path, mark)
            if included is not None:
                self._merge(result, included)

    def _params(self, top: Fields, result: TreeFile) -> None:
        for name, value, mark in top.items("params"):
            if not _KEY_NAME.match(name):
                self.problems.add(mark, f"'{name}' is not a parameter name ({_NAME_RULE})")
            if isinstance(value, (dict, list)) or value is None:
                self.problems.add(mark, f"parameter '{name}' must be a number, string or boolean")
                value = None  # reported here; its uses say no more
            elif _not_finite(value):
                self.problems.add(
                    top.data["params"].value_mark(name),
                    f"parameter '{name}' must be a finite number, got {value}",
                )
                value = None
            result.params[name] = Param(name, value, mark)

    def _blackboard(self, top: Fields, result: TreeFile) -> None:
        for key, value, mark in top.items("blackboard"):
            if not _KEY_NAME.match(key):
                self.problems.add(mark, f"'{key}' is not a blackboard entry name ({_NAME_RULE})")
            if _not_finite(value):
                self.problems.add(
                    top.data["blackboard"].value_mark(key),
                    f"blackboard entry '{key}' must be a finite number, got {value}",
                )
            result.blackboard[key] = value
            result.blackboard_marks[key] = mark

    def _trees(self, top: Fields, result: TreeFile) -> list[str]:
        """The file's own trees, in order (an included tree of the same name is an error)."""
        own_trees: list[str] = []
        for name, value, mark in top.items("trees"):
            if name in result.trees:
                first = result.trees[name].mark
                self.problems.add(mark, f"tree '{name}' is already defined at {first}")
                continue
            if self.registry.get(name) is not None:
                self.problems.add(mark, f"tree '{name}' has the name of a node type; rename it")
            node = self.node(value, top.child("trees").where(name), name)
            if node is not None:
                result.trees[name] = node
                own_trees.append(name)
        return own_trees

    def _merge(self, into: TreeFile, included: TreeFile) -> None:
        for name, node in included.trees.items():
            if name in into.trees:
                self.problems.add(
                    node.mark, f"tree '{name}' is already defined at {into.trees[name].mark}"
                )
            into.trees[name] = node
        into.params.update(included.params)
        into.blackboard.update(included.blackboard)
        into.blackboard_marks.update(included.blackboard_marks)

    def node(self, value: Any, mark: Mark, path: str) -> Node | None:
        """A node from `Type` or `Type: body`."""
        if isinstance(value, str):
            type_name, body, body_mark = value, None, mark
        elif isinstance(value, Map) and len(value) == 1:
            type_name = next(iter(value))
            body, body_mark, mark = (
                value[type_name],
                value.value_mark(type_name),
                value.key_mark(type_name),
            )
        else:
            if isinstance(value, Map) and self._side_by_side(value, path, set()):
                return None
            self.problems.add(
                getattr(value, "mark", mark),
                "expected a node: a node type, or a mapping of one node type to its ports",
                path,
            )
            return None
        node_type = self.registry.get(type_name)
        here = f"{path}/{type_name}"
        if node_type is None:
            self.problems.add(mark, self.registry.unknown_node(type_name), path)
            return None
        self.nodes += 1
        if self.nodes > MAX_NODES:
            if self.nodes == MAX_NODES + 1:  # said once, where the limit is passed
                self.problems.add(
                    mark,
                    f"more than {MAX_NODES} nodes in the tree file and its includes "
                    "(a YAML alias counts each time it is used)",
                    path,
                )
            return None
        node = Node(type_name, mark, here)
        if node_type.category == "control":
            if isinstance(body, Seq):
                body = _with_children(body)
            count = self._body(node, body, body_mark, "children")
        elif node_type.category == "decorator":
            if not self._decorator_body_ok(node, node_type, body):
                return None
            count = self._body(node, _decorated(body, body_mark), body_mark, "child")
        else:
            count = self._body(node, body, body_mark, None)
        node.written_children = count or 0
        lo, hi = node_type.children
        if count is not None and (count < lo or (hi is not None and count > hi)):
            self.problems.add(mark, _children_message(type_name, node_type.category, count), here)
        return node

    def _decorator_body_ok(self, node: Node, node_type: NodeType, body: Any) -> bool:
        """False, reported, for a decorator given a list of children, or its child written
        beside its ports."""
        if isinstance(body, Seq):
            message = _children_message(node.type, "decorator", len(body))
            self.problems.add(node.mark, message, node.path)
            return False
        allowed = {"name", *(p.name for p in node_type.ports)}
        return not (
            isinstance(body, Map)
            and "child" not in body
            and self._side_by_side(body, node.path, allowed)
        )

    def _side_by_side(self, value: Map, path: str, allowed: set[str]) -> bool:
        """Report a node written beside its own ports, or nodes beside each other, in one
        mapping (a mistake of indentation); False when `value` is neither.

        `- DriveUntil:` followed by `sensor: front` at the same indentation is the mapping
        {DriveUntil: None, sensor: front}, not DriveUntil with a port. Keys in `allowed`
        belong where they are (the ports of a decorator whose child this is)."""
        types = [key for key in value if self.registry.get(key) is not None]
        others = [key for key in value if key not in types and key not in allowed]
        if len(types) == 1 and others:
            node_type, first = types[0], value.key_mark(types[0])
            ports = ", ".join(f"'{key}'" for key in others)
            ports = f"ports {ports} are" if len(others) > 1 else f"port {ports} is"
            self.problems.add(
                value.key_mark(others[0]),
                f"{ports} written at the level of {node_type}, making one mapping of "
                f"{len(value)} keys: indent the ports under the node, further in than "
                f"'{node_type}' (line {first.line}, column {first.column})",
                path,
            )
            return True
        if len(types) > 1:
            self.problems.add(
                value.key_mark(types[1]),
                f"one node expected, got {len(types)} side by side in one mapping "
                f"({', '.join(types)}): give each its own list item, '- {types[1]}', "
                "or indent it under the node it belongs to",
                path,
            )
            return True
        return False

    def _body(self, node: Node, body: Any, mark: Mark, children_key: str | None) -> int | None:
        """Read ports and children into `node`; the number of children as written (also
        those with mistakes), or None when the body is malformed and already reported."""
        count: int | None = 0
        if body is None:
            return count
        if not isinstance(body, Map):
            what = "its ports" if children_key is None else f"its ports and {children_key}"
            self.problems.add(
                mark, f"{node.type} takes a mapping of {what}, got {short_repr(body)}", node.path
            )
            return None
        for key, value in body.items():
            key_mark, value_mark = body.key_mark(key), body.value_mark(key)
            if key == "name":
                if isinstance(value, (str, int, float)) and not _not_finite(value):
                    node.name = str(value)
                else:
                    self.problems.add(
                        value_mark, f"'name' must be a name, got {short_repr(value)}", node.path
                    )
            elif key == children_key == "children":
                if not isinstance(value, Seq):
                    self.problems.add(value_mark, "'children' must be a list of nodes", node.path)
                    count = None
                    continue
                count = len(value)
                for i, item in enumerate(value):
                    child = self.node(item, value.item_mark(i), f"{node.path}[{i}]")
                    if child is not None:
                        node.children.append(child)
            elif key == children_key == "child":
                if isinstance(value, Seq):
                    self.problems.add(
                        value_mark, _children_message(node.type, "decorator", len(value)), node.path
                    )
                    count = None
                    continue
                count = 1
                child = self.node(value, value_mark, node.path)
                if child is not None:
                    node.children.append(child)
            else:
                node.ports[key] = self.port_value(value, value_mark, node.path, key)
                node.port_marks[key] = key_mark
                node.value_marks[key] = value_mark
        return count

    def port_value(self, value: Any, mark: Mark, path: str, port: str) -> Any:
        """A literal, ParamRef or KeyRef; None for a value that is no port value (reported)."""
        if isinstance(value, str):
            if m := _PARAM.match(value):
                return ParamRef(m.group(2), bool(m.group(1)))
            if m := _KEY.match(value):
                return KeyRef(m.group(1))
            return value
        if isinstance(value, Map) and len(value) == 1 and next(iter(value.values())) is None:
            key = next(iter(value))
            if _KEY_NAME.match(key):
                return KeyRef(key)
        if isinstance(value, (dict, list)) or value is None:
            self.problems.add(
                mark,
                f"port '{port}' takes a value, a $parameter or a {{blackboard}} entry, got {short_repr(value)}",
                path,
            )
            return None
        return value


def _not_finite(value: Any) -> bool:
    """NaN or an infinity: a number no port, parameter or entry may hold."""
    return isinstance(value, float) and not math.isfinite(value)


def _with_children(items: Seq) -> Map:
    body = Map(children=items)
    body.mark, body.key_marks, body.value_marks = items.mark, {}, {"children": items.mark}
    return body


def _decorated(body: Any, body_mark: Mark) -> Any:
    """A decorator's body with its child under `child`, where it was written alone (a node
    type, or `Type: ports`) or left out."""
    if (
        body is None
        or isinstance(body, str)
        or (isinstance(body, Map) and len(body) == 1 and next(iter(body))[:1].isupper())
    ):
        return _with_child(body, body_mark)
    return body


def _with_child(child: Any, mark: Mark) -> Map:
    body = Map(child=child) if child is not None else Map()
    body.mark, body.key_marks, body.value_marks = mark, {}, {"child": mark}
    return body


def _children_message(type_name: str, category: str, count: int) -> str:
    if category == "decorator":
        return f"{type_name} is a decorator and takes exactly one child, got {count}"
    if category == "control":
        return f"{type_name} needs at least one child, got {count}"
    return f"{type_name} is a leaf and takes no children"
