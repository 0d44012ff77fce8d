"""Checked turns and sensed walls in a cell, robust to what a 16 x 16 run meets.

Over a contest maze a run takes tens of thousands of readings, so misreads three or four
in a row, a turn slipped in a dead end (where every wall is at the same distance) and a
back turn that no sensor saw the far side of all happen. Each test scripts one of them on
the mock robot (segments of readings, each held while the robot turns so many degrees)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mazebot.backends.mock import MockRobot
from mazebot.behaviours.sweep import SWEEP_WINDOW_S, Sweep
from mazebot.behaviours.turn_predictions import Expect

from mazebot.kinematics import Kinematics
from mazebot.profile import RobotProfile


def heading(robot: MockRobot, profile: RobotProfile) -> float:
    return Kinematics.of(profile).heading_change_deg(*robot.wheel_positions())


def sweeps(robot: MockRobot, clockwise: bool = True) -> int:
    """Completion sweeps: turns on in the turn's direction after the first stop."""
    turning = [(c.left_deg_s > c.right_deg_s) == clockwise for c in robot.commands]
    moving = [c.left_deg_s != c.right_deg_s for c in robot.commands]
    on = [t and m for t, m in zip(turning, moving, strict=True)]
    starts = [i for i, now in enumerate(on) if now and (i == 0 or not on[i - 1])]
    return len(starts) - 1


def scenario(*segments: str) -> str:
    """Segments `READINGS / DEGREES` (the readings held while the robot turns that many
    degrees; the last held for good)."""
    parts = []
    for segment in segments:
        readings, _, degrees = segment.partition(" / ")
        ends = f"\n    ends_after_turn_deg: {degrees}" if degrees else ""
        parts.append(f"  - sensors: {{{readings}}}{ends}\n")
    return "segments:\n" + "".join(parts)


CELL = """
trees:
  Main:
    Sequence:
      - StartMap: {{size: 5x5, cell_cm: 30, start: "2,2", heading: north, goal: exit}}
{nodes}
"""


def cell_tree(*nodes: str) -> str:
    return CELL.format(nodes="".join(f"      - {node}\n" for node in nodes))


RIGHT_TURN = "TurnTo: {to: right, check: true}"
BEFORE = "front: 15, left: 9, right: 200 / 89.5"
"""Before a right turn in a corner: the wall ahead at 15 cm, the left one at 9."""
VALLEY = (
    "front: 200, left: {after_s: [[0, 17], [0.3, 15], [0.6, 15.1], [0.9, 15], [1.2, 18]]},"
    " right: 200 / 75"
)
"""Turning on, the wall that was ahead comes square on the left (15 cm) and falls away."""
SQUARE = "front: 200, left: {after_s: [[0, 18], [0.6, 15]]}, right: 200"


# -- SenseWalls: a 255 must agree with the distances read


@pytest.mark.parametrize(
    ("right", "wall"),
    [
        ("{after_s: [[0, 255], [0.2, 9.5], [0.3, 255], [0.5, 9.5]]}", True),  # 4 of 5 misread
        ("{after_s: [[0, 200], [0.2, 9.5], [0.3, 200], [0.5, 9.5]]}", False),  # a wall far off
        ("255", False),  # nothing in range: an opening down a long road
    ],
)
def test_sense_walls_does_not_take_misreads_of_nothing_over_a_wall_it_read(
    make_tree, make_mock, run_tree, right, wall
) -> None:
    # 255 is what a misread reads half the time: four of them in five readings outvote
    # the one distance, so SenseWalls reads on until the two kinds agree.
    robot = make_mock(scenario(f"front: 200, left: 9.5, right: {right}"))
    tree = cell_tree("SenseWalls", "WallAt: {side: right}")
    outcome = run_tree(make_tree(tree), robot)
    assert (outcome.outcome == "escaped") is wall, outcome.reason


# -- a check decides on readings that agree


def test_a_short_turn_whose_first_readings_misread_open_is_completed(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Short in a corner: the front still reads the wall that was ahead (16 cm) where it
    # should look down the open side, but most of its first half second after the turn
    # misreads far, so their median says open. Readings that split are no verdict: it
    # measures on, and the wall the front reads makes the turn short.
    front = "{after_s: [[0, 16], [0.1, 200], [0.4, 16]]}"
    robot = make_mock(
        scenario(BEFORE, f"front: {front}, left: 14, right: 200 / 20", VALLEY, SQUARE)
    )
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 1
    assert -heading(robot, paper_robot) > 110.0


def test_a_sensor_that_shows_a_turn_short_does_not_wait_for_a_split_one(
    make_tree, make_mock, run_tree
) -> None:
    # The front reads the wall that was ahead, so the turn is short whatever the left's
    # misreads say: the completion starts as soon as without them.
    times = []
    for left in ("14", "{after_s: [[0, 14], [0.1, 255], [0.4, 14]]}"):
        after = f"front: 16, left: {left}, right: 200 / 20"
        robot = make_mock(scenario(BEFORE, after, VALLEY, SQUARE))
        outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
        assert sweeps(robot) == 1
        times.append(outcome.time_s)
    assert times[1] == pytest.approx(times[0])


def test_three_misreads_in_a_row_after_a_full_turn_make_no_completion(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    left = "{after_s: [[0, 15], [0.1, 255], [0.4, 15]]}"  # 0.3 s of 255 in the first 0.5
    robot = make_mock(scenario(BEFORE, f"front: 200, left: {left}, right: 200"))
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=1.0)


def test_misreads_in_a_row_before_the_turn_do_not_make_its_prediction(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Most of the first half second before the turn the front misreads 255: its median
    # would say the way ahead is open, and the left, which looks there after the turn,
    # should read open. It measures on until the readings agree.
    front = "{after_s: [[0, 15], [0.1, 255], [0.4, 15]]}"
    before = f"front: {front}, left: 9, right: 200 / 89.5"
    robot = make_mock(scenario(before, "front: 200, left: 14, right: 200"))
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=1.0)


@pytest.mark.parametrize(("share", "waits"), [(0.67, False), (0.8, True)])
def test_misreads_before_the_turn_cost_time_only_beyond_the_share_that_must_agree(
    make_tree, make_mock, run_tree, share, waits
) -> None:
    # Two thirds of the readings agreeing make a median that is one of them: the cell
    # trees read on only when fewer do (agree_share: 0.67), not to the default's 0.8.
    times = []
    for front in ("15", "{after_s: [[0, 15], [0.1, 255], [0.25, 15]]}"):
        before = f"front: {front}, left: 9, right: 200 / 89.5"
        robot = make_mock(scenario(before, "front: 200, left: 14, right: 200"))
        turn = RIGHT_TURN.replace("check: true", f"check: true, agree_share: {share}")
        outcome = run_tree(make_tree(cell_tree(turn)), robot)
        assert sweeps(robot) == 0
        times.append(outcome.time_s)
    assert (times[1] > times[0] + 0.1) is waits


# -- a sweep in a dead end: the square must fit every sensor


def r_valley(left: str, degrees: str = "75") -> str:
    """Turning on, the right sensor's readings fall to 9 cm (square to a wall) and rise."""
    right = "{after_s: [[0, 11], [0.3, 9], [0.6, 9.1], [0.9, 9], [1.2, 11]]}"
    return f"front: 200, left: {left}, right: {right} / {degrees}"


SLIPPED_IN_A_DEAD_END = (
    "front: 10, left: 9, right: 9.5 / 179.5",
    "front: 14, left: 12, right: 12 / 30",
)
"""A back turn in a dead end that slipped: both side sensors read the corners (12 cm)."""
BACK_CHECKED = cell_tree("TurnTo: {to: back, check: true, sweep_deg: 180}")


@pytest.mark.parametrize("down_the_way", ["200", "255"])
def test_a_sweep_in_a_dead_end_passes_the_wall_the_other_sensors_deny(
    make_tree, make_mock, run_tree, paper_robot, down_the_way
) -> None:
    # A back turn in a dead end slipped: both side sensors read the corners (12 cm) where
    # each should read the other's wall (9 and 9.5). Sweeping on, the right sensor comes
    # square to the dead end's far wall first (9 cm): but there the left reads open where
    # its wall should be (a far wall, or nothing in range all along). The sweep goes on to
    # the wall that fits both.
    robot = make_mock(
        scenario(
            *SLIPPED_IN_A_DEAD_END,
            r_valley(down_the_way),  # the far wall: the left looks down the open way
            r_valley("9.5"),  # the right square to the wall the left one read
            "front: 200, left: 9.5, right: 9",
        )
    )
    outcome = run_tree(make_tree(BACK_CHECKED), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 1
    assert -heading(robot, paper_robot) > 180.0 + 30.0 + 75.0


def test_a_burst_of_nothing_in_range_does_not_deny_a_square(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # The same slipped back turn, but at the first square the left reads its wall, 9.5
    # cm, but for a burst of misreads of nothing in range (0.5 s, 30 degrees) just there:
    # the square fits, and the sweep ends at it rather than turning on past it.
    burst = "{after_s: [[0, 9.5], [0.35, 255], [0.85, 9.5]]}"
    robot = make_mock(
        scenario(*SLIPPED_IN_A_DEAD_END, r_valley(burst, "100"), "front: 200, left: 9.5, right: 9")
    )
    outcome = run_tree(make_tree(BACK_CHECKED), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 1
    assert 180.0 + 30.0 < -heading(robot, paper_robot) < 180.0 + 30.0 + 75.0


def test_a_square_fits_though_misreads_in_a_row_deny_it_for_a_while(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Short in a corner; sweeping on, the left comes square to the wall that was ahead,
    # and the front, which should look down the open side, misreads 5 cm for 0.25 s there.
    # One median of the front's near the square that reads open is enough: it fits.
    front = "{after_s: [[0, 200], [0.55, 5], [0.8, 200]]}"
    valley = VALLEY.replace("front: 200", f"front: {front}")
    robot = make_mock(scenario(BEFORE, "front: 200, left: 40, right: 200 / 20", valley, SQUARE))
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 1
    assert 110.0 < -heading(robot, paper_robot) < 160.0


def test_a_square_fits_when_the_other_sensors_read_roughly_as_predicted() -> None:
    wall, opening = Expect("left", 9.5), Expect("front", 30.0, open=True)
    assert wall.roughly(12.0) and wall.roughly(4.5) and not wall.roughly(16.0)
    assert Expect("left", 40.0).roughly(58.0) and not Expect("left", 40.0).roughly(16.0)
    assert opening.roughly(200.0) and opening.roughly(15.0) and not opening.roughly(14.0)


# -- a back turn into a road the map knows open


SENSE_AND_BACK = (
    "SenseWalls",  # facing north: the way north is open
    "TurnTo: {to: back}",  # facing south
    "TurnTo: {to: back, check: true, sweep_deg: 180}",  # to face north again: open ahead
)


@pytest.mark.parametrize(("check", "completions"), [("true", 1), ("false", 0)])
def test_a_back_turn_toward_a_known_opening_is_checked_by_the_front(
    make_tree, make_mock, run_tree, paper_robot, check, completions
) -> None:
    # The back turn slipped at 45 degrees in a dead end: each side sensor reads a corner
    # within the tolerance of the wall it should read; only the front, which no sensor
    # looked along before the turn, shows it: the map says the way is open, and the front
    # reads a corner. (An unchecked back turn is the wheels' 180 degrees.)
    left = "{after_s: [[0, 11], [0.3, 9.5], [0.6, 9.6], [0.9, 9.5], [1.2, 11]]}"
    robot = make_mock(
        scenario(
            "front: 200, left: 9, right: 9.5 / 179.5",
            "front: 10, left: 9.5, right: 9 / 179.5",
            "front: 14, left: 10.8, right: 11.2 / 30",
            f"front: 200, left: {left}, right: 9.5 / 75",
            "front: 200, left: 9.5, right: 9.5",
        )
    )
    nodes = [*SENSE_AND_BACK]
    nodes[2] = nodes[2].replace("check: true", f"check: {check}")
    outcome = run_tree(make_tree(cell_tree(*nodes)), robot)
    assert outcome.turns == 2
    assert sweeps(robot) == 1 + completions  # the second back turn is a start too


# -- a stretch at the predicted wall ends the sweep


def test_a_sweep_ends_at_the_stretch_of_the_predicted_wall(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Before the right turn the wall ahead is a cell away (40 cm): after it the left
    # should read it at 39. Short, the left reads the near corner; turning on it reads
    # 39 for 40 degrees (a flat wall, no valley) and then nothing. The sweep ends there
    # and turns back to the middle of the stretch, not on to its limit first.
    robot = make_mock(
        scenario(
            "front: 40, left: 9, right: 200 / 89.5",
            "front: 200, left: 12, right: 200 / 20",
            "front: 200, left: 39, right: 200 / 40",
            "front: 200, left: 200, right: 200 / 15",
            "front: 200, left: 39, right: 200",
        )
    )
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert 110.0 < -heading(robot, paper_robot) < 145.0
    assert outcome.time_s < 6.0


# -- a sweep's valley is not ended by misreads in a row


@given(st.floats(-40, 40), st.integers(-8, 6), st.sampled_from([255.0, 60.0, 120.0]))
def test_two_misreads_in_a_row_in_a_valley_do_not_end_it(square, at, misread) -> None:
    """A flat wall 9.5 cm off read every 6 degrees and held two ticks (60 deg/s, a tick of
    0.05 s, 10 readings a second), as a sweep's readings are; two readings in a row misread
    (four ticks, so up to four medians of five), from the `at`th reading past square.
    Taken for the wall's readings they end the valley there (up to 37 degrees short); held
    over, they cost a few."""
    sweep = Sweep(SWEEP_WINDOW_S, 9.5, 2.0 + 9.5 * 0.03, 0.0)
    for i in range(80):
        k = i // 2  # the reading held this tick, taken 6 k degrees after the sweep began
        off = max(0.0, abs(60 - 6 * k) - 10)
        reading = misread if at <= k - 10 < at + 2 else 9.5 / math.cos(math.radians(off))
        sweep.add(i * 0.05, square + 60 - 3 * i, reading)
        if sweep.found is not None:
            break
    assert sweep.found == pytest.approx(square, abs=12.0)


# -- in an open junction the map checks the turn: the way the robot came is known

JUNCTION = """
trees:
  Main:
    Sequence:
      - StartMap: {size: 5x5, cell_cm: 30, start: "2,0", heading: south, goal: exit}
      - SenseWalls                     # a dead end: walls south, east and west
      - TurnTo: {to: back}
      - DriveCells: {cells: 1}         # north to (2, 1), a junction open on every side
      - SenseWalls
      - TurnTo: {to: left, check: true}  # west: the left sensor looks back south
"""
OPENING = "{start_cm: 9, per_cm: 30}"
"""A side wall that ends as the robot drives out of the dead end."""
COME_NORTH = (
    "front: 9, left: 9, right: 9 / 179.5",
    f"front: 200, left: {OPENING}, right: {OPENING} / 89.5",
)
"""Facing the dead end's south wall, turning back, and driving north into the junction,
where nothing is within sight before the left turn."""
FAR_WALL_VALLEY = "{after_s: [[0, 46], [0.5, 41], [1.0, 40], [1.5, 41], [2.0, 46]]}"
"""The left sensor sweeping on across the wall the map knows behind, 39.4 cm off."""


@pytest.mark.parametrize(
    ("after_turn", "completions"),
    [
        ("front: 200, left: 20, right: 200 / 20", 1),  # short: the left reads a corner
        ("front: 200, left: 40, right: 200", 0),  # turned: it reads the dead end's wall
    ],
)
def test_a_turn_in_an_open_junction_is_checked_by_the_walls_the_map_knows(
    make_tree, make_mock, run_tree, paper_robot, after_turn, completions
) -> None:
    # Before the turn every sensor reads open, so the readings predict nothing a slip
    # would break; the map knows the dead end behind, walled on both sides, whose south
    # wall the left sensor should read after the turn (44.4 cm from the axle, 39.4 from
    # it). Short, it reads 20: the completion sweeps on, slowly, and squares on the wall.
    valley = FAR_WALL_VALLEY
    robot = make_mock(
        scenario(
            *COME_NORTH,
            after_turn,
            f"front: 200, left: {valley}, right: 200 / 40",
            "front: 200, left: 40, right: 200",
        )
    )
    outcome = run_tree(make_tree(JUNCTION), robot)
    assert outcome.turns == 2, outcome.reason
    assert sweeps(robot, clockwise=False) == completions  # the back turn is clockwise
    turned = heading(robot, paper_robot) + 180.0
    assert turned == pytest.approx(90.0, abs=1.0) if not completions else turned > 105.0
