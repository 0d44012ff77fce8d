"""The simulator backend: a pymunk world built from a maze and a robot profile.

Motor and ultrasonic models come from the profile (and its presets); a referee judges
escapes, collisions, stuck robots and loops. The model is described in docs/simulator.md.
"""

from __future__ import annotations

from mazebot.backends.sim.backend import PHYSICS_DT, SimRobot
from mazebot.backends.sim.referee import Referee, Rules

from mazebot.maze import load_maze
from mazebot.robot import BackendOptions
from mazebot.shipped import DEFAULT_MAZE


def SimBackend(options: BackendOptions) -> SimRobot:
    """The backend entry point: the maze file of the options, else mazes/paper.yaml, at the
    options' cell size if they give one. A tree that ends its own run is not stopped by
    reaching the goal."""
    maze = load_maze(options.maze or DEFAULT_MAZE, options.cell_cm)
    rules = Rules(goal_ends_run=not options.ends_own_run)
    return SimRobot(options.profile, maze, seed=options.seed, preset=options.preset, rules=rules)


__all__ = ["DEFAULT_MAZE", "PHYSICS_DT", "Referee", "Rules", "SimBackend", "SimRobot"]
