"""Physics against the grid: the wall follower reaches the centre in the simulator on exactly
the mazes where the left-hand rule reaches it on the grid.

A measurement, not a timing. On the 13 classic contest mazes (mazes/micromouse/classic/) and
on generated 16 x 16 centre mazes with loops (`mazebot maze generate --size 16x16 --goal
centre --braid-pct 10 --seed S`, seeds 1 to 50, written to a temporary folder) it runs
`trees/wall_follower.yaml` with `mazebot trials` (one trial a maze, seed 0, the robot's
default noise) and the same hand's rule on the maze's grid (tests/grid_rule.py: the hand's
side, else ahead, else the other side, else back; it stops at the goal or when it comes into
a cell with a heading a second time, as the tree does). Prints a row a maze, then the share
of mazes where both reach the centre or both do not, beside its target (>= 95 %) with PASS
or MISS, and how many of those took the grid's path (the same number of turns and cells).

    python benchmarks/agreement.py [--generated N] [--braid-pct P] [--robot FILE]
                                   [--cell-cm CM] [--hand left|right] [--jobs J]

The robot is robots/micromouse.yaml at the contest's 18 cm cells by default; `--robot
robots/ev3_paper.yaml --cell-cm 30` runs the paper's robot on the same grids at 30 cm.
A wall follower that never reaches the centre goes round until it repeats itself, over
1000 s of simulated time on some mazes: the time limit is 6000 s.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

from bare import verdict
from maze_runs import ROOT, cells_driven, same_cells, trials, write_mazes

from mazebot.maze import load_maze

sys.path.insert(0, str(ROOT / "tests"))  # the tests' grid solver, tests/grid_rule.py
from grid_rule import follow_wall

CLASSIC = sorted((ROOT / "mazes" / "micromouse" / "classic").glob("*.txt"))
TREE = ROOT / "trees" / "wall_follower.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generated", type=int, default=50, help="generated mazes, seeds 1..N")
    parser.add_argument("--braid-pct", type=float, default=10.0)
    parser.add_argument("--size", default="16x16")
    parser.add_argument("--robot", default="robots/micromouse.yaml")
    parser.add_argument("--cell-cm", type=float, default=None, help="default: the contest's")
    parser.add_argument("--hand", choices=("left", "right"), default="left")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--time-limit-s", type=float, default=6000.0)
    parser.add_argument("--no-classic", action="store_true", help="the generated mazes only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="agreement-") as folder:
        seeds = range(1, args.generated + 1)
        generated = write_mazes(Path(folder), args.size, "centre", args.braid_pct, seeds, ".txt")
        mazes = ([] if args.no_classic else CLASSIC) + generated
        print(
            f"mazes: {len(mazes) - len(generated)} classic, {len(generated)} generated "
            f"(mazebot maze generate --size {args.size} --goal centre --braid-pct "
            f"{args.braid_pct:g} --seed S -o FILE.txt, S = 1 to {args.generated})",
            flush=True,
        )
        options = ["--robot", args.robot, "--set", f"hand={args.hand}", "--jobs", str(args.jobs)]
        options += ["--time-limit-s", f"{args.time_limit_s:g}"]
        options += ["--cell-cm", f"{args.cell_cm:g}"] if args.cell_cm else []
        rows = trials(TREE, mazes, options)
        table, agree, same = [], 0, 0
        for path in mazes:
            maze = load_maze(path, args.cell_cm)
            grid = follow_wall(maze, args.hand)
            row = rows[str(path)]
            reached = row["outcome"] == "reached_goal"
            cells = cells_driven(row, maze.cell_cm)
            agrees = grid.reached == reached
            ending = "centre" if grid.reached else "repeat at {},{}".format(*grid.cells[-1])
            physics = "centre" if reached else _ending(row)
            same_path = (
                agrees
                and physics == ending
                and row["turns"] == grid.turns
                and same_cells(cells, grid.moves)
            )
            agree += agrees
            same += same_path
            table.append(
                f"| {path.name} | {ending} | {grid.moves} | {grid.turns} | {physics} | "
                f"{cells:.1f} | {row['turns']} | {row['time_s']:.1f} | "
                f"{'yes' if same_path else 'yes, another path' if agrees else 'NO'} |"
            )
    print()
    print(
        f"| maze | grid, {args.hand} hand | cells | turns | physics | cells | turns | time s "
        "| agree |"
    )
    print("| --- | --- | --: | --: | --- | --: | --: | --: | --- |")
    print("\n".join(table))
    print()
    print(f"agree: {agree} of {len(mazes)}, {same} of them on the grid's path (its turns, cells)")
    print(verdict("agreement %", 100 * agree / len(mazes), ">= 95"))


def _ending(row: dict[str, object]) -> str:
    """What ended a run that did not reach the centre: the tree giving up where it came into
    a cell a second time with the same heading, or the referee's outcome and reason."""
    repeat = re.search(r"Visited: cell (\d+),(\d+) entered", str(row["reason"]))
    if row["outcome"] == "failed" and row.get("cause") == "tree failure" and repeat:
        return "repeat at {},{}".format(*repeat.groups())
    return f"{row['outcome']}: {row['reason']}"


if __name__ == "__main__":
    main()
