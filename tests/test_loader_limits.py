"""Every loader reads only regular files of at most 1 MiB, and every number it reads has a
range: what an independent fuzz of the loaders found, each case pinned down.

Through every loader (tree, include, YAML maze, text maze, robot profile, scenario) and
through `mazebot validate` as a user runs it: /dev/zero, a FIFO without a writer, a
directory and a file over the size limit are refused, unread, with exit status 2 and no
traceback. NaN, infinities, integers of hundreds of digits and out-of-range numbers are
refused with file:line:column, and so are ports, counts, names and --set values that make
no sense.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.mock import load_scenario
from process import mazebot

from mazebot.compiler import compile_tree, parse_overrides
from mazebot.errors import MazebotError
from mazebot.maze import load_maze
from mazebot.profile import load_profile
from mazebot.source import MAX_FILE_BYTES, read_source
from mazebot.validate import validate_file

ROOT = Path(__file__).resolve().parent.parent
ROBOT = (ROOT / "robots" / "ev3_paper.yaml").read_text(encoding="utf-8")
MAZE = (ROOT / "mazes" / "paper.yaml").read_text(encoding="utf-8")
TEXT_MAZE = (ROOT / "mazes" / "micromouse" / "classic" / "alljapan-001-1980.txt").read_text(
    encoding="utf-8"
)
SCENARIO = (ROOT / "scenarios" / "wall_left.yaml").read_text(encoding="utf-8")
SENSORS = ("front", "left", "right")
HUGE = "1" + "0" * 400


def no_traceback(result: subprocess.CompletedProcess[str]) -> None:
    assert "Traceback" not in result.stderr, result.stderr
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert result.stderr.startswith("mazebot: error: "), result.stderr


def messages(load: Callable[[], Any]) -> list[str]:
    with pytest.raises(MazebotError) as caught:
        load()
    return [str(problem) for problem in caught.value.problems]


# -- files that are no regular file, or too large --


@pytest.fixture
def strange(tmp_path: Path) -> dict[str, Path]:
    """A directory, a FIFO (no writer), a file one byte over the limit, and /dev/zero; the
    names end in .yaml (and .txt) so that every loader reaches the reading."""
    found: dict[str, Path] = {}
    for suffix in (".yaml", ".txt"):
        (tmp_path / f"dir{suffix}").mkdir()
        found[f"dir{suffix}"] = tmp_path / f"dir{suffix}"
        big = tmp_path / f"big{suffix}"
        big.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
        found[f"big{suffix}"] = big
        if hasattr(os, "mkfifo"):
            os.mkfifo(tmp_path / f"fifo{suffix}")
            found[f"fifo{suffix}"] = tmp_path / f"fifo{suffix}"
        if Path("/dev/zero").exists():
            (tmp_path / f"zero{suffix}").symlink_to("/dev/zero")
            found[f"zero{suffix}"] = tmp_path / f"zero{suffix}"
    assert len(found) >= 4
    return found


def expected_reason(name: str) -> str:
    if name.startswith("big"):
        return "it is larger than 1 MiB (1048576 bytes), the most mazebot reads from a file"
    kind = {"dir": "a directory", "fifo": "a FIFO (named pipe)", "zero": "a character device"}
    return f"it is {kind[name.partition('.')[0]]}, not a regular file"


LOADERS: dict[str, tuple[str, str, Callable[[Path], Any]]] = {
    "tree": (".yaml", "tree file", lambda p: compile_tree(p, sensors=SENSORS)),
    "yaml maze": (".yaml", "maze file", load_maze),
    "text maze": (".txt", "maze file", load_maze),
    "robot": (".yaml", "robot profile", load_profile),
    "scenario": (".yaml", "scenario", lambda p: load_scenario(p, SENSORS)),
    "validate": (".yaml", "file", validate_file),
}


@pytest.mark.parametrize("loader", sorted(LOADERS))
def test_every_loader_refuses_what_is_no_regular_file_or_too_large(
    strange: dict[str, Path], loader: str
) -> None:
    suffix, what, load = LOADERS[loader]
    for name, path in strange.items():
        if not name.endswith(suffix):
            continue
        started = time.monotonic()
        assert messages(lambda path=path: load(path)) == [
            f"{path}: cannot read {what}: {expected_reason(name)}"
        ]
        assert time.monotonic() - started < 10  # a FIFO is not opened, /dev/zero not read


def test_an_include_that_is_no_regular_file_is_refused_where_it_is_named(
    strange: dict[str, Path], tmp_path: Path
) -> None:
    for name, path in strange.items():
        if not name.endswith(".yaml"):
            continue
        tree = tmp_path / "main.yaml"
        tree.write_text(f"include: [{name}]\ntrees:\n  Main: Stop\n", encoding="utf-8")
        assert messages(lambda tree=tree: compile_tree(tree)) == [
            f"{tree}:1:11: cannot include {path}: cannot read tree file: {expected_reason(name)}"
        ]


def test_include_of_dev_zero_by_its_absolute_name(tmp_path: Path) -> None:
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero on this system")
    tree = tmp_path / "main.yaml"
    tree.write_text("include: [/dev/zero]\ntrees:\n  Main: Stop\n", encoding="utf-8")
    assert messages(lambda: compile_tree(tree)) == [
        f"{tree}:1:11: cannot include /dev/zero: cannot read tree file: "
        "it is a character device, not a regular file"
    ]


def test_mazebot_validate_refuses_each_strange_file_with_status_2(
    strange: dict[str, Path], tmp_path: Path
) -> None:
    names = [str(path) for path in strange.values()]
    result = mazebot("validate", *names, cwd=tmp_path)
    no_traceback(result)
    lines = result.stderr.splitlines()
    assert len(lines) == len(names), lines
    for name, line in zip(strange, lines, strict=True):
        assert line.startswith(f"mazebot: error: {strange[name]}: cannot read "), line
        if not name.endswith(".txt"):
            assert line.endswith(expected_reason(name)), line


def test_mazebot_run_refuses_a_fifo_as_any_input(strange: dict[str, Path], tmp_path: Path) -> None:
    if "fifo.yaml" not in strange:
        pytest.skip("no FIFOs on this system")
    fifo = str(strange["fifo.yaml"])
    tree = str(ROOT / "trees" / "hill_climb.yaml")
    for args in (
        [fifo, "--backend", "mock"],
        [tree, "--robot", fifo, "--backend", "mock"],
        [tree, "--scenario", fifo, "--backend", "mock"],
        [tree, "--maze", fifo],
    ):
        result = mazebot("run", *args, cwd=tmp_path)
        no_traceback(result)
        assert "a FIFO (named pipe), not a regular file" in result.stderr


def test_a_file_of_exactly_the_limit_is_read(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    padding = MAX_FILE_BYTES - len(ROBOT.encode("utf-8")) - 1
    path.write_text(ROBOT + "#" * padding + "\n", encoding="utf-8")
    assert path.stat().st_size == MAX_FILE_BYTES
    assert load_profile(path).track_width_cm == 12.0


def test_the_shipped_files_are_far_below_the_limit() -> None:
    shipped = [p for d in ("trees", "mazes", "robots", "scenarios") for p in (ROOT / d).rglob("*")]
    assert max(p.stat().st_size for p in shipped if p.is_file()) < MAX_FILE_BYTES // 100


def test_text_that_is_not_utf8_is_refused_at_its_place(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_bytes(b"name: x\nwheels:\r\n  diam\xe9ter_cm: 5\n")
    assert messages(lambda: read_source(path)) == [
        f"{path}:3:7: not UTF-8 text: byte 0xe9 cannot be read (invalid continuation byte)"
    ]


def test_line_breaks_are_read_as_text_mode_reads_them(tmp_path: Path) -> None:
    path = tmp_path / "t.yaml"
    path.write_bytes(b"a: 1\r\nb: 2\rc: 3\n")
    assert read_source(path) == "a: 1\nb: 2\nc: 3\n"


# -- robot profiles: numbers and ports --


def robot_with(tmp_path: Path, old: str, new: str) -> Path:
    assert old in ROBOT, old
    path = tmp_path / "robot.yaml"
    path.write_text(ROBOT.replace(old, new, 1), encoding="utf-8")
    return path


def line_of(path: Path, text: str) -> int:
    lines = path.read_text(encoding="utf-8").splitlines()
    return next(i for i, line in enumerate(lines, 1) if text in line)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "track_width_cm: 12.0",
            "track_width_cm: .nan",
            "wheels: 'track_width_cm' must be a finite number from 1 to 100, got nan",
        ),
        (
            "diameter_cm: 5.6",
            "diameter_cm: .inf",
            "wheels: 'diameter_cm' must be a finite number from 1 to 50, got inf",
        ),
        (
            "diameter_cm: 5.6",
            f"diameter_cm: {HUGE}",
            "wheels: 'diameter_cm' must be at most 50, got a 401-digit integer",
        ),
        (
            "max_speed_deg_s: 1050",
            f"max_speed_deg_s: -{HUGE}",
            "motors: 'max_speed_deg_s' must be greater than 0, got a negative 401-digit integer",
        ),
        (
            "mass_kg: 0.75",
            "mass_kg: -.inf",
            "body: 'mass_kg' must be a finite number from 0.01 to 100, got -inf",
        ),
        (
            "rays: 7 ",
            "rays: 1000000000 ",
            "ultrasonic_model: 'rays' must be at most 100, got 1000000000",
        ),
        (
            "rays: 7 ",
            f"rays: 1{'0' * 72} ",
            "ultrasonic_model: 'rays' must be at most 100, got a 73-digit integer",
        ),
        (
            "resolution_cm: 0.1",
            "resolution_cm: 1.0e-320",
            "ultrasonic_model: 'resolution_cm' must be at least 0.001, got 9.99989e-321",
        ),
        (
            "update_period_s: 0.1",
            "update_period_s: 1.0e+300",
            "ultrasonic_model: 'update_period_s' must be at most 10, got 1e+300",
        ),
        (
            "turn_slip_probability: 0.055",
            "turn_slip_probability: .nan",
            "presets.paper.motor_model: 'turn_slip_probability' must be a finite number "
            "from 0 to 1, got nan",
        ),
        (
            "x_cm: 4.0",
            "x_cm: .inf",
            "sensors.front: 'x_cm' must be a finite number from -200 to 200, got inf",
        ),
    ],
)
def test_robot_numbers_out_of_range_are_refused_at_their_place(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    path = robot_with(tmp_path, old, new)
    (problem,) = messages(lambda: load_profile(path))
    line = line_of(path, new.strip())
    column = path.read_text(encoding="utf-8").splitlines()[line - 1].index(new.split()[1]) + 1
    assert problem == f"{path}:{line}:{column}: {message}"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("right_port: outC", "right_port: outB", "motors: both motors are on port 'outB'"),
        (
            "right_port: outC",
            "right_port: ev3-ports:outB",
            "motors: both motors are on port 'ev3-ports:outB'",
        ),
        (
            "left_port: outB",
            "left_port: in4",
            "motors: 'in4' is a sensor (input) port: a motor goes on an output port, outA to outP",
        ),
        (
            "left_port: outB",
            "left_port: ev3-ports:in1",
            "motors: 'ev3-ports:in1' is a sensor (input) port: a motor goes on an output port, "
            "outA to outP",
        ),
        (
            "port: in3",
            "port: outA",
            "sensors.right: 'outA' is a motor (output) port: a sensor goes on an input port, "
            "in1 to in16",
        ),
        (
            "port: in3",
            "port: in17",
            "sensors.right: unknown port 'in17': motors go on outA to outP, sensors on in1 to "
            "in16, or give an ev3dev2 address with a ':' (ev3-ports:outB)",
        ),
    ],
)
def test_motors_and_sensors_on_ports_that_make_no_sense(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    path = robot_with(tmp_path, old, new)
    problem = messages(lambda: load_profile(path))[0]
    assert re.fullmatch(rf"{re.escape(str(path))}:\d+:\d+: {re.escape(message)}", problem), problem


def test_two_sensors_on_one_port_however_it_is_written(tmp_path: Path) -> None:
    path = robot_with(tmp_path, "port: in2", "port: ev3-ports:in1")
    found = messages(lambda: load_profile(path))
    assert [p.partition(": ")[2] for p in found] == [
        "sensors.front: port 'in1' is used by more than one sensor",
        "sensors.left: port 'ev3-ports:in1' is used by more than one sensor",
    ]


def test_a_sensor_on_a_motors_address(tmp_path: Path) -> None:
    text = ROBOT.replace("left_port: outB", "left_port: spi0.1:MA").replace(
        "port: in3", "port: spi0.1:MA"
    )
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    (problem,) = messages(lambda: load_profile(path))
    assert problem.endswith(
        "sensors.right: port 'spi0.1:MA' is used by the left motor and by sensor 'right'"
    )


def test_mazebot_validate_and_run_refuse_a_nan_robot_before_anything_moves(
    tmp_path: Path,
) -> None:
    path = robot_with(tmp_path, "track_width_cm: 12.0", "track_width_cm: .nan")
    result = mazebot("validate", str(path), cwd=tmp_path)
    no_traceback(result)
    assert f"{path}:8:19: wheels: 'track_width_cm' must be a finite number" in result.stderr
    tree = str(ROOT / "trees" / "hill_climb.yaml")
    result = mazebot("run", tree, "--robot", str(path), "--json", cwd=tmp_path)
    no_traceback(result)  # not 134, an abort inside pymunk
    assert result.stdout == ""  # no outcome, so no NaN where JSON was expected


# -- mazes --


def maze_with(tmp_path: Path, old: str, new: str) -> Path:
    assert old in MAZE, old
    path = tmp_path / "maze.yaml"
    path.write_text(MAZE.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "cell_cm: 30",
            "cell_cm: .nan",
            "'cell_cm' must be a finite number from 1 to 1000, got nan",
        ),
        (
            "cell_cm: 30",
            f"cell_cm: {HUGE}",
            "'cell_cm' must be at most 1000, got a 401-digit integer",
        ),
        ("cell_cm: 30", "cell_cm: 0.01", "'cell_cm' must be at least 1, got 0.01"),
        (
            "wall_height_cm: 15",
            "wall_height_cm: -.inf",
            "'wall_height_cm' must be a finite number greater than 0 and at most 1000, got -inf",
        ),
        (
            "start: {heading: north}",
            "start: {heading: .nan}",
            "start: 'heading' must be a finite number from -360 to 360, got nan "
            "(degrees counter-clockwise from east)",
        ),
        (
            "start: {heading: north}",
            f"start: {{cell: [0, 0], heading: {HUGE}}}",
            "start: 'heading' must be at most 360, got a 401-digit integer "
            "(degrees counter-clockwise from east)",
        ),
        (
            "start: {heading: north}",
            "start: {x_cm: .inf, y_cm: 15}",
            "start: 'x_cm' must be a finite number from -1e+06 to 1e+06, got inf",
        ),
    ],
)
def test_maze_numbers_out_of_range_are_refused_at_their_place(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    path = maze_with(tmp_path, old, new)
    found = messages(lambda: load_maze(path))
    assert any(
        re.fullmatch(rf"{re.escape(str(path))}:\d+:\d+: {re.escape(message)}", p) for p in found
    ), found


def test_a_nan_cell_does_not_escape_at_time_zero(tmp_path: Path) -> None:
    path = maze_with(tmp_path, "cell_cm: 30", "cell_cm: .nan")
    tree = str(ROOT / "trees" / "hill_climb.yaml")
    result = mazebot("run", tree, "--maze", str(path), "--json", cwd=tmp_path)
    no_traceback(result)
    assert result.stdout == ""


@pytest.mark.parametrize(
    "cell_cm", [float("nan"), float("inf"), -float("inf"), 10**400, -1, 0, 0.5, 1e-320, 2000]
)
def test_a_cell_size_given_in_code_has_the_same_range(cell_cm: float) -> None:
    path = ROOT / "mazes" / "micromouse" / "classic" / "alljapan-001-1980.txt"
    (problem,) = messages(lambda: load_maze(path, cell_cm))
    assert problem.startswith(f"{path}: the cell size 'cell_cm' must be"), problem


def test_a_micromouse_cell_must_be_wider_than_its_walls() -> None:
    path = ROOT / "mazes" / "micromouse" / "classic" / "alljapan-001-1980.txt"
    assert messages(lambda: load_maze(path, 1.2)) == [
        f"{path}: the cell size 'cell_cm' must be more than the walls' thickness, 1.2 cm, got 1.2"
    ]
    assert load_maze(path, 1.5).cell_cm == 1.5


# -- scenarios --


def test_scenario_numbers_out_of_range_are_refused_at_their_place(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "segments:\n"
        "  - sensors: {front: {after_s: [[.nan, 12], [0, 20], [.inf, 30]]}}\n"
        f"    ends_after_s: {HUGE}\n"
        f"  - sensors: {{left: {HUGE}, right: {{start_cm: .nan, per_cm: -.inf}}}}\n"
        "    ends_after_turn_deg: .nan\n",
        encoding="utf-8",
    )
    assert messages(lambda: load_scenario(path, SENSORS)) == [
        f"{path}:2:34: segments[0].sensors.front: a step time must be from 0 to 86400 s, got nan",
        f"{path}:2:55: segments[0].sensors.front: a step time must be from 0 to 86400 s, got inf",
        f"{path}:3:19: segments[0]: 'ends_after_s' must be at most 86400, got a 401-digit integer",
        f"{path}:4:21: segments[1].sensors.left: a reading must be between 0 and 255 cm, "
        "got a 401-digit integer",
        f"{path}:4:442: segments[1].sensors.right: 'start_cm' must be a finite number "
        "from 0 to 10000, got nan",
        f"{path}:4:456: segments[1].sensors.right: 'per_cm' must be a finite number "
        "from -100 to 100, got -inf",
        f"{path}:5:26: segments[1]: 'ends_after_turn_deg' must be a finite number "
        "greater than 0 and at most 3600, got nan",
    ]


def test_mazebot_validate_refuses_a_huge_scenario_number(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(f"segments:\n  - sensors: {{front: {HUGE}}}\n", encoding="utf-8")
    result = mazebot("validate", str(path), cwd=tmp_path)
    no_traceback(result)
    assert "a reading must be between 0 and 255 cm, got a 401-digit integer" in result.stderr


# -- trees: durations, counts, names, --set --


def tree(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "tree.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("node", "message"),
    [
        ("OutOfMaze: {for_s: -1}", "port 'for_s': expected at least 0, got -1"),
        (
            "DriveUntil: {below_cm: 5, timeout_s: -1}",
            "port 'timeout_s': expected at least 0, got -1",
        ),
        (
            "Turn: {angle_deg: 90, timeout_s: -0.5 s}",
            "port 'timeout_s': expected at least 0, got -0.5",
        ),
        ("Timeout: {after_s: -2, child: Stop}", "port 'after_s': expected at least 0, got -2"),
        ("OutOfMaze: {for_s: .nan}", "port 'for_s': expected a finite number, got nan"),
    ],
)
def test_negative_and_nan_durations_are_refused(tmp_path: Path, node: str, message: str) -> None:
    path = tree(tmp_path, f"trees:\n  Main:\n    {node}\n")
    (problem,) = messages(lambda: compile_tree(path, sensors=SENSORS))
    assert problem.startswith(f"{path}:3:") and problem.endswith(message), problem


@pytest.mark.parametrize("count", [1, 2, 3, -1, -2, -3])
def test_parallel_counts_from_1_to_n_and_minus_1_to_minus_n(tmp_path: Path, count: int) -> None:
    path = tree(
        tmp_path,
        f"trees:\n  Main:\n    Parallel:\n      success_count: {count}\n"
        f"      failure_count: {count}\n      children: [Stop, Stop, Stop]\n",
    )
    root = compile_tree(path).root
    assert root.success_count == root.failure_count == (count if count > 0 else 4 + count)  # type: ignore[attr-defined]


@pytest.mark.parametrize("count", [0, 4, -4, -5, 10**400])
def test_parallel_counts_beyond_the_children_are_refused(tmp_path: Path, count: int) -> None:
    path = tree(
        tmp_path,
        "params:\n  n: 2\ntrees:\n  Main:\n    Parallel:\n"
        f"      success_count: {count}\n      failure_count: $n\n      children: [Stop, Stop, Stop]\n",
    )
    (problem,) = messages(lambda: compile_tree(path))
    shown = count if abs(count) < 10**40 else "100000000000000000...0000000000000000000"
    assert problem == (
        f"{path}:6:22: Main/Parallel: port 'success_count': expected 1 to 3, or -1 to -3 "
        f"counting back from all 3 children (-1: all), got {shown}"
    )


def test_a_parallel_count_from_a_parameter_or_set_is_checked_too(tmp_path: Path) -> None:
    path = tree(
        tmp_path,
        "params:\n  need: 1\ntrees:\n  Main:\n    Parallel: {success_count: $need, children: [Stop]}\n",
    )
    (problem,) = messages(lambda: compile_tree(path, {"need": -2}))
    assert problem == (
        f"{path}:5:31: Main/Parallel: port 'success_count': expected 1 or -1 "
        "(the node has one child), got -2"
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "params:\n  1x: 3\ntrees:\n  Main: Stop\n",
            ":2:3: '1x' is not a parameter name (letters, digits and _, not starting with a digit)",
        ),
        (
            "params:\n  stop cm: 3\ntrees:\n  Main: Stop\n",
            ":2:3: 'stop cm' is not a parameter name (letters, digits and _, not starting with a "
            "digit)",
        ),
        (
            "blackboard:\n  9lives: 3\ntrees:\n  Main: Stop\n",
            ":2:3: '9lives' is not a blackboard entry name (letters, digits and _, not starting "
            "with a digit)",
        ),
        (
            "params:\n  x: .nan\ntrees:\n  Main: Stop\n",
            ":2:6: parameter 'x' must be a finite number, got nan",
        ),
        (
            "blackboard:\n  limit: -.inf\ntrees:\n  Main: Stop\n",
            ":2:10: blackboard entry 'limit' must be a finite number, got -inf",
        ),
        (
            "trees:\n  Main:\n    Stop: {name: [a, b]}\n",
            ":3:18: Main/Stop: 'name' must be a name, got ['a', 'b']",
        ),
        (
            "trees:\n  Main:\n    SubTree: {id: B, side: .nan}\n  B: Stop\n",
            ":3:28: Main/SubTree: port 'side': expected a finite number, got nan",
        ),
    ],
)
def test_names_and_values_a_tree_file_may_not_have(tmp_path: Path, text: str, message: str) -> None:
    path = tree(tmp_path, text)
    assert messages(lambda: compile_tree(path)) == [f"{path}{message}"]


@pytest.mark.parametrize("value", ["null", "---", "~", ".nan", "-.inf", "[1]", "{a: 1}"])
def test_a_set_value_that_no_port_could_take_is_refused(value: str) -> None:
    (problem,) = messages(lambda: parse_overrides([f"stop_cm={value}"]))
    assert problem.startswith(f"--set stop_cm={value}: a parameter takes a "), problem


def test_overrides_given_in_code_are_checked_like_set(tmp_path: Path) -> None:
    path = tree(
        tmp_path, "params:\n  stop_cm: 10\ntrees:\n  Main: {DriveUntil: {below_cm: $stop_cm}}\n"
    )
    assert messages(lambda: compile_tree(path, {"stop_cm": None})) == [
        "--set stop_cm: a parameter takes a number, string or boolean, got nothing (null)"
    ]
    assert messages(lambda: compile_tree(path, {"stop_cm": True})) == [
        f"{path}:4:33: Main/DriveUntil: port 'below_cm': expected a number in cm, got True "
        "(from --set)"
    ]


@pytest.mark.parametrize("value", ["null", "---"])
def test_mazebot_run_refuses_set_null_before_anything_moves(tmp_path: Path, value: str) -> None:
    tree_file = str(ROOT / "trees" / "hill_climb.yaml")
    result = mazebot(
        "run", tree_file, "--backend", "mock", "--set", f"stop_cm={value}", cwd=tmp_path
    )
    no_traceback(result)
    assert result.stderr == (
        f"mazebot: error: --set stop_cm={value}: a parameter takes a number, string or boolean, "
        "got nothing (null)\n"
    )


def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path: Path) -> None:
    lines = ["trees:", "  T0: &a0 Stop"]
    lines += [f"  T{i}: &a{i} {{Sequence: [*a{i - 1}, *a{i - 1}]}}" for i in range(1, 40)]
    path = tree(tmp_path, "\n".join(lines) + "\n")
    started = time.monotonic()
    (problem,) = messages(lambda: compile_tree(path))
    assert time.monotonic() - started < 10
    assert "more than 10000 nodes in the tree file and its includes" in problem, problem


def test_subtrees_that_double_at_each_level_are_refused_at_once(tmp_path: Path) -> None:
    lines = ["trees:"]
    for i in range(40):
        lines += [
            f"  T{i}:",
            f"    Sequence: [{{SubTree: {{id: T{i + 1}}}}}, {{SubTree: {{id: T{i + 1}}}}}]",
        ]
    lines += ["  T40: Stop"]
    path = tree(tmp_path, "\n".join(lines) + "\n")
    started = time.monotonic()
    (problem,) = messages(lambda: compile_tree(path))
    assert time.monotonic() - started < 10
    assert "the tree expands to more than 10000 nodes" in problem, problem


def test_a_yaml_mistake_in_an_included_file_is_shown_where_it_is(tmp_path: Path) -> None:
    lib = tmp_path / "lib.yaml"
    lib.write_text("trees:\n  Lib: [Stop\n", encoding="utf-8")
    main = tree(tmp_path, "include: [lib.yaml]\ntrees:\n  Main: Stop\n")
    (problem,) = messages(lambda: compile_tree(main))
    assert problem.startswith(f"{lib}:3:1: YAML syntax error"), problem
    assert problem.endswith(f"(in a file included at {main}:1:11)"), problem


def test_json_of_a_run_never_holds_nan(tmp_path: Path) -> None:
    """The run of the fuzz's worst case: a good run's JSON is strict JSON."""
    tree_file = str(ROOT / "trees" / "hill_climb.yaml")
    result = mazebot("run", tree_file, "--backend", "mock", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    json.loads(result.stdout, parse_constant=lambda name: pytest.fail(f"{name} in JSON"))


def test_the_simulator_checks_what_reaches_pymunk(paper_robot: Any) -> None:
    """A profile changed in code skips load_profile: the simulator checks the numbers it
    hands to pymunk itself, which would otherwise abort the process, motors running."""
    from dataclasses import replace

    from mazebot.backends.sim import SimRobot

    maze = load_maze(ROOT / "mazes" / "paper.yaml")
    for changed in (
        replace(paper_robot, track_width_cm=float("nan")),
        replace(paper_robot, body=replace(paper_robot.body, mass_kg=float("inf"))),
        replace(paper_robot, body=replace(paper_robot.body, width_cm=-3.0)),
    ):
        with pytest.raises(MazebotError) as caught:
            SimRobot(changed, maze)
        assert str(caught.value).startswith(f"{paper_robot.file}: '"), caught.value


def _documented(page: str, key: str) -> str:
    """The range cell of `key`'s row in a table of docs/`page`."""
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and key in cells[0].replace("`", "").split(", "):
            return cells[-2] if page == "simulator.md" and len(cells) == 4 else cells[1]
    raise AssertionError(f"docs/{page} has no row for {key}")


def _phrases(within: Any) -> tuple[str, ...]:
    if within.positive and within.low <= 0:
        return (f"> 0 to {within.high:g}", f"greater than 0, at most {within.high:g}")
    return (f"{within.low:g} to {within.high:g}",)


def test_the_ranges_in_the_docs_are_the_ranges_in_the_code() -> None:
    from dataclasses import fields

    from mazebot.backends.mock import script

    from mazebot import maze, profile

    rows: list[tuple[str, str, Any]] = [
        ("simulator.md", f"{section}.{f.name}", f.metadata["range"])
        for section, model in (
            ("motor_model", profile.MotorModel),
            ("ultrasonic_model", profile.UltrasonicModel),
        )
        for f in fields(model)
    ]
    rows += [
        ("simulator.md", "motors.max_speed_deg_s", profile.MAX_SPEED_DEG_S),
        ("simulator.md", "body.mass_kg", profile.MASS_KG),
        ("simulator.md", "wheels.diameter_cm", profile.WHEEL_DIAMETER_CM),
        ("simulator.md", "wheels.track_width_cm", profile.TRACK_WIDTH_CM),
        ("simulator.md", "body.length_cm", profile.BODY_SIZE_CM),
        ("simulator.md", "body.front_cm", profile.FRONT_CM),
        ("simulator.md", "sensors.NAME.x_cm", profile.SENSOR_PLACE_CM),
        ("simulator.md", "sensors.NAME.heading_deg", profile.SENSOR_HEADING_DEG),
        ("mazes.md", "cell_cm", maze.CELL_CM),
        ("mazes.md", "wall_thickness_cm", maze.WALL_THICKNESS_CM),
        ("mazes.md", "wall_height_cm", maze.WALL_HEIGHT_CM),
        ("mazes.md", "start.heading (degrees)", maze.HEADING_DEG),
        ("mock.md", "start_cm", script.START_CM),
        ("mock.md", "per_cm", script.PER_CM),
        ("mock.md", "a step's time", script.STEP_S),
        ("mock.md", "ends_after_s", script.ENDS_AFTER_S),
        ("mock.md", "ends_after_turn_deg", script.ENDS_AFTER_TURN_DEG),
    ]
    for page, key, within in rows:
        cell = _documented(page, key)
        assert cell.replace(" s", "").startswith(_phrases(within)), (page, key, cell, within)
