"""The cell-by-cell nodes, each on its own: StartMap, SenseWalls, DriveCells, TurnTo and the
map conditions WallAt, AtGoal, Visited, TurnCount; and the ports of objects only the
blackboard carries (Entry: a map, a pose), checked when the tree loads.

The nodes run in real trees on the scripted mock (ideal motors: its pose is the truth),
through the real Runner with the paper robot's sensor mounts, as `mazebot run` does. Two
test nodes, registered for these tests only, look at the blackboard: `Keep` copies the map
and the pose as they are when it ticks, `Skew` tells the pose its heading is off by some
degrees (what DriveCells learns from the walls).
"""

from __future__ import annotations

import copy
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import ClassVar

import pytest
from mazebot.backends.mock import MockRobot, parse_scenario
from mazebot.behaviours.cell_motion import MEDIAN_LEAST
from mazebot.behaviours.mapping import centred_cm
from process import mazebot
from py_trees.common import Status

from mazebot.cell_map import CellMap, CellPose
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.outcome import Outcome
from mazebot.ports import Entry, In
from mazebot.profile import RobotProfile
from mazebot.registry import Registry, discover
from mazebot.runner import Runner
from mazebot.source import load_text

ROOT = Path(__file__).resolve().parent.parent

# The paper robot in 30 cm cells with 1.2 cm walls: what a sensor reads of the wall of its
# own cell with the axle at the cell's centre (half a cell, less half a wall, less how far
# out the sensor sits: 4 cm ahead for the front one, 5 cm aside for the side ones), and of
# the next wall past an opening, a cell farther.
FRONT_WALL, SIDE_WALL = 10.4, 9.4
FRONT_OPEN, SIDE_OPEN = FRONT_WALL + 30, SIDE_WALL + 30
NORTH, WEST, SOUTH, EAST = 1, 2, 3, 0


@dataclass
class Kept:
    map: CellMap
    pose: CellPose
    time_s: float


class Keep(Leaf):
    """Copy the map and the pose for the test to read (a test node)."""

    category = "condition"
    ports = (Entry("map", CellMap, "the map"), Entry("pose", CellPose, "the pose"))
    kept: ClassVar[list[Kept]] = []
    map: CellMap
    pose: CellPose

    def update(self) -> Status:
        Keep.kept.append(Kept(copy.deepcopy(self.map), copy.deepcopy(self.pose), self.ctx.now()))
        return Status.SUCCESS


class Skew(Leaf):
    """Tell the pose its heading is `deg` counter-clockwise off the grid's (a test node)."""

    ports = (In("deg", float, 0.0, "deg", "the heading error"), Entry("pose", CellPose, "pose"))
    deg: float
    pose: CellPose

    def update(self) -> Status:
        self.pose.offset_deg = self.deg
        return Status.SUCCESS


@pytest.fixture(scope="module")
def registry() -> Registry:
    found = discover()
    for node in (Keep, Skew):
        found.add(NodeType.leaf(node, origin=f"tests:{node.__name__}"))
    return found


@pytest.fixture
def kept() -> list[Kept]:
    Keep.kept.clear()
    return Keep.kept


def tree(
    *steps: str, size: str = "5x5", start: str = "2,2", heading: str = "north", goal: str = "exit"
) -> str:
    """A tree that starts the map in a 5 x 5 maze of 30 cm cells, then does `steps`."""
    start_map = (
        f'StartMap: {{size: {size}, cell_cm: 30, wall_cm: 1.2, start: "{start}", '
        f'heading: {heading}, goal: "{goal}"}}'
    )
    body = "".join(f"      - {step}\n" for step in (start_map, *steps))
    return f"trees:\n  Main:\n    Sequence:\n{body}"


def sensors(front: object = 255, left: object = 255, right: object = 255) -> str:
    """A scenario of one segment, for ever: each sensor a constant, ramp or steps."""
    return f"segments:\n  - sensors: {{front: {front}, left: {left}, right: {right}}}\n"


def steps(*points: tuple[float, float]) -> str:
    """A reading that steps at times since the start: (after_s, cm) ..."""
    return "{after_s: [" + ", ".join(f"[{t:g}, {cm:g}]" for t, cm in points) + "]}"


@dataclass
class Run:
    outcome: Outcome
    robot: MockRobot


@pytest.fixture
def run_cells(tmp_path: Path, paper_robot: RobotProfile, registry: Registry) -> Callable[..., Run]:
    """Run tree text on the mock with a scenario, through the Runner as `mazebot run` does
    (the robot profile's sensor mounts included)."""

    def run(text: str, scenario: str = sensors(), time_limit_s: float = 60.0) -> Run:
        path = tmp_path / "cells.yaml"
        path.write_text(text, encoding="utf-8")
        compiled = compile_tree(path, {}, paper_robot.sensor_names, registry)
        data = load_text(scenario, "<scenario>")
        robot = MockRobot(paper_robot, parse_scenario(data, "<scenario>", paper_robot.sensor_names))
        runner = Runner(
            compiled,
            robot,
            Kinematics.of(paper_robot),
            time_limit_s=time_limit_s,
            mounts=paper_robot.sensors,
        )
        return Run(runner.run(), robot)

    return run


def succeeded(run: Run) -> bool:
    """The tree succeeded (True) or failed (False); nothing else ended the run."""
    assert run.outcome.judged_by == "tree", run.outcome
    return run.outcome.outcome == "escaped"


def moving(robot: MockRobot) -> list[tuple[float, float]]:
    return [(c.left_deg_s, c.right_deg_s) for c in robot.commands if c.left_deg_s or c.right_deg_s]


def angle(a: float, b: float) -> float:
    """a - b in degrees, in [-180, 180)."""
    return (a - b + 180.0) % 360.0 - 180.0


# -- StartMap


def test_start_map_writes_an_empty_map_and_the_start_pose(run_cells, kept) -> None:
    run = run_cells(tree("Keep", size="6x4", start="1,3", heading="east", goal="2,0 5,3"))
    assert succeeded(run)
    (first,) = kept
    maze_map, pose = first.map, first.pose
    assert (maze_map.cols, maze_map.rows, maze_map.cell_cm, maze_map.wall_cm) == (6, 4, 30, 1.2)
    assert maze_map.goal == {(2, 0), (5, 3)}
    assert maze_map.walls == {} and maze_map.arrivals == {}
    assert maze_map.visits == {(1, 3): 1}  # the start cell is entered
    assert (pose.cell, pose.heading, pose.turns, pose.offset_deg) == ((1, 3), EAST, 0, 0.0)
    assert moving(run.robot) == []


@pytest.mark.parametrize(
    ("goal", "expected"),
    [("exit", "exit"), ("centre", {(2, 2)}), ("center", {(2, 2)}), ("1,1  3,4", {(1, 1), (3, 4)})],
)
def test_start_map_reads_the_goal(run_cells, kept, goal: str, expected: object) -> None:
    assert succeeded(run_cells(tree("Keep", goal=goal)))
    assert kept[0].map.goal == expected


@pytest.mark.parametrize("heading", ["east", "north", "west", "south"])
def test_start_map_reads_the_heading(run_cells, kept, heading: str) -> None:
    assert succeeded(run_cells(tree("Keep", heading=heading)))
    assert kept[0].pose.heading == ("east", "north", "west", "south").index(heading)


@pytest.mark.parametrize(
    ("start", "goal", "message"),
    [
        ("9,9", "exit", "port 'start': cell 9,9 is outside the maze of 5x5 cells"),
        ("5,0", "exit", "port 'start': cell 5,0 is outside the maze of 5x5 cells"),
        ("0,5", "exit", "port 'start': cell 0,5 is outside the maze of 5x5 cells"),
        ("0,0", "7,7", "port 'goal': goal cell 7,7 is outside 5x5"),
        ("0,0", "1,1 0,5", "port 'goal': goal cell 0,5 is outside 5x5"),
    ],
)
def test_a_start_or_goal_outside_the_maze_is_a_clear_error_when_the_tree_loads(
    run_cells, start: str, goal: str, message: str
) -> None:
    with pytest.raises(MazebotError) as caught:
        run_cells(tree("DriveCells", start=start, goal=goal))
    assert message in str(caught.value)
    assert "cells.yaml:4:9: Main/Sequence[0]/StartMap: " in str(caught.value)  # where


def test_a_start_cell_set_outside_the_maze_stops_mazebot_run_with_exit_2(tmp_path) -> None:
    result = mazebot(
        "run",
        str(ROOT / "trees" / "wall_follower.yaml"),
        "--maze",
        str(ROOT / "mazes" / "paper.yaml"),
        "--robot",
        str(ROOT / "robots" / "ev3_paper.yaml"),
        "--set",
        "start_cell=4,0",
        cwd=tmp_path,
    )
    assert result.returncode == 2, result
    assert "cell 4,0 is outside the maze of 4x8 cells" in result.stderr
    assert "Traceback" not in result.stderr


def problems(path: Path, registry: Registry) -> str:
    with pytest.raises(MazebotError) as caught:
        compile_tree(path, {}, ("front", "left", "right"), registry)
    return str(caught.value)


@pytest.mark.parametrize(
    ("port", "value", "said"),
    [
        ("size", "5by5", "port 'size'"),
        ("size", "0x5", "port 'size'"),
        ("start", "a,b", "port 'start'"),
        ("start", "-1,0", "port 'start'"),
        ("goal", "nowhere", "port 'goal'"),
        ("heading", "up", "port 'heading'"),
        ("cell_cm", "0", "port 'cell_cm'"),
    ],
)
def test_start_maps_ports_are_checked_when_the_tree_loads(
    tmp_path, registry, port: str, value: str, said: str
) -> None:
    path = tmp_path / "t.yaml"
    path.write_text(f'trees:\n  Main:\n    StartMap: {{{port}: "{value}"}}\n', encoding="utf-8")
    message = problems(path, registry)
    assert said in message and "t.yaml:3:" in message, message


# -- SenseWalls


def test_sense_walls_writes_the_three_walls_the_readings_agree_on(run_cells, kept) -> None:
    run = run_cells(
        tree("SenseWalls", "Keep"), sensors(front=FRONT_WALL, left=SIDE_OPEN, right=SIDE_WALL)
    )
    assert succeeded(run)
    seen = kept[0].map
    assert seen.wall((2, 2), NORTH) is True  # front
    assert seen.wall((2, 2), WEST) is False  # left: open
    assert seen.wall((2, 2), EAST) is True  # right
    assert seen.wall((2, 2), SOUTH) is None  # behind: not looked at
    assert seen.wall((1, 2), EAST) is False and seen.wall((3, 2), WEST) is True
    # five readings 0.1 s apart, one each update of the sensors (0 to 0.4 s), motors stopped
    assert kept[0].time_s == pytest.approx(0.4)
    assert moving(run.robot) == []


@pytest.mark.parametrize("heading", ["east", "west", "south"])
def test_sense_walls_turns_the_robots_sides_into_compass_sides(run_cells, kept, heading) -> None:
    run_cells(
        tree("SenseWalls", "Keep", heading=heading),
        sensors(front=FRONT_WALL, left=SIDE_OPEN, right=SIDE_WALL),
    )
    h = ("east", "north", "west", "south").index(heading)
    walls = {d: kept[0].map.wall((2, 2), d) for d in range(4)}
    assert walls == {h: True, (h + 1) % 4: False, (h + 3) % 4: True, (h + 2) % 4: None}


@pytest.mark.parametrize(
    ("sensor", "true_cm", "misread_cm", "wall"),
    [
        ("left", SIDE_WALL, 255, True),  # an echo lost
        ("left", SIDE_OPEN, 3, False),  # a spurious near echo
        ("right", SIDE_WALL, 80, True),
        ("front", FRONT_WALL, 255, True),
        ("front", FRONT_OPEN, 4, False),
    ],
)
@pytest.mark.parametrize("ticks", [1, 2])  # the simulated sensor holds a reading for 0.1 s
def test_sense_walls_does_not_believe_a_misread(
    run_cells, kept, sensor: str, true_cm: float, misread_cm: float, wall: bool, ticks: int
) -> None:
    """One misread among five readings (one or two ticks long: one reading) is outvoted."""
    reading = steps((0, true_cm), (0.075, misread_cm), (0.075 + 0.05 * ticks, true_cm))
    readings = {"front": FRONT_WALL, "left": SIDE_WALL, "right": SIDE_WALL, sensor: reading}
    run_cells(tree("SenseWalls", "Keep"), sensors(**readings))
    direction = {"front": NORTH, "left": WEST, "right": EAST}[sensor]
    assert kept[0].map.wall((2, 2), direction) is wall
    assert kept[0].time_s == pytest.approx(0.4)  # no more readings were needed


class KnowsTheTruth(MockRobot):
    """The mock, told what the sensors should read (as the simulator knows), and keeping
    what it is told of misreads (as the referee does)."""

    truth: ClassVar[dict[str, float]] = {}

    def __init__(self, *args: object) -> None:
        super().__init__(*args)  # type: ignore[arg-type]
        self.told: list[tuple[str, float, float, str]] = []

    def true_distance_cm(self, sensor: str) -> float | None:
        return self.truth.get(sensor)

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        self.told.append((sensor, read_cm, true_cm, node))


@pytest.mark.parametrize(("read", "told"), [(255, True), (SIDE_WALL, False)])
def test_sense_walls_tells_the_backend_of_misreads_that_changed_the_map(
    tmp_path, paper_robot, registry, read: float, told: bool
) -> None:
    """Every reading of the left lost (255) where the truth is a wall: the map says open,
    and the backend hears of it; readings that agree with the truth tell it nothing."""
    path = tmp_path / "cells.yaml"
    path.write_text(tree("SenseWalls"), encoding="utf-8")
    compiled = compile_tree(path, {}, paper_robot.sensor_names, registry)
    scenario = sensors(FRONT_WALL, read, SIDE_WALL)
    data = load_text(scenario, "<scenario>")
    robot = KnowsTheTruth(paper_robot, parse_scenario(data, "<scenario>", paper_robot.sensor_names))
    robot.truth = {"front": FRONT_WALL, "left": SIDE_WALL, "right": SIDE_WALL}
    Runner(compiled, robot, Kinematics.of(paper_robot), mounts=paper_robot.sensors).run()
    assert robot.told == ([("left", 255.0, SIDE_WALL, "SenseWalls")] if told else [])


def test_with_one_sample_a_misread_goes_into_the_map(run_cells, kept) -> None:
    """The contrast: what the agreement saves the map from."""
    reading = steps((0, 255), (0.025, SIDE_WALL))
    run_cells(tree("SenseWalls: {samples: 1}", "Keep"), sensors(FRONT_WALL, reading, SIDE_WALL))
    assert kept[0].map.wall((2, 2), WEST) is False


def test_split_readings_take_more_readings_until_they_agree(run_cells, kept) -> None:
    """Two walls then open: 3 of 5 is no verdict; at 6 readings 4 say open (2/3)."""
    left = steps((0, SIDE_WALL), (0.125, SIDE_OPEN))
    run_cells(tree("SenseWalls", "Keep"), sensors(FRONT_WALL, left, SIDE_WALL))
    assert kept[0].map.wall((2, 2), WEST) is False
    assert kept[0].time_s == pytest.approx(0.5)


def test_readings_that_never_agree_are_decided_by_the_median_at_three_times_the_samples(
    run_cells, kept
) -> None:
    """Wall and open on alternate readings: no 2/3 ever; after 15 readings (8 walls) the
    median (5 cm, below the 24.4 cm threshold) says wall."""
    left = steps(
        *[(max(0.0, 0.1 * k - 0.025), 5.0 if k % 2 == 0 else SIDE_OPEN) for k in range(40)]
    )
    run_cells(tree("SenseWalls", "Keep"), sensors(FRONT_WALL, left, SIDE_WALL))
    assert kept[0].map.wall((2, 2), WEST) is True
    assert kept[0].time_s == pytest.approx(1.4)


@pytest.mark.parametrize(
    ("sensor", "cm", "wall"),
    [
        ("left", 24.3, True),  # the threshold: 9.4 cm (this cell's wall) + half a cell
        ("left", 24.5, False),
        ("right", 24.3, True),
        ("right", 24.5, False),
        ("front", 25.3, True),  # the front sensor sits 4 cm out, not 5: 10.4 + 15
        ("front", 25.5, False),
    ],
)
def test_the_wall_threshold_is_half_a_cell_past_the_wall_seen_from_the_sensors_mount(
    run_cells, kept, sensor: str, cm: float, wall: bool
) -> None:
    readings = {"front": FRONT_WALL, "left": SIDE_WALL, "right": SIDE_WALL, sensor: cm}
    run_cells(tree("SenseWalls", "Keep"), sensors(**readings))
    direction = {"front": NORTH, "left": WEST, "right": EAST}[sensor]
    assert kept[0].map.wall((2, 2), direction) is wall


# -- DriveCells


CORRIDOR = sensors(front=255, left=SIDE_WALL, right=SIDE_WALL)


def test_drive_cells_moves_the_pose_and_opens_the_walls_it_passed(run_cells, kept) -> None:
    run = run_cells(tree("DriveCells: {cells: 2}", "Keep"), CORRIDOR)
    assert succeeded(run)
    maze_map, pose = kept[0].map, kept[0].pose
    assert (pose.cell, pose.heading, pose.turns) == ((2, 4), NORTH, 0)
    assert maze_map.visits == {(2, 2): 1, (2, 3): 1, (2, 4): 1}
    assert maze_map.arrivals == {((2, 3), NORTH): 1, ((2, 4), NORTH): 1}
    assert maze_map.wall((2, 2), NORTH) is False and maze_map.wall((2, 3), NORTH) is False
    assert maze_map.wall((2, 4), NORTH) is None  # not passed
    assert run.robot.odometry().distance_cm == pytest.approx(60.0, abs=0.5)
    # centred between the walls and square to them: straight on, no steering
    assert moving(run.robot) and all(left == right for left, right in moving(run.robot))


@pytest.mark.parametrize("heading", [("west", (1, 2)), ("south", (2, 1)), ("east", (3, 2))])
def test_drive_cells_moves_along_the_heading(run_cells, kept, heading) -> None:
    name, cell = heading
    run_cells(tree("DriveCells", "Keep", heading=name), CORRIDOR)
    assert kept[0].pose.cell == cell


@pytest.mark.parametrize(
    ("front_cm", "driven_cm"),
    [
        (FRONT_WALL + 30 - 5, 25.0),  # the wall of the last cell is 5 cm nearer than the wheels say
        (FRONT_WALL + 30 + 4, 34.0),  # or 4 cm farther
        (FRONT_WALL + 60, 30.0),  # the wall of the next cell: not this drive's, the wheels decide
        (255, 30.0),  # nothing ahead
    ],
)
def test_drive_cells_trusts_the_wall_ahead_near_the_end(
    run_cells, kept, front_cm: float, driven_cm: float
) -> None:
    front = f"{{start_cm: {front_cm:g}}}" if front_cm < 255 else 255
    run = run_cells(tree("DriveCells", "Keep"), sensors(front, SIDE_WALL, SIDE_WALL))
    assert run.robot.odometry().distance_cm == pytest.approx(driven_cm, abs=0.5)
    assert kept[0].pose.cell == (2, 3)


@pytest.mark.parametrize(
    ("left", "right", "steer"),
    [
        (SIDE_WALL - 2, SIDE_WALL + 2, "right"),  # 2 cm left of the middle, both walls
        (SIDE_WALL + 2, SIDE_WALL - 2, "left"),
        (SIDE_WALL - 2, 255, "right"),  # only a wall on the left, too near
        (SIDE_WALL + 2, 255, "left"),  # too far
        (255, SIDE_WALL - 2, "left"),  # only on the right, too near
        (255, SIDE_WALL + 2, "right"),
    ],
)
def test_drive_cells_steers_toward_the_middle_of_the_road(
    run_cells, left: float, right: float, steer: str
) -> None:
    run = run_cells(tree("DriveCells"), sensors(255, left, right))
    commands = moving(run.robot)
    assert commands
    # straight until a side's median has MEDIAN_LEAST readings, then it steers, and never
    # the other way
    first = MEDIAN_LEAST - 1
    assert all(lw == rw for lw, rw in commands[:first])
    if steer == "right":  # clockwise: the left wheel faster
        assert commands[first][0] > commands[first][1]
        assert all(lw >= rw for lw, rw in commands)
    else:
        assert commands[first][0] < commands[first][1]
        assert all(lw <= rw for lw, rw in commands)


def test_without_walls_drive_cells_drives_straight_by_the_wheels(run_cells) -> None:
    run = run_cells(tree("DriveCells: {cells: 3}"), sensors())
    assert all(left == right for left, right in moving(run.robot))
    assert run.robot.odometry().distance_cm == pytest.approx(90.0, abs=0.5)
    assert run.robot.odometry().heading_deg == pytest.approx(0.0, abs=1e-6)


def test_a_drive_that_times_out_fails_and_leaves_the_pose(run_cells, kept) -> None:
    run = run_cells(
        tree("Fallback: [DriveCells: {cells: 2, timeout_s: 0.5}, Keep]", "Keep"), CORRIDOR
    )
    assert succeeded(run)
    assert kept[0].pose.cell == (2, 2)
    assert kept[0].map.visits == {(2, 2): 1}
    assert run.robot.commands[-1].left_deg_s == run.robot.commands[-1].right_deg_s == 0


# -- TurnTo


@pytest.mark.parametrize(
    ("start", "to", "hand", "quarters"),
    [
        ("north", "left", "left", 1),
        ("north", "right", "left", -1),
        ("north", "right", "right", -1),
        ("north", "back", "left", -2),  # back turns away from the hand
        ("north", "back", "right", 2),
        ("north", "hand", "left", 1),
        ("north", "hand", "right", -1),
        ("north", "away", "left", -1),
        ("north", "away", "right", 1),
        ("north", "east", "left", -1),
        ("north", "west", "left", 1),
        ("north", "south", "left", -2),
        ("north", "south", "right", 2),
        ("north", "north", "left", 0),
        ("east", "north", "left", 1),
        ("east", "south", "right", -1),
        ("south", "east", "left", 1),
        ("west", "south", "left", 1),
        ("west", "east", "right", 2),
    ],
)
def test_turn_to_turns_the_quarters_it_should_and_counts_them(
    run_cells, kept, start: str, to: str, hand: str, quarters: int
) -> None:
    run = run_cells(tree(f"TurnTo: {{to: {to}, hand: {hand}}}", "Keep", heading=start))
    assert succeeded(run)
    h0 = ("east", "north", "west", "south").index(start)
    pose = kept[0].pose
    assert pose.heading == (h0 + quarters) % 4
    assert pose.turns == quarters  # net quarters, left +1
    assert pose.cell == (2, 2)  # in place
    # the mock's pose is the truth: it turned 90 degrees a quarter, the right way round
    assert angle(run.robot.pose()[2], 90.0 * quarters) == pytest.approx(0.0, abs=1.0)
    spins = moving(run.robot)
    if quarters:
        assert spins and all(lw == -rw and (rw > 0) == (quarters > 0) for lw, rw in spins)
    else:
        assert spins == []
    assert run.outcome.turns == (1 if quarters else 0)  # the run's turn count


def test_the_turn_counter_adds_lefts_and_takes_away_rights(run_cells, kept) -> None:
    lefts = ["TurnTo: {to: left}"] * 4
    run = run_cells(tree(*lefts, "Keep", "TurnCount: {equals: 4}", "TurnTo: {to: right}", "Keep"))
    assert succeeded(run)
    assert (kept[0].pose.heading, kept[0].pose.turns) == (NORTH, 4)  # round once: not unwound
    assert (kept[1].pose.heading, kept[1].pose.turns) == (EAST, 3)
    assert run.outcome.turns == 5
    assert angle(run.robot.pose()[2], -90.0) == pytest.approx(0.0, abs=1.5)


@pytest.mark.parametrize(
    ("turns", "equals", "ok"),
    [
        ([], 0, True),
        ([], 1, False),
        (["left"], 1, True),
        (["left"], 0, False),
        (["right"], -1, True),
        (["left", "right"], 0, True),
        (["back"], -2, True),  # hand left: back is two rights
        (["right", "right", "right", "right"], -4, True),
        (["right", "right", "right", "right"], 0, False),  # facing the start heading, wound once
    ],
)
def test_turn_count(run_cells, turns: list[str], equals: int, ok: bool) -> None:
    moves = [f"TurnTo: {{to: {to}}}" for to in turns]
    assert succeeded(run_cells(tree(*moves, f"TurnCount: {{equals: {equals}}}"))) is ok


@pytest.mark.parametrize(("to", "quarters"), [("left", 1), ("right", -1), ("back", -2)])
@pytest.mark.parametrize("off_deg", [6.0, -4.0])
def test_turn_to_turns_away_the_heading_error_the_pose_holds(
    run_cells, kept, to: str, quarters: int, off_deg: float
) -> None:
    run = run_cells(tree(f"Skew: {{deg: {off_deg}}}", f"TurnTo: {{to: {to}}}", "Keep"))
    assert angle(run.robot.pose()[2], 90.0 * quarters - off_deg) == pytest.approx(0.0, abs=1.0)
    assert kept[0].pose.offset_deg == 0.0  # square to the grid now
    assert kept[0].pose.turns == quarters


def test_turn_to_the_present_heading_squares_up_and_forgets_the_error(run_cells, kept) -> None:
    """A turn of no quarters still turns the error away, and the pose forgets it (else the
    next DriveCells would steer the error back in)."""
    run = run_cells(tree("Skew: {deg: 6}", "TurnTo: {to: north}", "Keep"))
    assert angle(run.robot.pose()[2], -6.0) == pytest.approx(0.0, abs=1.0)  # it squared up
    assert kept[0].pose.offset_deg == 0.0


# -- conditions on the map


FRONT_WALL_LEFT_OPEN = sensors(front=FRONT_WALL, left=SIDE_OPEN, right=SIDE_WALL)


@pytest.mark.parametrize(
    ("side", "hand", "wall"),
    [
        ("front", "left", True),
        ("left", "left", False),
        ("right", "left", True),
        ("back", "left", False),  # unknown is no wall
        ("hand", "left", False),
        ("hand", "right", True),
        ("away", "left", True),
        ("away", "right", False),
    ],
)
def test_wall_at_reads_the_map(run_cells, side: str, hand: str, wall: bool) -> None:
    run = run_cells(
        tree("SenseWalls", f"WallAt: {{side: {side}, hand: {hand}}}"), FRONT_WALL_LEFT_OPEN
    )
    assert succeeded(run) is wall


def test_wall_at_before_sensing_sees_no_wall(run_cells) -> None:
    for side in ("front", "left", "right", "back"):
        assert not succeeded(run_cells(tree(f"WallAt: {{side: {side}}}"), FRONT_WALL_LEFT_OPEN))


@pytest.mark.parametrize(
    ("after", "side"), [("back", "back"), ("left", "right"), ("right", "left")]
)
def test_a_wall_seen_ahead_is_where_it_was_after_a_turn(run_cells, after: str, side: str) -> None:
    run = run_cells(
        tree("SenseWalls", f"TurnTo: {{to: {after}}}", f"WallAt: {{side: {side}}}"),
        sensors(front=FRONT_WALL, left=SIDE_OPEN, right=SIDE_OPEN),
    )
    assert succeeded(run)


def test_wall_at_reads_the_map_not_the_sensors(run_cells) -> None:
    """The wall was seen at the start; after a drive into an open cell the map has
    nothing there, whatever the sensors read now."""
    run = run_cells(tree("SenseWalls", "DriveCells", "WallAt: {side: right}"), CORRIDOR)
    assert not succeeded(run)


@pytest.mark.parametrize(
    ("start", "heading", "goal", "drives", "at_goal"),
    [
        ("2,2", "north", "exit", 0, False),
        ("2,4", "north", "exit", 1, True),  # out of the north side
        ("0,0", "west", "exit", 1, True),
        ("0,0", "south", "exit", 1, True),
        ("0,0", "north", "exit", 1, False),
        ("2,2", "north", "2,3", 0, False),
        ("2,2", "north", "2,3", 1, True),
        ("2,2", "north", "2,2", 0, True),
        ("2,2", "north", "centre", 0, True),
        ("2,2", "north", "centre", 1, False),
    ],
)
def test_at_goal(run_cells, start, heading, goal, drives: int, at_goal: bool) -> None:
    moves = ["DriveCells"] * drives
    run = run_cells(tree(*moves, "AtGoal", start=start, heading=heading, goal=goal), sensors())
    assert succeeded(run) is at_goal


@pytest.mark.parametrize(
    ("moves", "condition", "ok"),
    [
        ([], "{side: here}", True),  # the start cell counts as entered
        ([], "{side: here, times: 2}", False),
        ([], "{side: here, same_heading: true}", False),  # but not as arrived with a heading
        ([], "{side: front}", False),
        (["DriveCells"], "{side: back}", True),
        (["DriveCells"], "{side: here, same_heading: true}", True),
        (["DriveCells"], "{side: here, same_heading: true, times: 2}", False),
        (["DriveCells"], "{side: front}", False),
        (["DriveCells", "TurnTo: {to: left}"], "{side: left}", True),  # the start, south now
        (["DriveCells", "TurnTo: {to: left}"], "{side: hand}", True),  # hand left
        (["DriveCells", "TurnTo: {to: left}"], "{side: away, hand: right}", True),
        (["DriveCells", "TurnTo: {to: left}"], "{side: hand, hand: right}", False),  # north
        (["DriveCells", "TurnTo: {to: left}"], "{side: away}", False),
        (["DriveCells", "TurnTo: {to: left}"], "{side: here, same_heading: true}", False),
        (["DriveCells", "TurnTo: {to: back}", "DriveCells"], "{side: here, times: 2}", True),
        (["DriveCells", "TurnTo: {to: back}", "DriveCells"], "{side: here, times: 3}", False),
        (
            ["DriveCells", "TurnTo: {to: back}", "DriveCells"],
            "{side: here, same_heading: true, times: 1}",
            True,  # arrived heading south
        ),
        (
            ["DriveCells", "TurnTo: {to: back}", "DriveCells", "TurnTo: {to: back}"],
            "{side: here, same_heading: true}",
            False,  # never arrived heading north
        ),
        (
            ["DriveCells", "TurnTo: {to: back}", "DriveCells", "TurnTo: {to: back}"],
            "{side: front, same_heading: true}",
            True,  # came into the cell ahead heading north
        ),
    ],
)
def test_visited(run_cells, moves: list[str], condition: str, ok: bool) -> None:
    assert succeeded(run_cells(tree(*moves, f"Visited: {condition}"), sensors())) is ok


def test_two_arrivals_with_one_heading_are_a_repeat(run_cells, kept) -> None:
    """Round a 2 x 2 block of cells with four lefts: back in the start cell with the first
    arrival's heading, the wall follower's repeat check (same_heading, times 2) fires."""
    lap = ["DriveCells", "TurnTo: {to: left}"] * 4
    run = run_cells(
        tree(*lap, "DriveCells", "Keep", "Visited: {side: here, same_heading: true, times: 2}"),
        sensors(),
    )
    assert succeeded(run)
    assert kept[0].pose.cell == (2, 3) and kept[0].map.visits[(2, 3)] == 2


# -- the ports of objects only the blackboard carries


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "entries.yaml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("node", "port", "kind"),
    [
        ("WallAt: {side: left, map: 5}", "map", "map"),
        ("WallAt: {side: left, pose: north}", "pose", "pose"),
        ("SenseWalls: {map: 2.5}", "map", "map"),
        ("DriveCells: {pose: 0}", "pose", "pose"),
        ("TurnTo: {to: left, pose: true}", "pose", "pose"),
        ("AtGoal: {map: map}", "map", "map"),  # a name without braces is a literal string
    ],
)
def test_a_literal_given_to_an_entry_port_is_a_load_time_error_naming_the_port(
    tmp_path, registry, node: str, port: str, kind: str
) -> None:
    path = write(
        tmp_path,
        f"""\
        trees:
          Main:
            Sequence:
              - StartMap
              - {node}
        """,
    )
    message = problems(path, registry)
    assert "entries.yaml:5:" in message
    assert (
        f"port '{port}': expected a blackboard entry such as {{{port}}} holding a {kind}" in message
    )


def test_a_parameter_or_initial_value_given_to_an_entry_port_is_an_error_too(
    tmp_path, registry
) -> None:
    by_param = write(
        tmp_path,
        """\
        params: {where: 3}
        trees:
          Main:
            Sequence:
              - StartMap
              - WallAt: {side: left, map: $where}
        """,
    )
    assert "port 'map': expected a blackboard entry" in problems(by_param, registry)
    initial = write(
        tmp_path,
        """\
        blackboard: {pose: 3}
        trees:
          Main:
            Sequence:
              - StartMap
              - WallAt: {side: left}
        """,
    )
    assert "port 'pose': expected a blackboard entry" in problems(initial, registry)


def test_an_output_entry_port_must_name_an_entry(tmp_path, registry) -> None:
    path = write(tmp_path, "trees:\n  Main:\n    StartMap: {map: 5}\n")
    assert "output port 'map' must name a blackboard entry" in problems(path, registry)


SUBTREE = """\
trees:
  Main:
    Sequence:
      - StartMap
      - SubTree: {{id: Look{remap}}}
  Look:
    Sequence:
      - WallAt: {{side: left}}
      - Keep
"""


def test_a_subtree_without_autoremap_cannot_read_the_parents_map(tmp_path, registry) -> None:
    message = problems(write(tmp_path, SUBTREE.format(remap="")), registry)
    for entry in ("map", "pose"):
        assert f"blackboard entry '{entry}' is read before any node writes it" in message
    assert "Look/Sequence[0]/WallAt" in message


@pytest.mark.parametrize("remap", [", _autoremap: true", ", map: '{map}', pose: '{pose}'"])
def test_a_subtree_shares_the_map_by_autoremap_or_by_remapping(
    tmp_path, registry, run_cells, kept, remap: str
) -> None:
    text = SUBTREE.format(remap=remap)
    compile_tree(write(tmp_path, text), {}, ("front", "left", "right"), registry)
    run = run_cells(text.replace("WallAt: {side: left}", "Inverter: {WallAt: {side: left}}"))
    assert succeeded(run)
    assert (kept[0].map.cols, kept[0].pose.cell) == (16, (0, 0))  # the parent's


@pytest.mark.parametrize(
    ("reader", "message"),
    [
        ("WallAt: {side: left, pose: '{map}'}", "port 'pose' takes a pose, but 'map' holds a map"),
        ("WallAt: {side: left, map: '{pose}'}", "port 'map' takes a map, but 'pose' holds a pose"),
        (
            "DriveUntil: {below_cm: '{map}'}",
            "port 'below_cm' takes a number, but 'map' holds a map",
        ),
        ("SensorBelow: {sensor: '{pose}', cm: 5}", "takes a sensor, but 'pose' holds a pose"),
        (
            "Sequence: [{ReadSensor: {sensor: front, value: '{ahead}'}}, {AtGoal: {map: '{ahead}'}}]",
            "port 'map' takes a map, but 'ahead' holds a number",
        ),
    ],
)
def test_an_entry_read_by_a_port_of_another_type_is_a_load_time_error(
    tmp_path, registry, reader: str, message: str
) -> None:
    path = write(tmp_path, f"trees:\n  Main:\n    Sequence:\n      - StartMap\n      - {reader}\n")
    assert message in problems(path, registry)


def test_maps_in_entries_of_other_names_are_kept_apart(tmp_path, registry, run_cells, kept) -> None:
    text = """\
trees:
  Main:
    Sequence:
      - StartMap: {size: 3x3, map: '{small}', pose: '{here}'}
      - StartMap: {size: 7x7, start: "6,6"}
      - Keep: {map: '{small}', pose: '{here}'}
      - Keep
"""
    assert succeeded(run_cells(text))
    assert (kept[0].map.cols, kept[0].pose.cell) == (3, (0, 0))
    assert (kept[1].map.cols, kept[1].pose.cell) == (7, (6, 6))
    renamed = write(tmp_path, text.replace('      - StartMap: {size: 7x7, start: "6,6"}\n', ""))
    message = problems(renamed, registry)  # the last Keep reads {map}: nothing writes it
    assert "blackboard entry 'map' is read before any node writes it" in message


# -- found by mutation testing of the cell nodes (mapping, cell_motion, map_conditions)


def no_wall_cm(text: str) -> str:
    """The tree with walls of no thickness: the paper robot's side sensors then read 10 cm
    of their own cell's wall and the front one 11 cm, and the thresholds are whole numbers
    (25 cm aside, 26 cm ahead), which a scripted reading can hit exactly."""
    return text.replace("wall_cm: 1.2", "wall_cm: 0")


def test_a_sensor_without_a_mount_reads_from_the_axle() -> None:
    """A robot profile that gives no mount for a sensor: the sensor sits on the axle."""
    ctx = SimpleNamespace(mounts={})
    assert centred_cm(ctx, "front", 30.0, 1.2) == pytest.approx(14.4)  # type: ignore[arg-type]


@pytest.mark.parametrize(("sensor", "cm"), [("left", 25.0), ("right", 25.0), ("front", 26.0)])
def test_a_reading_at_the_wall_threshold_is_an_opening(run_cells, kept, sensor, cm) -> None:
    """The threshold is the first distance of an opening: a wall is nearer than it."""
    readings = {"front": 11.0, "left": 10.0, "right": 10.0, sensor: cm}
    run_cells(no_wall_cm(tree("SenseWalls", "Keep")), sensors(**readings))
    direction = {"front": NORTH, "left": WEST, "right": EAST}[sensor]
    assert kept[0].map.wall((2, 2), direction) is False


def test_a_split_whose_median_is_the_threshold_is_decided_an_opening(run_cells, kept) -> None:
    """Wall and open on alternate readings, the fifteenth at the threshold (25 cm): 7 walls,
    8 openings, no 2/3 at any count; the median is the threshold itself, an opening."""
    values = [5.0 if k % 2 == 0 else 40.0 for k in range(14)] + [25.0]
    left = steps(*[(max(0.0, 0.1 * k - 0.025), cm) for k, cm in enumerate(values)])
    run_cells(no_wall_cm(tree("SenseWalls", "Keep")), sensors(11.0, left, 10.0))
    assert kept[0].time_s == pytest.approx(1.4)  # all fifteen readings were taken
    assert kept[0].map.wall((2, 2), WEST) is False


def test_an_even_split_is_decided_by_the_mean_of_the_two_middle_readings(run_cells, kept) -> None:
    """Four samples, wall and open on alternate readings: 6 of each at twelve readings, no
    2/3; the median of an even number of readings is the mean of the middle two, 5 and 40
    cm, 22.5 cm: below the 24.4 cm threshold, a wall (the upper one alone says open)."""
    left = steps(*[(max(0.0, 0.1 * k - 0.025), 5.0 if k % 2 == 0 else 40.0) for k in range(12)])
    run_cells(tree("SenseWalls: {samples: 4}", "Keep"), sensors(FRONT_WALL, left, SIDE_WALL))
    assert kept[0].time_s == pytest.approx(1.1)  # all twelve readings were taken
    assert kept[0].map.wall((2, 2), WEST) is True


def test_a_truth_at_the_threshold_is_an_opening_so_an_opening_read_is_no_misread(
    tmp_path, paper_robot, registry
) -> None:
    path = tmp_path / "cells.yaml"
    path.write_text(no_wall_cm(tree("SenseWalls")), encoding="utf-8")
    compiled = compile_tree(path, {}, paper_robot.sensor_names, registry)
    data = load_text(sensors(11.0, 255, 10.0), "<scenario>")
    robot = KnowsTheTruth(paper_robot, parse_scenario(data, "<scenario>", paper_robot.sensor_names))
    robot.truth = {"front": 11.0, "left": 25.0, "right": 10.0}
    Runner(compiled, robot, Kinematics.of(paper_robot), mounts=paper_robot.sensors).run()
    assert robot.told == []


def test_two_readings_of_three_are_agreement(run_cells, kept) -> None:
    """With three samples, two walls and one opening are 2/3: a wall, and no more readings."""
    left = steps((0, SIDE_WALL), (0.125, SIDE_OPEN))
    run_cells(tree("SenseWalls: {samples: 3}", "Keep"), sensors(FRONT_WALL, left, SIDE_WALL))
    assert kept[0].map.wall((2, 2), WEST) is True
    assert kept[0].time_s == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("front_cm", "driven_cm"), [(FRONT_WALL + 18, 18.0), (FRONT_WALL + 42, 42.0)]
)
def test_drive_cells_trusts_the_last_cells_wall_up_to_almost_half_a_cell_off(
    run_cells, kept, front_cm: float, driven_cm: float
) -> None:
    """The wall of the last cell 12 cm nearer or farther than the wheels say (less than half
    a 30 cm cell) is still that wall: the drive stops by it."""
    run = run_cells(tree("DriveCells", "Keep"), sensors(f"{{start_cm: {front_cm:g}}}"))
    assert run.robot.odometry().distance_cm == pytest.approx(driven_cm, abs=0.5)
    assert kept[0].pose.cell == (2, 3)


@pytest.mark.parametrize("off_deg", [-0.5, -1.0])
def test_turn_to_turns_away_an_error_of_a_degree_or_less(run_cells, kept, off_deg) -> None:
    """Half a degree clockwise off the grid: TurnTo the present heading turns it back."""
    run = run_cells(tree(f"Skew: {{deg: {off_deg}}}", "TurnTo: {to: north}", "Keep"))
    assert succeeded(run)
    assert angle(run.robot.pose()[2], -off_deg) == pytest.approx(0.0, abs=0.5)  # a tick
    assert kept[0].pose.offset_deg == 0.0


@pytest.mark.parametrize(
    ("moves", "said"),
    [
        ([], "cell 2,2 entered 1 time"),
        (["DriveCells", "TurnTo: {to: back}", "DriveCells"], "cell 2,2 entered 2 times"),
        (["TurnTo: {to: back}"], "cell 2,2 entered heading south 0 times"),
    ],
)
def test_visited_says_how_often_the_cell_was_entered(run_cells, moves, said) -> None:
    """The reason a failed run gives names the count, in good English."""
    same = ", same_heading: true" if "heading" in said else ""
    run = run_cells(tree(*moves, f"Visited: {{side: here, times: 3{same}}}"), sensors())
    assert not succeeded(run)
    assert run.outcome.reason.endswith(f"at Visited: {said}"), run.outcome.reason


def alternate(a: float, b: float, ticks: int = 80) -> str:
    """A reading that is a, b, a, b ... on the runner's ticks (0.05 s apart)."""
    return steps(*[(max(0.0, 0.05 * k - 0.025), a if k % 2 == 0 else b) for k in range(ticks)])


@pytest.mark.parametrize(
    ("cell_cm", "left", "first"),
    [
        # 30 cm cells, walls of no thickness: the left sensor reads 10 cm from the middle
        (30, 13.0, 2),  # 3 cm off (NEAR_CM): the wall's, once a median has 3 readings
        (30, 14.0, 5),  # 4 cm off: the wall's once 6 medians agree within 1 cm
        (30, 17.0, 5),  # 7 cm off: still under a quarter cell
        (30, 17.5, None),  # a quarter cell off: not this road's wall
        (30, alternate(14.0, 15.0), 5),  # medians 1 cm apart: steady enough
        # 12 cm cells: the side sensor reads 1 cm from the middle; near is a sixth of a cell
        (12, 2.9, 2),  # 1.9 cm off: under 2 cm, near
        (12, 3.5, 5),  # 2.5 cm off: not near, but steady
    ],
)
def test_which_side_readings_drive_cells_steers_by(run_cells, cell_cm, left, first) -> None:
    """A side reading near the distance of the wall from the road's middle is that wall's at
    once; one farther off (up to a quarter cell) only when it holds steady; the robot steers
    toward the middle (here left: the left wall is farther than from the middle) from then."""
    text = no_wall_cm(tree("DriveCells")).replace("cell_cm: 30", f"cell_cm: {cell_cm}")
    commands = moving(run_cells(text, sensors(255, left, 255)).robot)
    straight = len(commands) if first is None else first
    assert all(lw == rw for lw, rw in commands[:straight])
    if first is not None:
        assert commands[first][0] < commands[first][1]  # counter-clockwise: toward the left


def test_the_front_wall_counts_only_in_the_last_three_quarters_of_a_cell(run_cells) -> None:
    """The last cell's wall 14 cm nearer than the wheels say, seen from the start: the drive
    cruises (48 cm/s, 2.4 cm a tick) until the wheels put it 3/4 cell (22.5 cm) from the end
    of its two cells, however near the wall says the end is; then it slows and stops by it."""
    front = f"{{start_cm: {FRONT_WALL + 60 - 14:g}}}"
    run = run_cells(tree("DriveCells: {cells: 2, speed_cm_s: 48}"), sensors(front))
    commands = moving(run.robot)
    cruising = next(k for k, c in enumerate(commands) if c != commands[0])
    assert cruising * 48 * 0.05 >= 60 - 22.5
    assert run.robot.odometry().distance_cm == pytest.approx(46.0, abs=0.5)


def test_a_front_reading_that_flickers_is_not_trusted(run_cells, kept) -> None:
    """The wall of the last cell 5 cm nearer, its echo lost on every other tick: the front
    never puts the wall at one place for five ticks, and the wheels decide."""
    near = [FRONT_WALL + 25 - 1.0 * k for k in range(60)]  # 20 cm/s: 1 cm a tick
    front = steps(
        *[(max(0.0, 0.05 * k - 0.025), 255 if k % 2 else max(0.0, cm)) for k, cm in enumerate(near)]
    )
    run = run_cells(tree("DriveCells", "Keep"), sensors(front, SIDE_WALL, SIDE_WALL))
    assert run.robot.odometry().distance_cm == pytest.approx(30.0, abs=0.5)
    assert kept[0].pose.cell == (2, 3)


def test_a_front_wall_half_a_cell_past_the_end_is_not_this_drives(run_cells) -> None:
    """The wall half a cell (15 cm) farther than the wheels' end: as far from this cell's
    wall as from the next's, so not trusted; the wheels decide (walls of no thickness: the
    front sensor reads 11 cm of its own cell's wall)."""
    run = run_cells(no_wall_cm(tree("DriveCells")), sensors("{start_cm: 56}"))
    assert run.robot.odometry().distance_cm == pytest.approx(30.0, abs=0.5)


NEAR_LEFT = "SensorBelow: {sensor: left, cm: 20}"
WAIT_NEAR_LEFT = f"{{KeepRunningUntilFailure: {{Inverter: {{{NEAR_LEFT}}}}}}}"


@pytest.mark.parametrize(
    ("move", "after"),
    [
        ("DriveCells", "Visited: {side: back}"),
        ("TurnTo: {to: back}", "TurnCount: {equals: -2}"),
        (f"Sequence: [{{TurnChecked: {{angle_deg: 45}}}}, {WAIT_NEAR_LEFT}]", NEAR_LEFT),
    ],
    ids=("DriveCells", "TurnTo", "TurnChecked"),
)
def test_a_finished_move_reset_by_its_parent_leaves_the_motors_alone(
    run_cells, move, after
) -> None:
    """A reactive fallback: before the move its second child fails, after it (the cell behind
    entered, the robot turned about, or the left sensor reads near 5 s on, well after a 45
    degree turn that then waits for it) that child starts a drive to the wall 100 cm ahead;
    the fallback then resets the move it no longer needs (py_trees: stop(INVALID)). The move
    had stopped the motors when it ended, and must not stop them again: the drive goes on."""
    drive = f"{{ReactiveSequence: [{after}, {{DriveUntil: {{below_cm: 5, speed_cm_s: 20}}}}]}}"
    hold = "{KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}}"
    body = f"ReactiveSequence: [{{ReactiveFallback: [AtGoal, {drive}, {{{move}}}]}}, {hold}]"
    scenario = sensors("{start_cm: 100}", left=steps((0, 255), (5, 10)))
    run = run_cells(tree(body), scenario, time_limit_s=12.0)
    assert run.robot.distance_cm("front") < 5.0
