"""Compiling a tree file into py_trees objects, once, before anything runs.

Parameters are substituted and every port is checked against its declaration; SubTrees
are expanded in place with their blackboard entries remapped, so ticking the result costs
what a hand-built py_trees tree costs. The blackboard is checked too: every entry a node
reads must be written by a node before it (in tick order) or be given in the file.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from py_trees.behaviour import Behaviour

from mazebot.errors import Mark, MazebotError, Problems, unknown
from mazebot.node import BlackboardKey
from mazebot.ports import REQUIRED, KeyRef, Port
from mazebot.registry import SUBTREE, NodeType, Registry, default_registry
from mazebot.source import load_text
from mazebot.treefile import MAX_NODES, Node, ParamRef, TreeFile, read_tree_file

_QUANTITY = re.compile(r"^\s*([-+]?)\s*((?:\d|\.\d).*)$")  # a number, maybe with a unit


@dataclass
class CompiledTree:
    """A tree ready to tick: its py_trees root and what the run needs to know of it."""

    root: Behaviour
    source: TreeFile
    params: dict[str, Any]
    keys: set[str]
    paths: dict[int, str] = field(default_factory=dict)  # id(behaviour) -> path in the tree
    values: dict[int, dict[str, Any]] = field(default_factory=dict)  # id(Node) -> checked ports
    node_types: dict[str, Any] = field(default_factory=dict)  # the registry's types, by name


def parse_overrides(assignments: Iterable[str]) -> dict[str, Any]:
    """`NAME=VALUE` strings (from --set) to values, read as YAML scalars."""
    overrides: dict[str, Any] = {}
    for text in assignments:
        name, sep, raw = text.partition("=")
        if not sep or not name.strip():
            raise MazebotError(f"--set {text}: expected NAME=VALUE, e.g. --set stop_cm=12")
        value = load_text(raw, f"--set {name}") if raw.strip() else ""
        wrong = _override_problem(value)
        if wrong:
            raise MazebotError(f"--set {text}: {wrong}")
        overrides[name.strip()] = value
    return overrides


def _override_problem(value: Any) -> str:
    """What is wrong with a parameter's value from --set, or '' (the ports it feeds check
    the rest, each against its own type, when the tree compiles)."""
    if value is None:
        return "a parameter takes a number, string or boolean, got nothing (null)"
    if isinstance(value, (bool, str, int)):
        return ""
    if isinstance(value, float):
        return "" if math.isfinite(value) else f"a parameter takes a finite number, got {value}"
    return "a parameter takes a number, string or boolean"


def compile_tree(
    path: str | Path,
    overrides: Mapping[str, Any] | None = None,
    sensors: Iterable[str] | None = None,
    registry: Registry | None = None,
    maze: Mapping[str, Any] | None = None,
) -> CompiledTree:
    """Load, check and compile a tree file; any mistake rejects the file as a whole.

    `maze` gives parameters from the run's maze (mazebot.maze_params): each sets the file's
    parameter of its name, if it has one, unless `overrides` does."""
    registry = registry or default_registry()
    problems = Problems()
    try:
        source = read_tree_file(path, registry, problems)
        given = {k: v for k, v in (maze or {}).items() if k in source.params}
        given.update(overrides or {})
        return _Compiler(source, registry, given, sensors, problems).compile()
    except RecursionError:  # nodes, or subtrees calling subtrees, ~1000 deep
        raise MazebotError.at(Mark(str(path), 1, 1), "the tree is nested too deeply") from None


class _Scope:
    """How a (sub)tree instance's blackboard names map onto the run's entries."""

    def __init__(self, names: dict[str, Any], parent: _Scope | None, prefix: str) -> None:
        self.names = names  # local name -> KeyRef(global key) or a literal value
        self.parent = parent
        self.prefix = prefix  # private entries of a subtree instance; "" = share with parent

    def resolve(self, key: str) -> Any:
        if key in self.names:
            return self.names[key]
        if self.parent is not None and not self.prefix:
            return self.parent.resolve(key)
        return KeyRef(f"{self.prefix}{key}")


class _Compiler:
    def __init__(
        self,
        source: TreeFile,
        registry: Registry,
        overrides: dict[str, Any],
        sensors: Iterable[str] | None,
        problems: Problems,
    ) -> None:
        self.source = source
        self.registry = registry
        self.overrides = overrides
        self.sensors = tuple(sensors) if sensors is not None else None
        self.problems = problems
        self.resolved: dict[int, dict[str, Any]] = {}
        self.written: dict[str, Port | None] = {}
        self.paths: dict[int, str] = {}
        self.instances = 0
        self.built = 0  # node instances, subtrees expanded
        self.initial = dict(source.blackboard)  # as written, before any port converted it

    def compile(self) -> CompiledTree:
        for name, value in self.overrides.items():
            if name not in self.source.params:
                self.problems.add(None, "--set: " + unknown("parameter", name, self.source.params))
            elif wrong := _override_problem(value):
                self.problems.add(None, f"--set {name}: {wrong}")
        for tree in self.source.trees.values():
            self._resolve_all(tree)
        for key in self.source.blackboard:
            self.written[key] = None
        self.construct = not self.problems  # with mistakes, only check the instances
        main = self.source.main
        root = None
        if main in self.source.trees:
            root = self._build(self.source.trees[main], _Scope({}, None, ""), [main], main)
        self.problems.raise_if_any()
        assert root is not None
        params = {name: self.overrides.get(name, p.value) for name, p in self.source.params.items()}
        return CompiledTree(
            root,
            self.source,
            params,
            set(self.written),
            self.paths,
            self.resolved,
            self.registry.node_types,
        )

    # -- ports: parameters substituted, values checked, once per node as written --

    def _resolve_all(self, node: Node) -> None:
        self.resolved[id(node)] = self._resolve(node)
        for child in node.children:
            self._resolve_all(child)

    def _resolve(self, node: Node) -> dict[str, Any]:
        node_type = self.registry.get(node.type)
        assert node_type is not None
        values: dict[str, Any] = {}
        for key, raw in node.ports.items():
            mark = node.value_marks[key]
            port = node_type.port(key)
            if raw is None and port is not None:  # no port value; the reader reported it
                continue
            if node.type == SUBTREE and port is None:  # a remap: the ports it feeds check it
                value = self._param(raw, mark, node.path) if isinstance(raw, ParamRef) else raw
                if isinstance(value, float) and not math.isfinite(value):  # even if none does
                    self.problems.add(
                        mark, f"port '{key}': expected a finite number, got {value}", node.path
                    )
                values[key] = value
                continue
            if port is None:
                names = [p.name for p in node_type.ports]
                self.problems.add(
                    node.port_marks[key], unknown(f"port of {node.type}", key, names), node.path
                )
                continue
            if isinstance(raw, KeyRef) and node_type.category in ("control", "decorator"):
                self.problems.add(  # their py_trees objects take their ports once, when built
                    mark,
                    f"port '{key}' of {node.type} takes a value or a $parameter, "
                    "not a blackboard entry",
                    node.path,
                )
                continue
            values[key] = self._port_value(port, raw, mark, node.path)
        self._defaults_and_checks(node, node_type, values)
        if node.type == SUBTREE:
            self._check_subtree(node, values)
        return values

    def _defaults_and_checks(self, node: Node, node_type: NodeType, values: dict[str, Any]) -> None:
        """The defaults of the ports not written (a required one missing is reported), then
        the node type's own check of its ports together, and counts of children."""
        for port in node_type.ports:
            if port.name not in node.ports:
                if port.default is REQUIRED:
                    self.problems.add(
                        node.mark, f"{node.type} needs port '{port.name}' ({port.doc})", node.path
                    )
                else:
                    values[port.name] = port.default
        if node_type.check is not None and len(values) == len(node_type.ports):
            for wrong in node_type.check(values):  # every port has a good value: together?
                self.problems.add(node.mark, wrong, node.path)
        for port in node_type.ports:
            count = values.get(port.name)
            if port.counts_children and isinstance(count, int) and node.written_children:
                wrong = port.check_count(count, node.written_children)
                if wrong:
                    mark = node.value_marks.get(port.name, node.mark)
                    self.problems.add(mark, f"port '{port.name}': {wrong}", node.path)

    def _check_subtree(self, node: Node, values: dict[str, Any]) -> None:
        """A SubTree's id and _autoremap are read when the file loads; the id must name a
        tree of the file."""
        for key in ("id", "_autoremap"):
            if isinstance(values.get(key), KeyRef):
                self.problems.add(
                    node.value_marks[key],
                    f"port '{key}' of SubTree is read when the file loads; it takes a value "
                    "or a $parameter, not a blackboard entry",
                    node.path,
                )
        tree_id = values.get("id")
        if isinstance(tree_id, str) and tree_id not in self.source.trees:
            self.problems.add(
                node.value_marks["id"], unknown("tree", tree_id, self.source.trees), node.path
            )

    def _port_value(self, port: Port, raw: Any, mark: Mark, path: str) -> Any:
        if port.direction == "out":
            if not isinstance(raw, KeyRef):
                self.problems.add(
                    mark,
                    f"output port '{port.name}' must name a blackboard entry, e.g. {{{port.name}}}",
                    path,
                )
            return raw
        if isinstance(raw, KeyRef):
            return raw
        value = self._param(raw, mark, path) if isinstance(raw, ParamRef) else raw
        return self._check(port, value, mark, path, raw)

    def _param(self, ref: ParamRef, mark: Mark, path: str) -> Any:
        param = self.source.params.get(ref.name)
        if param is None:
            self.problems.add(mark, unknown("parameter", ref.name, self.source.params), path)
            return None
        value = self.overrides.get(ref.name, param.value)
        if ref.negate and value is not None:  # None: a bad parameter, already reported
            if isinstance(value, str) and (quantity := _QUANTITY.match(value)):  # "5 cm"
                sign, rest = quantity.groups()
                return rest if sign == "-" else "-" + rest
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                self.problems.add(
                    mark, f"-${ref.name} needs a number, but {ref.name} is {value!r}", path
                )
                return None
            return -value
        return value

    def _check(self, port: Port, value: Any, mark: Mark, path: str, raw: Any) -> Any:
        if value is None:
            return None
        origin = ""
        if isinstance(raw, ParamRef):
            origin = " (from --set)" if raw.name in self.overrides else f" (from ${raw.name})"
        elif isinstance(raw, KeyRef):
            origin = f" (the value of '{raw.key}' under 'blackboard')"
        try:
            value = port.check(value)
        except ValueError as exc:
            self.problems.add(mark, f"port '{port.name}': {exc}{origin}{self._ref_hint(raw)}", path)
            return None
        if port.sensor and self.sensors is not None and value not in self.sensors:
            message = unknown("sensor", value, self.sensors)
            if hint := self._ref_hint(raw):  # `sensor: side`, where side is a parameter
                message = message.partition("; did you mean")[0] + hint
            self.problems.add(mark, f"port '{port.name}': {message}", path)
        return value

    def _ref_hint(self, raw: Any) -> str:
        """ "; did you mean '$stop_cm'?" for a plain word, rejected by its port, that names a
        parameter of the file (or '{key}' for an entry given under 'blackboard')."""
        if not isinstance(raw, str):
            return ""
        sign, name = ("-", raw[1:]) if raw.startswith("-") else ("", raw)
        if name in self.source.params:
            return f"; did you mean '{sign}${name}'?"
        if not sign and name in self.source.blackboard:
            return f"; did you mean '{{{name}}}'?"
        return ""

    # -- instances: subtrees expanded, blackboard remapped and checked, py_trees built --

    def _build(
        self, node: Node, scope: _Scope, stack: list[str], tree: str = ""
    ) -> Behaviour | None:
        """The py_trees object of one node instance; a tree's root is named after the tree.

        None when the instance has a mistake, or when only checking."""
        values = dict(self.resolved[id(node)])
        node_type = self.registry.get(node.type)
        assert node_type is not None
        if node.type == SUBTREE:
            return self._subtree(node, values, scope, stack)
        self.built += 1
        if self.built > MAX_NODES:
            if self.built == MAX_NODES + 1:  # said once, at the node that passes the limit
                self.problems.add(
                    node.mark,
                    f"the tree expands to more than {MAX_NODES} nodes (each SubTree is "
                    "expanded in place, so subtrees that use others twice double at each level)",
                    node.path,
                )
            self.construct = False
            return None
        for port in node_type.ports:
            value = values.get(port.name)
            if isinstance(value, KeyRef):
                values[port.name] = self._key(port, value, scope, node, port.direction == "out")
        for port in node_type.ports:  # a node's outputs count as written after its inputs
            if port.direction == "out" and isinstance(values.get(port.name), BlackboardKey):
                self.written.setdefault(str(values[port.name]), port)
        children = [self._build(child, scope, stack) for child in node.children]
        if not self.construct or any(child is None for child in children):
            return None
        name = node.name or tree or node.type
        behaviour = node_type.build(name, values, [c for c in children if c is not None])
        self.paths[id(behaviour)] = node.path
        return behaviour

    def _key(self, port: Port, ref: KeyRef, scope: _Scope, node: Node, output: bool) -> Any:
        target = scope.resolve(ref.key)
        mark = node.value_marks.get(port.name, node.mark)
        if not isinstance(target, KeyRef):  # a subtree port bound to a literal
            if output:
                self.problems.add(
                    mark, f"output port '{port.name}' is bound to a constant", node.path
                )
            return self._check(port, target, mark, node.path, None)
        if not output:
            writer = self.written.get(target.key, "unwritten")
            if writer == "unwritten":
                self.problems.add(
                    mark,
                    f"blackboard entry '{ref.key}' is read before any node writes it "
                    "(write it earlier in the tree, or give it under 'blackboard')",
                    node.path,
                )
            elif (
                isinstance(writer, Port)
                and writer.type_name != port.type_name
                and not (writer.type is int and port.type is float)
            ):
                self.problems.add(
                    mark,
                    f"port '{port.name}' takes a {port.type_name}, but '{ref.key}' holds a "
                    f"{writer.type_name}",
                    node.path,
                )
            if target.key in self.initial:  # given under 'blackboard': it must suit the port
                value = self._check(port, self.initial[target.key], mark, node.path, target)
                if value is not None:
                    self.source.blackboard[target.key] = value  # in the port's type and unit
        return BlackboardKey(target.key)

    def _subtree(
        self, node: Node, values: dict[str, Any], scope: _Scope, stack: list[str]
    ) -> Behaviour | None:
        tree_id = values.get("id")
        if tree_id not in self.source.trees:
            return None
        if tree_id in stack:
            cycle = " -> ".join([*stack[stack.index(tree_id) :], tree_id])
            self.problems.add(node.mark, f"subtree cycle: {cycle}", node.path)
            return None
        self.instances += 1
        names: dict[str, Any] = {}
        for key, value in values.items():
            if key in ("id", "_autoremap"):
                continue
            names[key] = scope.resolve(value.key) if isinstance(value, KeyRef) else value
        prefix = "" if values.get("_autoremap") else f"{tree_id}{self.instances}_"
        inner = _Scope(names, scope, prefix)
        root = self.source.trees[tree_id]
        behaviour = self._build(root, inner, [*stack, tree_id], tree_id)
        if behaviour is not None and node.name:
            behaviour.name = node.name  # the instance's name wins over its definition's
        return behaviour
