"""Reading checked fields out of a YAML mapping, with marks for every mistake.

Tree, maze, robot and scenario files all read their fields through `Fields`, so they reject
bad input the same way: where, what was expected, and a did-you-mean for unknown keys.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mazebot.errors import Mark, Problems, unknown
from mazebot.source import Map, Seq


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return "nothing" if value is None else type(value).__name__


def show_number(value: float) -> str:
    """A number as a message shows it: 2.5, -3, nan, inf, and a huge integer by its size
    (a 400-digit integer is never written out, nor turned into a float)."""
    if isinstance(value, int) and not -(10**15) < value < 10**15:
        try:
            digits = len(str(abs(value)))
        except ValueError:  # more digits than Python converts to text
            digits = math.floor(math.log10(abs(value))) + 1
        return f"{'a negative' if value < 0 else 'a'} {digits}-digit integer"
    return str(value) if isinstance(value, int) else f"{value:g}"


@dataclass(frozen=True)
class Range:
    """Where a number of a file may lie: from `low` to `high`, and above 0 when `positive`.

    Every number a file gives has one: NaN, infinity and integers too large for a float are
    outside them all."""

    low: float
    high: float
    positive: bool = False

    def __str__(self) -> str:
        """'from 1 to 100', or 'greater than 0 and at most 100'."""
        if self.positive and self.low <= 0:
            return f"greater than 0 and at most {self.high:g}"
        return f"from {self.low:g} to {self.high:g}"

    def problem(self, key: str, value: float, whole: bool = False) -> str:
        """What is wrong with `value` of `key`, or '' when it is within the range.

        Compares without converting to float, so an integer of any size is judged, never
        raised on."""
        if isinstance(value, float) and not math.isfinite(value):
            kind = "a whole number" if whole else "a finite number"
            return f"'{key}' must be {kind} {self}, got {value}"
        if self.positive and value <= 0:
            return f"'{key}' must be greater than 0, got {show_number(value)}"
        if value < self.low:
            return f"'{key}' must be at least {self.low:g}, got {show_number(value)}"
        if value > self.high:
            return f"'{key}' must be at most {self.high:g}, got {show_number(value)}"
        return ""

    def stand_in(self) -> float:
        """A value within the range, returned for a bad one (already reported), so that
        the checks that follow do not trip over it before the file is rejected."""
        if self.low > 0 or not self.positive:
            return min(max(0.0, self.low), self.high)
        return self.high


class Fields:
    """Checked access to the keys of one mapping; problems go to a shared `Problems`."""

    def __init__(self, data: Any, problems: Problems, path: str, mark: Mark) -> None:
        self.problems = problems
        self.path = path
        if isinstance(data, Map):
            self.data: Map = data
        else:
            if data is not None:
                problems.add(
                    getattr(data, "mark", mark), f"expected a mapping, got {_kind(data)}", path
                )
            self.data = Map()
            self.data.mark, self.data.key_marks, self.data.value_marks = mark, {}, {}
        self.seen: set[str] = set()

    @property
    def mark(self) -> Mark:
        return self.data.mark

    def where(self, key: str) -> Mark:
        return self.data.value_mark(key)

    def child(self, key: str) -> Fields:
        """The mapping under `key` (empty when absent)."""
        self.seen.add(key)
        return Fields(
            self.data.get(key),
            self.problems,
            f"{self.path}.{key}" if self.path else key,
            self.where(key),
        )

    def raw(self, key: str, default: Any = None) -> Any:
        self.seen.add(key)
        return self.data.get(key, default)

    def number(self, key: str, default: float | None = None, *, within: Range) -> float:
        """A number `within` its range; a missing key with no default is a problem."""
        self.seen.add(key)
        if key not in self.data:
            if default is None:
                self.problems.add(self.mark, f"missing '{key}' (a number)", self.path)
                return within.stand_in()
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problems.add(
                self.where(key), f"'{key}' must be a number, got {_kind(value)}", self.path
            )
            return default if default is not None else within.stand_in()
        wrong = within.problem(key, value)
        if wrong:
            self.problems.add(self.where(key), wrong, self.path)
            return default if default is not None else within.stand_in()
        return float(value)

    def integer(self, key: str, default: int | None = None, *, within: Range) -> int:
        """A whole number `within` its range."""
        self.seen.add(key)
        if key not in self.data and default is not None:
            return default
        value = self.data.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.problems.add(
                self.where(key), f"'{key}' must be a whole number, got {_kind(value)}", self.path
            )
            return default if default is not None else math.ceil(within.stand_in())
        wrong = within.problem(key, value, whole=True)
        if wrong:
            self.problems.add(self.where(key), wrong, self.path)
            return default if default is not None else math.ceil(within.stand_in())
        return value

    def text(
        self, key: str, default: str | None = None, *, choices: Iterable[str] | None = None
    ) -> str:
        self.seen.add(key)
        if key not in self.data and default is not None:
            return default
        value = self.data.get(key)
        if not isinstance(value, str):
            self.problems.add(
                self.where(key), f"'{key}' must be a string, got {_kind(value)}", self.path
            )
            return default or ""
        if choices is not None and value not in choices:
            self.problems.add(
                self.where(key), unknown(f"value for '{key}'", value, choices), self.path
            )
        return value

    def flag(self, key: str, default: bool) -> bool:
        self.seen.add(key)
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            self.problems.add(
                self.where(key), f"'{key}' must be true or false, got {_kind(value)}", self.path
            )
            return default
        return value

    def items(self, key: str) -> list[tuple[str, Any, Mark]]:
        """The (key, value, mark) entries of the mapping under `key`."""
        self.seen.add(key)
        value = self.data.get(key)
        if value is None:
            return []
        if not isinstance(value, Map):
            self.problems.add(
                self.where(key), f"'{key}' must be a mapping, got {_kind(value)}", self.path
            )
            return []
        return [(k, v, value.key_mark(k)) for k, v in value.items()]

    def sequence(self, key: str) -> list[tuple[Any, Mark]]:
        self.seen.add(key)
        value = self.data.get(key)
        if value is None:
            return []
        if not isinstance(value, Seq):
            self.problems.add(
                self.where(key), f"'{key}' must be a list, got {_kind(value)}", self.path
            )
            return []
        return [(v, value.item_mark(i)) for i, v in enumerate(value)]

    def done(self) -> None:
        """Report every key that nobody read: a typo or a field this file cannot have."""
        for key in self.data:
            if key not in self.seen:
                self.problems.add(
                    self.data.key_mark(key), unknown("key", key, self.seen), self.path
                )
