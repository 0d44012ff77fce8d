"""The `mazebot` command: run, trials, validate, nodes, export, examples.

Exit status: 0 when the robot escaped (or the command did its job), 1 for any other outcome
of a run, 2 for bad input, 3 when a fault cut the run short, 130 when interrupted, and 141
when stdout was closed before everything was written (`mazebot nodes | head -n 1`): the
command then stops quietly, as a Unix tool killed by SIGPIPE does (128 + 13), so a shell
reports the same status it reports for `yes | head -n 1`.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from mazebot.errors import MazebotError, RunFault
from mazebot.outcome import Outcome

if TYPE_CHECKING:
    from mazebot.session import RunSettings

EXIT_BAD_INPUT = 2
EXIT_FAULT = 3
EXIT_INTERRUPTED = 130
EXIT_CLOSED_PIPE = 141
"""stdout was closed early, e.g. by `| head`: 128 + SIGPIPE, what a shell shows for a Unix tool
that the closed pipe ended."""

EPILOG = """\
exit status:
  0    the robot escaped, or the command did its job
  1    any other outcome of a run (collision, stuck, timeout ...); a trial that crashed
  2    bad input: a tree, maze, robot or scenario file, a flag (the message says where)
  3    a fault cut the run short (the link to the EV3 lost)
  130  interrupted (Ctrl-C)
  141  stdout closed before everything was written (mazebot nodes | head -n 1):
       the command stops quietly, as Unix tools do

A shipped tree, maze, robot or scenario can be named without a path: mazebot run hill_climb.
Every command has its own --help, e.g. mazebot run --help."""


def main(argv: Sequence[str] | None = None) -> int:
    try:
        parser = _parser()
        args = parser.parse_args(argv)
        try:
            return int(args.command(args))
        except MazebotError as error:
            for problem in error.problems:
                print(f"mazebot: error: {problem}", file=sys.stderr)
            return EXIT_FAULT if isinstance(error, RunFault) else EXIT_BAD_INPUT
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
    except BrokenPipeError:
        return _stdout_closed()


def _stdout_closed() -> int:
    """The reader of stdout has gone (`| head`): point stdout at devnull, so that the
    interpreter's last flush of what is still buffered does not fail again, and stop."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # a stdout without a file descriptor
        pass
    return EXIT_CLOSED_PIPE


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and the epilog as written; wide enough for the option names.

    `{presets}` in a help text is the default robot's preset names, read only when a help
    that shows them is printed (so `mazebot --help` and a plain run do not read the robot)."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=30)

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help
        if text and "{presets}" in text:
            text = text.replace("{presets}", ", ".join(_preset_names()) or "none")
        return text


def _parser() -> argparse.ArgumentParser:
    from mazebot import __version__
    from mazebot.shipped import DEFAULT_ROBOT

    parser = argparse.ArgumentParser(
        prog="mazebot",
        description="Run a maze-escape robot from behaviour trees written in YAML.",
        epilog=EPILOG,
        formatter_class=_HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"mazebot {__version__}")
    sub = parser.add_subparsers(required=True, metavar="COMMAND")

    def command(name: str, summary: str) -> argparse.ArgumentParser:
        return sub.add_parser(
            name,
            help=summary,
            description=summary[:1].upper() + summary[1:] + ".",
            epilog=EPILOG,
            formatter_class=_HelpFormatter,
        )

    run = command("run", "run a tree on a backend and print the outcome")
    run.add_argument("tree", help="tree file, or the name of a shipped tree (hill_climb)")
    _add_run_options(run)
    run.add_argument(
        "--trace", metavar="FILE", help="write one JSON line a tick to FILE (default: none)"
    )
    run.add_argument(
        "--plot",
        metavar="FILE",
        help="draw the run (maze, path, rays, turns) to FILE, .png, .svg, .pdf ... (default: none)",
    )
    run.add_argument("--gif", metavar="FILE", help="animate the run to FILE (default: none)")
    run.add_argument(
        "--json", action="store_true", help="print the outcome as one JSON object, not a table"
    )
    run.set_defaults(command=_run)

    trials = command("trials", "N seeded trials per maze, summed up like the paper's Table 1")
    trials.add_argument("tree", help="tree file, or the name of a shipped tree (hill_climb)")
    _add_run_options(trials, mazes=True)
    trials.add_argument(
        "-n",
        "--trials",
        dest="n",
        type=int,
        required=True,
        metavar="N",
        help="trials per maze (required)",
    )
    trials.add_argument(
        "-j",
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="worker processes; 0: one per CPU (default: %(default)s, in this process)",
    )
    trials.add_argument(
        "--max-rows",
        type=int,
        metavar="N",
        help="list at most N trials per maze (default: all of them)",
    )
    trials.add_argument(
        "--no-progress", action="store_true", help="no progress bar on stderr (shown on a terminal)"
    )
    trials.add_argument(
        "--json", action="store_true", help="print every trial and the summary as JSON"
    )
    trials.set_defaults(command=_trials)

    validate = command(
        "validate", "check tree, maze, robot and mock scenario files without running anything"
    )
    validate.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help="files to check, each told by its keys, or names of shipped files",
    )
    validate.add_argument(
        "--robot",
        metavar="FILE",
        help=f"robot whose sensors trees and scenarios may name (default: {_shown(DEFAULT_ROBOT)})",
    )
    validate.set_defaults(command=_validate)

    nodes = command("nodes", "list the registered node types and their ports")
    nodes.add_argument("--json", action="store_true", help="machine-readable output")
    nodes.add_argument(
        "--schema", action="store_true", help="the JSON Schema of tree files, for editors"
    )
    nodes.set_defaults(command=_nodes)

    export = command("export", "draw a tree: ascii, dot, svg, png, mermaid, btcpp-xml")
    export.add_argument("tree", help="tree file, or the name of a shipped tree (hill_climb)")
    export.add_argument(
        "--format",
        "-f",
        default="ascii",
        choices=EXPORT_FORMATS,
        metavar="FORMAT",
        help="%(choices)s; svg and png need Graphviz's dot (default: %(default)s)",
    )
    export.add_argument("--output", "-o", metavar="FILE", help="write to FILE (default: stdout)")
    export.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a parameter of the tree file; may be repeated (default: none)",
    )
    export.set_defaults(command=_export)

    examples = command(
        "examples", "copy the shipped trees, mazes, robots and scenarios into DIR to edit"
    )
    examples.add_argument(
        "dir", metavar="DIR", help="where to copy them; files already there are kept"
    )
    examples.set_defaults(command=_examples)
    return parser


EXPORT_FORMATS = ("ascii", "dot", "svg", "png", "mermaid", "btcpp-xml")


def _shown(path: Path) -> str:
    """A shipped file as --help names it: robots/ev3_paper.yaml, wherever it is installed."""
    return f"{path.parent.name}/{path.name}"


@functools.cache
def _preset_names() -> tuple[str, ...]:
    """The presets of the default robot, for --preset's help; none if it cannot be read."""
    from mazebot.profile import load_profile
    from mazebot.shipped import DEFAULT_ROBOT

    try:
        return tuple(load_profile(DEFAULT_ROBOT).presets)
    except MazebotError:
        return ()


def _add_run_options(parser: argparse.ArgumentParser, mazes: bool = False) -> None:
    from mazebot.shipped import DEFAULT_MAZE, DEFAULT_ROBOT, DEFAULT_SCENARIO

    parser.add_argument(
        "--backend",
        default="sim",
        help="where the tree runs: mock (scripted readings), sim (pymunk simulator) or ev3 "
        "(default: %(default)s)",
    )
    if mazes:
        parser.add_argument(
            "--maze",
            dest="mazes",
            action="extend",
            nargs="+",
            default=[],
            metavar="FILE",
            help="maze files or shipped mazes' names, N trials on each "
            f"(default: {_shown(DEFAULT_MAZE)} on the sim)",
        )
        parser.set_defaults(maze=None)
    else:
        parser.add_argument(
            "--maze",
            metavar="FILE",
            help=f"maze file for the sim, or a shipped maze's name (default: {_shown(DEFAULT_MAZE)})",
        )
    parser.add_argument(
        "--robot",
        metavar="FILE",
        default=str(DEFAULT_ROBOT),
        help=f"robot profile: geometry, ports, models (default: {_shown(DEFAULT_ROBOT)})",
    )
    parser.add_argument(
        "--scenario",
        metavar="FILE",
        help=f"script of sensor readings for the mock (default: {_shown(DEFAULT_SCENARIO)})",
    )
    if mazes:
        parser.add_argument(
            "--seed",
            type=int,
            default=0,
            help="seed of the first trial on each maze: trial i (from 1) runs with seed "
            "SEED+i-1, so `mazebot run --seed SEED+i-1` replays it (default: %(default)s)",
        )
    else:
        parser.add_argument(
            "--seed",
            type=int,
            default=0,
            help="random seed of the simulation (default: %(default)s)",
        )
    parser.add_argument(
        "--preset",
        metavar="NAME",
        help=f"named model settings from the robot profile; {_shown(DEFAULT_ROBOT)} has: "
        "{presets} (default: none, the profile's own models)",
    )
    parser.add_argument(
        "--address",
        metavar="HOST",
        help="host of the EV3 reached over RPyC, e.g. ev3dev.local "
        "(default: none, the EV3 devices of this machine)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a parameter of the tree file; may be repeated (default: none)",
    )
    parser.add_argument(
        "--tick-s",
        type=_positive,
        default=0.05,
        metavar="S",
        help="tick period in seconds of backend time (default: %(default)s)",
    )
    parser.add_argument(
        "--time-limit-s",
        type=_positive,
        default=300.0,
        metavar="S",
        help="end the run after this much backend time, in seconds (default: %(default)s)",
    )


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number greater than 0, got {text!r}")
    return value


def _settings(args: argparse.Namespace) -> RunSettings:
    from mazebot.compiler import parse_overrides
    from mazebot.session import RunSettings
    from mazebot.shipped import find

    return RunSettings(
        tree=str(find(args.tree, "trees")),
        backend=args.backend,
        maze=args.maze and str(find(args.maze, "mazes")),
        robot=str(find(args.robot, "robots")),
        scenario=args.scenario and str(find(args.scenario, "scenarios")),
        seed=args.seed,
        preset=args.preset,
        address=args.address,
        overrides=parse_overrides(args.set),
        tick_s=args.tick_s,
        time_limit_s=args.time_limit_s,
        trace=getattr(args, "trace", None),
    )


def _run(args: argparse.Namespace) -> int:
    import tempfile

    from mazebot.session import run

    with tempfile.TemporaryDirectory() as scratch:
        if (args.plot or args.gif) and not args.trace:
            args.trace = str(Path(scratch) / "run.jsonl")  # the pictures are drawn from a trace
        settings = _settings(args)
        outcome = run(settings)
        closed: BrokenPipeError | None = None
        try:
            if args.json:
                print(outcome.to_json(), flush=True)
            else:
                _print_outcome(outcome, run_title(settings))
        except BrokenPipeError as error:  # `| head`: still draw the pictures asked for
            closed = error
        if args.plot:
            from mazebot.plot import plot_run

            plot_run(args.trace, args.plot)
        if args.gif:
            from mazebot.animate import animate_run

            animate_run(args.trace, args.gif)
        if closed is not None:
            raise closed
    return outcome.exit_code


def run_title(settings: RunSettings) -> str:
    """The title of a run's table: the tree, the backend and what it runs in, e.g.
    'hill_climb.yaml on sim, maze paper.yaml'."""
    from mazebot.shipped import DEFAULT_MAZE, DEFAULT_SCENARIO

    title = f"{Path(settings.tree).name} on {settings.backend}"
    if settings.backend == "mock":
        return f"{title}, scenario {Path(settings.scenario or DEFAULT_SCENARIO).name}"
    if settings.backend == "ev3":
        return f"{title} at {settings.address}" if settings.address else title
    maze = settings.maze or (DEFAULT_MAZE if settings.backend == "sim" else None)
    return f"{title}, maze {Path(maze).name}" if maze else title


def _trials(args: argparse.Namespace) -> int:
    from mazebot.shipped import find
    from mazebot.trials import TrialsInterrupted, format_table, run_trials, summarise, to_json

    try:
        rows = run_trials(
            _settings(args),
            [str(find(maze, "mazes")) for maze in args.mazes] or [None],
            args.n,
            seed=args.seed,
            jobs=args.jobs,
            progress=not args.no_progress,
        )
        code = 1 if any(row.outcome == "error" for row in rows) else 0
    except TrialsInterrupted as stop:
        rows, code = stop.rows, 130
    summaries = summarise(rows)
    print(
        to_json(rows, summaries)
        if args.json
        else format_table(rows, summaries, args.max_rows).rstrip()
    )
    return code


def _print_outcome(outcome: Outcome, title: str = "mazebot run") -> None:
    from rich.console import Console
    from rich.table import Table

    class _Console(Console):
        def on_broken_pipe(self) -> None:  # rich would exit 1 itself; main() says 141
            raise BrokenPipeError

    table = Table(title=title, show_header=False, min_width=len(title) + 4)
    table.add_column(style="bold")
    table.add_column()
    data = outcome.as_dict()
    details = data.pop("details")
    for key, value in data.items():
        if value is not None:
            table.add_row(key, str(value))
    for key, value in details.items():
        if isinstance(value, dict):
            value = ", ".join(f"{k} {v}" for k, v in value.items())
        table.add_row(f"  {key}", str(value), style="dim")
    _Console().print(table)


def _validate(args: argparse.Namespace) -> int:
    from mazebot.profile import load_profile
    from mazebot.shipped import DEFAULT_ROBOT, find
    from mazebot.validate import validate_file

    robot = load_profile(find(args.robot, "robots") if args.robot else DEFAULT_ROBOT)
    failed = False
    for file in args.files:
        try:
            kind = validate_file(find(file), robot)
        except MazebotError as error:
            failed = True
            for problem in error.problems:
                print(f"mazebot: error: {problem}", file=sys.stderr)
        else:
            print(f"{file}: ok ({kind})")
    return EXIT_BAD_INPUT if failed else 0


def _nodes(args: argparse.Namespace) -> int:
    from mazebot.docs import nodes_json, nodes_table, tree_schema
    from mazebot.registry import default_registry

    registry = default_registry()
    if args.schema:
        print(json.dumps(tree_schema(registry), indent=2))
    elif args.json:
        print(json.dumps(nodes_json(registry), indent=2))
    else:
        print(nodes_table(registry))
    return 0


def _examples(args: argparse.Namespace) -> int:
    from mazebot.shipped import copy_examples

    target = Path(args.dir)
    try:
        copied, kept = copy_examples(target)
    except OSError as exc:
        raise MazebotError(f"{target}: cannot copy the examples: {exc.strerror}") from None
    print(f"copied {len(copied)} example files into {target}")
    if kept:
        print(
            f"kept {len(kept)} files already there: {', '.join(map(str, kept[:5]))}"
            + (" ..." if len(kept) > 5 else "")
        )
    return 0


def _export(args: argparse.Namespace) -> int:
    from mazebot.compiler import compile_tree, parse_overrides
    from mazebot.export import export
    from mazebot.shipped import find

    tree = compile_tree(find(args.tree, "trees"), parse_overrides(args.set))
    data = export(tree, args.format)
    if args.output:
        out = Path(args.output)
        try:
            out.write_bytes(data) if isinstance(data, bytes) else out.write_text(
                data, encoding="utf-8"
            )
        except OSError as exc:
            raise MazebotError(f"{out}: cannot write: {exc.strerror}") from None
    elif isinstance(data, bytes):
        sys.stdout.buffer.write(data)
    else:
        sys.stdout.write(data)
    return 0
