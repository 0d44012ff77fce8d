"""Thresholds at their boundary, with exact readings: "below 10 cm" is 9.9, never 10.0.

The conditions and DriveUntil run on the mock through the real Runner; readings and
thresholds are halves of a centimetre (exact in binary), so `<` against `<=`, or a
threshold moved by 0.5 cm, changes an outcome. The paper's tree (trees/hill_climb.yaml)
is checked the same way for its stop_cm (10) and backoff_cm (5).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from mazebot.backends.mock import Constant, MockRobot, Scenario, Segment

from mazebot.compiler import compile_tree
from mazebot.kinematics import Kinematics
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile
from mazebot.runner import Runner
from mazebot.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"

halves = st.integers(0, 510).map(lambda k: k / 2)  # 0 to 255 cm, exact in binary


@st.composite
def threshold_and_reading(draw: st.DrawFn) -> tuple[float, float]:
    """A threshold, and a reading at it, half a centimetre or one either side, or anywhere."""
    threshold = draw(halves.filter(lambda cm: cm > 0))
    near = st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]).map(lambda d: threshold + d)
    reading = draw(st.one_of(near, halves))
    return threshold, min(max(reading, 0.0), 255.0)


def run_once(
    folder: Path, profile: RobotProfile, node: str, readings: dict[str, float], **options: Any
) -> tuple[Outcome, MockRobot]:
    """A one-node tree on a mock whose sensors read constants, through the real Runner."""
    path = folder / "node.yaml"
    path.write_text(f"trees:\n  Main:\n    {node}\n", encoding="utf-8")
    tree = compile_tree(path, sensors=profile.sensor_names)
    segment = Segment({name: Constant(cm) for name, cm in readings.items()})
    robot = MockRobot(profile, Scenario((segment,)))
    runner = Runner(tree, robot, Kinematics.of(profile), **options)
    return runner.run(), robot


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("thresholds")


@given(case=threshold_and_reading())
@example(case=(10.0, 10.0))  # exactly at the threshold: neither below nor above
@example(case=(10.0, 9.5))
@example(case=(10.0, 10.5))
def test_sensor_below_and_above_are_strict(folder, paper_robot, case) -> None:
    threshold, reading = case
    for node, succeeds in (
        (f"SensorBelow: {{sensor: left, cm: {threshold}}}", reading < threshold),
        (f"SensorAbove: {{sensor: left, cm: {threshold}}}", reading > threshold),
    ):
        outcome, _ = run_once(folder, paper_robot, node, {"left": reading})
        assert outcome.outcome == ("escaped" if succeeds else "failed"), (node, reading)
        assert outcome.ticks == 1  # a condition answers at once


@given(left=halves, right=halves, margin=st.integers(0, 20).map(lambda k: k / 2))
@example(left=40.0, right=30.0, margin=10.0)  # exactly the margin: not farther
@example(left=30.5, right=30.0, margin=0.0)
@example(left=30.0, right=30.0, margin=0.0)
def test_sensor_greater_needs_more_than_the_margin(
    folder, paper_robot, left: float, right: float, margin: float
) -> None:
    node = f"SensorGreater: {{sensor: left, other: right, margin_cm: {margin}}}"
    outcome, _ = run_once(folder, paper_robot, node, {"left": left, "right": right})
    assert outcome.outcome == ("escaped" if left > right + margin else "failed")


@given(case=threshold_and_reading())
@example(case=(10.0, 10.0))
@example(case=(10.0, 9.5))
def test_drive_until_stops_only_below_its_threshold(folder, paper_robot, case) -> None:
    threshold, reading = case
    node = f"DriveUntil: {{sensor: front, below_cm: {threshold}, speed_cm_s: 10}}"
    outcome, robot = run_once(folder, paper_robot, node, {"front": reading}, time_limit_s=0.5)
    if reading < threshold:  # done before moving: one tick, no drive command
        assert (outcome.outcome, outcome.ticks) == ("escaped", 1)
        assert all(c.left_deg_s == c.right_deg_s == 0.0 for c in robot.commands)
    else:  # drives on (the reading never changes) until the time limit
        assert outcome.outcome == "timeout"
        assert robot.commands[0].left_deg_s == robot.commands[0].right_deg_s > 0


def test_drive_until_stops_at_the_first_reading_below(make_tree, make_mock, run_tree) -> None:
    steps = "[[0, 11], [1, 10.5], [2, 10], [3, 9.5], [4, 9]]"
    robot = make_mock(f"segments:\n  - sensors: {{front: {{after_s: {steps}}}}}\n")
    tree = make_tree("trees:\n  Main:\n    DriveUntil: {below_cm: 10, speed_cm_s: 10}\n")
    outcome = run_tree(tree, robot, tick_s=0.25)
    assert outcome.outcome == "escaped"
    assert outcome.time_s == 3.0  # 9.5 is the first reading below 10: not 10 at 2 s
    assert outcome.distance_cm == pytest.approx(30.0, abs=1e-6)


# -- the paper's tree: 10 cm from the wall it stops, then backs off 5 cm

# The front reads 10.5, 10.2 and exactly 10.0 before the first reading below 10 (9.9),
# changing just before whole seconds, so each holds for a whole number of 0.05 s ticks.
APPROACH = """
segments:
  - sensors:
      front: {after_s: [[0, 40], [0.99, 10.5], [1.99, 10.2], [2.99, 10.0], [3.99, 9.9]]}
      left: 40
      right: 12
  - sensors: {front: 255, left: 12, right: 12}
    ends_after_s: 1
  - sensors: {}
"""


def running_span(trace: Path, node_type: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The trace's ticks at which the first node of a type started and stopped running."""
    header, ticks, _ = read_trace(trace)
    index = next(i for i, n in enumerate(header["nodes"]) if n[2] == node_type)
    start = None
    for tick in ticks:
        status = tick["status"][index]
        if status == "R" and start is None:
            start = tick
        elif start is not None and status != "R":
            return start, tick
    raise AssertionError(f"{node_type} never ran and ended")


def test_the_paper_tree_stops_below_10_cm_and_backs_off_5_cm(
    make_tree, make_mock, run_tree, paper_robot, tmp_path
) -> None:
    outcome = run_tree(make_tree(HILL_CLIMB), make_mock(APPROACH), trace=True)
    assert (outcome.outcome, outcome.turns) == ("escaped", 1)
    trace = tmp_path / "trace.jsonl"
    _, stopped = running_span(trace, "DriveUntil")
    assert stopped["readings"]["front"] == 9.9
    assert 3.99 <= stopped["t"] < 4.04  # the first tick that read 9.9: not 10.0, 10.2, 10.5
    kinematics = Kinematics.of(paper_robot)
    start, end = running_span(trace, "DriveDistance")  # the first one is the back-off
    backed = kinematics.travelled_cm(*end["wheels"]) - kinematics.travelled_cm(*start["wheels"])
    assert backed == pytest.approx(-5.0, abs=0.11)  # on target within DriveDistance's 0.1 cm


@pytest.mark.parametrize(
    "action",
    [
        "DriveUntil: {below_cm: 5, timeout_s: 1}",
        "DriveDistance: {distance_cm: 100, timeout_s: 1}",
        "Turn: {angle_deg: 360, timeout_s: 1}",
    ],
)
def test_an_action_fails_on_the_tick_its_timeout_is_reached(
    make_tree, make_mock, run_tree, action
) -> None:
    robot = make_mock("segments:\n  - sensors: {}\n")
    outcome = run_tree(make_tree(f"trees:\n  Main:\n    {action}\n"), robot, tick_s=0.25)
    assert (outcome.outcome, outcome.time_s) == ("failed", 1.0)  # 1 s gone: not a tick later
    assert outcome.reason.endswith("timed out after 1 s")
