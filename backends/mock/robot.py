"""The mock robot: ideal motors, scripted sensors, and a record of every motor command.

Time is simulated: `advance` moves the clock and integrates the wheels exactly, never
sleeps. Odometry (distance driven and heading, from the wheel positions through
`mazebot.kinematics`) chooses the scenario's segment and feeds its readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from mazebot.backends.mock.script import Scenario, load_scenario

from mazebot.errors import MazebotError, unknown
from mazebot.kinematics import Kinematics
from mazebot.profile import RobotProfile
from mazebot.robot import BackendFactory, BackendOptions, Verdict
from mazebot.shipped import DEFAULT_SCENARIO

SCENARIOS_DIR = DEFAULT_SCENARIO.parent

_EPS_S = 1e-9  # a segment end this close past the end of an advance still happens in it


@dataclass(frozen=True)
class Command:
    """One wheel speed command (after clamping), at the mock's clock."""

    time_s: float
    left_deg_s: float
    right_deg_s: float


class Odometry(NamedTuple):
    """Dead reckoning from the wheel positions: signed distance forward, heading change."""

    distance_cm: float
    heading_deg: float


class MockRobot:
    """A Robot with ideal motors whose sensors follow a Scenario."""

    sensor_names: tuple[str, ...]

    def __init__(self, profile: RobotProfile, scenario: Scenario) -> None:
        strangers = sorted(scenario.sensors - set(profile.sensors))
        if strangers:
            raise MazebotError(
                f"{scenario.file or 'scenario'}: {unknown('sensor', strangers[0], profile.sensors)}"
            )
        self.profile = profile
        self.scenario = scenario
        self.sensor_names = profile.sensor_names
        self.kinematics = Kinematics.of(profile)
        self.commands: list[Command] = []
        self.segment = 0  # index of the current segment
        self.closed = False
        self._time_s = 0.0
        self._speeds = (0.0, 0.0)
        self._wheels = (0.0, 0.0)
        self._xy = (0.0, 0.0)
        self._segment_start = (0.0, Odometry(0.0, 0.0))

    @classmethod
    def from_options(cls, options: BackendOptions) -> MockRobot:
        """The backend entry point: the scenario file of the options, else scenarios/paper.yaml."""
        path = options.scenario or DEFAULT_SCENARIO
        return cls(options.profile, load_scenario(path, options.profile.sensor_names))

    # -- the Robot interface

    def distance_cm(self, sensor: str) -> float:
        if sensor not in self.profile.sensors:
            raise MazebotError(unknown("sensor", sensor, self.sensor_names))
        start_s, start = self._segment_start
        driven_cm = self.odometry().distance_cm - start.distance_cm
        segment = self.scenario.segments[self.segment]
        return segment.reading(sensor, driven_cm, self._time_s - start_s)

    def true_distance_cm(self, sensor: str) -> float | None:
        return None  # no one knows what the sensor should have read

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        pass  # no referee to tell

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        if not (math.isfinite(left_deg_s) and math.isfinite(right_deg_s)):
            raise MazebotError(f"wheel speeds must be finite, got {left_deg_s!r}, {right_deg_s!r}")
        limit = self.profile.max_wheel_speed_deg_s
        left, right = (min(max(s, -limit), limit) for s in (left_deg_s, right_deg_s))
        self._command(float(left), float(right))

    def wheel_positions(self) -> tuple[float, float]:
        return self._wheels

    def stop(self) -> None:
        self._command(0.0, 0.0)

    def now(self) -> float:
        return self._time_s

    def advance(self, until_s: float) -> None:
        """Integrate up to `until_s`, switching segments at the exact moment each one ends."""
        while self._time_s < until_s:
            end_s = self._time_s + self._time_to_segment_end()
            switch = end_s <= until_s + _EPS_S
            end_s = min(end_s, until_s)
            self._integrate(end_s - self._time_s)
            self._time_s = end_s
            if switch:
                self.segment += 1
                self._segment_start = (self._time_s, self.odometry())

    def verdict(self) -> Verdict | None:
        return None  # the mock has no referee

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        return None

    def pose(self) -> tuple[float, float, float]:
        """Dead-reckoned pose from (0, 0, 0): x, y in cm, heading in degrees in [-180, 180)."""
        heading = (self.odometry().heading_deg + 180.0) % 360.0 - 180.0
        return (*self._xy, heading)

    def close(self) -> None:
        self.closed = True

    # -- the mock's own

    def odometry(self) -> Odometry:
        """Distance and heading change since the start of the run."""
        left, right = self._wheels
        k = self.kinematics
        return Odometry(k.travelled_cm(left, right), k.heading_change_deg(left, right))

    def _command(self, left_deg_s: float, right_deg_s: float) -> None:
        self._speeds = (left_deg_s, right_deg_s)
        self.commands.append(Command(self._time_s, left_deg_s, right_deg_s))

    def _time_to_segment_end(self) -> float:
        if self.segment == len(self.scenario.segments) - 1:
            return math.inf
        segment = self.scenario.segments[self.segment]
        start_s, start = self._segment_start
        times = [math.inf]
        if segment.ends_after_s is not None:
            times.append(start_s + segment.ends_after_s - self._time_s)
        if segment.ends_after_turn_deg is not None:
            limit = segment.ends_after_turn_deg
            turned = self.odometry().heading_deg - start.heading_deg
            rate = self.kinematics.heading_change_deg(*self._speeds)
            if abs(turned) >= limit:
                times.append(0.0)
            elif rate > 0:
                times.append((limit - turned) / rate)
            elif rate < 0:
                times.append((limit + turned) / -rate)
        return max(0.0, min(times))

    def _integrate(self, dt: float) -> None:
        """Constant wheel speeds for `dt` seconds: the robot follows an exact arc."""
        left, right = self._speeds
        speed = self.kinematics.travelled_cm(left, right)
        turn = math.radians(self.kinematics.heading_change_deg(left, right))
        h0 = math.radians(self.odometry().heading_deg)
        x, y = self._xy
        if abs(turn * dt) < 1e-12:
            x += speed * dt * math.cos(h0)
            y += speed * dt * math.sin(h0)
        else:
            h1 = h0 + turn * dt
            x += speed / turn * (math.sin(h1) - math.sin(h0))
            y -= speed / turn * (math.cos(h1) - math.cos(h0))
        self._xy = (x, y)
        self._wheels = (self._wheels[0] + left * dt, self._wheels[1] + right * dt)


MockBackend: BackendFactory = MockRobot.from_options
"""The `mazebot.backends` entry point `mock`: BackendOptions -> Robot."""
