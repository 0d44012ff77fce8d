"""`mazebot validate`: check tree, maze and robot files, telling each kind by its keys."""

from __future__ import annotations

from pathlib import Path

from mazebot.errors import MazebotError
from mazebot.source import Map, load_file


def kind_of(path: Path) -> str:
    """'tree', 'maze' or 'robot', from the file's extension and top-level keys."""
    if path.suffix == ".txt":
        return "maze"
    data = load_file(path)
    if isinstance(data, Map):
        for key, kind in (("trees", "tree"), ("map", "maze"), ("wheels", "robot")):
            if key in data:
                return kind
    raise MazebotError(
        f"{path}: not a tree, maze or robot file (a tree file has 'trees', a maze 'map', a robot 'wheels')"
    )


def validate_file(path: Path, sensors: tuple[str, ...] | None = None) -> str:
    """Check one file as a whole; return its kind, or raise MazebotError with every problem.

    Sensor names in a tree are checked against `sensors` (the robot's), when given."""
    kind = kind_of(path)
    if kind == "tree":
        from mazebot.compiler import compile_tree

        compile_tree(path, sensors=sensors)
    elif kind == "maze":
        from mazebot.maze import load_maze

        load_maze(path)
    else:
        from mazebot.profile import load_profile

        load_profile(path)
    return kind
