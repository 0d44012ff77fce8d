"""Run traces: one JSON line a tick, for plots, animations, replays and statistics.

The first line is a header (tree, nodes, parameters), then one line a tick with time,
readings, wheel commands, tacho counts, the true pose where the backend knows it and each
node's status (one letter a node, in the header's order), then the runner's final stop
(`{"stop": {...}}`: the time, the command [0, 0] and where the wheels were, so the trace
shows the motors stopped; or what went wrong when stopping them failed), and last the
outcome. A run cut short by an error has no outcome line.

A trace that cannot be written (a full disk, `--trace /dev/full`) does not end the run:
the writer stops writing and keeps the error in `TraceWriter.error` for the caller.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from contextlib import suppress
from pathlib import Path
from typing import IO, Any, NamedTuple

from mazebot.errors import MazebotError

STATUS_LETTERS = {"SUCCESS": "S", "FAILURE": "F", "RUNNING": "R", "INVALID": "-"}


def _rounded(values: Any) -> Any:
    if isinstance(values, float):
        return round(values, 4)
    if isinstance(values, (list, tuple)):
        return [_rounded(v) for v in values]
    if isinstance(values, dict):
        return {k: _rounded(v) for k, v in values.items()}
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

    def write(self, record: dict[str, Any]) -> None:
        if self.error is not None:
            return
        try:
            self.file.write(json.dumps(_rounded(record), separators=(",", ":")) + "\n")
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
    (the last two None when the trace has none)."""

    header: dict[str, Any]
    ticks: list[dict[str, Any]]
    stop: dict[str, Any] | None
    outcome: dict[str, Any] | None


def load_trace(path: str | Path) -> Trace:
    """Every record of a trace file, by kind."""
    header: dict[str, Any] = {}
    ticks: list[dict[str, Any]] = []
    stop: dict[str, Any] | None = None
    outcome: dict[str, Any] | None = None
    for line in _lines(path):
        record = json.loads(line)
        if "header" in record:
            header = record["header"]
        elif "stop" in record:
            stop = record["stop"]
        elif "outcome" in record:
            outcome = record["outcome"]
        else:
            ticks.append(record)
    return Trace(header, ticks, stop, outcome)


def read_trace(
    path: str | Path,
) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any] | None]:
    """(header, ticks, outcome) of a trace file."""
    trace = load_trace(path)
    return trace.header, trace.ticks, trace.outcome


def _lines(path: str | Path) -> Iterator[str]:
    try:
        with open(path, encoding="utf-8") as file:
            yield from (line for line in file if line.strip())
    except OSError as exc:
        raise MazebotError(f"{path}: cannot read the trace: {exc.strerror}") from None
