"""Errors about bad input: where (file:line:column, node path), what, and a did-you-mean."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Mark:
    """A place in a source file; line and column count from 1."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Problem:
    """One mistake found in an input file."""

    mark: Mark | None
    message: str
    path: str = ""

    def __str__(self) -> str:
        where = f"{self.mark}: " if self.mark else ""
        node = f"{self.path}: " if self.path else ""
        return f"{where}{node}{self.message}"


class MazebotError(Exception):
    """Bad input: a tree, maze, robot or scenario file, a flag, a sensor value.

    Carries every problem found, so a file is rejected as a whole with all its mistakes.
    """

    def __init__(self, problems: Iterable[Problem] | str) -> None:
        self.problems = [Problem(None, problems)] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    @classmethod
    def at(cls, mark: Mark | None, message: str, path: str = "") -> MazebotError:
        return cls([Problem(mark, message, path)])


class RunFault(MazebotError):
    """A run cut short by a fault of the world, not of the input: a lost link to the brick,
    a device gone mid-run. `mazebot run` says so in one line and exits 3."""


class Problems:
    """Collects problems while a file is checked; `raise_if_any` rejects it as a whole."""

    def __init__(self) -> None:
        self.items: list[Problem] = []

    def add(self, mark: Mark | None, message: str, path: str = "") -> None:
        self.items.append(Problem(mark, message, path))

    def extend(self, error: MazebotError) -> None:
        self.items.extend(error.problems)

    def __bool__(self) -> bool:
        return bool(self.items)

    def raise_if_any(self) -> None:
        if self.items:
            raise MazebotError(self.items)


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest choice, or '' when none is close."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def unknown(what: str, name: str, choices: Iterable[str]) -> str:
    """The message for a name that is not one of `choices`."""
    options = sorted(choices)
    if not options:
        return f"unknown {what} '{name}' (there are none)"
    listed = ", ".join(options) if len(options) <= 12 else ", ".join(options[:12]) + ", ..."
    return f"unknown {what} '{name}' (expected one of: {listed}){did_you_mean(name, options)}"
