"""This machine's python-ev3dev2, for the local mode, and how a link's errors are told.

The local mode (`channel.LocalChannel`) hands these modules to the agent's `Brick`; the
links (`agent_link`, `link`) tell a failure by its first line.
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

from mazebot.errors import MazebotError


class Ev3dev2Modules(NamedTuple):
    """The python-ev3dev2 modules the agent's Brick uses, imported in this process."""

    motor: Any  # ev3dev2.motor: LargeMotor, OUTPUT_A ...
    sensor: Any  # ev3dev2.sensor: Sensor, INPUT_1 ...
    lego: Any  # ev3dev2.sensor.lego: UltrasonicSensor

    @classmethod
    def local(cls) -> Ev3dev2Modules:
        """This machine's ev3dev2 (on the brick, or a Raspberry Pi with a BrickPi3 or PiStorms)."""
        logging.getLogger("ev3dev2.button").setLevel(logging.ERROR)  # no buttons used: no evdev
        try:
            import ev3dev2.motor
            import ev3dev2.sensor
            import ev3dev2.sensor.lego
        except Exception as exc:  # ev3dev2 raises a bare Exception on an unknown platform
            raise MazebotError(f"cannot load python-ev3dev2 here: {first_line(exc)}") from exc
        return cls(ev3dev2.motor, ev3dev2.sensor, ev3dev2.sensor.lego)


def first_line(exc: BaseException) -> str:
    """An exception's message without a remote traceback (RPyC appends one)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
