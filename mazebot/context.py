"""What the nodes of one run share: the robot, its kinematics, the blackboard, the clock.

Behaviours speak in cm, cm/s and degrees; the context turns that into wheel degrees with
the robot's kinematics, and keeps one reading per sensor per tick (what the trace records).
"""

from __future__ import annotations

from dataclasses import dataclass

from mazebot.blackboard import RunBlackboard
from mazebot.kinematics import Kinematics
from mazebot.robot import Robot, checked_reading


@dataclass
class Stats:
    """Counts the nodes report while the run goes on."""

    turns: int = 0


class RunContext:
    """The run's robot, in the units behaviours speak."""

    def __init__(self, robot: Robot, kinematics: Kinematics, blackboard: RunBlackboard) -> None:
        self.robot = robot
        self.kinematics = kinematics
        self.blackboard = blackboard
        self.stats = Stats()
        self.readings: dict[str, float] = {}
        self.command: tuple[float, float] = (0.0, 0.0)

    def new_tick(self) -> None:
        """Forget the readings of the last tick."""
        self.readings = {}

    def now(self) -> float:
        return self.robot.now()

    def distance(self, sensor: str) -> float:
        """This tick's reading of a sensor, in cm (255.0: nothing in range)."""
        reading = self.readings.get(sensor)
        if reading is None:
            reading = self.readings[sensor] = checked_reading(
                sensor, self.robot.distance_cm(sensor)
            )
        return reading

    def drive(self, speed_cm_s: float, turn_deg_s: float = 0.0) -> None:
        """Drive forward at a speed while turning at a rate (CCW positive)."""
        self.command = self.kinematics.wheel_speeds(speed_cm_s, turn_deg_s)
        self.robot.set_wheel_speeds(*self.command)

    def stop(self) -> None:
        self.command = (0.0, 0.0)
        self.robot.stop()

    def odometry(self) -> tuple[float, float]:
        """The wheels' tacho counts, in degrees."""
        return self.robot.wheel_positions()
