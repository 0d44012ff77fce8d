"""Survivors of mutation run mut23 on behaviours/sweep.py (commit 4e23977), killed here.

Most tests feed the sweep's medians directly (`Medians`: a one-tick median and a window too
short to hold an earlier heading), so each median and its heading are exactly the ones given.
"""

from __future__ import annotations

import math

import pytest
from mazebot.behaviours.sweep import PLATEAU, Sweep


class OneTick(Sweep):
    """A sweep whose medians are the readings given (each at the heading given when the
    window is shorter than the time between them)."""

    def median(self, now: float, reading: float) -> float | None:
        return reading


class Medians(OneTick):
    """A `OneTick` sweep with a window of 0.01 s."""

    def __init__(
        self, expected: float, band: float, lateral: float = 0.0, inside: bool = False
    ) -> None:
        super().__init__(0.01, expected, band, lateral, inside)


def feed(
    sweep: Sweep, samples: list[tuple[float, float]], start: float = 0.0
) -> list[float | None]:
    """Add (heading, median) samples one second apart; `found` after each."""
    found = []
    for i, (heading, reading) in enumerate(samples):
        sweep.add(start + i, heading, reading)
        found.append(sweep.found)
    return found


def test_a_flat_start_in_the_band_is_a_valley_only_for_a_sweep_that_starts_inside() -> None:
    """Flat at the predicted 20 cm for 10 degrees (too short for a stretch), then a rise."""
    samples = [(h, 20.0) for h in (0.0, 2.0, 4.0, 6.0, 8.0, 10.0)] + [(12.0, 21.5)]
    assert feed(OneTick(0.01, 20.0, 2.0, 0.0), samples)[-1] is None
    assert feed(Medians(20.0, 2.0), samples)[-1] is None
    assert feed(Medians(20.0, 2.0, inside=True), samples)[-1] == 5.0


def test_fewer_readings_than_a_median_needs_take_nothing() -> None:
    """A first reading alone (a misread here) is no median: it is not taken as the last."""
    sweep = Sweep(1.0, 20.0, 2.0, 0.0)
    sweep.add(0.0, 0.0, 3.0)
    sweep.add(0.1, 1.0, 20.0)
    assert sweep.last is None
    sweep.add(0.2, 2.0, 20.0)
    assert sweep.last == 20.0


def test_a_valley_whose_bottom_is_just_at_the_band_edge_is_at_the_wall() -> None:
    """Bottom 22 cm, predicted 20 +- 2: square is found when the readings rise."""
    samples = [(0.0, 24.0), (2.0, 22.0), (4.0, 23.5)]
    assert feed(Medians(20.0, 2.0), samples) == [None, None, 2.0]


def test_a_rise_of_exactly_the_jump_is_believed_at_once() -> None:
    """From 10 cm, 15 cm is a jump of `JUMP_CM` exactly: not more, so it ends the valley."""
    samples = [(0.0, 25.0), (2.0, 20.0), (4.0, 15.0), (6.0, 10.0), (8.0, 15.0)]
    assert feed(Medians(10.0, 2.0), samples)[-1] == 6.0


def test_a_jump_is_a_share_of_the_last_median() -> None:
    """From 30 cm a rise of 7 cm is under `JUMP_SHARE` of it: no jump, it ends the valley."""
    samples = [(0.0, 40.0), (2.0, 35.0), (4.0, 30.0), (6.0, 37.0)]
    assert feed(Medians(30.0, 3.0), samples)[-1] == 4.0


def test_a_jump_that_holds_is_believed_on_its_fifth_median() -> None:
    """A valley at 20 cm, then the medians jump to 40 cm and stay: a wall's edge, believed
    (and so ending the valley) on the fifth median, not before."""
    samples = [(0.0, 24.0), (2.0, 20.0)] + [(4.0 + 2 * i, 40.0) for i in range(5)]
    found = feed(Medians(20.0, 2.0), samples)
    assert found[:-1] == [None] * 6
    assert found[-1] == 2.0


def test_a_rise_of_exactly_the_rise_does_not_end_a_valley() -> None:
    """Bottom 20 cm: 21 cm is a rise of `RISE_CM` exactly, not more; 21.5 cm ends it."""
    samples = [(0.0, 24.0), (2.0, 20.0), (4.0, 21.0), (6.0, 21.5)]
    assert feed(Medians(20.0, 2.0), samples) == [None, None, None, 2.0]


def test_a_reading_at_the_near_edge_of_the_band_is_not_a_nearer_wall() -> None:
    """Predicted 20 +- 2: 18 cm is still in the band, so the valley goes on to it."""
    samples = [(0.0, 24.0), (2.0, 19.0), (4.0, 18.0), (6.0, 18.0), (8.0, 19.5)]
    assert feed(Medians(20.0, 2.0), samples) == [None, None, None, None, 5.0]


def test_a_valley_away_from_the_wall_is_dropped_and_the_next_one_found() -> None:
    """A valley at 40 cm (predicted 20 +- 2) ends without square; the next, at 20 cm, is."""
    samples = [(0.0, 50.0), (2.0, 40.0), (4.0, 42.0), (6.0, 30.0), (8.0, 24.0)]
    samples += [(10.0, 20.0), (12.0, 21.5)]
    assert feed(Medians(20.0, 2.0), samples)[-1] == 10.0


def test_a_fall_of_exactly_the_plateau_does_not_start_a_valley() -> None:
    """From a peak of 20 cm, a median of 20 * (1 - `PLATEAU`) is not a fall, so the rise
    after it ends no valley (predicted 19.4 +- 1, square nowhere)."""
    low = 20.0 * (1 - PLATEAU)
    samples = [(0.0, 20.0), (2.0, low), (4.0, 21.0)]
    assert feed(Medians(low, 1.0), samples) == [None, None, None]


def test_a_stretch_takes_the_medians_at_the_band_edges() -> None:
    """Turning out of a corner: medians rise from 18 to 22 cm (predicted 20 +- 2) over 20
    degrees, the ends exactly at the band's edges: a stretch of 20 degrees, square at 10."""
    samples = [(0.0, 18.0)] + [(float(h), 19.0 + h / 18) for h in range(2, 20, 2)]
    samples += [(20.0, 22.0), (22.0, 24.0)]
    assert feed(Medians(20.0, 2.0), samples)[-1] == 10.0


def test_the_middle_of_a_stretch_is_between_its_ends() -> None:
    assert Sweep.middle_of([0.0, 10.0, 20.0]) == 10.0
    assert Sweep.middle_of([0.0, 10.0, 19.0]) is None
    assert Sweep.middle_of([]) is None


def rejected_valley() -> Medians:
    """A sweep that found square in a valley (20.5, 20, 20.2, 20.9 cm) and was told to reject it."""
    sweep = Medians(20.0, 2.0)
    found = feed(
        sweep, [(0.0, 24.0), (2.0, 20.5), (4.0, 20.0), (6.0, 20.2), (8.0, 20.9), (10.0, 21.5)]
    )
    assert found[-1] == 4.0
    sweep.reject()
    assert sweep.found is None
    return sweep


def test_after_a_rejected_valley_a_fall_from_its_last_median_starts_the_next() -> None:
    """20.2 cm is a fall from the rejected valley's last median (20.9 cm), not from those
    before it: it starts the next valley, which the rise after it ends."""
    sweep = rejected_valley()
    assert feed(sweep, [(12.0, 20.2), (14.0, 21.5)], start=6.0) == [None, 12.0]


def test_after_a_rejected_stretch_the_readings_must_fall_to_make_a_valley() -> None:
    """Square found in a corner stretch (no valley) and rejected: flat readings in the band
    and a rise after them (10 degrees, too short for a stretch) are no valley."""
    sweep = Medians(20.0, 2.0)
    found = feed(sweep, [(float(h), 20.0) for h in range(0, 22, 2)] + [(22.0, 23.0)])
    assert found[-1] == 10.0
    sweep.reject()
    later = [(float(h), 20.0) for h in range(24, 36, 2)] + [(36.0, 21.5)]
    assert feed(sweep, later, start=20.0)[-1] is None


def test_the_last_stretch_of_a_sweep_that_found_square_is_that_square() -> None:
    sweep = Medians(20.0, 2.0)
    assert feed(sweep, [(0.0, 24.0), (2.0, 20.0), (4.0, 21.5)])[-1] == 2.0
    assert sweep.last_stretch() == 2.0


def test_a_valley_takes_every_heading_within_the_plateau_of_its_bottom() -> None:
    """20 * (1 + `PLATEAU`) cm is within the plateau of a 20 cm bottom: square is between it
    and the last 20 cm."""
    edge = 20.0 * (1 + PLATEAU)
    samples = [(0.0, 24.0), (2.0, edge), (4.0, 20.0), (6.0, 20.0), (8.0, 21.5)]
    assert feed(Medians(20.0, 2.0), samples)[-1] == 4.0


@pytest.mark.parametrize("square", [90.0, -60.0])
def test_a_sensor_set_to_the_side_finds_square(square: float) -> None:
    """A flat wall 20 cm away read by a sensor 2 cm to the side of its line of sight: it
    reads 2 sin(off) nearer on one side of square (no cone)."""
    sweep = Medians(20.0, 2.0, lateral=2.0)
    found = None
    for i in range(60):
        h = square + 40 - 2 * i
        off = h - square
        reading = 20.0 / math.cos(math.radians(off)) - 2.0 * math.sin(math.radians(off))
        sweep.add(float(i), h, reading)
        if sweep.found is not None:
            found = sweep.found
            break
    assert found == pytest.approx(square, abs=0.5)
