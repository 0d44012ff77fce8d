"""The `mazebot maze` command: `maze generate` writes a generated maze file.

`add_maze_command(command)` adds it to the command line, given the factory that makes a
subcommand's parser from its name and summary (the command line's `command`). The maze
itself is `mazebot.generate`, its text `mazebot.maze_writer`; this module parses and checks
the flags, and checks what it writes with the loader before writing it.
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass
from pathlib import Path

from mazebot.errors import MazebotError, unknown
from mazebot.generate import ALGORITHMS, GOALS, SEEDS, SIZE, generate
from mazebot.maze import CELL_CM, MICROMOUSE_CELL_CM, parse_maze
from mazebot.maze_writer import file_format, render, write_text
from mazebot.plot_command import ParserFactory

SUMMARY = "make maze files: generate writes a random maze (docs/generate.md)"
GENERATE = "write a random maze of SIZE cells to FILE, YAML or micromouse .txt"


def add_maze_command(command: ParserFactory) -> argparse.ArgumentParser:
    """Add `maze generate ...`; the handler is `args.command`."""
    maze = command("maze", SUMMARY)
    sub = maze.add_subparsers(required=True, metavar="SUBCOMMAND", help="generate: a random maze")
    gen = sub.add_parser(
        "generate",
        help=GENERATE,
        description=GENERATE[:1].upper() + GENERATE[1:] + ".",
        epilog=maze.epilog,
        formatter_class=maze.formatter_class,
    )
    gen.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="FILE",
        help="the maze file to write, .yaml or .txt (required)",
    )
    gen.add_argument(
        "--size",
        default="16x16",
        help=f"COLSxROWS, each {SIZE[0]} to {SIZE[1]} (default: %(default)s)",
    )
    gen.add_argument(
        "--algorithm",
        default="backtracker",
        help=f"mazelib's generator: {', '.join(ALGORITHMS)} (default: %(default)s)",
    )
    gen.add_argument(
        "--braid-pct",
        default="0",
        metavar="P",
        help="knock out P%% of the inner walls that may go, 0 to 100; 0: a perfect maze, "
        "no loops (default: %(default)s)",
    )
    gen.add_argument(
        "--goal",
        help="exit: an opening in the north wall of the north-east cell; centre: the centre "
        "2 x 2 cells as one room with one entrance, even sizes only (default: exit for YAML, "
        "centre for .txt)",
    )
    gen.add_argument("--seed", default="0", help="0 to 2**32-1 (default: %(default)s)")
    gen.add_argument(
        "--cell-cm",
        metavar="CM",
        help=f"the cell size of a YAML maze (default: {MICROMOUSE_CELL_CM:g}, the contest's)",
    )
    gen.set_defaults(command=generate_maze)
    return maze


@dataclass(frozen=True)
class Options:
    """The flags of `maze generate`, checked."""

    output: str
    cols: int
    rows: int
    algorithm: str
    braid_pct: float
    goal: str
    seed: int
    cell_cm: float


def options(args: argparse.Namespace) -> Options:
    """Check every flag; MazebotError naming the flag for the first one that is wrong."""
    kind = file_format(args.output)
    cols, rows = _size(args.size)
    if args.algorithm not in ALGORITHMS:
        raise MazebotError(f"--algorithm: {unknown('algorithm', args.algorithm, ALGORITHMS)}")
    goal = args.goal or ("exit" if kind == "yaml" else "centre")
    if goal not in GOALS:
        raise MazebotError(f"--goal: {unknown('goal', goal, GOALS)}")
    if goal == "centre" and (cols % 2 or rows % 2):
        raise MazebotError(
            f"--goal centre needs an even number of columns and rows (the centre 2 x 2 cells), "
            f"got --size {cols}x{rows}"
        )
    if args.cell_cm is not None and kind == "txt":
        raise MazebotError(
            f"--cell-cm: a micromouse text file has no cell size (the loader reads "
            f"{MICROMOUSE_CELL_CM:g} cm): write a .yaml file"
        )
    return Options(
        output=args.output,
        cols=cols,
        rows=rows,
        algorithm=args.algorithm,
        braid_pct=_braid_pct(args.braid_pct),
        goal=goal,
        seed=_seed(args.seed),
        cell_cm=_cell_cm(args.cell_cm),
    )


def _size(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d{1,6})\s*[xX]\s*(\d{1,6})\s*", text)
    low, high = SIZE
    if match is None:
        raise MazebotError(f"--size: expected COLSxROWS such as 16x16, got {text!r}")
    cols, rows = int(match[1]), int(match[2])
    if not (low <= cols <= high and low <= rows <= high):
        raise MazebotError(
            f"--size {text}: columns and rows must each be {low} to {high}, got {cols} x {rows}"
        )
    return cols, rows


def _braid_pct(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MazebotError(f"--braid-pct: expected a number from 0 to 100, got {text!r}") from None
    if not (math.isfinite(value) and 0 <= value <= 100):
        raise MazebotError(f"--braid-pct: expected a number from 0 to 100, got {text}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise MazebotError(f"--seed: expected a whole number, got {text!r}") from None
    if not SEEDS[0] <= value <= SEEDS[1]:
        raise MazebotError(f"--seed: expected 0 to 2**32-1, got {text}")
    return value


def _cell_cm(text: str | None) -> float:
    if text is None:
        return MICROMOUSE_CELL_CM
    try:
        value = float(text)
    except ValueError:
        raise MazebotError(f"--cell-cm: expected a number of cm, got {text!r}") from None
    wrong = CELL_CM.problem("cell_cm", value)
    if wrong:
        raise MazebotError(f"--cell-cm: {wrong}")
    return value


def description(opts: Options) -> str:
    """What the file says about itself: the command that makes it again."""
    cell = f" --cell-cm {opts.cell_cm:g}" if opts.cell_cm != MICROMOUSE_CELL_CM else ""
    return (
        f"Generated by mazebot maze generate --size {opts.cols}x{opts.rows} "
        f"--algorithm {opts.algorithm} --braid-pct {opts.braid_pct:g} --goal {opts.goal} "
        f"--seed {opts.seed}{cell} (mazelib's {ALGORITHMS[opts.algorithm][0]})."
    )


def maze_text(opts: Options) -> tuple[str, int]:
    """The file's text and its route's length in cells, checked by the loader (a generator
    bug is caught before anything is written)."""
    maze = generate(opts.cols, opts.rows, opts.algorithm, opts.braid_pct, opts.goal, opts.seed)
    text = render(maze, opts.output, description(opts), opts.cell_cm)
    route = parse_maze(text, opts.output).route()
    if not route:
        raise AssertionError(f"a generated maze without a route: {opts}")
    return text, len(route)


def generate_maze(args: argparse.Namespace) -> int:
    """Write the maze `args` ask for and say what was written; 0 when done."""
    opts = options(args)
    text, route = maze_text(opts)
    write_text(opts.output, text)
    print(
        f"wrote {Path(opts.output)}: {opts.cols} x {opts.rows} cells, {opts.algorithm}, "
        f"braid {opts.braid_pct:g}%, goal {opts.goal}, seed {opts.seed}; "
        f"the shortest route is {route} cells"
    )
    return 0
