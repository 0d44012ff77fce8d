"""DriveParallelUntil: a drive started a few degrees off a corridor's walls meets the wall
ahead square, by the slope of the side readings (behaviours/parallel.py)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mazebot.behaviours.parallel import LEAST_CM, heading_of

from mazebot.session import run
from mazebot.settings import RunSettings
from mazebot.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")
ROWS = 5
NORTH_DEG = 90.0

TREE = """\
trees:
  Main:
    {node}: {{sensor: front, below_cm: 12, speed_cm_s: 15}}
"""


@given(
    angle=st.floats(-30, 30),
    offset=st.floats(-20, 20),
    wheels=st.floats(-10, 10),
    step=st.floats(0.6, 2.0),  # 19 steps: at least LEAST_CM
)
def test_the_heading_parallel_to_a_wall_is_the_wheels_less_the_slope(
    angle: float, offset: float, wheels: float, step: float
) -> None:
    """Driving `angle` degrees left of a wall's line, the robot comes tan(angle) cm more
    left each cm: the wheels' heading along the wall is theirs less that angle."""
    track = [
        (i * step, offset + i * step * math.tan(math.radians(angle)), wheels) for i in range(20)
    ]
    assert heading_of(track) == pytest.approx(wheels - angle, abs=1e-6)


def test_a_track_shorter_than_the_least_travel_gives_no_heading() -> None:
    short = [(i * (LEAST_CM - 0.1) / 19, 0.2 * i, 0.0) for i in range(20)]
    assert heading_of(short) is None
    assert heading_of([*short, (LEAST_CM, 5.0, 0.0)]) is not None
    assert heading_of([]) is None


def corridor(folder: Path, heading_deg: float, opening_row: int | None) -> Path:
    """A corridor of 30 cm cells, 1 x ROWS, closed at the north end, the robot in the middle
    of the south cell; `opening_row` (from the north) has no west wall."""
    rows = ["  |   |"] * ROWS
    if opening_row is not None:
        rows[opening_row] = "      |"
    grid = ["  o---o"]
    for row, post in zip(rows, ["  o   o"] * ROWS, strict=True):  # open behind the robot
        grid += [row, post]
    path = folder / f"corridor_{heading_deg:g}_{opening_row}.yaml"
    path.write_text(
        "name: corridor\ncell_cm: 30\nwall_thickness_cm: 1.2\nwall_height_cm: 15\n"
        f"start: {{x_cm: 15, y_cm: 15, heading: {heading_deg:g}}}\ngoal: exit\nmap: |\n"
        + "\n".join(grid)
        + "\n",
        encoding="utf-8",
    )
    return path


def drive(
    tmp_path: Path, keep: bool, heading_deg: float, opening: int | None
) -> list[dict[str, Any]]:
    """The ticks of the drive to the north wall."""
    tree = tmp_path / "drive.yaml"
    node = "DriveParallelUntil" if keep else "DriveUntil"
    tree.write_text(TREE.format(node=node), encoding="utf-8")
    trace = tmp_path / "trace.jsonl"
    maze = corridor(tmp_path, heading_deg, opening)
    settings = RunSettings(tree=str(tree), maze=str(maze), robot=ROBOT, seed=3, trace=str(trace))
    outcome = run(settings)
    assert outcome.details["faults"] == [], outcome.reason  # never touched a wall
    _, ticks, _ = read_trace(trace)
    return ticks


@pytest.mark.parametrize("opening", [None, 2])
@pytest.mark.parametrize("heading_deg", [86.0, 94.0])
def test_a_drive_kept_parallel_meets_the_wall_ahead_square(
    tmp_path: Path, heading_deg: float, opening: int | None
) -> None:
    """Started 4 degrees off (either way), with or without an opening on the way, the drive
    ends within 2 degrees of north; the paper's DriveUntil ends as far off as it
    began."""
    kept = drive(tmp_path, True, heading_deg, opening)[-1]
    assert kept["pose"][1] > 15 + 30 * (ROWS - 2)  # it drove to the far wall
    assert kept["pose"][2] == pytest.approx(NORTH_DEG, abs=2.0)
    plain = drive(tmp_path, False, heading_deg, opening)
    before_stop = plain[len(plain) * 9 // 10]  # the wall it drifted to turns it as it stops
    assert before_stop["pose"][2] == pytest.approx(heading_deg, abs=1.0)
