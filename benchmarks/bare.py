"""A bare simulation for the benchmarks: the paper's tree in plain py_trees with trivial
leaves, and the same physics and ray casts done with pymunk directly, without mazebot's
layers (no runner, context, ports, motor or sensor models, referee or trace). It steps,
casts and sets the wheels' grounds through the same direct chipmunk calls as the simulator
(backends/sim/chipmunk.py), so mazebot/bare measures mazebot's layers, not pymunk's."""

from __future__ import annotations

import math
from typing import Any

import py_trees
import pymunk
from mazebot.backends.sim.chipmunk import RayCaster, angle_setter, stepper, velocity_setter
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mazebot.kinematics import Kinematics
from mazebot.maze import Maze
from mazebot.profile import RobotProfile


def verdict(label: str, value: float, target: str) -> str:
    """One result line: a measured number, its target (`<= 1.05`, `>= 300`) and PASS or
    MISS, so a reader sees at once which targets this run met."""
    op, bound = target.split()
    met = value <= float(bound) if op == "<=" else value >= float(bound)
    shown = f"{value:.0f}" if abs(value) >= 100 else f"{value:.3f}"
    return f"{label} = {shown:>7}   target {target:<7} {'PASS' if met else 'MISS'}"


class Trivial(Behaviour):
    """A hand-written leaf: reads the robot directly, no ports, no timeout, no checks."""

    def setup(self, **kwargs: object) -> None:
        self.robot: Any = kwargs["robot"]
        self.kin: Kinematics = kwargs["kin"]


class TrivialOpen(Trivial):
    """Every sensor reads 255 for 0.3 s."""

    since: float | None = None

    def update(self) -> Status:
        d = self.robot.distance_cm
        if not (d("front") >= 255 and d("left") >= 255 and d("right") >= 255):
            self.since = None
            return Status.FAILURE
        if self.since is None:
            self.since = self.robot.now()
        return Status.SUCCESS if self.robot.now() - self.since >= 0.3 else Status.FAILURE


class TrivialDrive(Trivial):
    def update(self) -> Status:
        if self.robot.distance_cm("front") < 10.0:
            self.robot.stop()
            return Status.SUCCESS
        self.robot.set_wheel_speeds(*self.kin.wheel_speeds(15.0))
        return Status.RUNNING


class TrivialStop(Trivial):
    def update(self) -> Status:
        self.robot.stop()
        return Status.SUCCESS


class TrivialMove(Trivial):
    """Drive a distance (cm) or turn an angle (deg) by the wheels' tachos."""

    def __init__(self, name: str, distance: float = 0.0, angle: float = 0.0) -> None:
        super().__init__(name)
        self.distance, self.angle = distance, angle

    def initialise(self) -> None:
        self.start = self.robot.wheel_positions()

    def update(self) -> Status:
        left, right = self.robot.wheel_positions()
        moved = (left - self.start[0], right - self.start[1])
        done = (
            abs(self.kin.heading_change_deg(*moved)) >= abs(self.angle) - 0.1
            if self.angle
            else abs(self.kin.travelled_cm(*moved)) >= abs(self.distance) - 0.1
        )
        if done:
            self.robot.stop()
            return Status.SUCCESS
        speed = 15.0 if self.distance > 0 else -15.0
        turn = 90.0 if self.angle > 0 else -90.0
        command = self.kin.wheel_speeds(0.0, turn) if self.angle else self.kin.wheel_speeds(speed)
        self.robot.set_wheel_speeds(*command)
        return Status.RUNNING


class TrivialGreater(Trivial):
    def update(self) -> Status:
        left, right = self.robot.distance_cm("left"), self.robot.distance_cm("right")
        return Status.SUCCESS if left > right else Status.FAILURE


def paper_shape(
    out_of_maze: Behaviour,
    drive_until: Behaviour,
    stop: Behaviour,
    back_off: Behaviour,
    left_greater: Behaviour,
    turn_left: Behaviour,
    turn_right: Behaviour,
    drive_clear: Behaviour,
) -> Behaviour:
    """trees/hill_climb.yaml's composites, built by hand in py_trees around given leaves."""
    seq, sel = py_trees.composites.Sequence, py_trees.composites.Selector
    approach = seq("ApproachWall", True, [drive_until, stop, back_off])
    turn = sel(
        "TurnTowardLarger", True, [seq("Sequence", True, [left_greater, turn_left]), turn_right]
    )
    climb = seq("ClimbStep", True, [approach, turn])
    keep = py_trees.decorators.SuccessIsRunning("KeepRunningUntilFailure", climb)
    return seq(
        "HillClimb", True, [sel("ReactiveFallback", False, [out_of_maze, keep]), drive_clear]
    )


def trivial_hill_climb() -> Behaviour:
    """The paper's tree in plain py_trees from trivial leaves; set up with robot= and kin=."""
    return paper_shape(
        TrivialOpen("OutOfMaze"),
        TrivialDrive("DriveUntil"),
        TrivialStop("Stop"),
        TrivialMove("DriveDistance", distance=-5.0),
        TrivialGreater("SensorGreater"),
        TrivialMove("Turn", angle=90.0),
        TrivialMove("Turn", angle=-90.0),
        TrivialMove("DriveDistance", distance=15.0),
    )


class BareSim:
    """The walls, the body on its wheels' joints (as backends/sim/body.py ties them), and
    cones of rays, straight on pymunk."""

    def __init__(
        self, maze: Maze, profile: RobotProfile, dt: float, sense_every: int, rays: int
    ) -> None:
        self.space = pymunk.Space()
        self.space.collision_slop = 0.02
        for w in maze.walls:
            wall = pymunk.Segment(
                self.space.static_body, (w.x1, w.y1), (w.x2, w.y2), maze.wall_thickness_cm / 2
            )
            wall.filter = pymunk.ShapeFilter(categories=1)
            self.space.add(wall)
        b = profile.body
        outline = [(b.front_cm, b.width_cm / 2), (b.front_cm - b.length_cm, b.width_cm / 2)]
        outline += [(x, -y) for x, y in reversed(outline)]
        self.body = pymunk.Body()
        self.body.position = (maze.start.x_cm, maze.start.y_cm)
        self.body.angle = math.radians(maze.start.heading_deg)
        shape = pymunk.Poly(self.body, outline)
        shape.mass = b.mass_kg
        shape.filter = pymunk.ShapeFilter(categories=2)
        self.space.add(self.body, shape)
        self.grounds = [pymunk.Body(body_type=pymunk.Body.KINEMATIC) for _ in (0, 1)]
        grip = profile.motor_model.tyre_friction * b.mass_kg * 981.0
        for ground, side in zip(self.grounds, (1, -1), strict=True):  # left, right
            ground.position, ground.angle = self.body.position, self.body.angle
            wheel = (0, side * profile.track_width_cm / 2)
            rolling = pymunk.GrooveJoint(ground, self.body, (0, -1e6), (0, 1e6), wheel)
            sideways = pymunk.GrooveJoint(ground, self.body, (-1e6, 0), (1e6, 0), wheel)
            for joint in (rolling, sideways):
                joint.max_bias, joint.max_force = 0.0, grip / 2
            self.space.add(ground, rolling, sideways)
        self.kin = Kinematics.of(profile)
        self.mounts = list(profile.sensors.values())
        cone = profile.ultrasonic_model.cone_deg
        self.offsets = [math.radians(cone * (i / (rays - 1) - 0.5)) for i in range(rays)]
        self.readings = {m.name: 255.0 for m in self.mounts}
        self.command = [0.0, 0.0]
        self.speed = [0.0, 0.0]
        self.wheels = [0.0, 0.0]
        self.dt, self.sense_every, self.steps = dt, sense_every, 0
        self.cast = RayCaster(self.space, pymunk.ShapeFilter(mask=1)).first
        self.space_step = stepper(self.space)
        self.set_grounds = [(angle_setter(g), velocity_setter(g)) for g in self.grounds]

    # the four calls the trivial leaves make
    def distance_cm(self, name: str) -> float:
        return self.readings[name]

    def set_wheel_speeds(self, left: float, right: float) -> None:
        self.command = [left, right]

    def stop(self) -> None:
        self.command = [0.0, 0.0]

    def wheel_positions(self) -> tuple[float, float]:
        return self.wheels[0], self.wheels[1]

    def now(self) -> float:
        return self.steps * self.dt

    def step(self) -> None:
        """One physics step: a first-order motor lag, the wheels' grounds, pymunk, the rays."""
        k = self.dt / 0.05
        for i in (0, 1):
            self.speed[i] += (self.command[i] - self.speed[i]) * k
            self.wheels[i] += self.speed[i] * self.dt
        angle = self.body.angle
        cos, sin = math.cos(angle), math.sin(angle)
        for (set_angle, set_velocity), speed in zip(self.set_grounds, self.speed, strict=True):
            v = self.kin.distance_cm(speed)
            set_angle(angle)
            set_velocity((v * cos, v * sin))
        self.space_step(self.dt)
        self.steps += 1
        if self.steps % self.sense_every == 0:
            self.sense()

    def sense(self) -> None:
        x, y = self.body.position
        angle = self.body.angle
        for m in self.mounts:
            ox = x + math.cos(angle) * m.x_cm - math.sin(angle) * m.y_cm
            oy = y + math.sin(angle) * m.x_cm + math.cos(angle) * m.y_cm
            nearest = 255.0
            for offset in self.offsets:
                a = angle + math.radians(m.heading_deg) + offset
                end = (ox + 250 * math.cos(a), oy + 250 * math.sin(a))
                hit = self.cast((ox, oy), end)
                if hit is not None:
                    nearest = min(nearest, hit[0] * 250)
            self.readings[m.name] = nearest


def bare_run(maze: Maze, profile: RobotProfile, ticks: int, tick_s: float, dt: float) -> None:
    """Tick the trivial tree `ticks` times with the physics of tick_s between ticks."""
    sim = BareSim(
        maze,
        profile,
        dt,
        round(profile.ultrasonic_model.update_period_s / dt),
        profile.ultrasonic_model.rays,
    )
    root = trivial_hill_climb()
    py_trees.trees.setup(root, robot=sim, kin=sim.kin)
    steps_per_tick = round(tick_s / dt)
    for _ in range(ticks):
        root.tick_once()
        for _ in range(steps_per_tick):
            sim.step()
