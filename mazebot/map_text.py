"""A robot's map (a trace's map record, `CellMap.record`) drawn as text, north at the top.

`---` and `|` are walls the robot has seen, blanks openings it has seen, `.` walls it knows
nothing of; `*` marks a cell it has entered, an arrow (`^ > v <`) where it is.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mazebot.cell_map import ARROWS

_SPAN = {True: "---", False: "   ", None: " . "}
_SIDE = {True: "|", False: " ", None: "."}


def map_text(record: Mapping[str, Any]) -> str:
    """The lines of the map, posts `o` at the grid's corners."""
    cols, rows = record["size"]
    known: dict[tuple[int, int, int], bool] = {}
    for col, row, direction in record["walls"]:
        known[col, row, direction] = True
    for col, row, direction in record["open"]:
        known[col, row, direction] = False
    visited = {(col, row) for col, row, _ in record["visits"]}
    pose = record.get("pose")

    def mark(col: int, row: int) -> str:
        if pose and (pose[0], pose[1]) == (col, row):
            return ARROWS[pose[2]]
        return "*" if (col, row) in visited else " "

    lines = []
    for row in range(rows - 1, -1, -1):
        north = "".join("o" + _SPAN[known.get((c, row, 1))] for c in range(cols))
        lines.append(north + "o")
        cells = _SIDE[known.get((-1, row, 0))]
        for col in range(cols):
            cells += f" {mark(col, row)} " + _SIDE[known.get((col, row, 0))]
        lines.append(cells)
    lines.append("".join("o" + _SPAN[known.get((c, -1, 1))] for c in range(cols)) + "o")
    return "\n".join(lines)
