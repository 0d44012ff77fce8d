"""The mock backend: ideal motors, command recording, scripted readings, scenario checks."""

from __future__ import annotations

import math
import time
from importlib.metadata import entry_points
from pathlib import Path

import pytest
from mazebot.backends.mock import (
    DEFAULT_SCENARIO,
    SCENARIOS_DIR,
    Command,
    Constant,
    MockBackend,
    MockRobot,
    Ramp,
    Scenario,
    Segment,
    Steps,
    load_scenario,
    parse_scenario,
)

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.profile import Body, RobotProfile, SensorMount, load_profile
from mazebot.robot import NOTHING_IN_RANGE_CM, BackendOptions, Robot
from mazebot.source import load_text

ROOT = Path(__file__).resolve().parent.parent
SENSORS = ("front", "left", "right")


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    """The paper's robot, built here so that these tests do not hang on the profile file."""
    mounts = [SensorMount("front", "in1", 8, 0, 0), SensorMount("left", "in2", 4, 5, 90)]
    mounts.append(SensorMount("right", "in3", 4, -5, -90))
    return RobotProfile(
        name="test",
        file="<test>",
        wheel_diameter_cm=5.6,
        track_width_cm=12.0,
        max_wheel_speed_deg_s=1050.0,
        left_motor_port="outB",
        right_motor_port="outC",
        body=Body(15.0, 12.0, 9.0),
        sensors={m.name: m for m in mounts},
    )


@pytest.fixture(scope="module")
def paper_profile() -> RobotProfile:
    return load_profile(ROOT / "robots" / "ev3_paper.yaml")


@pytest.fixture(scope="module")
def kin(profile: RobotProfile) -> Kinematics:
    return Kinematics.of(profile)


def mock(profile: RobotProfile, *segments: Segment) -> MockRobot:
    return MockRobot(profile, Scenario(segments or (Segment(),)))


def run_for(robot: MockRobot, left: float, right: float, seconds: float) -> None:
    robot.set_wheel_speeds(left, right)
    robot.advance(robot.now() + seconds)


def spin(robot: MockRobot, kin: Kinematics, heading_deg: float, seconds: float = 1.0) -> None:
    """Turn in place by `heading_deg` (CCW positive) in exactly `seconds`."""
    wheel = kin.spin_wheel_deg(heading_deg) / seconds
    run_for(robot, -wheel, wheel, seconds)


def drive(robot: MockRobot, kin: Kinematics, cm: float, seconds: float = 1.0) -> None:
    wheel = kin.wheel_deg(cm) / seconds
    run_for(robot, wheel, wheel, seconds)


def problems_of(text: str) -> list[str]:
    with pytest.raises(MazebotError) as caught:
        parse_scenario(load_text(text, "s.yaml"), "s.yaml", SENSORS)
    return [str(p) for p in caught.value.problems]


# -- motors, clock and commands


def test_is_a_robot_that_starts_still_at_time_zero(profile: RobotProfile) -> None:
    robot = mock(profile)
    assert isinstance(robot, Robot)
    assert robot.sensor_names == SENSORS
    assert robot.now() == 0.0
    assert robot.wheel_positions() == (0.0, 0.0)
    assert robot.pose() == (0.0, 0.0, 0.0)
    assert robot.verdict() is None


def test_wheels_integrate_commanded_speed_over_simulated_time(profile: RobotProfile) -> None:
    robot = mock(profile)
    run_for(robot, 360.0, -90.0, 1.0)
    assert robot.now() == 1.0
    assert robot.wheel_positions() == pytest.approx((360.0, -90.0))
    robot.advance(1.5)  # speeds persist until the next command
    assert robot.wheel_positions() == pytest.approx((540.0, -135.0))


def test_advance_never_goes_back_and_stop_holds_the_wheels(
    profile: RobotProfile, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_sleep(seconds: float) -> None:
        raise AssertionError(f"the mock slept {seconds} s of wall time")

    monkeypatch.setattr(time, "sleep", no_sleep)  # simulated time: an hour passes at once
    robot = mock(profile)
    run_for(robot, 100.0, 100.0, 2.0)
    robot.advance(1.0)
    assert robot.now() == 2.0
    robot.stop()
    robot.advance(3600.0)
    assert robot.now() == 3600.0
    assert robot.wheel_positions() == pytest.approx((200.0, 200.0))


def test_speeds_are_clamped_to_the_profile_maximum(profile: RobotProfile) -> None:
    limit = profile.max_wheel_speed_deg_s
    robot = mock(profile)
    run_for(robot, 5 * limit, -5 * limit, 1.0)
    assert robot.commands == [Command(0.0, limit, -limit)]
    assert robot.wheel_positions() == pytest.approx((limit, -limit))


def test_every_command_is_recorded_with_its_time_including_stop(profile: RobotProfile) -> None:
    robot = mock(profile)
    robot.set_wheel_speeds(200.0, 200.0)
    robot.advance(0.5)
    robot.set_wheel_speeds(-100.0, 100.0)
    robot.advance(2.0)
    robot.stop()
    assert robot.commands == [
        Command(0.0, 200.0, 200.0),
        Command(0.5, -100.0, 100.0),
        Command(2.0, 0.0, 0.0),
    ]


def test_non_finite_speeds_are_refused(profile: RobotProfile) -> None:
    robot = mock(profile)
    with pytest.raises(MazebotError, match="finite"):
        robot.set_wheel_speeds(math.nan, 0.0)
    assert robot.commands == []


def test_pose_is_dead_reckoned_along_straights_and_turns(
    profile: RobotProfile, kin: Kinematics
) -> None:
    robot = mock(profile)
    drive(robot, kin, 30.0)
    spin(robot, kin, 90.0)  # left, in place
    drive(robot, kin, 20.0)
    assert robot.odometry() == pytest.approx((50.0, 90.0))
    assert robot.pose() == pytest.approx((30.0, 20.0, 90.0))
    spin(robot, kin, 180.0)
    assert robot.pose()[2] == pytest.approx(-90.0)  # headings wrap to [-180, 180)


def test_pose_follows_an_exact_arc(profile: RobotProfile, kin: Kinematics) -> None:
    robot = mock(profile)
    radius_cm = 20.0
    left, right = kin.wheel_speeds(math.pi * radius_cm / 2.0, 90.0)  # a quarter circle in 1 s
    run_for(robot, left, right, 1.0)
    assert robot.pose() == pytest.approx((radius_cm, radius_cm, 90.0))


def test_close_is_harmless(profile: RobotProfile) -> None:
    robot = mock(profile)
    robot.close()
    assert robot.closed
    assert robot.commands == []
    robot.close()


# -- readings


def test_unlisted_sensors_read_nothing_in_range(profile: RobotProfile) -> None:
    robot = mock(profile, Segment({"front": Constant(30.0)}))
    assert robot.distance_cm("front") == 30.0
    assert robot.distance_cm("left") == NOTHING_IN_RANGE_CM


def test_an_unknown_sensor_is_an_error_naming_the_known_ones(profile: RobotProfile) -> None:
    with pytest.raises(MazebotError, match=r"'fornt'.*front, left, right.*did you mean 'front'"):
        mock(profile).distance_cm("fornt")


def test_ramp_follows_signed_distance_driven_and_is_clamped(
    profile: RobotProfile, kin: Kinematics
) -> None:
    robot = mock(profile, Segment({"front": Ramp(40.0), "left": Ramp(250.0, per_cm=2.0)}))
    drive(robot, kin, 31.0)
    assert robot.distance_cm("front") == pytest.approx(9.0)
    assert robot.distance_cm("left") == NOTHING_IN_RANGE_CM
    drive(robot, kin, -5.0)  # backing off: the wall ahead is 5 cm further again
    assert robot.distance_cm("front") == pytest.approx(14.0)
    drive(robot, kin, 50.0)
    assert robot.distance_cm("front") == 0.0


def test_steps_follow_time_since_the_segment_began(profile: RobotProfile) -> None:
    steps = Steps(((1.0, 12.0), (5.0, 80.0)))
    robot = mock(profile, Segment(ends_after_s=10.0), Segment({"right": steps}))
    robot.advance(10.5)
    assert robot.segment == 1
    assert robot.distance_cm("right") == NOTHING_IN_RANGE_CM  # before the first step
    robot.advance(11.0)
    assert robot.distance_cm("right") == 12.0
    robot.advance(14.9)
    assert robot.distance_cm("right") == 12.0
    robot.advance(15.0)
    assert robot.distance_cm("right") == 80.0


# -- segments


def test_a_segment_ends_after_turning_80_degrees_either_way(
    profile: RobotProfile, kin: Kinematics
) -> None:
    first, second = Segment({"left": Constant(60.0)}), Segment({"left": Constant(12.0)})
    for sign in (1, -1):
        robot = mock(profile, first, second)
        spin(robot, kin, sign * 79.0)
        assert (robot.segment, robot.distance_cm("left")) == (0, 60.0)
        spin(robot, kin, sign * 2.0)
        assert (robot.segment, robot.distance_cm("left")) == (1, 12.0)


def test_distance_counts_from_the_moment_the_segment_began(
    profile: RobotProfile, kin: Kinematics
) -> None:
    robot = mock(profile, Segment({"front": Ramp(40.0)}), Segment({"front": Ramp(40.0)}))
    drive(robot, kin, 25.0)
    # An arc that crosses the 80 degree mark halfway: only the later half counts in segment 1.
    left, right = kin.wheel_speeds(10.0, 160.0)
    run_for(robot, left, right, 1.0)
    assert robot.segment == 1
    assert robot.distance_cm("front") == pytest.approx(35.0)


def test_the_last_segment_lasts_forever(profile: RobotProfile, kin: Kinematics) -> None:
    robot = mock(profile, Segment(ends_after_s=1.0), Segment({"front": Constant(7.0)}))
    robot.advance(2.0)
    spin(robot, kin, 720.0)
    robot.advance(1000.0)
    assert (robot.segment, robot.distance_cm("front")) == (1, 7.0)


def test_one_advance_may_cross_several_segments(profile: RobotProfile) -> None:
    timed = [Segment({"front": Constant(float(i))}, None, 1.0) for i in range(4)]
    robot = mock(profile, *timed)
    robot.advance(2.5)
    assert (robot.segment, robot.distance_cm("front")) == (2, 2.0)
    robot.advance(3.0)
    assert robot.segment == 3


def test_turn_and_time_whichever_comes_first(profile: RobotProfile, kin: Kinematics) -> None:
    both = Segment(ends_after_turn_deg=45.0, ends_after_s=5.0)
    robot = mock(profile, both, Segment())
    spin(robot, kin, 50.0)
    assert robot.segment == 1
    robot = mock(profile, both, Segment())
    robot.advance(5.0)
    assert robot.segment == 1


def test_a_scenario_naming_a_sensor_the_robot_lacks_is_refused(profile: RobotProfile) -> None:
    with pytest.raises(MazebotError, match="unknown sensor 'rear'"):
        mock(profile, Segment({"rear": Constant(5.0)}))


# -- scenario files


def test_parse_builds_segments_and_defaults() -> None:
    text = """\
description: demo
segments:
  - sensors: {front: {start_cm: 40}, left: 60}
  - sensors: {right: {after_s: [[0, 12], [5, 255]]}}
    ends_after_s: 3
  - {}
"""
    scenario = parse_scenario(load_text(text, "s.yaml"), "s.yaml", SENSORS)
    assert scenario.description == "demo"
    assert scenario.segments == (
        Segment({"front": Ramp(40.0, -1.0), "left": Constant(60.0)}, 80.0, None),
        Segment({"right": Steps(((0.0, 12.0), (5.0, 255.0)))}, None, 3.0),
        Segment({}, 80.0, None),
    )


def test_unknown_keys_are_reported_where_they_are_with_did_you_mean() -> None:
    text = """\
segments:
  - sensors: {front: 40}
    ends_after_turn: 90
  - sensors: {front: {start: 40}}
"""
    assert problems_of(text) == [
        "s.yaml:3:5: segments[0]: unknown key 'ends_after_turn' (expected one of: "
        "ends_after_s, ends_after_turn_deg, sensors); did you mean 'ends_after_turn_deg'?",
        "s.yaml:4:22: segments[1].sensors.front: missing 'start_cm' (a number)",
        "s.yaml:4:23: segments[1].sensors.front: unknown key 'start' "
        "(expected one of: per_cm, start_cm); did you mean 'start_cm'?",
    ]


def test_unknown_sensor_and_wrong_types_are_reported_at_once() -> None:
    text = """\
description: [not, text]
segments:
  - sensors: {fronts: 40, left: far, right: 300}
    ends_after_s: -2
"""
    problems = problems_of(text)
    assert problems[0] == "s.yaml:1:14: 'description' must be a string, got a list"
    assert problems[1].startswith(
        "s.yaml:3:15: segments[0].sensors.fronts: unknown sensor 'fronts'"
    )
    assert problems[1].endswith("did you mean 'front'?")
    assert problems[2].startswith("s.yaml:3:33: segments[0].sensors.left: expected a distance")
    assert problems[3] == (
        "s.yaml:3:45: segments[0].sensors.right: a reading must be between 0 and 255 cm, got 300"
    )
    assert problems[4] == "s.yaml:4:19: segments[0]: 'ends_after_s' must be greater than 0, got -2"
    assert len(problems) == 5


def test_bad_steps_point_at_the_offending_item() -> None:
    text = """\
segments:
  - sensors:
      front: {after_s: [[0, 12], [5], [4, 20], [3, 30], [9, -1]]}
      left: {after_s: [[0, 12]], per_cm: 1}
"""
    assert problems_of(text) == [
        "s.yaml:3:34: segments[0].sensors.front: a step is [seconds, cm], got [5]",
        "s.yaml:3:49: segments[0].sensors.front: step times must rise: 3 s comes after 4 s",
        "s.yaml:3:61: segments[0].sensors.front: a reading must be between 0 and 255 cm, got -1",
        "s.yaml:4:13: segments[0].sensors.left: a reading follows distance {start_cm, per_cm} "
        "or time {after_s}, not both",
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "s.yaml:1:1: missing 'segments'"),
        ("segments:", "s.yaml:1:1: missing 'segments'"),
        (
            "segments: [{sensors: {front: {after_s: }}}]",
            "s.yaml:1:40: segments[0].sensors.front: 'after_s' needs at least one",
        ),
        ("segments: []", "s.yaml:1:11: 'segments' needs at least one segment"),
        ("segments: {a: 1}", "s.yaml:1:11: 'segments' must be a list, got a mapping"),
        ("- sensors: {}", "s.yaml:1:1: expected a mapping, got a list"),
        ("segments: [5]", "s.yaml:1:12: segments[0]: expected a mapping, got a number"),
    ],
)
def test_a_file_without_usable_segments_is_refused(text: str, expected: str) -> None:
    assert problems_of(text)[0].startswith(expected)


def test_load_names_the_file_and_a_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("segments:\n  - sensors: {front: 40}\n    end_after_s: 2\n", encoding="utf-8")
    with pytest.raises(MazebotError, match=rf"^{path}:3:5: .*did you mean 'ends_after_s'\?"):
        load_scenario(path, SENSORS)
    with pytest.raises(MazebotError, match="no such scenario"):
        load_scenario(tmp_path / "none.yaml", SENSORS)


# -- the entry point and the shipped scenarios


def test_entry_point_builds_a_mock_from_options(profile: RobotProfile) -> None:
    (entry,) = [e for e in entry_points(group="mazebot.backends") if e.name == "mock"]
    assert entry.load() == MockBackend
    robot = MockBackend(BackendOptions(profile))
    assert isinstance(robot, MockRobot)
    assert Path(robot.scenario.file) == DEFAULT_SCENARIO == ROOT / "scenarios" / "paper.yaml"
    wall = MockBackend(BackendOptions(profile, scenario=str(SCENARIOS_DIR / "wall_right.yaml")))
    assert isinstance(wall, MockRobot)
    assert (wall.distance_cm("left"), wall.distance_cm("right")) == (12.0, 40.0)


@pytest.mark.parametrize("name", ["paper", "wall_left", "wall_right"])
def test_shipped_scenarios_fit_the_paper_robot(paper_profile: RobotProfile, name: str) -> None:
    scenario = load_scenario(SCENARIOS_DIR / f"{name}.yaml", paper_profile.sensor_names)
    assert scenario.description
    assert scenario.segments[-1].readings == {}
