"""Port declarations: every node type states its inputs and outputs in code.

A port has a name, a Python type, a default, a unit and a one-line doc. That declaration
is the single source for validation, `mazebot nodes`, docs/nodes.md, the editor schema
and the BehaviorTree.CPP node model.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mazebot.source import short_repr

REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "REQUIRED"})()
"""The default of a port that a tree must always set."""

# Each unit a port can declare, and the units a value may be written in, with factors.
UNITS: dict[str, dict[str, float]] = {
    "cm": {"cm": 1.0, "mm": 0.1, "m": 100.0},
    "cm/s": {"cm/s": 1.0, "mm/s": 0.1, "m/s": 100.0},
    "deg": {"deg": 1.0, "rad": 180.0 / math.pi},
    "deg/s": {"deg/s": 1.0, "rad/s": 180.0 / math.pi},
    "s": {"s": 1.0, "ms": 0.001, "min": 60.0},
}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-z/]+)\s*$")


@dataclass(frozen=True)
class KeyRef:
    """`{name}` in a port: an entry of the blackboard."""

    key: str


@dataclass(frozen=True)
class Port:
    """One input or output of a node type."""

    name: str
    type: type
    default: Any = REQUIRED
    unit: str = ""
    doc: str = ""
    direction: str = "in"  # "in" or "out"
    choices: tuple[str, ...] = ()
    sensor: bool = False  # the value names one of the robot's sensors
    low: float | None = None  # the least value a number may take
    counts_children: bool = False  # an integer that counts the node's children (below)
    form: Callable[[str], object] | None = None  # checks a string's form: ValueError if wrong

    @property
    def entry(self) -> bool:
        """The port holds an object that only the blackboard can carry (a map, a pose)."""
        return hasattr(self.type, "port_type")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED and self.direction == "in"

    @property
    def type_name(self) -> str:
        if self.sensor:
            return "sensor"
        if self.entry:
            return str(self.type.port_type)  # type: ignore[attr-defined]
        return {float: "number", int: "integer", bool: "boolean", str: "string"}[self.type]

    def check(self, value: Any) -> Any:
        """The value converted to this port's type and unit; ValueError says what is wrong."""
        if self.entry:
            default = f" such as {{{self.default.key}}}" if isinstance(self.default, KeyRef) else ""
            raise ValueError(
                f"expected a blackboard entry{default} holding a {self.type_name}, "
                f"got {short_repr(value)}"
            )
        if isinstance(value, str) and self.unit and self.type in (float, int):
            value = to_unit(value, self.unit)
        if self.type is bool:
            if not isinstance(value, bool):
                raise ValueError(f"expected true or false, got {short_repr(value)}")
            return value
        if self.type in (float, int):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"expected {self._number_words()}, got {short_repr(value)}")
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"expected a finite number, got {short_repr(value)}")
            if self.low is not None and value < self.low:
                raise ValueError(f"expected at least {self.low:g}, got {short_repr(value)}")
            if self.type is int:
                if value != int(value):
                    raise ValueError(f"expected a whole number, got {short_repr(value)}")
                return int(value)
            try:
                return float(value)
            except OverflowError:  # an int beyond the range of a float
                raise ValueError("expected a finite number, got one too large") from None
        if not isinstance(value, str):
            raise ValueError(f"expected a {self.type_name}, got {short_repr(value)}")
        if self.choices and value not in self.choices:
            raise ValueError(f"expected one of {', '.join(self.choices)}, got {short_repr(value)}")
        if self.form is not None:
            self.form(value)
        return value

    def check_count(self, value: int, children: int) -> str:
        """What is wrong with a count of `children` (a port that `counts_children`), or ''.

        As in BehaviorTree.CPP's Parallel, -1 is all the children, -2 all but one, and so
        on: a count must come to 1 to `children` (BehaviorTree.CPP rejects more than there
        are children, and a count that comes to 0 would decide before any child ran)."""
        if 1 <= value <= children or -children <= value <= -1:
            return ""
        got = short_repr(value)
        if children == 1:
            return f"expected 1 or -1 (the node has one child), got {got}"
        return (
            f"expected 1 to {children}, or -1 to -{children} counting back from all "
            f"{children} children (-1: all), got {got}"
        )

    def _number_words(self) -> str:
        kind = "a whole number" if self.type is int else "a number"
        return f"{kind} in {self.unit}" if self.unit else kind


def In(
    name: str,
    type: type,
    default: Any = REQUIRED,
    unit: str = "",
    doc: str = "",
    *,
    choices: tuple[str, ...] = (),
    sensor: bool = False,
    low: float | None = None,
    counts_children: bool = False,
    form: Callable[[str], object] | None = None,
) -> Port:
    """Declare an input port. `low` is the least value a number may take; a port that
    `counts_children` takes 1 to n, or -1 (all) to -n, for a node of n children; `form`
    checks a string (raising ValueError) when the tree loads."""
    return Port(name, type, default, unit, doc, "in", choices, sensor, low, counts_children, form)


def Out(name: str, type: type, unit: str = "", doc: str = "", default: Any = REQUIRED) -> Port:
    """Declare an output port: its value in a tree is the blackboard entry it writes
    (`default`, a KeyRef, where the tree names none)."""
    return Port(name, type, default, unit, doc, "out")


def Entry(name: str, type: type, doc: str, direction: str = "in") -> Port:
    """A port of an object only the blackboard carries (`type.port_type`: a map, a pose),
    in the entry named after the port unless the tree names another, as BehaviorTree.CPP's
    default `{name}` ports."""
    return Port(name, type, KeyRef(name), "", doc, direction)


def to_unit(text: str, unit: str) -> float:
    """'100 mm' -> 10.0 for unit 'cm'; a clear ValueError for a wrong or unknown unit."""
    match = _QUANTITY.match(text)
    if not match:
        raise ValueError(f"expected a number in {unit}, got {text!r}")
    number, written = float(match.group(1)), match.group(2)
    factors = UNITS.get(unit, {unit: 1.0})
    if written not in factors:
        kinds = ", ".join(factors)
        raise ValueError(f"'{written}' is not a unit of this port, which takes {kinds}")
    return number * factors[written]
