"""`--help` as a newcomer reads it: every option of every command says what it does and
its default, --preset names the presets, trials --seed says what the seed is."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

from mazebot.cli import _parser, main
from mazebot.profile import load_profile
from mazebot.shipped import DEFAULT_ROBOT

COMMANDS = (
    "run",
    "trials",
    "plot",
    "maze",
    "maze generate",
    "validate",
    "nodes",
    "export",
    "examples",
    "ev3",  # a command of the entry point group mazebot.commands
    "ev3 check",
    "ev3 calibrate",
)


def _commands(parser: argparse.ArgumentParser | None = None) -> dict[str, argparse.ArgumentParser]:
    """Every command by name, subcommands too ("maze generate")."""
    found: dict[str, argparse.ArgumentParser] = {}
    for action in (parser or _parser())._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, command in action.choices.items():
                found[name] = command
                found.update({f"{name} {k}": v for k, v in _commands(command).items()})
    return found


def _flat(text: str) -> str:
    return " ".join(text.split())


def _help_of(command: argparse.ArgumentParser, action: argparse.Action) -> str:
    """An option's help as --help prints it (%(default)s expanded), on one line."""
    return _flat(command._get_formatter()._expand_help(action))


def test_every_command_is_covered() -> None:
    assert set(_commands()) == set(COMMANDS)


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_has_a_help_and_shows_its_default(name: str) -> None:
    command = _commands()[name]
    shown = _flat(command.format_help())
    options = [a for a in command._actions if not isinstance(a, argparse._HelpAction)]
    assert options
    for action in options:
        label = "/".join(action.option_strings) or action.dest
        assert action.help, f"{name} {label} has no help"
        text = _help_of(command, action)
        assert text in shown, f"{name} {label}: its help is not shown"
        if not action.option_strings or action.nargs == 0:
            continue  # a positional argument (required), or a flag (off unless given)
        if action.required:
            assert "(required)" in text, f"{name} {label}"
            continue
        assert "(default: " in text, f"{name} {label} does not show its default: {text!r}"
        if action.default not in (None, [], False):  # the default shown is the real one
            default = str(action.default)
            assert default in text or Path(default).name in text, f"{name} {label}: {text!r}"


@pytest.mark.parametrize("name", ["run", "trials"])
def test_preset_names_the_presets_of_the_default_robot(name: str) -> None:
    presets = list(load_profile(DEFAULT_ROBOT).presets)
    assert "paper" in presets
    command = _commands()[name]
    preset = next(a for a in command._actions if "--preset" in a.option_strings)
    text = _help_of(command, preset)
    assert f"{DEFAULT_ROBOT.parent.name}/{DEFAULT_ROBOT.name} has: {', '.join(presets)}" in text


def test_trials_seed_is_the_seed_of_the_first_trial(capsys: pytest.CaptureFixture[str]) -> None:
    command = _commands()["trials"]
    seed = next(a for a in command._actions if "--seed" in a.option_strings)
    text = _help_of(command, seed)
    assert "seed of the first trial on each maze" in text
    assert "trial i (from 1) runs with seed SEED+i-1" in text
    # and that is what trials does
    args = ["trials", "hill_climb", "-n", "3", "--seed", "7", "--backend", "mock", "--json"]
    assert main([*args, "--no-progress"]) == 0
    rows = json.loads(capsys.readouterr().out)["trials"]
    assert [(row["trial"], row["seed"]) for row in rows] == [(1, 7), (2, 8), (3, 9)]


def test_every_command_has_a_description_and_the_exit_statuses() -> None:
    for name, command in _commands().items():
        text = command.format_help()
        assert command.description, name
        assert "exit status:" in text and "141" in text, name
    assert "exit status:" in _parser().format_help()


def test_mazebot_run_help_from_the_command_line() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mazebot", "run", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    out = _flat(result.stdout)
    assert "--backend BACKEND where the tree runs" in out
    assert "(default: sim)" in out
    assert "(default: 0.05)" in out
    assert "robots/ev3_paper.yaml has: paper" in out


def test_a_command_plugin_that_cannot_be_loaded_is_left_out_with_a_warning(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """`mazebot ev3` comes through the entry point group mazebot.commands; a broken plugin
    there must not take the other commands down."""
    import importlib.metadata

    real = importlib.metadata.entry_points

    def with_a_broken_one(group: str) -> list[importlib.metadata.EntryPoint]:
        broken = importlib.metadata.EntryPoint("aaa", "no_such_module:add", group)
        return [broken, *real(group=group)]

    monkeypatch.setattr(importlib.metadata, "entry_points", with_a_broken_one)
    assert {"run", "ev3", "ev3 check"} <= set(_commands())
    err = capsys.readouterr().err
    assert err.startswith("mazebot: warning: command aaa (no_such_module:add) cannot be loaded: ")
