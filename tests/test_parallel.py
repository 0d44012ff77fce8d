"""DriveParallelUntil: a drive started a few degrees off a corridor's walls meets the wall
ahead square, by the slope of the side readings (behaviours/parallel.py)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mazebot.behaviours.parallel import LEAST_CM, Parallel, heading_of

from mazebot.context import RunContext
from mazebot.kinematics import Kinematics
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
    kept = drive(tmp_path, True, heading_deg, opening)
    assert kept[-1]["pose"][1] > 15 + 30 * (ROWS - 2)  # it drove to the far wall
    assert kept[-1]["pose"][2] == pytest.approx(NORTH_DEG, abs=2.0)
    plain = drive(tmp_path, False, heading_deg, opening)
    # the wall ahead, or the side wall it drifted to, turns it as it stops: compare the two
    # drives before that, nine tenths of the way
    assert kept[len(kept) * 9 // 10]["pose"][2] == pytest.approx(NORTH_DEG, abs=1.0)
    assert plain[len(plain) * 9 // 10]["pose"][2] == pytest.approx(heading_deg, abs=1.0)


# -- Parallel on its own: wheels and readings given tick by tick


class Road:
    """What Parallel reads of a run's context: the wheels' tachos, the side readings."""

    kinematics = Kinematics(360.0 / math.pi, 12.0)  # a wheel degree rolls 1 cm

    def __init__(self) -> None:
        self.wheels = (0.0, 0.0)
        self.readings: dict[str, float] = {}

    def odometry(self) -> tuple[float, float]:
        return self.wheels

    def distance(self, sensor: str) -> float:
        return self.readings[sensor]


def steer(
    readings: Sequence[dict[str, float]], heading_deg: float = 0.0
) -> tuple[Parallel, list[float]]:
    """Parallel over a straight drive of 1 cm a tick, the wheels `heading_deg` off the
    heading they began on, each tick's side readings (255: nothing in range) given; the
    turn rate of each tick."""
    road = Road()
    parallel = Parallel(cast(RunContext, road), "left", "right")
    spin = road.kinematics.spin_wheel_deg(heading_deg)
    turns = []
    for k, reading in enumerate(readings):
        forward = road.kinematics.wheel_deg(float(k))
        road.wheels = (forward - spin, forward + spin)
        road.readings = {"left": 255.0, "right": 255.0, **reading}
        turns.append(parallel.turn_deg_s())
    return parallel, turns


def wall(side: str, angle_deg: float, ticks: int = 40) -> list[dict[str, float]]:
    """A wall 15 cm away on `side`, the robot heading `angle_deg` left of it (nearer a
    left wall, farther from a right one, tan(angle) cm each cm)."""
    sign = -1.0 if side == "left" else 1.0
    slope = math.tan(math.radians(angle_deg))
    return [{side: 15.0 + sign * k * slope} for k in range(ticks)]


@given(heading=st.floats(-20, 20))
def test_without_a_wall_in_reach_it_holds_the_heading_the_drive_began_on(heading: float) -> None:
    """3 deg/s for each degree off, at most 30 deg/s, from the first tick on."""
    _, turns = steer([{}] * 30, heading)
    assert turns == [pytest.approx(max(-30.0, min(30.0, -3.0 * heading)), abs=1e-9)] * 30


@pytest.mark.parametrize("side", ["left", "right"])
@given(angle=st.floats(0.5, 8.0) | st.floats(-8.0, -0.5), heading=st.floats(-3, 3))
def test_a_wall_at_an_angle_on_either_side_gives_the_heading_along_it(
    side: str, angle: float, heading: float
) -> None:
    """Over the last 20 ticks of medians of 5 readings, the wall's line is the wheels'
    heading less the angle, and the drive turns toward it."""
    parallel, turns = steer(wall(side, angle), heading)
    assert len(parallel.tracks[side]) == 20
    assert heading_of(parallel.tracks[side]) == pytest.approx(heading - angle, abs=1e-9)
    assert heading_of(parallel.tracks["left" if side == "right" else "right"]) is None
    # a tenth of each estimate kept: most of the way there (the first medians, of 3 and 4
    # readings, lag the wall less, so the first estimates are a little off)
    along = parallel.parallel_deg
    assert along == pytest.approx(
        heading - angle, abs=0.1 * abs(heading - angle) + abs(angle) / 100
    )
    assert turns[-1] == pytest.approx(-3.0 * (heading - along))


@pytest.mark.parametrize("side", ["left", "right"])
def test_the_heading_is_known_once_a_wall_has_been_followed_10_cm(side: str) -> None:
    """The first median is of the first three readings (tick 2); 10 cm on, tick 12."""
    _, turns = steer(wall(side, 5.0, ticks=14))
    assert turns[:12] == [0.0] * 12
    assert turns[12] < 0 and turns[13] < turns[12]


def levels(side: str, *stretches: tuple[float, int]) -> list[dict[str, float]]:
    """A straight wall on `side`, read at each distance for so many ticks."""
    return [{side: cm} for cm, ticks in stretches for _ in range(ticks)]


@pytest.mark.parametrize("side", ["left", "right"])
def test_another_wall_starts_the_track_again(side: str) -> None:
    """A wall read 12 cm away, then one 18 cm or 13.6 cm away: two straight walls, no
    turn; one 13.5 cm away is the same wall, 1.5 cm out, so the drive turns."""
    for later in (18.0, 13.6):
        _, turns = steer(levels(side, (12.0, 20), (later, 30)))
        assert turns == [pytest.approx(0.0, abs=1e-9)] * 50
    _, turns = steer(levels(side, (12.0, 20), (13.5, 30)))
    assert abs(turns[-1]) > 0.1


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_wall_read_at_25_cm_is_out_of_reach_and_the_track_starts_again_after_it(
    side: str,
) -> None:
    """24 cm, then exactly 25 cm (NEAR_CM: not followed), then 24.5 cm: no track across
    the gap (24 to 24.5 would be the same wall, and 25 too)."""
    _, turns = steer(levels(side, (24.0, 15), (25.0, 6), (24.5, 30)))
    assert turns == [pytest.approx(0.0, abs=1e-9)] * 51
