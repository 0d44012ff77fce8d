"""The `mazebot` command as a user meets it: outcomes, JSON, exit codes, clear errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mazebot.cli import main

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
        (["run", HILL_CLIMB, "--tick-s", "-1"], "expected a number greater than 0"),
        (["run", HILL_CLIMB, "--seed", "x"], "invalid int value"),
        (["validate", "{tmp}/other.yaml"], "not a tree, maze or robot file"),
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
