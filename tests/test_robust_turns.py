"""The robust hill climber's nodes: filtered readings and turns checked by the sensors.

On the mock, scripted readings stand for what a real robot meets: one misread among good
readings, and a turn whose wheels turned 90 degrees while the sensors say the body did not.
In the simulator, the paper's incomplete turn is forced at one turn of the route."""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mazebot.backends.mock import MockRobot
from mazebot.backends.sim import SimRobot
from mazebot.behaviours.sweep import Sweep
from mazebot.behaviours.turn_predictions import Expect, expectations, middles, with_map
from test_cell_checks import sweeps

from mazebot.errors import MazebotError
from mazebot.generate import generate
from mazebot.kinematics import Kinematics
from mazebot.maze import Maze, load_maze
from mazebot.maze_writer import to_yaml
from mazebot.profile import RobotProfile

ROOT = Path(__file__).resolve().parent.parent
ROBUST = ROOT / "trees" / "hill_climb_robust.yaml"
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
TREMAUX = ROOT / "trees" / "tremaux.yaml"
PAPER = load_maze(ROOT / "mazes" / "paper.yaml")


def one_node(node: str) -> str:
    return f"trees:\n  Main:\n    {node}\n"


def heading(robot: MockRobot, profile: RobotProfile) -> float:
    return Kinematics.of(profile).heading_change_deg(*robot.wheel_positions())


def travelled(robot: MockRobot, profile: RobotProfile) -> float:
    return Kinematics.of(profile).travelled_cm(*robot.wheel_positions())


# -- filtered readings


A_LONE_MISREAD = """
segments:
  - sensors: {front: {after_s: [[0, 40], [1.0, 5], [1.1, 40], [3.0, 5]]}}
"""
"""The wall ahead reads 40 cm, one reading (at 1 s) misreads 5 cm, the wall is near at 3 s."""


@pytest.mark.parametrize(("median_s", "stops_after_cm"), [(0.0, 10.0), (0.3, 30.0)])
def test_a_median_front_ignores_a_lone_misread_and_stops_at_the_wall(
    make_tree, make_mock, run_tree, paper_robot, median_s, stops_after_cm
) -> None:
    robot = make_mock(A_LONE_MISREAD)
    node = f"DriveUntil: {{below_cm: 10, speed_cm_s: 10, median_s: {median_s}}}"
    outcome = run_tree(make_tree(one_node(node)), robot)
    assert outcome.outcome != "error"
    # median_s 0 is the paper's node: the misread stops it after 1 s (10 cm)
    assert travelled(robot, paper_robot) == pytest.approx(stops_after_cm, abs=3.0)


CHOOSE = """
trees:
  Main:
    Fallback:
      - Sequence:
          - {compare}
          - Turn: {{angle_deg: 90}}
      - Turn: {{angle_deg: -90}}
"""


@pytest.mark.parametrize(
    ("compare", "turned"),
    [
        ("MedianGreater: {sensor: left, other: right, for_s: 0.5}", 90.0),
        ("SensorGreater: {sensor: left, other: right}", -90.0),  # the paper's: misled
    ],
)
def test_median_greater_compares_medians_so_one_misread_side_does_not_choose(
    make_tree, make_mock, run_tree, paper_robot, compare, turned
) -> None:
    # The left is the larger, but its first reading misreads 5 cm.
    scenario = """
segments:
  - sensors: {left: {after_s: [[0, 5], [0.1, 40]]}, right: 20}
    ends_after_turn_deg: 85
  - sensors: {}
"""
    robot = make_mock(scenario)
    run_tree(make_tree(CHOOSE.format(compare=compare)), robot)
    assert heading(robot, paper_robot) == pytest.approx(turned, abs=1.0)


# -- checked turns


def turn_scenario(after: str, sweep: str = "15") -> str:
    """Before the turn, the wall ahead at 15 cm and the right open; `after`: what the left
    sensor reads once the wheels have turned 90 degrees right (the wall ahead, now on the
    left, at 15 cm if the body followed); then, 20 degrees further on, `sweep`."""
    return f"""
segments:
  - sensors: {{front: 15, left: 9, right: 200}}
    ends_after_turn_deg: 89.5
  - sensors: {{front: 200, left: {after}, right: 200}}
    ends_after_turn_deg: 20
  - sensors: {{front: 200, left: {sweep}, right: 200}}
"""


def cell_scenario(*segments: str) -> str:
    """Segments of a right turn in a cell: before it the wall ahead at 15 cm, the left wall
    at 9 and the right open; then `segments`, each `READINGS / DEGREES` (the readings held
    while the robot turns that many degrees on, the last one held for good)."""
    parts = ["  - sensors: {front: 15, left: 9, right: 200}\n    ends_after_turn_deg: 89.5\n"]
    for segment in segments:
        readings, _, degrees = segment.partition(" / ")
        ends = f"\n    ends_after_turn_deg: {degrees}" if degrees else ""
        parts.append(f"  - sensors: {{{readings}}}{ends}\n")
    return "segments:\n" + "".join(parts)


VALLEY = (
    "front: 200, left: {after_s: [[0, 17], [0.3, 15], [0.6, 15.1], [0.9, 15], [1.2, 18]]},"
    " right: 200 / 75"
)
"""Turning on, the wall that was ahead comes square on the left (15 cm) and falls away."""
SQUARE = "front: 200, left: {after_s: [[0, 18], [0.6, 15]]}, right: 200"
"""Back at the valley's middle, the left reads the wall where predicted."""


def test_a_turn_the_sensors_confirm_is_the_wheels_turn(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    robot = make_mock(turn_scenario(after="15"))
    outcome = run_tree(make_tree(one_node("TurnChecked: {angle_deg: -90}")), robot)
    assert outcome.turns == 1
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=1.0)


def test_a_short_turn_is_turned_on_until_square_to_the_wall_it_left_ahead(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # After the wheels' 90 degrees the left sensor does not see the wall (the body turned
    # short); turning on, the wall comes square (15 cm) and then falls away again (18 cm).
    robot = make_mock(cell_scenario("front: 200, left: 40, right: 200 / 20", VALLEY, SQUARE))
    outcome = run_tree(make_tree(one_node("TurnChecked: {angle_deg: -90}")), robot)
    assert outcome.turns == 1  # one turn, completed, not two
    turned = -heading(robot, paper_robot)
    assert 110.0 < turned < 160.0  # on beyond the wheels' 90, to the middle of the valley
    assert robot.commands[-1].left_deg_s == robot.commands[-1].right_deg_s == 0


CELL_TURN = """
trees:
  Main:
    Sequence:
      - StartMap: {{size: 5x5, cell_cm: 30, start: "2,2", heading: north, goal: exit}}
      - TurnTo: {{to: right, check: {check}}}
"""


@pytest.mark.parametrize(("check", "low", "high"), [("false", 89.0, 91.0), ("true", 110.0, 160.0)])
def test_turn_to_checks_and_completes_its_turn_only_when_asked(
    make_tree, make_mock, run_tree, paper_robot, check, low, high
) -> None:
    robot = make_mock(cell_scenario("front: 200, left: 40, right: 200 / 20", VALLEY, SQUARE))
    outcome = run_tree(make_tree(CELL_TURN.format(check=check)), robot)
    assert outcome.turns == 1
    assert low < -heading(robot, paper_robot) < high  # unchecked: the wheels' 90 degrees


def test_a_short_turn_with_no_wall_in_sight_trusts_the_wheels_in_the_end(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    robot = make_mock(turn_scenario(after="40", sweep="40"))
    outcome = run_tree(make_tree(one_node("TurnChecked: {angle_deg: -90}")), robot)
    assert outcome.turns == 1
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=2.0)


def test_a_turn_with_no_wall_near_is_not_checked(make_tree, make_mock, run_tree, paper_robot):
    robot = make_mock("segments:\n  - sensors: {front: 200, left: 200, right: 200}\n")
    outcome = run_tree(make_tree(one_node("TurnChecked: {angle_deg: 90}")), robot)
    assert outcome.turns == 1
    assert heading(robot, paper_robot) == pytest.approx(90.0, abs=1.0)


class _Ctx:
    mounts: dict = {}


@given(st.floats(5, 55), st.floats(5, 55), st.floats(5, 55))
def test_a_quarter_turn_moves_each_wall_to_the_next_sensor(front, left, right) -> None:
    sensors = {"front": "front", "left": "left", "right": "right"}
    before = {"front": front, "left": left, "right": right}
    to_right = {(e.sensor, e.cm) for e in expectations(_Ctx(), sensors, -90, before, 60)}  # type: ignore[arg-type]
    assert to_right == {("left", front), ("front", right)}  # the right's wall now ahead
    back = {(e.sensor, e.cm) for e in expectations(_Ctx(), sensors, 180, before, 60)}  # type: ignore[arg-type]
    assert back == {("left", right), ("right", left)}


@given(st.floats(5, 55), st.integers(1, 6), st.floats(0, 255))
def test_a_tie_of_good_readings_and_misreads_does_not_make_a_turn_short(wall, n, misread) -> None:
    """Misreads held over two ticks can make half the readings: no completion on a tie."""
    wall_there = Expect("left", wall)
    readings = [wall] * n + [misread] * n
    assert not all(wall_there.wrong(m, 2.0) for m in middles(readings))
    assert all(wall_there.wrong(m, 2.0) for m in middles([wall] * n + [wall + 5] * (n + 1)))


@given(st.floats(-40, 40), st.floats(10, 40))
def test_a_sweep_finds_the_middle_of_a_symmetric_valley(square, distance) -> None:
    """Readings of a flat wall 1/cos off square (a cone of 20 degrees), every 2 degrees."""
    import math

    sweep = Sweep(0.11, distance, 2.0 + distance * 0.03, 0.0)
    found = None
    for i in range(80):
        h = square + 60 - 2 * i
        off = max(0.0, abs(h - square) - 10)
        reading = distance / math.cos(math.radians(min(off, 60)))
        sweep.add(i * 0.05, h, reading)
        if sweep.found is not None:
            found = sweep.found
            break
    assert found == pytest.approx(square, abs=4.0)


def corner_sweep(sweep: Sweep, square: float, until: float) -> float | None:
    """Turning out of a corner toward square: a near wall's readings rise straight into
    the predicted wall's (no fall, no valley), flat within 1 cm of 13 cm for 30 degrees
    either side of square, then rise away; every 3 degrees, from `square` - 90 to `until`."""
    for i in range(80):
        h = square - 90 + 3 * i
        if h > until:
            return None
        off = h - square
        reading = 5 + 8 * (h - square + 90) / 60 if off < -30 else 13 + max(0.0, abs(off) - 30) / 3
        sweep.add(i * 0.05, h, reading + 0.02 * off)  # the plateau leans: no lone minimum
        if sweep.found is not None:
            return sweep.found
    return None


@given(st.floats(-40, 40))
def test_a_sweep_out_of_a_corner_finds_the_middle_of_the_stretch_at_the_wall(square) -> None:
    found = corner_sweep(Sweep(0.11, 13.4, 2.4, 0.0), square, square + 120)
    assert found == pytest.approx(square, abs=6.0)


@given(st.floats(-40, 40))
def test_a_sweep_cut_short_in_the_stretch_at_the_wall_ends_in_its_middle(square) -> None:
    """The sweep's limit comes 20 degrees past square, in the stretch (which began where the
    rising readings came within the band, 45 degrees before square): its middle so far,
    short of square, which the check after it measures again."""
    sweep = Sweep(0.11, 13.4, 2.4, 0.0)
    assert corner_sweep(sweep, square, square + 20) is None
    assert sweep.last_stretch() == pytest.approx(square - 12.5, abs=3.0)


def test_a_stretch_shorter_than_its_least_is_no_square() -> None:
    sweep = Sweep(0.11, 13.4, 2.4, 0.0)
    for i, reading in enumerate([5, 5, 5, 12, 13, 13, 13, 30, 30, 30]):
        sweep.add(i * 0.05, 2.0 * i, reading)  # 2 degrees a reading: 8 degrees at the wall
    assert sweep.found is None and sweep.last_stretch() is None


# -- load-time errors


@pytest.mark.parametrize(
    ("node", "says"),
    [
        ("DriveUntil: {below_cm: 10, median_s: -1}", "at least 0"),
        ("TurnChecked: {angle_deg: 90, left: lift}", "lift"),
        ("TurnChecked: {angle_deg: 90, settle_s: fast}", "number"),
        ("MedianGreater: {sensor: left, other: rigth}", "rigth"),
        ("TurnChecked: {angel_deg: 90}", "angel_deg"),
    ],
)
def test_bad_ports_are_refused_when_the_tree_loads(make_tree, node, says) -> None:
    with pytest.raises(MazebotError) as info:
        make_tree(one_node(node))
    assert says in str(info.value)


# -- the simulator: the paper's incomplete turn, forced


class SlipAt(random.Random):
    """The drive's dice: the in-place turn numbered `at` (from 0, a completion counted as
    a turn) slips, no other does."""

    def __init__(self, at: int) -> None:
        super().__init__(0)
        self.at, self.draws = at, 0

    def random(self) -> float:
        self.draws += 1
        return 0.0 if self.draws - 1 == self.at else 0.999


def slipping_once(profile: RobotProfile, at: int, maze: Maze = PAPER) -> SimRobot:
    model = replace(profile.motor_model, turn_slip_probability=0.5, turn_slip_fraction=0.75)
    robot = SimRobot(replace(profile, motor_model=model), maze)
    robot.drive.rng = SlipAt(at)
    return robot


@pytest.mark.parametrize("at", [1, 3, 5])  # 5: the last corner, out of it toward the exit
def test_the_robust_tree_escapes_the_paper_maze_after_an_incomplete_turn(
    make_tree, run_tree, paper_robot, at
) -> None:
    paper = run_tree(make_tree(HILL_CLIMB), slipping_once(paper_robot, at))
    assert paper.outcome != "escaped"  # the paper's tree fails there: 22 of 90 degrees
    robot = slipping_once(paper_robot, at)
    outcome = run_tree(make_tree(ROBUST), robot, mounts=paper_robot.sensors)
    assert outcome.details["slipped_turns"] == 1
    assert outcome.details["faults"][0]["kind"] == "incomplete turn"
    assert outcome.outcome == "escaped" and outcome.turns == 6


# -- checked turns in a cell: re-checked, openings, misreads


def test_a_completion_that_falls_short_again_is_completed_again(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    short_again = "front: 200, left: {after_s: [[0, 18], [0.6, 40]]}, right: 200 / 45"
    robot = make_mock(
        cell_scenario(
            "front: 200, left: 40, right: 200 / 20",
            VALLEY,
            short_again,
            VALLEY,
            SQUARE,
        )
    )
    tree = CELL_TURN.format(check="true").replace("check: true", "check: true, sweep_deg: 180")
    outcome = run_tree(make_tree(tree), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 2  # the wheels' turn short, then the completion short
    assert -heading(robot, paper_robot) > 130.0


def test_a_turn_whose_front_still_sees_a_wall_is_completed(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # The turn fell short in a corner: the left reads the left wall obliquely, near enough
    # to where the wall ahead should be, but the front, which should look down the open
    # side, still reads the wall that was ahead.
    after = "front: 16, left: 14, right: 200 / 20"
    robot = make_mock(cell_scenario(after, VALLEY, SQUARE))
    outcome = run_tree(make_tree(CELL_TURN.format(check="true")), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 1
    assert -heading(robot, paper_robot) > 110.0


@pytest.mark.parametrize("sensor", ["front", "left"])
def test_a_misread_after_a_full_turn_makes_no_completion(
    make_tree, make_mock, run_tree, paper_robot, sensor
) -> None:
    readings = {"front": "200", "left": "15", "right": "200"}
    misread = {"front": 12, "left": 255}[sensor]
    good = {"front": 200, "left": 15}[sensor]
    readings[sensor] = f"{{after_s: [[0, {good}], [0.3, {misread}], [0.4, {good}]]}}"
    after = ", ".join(f"{k}: {v}" for k, v in readings.items())
    robot = make_mock(cell_scenario(after))
    outcome = run_tree(make_tree(CELL_TURN.format(check="true")), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=1.0)


@pytest.fixture(scope="module")
def small_maze(tmp_path_factory: pytest.TempPathFactory) -> Maze:
    """A generated 5 x 5 perfect maze of 30 cm cells with an exit."""
    maze = generate(5, 5, "backtracker", braid_pct=0, goal="exit", seed=1)
    path = tmp_path_factory.mktemp("mazes") / "small.yaml"
    path.write_text(to_yaml(maze, "small", "a test maze", 30), encoding="utf-8")
    return load_maze(path)


@pytest.mark.parametrize("at", [1, 2])
def test_a_cell_tree_escapes_after_an_incomplete_turn_when_it_checks_its_turns(
    make_tree, run_tree, paper_robot, small_maze, at
) -> None:
    cells = {"maze_size": "5x5", "cell_cm": 30, "goal": "exit"}
    unchecked = slipping_once(paper_robot, at, small_maze)
    assert run_tree(make_tree(TREMAUX, **cells), unchecked).outcome != "escaped"
    robot = slipping_once(paper_robot, at, small_maze)
    tree = make_tree(TREMAUX, **cells, check_turns=True)
    outcome = run_tree(tree, robot, mounts=paper_robot.sensors)
    assert outcome.details["slipped_turns"] == 1
    assert outcome.outcome == "escaped"


def test_a_short_turn_with_only_openings_ahead_is_undone_and_turned_again(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Before the right turn only the left wall is near: after the turn it is behind, and
    # no sensor can square to a wall. The left sensor still reads it (the body turned
    # short), where it should read the open way ahead; the robot turns back until it is
    # square to that wall again, where the turn began, and turns again.
    back_to_square = "left: {after_s: [[0, 9.2], [0.3, 9.0], [0.6, 9.1], [0.9, 9.0], [1.2, 11]]}"
    robot = make_mock(
        "segments:\n"
        "  - sensors: {front: 200, left: 9, right: 200}\n    ends_after_turn_deg: 89.5\n"
        "  - sensors: {front: 200, left: 9.6, right: 200}\n    ends_after_turn_deg: 10\n"
        f"  - sensors: {{front: 200, {back_to_square}, right: 200}}\n    ends_after_turn_deg: 75\n"
        "  - sensors: {front: 200, left: {after_s: [[0, 11], [1.5, 200]]}, right: 200}\n"
    )
    outcome = run_tree(make_tree(CELL_TURN.format(check="true")), robot)
    assert outcome.turns == 1
    undone = [c for c in robot.commands if c.left_deg_s < c.right_deg_s]
    assert undone  # turned back, the other way, until square to the wall again
    assert sweeps(robot) == 2  # the last of the way back to square, and the turn again
    assert -160.0 < heading(robot, paper_robot) < -110.0  # two turns less the way back


# -- what the map adds: in an open junction the readings before a turn predict nothing

SENSORS = {"front": "front", "left": "left", "right": "right"}


def predicted(angle: float, before: dict[str, float], mapped: dict) -> set[tuple]:
    read = expectations(_Ctx(), SENSORS, angle, before, 60)  # type: ignore[arg-type]
    found = with_map(_Ctx(), SENSORS, mapped, read, 60)  # type: ignore[arg-type]
    return {(e.sensor, e.cm, e.open, e.slack_cm > 0) for e in found}


def test_in_an_open_junction_the_map_predicts_the_way_the_robot_came() -> None:
    # a left turn: the left sensor comes to look back, where it came from, 2 cells to a wall
    junction = {"front": 130.0, "left": 100.0, "right": 100.0}
    without = predicted(90, junction, {})
    assert without == {("front", 30.0, True, False), ("right", 30.0, True, False)}
    assert predicted(90, junction, {"left": (74.4, True)}) == without | {
        ("left", 74.4, False, True)
    }


def test_a_far_wall_the_map_knows_replaces_an_opening_the_readings_predict() -> None:
    # the front read 100 before a right turn: the left should read open; the map knows
    # the wall there is 104 cm off, which is more
    before = {"front": 100.0, "left": 9.0, "right": 100.0}
    assert ("left", 104.4, False, True) in predicted(-90, before, {"left": (104.4, True)})
    assert ("left", 30.0, True, False) not in predicted(-90, before, {"left": (104.4, True)})


def test_a_wall_read_before_the_turn_predicts_better_than_the_map() -> None:
    before = {"front": 15.0, "left": 9.0, "right": 100.0}
    assert predicted(-90, before, {"left": (44.4, True)}) == predicted(-90, before, {})


def test_a_near_map_wall_where_the_readings_saw_none_is_not_believed() -> None:
    """The front read open (100 cm) where the map has a wall 44 cm off: a misread made
    the map, or the robot is not where it believes; the readings are the fresher."""
    before = {"front": 100.0, "left": 9.0, "right": 100.0}
    assert predicted(-90, before, {"left": (44.4, True)}) == predicted(-90, before, {})


def test_an_opening_the_map_knows_is_predicted_where_nothing_else_is() -> None:
    junction = {"front": 130.0, "left": 100.0, "right": 100.0}
    assert ("left", 30.0, True, False) in predicted(90, junction, {"left": (44.4, False)})
    # where the readings predict an opening already, the map adds nothing
    assert predicted(90, junction, {"front": (44.4, False)}) == predicted(90, junction, {})


def test_a_map_wall_is_read_within_its_slack() -> None:
    far = Expect("left", 74.4, slack_cm=3.0 + 7.44)
    assert not far.wrong(74.4 + 12.0, 2.0) and far.wrong(74.4 + 13.0, 2.0)
    assert far.wrong(40.0, 2.0)  # a slipped turn: the sensor reads a corner
