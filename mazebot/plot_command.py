"""The `mazebot plot` command: draw a saved trace as a plot, and as a GIF if asked; or
print the robot's final map as text (`--map-text`).

`add_plot_command(command)` adds it to the command line, given the factory that makes a
subcommand's parser from its name and summary (the command line's `command`). The
drawing itself is `mazebot.plot` and `mazebot.animate`; this module only parses and runs.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

SUMMARY = (
    "draw a saved trace (mazebot run --trace FILE): the plot, an animation if asked, "
    "or the robot's map as text"
)

ParserFactory = Callable[[str, str], argparse.ArgumentParser]


def add_plot_command(command: ParserFactory) -> argparse.ArgumentParser:
    """Add `plot TRACE [-o FILE] [--gif FILE] [--map-text]`; its handler is `args.command`."""
    plot = command("plot", SUMMARY)
    plot.add_argument("trace", metavar="TRACE", help="a trace file, one JSON line a tick")
    plot.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help="draw the run to FILE, .png, .svg, .pdf ... (default: the trace's name with .png)",
    )
    plot.add_argument("--gif", metavar="FILE", help="animate the run to FILE too (default: none)")
    plot.add_argument(
        "--map-text",
        action="store_true",
        help="print the robot's final map as text, north up (a tree with a map: wall_follower, "
        "pledge), and draw only what -o or --gif asks for",
    )
    plot.set_defaults(command=plot_trace)
    return plot


def output_path(args: argparse.Namespace) -> Path:
    """Where the plot goes: -o, or the trace's name with .png (run.jsonl: run.png)."""
    return Path(args.output) if args.output else Path(args.trace).with_suffix(".png")


def plot_trace(args: argparse.Namespace) -> int:
    """Draw the trace `args.trace` to `output_path(args)` and to `args.gif`; 0 when done.

    Bad input (no such trace, a line that is not JSON, a FIFO, the header's maze missing,
    an unknown picture type) raises MazebotError, for the command line to report."""
    from mazebot.animate import save_gif
    from mazebot.errors import MazebotError
    from mazebot.plot import check_picture_type, load_run, save_plot

    out = output_path(args) if args.output or not args.map_text else None
    if out:
        check_picture_type(out)
    for picture in (out, args.gif):
        if picture and Path(picture).resolve() == Path(args.trace).resolve():
            raise MazebotError(f"{picture}: a picture would overwrite the trace: name another")
    if args.map_text:
        print_map_text(args.trace)
    if not (out or args.gif):
        return 0
    run = load_run(args.trace)
    if out:
        save_plot(run, out)
    if args.gif:
        save_gif(run, args.gif)
    return 0


def print_map_text(trace_path: str) -> None:
    """Print the trace's final map (mazebot.map_text); MazebotError when it has none."""
    from mazebot.errors import MazebotError
    from mazebot.map_text import map_text
    from mazebot.trace import load_trace

    record = load_trace(trace_path).final_map()
    if record is None:
        raise MazebotError(
            f"{trace_path}: the trace has no map: its tree keeps none "
            "(StartMap makes one, as in trees/wall_follower.yaml)"
        )
    print(map_text(record), flush=True)
