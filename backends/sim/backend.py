"""SimRobot: the pymunk simulator behind the `mazebot.robot.Robot` interface.

Physics runs in fixed steps (`physics_dt`, 1/200 s by default) whatever the runner's tick;
`advance(until_s)` runs whole steps until the clock reaches `until_s`. The sensors update
every `ultrasonic_model.update_period_s` and the referee samples every
`Rules.sample_period_s`, both counted in steps, so a run depends only on the seed and on the
commands at each step, never on how time was chunked.

The simulator knows two faults and reports them to the referee, which names the first not
recovered from as a failure's cause: an in-place turn the body did not follow (`TurnWatch`;
recovered from when the robot completed it before driving on), and a misread that a node
says changed its decision (`misled`).
"""

from __future__ import annotations

import math
import random
from dataclasses import replace

from mazebot.backends.sim.body import RobotBody
from mazebot.backends.sim.chipmunk import stepper
from mazebot.backends.sim.motors import Drive
from mazebot.backends.sim.referee import INCOMPLETE_TURN, SENSOR_MISREAD, Referee, Rules
from mazebot.backends.sim.turns import TurnWatch
from mazebot.backends.sim.ultrasonic import Ultrasonic
from mazebot.backends.sim.world import build_space

from mazebot.errors import MazebotError, unknown
from mazebot.kinematics import Kinematics
from mazebot.maze import Maze
from mazebot.profile import RobotProfile
from mazebot.robot import Verdict

PHYSICS_DT = 1.0 / 200.0


def _every(period_s: float, dt: float) -> int:
    """A period as a whole number of physics steps (at least one)."""
    return max(1, round(period_s / dt))


class SimRobot:
    """A simulated EV3 robot in a maze; deterministic for a given seed."""

    def __init__(
        self,
        profile: RobotProfile,
        maze: Maze,
        seed: int = 0,
        preset: str | None = None,
        physics_dt: float = PHYSICS_DT,
        rules: Rules | None = None,
    ) -> None:
        self.profile = profile = profile.with_preset(preset)
        self.maze = maze
        self.seed = seed
        self.sensor_names = profile.sensor_names
        self.dt = physics_dt
        rng = random.Random(seed)  # the run's one generator; each model gets its own stream
        self.space = build_space(maze)
        start = maze.start
        self.body = RobotBody(self.space, profile, start.x_cm, start.y_cm, start.heading_deg)
        self.drive = Drive(
            profile.motor_model,
            profile.max_wheel_speed_deg_s,
            physics_dt,
            random.Random(rng.getrandbits(64)),
        )
        self.sensors = {
            name: Ultrasonic(
                mount, profile.ultrasonic_model, self.space, random.Random(rng.getrandbits(64))
            )
            for name, mount in profile.sensors.items()
        }
        self.referee = Referee(maze, self.body.pose(), rules)
        self.turn_watch = TurnWatch(Kinematics.of(profile), self.referee.rules)
        self._misled: dict[str, int] = {}  # per sensor, the misread already recorded
        self._sense_every = _every(profile.ultrasonic_model.update_period_s, physics_dt)
        self._judge_every = _every(self.referee.rules.sample_period_s, physics_dt)
        self._step = stepper(self.space)  # the space is complete: nothing is added from here on
        self.steps = 0
        self._verdict: Verdict | None = None
        self._sense()
        self._judge()

    # -- the Robot interface

    def distance_cm(self, sensor: str) -> float:
        return self._sensor(sensor).reading

    def true_distance_cm(self, sensor: str) -> float | None:
        """The reading without a misread: the noise-free echo, quantised (or 255.0)."""
        return self._sensor(sensor).true_reading

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        """Record a misread that changed a node's decision: once per misread."""
        drawn = self._sensor(sensor).misreads
        if self._misled.get(sensor) == drawn:
            return
        self._misled[sensor] = drawn
        x, y, _ = self.body.pose()
        what = f"{sensor} read {read_cm:g} cm, truly {true_cm:g} cm ({node})"
        self.referee.fault(
            SENSOR_MISREAD,
            self.now(),
            x,
            y,
            what,
            sensor=sensor,
            read_cm=read_cm,
            true_cm=true_cm,
            node=node,
        )

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        if not (math.isfinite(left_deg_s) and math.isfinite(right_deg_s)):
            raise MazebotError(f"wheel speeds must be numbers, got {left_deg_s}, {right_deg_s}")
        self._command(left_deg_s, right_deg_s)

    def wheel_positions(self) -> tuple[float, float]:
        left, right = self.drive.tachos()
        return float(left), float(right)

    def stop(self) -> None:
        self._command(0.0, 0.0)

    def now(self) -> float:
        return round(self.steps * self.dt, 9)

    def advance(self, until_s: float) -> None:
        target = math.ceil(until_s / self.dt - 1e-9)
        drive_step, body_drive, space_step = self.drive.step, self.body.drive, self._step
        dt, sense_every, judge_every = self.dt, self._sense_every, self._judge_every
        steps = self.steps
        while steps < target:
            body_drive(*drive_step())
            space_step(dt)
            steps += 1
            if steps % sense_every == 0 or steps % judge_every == 0:
                self.steps = steps
                if steps % sense_every == 0:
                    self._sense()
                if steps % judge_every == 0:
                    self._judge()
        self.steps = steps

    def verdict(self) -> Verdict | None:
        if self._verdict is None and self.referee.verdict is not None:
            self._verdict = self._with_causes(self.referee.verdict)
        return self._verdict

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        """The runner's ending judged: a tree success escaped (or a false exit), a timeout
        or a tree failure with its cause."""
        self.referee.judge_ending(ending, self.now(), self.body.pose())
        return self.verdict()

    def _with_causes(self, verdict: Verdict) -> Verdict:
        """The verdict with the faults and what the models had done by then."""
        causes = {
            "faults": [dict(fault) for fault in self.referee.faults],
            "slipped_turns": self.drive.slipped_turns,
            "misreads": {name: sensor.misreads for name, sensor in self.sensors.items()},
            "route_turns": self.referee.route_turns,
            "path_cells": self.referee.path_cells,
            "route_cells": self.referee.route_cells,
            **self.referee.run_details(),
        }
        return replace(verdict, details={**verdict.details, **causes})

    def pose(self) -> tuple[float, float, float]:
        return self.body.pose()

    def close(self) -> None:
        self._command(0.0, 0.0)

    # -- inside

    def _sensor(self, name: str) -> Ultrasonic:
        found = self.sensors.get(name)
        if found is None:
            raise MazebotError(unknown("sensor", name, self.sensor_names))
        return found

    def _command(self, left_deg_s: float, right_deg_s: float) -> None:
        """Command the drive; an in-place turn that ends short is an incomplete turn, and
        the next drive says whether it was completed."""
        drive, angle = self.drive, self.body.body.angle
        drive.command(left_deg_s, right_deg_s)
        short = self.turn_watch.command(drive.turning, drive.turn_slipped, angle, drive.tachos())
        if short is not None:
            x, y, _ = self.body.pose()
            self.referee.fault(
                INCOMPLETE_TURN,
                self.now(),
                x,
                y,
                short.what,
                target_deg=short.target_deg,
                turned_deg=short.turned_deg,
                slipped=short.slipped,
            )
        if not drive.turning and (left_deg_s or right_deg_s):
            recovered = self.turn_watch.drive(angle)
            if recovered is not None:
                self.referee.settle(INCOMPLETE_TURN, recovered)

    def _sense(self) -> None:
        x, y = self.body.body.position
        angle = self.body.body.angle
        for sensor in self.sensors.values():
            sensor.measure(x, y, angle)

    def _judge(self) -> None:
        if self.referee.verdict is None:
            force = self.body.contact_force(self.dt)
            self.referee.observe(self.now(), self.body.pose(), force)
