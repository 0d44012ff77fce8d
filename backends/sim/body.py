"""The robot's body in the pymunk space, driven through the grip of its two tyres.

Each wheel has a kinematic "ground" body that moves, without turning, at the velocity the
wheel's speed asks for, along the robot's heading. At each wheel two groove joints tie the
robot to its ground with bounded forces: rolling (along the heading) and sideways grip
(across it), each limited to the wheel's share of mu times the weight. The limits are
separate, so a wheel that spins against a wall still grips sideways: the robot pivots or
stalls instead of crabbing. Its velocity is never set directly, so it cannot pass through
a wall.
"""

from __future__ import annotations

import dataclasses
import math

import pymunk
from mazebot.backends.sim.chipmunk import angle_getter, angle_setter, velocity_setter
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


ANGLE_EPS = 1e-9  # rad: a heading change below it keeps the grounds' axes (1e-7 deg)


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


def _ground(x: float, y: float, angle: float) -> pymunk.Body:
    """A kinematic body that a wheel rolls on: it never turns, its angle is set."""
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.position = (x, y)
    body.angle = angle
    return body


def _tyres(
    grounds: tuple[pymunk.Body, pymunk.Body], robot: pymunk.Body, grip: float, track_cm: float
) -> list[pymunk.Constraint]:
    """Each wheel's contact with its ground, at the wheel: rolling and sideways grip.

    A groove joint constrains the velocity across its groove: one along the ground's y
    (across the heading) matches the wheel's speed along the heading, one along its x
    stops the wheel sliding sideways. Each is bounded by the wheel's share of the grip,
    on its own (a friction box, not a circle). The grounds never turn, so their velocity
    fields are uniform: where a ground sits does not matter, only its angle.
    """
    far = 1e6  # cm: grooves longer than any run, so no anchor reaches their ends
    share = grip / 2.0  # the weight is on the two wheels, half each
    joints: list[pymunk.Constraint] = []
    for ground, side in zip(grounds, (1.0, -1.0), strict=True):  # left, right
        wheel = (0.0, side * track_cm / 2.0)
        rolling = pymunk.GrooveJoint(ground, robot, (0.0, -far), (0.0, far), wheel)
        sideways = pymunk.GrooveJoint(ground, robot, (-far, 0.0), (far, 0.0), wheel)
        for joint in (rolling, sideways):
            joint.max_force = share
            joint.max_bias = 0.0  # match velocities only, never pull positions
            joints.append(joint)
    return joints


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
        grip = profile.motor_model.tyre_friction * b.mass_kg * G_CM_S2  # kg cm/s^2
        angle = self.body.angle
        self.grounds = (_ground(x, y, angle), _ground(x, y, angle))  # left, right
        space.add(self.body, self.shape, *self.grounds)
        space.add(*_tyres(self.grounds, self.body, grip, profile.track_width_cm))
        self._cm_per_deg = Kinematics.of(profile).cm_per_wheel_deg  # as the behaviours use
        self._angle = angle_getter(self.body)
        self._set_grounds = tuple(
            (angle_setter(ground), velocity_setter(ground)) for ground in self.grounds
        )
        self._driven = (math.nan, math.nan, math.nan)  # forward, spin, angle last applied

    def drive(self, forward_deg_s: float, spin_deg_s: float) -> None:
        """Move the wheels' grounds for wheel speeds: forward, and half right minus left.

        Skipped when nothing changed since the last step (the usual case on a straight).
        """
        angle = self._angle()
        forward, spin, last = self._driven
        if forward == forward_deg_s and spin == spin_deg_s and abs(angle - last) < ANGLE_EPS:
            return
        self._driven = (forward_deg_s, spin_deg_s, angle)
        k = self._cm_per_deg
        cos, sin = math.cos(angle), math.sin(angle)
        (left_angle, left_velocity), (right_angle, right_velocity) = self._set_grounds
        speed = (forward_deg_s - spin_deg_s) * k
        left_angle(angle)
        left_velocity((speed * cos, speed * sin))
        speed = (forward_deg_s + spin_deg_s) * k
        right_angle(angle)
        right_velocity((speed * cos, speed * sin))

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
