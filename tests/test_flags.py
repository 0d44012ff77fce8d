"""Every number a flag gives has a range, checked before anything runs: a clear message
naming the flag, exit 2, no traceback, no hang and no memory blow-up."""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

import pytest
from rpyc.utils.classic import DEFAULT_SERVER_PORT

from mazebot import address
from mazebot.cli import EXIT_BAD_INPUT, _parser, main
from mazebot.errors import MazebotError
from mazebot.registry import Registry


def run_cli(args: list[str]) -> int:
    try:
        return main(args)
    except SystemExit as exit:  # argparse's own errors
        assert isinstance(exit.code, int)
        return exit.code


@pytest.fixture
def nothing_runs(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Fails a test that gets as far as a backend or a trial: the flags must stop it first."""
    reached: list[str] = []

    def backend(self: Registry, name: str) -> Any:
        reached.append(name)
        raise AssertionError(f"backend {name!r} reached")

    def run_trials(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("trials started")

    monkeypatch.setattr(Registry, "backend", backend)
    monkeypatch.setattr("mazebot.trials.run_trials", run_trials)
    return reached


RUN = ["run", "hill_climb", "--backend", "mock"]
TRIALS = ["trials", "hill_climb", "--backend", "mock", "--no-progress"]
TICK = "expected a number of seconds from 0.001 to 1"
LIMIT = "expected a number of seconds from 0.001 to 14400"
CELL = "expected a number of cm from 1 to 1000"
ADDRESS = "expected HOST or HOST:PORT, e.g. ev3dev.local or 192.168.1.20:18812"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([*RUN, "--tick-s", "inf"], f"argument --tick-s: {TICK}, got 'inf'"),
        ([*RUN, "--tick-s", "nan"], f"argument --tick-s: {TICK}, got 'nan'"),
        ([*RUN, "--tick-s", "1e-9"], f"argument --tick-s: {TICK}, got '1e-9'"),
        ([*RUN, "--tick-s", "1.5"], f"argument --tick-s: {TICK}, got '1.5'"),
        ([*RUN, "--tick-s", "0"], f"argument --tick-s: {TICK}, got '0'"),
        ([*RUN, "--tick-s", "fast"], "argument --tick-s: expected a number, got 'fast'"),
        ([*RUN, "--time-limit-s", "inf"], f"argument --time-limit-s: {LIMIT}, got 'inf'"),
        ([*RUN, "--time-limit-s=-inf"], f"argument --time-limit-s: {LIMIT}, got '-inf'"),
        ([*RUN, "--time-limit-s", "NaN"], f"argument --time-limit-s: {LIMIT}, got 'NaN'"),
        ([*RUN, "--time-limit-s", "1e300"], f"argument --time-limit-s: {LIMIT}, got '1e300'"),
        ([*RUN, "--time-limit-s", "0"], f"argument --time-limit-s: {LIMIT}, got '0'"),
        ([*RUN, "--cell-cm", "inf"], f"argument --cell-cm: {CELL}, got 'inf'"),
        ([*RUN, "--cell-cm", "nan"], f"argument --cell-cm: {CELL}, got 'nan'"),
        ([*RUN, "--cell-cm", "0.5"], f"argument --cell-cm: {CELL}, got '0.5'"),
        ([*RUN, "--cell-cm", "1001"], f"argument --cell-cm: {CELL}, got '1001'"),
        ([*RUN, "--cell-cm", "wide"], "argument --cell-cm: expected a number, got 'wide'"),
        ([*TRIALS, "-n", "2", "--cell-cm=-30"], f"argument --cell-cm: {CELL}, got '-30'"),
        (["validate", "paper", "--cell-cm", "1e400"], f"argument --cell-cm: {CELL}, got '1e400'"),
        ([*RUN, "--seed", "-1"], "argument --seed: expected 0 to 2**63-1, got -1"),
        ([*RUN, "--seed", str(2**63)], f"argument --seed: expected 0 to 2**63-1, got {2**63}"),
        ([*RUN, "--seed", "1.5"], "argument --seed: expected a whole number, got '1.5'"),
        ([*RUN, "--seed", "9" * 5000], "argument --seed: expected a whole number, got '999"),
        ([*TRIALS, "-n", "10000000000"], "argument -n/--trials: expected 1 to 100000, got"),
        ([*TRIALS, "-n", "0"], "argument -n/--trials: expected 1 to 100000, got 0"),
        ([*TRIALS, "-n", "2", "--jobs", "-1"], "argument -j/--jobs: expected 0 to 256, got -1"),
        ([*TRIALS, "-n", "2", "--jobs", "100000"], "argument -j/--jobs: expected 0 to 256"),
        ([*TRIALS, "-n", "2", "--max-rows", "-3"], "argument --max-rows: expected 0 to 100000"),
        ([*TRIALS, "-n", "2", "--seed", "-5"], "argument --seed: expected 0 to 2**63-1, got -5"),
        (
            [*TRIALS, "-n", "3", "--seed", str(2**63 - 2)],
            f"--seed {2**63 - 2} with -n 3: the last trial's seed would be above 2**63-1",
        ),
        (
            [*TRIALS, "-n", "60000", "--maze", "paper", "dead_end"],
            "-n 60000 on 2 mazes is 120000 trials; at most 100000 in all",
        ),
        ([*RUN, "--address", "[::1"], f"argument --address: {ADDRESS}"),
        ([*RUN, "--address", "ev3dev:99999"], f"argument --address: {ADDRESS}"),
        ([*RUN, "--address", "ev3dev:0"], "argument --address: port 0 is no port"),
        ([*RUN, "--address", "ev3 dev"], f"argument --address: {ADDRESS}"),
        ([*RUN, "--address", "pi@ev3dev"], f"argument --address: {ADDRESS}"),
        ([*RUN, "--preset", "nope"], "unknown preset 'nope' (expected one of: default, paper)"),
        (
            [*RUN, "--preset", "pape"],
            "unknown preset 'pape' (expected one of: default, paper); did you mean 'paper'?",
        ),
        (["run", "hill_climb", "--preset", "nope"], "unknown preset 'nope'"),  # the sim too
        (
            [*RUN, "--model", "ultrasonic.misread_probability=nan"],
            "--model ultrasonic.misread_probability=nan: 'ultrasonic_model.misread_probability' "
            "must be a finite number from 0 to 1, got nan",
        ),
        (
            [*TRIALS, "-n", "2", "--model", "motor.turn_slip_fraction=-inf"],
            "--model motor.turn_slip_fraction=-inf: 'motor_model.turn_slip_fraction' must be a "
            "finite number from 0 to 1, got -inf",
        ),
        (
            [*RUN, "--model", "ultrasonic.rays=1" + "0" * 400],
            "'ultrasonic_model.rays' takes a whole number from 1 to 100",
        ),
        (
            [*RUN, "--model", "ultrasonic.rays=1000000000"],
            "'ultrasonic_model.rays' must be at most 100, got 1e+09 (from 1 to 100)",
        ),
        (
            [*RUN, "--model", "ultrasonic.update_period_s=-1"],
            "'ultrasonic_model.update_period_s' must be greater than 0, got -1",
        ),
        ([*RUN, "--model", "ultrasonic.rays"], "--model ultrasonic.rays: expected KEY=VALUE"),
        ([*RUN, "--model", "sonar.rays=3"], "--model sonar.rays: unknown key 'sonar.rays'"),
        ([*RUN, "--robot", "r" * 400 + ".yaml"], "cannot read robot profile: File name too long"),
        (["run", "hill_climb", "--maze", "m" * 400 + ".yaml"], "cannot read maze file: File name"),
        (["run", "t" * 400 + ".yaml"], "cannot read tree file: File name too long"),
    ],
)
def test_a_number_out_of_range_is_bad_input(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str], nothing_runs: list[str]
) -> None:
    assert run_cli(args) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert message in err
    assert "Traceback" not in err
    assert out == ""
    assert nothing_runs == []


def test_trials_check_the_preset_before_the_first_trial(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("mazebot.trials._run_trial", lambda *a: pytest.fail("a trial ran"))
    assert run_cli([*TRIALS, "-n", "2", "--preset", "nope"]) == EXIT_BAD_INPUT
    assert "unknown preset 'nope' (expected one of: default, paper)" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["null", "~", "---", "", " ", "NULL"])
@pytest.mark.parametrize("command", ["run", "export"])
def test_set_without_a_value_is_bad_input(
    command: str, value: str, capsys: pytest.CaptureFixture[str], nothing_runs: list[str]
) -> None:
    args = [command, "hill_climb", "--set", f"stop_cm={value}"]
    assert run_cli([*args, "--backend", "mock"] if command == "run" else args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mazebot: error: --set stop_cm={value}: a parameter takes a number")
    assert "got nothing" in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("value", ["[1, 2]", "{a: 1}"])
def test_set_with_a_list_or_a_mapping_is_bad_input(
    value: str, capsys: pytest.CaptureFixture[str], nothing_runs: list[str]
) -> None:
    assert run_cli([*RUN, "--set", f"stop_cm={value}"]) == 2
    assert "a parameter takes a number, string or boolean" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("flag", "low", "high"),
    [
        ("--tick-s", "0.001", "1"),
        ("--cell-cm", "1", "1000"),
        ("--time-limit-s", "0.001", "14400"),
        ("--seed", "0", str(2**63 - 1)),
    ],
)
def test_the_ends_of_a_range_are_accepted(flag: str, low: str, high: str) -> None:
    for value in (low, high):
        args = _parser().parse_args(["run", "hill_climb", flag, value])
        assert getattr(args, flag.lstrip("-").replace("-", "_")) == pytest.approx(float(value))


def test_the_ends_of_the_trials_ranges_are_accepted() -> None:
    args = _parser().parse_args(["trials", "t", "-n", "100000", "--jobs", "256", "--max-rows", "0"])
    assert (args.n, args.jobs, args.max_rows) == (100000, 256, 0)
    args = _parser().parse_args(["trials", "t", "-n", "1", "--jobs", "0"])
    assert (args.n, args.jobs) == (1, 0)


def test_a_run_at_the_shortest_tick_runs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*RUN, "--tick-s", "0.001", "--time-limit-s", "0.5", "--json"]) == 1
    outcome = json.loads(capsys.readouterr().out)
    assert outcome["outcome"] == "timeout"
    assert 500 <= outcome["ticks"] <= 502  # t = 0, 0.001, ... 0.5, give or take a rounding


@pytest.mark.parametrize(
    ("flag", "shown"),
    [
        ("--tick-s", "0.001 to 1"),
        ("--time-limit-s", "up to 14400"),
        ("--seed", "0 to 2**63-1"),
        ("--cell-cm", "1 to 1000"),
    ],
)
def test_help_shows_the_range(flag: str, shown: str) -> None:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name in ("run", "trials"):
        command = sub.choices[name]
        action = next(a for a in command._actions if flag in a.option_strings)
        assert shown in " ".join(command._get_formatter()._expand_help(action).split())


# -- --address: one parser, the engine's, that the EV3 backend uses too


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("ev3dev.local", ("ev3dev.local", 18812)),
        ("ev3dev.local.", ("ev3dev.local.", 18812)),
        ("192.168.1.20:1234", ("192.168.1.20", 1234)),
        ("[::1]:5000", ("::1", 5000)),
        ("[fe80::1]", ("fe80::1", 18812)),
    ],
)
def test_an_address_is_a_host_and_maybe_a_port(text: str, expected: tuple[str, int]) -> None:
    assert address.parse_address(text) == expected
    assert address.address_problem(text) is None
    assert _parser().parse_args([*RUN, "--address", text]).address == text


@pytest.mark.parametrize(
    "text",
    ["", "[::1", "::1", "[ev3dev]", "[1.2.3.4]", "ev3dev:", "ev3dev:0", "a..b", "-ev3.x", "a" * 64],
)
def test_a_bad_address_is_rejected_by_the_engine(text: str) -> None:
    with pytest.raises(
        MazebotError,
        match="^" + re.escape(f"--address {text!r}: ") + ".*expected HOST or HOST:PORT",
    ):
        address.parse_address(text)


def test_the_default_port_is_rpycs_and_the_ev3_link_uses_the_engines_parser() -> None:
    from mazebot.backends.ev3 import link

    assert address.DEFAULT_PORT == DEFAULT_SERVER_PORT
    assert link.parse_address is address.parse_address


def test_cell_cm_reaches_the_simulator_the_provenance_and_the_replay() -> None:
    from mazebot.backends.sim import SimBackend

    from mazebot.cli import _settings
    from mazebot.provenance import provenance
    from mazebot.session import backend_options, resolved_profile
    from mazebot.trials import replay_command

    settings = _settings(_parser().parse_args(["run", "hill_climb", "--cell-cm", "40"]))
    assert settings.cell_cm == 40.0
    robot = SimBackend(backend_options(settings, resolved_profile(settings)))
    try:
        assert robot.maze.cell_cm == 40.0 and robot.maze.width_cm == 4 * 40.0
    finally:
        robot.close()
    assert provenance(settings, {})["cell_cm"] == 40.0
    assert "--cell-cm 40.0" in replay_command(settings)
    assert "--cell-cm" not in replay_command(_settings(_parser().parse_args(["run", "t"])))
