"""Tick overhead of a tree loaded from YAML against the same tree built by hand in py_trees.

Builds the paper's tree three times: from trees/hill_climb.yaml; by hand from mazebot's
own leaf classes (what the loader's output costs); and by hand in plain py_trees with
trivial leaves written here that do the same work on the robot (what the whole of
mazebot costs). Each ticks the same number of times against its own mock robot running
the paper scenario, interleaved in rounds, and the ratios of the tick times are printed,
yaml/hand beside its target (<= 1.05) with PASS or MISS.

    python benchmarks/tick_overhead.py [--ticks N] [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import py_trees
from bare import paper_shape, trivial_hill_climb, verdict
from mazebot.backends.mock import DEFAULT_SCENARIO, MockRobot, load_scenario
from mazebot.behaviours import DriveDistance, DriveUntil, OutOfMaze, SensorGreater, Stop, Turn
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.compiler import compile_tree
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics
from mazebot.profile import load_profile

ROOT = Path(__file__).resolve().parent.parent
PROFILE = load_profile(ROOT / "robots" / "ev3_paper.yaml")
KIN = Kinematics.of(PROFILE)
TICK_S = 0.05


def from_yaml() -> Behaviour:
    return compile_tree(ROOT / "trees" / "hill_climb.yaml", sensors=PROFILE.sensor_names).root


def by_hand_with_mazebot_leaves() -> Behaviour:
    def turn(angle: float) -> Behaviour:
        return Turn("Turn", {"angle_deg": angle, "speed_deg_s": 90.0, "timeout_s": 20.0})

    def drive(cm: float) -> Behaviour:
        return DriveDistance(
            "DriveDistance", {"distance_cm": cm, "speed_cm_s": 15.0, "timeout_s": 30.0}
        )

    return paper_shape(
        OutOfMaze("OutOfMaze", {"open_cm": 255.0, "for_s": 0.3}),
        DriveUntil(
            "DriveUntil",
            {"sensor": "front", "below_cm": 10.0, "speed_cm_s": 15.0, "timeout_s": 60.0},
        ),
        Stop("Stop", {}),
        drive(-5.0),
        SensorGreater("SensorGreater", {"sensor": "left", "other": "right", "margin_cm": 0.0}),
        turn(90.0),
        turn(-90.0),
        drive(15.0),
    )


class Bench:
    """One tree on its own mock robot, ticked by a bare loop; restarts when the run ends."""

    def __init__(self, build: Callable[[], Behaviour]) -> None:
        self.build = build
        self.ctx: RunContext | None = None
        self.reset()

    def reset(self) -> None:
        if self.ctx is not None:
            self.ctx.blackboard.close()
        self.robot = MockRobot(PROFILE, load_scenario(DEFAULT_SCENARIO, PROFILE.sensor_names))
        self.ctx = RunContext(self.robot, KIN, RunBlackboard(()))
        self.root = self.build()
        py_trees.trees.setup(self.root, ctx=self.ctx, robot=self.robot, kin=KIN)

    def ticks(self, n: int) -> float:
        """Seconds spent in n ticks (the robot's simulated time runs outside the clock)."""
        assert self.ctx is not None
        spent = 0.0
        for _ in range(n):
            self.ctx.new_tick()
            start = time.perf_counter()
            self.root.tick_once()
            spent += time.perf_counter() - start
            if self.root.status != Status.RUNNING:
                self.reset()
            else:
                self.robot.advance(self.robot.now() + TICK_S)
        return spent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=2000, help="ticks per tree per round")
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    benches = {
        "yaml": Bench(from_yaml),
        "hand, mazebot leaves": Bench(by_hand_with_mazebot_leaves),
        "hand, trivial leaves": Bench(trivial_hill_climb),
    }
    times: dict[str, list[float]] = {name: [] for name in benches}
    for _ in range(args.rounds):
        for name, bench in benches.items():
            times[name].append(bench.ticks(args.ticks))
    med = {name: statistics.median(t) for name, t in times.items()}
    per_tick = {name: 1e6 * m / args.ticks for name, m in med.items()}
    for name, micro in per_tick.items():
        print(
            f"{name:<22} {micro:7.1f} us/tick (median of {args.rounds} rounds of {args.ticks} ticks)"
        )
    print(
        verdict("yaml/hand (same leaves)   ", med["yaml"] / med["hand, mazebot leaves"], "<= 1.05")
    )
    print(
        f"yaml/hand (trivial leaves) = {med['yaml'] / med['hand, trivial leaves']:>7.3f}   (no target)"
    )


if __name__ == "__main__":
    main()
