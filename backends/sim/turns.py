"""Incomplete turns: in-place turns of the wheels that the body did not follow.

An in-place turn episode runs from the first turning wheel command (|r - l| > |r + l|, as
`Drive.command` decides) to the next command that is not turning (a stop included). The
wheels' turn is what their tachos say through the kinematics; the body's is its true
rotation. An episode whose wheels turned at least `Rules.turn_check_min_deg` is incomplete
when the body turned more than `Rules.turn_tolerance_deg` less: it slipped (the motor model
said so) or it was blocked (a wall held the body). A robot that checks its turns completes
one that fell short before it drives on: the incomplete turns since the last drive are made
good when, at the next drive, the body has turned as far as the first of them meant to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mazebot.backends.sim.referee import Rules

from mazebot.kinematics import Kinematics


@dataclass(frozen=True)
class IncompleteTurn:
    """A turn that fell short: degrees the wheels turned, degrees the body turned."""

    target_deg: float  # signed, CCW positive
    turned_deg: float  # the body's rotation toward the target (negative: the other way)
    slipped: bool

    @property
    def what(self) -> str:
        how = "slipped" if self.slipped else "blocked"
        return f"turned {self.turned_deg:.0f}° of {abs(self.target_deg):.0f}° ({how})"


class TurnWatch:
    """Follows the wheel commands and reports each incomplete turn as it ends."""

    def __init__(self, kinematics: Kinematics, rules: Rules) -> None:
        self.kinematics = kinematics
        self.rules = rules
        self._start: tuple[float, tuple[int, int], bool] | None = None
        # the first short turn since the last drive: the body's angle at its start (rad)
        # and the wheels' turn (deg)
        self._short_since: tuple[float, float] | None = None

    def command(
        self, turning: bool, slipped: bool, angle_rad: float, tachos: tuple[int, int]
    ) -> IncompleteTurn | None:
        """After each wheel command: is the robot turning, did the model make it slip, the
        body's angle (continuous) and the tachos. An episode that ends short is returned."""
        if turning:
            if self._start is None:
                self._start = (angle_rad, tachos, slipped)
            return None
        if self._start is None:
            return None
        start_rad, (left0, right0), slipped = self._start
        self._start = None
        wheels = self.kinematics.heading_change_deg(tachos[0] - left0, tachos[1] - right0)
        if abs(wheels) < self.rules.turn_check_min_deg:
            return None
        body = math.degrees(angle_rad - start_rad)
        turned = body if wheels > 0 else -body
        if abs(wheels) - turned <= self.rules.turn_tolerance_deg:
            return None
        if self._short_since is None:
            self._short_since = (start_rad, wheels)
        return IncompleteTurn(round(wheels, 1), round(turned, 1), slipped)

    def drive(self, angle_rad: float) -> bool | None:
        """At a command that drives on (not turning): whether the incomplete turns since the
        last drive were made good, the body having turned as far as the first of them meant
        to, within `Rules.turn_tolerance_deg`; None if there was none."""
        if self._short_since is None:
            return None
        start_rad, wheels = self._short_since
        self._short_since = None
        body = math.degrees(angle_rad - start_rad)
        return abs(wheels - body) <= self.rules.turn_tolerance_deg
