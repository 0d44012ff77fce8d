"""The `mazebot` command as a user meets it: outcomes, JSON, exit codes, clear errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from mazebot import cli
from mazebot.cli import EXIT_CLOSED_PIPE, _parser, main, run_title
from mazebot.registry import Registry
from mazebot.settings import RunSettings
from mazebot.validate import kind_of

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = str(ROOT / "trees" / "hill_climb.yaml")


def test_run_on_the_mock_prints_one_json_object(capsys) -> None:
    assert main(["run", HILL_CLIMB, "--backend", "mock", "--json"]) == 0
    out = capsys.readouterr().out
    outcome = json.loads(out)
    assert out.count("\n") == 1
    assert outcome["outcome"] == "escaped"
    assert outcome["turns"] == 6
    assert {"outcome", "time_s", "ticks", "turns", "distance_cm"} <= set(outcome)


def test_run_prints_a_table_for_people(capsys) -> None:
    assert main(["run", HILL_CLIMB, "--backend", "mock"]) == 0
    out = capsys.readouterr().out
    assert "escaped" in out and "turns" in out


def test_set_overrides_a_parameter_of_the_tree(capsys) -> None:
    scenario = str(ROOT / "scenarios" / "wall_left.yaml")
    args = ["run", HILL_CLIMB, "--backend", "mock", "--scenario", scenario, "--json"]
    assert main([*args]) == 0
    normal = json.loads(capsys.readouterr().out)
    assert main([*args, "--set", "stop_cm=20"]) == 0
    earlier = json.loads(capsys.readouterr().out)
    # stopping 20 cm from the wall instead of 10 drives 10 cm less
    assert earlier["distance_cm"] == pytest.approx(normal["distance_cm"] - 10, abs=1.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", HILL_CLIMB, "--backend", "mok"], "unknown backend 'mok'"),
        (["run", HILL_CLIMB, "--backend", "mock", "--set", "stop_cmm=3"], "did you mean 'stop_cm'"),
        (["run", HILL_CLIMB, "--backend", "mock", "--set", "stop_cm"], "expected NAME=VALUE"),
        (["run", HILL_CLIMB, "--backend", "mock", "--set", "stop_cm=near"], "port 'below_cm'"),
        (["run", "no/such/tree.yaml", "--backend", "mock"], "no such tree file"),
        (["run", HILL_CLIMB, "--robot", "no/such/robot.yaml"], "no such robot profile"),
        (["run", HILL_CLIMB, "--tick-s", "-1"], "expected a number of seconds from 0.001 to 1"),
        (["run", HILL_CLIMB, "--seed", "x"], "argument --seed: expected a whole number, got 'x'"),
        (["validate", "{tmp}/other.yaml"], "not a tree, maze, robot or scenario file"),
    ],
)
def test_bad_input_exits_2_with_a_clear_message(args, message, capsys, tmp_path) -> None:
    (tmp_path / "other.yaml").write_text("colour: blue\n")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    try:
        status = main(args)
    except SystemExit as exit:  # argparse's own errors
        status = exit.code
    assert status == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_validate_accepts_the_shipped_files(capsys) -> None:
    files = [str(p) for p in sorted((ROOT / "trees").glob("*.yaml"))]
    files.append(str(ROOT / "robots" / "ev3_paper.yaml"))
    assert main(["validate", *files]) == 0
    assert capsys.readouterr().out.count(": ok (") == len(files)


def test_python_dash_m_mazebot_is_the_same_command() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mazebot", "run", HILL_CLIMB, "--backend", "mock", "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["outcome"] == "escaped"


# -- stdout closed early (`mazebot nodes --schema | head -n 1`): quiet, status 141 --

CLOSED_PIPE_COMMANDS = [
    ["nodes", "--schema"],
    ["nodes"],
    ["trials", "hill_climb", "-n", "2", "--backend", "mock"],
    ["trials", "hill_climb", "-n", "2", "--backend", "mock", "--json"],
    ["run", "hill_climb", "--backend", "mock"],  # rich's table
    ["run", "hill_climb", "--backend", "mock", "--json"],
    ["export", "hill_climb"],
    ["validate", "hill_climb"],
]


@pytest.mark.parametrize("args", CLOSED_PIPE_COMMANDS, ids=" ".join)
def test_a_pipe_closed_before_the_first_write_ends_the_command_quietly(args) -> None:
    """The reader is gone before mazebot writes: every write fails (EPIPE), as it does
    for `| head -n 1` when head has exited before the output comes."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        result = subprocess.run(
            [sys.executable, "-m", "mazebot", *args],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            check=False,
        )
    finally:
        os.close(write_end)
    assert result.stderr == ""  # no traceback, no "Exception ignored ... BrokenPipeError"
    assert result.returncode == EXIT_CLOSED_PIPE == 141


@pytest.mark.parametrize(
    "args", [["nodes", "--schema"], ["trials", "hill_climb", "-n", "2", "--backend", "mock"]]
)
def test_head_n_1_reads_one_line_and_closes_the_pipe(args) -> None:
    """`mazebot ... | head -n 1`: read one line, close the pipe, let mazebot finish."""
    with subprocess.Popen(
        [sys.executable, "-m", "mazebot", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    ) as process:
        assert process.stdout is not None and process.stderr is not None
        first = process.stdout.readline()
        process.stdout.close()
        err = process.stderr.read().decode()
        status = process.wait(timeout=120)
    assert first.strip()
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert status in (0, EXIT_CLOSED_PIPE)  # 0 when all of it fitted in the pipe in time


def test_help_into_a_closed_pipe_is_quiet() -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        result = subprocess.run(
            [sys.executable, "-m", "mazebot", "run", "--help"],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=60,
            check=False,
        )
    finally:
        os.close(write_end)
    assert result.stderr == ""
    assert result.returncode in (0, EXIT_CLOSED_PIPE)  # argparse drops a failed write itself


def test_a_closed_pipe_still_draws_the_picture_asked_for(tmp_path) -> None:
    picture = tmp_path / "run.png"
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        args = ["run", "hill_climb", "--backend", "mock", "--plot", str(picture)]
        result = subprocess.run(
            [sys.executable, "-m", "mazebot", *args],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            check=False,
        )
    finally:
        os.close(write_end)
    assert (result.returncode, result.stderr) == (EXIT_CLOSED_PIPE, "")
    assert picture.stat().st_size > 0


def test_the_closed_pipe_status_is_documented() -> None:
    assert "141" in _parser().format_help()
    assert "141" in (cli.__doc__ or "")


# -- validate: the same did-you-mean as run; mock scenarios --


def test_validate_gives_the_did_you_mean_that_run_gives(tmp_path, capsys) -> None:
    tree = tmp_path / "tree.yaml"
    tree.write_text("params:\n  stop_cm: 10\ntree:\n  Main:\n    Stop\n")
    assert main(["run", str(tree), "--backend", "mock"]) == 2
    ran = capsys.readouterr()
    assert main(["validate", str(tree)]) == 2
    validated = capsys.readouterr()
    assert validated.out == ran.out == ""
    assert validated.err == ran.err
    assert validated.err.splitlines() == [
        f"mazebot: error: {tree}:1:1: missing 'trees': a tree file defines at least one tree",
        f"mazebot: error: {tree}:3:1: unknown key 'tree' (expected one of: blackboard, "
        "description, ends_own_run, include, main, params, trees); did you mean 'trees'?",
    ]


def test_validate_accepts_the_shipped_scenarios(capsys) -> None:
    files = [str(p) for p in sorted((ROOT / "scenarios").glob("*.yaml"))]
    assert files
    assert main(["validate", *files]) == 0
    assert capsys.readouterr().out.splitlines() == [f"{f}: ok (scenario)" for f in files]


def test_validate_checks_a_scenario_as_the_mock_backend_loads_it(
    tmp_path, capsys, monkeypatch
) -> None:
    asked: list[str] = []
    backend = Registry.backend

    def recording(self: Registry, name: str):  # type: ignore[no-untyped-def]
        asked.append(name)
        return backend(self, name)

    monkeypatch.setattr(Registry, "backend", recording)
    scenario = tmp_path / "corridor.yaml"
    scenario.write_text("segments:\n  - sensors: {frnt: 10}\n    ends_after: 2\n")
    assert main(["validate", str(scenario)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        f"mazebot: error: {scenario}:2:15: segments[0].sensors.frnt: unknown sensor 'frnt' "
        "(expected one of: front, left, right); did you mean 'front'?",
        f"mazebot: error: {scenario}:3:5: segments[0]: unknown key 'ends_after' "
        "(expected one of: ends_after_s, ends_after_turn_deg, sensors); "
        "did you mean 'ends_after_s'?",
    ]
    assert asked == ["mock"]  # found through the registry, not imported by mazebot


def test_validate_checks_a_scenarios_sensors_against_the_robot(tmp_path, capsys) -> None:
    robot = tmp_path / "rear_sensor.yaml"
    text = (ROOT / "robots" / "ev3_paper.yaml").read_text(encoding="utf-8")
    robot.write_text(text.replace("\n  right: {", "\n  back: {"), encoding="utf-8")
    scenario = tmp_path / "s.yaml"
    scenario.write_text("segments:\n  - sensors: {back: 10}\n")
    assert main(["validate", str(scenario)]) == 2  # the default robot has no 'back'
    assert "unknown sensor 'back' (expected one of: front, left, right)" in capsys.readouterr().err
    assert main(["validate", "--robot", str(robot), str(scenario)]) == 0
    assert capsys.readouterr().out == f"{scenario}: ok (scenario)\n"


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ("trees:\n  Main: Stop\n", "tree"),
        ("tree:\n  Main: Stop\n", "tree"),
        ("params: {}\ntres: {}\n", "tree"),
        ("map: |\n  o---o\n", "maze"),
        ("wheels: {}\nsensors: {}\n", "robot"),
        ("segments: []\n", "scenario"),
        ("segment: []\n", "scenario"),
    ],
)
def test_validate_tells_the_kind_of_file_by_its_keys(tmp_path, text, kind) -> None:
    path = tmp_path / "file.yaml"
    path.write_text(text)
    assert kind_of(path) == kind


def test_validate_says_what_each_kind_of_file_has(tmp_path, capsys) -> None:
    path = tmp_path / "other.yaml"
    path.write_text("colour: blue\n")
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err == (
        f"mazebot: error: {path}: not a tree, maze, robot or scenario file (a tree file has "
        "'trees', a maze 'map', a robot 'wheels', a scenario 'segments')\n"
    )


# -- the run table's title: the tree, the backend and what it runs in --


@pytest.mark.parametrize(
    ("args", "title"),
    [
        (["--backend", "mock"], "hill_climb.yaml on mock, scenario paper.yaml"),
        (
            ["--backend", "mock", "--scenario", "wall_left"],
            "hill_climb.yaml on mock, scenario wall_left.yaml",
        ),
        (["--time-limit-s", "0.5"], "hill_climb.yaml on sim, maze paper.yaml"),
        (
            ["--time-limit-s", "0.5", "--maze", "dead_end"],
            "hill_climb.yaml on sim, maze dead_end.yaml",
        ),
    ],
)
def test_the_run_table_names_the_tree_the_backend_and_the_maze(args, title, capsys) -> None:
    main(["run", "hill_climb", *args])
    out = capsys.readouterr().out
    assert out.splitlines()[0].strip() == title
    assert "outcome" in out


def test_the_run_title_of_an_ev3() -> None:
    settings = RunSettings(tree=HILL_CLIMB, backend="ev3", address="ev3dev.local")
    assert run_title(settings) == "hill_climb.yaml on ev3 at ev3dev.local"
    assert run_title(replace(settings, address=None)) == "hill_climb.yaml on ev3"


MOCK_TRIALS = ["trials", HILL_CLIMB, "--backend", "mock", "--no-progress", "-n", "2"]


@pytest.mark.parametrize(
    ("flag", "message"),
    [
        ("motor.slip=0", "mazebot: error: --model motor.slip: unknown key 'motor.slip' (the keys"),
        (
            "ultrasonic.misread_probability=2",
            "mazebot: error: --model ultrasonic.misread_probability=2: "
            "'ultrasonic_model.misread_probability' must be at most 1, got 2 (from 0 to 1)",
        ),
        ("motor.tyre_friction", "mazebot: error: --model motor.tyre_friction: expected KEY=VALUE"),
    ],
)
@pytest.mark.parametrize("command", [["run", HILL_CLIMB, "--backend", "mock"], MOCK_TRIALS])
def test_a_bad_model_flag_exits_2_naming_the_flag_and_the_key(
    command: list[str], flag: str, message: str, capsys
) -> None:
    assert main([*command, "--model", flag]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith(message) and captured.out == ""


def test_the_model_flag_is_applied_after_the_preset(monkeypatch, capsys) -> None:
    from mazebot import session

    seen = []
    real = session.backend_options

    def spy(settings, profile):  # what the backend gets
        seen.append(profile)
        return real(settings, profile)

    monkeypatch.setattr(session, "backend_options", spy)
    args = ["run", HILL_CLIMB, "--backend", "mock", "--preset", "paper", "--json"]
    assert main([*args, "--model", "motor.turn_slip_probability=0"]) == 0
    (profile,) = seen
    assert profile.motor_model.turn_slip_probability == 0
    assert profile.motor_model.turn_slip_fraction == 0.75  # the preset's
    assert profile.ultrasonic_model.misread_probability == 0.07
    assert real(RunSettings(tree=HILL_CLIMB, preset="paper"), profile).preset is None


def test_trials_jsonl_prints_one_object_a_trial(capsys) -> None:
    assert main([*MOCK_TRIALS, "--seed", "4", "--jsonl"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [json.loads(line) for line in lines]
    assert [(r["trial"], r["seed"], r["outcome"]) for r in rows] == [
        (1, 4, "escaped"),
        (2, 5, "escaped"),
    ]
    assert all(not isinstance(v, dict) for r in rows for v in r.values())  # flat
    assert rows[1]["provenance.command"].endswith("--seed 5 --backend mock")


def test_trials_json_and_jsonl_are_one_or_the_other(capsys) -> None:
    with pytest.raises(SystemExit) as exit:
        main([*MOCK_TRIALS, "--json", "--jsonl"])
    assert exit.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_trials_prints_the_cause_table_after_the_trials(capsys) -> None:
    assert main(MOCK_TRIALS) == 0
    out = capsys.readouterr().out
    assert out.index("| Trial ") < out.index("| Trials ") < out.index("- escaped: 2 of 2")
    cells = [[c.strip() for c in line.split("|")[1:-1]] for line in out.splitlines()]
    assert ["1, 2", "success", "-", "2"] in cells


def test_the_run_table_shows_each_fault_on_a_line_of_its_own() -> None:
    from mazebot.cli import _shown_detail

    faults = [
        {"kind": "sensor misread", "t": 4.85, "route_turn": 1, "what": "left read 255 cm"},
        {"kind": "incomplete turn", "t": 17.25, "route_turn": 2, "what": "turned 22° of 90°"},
    ]
    assert _shown_detail(faults) == (
        "4.85 s, route turn 1: sensor misread, left read 255 cm\n"
        "17.25 s, route turn 2: incomplete turn, turned 22° of 90°"
    )
    assert _shown_detail([]) == "none"
    assert _shown_detail({"front": 3, "left": 0}) == "front 3, left 0"
    assert _shown_detail(6) == "6"
