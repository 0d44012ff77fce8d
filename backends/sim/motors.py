"""The motor model: two speed-regulated wheels and the slip of in-place turns.

Each wheel's speed follows its command with a first-order lag and saturates at the motor's
maximum; its tacho integrates what the wheel did, in whole degrees. When a turn slips, a
fraction of the wheels' rotation against each other does not turn the robot: the tachos
count a full turn while the body turns less (the paper's "incomplete turn").
"""

from __future__ import annotations

import math
import random

from mazebot.profile import MotorModel


class Motor:
    """One EV3 large motor under speed regulation."""

    __slots__ = ("_dt", "_kept", "_max", "_mean_kept", "angle_deg", "speed_deg_s", "target_deg_s")

    def __init__(self, max_deg_s: float, time_constant_s: float, dt: float) -> None:
        self._max = max_deg_s
        self._dt = dt
        # Exact over a step with a constant command: the share of the speed error left at
        # the end of the step, and on average during it.
        self._kept = math.exp(-dt / time_constant_s)
        self._mean_kept = time_constant_s * (1.0 - self._kept) / dt
        self.target_deg_s = 0.0
        self.speed_deg_s = 0.0
        self.angle_deg = 0.0

    def command(self, deg_s: float) -> None:
        """Set the speed to regulate to, saturated at the motor's maximum."""
        self.target_deg_s = max(-self._max, min(self._max, deg_s))

    def step(self) -> float:
        """Advance one physics step; returns the wheel's mean speed during it."""
        target = self.target_deg_s
        error = self.speed_deg_s - target
        mean = target + error * self._mean_kept
        self.speed_deg_s = target + error * self._kept
        self.angle_deg += mean * self._dt
        return mean

    @property
    def tacho_deg(self) -> int:
        """The encoder's count: whole degrees."""
        return round(self.angle_deg)


class Drive:
    """Left and right motors; how much of their rotation turns the robot."""

    def __init__(self, model: MotorModel, max_deg_s: float, dt: float, rng: random.Random) -> None:
        self.model = model
        self.left = Motor(max_deg_s, model.time_constant_s, dt)
        self.right = Motor(max_deg_s, model.time_constant_s, dt)
        self.rng = rng
        self.turning = False
        self.turn_kept = 1.0  # the share of the wheels' spin that turns the body
        self.turn_slipped = False  # the model made the latest turn slip
        self.slipped_turns = 0

    def command(self, left_deg_s: float, right_deg_s: float) -> None:
        """New speed commands; a turn that starts here may slip."""
        turning = abs(right_deg_s - left_deg_s) > abs(right_deg_s + left_deg_s)
        if turning and not self.turning:
            p = self.model.turn_slip_probability
            slips = p > 0.0 and self.rng.random() < p
            self.turn_kept = 1.0 - self.model.turn_slip_fraction if slips else 1.0
            self.slipped_turns += slips
            self.turn_slipped = slips
        elif not turning and (left_deg_s or right_deg_s):
            self.turn_kept = 1.0  # driving again: the slip ends with the turn
        self.turning = turning
        self.left.command(left_deg_s)
        self.right.command(right_deg_s)

    def step(self) -> tuple[float, float]:
        """Advance the motors; the body's forward and spin wheel speeds (deg/s) for this step.

        Spin is half the right wheel's speed minus the left's, after slip.
        """
        left = self.left.step()
        right = self.right.step()
        return (left + right) * 0.5, (right - left) * 0.5 * self.turn_kept

    def tachos(self) -> tuple[int, int]:
        return self.left.tacho_deg, self.right.tacho_deg
