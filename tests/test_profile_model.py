"""`--model KEY=VALUE`: one number of a robot's models changed, after the preset."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from mazebot.errors import MazebotError
from mazebot.profile import (
    MotorModel,
    UltrasonicModel,
    load_profile,
    model_keys,
    parse_model_overrides,
)
from mazebot.session import RunSettings, resolved_profile

ROOT = Path(__file__).resolve().parent.parent
ROBOT = ROOT / "robots" / "ev3_paper.yaml"
PAPER = load_profile(ROBOT).with_preset("paper")


def test_a_key_changes_that_one_number_of_the_preset() -> None:
    ablated = PAPER.with_model(parse_model_overrides(["motor.turn_slip_probability=0"]))
    assert ablated.motor_model == dataclasses.replace(PAPER.motor_model, turn_slip_probability=0)
    assert ablated.motor_model.turn_slip_fraction == 0.75  # the preset's, kept
    assert ablated.ultrasonic_model == PAPER.ultrasonic_model
    assert PAPER.motor_model.turn_slip_probability == 0.055  # the profile itself unchanged


def test_the_long_and_the_short_section_names_are_one_key() -> None:
    short = parse_model_overrides(["ultrasonic.misread_probability=0.5"])
    long = parse_model_overrides(["ultrasonic_model.misread_probability=0.5"])
    assert short == long == {"ultrasonic_model.misread_probability": 0.5}
    assert parse_model_overrides(["motor.tyre_friction=1", "motor.tyre_friction=2"]) == {
        "motor_model.tyre_friction": 2.0
    }  # the later wins


def test_every_field_of_both_models_is_a_key() -> None:
    fields = [f"motor_model.{f.name}" for f in dataclasses.fields(MotorModel)]
    fields += [f"ultrasonic_model.{f.name}" for f in dataclasses.fields(UltrasonicModel)]
    assert model_keys() == fields


def test_a_whole_number_field_stays_whole() -> None:
    profile = PAPER.with_model(parse_model_overrides(["ultrasonic.rays=3"]))
    assert profile.ultrasonic_model.rays == 3 and isinstance(profile.ultrasonic_model.rays, int)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("motor.slip=0", "--model motor.slip: unknown key 'motor.slip' (the keys are "),
        ("sonar.rays=3", "unknown key 'sonar.rays'"),
        ("misread_probability=0", "unknown key 'misread_probability'"),
        ("motor.turn_slip_probability", "--model motor.turn_slip_probability: expected KEY=VALUE"),
        ("motor.turn_slip_probability=often", "expected a number, got 'often'"),
        (
            "motor.turn_slip_probability=1.5",
            "'motor_model.turn_slip_probability' must be at most 1, got 1.5 (from 0 to 1)",
        ),
        ("motor.time_constant_s=0", "'motor_model.time_constant_s' must be greater than 0"),
        ("ultrasonic.rays=2.5", "'ultrasonic_model.rays' takes a whole number from 1 to 100"),
        ("ultrasonic.cone_deg=nan", "'ultrasonic_model.cone_deg' must be a finite number"),
    ],
)
def test_a_bad_key_or_value_names_the_flag_the_key_and_what_is_valid(
    text: str, message: str
) -> None:
    with pytest.raises(MazebotError) as error:
        parse_model_overrides([text])
    assert message in str(error.value)


def test_an_unknown_key_lists_the_keys_and_the_nearest() -> None:
    with pytest.raises(MazebotError) as error:
        parse_model_overrides(["ultrasonic.misread_probabilty=0"])
    text = str(error.value)
    assert all(key in text for key in model_keys())
    assert "did you mean 'ultrasonic_model.misread_probability'" in text


def test_min_range_must_stay_below_max_range() -> None:
    with pytest.raises(
        MazebotError, match=r"'ultrasonic_model\.min_range_cm' \(251\) must be less"
    ):
        PAPER.with_model(parse_model_overrides(["ultrasonic.min_range_cm=251"]))


def test_a_run_applies_the_preset_then_the_model() -> None:
    model = {"ultrasonic_model.misread_probability": 0.0}
    profile = resolved_profile(RunSettings(tree="t", robot=str(ROBOT), preset="paper", model=model))
    assert profile.ultrasonic_model.misread_probability == 0
    assert profile.motor_model.turn_slip_probability == 0.055  # from the preset
    plain = resolved_profile(RunSettings(tree="t", robot=str(ROBOT), model=model))
    assert plain.motor_model.turn_slip_probability == 0  # no preset: the profile's own


def test_an_unknown_preset_is_still_refused() -> None:
    with pytest.raises(MazebotError, match="unknown preset 'nope'"):
        resolved_profile(RunSettings(tree="t", robot=str(ROBOT), preset="nope"))
