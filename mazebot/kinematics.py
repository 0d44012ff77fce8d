"""Differential-drive kinematics: centimetres and heading degrees to wheel degrees and back.

The one place where the robot profile's wheel diameter and track width are used, so a
90 degree turn is computed the same way in the simulator and on the brick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mazebot.profile import RobotProfile


@dataclass(frozen=True)
class Kinematics:
    """Conversions for one robot; angles positive counter-clockwise (to the left)."""

    wheel_diameter_cm: float
    track_width_cm: float

    @classmethod
    def of(cls, profile: RobotProfile) -> Kinematics:
        return cls(profile.wheel_diameter_cm, profile.track_width_cm)

    @property
    def cm_per_wheel_deg(self) -> float:
        return math.pi * self.wheel_diameter_cm / 360.0

    def wheel_deg(self, distance_cm: float) -> float:
        """Wheel rotation that rolls the robot `distance_cm`."""
        return distance_cm / self.cm_per_wheel_deg

    def distance_cm(self, wheel_deg: float) -> float:
        """Distance rolled by a wheel that turned `wheel_deg`."""
        return wheel_deg * self.cm_per_wheel_deg

    def spin_wheel_deg(self, heading_deg: float) -> float:
        """Rotation of each wheel (right forward, left backward) that turns the robot in place."""
        arc_cm = math.pi * self.track_width_cm * heading_deg / 360.0
        return self.wheel_deg(arc_cm)

    def wheel_speeds(self, speed_cm_s: float, turn_deg_s: float = 0.0) -> tuple[float, float]:
        """Left and right wheel speeds (deg/s) for a forward speed and a turn rate."""
        forward = self.wheel_deg(speed_cm_s)
        spin = self.spin_wheel_deg(turn_deg_s)
        return forward - spin, forward + spin

    def travelled_cm(self, left_deg: float, right_deg: float) -> float:
        """Forward distance of the axle's midpoint for the given wheel rotations."""
        return self.distance_cm((left_deg + right_deg) / 2.0)

    def heading_change_deg(self, left_deg: float, right_deg: float) -> float:
        """Change of heading (CCW positive) for the given wheel rotations."""
        arc_cm = self.distance_cm(right_deg - left_deg) / 2.0
        return math.degrees(2.0 * arc_cm / self.track_width_cm)
