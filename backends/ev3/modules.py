"""The python-ev3dev2 modules both ends of the EV3 backend share: on the brick or over RPyC.

`robot` drives devices of these modules and `link` reaches a brick's over RPyC; both import
this module, and neither the other, so the two stay free of an import circle.
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

from mazebot.errors import MazebotError

MODULES = ("ev3dev2.motor", "ev3dev2.sensor", "ev3dev2.sensor.lego")
"""The names of the Ev3dev2Modules fields' modules, in order."""

BRAKE = "brake"
"""The stop action: the motor terminals are shorted, so the wheels stop within a few degrees."""


class Ev3dev2Modules(NamedTuple):
    """The python-ev3dev2 modules the robot uses: imported here, or a brick's over RPyC."""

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
