"""The `mazebot` command: run, validate, nodes, export."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from mazebot.errors import MazebotError, RunFault
from mazebot.outcome import Outcome

EXIT_BAD_INPUT = 2
EXIT_FAULT = 3


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.command(args))
    except MazebotError as error:
        for problem in error.problems:
            print(f"mazebot: error: {problem}", file=sys.stderr)
        return EXIT_FAULT if isinstance(error, RunFault) else EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130


def _parser() -> argparse.ArgumentParser:
    from mazebot import __version__

    parser = argparse.ArgumentParser(
        prog="mazebot",
        description="Run a maze-escape robot from behaviour trees written in YAML.",
    )
    parser.add_argument("--version", action="version", version=f"mazebot {__version__}")
    sub = parser.add_subparsers(required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run a tree on a backend and print the outcome")
    run.add_argument("tree", help="tree file, or the name of a shipped tree (hill_climb)")
    _add_run_options(run)
    run.add_argument("--trace", metavar="FILE", help="write one JSON line a tick to FILE")
    run.add_argument(
        "--plot", metavar="FILE", help="draw the run (maze, path, rays, turns) to FILE"
    )
    run.add_argument("--gif", metavar="FILE", help="animate the run to FILE")
    run.add_argument("--json", action="store_true", help="print the outcome as one JSON object")
    run.set_defaults(command=_run)

    trials = sub.add_parser(
        "trials", help="N seeded trials per maze, summed up like the paper's Table 1"
    )
    trials.add_argument("tree")
    _add_run_options(trials, mazes=True)
    trials.add_argument(
        "-n", "--trials", dest="n", type=int, required=True, metavar="N", help="trials per maze"
    )
    trials.add_argument(
        "-j", "--jobs", type=int, default=1, metavar="N", help="worker processes (0: one per CPU)"
    )
    trials.add_argument("--max-rows", type=int, metavar="N", help="list at most N trials per maze")
    trials.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    trials.add_argument(
        "--json", action="store_true", help="print every trial and the summary as JSON"
    )
    trials.set_defaults(command=_trials)

    validate = sub.add_parser("validate", help="check tree, maze and robot files without running")
    validate.add_argument("files", nargs="+", metavar="FILE")
    validate.add_argument(
        "--robot",
        metavar="FILE",
        help="robot whose sensors trees may name (default: robots/ev3_paper.yaml)",
    )
    validate.set_defaults(command=_validate)

    nodes = sub.add_parser("nodes", help="list the registered node types and their ports")
    nodes.add_argument("--json", action="store_true", help="machine-readable output")
    nodes.add_argument(
        "--schema", action="store_true", help="the JSON Schema of tree files, for editors"
    )
    nodes.set_defaults(command=_nodes)

    export = sub.add_parser("export", help="draw a tree: ascii, dot, svg, png, mermaid, btcpp-xml")
    export.add_argument("tree")
    export.add_argument("--format", "-f", default="ascii", choices=EXPORT_FORMATS)
    export.add_argument("--output", "-o", metavar="FILE", help="write to FILE instead of stdout")
    export.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    export.set_defaults(command=_export)

    examples = sub.add_parser(
        "examples", help="copy the shipped trees, mazes, robots and scenarios into DIR to edit"
    )
    examples.add_argument("dir", metavar="DIR")
    examples.set_defaults(command=_examples)
    return parser


EXPORT_FORMATS = ("ascii", "dot", "svg", "png", "mermaid", "btcpp-xml")


def _add_run_options(parser: argparse.ArgumentParser, mazes: bool = False) -> None:
    from mazebot.shipped import DEFAULT_ROBOT

    parser.add_argument("--backend", default="sim", help="mock, sim or ev3 (default: sim)")
    if mazes:
        parser.add_argument(
            "--maze",
            dest="mazes",
            action="extend",
            nargs="+",
            default=[],
            metavar="FILE",
            help="maze files, N trials on each (default: mazes/paper.yaml)",
        )
        parser.set_defaults(maze=None)
    else:
        parser.add_argument(
            "--maze", metavar="FILE", help="maze file for the sim (default: mazes/paper.yaml)"
        )
    parser.add_argument("--robot", metavar="FILE", default=str(DEFAULT_ROBOT), help="robot profile")
    parser.add_argument("--scenario", metavar="FILE", help="script of sensor readings for the mock")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the simulation")
    parser.add_argument("--preset", help="named model settings from the robot profile, e.g. paper")
    parser.add_argument("--address", help="host of the EV3 reached over RPyC")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a parameter of the tree file",
    )
    parser.add_argument("--tick-s", type=_positive, default=0.05, help="tick period in seconds")
    parser.add_argument(
        "--time-limit-s",
        type=_positive,
        default=300.0,
        help="end the run after this much backend time",
    )


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number greater than 0, got {text!r}")
    return value


def _settings(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    from mazebot.compiler import parse_overrides
    from mazebot.shipped import find
    from mazebot.session import RunSettings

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
        outcome = run(_settings(args))
        if args.json:
            print(outcome.to_json())
        else:
            _print_outcome(outcome)
        if args.plot:
            from mazebot.plot import plot_run

            plot_run(args.trace, args.plot)
        if args.gif:
            from mazebot.animate import animate_run

            animate_run(args.trace, args.gif)
    return outcome.exit_code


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


def _print_outcome(outcome: Outcome) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="mazebot run", show_header=False)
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
    Console().print(table)


def _validate(args: argparse.Namespace) -> int:
    from mazebot.shipped import DEFAULT_ROBOT, find
    from mazebot.profile import load_profile
    from mazebot.validate import validate_file

    sensors = load_profile(find(args.robot, "robots") if args.robot else DEFAULT_ROBOT).sensor_names
    failed = False
    for file in args.files:
        try:
            kind = validate_file(find(file), sensors)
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
    from mazebot.shipped import find
    from mazebot.export import export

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
