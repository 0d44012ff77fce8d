"""Turn predictions where the sensors sit off the axle, and at the edges of their bands.

Written for the survivors of a mutation run of behaviours/turn_predictions.py (mut21 in
docs/testing.md): the other tests predict from sensors at the axle (no mounts), so how
far out a sensor sits and how far to the side of its line of sight went unchecked."""

from __future__ import annotations

import math

import pytest
from mazebot.behaviours.turn_predictions import Expect, expectations, look, with_map

from mazebot.profile import SensorMount

SENSORS = {"front": "front", "left": "left", "right": "right"}
EV3 = {
    "front": SensorMount("front", "in1", 4.0, 0.0, 0.0),
    "left": SensorMount("left", "in2", 2.0, 5.0, 90.0),
    "right": SensorMount("right", "in3", 2.0, -5.0, -90.0),
}
"""The paper robot's mounts (robots/ev3_paper.yaml): the side sensors 5 cm out, 2 ahead."""


class _Ctx:
    def __init__(self, mounts: dict[str, SensorMount] | None = None) -> None:
        self.mounts = mounts or {}


def _predict(ctx: _Ctx, angle: float, before: dict[str, float]) -> list[Expect]:
    return expectations(ctx, SENSORS, angle, before, 60.0)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "mount",
    [
        *EV3.values(),
        SensorMount("front", "in1", 4.0, 1.0, 0.0),  # a front sensor 1 cm left of centre
        SensorMount("front", "in1", 3.0, 2.0, 45.0),  # one looking ahead and to the left
    ],
)
@pytest.mark.parametrize("turned_deg", [-6.0, -2.0, 2.0, 6.0])
def test_look_gives_what_a_turn_off_square_does_to_a_sensors_reading_of_a_wall(
    mount: SensorMount, turned_deg: float
) -> None:
    # A flat wall square to the sensor's line of sight, 50 cm from the axle along it. With
    # the robot turned `turned_deg` off square, the sensor at its mount reads (exactly)
    # 50 / cos - out (how far out along its line it sits) - lateral * tan: the lateral
    # distance is what the sweep corrects its readings by.
    heading, out, lateral = look(_Ctx({"front": mount}), "front", "front")  # type: ignore[arg-type]
    assert heading == mount.heading_deg
    sight = math.radians(mount.heading_deg)
    phi = math.radians(turned_deg)
    u = (math.cos(sight), math.sin(sight))  # the line of sight at square
    ux, uy = math.cos(sight + phi), math.sin(sight + phi)  # and turned
    px = mount.x_cm * math.cos(phi) - mount.y_cm * math.sin(phi)
    py = mount.x_cm * math.sin(phi) + mount.y_cm * math.cos(phi)
    reading = (50.0 - (px * u[0] + py * u[1])) / (ux * u[0] + uy * u[1])
    assert reading == pytest.approx(50.0 / math.cos(phi) - out - lateral * math.tan(phi))


def test_a_wall_read_before_a_turn_is_predicted_from_where_the_sensor_that_looks_at_it_sits() -> (
    None
):
    # A right turn: the wall ahead (15 cm from the front sensor, 19 from the axle) comes
    # to the left sensor, 5 cm out: 14 cm from it, and it sits 2 cm off its line of sight.
    # The front comes to look where the right sensor read nothing near: an opening.
    found = _predict(_Ctx(EV3), -90.0, {"front": 15.0, "left": 9.0, "right": 100.0})
    got = [(e.sensor, e.cm, e.lateral_cm, e.open) for e in found]
    assert got == [
        ("left", pytest.approx(14.0), pytest.approx(2.0), False),
        ("front", 30.0, 0.0, True),
    ]


@pytest.mark.parametrize(("off_deg", "matched"), [(0.5, True), (1.0, False), (1.5, False)])
def test_a_sensor_predicts_the_wall_another_read_only_when_it_comes_within_a_degree_of_it(
    off_deg: float, matched: bool
) -> None:
    # The left sensor mounted `off_deg` off its side: after a right turn it looks that far
    # off where the front looked; a degree or more is another line of sight.
    mounts = {"left": SensorMount("left", "in2", 0.0, 0.0, 90.0 + off_deg)}
    found = _predict(_Ctx(mounts), -90.0, {"front": 15.0, "left": 9.0, "right": 9.0})
    assert any(e.sensor == "left" for e in found) is matched


def test_a_reading_of_exactly_wall_within_cm_is_an_opening_for_the_readings_and_the_map() -> None:
    # A wall is one read nearer than `wall_within_cm` (60); at 60 it is open, and a wall
    # the map knows at 60 where the readings say open is no contradiction: it is believed.
    read = _predict(_Ctx(), -90.0, {"front": 60.0, "left": 9.0, "right": 100.0})
    assert Expect("left", 30.0, open=True) in read
    mapped = with_map(_Ctx(), SENSORS, {"left": (60.0, True)}, read, 60.0)  # type: ignore[arg-type]
    assert [e for e in mapped if e.sensor == "left"] == [Expect("left", 60.0, slack_cm=9.0)]


def test_a_wall_the_map_knows_is_predicted_from_where_the_sensor_sits() -> None:
    # An open junction before a left turn; the map knows the wall behind, 74.4 cm from the
    # axle: the left sensor, 5 cm out, should read it at 69.4, give or take the map's slack
    # (3 cm and a tenth of the distance), and sits 2 cm off its line of sight.
    junction = {"front": 130.0, "left": 100.0, "right": 100.0}
    read = _predict(_Ctx(EV3), 90.0, junction)
    mapped = with_map(_Ctx(EV3), SENSORS, {"left": (74.4, True)}, read, 60.0)  # type: ignore[arg-type]
    (left,) = [e for e in mapped if e.sensor == "left"]
    assert (left.cm, left.lateral_cm, left.open) == (pytest.approx(69.4), pytest.approx(2.0), False)
    assert left.slack_cm == pytest.approx(3.0 + 7.44)
    assert not left.wrong(69.4 + 12.4, 2.0) and left.wrong(69.4 + 12.5, 2.0)


def test_a_map_wall_nearer_the_sensor_than_wall_within_cm_is_not_believed_over_an_opening() -> None:
    # The map's wall is 62 cm from the axle, 57 from the left sensor (5 cm out): nearer
    # than 60, where the readings before a right turn saw no wall. They are the fresher.
    before = {"front": 100.0, "left": 9.0, "right": 100.0}
    read = _predict(_Ctx(EV3), -90.0, before)
    assert with_map(_Ctx(EV3), SENSORS, {"left": (62.0, True)}, read, 60.0) == read  # type: ignore[arg-type]


def test_an_opening_the_map_knows_where_the_readings_predict_one_adds_no_second_prediction() -> (
    None
):
    # A second prediction for one sensor would have the sweep note its readings twice.
    junction = {"front": 130.0, "left": 100.0, "right": 100.0}
    read = _predict(_Ctx(), 90.0, junction)
    mapped = {"front": (44.4, False), "right": (44.4, False)}
    assert with_map(_Ctx(), SENSORS, mapped, read, 60.0) == read  # type: ignore[arg-type]


def test_an_opening_reads_at_least_its_distance_and_a_near_wall_within_5_cm() -> None:
    opening = Expect("front", 30.0, open=True)
    assert not opening.wrong(30.0, 2.0) and opening.wrong(29.9, 2.0)
    near = Expect("left", 9.5)  # half of 9.5 is less than 5 cm: 5 cm it is
    assert near.roughly(14.5) and not near.roughly(14.6)
    assert near.roughly(4.5) and not near.roughly(4.4)
