"""What a node type is: its name, category, ports and how to build it (`NodeType`).

Its own module so that the control nodes (`mazebot.controls`) declare theirs without
importing the registry that collects them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from py_trees.behaviour import Behaviour

from mazebot.ports import In, Port

Build = Callable[[str, dict[str, Any], list[Behaviour]], Behaviour]
"""Makes the py_trees object of a node: (name, port values, children) -> behaviour."""

SUBTREE = "SubTree"
CATEGORIES = ("action", "condition", "control", "decorator", "subtree")


@dataclass(frozen=True)
class NodeType:
    """One kind of node a tree may use."""

    name: str
    category: str
    doc: str
    build: Build
    ports: tuple[Port, ...] = ()
    origin: str = "mazebot"
    check: Callable[[dict[str, Any]], list[str]] | None = None
    """What is wrong with a node's port values taken together (each port's own check has
    passed), when the tree loads; values from the blackboard are not known yet."""

    @classmethod
    def control(cls, name: str, doc: str, build: Build, ports: tuple[Port, ...] = ()) -> NodeType:
        return cls(name, "control", doc, build, ports)

    @classmethod
    def decorator(cls, name: str, doc: str, build: Build, ports: tuple[Port, ...] = ()) -> NodeType:
        return cls(name, "decorator", doc, build, ports)

    @classmethod
    def leaf(cls, leaf_class: Any, origin: str = "mazebot") -> NodeType:
        """The node type of a `mazebot.node.Leaf` subclass, named after the class."""
        return cls(
            name=leaf_class.__name__,
            category=leaf_class.category,
            doc=leaf_class.summary(),
            build=lambda name, values, children: leaf_class(name, values),
            ports=tuple(leaf_class.ports),
            origin=origin,
            check=leaf_class.check_values,
        )

    @property
    def children(self) -> tuple[int, int | None]:
        """How many children it takes: (least, most); None is no limit."""
        return {"control": (1, None), "decorator": (1, 1)}.get(self.category, (0, 0))

    def port(self, name: str) -> Port | None:
        return next((p for p in self.ports if p.name == name), None)


SUBTREE_TYPE = NodeType(
    SUBTREE,
    "subtree",
    "Runs another tree of the file in place; other ports remap its blackboard entries.",
    build=lambda name, values, children: children[0],
    ports=(
        In("id", str, doc="name of the tree to run"),
        In("_autoremap", bool, False, doc="share every blackboard entry with the parent"),
    ),
)
