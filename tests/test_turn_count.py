"""`turns` counts the Turn actions that completed: not one that timed out or was halted."""

from __future__ import annotations

import pytest

OPEN = "segments:\n  - sensors: {}\n"


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def test_completed_turns_count_one_each(make_tree, make_mock, run_tree) -> None:
    body = """
Sequence:
  - Turn: {angle_deg: 90}
  - Turn: {angle_deg: -45}
  - Turn: {angle_deg: 180}
"""
    outcome = run_tree(make_tree(tree(body)), make_mock(OPEN))
    assert (outcome.outcome, outcome.turns) == ("escaped", 3)


def test_a_turn_that_times_out_is_no_turn(make_tree, make_mock, run_tree) -> None:
    # 90 degrees at 45 deg/s takes 2 s; it gives up after 1 s, half way round
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(tree("Turn: {angle_deg: 90, timeout_s: 1}")), robot)
    assert (outcome.outcome, outcome.turns) == ("failed", 0)
    assert "timed out after 1 s" in outcome.reason
    assert robot.pose()[2] == pytest.approx(45.0, abs=1.0)


def test_a_turn_halted_by_its_parent_is_no_turn(make_tree, make_mock, run_tree) -> None:
    body = """
Parallel:
  success_count: 1
  children:
    - Turn: {angle_deg: 90}
    - RetryUntilSuccessful: {num_attempts: -1, child: {SensorBelow: {sensor: front, cm: 10}}}
"""
    robot = make_mock("segments:\n  - sensors: {front: {after_s: [[0, 100], [1, 5]]}}\n")
    outcome = run_tree(make_tree(tree(body)), robot, tick_s=0.25)
    # the wall shows up after 1 s: the second branch succeeds and halts the turn half way
    assert (outcome.outcome, outcome.time_s) == ("escaped", 1.0)
    assert outcome.turns == 0
    assert robot.pose()[2] == pytest.approx(45.0, abs=0.01)


def test_turns_failing_inside_a_retry_are_not_counted(make_tree, make_mock, run_tree) -> None:
    body = """
Sequence:
  - RetryUntilSuccessful:
      num_attempts: 3
      child:
        Turn: {angle_deg: 90, speed_deg_s: 30, timeout_s: 1}
  - Turn: {angle_deg: 10}
"""
    outcome = run_tree(make_tree(tree(body)), make_mock(OPEN))
    # three tries of 1 s at 30 deg/s (each gives up), then the retry fails
    assert (outcome.outcome, outcome.turns) == ("failed", 0)
