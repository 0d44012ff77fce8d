"""Speed of the simulator: the real-time factor of the paper run, and mazebot's overhead.

Runs the paper's tree on the paper's maze in the simulator (`mazebot run
trees/hill_climb.yaml`, all of it: files checked, tree compiled, physics, sensors,
referee, runner) and, interleaved with it in the same process, a bare loop that does the
same number of tree ticks, physics steps and ray casts straight on py_trees and pymunk
(benchmarks/bare.py). Prints the real-time factor (simulated s / wall s) and the ratio
mazebot / bare, each beside its target with PASS or MISS (targets: real-time factor >= 300,
mazebot/bare <= 1.3). The real-time factor is one side's wall time alone, so a busy
machine can MISS it; the ratio is measured side by side and is the steadier number.

    python benchmarks/sim_speed.py [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from bare import bare_run, verdict
from mazebot.backends.sim.backend import PHYSICS_DT

from mazebot.maze import load_maze
from mazebot.profile import load_profile
from mazebot.session import RunSettings, run

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = RunSettings(tree=str(ROOT / "trees" / "hill_climb.yaml"), backend="sim")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    maze = load_maze(ROOT / "mazes" / "paper.yaml")
    profile = load_profile(ROOT / "robots" / "ev3_paper.yaml")
    ours: list[float] = []
    bare: list[float] = []
    simulated = 0.0
    for _ in range(args.rounds):
        start = time.perf_counter()
        outcome = run(SETTINGS)
        ours.append(time.perf_counter() - start)
        simulated = outcome.time_s
        start = time.perf_counter()
        bare_run(maze, profile, outcome.ticks, SETTINGS.tick_s, PHYSICS_DT)
        bare.append(time.perf_counter() - start)
    wall, wall_bare = statistics.median(ours), statistics.median(bare)
    print(f"paper run: {outcome.outcome}, {simulated:.2f} s simulated, {outcome.ticks} ticks")
    print(
        f"mazebot: {1000 * wall:.1f} ms   bare loop: {1000 * wall_bare:.1f} ms   (medians of {args.rounds})"
    )
    print(verdict("real-time factor", simulated / wall, ">= 300"))
    print(verdict("mazebot/bare    ", wall / wall_bare, "<= 1.3"))


if __name__ == "__main__":
    main()
