"""A bench for one node at a time: a robot whose clock, readings and wheels the test sets,
so that the tick a node decides on, and what it commands, are exact."""

from __future__ import annotations


class Bench:
    """A robot whose clock, sensors and wheels the test sets; `truth` (when given) is what a
    sensor should have read, and every command and misread it is told of is kept."""

    def __init__(self, readings: dict[str, float], truth: dict[str, float] | None = None) -> None:
        self.time_s = 0.0
        self.readings = readings
        self.truth = truth or {}
        self.wheels = (0.0, 0.0)
        self.speeds: list[tuple[float, float]] = []
        self.misleads: list[tuple[str, float, float, str]] = []

    def now(self) -> float:
        return self.time_s

    def distance_cm(self, sensor: str) -> float:
        return self.readings[sensor]

    def true_distance_cm(self, sensor: str) -> float | None:
        return self.truth.get(sensor)

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        self.misleads.append((sensor, read_cm, true_cm, node))

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        self.speeds.append((left_deg_s, right_deg_s))

    def stop(self) -> None:
        self.speeds.append((0.0, 0.0))

    def wheel_positions(self) -> tuple[float, float]:
        return self.wheels
