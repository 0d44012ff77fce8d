"""`mazebot validate`: check tree, maze, robot and mock scenario files, telling each kind by
its keys.

A file is the kind whose top-level keys it has, counting a key close to one of them (a
misspelt `tree:`) too, so that the kind's own loader reports the mistake with the
did-you-mean that `mazebot run` gives. A scenario is checked by the backend registered as
`mock` (found through the registry, as `run --backend mock` finds it): it loads the file
against the robot's sensors exactly as a mock run would, and is closed at once.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from mazebot.errors import MazebotError
from mazebot.source import Map, load_file

if TYPE_CHECKING:
    from mazebot.profile import RobotProfile

KEYS = {
    "tree": ("trees", "include", "params", "main", "blackboard"),
    "maze": ("map", "cell_cm", "start", "goal", "wall_thickness_cm", "wall_height_cm"),
    "robot": ("wheels", "motors", "body", "sensors", "motor_model", "ultrasonic_model", "presets"),
    "scenario": ("segments",),
}
"""The top-level keys that tell each kind of file (`name` and `description` are shared)."""

_WHAT = "a tree file has 'trees', a maze 'map', a robot 'wheels', a scenario 'segments'"


def kind_of(path: Path) -> str:
    """'tree', 'maze', 'robot' or 'scenario', from the file's extension and top-level keys."""
    if path.suffix == ".txt":
        return "maze"
    data = load_file(path)
    if isinstance(data, Map):
        scores = {kind: _score(data, keys) for kind, keys in KEYS.items()}
        best = max(scores.values())
        kinds = [kind for kind, score in scores.items() if score == best]
        if best > 0 and len(kinds) == 1:
            return kinds[0]
    raise MazebotError(f"{path}: not a tree, maze, robot or scenario file ({_WHAT})")


def _score(data: Map, keys: tuple[str, ...]) -> float:
    """How much the file's keys look like `keys`: 1 for each exact key, less for a close one."""
    score = 0.0
    for key in data:
        if key in keys:
            score += 1
        elif close := difflib.get_close_matches(key, keys, n=1, cutoff=0.75):
            score += difflib.SequenceMatcher(None, key, close[0]).ratio() / 2
    return score


def validate_file(
    path: Path,
    robot: RobotProfile | None = None,
    cell_cm: float | None = None,
    warn: Callable[[str], None] | None = None,
    fit: bool = False,
) -> str:
    """Check one file as a whole; return its kind, or raise MazebotError with every problem.

    Sensor names in a tree or scenario are checked against `robot`'s (the default robot's
    when None). A maze is read at `cell_cm` when given (--cell-cm); its warnings (no path
    to the goal) go to `warn`; with `fit`, `robot` must fit its roads (mazebot.fit)."""
    kind = kind_of(path)
    if kind == "maze":
        from mazebot.maze import load_maze

        maze = load_maze(path, cell_cm)
        if warn is not None:
            for warning in maze.warnings:
                warn(warning)
        if fit and robot is not None:
            from mazebot.fit import check_fit

            check_fit(robot, maze)
    elif kind == "robot":
        from mazebot.profile import load_profile

        load_profile(path)
    else:
        if robot is None:
            from mazebot.profile import load_profile
            from mazebot.shipped import DEFAULT_ROBOT

            robot = load_profile(DEFAULT_ROBOT)
        if kind == "tree":
            from mazebot.compiler import compile_tree

            compile_tree(path, sensors=robot.sensor_names)
        else:
            _validate_scenario(path, robot)
    return kind


def _validate_scenario(path: Path, robot: RobotProfile) -> None:
    """The mock backend loads the scenario as a run would: its factory checks the file."""
    from mazebot.registry import default_registry
    from mazebot.robot import BackendOptions

    factory = default_registry().backend("mock")
    factory(BackendOptions(robot, scenario=str(path))).close()
