"""A robot profile drawn as text: the body from above, its wheels, its sensors and ports.

What a student builds from: `mazebot validate robots/ev3_paper.yaml --sketch`. Forward is
up; a column is half a centimetre and a row one, so the drawing keeps the robot's shape in
a terminal's tall characters. Everything drawn comes from the profile.
"""

from __future__ import annotations

import math

from mazebot.profile import RobotProfile, SensorMount

COLUMNS_PER_CM = 2
ARROWS = {0: "^", 90: "<", -90: ">", 180: "v", -180: "v"}


class Canvas:
    """Characters at robot coordinates: x forward (up), y to the left."""

    def __init__(self, front_cm: float, back_cm: float, half_width_cm: float) -> None:
        self.front, self.half = front_cm, half_width_cm
        rows = _near(front_cm - back_cm) + 1
        self.cells = [[" "] * (_near(2 * half_width_cm * COLUMNS_PER_CM) + 1) for _ in range(rows)]

    def put(self, x_cm: float, y_cm: float, char: str) -> None:
        row, col = _near(self.front - x_cm), _near((self.half - y_cm) * COLUMNS_PER_CM)
        if 0 <= row < len(self.cells) and 0 <= col < len(self.cells[0]):
            self.cells[row][col] = char

    def text(self, indent: str) -> list[str]:
        return [(indent + "".join(row)).rstrip() for row in self.cells]


def sketch(profile: RobotProfile) -> str:
    """The top view and a legend that names each port and its numbers."""
    body, track, diameter = profile.body, profile.track_width_cm, profile.wheel_diameter_cm
    front, back = body.front_cm, body.front_cm - body.length_cm
    half = max(body.width_cm, track) / 2
    canvas = Canvas(front, back, half)
    _outline(canvas, front, back, body.width_cm / 2)
    radius = diameter / 2
    for y in (track / 2, -track / 2):
        for step in range(_near(-radius), _near(radius) + 1):
            canvas.put(step, y, "#")
    canvas.put(0, 0, "o")
    for mount in profile.sensors.values():
        canvas.put(mount.x_cm, mount.y_cm, _arrow(mount))
    lines = ["top view, forward is up:", "", *canvas.text("    "), ""]
    lines += [_legend(mount) for mount in profile.sensors.values()]
    lines.append(
        f"  # wheels {diameter:g} cm across, {track:g} cm apart: "
        f"left {profile.left_motor_port}, right {profile.right_motor_port}"
    )
    lines.append(
        f"  o the middle of the wheel axle; body {body.length_cm:g} x {body.width_cm:g} cm, "
        f"its front {body.front_cm:g} cm ahead of the axle"
    )
    return "\n".join(lines)


def _outline(canvas: Canvas, front: float, back: float, half: float) -> None:
    for row in range(_near(front - back) + 1):
        for y in (half, -half):
            canvas.put(front - row, y, "|")
    for step in range(_near(-half * COLUMNS_PER_CM), _near(half * COLUMNS_PER_CM) + 1):
        for x in (front, back):
            canvas.put(x, step / COLUMNS_PER_CM, "-")
    for x in (front, back):
        for y in (half, -half):
            canvas.put(x, y, "+")


def _near(value: float) -> int:
    """The nearest whole number, halves up: a drawing's grid must not alternate."""
    return math.floor(value + 0.5)


def _arrow(mount: SensorMount) -> str:
    return ARROWS.get(round(mount.heading_deg), "*")


def _legend(mount: SensorMount) -> str:
    side = "left" if mount.y_cm > 0 else "right"
    across = f"{abs(mount.y_cm):g} cm {side} of it" if mount.y_cm else "on its middle"
    return (
        f"  {_arrow(mount)} {mount.name}: {mount.port}, {mount.x_cm:g} cm ahead of the axle, "
        f"{across}, facing {mount.heading_deg:g}°"
    )
