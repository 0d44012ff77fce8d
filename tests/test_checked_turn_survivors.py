"""Checked turns on the mock robot: written for the survivors of a mutation run of
behaviours/checked_turns.py (mut22 in docs/testing.md)."""

from __future__ import annotations

import pytest
from mazebot.backends.mock import MockRobot
from test_cell_checks import (
    BEFORE,
    COME_NORTH,
    FAR_WALL_VALLEY,
    JUNCTION,
    RIGHT_TURN,
    SQUARE,
    VALLEY,
    cell_tree,
    heading,
    scenario,
    sweeps,
)

from mazebot.kinematics import Kinematics
from mazebot.profile import RobotProfile


def turn_rates(robot: MockRobot, profile: RobotProfile) -> list[float]:
    """The turn rate (deg/s, CCW positive) of every command the robot was given."""
    kinematics = Kinematics.of(profile)
    return [
        round(kinematics.heading_change_deg(c.left_deg_s, c.right_deg_s), 6) for c in robot.commands
    ]


def test_a_completion_sweeps_for_a_wall_only_the_map_knows_at_a_third_of_the_rate(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # The left turn in the open junction fell short (the left sensor reads a corner, 20
    # cm, where the map's wall behind is 39.4 cm off): square to a far wall for a few
    # degrees only, it is swept at 60 / 3 deg/s; a wall read before the turn at the full
    # 60 (a right turn short in a corner: it sweeps on clockwise). The turns back to square
    # are at the full rate either way.
    valley = FAR_WALL_VALLEY
    robot = make_mock(
        scenario(
            *COME_NORTH,
            "front: 200, left: 20, right: 200 / 20",
            f"front: 200, left: {valley}, right: 200 / 40",
            "front: 200, left: 40, right: 200",
        )
    )
    assert run_tree(make_tree(JUNCTION), robot).turns == 2
    rates = turn_rates(robot, paper_robot)
    assert rates.count(20.0) > 5 and 60.0 not in rates  # the sweep on, counter-clockwise
    assert -60.0 in rates  # and back to square

    robot = make_mock(scenario(BEFORE, "front: 16, left: 14, right: 200 / 20", VALLEY, SQUARE))
    assert run_tree(make_tree(cell_tree("TurnTo: {to: right, check: true}")), robot).turns == 1
    rates = turn_rates(robot, paper_robot)
    assert rates.count(-60.0) > 5 and -20.0 not in rates  # the sweep on, clockwise
    assert 60.0 in rates  # and back to square


def test_a_completion_turns_in_place(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(scenario(BEFORE, "front: 16, left: 14, right: 200 / 20", VALLEY, SQUARE))
    assert run_tree(make_tree(cell_tree("TurnTo: {to: right, check: true}")), robot).turns == 1
    assert all(c.left_deg_s == -c.right_deg_s for c in robot.commands)


def test_a_slip_that_only_an_opening_shows_is_completed_on_the_wall_the_map_knows(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # In the open junction the left turn fell short: the left sensor still reads about
    # the map's wall behind (40 cm, within its slack), but the front, which should look
    # down the open way, reads a corner (20 cm). No wall is wrong: the completion squares
    # to the wall the map knows, the only wall predicted.
    valley = FAR_WALL_VALLEY
    robot = make_mock(
        scenario(
            *COME_NORTH,
            "front: 20, left: 40, right: 200 / 20",
            f"front: 200, left: {valley}, right: 200 / 40",
            "front: 200, left: 40, right: 200",
        )
    )
    outcome = run_tree(make_tree(JUNCTION), robot)
    assert outcome.turns == 2, outcome.reason
    assert sweeps(robot, clockwise=False) == 1
    assert heading(robot, paper_robot) + 180.0 > 105.0


def test_a_sweep_that_finds_no_square_is_swept_once_more(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Short in a corner; the first completion sweeps its 120 degrees and the left never
    # comes square to the wall (it slipped too): a second sweep finds it, 130 degrees on.
    robot = make_mock(
        scenario(
            BEFORE,
            "front: 16, left: 20, right: 200 / 20",
            "front: 200, left: 30, right: 200 / 110",
            VALLEY,
            SQUARE,
        )
    )
    assert run_tree(make_tree(cell_tree(RIGHT_TURN)), robot).turns == 1
    assert sweeps(robot) == 2
    assert -heading(robot, paper_robot) > 90.0 + 130.0


def test_a_square_where_an_opening_is_predicted_but_a_wall_read_is_passed(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Short in a corner; sweeping on, the left comes square to a wall 15 cm off, but there
    # the front, which should look down the open side, reads a wall 10 cm off all along:
    # the square is not the one predicted, and the sweep goes on to the one that fits.
    first = VALLEY.replace("front: 200", "front: 10")
    robot = make_mock(
        scenario(
            BEFORE,
            "front: 16, left: 20, right: 200 / 20",
            first,
            VALLEY,
            "front: 200, left: 15, right: 200",
        )
    )
    turn = RIGHT_TURN.replace("check: true", "check: true, sweep_deg: 180")
    assert run_tree(make_tree(cell_tree(turn)), robot).turns == 1
    assert sweeps(robot) == 1
    assert -heading(robot, paper_robot) > 90.0 + 20.0 + 75.0


def test_a_check_whose_readings_stay_split_decides_after_three_settles(
    make_tree, make_mock, run_tree
) -> None:
    # After the turn the left reads nothing in range two readings in five: split, so it
    # measures on, but no longer than 3 x settle_s (1.5 s); the median is the wall.
    pattern = [14, 14, 255, 14, 255]
    split = ", ".join(f"[{t / 10:.1f}, {pattern[t % 5]}]" for t in range(150))
    robot = make_mock(scenario(BEFORE, f"front: 200, left: {{after_s: [{split}]}}, right: 200"))
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    plain = make_mock(scenario(BEFORE, "front: 200, left: 14, right: 200"))
    assert outcome.time_s < run_tree(make_tree(cell_tree(RIGHT_TURN)), plain).time_s + 1.5


def test_a_turn_by_an_angle_that_is_no_quarter_turn_is_the_wheels_alone(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # TurnChecked's doc: other angles than multiples of 90 are turned by the wheels alone.
    # (Found by mut22: the nominal angle nan failed `abs(off) >= 1.0`, so every sensor was
    # predicted to read every wall, and the turn was 'completed'; fixed in 3c77ef9.)
    robot = make_mock(scenario("front: 15, left: 9, right: 200"))
    outcome = run_tree(make_tree("trees:\n  Main:\n    TurnChecked: {angle_deg: -45}\n"), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    assert heading(robot, paper_robot) == pytest.approx(-45.0, abs=1.0)


def test_a_check_measures_for_settle_s_before_the_turn_wherever_the_clock_is(
    make_tree, make_mock, run_tree
) -> None:
    # The same checked right turn at the start of a run and after a back turn of 3 s or
    # so: it costs the same time over the unchecked turn (measuring before and after it).
    back = "front: 15, left: 9, right: 15 / 179.5"
    turn = ("front: 15, left: 9, right: 200 / 89.5", "front: 200, left: 14, right: 200")
    unchecked = RIGHT_TURN.replace("check: true", "check: false")

    def cost(*first: str) -> float:
        times = []
        for node in (RIGHT_TURN, unchecked):
            robot = make_mock(scenario(*first, *turn))
            nodes = ["TurnTo: {to: back}"] if first else []
            times.append(run_tree(make_tree(cell_tree(*nodes, node)), robot).time_s)
        return times[0] - times[1]

    assert cost(back) == pytest.approx(cost(), abs=0.06)
    assert cost() > 2 * 0.5 - 0.06


def test_one_misread_after_the_turn_does_not_make_the_check_measure_on(
    make_tree, make_mock, run_tree
) -> None:
    # One reading in ten wrong is no split: the check decides after settle_s as without it.
    times = []
    for left in ("14", "{after_s: [[0, 14], [0.2, 255], [0.25, 14]]}"):
        robot = make_mock(scenario(BEFORE, f"front: 200, left: {left}, right: 200"))
        outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
        assert sweeps(robot) == 0
        times.append(outcome.time_s)
    assert times[1] == pytest.approx(times[0])


def test_a_turn_checked_whose_walls_all_go_out_of_sight_is_not_checked(
    make_tree, make_mock, run_tree
) -> None:
    # A right turn with only the left wall near: after it no sensor looks at that wall,
    # and TurnChecked does not turn back to it (undo is for TurnTo): no check, as quick as
    # a turn with no wall near.
    times = []
    for left in ("9", "200"):
        robot = make_mock(scenario(f"front: 200, left: {left}, right: 200 / 89.5", "front: 200"))
        node = "trees:\n  Main:\n    TurnChecked: {angle_deg: -90}\n"
        times.append(run_tree(make_tree(node), robot).time_s)
    assert times[0] == pytest.approx(times[1])


def test_a_turn_the_sensors_keep_finding_short_is_completed_three_times_and_no_more(
    make_tree, make_mock, run_tree
) -> None:
    # After the turn the front reads a wall 16 cm off where it should look down the open
    # side, whatever the heading: each completion falls short again, and after the third
    # the robot drives on as square as the sensors could make it.
    robot = make_mock(scenario(BEFORE, "front: 16, left: 14, right: 200"))
    assert run_tree(make_tree(cell_tree(RIGHT_TURN)), robot).turns == 1
    assert sweeps(robot) == 3


def test_two_sweeps_that_find_no_square_leave_the_turn_to_the_wheels(
    make_tree, make_mock, run_tree, paper_robot
) -> None:
    # Short in a corner, and the left never reads the wall it should (20 cm, not 14):
    # two sweeps find no square, so the robot turns back to the wheels' quarter turn.
    robot = make_mock(scenario(BEFORE, "front: 16, left: 20, right: 200"))
    assert run_tree(make_tree(cell_tree(RIGHT_TURN)), robot).turns == 1
    assert sweeps(robot) == 2
    assert heading(robot, paper_robot) == pytest.approx(-90.0, abs=1.0)


def test_a_turn_checked_with_walls_only_to_predict_is_checked(
    make_tree, make_mock, run_tree
) -> None:
    # In a dead end every sensor comes to look at a wall after a right turn: it is checked
    # (measured after the turn) as one with an opening to predict is.
    times = []
    for right in ("9", "200"):
        before = f"front: 15, left: 9, right: {right} / 89.5"
        robot = make_mock(scenario(before, f"front: {right}, left: 14, right: 200"))
        node = "trees:\n  Main:\n    TurnChecked: {angle_deg: -90}\n"
        times.append(run_tree(make_tree(node), robot).time_s)
    assert times[0] == pytest.approx(times[1])


def test_misreads_exactly_the_share_that_may_disagree_cost_no_time(
    make_tree, make_mock, run_tree
) -> None:
    # Measuring 0.4 s before the turn takes ten readings; two of them misread (0.1 s of
    # 255): eight agree, the 80 % that must, so it decides as soon as without them.
    times = []
    for front in ("15", "{after_s: [[0, 15], [0.1, 255], [0.2, 15]]}"):
        before = f"front: {front}, left: 9, right: 200 / 89.5"
        robot = make_mock(scenario(before, "front: 200, left: 14, right: 200"))
        turn = RIGHT_TURN.replace("check: true", "check: true, settle_s: 0.4")
        outcome = run_tree(make_tree(cell_tree(turn)), robot)
        assert sweeps(robot) == 0
        times.append(outcome.time_s)
    assert times[1] == pytest.approx(times[0])


def test_a_turn_short_by_exactly_the_share_that_settles_it_is_completed_at_once(
    make_tree, make_mock, run_tree
) -> None:
    # Measuring 0.45 s after the turn (ten readings), the left reads a corner (20 cm, not
    # 14) in eight: the 80 % that settle it, so the completion starts as soon as when it
    # reads the corner in all ten, without measuring on.
    times = []
    for left in ("20", "{after_s: [[0, 14], [0.2, 20]]}"):
        robot = make_mock(scenario(BEFORE, f"front: 200, left: {left}, right: 200"))
        turn = RIGHT_TURN.replace("check: true", "check: true, settle_s: 0.45")
        outcome = run_tree(make_tree(cell_tree(turn)), robot)
        assert outcome.turns == 1
        assert sweeps(robot) == 2  # each time two sweeps find no square: the wheels have it
        times.append(outcome.time_s)
    assert times[1] == pytest.approx(times[0])


def test_readings_split_before_the_turn_are_measured_for_three_settles_at_most(
    make_tree, make_mock, run_tree
) -> None:
    # Before the turn the front reads nothing in range two readings in five: fewer than
    # the 80 % that must agree, so it measures on, but no longer than 3 x settle_s.
    pattern = [15, 15, 255, 15, 255]
    split = ", ".join(f"[{t / 10:.1f}, {pattern[t % 5]}]" for t in range(150))
    before = f"front: {{after_s: [{split}]}}, left: 9, right: 200 / 89.5"
    robot = make_mock(scenario(before, "front: 200, left: 14, right: 200"))
    outcome = run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert outcome.turns == 1
    assert sweeps(robot) == 0
    plain = make_mock(scenario(BEFORE, "front: 200, left: 14, right: 200"))
    assert outcome.time_s < run_tree(make_tree(cell_tree(RIGHT_TURN)), plain).time_s + 1.5


class KnowsTheTruth(MockRobot):
    """A mock robot that knows what each sensor should have read (a second scenario, driven
    by the same commands), and records each misread a node says it decided on, as the
    simulator's referee does."""

    def __init__(self, reads: MockRobot, truly: MockRobot) -> None:
        self.__dict__.update(reads.__dict__)
        self.truly = truly
        self.told: list[tuple[str, float, float, str]] = []

    def _command(self, left_deg_s: float, right_deg_s: float) -> None:
        super()._command(left_deg_s, right_deg_s)
        self.truly._command(left_deg_s, right_deg_s)

    def advance(self, until_s: float) -> None:
        super().advance(until_s)
        self.truly.advance(until_s)

    def true_distance_cm(self, sensor: str) -> float | None:
        return self.truly.distance_cm(sensor)

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        self.told.append((sensor, read_cm, true_cm, node))


TRULY_TURNED = "front: 200, left: 15, right: 200"
"""After the right turn in the corner: the wall that was ahead, square on the left."""


@pytest.mark.parametrize(
    ("tree", "node"),
    [
        (cell_tree(RIGHT_TURN), "TurnTo"),
        ("trees:\n  Main:\n    TurnChecked: {angle_deg: -90}\n", "Main"),  # the tree names it
    ],
)
def test_a_misread_that_makes_a_turn_short_is_reported_naming_the_check(
    make_tree, make_mock, run_tree, tree, node
) -> None:
    # A right turn in a corner falls short and is completed; the completion's check reads
    # the left at 18 cm in its first half second where truly it reads 15, square to the
    # wall that was ahead: that reading decides the completion short, and the check tells
    # the backend which sensor misled which node, as a referee needs to name a cause.
    reads = make_mock(scenario(BEFORE, "front: 200, left: 40, right: 200 / 20", VALLEY, SQUARE))
    robot = KnowsTheTruth(reads, make_mock(scenario(BEFORE, TRULY_TURNED)))
    run_tree(make_tree(tree), robot)
    assert ("left", 18.0, 15.0, node) in robot.told


def test_a_misread_that_ends_a_sweep_is_reported_naming_the_check(
    make_tree, make_mock, run_tree
) -> None:
    # Sweeping on after the short turn, the left's valley is truly at 15 cm all along the
    # sweep's first 75 degrees: the sweep ends where its readings rise out of the valley,
    # but truly it would not have: the misreads that ended it are reported.
    reads = make_mock(scenario(BEFORE, "front: 200, left: 40, right: 200 / 20", VALLEY, SQUARE))
    truly = make_mock(
        scenario(
            BEFORE, "front: 200, left: 40, right: 200 / 20", "front: 200, left: 15, right: 200"
        )
    )
    robot = KnowsTheTruth(reads, truly)
    run_tree(make_tree(cell_tree(RIGHT_TURN)), robot)
    assert any(node == "TurnTo" and read > true for _, read, true, node in robot.told)
