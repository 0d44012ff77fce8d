"""The base of every leaf node: a py_trees behaviour whose ports are declared in code."""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees

from mazebot.context import RunContext
from mazebot.errors import MazebotError
from mazebot.ports import Port


class BlackboardKey(str):
    """A port value that names a blackboard entry of the run, not a literal."""


class Leaf(py_trees.behaviour.Behaviour):
    """A leaf with declared ports.

    Literal port values become attributes once, at construction. Inputs bound to the
    blackboard are read into the same attributes in `initialise`, each time the node
    starts; outputs are written with `write`. The run's context arrives in `setup`.
    """

    ports: ClassVar[tuple[Port, ...]] = ()
    category: ClassVar[str] = "action"  # "action" or "condition"
    ctx: RunContext

    def __init__(self, name: str, values: dict[str, Any]) -> None:
        super().__init__(name)
        self._reads: list[tuple[str, str]] = []
        self._writes: dict[str, str] = {}
        for port in self.ports:
            value = values.get(port.name, port.default)
            if port.direction == "out":
                self._writes[port.name] = str(value)
            elif isinstance(value, BlackboardKey):
                self._reads.append((port.name, str(value)))
            else:
                setattr(self, port.name, value)

    def setup(self, **kwargs: Any) -> None:
        """Receive the run's context (`ctx=`), as py_trees passes setup arguments down."""
        self.ctx = kwargs["ctx"]

    def initialise(self) -> None:
        """Read the inputs that come from the blackboard; subclasses call this first."""
        blackboard = self.ctx.blackboard
        for port_name, key in self._reads:
            if not blackboard.exists(key):
                raise MazebotError(
                    f"{self.name}: blackboard entry '{key}' has no value yet: the node that "
                    "writes it has not run (give it a first value under 'blackboard')"
                )
            setattr(self, port_name, blackboard.get(key))

    def write(self, port_name: str, value: Any) -> None:
        """Write an output port's blackboard entry."""
        self.ctx.blackboard.set(self._writes[port_name], value)

    @classmethod
    def check_values(cls, values: dict[str, Any]) -> list[str]:
        """What is wrong with the node's port values together, when the tree loads (a
        value from the blackboard is a BlackboardKey or KeyRef here, and may be skipped)."""
        return []

    @classmethod
    def summary(cls) -> str:
        """The first line of the docstring: the node's one-line doc."""
        return (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
