"""Checked turns: turn by the wheels, then ask the sensors whether the body followed.

The wheels' tachos count a full turn when the tyres slip and the body turns less (the
paper's "incomplete turn"); only the sensors can tell. Standing still before a quarter or
half turn, the robot measures each sensor (medians, so a misread is outvoted); the turn
moves each wall it saw to another sensor (after a right turn the wall ahead is on the
left), so the readings predict what the sensors should read after it. When the nearest
such wall is not where predicted, or a sensor turned to look where no wall was near still
reads one, the turn fell short: the robot sweeps on in the turn's direction with that
sensor on the wall, and turns back to the middle of the stretch where it read the wall
nearest, square to it (less the lag of the readings behind the sweep). A completion is a
turn too, and may fall short again: it is checked the same way, up to `CHECKS` times.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mazebot.behaviours.action import Action, timeout_port
from mazebot.behaviours.filtering import Window, enough
from mazebot.behaviours.mapping import SENSOR_PORTS, median
from mazebot.behaviours.motion import TOLERANCE, approach_speed
from mazebot.behaviours.sweep import PLATEAU, SWEEP_WINDOW_S, Sweep
from mazebot.behaviours.turn_predictions import Expect, expectations, middles, with_map
from py_trees.common import Status

from mazebot.context import RunContext
from mazebot.ports import In, Port
from mazebot.robot import NOTHING_IN_RANGE_CM

SWEEPS = 2
"""Sweeps a completion may take: the first may slip as the turn did."""
MAP_SWEEP_SLOWER = 3.0
"""How many times slower a completion sweeps for a wall only the map predicts."""
LAG_S = 0.08
"""How far the readings of a sweep lag its heading (s): the square it finds is turned back by
that much of the sweep."""
CHECKS = 3
"""Checks a turn may take: a completion is a new turn, and may fall short again."""
FIT_DEG = 5.0
"""How near a square found the other sensors' readings are taken to check it."""
SPLIT_SETTLES = 3
"""A check whose readings are split measures on, up to this many times `settle_s`."""
SETTLED = 0.8
"""The share of a sensor's readings that must agree for a check to decide on them before
`SPLIT_SETTLES`: misreads come in runs of three or four often enough over a maze."""


CHECK_PORTS: tuple[Port, ...] = (
    In("tolerance_cm", float, 2.0, "cm", "a wall this close to where predicted: turned", low=0),
    In("wall_within_cm", float, 60.0, "cm", "walls nearer than this before the turn are checked"),
    In("settle_s", float, 0.5, "s", "how long to measure before and after the turn", low=0),
    In("sweep_speed_deg_s", float, 60.0, "deg/s", "turn rate when completing a turn", low=1),
    In("sweep_deg", float, 120.0, "deg", "the farthest a completion sweeps", low=0),
    In(
        "agree_share",
        float,
        0.8,
        doc="the share of each sensor's readings before the turn that must agree, else it"
        " reads on (up to three times settle_s)",
        low=0.5,
    ),
)
"""The ports of the check, shared by every node that checks its turns."""


@dataclass(frozen=True)
class CheckSettings:
    """How a turn is checked and completed (the values of `CHECK_PORTS`)."""

    tolerance_cm: float
    wall_within_cm: float
    settle_s: float
    sweep_speed_deg_s: float
    sweep_deg: float
    agree_share: float

    @classmethod
    def of(cls, node: object) -> CheckSettings:
        return cls(*(getattr(node, port.name) for port in CHECK_PORTS))


class CheckedTurn:
    """The phases of one checked turn, ticked by the node that owns it: measure, turn by the
    wheels, measure, and if the nearest wall is not where predicted, complete the turn."""

    def __init__(
        self,
        name: str,
        ctx: RunContext,
        sensors: Mapping[str, str],
        turn: tuple[float, float, float],
        settings: CheckSettings,
        undo: bool = False,
        mapped: Mapping[str, tuple[float, bool]] | None = None,
    ) -> None:
        """`turn`: the wheels' target (deg, CCW positive), the cruising rate, and the
        nominal angle the walls move by (a multiple of 90 to be checked). `undo`: a turn
        short with no wall to square to after it is turned back to the wall it began
        square to, and turned again (for a robot that turns in the middle of a cell).
        `mapped`: what a map says front, left and right should read after the turn
        (`turn_predictions.with_map`)."""
        self.name, self.ctx, self.sensors, self.settings = name, ctx, dict(sensors), settings
        self.mapped = mapped or {}
        self.target, self.cruise, self.nominal = turn
        self.start_deg = ctx.odometry()
        self.expects: list[Expect] = []  # the walls read before the turn, nearest first
        self.expect: Expect | None = None  # the one a completion squares up to
        self.sweep = Sweep(settings.settle_s, math.nan, 0.0, 0.0)
        self.sweep_from = self.goal = 0.0
        self.sweeps = 0
        self.checks = 0  # completions so far
        self.undoing = False  # turning back to where the turn began, to turn again
        self.walls_before: list[Expect] = []  # the walls read before, where they were read
        self.undo = undo
        self._enter("before")

    def _enter(self, phase: str) -> None:
        self.phase, self.phase_s = phase, self.ctx.now()
        goal = self.goal if phase == "back" else self.target
        self.direction = 1.0 if goal >= self.heading() else -1.0
        self.windows = {s: Window(self.settings.settle_s + 1.0) for s in self.sensors.values()}

    def heading(self) -> float:
        """How far the wheels have turned since the turn began (deg, CCW positive)."""
        left, right = self.ctx.odometry()
        return self.ctx.kinematics.heading_change_deg(
            left - self.start_deg[0], right - self.start_deg[1]
        )

    def step(self) -> Status:
        return {
            "before": self._before,
            "turn": self._turn,
            "after": self._after,
            "sweep": self._sweep,
            "back": self._back,
        }[self.phase]()

    def _measured(self) -> bool:
        """Read every sensor standing still; True once they have been read for `settle_s`
        and `agree_share` of each sensor's readings are near their median (misreads in a
        row can make the median; then it reads on, up to `SPLIT_SETTLES` times as long)."""
        now = self.ctx.now()
        for sensor, window in self.windows.items():
            window.add(now, self.ctx.distance(sensor))
        waited = now - self.phase_s
        if waited < self.settings.settle_s:
            return False
        return waited >= SPLIT_SETTLES * self.settings.settle_s or all(
            self._agree(w.values()) for w in self.windows.values()
        )

    def _agree(self, values: Sequence[float]) -> bool:
        """Whether `agree_share` of the readings are within the check's band of their
        median (two thirds or more: the median is one of them, not a misread)."""
        middle = median(values)
        band = self.settings.tolerance_cm + middle * PLATEAU
        agreed = sum(abs(v - middle) <= band for v in values)
        return agreed >= self.settings.agree_share * len(values)

    def _before(self) -> Status:
        if not self._measured():
            return Status.RUNNING
        before = {s: median(w.values()) for s, w in self.windows.items()}
        within, undo_ok = self.settings.wall_within_cm, self.undo
        read = expectations(self.ctx, self.sensors, self.nominal, before, within)
        self.expects = with_map(self.ctx, self.sensors, self.mapped, read, within)
        self.walls_before = expectations(self.ctx, self.sensors, 0.0, before, within)
        self.walls_before = [e for e in self.walls_before if not e.open and undo_ok]
        self._enter("turn")
        return self._turn()

    def _toward(self, goal: float, cruise: float) -> bool:
        """Turn toward a wheel heading; False once there or past it (and stopped): the
        tachos count whole degrees, so the heading moves in steps."""
        remaining = goal - self.heading()
        if remaining * self.direction <= TOLERANCE:
            self.ctx.stop()
            return False
        speed = approach_speed(abs(remaining), cruise)
        self.ctx.drive(0.0, math.copysign(speed, remaining))
        return True

    def _turn(self) -> Status:
        if self._toward(self.target, abs(self.cruise)):
            return Status.RUNNING
        if not any(not e.open for e in self.expects) and not self.walls_before:
            return Status.SUCCESS  # no wall near to check against: the wheels have it
        self._enter("after")
        return Status.RUNNING

    def _after(self) -> Status:
        """Standing still after the turn: is every wall read before where it was predicted,
        and every opening open? If not, the turn is completed on the nearest wall that is
        not where predicted (or, if only an opening is wrong, the nearest wall), and checked
        again (`CHECKS` in all: a completion may fall short too)."""
        now, tolerance = self.ctx.now(), self.settings.tolerance_cm
        sensors = tuple(dict.fromkeys(e.sensor for e in self.expects))
        prior = {s: self.windows[s].prior(now) for s in sensors}
        reading = {s: self.ctx.distance(s) for s in sensors}
        waited = now - self.phase_s
        if (
            waited < self.settings.settle_s
            or not all(map(enough, prior.values()))
            or (waited < SPLIT_SETTLES * self.settings.settle_s and self._split(prior, reading))
        ):
            for sensor in sensors:
                self.windows[sensor].add(now, reading[sensor])
            return Status.RUNNING

        def wrong(r: Mapping[str, float]) -> list[Expect]:
            return [
                e
                for e in self.expects
                if all(e.wrong(m, tolerance) for m in middles([*prior[e.sensor], r[e.sensor]]))
            ]

        if self.ctx.decide(self.name, sensors, lambda r: not wrong(r)):
            return Status.SUCCESS
        if self.checks >= CHECKS:
            return Status.SUCCESS  # as square as the sensors could make it: drive on
        self.expect = self._square_to(wrong({s: self.ctx.distance(s) for s in sensors}))
        self.checks += 1
        self.sweeps = 0
        self._enter("sweep")
        self._start_sweep()
        return Status.RUNNING

    def _square_to(self, wrong: list[Expect]) -> Expect:
        """The wall a completion squares up to: the nearest wall read before the turn that
        is not where predicted, else the nearest read at all; without one, the wall the turn
        began square to (undoing the turn: `undoing`); without that either, a wall the map
        knows (a far one, swept slowly: an open junction)."""
        read = [e for e in self.expects if not e.open and not e.by_map]
        walls = [e for e in wrong if e in read] or read
        self.undoing = not walls and bool(self.walls_before)
        if walls or self.undoing:
            return walls[0] if walls else self.walls_before[0]
        mapped = [e for e in self.expects if not e.open]
        return next((e for e in wrong if e in mapped), mapped[0])

    def _split(self, prior: Mapping[str, list[float]], reading: Mapping[str, float]) -> bool:
        """Whether the readings are split: no prediction is wrong by `SETTLED` of its
        sensor's readings (that alone makes the turn short), and some prediction is
        neither right nor wrong by that share (misreads in a row, a run of three or four
        is not rare over a maze). Then the check measures on rather than decide."""
        split = False
        for expect in self.expects:
            values = [*prior[expect.sensor], reading[expect.sensor]]
            wrong = sum(expect.wrong(v, self.settings.tolerance_cm) for v in values)
            if wrong >= SETTLED * len(values):
                return False
            split = split or wrong > (1 - SETTLED) * len(values)
        return split

    def _start_sweep(self) -> None:
        assert self.expect is not None
        band = self.settings.tolerance_cm + self.expect.slack_cm + self.expect.cm * PLATEAU
        expect = self.expect
        self.sweep = Sweep(SWEEP_WINDOW_S, expect.cm, band, expect.lateral_cm, self.undoing)
        self.looks = {e.sensor: Window(SWEEP_WINDOW_S) for e in self._others()}
        self.seen: list[tuple[Expect, float, float]] = []  # (prediction, heading, median)
        self.sweep_from = self.heading()
        self.sweeps += 1

    def _others(self) -> list[Expect]:
        """The predictions a square found by the sweep must also fit (none when undoing:
        then the square is the one the turn began at)."""
        if self.undoing:
            return []
        return [e for e in self.expects if self.expect is None or e.sensor != self.expect.sensor]

    def _look_around(self, now: float) -> None:
        """Note the other sensors' medians along the sweep, each at the middle heading of
        the sweep's window (after the sweep has taken this tick's heading)."""
        at = median(self.sweep.headings.prior(now))
        for expect in self._others():
            look, reading = self.looks[expect.sensor], self.ctx.distance(expect.sensor)
            self.seen.append((expect, at, median([*look.prior(now), reading])))
            look.add(now, reading)

    def _fits(self, square: float) -> bool:
        """Whether the other sensors read roughly as predicted within `FIT_DEG` of a square
        the sweep found, in one median at least (misreads in a row can make a few; where
        they did not read there, it fits). Where a wall is predicted and they read nothing
        in range there, twice as far about it is asked: a burst of misreads makes a few
        such medians, a way open where the wall should be makes them all along."""
        for expect in self._others():
            near = self._seen_about(expect, square, FIT_DEG)
            if not expect.open and all(m >= NOTHING_IN_RANGE_CM for m in near):
                near = self._seen_about(expect, square, 2 * FIT_DEG)
            if near and not any(expect.roughly(m) for m in near):
                return False
        return True

    def _seen_about(self, expect: Expect, square: float, within_deg: float) -> list[float]:
        """The medians a sensor read along the sweep within `within_deg` of a square."""
        return [m for e, h, m in self.seen if e is expect and abs(h - square) <= within_deg]

    def _sweep(self) -> Status:
        """Turn on in the turn's direction until the sensor has passed square to the wall."""
        assert self.expect is not None
        sensor, sweep = self.expect.sensor, self.sweep
        now, heading = self.ctx.now(), self.heading()
        done = self.ctx.decide(
            self.name, (sensor,), lambda r: sweep.ends(sweep.median(now, r[sensor]))
        )
        found = sweep.found
        sweep.add(now, heading, self.ctx.distance(sensor))
        self._look_around(now)
        if sweep.found is not None and sweep.found != found:
            if not self._fits(sweep.found):
                sweep.reject()  # square to a wall, but not the predicted one: sweep on
            done = sweep.found is not None  # a stretch ends the sweep as a valley does
        if not done and abs(heading - self.sweep_from) >= self.settings.sweep_deg:
            sweep.found = sweep.last_stretch()
            if sweep.found is None and self.sweeps < SWEEPS:  # none: the sweep slipped too?
                self._start_sweep()
                self.ctx.stop()  # a new turn: the tyres grip again
                return Status.RUNNING
            done = True
        if done:
            found = sweep.found  # None: never square to it, so trust the wheels
            lag = math.copysign(self._sweep_rate() * LAG_S, self._sweep_sign())
            self.goal = self.target if found is None else found - lag
            if found is None:
                self.checks = CHECKS  # the sensors cannot tell more: no more checks
            self._enter("back")
            return self._back()
        self.ctx.drive(0.0, math.copysign(self._sweep_rate(), self._sweep_sign()))
        return Status.RUNNING

    def _sweep_rate(self) -> float:
        """The sweep's turn rate: a far wall the map predicts is square for a few degrees
        only, so it is swept at a third of the rate, for as many readings."""
        slow = self.expect is not None and self.expect.by_map
        return self.settings.sweep_speed_deg_s / (MAP_SWEEP_SLOWER if slow else 1.0)

    def _sweep_sign(self) -> float:
        """On in the turn's direction; back against it to undo a turn."""
        return -self.target if self.undoing else self.target

    def _back(self) -> Status:
        """Turn back to the heading square to the wall (or, without one, the wheels')."""
        if self._toward(self.goal, self.settings.sweep_speed_deg_s):
            return Status.RUNNING
        if self.undoing:  # square again where the turn began: turn again from here
            self.undoing = False
            self.start_deg = self.ctx.odometry()
            self._enter("turn")
            return Status.RUNNING
        self._enter("after")  # the completion was a turn too: check it
        return Status.RUNNING


class TurnChecked(Action):
    """Turn in place by a signed angle, checked by the sensors and completed if it fell short.

    A turn of a multiple of 90 degrees is checked against the walls read before it (the
    paper's incomplete turn: the wheels turned 90, the body less); other angles are turned
    by the wheels alone."""

    ports = (
        In("angle_deg", float, unit="deg", doc="how far to turn; positive is counter-clockwise"),
        In("speed_deg_s", float, 45.0, "deg/s", "cruising turn rate", low=1),
        *SENSOR_PORTS,
        *CHECK_PORTS,
        timeout_port(30.0),
    )
    angle_deg: float
    speed_deg_s: float
    front: str
    left: str
    right: str

    def initialise(self) -> None:
        super().initialise()
        sensors = {"front": self.front, "left": self.left, "right": self.right}
        quarters = self.angle_deg / 90.0
        nominal = self.angle_deg if quarters == round(quarters) else math.nan
        turn = (self.angle_deg, self.speed_deg_s, nominal)
        self.check = CheckedTurn(self.name, self.ctx, sensors, turn, CheckSettings.of(self))

    def step(self) -> Status:
        return self.check.step()

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.SUCCESS:
            self.ctx.stats.turns += 1
