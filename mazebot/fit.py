"""Does a robot fit a maze? Checked before anything moves, so that a robot too big for the
roads fails with a clear message, not with a collision at its first turn.

A robot turns in place about the middle of its axle, so it needs a road as wide as the
circle its footprint sweeps: twice the distance from the axle midpoint to the farthest
corner of the body. A road is a cell minus one wall thickness (half a wall on each side).
"""

from __future__ import annotations

import math
from pathlib import Path

from mazebot.errors import MazebotError
from mazebot.maze import Maze
from mazebot.profile import Body, RobotProfile
from mazebot.shipped import examples_root


def swept_diameter_cm(body: Body) -> float:
    """The circle the footprint sweeps turning in place about the axle midpoint."""
    reach = max(body.front_cm, body.length_cm - body.front_cm)
    return 2.0 * math.hypot(reach, body.width_cm / 2.0)


def needed_cm(body: Body) -> float:
    """The road width a robot needs: to turn in place, and (never more) to drive through."""
    return max(swept_diameter_cm(body), body.width_cm)


def road_width_cm(maze: Maze) -> float:
    """The clear width between the walls of one cell."""
    return maze.cell_cm - maze.wall_thickness_cm


def fitting_cell_cm(body: Body, wall_thickness_cm: float) -> int:
    """The smallest whole number of cm of cell whose roads are as wide as the robot needs."""
    return math.ceil(round(needed_cm(body) + wall_thickness_cm, 6))


def fit_problem(profile: RobotProfile, maze: Maze) -> str | None:
    """Why the robot cannot turn in the maze's roads, or None when it can."""
    needed, road = needed_cm(profile.body), road_width_cm(maze)
    if needed <= road + 1e-9:
        return None
    cell = fitting_cell_cm(profile.body, maze.wall_thickness_cm)
    return (
        f"{_shown(profile.file)} needs {needed:.1f} cm to turn in place; the roads of "
        f"{Path(maze.file).name} at {maze.cell_cm:g} cm cells are {road:.1f} cm wide: "
        f"use --cell-cm {cell} or a smaller robot"
    )


def check_fit(profile: RobotProfile, maze: Maze) -> None:
    """Raise MazebotError when the robot cannot turn in the maze's roads."""
    problem = fit_problem(profile, maze)
    if problem:
        raise MazebotError(problem)


def _shown(file: str) -> str:
    """A robot file as given; a shipped one as robots/NAME.yaml, wherever it is installed."""
    path = Path(file)
    try:
        return str(path.resolve().relative_to(examples_root().resolve()))
    except ValueError:
        return file
