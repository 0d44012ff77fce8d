"""The Robot interface: everything a behaviour may ask of a backend.

Backends (mock, sim, ev3) implement it in wheel units: degrees and degrees per second.
Behaviours never call it directly; they go through `mazebot.context.RunContext`, which
turns centimetres and degrees of heading into wheel degrees with `mazebot.kinematics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile

NOTHING_IN_RANGE_CM = 255.0
"""What an EV3 ultrasonic sensor reports when no echo returns."""


@dataclass(frozen=True)
class Verdict:
    """A backend's judgement that the run is over, e.g. the sim referee's."""

    outcome: str  # escaped, reached_goal, collision, stuck, loop, timeout, ...
    reason: str = ""
    time_s: float = 0.0
    turn: int = 0
    details: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Robot(Protocol):
    """What a backend provides. Times are the backend's own clock, in seconds."""

    sensor_names: tuple[str, ...]

    def distance_cm(self, sensor: str) -> float:
        """Latest reading of an ultrasonic sensor; 255.0 when nothing is in range."""

    def true_distance_cm(self, sensor: str) -> float | None:
        """What the sensor would read without a misread; None where the backend cannot know."""

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        """A node decided on a misread; a referee may name it as a cause."""

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        """Command both wheels, in degrees per second (positive drives forward); 0 and 0
        stops them. A remote backend may send the tick's last command at `advance`."""

    def wheel_positions(self) -> tuple[float, float]:
        """Tacho counts of the left and right wheels, in degrees."""

    def stop(self) -> None:
        """Stop both motors now, remote or not: the runner's stop when a run ends."""

    def now(self) -> float:
        """The backend's clock, in seconds."""

    def advance(self, until_s: float) -> None:
        """Let time pass until the clock reads `until_s` (simulate, or sleep on hardware)."""

    def verdict(self) -> Verdict | None:
        """The backend's judgement that the run is over, or None."""

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        """Judge the runner's ending (tree success, tree failure, timeout): did the robot
        really escape, and why did it fail? None: no referee."""

    def pose(self) -> tuple[float, float, float] | None:
        """True pose (x cm, y cm, heading deg) where the backend knows it, else None."""

    def close(self) -> None:
        """Release devices; the motors must already be stopped."""


def checked_reading(sensor: str, value: object) -> float:
    """A distance as a float, or a clear error naming the sensor and the value."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MazebotError(f"sensor '{sensor}' gave {value!r}, which is not a distance in cm")
    reading = float(value)
    if math.isnan(reading) or reading < 0 or reading > NOTHING_IN_RANGE_CM:
        raise MazebotError(
            f"sensor '{sensor}' gave {reading!r} cm; a reading must be between 0 and "
            f"{NOTHING_IN_RANGE_CM:g} cm"
        )
    return reading


@dataclass(frozen=True)
class BackendOptions:
    """What the runner hands a backend factory (entry point group `mazebot.backends`)."""

    profile: RobotProfile
    maze: str | None = None  # maze file, for the simulator
    scenario: str | None = None  # script file, for the mock
    seed: int = 0
    preset: str | None = None  # a named set of model overrides from the robot profile
    address: str | None = None  # host of an EV3 reached over a link
    cell_cm: float | None = None  # the maze's cell size, overriding its own (or the contest's)
    ends_own_run: bool = False  # the tree's success ends the run, not reaching the goal
    link: str = "agent"  # how the EV3 at `address` is reached: its agent, or RPyC


class BackendFactory(Protocol):
    """A backend entry point: called with the options, returns a ready Robot."""

    def __call__(self, options: BackendOptions) -> Robot: ...
