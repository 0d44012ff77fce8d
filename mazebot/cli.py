"""The `mazebot` command: run, trials, validate, nodes, export, examples, plot.

Exit status: 0 when the robot escaped (or the command did its job), 1 for any other outcome
of a run, 2 for bad input, 3 when a fault cut the run short or a file the run was to write
(--trace, --plot, --gif) could not be written (the outcome is printed all the same), 130
when interrupted, and 141 when stdout was closed before everything was written (`mazebot
nodes | head -n 1`): the command then stops quietly, as a Unix tool killed by SIGPIPE does
(128 + 13), so a shell reports the same status it reports for `yes | head -n 1`.

Ctrl-C and SIGTERM are handled from the first line of `main` to the last: at any moment the
command exits 130 quietly (during a run, after the motors were stopped and the outcome
printed).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

from mazebot.address import address_problem
from mazebot.errors import MazebotError, RunFault
from mazebot.outcome import Outcome

if TYPE_CHECKING:
    from mazebot.maze_sets import MazeSet
    from mazebot.plot_command import ParserFactory
    from mazebot.settings import RunSettings
    from mazebot.trial_stats import GroupSummary
    from mazebot.trials import TrialRow

EXIT_BAD_INPUT = 2
EXIT_FAULT = 3
EXIT_INTERRUPTED = 130
EXIT_CLOSED_PIPE = 141
"""stdout was closed early, e.g. by `| head`: 128 + SIGPIPE, what a shell shows for a Unix tool
that the closed pipe ended."""

TICK_S = (0.001, 1.0)
"""--tick-s, from and to: a shorter tick runs no faster on a backend, a longer one misses walls."""
CELL_CM = (1.0, 1000.0)
"""--cell-cm: the range of a maze file's cell_cm (docs/mazes.md)."""
TIME_LIMIT_S = (0.001, 4 * 3600.0)
"""--time-limit-s: four hours of backend time, more than an EV3's batteries last."""
SEEDS = (0, 2**63 - 1)
"""--seed: what a 64-bit signed integer holds, the sim's random.Random takes and JSON readers keep."""
MAX_TRIALS = 100_000
"""trials -n, and the trials of every tree on every maze together (trees x mazes x n)."""
MAX_JOBS = 256
TRIAL_TIMEOUT_S = (1.0, 24 * 3600.0)
"""trials --trial-timeout-s, wall-clock seconds: a trial takes a second to start."""

EPILOG = """\
exit status:
  0    the robot escaped, or the command did its job
  1    any other outcome of a run (collision, stuck, timeout ...); a trial that crashed
  2    bad input: a tree, maze, robot or scenario file, a flag (the message says where)
  3    a fault cut the run short (the link to the EV3 lost, a device gone mid-run), or a
       file the run was to write (--trace, --plot, --gif) could not be written; the
       outcome is still printed
  130  interrupted (Ctrl-C, SIGTERM), at any moment
  141  stdout closed before everything was written (mazebot nodes | head -n 1):
       the command stops quietly, as Unix tools do

A shipped tree, maze, robot or scenario can be named without a path: mazebot run hill_climb.
Every command has its own --help, e.g. mazebot run --help."""


def main(argv: Sequence[str] | None = None) -> int:
    """The command; `argv` None is this process's own command line (`mazebot ...`).

    Ctrl-C and SIGTERM raise KeyboardInterrupt from here on (a run turns them into its
    `interrupted` outcome itself), so that every `finally` runs and the command exits 130
    without a traceback. In the process's own command, a signal while that is under way,
    or after the command is over, ends the process at once with 130; called with `argv`,
    `main` puts the caller's handlers back when it returns."""
    signals = _Signals(own_process=argv is None)
    try:
        try:
            code = _command(argv)
            _flush()  # what is still buffered is written now, while 141 can still be said
            return code
        except KeyboardInterrupt:
            return EXIT_INTERRUPTED
        except BrokenPipeError:
            return _stdout_closed()
    except KeyboardInterrupt:  # a second one, while the first was handled
        return EXIT_INTERRUPTED
    finally:
        signals.finish()


def _command(argv: Sequence[str] | None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.command(args))
    except MazebotError as error:
        for problem in error.problems:
            print(f"mazebot: error: {problem}", file=sys.stderr)
        return EXIT_FAULT if isinstance(error, RunFault) else EXIT_BAD_INPUT


class _Signals:
    """SIGINT and SIGTERM for the whole command, installed before anything else."""

    def __init__(self, own_process: bool) -> None:
        self.own_process = own_process
        self.ending = False  # a KeyboardInterrupt is on its way, or the command is over
        self.previous: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.previous[sig] = signal.signal(sig, self._handle)

    def _handle(self, _signum: int, _frame: FrameType | None) -> None:
        if self.ending and self.own_process:
            _exit_now(EXIT_INTERRUPTED)
        self.ending = True
        raise KeyboardInterrupt

    def finish(self) -> None:
        if self.own_process:
            try:
                _flush()
            except OSError:  # stdout closed: the interpreter's last flush must not fail again
                _stdout_closed()
            self.ending = True  # from here on a signal exits at once: nothing is left to do
            return
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


def _flush() -> None:
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()


def _exit_now(code: int) -> NoReturn:
    """End the process without unwinding: what was printed is written, nothing else runs."""
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError, RuntimeError):  # closed, or a write under way
            pass
    os._exit(code)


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

    def _split_lines(self, text: str, width: int) -> list[str]:
        """Wrapped at spaces only: an option named in a help (--time-limit-s) stays whole."""
        import textwrap

        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


def _parser() -> argparse.ArgumentParser:
    from mazebot import __version__
    from mazebot.maze_command import add_maze_command
    from mazebot.plot_command import add_plot_command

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

    _add_run_command(command)
    _add_trials_command(command)
    _add_validate_command(command)
    _add_nodes_command(command)
    _add_export_command(command)
    _add_examples_command(command)
    add_plot_command(command)
    add_maze_command(command)
    _add_plugin_commands(command)
    return parser


def _add_plugin_commands(command: ParserFactory) -> None:
    """The commands installed packages add through the entry point group `mazebot.commands`
    (a function called with `command` that adds one), `mazebot ev3` among them: so the
    engine never imports a backend. One that cannot be loaded is left out, with a warning."""
    from importlib.metadata import entry_points

    for entry_point in sorted(entry_points(group="mazebot.commands"), key=lambda e: e.name):
        try:
            entry_point.load()(command)
        except Exception as exc:  # a broken plugin must not take every command down
            _warn(f"command {entry_point.name} ({entry_point.value}) cannot be loaded: {exc}")


def _add_run_command(command: ParserFactory) -> None:
    run = command("run", "run a tree on a backend and print the outcome")
    run.add_argument("tree", help="tree file, or the name of a shipped tree (hill_climb)")
    _add_run_options(run)
    run.add_argument(
        "--trace", metavar="FILE", help="write one JSON line a tick to FILE (default: none)"
    )
    run.add_argument(
        "--plot",
        metavar="FILE",
        help="draw the run (maze, path, rays, turns, the robot's map) to FILE, "
        ".png, .svg, .pdf ... (default: none)",
    )
    run.add_argument("--gif", metavar="FILE", help="animate the run to FILE (default: none)")
    run.add_argument(
        "--json", action="store_true", help="print the outcome as one JSON object, not a table"
    )
    run.set_defaults(command=_run)


def _add_trials_command(command: ParserFactory) -> None:
    trials = command(
        "trials",
        "N seeded trials of each tree on each maze, summed up like the paper's Table 1 or per "
        "tree and maze set",
    )
    trials.add_argument(
        "trees",
        nargs="+",
        metavar="TREE",
        help="tree files, or names of shipped trees (hill_climb); each runs on every maze",
    )
    _add_run_options(trials, mazes=True)
    trials.add_argument(
        "--keep-mazes",
        metavar="DIR",
        help="write the mazes of --maze generate:SPEC to DIR and keep them (default: a "
        "temporary folder, removed at the end; the reproduce commands name the spec)",
    )
    trials.add_argument(
        "-n",
        "--trials",
        dest="n",
        type=_whole(1, MAX_TRIALS),
        required=True,
        metavar="N",
        help=f"trials of each tree per maze, 1 to {MAX_TRIALS}, and at most {MAX_TRIALS} "
        "in all (required)",
    )
    trials.add_argument(
        "-j",
        "--jobs",
        type=_whole(0, MAX_JOBS),
        default=1,
        metavar="N",
        help=f"worker processes, up to {MAX_JOBS}; 0: one per CPU (default: %(default)s)",
    )
    trials.add_argument(
        "--trial-timeout-s",
        type=_seconds(*TRIAL_TIMEOUT_S),
        metavar="S",
        help="wall-clock seconds a trial may take; one that takes longer is killed and listed "
        "as hung, with the command that reproduces it (default: twice --time-limit-s plus 60)",
    )
    _add_trials_output_options(trials)
    trials.set_defaults(command=_trials)


def _add_trials_output_options(trials: argparse.ArgumentParser) -> None:
    """--max-rows, --no-progress, --csv, --plot, and --json or --jsonl."""
    trials.add_argument(
        "--csv",
        metavar="FILE",
        help="write one CSV line a trial to FILE, columns as in docs/formats.md (default: none)",
    )
    trials.add_argument(
        "--plot",
        metavar="FILE",
        help="chart the success rates with their intervals and the path ratios per tree and "
        "maze set to FILE, .png, .svg, .pdf ... (default: none)",
    )
    trials.add_argument(
        "--max-rows",
        type=_whole(0, MAX_TRIALS),
        metavar="N",
        help="list at most N trials per maze (default: all of them)",
    )
    trials.add_argument(
        "--no-progress", action="store_true", help="no progress bar on stderr (shown on a terminal)"
    )
    output = trials.add_mutually_exclusive_group()
    output.add_argument(
        "--json",
        action="store_true",
        help='print one JSON object: {"trials": [a row a trial], "summary": [one a tree and '
        'maze], "groups": [one a tree and maze set]} (docs/formats.md)',
    )
    output.add_argument(
        "--jsonl",
        action="store_true",
        help="print one flat JSON object a line, one a trial, for pandas.read_json(lines=True); "
        "no summary (docs/formats.md)",
    )


def _add_validate_command(command: ParserFactory) -> None:
    from mazebot.shipped import DEFAULT_ROBOT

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
        help="robot whose sensors trees and scenarios may name, and that must fit the mazes' "
        f"roads (default: {_shown(DEFAULT_ROBOT)}, sensors only)",
    )
    validate.add_argument(
        "--sketch",
        action="store_true",
        help="draw each robot file from above: its body, wheels, sensors and their ports "
        "(default: check only)",
    )
    _add_cell_option(validate)
    validate.set_defaults(command=_validate)


def _add_nodes_command(command: ParserFactory) -> None:
    nodes = command("nodes", "list the registered node types and their ports")
    nodes.add_argument("--json", action="store_true", help="machine-readable output")
    nodes.add_argument(
        "--schema", action="store_true", help="the JSON Schema of tree files, for editors"
    )
    nodes.set_defaults(command=_nodes)


def _add_export_command(command: ParserFactory) -> None:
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


def _add_examples_command(command: ParserFactory) -> None:
    examples = command(
        "examples", "copy the shipped trees, mazes, robots and scenarios into DIR to edit"
    )
    examples.add_argument(
        "dir", metavar="DIR", help="where to copy them; files already there are kept"
    )
    examples.set_defaults(command=_examples)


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
    """The options run and trials share; `mazes`: trials' (--maze takes many)."""
    _add_file_options(parser, mazes)
    _add_seed_option(parser, mazes)
    _add_backend_options(parser)
    _add_number_options(parser)


def _add_file_options(parser: argparse.ArgumentParser, mazes: bool) -> None:
    """--backend, and the files it runs with: --maze, --robot, --scenario."""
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
            metavar="MAZE",
            help="maze sets, N trials on each maze: a maze file or a shipped maze's name, a "
            "folder (its .yaml, .yml and .txt files), a glob ('mazes/micromouse/classic/*.txt'), "
            "or generate:COLSxROWS[,KEY=VALUE...] with keys algorithm, braid (%%), goal "
            "(exit, centre), n (mazes), seed (of the first), cell_cm (default 30), e.g. "
            f"generate:16x16,braid=10,goal=centre,n=100 (default: {_shown(DEFAULT_MAZE)} on "
            "the sim)",
        )
        parser.set_defaults(maze=None)
    else:
        parser.add_argument(
            "--maze",
            metavar="FILE",
            help="maze file for the sim, a shipped maze's name, or one generated maze, "
            "generate:COLSxROWS,...,seed=S as mazebot trials --maze takes it "
            f"(default: {_shown(DEFAULT_MAZE)})",
        )
    _add_cell_option(parser)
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


def _add_cell_option(parser: argparse.ArgumentParser) -> None:
    """--cell-cm: the cell size of the mazes, for run, trials and validate."""
    parser.add_argument(
        "--cell-cm",
        type=_centimetres(*CELL_CM),
        metavar="CM",
        help=f"cell size of the mazes in cm, {CELL_CM[0]:g} to {CELL_CM[1]:g}, post centre to "
        "post centre; overrides a YAML maze's cell_cm (default: the maze file's; for a text "
        "maze the contest's, 18 cm, or 9 cm for a half-size maze of 32 x 32 cells)",
    )


def _add_seed_option(parser: argparse.ArgumentParser, mazes: bool) -> None:
    """--seed: of the run, or of each maze's first trial."""
    seeds = f"a whole number from {SEEDS[0]} to 2**63-1"
    if mazes:
        parser.add_argument(
            "--seed",
            type=_whole(*SEEDS),
            default=0,
            help="seed of the first trial on each maze: trial i (from 1) runs with seed "
            f"SEED+i-1, so `mazebot run --seed SEED+i-1` replays it; {seeds} "
            "(default: %(default)s)",
        )
    else:
        parser.add_argument(
            "--seed",
            type=_whole(*SEEDS),
            default=0,
            help=f"random seed of the simulation, {seeds} (default: %(default)s)",
        )


def _add_backend_options(parser: argparse.ArgumentParser) -> None:
    """What the backend is told: --preset of the robot's models, the EV3's --address."""
    from mazebot.shipped import DEFAULT_ROBOT

    parser.add_argument(
        "--preset",
        metavar="NAME",
        help=f"named model settings from the robot profile; {_shown(DEFAULT_ROBOT)} has: "
        "{presets} (default: none, the profile's own models)",
    )
    parser.add_argument(
        "--address",
        type=_address,
        metavar="HOST",
        help="host of the EV3 to drive, HOST or HOST:PORT, e.g. ev3dev.local "
        "(default: none, the EV3 devices of this machine)",
    )
    parser.add_argument(
        "--link",
        choices=("agent", "rpyc"),
        default="agent",
        help="how to reach the EV3 at --address: the brick agent (backends/ev3/agent.py, "
        "port 18813) or an RPyC classic server (port 18812) (default: agent)",
    )


def _add_number_options(parser: argparse.ArgumentParser) -> None:
    """The numbers changed for the run: --set (the tree's), --model (the robot's), --tick-s
    and --time-limit-s."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a parameter of the tree file; may be repeated (default: none)",
    )
    parser.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change one number of the robot's models after --preset, e.g. "
        "ultrasonic.misread_probability=0; KEY is motor_model.FIELD or ultrasonic_model.FIELD "
        "(motor. and ultrasonic. for short) as in the robot file; may be repeated "
        "(default: none)",
    )
    parser.add_argument(
        "--tick-s",
        type=_seconds(*TICK_S),
        default=0.05,
        metavar="S",
        help=f"tick period in seconds of backend time, {TICK_S[0]:g} to {TICK_S[1]:g} "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--time-limit-s",
        type=_seconds(*TIME_LIMIT_S),
        default=300.0,
        metavar="S",
        help="end the run after this much backend time, in seconds, up to "
        f"{TIME_LIMIT_S[1]:g} (default: %(default)s)",
    )


def _seconds(low: float, high: float) -> Callable[[str], float]:
    """A flag's seconds: a finite number from `low` to `high`."""
    return _number("seconds", low, high)


def _centimetres(low: float, high: float) -> Callable[[str], float]:
    """A flag's length: a finite number of cm from `low` to `high`."""
    return _number("cm", low, high)


def _number(unit: str, low: float, high: float) -> Callable[[str], float]:
    """A flag's finite number of `unit` from `low` to `high`."""

    def number(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (math.isfinite(value) and low <= value <= high):
            raise argparse.ArgumentTypeError(
                f"expected a number of {unit} from {low:g} to {high:g}, got {text!r}"
            )
        return value

    return number


def _whole(low: int, high: int) -> Callable[[str], int]:
    """A flag's count or seed: a whole number from `low` to `high`."""

    def whole(text: str) -> int:
        shown = text if len(text) <= 30 else text[:27] + "..."
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {shown!r}") from None
        if not low <= value <= high:
            top = "2**63-1" if high == SEEDS[1] else str(high)
            raise argparse.ArgumentTypeError(f"expected {low} to {top}, got {shown}")
        return value

    return whole


def _address(text: str) -> str:
    """--address, checked as the EV3 backend will read it."""
    problem = address_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"{problem}; got {text!r}")
    return text


def _overrides(assignments: Sequence[str]) -> dict[str, Any]:
    """--set NAME=VALUE ...: each VALUE a YAML scalar, not null and not left empty (the
    compiler checks its type against the ports it feeds)."""
    from mazebot.compiler import parse_overrides

    for text in assignments:
        name, sep, raw = text.partition("=")
        if not sep or not name.strip():
            continue  # parse_overrides says what is expected
        empty = not raw.strip()
        if empty or parse_overrides([text])[name.strip()] is None:
            raise MazebotError(
                f"--set {text}: a parameter takes a number, string or boolean, got nothing "
                f"({'an empty value' if empty else 'null'}), e.g. --set {name.strip()}=12"
            )
    return parse_overrides(assignments)


def _settings(args: argparse.Namespace) -> RunSettings:
    from mazebot.profile import parse_model_overrides
    from mazebot.settings import RunSettings
    from mazebot.shipped import find

    return RunSettings(
        tree=str(find(args.tree, "trees")),
        backend=args.backend,
        maze=args.maze and str(find(args.maze, "mazes")),
        cell_cm=args.cell_cm,
        robot=str(find(args.robot, "robots")),
        scenario=args.scenario and str(find(args.scenario, "scenarios")),
        seed=args.seed,
        preset=args.preset,
        address=args.address,
        link=args.link,
        overrides=_overrides(args.set),
        model=parse_model_overrides(args.model),
        tick_s=args.tick_s,
        time_limit_s=args.time_limit_s,
        trace=getattr(args, "trace", None),
    )


def _warn(message: str) -> None:
    """A warning on stderr: something odd that does not stop the command."""
    print(f"mazebot: warning: {message}", file=sys.stderr, flush=True)


def _run(args: argparse.Namespace) -> int:
    import tempfile

    from mazebot.session import TraceFailed, run

    with tempfile.TemporaryDirectory() as scratch:
        if (args.plot or args.gif) and not args.trace:
            args.trace = str(Path(scratch) / "run.jsonl")  # the pictures are drawn from a trace
        if args.maze:
            args.maze = _generated_maze(args.maze, Path(scratch))
        settings = _settings(args)
        problems: list[str] = []  # files the run was to write and could not: exit 3
        try:
            outcome = run(settings, warn=_warn)
        except TraceFailed as failed:
            outcome = failed.outcome
            problems += [str(problem) for problem in failed.problems]
        closed: BrokenPipeError | None = None
        try:
            if args.json:
                print(outcome.to_json(), flush=True)
            else:
                _print_outcome(outcome, run_title(settings))
        except BrokenPipeError as error:  # `| head`: still draw the pictures asked for
            closed = error
        trace_failed = bool(problems)
        for picture, draw in ((args.plot, _draw_plot), (args.gif, _draw_gif)):
            if not picture:
                continue
            if trace_failed:
                problems.append(f"{picture}: not drawn: the trace {args.trace} is incomplete")
                continue
            try:
                draw(args.trace, picture)
            except MazebotError as error:
                problems += [str(problem) for problem in error.problems]
        for problem in problems:
            print(f"mazebot: error: {problem}", file=sys.stderr, flush=True)
        if closed is not None:
            raise closed
    return EXIT_FAULT if problems else outcome.exit_code


def _draw_plot(trace: str, picture: str) -> None:
    from mazebot.plot import plot_run

    plot_run(trace, picture)


def _draw_gif(trace: str, picture: str) -> None:
    from mazebot.animate import animate_run

    animate_run(trace, picture)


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


def _generated_maze(maze: str, folder: Path) -> str:
    """run --maze: a `generate:` spec of one maze written to `folder`; else `maze` itself."""
    from mazebot.maze_sets import is_spec, single_spec, write_maze

    return str(write_maze(single_spec(maze), folder)) if is_spec(maze) else maze


def _trials(args: argparse.Namespace) -> int:
    import tempfile

    from mazebot.maze_sets import maze_sets

    trees = list(dict.fromkeys(args.trees))
    _check_trial_count(args, trees)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(args.keep_mazes or scratch)
        sets = maze_sets(args.mazes, folder)
        _check_trial_count(args, trees, sum(len(s.mazes) for s in sets))
        if args.plot:
            from mazebot.plot import check_picture_type

            check_picture_type(args.plot)  # before the batch, not after
        return _run_batch(args, trees, sets)


def _check_trial_count(args: argparse.Namespace, trees: list[str], mazes: int = 0) -> None:
    """At most MAX_TRIALS in all, and every seed in range; `mazes` 0: count the specs' n
    (the mazes at least), before they are generated."""
    from mazebot.maze_sets import is_spec, parse_spec

    if not mazes:
        arguments = dict.fromkeys(args.mazes)
        mazes = sum(parse_spec(a).n if is_spec(a) else 1 for a in arguments) or 1
    total = len(trees) * mazes * args.n
    if total > MAX_TRIALS:
        with_trees = f" with {len(trees)} trees" if len(trees) > 1 else ""
        raise MazebotError(
            f"-n {args.n} on {mazes} mazes{with_trees} is {total} trials; "
            f"at most {MAX_TRIALS} in all"
        )
    if args.seed + args.n - 1 > SEEDS[1]:
        raise MazebotError(
            f"--seed {args.seed} with -n {args.n}: the last trial's seed would be above 2**63-1"
        )


def _run_batch(args: argparse.Namespace, trees: list[str], sets: Sequence[MazeSet]) -> int:
    """Run the trials of every tree on every maze set, then print and write the outputs."""
    from mazebot.shipped import find
    from mazebot.trial_workers import TrialsInterrupted
    from mazebot.trials import run_trials

    paths = [str(find(tree, "trees")) for tree in trees]
    args.tree = paths[0]
    try:
        rows = run_trials(
            _settings(args),
            sets,
            args.n,
            seed=args.seed,
            jobs=args.jobs,
            progress=not args.no_progress,
            trial_timeout_s=args.trial_timeout_s,
            warn=_warn,
            trees=paths,
        )
        code = 1 if any(row.faulted for row in rows) else 0
    except TrialsInterrupted as stop:
        rows, code = stop.rows, 130
    return _trials_output(args, rows) or code


def _trials_output(args: argparse.Namespace, rows: Sequence[TrialRow]) -> int:
    """Print the rows as asked and write --csv and --plot; EXIT_FAULT when a file could not
    be written (after all the rest)."""
    from mazebot.trial_report import format_report, to_json, to_jsonl
    from mazebot.trial_stats import group_summaries, summarise

    summaries, groups = summarise(rows), group_summaries(rows)
    if args.jsonl:
        sys.stdout.write(to_jsonl(rows))
    elif args.json:
        print(to_json(rows, summaries, groups))
    else:
        print(format_report(rows, summaries, groups, args.max_rows).rstrip())
    problems: list[str] = []
    for wanted, write in ((args.csv, _write_csv), (args.plot, _write_trials_plot)):
        if not wanted or not rows:
            continue
        try:
            write(wanted, rows, groups)
        except MazebotError as error:
            problems += [str(problem) for problem in error.problems]
    for problem in problems:
        print(f"mazebot: error: {problem}", file=sys.stderr, flush=True)
    return EXIT_FAULT if problems else 0


def _write_csv(path: str, rows: Sequence[TrialRow], _groups: Sequence[GroupSummary]) -> None:
    from mazebot.trial_report import write_csv

    write_csv(path, rows)


def _write_trials_plot(path: str, rows: Sequence[TrialRow], groups: Sequence[GroupSummary]) -> None:
    from mazebot.trial_plot import plot_trials

    plot_trials(rows, groups, path)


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
        table.add_row(f"  {key}", _shown_detail(value), style="dim")
    _Console().print(table)


def _shown_detail(value: Any) -> str:
    """A detail of the outcome for the table: a mapping on one line, faults one a line."""
    if isinstance(value, dict):
        return ", ".join(f"{k} {v}" for k, v in value.items())
    if isinstance(value, list) and all(isinstance(v, dict) and "what" in v for v in value):
        lines = [
            f"{f['t']:g} s, route turn {f['route_turn']}: {f['kind']}, {f['what']}" for f in value
        ]
        return "\n".join(lines) or "none"
    return str(value)


def _validate(args: argparse.Namespace) -> int:
    from mazebot.profile import load_profile
    from mazebot.shipped import DEFAULT_ROBOT, find
    from mazebot.validate import validate_file

    robot = load_profile(find(args.robot, "robots") if args.robot else DEFAULT_ROBOT)
    failed = False
    for file in args.files:
        try:
            kind = validate_file(find(file), robot, args.cell_cm, _warn, fit=bool(args.robot))
        except MazebotError as error:
            failed = True
            for problem in error.problems:
                print(f"mazebot: error: {problem}", file=sys.stderr)
        else:
            print(f"{file}: ok ({kind})")
            if args.sketch and kind == "robot":
                from mazebot.robot_sketch import sketch

                print(sketch(load_profile(find(file))))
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
    from mazebot.compiler import compile_tree
    from mazebot.export import export
    from mazebot.shipped import find

    tree = compile_tree(find(args.tree, "trees"), _overrides(args.set))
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
