"""The ultrasonic sensor model: a cone of rays, the nearest echo, noise and misreads.

Each ray goes from the sensor's mounting point across the cone and stops at the first wall
(the robot's own body is never hit). A ray meeting a wall more obliquely than
`max_incidence_deg` from the wall's normal reflects away and returns no echo. The nearest
echo wins; nothing within `max_range_cm` reads 255.0, as on the EV3. Closer than
`min_range_cm` reads `min_range_cm`. The distance gets Gaussian noise with a sigma
proportional to it and is rounded to the sensor's resolution. A misread (probability
`misread_probability`) replaces the reading by 255.0 or by a uniformly random distance, with
equal odds; `true_reading` then holds what the sensor would have read without it (the
noise-free echo, quantised), else the reading itself.
"""

from __future__ import annotations

import math
import random

import pymunk
from mazebot.backends.sim.chipmunk import RayCaster
from mazebot.backends.sim.world import WALLS_ONLY

from mazebot.profile import SensorMount, UltrasonicModel
from mazebot.robot import NOTHING_IN_RANGE_CM


class Ultrasonic:
    """One EV3 ultrasonic sensor on the robot; `reading` holds until the next `measure`."""

    def __init__(
        self,
        mount: SensorMount,
        model: UltrasonicModel,
        space: pymunk.Space,
        rng: random.Random,
    ) -> None:
        self.mount = mount
        self.model = model
        self._cast = RayCaster(space, WALLS_ONLY).first
        self.rng = rng
        n = model.rays
        offsets = [0.0] if n == 1 else [model.cone_deg * (i / (n - 1) - 0.5) for i in range(n)]
        angles = [math.radians(mount.heading_deg + a) for a in offsets]
        self.rays = [(math.cos(a), math.sin(a)) for a in angles]  # unit vectors, robot frame
        self._min_cos_incidence = math.cos(math.radians(model.max_incidence_deg))
        self.reading = NOTHING_IN_RANGE_CM
        self.true_reading = NOTHING_IN_RANGE_CM
        self.misreads = 0  # spurious readings so far, for the verdict's details

    def echo_cm(self, x: float, y: float, angle_rad: float) -> float | None:
        """Noise-free distance of the nearest echo for the robot at (x, y, angle), or None."""
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        mx, my = self.mount.x_cm, self.mount.y_cm
        ox, oy = x + c * mx - s * my, y + s * mx + c * my
        reach = self.model.max_range_cm
        nearest: float | None = None
        for dx, dy in self.rays:
            wx, wy = c * dx - s * dy, s * dx + c * dy
            hit = self._cast((ox, oy), (ox + wx * reach, oy + wy * reach))
            if hit is None:
                continue
            alpha, nx, ny = hit
            if abs(wx * nx + wy * ny) < self._min_cos_incidence:
                continue  # specular reflection: the sound never comes back
            distance = alpha * reach
            if nearest is None or distance < nearest:
                nearest = distance
        return nearest

    def measure(self, x: float, y: float, angle_rad: float) -> float:
        """Take a new reading for the robot at (x, y, angle); returns it."""
        m = self.model
        rng = self.rng
        if m.misread_probability > 0.0 and rng.random() < m.misread_probability:
            self.misreads += 1
            if rng.random() < 0.5:
                self.reading = NOTHING_IN_RANGE_CM
            else:
                self.reading = self._quantised(rng.uniform(m.min_range_cm, m.max_range_cm))
            self.true_reading = self._as_read(self.echo_cm(x, y, angle_rad))  # draws nothing
            return self.reading
        distance = self.echo_cm(x, y, angle_rad)
        if distance is not None and m.noise_fraction > 0.0:
            distance += rng.gauss(0.0, m.noise_fraction * distance)
        self.reading = self.true_reading = self._as_read(distance)
        return self.reading

    def _as_read(self, distance: float | None) -> float:
        """What the sensor reports for a distance: 255.0 for none or out of range."""
        m = self.model
        if distance is None or distance > m.max_range_cm:
            return NOTHING_IN_RANGE_CM
        return self._quantised(max(distance, m.min_range_cm))

    def _quantised(self, distance: float) -> float:
        resolution = self.model.resolution_cm
        return round(round(distance / resolution) * resolution, 6)
