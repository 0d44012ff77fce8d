"""Turn predictions: where each wall read before a quarter or half turn should be read after.

The turn moves each wall a sensor saw to another sensor (after a right turn the wall ahead
is on the left, nearer or farther by how the sensors are mounted); a sensor turned to look
where no wall was near should read open. A check compares the readings after the turn
with these predictions (behaviours/checked_turns.py).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mazebot.context import RunContext

DEFAULT_HEADINGS = {"front": 0.0, "left": 90.0, "right": -90.0}
"""Where the sensors of the cell ports look, for a robot without mounts in its context."""
OPEN_SHARE = 0.5
"""A sensor turned to look where no wall was near reads at least this share of
`wall_within_cm` (a short turn leaves it on a near wall)."""
MAP_SLACK_CM, MAP_SLACK_SHARE = 3.0, 0.1
"""A wall the map predicts is read within the check's tolerance and this much more, fixed
and as a share of its distance: the robot stands near a cell's centre, not on it."""
ROUGH = 0.5
"""A square a sweep finds counts only where the other sensors read roughly as predicted,
within this share of the predicted distance (an opening: no nearer than 1 - `ROUGH` of
its least); in a dead end every wall is at the same distance, so one sensor's valley can
be the wrong wall."""


@dataclass(frozen=True)
class Expect:
    """A wall seen before the turn: which sensor should read it after, and at what."""

    sensor: str
    cm: float
    lateral_cm: float = 0.0  # how far right of the axle's line along its sight it sits
    open: bool = False  # no wall near was read there: the sensor should read at least `cm`
    slack_cm: float = 0.0  # how much farther off than the check's tolerance it may read

    @property
    def by_map(self) -> bool:
        """A wall only the map predicts (read within a slack), not one read before the turn."""
        return self.slack_cm > 0.0

    def wrong(self, reading: float, tolerance_cm: float) -> bool:
        """Whether a (median) reading after the turn says the turn did not go as planned."""
        if self.open:
            return reading < self.cm
        return abs(reading - self.cm) > tolerance_cm + self.slack_cm

    def roughly(self, reading: float) -> bool:
        """Whether a reading taken while sweeping, some degrees off square, agrees with the
        prediction: an opening reads far, a wall within `ROUGH` of its distance (or 5 cm)."""
        if self.open:
            return reading >= self.cm * (1 - ROUGH)
        return abs(reading - self.cm) <= max(5.0, self.cm * ROUGH)


def look(ctx: RunContext, sensor: str, role: str) -> tuple[float, float, float]:
    """A sensor's heading on the robot, how far out along it the sensor sits, and how far
    to the right of the line through the axle along it, looking its way (which makes its
    readings of a wall lopsided as the robot turns): the left sensor of the paper's robot,
    2 cm ahead of the axle, sits 2 cm to the right of its line."""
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
    sensor names. An angle of nan (a turn by no multiple of 90 degrees) predicts nothing:
    such a turn is the wheels' alone."""
    if math.isnan(angle_deg):
        return []
    looks = {name: look(ctx, name, role) for role, name in sensors.items()}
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


def with_map(
    ctx: RunContext,
    sensors: Mapping[str, str],
    mapped: Mapping[str, tuple[float, bool]],
    found: Sequence[Expect],
    within_cm: float,
) -> list[Expect]:
    """The predictions `found` from the readings, with what the map says where they say
    nothing or only "open": a wall the map knows (the sensor comes to look where no sensor
    looked, or where no wall was read within `within_cm`), or an opening it knows. In an
    open junction the readings before a turn predict nothing, but the map knows the way
    the robot came. `mapped` maps front, left, right to `CellMap.sight` after the turn: cm
    from the axle, and whether a wall (else an opening at least that far)."""
    kept = list(found)
    for role, name in sensors.items():
        seen, mine = mapped.get(role), [e for e in found if e.sensor == name]
        if seen is None or any(not e.open for e in mine):
            continue  # a wall read before predicts it better than the map
        cm, wall = seen
        _, ahead_cm, lateral = look(ctx, name, role)
        if wall and (not mine or cm - ahead_cm >= within_cm):
            slack = MAP_SLACK_CM + MAP_SLACK_SHARE * cm
            kept = [e for e in kept if e.sensor != name]
            kept.append(Expect(name, cm - ahead_cm, lateral, slack_cm=slack))
        elif not wall and not mine:
            kept.append(Expect(name, within_cm * OPEN_SHARE, lateral, open=True))
    return sorted(kept, key=lambda e: (e.open, e.cm))


def middles(values: Sequence[float]) -> tuple[float, float]:
    """The middle value of readings, twice, or the two middle ones of an even number: a
    turn is judged short only when both are wrong, so a tie between good readings and
    misreads (a misread is held over two ticks) does not make one."""
    ordered = sorted(values)
    half = len(ordered) // 2
    return (
        (ordered[half], ordered[half]) if len(ordered) % 2 else (ordered[half - 1], ordered[half])
    )
