"""`mazebot validate ROBOT --sketch`: the drawing comes from the profile, so moving a sensor
or a wheel in the file moves it in the drawing (docs/ev3.md shows the paper's robot, and
tests/test_docs.py reruns that)."""

from __future__ import annotations

from dataclasses import replace

from mazebot.profile import RobotProfile, SensorMount
from mazebot.robot_sketch import sketch


def rows(text: str) -> list[str]:
    """The drawing's lines, between its first and last edge."""
    lines = text.splitlines()
    first = next(i for i, line in enumerate(lines) if line.strip().startswith("+"))
    last = max(i for i, line in enumerate(lines) if line.strip().startswith("+"))
    return lines[first : last + 1]


def where(text: str, char: str) -> list[tuple[int, int]]:
    return [(r, c) for r, line in enumerate(rows(text)) for c, ch in enumerate(line) if ch == char]


def test_a_sensor_is_drawn_where_the_profile_mounts_it(paper_robot: RobotProfile) -> None:
    drawn = sketch(paper_robot)
    (front_row, front_col), (axle_row, axle_col) = where(drawn, "^")[0], where(drawn, "o")[0]
    assert (axle_row - front_row, front_col - axle_col) == (4, 0)  # 4 cm ahead, on the middle
    sensors = dict(paper_robot.sensors)
    sensors["front"] = SensorMount("front", "in1", 6.0, 2.0, 0.0)  # further ahead, to the left
    moved = sketch(replace(paper_robot, sensors=sensors))
    (row, col) = where(moved, "^")[0]
    assert (axle_row - row, axle_col - col) == (6, 4)  # two columns a centimetre
    assert "front: in1, 6 cm ahead of the axle, 2 cm left of it, facing 0°" in moved


def test_each_heading_has_its_arrow_and_a_slanted_one_a_star(paper_robot: RobotProfile) -> None:
    drawn = sketch(paper_robot)
    assert len(where(drawn, "<")) == len(where(drawn, ">")) == 1
    sensors = {"diagonal": SensorMount("diagonal", "in4", 3.0, 3.0, 45.0)}
    assert where(sketch(replace(paper_robot, sensors=sensors)), "*")


def test_the_wheels_are_as_wide_as_the_tyres_and_name_their_ports(
    paper_robot: RobotProfile,
) -> None:
    drawn = sketch(paper_robot)
    wheel_rows = {r for r, _ in where(drawn, "#")}
    assert len(wheel_rows) == 7  # 5.6 cm: the rows from -3 to 3 cm
    assert "# wheels 5.6 cm across, 12 cm apart: left outB, right outC" in drawn
    big = sketch(replace(paper_robot, wheel_diameter_cm=8.0))
    assert len({r for r, _ in where(big, "#")}) == 9
