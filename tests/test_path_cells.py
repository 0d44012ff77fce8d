"""The referee measures the path a run took in cells, beside the shortest path's length:
the numbers behind `trials`' path ratio."""

from __future__ import annotations

from pathlib import Path

from mazebot.backends.sim import Referee

from mazebot.maze import load_maze
from mazebot.session import RunSettings, run

ROOT = Path(__file__).resolve().parent.parent
PAPER = load_maze(ROOT / "mazes" / "paper.yaml")


def test_each_cell_entered_after_the_start_counts_once_per_entry() -> None:
    referee = Referee(PAPER, (15.0, 15.0, 90.0))
    walk = [(15.0, 15.0), (15.0, 45.0), (15.0, 45.5), (15.0, 31.0), (15.0, 15.0), (15.0, 45.0)]
    for i, (x, y) in enumerate(walk):  # (15, 31) is not yet well inside the cell
        referee.observe(0.05 * i, (x, y, 90.0), 0.0)
    assert referee.path_cells == 3  # up, back to the start, up again
    assert referee.route_cells == len(PAPER.route()) - 1 == 11


def test_the_paper_run_takes_the_shortest_path() -> None:
    outcome = run(RunSettings(tree=str(ROOT / "trees" / "hill_climb.yaml"), backend="sim"))
    assert outcome.outcome == "escaped"
    assert outcome.details["path_cells"] == outcome.details["route_cells"] == 11
