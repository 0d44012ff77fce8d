"""Run traces: one JSON line a tick, for plots, animations, replays and statistics.

The first line is a header (tree, nodes, parameters), then one line a tick with time,
readings, wheel commands, tacho counts, the true pose where the backend knows it and each
node's status (one letter a node, in the header's order), then the runner's final stop
(`{"stop": {...}}`: the time, the command [0, 0] and where the wheels were, so the trace
shows the motors stopped; or what went wrong when stopping them failed), and last the
outcome. A run cut short by an error has no outcome line. Where the run's blackboard holds
a robot's map (a CellMap), a map record (`{"map": {...}}`, mazebot.trace_maps) follows each
tick that changed it, and one more comes before the stop if the end changed it (the pose).

A trace that cannot be written (a full disk, `--trace /dev/full`) does not end the run:
the writer stops writing and keeps the error in `TraceWriter.error` for the caller. Only a
regular file is read back (a FIFO or a device is refused before it is opened), and a line
that is not a JSON object is an error at its line.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from contextlib import suppress
from pathlib import Path
from typing import IO, Any, NamedTuple

from mazebot.errors import Mark, MazebotError
from mazebot.source import _not_regular
from mazebot.trace_check import problem

STATUS_LETTERS = {"SUCCESS": "S", "FAILURE": "F", "RUNNING": "R", "INVALID": "-"}
KINDS = ("header", "map", "stop", "outcome")
"""The records that are not ticks, by their one key."""
MAP_ENTRY = "map"
"""The blackboard entry whose map a picture draws, when a trace has maps of several."""


def rounded(values: Any) -> Any:
    """The floats of a record to 4 places, as a trace writes them."""
    if isinstance(values, float):
        return round(values, 4)
    if isinstance(values, (list, tuple)):
        return [rounded(v) for v in values]
    if isinstance(values, dict):
        return {k: rounded(v) for k, v in values.items()}
    return values


class TraceWriter:
    """Writes a trace file line by line as the run goes.

    Opening fails with MazebotError (before anything moves); a write that fails later
    (OSError) is kept in `error`, one line naming the file, and the rest is not written."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        self.error: str | None = None
        try:
            self.file: IO[str] = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise MazebotError(f"{path}: cannot write the trace: {exc.strerror}") from None

    def write(self, record: dict[str, Any], round_floats: bool = True) -> None:
        """One line, its floats to 4 places; `round_floats=False` when the caller has
        rounded them already (a map record: thousands of whole numbers, costly to walk)."""
        if self.error is not None:
            return
        try:
            line = json.dumps(rounded(record) if round_floats else record, separators=(",", ":"))
            self.file.write(line + "\n")
        except OSError as exc:
            self._failed(exc)

    def close(self) -> None:
        try:
            self.file.close()  # flushes what is buffered: a full disk may say so only now
        except OSError as exc:
            self._failed(exc)

    def _failed(self, exc: OSError) -> None:
        if self.error is None:
            self.error = f"{self.path}: cannot write the trace: {exc.strerror or exc}"
        with suppress(OSError):
            self.file.close()


class Trace(NamedTuple):
    """A trace read back: its header, its ticks, the runner's final stop and the outcome
    (the last two None when the trace has none), and its map records in order (none for a
    tree without a map)."""

    header: dict[str, Any]
    ticks: list[dict[str, Any]]
    stop: dict[str, Any] | None
    outcome: dict[str, Any] | None
    maps: list[dict[str, Any]]

    def final_map(self) -> dict[str, Any] | None:
        """The robot's map at the end: the last record of the entry `map`, else the last
        map record; None without one."""
        named = [record for record in self.maps if record.get("entry") == MAP_ENTRY]
        found = named or self.maps
        return found[-1] if found else None


def load_trace(path: str | Path) -> Trace:
    """Every record of a trace file, by kind; a line that is not a JSON object is an
    error at its file:line:column."""
    header: dict[str, Any] = {}
    ticks: list[dict[str, Any]] = []
    stop: dict[str, Any] | None = None
    outcome: dict[str, Any] | None = None
    maps: list[dict[str, Any]] = []
    for number, line in _lines(path):
        record = _record(path, number, line)
        kind = next((k for k in KINDS if k in record), "tick")
        payload = record if kind == "tick" else record[kind]
        wrong = problem(kind, payload)
        if not wrong and kind == "tick" and len(payload["status"]) != len(header.get("nodes", [])):
            wrong = "a tick's 'status' needs one letter for each node of the header"
        if wrong:
            raise MazebotError.at(Mark(str(path), number, 1), f"not a mazebot trace: {wrong}")
        if kind == "header":
            header = payload
        elif kind == "stop":
            stop = payload
        elif kind == "outcome":
            outcome = payload
        elif kind == "map":
            maps.append(payload)
        else:
            ticks.append(payload)
    return Trace(header, ticks, stop, outcome, maps)


def read_trace(
    path: str | Path,
) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any] | None]:
    """(header, ticks, outcome) of a trace file."""
    trace = load_trace(path)
    return trace.header, trace.ticks, trace.outcome


def _record(path: str | Path, number: int, line: bytes) -> dict[str, Any]:
    """One line's JSON object."""
    where = Mark(str(path), number, 1)
    try:
        record = json.loads(line.rstrip(b"\r\n").decode("utf-8"), parse_constant=_no_constant)
    except UnicodeDecodeError as exc:
        raise MazebotError.at(
            where, f"not a mazebot trace: not UTF-8 text ({exc.reason})"
        ) from None
    except json.JSONDecodeError as exc:
        where = Mark(str(path), number, exc.colno)
        raise MazebotError.at(where, f"not a mazebot trace: not JSON ({exc.msg})") from None
    except ValueError as exc:  # NaN or Infinity (_no_constant)
        raise MazebotError.at(where, f"not a mazebot trace: {exc}") from None
    except RecursionError:
        raise MazebotError.at(where, "not a mazebot trace: JSON nested too deeply") from None
    if not isinstance(record, dict):
        kind = type(record).__name__
        raise MazebotError.at(where, f"not a mazebot trace: a {kind}, not a JSON object")
    return record


def _no_constant(name: str) -> Any:
    """NaN and Infinity, which Python's JSON reads but no trace holds."""
    raise ValueError(f"{name} is not a number a trace holds")


def _lines(path: str | Path) -> Iterator[tuple[int, bytes]]:
    """(line number, line) of each line that is not blank, from a regular file only: a
    FIFO or a device is refused before it is opened, and the file opens without blocking."""
    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):
            raise MazebotError(f"{path}: cannot read the trace: {_not_regular(mode)}")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
        with os.fdopen(fd, "rb") as file:
            mode = os.fstat(file.fileno()).st_mode
            if not stat.S_ISREG(mode):  # swapped since the first look
                raise MazebotError(f"{path}: cannot read the trace: {_not_regular(mode)}")
            yield from ((n, line) for n, line in enumerate(file, start=1) if line.strip())
    except FileNotFoundError:
        raise MazebotError(f"{path}: no such trace file") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL in the name
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise MazebotError(f"{path}: cannot read the trace: {reason}") from None
