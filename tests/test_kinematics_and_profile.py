"""Kinematics (cm and heading degrees to wheel degrees and back) and robot profiles."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.profile import load_profile

ROOT = Path(__file__).resolve().parent.parent
EV3 = Kinematics(wheel_diameter_cm=5.6, track_width_cm=12.0)
finite = st.floats(-1e4, 1e4, allow_nan=False)


def test_one_wheel_turn_rolls_the_tyre_circumference() -> None:
    assert EV3.distance_cm(360.0) == pytest.approx(math.pi * 5.6)
    assert EV3.wheel_deg(math.pi * 5.6) == pytest.approx(360.0)


def test_a_90_degree_spin_moves_each_wheel_a_quarter_of_the_track_circle() -> None:
    wheel = EV3.spin_wheel_deg(90.0)
    assert EV3.distance_cm(wheel) == pytest.approx(math.pi * 12.0 / 4)
    assert EV3.heading_change_deg(-wheel, wheel) == pytest.approx(90.0)


@given(finite, finite)
def test_wheel_speeds_give_back_the_speed_and_the_turn_rate(speed: float, turn: float) -> None:
    left, right = EV3.wheel_speeds(speed, turn)
    assert EV3.travelled_cm(left, right) == pytest.approx(speed, abs=1e-6)
    assert EV3.heading_change_deg(left, right) == pytest.approx(turn, abs=1e-6)


@given(finite)
def test_distance_and_wheel_degrees_are_inverse(cm: float) -> None:
    assert EV3.distance_cm(EV3.wheel_deg(cm)) == pytest.approx(cm, abs=1e-9)


def test_the_paper_robot_profile() -> None:
    profile = load_profile(ROOT / "robots" / "ev3_paper.yaml")
    assert profile.sensor_names == ("front", "left", "right")
    assert (profile.wheel_diameter_cm, profile.max_wheel_speed_deg_s) == (5.6, 1050.0)
    assert [profile.sensors[s].port for s in profile.sensor_names] == ["in1", "in2", "in3"]
    assert (profile.left_motor_port, profile.right_motor_port) == ("outB", "outC")
    assert profile.sensors["left"].heading_deg == 90 and profile.sensors["right"].heading_deg == -90


def test_a_bad_robot_profile_is_rejected_with_every_mistake_located(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "wheels:\n"
        "  diameter_cm: -5.6\n"
        "  track_width: 12\n"
        "body: {length_cm: 15, width_cm: 12, front_cm: 9}\n"
        "sensors:\n"
        "  front: {port: in1, x_cm: 8, y_cm: 0, heading_deg: 0}\n"
        "  left: {port: in1, x_cm: 4, y_cm: 5, heading_deg: 90}\n"
    )
    with pytest.raises(MazebotError) as caught:
        load_profile(bad)
    text = str(caught.value)
    assert f"{bad}:2:16: wheels: 'diameter_cm' must be greater than 0" in text
    assert (
        f"{bad}:3:3: wheels: unknown key 'track_width'" in text
        and "did you mean 'track_width_cm'" in text
    )
    assert "missing 'track_width_cm'" in text
    assert "port 'in1' is used by more than one sensor" in text
