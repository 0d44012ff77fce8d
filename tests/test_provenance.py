"""Provenance: what a run needs to be run again, in the trace's header and trials' rows."""

from __future__ import annotations

import json
import shlex
from importlib import metadata
from pathlib import Path

from mazebot.cli import _parser, _settings, main
from mazebot.provenance import PACKAGES, provenance, versions
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent
TREE = str(ROOT / "trees" / "hill_climb.yaml")
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")


def test_versions_are_the_installed_distributions() -> None:
    assert list(versions()) == list(PACKAGES)
    assert versions()["pymunk"] == metadata.version("pymunk")
    assert versions()["py_trees"] == metadata.version("py_trees")


def test_provenance_has_every_input_of_the_run() -> None:
    settings = RunSettings(
        tree=TREE,
        maze="m.yaml",
        preset="paper",
        seed=7,
        overrides={"stop_cm": 12},
        model={"motor_model.turn_slip_probability": 0.0},
    )
    data = provenance(settings, {"stop_cm": 12, "speed_cm_s": 15})
    assert data["tree"] == TREE and data["maze"] == "m.yaml" and data["backend"] == "sim"
    assert (data["preset"], data["seed"]) == ("paper", 7)
    assert data["params"] == {"stop_cm": 12, "speed_cm_s": 15}
    assert data["overrides"] == {"stop_cm": 12}
    assert data["model"] == {"motor_model.turn_slip_probability": 0.0}
    assert data["versions"] == versions()
    json.dumps(data)  # it goes into JSON as it is


def test_the_trace_header_carries_the_provenance(tmp_path: Path, capsys) -> None:
    trace = tmp_path / "run.jsonl"
    args = ["run", TREE, "--backend", "mock", "--seed", "3", "--set", "stop_cm=12"]
    args += ["--model", "ultrasonic.misread_probability=0", "--trace", str(trace), "--json"]
    assert main(args) == 0
    capsys.readouterr()
    header = json.loads(trace.read_text().splitlines()[0])["header"]
    assert header["tree"] == TREE and header["robot"] == ROBOT
    assert (header["backend"], header["seed"], header["preset"]) == ("mock", 3, None)
    assert header["params"]["stop_cm"] == 12 and header["overrides"] == {"stop_cm": 12}
    assert header["model"] == {"ultrasonic_model.misread_probability": 0.0}
    assert header["versions"]["mazebot"] == metadata.version("mazebot")
    assert "nodes" in header and header["tick_s"] == 0.05  # the runner's part


def test_a_trials_row_carries_the_command_that_replays_it(capsys) -> None:
    args = ["trials", TREE, "--backend", "mock", "-n", "2", "--seed", "5", "--no-progress"]
    args += ["--model", "motor.turn_slip_probability=0", "--json"]
    assert main(args) == 0
    first, second = json.loads(capsys.readouterr().out)["trials"]
    assert (first["provenance"]["seed"], second["provenance"]["seed"]) == (5, 6)
    assert second["provenance"]["model"] == {"motor_model.turn_slip_probability": 0.0}
    assert second["provenance"]["params"]["stop_cm"] == 10
    argv = shlex.split(second["provenance"]["command"])
    replayed = _settings(_parser().parse_args(argv[1:]))
    assert (replayed.seed, replayed.backend, replayed.model) == (
        6,
        "mock",
        second["provenance"]["model"],
    )
