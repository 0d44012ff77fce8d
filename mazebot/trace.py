"""Run traces: one JSON line a tick, for plots, animations, replays and statistics.

The first line is a header (tree, nodes, parameters), then one line a tick with time,
readings, wheel commands, tacho counts, the true pose where the backend knows it and each
node's status (one letter a node, in the header's order), and last the outcome.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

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
    """Writes a trace file line by line as the run goes."""

    def __init__(self, path: str | Path) -> None:
        try:
            self.file: IO[str] = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise MazebotError(f"{path}: cannot write the trace: {exc.strerror}") from None

    def write(self, record: dict[str, Any]) -> None:
        self.file.write(json.dumps(_rounded(record), separators=(",", ":")) + "\n")

    def close(self) -> None:
        self.file.close()


def read_trace(
    path: str | Path,
) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any] | None]:
    """(header, ticks, outcome) of a trace file."""
    header: dict[str, Any] = {}
    ticks: list[dict[str, Any]] = []
    outcome: dict[str, Any] | None = None
    for line in _lines(path):
        record = json.loads(line)
        if "header" in record:
            header = record["header"]
        elif "outcome" in record:
            outcome = record["outcome"]
        else:
            ticks.append(record)
    return header, ticks, outcome


def _lines(path: str | Path) -> Iterator[str]:
    try:
        with open(path, encoding="utf-8") as file:
            yield from (line for line in file if line.strip())
    except OSError as exc:
        raise MazebotError(f"{path}: cannot read the trace: {exc.strerror}") from None
