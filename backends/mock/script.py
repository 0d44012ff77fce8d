"""Mock scenarios: scripted ultrasonic readings, one segment of the route at a time.

A scenario is a list of segments, say one per corridor. In a segment each sensor reads a
constant, a function of the distance driven since the segment began, or a step function of
the time since it began; a sensor not listed reads 255 (nothing in range). A segment ends
once the robot has turned far enough or after a set time; the last one never ends.
The file format is described in docs/mock.md.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mazebot.errors import Mark, MazebotError, Problems, unknown
from mazebot.robot import NOTHING_IN_RANGE_CM
from mazebot.schema import Fields, Range, show_number
from mazebot.source import Map, Seq, load_file, short_repr

DEFAULT_TURN_DEG = 80.0
"""A segment without an end condition ends once the robot has turned this far."""

# The ranges of a scenario's numbers (docs/mock.md lists them); a file outside them is
# rejected before the robot is built.
READING_CM = Range(0, NOTHING_IN_RANGE_CM)  # a constant or a step's reading
START_CM = Range(0, 10_000)  # where a ramp starts; its reading is clamped to 0..255
PER_CM = Range(-100, 100)  # reading cm per cm driven
STEP_S = Range(0, 86_400)  # a step's time, from the segment's start: at most a day
ENDS_AFTER_S = Range(0, 86_400, positive=True)
ENDS_AFTER_TURN_DEG = Range(0, 3_600, positive=True)  # at most ten full turns


def _clamp(cm: float) -> float:
    return min(max(cm, 0.0), NOTHING_IN_RANGE_CM)


@dataclass(frozen=True)
class Constant:
    """The same reading throughout the segment."""

    cm: float

    def at(self, driven_cm: float, elapsed_s: float) -> float:
        return _clamp(self.cm)


@dataclass(frozen=True)
class Ramp:
    """`start_cm + per_cm * driven_cm`, clamped to [0, 255]; driven_cm is signed."""

    start_cm: float
    per_cm: float = -1.0

    def at(self, driven_cm: float, elapsed_s: float) -> float:
        return _clamp(self.start_cm + self.per_cm * driven_cm)


@dataclass(frozen=True)
class Steps:
    """A step function of time: (after_s, cm) pairs in rising time; 255 before the first."""

    steps: tuple[tuple[float, float], ...]

    def at(self, driven_cm: float, elapsed_s: float) -> float:
        i = bisect.bisect_right(self.steps, elapsed_s, key=lambda step: step[0])
        return _clamp(self.steps[i - 1][1]) if i else NOTHING_IN_RANGE_CM


Reading = Constant | Ramp | Steps


@dataclass(frozen=True)
class Segment:
    """Readings that hold from the segment's start until its end condition is met.

    `driven_cm` and `elapsed_s` given to a reading count from the start of the segment.
    """

    readings: Mapping[str, Reading] = field(default_factory=dict)
    ends_after_turn_deg: float | None = DEFAULT_TURN_DEG
    ends_after_s: float | None = None

    def reading(self, sensor: str, driven_cm: float, elapsed_s: float) -> float:
        scripted = self.readings.get(sensor)
        return NOTHING_IN_RANGE_CM if scripted is None else scripted.at(driven_cm, elapsed_s)


@dataclass(frozen=True)
class Scenario:
    """The segments of one mock run, in order; the last one lasts forever."""

    segments: tuple[Segment, ...]
    description: str = ""
    file: str = ""

    def __post_init__(self) -> None:
        if not self.segments:
            raise MazebotError("a scenario needs at least one segment")

    @property
    def sensors(self) -> set[str]:
        """Every sensor that some segment scripts."""
        return {name for segment in self.segments for name in segment.readings}


def load_scenario(path: str | Path, sensor_names: Iterable[str]) -> Scenario:
    """Read and check a scenario file against the robot's sensor names."""
    return parse_scenario(load_file(path, "scenario"), str(path), sensor_names)


def parse_scenario(data: Any, file: str, sensor_names: Iterable[str]) -> Scenario:
    """Check parsed YAML (from mazebot.source) and build the Scenario; all mistakes at once."""
    names = tuple(sensor_names)
    problems = Problems()
    top = Fields(data, problems, "", Mark(file, 1, 1))
    description = top.text("description", "")
    entries = top.sequence("segments")
    if top.data.get("segments") is None:
        problems.add(top.mark, "missing 'segments' (a list of segments, e.g. one per corridor)")
    elif isinstance(top.data["segments"], Seq) and not entries:
        problems.add(top.where("segments"), "'segments' needs at least one segment")
    segments = tuple(
        _segment(Fields(value, problems, f"segments[{i}]", mark), names)
        for i, (value, mark) in enumerate(entries)
    )
    top.done()
    problems.raise_if_any()
    return Scenario(segments, description, file)


def _segment(seg: Fields, names: tuple[str, ...]) -> Segment:
    sensors = seg.child("sensors")
    readings: dict[str, Reading] = {}
    for name, value in sensors.data.items():
        path = f"{sensors.path}.{name}"
        reading = _reading(value, sensors.where(name), seg.problems, path)
        if name not in names:
            seg.problems.add(sensors.data.key_mark(name), unknown("sensor", name, names), path)
        elif reading is not None:
            readings[name] = reading
    turn = _optional(seg, "ends_after_turn_deg", ENDS_AFTER_TURN_DEG)
    after = _optional(seg, "ends_after_s", ENDS_AFTER_S)
    if turn is None and after is None:
        turn = DEFAULT_TURN_DEG
    seg.done()
    return Segment(readings, turn, after)


def _optional(fields: Fields, key: str, within: Range) -> float | None:
    present = fields.raw(key) is not None  # marks the key as known, for did-you-mean
    return fields.number(key, within=within) if present else None


_READING_FORMS = "a distance in cm, {start_cm: CM, per_cm: CM} or {after_s: [[S, CM], ...]}"


def _reading(value: Any, mark: Mark, problems: Problems, path: str) -> Reading | None:
    if _is_number(value):
        return Constant(_reading_cm(value, mark, problems, path))
    if not isinstance(value, Map):
        problems.add(mark, f"expected {_READING_FORMS}, got {short_repr(value)}", path)
        return None
    fields = Fields(value, problems, path, mark)
    if "after_s" in value and ("start_cm" in value or "per_cm" in value):
        problems.add(
            mark,
            "a reading follows distance {start_cm, per_cm} or time {after_s}, not both",
            path,
        )
        return None
    if "after_s" in value:
        reading: Reading = _steps(fields, path)
    else:
        reading = Ramp(
            fields.number("start_cm", within=START_CM),
            fields.number("per_cm", -1.0, within=PER_CM),
        )
    fields.done()
    return reading


def _steps(fields: Fields, path: str) -> Steps:
    problems = fields.problems
    items = fields.sequence("after_s")
    if fields.data["after_s"] is None or (isinstance(fields.data["after_s"], Seq) and not items):
        problems.add(
            fields.where("after_s"), "'after_s' needs at least one [seconds, cm] step", path
        )
    steps: list[tuple[float, float]] = []
    for item, mark in items:
        if not (isinstance(item, Seq) and len(item) == 2 and all(map(_is_number, item))):
            problems.add(mark, f"a step is [seconds, cm], got {short_repr(item)}", path)
            continue
        time_s = item[0]
        if STEP_S.problem("after_s", time_s):
            problems.add(
                item.item_mark(0),
                f"a step time must be from 0 to {STEP_S.high:g} s, got {show_number(time_s)}",
                path,
            )
            time_s = None
        elif steps and time_s <= steps[-1][0]:
            problems.add(
                item.item_mark(0),
                f"step times must rise: {time_s:g} s comes after {steps[-1][0]:g} s",
                path,
            )
        cm = _reading_cm(item[1], item.item_mark(1), problems, path)
        if time_s is not None:
            steps.append((float(time_s), cm))
    return Steps(tuple(steps))


def _reading_cm(cm: float, mark: Mark, problems: Problems, path: str) -> float:
    """A reading in cm, 0 to 255; a bad one is reported (and read as 255)."""
    if READING_CM.problem("reading", cm):
        problems.add(mark, f"a reading must be between 0 and 255 cm, got {show_number(cm)}", path)
        return NOTHING_IN_RANGE_CM
    return float(cm)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
