"""What the nodes of one run share: the robot, its kinematics, the blackboard, the clock.

Behaviours speak in cm, cm/s and degrees; the context turns that into wheel degrees with
the robot's kinematics, and keeps one reading per sensor per tick (what the trace records).
Conditions decide through `decide`, so that a backend that knows the true distances (the
simulator) learns of each misread that changed a decision.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

from mazebot.blackboard import RunBlackboard
from mazebot.kinematics import Kinematics
from mazebot.profile import SensorMount
from mazebot.robot import Robot, checked_reading


@dataclass
class Stats:
    """Counts the nodes report while the run goes on."""

    turns: int = 0


class RunContext:
    """The run's robot, in the units behaviours speak."""

    def __init__(
        self,
        robot: Robot,
        kinematics: Kinematics,
        blackboard: RunBlackboard,
        mounts: Mapping[str, SensorMount] | None = None,
    ) -> None:
        self.robot = robot
        self.kinematics = kinematics
        self.mounts = dict(mounts or {})  # where each sensor sits, from the robot profile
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

    def decide(
        self, node: str, sensors: Sequence[str], test: Callable[[Mapping[str, float]], bool]
    ) -> bool:
        """`test` on this tick's readings of `sensors` (each read when `test` asks). When a
        reading it used is a misread the backend knows of, `test` runs again on the true
        distances; if that decides otherwise, the backend is told (`Robot.misled`) of each
        sensor whose reading differed from the truth."""
        read = _Readings(self.distance, sensors)
        decided = test(read)
        if all(self.truth(s) == value for s, value in read.read.items()):
            return decided
        truth = _Readings(self.truth, sensors)
        if test(truth) != decided:
            for sensor, true in truth.read.items():
                reading = self.distance(sensor)
                if true != reading:
                    self.robot.misled(sensor, reading, true, node)
        return decided

    def truth(self, sensor: str) -> float:
        """What a sensor would have read without a misread: its reading where unknown."""
        true = self.robot.true_distance_cm(sensor)
        return self.distance(sensor) if true is None else checked_reading(sensor, true)

    def drive(self, speed_cm_s: float, turn_deg_s: float = 0.0) -> None:
        """Drive forward at a speed while turning at a rate (CCW positive)."""
        self.command = self.kinematics.wheel_speeds(speed_cm_s, turn_deg_s)
        self.robot.set_wheel_speeds(*self.command)

    def stop(self) -> None:
        """Wheel speeds 0: a remote backend sends them with the tick's one exchange, and
        brakes (the runner's own `Robot.stop` at the end is sent at once)."""
        self.command = (0.0, 0.0)
        self.robot.set_wheel_speeds(0.0, 0.0)

    def odometry(self) -> tuple[float, float]:
        """The wheels' tacho counts, in degrees."""
        return self.robot.wheel_positions()


class _Readings(Mapping[str, float]):
    """Distances of some sensors, each got when first asked for (an EV3 pays per read)."""

    def __init__(self, value: Callable[[str], float], sensors: Sequence[str]) -> None:
        self._value = value
        self._sensors = tuple(dict.fromkeys(sensors))
        self.read: dict[str, float] = {}  # what was asked for, in order

    def __getitem__(self, sensor: str) -> float:
        found = self.read.get(sensor)
        if found is None:
            if sensor not in self._sensors:
                raise KeyError(sensor)
            found = self.read[sensor] = self._value(sensor)
        return found

    def __iter__(self) -> Iterator[str]:
        return iter(self._sensors)

    def __len__(self) -> int:
        return len(self._sensors)
