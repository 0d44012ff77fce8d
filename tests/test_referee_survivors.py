"""The referee (backends/sim/referee.py) where mutation run mut20 found its tests silent:
the stuck rule's span of headings, and the legs from the start cell to a goal cell of a run
that ends itself (flood fill's speed run), fed poses by hand. docs/testing.md lists the
mutants each test kills."""

from __future__ import annotations

from dataclasses import replace

import pytest
from mazebot.backends.sim import Referee
from mazebot.backends.sim.referee import Rules
from test_referee_verdicts import box

from mazebot.maze import Maze, Pose, Wall

CELL_CM = 30.0


def corridor(cols: int, goal: set[tuple[int, int]], start_col: int = 0) -> Maze:
    """A corridor of `cols` cells in one row, its goal cells `goal`, the start `start_col`."""
    width = cols * CELL_CM
    walls = (
        Wall(0, 0, width, 0),
        Wall(width, 0, width, CELL_CM),
        Wall(width, CELL_CM, 0, CELL_CM),
        Wall(0, CELL_CM, 0, 0),
    )
    start = Pose((start_col + 0.5) * CELL_CM, CELL_CM / 2, 0)
    maze = Maze("corridor", "", cols, 1, CELL_CM, 1.5, 15.0, walls, start)
    return replace(maze, goal_cells=frozenset(goal))


def drive(referee: Referee, samples: list[tuple[float, int]]) -> None:
    """Observe the robot at the centre of cell (col, 0) at each (time, col); no verdict."""
    for time_s, col in samples:
        pose = ((col + 0.5) * CELL_CM, CELL_CM / 2, 0.0)
        assert referee.observe(time_s, pose, 0.0) is None


def own_run(maze: Maze) -> Referee:
    """A referee of a tree that ends its own run, sampled every second (a robot at 30 cm/s
    is in another cell at every sample)."""
    start = (maze.start.x_cm, maze.start.y_cm, 0.0)
    return Referee(maze, start, Rules(sample_period_s=1.0, goal_ends_run=False))


def test_a_leg_ends_at_its_first_goal_cell_not_at_the_goal_cells_entered_after_it() -> None:
    """Start, a cell, then two goal cells one after the other: the speed run is the two
    cells to the first goal cell, in the 2 s it took, not three cells in 3 s."""
    referee = own_run(corridor(4, {(2, 0), (3, 0)}))
    drive(referee, [(0.0, 0), (1.0, 1), (2.0, 2), (3.0, 3)])
    assert referee.run_details() == {
        "first_goal_s": 2.0,
        "speed_run_cells": 2,
        "speed_run_s": 2.0,
    }


def test_driving_through_the_start_cell_begins_a_leg_counted_from_zero() -> None:
    """Start in cell 1, out west to cell 0, then east through the start without stopping
    (sampled in it once) to the goal in cell 3: the leg is cells 2 and 3, from the moment
    in the start cell; the goal's time and the leg's seconds are rounded to the microsecond
    in the details only."""
    referee = own_run(corridor(4, {(3, 0)}, start_col=1))
    drive(referee, [(0.0, 1), (1.0, 0), (2.0, 1), (3.0, 2), (4.1234567, 3)])
    assert referee.run_details() == {
        "first_goal_s": 4.1234567,
        "speed_run_cells": 2,
        "speed_run_s": 2.123457,
    }


@pytest.mark.parametrize("restart_s", [0.0, 1.0])
@pytest.mark.parametrize(
    ("heading", "stuck"), [(45.0, False), (-45.0, False), (45.5, False), (-44.5, True)]
)
def test_the_headings_span_from_the_anchors_own_heading(
    restart_s: float, heading: float, stuck: bool
) -> None:
    """Still at heading 0 since `restart_s` (the start, or 2 cm of progress at 1 s), then
    turned at once to `heading` and held there: the span runs from 0, so exactly 45
    degrees either way is activity (the clock restarts), and 44.5 is not."""
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    start = round(restart_s / 0.05)
    verdict = None
    for i in range(start + 201):  # still until restart_s, then turned for 10 s
        x = 60.0 if i < 20 or not restart_s else 62.0
        verdict = referee.observe(i * 0.05, (x, 60.0, 0.0 if i <= start else heading), 0.0)
    if stuck:
        assert verdict is not None and verdict.outcome == "stuck"
        assert verdict.time_s == pytest.approx(restart_s + 10.0)
    else:
        assert verdict is None


def test_the_start_heading_is_in_the_span_before_the_first_sample() -> None:
    """The start pose is the first anchor: a robot first sampled already turned 45.5
    degrees from its start heading has spanned 45.5 degrees, and the clock restarts."""
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    verdict = None
    for i in range(1, 201):  # the first sample at 0.05 s, the last at 10 s
        verdict = referee.observe(i * 0.05, (60.0, 60.0, 45.5), 0.0)
    assert verdict is None
    verdict = referee.observe(10.05, (60.0, 60.0, 45.5), 0.0)
    assert verdict is not None and verdict.outcome == "stuck"


def test_a_run_that_ends_itself_in_a_maze_without_a_solution_is_no_solution() -> None:
    """The goal walled off from the start: a tree that ends its own run has seen there is
    no way on once it has entered both reachable cells, and the verdict says where."""
    maze = corridor(3, {(2, 0)})
    maze = replace(maze, walls=(*maze.walls, Wall(2 * CELL_CM, 0, 2 * CELL_CM, CELL_CM)))
    referee = own_run(maze)
    drive(referee, [(0.0, 0)])
    verdict = referee.observe(1.5, (45.0, 15.0, 0.0), 0.0)
    assert verdict is not None and verdict.outcome == "no_solution"
    assert (verdict.time_s, verdict.turn) == (1.5, 0)
    assert verdict.reason == (
        "no_solution: saw all 2 reachable cells, no path to the goal, at 1.50 s"
    )
    assert verdict.details == {
        "x_cm": 45.0,
        "y_cm": 15.0,
        "heading_deg": 0.0,
        "reachable_cells": 2,
    }
