"""Write a generated maze as the text the loader reads: a YAML maze file or micromouse text.

The grid is the micromouse drawing of docs/mazes.md: posts `o`, walls `---` and `|`, `S` in
the start cell and `G` in the goal cells, the north row first.
"""

from __future__ import annotations

import json
from pathlib import Path

from mazebot.errors import MazebotError
from mazebot.generate import GeneratedMaze
from mazebot.maze import MICROMOUSE_CELL_CM, MICROMOUSE_WALL_HEIGHT_CM, MICROMOUSE_WALL_THICKNESS_CM

FORMATS = {".yaml": "yaml", ".yml": "yaml", ".txt": "txt"}


def file_format(path: str | Path) -> str:
    """'yaml' or 'txt', from the file's suffix; MazebotError for any other."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise MazebotError(
            f"-o {path}: unknown maze file type '{suffix}' "
            "(expected .yaml or .yml, or .txt for micromouse text)"
        )
    return FORMATS[suffix]


def to_grid(maze: GeneratedMaze) -> str:
    """The ASCII wall grid, one line a post row or cell row, north first."""
    lines = []
    for y in range(maze.rows, -1, -1):
        spans = ("---" if ((c, y), (c + 1, y)) in maze.walls else "   " for c in range(maze.cols))
        lines.append("o" + "o".join(spans) + "o")
        if y:
            lines.append(_cell_line(maze, y - 1))
    return "\n".join(lines) + "\n"


def _cell_line(maze: GeneratedMaze, row: int) -> str:
    line = ""
    for col in range(maze.cols + 1):
        line += "|" if ((col, row), (col, row + 1)) in maze.walls else " "
        if col < maze.cols:
            line += f" {_mark(maze, (col, row))} "
    return line


def _mark(maze: GeneratedMaze, cell: tuple[int, int]) -> str:
    if cell == maze.start:
        return "S"
    return "G" if cell in maze.goal_cells else " "


def to_yaml(
    maze: GeneratedMaze, name: str, description: str, cell_cm: float = MICROMOUSE_CELL_CM
) -> str:
    """A YAML maze file: contest walls, the start facing north, the goal, the map."""
    grid = "".join(f"  {line}\n" for line in to_grid(maze).splitlines())
    return (
        f"name: {json.dumps(name)}\n"
        f"description: >-\n  {description}\n"
        f"cell_cm: {cell_cm:g}\n"
        f"wall_thickness_cm: {MICROMOUSE_WALL_THICKNESS_CM:g}\n"
        f"wall_height_cm: {MICROMOUSE_WALL_HEIGHT_CM:g}\n"
        "start: {heading: north}\n"
        f"goal: {'exit' if maze.goal == 'exit' else 'cells'}\n"
        f"map: |\n{grid}"
    )


def render(maze: GeneratedMaze, path: str | Path, description: str, cell_cm: float) -> str:
    """The text of `path`: YAML or micromouse text by its suffix."""
    if file_format(path) == "yaml":
        return to_yaml(maze, Path(path).stem, description, cell_cm)
    if maze.goal == "exit":
        raise MazebotError(
            f"-o {path}: a micromouse text file's goal is its 'G' cells, with the outer wall "
            "closed: give --goal centre, or write a .yaml file for --goal exit"
        )
    return to_grid(maze)


def write_text(path: str | Path, text: str) -> None:
    """Write `text` to `path`; MazebotError when it cannot be written."""
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise MazebotError(f"{path}: cannot write: {exc.strerror or exc}") from None
