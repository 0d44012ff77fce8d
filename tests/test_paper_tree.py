"""The paper's tree (trees/hill_climb.yaml) on the scripted mock: it backs off 5 cm at a
wall and turns 90 degrees toward the larger side distance, and stops when out."""

from __future__ import annotations

from pathlib import Path

import pytest
from mazebot.backends.mock import MockRobot

from mazebot.kinematics import Kinematics
from mazebot.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"


def wall(left: float, right: float) -> str:
    """A corridor ending in a wall 40 cm ahead; after the turn a short way out, then open space."""
    return f"""
segments:
  - sensors: {{front: {{start_cm: 40}}, left: {left}, right: {right}}}
  - sensors: {{front: 255, left: 12, right: 12}}
    ends_after_s: 1
  - sensors: {{}}
"""


def phase(trace_path: Path, node_type: str, occurrence: int = 0) -> tuple[list[float], list[float]]:
    """Wheel positions when the n-th node of a type started running and when it succeeded.

    A tick's wheel positions are those at the tick's time: nothing moves during a tick."""
    header, ticks, _ = read_trace(trace_path)
    index = [i for i, n in enumerate(header["nodes"]) if n[2] == node_type][occurrence]
    start = end = None
    for tick in ticks:
        status = tick["status"][index]
        if status == "R" and start is None:
            start = tick["wheels"]
        if status == "S" and start is not None:
            end = tick["wheels"]
            break
    assert start is not None and end is not None, f"{node_type} never ran to success"
    return start, end


@pytest.mark.parametrize(("left", "right", "turn"), [(40, 12, 90.0), (12, 40, -90.0)])
def test_at_a_wall_it_backs_off_5_cm_and_turns_toward_the_larger_side(
    make_tree, make_mock, run_tree, paper_robot, tmp_path, left, right, turn
) -> None:
    kin = Kinematics.of(paper_robot)
    robot: MockRobot = make_mock(wall(left, right))
    outcome = run_tree(make_tree(HILL_CLIMB), robot, trace=True)

    assert outcome.outcome == "escaped"
    assert outcome.turns == 1
    # It drove to 10 cm from the wall: at least 30 cm from a wall 40 cm ahead.
    drive_start, drive_end = phase(tmp_path / "trace.jsonl", "DriveUntil")
    assert kin.travelled_cm(*drive_end) - kin.travelled_cm(*drive_start) == pytest.approx(
        30, abs=0.6
    )
    # Back off 5 cm, by odometry.
    back_start, back_end = phase(tmp_path / "trace.jsonl", "DriveDistance")
    backed = kin.travelled_cm(*back_end) - kin.travelled_cm(*back_start)
    assert backed == pytest.approx(-5.0, abs=0.5)
    # Turn 90 degrees toward the larger distance: left is positive.
    occurrence = 0 if turn > 0 else 1  # the Fallback's first Turn goes left, the second right
    turn_start, turn_end = phase(tmp_path / "trace.jsonl", "Turn", occurrence)
    turned = kin.heading_change_deg(turn_end[0] - turn_start[0], turn_end[1] - turn_start[1])
    assert turned == pytest.approx(turn, abs=1.0)
    assert robot.pose()[2] == pytest.approx(turn, abs=1.0)
    # The recorded commands: forward, stop, backward, stop, spin the right way, stop.
    spins = [c for c in robot.commands if c.left_deg_s == -c.right_deg_s and c.left_deg_s != 0]
    assert spins and all((c.right_deg_s > 0) == (turn > 0) for c in spins)
    backwards = [c for c in robot.commands if c.left_deg_s < 0 and c.right_deg_s < 0]
    assert backwards and all(c.left_deg_s == c.right_deg_s for c in backwards)


def test_it_stops_the_motors_when_every_sensor_reads_open_space(
    make_tree, make_mock, run_tree
) -> None:
    robot: MockRobot = make_mock(wall(40, 12))
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert outcome.outcome == "escaped" and outcome.judged_by == "tree"
    last = robot.commands[-1]
    assert (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)
    assert all(robot.distance_cm(s) == 255.0 for s in robot.sensor_names)


def test_in_open_space_from_the_start_it_only_drives_clear(make_tree, make_mock, run_tree) -> None:
    robot: MockRobot = make_mock("segments:\n  - sensors: {}\n")
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert outcome.outcome == "escaped" and outcome.turns == 0
    moving = [c for c in robot.commands if c.left_deg_s or c.right_deg_s]
    assert moving and all(c.left_deg_s == c.right_deg_s > 0 for c in moving)
    # it climbs (forward) until the open space has lasted open_for_s, then drives clear_cm
    assert outcome.distance_cm == pytest.approx(0.3 * 15 + 15, abs=0.5)


def test_the_paper_scenario_escapes_after_six_turns(make_tree, paper_robot, run_tree) -> None:
    from mazebot.backends.mock import DEFAULT_SCENARIO, load_scenario

    robot = MockRobot(paper_robot, load_scenario(DEFAULT_SCENARIO, paper_robot.sensor_names))
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert (outcome.outcome, outcome.turns) == ("escaped", 6)
    assert robot.pose()[2] == pytest.approx(0.0, abs=3.0)  # R L L R L R: the start heading again


def test_a_wall_that_never_comes_fails_at_the_drive_timeout(make_tree, make_mock, run_tree) -> None:
    robot: MockRobot = make_mock("segments:\n  - sensors: {front: 100, left: 12, right: 12}\n")
    outcome = run_tree(make_tree(HILL_CLIMB), robot)
    assert outcome.outcome == "failed"
    assert "DriveUntil" in outcome.reason and "timed out" in outcome.reason
    assert outcome.time_s == pytest.approx(60.0, abs=0.1)
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)
