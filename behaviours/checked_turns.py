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
from mazebot.behaviours.filtering import Window, enough, median_with
from mazebot.behaviours.mapping import SENSOR_PORTS, median
from mazebot.behaviours.motion import TOLERANCE, approach_speed
from py_trees.common import Status

from mazebot.context import RunContext
from mazebot.ports import In, Port

DEFAULT_HEADINGS = {"front": 0.0, "left": 90.0, "right": -90.0}
"""Where the sensors of the cell ports look, for a robot without mounts in its context."""
SWEEP_WINDOW_S = 0.25
"""The readings of a sweep are medians of this long (a misread is two ticks of five)."""
SWEEPS = 2
"""Sweeps a completion may take: the first may slip as the turn did."""
RISE_CM = 1.0
"""A valley ends when its readings have risen this much (or `PLATEAU`) above its bottom."""
PLATEAU = 0.03
"""Readings within this share of the nearest reading of a sweep are square to the wall."""

JUMP_CM, JUMP_SHARE, JUMP_TICKS = 5.0, 0.3, 5
"""A sweep's median that jumps more than `JUMP_CM` and `JUMP_SHARE` from the last one taken
is misreads (two in a row make up to four medians of five ticks) until it holds for
`JUMP_TICKS` ticks (then it is a wall's edge): it neither ends a valley nor a stretch."""

STRETCH_DEG = 20.0
"""A sweep whose readings pass through the band about the predicted wall for this many
degrees has passed square to it, valley or not."""

OPEN_SHARE = 0.5
"""A sensor turned to look where no wall was near reads at least this share of
`wall_within_cm` (a short turn leaves it on a near wall)."""
LAG_S = 0.08
"""How far the readings of a sweep lag its heading (s): the square it finds is turned back by
that much of the sweep."""
CHECKS = 3
"""Checks a turn may take: a completion is a new turn, and may fall short again."""
FIT_DEG = 5.0
"""How near a square found the other sensors' readings are taken to check it."""
ROUGH = 0.5
"""A square a sweep finds counts only where the other sensors read roughly as predicted,
within this share of the predicted distance (an opening: no nearer than 1 - `ROUGH` of
its least); in a dead end every wall is at the same distance, so one sensor's valley can
be the wrong wall."""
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
class Expect:
    """A wall seen before the turn: which sensor should read it after, and at what."""

    sensor: str
    cm: float
    lateral_cm: float = 0.0  # how far the sensor sits to the left of its line of sight
    open: bool = False  # no wall near was read there: the sensor should read at least `cm`

    def wrong(self, reading: float, tolerance_cm: float) -> bool:
        """Whether a (median) reading after the turn says the turn did not go as planned."""
        if self.open:
            return reading < self.cm
        return abs(reading - self.cm) > tolerance_cm

    def roughly(self, reading: float) -> bool:
        """Whether a reading taken while sweeping, some degrees off square, agrees with the
        prediction: an opening reads far, a wall within `ROUGH` of its distance (or 5 cm)."""
        if self.open:
            return reading >= self.cm * (1 - ROUGH)
        return abs(reading - self.cm) <= max(5.0, self.cm * ROUGH)


def _look(ctx: RunContext, sensor: str, role: str) -> tuple[float, float, float]:
    """A sensor's heading on the robot, how far out along it the sensor sits, and how far
    to the left of the line through the axle along it (which makes its readings of a wall
    lopsided as the robot turns)."""
    mount = ctx.mounts.get(sensor)
    if mount is None:
        return DEFAULT_HEADINGS[role], 0.0, 0.0
    angle = math.radians(mount.heading_deg)
    c, s = math.cos(angle), math.sin(angle)
    return mount.heading_deg, mount.x_cm * c + mount.y_cm * s, mount.x_cm * s - mount.y_cm * c


def expectations(
    ctx: RunContext,
    sensors: Mapping[str, str],
    angle_deg: float,
    before: Mapping[str, float],
    within_cm: float,
) -> list[Expect]:
    """Where the walls read `before` should be read after turning `angle_deg`, nearest
    first, then the openings: a sensor that comes to look where no wall was read within
    `within_cm` should read at least `OPEN_SHARE` of that (a turn that fell short leaves
    it on the wall it looked at before). `sensors` maps front, left, right to the robot's
    sensor names."""
    looks = {name: _look(ctx, name, role) for role, name in sensors.items()}
    found: list[Expect] = []
    for after, (heading_a, out_a, lateral) in looks.items():
        for seen, (heading_b, out_b, _) in looks.items():
            off = (heading_a + angle_deg - heading_b + 180.0) % 360.0 - 180.0
            if abs(off) >= 1.0:
                continue
            if before[seen] < within_cm:
                found.append(Expect(after, before[seen] + out_b - out_a, lateral))
            else:
                found.append(Expect(after, within_cm * OPEN_SHARE, lateral, open=True))
    return sorted(found, key=lambda e: (e.open, e.cm))


def middles(values: Sequence[float]) -> tuple[float, float]:
    """The middle value of readings, twice, or the two middle ones of an even number: a
    turn is judged short only when both are wrong, so a tie between good readings and
    misreads (a misread is held over two ticks) does not make one."""
    ordered = sorted(values)
    half = len(ordered) // 2
    return (
        (ordered[half], ordered[half]) if len(ordered) % 2 else (ordered[half - 1], ordered[half])
    )


def rise_cm(low: float) -> float:
    """How far readings must rise above a valley's bottom to end it: clear of the noise and
    of the lopsided readings of a sensor set to the side."""
    return max(RISE_CM, low * PLATEAU)


class Sweep:
    """The readings of one sensor as the robot turns on, looking for the predicted wall: a
    valley of readings (they fall as the wall comes square and rise again past it) whose
    bottom is near the predicted distance. Medians, so a misread makes no valley."""

    def __init__(
        self, window_s: float, expected: float, band: float, lateral: float, inside: bool = False
    ) -> None:
        """`inside`: the sweep starts in the valley (near square to the wall already)."""
        self.window = Window(window_s)
        self.headings = Window(window_s)
        self.expected, self.band, self.lateral = expected, band, lateral
        self.peak = math.inf if inside else -math.inf  # the highest median since the last valley
        self.valley: list[tuple[float, float]] = []  # (heading, median) since the fall began
        self.near: list[float] = []  # headings of the medians in the band, since they entered it
        self.found: float | None = None  # the heading square to the wall, once known
        self.last: float | None = None  # the last median taken
        self.jumps = 0  # medians in a row that jumped from it

    def median(self, now: float, reading: float) -> float | None:
        """This tick's median with the earlier readings (None: too few yet)."""
        prior = self.window.prior(now)
        return median_with(prior, reading) if enough(prior) else None

    def ends(self, reading: float | None) -> bool:
        """Whether this median ends a valley at the predicted wall: past square to it (the
        readings rise again, or another wall comes nearer)."""
        if reading is None or not self.valley or self._suspect(reading):
            return False
        low = min(m for _, m in self.valley)
        return abs(low - self.expected) <= self.band and self._left(low, reading)

    def _suspect(self, middle: float) -> bool:
        """Whether a median that jumped from the last one taken is not believed yet."""
        if self.last is None:
            return False
        jumped = abs(middle - self.last) > max(JUMP_CM, JUMP_SHARE * self.last)
        return jumped and self.jumps + 1 < JUMP_TICKS

    def _left(self, low: float, reading: float) -> bool:
        """Whether a reading is out of the valley whose bottom is `low`."""
        return reading > low + rise_cm(low) or reading < self.expected - self.band

    def add(self, now: float, heading: float, reading: float) -> None:
        middle = self.median(now, reading)
        past = self.headings.prior(now)
        self.window.add(now, reading)
        self.headings.add(now, heading)
        if middle is None:
            return
        if self._suspect(middle):
            self.jumps += 1
            return
        self.jumps, self.last = 0, middle
        at = median([*past, heading])  # the median belongs to the middle of its window
        stretch = self._stretch(at, middle)
        if self.ends(middle):
            self.found = self._square()
        elif stretch is not None:
            self.found = stretch
        elif self.valley and self._left(min(m for _, m in self.valley), middle):
            self.valley, self.peak = [], middle  # a valley elsewhere: look on
        elif self.valley or middle < self.peak * (1 - PLATEAU):
            self.valley.append((at, middle))
        else:
            self.peak = max(self.peak, middle)

    def _stretch(self, at: float, reading: float) -> float | None:
        """The middle of a stretch of `STRETCH_DEG` or more whose medians were in the band
        about the predicted distance, once a median leaves it; else None. It finds square
        where there was no valley: the readings of a nearer wall beside it rose straight
        into those of the wall (turning out of a corner), with no fall to begin one."""
        if abs(reading - self.expected) <= self.band:
            self.near.append(at)
            return None
        near, self.near = self.near, []
        return self.middle_of(near)

    @staticmethod
    def middle_of(near: Sequence[float]) -> float | None:
        """The middle of a stretch of headings, if it is `STRETCH_DEG` or more."""
        if near and abs(near[-1] - near[0]) >= STRETCH_DEG:
            return (near[0] + near[-1]) / 2
        return None

    def reject(self) -> None:
        """Forget the square just found (another wall's): look on for the next one."""
        self.found, self.near = None, []
        self.peak = self.valley[-1][1] if self.valley else -math.inf
        self.valley = []

    def last_stretch(self) -> float | None:
        """At the end of a sweep: the middle of the stretch it ended in, if long enough."""
        return self.found if self.found is not None else self.middle_of(self.near)

    def _square(self) -> float:
        """The heading in the middle of the valley's readings near its bottom. A sensor set
        to the side of its line of sight comes nearer the wall on one side of square: its
        readings are corrected for that about the estimate, which is then made again."""
        square = self._middle(self.valley)
        for _ in range(3):
            corrected = [
                (h, m + self.lateral * math.sin(math.radians(h - square))) for h, m in self.valley
            ]
            square = self._middle(corrected)
        return square

    @staticmethod
    def _middle(valley: Sequence[tuple[float, float]]) -> float:
        low = min(m for _, m in valley)
        headings = [h for h, m in valley if m <= low * (1 + PLATEAU)]
        return (headings[0] + headings[-1]) / 2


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
        open_ahead: bool = False,
    ) -> None:
        """`turn`: the wheels' target (deg, CCW positive), the cruising rate, and the
        nominal angle the walls move by (a multiple of 90 to be checked). `undo`: a turn
        short with no wall to square to after it is turned back to the wall it began
        square to, and turned again (for a robot that turns in the middle of a cell).
        `open_ahead`: the way the turn faces is known open (a map), so the front should
        read open after it where no sensor looked before (a back turn)."""
        self.name, self.ctx, self.sensors, self.settings = name, ctx, dict(sensors), settings
        self.open_ahead = open_ahead
        self.target, self.cruise, self.nominal = turn
        self.start_deg = ctx.odometry()
        self.expects: list[Expect] = []  # the walls read before the turn, nearest first
        self.expect: Expect | None = None  # the one a completion squares up to
        self.sweep = Sweep(settings.settle_s, math.nan, 0.0, 0.0)
        self.sweep_from = self.goal = 0.0
        self.completed = False  # the sensors found the turn short and it was completed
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
        self.expects = expectations(self.ctx, self.sensors, self.nominal, before, within)
        front = self.sensors["front"]
        if self.open_ahead and all(e.sensor != front for e in self.expects):
            lateral = _look(self.ctx, front, "front")[2]
            self.expects.append(Expect(front, within * OPEN_SHARE, lateral, open=True))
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
        walls = [e for e in wrong({s: self.ctx.distance(s) for s in sensors}) if not e.open]
        walls = walls or [e for e in self.expects if not e.open]
        self.undoing = not walls  # no wall to complete on: back to square, and turn again
        self.expect = walls[0] if walls else self.walls_before[0]
        self.completed = True
        self.checks += 1
        self.sweeps = 0
        self._enter("sweep")
        self._start_sweep()
        return Status.RUNNING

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
        band = self.settings.tolerance_cm + self.expect.cm * PLATEAU
        expect = self.expect
        self.sweep = Sweep(SWEEP_WINDOW_S, expect.cm, band, expect.lateral_cm, self.undoing)
        self.looks = {e.sensor: Window(SWEEP_WINDOW_S) for e in self._others()}
        self.looks_at = Window(SWEEP_WINDOW_S)
        self.seen: list[tuple[Expect, float, float]] = []  # (prediction, heading, median)
        self.sweep_from = self.heading()
        self.sweeps += 1

    def _others(self) -> list[Expect]:
        """The predictions a square found by the sweep must also fit (none when undoing:
        then the square is the one the turn began at)."""
        if self.undoing:
            return []
        return [e for e in self.expects if self.expect is None or e.sensor != self.expect.sensor]

    def _look_around(self, now: float, heading: float) -> None:
        """Note the other sensors' medians along the sweep, each at the middle heading of
        its window (as the sweep's own)."""
        at = median([*self.looks_at.prior(now), heading])
        self.looks_at.add(now, heading)
        for expect in self._others():
            look, reading = self.looks[expect.sensor], self.ctx.distance(expect.sensor)
            self.seen.append((expect, at, median([*look.prior(now), reading])))
            look.add(now, reading)

    def _fits(self, square: float) -> bool:
        """Whether the other sensors read roughly as predicted within `FIT_DEG` of a square
        the sweep found, in one median at least (misreads in a row can make a few; where
        they did not read there, it fits)."""
        for expect in self._others():
            near = [m for e, h, m in self.seen if e is expect and abs(h - square) <= FIT_DEG]
            if near and not any(expect.roughly(m) for m in near):
                return False
        return True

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
        self._look_around(now, heading)
        if sweep.found is not None and sweep.found != found:
            if not self._fits(sweep.found):
                sweep.reject()  # square to a wall, but not the predicted one: sweep on
            done = sweep.found is not None  # a stretch ends the sweep as a valley does
        if not done and abs(heading - self.sweep_from) >= self.settings.sweep_deg:
            sweep.found = sweep.last_stretch()
            if (
                sweep.found is None and self.sweeps < SWEEPS
            ):  # no wall where predicted: the sweep slipped too?
                self._start_sweep()
                self.ctx.stop()  # a new turn: the tyres grip again
                return Status.RUNNING
            done = True
        if done:
            found = sweep.found  # None: never square to it, so trust the wheels
            lag = math.copysign(self.settings.sweep_speed_deg_s * LAG_S, self._sweep_sign())
            self.goal = self.target if found is None else found - lag
            if found is None:
                self.checks = CHECKS  # the sensors cannot tell more: no more checks
            self._enter("back")
            return self._back()
        self.ctx.drive(0.0, math.copysign(self.settings.sweep_speed_deg_s, self._sweep_sign()))
        return Status.RUNNING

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
