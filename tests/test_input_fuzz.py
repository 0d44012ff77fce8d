"""Whatever an input file holds, every loader ends in a sound result or a located error.

Every loader is fuzzed: tree files (with their includes and --set), YAML mazes, micromouse
text mazes, robot profiles and mock scenarios. The inputs are the shipped files (and a few
written here to reach every number field) with

- their numbers replaced by NaN, plus and minus infinity, integers of hundreds of digits,
  negative values, zero, tiny and huge floats, and ordinary numbers;
- scalars replaced by other YAML values (lists, mappings, null, strings, booleans);
- structural mutations: characters and lines deleted, inserted, replaced, swapped,
  re-indented;
- includes and file names that are no regular file: /dev/zero, a FIFO with no writer, a
  directory, a file over the size limit.

Each example must end in one of two ways: the file loads and every number it yields is
finite and within its range (and the robot's ports make sense), or a MazebotError whose
every problem says file:line:column inside the file it names. Nothing else may come out,
no example may take longer than `HANG_S`, and no file that is not a regular file may be
opened. `TALLY` counts the inputs and their outcomes per loader; run with `-s` to see it
(and `--hypothesis-show-statistics` for hypothesis's own counts of the same events).
"""

from __future__ import annotations

import builtins
import dataclasses
import io
import math
import os
import shutil
import signal
import stat
import threading
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any
from unittest import mock

import py_trees
import pytest
import yaml
from fuzz_text import mutants
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from mazebot.backends.mock import Scenario, load_scenario
from mazebot.backends.mock import script as scenario_script

from mazebot import maze as maze_module
from mazebot import profile as profile_module
from mazebot.compiler import CompiledTree, compile_tree, parse_overrides
from mazebot.controls import Parallel
from mazebot.errors import MazebotError
from mazebot.maze import Maze, load_maze
from mazebot.profile import RobotProfile, load_profile
from mazebot.schema import Range
from mazebot.source import MAX_FILE_BYTES
from mazebot.validate import validate_file

ROOT = Path(__file__).resolve().parent.parent
SENSORS = ("front", "left", "right")
HANG_S = 20.0
"""No example may take longer (a generous bound: a busy CI machine, a slow example)."""

FUZZ = settings(
    # 300 examples a test in CI (replayed: the CI profile is derandomised); set
    # MAZEBOT_FUZZ_EXAMPLES for a longer campaign, e.g. 5000, with -s to see the tally
    max_examples=int(os.environ.get("MAZEBOT_FUZZ_EXAMPLES", "300")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

TALLY: Counter[tuple[str, str]] = Counter()
"""(loader, outcome) -> count; outcome is 'accepted', 'rejected', or a failure's name."""


@pytest.fixture(scope="module", autouse=True)
def report_tally() -> Iterator[None]:
    """Print the inputs and outcomes of this module's fuzz, per loader (seen with -s)."""
    TALLY.clear()
    yield
    loaders = sorted({loader for loader, _ in TALLY})
    outcomes = ["accepted", "rejected", "traceback", "unlocated", "hang", "nonsense", "irregular"]
    print("\ninput fuzz: inputs and outcomes per loader")
    print(f"  {'loader':<14}{'inputs':>8}" + "".join(f"{o:>16}" for o in outcomes))
    for loader in [*loaders, "total"]:
        counts = [
            sum(n for (ld, o), n in TALLY.items() if o == outcome and loader in (ld, "total"))
            for outcome in outcomes
        ]
        print(f"  {loader:<14}{sum(counts):>8}" + "".join(f"{n:>16}" for n in counts))


# -- the harness: one input through one loader --


class Hang(BaseException):
    """An example ran longer than HANG_S (a BaseException: no loader may swallow it)."""


@contextmanager
def bounded(seconds: float) -> Iterator[None]:
    """Raise Hang in the main thread after `seconds` (where the system has alarms)."""
    if (
        not hasattr(signal, "setitimer")
        or threading.current_thread() is not threading.main_thread()
    ):
        yield
        return

    def fire(_signum: int, _frame: Any) -> None:
        raise Hang(f"the example took more than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class IrregularRead(BaseException):
    """A loader opened something that is not a regular file."""


@contextmanager
def only_regular_files() -> Iterator[None]:
    """Every open of a path must be of a regular file; anything else raises IrregularRead
    before it is opened (so a FIFO cannot block the test)."""
    real_os_open, real_open = os.open, builtins.open

    def check(path: Any) -> None:
        if isinstance(path, int):
            return
        try:
            mode = os.stat(path).st_mode
        except (OSError, ValueError):
            return  # the real open fails as well
        if not stat.S_ISREG(mode):
            raise IrregularRead(f"opened {path}, which is not a regular file")

    def guarded_os_open(path: Any, *args: Any, **kwargs: Any) -> int:
        check(path)
        return real_os_open(path, *args, **kwargs)

    def guarded_open(path: Any, *args: Any, **kwargs: Any) -> Any:
        check(path)
        return real_open(path, *args, **kwargs)

    with (
        mock.patch.object(os, "open", guarded_os_open),
        mock.patch.object(builtins, "open", guarded_open),
        mock.patch.object(io, "open", guarded_open),
    ):
        yield


def lines_of(text: str) -> int:
    """How many lines YAML (and the maze reader) can see in `text`."""
    return sum(text.count(c) for c in "\n\r\x85\u2028\u2029") + 1


WHOLE_FILE = ("not a tree, maze, robot or scenario file",)
"""What `mazebot validate` says of a file as a whole, naming it without a line."""


def check_error(error: MazebotError, files: dict[str, str]) -> None:
    """Every problem says what, at file:line:column inside a file it names."""
    assert error.problems, "a MazebotError must carry at least one problem"
    for problem in error.problems:
        assert problem.message.strip(), error.problems
        if problem.message.startswith("--set"):
            continue  # a flag's mistake: it names the flag, not a place in a file
        if problem.mark is None and any(
            problem.message == f"{file}: {verdict}{rest}"
            for file in files
            for verdict in WHOLE_FILE
            for rest in [problem.message.partition(verdict)[2]]
        ):
            continue
        assert problem.mark is not None, f"no file:line:column: {problem}"
        assert problem.mark.line >= 1 and problem.mark.column >= 1, problem
        if problem.mark.file in files:
            assert problem.mark.line <= lines_of(files[problem.mark.file]), problem


def run(loader: str, load: Callable[[], Any], files: dict[str, str]) -> Any:
    """Load once, count the outcome, and fail on anything but a sound result or a located
    MazebotError. `files` maps the names of the input files to their text. Returns the
    result, or None when the input was rejected."""
    try:
        with bounded(HANG_S), only_regular_files():
            result = load()
    except MazebotError as error:
        outcome = "rejected"
        try:
            check_error(error, files)
        except AssertionError:
            outcome = "unlocated"  # an error that does not say where it is
            raise
        finally:
            TALLY[loader, outcome] += 1
            event(f"{loader}: {outcome}")
        return None
    except Hang:
        TALLY[loader, "hang"] += 1
        raise
    except IrregularRead:
        TALLY[loader, "irregular"] += 1
        raise
    except Exception:
        TALLY[loader, "traceback"] += 1
        raise
    TALLY[loader, "accepted"] += 1
    event(f"{loader}: accepted")
    return result


def sound(loader: str, check: Callable[[], None]) -> None:
    """Run the checks of an accepted result; a failure counts as accepted nonsense."""
    try:
        check()
    except AssertionError:
        TALLY[loader, "accepted"] -= 1
        TALLY[loader, "nonsense"] += 1
        raise


def finite_numbers(value: Any, seen: set[int] | None = None) -> Iterator[float]:
    """Every number inside a result: dataclasses, mappings, sequences."""
    seen = set() if seen is None else seen
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield value
        return
    if id(value) in seen:
        return
    seen.add(id(value))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            yield from finite_numbers(getattr(value, f.name), seen)
    elif isinstance(value, dict):
        for item in value.values():
            yield from finite_numbers(item, seen)
    elif isinstance(value, (list, tuple, set, frozenset)):
        for item in value:
            yield from finite_numbers(item, seen)


def assert_finite(result: Any, bounded: bool = True) -> None:
    """Every number finite; and, where the loader gives every number a range (not trees,
    whose ports have only lower bounds), none of them huge."""
    for number in finite_numbers(result):
        assert isinstance(number, int) or math.isfinite(number), number
        assert not bounded or abs(number) < 1e12, number


def within(value: float, where: Range, what: str) -> None:
    assert not where.problem(what, value), where.problem(what, value)


# -- what the loaders' numbers are made of --

HUGE = "1" + "0" * 400
NUMBER_TOKENS = [
    ".nan",
    ".NaN",
    ".inf",
    "-.inf",
    "+.inf",
    ".Inf",
    HUGE,
    "-" + HUGE,
    "1" + "0" * 72,
    "1000000000",
    "-1000000000",
    "1.0e+400",
    "-1.0e+400",
    "1.0e+300",
    "1.0e-320",
    "-1",
    "-0.5",
    "-0.0",
    "0",
    "0.0",
    "1",
    "2",
    "0x7fffffffffffffffffff",
    "0o777",
    "1_000",
]
ORDINARY = ["0.5", "1", "2", "3", "5", "10", "12", "15.5", "30", "45", "90", "200"]
numbers = st.one_of(
    st.sampled_from(NUMBER_TOKENS),
    st.sampled_from(ORDINARY),  # so that some files still load, and are checked for sense
    st.integers(-1000, 1000).map(str),
    st.floats(-1e6, 1e6, allow_nan=False).map(repr),
)
other_values = st.sampled_from(
    [
        "null",
        "~",
        "true",
        "false",
        "''",
        '"text"',
        "[]",
        "{}",
        "[1, 2]",
        "{a: 1}",
        "[.nan, 1]",
        "[[0, .inf]]",
        "{start_cm: .nan}",
        "front",
        "in1",
        "outB",
        "!!float nan",
        "!!int 99999999999999999999999",
        "!!python/object/apply:os.system [echo]",
        "*nowhere",
        "&anchor 3",
        "'30 cm'",
    ]
)


def scalar_spans(text: str) -> list[tuple[int, int, bool]]:
    """(start, end, is_number) of every plain one-line scalar of a YAML text."""
    spans: list[tuple[int, int, bool]] = []
    resolver = yaml.resolver.Resolver()

    def walk(node: yaml.Node) -> None:
        if isinstance(node, yaml.ScalarNode):
            start, end = node.start_mark, node.end_mark
            if node.style is None and start.line == end.line:
                tag = resolver.resolve(yaml.ScalarNode, node.value, (True, False))
                number = tag in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")
                spans.append((start.index, end.index, number))
        elif isinstance(node, yaml.SequenceNode):
            for item in node.value:
                walk(item)
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                walk(key)
                walk(value)

    root = yaml.compose(text, Loader=yaml.SafeLoader)
    if root is not None:
        walk(root)
    return spans


@st.composite
def with_numbers(draw: st.DrawFn, text: str) -> str:
    """`text` with one to four of its numbers (or, now and then, other scalars) replaced."""
    spans = scalar_spans(text)
    numeric = [s for s in spans if s[2]] or spans
    chosen = draw(
        st.lists(st.sampled_from(numeric), min_size=1, max_size=4, unique=True), label="numbers"
    )
    if spans and draw(st.integers(0, 4)) == 0:  # now and then a scalar of another kind
        chosen.append(draw(st.sampled_from(spans)))
    for start, end, is_number in sorted(set(chosen), reverse=True):
        value = draw(numbers if is_number else st.one_of(numbers, other_values))
        text = text[:start] + value + text[end:]
    return text


CHARS = ":-[]{},#&*!|>'\"%@`$ \t\n?~0123456789.eE+aZ"
MAZE_CHARS = "o-| SG\t\r\n.x"


@st.composite
def walls_moved(draw: st.DrawFn, text: str) -> str:
    """A micromouse grid with walls taken away or added and S or G moved: still a grid,
    so the checks of the start, the goal and the paths get their turn."""
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 6))):
        i = draw(st.integers(0, len(lines) - 1))
        line = lines[i]
        if len(line) < 5:
            continue
        cell = draw(st.integers(0, (len(line) - 1) // 4 - 1))
        if i % 2 == 0:  # a post line: a wall '---' or a gap '   '
            span = "   " if line[4 * cell + 1] == "-" else "---"
            line = line[: 4 * cell + 1] + span + line[4 * cell + 4 :]
        elif draw(st.booleans()):  # a cell line: a wall '|' or a gap
            at = 4 * draw(st.integers(0, (len(line) - 1) // 4))
            line = line[:at] + ("|" if line[at] == " " else " ") + line[at + 1 :]
        else:  # the middle of a cell: S, G or nothing
            at = 4 * cell + 2
            line = line[:at] + draw(st.sampled_from(" SG")) + line[at + 1 :]
        lines[i] = line
    return "\n".join(lines)


def inputs(text: str, alphabet: str = CHARS) -> st.SearchStrategy[str]:
    """Number replacements, structural mutations, and both at once."""
    return st.one_of(
        with_numbers(text),
        mutants(text, alphabet),
        with_numbers(text).flatmap(lambda t: mutants(t, alphabet)),
    )


# -- the files: shipped ones, and a few that carry every number field --

ROBOT = (ROOT / "robots" / "ev3_paper.yaml").read_text(encoding="utf-8")
SCENARIOS = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "scenarios").glob("*.yaml"))]
SCENARIOS.append(
    "segments:\n"
    "  - sensors: {front: {start_cm: 40, per_cm: -1.5}, left: {after_s: [[0, 12], [2.5, 255]]}}\n"
    "    ends_after_turn_deg: 85\n"
    "    ends_after_s: 4\n"
    "  - sensors: {right: 30}\n"
)
MAZES = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "mazes").glob("*.yaml"))]
MAZES.append(
    "cell_cm: 25\n"
    "wall_thickness_cm: 1.2\n"
    "wall_height_cm: 5\n"
    "start: {x_cm: 12.5, y_cm: 10, heading: 270}\n"
    "map: |\n"
    "  o---o---o\n"
    "  |     G |\n"
    "  o   o---o\n"
    "  |       |\n"
    "  o---o---o\n"
)
MAZES.append(
    "cell_cm: 18\nstart: {cell: [0, 0], heading: -90.5}\ngoal: exit\n"
    "map: |\n  o---o   o\n  |       |\n  o---o---o\n"
)
TEXT_MAZES = [
    p.read_text(encoding="utf-8")
    for p in sorted((ROOT / "mazes" / "micromouse").rglob("*.txt"))
    if p.stat().st_size < 3000  # the 8 x 8 ones: small, quick to mutate and load
][:3]
TREES = sorted((ROOT / "trees").glob("*.yaml"))
RICH_TREE = """\
params:
  stop_cm: 10
  wait_s: 0.5
  cycles: 3
  need: -1
blackboard:
  limit_cm: 25
trees:
  Main:
    Sequence:
      - Parallel:
          success_count: $need
          failure_count: 1
          children:
            - OutOfMaze: {for_s: $wait_s, open_cm: 200}
            - Timeout: {after_s: 2.5, child: {DriveUntil: {below_cm: $stop_cm, timeout_s: 30}}}
      - Repeat: {num_cycles: $cycles, child: {Turn: {angle_deg: 90, speed_deg_s: 45}}}
      - RetryUntilSuccessful: {num_attempts: 2, child: {SensorBelow: {cm: {limit_cm}}}}
      - DriveDistance: {distance_cm: -5, speed_cm_s: 12.5, timeout_s: 10}
      - SensorGreater: {sensor: left, other: right, margin_cm: 1.5}
"""
assert all(scalar_spans(text) for text in [ROBOT, *SCENARIOS, *MAZES, RICH_TREE])


@pytest.fixture(scope="module")
def strange(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Names that are no regular file, or too large, to put where a file is expected."""
    path = tmp_path_factory.mktemp("strange")
    (path / "dir.yaml").mkdir()
    big = path / "big.yaml"
    big.write_text("# " + "x" * MAX_FILE_BYTES + "\ntrees:\n  Lib: Stop\n", encoding="utf-8")
    found = {"dir.yaml": path / "dir.yaml", "big.yaml": big}
    if hasattr(os, "mkfifo"):
        os.mkfifo(path / "fifo.yaml")
        found["fifo.yaml"] = path / "fifo.yaml"
    if Path("/dev/zero").exists():
        found["/dev/zero"] = Path("/dev/zero")
    return found


@pytest.fixture(scope="module")
def trees_copy(tmp_path_factory: pytest.TempPathFactory, strange: dict[str, Path]) -> Path:
    """A copy of trees/ (mutants sit beside what they include), with the strange names."""
    path = tmp_path_factory.mktemp("trees") / "trees"
    shutil.copytree(ROOT / "trees", path)
    for name, target in strange.items():
        if not name.startswith("/"):
            (path / name).symlink_to(target, target_is_directory=target.is_dir())
    return path


# -- trees --


def tree_is_sound(tree: CompiledTree) -> None:
    assert tree.root is not None
    assert_finite(list(tree.params.values()), bounded=False)
    assert_finite(list(tree.source.blackboard.values()), bounded=False)
    for values in tree.values.values():
        assert_finite(list(values.values()), bounded=False)
    for node in tree.root.iterate():
        for port in getattr(node, "ports", ()):
            value = getattr(node, port.name, None)
            if port.low is not None and isinstance(value, (int, float)):
                assert value >= port.low, (node.name, port.name, value)
        if isinstance(node, Parallel):
            assert 1 <= node.success_count <= len(node.children), node.success_count
            assert 1 <= node.failure_count <= len(node.children), node.failure_count
        if isinstance(node, py_trees.decorators.Decorator) and hasattr(node, "after_s"):
            assert math.isfinite(node.after_s) and node.after_s >= 0


INCLUDES = st.sampled_from(
    ["lib.yaml", "dir.yaml", "fifo.yaml", "big.yaml", "/dev/zero", "missing.yaml", "."]
)
SET_NAMES = st.sampled_from(["stop_cm", "wait_s", "cycles", "need", "turn_deg", "open_for_s"])


@FUZZ
@given(
    text=st.one_of(inputs(RICH_TREE), *(inputs(p.read_text(encoding="utf-8")) for p in TREES)),
    include=st.one_of(st.just([]), st.lists(INCLUDES, max_size=2)),
    assignments=st.one_of(
        st.just([]),
        st.lists(
            st.tuples(SET_NAMES, st.one_of(numbers, other_values, st.just("---"))), max_size=2
        ),
    ),
)
def test_tree_files(
    trees_copy: Path, text: str, include: list[str], assignments: list[tuple[str, str]]
) -> None:
    (trees_copy / "lib.yaml").write_text("trees:\n  Lib: Stop\n", encoding="utf-8")
    if include:
        text = f"include: [{', '.join(repr(i) for i in include)}]\n" + text
    path = trees_copy / "fuzzed.yaml"
    path.write_text(text, encoding="utf-8")
    files = {str(path): text}

    def load() -> CompiledTree:
        overrides = parse_overrides(f"{name}={value}" for name, value in assignments)
        return compile_tree(path, overrides, sensors=SENSORS)

    tree = run("tree", load, files)
    if tree is not None:
        sound("tree", lambda: tree_is_sound(tree))


# -- robot profiles --


def ranges_of(model: Any) -> dict[str, Range]:
    return {f.name: f.metadata["range"] for f in dataclasses.fields(model)}


def profile_is_sound(profile: RobotProfile) -> None:
    p = profile_module
    assert_finite(profile)
    within(profile.wheel_diameter_cm, p.WHEEL_DIAMETER_CM, "diameter_cm")
    within(profile.track_width_cm, p.TRACK_WIDTH_CM, "track_width_cm")
    within(profile.max_wheel_speed_deg_s, p.MAX_SPEED_DEG_S, "max_speed_deg_s")
    within(profile.body.length_cm, p.BODY_SIZE_CM, "length_cm")
    within(profile.body.width_cm, p.BODY_SIZE_CM, "width_cm")
    within(profile.body.front_cm, p.FRONT_CM, "front_cm")
    within(profile.body.mass_kg, p.MASS_KG, "mass_kg")
    models = [(profile.motor_model, profile.ultrasonic_model)]
    models += [(preset.motor_model, preset.ultrasonic_model) for preset in profile.presets.values()]
    for motor, ultrasonic in models:
        for model in (motor, ultrasonic):
            for name, where in ranges_of(model).items():
                within(getattr(model, name), where, name)
        assert ultrasonic.min_range_cm < ultrasonic.max_range_cm
    assert profile.sensors
    for mount in profile.sensors.values():
        within(mount.x_cm, p.SENSOR_PLACE_CM, "x_cm")
        within(mount.y_cm, p.SENSOR_PLACE_CM, "y_cm")
        within(mount.heading_deg, p.SENSOR_HEADING_DEG, "heading_deg")
    motors = [profile.left_motor_port, profile.right_motor_port]
    sensors = [m.port for m in profile.sensors.values()]
    names = [port.removeprefix("ev3-ports:") for port in motors + sensors]
    assert len(set(names)) == len(names), names  # one device a port
    for port in motors:
        assert p.MOTOR_PORTS.fullmatch(port) or ":" in port, port
        assert not p.SENSOR_PORTS.fullmatch(port.rpartition(":")[2]), port
    for port in sensors:
        assert p.SENSOR_PORTS.fullmatch(port) or ":" in port, port
        assert not p.MOTOR_PORTS.fullmatch(port.rpartition(":")[2]), port


PORT_SWAPS = st.sampled_from(
    [
        ("right_port: outC", "right_port: outB"),  # both motors on one port
        ("left_port: outB", "left_port: in2"),  # a motor on a sensor port
        ("port: in2", "port: in1"),  # two sensors on one port
        ("port: in3", "port: outC"),  # a sensor on a motor port
        ("port: in3", "port: ev3-ports:in1"),  # the same port, spelt as an address
        ("right_port: outC", "right_port: ev3-ports:outB"),
        ("port: in1", "port: in17"),
        ("left_port: outB", "left_port: B"),
        ("port: in2", "port: ''"),
    ]
)


@FUZZ
@given(text=st.one_of(inputs(ROBOT), PORT_SWAPS.map(lambda s: ROBOT.replace(*s, 1))))
def test_robot_profiles(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    path = tmp_path_factory.getbasetemp() / "fuzzed_robot.yaml"
    path.write_text(text, encoding="utf-8")
    profile = run("robot", lambda: load_profile(path), {str(path): text})
    if profile is not None:
        sound("robot", lambda: profile_is_sound(profile))


# -- mazes --


def maze_is_sound(maze: Maze) -> None:
    m = maze_module
    assert_finite(maze)
    within(maze.cell_cm, m.CELL_CM, "cell_cm")
    within(maze.wall_thickness_cm, m.WALL_THICKNESS_CM, "wall_thickness_cm")
    within(maze.wall_height_cm, m.WALL_HEIGHT_CM, "wall_height_cm")
    assert maze.wall_thickness_cm < maze.cell_cm
    assert maze.cols >= 1 and maze.rows >= 1
    assert maze.cell_of(maze.start.x_cm, maze.start.y_cm) is not None
    assert -180 <= maze.start.heading_deg <= 180
    if not maze.goal_cells:  # (a start in a goal cell is allowed: tests/test_maze.py)
        assert not maze.is_escaped(maze.start.x_cm, maze.start.y_cm)
    # a maze that loads has a way from the start to the goal, or says it has none
    assert bool(maze.route()) != bool(maze.warnings), "a maze without a solution warns"


CELL_SIZES = st.one_of(
    st.none(),
    st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -(10**400), 0, -1, 0.5, 1e-320]),
    st.floats(1, 1000),
)


def check_maze(loader: str, path: Path, text: str, cell_cm: float | None) -> None:
    thin = path.suffix == ".txt" and cell_cm is not None and cell_cm <= 1.2  # the walls' 1.2 cm
    if cell_cm is not None and (maze_module.CELL_CM.problem("cell_cm", cell_cm) or thin):
        # a bad cell size is the caller's (a flag's) mistake: refused before the file is read
        with pytest.raises(MazebotError) as caught:
            load_maze(path, cell_cm)
        assert str(caught.value).startswith(f"{path}: the cell size 'cell_cm' must be")
        TALLY[loader, "rejected"] += 1
        return
    maze = run(loader, lambda: load_maze(path, cell_cm), {str(path): text})
    if maze is not None:
        sound(loader, lambda: maze_is_sound(maze))


@FUZZ
@given(text=st.one_of(*(inputs(text) for text in MAZES)), cell_cm=CELL_SIZES)
def test_yaml_mazes(
    tmp_path_factory: pytest.TempPathFactory, text: str, cell_cm: float | None
) -> None:
    path = tmp_path_factory.getbasetemp() / "fuzzed_maze.yaml"
    path.write_text(text, encoding="utf-8")
    check_maze("yaml maze", path, text, cell_cm)


@FUZZ
@given(
    text=st.one_of(
        *(st.one_of(mutants(text, MAZE_CHARS), walls_moved(text)) for text in TEXT_MAZES)
    ),
    cell_cm=CELL_SIZES,
)
def test_text_mazes(
    tmp_path_factory: pytest.TempPathFactory, text: str, cell_cm: float | None
) -> None:
    path = tmp_path_factory.getbasetemp() / "fuzzed_maze.txt"
    path.write_text(text, encoding="utf-8")
    check_maze("text maze", path, text, cell_cm)


# -- mock scenarios --


def scenario_is_sound(scenario: Scenario) -> None:
    s = scenario_script
    assert_finite(scenario)
    assert scenario.segments
    for segment in scenario.segments:
        if segment.ends_after_s is not None:
            within(segment.ends_after_s, s.ENDS_AFTER_S, "ends_after_s")
        if segment.ends_after_turn_deg is not None:
            within(segment.ends_after_turn_deg, s.ENDS_AFTER_TURN_DEG, "ends_after_turn_deg")
        for reading in segment.readings.values():
            if isinstance(reading, s.Constant):
                within(reading.cm, s.READING_CM, "cm")
            elif isinstance(reading, s.Ramp):
                within(reading.start_cm, s.START_CM, "start_cm")
                within(reading.per_cm, s.PER_CM, "per_cm")
            else:
                times = [time_s for time_s, _ in reading.steps]
                assert times and times == sorted(set(times)), times
                for time_s, cm in reading.steps:
                    within(time_s, s.STEP_S, "after_s")
                    within(cm, s.READING_CM, "cm")


@FUZZ
@given(text=st.one_of(*(inputs(text) for text in SCENARIOS)))
def test_scenarios(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    path = tmp_path_factory.getbasetemp() / "fuzzed_scenario.yaml"
    path.write_text(text, encoding="utf-8")
    scenario = run("scenario", lambda: load_scenario(path, SENSORS), {str(path): text})
    if scenario is not None:
        sound("scenario", lambda: scenario_is_sound(scenario))


# -- the same files reshaped as data: keys dropped, added, renamed; values of any kind --

VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -(10**400), 10**72, 10**9]),
    st.sampled_from([0, -1, -0.5, 1e-320, 1e300, 0.5, 1, 2, 12, 30, 90, 255, 256]),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.none(),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["front", "left", "in1", "in2", "outB", "outC", "north", "exit", "cells"]),
    st.lists(st.integers(-3, 300), max_size=3),
    st.dictionaries(st.sampled_from(["a", "start_cm", "after_s"]), st.integers(), max_size=2),
)


@st.composite
def reshaped(draw: st.DrawFn, data: Any, rate: int) -> Any:
    """Parsed YAML with its shape changed: keys dropped, renamed, added; items dropped or
    repeated; values replaced by any kind of value. Each happens to about `rate` in 100."""

    def now() -> bool:
        return draw(st.integers(0, 99)) < rate

    if isinstance(data, dict):
        out: dict[Any, Any] = {}
        for key, value in data.items():
            if now():
                continue
            if now():
                key = key[:-1] if len(key) > 2 else key + "x"
            out[key] = draw(VALUES) if now() else draw(reshaped(value, rate))
        if now():
            out[draw(st.sampled_from(["extra", "rays", "port", "cell", "sensors"]))] = draw(VALUES)
        return out
    if isinstance(data, list):
        items = [draw(reshaped(item, rate)) for item in data if not now()]
        if items and now():
            items.append(items[0])
        return items
    if isinstance(data, str) and "\n" in data:  # a map: keep it a map, mostly
        return draw(VALUES) if now() else data
    return draw(VALUES) if now() else data


class _Dumper(yaml.SafeDumper):
    """Writes text of several lines as a literal block, as a maze's map must be."""


_Dumper.add_representer(
    str,
    lambda dumper, text: dumper.represent_scalar(
        "tag:yaml.org,2002:str", text, style="|" if "\n" in text else None
    ),
)


def as_yaml(data: Any) -> str:
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


KINDS: dict[str, tuple[str, list[str]]] = {
    "robot": (".yaml", [ROBOT]),
    "yaml maze": (".yaml", MAZES),
    "scenario": (".yaml", SCENARIOS),
    "tree": (".yaml", [RICH_TREE, *(p.read_text(encoding="utf-8") for p in TREES)]),
}


@FUZZ
@given(data=st.data(), kind=st.sampled_from(sorted(KINDS)))
def test_reshaped_documents(
    tmp_path_factory: pytest.TempPathFactory, trees_copy: Path, data: st.DataObject, kind: str
) -> None:
    suffix, texts = KINDS[kind]
    original = yaml.safe_load(data.draw(st.sampled_from(texts), label="original"))
    rate = data.draw(st.sampled_from([1, 3, 10, 25]), label="rate")
    text = as_yaml(data.draw(reshaped(original, rate), label="reshaped"))
    folder = trees_copy if kind == "tree" else tmp_path_factory.getbasetemp()
    path = folder / f"reshaped{suffix}"
    path.write_text(text, encoding="utf-8")
    loader, check = {
        "robot": (lambda: load_profile(path), profile_is_sound),
        "yaml maze": (lambda: load_maze(path), maze_is_sound),
        "scenario": (lambda: load_scenario(path, SENSORS), scenario_is_sound),
        "tree": (lambda: compile_tree(path, sensors=SENSORS), tree_is_sound),
    }[kind]
    result = run(kind, loader, {str(path): text})
    if result is not None:
        sound(kind, lambda: check(result))


# -- any kind of file through `mazebot validate`'s check, and the strange names --


@FUZZ
@given(text=st.one_of(inputs(ROBOT), *(inputs(t) for t in [*MAZES, *SCENARIOS, RICH_TREE])))
def test_validate_tells_every_kind(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    path = tmp_path_factory.getbasetemp() / "fuzzed_any.yaml"
    path.write_text(text, encoding="utf-8")
    run("validate", lambda: validate_file(path), {str(path): text})


LOADERS: dict[str, Callable[[Path], Any]] = {
    "tree": lambda p: compile_tree(p, sensors=SENSORS),
    "yaml maze": load_maze,
    "robot": load_profile,
    "scenario": lambda p: load_scenario(p, SENSORS),
    "validate": validate_file,
}


@pytest.mark.parametrize("loader", sorted(LOADERS))
def test_strange_files_are_refused_without_reading_them(
    strange: dict[str, Path], loader: str
) -> None:
    """What the fuzz puts in includes, given to each loader directly: refused, not read."""
    for name, path in strange.items():
        with bounded(HANG_S), only_regular_files(), pytest.raises(MazebotError) as caught:
            LOADERS[loader](path)
        TALLY[loader, "rejected"] += 1
        assert len(caught.value.problems) == 1
        message = str(caught.value)
        assert message.startswith(f"{path}: "), message
        expected = "larger than 1 MiB" if name == "big.yaml" else "not a regular file"
        assert expected in message or "unknown maze file type" in message, message
