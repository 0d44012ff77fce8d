"""Statistics of repeated trials: the Wilson score interval and a mean with its spread."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable
from dataclasses import dataclass

Z95 = statistics.NormalDist().inv_cdf(0.975)
"""The standard normal quantile of a two-sided 95% interval, 1.959964."""


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95% by default).

    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0/n or n/n.
    With no trials at all every rate is possible: (0, 1).
    """
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be between 0 and n={n}, got {successes}")
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    z2 = z * z
    denominator = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return (low, high)


@dataclass(frozen=True)
class Spread:
    """Mean, sample standard deviation (None for one value), minimum and maximum."""

    n: int
    mean: float
    sd: float | None
    min: float
    max: float

    @classmethod
    def of(cls, values: Iterable[float]) -> Spread | None:
        """The spread of some values, or None when there are none."""
        data = [float(v) for v in values]
        if not data:
            return None
        sd = statistics.stdev(data) if len(data) > 1 else None
        return cls(len(data), statistics.fmean(data), sd, min(data), max(data))
