"""mazebot's node library: motion, sensing and decisions, on the Robot interface only.

`NODES` is what the `mazebot.behaviours` entry point `core` registers.
"""

from mazebot.behaviours.motion import DriveDistance, DriveUntil, Stop, Turn
from mazebot.behaviours.sensing import (
    OutOfMaze,
    ReadSensor,
    SensorAbove,
    SensorBelow,
    SensorGreater,
)

NODES = (
    DriveUntil,
    DriveDistance,
    Turn,
    Stop,
    SensorBelow,
    SensorAbove,
    SensorGreater,
    OutOfMaze,
    ReadSensor,
)

__all__ = ["NODES", *(node.__name__ for node in NODES)]
