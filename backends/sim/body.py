"""The robot's body in the pymunk space, driven the way pymunk's tank example drives a tank.

A kinematic control body moves as the wheels say; a pivot joint (at the axle midpoint)
and a gear joint tie the robot to it with bounded forces that stand in for the grip of the
tyres. The robot body itself is only pushed by those joints and by the walls, so it
cannot pass through a wall: its velocity is never set directly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import pymunk
from mazebot.backends.sim.world import ROBOT_CATEGORY

from mazebot.errors import MazebotError, Problem
from mazebot.kinematics import Kinematics
from mazebot.profile import (
    BODY_SIZE_CM,
    FRONT_CM,
    MASS_KG,
    TRACK_WIDTH_CM,
    WHEEL_DIAMETER_CM,
    MotorModel,
    RobotProfile,
)

G_CM_S2 = 981.0
ROBOT_FRICTION = 0.3  # guess: plastic bumper on wood


def _setter(prop: Any) -> Callable[[pymunk.Body, Any], None]:
    """A pymunk Body property's setter, to call without `body.attr = value`.

    pymunk routes every attribute assignment on a Body through a Python `__setattr__` (a
    typing helper) before the property; calling the setter itself does the same and skips
    that detour, which counts when it happens twice in every physics step.
    """
    assert isinstance(prop, property) and prop.fset is not None
    return prop.fset


_set_velocity = _setter(pymunk.Body.velocity)
_set_angular_velocity = _setter(pymunk.Body.angular_velocity)


def check_physics(profile: RobotProfile) -> None:
    """The profile's numbers that reach pymunk, within the ranges `load_profile` checks.

    A loaded profile always passes; one built or changed in code (dataclasses.replace) may
    not, and pymunk aborts the whole process on a NaN force or mass, motors running."""
    b = profile.body
    tyre = next(f for f in dataclasses.fields(MotorModel) if f.name == "tyre_friction")
    checks = (
        (WHEEL_DIAMETER_CM, "wheels.diameter_cm", profile.wheel_diameter_cm),
        (TRACK_WIDTH_CM, "wheels.track_width_cm", profile.track_width_cm),
        (BODY_SIZE_CM, "body.length_cm", b.length_cm),
        (BODY_SIZE_CM, "body.width_cm", b.width_cm),
        (FRONT_CM, "body.front_cm", b.front_cm),
        (MASS_KG, "body.mass_kg", b.mass_kg),
        (tyre.metadata["range"], "motor_model.tyre_friction", profile.motor_model.tyre_friction),
    )
    problems = [
        Problem(None, f"{profile.file}: {wrong}")
        for within, key, value in checks
        if (wrong := within.problem(key, value))
    ]
    if problems:
        raise MazebotError(problems)


class RobotBody:
    """The footprint box, its mass, and the joints that drive it."""

    def __init__(
        self, space: pymunk.Space, profile: RobotProfile, x: float, y: float, heading_deg: float
    ) -> None:
        check_physics(profile)
        b = profile.body
        rear = b.front_cm - b.length_cm
        half = b.width_cm / 2.0
        self.outline = ((b.front_cm, half), (rear, half), (rear, -half), (b.front_cm, -half))
        self.body = pymunk.Body()
        self.body.position = (x, y)
        self.body.angle = math.radians(heading_deg)
        self.shape = pymunk.Poly(self.body, self.outline)
        self.shape.mass = b.mass_kg
        self.shape.friction = ROBOT_FRICTION
        self.shape.elasticity = 0.0
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.control.position = (x, y)
        self.control.angle = self.body.angle
        grip = profile.motor_model.tyre_friction * b.mass_kg * G_CM_S2  # kg cm/s^2
        pivot = pymunk.PivotJoint(self.control, self.body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0  # match velocities only: no pull towards the control body
        pivot.max_force = grip
        gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        gear.max_bias = 0.0
        gear.max_force = grip * profile.track_width_cm / 2.0  # a torque: grip at the wheels
        space.add(self.body, self.shape, self.control, pivot, gear)
        kinematics = Kinematics.of(profile)  # the same conversions the behaviours use
        self._cm_per_deg = kinematics.cm_per_wheel_deg
        self._rad_per_spin_deg = 2.0 * self._cm_per_deg / kinematics.track_width_cm

    def drive(self, forward_deg_s: float, spin_deg_s: float) -> None:
        """Move the control body for wheel speeds: forward, and half right minus left."""
        speed = forward_deg_s * self._cm_per_deg
        angle = self.body.angle
        _set_velocity(self.control, (speed * math.cos(angle), speed * math.sin(angle)))
        _set_angular_velocity(self.control, spin_deg_s * self._rad_per_spin_deg)

    def pose(self) -> tuple[float, float, float]:
        """Axle midpoint (cm) and heading (deg CCW from east, in [-180, 180))."""
        x, y = self.body.position
        return x, y, (math.degrees(self.body.angle) + 180.0) % 360.0 - 180.0

    def centre(self) -> tuple[float, float]:
        """The middle of the footprint, in world cm."""
        x, y = self.body.local_to_world(self.body.center_of_gravity)
        return x, y

    def footprint(self) -> list[tuple[float, float]]:
        """The corners of the body, in world cm."""
        corners = (self.body.local_to_world(p) for p in self.outline)
        return [(c.x, c.y) for c in corners]

    def contact_force(self, dt: float) -> float:
        """Magnitude of the walls' push on the robot during the last step, in newtons."""
        impulses: list[float] = []
        self.body.each_arbiter(lambda arbiter: impulses.append(arbiter.total_impulse.length))
        return sum(impulses) / dt / 100.0  # kg cm/s^2 to N
