"""The numbers `mazebot ev3 calibrate` takes from its readings: pure functions of samples.

A sample is a wheel angle (degrees) and the front sensor's reading there (cm). A spin's
samples give the wheels' difference for one turn of the body (`turn_wheel_deg`) and the
heading that faces the wall square on (`square_on`); a drive's give the distance rolled
per wheel degree (`fit_line`). Each says, as a MazebotError, when its readings are too
noisy to give a number.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mazebot.errors import MazebotError
from mazebot.robot import NOTHING_IN_RANGE_CM

Sample = tuple[float, float]
"""A wheel angle (degrees) and the front sensor's reading there (cm)."""

MIN_POINTS = 20
"""The fewest readings a number is taken from."""
SEARCH = 0.2
"""The true turn's wheel degrees are looked for within 20 % of the profile's."""
CLIP_CM = 5.0
"""A spin's reading that differs more than this from the one a turn before counts as this
much (an echo lost or caught at an edge), so that one stray reading cannot pull the fit."""
MAX_SPIN_MISMATCH_CM = 2.5
"""The spin's readings, laid over those a turn before, may differ by this much (RMS); more
is too noisy to measure a turn by."""
CONTRAST = 0.25
"""A turn's shift must lay the readings over themselves four times better than a typical
shift does: readings that come round clearly, not noise that happens to fit."""
FACING_DEG = 30.0
"""At the start the robot faces the wall within this much of square on."""
BIN_DEG = 2.0
"""The spin's readings, folded onto one turn, are binned by this much heading."""
MAX_SLOPE_ERROR = 0.005
"""The drive's fit must give the slope within 0.5 % (its standard error): the wheel
diameter is then within 1 % at twice that."""
TRIMS = 3
"""The drive's fit is made again, this many times, without the readings more than four
robust sigmas off the last fit (an echo from something else)."""

_TOO_NOISY = "calibrate facing a flat, hard wall, away from soft or moving things"


@dataclass(frozen=True)
class Line:
    """A least-squares slope through the drive's samples, with its quality."""

    slope: float  # cm per wheel degree
    residuals: np.ndarray
    residual: float  # RMS of the residuals, cm
    slope_error: float  # standard error of the slope
    points: int


def turn_wheel_deg(samples: Sequence[Sample], expected: float) -> tuple[float, float]:
    """W, the wheels' difference for one turn of the body: the shift within SEARCH of
    `expected` that lays the spin's readings best over those a turn before (the walls come
    round once a turn); and the RMS difference left there (cm)."""
    x = np.array([s[0] for s in samples])
    r = despeckled(np.array([s[1] for s in samples]))
    low, high = expected * (1.0 - SEARCH), expected * (1.0 + SEARCH)
    first = x <= x[-1] - high if len(x) else np.zeros(0, dtype=bool)
    if np.count_nonzero(first) < MIN_POINTS:
        raise MazebotError("the spin gave too few readings to measure a turn by")
    shifts = np.arange(math.floor(low), math.ceil(high) + 1.0)
    costs = np.array([_mismatch(x, r, first, shift) for shift in shifts])
    best = int(np.argmin(costs))
    if best in (0, len(costs) - 1):
        raise MazebotError(
            f"the readings did not come round within {100 * SEARCH:g} % of the turn the "
            "profile predicts: are its wheel diameter and track width roughly right?"
        )
    mismatch = math.sqrt(costs[best])
    if mismatch > MAX_SPIN_MISMATCH_CM:
        raise MazebotError(
            f"the front readings are too noisy to measure a turn by: a turn later they "
            f"differ by {mismatch:.1f} cm (RMS, at most {MAX_SPIN_MISMATCH_CM:g}); {_TOO_NOISY}"
        )
    if costs[best] > CONTRAST * float(np.median(costs)):
        raise MazebotError(
            "the front readings do not come round clearly as the robot spins (nothing near enough "
            f"to see, or too noisy): {_TOO_NOISY}, with walls within a metre"
        )
    return float(shifts[best] + _vertex(costs, best)), mismatch


def despeckled(readings: np.ndarray) -> np.ndarray:
    """Each reading as the median of it and its neighbours: a stray reading between two
    good ones goes, an edge (the echo passing from one wall to another) stays."""
    if len(readings) < 3:
        return readings
    triples = np.stack([readings[:-2], readings[1:-1], readings[2:]])
    return np.concatenate([readings[:1], np.median(triples, axis=0), readings[-1:]])


def _mismatch(x: np.ndarray, r: np.ndarray, first: np.ndarray, shift: float) -> float:
    """Mean squared difference, clipped, of the readings `shift` wheel degrees apart."""
    later = np.interp(x[first] + shift, x, r)
    return float(np.mean(np.minimum((later - r[first]) ** 2, CLIP_CM**2)))


def _vertex(costs: np.ndarray, best: int) -> float:
    """The offset of the minimum from `best`, by a parabola through its neighbours."""
    before, at, after = costs[best - 1], costs[best], costs[best + 1]
    curve = before - 2.0 * at + after
    return 0.0 if curve <= 0 else float(0.5 * (before - after) / curve)


def square_on(samples: Sequence[Sample], turn_deg: float) -> float:
    """The wheels' difference, within FACING_DEG of the start's heading, at which the robot
    faces the wall ahead square on: the heading about which the readings, folded onto
    one turn (medians of BIN_DEG bins), are most nearly symmetric out to FACING_DEG on
    either side, as a flat wall's are about its perpendicular."""
    x = np.array([s[0] for s in samples])
    r = np.array([s[1] for s in samples])
    heading = (x * 360.0 / turn_deg + 180.0) % 360.0 - 180.0
    bins = np.floor(heading / BIN_DEG)
    kept = np.unique(bins)
    centres = (kept + 0.5) * BIN_DEG
    medians = np.array([np.median(r[bins == b]) for b in kept])
    if not np.any(medians[np.abs(centres) <= FACING_DEG] < NOTHING_IN_RANGE_CM):
        raise MazebotError("the spin lost the wall ahead: no reading of it facing it")
    offsets = np.arange(1.0, FACING_DEG + 1.0)
    axes = np.arange(-FACING_DEG, FACING_DEG + 0.25, 0.25)
    costs = [_asymmetry(centres, medians, axis, offsets) for axis in axes]
    return float(axes[int(np.argmin(costs))]) * turn_deg / 360.0


def _asymmetry(centres: np.ndarray, medians: np.ndarray, axis: float, offsets: np.ndarray) -> float:
    """How far the binned readings are from symmetric about `axis` (mean squared, cm²)."""

    def at(heading: np.ndarray) -> np.ndarray:
        return np.interp(heading, centres, medians, period=360.0)

    mirrored = at(axis + offsets) - at(axis - offsets)
    return float(np.mean(np.minimum(mirrored**2, CLIP_CM**2)))


def fit_line(passes: Sequence[Sequence[Sample]]) -> Line:
    """The drive's readings against the wheels' degrees: one slope for every pass, each
    pass its own intercept (gear backlash, the sensor's lag), by least squares, made again
    without the readings far off the last fit; MazebotError when the readings do not fall
    as the robot nears the wall, or give the slope only worse than MAX_SLOPE_ERROR."""
    x = np.array([s[0] for p in passes for s in p])
    y = np.array([s[1] for p in passes for s in p])
    group = np.array([i for i, p in enumerate(passes) for _ in p])
    keep = np.ones(len(x), dtype=bool)
    line = _fit(x, y, group)
    for _ in range(TRIMS):
        if line is None:
            break
        spread = 1.4826 * float(np.median(np.abs(line.residuals)))  # a robust sigma
        keep[keep] = np.abs(line.residuals) <= max(4.0 * spread, 0.5)
        line = _fit(x[keep], y[keep], group[keep])
    if line is None or line.slope >= 0:
        raise MazebotError(
            "the front readings did not fall as the robot drove toward the wall: is the "
            "front sensor on the port the profile says, facing ahead?"
        )
    if line.slope_error > MAX_SLOPE_ERROR * abs(line.slope):
        raise MazebotError(
            f"the front readings are too noisy to fit: {line.residual:.1f} cm off a straight "
            f"line (RMS) over {line.points} readings, the slope only within "
            f"{100 * line.slope_error / abs(line.slope):.1f} % (at most "
            f"{100 * MAX_SLOPE_ERROR:g} %); {_TOO_NOISY}"
        )
    return line


def _fit(x: np.ndarray, y: np.ndarray, group: np.ndarray) -> Line | None:
    """Least squares y = slope * x + the intercept of the sample's group; None for too few
    samples or no spread."""
    if len(x) < MIN_POINTS or np.ptp(x) <= 0:
        return None
    design = np.column_stack([x, *(group == g for g in np.unique(group))]).astype(float)
    solution, *_ = np.linalg.lstsq(design, y, rcond=None)
    residuals = y - design @ solution
    residual = float(np.sqrt(np.sum(residuals**2) / max(len(x) - len(solution), 1)))
    variance = float(np.linalg.inv(design.T @ design)[0, 0])
    return Line(float(solution[0]), residuals, residual, residual * math.sqrt(variance), len(x))
