"""trees/flood_fill.yaml in the simulator, with the paper's robot at 30 cm cells: it reaches
the centre of small generated mazes (perfect and braided), and its speed run from the start
is the shortest path in cells; it escapes small generated perfect mazes with an exit, where
it floods from outside the maze (it does not know where the gap is); and a tree that ends its own run (`ends_own_run: true`) is
not stopped by reaching the goal or by coming into a cell the same way again and again,
but judged by where it is when it succeeds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from maze_files import generated_file

from mazebot.outcome import Outcome
from mazebot.session import run
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent
FLOOD_FILL = str(ROOT / "trees" / "flood_fill.yaml")
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")

# cols, rows, mazelib's algorithm, braid %, seed: the centre's 2 x 2 room the goal
GENERATED = [
    (6, 6, "backtracker", 0, 1),
    (6, 6, "prims", 30, 2),
    (8, 8, "backtracker", 20, 3),
    (8, 8, "kruskal", 10, 4),
]

# cols, rows, mazelib's algorithm, seed: perfect mazes, the exit in the north-east corner
EXITS = [
    (6, 6, "backtracker", 5),
    (6, 6, "prims", 6),
    (8, 8, "kruskal", 7),
    (8, 8, "backtracker", 8),
]

# A corridor of three cells, the goal the middle one, the start the south one facing north.
CORRIDOR = """\
name: corridor
cell_cm: 30
wall_thickness_cm: 1.2
start: {cell: [0, 0], heading: north}
goal: cells
map: |
  o---o
  |   |
  o   o
  | G |
  o   o
  | S |
  o---o
"""


def run_tree(tree: str | Path, maze: Path, **options: Any) -> Outcome:
    settings = RunSettings(tree=str(tree), maze=str(maze), robot=ROBOT, **options)
    return run(settings)


@pytest.fixture(scope="module")
def mazes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("flood_mazes")
    files = {}
    for cols, rows, algorithm, braid, seed in GENERATED:
        name = f"{algorithm}_{cols}x{rows}_b{braid}_{seed}"
        files[name] = generated_file(
            folder, name, (cols, rows), algorithm, goal="centre", seed=seed, braid_pct=braid
        )
    for cols, rows, algorithm, seed in EXITS:
        name = f"exit_{algorithm}_{cols}x{rows}_{seed}"
        files[name] = generated_file(folder, name, (cols, rows), algorithm, goal="exit", seed=seed)
    files["corridor"] = folder / "corridor.yaml"
    files["corridor"].write_text(CORRIDOR, encoding="utf-8")
    return files


@pytest.mark.parametrize("maze", [f"{a}_{c}x{r}_b{b}_{s}" for c, r, a, b, s in GENERATED])
def test_flood_fill_reaches_the_centre_and_its_speed_run_is_the_shortest_path(
    mazes, maze: str
) -> None:
    outcome = run_tree(FLOOD_FILL, mazes[maze])
    details = outcome.details
    assert (outcome.outcome, outcome.judged_by) == ("reached_goal", "referee"), outcome.reason
    assert details["speed_run_cells"] == details["route_cells"]  # path ratio 1.00
    assert details["first_goal_s"] < outcome.time_s - details["speed_run_s"]  # went on after
    assert details["path_cells"] >= 3 * details["route_cells"]  # there, back, and the run


@pytest.mark.parametrize("maze", [f"exit_{a}_{c}x{r}_{s}" for c, r, a, s in EXITS])
def test_flood_fill_escapes_a_perfect_maze_by_its_exit(mazes, maze: str) -> None:
    """The run ends where the robot leaves the maze: the exit ends it, not the tree. Not
    knowing where the gap is, it tries the nearest boundary first: more than 300 s."""
    outcome = run_tree(FLOOD_FILL, mazes[maze], time_limit_s=2000)
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
    assert outcome.details["path_cells"] >= outcome.details["route_cells"]
    assert outcome.details["faults"] == []


def test_a_higher_run_speed_makes_only_the_speed_run_faster(mazes) -> None:
    """The same maze at the exploring speed and a higher run speed: the run takes less time
    and the same cells, the exploration is the same."""
    maze = mazes["backtracker_8x8_b20_3"]
    slow = run_tree(FLOOD_FILL, maze, overrides={"run_speed_cm_s": 20})
    fast = run_tree(FLOOD_FILL, maze, overrides={"run_speed_cm_s": 40})
    assert slow.details["first_goal_s"] == fast.details["first_goal_s"]
    assert slow.details["speed_run_cells"] == fast.details["speed_run_cells"]
    assert fast.details["speed_run_s"] < slow.details["speed_run_s"]


def test_the_same_seed_gives_the_same_run(mazes) -> None:
    maze = mazes["prims_6x6_b30_2"]
    first, again = run_tree(FLOOD_FILL, maze, seed=7), run_tree(FLOOD_FILL, maze, seed=7)
    assert first.as_dict() == again.as_dict()


def corridor_tree(tmp_path: Path, *, ends_own_run: bool, steps: str) -> Path:
    """Drive the corridor cell by cell: `steps` a list of moves in YAML flow style."""
    path = tmp_path / "corridor_tree.yaml"
    path.write_text(
        f"ends_own_run: {str(ends_own_run).lower()}\n"
        "include: [" + str(ROOT / "trees" / "lib" / "cell_motion.yaml") + "]\n"
        "main: Main\n"
        "trees:\n"
        "  Main:\n"
        "    Sequence:\n"
        "      - SubTree: {id: StartCells, _autoremap: true}\n"
        f"      - Sequence: {steps}\n",
        encoding="utf-8",
    )
    return path


THERE_AND_BACK = "[{DriveCells: {}}, {TurnTo: {to: back}}, {DriveCells: {}}, {TurnTo: {to: back}}]"


def test_a_tree_that_does_not_end_its_own_run_is_ended_by_the_goal(mazes, tmp_path) -> None:
    tree = corridor_tree(tmp_path, ends_own_run=False, steps=THERE_AND_BACK)
    outcome = run_tree(tree, mazes["corridor"])
    assert (outcome.outcome, outcome.judged_by) == ("reached_goal", "referee")
    assert "first_goal_s" not in outcome.details and outcome.turns == 0


def test_a_tree_that_ends_its_own_run_goes_on_past_the_goal_and_out_is_a_false_exit(
    mazes, tmp_path
) -> None:
    tree = corridor_tree(tmp_path, ends_own_run=True, steps=THERE_AND_BACK)
    outcome = run_tree(tree, mazes["corridor"])
    assert outcome.outcome == "false_exit", outcome.reason
    assert outcome.turns == 2  # both turns made: the goal did not stop it
    assert outcome.details["first_goal_s"] > 0
    assert outcome.details["path_cells"] == 2  # into the goal, and back to the start


def test_a_tree_that_ends_its_own_run_in_the_goal_reached_it(mazes, tmp_path) -> None:
    """Up to the goal and back four times, then up to it again: the goal cell entered
    heading north five times is no loop for a tree that ends its own run."""
    steps = "[" + ", ".join(["{Sequence: " + THERE_AND_BACK + "}"] * 4) + ", {DriveCells: {}}]"
    tree = corridor_tree(tmp_path, ends_own_run=True, steps=steps)
    outcome = run_tree(tree, mazes["corridor"])
    assert (outcome.outcome, outcome.judged_by) == ("reached_goal", "referee"), outcome.reason
    assert outcome.details["path_cells"] == 9
    assert outcome.details["speed_run_cells"] == 1  # the last leg from the start
    assert outcome.details["first_goal_s"] < outcome.time_s - outcome.details["speed_run_s"]
