"""Moves by odometry on the mock: the speed near the target, what "done" means, small
turns, one command per drive, and no stray command when a finished action is halted."""

from __future__ import annotations

import pytest

from mazebot.kinematics import Kinematics

OPEN = "segments:\n  - sensors: {}\n"
HOLD = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}"


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def forward_speeds(robot, paper_robot) -> list[float]:
    """The commanded forward speeds in cm/s, stops left out."""
    kinematics = Kinematics.of(paper_robot)
    return [
        kinematics.travelled_cm(c.left_deg_s, c.right_deg_s)
        for c in robot.commands
        if c.left_deg_s or c.right_deg_s
    ]


@pytest.mark.parametrize(("cruise", "slowest"), [(1.0, 0.5), (10.0, 1.0)])
def test_near_the_target_the_speed_falls_to_a_floor_never_above_cruise(
    make_tree, make_mock, run_tree, paper_robot, cruise, slowest
) -> None:
    # the floor is a tenth of the cruising speed, and never below 0.5 cm/s
    robot = make_mock(OPEN)
    body = f"DriveDistance: {{distance_cm: 3, speed_cm_s: {cruise}}}"
    outcome = run_tree(make_tree(tree(body)), robot)
    assert outcome.outcome == "escaped"
    speeds = forward_speeds(robot, paper_robot)
    assert max(speeds) == pytest.approx(cruise)
    assert min(speeds) == pytest.approx(slowest)
    assert outcome.distance_cm == pytest.approx(3.0, abs=0.1)


@pytest.mark.parametrize("angle", [1.0, 0.5, -1.0])
def test_a_turn_of_a_degree_completes(make_tree, make_mock, run_tree, angle) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree(f"Turn: {{angle_deg: {angle}}}")), robot)
    assert (outcome.outcome, outcome.turns) == ("escaped", 1)
    assert outcome.time_s < 1.0
    assert robot.pose()[2] == pytest.approx(angle, abs=0.25)  # the slowest: 4.5 deg/s a tick


@pytest.mark.parametrize("action", ["DriveDistance: {distance_cm: 0.1}", "Turn: {angle_deg: -0.1}"])
def test_a_move_within_the_tolerance_is_done_without_moving(
    make_tree, make_mock, run_tree, action
) -> None:
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree(action)), robot)
    assert (outcome.outcome, outcome.ticks) == ("escaped", 1)  # 0.1 is close enough
    assert all(c.left_deg_s == c.right_deg_s == 0.0 for c in robot.commands)


def test_drive_until_sends_its_drive_command_once(make_tree, make_mock, run_tree) -> None:
    robot = make_mock("segments:\n  - sensors: {front: {start_cm: 40}}\n")
    outcome = run_tree(make_tree(tree("DriveUntil: {below_cm: 20, speed_cm_s: 10}")), robot)
    assert outcome.outcome == "escaped" and outcome.ticks > 30
    moving = [c for c in robot.commands if c.left_deg_s or c.right_deg_s]
    assert len(moving) == 1 and moving[0].time_s == 0.0  # one request, not one a tick


@pytest.mark.parametrize(
    "action",
    ["Turn: {angle_deg: 10}", "DriveDistance: {distance_cm: 2}", "DriveUntil: {below_cm: 300}"],
)
def test_halting_a_finished_action_sends_no_command(make_tree, make_mock, run_tree, action) -> None:
    robot = make_mock("segments:\n  - sensors: {front: 100}\n")
    body = f"Sequence:\n  - {action}\n  - {HOLD}"
    outcome = run_tree(make_tree(tree(body)), robot, tick_s=0.25, time_limit_s=2.0)
    assert outcome.outcome == "timeout"
    at_the_end = [(c.left_deg_s, c.right_deg_s) for c in robot.commands if c.time_s == 2.0]
    assert at_the_end == [(0.0, 0.0)]  # the runner's stop, and nothing from the halt
