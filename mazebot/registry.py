"""The node registry: every node type by name, with its declared ports.

The language's control nodes are built in; leaves and backends come through entry
points (`mazebot.behaviours`, `mazebot.backends`), the project's own among them, so a
third-party package adds nodes exactly as mazebot does. A tree never names an import path.
"""

from __future__ import annotations

from collections.abc import Iterable
from importlib.metadata import EntryPoint, entry_points
from typing import Any

from mazebot.controls import CONTROLS
from mazebot.errors import MazebotError, unknown
from mazebot.node_type import CATEGORIES, SUBTREE, SUBTREE_TYPE, Build, NodeType

__all__ = ["SUBTREE", "Build", "NodeType", "Registry", "default_registry", "discover"]


class Registry:
    """Node types and backends by name."""

    def __init__(self, node_types: Iterable[NodeType] = ()) -> None:
        self.node_types: dict[str, NodeType] = {}
        self.backends: dict[str, EntryPoint] = {}
        for node_type in node_types:
            self.add(node_type)

    def add(self, node_type: NodeType) -> None:
        if node_type.category not in CATEGORIES:
            raise MazebotError(
                f"node type '{node_type.name}' has unknown category '{node_type.category}'"
            )
        existing = self.node_types.get(node_type.name)
        if existing is not None and existing.origin != node_type.origin:
            raise MazebotError(
                f"node type '{node_type.name}' is registered twice: by {existing.origin} "
                f"and by {node_type.origin}"
            )
        self.node_types[node_type.name] = node_type

    def add_plugin(self, entry_point: EntryPoint) -> None:
        """Register the node types an entry point of `mazebot.behaviours` names."""
        origin = f"{entry_point.group}:{entry_point.name}"
        try:
            nodes = entry_point.load()
        except Exception as exc:  # a broken plugin must say which one it is
            raise MazebotError(
                f"cannot load node plugin {origin} ({entry_point.value}): {exc}"
            ) from exc
        for node in nodes:
            self.add(node if isinstance(node, NodeType) else NodeType.leaf(node, origin))

    def get(self, name: str) -> NodeType | None:
        return self.node_types.get(name)

    def unknown_node(self, name: str) -> str:
        return unknown("node type", name, self.node_types)

    def backend(self, name: str) -> Any:
        """The factory of a backend, loaded on first use."""
        if name not in self.backends:
            raise MazebotError(unknown("backend", name, self.backends))
        try:
            return self.backends[name].load()
        except ImportError as exc:
            raise MazebotError(f"backend '{name}' cannot be loaded: {exc}") from exc


def discover(extra: Iterable[EntryPoint] = ()) -> Registry:
    """The registry of built-in controls, every installed plugin, and `extra` entry points."""
    registry = Registry((*CONTROLS, SUBTREE_TYPE))
    found = [*entry_points(group="mazebot.behaviours"), *entry_points(group="mazebot.backends")]
    for entry_point in sorted([*found, *extra], key=lambda e: (e.group, e.name)):
        if entry_point.group == "mazebot.behaviours":
            registry.add_plugin(entry_point)
        elif entry_point.group == "mazebot.backends":
            registry.backends[entry_point.name] = entry_point
    return registry


_default: Registry | None = None


def default_registry() -> Registry:
    """The process's registry, discovered once."""
    global _default
    if _default is None:
        _default = discover()
    return _default
