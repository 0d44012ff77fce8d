"""Sweeps: one sensor's readings as the robot turns on, to find square to a predicted wall.

Square is the middle of the valley of the readings (they fall as the wall comes square
and rise again past it), or, turning out of a corner where a near wall's readings rise
straight into the wall's, the middle of the stretch at the predicted distance. Medians,
and medians that jump are held until they last, so misreads make neither.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mazebot.behaviours.filtering import Window, enough, median_with
from mazebot.behaviours.mapping import median

SWEEP_WINDOW_S = 0.25
"""The readings of a sweep are medians of this long (a misread is two ticks of five)."""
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
        """Take this tick's reading at the wheels' heading; `found` is set once square is."""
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
