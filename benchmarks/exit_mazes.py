"""Wall following on generated perfect mazes with an exit: every run must escape.

A measurement, not a timing. Writes 100 generated 16 x 16 perfect mazes with an opening in
the outer wall (`mazebot maze generate --size 16x16 --goal exit --braid-pct 0 --seed S
--cell-cm 30 -o FILE.yaml`, seeds 1 to 100) to a temporary folder and runs `mazebot trials`
on them, one trial a maze (seed 0), with the paper's robot (robots/ev3_paper.yaml) and its
default noise, for `trees/wall_follower.yaml` with each hand and for `trees/pledge.yaml`.
In a perfect maze every wall hangs together with the outer wall, so either hand leads to
the exit; the same rule on the grid (tests/grid_rule.py) says how many cells and turns it
takes, and the table counts the runs that drove exactly that path. Prints a row a tree, the escape rate beside its target (100 %) with PASS or MISS,
and every run that did not escape with the `mazebot run` command that replays it.

    python benchmarks/exit_mazes.py [--mazes N] [--robot FILE] [--cell-cm CM] [--jobs J]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from bare import verdict
from maze_runs import ROOT, cells_driven, same_cells, trials, write_mazes

from mazebot.maze import Maze, load_maze
from mazebot.stats import wilson_interval

sys.path.insert(0, str(ROOT / "tests"))  # the tests' grid solver, tests/grid_rule.py
from grid_rule import GridRun, follow_wall, pledge

RUNS: tuple[tuple[str, str, list[str], Callable[[Maze], GridRun]], ...] = (
    # label, tree, --set values, the same rule on the grid
    ("wall_follower.yaml hand=left", "trees/wall_follower.yaml", ["hand=left"], follow_wall),
    (
        "wall_follower.yaml hand=right",
        "trees/wall_follower.yaml",
        ["hand=right"],
        lambda maze: follow_wall(maze, "right"),
    ),
    ("pledge.yaml (hand=right)", "trees/pledge.yaml", [], lambda maze: pledge(maze, "right")),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mazes", type=int, default=100, help="generated mazes, seeds 1..N")
    parser.add_argument("--size", default="16x16")
    parser.add_argument("--robot", default="robots/ev3_paper.yaml")
    parser.add_argument("--cell-cm", type=float, default=30.0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--time-limit-s", type=float, default=6000.0)
    args = parser.parse_args()
    lines, failures, verdicts = [], [], []
    with tempfile.TemporaryDirectory(prefix="exit-mazes-") as folder:
        seeds = range(1, args.mazes + 1)
        mazes = write_mazes(Path(folder), args.size, "exit", 0, seeds, ".yaml", args.cell_cm)
        print(
            f"mazes: {len(mazes)} (mazebot maze generate --size {args.size} --goal exit "
            f"--braid-pct 0 --seed S --cell-cm {args.cell_cm:g} -o FILE.yaml, S = 1 to "
            f"{args.mazes})",
            flush=True,
        )
        loaded = [load_maze(path) for path in mazes]
        for label, tree, sets, rule in RUNS:
            options = ["--robot", args.robot, "--jobs", str(args.jobs)]
            options += ["--time-limit-s", f"{args.time_limit_s:g}"]
            options += [word for value in sets for word in ("--set", value)]
            by_maze = trials(ROOT / tree, mazes, options)
            rows = [by_maze[str(path)] for path in mazes]
            escaped = [row for row in rows if row["outcome"] == "escaped"]
            low, high = wilson_interval(len(escaped), len(rows))
            times = [row["time_s"] for row in escaped]
            turns = [row["turns"] for row in escaped]
            grids = [rule(maze) for maze in loaded]
            on_path = sum(  # did it drive the grid rule's path?
                grid.reached
                and row["outcome"] == "escaped"
                and row["turns"] == grid.turns
                and same_cells(cells_driven(row, args.cell_cm), grid.moves)
                for row, grid in zip(rows, grids, strict=True)
            )
            lines.append(
                f"| {label} | {len(escaped)} of {len(rows)} | {100 * low:.0f}-{100 * high:.0f} % "
                f"| {_spread(times, ' s')} | {_spread(turns, '')} | {on_path} of {len(rows)} |"
            )
            failures += [
                f"- {label}, {Path(row['maze']).name}: {row['outcome']}, {row['reason']}; "
                f"replay: {_replay(row, args)}"
                for row in rows
                if row["outcome"] != "escaped"
            ]
            verdicts.append(verdict(f"escaped % {label}", 100 * len(escaped) / len(rows), ">= 100"))
    print()
    print("| tree | escaped | 95 % interval | time | turns | on the grid rule's path |")
    print("| --- | --: | --: | --: | --: | --: |")
    print("\n".join(lines))
    print()
    print("\n".join(failures) if failures else "every run escaped")
    print("\n".join(verdicts))


def _spread(values: list[float], unit: str) -> str:
    if not values:
        return "-"
    mean, sd = statistics.fmean(values), statistics.pstdev(values)
    return f"{mean:.0f} ± {sd:.0f}{unit} ({min(values):.0f} to {max(values):.0f})"


def _replay(row: dict[str, object], args: argparse.Namespace) -> str:
    """The commands that replay one trial: its maze written again from its seed, then the
    trial's own `mazebot run` command on it."""
    seed = int(str(row["maze"]).rsplit("seed", 1)[1].split(".")[0])
    maze = f"maze_{seed}.yaml"
    run = str(row["provenance.command"]).replace(str(row["maze"]), maze)
    return (
        f"`mazebot maze generate --size {args.size} --goal exit --seed {seed} "
        f"--cell-cm {args.cell_cm:g} -o {maze} && {run}`"
    )


if __name__ == "__main__":
    main()
