"""Reading checked fields out of a YAML mapping, with marks for every mistake.

Tree, maze, robot and scenario files all read their fields through `Fields`, so they reject
bad input the same way: where, what was expected, and a did-you-mean for unknown keys.
"""

from __future__ import annotations

from collections.abc import Iterable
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

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        low: float | None = None,
        high: float | None = None,
        positive: bool = False,
    ) -> float:
        """A number within bounds; a missing key with no default is a problem."""
        self.seen.add(key)
        if key not in self.data:
            if default is None:
                self.problems.add(self.mark, f"missing '{key}' (a number)", self.path)
                return 0.0
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problems.add(
                self.where(key), f"'{key}' must be a number, got {_kind(value)}", self.path
            )
            return default if default is not None else 0.0
        value = float(value)
        if positive and value <= 0:
            self.problems.add(
                self.where(key), f"'{key}' must be greater than 0, got {value:g}", self.path
            )
        if low is not None and value < low:
            self.problems.add(
                self.where(key), f"'{key}' must be at least {low:g}, got {value:g}", self.path
            )
        if high is not None and value > high:
            self.problems.add(
                self.where(key), f"'{key}' must be at most {high:g}, got {value:g}", self.path
            )
        return value

    def integer(self, key: str, default: int | None = None, *, low: int | None = None) -> int:
        self.seen.add(key)
        if key not in self.data and default is not None:
            return default
        value = self.data.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.problems.add(
                self.where(key), f"'{key}' must be a whole number, got {_kind(value)}", self.path
            )
            return default if default is not None else 0
        if low is not None and value < low:
            self.problems.add(
                self.where(key), f"'{key}' must be at least {low}, got {value}", self.path
            )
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
