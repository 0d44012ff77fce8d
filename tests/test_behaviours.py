"""Each node of the library on the scripted mock: non-blocking, on target by odometry,
bounded by its own timeout in backend time, and the motors stopped when it ends."""

from __future__ import annotations

import pytest

from mazebot.kinematics import Kinematics

OPEN = "segments:\n  - sensors: {}\n"
WALL_AHEAD = "segments:\n  - sensors: {front: {start_cm: 40}, left: 30, right: 20}\n"


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def stopped(robot) -> bool:
    last = robot.commands[-1]
    return (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)


def test_drive_until_stops_below_the_threshold(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(WALL_AHEAD)
    outcome = run_tree(make_tree(tree("DriveUntil: {below_cm: 15, speed_cm_s: 10}")), robot)
    assert outcome.outcome == "escaped"  # the root succeeded
    assert robot.distance_cm("front") == pytest.approx(15, abs=0.6)
    assert outcome.time_s == pytest.approx(2.5, abs=0.06)  # 25 cm at 10 cm/s, non-blocking ticks
    assert outcome.ticks > 40
    assert stopped(robot)


def test_drive_until_fails_at_its_own_timeout_in_backend_time(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree("DriveUntil: {below_cm: 15, timeout_s: 4}")), robot)
    assert outcome.outcome == "failed"
    assert outcome.time_s == pytest.approx(4.0, abs=0.06)
    assert stopped(robot)


@pytest.mark.parametrize("distance", [20.0, -5.0, "-100 mm"])
def test_drive_distance_by_odometry(make_tree, make_mock, run_tree, paper_robot, distance) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree(f"DriveDistance: {{distance_cm: {distance!r}}}")), robot)
    target = -10.0 if isinstance(distance, str) else distance
    assert outcome.outcome == "escaped"
    assert Kinematics.of(paper_robot).travelled_cm(*robot.wheel_positions()) == pytest.approx(
        target, abs=0.5
    )
    assert robot.pose()[2] == pytest.approx(0.0, abs=0.01)
    assert stopped(robot)


def test_drive_distance_times_out(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree("DriveDistance: {distance_cm: 50, timeout_s: 1}")), robot)
    assert outcome.outcome == "failed" and "timed out after 1 s" in outcome.reason
    assert outcome.distance_cm == pytest.approx(10.0, abs=0.6)
    assert stopped(robot)


@pytest.mark.parametrize("angle", [90.0, -90.0, 180.0, 30.0])
def test_turn_by_odometry(make_tree, make_mock, run_tree, angle) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree(f"Turn: {{angle_deg: {angle}}}")), robot)
    assert outcome.outcome == "escaped" and outcome.turns == 1
    heading = robot.pose()[2]
    assert heading == pytest.approx(angle, abs=1.0) or abs(heading) == pytest.approx(
        180, abs=1.0
    ) == abs(angle)
    x, y, _ = robot.pose()
    assert abs(x) < 0.01 and abs(y) < 0.01  # in place
    assert stopped(robot)


def test_stop_stops(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(OPEN)
    run_tree(make_tree(tree("Stop")), robot)
    assert len(robot.commands) >= 1 and stopped(robot)


@pytest.mark.parametrize(
    ("node", "succeeds"),
    [
        ("SensorBelow: {sensor: right, cm: 25}", True),
        ("SensorBelow: {sensor: left, cm: 25}", False),
        ("SensorAbove: {sensor: left, cm: 25}", True),
        ("SensorAbove: {sensor: front, cm: 40}", False),
        ("SensorGreater: {sensor: left, other: right}", True),
        ("SensorGreater: {sensor: right, other: left}", False),
        ("SensorGreater: {sensor: left, other: right, margin_cm: 10}", False),
        ("SensorGreater: {sensor: left, other: right, margin_cm: 9}", True),
        ("OutOfMaze", False),
    ],
)
def test_conditions(make_tree, make_mock, run_tree, node, succeeds) -> None:
    outcome = run_tree(make_tree(tree(node)), make_mock(WALL_AHEAD))
    assert outcome.outcome == ("escaped" if succeeds else "failed")
    assert outcome.ticks == 1


def test_out_of_maze_when_every_sensor_reads_open_space(make_tree, make_mock, run_tree) -> None:
    assert run_tree(make_tree(tree("OutOfMaze")), make_mock(OPEN)).outcome == "escaped"
    almost = "segments:\n  - sensors: {left: 254}\n"
    assert run_tree(make_tree(tree("OutOfMaze")), make_mock(almost)).outcome == "failed"


def test_read_sensor_feeds_a_port_through_the_blackboard(make_tree, make_mock, run_tree) -> None:
    body = """
Sequence:
  - ReadSensor: {sensor: left, value: {side_cm}}
  - DriveUntil: {below_cm: {side_cm}}
"""
    robot = make_mock(WALL_AHEAD)
    assert run_tree(make_tree(tree(body)), robot).outcome == "escaped"
    assert robot.distance_cm("front") == pytest.approx(30.0, abs=0.6)  # stopped at the left reading


def test_an_interrupted_action_stops_the_motors(make_tree, make_mock, run_tree) -> None:
    body = """
ReactiveSequence:
  - SensorAbove: {sensor: front, cm: 20}
  - DriveUntil: {below_cm: 5}
"""
    robot = make_mock(WALL_AHEAD)
    outcome = run_tree(make_tree(tree(body)), robot)
    assert outcome.outcome == "failed"  # the guard failed at 20 cm and halted the drive
    assert robot.distance_cm("front") == pytest.approx(20.0, abs=0.6)
    assert stopped(robot)
    stops = [c for c in robot.commands if c.left_deg_s == c.right_deg_s == 0]
    assert stops[0].time_s == pytest.approx(2.0, abs=0.06)
