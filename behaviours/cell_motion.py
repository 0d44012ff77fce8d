"""Cell motion: drive whole cells and turn to a heading, keeping the pose on the blackboard.

DriveCells measures distance with the wheels, keeps to the middle of the road with the
side sensors where there are walls (their readings say how far off the middle the robot
is, and how their distance changes along the road says its heading), and near the end
trusts the front wall, when there is one, over the wheels. The heading error the walls
reveal stays in the pose, and TurnTo turns it away.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

from mazebot.behaviours.action import timeout_port
from mazebot.behaviours.checked_turns import CHECK_PORTS, CheckedTurn, CheckSettings
from mazebot.behaviours.mapping import SENSOR_PORTS, centred_cm, median
from mazebot.behaviours.motion import ByOdometry, TurnInPlace
from mazebot.behaviours.parallel import heading_of
from py_trees.common import Status

from mazebot.cell_map import DIRECTIONS, SIDE_CHOICES, SIDES, CellMap, CellPose, robot_side
from mazebot.ports import Entry, In

HEADING_GAIN = 3.0  # deg/s of turn for each degree off the road's direction
OFFSET_GAIN = 6.0  # deg/s of turn for each cm off the road's middle
MAX_STEER_DEG_S = 45.0
SLOPE_WINDOW = 20  # ticks of wall readings that estimate the heading
SLOPE_BLEND = 0.1  # how much of each new estimate enters the heading belief
MEDIAN_OF = 5  # ticks of side readings whose median is used: a misread lasts one update
MEDIAN_LEAST = 3  # readings a median needs before it is trusted (a drive's first ticks)
NEAR_CM = 3.0  # a side reading this close to the middle's distance is the wall's
STEADY_TICKS = 6  # ... or one farther off (up to a quarter cell) that holds this long
STEADY_CM = 1.0  # ... within this much
FRONT_STEADY_CM = 2.0  # the front wall is trusted when its last readings agree this well


class DriveCells(ByOdometry):
    """Drive forward a number of cells along the road's middle, then update the pose."""

    ports = (
        In("cells", int, 1, doc="how many cells to drive", low=1),
        In("speed_cm_s", float, 20.0, "cm/s", "cruising speed", low=0.5),
        *SENSOR_PORTS,
        Entry("map", CellMap, "the map: cell size, and the openings it passes"),
        Entry("pose", CellPose, "the pose, moved on when the drive ends"),
        timeout_port(30.0),
    )
    cells: int
    speed_cm_s: float
    front: str
    left: str
    right: str
    map: CellMap
    pose: CellPose

    def initialise(self) -> None:
        super().initialise()
        self.target, self.cruise = self.cells * self.map.cell_cm, self.speed_cm_s
        self.heading_ref = -self.pose.offset_deg  # the wheels' heading along the road
        self.track: deque[tuple[float, float, float]] = deque(maxlen=SLOPE_WINDOW)
        self.walls_seen: tuple[bool, bool] = (False, False)
        self.recent = {s: deque[float](maxlen=MEDIAN_OF) for s in (self.left, self.right)}
        self.medians = {s: deque[float](maxlen=STEADY_TICKS) for s in (self.left, self.right)}
        self.stops = deque[float](maxlen=MEDIAN_OF)
        cell, wall = self.map.cell_cm, self.map.wall_cm
        self.centred = {s: centred_cm(self.ctx, s, cell, wall) for s in (self.left, self.right)}
        self.front_stop = centred_cm(self.ctx, self.front, cell, wall)

    def progress(self) -> float:
        """Along the road: by the wheels, or near the end by the front wall of the last cell,
        when the front sensor has put that wall at one place for the last few ticks (a
        misread puts it elsewhere, and is not trusted)."""
        by_wheels = self.ctx.kinematics.travelled_cm(*self.wheels_moved())
        stop_at = by_wheels + self.ctx.distance(self.front) - self.front_stop
        self.stops.append(stop_at)  # where the wall says to stop, in the wheels' cm
        near_end = self.target - by_wheels < self.map.cell_cm * 0.75
        steady = (
            len(self.stops) == MEDIAN_OF and max(self.stops) - min(self.stops) <= FRONT_STEADY_CM
        )
        if near_end and steady:
            stop_at = median(self.stops)
            if abs(stop_at - self.target) < self.map.cell_cm / 2:  # the last cell's wall
                return by_wheels + self.target - stop_at
        return by_wheels

    def move(self, speed: float) -> None:
        self.ctx.drive(speed, self._steer())

    def _steer(self) -> float:
        """Turn rate toward the road's middle and along it."""
        moved = self.wheels_moved()
        travelled = self.ctx.kinematics.travelled_cm(*moved)
        heading = self.ctx.kinematics.heading_change_deg(*moved)
        offset = self._offset()
        if offset is not None:
            self.track.append((travelled, offset, heading))
            self._learn_heading()
        else:
            self.track.clear()
        turn = -HEADING_GAIN * (heading - self.heading_ref)
        if offset is not None:
            turn -= OFFSET_GAIN * offset
        return max(-MAX_STEER_DEG_S, min(MAX_STEER_DEG_S, turn))

    def _offset(self) -> float | None:
        """How far left of the road's middle the side walls say the robot is; None without
        walls. A change of which walls are there starts a new heading estimate."""
        left, right = self._wall_reading(self.left), self._wall_reading(self.right)
        if (left is not None, right is not None) != self.walls_seen:
            self.walls_seen = (left is not None, right is not None)
            self.track.clear()
        if left is not None and right is not None:
            return ((right - self.centred[self.right]) - (left - self.centred[self.left])) / 2
        if left is not None:
            return self.centred[self.left] - left
        if right is not None:
            return right - self.centred[self.right]
        return None

    def _wall_reading(self, sensor: str) -> float | None:
        """The distance of the side wall, if the sensor gives one to trust: the median of its
        last readings (one misread is outvoted), near the distance from the road's middle, or
        farther off but steady (the robot off the middle, not two misreads in a row)."""
        recent, medians = self.recent[sensor], self.medians[sensor]
        recent.append(self.ctx.distance(sensor))
        middle = median(recent)
        medians.append(middle)
        if len(recent) < MEDIAN_LEAST:
            return None
        off = abs(middle - self.centred[sensor])
        if off <= min(NEAR_CM, self.map.cell_cm / 6):
            return middle
        steady = len(medians) == STEADY_TICKS and max(medians) - min(medians) <= STEADY_CM
        return middle if steady and off < self.map.cell_cm / 4 else None

    def _learn_heading(self) -> None:
        """Fit the offset's change along the road: its slope is the true heading."""
        estimate = heading_of(self.track)
        if estimate is not None:
            self.heading_ref += SLOPE_BLEND * (estimate - self.heading_ref)

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.SUCCESS:
            heading = self.ctx.kinematics.heading_change_deg(*self.wheels_moved())
            for _ in range(self.cells):
                self.map.set_wall(self.pose.cell, self.pose.heading, False)
                self.pose.cell = self.pose.next_cell()
                self.map.arrive(self.pose)
            self.pose.offset_deg = heading - self.heading_ref


class TurnTo(TurnInPlace):
    """Turn in place to a side or a compass heading, and square up to the grid.

    A side is left, right, back, or the `hand` side or the one away from it; the heading
    error the walls revealed while driving is turned away too."""

    ports = (
        In(
            "to",
            str,
            doc="left, right, back, hand, away, or east, north, west, south",
            choices=(*SIDE_CHOICES[1:], *DIRECTIONS),
        ),
        In(
            "hand",
            str,
            "left",
            doc="the side `hand` means; `back` turns away from it",
            choices=("left", "right"),
        ),
        In("speed_deg_s", float, 90.0, "deg/s", "cruising turn rate", low=1),
        Entry("pose", CellPose, "the pose, turned when the turn ends"),
        Entry("map", CellMap, "the map: a checked turn also checks the walls it knows"),
        In(
            "check",
            bool,
            False,
            doc="check the turn with the sensors and complete it if short (TurnChecked)",
        ),
        *SENSOR_PORTS,
        *CHECK_PORTS,
        timeout_port(20.0),
    )
    to: str
    hand: str
    speed_deg_s: float
    pose: CellPose
    map: CellMap
    check: bool
    front: str
    left: str
    right: str

    def initialise(self) -> None:
        super().initialise()
        self.quarters = self._quarters()
        self.target = 90.0 * self.quarters - self.pose.offset_deg
        self.cruise = self.speed_deg_s
        self.checked: CheckedTurn | None = None
        if self.check and self.quarters:
            sensors = {"front": self.front, "left": self.left, "right": self.right}
            turn = (self.target, self.cruise, 90.0 * self.quarters)
            settings = CheckSettings.of(self)
            self.checked = CheckedTurn(
                self.name, self.ctx, sensors, turn, settings, undo=True, mapped=self._sight(sensors)
            )

    def _sight(self, sides: Iterable[str]) -> dict[str, tuple[float, bool]]:
        """What the map says the sensors of `sides` (front, left, right) should read after
        the turn."""
        ahead, cell = self.pose.heading + self.quarters, self.pose.cell
        sights = {side: self.map.sight(cell, (ahead + SIDES[side]) % 4) for side in sides}
        return {side: seen for side, seen in sights.items() if seen is not None}

    def step(self) -> Status:
        if self.checked is not None:
            return self.checked.step()
        return super().step()

    def _quarters(self) -> int:
        if self.to in DIRECTIONS:
            quarters = (DIRECTIONS.index(self.to) - self.pose.heading) % 4
            if quarters != 2:
                return 1 if quarters == 1 else -1 if quarters == 3 else 0
            return -2 if self.hand == "left" else 2
        side = robot_side(self.to, self.hand)
        if side == "back":
            return -2 if self.hand == "left" else 2
        return 1 if side == "left" else -1

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status != Status.SUCCESS:
            return
        self.pose.offset_deg = 0.0  # squared up, even by a turn of no quarters
        if self.quarters:
            self.pose.turn(self.quarters)
            self.ctx.stats.turns += 1
