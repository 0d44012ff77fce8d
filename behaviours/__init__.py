"""mazebot's node library: motion, sensing, decisions and mapping, on the Robot interface only.

`NODES` is what the `mazebot.behaviours` entry point `core` registers.
"""

from mazebot.behaviours.cell_motion import DriveCells, TurnTo
from mazebot.behaviours.checked_turns import TurnChecked
from mazebot.behaviours.filtering import MedianGreater
from mazebot.behaviours.flood import AtTarget, Downhill, DownhillCells, Flood, PathProven
from mazebot.behaviours.map_conditions import AtGoal, TurnCount, Visited, WallAt
from mazebot.behaviours.mapping import SenseWalls, StartMap
from mazebot.behaviours.motion import DriveDistance, DriveUntil, Stop, Turn
from mazebot.behaviours.parallel import DriveParallelUntil
from mazebot.behaviours.passages import MarkPassage, Marks
from mazebot.behaviours.sensing import (
    OutOfMaze,
    ReadSensor,
    SensorAbove,
    SensorBelow,
    SensorGreater,
)

NODES = (
    DriveUntil,
    DriveParallelUntil,
    DriveDistance,
    Turn,
    TurnChecked,
    Stop,
    SensorBelow,
    SensorAbove,
    SensorGreater,
    MedianGreater,
    OutOfMaze,
    ReadSensor,
    StartMap,
    SenseWalls,
    DriveCells,
    TurnTo,
    WallAt,
    AtGoal,
    Visited,
    TurnCount,
    Flood,
    AtTarget,
    Downhill,
    PathProven,
    DownhillCells,
    MarkPassage,
    Marks,
)

__all__ = ["NODES", *(node.__name__ for node in NODES)]
