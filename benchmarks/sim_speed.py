"""Speed of the simulator: the real-time factor of the paper run and of a 16 x 16 maze run,
and mazebot's overhead.

Runs the paper's tree on the paper's maze in the simulator (`mazebot run
trees/hill_climb.yaml`, all of it: files checked, tree compiled, physics, sensors,
referee, runner) and, interleaved with it in the same process, a bare loop that does the
same number of tree ticks, physics steps and ray casts straight on py_trees and pymunk
(benchmarks/bare.py). Prints the real-time factor (simulated s / wall s of the fastest
round) and the ratio mazebot / bare (medians), each beside its target with PASS or MISS
(targets: real-time factor >= 300, mazebot/bare <= 1.3). The real-time factor is one
side's wall time alone, so a busy machine can MISS it; the ratio is measured side by side
and is the steadier number.

Then the same for a cell-by-cell run on a contest-sized maze: `trees/wall_follower.yaml`
(left hand) with the paper's robot on a generated 16 x 16 perfect maze of 30 cm cells
(`mazebot maze generate --size 16x16 --goal exit --seed 11 --cell-cm 30`, written to a
temporary folder), which it escapes in 75 cells; its real-time factor beside the same
target, >= 300. The bare loop on that maze (the paper's tree shape, so a smaller tree than
the wall follower's) is its baseline, printed without a target.

And a flood-fill run: `trees/flood_fill.yaml` on a generated 16 x 16 maze with 10 % braid,
corner to centre (`mazebot maze generate --size 16x16 --braid-pct 10 --goal centre --seed 1
--cell-cm 30`): it explores to the centre, back, and makes its speed run, about 4 minutes
simulated; its real-time factor beside the same target, >= 300.

    python benchmarks/sim_speed.py [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from bare import bare_run, verdict
from mazebot.backends.sim.backend import PHYSICS_DT

from mazebot.generate import generate
from mazebot.maze import load_maze
from mazebot.maze_writer import render, write_text
from mazebot.outcome import Outcome
from mazebot.profile import load_profile
from mazebot.session import RunSettings, run

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = RunSettings(tree=str(ROOT / "trees" / "hill_climb.yaml"), backend="sim")
MAZE_SEED = 11  # the left hand escapes it in 75 cells, about 4 minutes simulated
FLOOD_SEED = 1  # flood fill enters 93 cells, its speed run 21 of them, in 262 s simulated


@dataclass(frozen=True)
class Measured:
    """The wall times of a run and of the bare loop of as many ticks on its maze, measured
    interleaved, and the run's outcome."""

    ours: list[float]
    bare: list[float]
    outcome: Outcome

    @property
    def wall_s(self) -> float:
        return statistics.median(self.ours)

    @property
    def bare_s(self) -> float:
        return statistics.median(self.bare)

    @property
    def real_time_factor(self) -> float:
        """Simulated time over the fastest round's wall time: as timeit advises, the slower
        rounds measure the other processes on the machine, not the simulator."""
        return self.outcome.time_s / min(self.ours)


def side_by_side(settings: RunSettings, rounds: int, maze_path: Path) -> Measured:
    maze = load_maze(maze_path)
    profile = load_profile(settings.robot)
    ours: list[float] = []
    bare: list[float] = []
    for _ in range(rounds):
        start = time.perf_counter()
        outcome = run(settings)
        ours.append(time.perf_counter() - start)
        start = time.perf_counter()
        bare_run(maze, profile, outcome.ticks, settings.tick_s, PHYSICS_DT)
        bare.append(time.perf_counter() - start)
    return Measured(ours, bare, outcome)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    paper = side_by_side(SETTINGS, args.rounds, ROOT / "mazes" / "paper.yaml")
    print(
        f"paper run: {paper.outcome.outcome}, {paper.outcome.time_s:.2f} s simulated, "
        f"{paper.outcome.ticks} ticks"
    )
    print(
        f"mazebot: {1000 * paper.wall_s:.1f} ms   bare loop: {1000 * paper.bare_s:.1f} ms   "
        f"(medians of {args.rounds}; fastest mazebot round {1000 * min(paper.ours):.1f} ms)"
    )
    print(verdict("real-time factor", paper.real_time_factor, ">= 300"))
    print(verdict("mazebot/bare    ", paper.wall_s / paper.bare_s, "<= 1.3"))
    with tempfile.TemporaryDirectory(prefix="sim-speed-") as folder:
        maze = Path(folder) / f"exit_16x16_seed{MAZE_SEED}.yaml"
        text = render(generate(16, 16, goal="exit", seed=MAZE_SEED), maze, "sim_speed", 30.0)
        write_text(maze, text)
        settings = RunSettings(
            tree=str(ROOT / "trees" / "wall_follower.yaml"),
            maze=str(maze),
            robot=str(ROOT / "robots" / "ev3_paper.yaml"),
            overrides={"hand": "left"},
            time_limit_s=3000.0,
        )
        cells = side_by_side(settings, args.rounds, maze)
    print(
        f"16x16 maze run (wall_follower.yaml, left hand, 30 cm cells): {cells.outcome.outcome}, "
        f"{cells.outcome.time_s:.2f} s simulated, {cells.outcome.ticks} ticks"
    )
    print(
        f"mazebot: {1000 * cells.wall_s:.1f} ms   bare loop: {1000 * cells.bare_s:.1f} ms   "
        f"(medians of {args.rounds}; fastest mazebot round {1000 * min(cells.ours):.1f} ms; "
        f"mazebot/bare {cells.wall_s / cells.bare_s:.2f}, no target)"
    )
    print(verdict("16x16 maze real-time factor", cells.real_time_factor, ">= 300"))
    walls, flood = flood_fill_run(args.rounds)
    print(
        f"16x16 flood fill run (flood_fill.yaml, braid 10 %, to the centre, 30 cm cells): "
        f"{flood.outcome}, {flood.time_s:.2f} s simulated, {flood.ticks} ticks, "
        f"speed run {flood.details.get('speed_run_cells')} of {flood.details.get('route_cells')}"
        " cells"
    )
    print(
        f"mazebot: {1000 * statistics.median(walls):.1f} ms   (median of {args.rounds}; "
        f"fastest round {1000 * min(walls):.1f} ms)"
    )
    print(verdict("16x16 flood fill real-time factor", flood.time_s / min(walls), ">= 300"))


def flood_fill_run(rounds: int) -> tuple[list[float], Outcome]:
    """The wall times of the flood-fill run on its generated maze, `rounds` times, and its
    outcome (no bare loop beside it: the bare loop has the paper's tree shape)."""
    with tempfile.TemporaryDirectory(prefix="sim-speed-") as folder:
        maze = Path(folder) / f"centre_16x16_braid10_seed{FLOOD_SEED}.yaml"
        generated = generate(16, 16, braid_pct=10, goal="centre", seed=FLOOD_SEED)
        write_text(maze, render(generated, maze, "sim_speed", 30.0))
        settings = RunSettings(
            tree=str(ROOT / "trees" / "flood_fill.yaml"),
            maze=str(maze),
            robot=str(ROOT / "robots" / "ev3_paper.yaml"),
            time_limit_s=3000.0,
        )
        ours: list[float] = []
        for _ in range(rounds):
            start = time.perf_counter()
            outcome = run(settings)
            ours.append(time.perf_counter() - start)
    return ours, outcome


if __name__ == "__main__":
    main()
