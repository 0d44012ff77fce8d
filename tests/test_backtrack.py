"""The backtracking hill climber (trees/hill_climb_backtrack.yaml) in the simulator with the
paper's robot: on the paper's maze it takes the paper's route, as hill_climb.yaml does; it
takes the side that reads the larger distance first, either way round, and comes back out
of a dead end of any shape (mazes/dead_end.yaml, mazes/t_junction.yaml, where the old
backtracking tree looped); and it gets out of small generated mazes, perfect ones to an
exit and braided ones (loops) to the centre, crossing no passage more than twice.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from marked_runs import (
    MAZES,
    NAMES,
    TREES,
    KeepMap,
    goal_outcome,
    keeping,
    keeping_registry,
    marks_problems,
    run_tree,
    write_mazes,
)

from mazebot.compiler import compile_tree
from mazebot.maze import load_maze
from mazebot.registry import Registry

BACKTRACK = TREES / "hill_climb_backtrack.yaml"
T_DEAD_END_CELLS = 3
"""The cells of mazes/t_junction.yaml's dead end: a detour into it and out is twice this."""


@pytest.fixture(scope="module")
def mazes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return write_mazes(tmp_path_factory.mktemp("backtrack_mazes"))


@pytest.fixture(scope="module")
def registry() -> Registry:
    return keeping_registry()


def mirrored(maze: Path, folder: Path) -> Path:
    """The maze drawn east for west: its map's lines reversed (a grid line reads the same
    either way: posts, walls and the cells' middles stay where they are)."""
    text = maze.read_text(encoding="utf-8")
    head, _, grid = text.partition("map: |\n")
    lines = [line.strip() for line in grid.splitlines()]
    width = max(len(line) for line in lines)
    flipped = "".join(f"  {line.ljust(width)[::-1].rstrip()}\n" for line in lines)
    path = folder / f"mirrored_{maze.name}"
    path.write_text(f"{head}map: |\n{flipped}", encoding="utf-8")
    return path


def test_on_the_paper_maze_it_takes_the_papers_route() -> None:
    paper = run_tree(TREES / "hill_climb.yaml", MAZES / "paper.yaml")
    outcome = run_tree(BACKTRACK, MAZES / "paper.yaml")
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
    assert outcome.turns == paper.turns == 6
    assert outcome.details["path_cells"] == outcome.details["route_cells"] == 11
    assert paper.details["path_cells"] == 11


@pytest.mark.parametrize("mirror", [False, True], ids=["longer-west", "longer-east"])
def test_at_a_t_junction_it_tries_the_longer_side_first_and_backs_out_of_its_dead_end(
    tmp_path: Path, mirror: bool
) -> None:
    """The longer side, west (or east in the mirrored maze) and a dead end, first: into it
    and back out (three cells each way), then straight across the junction, out."""
    maze = MAZES / "t_junction.yaml"
    if mirror:
        maze = mirrored(maze, tmp_path)
        assert load_maze(maze).route_turns == load_maze(MAZES / "t_junction.yaml").route_turns
    outcome = run_tree(BACKTRACK, maze)
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
    details = outcome.details
    assert details["path_cells"] == details["route_cells"] + 2 * T_DEAD_END_CELLS
    assert outcome.turns == 3  # into the dead end, back, and north to the exit


def test_the_papers_tree_escapes_the_t_junction_too() -> None:
    """A T-junction does not trap the paper's hill climber (docs/mazes.md): the new tree
    escapes wherever it does, and faster, without its extra turns at the dead end's wall."""
    paper = run_tree(TREES / "hill_climb.yaml", MAZES / "t_junction.yaml")
    outcome = run_tree(BACKTRACK, MAZES / "t_junction.yaml")
    assert paper.outcome == outcome.outcome == "escaped", (paper.reason, outcome.reason)
    assert outcome.turns < paper.turns


def test_it_escapes_the_dead_end_maze() -> None:
    outcome = run_tree(BACKTRACK, MAZES / "dead_end.yaml")
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
    # into the three-cell dead end straight on (the road is open) and back out
    assert outcome.details["path_cells"] == outcome.details["route_cells"] + 6


@pytest.mark.parametrize("name", NAMES)
def test_it_gets_out_of_small_mazes_crossing_no_passage_more_than_twice(
    mazes, registry, tmp_path, name: str
) -> None:
    KeepMap.kept.clear()
    tree = keeping(tmp_path, "hill_climb_backtrack.yaml", "ClimbOrBacktrack")
    outcome = run_tree(tree, mazes[name], registry)
    assert (outcome.outcome, outcome.judged_by) == (goal_outcome(name), "referee"), outcome.reason
    assert outcome.details["faults"] == []
    (cell_map,) = KeepMap.kept
    assert cell_map.marks
    assert marks_problems(cell_map, mazes[name], outcome.details["path_cells"]) == []


def test_the_larger_side_rule_is_a_node_in_the_tree() -> None:
    """The paper's comparison of the two sides is the tree's, not hidden in a node."""
    tree = compile_tree(BACKTRACK)
    nodes = [leaf for leaf in tree.root.iterate() if type(leaf).__name__ == "SensorGreater"]
    assert len(nodes) == 1
    assert (nodes[0].sensor, nodes[0].other) == ("left", "right")
