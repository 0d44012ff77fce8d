"""A simulated run depends on its seed only, slips and misreads included.

Each model of the simulator draws from its own random stream, seeded from the run's seed
(backends/sim/backend.py). A determinism test only means something where those streams
are drawn from: so these runs slip (and misread), and are compared with a rerun of the
same seed and with another seed.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import pairwise
from pathlib import Path

import pytest
from mazebot.backends.sim import SimRobot

from mazebot.maze import Maze, Pose, Wall
from mazebot.profile import RobotProfile
from mazebot.session import RunSettings, run

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = str(ROOT / "trees" / "hill_climb.yaml")
SPINS = 16


def open_floor() -> Maze:
    """A large empty room: the robot spins in its middle, touching nothing (the referee
    calls it stuck after 10 s, which changes nothing of the physics)."""
    size = 300.0
    walls = (
        Wall(0, 0, size, 0),
        Wall(size, 0, size, size),
        Wall(size, size, 0, size),
        Wall(0, size, 0, 0),
    )
    return Maze("floor", "", 10, 10, 30.0, 1.5, 15.0, walls, Pose(150.0, 150.0, 0.0))


def slippery(profile: RobotProfile) -> RobotProfile:
    """Half the turns slip, losing half their rotation."""
    motors = replace(profile.motor_model, turn_slip_probability=0.5, turn_slip_fraction=0.5)
    return replace(profile, motor_model=motors)


def spin_and_rest(profile: RobotProfile, seed: int) -> tuple[list[tuple[float, ...]], int]:
    """SPINS in-place turns of the same wheel command, each followed by a rest; the pose
    after each rest, and how many turns slipped."""
    robot = SimRobot(slippery(profile), open_floor(), seed=seed)
    poses = []
    for _ in range(SPINS):
        robot.set_wheel_speeds(-180.0, 180.0)
        robot.advance(robot.now() + 0.5)
        robot.set_wheel_speeds(0.0, 0.0)
        robot.advance(robot.now() + 0.5)
        poses.append(robot.pose())
    return poses, robot.drive.slipped_turns


def turned(poses: list[tuple[float, ...]]) -> list[float]:
    """How far each spin turned the body, in degrees."""
    headings = [0.0] + [p[2] for p in poses]
    return [(b - a) % 360.0 for a, b in pairwise(headings)]


def test_the_same_seed_slips_the_same_turns(paper_robot) -> None:
    first, slipped = spin_and_rest(paper_robot, seed=11)
    assert 0 < slipped < SPINS  # the stream decided: some turns slipped, some did not
    again, slipped_again = spin_and_rest(paper_robot, seed=11)
    assert again == first and slipped_again == slipped  # exactly, pose for pose
    other, _ = spin_and_rest(paper_robot, seed=12)
    assert other != first


def test_a_slipped_turn_turns_the_body_less(paper_robot) -> None:
    poses, slipped = spin_and_rest(paper_robot, seed=11)
    spins = turned(poses)
    full = max(spins)
    short = [s for s in spins if s < 0.75 * full]
    assert len(short) == slipped  # each slip shows as a short turn, and only slips do
    assert all(s == pytest.approx(full / 2, rel=0.1) for s in short)  # half the rotation lost


def test_a_paper_run_that_slips_and_misreads_is_repeated_exactly(tmp_path) -> None:
    # Seed 1 of the paper preset: one turn slips and the run ends in a collision at the
    # 3rd turn after about 11 s (a short run); sensors misread along the way.
    outcomes, traces = [], []
    for name in ("first", "again"):
        trace = tmp_path / f"{name}.jsonl"
        settings = RunSettings(tree=HILL_CLIMB, seed=1, preset="paper", trace=str(trace))
        outcomes.append(run(settings))
        traces.append(trace.read_bytes())
    first, again = outcomes
    assert first.details["slipped_turns"] >= 1
    assert sum(first.details["misreads"].values()) > 0
    assert first == again
    assert traces[0] == traces[1]
