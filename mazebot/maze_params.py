"""What a run's maze tells a cell-by-cell tree: the parameters a contest robot is given.

A tree that declares a parameter of one of these names (`maze_size`, `cell_cm`, `wall_cm`,
`start_cell`, `start_heading`, `goal`) gets it from the maze of the run, unless `--set`
gives it; the walls stay for the robot to find.
"""

from __future__ import annotations

from typing import Any

from mazebot.cell_map import DIRECTIONS
from mazebot.maze import Maze

MAZE_PARAMS = ("maze_size", "cell_cm", "wall_cm", "start_cell", "start_heading", "goal")


def maze_params(maze: Maze) -> dict[str, Any]:
    """The maze's size, cell, walls' thickness, start and goal, as parameter values."""
    start = maze.cell_of(maze.start.x_cm, maze.start.y_cm) or (0, 0)
    goal = "exit" if maze.exits else " ".join(f"{c},{r}" for c, r in sorted(maze.goal_cells))
    return {
        "maze_size": f"{maze.cols}x{maze.rows}",
        "cell_cm": maze.cell_cm,
        "wall_cm": maze.wall_thickness_cm,
        "start_cell": f"{start[0]},{start[1]}",
        "start_heading": DIRECTIONS[round(maze.start.heading_deg / 90) % 4],
        "goal": goal,
    }
