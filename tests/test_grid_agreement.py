"""The wall follower's rule on the grid (tests/grid_rule.py), and the physics agreeing with it.

First the grid rule itself, on mazes drawn by hand: its choice at a junction for each hand,
a goal behind an island it circles for ever, an exit, and every perfect maze solved. Then
`trees/wall_follower.yaml` in the simulator (robots/micromouse.yaml at the contest's 18 cm,
default noise) on small generated centre mazes with and without loops: it reaches the
centre exactly where the rule does, with the rule's turns and cells, and else gives up
where the rule repeats itself. benchmarks/agreement.py measures the same on the 13
classic mazes and 50 generated 16 x 16 ones (docs/algorithms.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from grid_rule import BOXED, GOAL, REPEAT, GridRun, follow_wall, pledge

from mazebot.generate import generate
from mazebot.maze import Maze, parse_maze
from mazebot.maze_writer import to_grid, to_yaml
from mazebot.outcome import Outcome
from mazebot.session import run
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent

# A 3 x 3 maze whose start (1, 0) opens north into a junction (1, 1); the junction's west,
# north and east sides are open or walled as a test asks, and each leads on to the goal.
JUNCTION = """\
o---o---o---o
| G         |
o   o{n}o   o
|   {w}   {e}   |
o---o   o---o
|   | S |   |
o---o---o---o
"""

# The goal (1, 1) is walled on three sides by walls that touch nothing else: an island. Its
# way in, from the south, is off both hands' walls, which run round the outer wall.
ISLAND = """\
cell_cm: 18
start: {heading: north}
goal: cells
map: |
  o---o---o---o
  |           |
  o   o---o   o
  |   | G |   |
  o   o   o   o
  | S         |
  o---o---o---o
"""

# A T-junction on the way to a goal that each hand reaches by its own way.
TEE = """\
o---o---o---o
|   | G |   |
o   o   o   o
|           |
o   o---o   o
| S |       |
o---o---o---o
"""

EXIT = """\
cell_cm: 18
start: {heading: north}
goal: exit
map: |
  o---o---o---o   o
  |           |   |
  o   o---o---o   o
  | S             |
  o---o---o---o---o
"""


# A pillar (1, 1) with the start beside it, facing north: the right hand goes round it for
# ever, the left hand and Pledge find the exit in the east wall of (2, 1).
PILLAR = """\
cell_cm: 18
start: {cell: [0, 1], heading: north}
goal: exit
map: |
  o---o---o---o
  |           |
  o   o---o   o
  |   |   |
  o   o---o   o
  |           |
  o---o---o---o
"""


def _junction(open_sides: str) -> Maze:
    side = {"w": "|", "e": "|", "n": "---"}
    gap = {"w": " ", "e": " ", "n": "   "}
    walls = {key: gap[key] if key in open_sides else side[key] for key in side}
    return parse_maze(JUNCTION.format(**walls), "junction.txt")


@pytest.mark.parametrize(
    ("open_sides", "left", "right"),
    [
        ("wne", (0, 1), (2, 1)),  # each hand's own side first
        ("we", (0, 1), (2, 1)),
        ("ne", (1, 2), (2, 1)),  # the left hand's side walled: straight on before right
        ("wn", (0, 1), (1, 2)),
        ("e", (2, 1), (2, 1)),  # only the side away from the left hand
        ("w", (0, 1), (0, 1)),
        ("n", (1, 2), (1, 2)),
    ],
)
def test_the_rule_takes_the_hand_side_else_ahead_else_the_other_side(
    open_sides: str, left: tuple[int, int], right: tuple[int, int]
) -> None:
    maze = _junction(open_sides)
    for hand, goal in (("left", left), ("right", right)):
        assert follow_wall(maze, hand).cells[:3] == ((1, 0), (1, 1), goal), hand


def test_a_dead_end_turns_back_and_a_second_arrival_with_a_heading_ends_the_run() -> None:
    run_ = follow_wall(_junction(""), "left")
    assert run_.cells == ((1, 0), (1, 1), (1, 0), (1, 1))  # in (1, 1) facing north again
    assert (run_.end, run_.turns, run_.reached) == (REPEAT, 2, False)


def test_each_hand_follows_its_own_wall_to_the_goal() -> None:
    maze = parse_maze(TEE, "tee.txt")
    left, right = follow_wall(maze, "left"), follow_wall(maze, "right")
    assert left.cells == ((0, 0), (0, 1), (0, 2), (0, 1), (1, 1), (1, 2))
    assert (left.end, left.turns) == (GOAL, 3)  # back, right, left
    assert right.cells == (
        *((0, 0), (0, 1), (1, 1), (2, 1), (2, 0), (1, 0), (2, 0)),
        *((2, 1), (2, 2), (2, 1), (1, 1), (1, 2)),
    )
    assert (right.end, right.turns) == (GOAL, 8)


def test_a_goal_on_an_island_is_circled_by_both_hands_and_never_reached() -> None:
    maze = parse_maze(ISLAND, "island.yaml")
    left, right = follow_wall(maze, "left"), follow_wall(maze, "right")
    ring = ((0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0), (0, 0))
    assert left.cells == ((0, 0), *ring, (0, 1))
    assert (left.end, left.turns) == (REPEAT, 4)
    assert right.cells == ((0, 0), *ring[::-1][1:], (0, 0), (1, 0))
    assert not right.reached and (1, 1) not in left.cells + right.cells


def test_the_rule_leaves_by_the_exit_when_the_gap_is_the_side_it_takes() -> None:
    maze = parse_maze(EXIT, "exit.yaml")
    right = follow_wall(maze, "right")  # along the south wall, then straight out
    assert (right.cells, right.end, right.turns) == (
        ((0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (3, 2)),  # (3, 2): outside
        GOAL,
        2,
    )
    left = follow_wall(maze, "left")  # the dead end in the north first, back to the start
    assert left.cells == (
        *((0, 0), (0, 1), (1, 1), (2, 1), (1, 1), (0, 1)),
        *((0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (3, 2)),
    )
    assert (left.end, left.turns) == (GOAL, 5)


def test_the_right_hand_circles_a_pillar_that_the_left_hand_and_pledge_leave() -> None:
    maze = parse_maze(PILLAR, "pillar.yaml")
    ring = ((0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0), (0, 0))
    left = follow_wall(maze, "left")  # the exit is on its hand at (2, 1)
    assert (left.cells, left.end, left.turns) == ((*ring[:5], (3, 1)), GOAL, 3)
    right = follow_wall(maze, "right")  # the start is no arrival: it stops a cell later
    assert (right.cells, right.end) == ((*ring, (0, 1), (0, 2)), REPEAT)
    run_ = pledge(maze)  # north to the wall, back, round the south, out
    assert run_.cells == ((0, 1), (0, 2), (0, 1), (0, 0), (1, 0), (2, 0), (2, 1), (3, 1))
    assert (run_.end, run_.turns) == (GOAL, 4)


def test_a_start_walled_on_every_side_goes_nowhere() -> None:
    maze = parse_maze("o---o---o\n| S | G |\no---o---o\n", "boxed.txt")
    assert (follow_wall(maze).cells, follow_wall(maze).end) == (((0, 0),), BOXED)


@pytest.mark.parametrize("goal", ["exit", "centre"])
def test_the_rule_solves_every_perfect_maze_with_either_hand(goal: str) -> None:
    """A perfect maze's walls all hang together with the outer wall: no island. Each hand
    walks round them, one each way, and with an exit (the far corner's north wall) the two
    walks together pass every passage twice. Pledge leaves by the exit too."""
    for seed in range(20):
        generated = generate(8, 8, braid_pct=0, goal=goal, seed=seed)
        maze = parse_maze(to_yaml(generated, "perfect", "a test maze"), "perfect.yaml")
        left, right = follow_wall(maze, "left"), follow_wall(maze, "right")
        assert left.reached and right.reached, (goal, seed)
        if goal == "exit":
            assert pledge(maze, "left").reached and pledge(maze, "right").reached, seed
        if goal == "exit":  # together the hands walk each of the 63 passages both ways
            assert left.moves + right.moves == 2 * 63 + 2, seed  # and each leaves once


# The CI subset of benchmarks/agreement.py: 6 x 6 centre mazes, braided 30 % (seeds 2 and 15
# reach the centre, 5 and 17 circle an island) and one perfect maze; the right hand once.
PHYSICS = [(30, 2, "left"), (30, 5, "left"), (30, 15, "left"), (30, 17, "left")]
PHYSICS += [(30, 13, "right"), (0, 3, "left")]


def _physics(maze: Path, tree: str, hand: str) -> Outcome:
    """The tree in the simulator with the contest's mouse, its default noise."""
    return run(
        RunSettings(
            tree=str(ROOT / "trees" / tree),
            maze=str(maze),
            robot=str(ROOT / "robots" / "micromouse.yaml"),
            overrides={"hand": hand},
            time_limit_s=600,
        )
    )


def _same_run(outcome: Outcome, expected: GridRun, success: str) -> None:
    """The physics run ended as the grid run, after its turns and cells."""
    if expected.reached:
        assert outcome.outcome == success, outcome
    else:  # the tree gives up where the rule repeats itself
        assert expected.end == REPEAT
        assert (outcome.outcome, outcome.details["cause"]) == ("failed", "tree failure")
        assert "Visited: cell {},{} entered".format(*expected.cells[-1]) in outcome.reason
    assert outcome.turns == expected.turns, outcome
    # the same cells: the referee ends a goal run as the body enters the goal cell
    assert outcome.distance_cm / 18 == pytest.approx(expected.moves, abs=0.75), outcome


@pytest.mark.parametrize(("braid_pct", "seed", "hand"), PHYSICS)
def test_the_wall_follower_in_physics_does_what_the_rule_does_on_the_grid(
    tmp_path: Path, braid_pct: float, seed: int, hand: str
) -> None:
    text = to_grid(generate(6, 6, braid_pct=braid_pct, goal="centre", seed=seed))
    path = tmp_path / f"centre_{braid_pct}_{seed}.txt"
    path.write_text(text, encoding="utf-8")
    expected = follow_wall(parse_maze(text, path.name), hand)
    _same_run(_physics(path, "wall_follower.yaml", hand), expected, "reached_goal")


@pytest.mark.parametrize(
    ("tree", "hand"),
    [("wall_follower.yaml", "left"), ("wall_follower.yaml", "right"), ("pledge.yaml", "right")],
)
def test_round_the_pillar_physics_does_what_the_rules_do_on_the_grid(
    tmp_path: Path, tree: str, hand: str
) -> None:
    path = tmp_path / "pillar.yaml"
    path.write_text(PILLAR, encoding="utf-8")
    maze = parse_maze(PILLAR, path.name)
    expected = pledge(maze, hand) if tree == "pledge.yaml" else follow_wall(maze, hand)
    _same_run(_physics(path, tree, hand), expected, "escaped")
