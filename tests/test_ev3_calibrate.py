"""`mazebot ev3 calibrate` on the real python-ev3dev2, against the emulated brick whose
true robot differs from the profile the PC believes (`true_profile`): 3 % larger tyres and
a track 8 % wider, or 8 % narrower.

In local mode on a virtual clock (exact and fast), in a closed box with the wall ahead
50 cm away: the calibrated profile is within 1 % of the truth, keeps the file as it was
but for the two numbers, and the paper's tree then escapes mazes/paper.yaml, where with
the profile as shipped it fails (the narrower track: every turn 10 degrees too far) or
drifts (the wider one: every turn 4 degrees short, the robot askew after each). Bad
setups are exit 2, Ctrl-C is 130, and the motors end braked whatever happens. The numbers
themselves (`calibration_fits`, `profile_edit`) are checked on samples and text made here.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
import statistics
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from mazebot.backends.ev3 import Ev3Backend
from mazebot.backends.ev3.calibrate import default_output
from mazebot.backends.ev3.calibration_fits import fit_line, turn_wheel_deg
from mazebot.backends.sim.brick import true_profile
from test_ev3_check import BOX, Local, local_brick
from test_ev3_maze import PAPER_MAZE, run

from mazebot.cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, main
from mazebot.errors import MazebotError
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile, load_profile
from mazebot.profile_edit import NOTE, with_wheels
from mazebot.robot import BackendOptions, Verdict

TRUE = {"track 8 % wider": (1.03, 1.08), "track 8 % narrower": (1.03, 0.92)}
"""The true robot's tyres and track, times the profile's."""
UNCALIBRATED = {"track 8 % wider": "drifts", "track 8 % narrower": "fails"}
"""What the paper's tree does on the true robot with the profile as shipped."""


@dataclass(frozen=True)
class Calibrated:
    """A calibration's result: the true robot, the profile written, what was printed."""

    case: str
    true: RobotProfile
    output: Path
    out: str


@pytest.fixture(scope="module", params=list(TRUE))
def calibrated(
    request: pytest.FixtureRequest,
    tmp_path_factory: pytest.TempPathFactory,
    paper_robot: RobotProfile,
) -> Calibrated:
    """`mazebot ev3 calibrate -o FILE` on the true robot in the box, in local mode."""
    folder = tmp_path_factory.mktemp("calibrate")
    true = true_profile(paper_robot, *TRUE[request.param])
    output = folder / "calibrated.yaml"
    printed = io.StringIO()
    with pytest.MonkeyPatch.context() as patch:
        local = local_brick(folder, patch, true)
        with contextlib.redirect_stdout(printed):
            code = main(["ev3", "calibrate", "-o", str(output)])
        local.assert_braked()
    assert code == 0, printed.getvalue()
    return Calibrated(request.param, true, output, printed.getvalue())


def test_the_calibrated_profile_is_within_1_percent_of_the_truth(calibrated: Calibrated) -> None:
    found, true = load_profile(calibrated.output), calibrated.true
    diameter = found.wheel_diameter_cm / true.wheel_diameter_cm - 1.0
    track = found.track_width_cm / true.track_width_cm - 1.0
    assert abs(diameter) < 0.01 and abs(track) < 0.01, (diameter, track)
    for what, old, new in (
        ("wheel diameter", 5.6, found.wheel_diameter_cm),
        ("track width   ", 12.0, found.track_width_cm),
    ):
        change = f"{what} {old:.2f} cm -> {new:.2f} cm ({100 * (new / old - 1):+.1f} %)"
        assert change in calibrated.out.splitlines(), calibrated.out
    assert f"wrote {calibrated.output}; run with --robot {calibrated.output}" in calibrated.out


def test_the_calibrated_profile_is_the_file_with_two_numbers_changed(
    calibrated: Calibrated, paper_robot: RobotProfile
) -> None:
    before = Path(paper_robot.file).read_text(encoding="utf-8").splitlines()
    after = calibrated.output.read_text(encoding="utf-8").splitlines()
    notes = [line for line in after if line.strip().startswith(f"# {NOTE}")]
    assert [line for line in after if line not in notes] == [
        re.sub(r"(diameter_cm|track_width_cm): ([\d.]+)( +)", _new_number(calibrated), line)
        for line in before
    ]
    stamp = r"on \d{4}-\d\d-\d\d \d\d:\d\d"
    assert re.fullmatch(rf"  # {re.escape(NOTE)} {stamp} \(diameter_cm was 5\.6\)", notes[0])
    assert re.fullmatch(rf"  # {re.escape(NOTE)} {stamp} \(track_width_cm was 12\.0\)", notes[1])
    assert after.index(notes[0]) + 1 == next(
        i for i, line in enumerate(after) if "diameter_cm:" in line
    )


def _new_number(calibrated: Calibrated) -> Callable[[re.Match[str]], str]:
    """The replacement of a number in a line of the original: the calibrated one, the
    comment after it kept in its column."""
    found = load_profile(calibrated.output)

    def new(match: re.Match[str]) -> str:
        key, old, spaces = match[1], match[2], match[3]
        value = found.wheel_diameter_cm if key == "diameter_cm" else found.track_width_cm
        text = f"{value:.2f}"
        return f"{key}: {text}" + " " * max(1, len(spaces) - (len(text) - len(old)))

    return new


# -- the paper's tree with the profile as shipped, and calibrated


def paper_run(
    folder: Path, patch: pytest.MonkeyPatch, true: RobotProfile, believed: RobotProfile
) -> tuple[Outcome, Verdict | None, list[float]]:
    """The paper's tree on the true robot in the paper's maze, the PC believing
    `believed`: the outcome, the brick's referee's verdict and each turn of the body."""
    local = local_brick(folder, patch, true, maze=PAPER_MAZE)
    robot = Ev3Backend(BackendOptions(believed))
    try:
        outcome = run(robot, believed)
    finally:
        robot.close()
    return outcome, local.brick.verdict(), body_turns(local)


def body_turns(local: Local) -> list[float]:
    """How far the body truly turned in each in-place turn of the wheels (degrees, left
    positive): from its heading as the turn starts to 0.3 s after it ends."""
    turns, start = [], None
    poses = local.poses
    for i, (t, turning, pose) in enumerate(poses):
        if turning and start is None:
            start = poses[i - 1][2][2] if i else pose[2]
        elif not turning and start is not None:
            settled = next((p for s, _, p in poses[i:] if s >= t + 0.3), pose)
            turns.append((settled[2] - start + 180.0) % 360.0 - 180.0)
            start = None
    return [turn for turn in turns if abs(turn) > 45.0]


def turn_error(turns: list[float]) -> float:
    """The median of how far each turn was off 90 degrees."""
    return statistics.median(abs(abs(turn) - 90.0) for turn in turns)


def test_the_paper_tree_escapes_with_the_calibrated_profile_where_the_shipped_one_fails_or_drifts(
    calibrated: Calibrated, paper_robot: RobotProfile, tmp_path: Path
) -> None:
    with pytest.MonkeyPatch.context() as patch:
        shipped = paper_run(tmp_path / "shipped", patch, calibrated.true, paper_robot)
    with pytest.MonkeyPatch.context() as patch:
        believed = load_profile(calibrated.output)
        fixed = paper_run(tmp_path / "calibrated", patch, calibrated.true, believed)
    outcome, verdict, turns = fixed
    assert (outcome.outcome, outcome.turns) == ("escaped", 6)
    assert verdict is not None and verdict.outcome == "escaped"
    assert turn_error(turns) < 1.0, turns
    outcome, verdict, turns = shipped
    if UNCALIBRATED[calibrated.case] == "fails":
        assert outcome.outcome != "escaped" and verdict is not None
        assert verdict.outcome != "escaped", verdict
        assert 8.0 < turn_error(turns[:1]) < 14.0, turns  # 90 * 1.03 / 0.92 = 100.8 degrees
    else:
        assert (outcome.outcome, verdict and verdict.outcome) == ("escaped", "escaped")
        assert 2.5 < turn_error(turns) < 6.0, turns  # 90 * 1.03 / 1.08 = 85.8 degrees


# -- bad setups, Ctrl-C: exit 2 and 130, the motors braked, no profile written


def box_maze(tmp_path: Path, start: str) -> Path:
    """The calibration box with another start."""
    maze = tmp_path / "maze.yaml"
    maze.write_text(BOX.replace("{x_cm: 45, y_cm: 65, heading: north}", start), encoding="utf-8")
    return maze


SETUPS = {
    "no wall ahead": (
        None,
        "mazebot: error: the front sensor sees no wall ahead (it reads 255): place the robot "
        "facing a wall 40 to 60 cm ahead, with room to spin",
    ),
    "too close": (
        "{x_cm: 45, y_cm: 100, heading: north}",
        "mazebot: error: the wall ahead is too close (15.",
    ),
}


@pytest.mark.parametrize("setup", list(SETUPS))
def test_a_robot_without_the_wall_where_calibration_needs_it_is_exit_2(
    setup: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    paper_robot: RobotProfile,
    capsys: pytest.CaptureFixture[str],
) -> None:
    start, error = SETUPS[setup]
    if start is None:  # a corridor longer than the sensor's reach, the robot at its end
        maze = tmp_path / "corridor.yaml"
        rows = "  |   |\n  o   o\n" * 11
        text = f"cell_cm: 30\nstart: {{cell: [0, 0], heading: north}}\nmap: |\n  o   o\n{rows}"
        maze.write_text(text + "  |   |\n  o---o\n", encoding="utf-8")
    else:
        maze = box_maze(tmp_path, start)
    local = local_brick(tmp_path, monkeypatch, paper_robot, maze=maze)
    output = tmp_path / "out.yaml"
    assert main(["ev3", "calibrate", "-o", str(output)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(error), err
    assert not output.exists()
    local.assert_braked()


@pytest.mark.parametrize(
    ("noise", "error"),
    [
        (0.03, "the front readings are too noisy to fit: "),
        (0.08, "the front readings are too noisy to measure a turn by: "),
    ],
    ids=["drive", "spin"],
)
def test_readings_too_noisy_to_fit_are_exit_2(
    noise: float,
    error: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    paper_robot: RobotProfile,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Sensors with noise of 3 % and 8 % of the distance (the profile's model: 1 %)."""
    noisy = replace(paper_robot.ultrasonic_model, noise_fraction=noise)
    local = local_brick(tmp_path, monkeypatch, replace(paper_robot, ultrasonic_model=noisy))
    output = tmp_path / "out.yaml"
    assert main(["ev3", "calibrate", "-o", str(output)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(f"mazebot: error: {error}"), err
    assert "calibrate facing a flat, hard wall" in err
    assert not output.exists()
    local.assert_braked()


def test_an_output_that_cannot_be_written_is_exit_2_before_anything_moves(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    paper_robot: RobotProfile,
    capsys: pytest.CaptureFixture[str],
) -> None:
    local = local_brick(tmp_path, monkeypatch, paper_robot)
    output = tmp_path / "no such folder" / "out.yaml"
    assert main(["ev3", "calibrate", "-o", str(output)]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == (
        f"mazebot: error: {output}: cannot write the calibrated profile there (no such "
        "folder, or not writable)\n"
    )
    local.brick.step(local.clock.now_s)
    assert local.brick.command_count == 0


def test_ctrl_c_mid_spin_is_exit_130_with_the_motors_braked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, paper_robot: RobotProfile
) -> None:
    local = local_brick(tmp_path, monkeypatch, paper_robot)

    def interrupt_mid_spin() -> None:
        if local.brick.robot.drive.turning and local.brick.now() > 5.0:
            local.hooks.clear()
            raise KeyboardInterrupt

    local.hooks.append(interrupt_mid_spin)
    output = tmp_path / "out.yaml"
    assert main(["ev3", "calibrate", "-o", str(output)]) == EXIT_INTERRUPTED
    assert not local.hooks and not output.exists()  # it was interrupted, mid-spin
    local.assert_braked()


# -- the numbers, on samples made here


def test_a_turn_is_the_shift_that_lays_the_readings_over_themselves() -> None:
    """A room read round and round (walls at several distances, edges, noise, a stray
    echo) every 1600 wheel degrees: found within 0.2 %, from a profile 15 % off."""
    rng = np.random.default_rng(1)
    x = np.arange(0.0, 3500.0, 7.0) + rng.uniform(0, 3, 500)
    phase = 2 * math.pi * x / 1600.0
    room = 60 + 25 * np.sin(phase) + 10 * np.sign(np.sin(3 * phase + 1)) + rng.normal(0, 0.5, 500)
    room[200] = 255.0
    found, mismatch = turn_wheel_deg(list(zip(x.tolist(), room.tolist(), strict=True)), 1390.0)
    assert abs(found / 1600.0 - 1.0) < 0.002 and mismatch < 2.5
    flat = [(float(xi), 50.0 + float(rng.normal(0, 3))) for xi in x]  # nothing comes round
    with pytest.raises(MazebotError, match="do not come round clearly"):
        turn_wheel_deg(flat, 1600.0)


def test_the_drive_fit_is_one_slope_over_passes_without_stray_echoes() -> None:
    """Four passes at 0.05 cm a degree, each with its own offset (backlash, lag), noise and
    stray echoes: the slope within 0.5 %; much noisier readings are refused."""
    rng = np.random.default_rng(2)
    passes = []
    for offset in (0.3, -0.3, 0.2, -0.4):
        x = np.linspace(0, 700, 60)
        y = 50 - 0.05 * x + offset + rng.normal(0, 0.3, 60)
        y[rng.integers(0, 60, 3)] = rng.uniform(3, 250, 3)
        passes.append(list(zip(x.tolist(), y.tolist(), strict=True)))
    line = fit_line(passes)
    assert abs(line.slope / -0.05 - 1) < 0.005 and line.points < 240
    noisy = [[(x, y + float(rng.normal(0, 5))) for x, y in p] for p in passes]
    with pytest.raises(MazebotError, match="too noisy to fit"):
        fit_line(noisy)
    rising = [[(x, 100 - y) for x, y in p] for p in passes]
    with pytest.raises(MazebotError, match="did not fall as the robot drove toward the wall"):
        fit_line(rising)


# -- the profile written


def test_numbers_in_a_flow_mapping_are_replaced_and_a_calibration_again_replaces_its_note() -> None:
    text = "name: x\nwheels: {diameter_cm: 5.6, track_width_cm: 12}  # tyres\nmotors: {}\n"
    new = {"diameter_cm": 5.77, "track_width_cm": 12.956}
    once = with_wheels(text, "x.yaml", new, "2025-01-02 03:04")
    note = f"# {NOTE} on 2025-01-02 03:04 (diameter_cm was 5.6, track_width_cm was 12)"
    assert (
        once
        == f"name: x\n{note}\nwheels: {{diameter_cm: 5.77, track_width_cm: 12.96}}  # tyres\nmotors: {{}}\n"
    )
    twice = with_wheels(once, "x.yaml", new, "2025-02-03 04:05")
    assert twice.count(NOTE) == 1 and "on 2025-02-03 04:05 (diameter_cm was 5.77" in twice


def test_a_number_that_is_not_written_plainly_is_refused() -> None:
    text = "d: &d 5.6\nwheels:\n  diameter_cm: *d\n  track_width_cm: 12.0\n"
    with pytest.raises(MazebotError, match=r"x.yaml: cannot rewrite wheels.diameter_cm in place"):
        with_wheels(text, "x.yaml", {"diameter_cm": 5.7, "track_width_cm": 12.1}, "now")


def test_the_default_output_is_the_profile_name_with_calibrated_in_the_current_folder(
    paper_robot: RobotProfile,
) -> None:
    assert default_output(paper_robot) == Path("ev3_paper.calibrated.yaml")
    again = replace(paper_robot, file="elsewhere/ev3_paper.calibrated.yaml")
    assert default_output(again) == Path("ev3_paper.calibrated.yaml")
